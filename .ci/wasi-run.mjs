// Runs a wasm32-wasip1 binary (a cargo test binary) under node's WASI and exits with its
// exit code. Used as CARGO_TARGET_WASM32_WASIP1_RUNNER: `node .ci/wasi-run.mjs FILE ARGS...`.
import { readFile } from 'node:fs/promises';
import { argv, env, exit } from 'node:process';
import { WASI } from 'node:wasi';

const [file, ...args] = argv.slice(2);
if (!file) {
  console.error('usage: node wasi-run.mjs FILE.wasm [ARGS...]');
  exit(2);
}

const wasi = new WASI({
  version: 'preview1',
  args: [file, ...args],
  env,
  // The whole file system at its own paths, so absolute paths work as on the host.
  preopens: { '/': '/' },
  returnOnExit: true,
});

const module = await WebAssembly.compile(await readFile(file));
const instance = await WebAssembly.instantiate(module, wasi.getImportObject());
// A trap (e.g. a panic, which aborts on wasm) throws here, and node exits with 1.
exit(wasi.start(instance));
