// Seeded scenes and the brute-force answers the tests compare the package with. Nothing
// here uses the package: every expected answer is computed from the boxes alone.

/** xorshift32 in [0, 1); the same seed gives the same sequence. */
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

/** `n` boxes of edge up to `size` with lower corners in [-spill, 1 + spill) on every axis. */
export function randomBoxes(random, n, dims, size, spill = 0.05) {
  const out = new Float32Array(n * 2 * dims);
  for (let i = 0; i < n; i++) {
    for (let a = 0; a < dims; a++) {
      const lo = -spill + random() * (1 + 2 * spill);
      out[i * 2 * dims + a] = lo;
      out[i * 2 * dims + dims + a] = lo + random() * size;
    }
  }
  return out;
}

/** Box `i` of a flat array, as its own Float32Array. */
export function boxAt(flat, i, dims) {
  return flat.slice(i * 2 * dims, (i + 1) * 2 * dims);
}

/** Closed boxes overlap: on every axis a.lo <= b.hi and b.lo <= a.hi. */
export function overlaps(a, b, dims) {
  for (let k = 0; k < dims; k++) {
    if (a[k] > b[dims + k] || b[k] > a[dims + k]) return false;
  }
  return true;
}

/** The grid's boundary rule: floor((x - lo)·M / (hi - lo)), in doubles, clamped to 0..M-1. */
export function sliceOf(domain, slices, axis, x) {
  const dims = slices.length;
  const lo = domain[axis];
  const hi = domain[dims + axis];
  const m = slices[axis];
  const t = ((x - lo) * m) / (hi - lo);
  if (!(t > 0)) return 0;
  return Math.min(Math.floor(t), m - 1);
}

/** The slices a box covers: { lo: [...], hi: [...] }. */
export function cover(domain, slices, box) {
  const dims = slices.length;
  const lo = [];
  const hi = [];
  for (let a = 0; a < dims; a++) {
    lo.push(sliceOf(domain, slices, a, box[a]));
    hi.push(sliceOf(domain, slices, a, box[dims + a]));
  }
  return { lo, hi };
}

function rangesMeet(p, q) {
  return p.lo.every((_, a) => p.lo[a] <= q.hi[a] && q.lo[a] <= p.hi[a]);
}

/** The live objects: a Map from id to box, with brute-force answers. */
export class Model {
  constructor(dims) {
    this.dims = dims;
    this.boxes = new Map();
  }

  /** The ids inserts get: the lowest free ones, in order. */
  insert(flat) {
    const n = flat.length / (2 * this.dims);
    const ids = [];
    let next = 0;
    for (let i = 0; i < n; i++) {
      while (this.boxes.has(next)) next++;
      this.boxes.set(next, boxAt(flat, i, this.dims));
      ids.push(next);
    }
    return ids;
  }

  move(ids, flat) {
    ids.forEach((id, i) => this.boxes.set(id, boxAt(flat, i, this.dims)));
  }

  remove(ids) {
    for (const id of ids) this.boxes.delete(id);
  }

  ids() {
    return [...this.boxes.keys()].sort((a, b) => a - b);
  }

  /** Ids whose boxes overlap `query`, ascending. */
  queryBox(query) {
    return this.ids().filter((id) => overlaps(this.boxes.get(id), query, this.dims));
  }

  /** Ids whose slice ranges meet the query's on every axis, ascending. */
  candidatesOfBox(domain, slices, query) {
    const q = cover(domain, slices, query);
    return this.ids().filter((id) => rangesMeet(cover(domain, slices, this.boxes.get(id)), q));
  }

  /** Ids whose slice ranges contain `cell`, ascending. */
  queryCell(domain, slices, cell) {
    const c = { lo: [...cell], hi: [...cell] };
    return this.ids().filter((id) => rangesMeet(cover(domain, slices, this.boxes.get(id)), c));
  }

  /** Overlapping pairs [a, b], a < b, sorted; `candidates` compares slice ranges instead. */
  pairs(domain, slices, candidates = false) {
    const ids = this.ids();
    const covers = candidates ? ids.map((id) => cover(domain, slices, this.boxes.get(id))) : null;
    const out = [];
    for (let i = 0; i < ids.length; i++) {
      for (let j = i + 1; j < ids.length; j++) {
        const meet = candidates
          ? rangesMeet(covers[i], covers[j])
          : overlaps(this.boxes.get(ids[i]), this.boxes.get(ids[j]), this.dims);
        if (meet) out.push([ids[i], ids[j]]);
      }
    }
    return out;
  }
}

/** Flat pairs [a0, b0, ...] as sorted [a, b] arrays. */
export function pairList(flat) {
  const out = [];
  for (let i = 0; i < flat.length; i += 2) out.push([flat[i], flat[i + 1]]);
  return out.sort((p, q) => p[0] - q[0] || p[1] - q[1]);
}

/** A typed array's values sorted ascending, as a plain array. */
export function sorted(values) {
  return [...values].sort((a, b) => a - b);
}

/** `pairs` minus `other`, both lists of [a, b]. */
export function pairDifference(pairs, other) {
  const seen = new Set(other.map(([a, b]) => `${a},${b}`));
  return pairs.filter(([a, b]) => !seen.has(`${a},${b}`));
}

export const VARIANTS = ['baseline', 'simd128'];
