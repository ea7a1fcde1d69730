// The README's example runs as written (extracted from the packed README), and the values
// its comments state are what the package returns.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFile, rm, writeFile } from 'node:fs/promises';

test('the README example runs and its comments are right', async () => {
  const readme = await readFile(new URL('./README.md', import.meta.resolve('slicemask-wasm')), 'utf8');
  const block = readme.match(/```js\n([\s\S]*?)```/)[1];
  assert.ok(block.split('\n').length <= 12, 'about ten lines');
  // A module beside this test, so that 'slicemask-wasm' resolves as it does here.
  const file = new URL(`./readme-example-${process.pid}.mjs`, import.meta.url);
  await writeFile(file, `${block}\nexport { sm, index, ids };\n`);
  try {
    const { index, ids } = await import(file);
    assert.deepEqual([...ids], [0, 1, 2]);
    // The comments of the example, checked on the state it leaves.
    assert.deepEqual([...index.queryBox(new Float32Array([0.25, 0.25, 0.26, 0.26]), true)].sort(), [0, 1]);
    assert.deepEqual([...index.pairs(true)].length, 4);
    assert.equal(index.countPairs(), 2);
    const pairs = [...index.pairs(true)];
    const list = [[pairs[0], pairs[1]], [pairs[2], pairs[3]]].sort((p, q) => p[0] - q[0]);
    assert.deepEqual(list, [[0, 1], [1, 2]]);
  } finally {
    await rm(file, { force: true });
  }
});

test('before the move, the README pair list is [0, 1]', async () => {
  const { load } = await import('slicemask-wasm');
  const sm = await load();
  const index = sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: 64 });
  index.insert(new Float32Array([0.1, 0.1, 0.3, 0.3, 0.2, 0.2, 0.4, 0.4, 0.7, 0.7, 0.8, 0.8]));
  assert.deepEqual([...index.pairs(true)], [0, 1]);
  index.free();
});
