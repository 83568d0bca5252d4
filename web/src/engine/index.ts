// The engine, as the page sees it: the wasm `Sim` (names mirror the Rust core: World::set_method →
// sim.setMethod, State::hash_bits → sim.stateHash) plus zero-copy views of its memory.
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

export interface MethodInfo {
  name: string;
  order: number;
  evaluations: number;
  adaptive: boolean;
  implicit: boolean;
  multistep: boolean;
}

/** Methods with their order and force evaluations per step. */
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

export interface Stats {
  steps: number;
  force_evaluations: number;
  contacts: number;
  accepted_steps: number;
  rejected_steps: number;
  solver_iterations: number;
  min_step: number;
  max_step: number;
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
  energy_gain: number;
}

/** The explosion that stopped the sim, or null. */
export function explosion(sim: Sim): Explosion | null {
  const text = sim.explosionJson();
  return text ? (JSON.parse(text) as Explosion) : null;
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
