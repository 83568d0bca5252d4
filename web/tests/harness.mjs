// Shared by the browser tests and the bench: a static server for web/dist on 127.0.0.1 and a
// headless Debian Chromium driven by playwright-core (never a downloaded browser).
import { before, after } from 'node:test';
import { createServer } from 'node:http';
import { readFile, mkdir } from 'node:fs/promises';
import { existsSync } from 'node:fs';
import { extname, join, normalize, resolve, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { mkdtempSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { chromium } from 'playwright-core';

const here = dirname(fileURLToPath(import.meta.url));
export const ROOT = resolve(here, '..', '..');
export const DIST = resolve(here, '..', 'dist');
export const SHOTS = resolve(ROOT, 'target', 'web-tests');

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.wasm': 'application/wasm',
  '.json': 'application/json',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
};

/** Serves `dir` on 127.0.0.1 at a free port. */
export async function serve(dir = DIST) {
  if (!existsSync(join(dir, 'index.html'))) {
    throw new Error(`${dir}/index.html is missing: run scripts/build-web.sh first`);
  }
  const server = createServer(async (req, res) => {
    const path = decodeURIComponent(new URL(req.url, 'http://x').pathname);
    const file = normalize(join(dir, path.endsWith('/') ? path + 'index.html' : path));
    if (!file.startsWith(dir)) {
      res.writeHead(403).end();
      return;
    }
    try {
      const body = await readFile(file);
      // Cross-origin isolated, as `softstep serve` serves it: performance.now() then resolves
      // microseconds instead of Chromium's coarsened 0.1 ms, which the benchmark needs.
      res.writeHead(200, {
        'content-type': TYPES[extname(file)] ?? 'application/octet-stream',
        'cross-origin-opener-policy': 'same-origin',
        'cross-origin-embedder-policy': 'require-corp',
      });
      res.end(body);
    } catch {
      res.writeHead(404).end('not found');
    }
  });
  await new Promise((ok) => server.listen(0, '127.0.0.1', ok));
  const { port } = server.address();
  return { url: `http://127.0.0.1:${port}/`, close: () => new Promise((ok) => server.close(ok)) };
}

export const CHROMIUM = process.env.CHROMIUM || '/usr/bin/chromium';

/** Headless Debian Chromium with a fresh profile and no background networking; `options` are
 *  playwright's context options (a phone: `{ hasTouch: true, isMobile: true, viewport }`). */
export async function launch(options = {}) {
  const profile = mkdtempSync(join(tmpdir(), 'softstep-chromium-'));
  return chromium.launchPersistentContext(profile, {
    executablePath: CHROMIUM,
    headless: true,
    viewport: { width: 1280, height: 800 },
    ...options,
    args: [
      '--headless',
      '--no-sandbox',
      '--disable-gpu',
      '--disable-quic',
      '--no-first-run',
      '--disable-background-networking',
      '--disable-component-update',
      '--disable-sync',
      '--use-angle=swiftshader',
      '--enable-unsafe-swiftshader',
    ],
  });
}

/** Opens the page (with an optional query) and waits for the sandbox to be running. */
export async function open(context, url, query = '') {
  const page = await context.newPage();
  const errors = [];
  page.on('pageerror', (e) => errors.push(String(e)));
  await page.goto(url + (query ? `?${query}` : ''));
  await page.waitForFunction(() => window.softstep?.ready === true, null, { timeout: 20000 });
  page.softstepErrors = errors;
  return page;
}

export async function screenshot(page, name) {
  await mkdir(SHOTS, { recursive: true });
  const path = join(SHOTS, `${name}.png`);
  await page.screenshot({ path });
  return path;
}

/** The served page and the browser of one test file ([`useBrowser`]); live bindings. */
export let server;
export let context;

/** Serves web/dist and launches Chromium before the file's tests, and closes both after. */
export function useBrowser() {
  before(async () => {
    server = await serve();
    context = await launch();
  });
  after(async () => {
    await context?.close();
    await server?.close();
  });
}

/** Screen position (page pixels) of particle i of the main sim. */
export async function particleOnScreen(page, i) {
  return page.evaluate((i) => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const p = app.view.project(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
    const r = app.view.canvas.getBoundingClientRect();
    return { x: r.left + p.x, y: r.top + p.y };
  }, i);
}

/** How many pixels of the WebGL canvas `test(r, g, b)` holds for (a plain function: it runs in
 *  the page). */
export async function countPixels(page, test) {
  return page.evaluate((source) => {
    const keep = (0, eval)(source);
    const src = document.getElementById('view');
    const c = document.createElement('canvas');
    [c.width, c.height] = [src.width, src.height];
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const d = ctx.getImageData(0, 0, c.width, c.height).data;
    let n = 0;
    for (let i = 0; i < d.length; i += 4) if (keep(d[i], d[i + 1], d[i + 2])) n++;
    return n;
  }, test.toString());
}

/**
 * Counts pixels of the WebGL canvas, or of one rectangle of it (device pixels, as the canvas
 * holds them; a viewport of compare mode: `cells(page)`): those that differ from the background
 * (`drawn`), near-white ones (`bright`), strongly red and blue ones (`red`, `blue`: the strain
 * colours at full strain), red-dominated ones (`reddish`: a strained shaded surface), and the
 * number of grey levels among the lit ones (`levels`: shading gives many, flat colour few).
 */
export async function canvasPixels(page, rect = null) {
  return page.evaluate((rect) => {
    const src = document.getElementById('view');
    const c = document.createElement('canvas');
    [c.width, c.height] = [src.width, src.height];
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const r = rect ?? { x: 0, y: 0, w: c.width, h: c.height };
    const d = ctx.getImageData(r.x, r.y, r.w, r.h).data;
    let [drawn, bright, red, blue, reddish] = [0, 0, 0, 0, 0];
    const levels = new Set();
    for (let i = 0; i < d.length; i += 4) {
      const diff = Math.abs(d[i] - 0x14) + Math.abs(d[i + 1] - 0x16) + Math.abs(d[i + 2] - 0x1a);
      if (diff > 24) drawn++;
      if (d[i] > 200 && d[i + 1] > 200 && d[i + 2] > 200) bright++;
      if (d[i] > 200 && d[i + 1] < 110 && d[i + 2] < 110) red++;
      if (d[i + 2] > 200 && d[i] < 110 && d[i + 1] < 160) blue++;
      if (d[i] > 110 && d[i] > d[i + 1] + 40 && d[i] > d[i + 2] + 40) reddish++;
      if (d[i] > 70 && Math.abs(d[i] - d[i + 2]) < 30) levels.add(d[i]);
    }
    return { drawn, bright, red, blue, reddish, levels: levels.size, total: d.length / 4 };
  }, rect);
}

/** Compare mode's viewports in device pixels of the canvas (what `canvasPixels` reads). */
export async function cells(page) {
  return page.evaluate(() => {
    const view = window.softstep.app.view;
    const scale = view.canvas.width / view.canvas.getBoundingClientRect().width;
    return view.cells().map((c) => ({
      x: Math.round(c.x * scale),
      y: Math.round(c.y * scale),
      w: Math.floor(c.w * scale),
      h: Math.floor(c.h * scale),
    }));
  });
}
