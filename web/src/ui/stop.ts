// Why the simulation stopped, and what to do about it. Two different things, two panels:
//   Kaboom   the energy audit flagged an explosion (energy from nowhere, an overstretched spring, a
//            non-finite state). The panel names what tripped, then runs the engine's diagnosis
//            (the CLI's `softstep diagnose`) in a worker on the last good checkpoint, and offers
//            only the remedies whose own trial ran clean: the step it found stable, another
//            method, stiffer springs. "Keep going" lets it blow: the run goes on past the verdict
//            (the plots keep its marker) until a value is no longer finite.
//   failure  the integrator could not go on (an adaptive method cannot meet its tolerance even at
//            its smallest step, an implicit method's inner solve does not converge): not an
//            explosion, the last good state is kept; loosen the tolerance or halve the step,
//            switch method, reset.
// Either pauses the page. In compare mode a stopped run freezes and the legend says why.
import { explosionFrom, stopped, type Explosion, type Failure } from '../engine';
import { Diagnoser, replay, type Action, type Diagnosis, type Replay } from '../engine/diagnose';
import type { Params } from '../engine/params';
import type { App } from './app';
import { $, fixed, message, num, percent } from './dom';

/** Loosening multiplies both tolerances by this… */
const LOOSEN = 100;
/** …and goes at least this far: per-step errors below about 1e-10 relative are round-off, which
 *  no step size removes. */
const MIN_LOOSENED_RTOL = 1e-10;
const MIN_LOOSENED_ATOL = 1e-13;

/** The Kaboom panel's remedy buttons, each shown only when the diagnosis saw it work. */
const REMEDY_BUTTONS = ['kaboom-halve', 'kaboom-step', 'kaboom-rk4', 'kaboom-implicit', 'kaboom-adaptive', 'kaboom-stiffer'];

/** The button of a method remedy. */
const METHOD_BUTTON: Record<string, string> = {
  rk4: 'kaboom-rk4',
  'implicit-euler': 'kaboom-implicit',
  'dormand-prince': 'kaboom-adaptive',
};

/** What tripped the detector, in words, with its numbers. */
export function tripped(e: Explosion): string {
  const r = e.reason;
  // Every number through num/fixed: a non-finite state writes null for them in the JSON.
  if (r.kind === 'energy-injection' && typeof r.injected === 'number' && typeof r.scale === 'number')
    return `${num(r.injected, 3)} J of energy appeared from nowhere (${percent((100 * r.injected) / r.scale)} of the scene's energy scale, ${num(r.scale, 3)} J)`;
  const what = e.message.replace(/^explosion at t = [^:]*: /, '');
  if (r.kind === 'non-finite') return `${what} (the energy is no longer a finite number)`;
  return what;
}

export class StopPanel {
  private readonly diagnoser = new Diagnoser();
  /** The last diagnosis shown (tests and the page read it), with the replay it covered. */
  diagnosis: { replay: Replay; result: Diagnosis | null; error: string | null } | null = null;
  /** True after "Keep going": the run goes on past its verdict, the view keeps the body in sight. */
  blowing = false;

  constructor(private readonly app: App) {
    this.bind();
  }

  /** Pauses and shows the panel when the (single) run has stopped; true when it has. */
  check(): boolean {
    const app = this.app;
    if (app.runs.length !== 1 || this.showing()) return false;
    const why = stopped(app.sim);
    if (!why) return false;
    app.running = false;
    if ('explosion' in why) this.showKaboom(why.explosion);
    else this.showFailure(why.failure);
    app.panels.sync();
    return true;
  }

  /** True while either panel is up. */
  showing(): boolean {
    return !$('kaboom').hidden || !$('failure').hidden;
  }

  /** Hides both panels and ends a diagnosis still running (a new scene, a remedy, a reset). */
  hide(): void {
    $('kaboom').hidden = true;
    $('failure').hidden = true;
    this.diagnoser.cancel();
    $('kaboom-stop-diagnosis').hidden = true;
    this.blowing = false;
  }

  /** Lets the stopped runs step again (after a remedy changed the step, tolerance or method). */
  resume(): void {
    const app = this.app;
    for (const r of app.runs) r.sim.clearExplosion();
    this.hide();
    app.running = true;
    app.panels.sync();
    app.writeUrl();
  }

  private showKaboom(e: Explosion): void {
    const app = this.app;
    // After "Keep going" the run stops only when a value is no longer finite; the verdict it ran
    // past is the one to explain.
    const passed = explosionFrom(app.sim.passedExplosionJson());
    const verdict = passed ?? e;
    const head = `${verdict.method} at step h = ${num(verdict.max_step)} s exploded at t = ${fixed(verdict.time, 2)} s: ${tripped(verdict)}.`;
    $('kaboom-text').textContent = passed
      ? `The run you let go on is no longer finite at t = ${fixed(e.time, 2)} s and stops there (the last finite state is shown). ${head}`
      : `${head} The simulation is paused.`;
    if (!passed) for (const p of Object.values(app.plots)) p.mark('Kaboom');
    else for (const p of Object.values(app.plots)) p.mark('non-finite');
    for (const id of REMEDY_BUTTONS) $(id).hidden = true;
    // Only a finite state can go on (the engine refuses the rest).
    $('kaboom-keep').hidden = passed !== null || e.reason.kind === 'non-finite';
    $('kaboom').hidden = false;
    this.diagnose(verdict.time);
  }

  /** Runs the engine's diagnosis of the run on screen up to `stoppedAt` and shows its verdict. */
  private diagnose(stoppedAt: number): void {
    const app = this.app;
    const sim = app.sim;
    const r = replay(sim, stoppedAt);
    const generation = app.generation;
    this.diagnosis = { replay: r, result: null, error: null };
    $('kaboom-diagnosis').textContent =
      `Diagnosing: the engine replays this run from its checkpoint at t = ${fixed(r.from, 2)} s for ${fixed(r.duration, 1)} s at h, h/2, h/4 … ` +
      'and tries other methods and stiffer springs, in the background.';
    const current = this.diagnosis;
    const started = performance.now();
    const lead = $('kaboom-diagnosis').textContent;
    // The page keeps drawing meanwhile; the panel counts the seconds, and the user may stop it.
    const tick = window.setInterval(() => {
      if (this.diagnosis !== current || !this.diagnoser.busy()) return window.clearInterval(tick);
      $('kaboom-diagnosis').textContent = `${lead} ${fixed((performance.now() - started) / 1000, 0)} s so far.`;
    }, 1000);
    $('kaboom-stop-diagnosis').hidden = false;
    const done = () => {
      window.clearInterval(tick);
      $('kaboom-stop-diagnosis').hidden = true;
    };
    this.diagnoser
      .run(sim, r)
      .then((d) => {
        if (this.diagnosis !== current || app.generation !== generation) return;
        done();
        current.result = d;
        $('kaboom-diagnosis').textContent = verdictText(d, r);
        this.offer(d);
      })
      .catch((err) => {
        if (this.diagnosis !== current || app.generation !== generation) return;
        done();
        current.error = message(err);
        $('kaboom-diagnosis').textContent = `The diagnosis could not run: ${current.error}.`;
      });
  }

  /** Shows the remedies the diagnosis saw work, and only those. */
  private offer(d: Diagnosis): void {
    for (const remedy of d.remedies) {
      const a = remedy.action;
      if (a.kind === 'step') {
        // The column's "halve the step" when the half step ran clean; else the step found.
        const halve = a.dt >= d.dt / 2;
        $('kaboom-halve').hidden = !halve;
        const step = $('kaboom-step');
        step.hidden = halve;
        step.textContent = `Use a step of ${num(a.dt, 3)} s`;
      } else if (a.kind === 'method' && METHOD_BUTTON[a.method]) {
        $(METHOD_BUTTON[a.method]).hidden = false;
      } else if (a.kind === 'stiffer') {
        const b = $('kaboom-stiffer');
        b.textContent = `Springs ${num(a.factor)}× stiffer`;
        b.hidden = false;
      }
    }
  }

  private showFailure(f: Failure): void {
    const at = `t = ${fixed(f.time, 4)} s`;
    let what: string;
    let remedy: string;
    switch (f.kind) {
      case 'step-size-underflow': {
        const times = f.detail.error === null ? 'infinitely many times' : `${num(f.detail.error)} times`;
        what =
          `${f.method} cannot meet its tolerance (rtol ${num(f.rtol)}, atol ${num(f.atol)}) even at its smallest step, ` +
          `h = ${num(f.detail.h)} s: the error estimate stays ${times} the tolerance.`;
        remedy = 'Loosen the tolerance, or switch to a method with a fixed step.';
        break;
      }
      case 'solver-failed':
        what =
          `${f.method}'s inner linear solve did not converge: relative residual ${num(f.detail.residual)} after ` +
          `${f.detail.iterations} iterations (tolerance ${num(f.detail.tolerance)}) at step h = ${num(f.max_step)} s.`;
        remedy = 'Halve the step, or switch method.';
        break;
      case 'budget-exhausted':
        what = `${f.method} used up its step budget (${f.detail.steps} of ${f.detail.budget} steps).`;
        remedy = 'Loosen the tolerance, or switch method.';
        break;
      default:
        what = `${f.method}: ${f.error}.`;
        remedy = 'Halve the step, or switch method.';
    }
    $('failure-text').textContent =
      `${what} The motion was sound up to here: the simulation is paused at its last good state, ${at}. ${remedy}`;
    $('failure-engine').textContent = f.message;
    // Only the remedies that fit: tolerances matter to adaptive methods (and budgets), the step
    // to the rest.
    const tolerance = f.adaptive && (f.kind === 'step-size-underflow' || f.kind === 'budget-exhausted');
    $('failure-loosen').hidden = !tolerance;
    $('failure-halve').hidden = tolerance;
    $('failure-rk4').hidden = f.method === 'rk4';
    $('failure').hidden = false;
  }

  /** "Keep going": the run goes on past the verdict, which stays marked on the plots. */
  private keepGoing(): void {
    const app = this.app;
    if (!app.sim.keepGoing()) return;
    $('kaboom').hidden = true;
    this.diagnoser.cancel();
    $('kaboom-stop-diagnosis').hidden = true;
    this.blowing = true;
    app.running = true;
    app.panels.sync();
  }

  private bind(): void {
    const app = this.app;
    // A Kaboom remedy restarts from the checkpoint its trial ran clean from (the state at the
    // explosion may already be past saving: a spring stretched 10× stays so whatever the step).
    const remedy = (change: () => Partial<Params> | null) => () => {
      if (app.runs.length > 1) return;
      const c = change();
      if (!c) return;
      app.sim.restoreCheckpoint();
      if (app.setParam(c)) this.resume();
    };
    const action = <K extends Action['kind']>(kind: K) =>
      this.diagnosis?.result?.remedies.map((r) => r.action).find((a): a is Extract<Action, { kind: K }> => a.kind === kind);
    $('kaboom-halve').addEventListener('click', remedy(() => ({ maxStep: app.sim.maxStep() / 2 })));
    $('kaboom-step').addEventListener(
      'click',
      remedy(() => {
        const a = action('step');
        return a ? { maxStep: a.dt } : null;
      }),
    );
    $('kaboom-rk4').addEventListener('click', remedy(() => ({ method: 'rk4' })));
    $('kaboom-implicit').addEventListener('click', remedy(() => ({ method: 'implicit-euler' })));
    $('kaboom-adaptive').addEventListener('click', remedy(() => ({ method: 'dormand-prince' })));
    $('kaboom-stiffer').addEventListener(
      'click',
      remedy(() => {
        const a = action('stiffer');
        return a ? { stiffness: a.factor * app.sim.springStiffness() } : null;
      }),
    );
    $('kaboom-keep').addEventListener('click', () => this.keepGoing());
    $('kaboom-stop-diagnosis').addEventListener('click', () => {
      this.diagnoser.cancel();
      $('kaboom-stop-diagnosis').hidden = true;
      if (this.diagnosis && !this.diagnosis.result) {
        this.diagnosis.error = 'stopped by the user';
        $('kaboom-diagnosis').textContent = 'Diagnosis stopped: no remedy is proven. Reset, or keep going.';
      }
    });
    $('kaboom-reset').addEventListener('click', () => app.reset());
    // A failed integrator resumes from its last good state, which it kept.
    const resume = (change: () => Partial<Params>) => () => {
      if (app.runs.length > 1 && 'method' in change()) return;
      if (app.setParam(change())) this.resume();
    };
    $('failure-loosen').addEventListener(
      'click',
      resume(() => ({
        rtol: Math.max(app.sim.rtol() * LOOSEN, MIN_LOOSENED_RTOL),
        atol: Math.max(app.sim.atol() * LOOSEN, MIN_LOOSENED_ATOL),
      })),
    );
    $('failure-halve').addEventListener('click', resume(() => ({ maxStep: app.sim.maxStep() / 2 })));
    $('failure-rk4').addEventListener('click', resume(() => ({ method: 'rk4' })));
    $('failure-reset').addEventListener('click', () => app.reset());
  }
}

/** The diagnosis in words: its verdict, what the trials saw, and what to look at. */
export function verdictText(d: Diagnosis, r: Replay): string {
  const at = (t: number | null) => (t === null ? '' : ` at t = ${fixed(r.from + t, 2)} s`);
  const first = d.trials[0];
  const replayed = `Replayed from t = ${fixed(r.from, 2)} s`;
  switch (d.verdict) {
    case 'numerical-instability': {
      const h = d.largest_stable_step;
      return (
        `Smaller steps fix it: the integrator at this step is to blame. ${replayed}, h = ${num(d.dt)} s explodes again${at(first.exploded_at)}; ` +
        `the largest stable step found is ≈ ${num(h, 3)} s (${fixed(d.duration, 1)} s clean).${restart(d, r)}`
      );
    }
    case 'not-fixed-by-smaller-steps': {
      const last = d.trials[d.trials.length - 1];
      const none = d.remedies.length === 0 ? ' None of the remedies tried (other methods, springs 4× stiffer) ran clean either.' : '';
      return (
        `Not fixed by smaller steps: the scene itself is coming apart, not the integrator. ${replayed}, even h = ${num(last.dt, 3)} s stops` +
        `${at(last.exploded_at ?? last.failed_at)} (${last.reason ?? 'stopped'}). Look at the scene: stiffer springs, lighter particles, ` +
        `more pins or weaker forces.${none}${restart(d, r)}`
      );
    }
    case 'integrator-failed':
      return `${replayed}, the run does not explode but its integrator cannot go on${at(first.failed_at)} (${first.reason ?? ''}).`;
    case 'stable':
      return (
        `${replayed} at the same step, the run did not explode in ${fixed(d.duration, 1)} s: the explosion came from something the ` +
        'replay does not have (a mouse drag, a force held on a particle, the frame-by-frame step sizes). No remedy is proven; Reset, or keep going.'
      );
  }
}

/** Where the remedies offered restart: the checkpoint their trials ran clean from. */
function restart(d: Diagnosis, r: Replay): string {
  return d.remedies.length ? ` Each remedy offered ran clean from there, and restarts from t = ${fixed(r.from, 2)} s.` : '';
}
