// Bad input throws an Error naming what was wrong (the core's message), and the index or
// broad phase is exactly as before: same ids, boxes, answers, and validate() passes.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { load } from 'slicemask-wasm';
import { VARIANTS, pairList, randomBoxes, rng, sorted } from './support.mjs';

function snapshot(index) {
  const ids = sorted(index.ids());
  return {
    len: index.len,
    ids,
    boxes: ids.map((id) => [...index.boxOf(id)]),
    pairs: pairList(index.pairs(true)),
    candidates: pairList(index.pairs(false)),
    query: sorted(index.queryBox(new Float32Array([0.2, 0.2, 0.7, 0.7]), true)),
  };
}

function assertThrowsUnchanged(index, call, pattern, label) {
  const before = snapshot(index);
  assert.throws(call, (e) => e instanceof Error && pattern.test(e.message), label);
  assert.deepEqual(snapshot(index), before, `${label}: unchanged`);
  index.validate();
}

const NAN = Number.NaN;

for (const variant of VARIANTS) {
  test(`${variant}: bad input to Index throws and changes nothing`, async () => {
    const sm = await load({ variant });
    const index = sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: 8 });
    const random = rng(5);
    index.insert(randomBoxes(random, 100, 2, 0.2));
    index.remove(Uint32Array.from([10, 20, 30]));
    const good = randomBoxes(random, 3, 2, 0.1);
    const withBad = (k, v) => {
      const b = good.slice();
      b[k] = v;
      return b;
    };

    // NaN and infinity, in the last box, so nothing before it may be kept.
    assertThrowsUnchanged(index, () => index.insert(withBad(5, NAN)), /box 1: coordinate on axis 1 is NaN or infinite/, 'insert NaN');
    assertThrowsUnchanged(index, () => index.insert(withBad(10, Infinity)), /box 2: coordinate on axis 0 is NaN or infinite/, 'insert inf');
    assertThrowsUnchanged(index, () => index.insert(new Float32Array([0.5, 0.5, 0.4, 0.6])), /box 0: box is inverted on axis 0/, 'insert inverted');
    assertThrowsUnchanged(index, () => index.insert(good.subarray(0, 5)), /5 numbers is not a whole number of 2D boxes/, 'insert length');

    assertThrowsUnchanged(index, () => index.build(withBad(11, NAN)), /boxes: box 2: coordinate on axis 1 is NaN/, 'build NaN');
    assertThrowsUnchanged(index, () => index.build(good.subarray(0, 9)), /9 numbers/, 'build length');
    assertThrowsUnchanged(index, () => index.move(Uint32Array.from([1, 2, 3]), withBad(9, NAN)), /box 2: coordinate on axis 1 is NaN/, 'move NaN');
    assertThrowsUnchanged(index, () => index.move(Uint32Array.from([1, 2]), good), /move: 2 ids but 3 boxes/, 'move lengths');
    assertThrowsUnchanged(index, () => index.move(Uint32Array.from([1, 2, 20]), good), /ids\[2\]: object id 20 is not live/, 'move removed id');
    assertThrowsUnchanged(index, () => index.move(Uint32Array.from([1, 2, 5000]), good), /object id 5000 is not live/, 'move unknown id');

    assertThrowsUnchanged(index, () => index.remove(Uint32Array.from([1, 2, 999])), /remove: ids\[2\]: object id 999 is not live/, 'remove unknown');
    assertThrowsUnchanged(index, () => index.remove(Uint32Array.from([4, 5, 4])), /remove: id 4 is given twice/, 'remove twice');

    assertThrowsUnchanged(index, () => index.queryBox(new Float32Array([0, 0, NAN, 1]), true), /coordinate on axis 0 is NaN/, 'query NaN');
    assertThrowsUnchanged(index, () => index.queryBox(new Float32Array([0, 0, 1]), true), /a 2D box is 4 numbers, got 3/, 'query length');
    assertThrowsUnchanged(index, () => index.queryBoxes(withBad(0, NAN), true), /queries: box 0/, 'queries NaN');
    assertThrowsUnchanged(index, () => index.countBoxes(good.subarray(0, 7)), /7 numbers/, 'count length');
    assertThrowsUnchanged(index, () => index.queryCell(Uint32Array.from([1, 8])), /cell/, 'cell out of range');
    assertThrowsUnchanged(index, () => index.queryCell(Uint32Array.from([1, 2, 3])), /one slice index per axis \(2\), got 3/, 'cell length');
    assertThrowsUnchanged(index, () => index.boxOf(30), /object id 30 is not live/, 'boxOf removed');

    // After all that, the index still works as before.
    const ids = [...index.insert(good)];
    assert.deepEqual(ids, [10, 20, 30]);
    index.validate();
    index.free();
  });

  test(`${variant}: bad construction throws with the reason`, async () => {
    const sm = await load({ variant });
    assert.throws(() => sm.createIndex({ dims: 4, domain: [0, 0, 0, 0, 1, 1, 1, 1], slices: 2 }), /dims: 2 or 3, got 4/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 0, 1], slices: 2 }), /domain: a 2D box is 4 numbers, got 3/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: [4] }), /slices: one count per axis \(2\), got 1/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: [4, 0] }), /axis 1 has zero subdivisions/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 1, 1, 1], slices: 4 }), /empty on axis 1/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, NAN, 1, 1], slices: 4 }), /NaN or infinite/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: 4, layout: 'zigzag' }), /layout/);
    assert.throws(() => sm.createIndex({ dims: 2, domain: [0, 0, 1, 1], slices: 4, idOrder: 'peano' }), /idOrder/);
    assert.throws(() => sm.autoIndex(2, new Float32Array([0, 0, 1, 1]), 'rays?'), /unknown "rays\?"/);
    assert.throws(() => sm.autoIndex(3, new Float32Array([0, 0, NAN, 1, 1, 1])), /boxes: box 0: coordinate on axis 2/);
    assert.throws(() => sm.autoBroadPhase(2, new Float32Array(6)), /6 numbers/);
  });

  test(`${variant}: bad steps throw and the broad phase is unchanged`, async () => {
    const sm = await load({ variant });
    const random = rng(9);
    const boxes = randomBoxes(random, 200, 3, 0.15);
    const phase = sm.autoBroadPhase(3, boxes);
    const before = pairList(phase.pairs());
    const moves = randomBoxes(random, 2, 3, 0.15);
    const bad = moves.slice();
    bad[8] = NAN;
    const cases = [
      [() => phase.step(Uint32Array.from([0, 1]), bad), /box 1: coordinate on axis 2 is NaN/],
      [() => phase.step(Uint32Array.from([0, 200]), moves), /ids\[1\]: object id 200 is not live/],
      [() => phase.step(Uint32Array.from([0]), moves), /step: 1 ids but 2 boxes/],
      [() => phase.step(Uint32Array.from([0, 1]), moves.subarray(0, 11)), /11 numbers/],
    ];
    for (const [call, pattern] of cases) {
      assert.throws(call, pattern);
      assert.deepEqual(pairList(phase.pairs()), before);
      phase.validate();
    }
    // The good step still works after the failures (and reports against the old pairs).
    const events = phase.step(Uint32Array.from([0, 1]), moves);
    assert.equal(phase.len, 200);
    assert.ok(events.started.length % 2 === 0 && events.stopped.length % 2 === 0);
    phase.validate();
  });
}
