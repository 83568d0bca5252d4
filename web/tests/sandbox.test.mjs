// The sandbox's browser tests: headless Debian Chromium (playwright-core) against web/dist served
// on 127.0.0.1. Each test saves a screenshot under target/web-tests/. Run by scripts/test-web.sh.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { existsSync } from 'node:fs';
import { join } from 'node:path';
import { canvasPixels, open, screenshot, particleOnScreen, ROOT, server, context, useBrowser } from './harness.mjs';

useBrowser();

/** Two particles far apart on screen, so a click picks exactly the one meant. */
async function farApartPair(page) {
  return page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const n = x.length / 3;
    const s = [];
    for (let i = 0; i < n; i++) s.push(app.view.project(x[3 * i], x[3 * i + 1], x[3 * i + 2]));
    const clear = (i) => s.every((q, j) => j === i || Math.hypot(q.x - s[i].x, q.y - s[i].y) > 30);
    let best = null;
    for (let a = 0; a < n; a++)
      for (let b = a + 1; b < n; b++) {
        if (!clear(a) || !clear(b)) continue;
        const d = Math.hypot(s[a].x - s[b].x, s[a].y - s[b].y);
        if (!best || d > best.d) best = { a, b, d };
      }
    return best;
  });
}

const simTime = (page) => page.evaluate(() => window.softstep.app.sim.time());

/** An OBJ icosphere (one subdivision: 42 vertices, 80 triangles) of radius r metres at `center`,
 *  a little squashed so it is not symmetric: a stand-in for a small scanned mesh. */
function icosphere(r, center) {
  const t = (1 + Math.sqrt(5)) / 2;
  const v = [[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]];
  let f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]];
  const mid = new Map();
  const half = (a, b) => {
    const key = a < b ? `${a},${b}` : `${b},${a}`;
    if (!mid.has(key)) {
      v.push(v[a].map((c, k) => (c + v[b][k]) / 2));
      mid.set(key, v.length - 1);
    }
    return mid.get(key);
  };
  f = f.flatMap(([a, b, c]) => {
    const [ab, bc, ca] = [half(a, b), half(b, c), half(c, a)];
    return [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]];
  });
  const lines = v.map((p) => {
    const n = Math.hypot(...p);
    const q = p.map((c, k) => (r * c * (k === 1 ? 0.8 : 1)) / n + center[k]);
    return `v ${q.map((c) => c.toFixed(6)).join(' ')}`;
  });
  return `# a small test mesh\n${lines.join('\n')}\n${f.map((t) => `f ${t.map((i) => i + 1).join(' ')}`).join('\n')}\n`;
}

test('the page draws the world and the particles on the canvas', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  await page.waitForFunction(() => window.softstep.app.sim.time() > 0.5);
  const px = await canvasPixels(page);
  await screenshot(page, 'canvas-drawn');
  assert.ok(px.drawn > 0.02 * px.total, `only ${px.drawn} of ${px.total} pixels differ from the background`);
  assert.ok(px.bright > 30, `particles and springs should draw bright pixels, got ${px.bright}`);
  assert.deepEqual(page.softstepErrors, []);
  // Any preset by name, sized ones included; an unknown name is an error that lists the presets.
  await page.fill('#preset-name', 'rope-7');
  await page.press('#preset-name', 'Enter');
  await page.waitForFunction(() => window.softstep.app.sim.name === 'rope-7');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.particleCount()), 7);
  assert.ok(page.url().includes('preset=rope-7'), page.url());
  await page.fill('#preset-name', 'jelly-3');
  await page.press('#preset-name', 'Enter');
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error-text'), /jelly-3.*box-good/);
  assert.equal(await page.evaluate(() => window.softstep.app.sim.name), 'rope-7');
  await page.close();
});

test('springs are coloured by strain: red in tension, blue in compression', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  const scene = {
    format: 'softstep-scene/1',
    name: 'strain',
    particles: [
      { position: [-3, 0, 0], pinned: true },
      { position: [0, 0, 0], pinned: true },
      { position: [0, 3, 0], pinned: true },
    ],
    springs: [
      { a: 0, b: 1, stiffness: 1, damping: 0, rest_length: 6 },
      { a: 1, b: 2, stiffness: 1, damping: 0, rest_length: 1.5 },
    ],
    environment: { gravity: [0, 0, 0] },
  };
  await page.setInputFiles('#file', { name: 'strain.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(scene)) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'strain');
  await page.waitForTimeout(300);
  const counts = await canvasPixels(page);
  await screenshot(page, 'strain-colours');
  assert.ok(counts.red > 30, `the stretched spring is red (${counts.red} px)`);
  assert.ok(counts.blue > 30, `the compressed spring is blue (${counts.blue} px)`);
  await page.close();
});

test('the camera orbits, pans and zooms; a drag on empty space selects nothing', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  const camera = () =>
    page.evaluate(() => {
      const { camera, controls } = window.softstep.app.view;
      return { p: camera.position.toArray(), t: controls.target.toArray(), d: camera.position.distanceTo(controls.target) };
    });
  const c0 = await camera();
  await page.mouse.move(60, 700);
  await page.mouse.down();
  await page.mouse.move(260, 650, { steps: 8 });
  await page.mouse.up();
  const c1 = await camera();
  assert.ok(Math.hypot(...c1.p.map((v, k) => v - c0.p[k])) > 1, 'a left drag orbits the camera');
  assert.ok(Math.abs(c1.d - c0.d) < 1e-6 * c0.d, 'orbiting keeps the distance');
  assert.deepEqual(await page.evaluate(() => Array.from(window.softstep.app.sim.selection())), []);
  await page.mouse.move(60, 700);
  await page.mouse.wheel(0, 600);
  await page.waitForTimeout(100);
  const c2 = await camera();
  assert.ok(c2.d > c1.d * 1.05, `the wheel zooms out (${c1.d} → ${c2.d})`);
  await page.mouse.down({ button: 'right' });
  await page.mouse.move(200, 600, { steps: 8 });
  await page.mouse.up({ button: 'right' });
  const c3 = await camera();
  assert.ok(Math.hypot(...c3.t.map((v, k) => v - c2.t[k])) > 0.1, 'a right drag pans the target');
  await screenshot(page, 'camera');
  await page.close();
});

test('gona-blow under euler shows Kaboom; after switching to RK4 and reset it survives 60 s', async () => {
  const page = await open(context, server.url, 'preset=gona-blow&method=euler');
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 60000 });
  const text = await page.textContent('#kaboom-text');
  await screenshot(page, 'kaboom');
  assert.match(text, /euler/);
  assert.match(text, /h = 0\.01 s/);
  assert.match(text, /J/);
  assert.equal(await page.evaluate(() => window.softstep.app.running), false, 'the simulation pauses');
  await page.click('#kaboom-rk4');
  assert.equal(await page.inputValue('#method'), 'rk4');
  const generation = await page.evaluate(() => window.softstep.app.generation);
  // Reset gives the scene its own settings (web/tests/lesson.test.mjs); with "keep my settings" on
  // it keeps the chosen integrator.
  await page.check('#keep-settings');
  await page.click('#reset');
  const fresh = await page.evaluate(() => ({ g: window.softstep.app.generation, t: window.softstep.app.sim.time(), m: window.softstep.app.sim.method() }));
  assert.equal(fresh.m, 'rk4', 'reset with "keep my settings" keeps the chosen integrator');
  assert.equal(fresh.g, generation + 1, 'reset rebuilt the scene');
  assert.ok(fresh.t < 5, `reset starts the scene again (t = ${fresh.t})`);
  await page.waitForFunction(() => window.softstep.app.sim.time() >= 60, null, { timeout: 90000 });
  await screenshot(page, 'kaboom-rk4-survives');
  assert.equal(await page.isHidden('#kaboom'), true);
  assert.equal(await page.evaluate(() => window.softstep.app.sim.exploded()), false);
  assert.ok(page.url().includes('method=rk4'), page.url());
  await page.close();
});

test('gona-blow under euler: Kaboom, then "Halve the step" restarts from the checkpoint its trial held from, and it holds', async () => {
  const page = await open(context, server.url, 'preset=gona-blow&method=euler');
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 60000 });
  const at = await page.evaluate(() => window.softstep.app.sim.time());
  assert.equal(await page.isHidden('#failure'), true, 'an explosion is not an integrator failure');
  await page.click('#kaboom-halve', { timeout: 60000 });
  const after = await page.evaluate(() => ({
    running: window.softstep.app.running,
    h: window.softstep.app.sim.maxStep(),
    exploded: window.softstep.app.sim.exploded(),
    t: window.softstep.app.sim.time(),
  }));
  assert.deepEqual({ running: after.running, h: after.h, exploded: after.exploded }, { running: true, h: 0.005, exploded: false });
  assert.ok(after.t < at / 2, `it restarts from the checkpoint, the scene's start (${at} → ${after.t}: the page runs on at 10× between the click and this look)`);
  assert.equal(await page.isHidden('#kaboom'), true);
  assert.ok(page.url().includes('maxStep=0.005'), page.url());
  await page.waitForFunction((at) => window.softstep.app.sim.time() > at + 5, at, { timeout: 60000 });
  await screenshot(page, 'kaboom-halved');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.exploded()), false, 'at 0.005 s gona-blow holds');
  assert.equal(await page.isHidden('#kaboom'), true);
  await page.close();
});

test('editing gravity mid-run is booked as edit work, never a false Kaboom', async () => {
  // The reproduction: box-good under rk4, wait 3 s, gravity y to −2 (then x to 0.3). The same scene
  // with g = −2 from the start is stable, so any Kaboom here would be a false verdict.
  const page = await open(context, server.url, 'preset=box-good&method=rk4');
  await page.waitForFunction(() => window.softstep.app.sim.time() >= 3, null, { timeout: 30000 });
  await page.fill('#gy', '-2');
  await page.dispatchEvent('#gy', 'change');
  await page.waitForFunction(() => window.softstep.app.sim.time() >= 8, null, { timeout: 30000 });
  await page.fill('#gx', '0.3');
  await page.dispatchEvent('#gx', 'change');
  await page.waitForFunction(() => window.softstep.app.sim.time() >= 30, null, { timeout: 60000 });
  const after = await page.evaluate(() => ({
    g: Array.from(window.softstep.app.sim.gravity()),
    exploded: window.softstep.app.sim.exploded(),
    editWork: window.softstep.app.sim.editWork(),
  }));
  await screenshot(page, 'edit-gravity');
  assert.deepEqual(after.g, [0.3, -2, 0], 'both edits reached the engine');
  assert.equal(after.exploded, false, 'no false Kaboom after an edit');
  assert.equal(await page.isHidden('#kaboom'), true);
  assert.ok(Math.abs(after.editWork) > 0.1, `the edits' energy is booked apart (${after.editWork} J)`);
  await page.close();
});

test('the engine steps, never the page: steps per frame from the URL and the Step button', async () => {
  const page = await open(context, server.url, 'preset=jello-5&stepsPerFrame=3');
  // Any call of sim.step from the page would throw from here on.
  await page.evaluate(() => {
    window.softstep.engine.Sim.prototype.step = () => {
      throw new Error('the page stepped the engine itself');
    };
  });
  const setting = await page.evaluate(() => ({ n: window.softstep.app.sim.stepsPerFrame(), shown: document.getElementById('stepsPerFrame').value }));
  assert.deepEqual(setting, { n: 3, shown: '3' }, 'the URL sets the engine setting');
  // Frames by hand, with the page's own loop stopped: each is exactly 3 max steps, whatever its length.
  const frames = await page.evaluate(() => {
    const { app } = window.softstep;
    app.halted = true;
    const s = app.sim;
    const before = { steps: s.steps(), t: s.time() };
    let now = performance.now();
    for (let k = 0; k < 10; k++) app.loop.frame((now += k % 2 ? 5 : 40));
    return { steps: s.steps() - before.steps, dt: s.time() - before.t, h: s.maxStep() };
  });
  assert.equal(frames.steps, 30, 'ten frames of three steps');
  assert.ok(Math.abs(frames.dt - 30 * frames.h) < 1e-12, `30 max steps of simulated time: ${frames.dt}`);
  // Reset with "keep my settings" keeps it (applied on load, as the other settings are); without,
  // Reset gives the scene its own settings (web/tests/lesson.test.mjs).
  await page.check('#keep-settings');
  await page.click('#reset');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.stepsPerFrame()), 3);
  // The Step button: one step of the max step (World::step_once), paused.
  const t0 = await simTime(page);
  await page.click('#step');
  const one = await page.evaluate(() => ({ t: window.softstep.app.sim.time(), h: window.softstep.app.sim.maxStep(), running: window.softstep.app.running }));
  assert.equal(one.running, false);
  assert.ok(Math.abs(one.t - t0 - one.h) < 1e-12, `one step of ${one.h} s: ${t0} → ${one.t}`);
  // The control sets the engine's setting and the URL; 0 is the clock's pacing and leaves the URL.
  await page.fill('#stepsPerFrame', '5');
  await page.press('#stepsPerFrame', 'Enter');
  await page.waitForFunction(() => location.search.includes('stepsPerFrame=5'));
  assert.equal(await page.evaluate(() => window.softstep.app.sim.stepsPerFrame()), 5);
  await page.fill('#stepsPerFrame', '0');
  await page.press('#stepsPerFrame', 'Enter');
  await page.waitForFunction(() => !location.search.includes('stepsPerFrame'));
  assert.equal(await page.evaluate(() => window.softstep.app.sim.stepsPerFrame()), 0);
  await screenshot(page, 'steps-per-frame');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('an adaptive method that cannot meet its tolerance shows the failure panel, not Kaboom', async () => {
  const page = await open(context, server.url, 'preset=gona-blow-2&method=dormand-prince');
  await page.waitForFunction(() => window.softstep.app.sim.time() > 1);
  // Tolerances far below what f64 can resolve, through the page's own controls.
  for (const id of ['rtol', 'atol']) {
    await page.fill(`#${id}`, '1e-30');
    await page.press(`#${id}`, 'Enter');
  }
  await page.waitForSelector('#failure:not([hidden])', { timeout: 20000 });
  const shown = await page.evaluate(() => ({
    text: document.getElementById('failure').innerText,
    kaboom: document.getElementById('kaboom').hidden,
    running: window.softstep.app.running,
    failed: window.softstep.app.sim.failed(),
    exploded: window.softstep.app.sim.exploded(),
    loosen: !document.getElementById('failure-loosen').hidden,
    status: document.getElementById('status').textContent,
  }));
  await screenshot(page, 'integrator-failure');
  assert.equal(shown.kaboom, true, 'no Kaboom for a failed integrator');
  assert.deepEqual([shown.running, shown.failed, shown.exploded], [false, true, false]);
  assert.match(shown.text, /dormand-prince cannot meet its tolerance \(rtol 1\.00e-30, atol 1\.00e-30\) even at its smallest step, h = 1\.00e-9 s/);
  assert.match(shown.text, /step-size underflow/, "the engine's own text is shown too");
  assert.doesNotMatch(shown.text, /explo|kaboom/i);
  assert.ok(shown.loosen, 'an adaptive method is offered a looser tolerance');
  // Loosening the tolerance resumes from the last good state.
  const t = await simTime(page);
  await page.click('#failure-loosen');
  const tol = await page.evaluate(() => ({ rtol: window.softstep.app.sim.rtol(), atol: window.softstep.app.sim.atol(), running: window.softstep.app.running }));
  assert.deepEqual(tol, { rtol: 1e-10, atol: 1e-13, running: true });
  assert.equal(await page.isHidden('#failure'), true);
  await page.waitForFunction((t) => window.softstep.app.sim.time() > t + 0.5, t, { timeout: 20000 });
  assert.equal(await page.evaluate(() => window.softstep.app.sim.failed()), false);
  assert.ok(page.url().includes('rtol=1e-10'), page.url());
  await page.close();
});

test('a small OBJ mesh is framed on its own and followed, not lost in the 15 m box', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  assert.equal(await page.evaluate(() => window.softstep.app.view.isFollowing()), false, 'a preset frames its box');
  const obj = icosphere(0.05, [0.02, 0.1, -0.01]);
  await page.setInputFiles('#file', { name: 'pebble.obj', mimeType: 'text/plain', buffer: Buffer.from(obj) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'pebble');
  const extent = () =>
    page.evaluate(() => {
      const { app, engine } = window.softstep;
      const x = engine.positions(app.sim);
      const r = app.view.canvas.getBoundingClientRect();
      let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
      for (let i = 0; i < x.length / 3; i++) {
        const p = app.view.project(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
        [x0, y0, x1, y1] = [Math.min(x0, p.x), Math.min(y0, p.y), Math.max(x1, p.x), Math.max(y1, p.y)];
      }
      return { w: x1 - x0, h: y1 - y0, inside: x0 >= 0 && y0 >= 0 && x1 <= r.width && y1 <= r.height, box: Array.from(app.sim.worldBox()), following: app.view.isFollowing(), t: app.sim.time() };
    });
  await page.waitForTimeout(200);
  const first = await extent();
  await screenshot(page, 'obj-small-framed');
  assert.deepEqual(first.box, [15, 15, 15], 'the mesh keeps its coordinates in the classic box');
  assert.equal(first.following, true);
  assert.ok(Math.max(first.w, first.h) > 150, `the 0.1 m mesh spans ${first.w.toFixed(0)} × ${first.h.toFixed(0)} px`);
  assert.ok(first.inside, 'all of it is on screen');
  const px = await canvasPixels(page);
  assert.ok(px.bright > 200, `the mesh draws bright pixels (${px.bright})`);
  // It falls; the camera goes with it.
  await page.waitForFunction((t) => window.softstep.app.sim.time() > t + 3, first.t, { timeout: 20000 });
  const later = await extent();
  await screenshot(page, 'obj-small-followed');
  assert.ok(later.inside && Math.max(later.w, later.h) > 100, `still framed after falling: ${JSON.stringify(later)}`);
  await page.close();
});

test('dragging a particle moves it with the mouse spring', async () => {
  const page = await open(context, server.url, 'preset=box-good&gravity=0,0,0');
  await page.waitForTimeout(300);
  const pair = await farApartPair(page);
  assert.ok(pair, 'some particle is clear of the others on screen');
  const i = pair.a;
  const before = await page.evaluate((i) => Array.from(window.softstep.engine.positions(window.softstep.app.sim).slice(3 * i, 3 * i + 3)), i);
  const at = await particleOnScreen(page, i);
  await page.mouse.move(at.x, at.y);
  await page.mouse.down();
  for (let k = 1; k <= 20; k++) {
    await page.mouse.move(at.x + 10 * k, at.y - 4 * k);
    await page.waitForTimeout(50);
  }
  await page.waitForTimeout(500);
  const selection = await page.evaluate(() => Array.from(window.softstep.app.sim.selection()));
  const after = await page.evaluate((i) => Array.from(window.softstep.engine.positions(window.softstep.app.sim).slice(3 * i, 3 * i + 3)), i);
  await screenshot(page, 'drag');
  await page.mouse.up();
  assert.deepEqual(selection, [i]);
  const moved = Math.hypot(after[0] - before[0], after[1] - before[1], after[2] - before[2]);
  assert.ok(moved > 0.5, `particle ${i} moved only ${moved} m`);
  const screen = await particleOnScreen(page, i);
  assert.ok(screen.x > at.x + 40, `it followed the cursor to the right (${at.x} → ${screen.x})`);
  await page.close();
});

test('selecting two particles and pressing Enter adds a spring between them', async () => {
  const page = await open(context, server.url, 'preset=box-bad&gravity=0,0,0');
  await page.waitForTimeout(300);
  const before = await page.evaluate(() => window.softstep.app.sim.springCount());
  const pair = await farApartPair(page);
  assert.ok(pair);
  const a = await particleOnScreen(page, pair.a);
  await page.mouse.click(a.x, a.y);
  const b = await particleOnScreen(page, pair.b);
  await page.keyboard.down('Shift');
  await page.mouse.click(b.x, b.y);
  await page.keyboard.up('Shift');
  assert.deepEqual(await page.evaluate(() => Array.from(window.softstep.app.sim.selection())), [pair.a, pair.b]);
  await page.keyboard.press('Enter');
  const after = await page.evaluate(() => window.softstep.app.sim.springCount());
  const ends = await page.evaluate(() => Array.from(window.softstep.app.sim.springEnds()).slice(-2));
  await page.waitForTimeout(200);
  await screenshot(page, 'connect');
  assert.equal(after, before + 1);
  assert.deepEqual(ends, [pair.a, pair.b]);
  await page.close();
});

test('keys push the selection; mass, pin, unpin, single step and save work', async () => {
  const page = await open(context, server.url, 'preset=box-good&gravity=0,0,0&userForce=5');
  await page.waitForTimeout(300);
  const pair = await farApartPair(page);
  const i = pair.a;
  const at = await particleOnScreen(page, i);
  await page.mouse.click(at.x, at.y);
  const x0 = await page.evaluate((i) => window.softstep.engine.positions(window.softstep.app.sim)[3 * i], i);
  await page.keyboard.down('ArrowRight');
  await page.waitForTimeout(600);
  await page.keyboard.up('ArrowRight');
  const x1 = await page.evaluate((i) => window.softstep.engine.positions(window.softstep.app.sim)[3 * i], i);
  assert.ok(x1 > x0 + 0.2, `ArrowRight pushed particle ${i} along +x: ${x0} → ${x1}`);
  await page.fill('#mass', '3');
  await page.click('#setMass');
  assert.equal(await page.evaluate((i) => window.softstep.app.sim.mass(i), i), 3);
  await page.click('#pin');
  assert.equal(await page.evaluate((i) => window.softstep.app.sim.isPinned(i), i), true);
  const p0 = await page.evaluate((i) => Array.from(window.softstep.engine.positions(window.softstep.app.sim).slice(3 * i, 3 * i + 3)), i);
  await page.waitForTimeout(400);
  const p1 = await page.evaluate((i) => Array.from(window.softstep.engine.positions(window.softstep.app.sim).slice(3 * i, 3 * i + 3)), i);
  assert.deepEqual(p1, p0, 'a pinned particle does not move');
  await page.click('#unpin');
  assert.equal(await page.evaluate((i) => window.softstep.app.sim.isPinned(i), i), false);
  await page.click('#run');
  assert.equal(await page.evaluate(() => window.softstep.app.running), false, 'Pause pauses');
  assert.equal(await page.textContent('#run'), 'Run');
  const t0 = await simTime(page);
  await page.waitForTimeout(200);
  assert.equal(await simTime(page), t0, 'paused time stands still');
  await page.click('#step');
  const stepped = await page.evaluate(() => ({ t: window.softstep.app.sim.time(), h: window.softstep.app.sim.maxStep(), running: window.softstep.app.running }));
  assert.equal(stepped.running, false, 'single step pauses');
  assert.ok(Math.abs(stepped.t - t0 - stepped.h) < 1e-9, `one step of ${stepped.h} s: ${t0} → ${stepped.t}`);
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#save')]);
  const chunks = [];
  for await (const c of await download.createReadStream()) chunks.push(c);
  const saved = JSON.parse(Buffer.concat(chunks).toString('utf8'));
  await screenshot(page, 'keys-pin-save');
  assert.equal(download.suggestedFilename(), 'box-good.json');
  assert.equal(saved.format, 'softstep-scene/1');
  assert.equal(saved.particles.length, 8);
  assert.equal(saved.particles[i].mass, 3);
  await page.close();
});

test('compare mode runs three integrators with three energy curves', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  await page.selectOption('#cmp0', 'euler');
  await page.selectOption('#cmp1', 'midpoint');
  await page.selectOption('#cmp2', 'rk4');
  await page.check('#compare');
  await page.waitForFunction(() => window.softstep.app.plots.energy.series.every((s) => s.values.length > 60));
  const info = await page.evaluate(() => {
    const { app } = window.softstep;
    return {
      methods: app.runs.map((r) => r.sim.method()),
      series: app.plots.energy.series.map((s) => ({ name: s.name, color: s.color, n: s.values.filter(Number.isFinite).length })),
    };
  });
  // Each curve's colour is on the plot canvas.
  const colours = await page.evaluate((cols) => {
    const c = document.getElementById('plot-energy');
    const d = c.getContext('2d').getImageData(0, 16, c.width, c.height - 16).data;
    return cols.map((hex) => {
      const [r, g, b] = [1, 3, 5].map((k) => parseInt(hex.slice(k, k + 2), 16));
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (Math.abs(d[i] - r) + Math.abs(d[i + 1] - g) + Math.abs(d[i + 2] - b) < 30) n++;
      return n;
    });
  }, info.series.map((s) => s.color));
  await screenshot(page, 'compare');
  assert.deepEqual(info.methods, ['euler', 'midpoint', 'rk4']);
  assert.deepEqual(info.series.map((s) => s.name), ['euler', 'midpoint', 'rk4']);
  for (const s of info.series) assert.ok(s.n > 60, `${s.name} has ${s.n} samples`);
  colours.forEach((n, k) => assert.ok(n > 20, `curve ${info.series[k].name} drew ${n} pixels`));
  assert.ok(page.url().includes('compare=euler%2Cmidpoint%2Crk4') || page.url().includes('compare=euler,midpoint,rk4'), page.url());
  await page.close();
});

test('a malformed scene file shows a clear error and the page keeps working', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  const bad = '{"format": "softstep-scene/1", "name": "broken", "particles": [{"position": [0, 0]}]}';
  await page.setInputFiles('#file', { name: 'broken.json', mimeType: 'application/json', buffer: Buffer.from(bad) });
  await page.waitForSelector('#error:not([hidden])');
  const message = await page.textContent('#error-text');
  await screenshot(page, 'malformed-file');
  assert.match(message, /broken\.json/);
  assert.match(message, /particles\[0\]\.position/);
  assert.equal(await page.evaluate(() => window.softstep.app.sim.name), 'box-good', 'the old scene stays');
  const t0 = await simTime(page);
  await page.waitForTimeout(500);
  assert.ok((await simTime(page)) > t0, 'the simulation still runs');
  // A good file still opens afterwards: a saved scene and an OBJ mesh.
  const saved = await page.evaluate(() => window.softstep.engine.Sim.fromPreset('rope-20').toSceneJson());
  await page.setInputFiles('#file', { name: 'rope.json', mimeType: 'application/json', buffer: Buffer.from(saved) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'rope-20');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.particleCount()), 20);
  const obj = 'v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nf 1 2 3 4\nl 1 5\n';
  await page.setInputFiles('#file', { name: 'quad.obj', mimeType: 'text/plain', buffer: Buffer.from(obj) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'quad');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.springCount()), 5);
  assert.equal(await page.isHidden('#error'), true);
  // Dropping a file on the page opens it the same way (and a bad drop reports too).
  await page.evaluate(() => {
    const drop = (name, text) => {
      const dt = new DataTransfer();
      dt.items.add(new File([text], name, { type: 'application/json' }));
      window.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
    };
    drop('dropped.json', window.softstep.engine.Sim.fromPreset('pendulum').toSceneJson());
  });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'pendulum');
  await page.evaluate(() => {
    const dt = new DataTransfer();
    dt.items.add(new File(['not json at all'], 'junk.json'));
    window.dispatchEvent(new DragEvent('drop', { dataTransfer: dt, bubbles: true, cancelable: true }));
  });
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error-text'), /^junk\.json: \S/, 'names the dropped file and says what is wrong');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.name), 'pendulum');
  await page.close();
});

test('an overloaded page slows simulated time and says so instead of freezing', async () => {
  const page = await open(context, server.url, 'preset=jello-10&budgetMs=1');
  await page.waitForSelector('#slow:not([hidden])', { timeout: 20000 });
  const probe = await page.evaluate(async () => {
    const t0 = performance.now();
    let frames = 0;
    await new Promise((done) => {
      const tick = () => (++frames >= 10 ? done() : requestAnimationFrame(tick));
      requestAnimationFrame(tick);
    });
    const { app } = window.softstep;
    app.status();
    return { ms: (performance.now() - t0) / frames, simMs: app.simMs, realTime: app.realTime, text: document.getElementById('slow').textContent };
  });
  await screenshot(page, 'slow-notice');
  const factor = Number(probe.text.match(/running at ([0-9.]+)× real time/)?.[1]);
  assert.ok(factor > 0 && factor < 0.95, `notice: ${probe.text}`);
  assert.ok(Math.abs(factor - probe.realTime) < 0.051, `${factor} vs measured ${probe.realTime}`);
  assert.ok(probe.simMs < 20, `the budget holds simulation to ${probe.simMs} ms a frame`);
  assert.ok(probe.ms < 500, `frames keep coming (${probe.ms} ms each)`);
  await page.close();
});

test('a URL with parameters restores them', async () => {
  const query =
    'preset=box-bad&method=midpoint&maxStep=0.005&timeScale=2&drag=0.5&gravity=0,-1,0.25&restitution=0.3&friction=0.2&stiffness=7&damping=0.3&mouseStiffness=4&userForce=3&fixedStep=1&rtol=0.001&atol=0.000002';
  const page = await open(context, server.url, query);
  const ui = await page.evaluate(() => {
    const v = (id) => document.getElementById(id).value;
    return {
      preset: v('preset'),
      method: v('method'),
      maxStep: v('maxStep'),
      timeScale: v('timeScale'),
      drag: v('drag'),
      gy: v('gy'),
      gz: v('gz'),
      restitution: v('restitution'),
      friction: v('friction'),
      stiffness: v('stiffness'),
      damping: v('damping'),
      mouseStiffness: v('mouseStiffness'),
      userForce: v('userForce'),
      rtol: v('rtol'),
      atol: v('atol'),
      fixed: document.getElementById('fixedStep').checked,
    };
  });
  const sim = await page.evaluate(() => {
    const s = window.softstep.app.sim;
    return { method: s.method(), maxStep: s.maxStep(), drag: s.drag(), gravity: Array.from(s.gravity()), ks: s.springStiffness(), fixed: s.fixedStep(), mouse: s.mouseStiffness(), rtol: s.rtol(), atol: s.atol() };
  });
  await screenshot(page, 'url-restore');
  assert.deepEqual(ui, {
    preset: 'box-bad',
    method: 'midpoint',
    maxStep: '0.005',
    timeScale: '2',
    drag: '0.5',
    gy: '-1',
    gz: '0.25',
    restitution: '0.3',
    friction: '0.2',
    stiffness: '7',
    damping: '0.3',
    mouseStiffness: '4',
    userForce: '3',
    rtol: '0.001',
    atol: '0.000002',
    fixed: true,
  });
  assert.deepEqual(sim, { method: 'midpoint', maxStep: 0.005, drag: 0.5, gravity: [0, -1, 0.25], ks: 7, fixed: true, mouse: 4, rtol: 0.001, atol: 0.000002 });
  // A change made in the page goes back into the URL.
  await page.fill('#friction', '0.45');
  await page.press('#friction', 'Enter');
  await page.waitForFunction(() => location.search.includes('friction=0.45'));
  await page.close();
});

test('a URL with a bad value says so and the page still starts', async () => {
  const page = await open(context, server.url, 'preset=box-bad&maxStep=-1&drag=0.5');
  await page.waitForSelector('#error:not([hidden])');
  const text = await page.textContent('#error-text');
  await screenshot(page, 'url-bad-value');
  assert.match(text, /max_step/, "the engine's message names the setting");
  assert.match(text, /-1/);
  const sim = await page.evaluate(() => ({ name: window.softstep.app.sim.name, h: window.softstep.app.sim.maxStep() }));
  assert.deepEqual(sim, { name: 'box-bad', h: 0.01 }, 'the preset starts with its own settings');
  const t0 = await simTime(page);
  await page.waitForTimeout(300);
  assert.ok((await simTime(page)) > t0);
  await page.close();
});

// Every method the engine has (from wasm, so new ones are covered by themselves) on scenes that
// exercise different paths: box-good lands on the floor (8 wall contacts, restitution 0.8),
// jello-5 is a stiff lattice that lands, gona-blow-2 is stiff enough that the
// explicit low-order methods explode (the stop path), cloth-16 hangs from pins. A few more
// specific cases stay from before. Native and wasm both step through the engine's own loop
// (World::run_steps: native_hash, sim.runSteps); every mismatch is collected, then reported.
const DETERMINISM_SCENES = [
  ['box-good', 1500, 0.01],
  ['jello-5', 1000, 0.001],
  ['gona-blow-2', 1000, 0.01],
  ['cloth-16', 300, 0.002],
];

test('determinism: wasm and native give the same state_hash, counters and audit for every method on four scenes', async () => {
  const native = process.env.NATIVE_HASH || join(ROOT, 'target', 'release', 'examples', 'native_hash');
  assert.ok(existsSync(native), `${native} is missing: scripts/test-web.sh builds it`);
  const page = await open(context, server.url, 'preset=drag');
  await page.evaluate(() => (window.softstep.app.halted = true));
  const all = await page.evaluate(() => window.softstep.engine.methodInfo().map((m) => m.name));
  assert.ok(all.includes('rk4') && all.length >= 15, `methods: ${all}`);
  const cases = [
    ['diamond', 'midpoint', 300, 0.01],
    ['jello-5', 'rk4', 200, 0.001],
    ['cloth-16', 'verlet', 200, 0.002],
  ];
  for (const [scene, steps, h] of DETERMINISM_SCENES) for (const m of all) cases.push([scene, m, steps, h]);
  const finite = (x) => (Number.isFinite(x) ? x : null);
  const mismatches = [];
  const rows = [];
  for (const [scene, method, steps, h] of cases) {
    const want = JSON.parse(execFileSync(native, [scene, method, String(steps), String(h)], { encoding: 'utf8' }));
    const got = await page.evaluate(
      ({ scene, method, steps, h }) => {
        const { Sim, stats } = window.softstep.engine;
        const sim = Sim.fromPreset(scene);
        sim.setMethod(method);
        const t0 = performance.now();
        sim.runSteps(steps, h);
        const ms = performance.now() - t0;
        const st = stats(sim);
        const out = {
          hash: sim.stateHash(),
          steps: st.steps,
          force_evaluations: st.force_evaluations,
          contacts: st.contacts,
          exploded: sim.exploded(),
          audit: [sim.springEnergy(), sim.dissipated(), sim.largestStretchSeen()],
          ms,
        };
        sim.free();
        return out;
      },
      { scene, method, steps, h },
    );
    assert.match(got.hash, /^[0-9a-f]{16}$/);
    const same = {
      steps: got.steps === want.steps,
      force_evaluations: got.force_evaluations === want.force_evaluations,
      contacts: got.contacts === want.contacts,
      exploded: got.exploded === want.exploded,
      state_hash: got.hash === want.state_hash,
      // The kernel's measurements too, to the bit (JSON carries doubles exactly; null is a non-finite one).
      audit: JSON.stringify(got.audit.map(finite)) === JSON.stringify([want.spring_energy, want.dissipated, want.largest_stretch_seen]),
    };
    const differ = Object.keys(same).filter((k) => !same[k]);
    rows.push(`${scene.padEnd(12)} ${method.padEnd(24)} ${String(want.steps).padStart(5)} steps ${String(want.contacts).padStart(4)} contacts${want.exploded ? ' exploded' : '         '} ${got.hash} ${differ.length ? 'DIFFER: ' + differ.join(', ') : 'same bits'} (${got.ms.toFixed(0)} ms)`);
    if (differ.length) {
      mismatches.push(`${scene}/${method} (${steps} × ${h} s): ${differ.map((k) => `${k} wasm ${JSON.stringify(k === 'state_hash' ? got.hash : k === 'audit' ? got.audit : got[k])} vs native ${JSON.stringify(k === 'audit' ? [want.spring_energy, want.dissipated, want.largest_stretch_seen] : want[k])}`).join('; ')}`);
    }
  }
  console.log(`determinism, ${cases.length} cases:\n${rows.join('\n')}`);
  await screenshot(page, 'determinism');
  await page.close();
  assert.deepEqual(mismatches, [], `wasm and native differ:\n${mismatches.join('\n')}`);
  for (const [scene] of DETERMINISM_SCENES) {
    assert.ok(cases.filter((c) => c[0] === scene).length >= all.length, `${scene} covers every method`);
  }
});

// The same against the CLI's `softstep run --json` when it is built: both run the engine's one
// loop, World::run (steps of dt, the last one cut to end exactly at the duration; `sim.run`).
const cli = process.env.SOFTSTEP_CLI;
test('determinism: wasm matches `softstep run --json` state_hash', { skip: cli ? false : 'SOFTSTEP_CLI not set (no CLI built)' }, async () => {
  const page = await open(context, server.url, 'preset=drag');
  const cases = [
    ['box-good', 'euler', 0.01, 5],
    ['gona-blow', 'euler', 0.01, 30],
    ['jello-5', 'rk4', 0.001, 0.2],
    ['diamond', 'heun', 0.01, 3],
  ];
  for (const [scene, method, dt, duration] of cases) {
    const out = spawnSync(cli, ['run', scene, '--integrator', method, '--dt', String(dt), '--duration', String(duration), '--json'], { encoding: 'utf8' });
    assert.ok(out.status === 0 || out.status === 3, `softstep run ${scene}: exit ${out.status}: ${out.stderr}`);
    const want = JSON.parse(out.stdout);
    const got = await page.evaluate(
      ({ scene, method, dt, duration }) => {
        const sim = window.softstep.engine.Sim.fromPreset(scene);
        sim.setMethod(method);
        sim.run(duration, dt);
        const r = { hash: sim.stateHash(), steps: sim.steps(), exploded: sim.exploded() };
        sim.free();
        return r;
      },
      { scene, method, dt, duration },
    );
    assert.equal(got.steps, want.steps, `${scene}/${method}: steps`);
    assert.equal(got.hash, want.state_hash, `${scene}/${method}: wasm ${got.hash} vs CLI ${want.state_hash}`);
  }
  await page.close();
});

test('an edit schedule gives the same verdict and bits in the page as `softstep run --edit`', { skip: cli ? false : 'SOFTSTEP_CLI not set (no CLI built)' }, async () => {
  // The page's control, applied between runs exactly where the CLI's --edit applies it.
  const page = await open(context, server.url, 'preset=drag');
  const cases = [
    ['box-good', 'rk4', 0.01, 20, 't=3,gravity=0,-2,0', 3, 'setGravity', [0, -2, 0]],
    ['gona-blow', 'euler', 0.01, 30, 't=3,friction=0.5', 3, 'setFriction', [0.5]],
    ['gona-blow-2', 'rk4', 0.01, 10, 't=2,stiffness=400,damping=0.01', 2, 'setAllSprings', [400, 0.01]],
  ];
  for (const [scene, method, dt, duration, edit, at, setter, args] of cases) {
    const out = spawnSync(cli, ['run', scene, '--integrator', method, '--dt', String(dt), '--duration', String(duration), '--edit', edit, '--json'], { encoding: 'utf8' });
    assert.ok(out.status === 0 || out.status === 3, `softstep run ${scene} --edit ${edit}: exit ${out.status}: ${out.stderr}`);
    const want = JSON.parse(out.stdout);
    const got = await page.evaluate(
      ({ scene, method, dt, duration, at, setter, args }) => {
        const sim = window.softstep.engine.Sim.fromPreset(scene);
        sim.setMethod(method);
        sim.run(at, dt);
        if (!sim.exploded()) {
          sim[setter](...args);
          sim.run(duration - sim.time(), dt);
        }
        const r = { hash: sim.stateHash(), steps: sim.steps(), exploded: sim.exploded(), editWork: sim.editWork() };
        sim.free();
        return r;
      },
      { scene, method, dt, duration, at, setter, args },
    );
    assert.equal(got.exploded, want.exploded, `${scene} ${edit}: the same verdict`);
    assert.equal(got.steps, want.steps, `${scene} ${edit}: steps`);
    assert.equal(got.hash, want.state_hash, `${scene} ${edit}: wasm ${got.hash} vs CLI ${want.state_hash}`);
    assert.equal(got.editWork, want.energy.edit_work, `${scene} ${edit}: edit work`);
  }
  await page.close();
});

test('a stalling page reads its real fps and says it is the page, not the simulation budget', async () => {
  // Frames 9 s apart (the loop stopped, frames fed by hand): the fps reads about 0.1, and the notice
  // blames the stall, never the step budget (box-bad needs a fraction of a millisecond a frame).
  const page = await open(context, server.url, 'preset=box-bad');
  const got = await page.evaluate(() => {
    const { app } = window.softstep;
    app.halted = true;
    let now = performance.now();
    for (let k = 0; k < 6; k++) app.loop.frame((now += 9000));
    app.status();
    return { fps: app.fps, stalled: app.loop.stalled, realTime: app.realTime, text: document.getElementById('slow').textContent, hidden: document.getElementById('slow').hidden };
  });
  await screenshot(page, 'stall-notice');
  assert.ok(got.fps > 0.09 && got.fps < 0.13, `fps ${got.fps}`);
  assert.equal(got.hidden, false);
  assert.match(got.text, /the page itself is stalling/);
  assert.doesNotMatch(got.text, /budget/);
  assert.ok(got.realTime > 0.95, `the budget's factor stays 1: ${got.realTime}`);
  assert.ok(got.stalled > 0.95, `${got.stalled}`);
  await page.close();
});

test('Enter on a focused button presses that button and does not also connect the selection', async () => {
  const page = await open(context, server.url, 'preset=box-bad');
  await page.evaluate(() => {
    const s = window.softstep.app.sim;
    s.select(0, false);
    s.select(3, true);
  });
  const springs = await page.evaluate(() => window.softstep.app.sim.springCount());
  await page.focus('#pin');
  await page.keyboard.press('Enter');
  const after = await page.evaluate(() => ({ springs: window.softstep.app.sim.springCount(), pinned: window.softstep.app.sim.isPinned(0) }));
  assert.deepEqual(after, { springs, pinned: true }, 'the Pin button pinned, and no spring was added');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('keyboard shortcuts: Space, S, R, 1–9 and H act on the view, never while a text field has the focus', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  await page.mouse.click(5, 700);
  const state = () => page.evaluate(() => ({ running: window.softstep.app.running, method: window.softstep.app.sim.method(), steps: window.softstep.app.sim.steps(), help: !document.getElementById('help').hidden }));
  await page.keyboard.press(' ');
  assert.equal((await state()).running, false, 'Space pauses');
  const before = (await state()).steps;
  await page.keyboard.press('s');
  assert.equal((await state()).steps, before + 1, 'S takes one step');
  const list = await page.evaluate(() => window.softstep.engine.methods());
  await page.keyboard.press('6');
  assert.equal((await state()).method, list[5], '6 picks the sixth integrator');
  await page.keyboard.press('h');
  assert.equal((await state()).help, true, 'H opens the help');
  await screenshot(page, 'help');
  assert.match(await page.textContent('#help'), /Space.*run \/ pause/s);
  await page.keyboard.press('Escape');
  assert.equal((await state()).help, false, 'Esc closes it');
  // In a text field the keys are the field's.
  await page.focus('#maxStep');
  await page.keyboard.press('1');
  await page.keyboard.press(' ');
  assert.equal((await state()).method, list[5], 'typing a digit in a field picks no integrator');
  assert.equal((await state()).running, false, 'a space in a field does not run');
  await page.mouse.click(5, 700);
  await page.keyboard.press('r');
  assert.equal((await state()).method, await page.evaluate(() => { const s = window.softstep.engine.Sim.fromPreset('box-good'); const m = s.method(); s.free(); return m; }), 'R resets to the scene\'s own integrator');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});
