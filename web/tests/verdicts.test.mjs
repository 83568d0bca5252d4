// The detector's word, and what the page does with it. After a Kaboom the panel runs the engine's
// diagnosis (the CLI's `softstep diagnose`) in a worker on the last good checkpoint and offers only
// the remedies whose own trial ran clean: when the integrator is to blame, a smaller step (and other
// methods); when the physics is (a spring stretched apart at any step), never a smaller step and
// never the method already running. "Keep going" lets it blow: the run goes on past the verdict,
// whose marker stays on the plots, and stops cleanly once a value is no longer finite. Headless
// Debian Chromium against web/dist; screenshots under target/web-tests/verdict-*.png.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { execFileSync, spawnSync } from 'node:child_process';
import { readFile, writeFile } from 'node:fs/promises';
import { join } from 'node:path';
import { open, screenshot, server, context, useBrowser, ROOT, SHOTS } from './harness.mjs';

useBrowser();

/** Waits for the Kaboom panel's diagnosis and returns it. */
async function diagnosis(page) {
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 60000 });
  await page.waitForFunction(() => window.softstep.app.stops.diagnosis?.result || window.softstep.app.stops.diagnosis?.error, null, {
    timeout: 120000,
  });
  return page.evaluate(() => window.softstep.app.stops.diagnosis);
}

/** Which of the Kaboom panel's buttons show. */
const buttons = (page) =>
  page.evaluate(() =>
    Object.fromEntries(
      ['halve', 'step', 'rk4', 'implicit', 'adaptive', 'stiffer', 'keep', 'reset'].map((k) => [k, !document.getElementById(`kaboom-${k}`).hidden]),
    ),
  );

/** Opens a scene made in the page from a preset with `change` applied to its JSON. */
async function openVariant(page, preset, change, origin) {
  const ok = await page.evaluate(
    ({ preset, change, origin }) => {
      const sim = window.softstep.engine.Sim.fromPreset(preset);
      const scene = JSON.parse(sim.toSceneJson());
      sim.free();
      Object.assign(scene.environment, change.environment ?? {});
      Object.assign(scene.simulation, change.simulation ?? {});
      return window.softstep.app.open({ kind: 'json', text: JSON.stringify(scene), origin });
    },
    { preset, change, origin },
  );
  assert.equal(ok, true, `${origin} loads`);
}

test('reproduction 3: when the physics is at fault the panel says so and offers no smaller step and no RK4 on RK4', async () => {
  // A pendulum under 600 m/s² with no walls stretches its spring past 10× at any step: the
  // diagnosis must say "not fixed by smaller steps", and the only remedy that ran clean is stiffer
  // springs.
  const page = await open(context, server.url, 'preset=pendulum');
  await openVariant(page, 'pendulum', { environment: { gravity: [0, -600, 0], box: null } }, 'heavy-pendulum.json');
  const d = await diagnosis(page);
  await screenshot(page, 'verdict-physics');
  assert.equal(d.error, null);
  assert.equal(d.result.verdict, 'not-fixed-by-smaller-steps');
  assert.match(await page.textContent('#kaboom-text'), /spring 0 stretched to [\d.]+ times its rest length/);
  assert.match(await page.textContent('#kaboom-diagnosis'), /Not fixed by smaller steps/);
  const shown = await buttons(page);
  assert.deepEqual(
    { halve: shown.halve, step: shown.step, rk4: shown.rk4, stiffer: shown.stiffer },
    { halve: false, step: false, rk4: false, stiffer: true },
    'no smaller step, no switch to the method running; the stiffer springs that held',
  );
  // The remedy offered is the one the diagnosis saw hold.
  await page.click('#kaboom-stiffer');
  const t0 = await page.evaluate(() => window.softstep.app.sim.time());
  await page.waitForFunction((t0) => window.softstep.app.sim.time() > t0 + 3, t0, { timeout: 30000 });
  assert.equal(await page.evaluate(() => window.softstep.app.sim.exploded()), false, 'springs 4× stiffer hold');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('reproduction 3: when the integrator is at fault the panel says smaller steps fix it and offers what held', async () => {
  const page = await open(context, server.url, 'preset=gona-blow&method=euler');
  const d = await diagnosis(page);
  await screenshot(page, 'verdict-numerical');
  assert.equal(d.result.verdict, 'numerical-instability');
  assert.ok(d.result.largest_stable_step > 0.005 && d.result.largest_stable_step < 0.01, `${d.result.largest_stable_step}`);
  assert.equal(d.replay.from, 0, 'replayed from the scene start: no edit was made');
  assert.match(await page.textContent('#kaboom-diagnosis'), /Smaller steps fix it.*largest stable step found is ≈ 0\.00\d+ s/);
  const shown = await buttons(page);
  assert.deepEqual(
    { halve: shown.halve, step: shown.step, rk4: shown.rk4, implicit: shown.implicit, adaptive: shown.adaptive, stiffer: shown.stiffer },
    { halve: true, step: false, rk4: true, implicit: true, adaptive: true, stiffer: false },
  );
  await page.close();
});

test('reproduction 5: "Keep going" lets it blow past the verdict, marks the plots, and stops cleanly when non-finite', async () => {
  // gona-blow-2 under euler with no walls: nothing bounds the growth, so the state overflows.
  const page = await open(context, server.url, 'preset=gona-blow-2');
  await openVariant(page, 'gona-blow-2', { environment: { box: null }, simulation: { integrator: 'euler' } }, 'no-walls.json');
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 60000 });
  const at = await page.evaluate(() => window.softstep.app.sim.time());
  const camera = () =>
    page.evaluate(() => {
      const { camera, controls } = window.softstep.app.view;
      const x = window.softstep.engine.positions(window.softstep.app.sim);
      let lo = Infinity;
      for (let i = 1; i < x.length; i += 3) lo = Math.min(lo, x[i]);
      return { t: controls.target.toArray(), d: camera.position.distanceTo(controls.target), lowest: lo };
    });
  const c0 = await camera();
  // The camera's lowest target and its distance, frame by frame from here: an Euler explosion
  // falls, then flies apart every way (its bounding box's centre comes back up once the spread
  // dwarfs the fall), and a loaded machine draws few frames of the fall.
  await page.evaluate(() => {
    const { camera, controls } = window.softstep.app.view;
    window.__lowestTarget = Infinity;
    window.__closest = Infinity;
    const watch = () => {
      window.__lowestTarget = Math.min(window.__lowestTarget, controls.target.y);
      window.__closest = Math.min(window.__closest, camera.position.distanceTo(controls.target));
      requestAnimationFrame(watch);
    };
    requestAnimationFrame(watch);
  });
  await page.click('#kaboom-keep');
  const after = await page.evaluate(() => ({
    running: window.softstep.app.running,
    hidden: document.getElementById('kaboom').hidden,
    markers: window.softstep.app.plots.energy.markers.map((m) => m.label),
  }));
  assert.deepEqual(after, { running: true, hidden: true, markers: ['Kaboom'] });
  await page.waitForFunction((at) => window.softstep.app.sim.time() > at + 0.5, at, { timeout: 30000 });
  await screenshot(page, 'verdict-keep-going');
  await page.waitForFunction((y) => {
    const x = window.softstep.engine.positions(window.softstep.app.sim);
    for (let i = 1; i < x.length; i += 3) if (x[i] < y - 20) return true;
    return false;
  }, c0.lowest, { timeout: 30000 });
  // The body falls away with nothing to stop it: the camera goes with it (a frame or more later on
  // a loaded machine) and backs off to keep it in sight, never closing in.
  await page
    .waitForFunction((y) => window.__lowestTarget < y - 5, c0.t[1], { timeout: 30000 })
    .catch(() => {});
  const seen = await page.evaluate(() => ({ lowest: window.__lowestTarget, closest: window.__closest }));
  assert.ok(seen.lowest < c0.t[1] - 5, `the camera follows the falling body: target y ${c0.t[1]} → lowest ${seen.lowest}`);
  assert.ok(seen.closest >= c0.d * (1 - 1e-9), `the camera never closes in: ${c0.d} → ${seen.closest}`);
  // On, at many steps a frame so the overflow comes soon. The next stop must be the non-finite one
  // (no second Kaboom for the energy or the stretch the verdict already named).
  await page.evaluate(() => window.softstep.app.setParam({ stepsPerFrame: 2000 }));
  await page.waitForSelector('#kaboom:not([hidden])', { timeout: 120000 });
  await screenshot(page, 'verdict-non-finite');
  const end = await page.evaluate(() => {
    const s = window.softstep.app.sim;
    const x = window.softstep.engine.positions(s);
    return {
      reason: JSON.parse(s.explosionJson()).reason.kind,
      finite: Array.from(x).every(Number.isFinite),
      keep: !document.getElementById('kaboom-keep').hidden,
      text: document.getElementById('kaboom-text').textContent,
      markers: window.softstep.app.plots.energy.markers.map((m) => m.label),
      frames: window.softstep.app.loop.frames,
    };
  });
  assert.equal(end.reason, 'non-finite');
  assert.equal(end.finite, true, 'the last finite state is what is drawn');
  assert.equal(end.keep, false, 'a non-finite state cannot go on');
  assert.match(end.text, /no longer finite/);
  assert.match(end.text, /exploded at t = /, 'the verdict it ran past is named');
  assert.ok(end.markers.includes('non-finite'), end.markers.join());
  // The page lives on, and Reset recovers.
  await page.waitForFunction((f) => window.softstep.app.loop.frames > f + 10, end.frames, { timeout: 10000 });
  await page.click('#kaboom-reset');
  const t0 = await page.evaluate(() => window.softstep.app.sim.time());
  await page.waitForFunction((t0) => window.softstep.app.sim.time() > t0 + 0.2, t0, { timeout: 10000 });
  assert.equal(await page.evaluate(() => window.softstep.app.loop.errors), 0);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('the diagnosis of a run edited mid-way replays from the edit, not from the start', async () => {
  // box-good under euler is stable; ks 400 at t ≈ 1 s makes it explode. The checkpoint is the edit.
  const page = await open(context, server.url, 'preset=box-good&method=euler');
  await page.waitForFunction(() => window.softstep.app.sim.time() >= 1, null, { timeout: 30000 });
  const editedAt = await page.evaluate(() => {
    window.softstep.app.setParam({ stiffness: 400 });
    return window.softstep.app.sim.time();
  });
  const d = await diagnosis(page);
  assert.ok(Math.abs(d.replay.from - editedAt) < 0.05, `checkpoint ${d.replay.from}, edit at ${editedAt}`);
  assert.equal(d.result.verdict, 'numerical-instability');
  assert.equal(d.result.trials[0].exploded_at !== null, true, 'the replay explodes again at the step that exploded');
  await page.close();
});

// The page and the CLI must give the same verdict for the same scene, method and step. The page's
// side is the frame loop's own call (sim.advance, fixed steps, frames of 0.1 s simulated) and the
// panel it would show (Kaboom, failure, or none); the CLI's is `softstep run --json`. The table is
// docs/verdicts.md (UPDATE_VERDICTS=1 rewrites it).
const cli = process.env.SOFTSTEP_CLI;
const VERDICT_SECONDS = 20;
test('the page and `softstep run` give the same verdict for every file preset under euler, midpoint and rk4', { skip: cli ? false : 'SOFTSTEP_CLI not set (no CLI built)' }, async () => {
  const page = await open(context, server.url, 'preset=drag');
  await page.evaluate(() => (window.softstep.app.halted = true));
  const scenes = execFileSync(cli, ['scenes'], { encoding: 'utf8' })
    .match(/^Kept as files under scenes\/: (.*)$/m)[1]
    .split(',')
    .map((s) => s.trim());
  const rows = [];
  const disagree = [];
  const verdict = (v) => (v.kind === 'stable' ? 'stable' : `${v.kind} at ${v.at.toFixed(2)} s (${v.reason})`);
  for (const scene of scenes) {
    for (const method of ['euler', 'midpoint', 'rk4']) {
      const got = await page.evaluate(
        ({ scene, method, seconds }) => {
          const { Sim, stopped } = window.softstep.engine;
          const sim = Sim.fromPreset(scene);
          const dt = sim.maxStep();
          sim.setMethod(method);
          sim.setFixedStep(true);
          sim.setTimeScale(1);
          while (sim.time() < seconds - 1e-9 && !stopped(sim)) sim.advance(Math.min(0.1, seconds - sim.time()), 1000000);
          const why = stopped(sim);
          const r = { dt, v: { kind: 'stable' } };
          if (why && 'explosion' in why) r.v = { kind: 'Kaboom', at: why.explosion.time, reason: why.explosion.reason.kind };
          else if (why) r.v = { kind: 'failed', at: why.failure.time, reason: why.failure.kind };
          sim.free();
          return r;
        },
        { scene, method, seconds: VERDICT_SECONDS },
      );
      const out = spawnSync(cli, ['run', scene, '--integrator', method, '--dt', String(got.dt), '--duration', String(VERDICT_SECONDS), '--json'], { encoding: 'utf8' });
      assert.ok(out.status === 0 || out.status === 3, `softstep run ${scene}: exit ${out.status}: ${out.stderr}`);
      const r = JSON.parse(out.stdout);
      const want = r.exploded
        ? { kind: 'Kaboom', at: r.exploded_at, reason: r.explosion_reason.kind }
        : r.failed
          ? { kind: 'failed', at: r.failed_at, reason: 'failure' }
          : { kind: 'stable' };
      const same = got.v.kind === want.kind && (want.kind === 'stable' || Math.abs(got.v.at - want.at) <= 1.5 * got.dt);
      if (!same) disagree.push(`${scene} ${method}: page ${verdict(got.v)} vs CLI ${verdict(want)}`);
      rows.push(`| ${scene} | ${method} | ${got.dt} | ${verdict(got.v)} | ${verdict(want)} |`);
    }
  }
  await page.close();
  const table = ['| scene | method | step (s) | page | `softstep run` |', '|---|---|---|---|---|', ...rows].join('\n');
  await writeFile(join(SHOTS, 'verdict-table.md'), table + '\n');
  console.log(table);
  assert.deepEqual(disagree, [], 'the page and the CLI disagree');
  const doc = join(ROOT, 'docs', 'verdicts.md');
  const text = await readFile(doc, 'utf8');
  const start = text.indexOf('| scene | method |');
  const end = text.indexOf('\n\n', start);
  const current = text.slice(start, end === -1 ? undefined : end).trim();
  if (process.env.UPDATE_VERDICTS === '1') await writeFile(doc, text.slice(0, start) + table + (end === -1 ? '\n' : text.slice(end)));
  else assert.equal(current, table, 'docs/verdicts.md is out of date: run the web tests with UPDATE_VERDICTS=1');
});

test('reproduction 4: a user force of 1e200 held on a particle never kills the page, and the diagnosis does not blame the step', async () => {
  const page = await open(context, server.url, 'preset=box-good&method=rk4');
  await page.fill('#userForce', '1e200');
  await page.dispatchEvent('#userForce', 'change');
  // Keys reach the page from the view (a click on empty space there also clears the selection, so
  // the particle is selected after it).
  await page.mouse.click(5, 700);
  await page.evaluate(() => window.softstep.app.sim.select(0, false));
  await page.keyboard.down('ArrowRight');
  const d = await diagnosis(page);
  await page.keyboard.up('ArrowRight');
  await screenshot(page, 'verdict-user-force');
  const shown = await page.evaluate(() => ['kaboom-text', 'kaboom-diagnosis'].map((id) => document.getElementById(id).textContent));
  for (const text of [...shown, await page.textContent('#status')]) {
    assert.ok(!/null|undefined|NaN%|e\+\d/.test(text), `readable numbers: ${text}`);
  }
  // The replay has no held force: it runs clean, and the panel says the step is not to blame.
  assert.equal(d.result.verdict, 'stable');
  assert.match(shown[1], /did not explode/);
  assert.deepEqual(await buttons(page), { halve: false, step: false, rk4: false, implicit: false, adaptive: false, stiffer: false, keep: false, reset: true }, 'a non-finite state cannot go on');
  const frames = await page.evaluate(() => window.softstep.app.loop.frames);
  await page.waitForFunction((f) => window.softstep.app.loop.frames > f + 10, frames, { timeout: 10000 });
  await page.click('#kaboom-reset');
  const t0 = await page.evaluate(() => window.softstep.app.sim.time());
  await page.waitForFunction((t0) => window.softstep.app.sim.time() > t0 + 0.5, t0, { timeout: 10000 });
  assert.equal(await page.evaluate(() => window.softstep.app.sim.exploded()), false);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('a long diagnosis counts its seconds while the page draws, and the user can stop it', async () => {
  // cloth-32 with springs of 0.01 N/m tears apart at any step: the halvings down to h/256 take a
  // while.
  const page = await open(context, server.url, 'preset=cloth-32&stiffness=0.01');
  await page.waitForSelector('#kaboom-stop-diagnosis:not([hidden])', { timeout: 60000 });
  await page.waitForFunction(() => /\d+ s so far/.test(document.getElementById('kaboom-diagnosis').textContent), null, { timeout: 20000 });
  const frames = await page.evaluate(() => window.softstep.app.loop.frames);
  await page.waitForFunction((f) => window.softstep.app.loop.frames > f + 10, frames, { timeout: 10000 });
  await page.click('#kaboom-stop-diagnosis');
  assert.match(await page.textContent('#kaboom-diagnosis'), /Diagnosis stopped/);
  assert.equal(await page.isHidden('#kaboom-stop-diagnosis'), true);
  await page.click('#kaboom-reset');
  assert.equal(await page.isHidden('#kaboom'), true);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('the ωh meter predicts the explosion before it happens and follows the method and step', async () => {
  const page = await open(context, server.url, 'preset=gona-blow');
  const read = () => page.evaluate(() => ({ text: document.getElementById('omega-h-text').textContent, value: document.getElementById('omega-h-meter').value }));
  let m = await read();
  await screenshot(page, 'verdict-omega-h');
  assert.match(m.text, /euler explodes above h = 0\.005\d* s — this step is 1\.\d+× too large/);
  assert.ok(m.value > 1, `${m.value}`);
  await page.fill('#maxStep', '0.005');
  await page.press('#maxStep', 'Enter');
  m = await read();
  assert.match(m.text, /euler is stable below h = 0\.005\d* s/);
  await page.selectOption('#method', 'rk4');
  m = await read();
  assert.match(m.text, /rk4 is stable below h = 0\.26\d* s/);
  await page.selectOption('#method', 'implicit-euler');
  assert.match((await read()).text, /implicit-euler is stable at every step; it keeps/);
  await page.selectOption('#preset', 'pendulum');
  await page.waitForFunction(() => window.softstep.app.sim.name === 'pendulum');
  await page.selectOption('#method', 'euler');
  assert.match((await read()).text, /euler is unstable on it at every step/);
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});
