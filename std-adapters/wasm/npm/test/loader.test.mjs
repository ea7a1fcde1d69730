// The loader: the probe decides the default build, each build can be forced, and each
// build runs the kernel it was compiled for.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import defaultLoad, { load, simd128Supported } from 'slicemask-wasm';

test('node 20 runs simd128, so the probe validates and load() picks the simd128 build', async () => {
  assert.equal(simd128Supported(), true);
  const sm = await load();
  assert.equal(sm.variant, 'simd128');
  assert.equal(defaultLoad, load);
});

test('each build can be forced and runs its own kernel', async () => {
  const simd = await load({ variant: 'simd128' });
  const base = await load({ variant: 'baseline' });
  assert.equal(simd.backend, 'simd128');
  assert.equal(base.backend, 'scalar');
  // Two separate module instances: their classes differ.
  assert.notEqual(simd.Index, base.Index);
  // Loading again returns the same instance.
  assert.equal(await load({ variant: 'baseline' }), base);
});

test('an unknown variant is refused', async () => {
  await assert.rejects(load({ variant: 'avx2' }), /variant: "simd128" or "baseline", got "avx2"/);
});

test('the package ships a .d.ts beside the loader', async () => {
  const { readFile } = await import('node:fs/promises');
  const url = new URL(import.meta.resolve('slicemask-wasm'));
  const types = await readFile(new URL('./index.d.ts', url), 'utf8');
  assert.match(types, /export declare function load\(options\?: LoadOptions\): Promise<SliceMask>;/);
  assert.match(types, /insert\(boxes: Float32Array\): Uint32Array;/);
});
