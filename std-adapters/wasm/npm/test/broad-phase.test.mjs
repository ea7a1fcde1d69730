// BroadPhase pair events against the brute force: after every step, `started` is the new
// pairs minus the old, `stopped` the old minus the new, and `pairs()` the brute-force pairs.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { load } from 'slicemask-wasm';
import { Model, VARIANTS, pairDifference, pairList, randomBoxes, rng } from './support.mjs';

/** Boxes drifted by up to `step` on every axis (some leave the domain; that is allowed). */
function drift(random, model, ids, dims, step) {
  const out = new Float32Array(ids.length * 2 * dims);
  ids.forEach((id, i) => {
    const b = model.boxes.get(id);
    for (let a = 0; a < dims; a++) {
      const d = (random() - 0.5) * 2 * step;
      out[i * 2 * dims + a] = b[a] + d;
      out[i * 2 * dims + dims + a] = b[dims + a] + d;
    }
  });
  return out;
}

for (const variant of VARIANTS) {
  for (const dims of [2, 3]) {
    for (const auto of [false, true]) {
      test(`${variant} ${dims}D ${auto ? 'automatic' : 'fixed'} grid: pair events match brute force`, async () => {
        const sm = await load({ variant });
        const random = rng(31 * dims + (auto ? 7 : 0));
        const n = 400;
        const boxes = randomBoxes(random, n, dims, 0.08);
        const domain = [...new Array(dims).fill(0), ...new Array(dims).fill(1)];
        const phase = auto
          ? sm.autoBroadPhase(dims, boxes)
          : sm.createBroadPhase({ dims, domain, slices: 16, boxes });
        const model = new Model(dims);
        model.insert(boxes);
        assert.equal(phase.len, n);
        assert.equal(phase.dims, dims);
        if (auto) assert.match(phase.config, /^M = \[/);
        else assert.deepEqual([...phase.slices], new Array(dims).fill(16));
        let before = model.pairs(phase.domain, phase.slices);
        assert.deepEqual(pairList(phase.pairs()), before, 'initial pairs');
        let events = 0;
        for (let frame = 0; frame < 12; frame++) {
          // Some frames move everything, some a few objects, one nothing.
          const share = frame === 5 ? 0 : frame % 3 === 0 ? 1 : 0.2;
          const ids = model.ids().filter(() => random() < share);
          const moved = drift(random, model, ids, dims, 0.03);
          const result = phase.step(Uint32Array.from(ids), moved);
          model.move(ids, moved);
          const after = model.pairs(phase.domain, phase.slices);
          assert.deepEqual(pairList(result.started), pairDifference(after, before), `frame ${frame}: started`);
          assert.deepEqual(pairList(result.stopped), pairDifference(before, after), `frame ${frame}: stopped`);
          assert.deepEqual(pairList(phase.pairs()), after, `frame ${frame}: pairs`);
          events += result.started.length + result.stopped.length;
          before = after;
          phase.validate();
        }
        assert.ok(events > 0, 'the scene changed some pairs');
        // A repeated id: the later move wins.
        const twice = new Float32Array([...drift(random, model, [3], dims, 0.01), ...drift(random, model, [3], dims, 0.2)]);
        phase.step(Uint32Array.from([3, 3]), twice);
        model.move([3], twice.subarray(2 * dims));
        assert.deepEqual(pairList(phase.pairs()), model.pairs(phase.domain, phase.slices), 'later move wins');
        phase.validate();
        phase.free();
      });
    }
  }
}
