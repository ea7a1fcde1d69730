// Every Index function against the brute force of support.mjs, on seeded random scenes,
// for both builds (each forced), in 2D and 3D, with several grids and options.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { load } from 'slicemask-wasm';
import { Model, VARIANTS, boxAt, pairList, randomBoxes, rng, sorted } from './support.mjs';

const CONFIGS = [
  { name: 'plain', options: {} },
  { name: 'summaries + curve ids', options: { summaries: true, curveIds: true } },
  { name: 'summaries + Morton ids', options: { summaries: true, curveIds: true, idOrder: 'morton' } },
  { name: 'prefix-suffix', options: { layout: 'prefix-suffix' } },
  { name: 'summaries + sweep ids', options: { summaries: true, idOrder: 'sweep' } },
];

/** Checks every query of `index` against `model` (the index's own grid for the slice rules). */
function checkQueries(index, model, random, dims, label) {
  const domain = index.domain;
  const slices = index.slices;
  assert.equal(index.len, model.boxes.size, `${label}: len`);
  assert.deepEqual(sorted(index.ids()), model.ids(), `${label}: ids`);
  for (const id of model.ids()) {
    assert.deepEqual([...index.boxOf(id)], [...model.boxes.get(id)], `${label}: boxOf(${id})`);
  }
  const queries = randomBoxes(random, 24, dims, 0.3, 0.2);
  const exactCounts = [...index.countBoxes(queries)];
  const hits = index.queryBoxes(queries, true);
  const offsets = hits.offsets;
  const ids = hits.ids;
  assert.equal(offsets.length, 25, `${label}: offsets length`);
  for (let q = 0; q < 24; q++) {
    const query = boxAt(queries, q, dims);
    const want = model.queryBox(query);
    assert.deepEqual(sorted(index.queryBox(query, true)), want, `${label}: queryBox ${q}`);
    assert.deepEqual(sorted(ids.subarray(offsets[q], offsets[q + 1])), want, `${label}: queryBoxes ${q}`);
    assert.equal(exactCounts[q], want.length, `${label}: countBoxes ${q}`);
    assert.deepEqual(
      sorted(index.queryBox(query, false)),
      model.candidatesOfBox(domain, slices, query),
      `${label}: candidates of box ${q}`,
    );
  }
  for (let c = 0; c < 24; c++) {
    const cell = Uint32Array.from(slices, (m) => Math.floor(random() * m));
    assert.deepEqual(
      sorted(index.queryCell(cell)),
      model.queryCell(domain, slices, cell),
      `${label}: queryCell ${[...cell]}`,
    );
  }
  const want = model.pairs(domain, slices);
  assert.deepEqual(pairList(index.pairs(true)), want, `${label}: exact pairs`);
  assert.equal(index.countPairs(), want.length, `${label}: countPairs`);
  assert.deepEqual(pairList(index.pairs(false)), model.pairs(domain, slices, true), `${label}: candidate pairs`);
  for (const [a, b] of pairList(index.pairs(true))) assert.ok(a < b, `${label}: pair ${a} < ${b}`);
  index.validate();
}

for (const variant of VARIANTS) {
  for (const dims of [2, 3]) {
    for (const { name, options } of CONFIGS) {
      test(`${variant} ${dims}D ${name}: insert, move, remove and every query match brute force`, async () => {
        const sm = await load({ variant });
        assert.equal(sm.variant, variant);
        const random = rng(1000 * dims + name.length);
        const domain = [...new Array(dims).fill(0), ...new Array(dims).fill(1)];
        const slices = dims === 2 ? [13, 7] : [6, 9, 5];
        const index = sm.createIndex({ dims, domain, slices, ...options });
        const model = new Model(dims);
        assert.deepEqual([...index.slices], slices);
        assert.deepEqual([...index.domain], domain);
        assert.equal(index.dims, dims);
        assert.ok(index.isEmpty());
        // 300 boxes: more than one 64-object word, so the index grows from 64 slots.
        const first = randomBoxes(random, 300, dims, 0.12);
        assert.deepEqual([...index.insert(first)], model.insert(first));
        assert.ok(index.capacity >= 300);
        checkQueries(index, model, random, dims, 'after insert');
        for (let round = 0; round < 4; round++) {
          const live = model.ids();
          const moved = live.filter(() => random() < 0.4);
          const boxes = randomBoxes(random, moved.length, dims, 0.15);
          index.move(Uint32Array.from(moved), boxes);
          model.move(moved, boxes);
          const gone = model.ids().filter(() => random() < 0.15);
          index.remove(Uint32Array.from(gone));
          model.remove(gone);
          // New objects take the lowest free ids, the ones just removed among them.
          const more = randomBoxes(random, 40, dims, 0.12);
          assert.deepEqual([...index.insert(more)], model.insert(more), `round ${round}: new ids`);
          checkQueries(index, model, random, dims, `round ${round}`);
          if (round === 2) {
            // New slots along the curve; ids, boxes and every answer stay.
            index.reorder();
            if (options.idOrder === 'sweep') assert.notEqual(index.sweepAxis, undefined, 'sweep order restored');
            checkQueries(index, model, random, dims, 'after reorder');
          }
        }
        // build replaces everything: object i gets id i.
        const rebuilt = randomBoxes(random, 150, dims, 0.1);
        index.build(rebuilt);
        const fresh = new Model(dims);
        fresh.insert(rebuilt);
        assert.deepEqual(sorted(index.ids()), Array.from({ length: 150 }, (_, i) => i));
        if (options.idOrder === 'sweep') assert.notEqual(index.sweepAxis, undefined, 'build sorts for the sweep');
        checkQueries(index, fresh, random, dims, 'after build');
        index.free();
      });
    }

    test(`${variant} ${dims}D automatic index matches brute force`, async () => {
      const sm = await load({ variant });
      const random = rng(77 + dims);
      const boxes = randomBoxes(random, 500, dims, 0.05, 0);
      for (const workload of ['boxes', 'pairs', 'cells']) {
        const index = sm.autoIndex(dims, boxes, workload);
        const model = new Model(dims);
        model.insert(boxes);
        assert.match(index.config, /^M = \[/, `${workload}: the configuration is printed`);
        assert.equal(index.slices.length, dims);
        checkQueries(index, model, random, dims, `auto ${workload}`);
        index.free();
      }
    });
  }
}
