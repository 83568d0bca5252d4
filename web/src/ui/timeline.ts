// The timeline: each run's recent moments, one a frame, kept by the engine (the wasm Sim's ring,
// crates/softstep-wasm/src/timeline.rs: the last 20 s at most, within a memory bound). The slider
// and the ◀ ▶ buttons (the , and . keys) put the runs back to a recorded moment — the state,
// ledger, counters and verdict as they were — and pause; the plots show the moment as a cursor.
// Run resumes from there: the moments after it are dropped, the plots cut at it, and the run goes
// on as it did (bit for bit under a method without memory between steps). In compare mode the
// slider runs along the run that got furthest; each other run goes to its own last moment at or
// before that time.
import type { Sim } from '../engine';
import type { App } from './app';
import { $, fixed, num } from './dom';

/** The timeline's memory bound by default, MB (the engine's DEFAULT_BYTES). */
export const TIMELINE_MB = 256;

/** The last moment of `sim` at or before `t` (its oldest when none is). */
export function momentAt(sim: Sim, t: number): number {
  let lo = 0;
  let hi = sim.timelineLength() - 1;
  while (lo < hi) {
    const mid = (lo + hi + 1) >> 1;
    if (sim.timelineTime(mid) <= t) lo = mid;
    else hi = mid - 1;
  }
  return lo;
}

export class Timeline {
  constructor(private readonly app: App) {
    const slider = $<HTMLInputElement>('tl-slider');
    slider.addEventListener('input', () => this.seek(Number(slider.value)));
    $('tl-back').addEventListener('click', () => this.stepBy(-1));
    $('tl-forward').addEventListener('click', () => this.stepBy(1));
  }

  /** Applies the memory bound (`timelineMb=` in the URL, else TIMELINE_MB), shared by the runs. */
  bound(sims: Sim[]): void {
    const mb = this.app.params.timelineMb;
    const bytes = ((mb && mb > 0 ? mb : TIMELINE_MB) * 1048576) / sims.length;
    for (const s of sims) s.setTimelineBound(bytes);
  }

  /** The run the slider runs along: the one whose recorded moments reach furthest. */
  private reference(): Sim {
    let best = this.app.sim;
    for (const r of this.app.runs) {
      const s = r.sim;
      if (s.timelineTime(s.timelineLength() - 1) > best.timelineTime(best.timelineLength() - 1)) best = s;
    }
    return best;
  }

  /** Where the reference run is on its timeline (its last moment at the live end). */
  position(): number {
    const s = this.reference();
    const c = s.timelineCursor();
    return c >= 0 ? c : s.timelineLength() - 1;
  }

  /** True while the runs stand at an earlier moment and have not stepped since. */
  scrubbed(): boolean {
    return this.app.runs.some((r) => r.sim.timelineCursor() >= 0);
  }

  /** Puts every run back to moment `i` of the reference run (the others: to their own last
   *  moment at or before its time) and pauses. */
  seek(i: number): void {
    const app = this.app;
    const ref = this.reference();
    const k = Math.max(0, Math.min(ref.timelineLength() - 1, Math.round(i)));
    const t = ref.timelineTime(k);
    app.running = false;
    for (const r of app.runs) {
      r.sim.timelineSeek(r.sim === ref ? k : momentAt(r.sim, t));
      // The counters went back with the moment: the per-frame plots count from there.
      r.evals = r.sim.forceEvaluations();
      r.accepted = r.sim.acceptedSteps();
    }
    // A verdict after this moment is not this moment's: its panel goes (it comes back if the run
    // explodes again).
    app.stops.hide();
    for (const p of Object.values(app.plots)) {
      p.cursor = t;
      p.draw();
    }
    app.panels.sync();
    app.status();
  }

  /** One recorded frame forward or back. */
  stepBy(d: number): void {
    this.seek(this.position() + d);
  }

  /** The plots' clock: the simulated time of the run that got furthest (a run that stopped
   *  early stays at its stop). */
  now(): number {
    return Math.max(...this.app.runs.map((r) => r.sim.time()));
  }

  /** Before a frame steps the runs: resumed from an earlier moment, every run drops the moments
   *  after it (a stopped run too, which will not step again) and the plots are cut there. */
  resuming(): void {
    if (!this.scrubbed()) return;
    for (const r of this.app.runs) r.sim.timelineResume();
    const t = this.now();
    for (const p of Object.values(this.app.plots)) p.truncate(t);
  }

  /** The slider and the line under it: the moment shown, how much is kept, the memory. */
  sync(): void {
    const app = this.app;
    const ref = this.reference();
    const n = ref.timelineLength();
    const slider = $<HTMLInputElement>('tl-slider');
    slider.max = String(Math.max(0, n - 1));
    if (document.activeElement !== slider || !this.scrubbed()) slider.value = String(this.position());
    const t0 = ref.timelineTime(0);
    const t1 = ref.timelineTime(n - 1);
    const bytes = app.runs.reduce((sum, r) => sum + r.sim.timelineBytes(), 0);
    const bound = app.runs.reduce((sum, r) => sum + r.sim.timelineBound(), 0);
    const at = this.scrubbed() ? `at t = ${fixed(this.now(), 3)} s (Run resumes here) · ` : '';
    $('tl-text').textContent =
      `${at}${n} frames, t = ${fixed(t0, 2)}–${fixed(t1, 2)} s · ${num(bytes / 1048576, 3)} MB of ${num(bound / 1048576, 3)} MB`;
    $('tl-text').dataset.bytes = String(bytes);
  }
}
