// The sandbox benchmark (run by scripts/bench-web.sh): jello-10 under RK4 at 10 steps of 1 ms per
// frame. Prints (1) wasm vs native on the same work — the same frames of steps from the same start
// (each frame one World::run_steps: sim.runSteps in the page, the same call in native_bench),
// timed per frame; (2) the live page at 10 steps per frame: simulation ms per frame measured in
// the page (the least disturbed of five 8-second windows, each the median of its last 300
// frames), and the frame rate headless Chromium reaches with its software renderer; (3) cloth-32
// (1024 particles) drawn as its surface with the timeline recording every frame, the same way;
// (4) the timeline's memory against its bound over a long cloth-32 run (TIMELINE_SECONDS, 300).
import { execFileSync } from 'node:child_process';
import { serve, launch, open, screenshot } from './harness.mjs';

const SCENE = 'jello-10';
const METHOD = 'rk4';
const STEPS = 10;
const H = 0.001;
const FRAMES = Number(process.argv[2] ?? 200);
const LIVE_SECONDS = Number(process.argv[3] ?? 8);
/** Native and wasm alternate this many times; each frame's fastest round counts (the machine is shared). */
const ROUNDS = Number(process.argv[4] ?? 5);
/** Live windows of the page; the least disturbed counts. */
const LIVE_ROUNDS = Number(process.argv[5] ?? 5);
/** Wall seconds of the long timeline run (0: none). */
const TIMELINE_SECONDS = Number(process.env.TIMELINE_SECONDS ?? 300);

const median = (xs) => [...xs].sort((a, b) => a - b)[Math.floor(xs.length / 2)];
const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;

const server = await serve();
const context = await launch();
try {
  const page = await open(context, server.url, 'preset=drag');
  await page.evaluate(() => (window.softstep.app.halted = true));
  const rounds = [];
  for (let round = 0; round < ROUNDS; round++) {
    const native = JSON.parse(
      execFileSync(process.env.NATIVE_BENCH, [SCENE, METHOD, String(STEPS), String(H), String(FRAMES)], { encoding: 'utf8' }),
    );
    const wasm = await page.evaluate(
      ({ SCENE, METHOD, STEPS, H, FRAMES }) => {
        const sim = window.softstep.engine.Sim.fromPreset(SCENE);
        sim.setMethod(METHOD);
        const times = [];
        for (let f = 0; f < FRAMES; f++) {
          const t0 = performance.now();
          sim.runSteps(STEPS, H); // the engine's loop (World::run_steps), as native_bench runs it
          times.push(performance.now() - t0);
        }
        const out = { times, hash: sim.stateHash() };
        sim.free();
        return out;
      },
      { SCENE, METHOD, STEPS, H, FRAMES },
    );
    rounds.push({ native, wasm });
  }
  await page.close();

  // The live page: the sandbox's own loop, 10 steps a frame, budget lifted so it measures the work.
  // The page shares the machine with the browser's renderer and whatever else runs, so it is
  // opened LIVE_ROUNDS times and the least disturbed window (lowest median) counts, as for the
  // rounds above; every window's median is reported.
  const windows = [];
  for (let round = 0; round < LIVE_ROUNDS; round++) {
    const live = await open(context, server.url, `preset=${SCENE}&method=${METHOD}&maxStep=${H}&stepsPerFrame=${STEPS}&budgetMs=1000`);
    const start = await live.evaluate(() => performance.now());
    await live.evaluate(() => {
      window.__frames = 0;
      const tick = () => {
        window.__frames++;
        requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
    });
    await live.waitForTimeout(LIVE_SECONDS * 1000);
    const out = await live.evaluate(() => {
      const { app } = window.softstep;
      return { ms: app.plots.time.series[0].values.slice(), frames: window.__frames, now: performance.now(), t: app.sim.time() };
    });
    out.fps = out.frames / ((out.now - start) / 1000);
    out.median = median(out.ms);
    windows.push(out);
    if (round === LIVE_ROUNDS - 1) await screenshot(live, 'bench-jello-10');
    await live.close();
  }
  const liveOut = windows.reduce((best, w) => (w.median < best.median ? w : best));

  // A second live scene: cloth-32 (1024 particles) drawn as its surface, the timeline recording
  // every frame (its memory read at the end). The least disturbed window counts.
  const clothWindows = [];
  for (let round = 0; round < LIVE_ROUNDS; round++) {
    const live = await open(context, server.url, 'preset=cloth-32');
    const start = await live.evaluate(() => {
      window.__frames = 0;
      const tick = () => {
        window.__frames++;
        requestAnimationFrame(tick);
      };
      requestAnimationFrame(tick);
      return performance.now();
    });
    await live.waitForTimeout(LIVE_SECONDS * 1000);
    const out = await live.evaluate(() => {
      const { app } = window.softstep;
      const s = app.sim;
      return {
        ms: app.plots.time.series[0].values.slice(),
        frames: window.__frames,
        now: performance.now(),
        t: s.time(),
        moments: s.timelineLength(),
        timeline_mb: s.timelineBytes() / 1048576,
      };
    });
    out.fps = out.frames / ((out.now - start) / 1000);
    out.median = median(out.ms);
    clothWindows.push(out);
    if (round === LIVE_ROUNDS - 1) await screenshot(live, 'bench-cloth-32');
    await live.close();
  }
  const cloth = clothWindows.reduce((best, w) => (w.median < best.median ? w : best));

  // The timeline's memory over a long run: cloth-32 recording for TIMELINE_SECONDS of wall time
  // (default 300, the five minutes), its bytes read every 5 s against its bound.
  const longRun = { seconds: TIMELINE_SECONDS, samples: 0, max_mb: 0, bound_mb: 0, within: true };
  if (TIMELINE_SECONDS > 0) {
    const live = await open(context, server.url, 'preset=cloth-32');
    const t0 = Date.now();
    while (Date.now() - t0 < TIMELINE_SECONDS * 1000) {
      await live.waitForTimeout(5000);
      const m = await live.evaluate(() => {
        const s = window.softstep.app.sim;
        return { bytes: s.timelineBytes(), bound: s.timelineBound(), t: s.time(), frames: window.softstep.app.loop.frames };
      });
      longRun.samples++;
      longRun.max_mb = Math.max(longRun.max_mb, m.bytes / 1048576);
      longRun.bound_mb = m.bound / 1048576;
      longRun.within &&= m.bytes <= m.bound;
      longRun.simulated_seconds = m.t;
      longRun.frames = m.frames;
    }
    longRun.fps = longRun.frames / ((Date.now() - t0) / 1000);
    await live.close();
  }
  const liveFps = liveOut.fps;
  const freeFall = Math.min(90, FRAMES); // before the lattice reaches the floor (≈ 1 s)

  // Every round does the same work frame by frame, so each frame's fastest round is its cost with
  // the least interference from whatever else the machine runs.
  const fastest = (side) => Array.from({ length: FRAMES }, (_, f) => Math.min(...rounds.map((r) => side(r)[f])));
  const nativeTimes = fastest((r) => r.native.times_ms);
  const wasmTimes = fastest((r) => r.wasm.times);
  const nativeMedian = median(nativeTimes);
  const nativeMean = mean(nativeTimes);
  const wasmMedian = median(wasmTimes);
  const wasmMean = mean(wasmTimes);
  const wasmFreeFall = median(wasmTimes.slice(0, freeFall));
  const nativeFreeFall = median(nativeTimes.slice(0, freeFall));
  const report = {
    rounds: ROUNDS,
    work: `${SCENE}, ${METHOD}, ${STEPS} steps of ${H} s per frame, ${FRAMES} frames from the start`,
    native_ms_per_frame: { median: nativeMedian, mean: nativeMean },
    wasm_ms_per_frame: { median: wasmMedian, mean: wasmMean },
    native_free_fall_ms_per_frame_median: nativeFreeFall,
    wasm_free_fall_ms_per_frame_median: wasmFreeFall,
    wasm_speed_vs_native_free_fall: nativeFreeFall / wasmFreeFall,
    wasm_speed_vs_native_median: nativeMedian / wasmMedian,
    wasm_speed_vs_native_mean: nativeMean / wasmMean,
    same_state_hash: rounds.every((r) => r.native.state_hash === r.wasm.hash),
    // Each round's own medians: how much the machine disturbed each side.
    round_medians: rounds.map((r) => ({ native: median(r.native.times_ms), wasm: median(r.wasm.times) })),
    page_sim_ms_per_frame: { median: liveOut.median, mean: mean(liveOut.ms), frames: liveOut.ms.length },
    page_window_medians: windows.map((w) => w.median),
    page_fps_headless_software: liveFps,
    page_simulated_seconds: liveOut.t,
    cloth_32_surface_timeline: {
      sim_ms_per_frame_median: cloth.median,
      fps_headless_software: cloth.fps,
      simulated_seconds: cloth.t,
      timeline_frames: cloth.moments,
      timeline_mb: cloth.timeline_mb,
      window_fps: clothWindows.map((w) => w.fps),
    },
    timeline_long_run: longRun,
  };
  console.log(JSON.stringify(report, null, 2));
  console.log(
    `jello-10 RK4 ×10/frame: wasm ${report.wasm_ms_per_frame.median.toFixed(2)} ms/frame median ` +
      `(native ${report.native_ms_per_frame.median.toFixed(2)}), wasm/native speed ${report.wasm_speed_vs_native_median.toFixed(2)}×; ` +
      `in the page ${report.page_sim_ms_per_frame.median.toFixed(2)} ms/frame median, ${liveFps.toFixed(1)} fps headless`,
  );
  console.log(
    `cloth-32 surface, timeline recording: ${cloth.median.toFixed(2)} ms/frame median, ${cloth.fps.toFixed(1)} fps headless, ` +
      `timeline ${cloth.moments} frames in ${cloth.timeline_mb.toFixed(1)} MB`,
  );
  if (TIMELINE_SECONDS > 0) {
    console.log(
      `cloth-32 timeline over ${TIMELINE_SECONDS} s: at most ${longRun.max_mb.toFixed(1)} MB of its ${longRun.bound_mb.toFixed(0)} MB bound ` +
        `(${longRun.samples} readings, ${longRun.within ? 'always within' : 'OVER THE BOUND'}), ${longRun.fps.toFixed(1)} fps`,
    );
  }
} finally {
  await context.close();
  await server.close();
}
