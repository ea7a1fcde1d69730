// Timings the browser test asks for, measured side by side in one page: the pairs of one
// frame by Binary Masks (both builds) and by the JS brute force, and box queries in both
// builds. Each figure is the mean of as many runs as fit in `budgetMs` (at least `min`).
import { load } from '../npm/index.js';
import { brutePairs, makeScene, rng, writeBoxes } from './scene.js';

function timeIt(run, budgetMs, min = 3) {
  run(); // warm-up: compilation and caches
  let runs = 0;
  const start = performance.now();
  let now = start;
  while (runs < min || now - start < budgetMs) {
    run();
    runs += 1;
    now = performance.now();
  }
  return (now - start) / runs;
}

/** Query boxes about twice the scene's box size, anywhere in the square. */
function queryBoxes(seed, count, n) {
  const random = rng(seed);
  const edge = 2.4 / Math.sqrt(n);
  const out = new Float32Array(4 * count);
  for (let q = 0; q < count; q++) {
    const x = random() * (1 - edge);
    const y = random() * (1 - edge);
    out.set([x, y, x + edge, y + edge], 4 * q);
  }
  return out;
}

export async function bench({ n = 10000, seed = 1, queries = 10000, budgetMs = 400 } = {}) {
  const scene = makeScene(seed, n);
  const boxes = writeBoxes(scene);
  const result = { n, queries, builds: {} };
  const brute = brutePairs(boxes);
  result.pairs = brute.length / 2;
  result.bruteMs = timeIt(() => brutePairs(boxes), budgetMs);
  const qs = queryBoxes(seed + 1, queries, n);
  const ids = Uint32Array.from({ length: n }, (_, i) => i);
  for (const variant of ['simd128', 'baseline']) {
    const sm = await load({ variant });
    const index = sm.autoIndex(2, boxes, 'pairs');
    const queryIndex = sm.autoIndex(2, boxes, 'boxes');
    const pairs = index.pairs(true);
    const counts = queryIndex.countBoxes(qs);
    result.builds[variant] = {
      backend: sm.backend,
      config: index.config,
      queryConfig: queryIndex.config,
      pairs: pairs.length / 2,
      hits: counts.reduce((s, c) => s + c, 0),
      pairsMs: timeIt(() => index.pairs(true), budgetMs),
      movePairsMs: timeIt(() => {
        index.move(ids, boxes);
        if (index.sweepAxis === undefined) index.reorder();
        index.pairs(true);
      }, budgetMs),
      rebuildPairsMs: timeIt(() => {
        index.build(boxes);
        index.pairs(true);
      }, budgetMs),
      boxQueriesMs: timeIt(() => queryIndex.countBoxes(qs), budgetMs),
    };
    index.free();
    queryIndex.free();
  }
  const { simd128, baseline } = result.builds;
  result.bmOverBrute = result.bruteMs / simd128.pairsMs;
  result.simdOverBaseline = {
    pairs: baseline.pairsMs / simd128.pairsMs,
    boxQueries: baseline.boxQueriesMs / simd128.boxQueriesMs,
  };
  return result;
}
