// The position-based solvers' settings on the page: picking xpbd, pbd or soft-step shows the
// substeps, iterations, PBD stiffness and relax knobs (hidden for the force-based methods); a
// value typed there is the engine's setting (the sim reports it back, the URL records it), and a
// value the engine refuses shows its message and changes nothing. Headless Debian Chromium
// against web/dist; screenshot under target/web-tests/position-based.png. Compare mode runs rk4
// beside xpbd at 20 substeps on the same scene, the knobs reachable while any run substeps.
// Projective dynamics shows its own knob, its local–global iterations per step. xpbd's constraint
// solver (Gauss–Seidel, Jacobi, coloured Gauss–Seidel) is a menu there too.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { open, screenshot, server, context, useBrowser } from './harness.mjs';

useBrowser();

test('the substep knobs show for the position-based solvers and set the engine', async () => {
  const page = await open(context, server.url, 'preset=cloth-8&method=rk4');
  const shown = () => page.evaluate(() => !document.getElementById('position-based').hidden);
  assert.equal(await shown(), false, 'hidden under rk4');
  await page.selectOption('#method', 'xpbd');
  assert.equal(await shown(), true, 'shown under xpbd');
  await page.fill('#substeps', '37');
  await page.press('#substeps', 'Enter');
  await page.fill('#iterations', '3');
  await page.press('#iterations', 'Enter');
  const engine = () =>
    page.evaluate(() => {
      const s = window.softstep.app.sim;
      return { method: s.method(), substeps: s.substeps(), iterations: s.constraintIterations(), k: s.pbdStiffness(), relax: s.softStepRelax() };
    });
  assert.deepEqual(await engine(), { method: 'xpbd', substeps: 37, iterations: 3, k: 1, relax: true });
  assert.match(await page.evaluate(() => location.search), /substeps=37/);
  // The constraint solver: the engine's setting, in the URL, a new scene's own again.
  assert.equal(await page.evaluate(() => window.softstep.app.sim.constraintSolver()), 'gauss-seidel');
  await page.selectOption('#constraintSolver', 'jacobi');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.constraintSolver()), 'jacobi');
  assert.match(await page.evaluate(() => location.search), /constraintSolver=jacobi/);
  await page.click('#step');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.exploded()), false);
  await page.selectOption('#preset', 'cloth-16');
  assert.equal(await page.evaluate(() => window.softstep.app.sim.constraintSolver()), 'gauss-seidel', 'a new scene has its own solver');
  assert.doesNotMatch(await page.evaluate(() => location.search), /constraintSolver/);
  await page.selectOption('#method', 'xpbd');
  await page.fill('#substeps', '37');
  await page.press('#substeps', 'Enter');
  await page.fill('#iterations', '3');
  await page.press('#iterations', 'Enter');
  // The engine's check, the engine's message; the old value stays.
  await page.selectOption('#method', 'pbd');
  await page.fill('#pbdStiffness', '1.5');
  await page.press('#pbdStiffness', 'Enter');
  assert.match(await page.textContent('#error-text'), /pbd_stiffness: must be a number from 0 to 1/);
  assert.equal((await engine()).k, 1);
  await page.fill('#pbdStiffness', '0.25');
  await page.press('#pbdStiffness', 'Enter');
  await page.selectOption('#method', 'soft-step');
  await page.uncheck('#softStepRelax');
  assert.deepEqual(await engine(), { method: 'soft-step', substeps: 37, iterations: 3, k: 0.25, relax: false });
  await screenshot(page, 'position-based');
  await page.selectOption('#method', 'verlet');
  assert.equal(await shown(), false, 'hidden again under verlet');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('compare mode runs rk4 beside xpbd with 20 substeps, and the substep knobs stay reachable', async () => {
  const page = await open(context, server.url, 'preset=cloth-16&compare=rk4,xpbd&substeps=20');
  await page.waitForFunction(() => window.softstep.app.runs.length === 2, null, { timeout: 60000 });
  await page.waitForFunction(() => window.softstep.app.sim.time() > 1, null, { timeout: 60000 });
  const runs = await page.evaluate(() =>
    window.softstep.app.runs.map((r) => ({ method: r.sim.method(), substeps: r.sim.substeps(), exploded: r.sim.exploded() })),
  );
  assert.deepEqual(runs, [
    { method: 'rk4', substeps: 20, exploded: false },
    { method: 'xpbd', substeps: 20, exploded: false },
  ]);
  // The main run is rk4, but the compared xpbd substeps: its knobs are shown.
  assert.equal(await page.evaluate(() => !document.getElementById('position-based').hidden), true);
  await screenshot(page, 'compare-rk4-xpbd');
  assert.deepEqual(page.softstepErrors, []);
  await page.close();
});

test('projective dynamics shows its iterations knob (not the substep ones), sets the engine, shows its refusal, and a new scene has its own', async () => {
  const page = await open(context, server.url, 'preset=cloth-8&method=rk4');
  const shown = () =>
    page.evaluate(() => ['position-based', 'substep-knobs', 'projective-knob'].map((id) => !document.getElementById(id).hidden));
  assert.deepEqual(await shown(), [false, false, false], 'nothing under rk4');
  await page.selectOption('#method', 'projective-dynamics');
  assert.deepEqual(await shown(), [true, false, true], 'projective dynamics: its iterations only');
  assert.equal(await page.inputValue('#projectiveIterations'), '10', "the engine's default");
  await page.fill('#projectiveIterations', '25');
  await page.press('#projectiveIterations', 'Enter');
  const iterations = () => page.evaluate(() => window.softstep.app.sim.projectiveIterations());
  assert.equal(await iterations(), 25);
  assert.match(await page.evaluate(() => location.search), /projectiveIterations=25/);
  await page.fill('#projectiveIterations', '0');
  await page.press('#projectiveIterations', 'Enter');
  assert.match(await page.textContent('#error-text'), /projective_iterations: must be a whole number from 1 to 10000, got 0/);
  assert.equal(await iterations(), 25, 'a refused value changes nothing');
  await screenshot(page, 'projective-iterations');
  await page.selectOption('#method', 'xpbd');
  assert.deepEqual(await shown(), [true, true, false], 'xpbd: the substep knobs only');
  // A new scene runs with its own settings: no iterations carried over.
  await page.selectOption('#preset', 'box-good');
  await page.waitForTimeout(100);
  assert.equal(await iterations(), 10);
  assert.doesNotMatch(await page.evaluate(() => location.search), /projectiveIterations/);
  await page.close();
});
