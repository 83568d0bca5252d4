// The sandbox's parameters: what the user set on top of the scene's own values. They live in the
// URL (?preset=gona-blow&method=rk4&maxStep=0.005 …) so a link restores the setup. Two kinds:
// the page's own (preset, compare, overlay, budgetMs, timelineMb, userForce, keep), which stay when the scene changes,
// and edits of the scene (constants, integrator, step …), which belong to the scene on screen:
// a new scene, a reset or "Restore scene defaults" drops them, unless `keep` is set.
import type { Sim } from './index';

export interface Params {
  preset: string;
  method?: string;
  maxStep?: number;
  timeScale?: number;
  fixedStep?: boolean;
  gravity?: [number, number, number];
  drag?: number;
  restitution?: number;
  friction?: number;
  stiffness?: number;
  damping?: number;
  mouseStiffness?: number;
  userForce?: number;
  /** Adaptive methods' relative and absolute tolerances. */
  rtol?: number;
  atol?: number;
  /** Exactly this many steps of the max step per frame (the classic demo's "iterations", the
   *  engine's `Settings::steps_per_frame`); unset or 0: as many as the frame's simulated time needs. */
  stepsPerFrame?: number;
  /** The position-based solvers' substeps per step, sweeps per substep, PBD's stiffness k and
   *  soft-step's relax pass (the engine's `StepControl` fields). */
  substeps?: number;
  iterations?: number;
  pbdStiffness?: number;
  softStepRelax?: boolean;
  /** Projective dynamics' local–global iterations per step (`StepControl::projective_iterations`). */
  projectiveIterations?: number;
  /** How xpbd sweeps its constraints (`StepControl::constraint_solver`: gauss-seidel, jacobi,
   *  coloured-gauss-seidel). */
  constraintSolver?: string;
  /** Milliseconds of simulation work a frame may use (default FRAME_BUDGET_MS). */
  budgetMs?: number;
  /** Compare mode: the methods run side by side (2 to 4). */
  compare?: string[];
  /** Compare mode draws every run in one view as tinted ghosts instead of one viewport each. */
  overlay?: boolean;
  /** The timeline's memory bound, MB (default TIMELINE_MB; a small one keeps a test fast). */
  timelineMb?: number;
  /** "Keep my settings when I switch scenes": the edits carry over to the next scene and through
   *  Reset (off unless set). */
  keep?: boolean;
}

/** The parameters of the page rather than of a scene: they stay when the scene changes. */
export function pageOnly(p: Params): Params {
  const q: Params = { preset: p.preset };
  if (p.compare) q.compare = p.compare;
  if (p.overlay) q.overlay = true;
  if (p.timelineMb !== undefined) q.timelineMb = p.timelineMb;
  if (p.budgetMs !== undefined) q.budgetMs = p.budgetMs;
  if (p.userForce !== undefined) q.userForce = p.userForce;
  if (p.keep) q.keep = true;
  return q;
}

/** A scene's own settings, read from a sim before any parameter is applied to it. */
export function sceneDefaults(sim: Sim, preset: string): Params {
  const g = sim.gravity();
  return {
    preset,
    method: sim.method(),
    maxStep: sim.maxStep(),
    timeScale: sim.timeScale(),
    fixedStep: sim.fixedStep(),
    gravity: [g[0], g[1], g[2]],
    drag: sim.drag(),
    restitution: sim.restitution(),
    friction: sim.friction(),
    stiffness: sim.springStiffness(),
    damping: sim.springDamping(),
    mouseStiffness: sim.mouseStiffness(),
    rtol: sim.rtol(),
    atol: sim.atol(),
    stepsPerFrame: sim.stepsPerFrame(),
    substeps: sim.substeps(),
    iterations: sim.constraintIterations(),
    pbdStiffness: sim.pbdStiffness(),
    softStepRelax: sim.softStepRelax(),
    projectiveIterations: sim.projectiveIterations(),
    constraintSolver: sim.constraintSolver(),
  };
}

/** The parameters that differ from the scene's own values (what the URL records). */
export function edits(p: Params, defaults: Params): Params {
  const out: Params = { ...p };
  const same = (a: unknown, b: unknown) =>
    Array.isArray(a) && Array.isArray(b) ? a.length === b.length && a.every((v, k) => v === b[k]) : a === b;
  for (const k of Object.keys(out) as (keyof Params)[]) {
    if (k === 'preset') continue;
    if (k in defaults && same(out[k], defaults[k])) delete out[k];
  }
  return out;
}

export const DEFAULT_PRESET = 'box-good';
/** Most methods compare mode runs at once (one viewport each, 2×2). */
export const MAX_COMPARED = 4;
/** Newtons the arrow keys push with when the URL does not say. */
export const DEFAULT_USER_FORCE = 1;

const NUMBER_KEYS = [
  'maxStep',
  'timeScale',
  'drag',
  'restitution',
  'friction',
  'stiffness',
  'damping',
  'mouseStiffness',
  'userForce',
  'rtol',
  'atol',
  'stepsPerFrame',
  'substeps',
  'iterations',
  'pbdStiffness',
  'projectiveIterations',
  'budgetMs',
  'timelineMb',
] as const;

/** Reads parameters from a query string; unknown or malformed values are ignored. */
export function fromQuery(query: string): Params {
  const q = new URLSearchParams(query);
  const p: Params = { preset: q.get('preset') || DEFAULT_PRESET };
  const method = q.get('method');
  if (method) p.method = method;
  const solver = q.get('constraintSolver');
  if (solver) p.constraintSolver = solver;
  for (const k of NUMBER_KEYS) {
    const v = q.get(k);
    if (v !== null && v !== '' && Number.isFinite(Number(v))) p[k] = Number(v);
  }
  const fixed = q.get('fixedStep');
  if (fixed !== null) p.fixedStep = fixed === '1' || fixed === 'true';
  const relax = q.get('softStepRelax');
  if (relax !== null) p.softStepRelax = relax === '1' || relax === 'true';
  const g = q.get('gravity');
  if (g) {
    const parts = g.split(',').map(Number);
    if (parts.length === 3 && parts.every(Number.isFinite)) p.gravity = [parts[0], parts[1], parts[2]];
  }
  const compare = q.get('compare');
  if (compare) p.compare = compare.split(',').filter(Boolean).slice(0, MAX_COMPARED);
  const keep = q.get('keep');
  if (keep === '1' || keep === 'true') p.keep = true;
  const overlay = q.get('overlay');
  if (overlay === '1' || overlay === 'true') p.overlay = true;
  return p;
}

/** The query string of a parameter set (only what is set). */
export function toQuery(p: Params): string {
  const q = new URLSearchParams();
  q.set('preset', p.preset);
  if (p.method) q.set('method', p.method);
  if (p.constraintSolver) q.set('constraintSolver', p.constraintSolver);
  for (const k of NUMBER_KEYS) {
    const v = p[k];
    if (v !== undefined) q.set(k, String(v));
  }
  if (p.fixedStep !== undefined) q.set('fixedStep', p.fixedStep ? '1' : '0');
  if (p.softStepRelax !== undefined) q.set('softStepRelax', p.softStepRelax ? '1' : '0');
  if (p.gravity) q.set('gravity', p.gravity.join(','));
  if (p.compare && p.compare.length > 1) q.set('compare', p.compare.join(','));
  if (p.keep) q.set('keep', '1');
  if (p.overlay) q.set('overlay', '1');
  return q.toString();
}

/** Applies the parameters that are set to a sim (method: the sim's own unless `method` given). */
export function apply(sim: Sim, p: Params, method?: string): void {
  const m = method ?? p.method;
  if (m) sim.setMethod(m);
  if (p.maxStep !== undefined) sim.setMaxStep(p.maxStep);
  if (p.timeScale !== undefined) sim.setTimeScale(p.timeScale);
  if (p.fixedStep !== undefined) sim.setFixedStep(p.fixedStep);
  if (p.gravity) sim.setGravity(p.gravity[0], p.gravity[1], p.gravity[2]);
  if (p.drag !== undefined) sim.setDrag(p.drag);
  if (p.restitution !== undefined) sim.setRestitution(p.restitution);
  if (p.friction !== undefined) sim.setFriction(p.friction);
  if (p.stiffness !== undefined || p.damping !== undefined) {
    sim.setAllSprings(p.stiffness ?? sim.springStiffness(), p.damping ?? sim.springDamping());
  }
  if (p.mouseStiffness !== undefined) sim.setMouseStiffness(p.mouseStiffness);
  if (p.rtol !== undefined || p.atol !== undefined) sim.setTolerances(p.rtol ?? sim.rtol(), p.atol ?? sim.atol());
  if (p.stepsPerFrame !== undefined) sim.setStepsPerFrame(stepsPerFrame(p.stepsPerFrame));
  if ([p.substeps, p.iterations, p.pbdStiffness, p.softStepRelax].some((v) => v !== undefined)) {
    sim.setPositionBased(
      p.substeps ?? sim.substeps(),
      p.iterations ?? sim.constraintIterations(),
      p.pbdStiffness ?? sim.pbdStiffness(),
      p.softStepRelax ?? sim.softStepRelax(),
    );
  }
  if (p.projectiveIterations !== undefined) sim.setProjectiveIterations(p.projectiveIterations);
  if (p.constraintSolver !== undefined) sim.setConstraintSolver(p.constraintSolver);
}

/** The steps-per-frame setting of a parameter: a whole number, 0 (paced by the clock) for 0 or
 *  less. */
export function stepsPerFrame(n: number): number {
  return n > 0 ? Math.min(Math.floor(n), 0xffffffff) : 0;
}
