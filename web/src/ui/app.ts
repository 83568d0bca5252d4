// The sandbox: owns the runs (one sim, or 2–3 in compare mode), the frame loop with its work
// budget, the controls, the Kaboom panel, the plots, the URL and the file handling.
import * as THREE from 'three';
import {
  build,
  energy,
  explosion,
  methodInfo,
  methods,
  positions,
  presetMenu,
  stats,
  type Explosion,
  type Sim,
  type Source,
} from '../engine';
import { apply, DEFAULT_PRESET, DEFAULT_USER_FORCE, fromQuery, toQuery, type Params } from '../engine/params';
import { View } from '../render/view';
import { Plot } from './plot';

/** Milliseconds of simulation a frame may use; past it, simulated time slows down. */
export const FRAME_BUDGET_MS = 8;
/** Never take more steps than this in one frame, whatever the measured cost. */
export const MAX_STEPS_PER_FRAME = 2000;
/** Longest wall-clock frame simulated (a background tab does not bank up seconds). */
const MAX_FRAME_SECONDS = 0.1;
/** Ghost colours of compare mode, one per run. */
export const RUN_COLORS = ['#ff9f40', '#3fc1ff', '#d66bff'];

interface Run {
  sim: Sim;
  color: string;
  /** Force evaluations counted at the last frame. */
  evals: number;
  /** Accepted integrator steps counted at the last frame. */
  accepted: number;
}

/** The text of a thrown value (the engine throws strings, the page Errors). */
function message(e: unknown): string {
  return e instanceof Error ? e.message : String(e);
}

const $ = <T extends HTMLElement = HTMLElement>(id: string): T => {
  const el = document.getElementById(id);
  if (!el) throw new Error(`missing #${id}`);
  return el as T;
};

export class App {
  readonly view: View;
  runs: Run[] = [];
  params: Params;
  source: Source;
  running = true;
  /** Measured cost of one step (all runs), ms; adapts the step budget. */
  msPerStep = 0.01;
  /** Simulated over requested time, smoothed: < 1 when the budget cuts frames short. */
  realTime = 1;
  fps = 60;
  simMs = 0;
  /** Counts scene loads (resets included). */
  generation = 0;
  private lastFrame = 0;
  private keys = new Set<string>();
  private drag: { through: THREE.Vector3; pointer: number; particle: number; target: THREE.Vector3 | null } | null = null;
  private down: { x: number; y: number; picked: boolean } | null = null;
  readonly plots: { energy: Plot; step: Plot; evals: Plot; time: Plot };

  constructor() {
    this.view = new View($<HTMLCanvasElement>('view'));
    this.plots = {
      energy: new Plot($<HTMLCanvasElement>('plot-energy'), 'energy', 'J'),
      step: new Plot($<HTMLCanvasElement>('plot-step'), 'integrator step', 's'),
      evals: new Plot($<HTMLCanvasElement>('plot-evals'), 'force evals / frame', ''),
      time: new Plot($<HTMLCanvasElement>('plot-time'), 'sim ms / frame · fps', ''),
    };
    this.params = fromQuery(location.search);
    this.source = { kind: 'preset', name: this.params.preset };
    this.fillMenus();
    this.bindControls();
    this.bindPointer();
    this.bindKeys();
    this.bindFiles();
    try {
      this.load(this.source);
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

  get sim(): Sim {
    return this.runs[0].sim;
  }

  // ---- scenes and runs -------------------------------------------------------------------

  /** Loads a scene (throws with the engine's message on a bad one, leaving the old scene running). */
  load(source: Source): void {
    const methodsWanted = this.compareMethods();
    const sims = methodsWanted.length > 1 ? methodsWanted.map(() => build(source)) : [build(source)];
    sims.forEach((s, k) => apply(s, this.params, methodsWanted.length > 1 ? methodsWanted[k] : undefined));
    for (const r of this.runs) r.sim.free();
    this.source = source;
    this.generation++;
    this.runs = sims.map((sim, k) => ({ sim, color: RUN_COLORS[k], evals: sim.forceEvaluations(), accepted: sim.acceptedSteps() }));
    this.view.setBodies(this.runs.length > 1 ? this.runs.map((r) => r.color) : [null]);
    this.view.setWorldBox(this.sim.worldBox(), this.centroid());
    this.resetPlots();
    this.hideKaboom();
    this.running = true;
    this.syncControls();
    this.writeUrl();
  }

  /** The compare-mode methods (empty when compare mode is off). */
  compareMethods(): string[] {
    return this.params.compare && this.params.compare.length > 1 ? this.params.compare : [];
  }

  reset(): void {
    this.load(this.source);
  }

  private centroid(): THREE.Vector3 {
    const p = positions(this.sim);
    const c = new THREE.Vector3();
    const n = p.length / 3;
    for (let i = 0; i < n; i++) c.add(new THREE.Vector3(p[3 * i], p[3 * i + 1], p[3 * i + 2]));
    return n ? c.divideScalar(n) : c;
  }

  private resetPlots(): void {
    const { energy: e, step, evals, time } = this.plots;
    if (this.runs.length > 1) {
      e.setSeries(this.runs.map((r) => ({ name: r.sim.method(), color: r.color })));
      step.setSeries(this.runs.map((r) => ({ name: r.sim.method(), color: r.color })));
      evals.setSeries(this.runs.map((r) => ({ name: r.sim.method(), color: r.color })));
    } else {
      e.setSeries([
        { name: 'total', color: '#f2f2f2' },
        { name: 'kinetic', color: '#ff9f40' },
        { name: 'gravity', color: '#3fc1ff' },
        { name: 'spring', color: '#8be36b' },
      ]);
      step.setSeries([{ name: 'mean h', color: '#ffd85a' }]);
      evals.setSeries([{ name: 'evals', color: '#d66bff' }]);
    }
    time.setSeries([
      { name: 'sim ms', color: '#ff6b6b' },
      { name: 'fps', color: '#8be36b' },
    ]);
  }

  // ---- the frame -----------------------------------------------------------------------

  /** Stops the frame loop for good (benchmarks measure the engine alone, with the page idle). */
  halted = false;

  start(): void {
    const frame = (now: number) => {
      if (this.halted) return;
      this.frame(now);
      requestAnimationFrame(frame);
    };
    requestAnimationFrame(frame);
  }

  frame(now: number): void {
    const dt = this.lastFrame ? Math.min((now - this.lastFrame) / 1000, MAX_FRAME_SECONDS) : 1 / 60;
    this.lastFrame = now;
    if (dt > 0) this.fps = 0.9 * this.fps + 0.1 / dt;
    this.applyKeys();
    const steps: number[] = [];
    const simulated: number[] = [];
    let ms = 0;
    if (this.running) {
      const perRun = Math.max(
        1,
        Math.min(MAX_STEPS_PER_FRAME, Math.floor(this.budgetMs() / this.runs.length / Math.max(this.msPerStep, 1e-4))),
      );
      let requested = 0;
      let covered = 0;
      let taken = 0;
      const t0 = performance.now();
      const fixedCount = Math.floor(this.params.stepsPerFrame ?? 0);
      for (const r of this.runs) {
        if (fixedCount > 0) {
          // The classic "iterations": a fixed number of max steps per frame, within the budget.
          const h = r.sim.maxStep();
          let n = 0;
          while (n < Math.min(fixedCount, perRun) && r.sim.step(h)) n++;
          steps.push(n);
          simulated.push(n * h);
          requested = Math.max(requested, fixedCount * h);
          covered += n * h;
          taken += n;
          continue;
        }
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
      if (requested > 0 && !this.runs.some((r) => r.sim.exploded())) {
        const factor = covered / this.runs.length / requested;
        this.realTime = 0.9 * this.realTime + 0.1 * Math.min(1, factor);
      }
      const main = this.runs[0].sim;
      if (this.runs.length === 1 && main.exploded()) {
        this.running = false;
        this.showKaboom(explosion(main));
      }
    }
    this.simMs = 0.9 * this.simMs + 0.1 * ms;
    if (this.drag?.target) {
      const x = positions(this.sim);
      const i = this.drag.particle;
      this.view.setMouseSpring(new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), this.drag.target);
    } else {
      this.view.setMouseSpring(null, null);
    }
    this.view.draw(
      this.runs.map((r) => r.sim),
      Array.from(this.sim.selection()),
    );
    if (this.running) this.sample(steps, simulated, ms);
    this.status();
  }

  budgetMs(): number {
    return this.params.budgetMs && this.params.budgetMs > 0 ? this.params.budgetMs : FRAME_BUDGET_MS;
  }

  private sample(steps: number[], simulated: number[], ms: number): void {
    const { energy: e, step, evals, time } = this.plots;
    const evalDelta = this.runs.map((r) => {
      const now = r.sim.forceEvaluations();
      const d = now - r.evals;
      r.evals = now;
      return d;
    });
    // The integrator's own step: adaptive methods take several accepted steps per world step.
    const meanH = this.runs.map((r, k) => {
      const now = r.sim.acceptedSteps();
      const d = now - r.accepted;
      r.accepted = now;
      return d > 0 ? simulated[k] / d : steps[k] > 0 ? simulated[k] / steps[k] : NaN;
    });
    if (this.runs.length > 1) {
      e.push(this.runs.map((r) => r.sim.totalEnergy()));
      step.push(meanH);
      evals.push(evalDelta);
    } else {
      const t = energy(this.sim);
      e.push([t.total, t.kinetic, t.gravity, t.spring]);
      step.push(meanH);
      evals.push(evalDelta);
    }
    time.push([ms, this.fps]);
    for (const p of Object.values(this.plots)) p.draw();
  }

  status(): void {
    const s = this.sim;
    const st = stats(s);
    const lines = [
      `${s.name} · ${this.runs.map((r) => r.sim.method()).join(' / ')} · t = ${s.time().toFixed(2)} s`,
      `${s.particleCount()} particles · ${s.springCount()} springs · ${st.steps} steps`,
      `sim ${this.simMs.toFixed(2)} ms/frame · ${this.fps.toFixed(0)} fps${this.running ? '' : ' · paused'}`,
    ];
    $('status').textContent = lines.join('\n');
    const slow = $('slow');
    if (this.running && this.realTime < 0.95) {
      slow.hidden = false;
      slow.textContent = `running at ${this.realTime.toFixed(1)}× real time (the simulation budget is ${this.budgetMs()} ms a frame)`;
    } else {
      slow.hidden = true;
    }
    if (this.runs.length > 1) {
      $('legend').innerHTML = this.runs
        .map((r) => {
          const e = r.sim.exploded() ? ` — exploded at t = ${explosion(r.sim)?.time.toFixed(2)} s` : '';
          return `<span style="color:${r.color}">■ ${r.sim.method()}${e}</span>`;
        })
        .join('<br>');
    } else {
      $('legend').textContent = '';
    }
    const sel = s.selection();
    $('selection').textContent = sel.length
      ? `selected ${Array.from(sel).join(', ')} · mass ${s.mass(sel[0]).toPrecision(4)} kg${s.isPinned(sel[0]) ? ' · pinned' : ''}`
      : 'click a particle; shift-click a second';
  }

  // ---- Kaboom --------------------------------------------------------------------------

  private showKaboom(e: Explosion | null): void {
    if (!e) return;
    const r = e.reason;
    const what =
      r.kind === 'energy-injection' && r.injected !== undefined && r.scale !== undefined
        ? `${r.injected.toPrecision(3)} J of energy appeared from nowhere (${((100 * r.injected) / r.scale).toFixed(0)}% of the scene's energy scale, ${r.scale.toPrecision(3)} J)`
        : `${e.message.replace(/^explosion at t = [^:]*: /, '')} (energy rose by ${e.energy_gain.toPrecision(3)} J)`;
    $('kaboom-text').textContent =
      `${e.method} at step h = ${e.max_step} s exploded at t = ${e.time.toFixed(2)} s: ${what}. The simulation is paused.`;
    $('kaboom').hidden = false;
  }

  private hideKaboom(): void {
    $('kaboom').hidden = true;
  }

  private resume(): void {
    for (const r of this.runs) r.sim.clearExplosion();
    this.hideKaboom();
    this.running = true;
    this.syncControls();
    this.writeUrl();
  }

  // ---- controls ------------------------------------------------------------------------

  private fillMenus(): void {
    const preset = $<HTMLSelectElement>('preset');
    const names = presetMenu();
    if (!names.includes(this.params.preset)) names.push(this.params.preset);
    preset.replaceChildren(...names.map((n) => new Option(n, n)));
    for (const id of ['method', 'cmp0', 'cmp1', 'cmp2']) {
      const sel = $<HTMLSelectElement>(id);
      const opts = methods().map((m) => new Option(m, m));
      if (id === 'cmp2') opts.unshift(new Option('(none)', ''));
      sel.replaceChildren(...opts);
    }
    const defaults = ['euler', 'midpoint', 'rk4'];
    const cmp = this.params.compare ?? defaults;
    ['cmp0', 'cmp1', 'cmp2'].forEach((id, k) => {
      const sel = $<HTMLSelectElement>(id);
      const want = cmp[k] ?? (this.params.compare ? '' : defaults[k]);
      if ([...sel.options].some((o) => o.value === want)) sel.value = want;
    });
  }

  /** Shows the sim's values in the controls. */
  syncControls(): void {
    const s = this.sim;
    const set = (id: string, v: number) => {
      const el = $<HTMLInputElement>(id);
      if (document.activeElement !== el) el.value = String(Number(v.toPrecision(6)));
    };
    $<HTMLSelectElement>('preset').value = this.source.kind === 'preset' ? this.source.name : '';
    $<HTMLSelectElement>('method').value = s.method();
    $<HTMLSelectElement>('method').disabled = this.runs.length > 1;
    set('maxStep', s.maxStep());
    set('timeScale', s.timeScale());
    $<HTMLInputElement>('fixedStep').checked = s.fixedStep();
    const g = s.gravity();
    set('gx', g[0]);
    set('gy', g[1]);
    set('gz', g[2]);
    set('drag', s.drag());
    set('restitution', s.restitution());
    set('friction', s.friction());
    set('stiffness', s.springStiffness());
    set('damping', s.springDamping());
    set('mouseStiffness', s.mouseStiffness());
    set('rtol', s.rtol());
    set('atol', s.atol());
    const info = methodInfo().find((m) => m.name === s.method());
    $('method-info').textContent = info
      ? `order ${info.order} · ${info.evaluations} force evaluation${info.evaluations === 1 ? '' : 's'} a step` +
        `${info.adaptive ? ' · adaptive (tolerances below)' : ''}${info.implicit ? ' · implicit' : ''}${info.multistep ? ' · multistep' : ''}`
      : '';
    set('userForce', this.params.userForce ?? DEFAULT_USER_FORCE);
    set('stepsPerFrame', this.params.stepsPerFrame ?? 0);
    $<HTMLInputElement>('compare').checked = this.runs.length > 1;
    $('run').textContent = this.running ? 'Pause' : 'Run';
    $('scene-info').textContent = `${s.name}: ${s.particleCount()} particles, ${s.springCount()} springs`;
  }

  private writeUrl(): void {
    const p = { ...this.params };
    if (this.source.kind === 'preset') p.preset = this.source.name;
    history.replaceState(null, '', `${location.pathname}?${toQuery(p)}`);
  }

  /** Sets one parameter on every run; on a refused value shows the engine's message. */
  private setParam(change: Partial<Params>): void {
    const next = { ...this.params, ...change };
    try {
      for (const r of this.runs) apply(r.sim, change as Params, this.runs.length > 1 ? r.sim.method() : undefined);
      this.params = next;
    } catch (e) {
      this.showError(message(e));
    }
    this.syncControls();
    this.writeUrl();
  }

  private bindControls(): void {
    const num = (id: string) => Number($<HTMLInputElement>(id).value);
    $('preset').addEventListener('change', () => {
      const name = $<HTMLSelectElement>('preset').value;
      this.params.preset = name;
      this.tryLoad({ kind: 'preset', name });
    });
    $('preset-name').addEventListener('change', () => {
      const input = $<HTMLInputElement>('preset-name');
      const name = input.value.trim();
      if (!name) return;
      const sel = $<HTMLSelectElement>('preset');
      if (![...sel.options].some((o) => o.value === name)) sel.add(new Option(name, name));
      this.params.preset = name;
      if (this.tryLoad({ kind: 'preset', name })) input.value = '';
    });
    $('method').addEventListener('change', () => {
      const m = $<HTMLSelectElement>('method').value;
      if (this.runs.length > 1) return;
      this.setParam({ method: m });
      this.plots.energy.clear();
    });
    for (const k of ['maxStep', 'timeScale', 'drag', 'restitution', 'friction', 'stiffness', 'damping', 'mouseStiffness', 'rtol', 'atol'] as const) {
      $(k).addEventListener('change', () => this.setParam({ [k]: num(k) }));
    }
    $('stepsPerFrame').addEventListener('change', () => {
      const n = Math.max(0, Math.floor(num('stepsPerFrame')));
      this.params.stepsPerFrame = n > 0 ? n : undefined;
      this.syncControls();
      this.writeUrl();
    });
    $('userForce').addEventListener('change', () => {
      this.params.userForce = num('userForce');
      this.writeUrl();
    });
    for (const id of ['gx', 'gy', 'gz']) {
      $(id).addEventListener('change', () => this.setParam({ gravity: [num('gx'), num('gy'), num('gz')] }));
    }
    $('fixedStep').addEventListener('change', () => this.setParam({ fixedStep: $<HTMLInputElement>('fixedStep').checked }));
    $('run').addEventListener('click', () => {
      if (!this.running && this.runs.length === 1 && this.sim.exploded()) return this.resume();
      this.running = !this.running;
      this.syncControls();
    });
    $('step').addEventListener('click', () => {
      this.running = false;
      for (const r of this.runs) r.sim.step(r.sim.maxStep());
      if (this.runs.length === 1 && this.sim.exploded()) this.showKaboom(explosion(this.sim));
      this.syncControls();
    });
    $('reset').addEventListener('click', () => this.reset());
    $('kaboom-halve').addEventListener('click', () => {
      this.params.maxStep = this.sim.maxStep() / 2;
      for (const r of this.runs) r.sim.setMaxStep(this.params.maxStep);
      this.resume();
    });
    $('kaboom-rk4').addEventListener('click', () => {
      this.params.method = 'rk4';
      for (const r of this.runs) r.sim.setMethod('rk4');
      this.resume();
    });
    $('kaboom-reset').addEventListener('click', () => this.reset());
    $('error-close').addEventListener('click', () => ($('error').hidden = true));
    $('save').addEventListener('click', () => this.save());
    $('setMass').addEventListener('click', () => {
      const m = num('mass');
      try {
        for (const r of this.runs) for (const i of r.sim.selection()) r.sim.setMass(i, m);
      } catch (e) {
        this.showError(message(e));
      }
    });
    $('pin').addEventListener('click', () => this.pin(true));
    $('unpin').addEventListener('click', () => this.pin(false));
    $('connect').addEventListener('click', () => this.connect());
    const compareChanged = () => {
      const on = $<HTMLInputElement>('compare').checked;
      const list = ['cmp0', 'cmp1', 'cmp2'].map((id) => $<HTMLSelectElement>(id).value).filter(Boolean);
      this.params.compare = on ? list : undefined;
      this.tryLoad(this.source);
    };
    $('compare').addEventListener('change', compareChanged);
    for (const id of ['cmp0', 'cmp1', 'cmp2']) {
      $(id).addEventListener('change', () => {
        if ($<HTMLInputElement>('compare').checked) compareChanged();
      });
    }
  }

  private tryLoad(source: Source): boolean {
    try {
      this.load(source);
      $('error').hidden = true;
      return true;
    } catch (e) {
      this.showError(message(e));
      return false;
    }
  }

  showError(text: string): void {
    $('error-text').textContent = text;
    $('error').hidden = false;
  }

  private pin(pinned: boolean): void {
    for (const r of this.runs) for (const i of r.sim.selection()) r.sim.setPinned(i, pinned);
  }

  connect(): void {
    try {
      for (const r of this.runs) r.sim.connectSelected();
      this.syncControls();
    } catch (e) {
      this.showError(message(e));
    }
  }

  private save(): void {
    const blob = new Blob([this.sim.toSceneJson()], { type: 'application/json' });
    const a = document.createElement('a');
    a.href = URL.createObjectURL(blob);
    a.download = `${this.sim.name}.json`;
    a.click();
    setTimeout(() => URL.revokeObjectURL(a.href), 1000);
  }

  // ---- files ---------------------------------------------------------------------------

  async openFile(file: File): Promise<boolean> {
    const text = await file.text();
    const kind = file.name.toLowerCase().endsWith('.obj') ? 'obj' : 'json';
    return this.tryLoad({ kind, text, origin: file.name });
  }

  private bindFiles(): void {
    const input = $<HTMLInputElement>('file');
    input.addEventListener('change', async () => {
      const f = input.files?.[0];
      if (f) await this.openFile(f);
      input.value = '';
    });
    const hint = $('drop-hint');
    window.addEventListener('dragover', (e) => {
      e.preventDefault();
      hint.hidden = false;
    });
    window.addEventListener('dragleave', () => (hint.hidden = true));
    window.addEventListener('drop', async (e) => {
      e.preventDefault();
      hint.hidden = true;
      const f = e.dataTransfer?.files?.[0];
      if (f) await this.openFile(f);
    });
  }

  // ---- touching ------------------------------------------------------------------------

  private bindPointer(): void {
    const canvas = this.view.canvas;
    const local = (e: PointerEvent) => {
      const r = canvas.getBoundingClientRect();
      return { x: e.clientX - r.left, y: e.clientY - r.top };
    };
    canvas.addEventListener(
      'pointerdown',
      (e) => {
        if (e.button !== 0) return;
        const p = local(e);
        const i = this.view.pick(this.sim, p.x, p.y);
        this.down = { x: p.x, y: p.y, picked: i !== null };
        if (i === null) return;
        // A particle under the cursor: select it and drag it; the camera stays put.
        e.stopImmediatePropagation();
        this.view.controls.enabled = false;
        for (const r of this.runs) r.sim.select(i, e.shiftKey);
        const x = positions(this.sim);
        this.drag = { through: new THREE.Vector3(x[3 * i], x[3 * i + 1], x[3 * i + 2]), pointer: e.pointerId, particle: i, target: null };
        canvas.setPointerCapture(e.pointerId);
      },
      { capture: true },
    );
    canvas.addEventListener('pointermove', (e) => {
      if (!this.drag || e.pointerId !== this.drag.pointer) return;
      const p = local(e);
      const hit = this.view.viewPlanePoint(p.x, p.y, this.drag.through);
      if (hit) {
        this.drag.target = hit;
        for (const r of this.runs) r.sim.setMouseTarget(hit.x, hit.y, hit.z);
      }
    });
    const up = (e: PointerEvent) => {
      if (this.drag && e.pointerId === this.drag.pointer) {
        for (const r of this.runs) r.sim.releaseMouse();
        this.drag = null;
        this.view.controls.enabled = true;
      } else if (this.down && !this.down.picked) {
        const p = local(e);
        if (Math.hypot(p.x - this.down.x, p.y - this.down.y) < 3 && !e.shiftKey) {
          for (const r of this.runs) r.sim.clearSelection();
        }
      }
      this.down = null;
    };
    canvas.addEventListener('pointerup', up);
    canvas.addEventListener('pointercancel', up);
  }

  private bindKeys(): void {
    const pushKeys = ['ArrowLeft', 'ArrowRight', 'ArrowUp', 'ArrowDown', 'Home', 'End'];
    window.addEventListener('keydown', (e) => {
      const t = e.target as HTMLElement;
      if (t && (t.tagName === 'INPUT' || t.tagName === 'SELECT' || t.tagName === 'TEXTAREA')) return;
      if (pushKeys.includes(e.key)) {
        this.keys.add(e.key);
        e.preventDefault();
      } else if (e.key === 'Enter') {
        e.preventDefault();
        this.connect();
      }
    });
    window.addEventListener('keyup', (e) => this.keys.delete(e.key));
    window.addEventListener('blur', () => this.keys.clear());
  }

  /** Arrow keys push along x (left/right) and z (up: away, down: toward), Home/End along y. */
  private applyKeys(): void {
    const f = this.params.userForce ?? DEFAULT_USER_FORCE;
    const k = this.keys;
    const fx = (k.has('ArrowRight') ? f : 0) - (k.has('ArrowLeft') ? f : 0);
    const fz = (k.has('ArrowDown') ? f : 0) - (k.has('ArrowUp') ? f : 0);
    const fy = (k.has('Home') ? f : 0) - (k.has('End') ? f : 0);
    for (const r of this.runs) r.sim.setUserForce(fx, fy, fz);
  }
}
