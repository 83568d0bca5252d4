//! The native side of the wasm determinism test: steps a preset or scene file with the engine
//! directly (no glue, the engine's `World::run_steps`, as the page's `sim.runSteps`) and prints the
//! state hash in the CLI's `state_hash` format, the counters, and the audit's spring energy,
//! dissipated energy and worst stretch (the force kernel's measurements).
//!
//! `cargo run --release -p softstep-wasm --example native_hash -- SCENE METHOD STEPS H`
//! prints `{"scene": …, "method": …, "steps": N, "force_evaluations": …, "contacts": …, "h": H,
//! "exploded": …, "state_hash": "0123456789abcdef",
//! "spring_energy": …, "dissipated": …, "largest_stretch_seen": …}`.

use std::process::ExitCode;

use softstep::{presets, Method, Scene};

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, method, steps, h] = &args[..] else {
        eprintln!("usage: native_hash SCENE METHOD STEPS H");
        return ExitCode::from(2);
    };
    let loaded = match presets::preset(scene) {
        Some(s) => Ok(s),
        None => Scene::load(std::path::Path::new(scene)),
    };
    let run = || -> Result<String, String> {
        let scene_def = loaded.map_err(|e| e.to_string())?;
        let mut world = scene_def.world(scene).map_err(|e| e.to_string())?;
        let method: Method = method.parse().map_err(|e: softstep::integrate::UnknownMethod| e.to_string())?;
        let steps: u64 = steps.parse().map_err(|e| format!("STEPS: {e}"))?;
        let h: f64 = h.parse().map_err(|e| format!("H: {e}"))?;
        world.set_method(method);
        // An explosion, as the page's `sim.exploded` (an integrator that stopped is not one).
        let stop = world.run_steps(steps, h, |_| std::ops::ControlFlow::Continue(())).err();
        let exploded = stop.is_some_and(|s| s.explosion().is_some());
        Ok(serde_json::json!({
            "scene": scene,
            "method": method.name(),
            "steps": world.stats().steps,
            "force_evaluations": world.stats().force_evaluations,
            "contacts": world.stats().contacts,
            "h": h,
            "exploded": exploded,
            "state_hash": format!("{:016x}", world.state().hash_bits()),
            "spring_energy": world.audit().current.spring,
            "dissipated": world.audit().dissipated(),
            "largest_stretch_seen": world.audit().largest_stretch_seen,
        })
        .to_string())
    };
    match run() {
        Ok(line) => {
            println!("{line}");
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("native_hash: {e}");
            ExitCode::FAILURE
        }
    }
}
