// The demo's moving scene, deterministic from a seed: the page and the browser test both
// import it, so the test can replay the page's frames and count pairs by brute force.

/** xorshift32 in [0, 1). */
export function rng(seed) {
  let s = seed >>> 0 || 0x9e3779b9;
  return () => {
    s ^= s << 13;
    s >>>= 0;
    s ^= s >>> 17;
    s ^= s << 5;
    s >>>= 0;
    return s / 4294967296;
  };
}

/**
 * `n` boxes in the unit square, sized so that the number of overlapping pairs per box
 * stays about the same at every `n`, each with a velocity.
 */
export function makeScene(seed, n) {
  const random = rng(seed);
  const scale = 0.6 / Math.sqrt(Math.max(n, 1));
  const x = new Float64Array(n);
  const y = new Float64Array(n);
  const vx = new Float64Array(n);
  const vy = new Float64Array(n);
  const hw = new Float64Array(n);
  const hh = new Float64Array(n);
  for (let i = 0; i < n; i++) {
    hw[i] = scale * (0.3 + random());
    hh[i] = scale * (0.3 + random());
    x[i] = hw[i] + random() * (1 - 2 * hw[i]);
    y[i] = hh[i] + random() * (1 - 2 * hh[i]);
    const angle = random() * 2 * Math.PI;
    const speed = 0.0005 + random() * 0.002;
    vx[i] = speed * Math.cos(angle);
    vy[i] = speed * Math.sin(angle);
  }
  return { n, x, y, vx, vy, hw, hh, boxes: new Float32Array(4 * n) };
}

/** One frame: every box moves by its velocity and bounces off the square's walls. */
export function advance(scene) {
  const { n, x, y, vx, vy, hw, hh } = scene;
  for (let i = 0; i < n; i++) {
    x[i] += vx[i];
    y[i] += vy[i];
    if (x[i] - hw[i] < 0 || x[i] + hw[i] > 1) {
      vx[i] = -vx[i];
      x[i] = Math.min(Math.max(x[i], hw[i]), 1 - hw[i]);
    }
    if (y[i] - hh[i] < 0 || y[i] + hh[i] > 1) {
      vy[i] = -vy[i];
      y[i] = Math.min(Math.max(y[i], hh[i]), 1 - hh[i]);
    }
  }
  writeBoxes(scene);
}

/** The boxes as the package takes them: [x0, y0, x1, y1] per box, in f32. */
export function writeBoxes(scene) {
  const { n, x, y, hw, hh, boxes } = scene;
  for (let i = 0; i < n; i++) {
    boxes[4 * i] = x[i] - hw[i];
    boxes[4 * i + 1] = y[i] - hh[i];
    boxes[4 * i + 2] = x[i] + hw[i];
    boxes[4 * i + 3] = y[i] + hh[i];
  }
  return boxes;
}

/** Every overlapping pair of closed boxes, flat [a0, b0, ...], by testing all of them. */
export function brutePairs(boxes) {
  const n = boxes.length / 4;
  const out = [];
  for (let a = 0; a < n; a++) {
    const ax0 = boxes[4 * a];
    const ay0 = boxes[4 * a + 1];
    const ax1 = boxes[4 * a + 2];
    const ay1 = boxes[4 * a + 3];
    for (let b = a + 1; b < n; b++) {
      if (
        boxes[4 * b] <= ax1 &&
        ax0 <= boxes[4 * b + 2] &&
        boxes[4 * b + 1] <= ay1 &&
        ay0 <= boxes[4 * b + 3]
      ) {
        out.push(a, b);
      }
    }
  }
  return out;
}
