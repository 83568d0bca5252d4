//! The column's "halve the step" test on what the page shows: the engine's own diagnosis
//! ([`softstep::lab::diagnose`], the CLI's `softstep diagnose`), run on a copy of the last good
//! checkpoint: the state where the run on screen began with its present model, method and step
//! (the scene's start, or just after the latest edit, change of method or step, or remedy). So
//! after a Kaboom it replays the very run that exploded — the same model from the same state —
//! and the energy ledger of each trial starts where the exploded run's did (a checkpoint taken
//! mid-run would start the ledger late and miss energy injected before it). The page runs it in
//! a worker (a second `Sim` made from `checkpointSceneJson`), so it keeps drawing meanwhile.

use softstep::lab::diagnose::diagnose;
use softstep::lab::predict::{predict, stiffest_mode};
use softstep::Scene;
use wasm_bindgen::prelude::*;

use crate::sim::Sim;

#[wasm_bindgen]
impl Sim {
    /// The diagnosis of the present integrator at step `dt` over trials of `duration` simulated
    /// seconds from the present state, as JSON: `{"verdict": "stable" | "numerical-instability" |
    /// "not-fixed-by-smaller-steps" | "integrator-failed", "largest_stable_step", "trials": [{"dt",
    /// "exploded_at", "failed_at", "reason"}], "remedies": [{"action": {"kind": "step", "dt"} |
    /// {"kind": "method", "method"} | {"kind": "stiffer", "factor"}, "trial"}], …}` (remedies: only
    /// those whose own trial ran clean). It runs up to 17 trials and 4 remedy trials: call it from
    /// a worker for large scenes.
    #[wasm_bindgen(js_name = diagnoseJson)]
    pub fn diagnose_json(&self, dt: f64, duration: f64) -> Result<String, String> {
        let scene = Scene::from_world(&self.scene.name, None, &self.world);
        let d = diagnose(&scene, "the present state", self.world.method(), dt, duration)
            .map_err(|e| e.to_string())?;
        Ok(serde_json::to_string(&d).expect("a diagnosis serialises"))
    }

    /// The stability predictor at the present state ([`softstep::lab::predict`], `softstep
    /// diagnose --predict`): `{"stiffest_mode": {"omega", "zeta", "lanczos_steps"}, "methods":
    /// [{"method", "largest_stable_step" (null: stable at every step, 0: at none),
    /// "amplitude_per_second", "exact_amplitude_per_second"}]}` at step `dt`. About 60 force
    /// Jacobian products: cheap enough for every edit, not for every frame of a large scene.
    #[wasm_bindgen(js_name = predictJson)]
    pub fn predict_json(&self, dt: f64) -> String {
        let mode = stiffest_mode(self.world.model(), &self.world.external, self.world.state());
        let control = softstep::ode::StepControl { max_step: dt, ..*self.world.step_control() };
        serde_json::json!({ "stiffest_mode": mode, "methods": predict(mode, &control) }).to_string()
    }

    /// Simulated time of the last good checkpoint, s.
    #[wasm_bindgen(js_name = checkpointTime)]
    pub fn checkpoint_time(&self) -> f64 {
        self.checkpoint.t
    }

    /// Back to the last good checkpoint's state (its time included), where a diagnosis's trials
    /// began: a remedy the diagnosis saw hold from there restarts from there. The world is
    /// stopped until `clearExplosion`.
    #[wasm_bindgen(js_name = restoreCheckpoint)]
    pub fn restore_checkpoint(&mut self) {
        let checkpoint = self.checkpoint.clone();
        self.world.edit(|_, state| state.clone_from(&checkpoint));
        // The moments after the checkpoint were the run the remedy replaces.
        self.timeline.clear();
        self.record_moment();
    }

    /// The last good checkpoint as scene JSON: the present model, method and settings at the
    /// checkpoint's state (what the diagnosis worker loads).
    #[wasm_bindgen(js_name = checkpointSceneJson)]
    pub fn checkpoint_scene_json(&self) -> String {
        Scene::from_world_at(&self.scene.name, None, &self.world, &self.checkpoint).to_json()
    }
}

#[cfg(test)]
mod tests {
    use crate::sim::Sim;

    #[test]
    fn the_page_diagnoses_with_the_engines_verdicts() {
        let mut sim = Sim::from_preset("gona-blow").unwrap();
        sim.set_method("euler").unwrap();
        let d: serde_json::Value = serde_json::from_str(&sim.diagnose_json(0.01, 100.0).unwrap()).unwrap();
        assert_eq!(d["verdict"], "numerical-instability", "{d}");
        let h = d["largest_stable_step"].as_f64().unwrap();
        assert!(h > 0.004 && h < 0.01, "largest stable step {h}");
        assert_eq!(d["remedies"][0]["action"]["kind"], "step", "the stable step comes first: {d}");
        assert!(sim.diagnose_json(-1.0, 1.0).is_err(), "a bad step is refused");
    }

    #[test]
    fn the_checkpoint_is_the_last_good_state_not_the_exploded_one() {
        let mut sim = Sim::from_preset("gona-blow").unwrap();
        sim.set_method("euler").unwrap();
        sim.run(100.0, 0.01);
        assert!(sim.exploded());
        let exploded_at = sim.time();
        let t = sim.checkpoint_time();
        assert_eq!(t, 0.0, "no edit: the checkpoint is the start");
        // Running past the explosion does not move the checkpoint.
        assert!(sim.keep_going());
        sim.run(5.0, 0.01);
        assert_eq!(sim.checkpoint_time(), t);
        // The checkpoint's scene replays the explosion.
        let replay = Sim::from_scene_json(&sim.checkpoint_scene_json(), "checkpoint").unwrap();
        let d: serde_json::Value =
            serde_json::from_str(&replay.diagnose_json(0.01, exploded_at - t + 1.0).unwrap()).unwrap();
        assert_eq!(d["verdict"], "numerical-instability", "{d}");
        // A remedy restarts from the checkpoint the trials began at.
        sim.restore_checkpoint();
        assert_eq!(sim.time(), 0.0);
        sim.set_max_step(0.005).unwrap();
        sim.clear_explosion();
        sim.run(exploded_at + 5.0, 0.005);
        assert!(!sim.exploded(), "the halved step holds from the checkpoint");
    }

    #[test]
    fn the_page_predicts_with_the_engines_predictor() {
        let sim = Sim::from_preset("gona-blow").unwrap();
        let p: serde_json::Value = serde_json::from_str(&sim.predict_json(0.01)).unwrap();
        let euler = p["methods"].as_array().unwrap().iter().find(|m| m["method"] == "euler").unwrap();
        let h = euler["largest_stable_step"].as_f64().unwrap();
        assert!(h > 0.004 && h < 0.007, "{euler}");
        assert!(p["stiffest_mode"]["omega"].as_f64().unwrap() > 10.0);
    }

    #[test]
    fn an_edit_moves_the_checkpoint_to_the_edited_scene() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        sim.run(2.5, 0.01);
        assert_eq!(sim.checkpoint_time(), 0.0, "running does not move it");
        sim.set_gravity(0.0, -2.0, 0.0).unwrap();
        assert_eq!(sim.checkpoint_time(), sim.time());
        sim.run(1.0, 0.01);
        sim.set_max_step(0.005).unwrap();
        assert_eq!(sim.checkpoint_time(), sim.time(), "a new step starts a new run");
        assert!(sim.set_max_step(-1.0).is_err());
        let t = sim.checkpoint_time();
        sim.run(1.0, 0.01);
        assert!(sim.set_gravity(f64::NAN, 0.0, 0.0).is_err());
        assert_eq!(sim.checkpoint_time(), t, "a refused edit changes nothing");
    }
}
