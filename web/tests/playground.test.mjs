// The sandbox as a playground (issue 15): the camera frames the body and follows it, bodies are
// drawn as shaded surfaces, the editing tools (delete, undo, the mass field, duplicates refused)
// and the shared link that restores a scene bit for bit; compare mode's viewports (one per
// method, one camera, each run's own verdict); the timeline (a resumed run has the bits it had);
// a two-finger pinch on a phone. Each test looks at the result: the pixels of the canvas (of each
// viewport), the DOM, the URL. Screenshots go to target/web-tests/.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { canvasPixels, cells, countPixels, launch, open, particleOnScreen, screenshot, server, context, useBrowser } from './harness.mjs';

useBrowser();

/** The particles' extent on screen (CSS px) and whether all of them are inside the canvas. */
async function onScreen(page) {
  return page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const r = app.view.canvas.getBoundingClientRect();
    let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
    for (let i = 0; i < x.length / 3; i++) {
      const p = app.view.project(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
      [x0, y0, x1, y1] = [Math.min(x0, p.x), Math.min(y0, p.y), Math.max(x1, p.x), Math.max(y1, p.y)];
    }
    return { w: x1 - x0, h: y1 - y0, inside: x0 >= 0 && y0 >= 0 && x1 <= r.width && y1 <= r.height, height: r.height };
  });
}

const camDistance = (page) =>
  page.evaluate(() => window.softstep.app.view.camera.position.distanceTo(window.softstep.app.view.controls.target));

test('camera: a scene is framed on its body, F frames it again, follow mode keeps a flying body in sight', async () => {
  const page = await open(context, server.url, 'preset=jello-5');
  const first = await onScreen(page);
  await screenshot(page, 'playground-jello5-framed');
  assert.ok(first.inside, 'the whole jello is on screen');
  assert.ok(Math.max(first.w, first.h) > 0.3 * first.height, `jello-5 spans ${first.w.toFixed(0)} × ${first.h.toFixed(0)} px, not a speck`);
  // Zoom far out, then F frames the body again.
  const d0 = await camDistance(page);
  await page.mouse.move(400, 400);
  await page.mouse.wheel(0, 2000);
  await page.waitForTimeout(100);
  assert.ok((await camDistance(page)) > 1.5 * d0, 'the wheel zoomed out');
  await page.keyboard.press('f');
  const d1 = await camDistance(page);
  assert.ok(Math.abs(d1 - d0) < 0.2 * d0, `F frames the body again (${d0} → ${d1})`);
  // A body thrown sideways with no walls: follow mode (shift-F) keeps it on screen.
  const scene = {
    format: 'softstep-scene/1',
    name: 'thrown',
    particles: [
      { position: [0, 0, 0], velocity: [4, 1, 0] },
      { position: [0.5, 0, 0], velocity: [4, 1, 0] },
      { position: [0, 0.5, 0], velocity: [4, 1, 0] },
    ],
    springs: [
      { a: 0, b: 1, stiffness: 5, damping: 0 },
      { a: 1, b: 2, stiffness: 5, damping: 0 },
      { a: 2, b: 0, stiffness: 5, damping: 0 },
    ],
    environment: { gravity: [0, 0, 0], box: null },
    simulation: { integrator: 'rk4', time_scale: 1 },
  };
  await page.setInputFiles('#file', { name: 'thrown.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(scene)) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'thrown');
  await page.keyboard.press('Shift+F');
  assert.equal(await page.isChecked('#follow'), true, 'shift-F turns follow mode on');
  await page.waitForFunction(() => window.softstep.app.sim.time() > 4, null, { timeout: 20000 });
  const later = await onScreen(page);
  await screenshot(page, 'playground-follow');
  assert.ok(later.inside, `the flown body (16 m away) is still on screen: ${JSON.stringify(later)}`);
  const target = await page.evaluate(() => window.softstep.app.view.controls.target.x);
  assert.ok(target > 10, `the camera went with it (target x = ${target})`);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('surfaces: a jello is a shaded solid, a stretched sheet is red, the toggles switch springs and surface, picking sees the front', async () => {
  const page = await open(context, server.url, 'preset=jello-5');
  await page.waitForFunction(() => window.softstep.app.sim.time() > 1, null, { timeout: 20000 });
  await page.click('#run');
  const solid = await canvasPixels(page);
  await screenshot(page, 'playground-surface-jello');
  assert.ok(solid.levels > 40, `the lit surface has many shades of grey (${solid.levels})`);
  // Picking with the surface on: a click in the middle of the body picks a particle on its front.
  const picked = await page.evaluate(() => {
    const { app, engine } = window.softstep;
    const r = app.view.canvas.getBoundingClientRect();
    const x = engine.positions(app.sim);
    const eye = app.view.camera.position;
    const dist = (i) => Math.hypot(x[3 * i] - eye.x, x[3 * i + 1] - eye.y, x[3 * i + 2] - eye.z);
    const c = { x: 0, y: 0, z: 0 };
    const n = x.length / 3;
    for (let i = 0; i < n; i++) for (const k of [0, 1, 2]) c['xyz'[k]] += x[3 * i + k] / n;
    const mid = app.view.project(c.x, c.y, c.z);
    const i = app.view.pick(app.sim, mid.x, mid.y);
    const all = Array.from({ length: n }, (_, k) => dist(k));
    return { i, d: i === null ? null : dist(i), near: Math.min(...all), far: Math.max(...all), inside: mid.x > 0 && mid.x < r.width };
  });
  assert.notEqual(picked.i, null, 'a particle under the middle of the body is picked');
  assert.ok(picked.d < picked.near + 0.5 * (picked.far - picked.near), `the picked particle is on the front (${JSON.stringify(picked)})`);
  // Springs on, surface off: the lines are back.
  await page.uncheck('#show-surface');
  await page.check('#show-springs');
  await page.waitForTimeout(150);
  const lines = await canvasPixels(page);
  assert.ok(lines.drawn !== solid.drawn, 'the toggles change what is drawn');
  assert.equal(await page.evaluate(() => window.softstep.app.view.show.surface), false);
  await page.check('#show-surface');
  await page.uncheck('#show-springs');
  // A sheet of three pinned corners whose springs rest at half their length: in tension, red.
  const scene = {
    format: 'softstep-scene/1',
    name: 'taut',
    particles: [
      { position: [-2, -1, 0], pinned: true },
      { position: [2, -1, 0], pinned: true },
      { position: [0, 2, 0], pinned: true },
    ],
    springs: [
      { a: 0, b: 1, stiffness: 1, damping: 0, rest_length: 3 },
      { a: 1, b: 2, stiffness: 1, damping: 0, rest_length: 3 },
      { a: 2, b: 0, stiffness: 1, damping: 0, rest_length: 3 },
    ],
    faces: [[0, 1, 2]],
    environment: { gravity: [0, 0, 0] },
  };
  await page.setInputFiles('#file', { name: 'taut.json', mimeType: 'application/json', buffer: Buffer.from(JSON.stringify(scene)) });
  await page.waitForFunction(() => window.softstep.app.sim.name === 'taut');
  await page.waitForTimeout(200);
  const taut = await canvasPixels(page);
  await screenshot(page, 'playground-surface-strain');
  assert.ok(taut.reddish > 2000, `the stretched sheet is drawn red (${taut.reddish} px)`);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

/** Pixels inside the body's projected bounding rectangle that the surface shades: lit grey or
 *  strain-coloured, neither the background nor a white particle. */
async function bodyPixels(page) {
  return page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const src = document.getElementById('view');
    const scale = src.width / src.getBoundingClientRect().width;
    let [x0, y0, x1, y1] = [Infinity, Infinity, -Infinity, -Infinity];
    for (let i = 0; i < x.length / 3; i++) {
      const p = app.view.project(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
      [x0, y0, x1, y1] = [Math.min(x0, p.x), Math.min(y0, p.y), Math.max(x1, p.x), Math.max(y1, p.y)];
    }
    const c = document.createElement('canvas');
    [c.width, c.height] = [src.width, src.height];
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const [l, t] = [Math.max(0, Math.floor(x0 * scale)), Math.max(0, Math.floor(y0 * scale))];
    const [w, h] = [Math.max(1, Math.floor((x1 - x0) * scale)), Math.max(1, Math.floor((y1 - y0) * scale))];
    const d = ctx.getImageData(l, t, w, h).data;
    let shaded = 0;
    for (let i = 0; i < d.length; i += 4) {
      const sum = d[i] + d[i + 1] + d[i + 2];
      if (sum > 200 && sum < 690) shaded++;
    }
    return { shaded, area: w * h };
  });
}

test('cloth is a two-sided surface with a shadow on the floor', async () => {
  const page = await open(context, server.url, 'preset=cloth-12');
  await page.waitForTimeout(500);
  // The shadow's colour (0.083, 0.1, 0.135) ≈ (21, 26, 34), darker than the floor (42, 49, 64).
  const floorShade = () => countPixels(page, (r, g, b) => Math.abs(r - 21) < 6 && Math.abs(g - 26) < 6 && Math.abs(b - 34) < 6);
  const withShadow = await floorShade();
  await screenshot(page, 'playground-cloth');
  const front = await canvasPixels(page);
  await page.click('#run');
  // Drawn two-sided; with only one side of its faces drawn, the cloth would vanish from one of
  // its sides — this one or the other.
  const sided = async (side) => {
    await page.evaluate((side) => {
      const m = window.softstep.app.view.bodies[0].surface.material;
      m.side = side;
      m.needsUpdate = true;
    }, side);
    await page.click('#step');
    await page.waitForTimeout(150);
    return bodyPixels(page);
  };
  const both = await sided(2); // THREE.DoubleSide, as drawn
  await screenshot(page, 'playground-cloth-two-sided');
  const oneSide = Math.min((await sided(0)).shaded, (await sided(1)).shaded);
  assert.ok(withShadow > 500, `the cloth casts a shadow on the floor (${withShadow} px)`);
  assert.ok(both.shaded > 0.6 * both.area, `the cloth is drawn: ${both.shaded} of ${both.area} px`);
  assert.ok(oneSide < 0.5 * both.shaded, `one-sided faces would lose it from one side: ${oneSide} px`);
  assert.ok(front.levels > 8);
  await page.close();
});

const counts = (page) =>
  page.evaluate(() => ({ n: window.softstep.app.sim.particleCount(), m: window.softstep.app.sim.springCount() }));

test('editing: box select with its mass, delete, undo and redo, the spring tool, a duplicate refused, a spring clicked and deleted', async () => {
  const page = await open(context, server.url, 'preset=box-good&gravity=0,0,0');
  await page.click('#run'); // paused: the box stays where the test aims
  const start = await counts(page);
  // Box select: a rectangle round the whole body.
  await page.keyboard.press('b');
  const view = await page.evaluate(() => {
    const r = window.softstep.app.view.canvas.getBoundingClientRect();
    return { l: r.left, t: r.top, w: r.width, h: r.height };
  });
  await page.mouse.move(view.l + 5, view.t + 5);
  await page.mouse.down();
  await page.mouse.move(view.l + view.w - 5, view.t + view.h - 5, { steps: 5 });
  await page.mouse.up();
  assert.equal((await page.evaluate(() => window.softstep.app.sim.selection())).length, 8, 'the rectangle selects all eight');
  await page.waitForTimeout(100);
  assert.equal(await page.inputValue('#mass'), '1', 'the mass field shows the mass they share');
  assert.match(await page.textContent('#selection'), /8 selected .* total mass 8 kg/);
  // Pull tool: click the nearest particle, delete it (Delete), undo (Ctrl-Z), redo (Ctrl-Shift-Z).
  await page.keyboard.press('p');
  const front = await page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const eye = app.view.camera.position;
    let best = 0;
    for (let i = 1; i < 8; i++) {
      const d = (k) => Math.hypot(x[3 * k] - eye.x, x[3 * k + 1] - eye.y, x[3 * k + 2] - eye.z);
      if (d(i) < d(best)) best = i;
    }
    return best;
  });
  const at = await particleOnScreen(page, front);
  await page.mouse.click(at.x, at.y);
  assert.deepEqual(Array.from(await page.evaluate(() => window.softstep.app.sim.selection())), [front]);
  await page.keyboard.press('Delete');
  const deleted = await counts(page);
  assert.equal(deleted.n, start.n - 1, 'Delete removes the selected particle');
  assert.ok(deleted.m < start.m, 'and its springs');
  await page.waitForTimeout(100);
  await screenshot(page, 'playground-deleted');
  await page.keyboard.press('Control+z');
  assert.deepEqual(await counts(page), start, 'Ctrl-Z undoes the deletion');
  await page.keyboard.press('Control+Shift+z');
  assert.deepEqual(await counts(page), deleted, 'Ctrl-Shift-Z redoes it');
  await page.keyboard.press('Control+z');
  // Spring tool, with the springs drawn: drag from one corner to the opposite one (the box has no
  // body diagonals), then again: the pair is already connected.
  await page.uncheck('#show-surface');
  await page.check('#show-springs');
  // The ticked checkbox keeps the focus, and the keys still act (only a text field keeps them).
  assert.equal(await page.evaluate(() => document.activeElement.id), 'show-springs');
  await page.keyboard.press('k');
  const diagonal = async () => {
    const a = await particleOnScreen(page, 0);
    const b = await particleOnScreen(page, 7);
    await page.mouse.move(a.x, a.y);
    await page.mouse.down();
    await page.mouse.move((a.x + b.x) / 2, (a.y + b.y) / 2 + 40, { steps: 4 });
    await page.mouse.move(b.x, b.y, { steps: 4 });
    await page.mouse.up();
  };
  await diagonal();
  const joined = await counts(page);
  assert.equal(joined.m, start.m + 1, 'the spring tool joins the two');
  assert.deepEqual(Array.from(await page.evaluate(() => window.softstep.app.sim.springEnds())).slice(-2), [0, 7]);
  await diagonal();
  assert.equal((await counts(page)).m, joined.m, 'no duplicate spring');
  await page.waitForSelector('#error:not([hidden])');
  assert.match(await page.textContent('#error-text'), /already connected/);
  await page.click('#error-close');
  // A drawn spring clicked (pull tool) is selected, and Delete removes it.
  await page.keyboard.press('p');
  const mid = await page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const r = app.view.canvas.getBoundingClientRect();
    const p = app.view.project((x[0] + x[21]) / 2, (x[1] + x[22]) / 2, (x[2] + x[23]) / 2);
    return { x: r.left + p.x, y: r.top + p.y };
  });
  await page.mouse.click(mid.x, mid.y);
  assert.deepEqual(Array.from(await page.evaluate(() => window.softstep.app.sim.selectedSprings())), [joined.m - 1], 'the clicked spring is selected');
  await page.waitForTimeout(100);
  await screenshot(page, 'playground-spring-selected');
  await page.keyboard.press('Backspace');
  assert.equal((await counts(page)).m, joined.m - 1, 'Backspace deletes the selected spring');
  assert.ok(Math.abs(await page.evaluate(() => window.softstep.app.sim.editWork())) < 1e9, 'edit work stays finite');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('share: "Copy link" puts the edited scene in the link, which restores it bit for bit; a large scene is offered as a file', async () => {
  const page = await open(context, server.url, 'preset=box-good');
  await page.waitForFunction(() => window.softstep.app.sim.time() > 1);
  // An edit the preset does not have: particle 3 deleted mid-flight; then paused.
  await page.evaluate(() => {
    const { app } = window.softstep;
    app.sim.select(3, false);
    app.input.deleteSelected();
  });
  await page.click('#run');
  await page.click('#share');
  await page.waitForSelector('#share-link:not([hidden])');
  const link = await page.inputValue('#share-link');
  const before = await page.evaluate(() => ({ hash: window.softstep.app.sim.stateHash(), n: window.softstep.app.sim.particleCount(), t: window.softstep.app.sim.time() }));
  assert.ok(link.length <= 8192 && link.includes('#scene='), `a link of ${link.length} bytes`);
  assert.match(await page.textContent('#share-text'), /link \(\d+\.\d KB\)/);
  const other = await context.newPage();
  const errors = [];
  other.on('pageerror', (e) => errors.push(String(e)));
  await other.goto(link);
  await other.waitForFunction(() => window.softstep?.ready === true);
  const after = await other.evaluate(() => ({ hash: window.softstep.app.sim.stateHash(), n: window.softstep.app.sim.particleCount(), t: window.softstep.app.sim.time(), running: window.softstep.app.running }));
  await screenshot(other, 'playground-shared');
  assert.deepEqual(after, { ...before, running: false }, 'the same state, bit for bit, paused at the shared moment');
  assert.ok(other.url().includes('#scene='), 'the link stays while its scene is on screen');
  assert.deepEqual(errors, []);
  await other.close();
  // jello-10 does not fit in 8 KB: the file is offered instead.
  await page.fill('#preset-name', 'jello-10');
  await page.press('#preset-name', 'Enter');
  await page.waitForFunction(() => window.softstep.app.sim.name === 'jello-10');
  const [download] = await Promise.all([page.waitForEvent('download'), page.click('#share')]);
  assert.equal(download.suggestedFilename(), 'jello-10.json');
  assert.match(await page.textContent('#share-text'), /over the 8 KB a link may hold/);
  await page.close();
});

test('forces you can see: arrows for the user force and the strongest springs; the worst spring marked when the detector fires', async () => {
  const page = await open(context, server.url, 'preset=box-good&gravity=0,0,0&userForce=5');
  await page.check('#show-forces');
  await page.evaluate(() => window.softstep.app.sim.select(0, false));
  await page.evaluate(() => document.activeElement.blur());
  await page.keyboard.down('ArrowRight');
  await page.waitForTimeout(400);
  const shown = await page.evaluate(() => ({ arrows: window.softstep.app.view.arrowsShown(), text: document.getElementById('forces-text').textContent }));
  await screenshot(page, 'playground-forces');
  await page.keyboard.up('ArrowRight');
  assert.ok(shown.arrows >= 3, `the user force and the springs it strains have arrows (${shown.arrows})`);
  assert.match(shown.text, /user force 5 N/);
  assert.match(shown.text, /strongest spring \d+: [\d.e-]+ N \((tension|compression)\)/);
  await page.uncheck('#show-forces');
  await page.waitForTimeout(100);
  assert.equal(await page.evaluate(() => window.softstep.app.view.arrowsShown()), 0, 'off: no arrows');
  // gona-blow under euler explodes: the worst spring is drawn in magenta.
  await page.goto(server.url + '?preset=gona-blow&method=euler');
  await page.waitForFunction(() => window.softstep?.ready === true);
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 60000 });
  await page.waitForTimeout(200);
  const magenta = await countPixels(page, (r, g, b) => r > 200 && g < 120 && b > 200);
  await screenshot(page, 'playground-worst-spring');
  assert.ok(magenta > 20, `the worst spring is marked (${magenta} magenta px)`);
  await page.close();
});

test('phones: at 390×844 the view fills the screen, the panel is a drawer, the plots one line, a tap selects', async () => {
  const page = await context.newPage();
  await page.setViewportSize({ width: 390, height: 844 });
  await page.goto(server.url + '?preset=jello-5');
  await page.waitForFunction(() => window.softstep?.ready === true);
  await page.waitForTimeout(300);
  const layout = await page.evaluate(() => {
    const rect = (id) => document.getElementById(id).getBoundingClientRect();
    const shown = (id) => getComputedStyle(document.getElementById(id)).display !== 'none';
    return { view: rect('view').toJSON(), panelTop: rect('panel').top, plots: ['plot-energy', 'plot-step', 'plot-evals', 'plot-time'].filter(shown) };
  });
  await screenshot(page, 'playground-phone');
  assert.ok(layout.view.width === 390 && layout.view.height >= 800, `the view fills the screen: ${JSON.stringify(layout.view)}`);
  assert.ok(layout.panelTop >= 844, 'the panel waits below the screen');
  assert.deepEqual(layout.plots, ['plot-energy'], 'one plot line');
  await page.click('#drawer');
  await page.waitForTimeout(400);
  const open = await page.evaluate(() => document.getElementById('panel').getBoundingClientRect().top);
  await screenshot(page, 'playground-phone-drawer');
  assert.ok(open < 844 && open > 300, `the drawer opens over the lower part (top ${open})`);
  await page.click('#drawer');
  await page.waitForTimeout(400);
  await page.evaluate(() => document.activeElement.blur());
  await page.keyboard.press(' '); // paused: the tap aims at a particle that stays put
  // A tap (click) on a particle selects it.
  const front = await page.evaluate(() => {
    const { app, engine } = window.softstep;
    const x = engine.positions(app.sim);
    const eye = app.view.camera.position;
    let best = 0;
    const d = (k) => Math.hypot(x[3 * k] - eye.x, x[3 * k + 1] - eye.y, x[3 * k + 2] - eye.z);
    for (let i = 1; i < x.length / 3; i++) if (d(i) < d(best)) best = i;
    return best;
  });
  const at = await particleOnScreen(page, front);
  await page.mouse.click(at.x, at.y);
  assert.equal((await page.evaluate(() => window.softstep.app.sim.selection())).length, 1, 'a tap selects a particle');
  await page.close();
});

/** Compare mode's viewport labels: method, verdict kind and text, colour. */
const labels = (page) =>
  page.evaluate(() =>
    [...document.querySelectorAll('#viewports .viewport-label')].map((l) => ({ method: l.dataset.method, verdict: l.dataset.verdict, text: l.textContent })),
  );

test('compare side by side: one viewport per method, one camera for all, each labelled with its own verdict; the overlay stays an option', async () => {
  // gona-blow at 5× real time: euler explodes at t ≈ 13 s, rk4 holds.
  const page = await open(context, server.url, 'preset=gona-blow&compare=euler,rk4&timeScale=5');
  await page.waitForFunction(() => window.softstep.app.runs[0].sim.exploded(), null, { timeout: 60000 });
  await page.waitForTimeout(300);
  const two = await cells(page);
  assert.equal(two.length, 2);
  assert.ok(two[1].x >= two[0].x + two[0].w - 1 && two[1].y === two[0].y, `side by side: ${JSON.stringify(two)}`);
  // The plots are a strip below the viewports: shown, and over no run's view.
  const layout = await page.evaluate(() => {
    const v = document.getElementById('view').getBoundingClientRect();
    const p = document.getElementById('plots').getBoundingClientRect();
    return { plots: { top: p.top - v.top, height: p.height, width: p.width }, cells: window.softstep.app.view.cells() };
  });
  assert.ok(layout.plots.height > 20 && layout.plots.width > 200, `the plots are shown: ${JSON.stringify(layout.plots)}`);
  for (const c of layout.cells) assert.ok(layout.plots.top >= c.y + c.h, `the plots below viewport ${JSON.stringify(c)}: ${JSON.stringify(layout.plots)}`);
  // With the forces shown, the strongest spring's line sits above the plots, not over them.
  await page.check('#show-forces');
  await page.waitForFunction(() => document.getElementById('forces-text').textContent.length > 0 && !document.getElementById('forces-text').hidden);
  const lines = await page.evaluate(() => ({
    text: document.getElementById('forces-text').getBoundingClientRect().bottom,
    plots: document.getElementById('plots').getBoundingClientRect().top,
  }));
  assert.ok(lines.text <= lines.plots, `the forces line above the plots: ${JSON.stringify(lines)}`);
  await page.uncheck('#show-forces');
  for (const [k, c] of two.entries()) {
    const px = await canvasPixels(page, c);
    assert.ok(px.bright > 20, `viewport ${k} draws its body (${px.bright} bright px)`);
  }
  // The worst spring is marked (magenta) on the run that exploded, in its own viewport only.
  const magenta = await page.evaluate((cs) => {
    const src = document.getElementById('view');
    const c = document.createElement('canvas');
    [c.width, c.height] = [src.width, src.height];
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    return cs.map((r) => {
      const d = ctx.getImageData(r.x, r.y, r.w, r.h).data;
      let n = 0;
      for (let i = 0; i < d.length; i += 4) if (d[i] > 200 && d[i + 1] < 120 && d[i + 2] > 200) n++;
      return n;
    });
  }, two);
  assert.ok(magenta[0] > 10 && magenta[1] === 0, `the exploded run's worst spring only in its viewport: ${magenta}`);
  const two_labels = await labels(page);
  assert.deepEqual(two_labels.map((l) => [l.method, l.verdict]), [['euler', 'kaboom'], ['rk4', 'stable']]);
  assert.match(two_labels[0].text, /^euler · t = 1[0-9]\.\d\d s · Kaboom at t = 1[0-9]\.\d\d s$/);
  assert.match(two_labels[1].text, /^rk4 · t = \d+\.\d\d s · stable$/);
  await screenshot(page, 'compare-side-by-side');
  // An orbit in the right viewport turns the one camera: both views turn.
  const before = await page.evaluate(() => window.softstep.app.view.camera.position.toArray());
  const box = await page.locator('#view').boundingBox();
  const [cx, cy] = [box.x + (3 * box.width) / 4, box.y + box.height / 5];
  await page.mouse.move(cx, cy);
  await page.mouse.down();
  await page.mouse.move(cx + 80, cy + 10, { steps: 4 });
  await page.mouse.up();
  const after = await page.evaluate(() => window.softstep.app.view.camera.position.toArray());
  assert.notDeepEqual(after, before, 'the camera orbited');
  // Three and four methods: a 2×2 grid.
  await page.goto(server.url + '?preset=jello-4&compare=euler,midpoint,rk4,verlet');
  await page.waitForFunction(() => window.softstep?.ready === true && window.softstep.app.sim.time() > 0.3);
  const four = await cells(page);
  assert.equal(four.length, 4);
  assert.ok(four[2].y >= four[0].y + four[0].h - 1 && four[3].x >= four[2].x + four[2].w - 1, `2×2: ${JSON.stringify(four)}`);
  for (const [k, c] of four.entries()) assert.ok((await canvasPixels(page, c)).drawn > 500, `viewport ${k} draws`);
  assert.deepEqual((await labels(page)).map((l) => l.method), ['euler', 'midpoint', 'rk4', 'verlet']);
  await screenshot(page, 'compare-four');
  await page.selectOption('#cmp3', '');
  await page.waitForFunction(() => window.softstep.app.runs.length === 3);
  await page.waitForTimeout(200);
  const three = await cells(page);
  assert.equal(three.length, 3);
  assert.deepEqual((await labels(page)).map((l) => l.method), ['euler', 'midpoint', 'rk4']);
  assert.match(page.url(), /compare=euler%2Cmidpoint%2Crk4(&|$)/);
  // The overlay: every run in one view as ghosts, no viewport labels, in the URL.
  await page.check('#overlay');
  await page.waitForTimeout(200);
  assert.equal((await cells(page)).length, 1);
  assert.equal((await labels(page)).length, 0);
  assert.match(page.url(), /overlay=1/);
  await screenshot(page, 'compare-overlay');
  await page.uncheck('#overlay');
  // Another scene keeps compare mode (the page's setting) but takes its own settings.
  await page.selectOption('#preset', 'box-good');
  await page.waitForTimeout(200);
  const scene = await page.evaluate(() => window.softstep.app.runs.map((r) => [r.sim.name, r.sim.timeScale(), r.sim.method()]));
  assert.deepEqual(scene.map((s) => s[0]), ['box-good', 'box-good', 'box-good']);
  assert.equal((await labels(page)).length, 3);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('timeline: scrub back, step through the frames, resume with the same bits; the plots follow; memory within its bound', async () => {
  // Exactly two steps of the max step a frame: every frame lands on the same time grid.
  const page = await open(context, server.url, 'preset=jello-5&method=rk4&stepsPerFrame=2&timelineMb=0.4');
  await page.waitForFunction(() => window.softstep.app.sim.timelineLength() > 50);
  await page.click('#run'); // pause
  const original = await page.evaluate(() => {
    const s = window.softstep.app.sim;
    const n = s.timelineLength();
    return { n, t2: s.timelineTime(n - 1), hash: s.stateHash(), bytes: s.timelineBytes(), bound: s.timelineBound() };
  });
  assert.ok(original.bytes <= original.bound && Math.abs(original.bound - 0.4 * 1048576) < 1, JSON.stringify(original));
  const at0 = await particleOnScreen(page, 0);
  // Scrub back 30 frames with the slider, then one frame forward and one back with the buttons.
  const k1 = original.n - 31;
  await page.$eval('#tl-slider', (el, v) => {
    el.value = String(v);
    el.dispatchEvent(new Event('input'));
  }, k1);
  await page.click('#tl-forward');
  await page.click('#tl-back');
  const scrubbed = await page.evaluate(() => {
    const { app } = window.softstep;
    return { t: app.sim.time(), cursor: app.sim.timelineCursor(), plot: app.plots.energy.cursor, text: document.getElementById('tl-text').textContent };
  });
  assert.equal(scrubbed.cursor, k1);
  assert.ok(scrubbed.t < original.t2 - 0.1, `back in time: ${scrubbed.t} < ${original.t2}`);
  assert.equal(scrubbed.plot, scrubbed.t, 'the plots show the scrubbed moment');
  assert.match(scrubbed.text, /Run resumes here/);
  assert.match(scrubbed.text, /MB of 0\.4 MB/);
  assert.notDeepEqual(await particleOnScreen(page, 0), at0, 'the view shows the earlier moment');
  await screenshot(page, 'timeline-scrubbed');
  // Resume: the future is dropped, the plots are cut at the moment, the run goes on as before.
  await page.click('#run');
  await page.waitForFunction((t2) => window.softstep.app.sim.time() > t2, original.t2);
  await page.click('#run');
  const resumed = await page.evaluate((t2) => {
    const { app } = window.softstep;
    const s = app.sim;
    const times = app.plots.energy.times;
    const ordered = times.every((t, i) => i === 0 || !(t < times[i - 1]));
    let k = s.timelineLength() - 1;
    while (k > 0 && s.timelineTime(k) > t2) k--;
    s.timelineSeek(k);
    return { t: s.time(), hash: s.stateHash(), ordered, bytes: s.timelineBytes(), bound: s.timelineBound(), n: s.timelineLength() };
  }, original.t2);
  assert.equal(resumed.t, original.t2);
  assert.equal(resumed.hash, original.hash, 'the resumed run has the original bits at t2');
  assert.ok(resumed.ordered, 'the plots were cut at the resumed moment, not left with the old future');
  assert.ok(resumed.bytes <= resumed.bound, `${resumed.bytes} ≤ ${resumed.bound}`);
  assert.ok(resumed.n < 75, `a 0.4 MB bound keeps about 60 jello-5 frames (${resumed.n})`);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('phones: a two-finger pinch zooms the camera (a touch context of its own)', async () => {
  // The shared context has no touch: a phone's own, 390×844 with touch events.
  const phone = await launch({ hasTouch: true, isMobile: true, viewport: { width: 390, height: 844 } });
  try {
    const page = await open(phone, server.url, 'preset=jello-5');
    await page.waitForTimeout(300);
    const before = await camDistance(page);
    const cdp = await phone.newCDPSession(page);
    // Two fingers well above and below the body (a finger near a particle would pick it):
    // pinched together, the camera backs off; spread apart, it comes closer.
    const touch = (type, spread) =>
      cdp.send('Input.dispatchTouchEvent', {
        type,
        touchPoints: type === 'touchEnd' ? [] : [{ x: 195, y: 420 - spread, id: 0 }, { x: 195, y: 420 + spread, id: 1 }],
      });
    const gesture = async (from, to) => {
      await touch('touchStart', from);
      for (let k = 1; k <= 4; k++) await touch('touchMove', from + ((to - from) * k) / 4);
      await touch('touchEnd', 0);
      await page.waitForTimeout(100);
      return camDistance(page);
    };
    const pinched = await gesture(360, 210);
    assert.ok(pinched > 1.3 * before, `pinching zooms out: distance ${before} → ${pinched}`);
    const spread = await gesture(200, 360);
    assert.ok(spread < 0.8 * pinched, `spreading zooms in: distance ${pinched} → ${spread}`);
    assert.equal((await page.evaluate(() => window.softstep.app.sim.selection())).length, 0, 'a pinch selects nothing');
    await screenshot(page, 'playground-pinch');
    assert.deepEqual(page.softstepErrors, []);
  } finally {
    await phone.close();
  }
});
