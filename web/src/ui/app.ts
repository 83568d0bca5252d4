// The sandbox: owns the runs (one sim, or 2–4 in compare mode), the parameters and where the scene
// came from, and loads scenes. Each job lives in its own part:
//   loop.ts    the frame loop and its work budget (the engine steps; the page never does)
//   panels.ts  the controls, the status lines and the plots
//   stop.ts    the Kaboom panel (explosions) and the failure panel (a failed integrator)
//   input.ts   mouse, keys and the selection's buttons
//   files.ts   open, save, drag and drop
//   timeline.ts  scrub back through the recorded moments, resume from one
//   url.ts     the parameters in the URL
import { build, positions, type Sim, type Source } from '../engine';
import { apply, DEFAULT_PRESET, edits, pageOnly, sceneDefaults, type Params } from '../engine/params';
import { View } from '../render/view';
import { $, message } from './dom';
import { Files } from './files';
import { Input } from './input';
import { FrameLoop } from './loop';
import { Panels } from './panels';
import { Plot } from './plot';
import { StopPanel } from './stop';
import { Timeline } from './timeline';
import { readUrl, SHARED_ORIGIN, writeUrl } from './url';

export { FRAME_BUDGET_MS, MAX_STEPS_PER_FRAME } from './loop';

/** Compare mode's colours, one per run: its plot curves, its viewport's label, its ghost. */
export const RUN_COLORS = ['#ff9f40', '#3fc1ff', '#d66bff', '#8be36b'];

export interface Run {
  sim: Sim;
  color: string;
  /** Force evaluations counted at the last frame. */
  evals: number;
  /** Accepted integrator steps counted at the last frame. */
  accepted: number;
}

export interface Plots {
  energy: Plot;
  step: Plot;
  evals: Plot;
  time: Plot;
}

export class App {
  readonly view: View;
  readonly plots: Plots;
  runs: Run[] = [];
  /** The page's parameters and the user's edits of the scene on screen (engine/params.ts). */
  params: Params;
  /** The scene's own settings, read from it before the edits were applied. */
  defaults: Params = { preset: DEFAULT_PRESET };
  source: Source;
  /** False while paused (the Pause button, a single step, or a stop the page shows). */
  running = true;
  /** Counts scene loads (resets included). */
  generation = 0;
  readonly loop: FrameLoop;
  readonly panels: Panels;
  readonly stops: StopPanel;
  readonly input: Input;
  readonly files: Files;
  readonly timeline: Timeline;

  /** `shared`: the scene JSON of a shared link (url.ts), opened paused at the shared moment. */
  constructor(shared: string | null = null) {
    this.view = new View($<HTMLCanvasElement>('view'));
    this.plots = {
      energy: new Plot($<HTMLCanvasElement>('plot-energy'), 'energy', 'J'),
      step: new Plot($<HTMLCanvasElement>('plot-step'), 'integrator step', 's'),
      evals: new Plot($<HTMLCanvasElement>('plot-evals'), 'force evals / frame', ''),
      time: new Plot($<HTMLCanvasElement>('plot-time'), 'sim ms / frame · fps', ''),
    };
    this.params = readUrl();
    this.source = shared ? { kind: 'json', text: shared, origin: SHARED_ORIGIN } : { kind: 'preset', name: this.params.preset };
    this.loop = new FrameLoop(this);
    this.panels = new Panels(this);
    this.stops = new StopPanel(this);
    this.input = new Input(this);
    this.files = new Files(this);
    this.timeline = new Timeline(this);
    try {
      this.load(this.source);
      // A shared scene opens at the moment it was shared; Space runs it.
      if (shared) {
        this.running = false;
        this.panels.sync();
      }
    } catch (e) {
      // A bad link: say what was wrong, then start with what can be used.
      const preset = this.source.kind === 'preset' ? this.source.name : DEFAULT_PRESET;
      let fallback: Source = { kind: 'preset', name: preset };
      try {
        build(fallback).free();
      } catch {
        fallback = { kind: 'preset', name: DEFAULT_PRESET };
      }
      this.params = { preset: fallback.name };
      this.showError(`The link's setup could not be restored: ${message(e)}. Started ${fallback.name} with its own settings.`);
      this.load(fallback);
    }
  }

  /** The main run's sim (the first in compare mode). */
  get sim(): Sim {
    return this.runs[0].sim;
  }

  // The frame loop's measurements, where the tests and the benchmark read them.
  get simMs(): number {
    return this.loop.simMs;
  }
  get realTime(): number {
    return this.loop.realTime;
  }
  get fps(): number {
    return this.loop.fps;
  }
  /** Stops the frame loop for good (benchmarks measure the engine alone, with the page idle). */
  get halted(): boolean {
    return this.loop.halted;
  }
  set halted(h: boolean) {
    this.loop.halted = h;
  }

  start(): void {
    this.loop.start();
  }

  /** Refreshes the status lines. */
  status(): void {
    this.panels.status();
  }

  // ---- scenes and runs -------------------------------------------------------------------

  /** Loads a scene with the parameters applied, steps per frame included (throws with the
   *  engine's message on a bad one, leaving the old scene running). */
  load(source: Source): void {
    const methodsWanted = this.compareMethods();
    const compare = methodsWanted.length > 1;
    const sims = compare ? methodsWanted.map(() => build(source)) : [build(source)];
    const defaults = sceneDefaults(sims[0], source.kind === 'preset' ? source.name : this.params.preset);
    try {
      sims.forEach((s, k) => apply(s, this.params, compare ? methodsWanted[k] : undefined));
      this.timeline.bound(sims);
    } catch (e) {
      for (const s of sims) s.free();
      throw e;
    }
    for (const r of this.runs) r.sim.free();
    this.source = source;
    this.defaults = defaults;
    this.generation++;
    this.runs = sims.map((sim, k) => ({ sim, color: RUN_COLORS[k], evals: sim.forceEvaluations(), accepted: sim.acceptedSteps() }));
    this.view.setBodies(compare ? this.runs.map((r) => r.color) : [null], !this.params.overlay);
    this.view.frameScene(this.sim.worldBox(), positions(this.sim));
    this.panels.resetPlots();
    this.stops.hide();
    this.loop.clearError();
    this.running = true;
    this.panels.sync(true);
    this.writeUrl();
  }

  /** Compare mode's overlay on or off: every run in one view as ghosts, or one viewport each. */
  setOverlay(on: boolean): void {
    if (on) this.params.overlay = true;
    else delete this.params.overlay;
    if (this.runs.length > 1) this.view.setBodies(this.runs.map((r) => r.color), !on);
    this.panels.sync();
    this.writeUrl();
  }

  /** Frames the camera on the body again (the F key, the Frame button). */
  frame(): void {
    this.view.frameScene(this.sim.worldBox(), positions(this.sim), true);
  }

  /** Follow mode on or off (shift-F, the Follow box): the camera goes with the body. */
  setFollow(on: boolean): void {
    this.view.followMode = on;
    $<HTMLInputElement>('follow').checked = on;
  }

  /** Loads a scene; on a bad one shows the engine's message and returns false. */
  tryLoad(source: Source): boolean {
    try {
      this.load(source);
      $('error').hidden = true;
      return true;
    } catch (e) {
      this.showError(message(e));
      return false;
    }
  }

  /** The compare-mode methods (empty when compare mode is off). */
  compareMethods(): string[] {
    return this.params.compare && this.params.compare.length > 1 ? this.params.compare : [];
  }

  /** Opens another scene (the preset menu, a name, a file) with its own settings: the edits of the
   *  scene before are dropped, unless "keep my settings" is on. On a bad one shows the engine's
   *  message, keeps the old scene and its edits, and returns false. */
  open(source: Source): boolean {
    const before = this.params;
    this.params = this.params.keep ? { ...this.params } : pageOnly(this.params);
    if (source.kind === 'preset') this.params.preset = source.name;
    if (this.tryLoad(source)) return true;
    this.params = before;
    this.writeUrl();
    return false;
  }

  /** Back to the scene's start with its own settings (with "keep my settings" on: with the edits).
   *  Always recovers: a scene that loaded once loads again. */
  reset(): void {
    if (!this.params.keep) this.params = pageOnly(this.params);
    if (!this.tryLoad(this.source)) this.load({ kind: 'preset', name: DEFAULT_PRESET });
  }

  /** "Restore scene defaults": the scene's own settings on the running scene, without a restart
   *  (the engine books the change as edit work); the edits are dropped. */
  restoreDefaults(): void {
    const compare = this.runs.length > 1;
    try {
      for (const r of this.runs) apply(r.sim, this.defaults, compare ? r.sim.method() : undefined);
    } catch (e) {
      this.showError(message(e));
    }
    this.params = pageOnly(this.params);
    this.panels.sync(true);
    this.writeUrl();
  }

  /** Sets parameters on every run (compare mode keeps each run's method); on a value the engine
   *  refuses shows its message and keeps the old one. Returns whether it took. */
  setParam(change: Partial<Params>): boolean {
    const next = { ...this.params, ...change };
    let ok = true;
    try {
      for (const r of this.runs) apply(r.sim, change as Params, this.runs.length > 1 ? r.sim.method() : undefined);
      this.params = next;
    } catch (e) {
      this.showError(message(e));
      ok = false;
    }
    this.panels.sync();
    this.writeUrl();
    return ok;
  }

  /** The URL records the page's parameters and only the edits that differ from the scene's own. */
  writeUrl(): void {
    writeUrl(edits(this.params, this.defaults), this.source);
  }

  showError(text: string): void {
    $('error-text').textContent = text;
    $('error').hidden = false;
  }
}
