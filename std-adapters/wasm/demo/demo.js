// The live page: N boxes moving in the unit square; every frame the boxes are moved in
// the index (one batch call), the overlapping pairs found (one call) and drawn as
// highlights. The toggle swaps in a JS brute force for comparison.
//
// URL parameters: n (boxes), seed, mode (bm | brute), update (rebuild | move: how BM
// takes the new boxes each frame), variant (simd128 | baseline),
// frames (run exactly that many frames, then publish window.__demoResult and stop),
// bench (expose window.__bench for the browser test).
import { load } from '../npm/index.js';
import { advance, brutePairs, makeScene, writeBoxes } from './scene.js';

const params = new URLSearchParams(location.search);
const seed = Number(params.get('seed') ?? 1);
const fixedFrames = params.has('frames') ? Number(params.get('frames')) : null;
let n = Number(params.get('n') ?? 10000);
let mode = params.get('mode') === 'brute' ? 'brute' : 'bm';
let update = params.get('update') === 'move' ? 'move' : 'rebuild';

const canvas = document.getElementById('view');
const ctx = canvas.getContext('2d', { alpha: false });
const stats = document.getElementById('stats');
const slider = document.getElementById('n');
const sliderValue = document.getElementById('n-value');
const drawBox = document.getElementById('draw');

const sm = await load({ variant: params.get('variant') ?? undefined });

let scene;
let index;
let ids;
let marks;
/** Recent frames: compute (move + pairs) and draw milliseconds, rAF timestamps. */
let recent = [];
let frame = 0;
let firstFrameMs = null;
let lastPairs = 0;
const totals = { compute: 0, draw: 0, frames: 0, firstStamp: null, lastStamp: null };

function rebuild(count) {
  n = count;
  scene = makeScene(seed, n);
  writeBoxes(scene);
  index?.free();
  index = sm.autoIndex(2, scene.boxes, 'pairs');
  ids = Uint32Array.from({ length: n }, (_, i) => i);
  marks = new Uint8Array(n);
  recent = [];
  sliderValue.textContent = n.toLocaleString('en');
  slider.value = String(Math.log10(n));
}

// Colours as little-endian RGBA words, written straight into the canvas's pixels: one
// putImageData per frame costs far less than rasterising 10^4 rectangles in a path.
const WHITE = 0xffffffff;
const PLAIN = 0xffc1a68a; // #8aa6c1
const HIT = 0xff3b43d8; // #d8433b
const image = ctx.createImageData(canvas.width, canvas.height);
const pixels = new Uint32Array(image.data.buffer);

function draw(pairs) {
  const size = canvas.width;
  pixels.fill(WHITE);
  marks.fill(0);
  for (let i = 0; i < pairs.length; i++) marks[pairs[i]] = 1;
  const boxes = scene.boxes;
  for (const [hit, color] of [
    [0, PLAIN],
    [1, HIT],
  ]) {
    for (let i = 0; i < n; i++) {
      if (marks[i] !== hit) continue;
      const x0 = Math.max(0, Math.floor(boxes[4 * i] * size));
      const y0 = Math.max(0, Math.floor(boxes[4 * i + 1] * size));
      const x1 = Math.min(size, Math.max(x0 + 1, Math.ceil(boxes[4 * i + 2] * size)));
      const y1 = Math.min(size, Math.max(y0 + 1, Math.ceil(boxes[4 * i + 3] * size)));
      for (let y = y0; y < y1; y++) pixels.fill(color, y * size + x0, y * size + x1);
    }
  }
  ctx.putImageData(image, 0, 0);
}

function mean(values) {
  return values.reduce((s, v) => s + v, 0) / Math.max(values.length, 1);
}

function showStats() {
  const last = recent.slice(-60);
  const span = last.length > 1 ? last[last.length - 1].stamp - last[0].stamp : 0;
  const fps = span > 0 ? ((last.length - 1) * 1000) / span : 0;
  const compute = mean(last.map((f) => f.compute));
  const drawn = mean(last.map((f) => f.draw));
  stats.textContent =
    `${n.toLocaleString('en')} boxes, ${mode === 'bm' ? `Binary Masks (${update})` : 'JS brute force'}` +
    ` (${sm.variant} build, ${sm.backend} kernel), ${index.config ?? ''}\n` +
    `pairs ${lastPairs.toLocaleString('en')}   move+pairs ${compute.toFixed(2)} ms` +
    `   draw ${drawn.toFixed(2)} ms   frame ${(compute + drawn).toFixed(2)} ms   ${fps.toFixed(1)} fps` +
    `   first frame ${firstFrameMs?.toFixed(0)} ms`;
}

function tick(stamp) {
  const t0 = performance.now();
  advance(scene);
  let pairs;
  if (mode === 'bm') {
    if (update === 'move') {
      index.move(ids, scene.boxes);
      // Moves break the sweep order now and then; one reorder brings the fast pairs back.
      if (index.sweepAxis === undefined) index.reorder();
    } else {
      // Every box moved: building afresh (sorted for the sweep) costs less than 10^4 moves.
      index.build(scene.boxes);
    }
    pairs = index.pairs(true);
  } else {
    pairs = brutePairs(scene.boxes);
  }
  lastPairs = pairs.length / 2;
  const t1 = performance.now();
  if (drawBox.checked) {
    draw(pairs);
  }
  const t2 = performance.now();
  frame += 1;
  if (firstFrameMs === null) firstFrameMs = t2;
  recent.push({ compute: t1 - t0, draw: t2 - t1, stamp });
  if (recent.length > 240) recent.splice(0, 120);
  if (frame > 1) {
    // The first frame pays for compilation; the averages leave it out.
    totals.compute += t1 - t0;
    totals.draw += t2 - t1;
    totals.frames += 1;
    totals.firstStamp ??= stamp;
    totals.lastStamp = stamp;
  }
  if (frame % 10 === 0 || fixedFrames !== null) showStats();
  if (fixedFrames !== null && frame >= fixedFrames) {
    const span = totals.lastStamp - totals.firstStamp;
    window.__demoResult = {
      n,
      seed,
      frames: frame,
      mode,
      update,
      variant: sm.variant,
      backend: sm.backend,
      config: index.config,
      pairs: lastPairs,
      computeMs: totals.compute / totals.frames,
      drawMs: totals.draw / totals.frames,
      frameMs: (totals.compute + totals.draw) / totals.frames,
      fps: span > 0 ? ((totals.frames - 1) * 1000) / span : null,
      firstFrameMs,
    };
    return;
  }
  requestAnimationFrame(tick);
}

const updateSelect = document.getElementById('update');
updateSelect.value = update;
updateSelect.addEventListener('change', () => {
  update = updateSelect.value;
  recent = [];
});
slider.addEventListener('input', () => rebuild(Math.round(10 ** Number(slider.value))));
for (const radio of document.querySelectorAll('input[name=mode]')) {
  radio.checked = radio.value === mode;
  radio.addEventListener('change', () => {
    mode = radio.value;
    recent = [];
  });
}

if (params.has('bench')) {
  const { bench } = await import('./bench.js');
  window.__bench = bench;
}
rebuild(n);
requestAnimationFrame(tick);
