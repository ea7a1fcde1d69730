// slicemask-wasm: the ES module loader. It picks the simd128 build when the engine
// validates a probe module that uses a simd128 instruction, the baseline build otherwise,
// and returns the classes of that build with small factories taking option objects.

// The smallest module with a v128 result: (func (result v128) i32.const 0 i8x16.splat).
const SIMD128_PROBE = new Uint8Array([
  0x00, 0x61, 0x73, 0x6d, 0x01, 0x00, 0x00, 0x00, // magic, version 1
  0x01, 0x05, 0x01, 0x60, 0x00, 0x01, 0x7b, // types: () -> v128
  0x03, 0x02, 0x01, 0x00, // one function of type 0
  0x0a, 0x08, 0x01, 0x06, 0x00, 0x41, 0x00, 0xfd, 0x0f, 0x0b, // body: i32.const 0; i8x16.splat
]);

/** Whether this engine runs WebAssembly simd128. */
export function simd128Supported() {
  return typeof WebAssembly === 'object' && WebAssembly.validate(SIMD128_PROBE);
}

const VARIANTS = ['simd128', 'baseline'];
const loaded = new Map();

async function wasmSource(variant) {
  const url = new URL(`./dist/${variant}/slicemask_bg.wasm`, import.meta.url);
  if (url.protocol === 'file:') {
    // Node: fetch() does not read files, so hand the bytes over.
    const { readFile } = await import('node:fs/promises');
    return readFile(url);
  }
  return url;
}

async function glueOf(variant) {
  // Literal specifiers, so bundlers see both builds.
  return variant === 'simd128'
    ? import('./dist/simd128/slicemask.js')
    : import('./dist/baseline/slicemask.js');
}

function perAxis(value, dims, what) {
  if (typeof value === 'number') return new Uint32Array(dims).fill(value);
  if (value == null || typeof value.length !== 'number') {
    throw new TypeError(`${what}: a number or one number per axis`);
  }
  return Uint32Array.from(value);
}

function api(glue, variant) {
  const { Index, BroadPhase } = glue;
  return Object.freeze({
    variant,
    backend: glue.backend(),
    Index,
    BroadPhase,
    createIndex({ dims, domain, slices, summaries = false, curveIds = false, idOrder = 'hilbert', layout = 'slices' }) {
      if (layout !== 'slices' && layout !== 'prefix-suffix') {
        throw new TypeError(`layout: "slices" or "prefix-suffix", got ${JSON.stringify(layout)}`);
      }
      if (idOrder !== 'hilbert' && idOrder !== 'morton' && idOrder !== 'sweep') {
        throw new TypeError(`idOrder: "hilbert", "morton" or "sweep", got ${JSON.stringify(idOrder)}`);
      }
      return new Index(
        dims,
        Float32Array.from(domain),
        perAxis(slices, dims, 'slices'),
        Boolean(summaries),
        Boolean(curveIds),
        layout === 'prefix-suffix',
        idOrder,
      );
    },
    autoIndex(dims, boxes, workload = 'boxes') {
      return Index.auto(dims, boxes, workload);
    },
    createBroadPhase({ dims, domain, slices, boxes }) {
      return new BroadPhase(dims, Float32Array.from(domain), perAxis(slices, dims, 'slices'), boxes);
    },
    autoBroadPhase(dims, boxes) {
      return BroadPhase.auto(dims, boxes);
    },
  });
}

/**
 * Loads one build and returns its API. `options.variant` forces `'simd128'` or
 * `'baseline'`; `options.wasm` gives the module's bytes, URL or Response instead of the
 * file beside this loader.
 */
export async function load(options = {}) {
  const variant = options.variant ?? (simd128Supported() ? 'simd128' : 'baseline');
  if (!VARIANTS.includes(variant)) {
    throw new TypeError(`variant: "simd128" or "baseline", got ${JSON.stringify(variant)}`);
  }
  if (variant === 'simd128' && !simd128Supported()) {
    throw new Error('variant "simd128": this engine does not run WebAssembly simd128');
  }
  if (!loaded.has(variant)) {
    const pending = (async () => {
      const glue = await glueOf(variant);
      await glue.default({ module_or_path: options.wasm ?? (await wasmSource(variant)) });
      return api(glue, variant);
    })();
    loaded.set(variant, pending);
    pending.catch(() => loaded.delete(variant));
  }
  return loaded.get(variant);
}

export default load;
