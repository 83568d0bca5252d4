// The engine's diagnosis (softstep::lab::diagnose) as the page runs it: in a worker, on the last
// good checkpoint's scene (Sim.checkpointSceneJson: where the run on screen began with its present
// model, method and step), with trials long enough to pass the explosion. Types mirror the
// engine's `Diagnosis`, `Trial`, `Remedy` and `Action`.
import type { Sim } from './index';

export type Verdict = 'stable' | 'numerical-instability' | 'not-fixed-by-smaller-steps' | 'integrator-failed';

export interface Trial {
  dt: number;
  exploded_at: number | null;
  failed_at: number | null;
  reason: string | null;
}

export type Action =
  | { kind: 'step'; dt: number }
  | { kind: 'method'; method: string }
  | { kind: 'stiffer'; factor: number };

export interface Remedy {
  action: Action;
  trial: Trial;
}

export interface Diagnosis {
  scene: string;
  integrator: string;
  dt: number;
  duration: number;
  verdict: Verdict;
  largest_stable_step: number | null;
  trials: Trial[];
  remedies: Remedy[];
}

export interface DiagnoseRequest {
  id: number;
  scene: string;
  dt: number;
  duration: number;
}

export type DiagnoseReply = { id: number; diagnosis: Diagnosis } | { id: number; error: string };

/** What a diagnosis of a stopped run covers: from the checkpoint, past the stop. */
export interface Replay {
  /** Simulated time of the checkpoint in the run on screen, s. */
  from: number;
  /** Simulated seconds each trial runs: to the stop and as far again (at least 1 s more). */
  duration: number;
  /** The step diagnosed, s. */
  dt: number;
}

/** The replay of a run stopped at `stoppedAt`. */
export function replay(sim: Sim, stoppedAt: number): Replay {
  const from = sim.checkpointTime();
  const span = Math.max(0, stoppedAt - from);
  return { from, duration: span + Math.max(1, span), dt: sim.maxStep() };
}

/** Runs diagnoses in a worker, one at a time: a new one (or `cancel`) ends the one before. */
export class Diagnoser {
  private worker: Worker | null = null;
  private next = 1;

  /** Diagnoses the sim's checkpoint over `r`; rejects with the engine's message. */
  run(sim: Sim, r: Replay): Promise<Diagnosis> {
    this.cancel();
    const worker = new Worker(new URL('./diagnose-worker.ts', import.meta.url), { type: 'module' });
    this.worker = worker;
    const id = this.next++;
    const request: DiagnoseRequest = { id, scene: sim.checkpointSceneJson(), dt: r.dt, duration: r.duration };
    return new Promise((resolve, reject) => {
      worker.onmessage = (ev: MessageEvent<DiagnoseReply>) => {
        if (ev.data.id !== id) return;
        this.cancel();
        if ('diagnosis' in ev.data) resolve(ev.data.diagnosis);
        else reject(new Error(ev.data.error));
      };
      worker.onerror = (ev) => {
        this.cancel();
        reject(new Error(ev.message || 'the diagnosis worker failed'));
      };
      worker.postMessage(request);
    });
  }

  /** Ends the diagnosis running, if any (its promise never settles). */
  cancel(): void {
    this.worker?.terminate();
    this.worker = null;
  }

  /** True while a diagnosis runs. */
  busy(): boolean {
    return this.worker !== null;
  }
}

/** The stability predictor's word on one method (the engine's `Prediction`). */
export interface Prediction {
  method: string;
  /** Largest stable step, s: null when stable at every step, 0 when at none. */
  largest_stable_step: number | null;
  amplitude_per_second: number;
  exact_amplitude_per_second: number;
}

export interface Predicted {
  stiffest_mode: { omega: number; zeta: number; lanczos_steps: number };
  methods: Prediction[];
}

/** The predictor at the sim's present state and step (`Sim.predictJson`). */
export function predicted(sim: Sim): Predicted {
  return JSON.parse(sim.predictJson(sim.maxStep())) as Predicted;
}
