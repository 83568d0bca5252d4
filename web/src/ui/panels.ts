// The side panel's controls (scene, time, constants, compare), the status lines over the view and
// the plots. Every control shows the sim's own value and sets it through the engine (a refused
// value shows the engine's message); menus come from the engine (methods(), presetMenu()).
import { energy, explosion, failure, methodInfo, methods, presetMenu, stats } from '../engine';
import { predicted } from '../engine/diagnose';
import { DEFAULT_USER_FORCE, stepsPerFrame } from '../engine/params';
import type { Sim } from '../engine';
import type { App } from './app';
import { $, fixed, num } from './dom';

/** The compare-mode method menus. */
const CMP = ['cmp0', 'cmp1', 'cmp2', 'cmp3'];

/** A run's own verdict in words: stable, Kaboom at its explosion's time, or failed. */
export function verdict(sim: Sim): { kind: 'stable' | 'kaboom' | 'failed'; text: string } {
  const e = explosion(sim);
  if (e) return { kind: 'kaboom', text: `Kaboom at t = ${fixed(e.time, 2)} s` };
  const f = failure(sim);
  if (f) return { kind: 'failed', text: `failed at t = ${fixed(f.time, 2)} s (${f.kind})` };
  return { kind: 'stable', text: 'stable' };
}

/** Shortest wall time between two redraws of the plots while running, ms (about 20 a second). */
export const PLOT_INTERVAL_MS = 50;

export class Panels {
  constructor(private readonly app: App) {
    this.fillMenus();
    this.bind();
  }

  private fillMenus(): void {
    const params = this.app.params;
    const preset = $<HTMLSelectElement>('preset');
    const names = presetMenu();
    if (!names.includes(params.preset)) names.push(params.preset);
    preset.replaceChildren(...names.map((n) => new Option(n, n)));
    for (const id of ['method', ...CMP]) {
      const sel = $<HTMLSelectElement>(id);
      const opts = methods().map((m) => new Option(m, m));
      if (id === 'cmp2' || id === 'cmp3') opts.unshift(new Option('(none)', ''));
      sel.replaceChildren(...opts);
    }
    const defaults = ['euler', 'midpoint', 'rk4', ''];
    const cmp = params.compare ?? defaults;
    CMP.forEach((id, k) => {
      const sel = $<HTMLSelectElement>(id);
      const want = cmp[k] ?? (params.compare ? '' : defaults[k]);
      if ([...sel.options].some((o) => o.value === want)) sel.value = want;
    });
  }

  /** Shows the sim's values in the controls (`all`: the focused one too, after a new scene or
   *  restored defaults, so no control shows a value the sim does not run with). */
  sync(all = false): void {
    const app = this.app;
    const s = app.sim;
    const set = (id: string, v: number) => {
      const el = $<HTMLInputElement>(id);
      if (all || document.activeElement !== el) el.value = String(Number(v.toPrecision(6)));
    };
    $<HTMLSelectElement>('preset').value = app.source.kind === 'preset' ? app.source.name : '';
    $<HTMLSelectElement>('method').value = s.method();
    $<HTMLSelectElement>('method').disabled = app.runs.length > 1;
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
    set('stepsPerFrame', s.stepsPerFrame());
    set('substeps', s.substeps());
    set('iterations', s.constraintIterations());
    set('pbdStiffness', s.pbdStiffness());
    $<HTMLInputElement>('softStepRelax').checked = s.softStepRelax();
    $<HTMLSelectElement>('constraintSolver').value = s.constraintSolver();
    const info = methodInfo().find((m) => m.name === s.method());
    // The position-based knobs show while any run (compare mode: any compared method) needs them:
    // the substep ones for the solvers that substep inside, the iterations for projective dynamics.
    const facts = methodInfo();
    const having = (key: 'substeps_inside' | 'projective') => {
      const names = new Set(facts.filter((m) => m[key]).map((m) => m.name));
      return app.runs.some((r) => names.has(r.sim.method()));
    };
    const substepping = having('substeps_inside');
    const projective = having('projective');
    $('position-based').hidden = !(substepping || projective);
    $('substep-knobs').hidden = !substepping;
    $('projective-knob').hidden = !projective;
    set('projectiveIterations', s.projectiveIterations());
    const el = $('method-info');
    if (info) {
      const traits = [
        `order ${info.order}`,
        `${info.evaluations} force evaluation${info.evaluations === 1 ? '' : 's'} a step`,
        `stability: ${info.stability}`,
        ...(info.adaptive ? ['tolerances below'] : []),
        ...(info.implicit ? ['implicit'] : []),
        ...(info.multistep ? ['multistep (whole steps only)'] : []),
      ];
      el.textContent = `${info.summary} ${traits.join(' · ')}`;
    } else {
      el.textContent = '';
    }
    this.omegaH();
    set('userForce', app.params.userForce ?? DEFAULT_USER_FORCE);
    $<HTMLInputElement>('compare').checked = app.runs.length > 1;
    $<HTMLInputElement>('overlay').checked = !!app.params.overlay;
    $<HTMLInputElement>('keep-settings').checked = !!app.params.keep;
    $('run').textContent = app.running ? 'Pause' : 'Run';
    $('scene-info').textContent = `${s.name}: ${s.particleCount()} particles, ${s.springCount()} springs`;
  }

  /** The ωh meter: the step against the method's largest stable step on the scene's stiffest mode
   *  (the engine's predictor, at the present state), refreshed with every setting and edit. */
  omegaH(): void {
    const s = this.app.sim;
    const h = s.maxStep();
    const p = predicted(s);
    const { omega, zeta } = p.stiffest_mode;
    const me = p.methods.find((m) => m.method === s.method());
    const meter = $<HTMLMeterElement>('omega-h-meter');
    const mode = `stiffest mode ω = ${num(omega, 3)} rad/s (ζ ${num(zeta, 2)}), h·ω = ${num(h * omega, 3)}`;
    let text: string;
    if (!me || omega === 0) {
      meter.value = 0;
      text = 'no stiff mode: any step is stable';
    } else if (me.largest_stable_step === null) {
      meter.value = 0;
      text = `${mode}: ${me.method} is stable at every step; it keeps ${num(me.amplitude_per_second, 3)} of that mode a second (exactly ${num(me.exact_amplitude_per_second, 3)})`;
    } else if (me.largest_stable_step === 0) {
      meter.value = 2;
      text = `${mode}: ${me.method} is unstable on it at every step (it grows ${num(me.amplitude_per_second, 3)}× a second)`;
    } else {
      const ratio = h / me.largest_stable_step;
      meter.value = Math.min(2, ratio);
      text =
        ratio > 1
          ? `${mode}: ${me.method} explodes above h = ${num(me.largest_stable_step, 3)} s — this step is ${num(ratio, 2)}× too large`
          : `${mode}: ${me.method} is stable below h = ${num(me.largest_stable_step, 3)} s (${num(1 / ratio, 2)}× headroom)`;
    }
    $('omega-h-text').textContent = text;
  }

  private bind(): void {
    const app = this.app;
    const num = (id: string) => Number($<HTMLInputElement>(id).value);
    $('preset').addEventListener('change', () => {
      const name = $<HTMLSelectElement>('preset').value;
      app.open({ kind: 'preset', name });
    });
    $('preset-name').addEventListener('change', () => {
      const input = $<HTMLInputElement>('preset-name');
      const name = input.value.trim();
      if (!name) return;
      const sel = $<HTMLSelectElement>('preset');
      if (![...sel.options].some((o) => o.value === name)) sel.add(new Option(name, name));
      if (app.open({ kind: 'preset', name })) input.value = '';
    });
    $('method').addEventListener('change', () => {
      const m = $<HTMLSelectElement>('method').value;
      if (app.runs.length > 1) return;
      app.setParam({ method: m });
      app.plots.energy.clear();
    });
    for (const k of ['maxStep', 'timeScale', 'drag', 'restitution', 'friction', 'stiffness', 'damping', 'mouseStiffness', 'rtol', 'atol', 'substeps', 'iterations', 'pbdStiffness', 'projectiveIterations'] as const) {
      $(k).addEventListener('change', () => app.setParam({ [k]: num(k) }));
    }
    $('stepsPerFrame').addEventListener('change', () => {
      // The engine's setting; 0 (or less) is the clock's pacing, which the URL leaves out.
      const n = stepsPerFrame(num('stepsPerFrame'));
      app.setParam({ stepsPerFrame: n });
      if (n === 0) {
        delete app.params.stepsPerFrame;
        app.writeUrl();
      }
    });
    $('userForce').addEventListener('change', () => {
      app.params.userForce = num('userForce');
      app.writeUrl();
    });
    for (const id of ['gx', 'gy', 'gz']) {
      $(id).addEventListener('change', () => app.setParam({ gravity: [num('gx'), num('gy'), num('gz')] }));
    }
    $('fixedStep').addEventListener('change', () => app.setParam({ fixedStep: $<HTMLInputElement>('fixedStep').checked }));
    $('softStepRelax').addEventListener('change', () =>
      app.setParam({ softStepRelax: $<HTMLInputElement>('softStepRelax').checked }),
    );
    $('constraintSolver').addEventListener('change', () =>
      app.setParam({ constraintSolver: $<HTMLSelectElement>('constraintSolver').value }),
    );
    $('run').addEventListener('click', () => {
      if (!app.running && app.stops.showing()) return app.stops.resume();
      app.running = !app.running;
      this.sync();
    });
    $('step').addEventListener('click', () => {
      // One step of the max step, by the engine (World::step_once); the page pauses.
      app.running = false;
      app.timeline.resuming();
      for (const r of app.runs) r.sim.stepOnce();
      app.stops.check();
      this.sync();
      this.status();
    });
    $('reset').addEventListener('click', () => app.reset());
    $('restore-defaults').addEventListener('click', () => app.restoreDefaults());
    $('keep-settings').addEventListener('change', () => {
      if ($<HTMLInputElement>('keep-settings').checked) app.params.keep = true;
      else delete app.params.keep;
      app.writeUrl();
    });
    $('error-close').addEventListener('click', () => ($('error').hidden = true));
    const compareChanged = () => {
      const on = $<HTMLInputElement>('compare').checked;
      const list = CMP.map((id) => $<HTMLSelectElement>(id).value).filter(Boolean);
      app.params.compare = on ? list : undefined;
      app.tryLoad(app.source);
    };
    $('compare').addEventListener('change', compareChanged);
    $('overlay').addEventListener('change', () => app.setOverlay($<HTMLInputElement>('overlay').checked));
    for (const id of CMP) {
      $(id).addEventListener('change', () => {
        if ($<HTMLInputElement>('compare').checked) compareChanged();
      });
    }
  }

  // ---- status --------------------------------------------------------------------------

  status(): void {
    const app = this.app;
    if (!app.running) this.drawPlots(true);
    const s = app.sim;
    const st = stats(s);
    const lines = [
      `${s.name} · ${app.runs.map((r) => r.sim.method()).join(' / ')} · t = ${fixed(s.time(), 2)} s`,
      `${s.particleCount()} particles · ${s.springCount()} springs · ${st.steps} steps`,
      `sim ${fixed(app.loop.simMs, 2)} ms/frame · ${fixed(app.loop.fps, 0)} fps${app.running ? '' : ' · paused'}`,
    ];
    if (st.stiffness) lines.push(st.stiffness.advice);
    $('status').textContent = lines.join('\n');
    const slow = $('slow');
    if (app.running && app.loop.realTime < 0.95) {
      slow.hidden = false;
      slow.textContent = `running at ${fixed(app.loop.realTime, 1)}× real time (the simulation budget is ${app.loop.budgetMs()} ms a frame)`;
    } else if (app.running && app.loop.stalled > 0.25) {
      // The page itself is stalling (a busy tab, a slow machine): its frames are longer than the
      // simulation may catch up on, so simulated time falls behind by the stalled share.
      slow.hidden = false;
      slow.textContent =
        `running at ${fixed(1 - app.loop.stalled, 2)}× real time: the page itself is stalling ` +
        `(${fixed(app.loop.fps, 1)} fps; the simulation takes ${fixed(app.loop.simMs, 2)} ms a frame)`;
    } else {
      slow.hidden = true;
    }
    if (app.runs.length > 1) {
      $('legend').innerHTML = app.runs
        .map((r) => {
          const why = verdict(r.sim);
          return `<span style="color:${r.color}">■ ${r.sim.method()}${why.kind === 'stable' ? '' : ` — ${why.text}`}</span>`;
        })
        .join('<br>');
    } else {
      $('legend').textContent = '';
    }
    this.viewports();
    app.timeline.sync();
    this.selection();
  }

  /** Compare mode's viewports: each framed, and labelled with its run's method, simulated time
   *  and verdict — that run's own (the detector's word on it, never another run's). */
  private viewports(): void {
    const app = this.app;
    const box = $('viewports');
    const grid = app.runs.length > 1 && !app.params.overlay;
    // Side by side, the plots are a strip along the bottom, below the viewports, so they cover
    // no run's view (stacked at the top right they hid the right-hand run's top).
    document.body.classList.toggle('compare-grid', grid);
    if (!grid) {
      if (box.childElementCount) box.replaceChildren();
      $('forces-text').style.bottom = '';
      return;
    }
    const plots = $('plots');
    const below = plots.offsetParent ? plots.offsetHeight + 12 : 0;
    app.view.setBelow(below);
    // The strongest spring's line sits above the strip too.
    $('forces-text').style.bottom = `${below + 20}px`;
    const cells = app.view.cells();
    if (box.childElementCount !== cells.length) {
      box.replaceChildren(
        ...cells.map(() => {
          const cell = document.createElement('div');
          cell.className = 'viewport';
          const label = document.createElement('div');
          label.className = 'viewport-label';
          cell.append(label);
          return cell;
        }),
      );
    }
    cells.forEach((c, k) => {
      const cell = box.children[k] as HTMLElement;
      const r = app.runs[k];
      Object.assign(cell.style, { left: `${c.x}px`, top: `${c.y}px`, width: `${c.w}px`, height: `${c.h}px` });
      const label = cell.firstElementChild as HTMLElement;
      const why = verdict(r.sim);
      label.textContent = `${r.sim.method()} · t = ${fixed(r.sim.time(), 2)} s · ${why.text}`;
      label.className = `viewport-label ${why.kind}`;
      label.style.borderColor = r.color;
      label.dataset.method = r.sim.method();
      label.dataset.verdict = why.kind;
    });
  }

  /** The selection's line and the mass field: one particle's mass, or the mass they share (empty
   *  when they differ); the total in the line. */
  private selection(): void {
    const s = this.app.sim;
    const sel = Array.from(s.selection());
    const springs = s.selectedSprings().length;
    const parts: string[] = [];
    if (sel.length === 1) parts.push(`selected ${sel[0]} · mass ${num(s.mass(sel[0]))} kg${s.isPinned(sel[0]) ? ' · pinned' : ''}`);
    else if (sel.length > 1) {
      const shown = sel.length > 6 ? `${sel.slice(0, 6).join(', ')}, …` : sel.join(', ');
      parts.push(`${sel.length} selected (${shown}) · total mass ${num(s.selectionMass())} kg`);
    }
    if (springs) parts.push(`${springs} spring${springs === 1 ? '' : 's'} selected`);
    $('selection').textContent = parts.length ? parts.join(' · ') : 'click a particle; shift-click a second';
    const key = `${sel.join(',')}|${s.topologyVersion()}`;
    const field = $<HTMLInputElement>('mass');
    if (key !== this.selectionKey && document.activeElement !== field) {
      this.selectionKey = key;
      const masses = new Set(sel.map((i) => s.mass(i)));
      field.value = masses.size === 1 ? String(Number([...masses][0].toPrecision(6))) : '';
      field.placeholder = masses.size > 1 ? 'differ' : '';
    }
    $<HTMLButtonElement>('undo').disabled = s.undoCount() === 0;
    $<HTMLButtonElement>('redo').disabled = s.redoCount() === 0;
  }

  private selectionKey = '';

  // ---- plots ---------------------------------------------------------------------------

  resetPlots(): void {
    const app = this.app;
    const { energy: e, step, evals, time } = app.plots;
    if (app.runs.length > 1) {
      const series = app.runs.map((r) => ({ name: r.sim.method(), color: r.color }));
      e.setSeries(series);
      step.setSeries(series);
      evals.setSeries(series);
    } else {
      e.setSeries([
        { name: 'total', color: '#f2f2f2' },
        { name: 'kinetic', color: '#ff9f40' },
        { name: 'gravity', color: '#3fc1ff' },
        { name: 'spring', color: '#8be36b' },
        // The energy the user's edits put in (or took out), booked apart from the integrator's.
        { name: 'edit work', color: '#ff6bd6' },
      ]);
      step.setSeries([{ name: 'mean h', color: '#ffd85a' }]);
      evals.setSeries([{ name: 'evals', color: '#d66bff' }]);
    }
    time.setSeries([
      { name: 'sim ms', color: '#ff6b6b' },
      { name: 'fps', color: '#8be36b' },
    ]);
  }

  /** One sample per plot for the frame: energies, the mean integrator step, force evaluations,
   *  simulation ms and fps. */
  sample(steps: number[], simulated: number[], ms: number): void {
    const app = this.app;
    const { energy: e, step, evals, time } = app.plots;
    const evalDelta = app.runs.map((r) => {
      const now = r.sim.forceEvaluations();
      const d = now - r.evals;
      r.evals = now;
      return d;
    });
    // The integrator's own step: adaptive methods take several accepted steps per world step.
    const meanH = app.runs.map((r, k) => {
      const now = r.sim.acceptedSteps();
      const d = now - r.accepted;
      r.accepted = now;
      return d > 0 ? simulated[k] / d : steps[k] > 0 ? simulated[k] / steps[k] : NaN;
    });
    // Each sample at the simulated time of the run that got furthest (the timeline's clock).
    const t = app.timeline.now();
    if (app.runs.length > 1) {
      e.push(app.runs.map((r) => r.sim.totalEnergy()), t);
    } else {
      const terms = energy(app.sim);
      e.push([terms.total, terms.kinetic, terms.gravity, terms.spring, app.sim.editWork()], t);
    }
    step.push(meanH, t);
    evals.push(evalDelta, t);
    time.push([ms, app.loop.fps], t);
    this.plotsStale = true;
    this.drawPlots(false);
  }

  /** Wall time (performance.now) the plots were last drawn; unset until they are. */
  private plotsDrawn = -Infinity;
  /** Samples were taken since the plots were last drawn. */
  private plotsStale = false;

  /** Redraws the plots at most every PLOT_INTERVAL_MS while running (their four canvases cost
   *  about as much as the simulation of a light scene on a software rasteriser, and a curve
   *  moves a pixel or less a frame), and at once when `now` or once the run has stopped. */
  drawPlots(now: boolean): void {
    const wall = performance.now();
    if (!this.plotsStale || (!now && this.app.running && wall - this.plotsDrawn < PLOT_INTERVAL_MS)) return;
    this.plotsDrawn = wall;
    this.plotsStale = false;
    for (const p of Object.values(this.app.plots)) p.draw();
  }
}
