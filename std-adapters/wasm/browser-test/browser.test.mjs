// The demo page in Debian's Chromium (headless, driven by playwright-core, nothing
// downloaded): a fixed-seed scene whose pair count must equal the brute force replayed
// here, the frame time and fps at 10^4 boxes, Binary Masks against the JS brute force,
// simd128 against baseline, and a screenshot for the README. Prints every figure.
//
// Environment: SLICEMASK_WASM_PKG = the package folder the page loads as /npm/ (default
// ../npm, which build.sh fills), CHROMIUM (default /usr/bin/chromium), STRICT_TARGETS=1
// to fail when a speed target is missed (off by default: CI machines are shared).
import { after, before, test } from 'node:test';
import assert from 'node:assert/strict';
import { createServer } from 'node:http';
import { mkdtemp, readFile, rm, stat } from 'node:fs/promises';
import { tmpdir } from 'node:os';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { advance, brutePairs, makeScene, writeBoxes } from '../demo/scene.js';

const HERE = fileURLToPath(new URL('.', import.meta.url));
const CRATE = resolve(HERE, '..');
const ROOT = resolve(CRATE, '../..');
const PKG = resolve(process.env.SLICEMASK_WASM_PKG ?? join(CRATE, 'npm'));
const SCREENSHOT = join(ROOT, 'docs', 'wasm-demo.png');
const STRICT = process.env.STRICT_TARGETS === '1';

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.wasm': 'application/wasm',
  '.json': 'application/json',
  '.png': 'image/png',
};

/** Serves /demo/ from the crate and /npm/ from the package folder, on 127.0.0.1 only. */
function serve() {
  const server = createServer(async (req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://127.0.0.1').pathname);
    const [base, rest] = path.startsWith('/npm/')
      ? [PKG, path.slice('/npm/'.length)]
      : [CRATE, path.slice(1)];
    let file = normalize(join(base, rest));
    if (file !== base && !file.startsWith(base + sep)) {
      res.writeHead(403).end();
      return;
    }
    try {
      if ((await stat(file)).isDirectory()) file = join(file, 'index.html');
      const body = await readFile(file);
      res.writeHead(200, { 'content-type': TYPES[extname(file)] ?? 'application/octet-stream', 'cache-control': 'no-store' });
      res.end(body);
    } catch {
      res.writeHead(404).end();
    }
  });
  return new Promise((ok) => server.listen(0, '127.0.0.1', () => ok(server)));
}

let server;
let context;
let origin;
let profile;
const figures = {};

function figure(name, value, unit = '') {
  figures[name] = value;
  const shown = typeof value === 'number' ? (Number.isInteger(value) ? value : value.toFixed(2)) : value;
  console.log(`FIGURE ${name}: ${shown}${unit}`);
}

function target(name, met, text) {
  console.log(`TARGET ${name}: ${met ? 'met' : 'MISSED'} (${text})`);
  if (STRICT) assert.ok(met, `${name}: ${text}`);
}

before(async () => {
  server = await serve();
  origin = `http://127.0.0.1:${server.address().port}`;
  profile = await mkdtemp(join(tmpdir(), 'slicemask-chromium-'));
  context = await chromium.launchPersistentContext(profile, {
    executablePath: process.env.CHROMIUM ?? '/usr/bin/chromium',
    headless: true,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
    ],
    viewport: { width: 780, height: 860 },
  });
  console.log(`chromium ${context.browser()?.version() ?? '(persistent context)'} serving ${origin}, package ${PKG}`);
});

after(async () => {
  await context?.close();
  server?.close();
  if (profile) await rm(profile, { recursive: true, force: true });
  console.log(`FIGURES ${JSON.stringify(figures)}`);
});

/** Opens the page with `query`, waits for its fixed-frame run, returns its result. */
async function runPage(query, timeout = 120000) {
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  page.on('console', (m) => {
    if (m.type() === 'error') errors.push(m.text());
  });
  await page.goto(`${origin}/demo/?${query}`);
  await page.waitForFunction(() => window.__demoResult !== undefined || window.__bench !== undefined, null, { timeout });
  assert.deepEqual(errors, [], 'no errors on the page');
  return page;
}

function replayPairs(seed, n, frames) {
  const scene = makeScene(seed, n);
  writeBoxes(scene);
  for (let f = 0; f < frames; f++) advance(scene);
  return brutePairs(scene.boxes).length / 2;
}

for (const variant of ['simd128', 'baseline']) {
  test(`${variant}: the page's pair count on a fixed-seed scene equals the brute force`, async () => {
    const [seed, n, frames] = [7, 3000, 40];
    const page = await runPage(`seed=${seed}&n=${n}&frames=${frames}&variant=${variant}`);
    const result = await page.evaluate(() => window.__demoResult);
    await page.close();
    assert.equal(result.variant, variant);
    assert.equal(result.backend, variant === 'simd128' ? 'simd128' : 'scalar');
    assert.equal(result.frames, frames);
    const want = replayPairs(seed, n, frames);
    assert.ok(want > 100, `the scene has pairs (${want})`);
    assert.equal(result.pairs, want);
    figure(`fixed scene pairs (${variant}, n=${n}, frame ${frames})`, result.pairs);
  });
}

test('10^4 moving boxes: frame time, fps and first frame; screenshot', async () => {
  const [seed, n, frames] = [1, 10000, 240];
  const page = await runPage(`seed=${seed}&n=${n}&frames=${frames}`);
  const result = await page.evaluate(() => window.__demoResult);
  const canvas = await page.evaluate(() => {
    // The canvas shows boxes of both colours: plain ones and highlighted pairs.
    const c = document.getElementById('view');
    const data = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
    let red = 0;
    let blue = 0;
    for (let i = 0; i < data.length; i += 4) {
      if (data[i] === 0xd8 && data[i + 1] === 0x43) red++;
      if (data[i] === 0x8a && data[i + 1] === 0xa6) blue++;
    }
    return { red, blue };
  });
  await page.screenshot({ path: SCREENSHOT, fullPage: true });
  await page.close();
  assert.equal(result.pairs, replayPairs(seed, n, frames));
  assert.ok(canvas.red > 1000 && canvas.blue > 1000, `highlights drawn: ${JSON.stringify(canvas)}`);
  figure('n', n);
  figure('config', result.config);
  figure('pairs at the last frame', result.pairs);
  figure(`${result.update}+pairs ms per frame (simd128)`, result.computeMs, ' ms');
  figure('draw ms per frame', result.drawMs, ' ms');
  figure('frame ms (move + pairs + draw)', result.frameMs, ' ms');
  figure('fps (requestAnimationFrame)', result.fps);
  figure('first frame after navigation', result.firstFrameMs, ' ms');
  target('10^4 boxes <= 16 ms per frame incl. drawing', result.frameMs <= 16, `${result.frameMs.toFixed(2)} ms`);
  target('first frame <= 200 ms', result.firstFrameMs <= 200, `${result.firstFrameMs.toFixed(0)} ms`);
  console.log(`screenshot: ${SCREENSHOT}`);
});

test('10^4 boxes: BM against the JS brute force, simd128 against baseline', async () => {
  const page = await runPage('bench=1&n=100&frames=1');
  const r = await page.evaluate(() => window.__bench({ n: 10000, queries: 10000 }));
  await page.close();
  for (const build of Object.values(r.builds)) {
    assert.equal(build.pairs, r.pairs, `${build.backend}: BM pairs equal the brute force's`);
  }
  assert.equal(r.builds.simd128.hits, r.builds.baseline.hits, 'both builds answer the box queries alike');
  figure('bench pairs (n=10^4)', r.pairs);
  figure('JS brute-force pairs ms', r.bruteMs, ' ms');
  for (const [variant, b] of Object.entries(r.builds)) {
    figure(`BM pairs ms (${variant})`, b.pairsMs, ' ms');
    figure(`BM move all + pairs ms (${variant})`, b.movePairsMs, ' ms');
    figure(`BM rebuild + pairs ms (${variant})`, b.rebuildPairsMs, ' ms');
    figure(`BM 10^4 box queries ms (${variant})`, b.boxQueriesMs, ' ms');
  }
  figure('pairs config', r.builds.simd128.config);
  figure('box query config', r.builds.simd128.queryConfig);
  figure('BM / brute force, pairs (x faster)', r.bmOverBrute, 'x');
  figure('simd128 / baseline, pairs (x faster)', r.simdOverBaseline.pairs, 'x');
  figure('simd128 / baseline, box queries (x faster)', r.simdOverBaseline.boxQueries, 'x');
  target('BM >= 10x JS brute force at 10^4', r.bmOverBrute >= 10, `${r.bmOverBrute.toFixed(1)}x`);
  target('simd128 faster than baseline on pairs', r.simdOverBaseline.pairs > 1, `${r.simdOverBaseline.pairs.toFixed(2)}x`);
  target('simd128 faster than baseline on box queries', r.simdOverBaseline.boxQueries > 1, `${r.simdOverBaseline.boxQueries.toFixed(2)}x`);
});
