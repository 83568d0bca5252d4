// The frame loop: once a frame, each run advances by the frame's wall-clock time within a work
// budget. The engine paces the steps (World::advance: the clock × time scale, fixed steps, or the
// steps per frame) and stops at an explosion or a failed integrator; the page only measures the
// cost, slows simulated time when a frame would cost more than the budget, and draws.
import { positions } from '../engine';
import type { App } from './app';
import { $, message } from './dom';

/** Milliseconds of simulation a frame may use; past it, simulated time slows down. */
export const FRAME_BUDGET_MS = 8;
/** Never take more steps than this in one frame, whatever the measured cost. */
export const MAX_STEPS_PER_FRAME = 2000;
/** Longest wall-clock frame simulated (a background tab does not bank up seconds). */
const MAX_FRAME_SECONDS = 0.1;

export class FrameLoop {
  /** Measured cost of one step (all runs), ms; adapts the step budget. */
  msPerStep = 0.01;
  /** Simulated over requested time, smoothed: < 1 when the budget cuts frames short. */
  realTime = 1;
  /** Wall time the page lost to its own stalls (frames longer than MAX_FRAME_SECONDS, whose excess
   *  is dropped, not simulated), as a fraction of wall time, smoothed over about 2 s (a single
   *  slow frame — a shader compiling, a tab switch — is not a stalling page): the other reason
   *  simulated time can fall behind, not the step budget's doing. */
  stalled = 0;
  fps = 60;
  /** Simulation ms a frame, smoothed. */
  simMs = 0;
  /** Set to stop the loop for good. */
  halted = false;
  /** Frames drawn (or attempted) since the page started. */
  frames = 0;
  /** Exceptions caught in the frame loop since the page started. */
  errors = 0;
  private lastFrame = 0;

  constructor(private readonly app: App) {}

  start(): void {
    const frame = (now: number) => {
      if (this.halted) return;
      // The next frame is asked for first: nothing a frame throws can stop the loop.
      requestAnimationFrame(frame);
      this.frame(now);
    };
    requestAnimationFrame(frame);
  }

  /** The frame's budget, ms (`budgetMs=` in the URL, else FRAME_BUDGET_MS). */
  budgetMs(): number {
    const b = this.app.params.budgetMs;
    return b && b > 0 ? b : FRAME_BUDGET_MS;
  }

  /** One frame; an exception is caught and shown in the page's error line, and the loop goes on
   *  (Reset or another scene recovers). */
  frame(now: number): void {
    this.frames++;
    try {
      this.run(now);
    } catch (e) {
      this.errors++;
      this.showError(e);
    }
  }

  /** Hides the frame loop's error line (a new scene). */
  clearError(): void {
    $('loop-error').hidden = true;
  }

  private showError(e: unknown): void {
    try {
      const el = $('loop-error');
      el.textContent = `A frame failed: ${message(e)}. The page goes on; Reset or another scene starts afresh.`;
      el.hidden = false;
      console.error(e);
    } catch {
      // Nothing more to show it with.
    }
  }

  private run(now: number): void {
    const app = this.app;
    // The frame's wall time, measured; the simulation is asked for at most MAX_FRAME_SECONDS of it
    // (a long stall is dropped, not caught up), but the readings use the measured time.
    const wall = this.lastFrame ? (now - this.lastFrame) / 1000 : 1 / 60;
    const dt = Math.min(wall, MAX_FRAME_SECONDS);
    this.lastFrame = now;
    // Smoothed over about half a second of wall time, so one 9 s frame reads as ~0.1 fps.
    const weight = 1 - Math.exp(-wall / 0.5);
    if (wall > 0) {
      this.fps += weight * (1 / wall - this.fps);
      this.stalled += (1 - Math.exp(-wall / 2)) * ((wall - dt) / wall - this.stalled);
    }
    app.input.applyKeys();
    const steps: number[] = [];
    const simulated: number[] = [];
    let ms = 0;
    if (app.running) {
      app.timeline.resuming();
      const runs = app.runs;
      const perRun = Math.max(
        1,
        Math.min(MAX_STEPS_PER_FRAME, Math.floor(this.budgetMs() / runs.length / Math.max(this.msPerStep, 1e-4))),
      );
      let requested = 0;
      let covered = 0;
      let taken = 0;
      const t0 = performance.now();
      for (const r of runs) {
        const rep = r.sim.advance(dt, perRun);
        steps.push(rep.steps);
        simulated.push(rep.simulated);
        requested = Math.max(requested, rep.requested);
        covered += rep.simulated;
        taken += rep.steps;
        rep.free();
      }
      ms = performance.now() - t0;
      if (taken > 0) this.msPerStep = 0.8 * this.msPerStep + 0.2 * (ms / taken);
      if (requested > 0 && !runs.some((r) => r.sim.exploded() || r.sim.failed())) {
        // Simulated time over what the frames asked for: below 1 only when the step budget cut
        // frames short, which is what the slow notice says (a stall of the page itself is not
        // the budget's doing, and shows in the fps instead).
        const factor = covered / runs.length / requested;
        this.realTime = 0.9 * this.realTime + 0.1 * Math.min(1, factor);
      }
      app.stops.check();
    }
    this.simMs = 0.9 * this.simMs + 0.1 * ms;
    app.input.showMouseSpring();
    app.input.showForces();
    // Let it blow: the camera keeps the flying body in sight.
    if (app.stops.blowing) app.view.keepInView(positions(app.sim));
    else app.view.follow(positions(app.sim));
    app.view.draw(
      app.runs.map((r) => r.sim),
      Array.from(app.sim.selection()),
    );
    if (app.running) app.panels.sample(steps, simulated, ms);
    app.panels.status();
  }
}
