// The diagnosis worker: a second engine instance that runs the engine's "halve the step" test
// (Sim.diagnoseJson, the CLI's `softstep diagnose`) on the checkpoint's scene, so the page keeps
// drawing while the trials run. One request at a time; the page terminates the worker to cancel.
import init, { Sim } from '../wasm/pkg/softstep.js';
import type { DiagnoseReply, DiagnoseRequest } from './diagnose';

/** The worker's global scope (the page's types know only Window's). */
const scope = self as unknown as {
  onmessage: ((ev: MessageEvent<DiagnoseRequest>) => void) | null;
  postMessage(reply: DiagnoseReply): void;
};

const ready = init();

scope.onmessage = async (ev: MessageEvent<DiagnoseRequest>) => {
  const req = ev.data;
  let reply: DiagnoseReply;
  try {
    await ready;
    const sim = Sim.fromSceneJson(req.scene, 'the checkpoint');
    try {
      reply = { id: req.id, diagnosis: JSON.parse(sim.diagnoseJson(req.dt, req.duration)) };
    } finally {
      sim.free();
    }
  } catch (e) {
    reply = { id: req.id, error: e instanceof Error ? e.message : String(e) };
  }
  scope.postMessage(reply);
};
