// The engine, as the page sees it: the wasm `Sim` (names mirror the Rust core: World::set_method →
// sim.setMethod, World::step_once → sim.stepOnce, State::hash_bits → sim.stateHash), zero-copy
// views of its memory, and types for its JSON (Stats, Explosion, Failure, MethodInfo) with the
// engine's field names.
import init, {
  Sim,
  FrameReport,
  methods as wasmMethods,
  methodsJson,
  presetMenu as wasmPresetMenu,
  presetsJson,
} from '../wasm/pkg/softstep.js';

export { Sim, FrameReport };

let memory: WebAssembly.Memory | null = null;

/** Loads and instantiates the wasm module (once). */
export async function loadEngine(): Promise<void> {
  if (memory) return;
  const out = await init();
  memory = out.memory;
}

function mem(): ArrayBuffer {
  if (!memory) throw new Error('engine not loaded: await loadEngine() first');
  return memory.buffer as ArrayBuffer;
}

/** Every integration method, in the engine's order (Method::ALL). */
export function methods(): string[] {
  return wasmMethods();
}

/** One entry of `methodsJson()`: a method's facts from the engine's one table of methods. */
export interface MethodInfo {
  name: string;
  order: number;
  evaluations: number;
  /** Where its steps are stable (`real axis 2.785, undamped 2.828`, `A- and L-stable`, `adaptive` …). */
  stability: string;
  /** What the method is, in one sentence. */
  summary: string;
  adaptive: boolean;
  implicit: boolean;
  multistep: boolean;
  /** Springs as constraints in substeps (xpbd, pbd, soft-step): the substep settings apply. */
  substeps_inside: boolean;
  /** Works on the springs themselves (the substep solvers and projective dynamics). */
  position_based: boolean;
  /** Projective dynamics: its local–global iterations per step apply. */
  projective: boolean;
}

/** Methods with their facts (order, force evaluations per step, stability, summary …). */
export function methodInfo(): MethodInfo[] {
  return JSON.parse(methodsJson()) as MethodInfo[];
}

/** Presets offered in the menu. */
export function presetMenu(): string[] {
  return wasmPresetMenu();
}

/** Preset families with descriptions (`jello-N` …). */
export function presetCatalog(): { name: string; description: string }[] {
  return JSON.parse(presetsJson());
}

/** The engine's positions [x0 y0 z0 x1 …] as a Float64Array over wasm memory (no copy). Remake it
 *  every frame: memory growth detaches old views. */
export function positions(sim: Sim): Float64Array {
  return new Float64Array(mem(), sim.positionsPtr(), sim.positionsLen());
}

/** Spring segment end points (6 f32 per spring), valid after sim.updateSpringBuffers(). */
export function segments(sim: Sim): Float32Array {
  return new Float32Array(mem(), sim.segmentsPtr(), 6 * sim.springCount());
}

/** Spring strain (|d| − L)/L, twice per spring, valid after sim.updateSpringBuffers(). */
export function strain(sim: Sim): Float32Array {
  return new Float32Array(mem(), sim.strainPtr(), 2 * sim.springCount());
}

/** Each particle's mean spring strain (1 f32 per particle), valid after sim.updateSpringBuffers(). */
export function particleStrain(sim: Sim): Float32Array {
  return new Float32Array(mem(), sim.particleStrainPtr(), sim.particleCount());
}

/** The engine's `Stats` (statsJson): counters since the world was made. */
export interface Stats {
  steps: number;
  force_evaluations: number;
  contacts: number;
  accepted_steps: number;
  rejected_steps: number;
  solver_iterations: number;
  /** Smallest integrator step taken, s (0 before the first). */
  smallest_step_taken: number;
  /** Largest integrator step taken, s (0 before the first). */
  largest_step_taken: number;
  /** Where Hairer's stiffness test (dormand-prince, dop853) first found the world stiff, with
   * the engine's advice (try radau5 or implicit-euler); null otherwise. */
  stiffness: { t: number; ratio: number; advice: string } | null;
}

export function stats(sim: Sim): Stats {
  return JSON.parse(sim.statsJson()) as Stats;
}

export interface Explosion {
  time: number;
  reason: { kind: string; injected?: number; scale?: number; spring?: number; stretch?: number };
  message: string;
  method: string;
  max_step: number;
  injected: number | null;
  /** Null when the energy is not finite (JSON has no ∞). */
  energy_gain: number | null;
}

/** The explosion that stopped the sim, or null. */
export function explosion(sim: Sim): Explosion | null {
  return explosionFrom(sim.explosionJson());
}

/** An explosion from the engine's JSON (`explosionJson`, `passedExplosionJson`); "" is none. */
export function explosionFrom(text: string): Explosion | null {
  return text ? (JSON.parse(text) as Explosion) : null;
}

/** What failed, by kind, with its own numbers (the engine's `SolveError`). */
export type FailureDetail =
  /** The error estimate stayed above the tolerance at the smallest step: `error` tolerances
   *  (null: infinitely many) at step `h` from `t`. */
  | { kind: 'step-size-underflow'; detail: { t: number; h: number; error: number | null } }
  /** An implicit method's inner linear solve did not reach its tolerance. */
  | { kind: 'solver-failed'; detail: { t: number; iterations: number; residual: number; tolerance: number } }
  | { kind: 'budget-exhausted'; detail: { t: number; steps: number; budget: number } }
  /** An adaptive method needed more than the engine's MAX_SUBSTEPS substeps in one step `h`. */
  | { kind: 'too-many-substeps'; detail: { t: number; h: number; substeps: number; last: number } }
  | { kind: 'non-finite'; detail: { t: number } }
  | { kind: 'needs-second-order' | 'needs-jacobian'; detail: { method: string } }
  | { kind: 'control'; detail: { field: string; problem: string } };

/** A failed integrator (`Stop::Failed`): not an explosion, nothing is known to have blown up. */
export type Failure = FailureDetail & {
  /** Time of the last good state, which the world keeps, s. */
  time: number;
  /** The engine's text of the stop. */
  message: string;
  /** The engine's text of the failure alone. */
  error: string;
  method: string;
  adaptive: boolean;
  implicit: boolean;
  max_step: number;
  min_step: number;
  rtol: number;
  atol: number;
};

/** The integrator failure that stopped the sim, or null. */
export function failure(sim: Sim): Failure | null {
  const text = sim.failureJson();
  return text ? (JSON.parse(text) as Failure) : null;
}

/** Why a sim stopped: an explosion, a failed integrator, or null while it runs. */
export type Stopped = { explosion: Explosion } | { failure: Failure } | null;

export function stopped(sim: Sim): Stopped {
  const e = explosion(sim);
  if (e) return { explosion: e };
  const f = failure(sim);
  return f ? { failure: f } : null;
}

export interface EnergyTerms {
  kinetic: number;
  gravity: number;
  spring: number;
  total: number;
}

export function energy(sim: Sim): EnergyTerms {
  return {
    kinetic: sim.kinetic(),
    gravity: sim.gravityEnergy(),
    spring: sim.springEnergy(),
    total: sim.totalEnergy(),
  };
}

/** Where a scene comes from, so the same scene can be rebuilt (reset, compare mode). */
export type Source =
  | { kind: 'preset'; name: string }
  | { kind: 'json'; text: string; origin: string }
  | { kind: 'obj'; text: string; origin: string };

/** A new Sim of the source; throws the engine's message (file and field) on a bad scene. */
export function build(source: Source): Sim {
  try {
    switch (source.kind) {
      case 'preset':
        return Sim.fromPreset(source.name);
      case 'json':
        return Sim.fromSceneJson(source.text, source.origin);
      case 'obj':
        return Sim.fromObj(source.text, source.origin);
    }
  } catch (e) {
    throw new Error(String(e instanceof Error ? e.message : e));
  }
}
