//! The [`Sim`] type: construction (a preset, scene JSON, an OBJ mesh), reset and save; stepping,
//! always through the engine's own drivers ([`World::advance`], [`World::step_once`],
//! [`World::run_steps`], [`World::run`]); and the step settings, each changed through the
//! engine's validation ([`World::set_settings`]) so a refused value comes back as its message.

use std::ops::ControlFlow;

use softstep::presets;
use softstep::{Method, Scene, SceneError, Settings, State, World};
use wasm_bindgen::prelude::*;

use crate::selection::DEFAULT_MOUSE_STIFFNESS;

/// What one [`Sim::advance`] did (the engine's `Advance`).
#[wasm_bindgen]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameReport {
    /// Steps taken.
    pub steps: u32,
    /// Simulated seconds covered.
    pub simulated: f64,
    /// Simulated seconds asked for (frame time × time scale, or the steps per frame × max step).
    pub requested: f64,
    /// True when a step exploded and the world stopped (`explosionJson()` says how).
    pub exploded: bool,
    /// True when the integrator failed (step-size underflow, inner solve) and the world stopped
    /// (`failureJson()` says how). Not an explosion.
    pub failed: bool,
}

/// A simulated world, as the page sees it.
#[wasm_bindgen]
pub struct Sim {
    pub(crate) world: World,
    /// The scene as loaded, for `reset`.
    pub(crate) scene: Scene,
    /// Where the scene came from (named in errors).
    pub(crate) origin: String,
    /// Selected particles, in the order selected ([`crate::selection`]).
    pub(crate) selection: Vec<u32>,
    /// Stiffness of the mouse spring, N/m.
    pub(crate) mouse_stiffness: f64,
    /// Stiffness and damping given to springs made by `connect`.
    pub(crate) new_spring: (f64, f64),
    /// Render buffers ([`crate::render`]).
    pub(crate) segments: Vec<f32>,
    pub(crate) strain: Vec<f32>,
    /// Changes whenever the render views must be remade.
    pub(crate) topology_version: u32,
    /// The last good checkpoint ([`crate::diagnose`]): the state where the run on screen began
    /// with its present model, method and step — the scene's start, or just after the latest
    /// edit, change of method or step, or remedy.
    pub(crate) checkpoint: State,
    /// The drawn surface, flat triangles of particle indices ([`softstep::surface`]).
    pub(crate) faces: Vec<u32>,
    /// Mean strain of each particle's springs, filled with the spring buffers ([`crate::render`]).
    pub(crate) particle_strain: Vec<f32>,
    /// Selected springs, in the order selected ([`crate::selection`]).
    pub(crate) selected_springs: Vec<u32>,
    /// Undo and redo ([`crate::history`]).
    pub(crate) history: crate::history::History,
    /// The run's recent moments ([`crate::timeline`]).
    pub(crate) timeline: crate::timeline::Timeline,
}

pub(crate) fn scene_err(e: SceneError) -> String {
    e.to_string()
}

impl Sim {
    /// A sim of a validated scene.
    pub fn from_scene(scene: Scene, origin: &str) -> Result<Sim, String> {
        let world = scene.world(origin).map_err(scene_err)?;
        let checkpoint = world.state().clone();
        let new_spring = scene.springs.first().map_or((5.0, 0.1), |s| (s.stiffness, s.damping));
        let faces = scene.surface().into_iter().flatten().collect();
        let mut sim = Sim {
            world,
            scene,
            origin: origin.to_string(),
            selection: Vec::new(),
            mouse_stiffness: DEFAULT_MOUSE_STIFFNESS,
            new_spring,
            segments: Vec::new(),
            strain: Vec::new(),
            topology_version: 0,
            checkpoint,
            faces,
            particle_strain: Vec::new(),
            selected_springs: Vec::new(),
            history: Default::default(),
            timeline: Default::default(),
        };
        sim.record_moment();
        Ok(sim)
    }

    /// After an edit, a change of method or step, or a remedy, the present state is the
    /// checkpoint: the run from here is the one a diagnosis must replay.
    pub(crate) fn checkpoint_now(&mut self) {
        self.checkpoint.clone_from(self.world.state());
        // The timeline covers the run since the checkpoint: an earlier moment is another run's.
        self.timeline.clear();
        self.record_moment();
    }

    /// The present world as a scene, its surface included.
    pub(crate) fn present_scene(&self) -> Scene {
        let mut scene = Scene::from_world(&self.scene.name, self.scene.description.clone(), &self.world);
        scene.faces = self.faces.chunks_exact(3).map(|f| [f[0], f[1], f[2]]).collect();
        scene
    }

    /// After a driver ran: the new moment on the timeline when the world moved (a step that
    /// stopped it keeps the last good state, already there).
    fn moved(&mut self, moved: bool) {
        if moved {
            self.record_moment();
        }
    }

    /// The wrapped world.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// Particle `i` as an index, or the message that it does not exist.
    pub(crate) fn check_particle(&self, i: u32) -> Result<usize, String> {
        let n = self.world.model().len();
        if (i as usize) < n {
            Ok(i as usize)
        } else {
            Err(format!("particle {i} does not exist (there are {n})"))
        }
    }

    /// Changes the world's settings through the engine's own check (its message on error;
    /// nothing changes then).
    fn edit_settings(&mut self, edit: impl FnOnce(&mut Settings)) -> Result<(), String> {
        let mut settings = self.world.settings();
        edit(&mut settings);
        self.world.set_settings(settings).map_err(|e| e.to_string())
    }
}

#[wasm_bindgen]
impl Sim {
    /// A built-in scene (`box-good`, `jello-10`, …), with its own integrator and settings.
    #[wasm_bindgen(js_name = fromPreset)]
    pub fn from_preset(name: &str) -> Result<Sim, String> {
        let scene = presets::preset(name).ok_or_else(|| presets::unknown_preset_message(name))?;
        Sim::from_scene(scene, &format!("preset {name}"))
    }

    /// A scene from `softstep-scene/1` JSON; `origin` (the file name) is named in errors.
    #[wasm_bindgen(js_name = fromSceneJson)]
    pub fn from_scene_json(text: &str, origin: &str) -> Result<Sim, String> {
        let scene = Scene::from_json(text, origin).map_err(scene_err)?;
        Sim::from_scene(scene, origin)
    }

    /// A scene from a Wavefront OBJ mesh, by the engine's importer ([`softstep::obj`], its default
    /// constants): vertices become particles at their own coordinates (m), the edges of faces (as
    /// written, no diagonals) and polylines springs; `origin` (the file name) names the scene and
    /// is named in errors.
    #[wasm_bindgen(js_name = fromObj)]
    pub fn from_obj(text: &str, origin: &str) -> Result<Sim, String> {
        let options = softstep::obj::ObjOptions { triangulate: false, ..Default::default() };
        let scene = softstep::obj::import(text, origin, &options).map_err(scene_err)?;
        Sim::from_scene(scene, origin)
    }

    /// Back to the scene as loaded: its state, constants, integrator and settings.
    pub fn reset(&mut self) -> Result<(), String> {
        let fresh = Sim::from_scene(self.scene.clone(), &self.origin)?;
        let version = self.topology_version.wrapping_add(1);
        *self = fresh;
        self.topology_version = version;
        Ok(())
    }

    /// The scene's name.
    #[wasm_bindgen(getter)]
    pub fn name(&self) -> String {
        self.scene.name.clone()
    }

    /// The present world as scene JSON (what "save" and a shared link write), its surface
    /// included.
    #[wasm_bindgen(js_name = toSceneJson)]
    pub fn to_scene_json(&self) -> String {
        self.present_scene().to_json()
    }

    // ---- stepping: the engine's drivers ----------------------------------------------------

    /// One step of `h` seconds (`World::step`); false when it (or an earlier one) exploded or
    /// failed.
    pub fn step(&mut self, h: f64) -> bool {
        let ok = self.world.step(h).is_ok();
        self.moved(ok);
        ok
    }

    /// One step of the world's own step (`maxStep`, `World::step_once`): the Step button; false
    /// when it (or an earlier one) exploded or failed.
    #[wasm_bindgen(js_name = stepOnce)]
    pub fn step_once(&mut self) -> bool {
        let ok = self.world.step_once().is_ok();
        self.moved(ok);
        ok
    }

    /// `count` steps of `h` seconds (`World::run_steps`), stopping at an explosion or failure;
    /// returns the steps taken (a step that exploded or failed counts, as in `steps()`).
    #[wasm_bindgen(js_name = runSteps)]
    pub fn run_steps(&mut self, count: u32, h: f64) -> u32 {
        let before = self.world.stats().steps;
        let _ = self.world.run_steps(count as u64, h, |_| ControlFlow::Continue(()));
        let steps = self.world.stats().steps - before;
        self.moved(steps > 0);
        steps as u32
    }

    /// `duration` simulated seconds in steps of `dt`, the last one shortened to land on the end,
    /// and the last state audited (`World::run`, the CLI's `softstep run`); returns the steps
    /// taken, counted as `runSteps` counts them.
    pub fn run(&mut self, duration: f64, dt: f64) -> f64 {
        let before = self.world.stats().steps;
        let _ = self.world.run(duration, dt, |_| ControlFlow::Continue(()));
        let steps = self.world.stats().steps - before;
        self.moved(steps > 0);
        steps as f64
    }

    /// One frame of `frame_seconds` wall-clock time, at most `max_steps` steps (the budget), paced
    /// as the settings say (`World::advance`: the clock × time scale, fixed steps, or exactly
    /// `stepsPerFrame()` steps of `maxStep()`).
    pub fn advance(&mut self, frame_seconds: f64, max_steps: u32) -> FrameReport {
        let a = self.world.advance(frame_seconds, max_steps);
        self.moved(a.steps > 0);
        FrameReport {
            steps: a.steps,
            simulated: a.simulated,
            requested: a.requested,
            exploded: a.stop.as_ref().is_some_and(|s| s.explosion().is_some()),
            failed: a.stop.as_ref().is_some_and(|s| s.explosion().is_none()),
        }
    }

    // ---- step settings ---------------------------------------------------------------------

    /// The integration method's name.
    pub fn method(&self) -> String {
        self.world.method().name().to_string()
    }

    /// Switches the integration method by name (one of `methods()`).
    #[wasm_bindgen(js_name = setMethod)]
    pub fn set_method(&mut self, name: &str) -> Result<(), String> {
        let m: Method = name.parse().map_err(|e: softstep::integrate::UnknownMethod| e.to_string())?;
        self.world.set_method(m);
        self.checkpoint_now();
        Ok(())
    }

    /// Largest step, s.
    #[wasm_bindgen(js_name = maxStep)]
    pub fn max_step(&self) -> f64 {
        self.world.settings().max_step()
    }

    /// Sets the largest step, s (finite, > 0).
    #[wasm_bindgen(js_name = setMaxStep)]
    pub fn set_max_step(&mut self, h: f64) -> Result<(), String> {
        self.edit_settings(|s| s.step.max_step = h)?;
        self.checkpoint_now();
        Ok(())
    }

    /// Simulated seconds per wall-clock second.
    #[wasm_bindgen(js_name = timeScale)]
    pub fn time_scale(&self) -> f64 {
        self.world.settings().time_scale
    }

    /// Sets the time scale (finite, > 0).
    #[wasm_bindgen(js_name = setTimeScale)]
    pub fn set_time_scale(&mut self, scale: f64) -> Result<(), String> {
        self.edit_settings(|s| s.time_scale = scale)
    }

    /// Fixed-step mode (whole steps of the max step only).
    #[wasm_bindgen(js_name = fixedStep)]
    pub fn fixed_step(&self) -> bool {
        self.world.settings().fixed_step
    }

    /// Turns fixed-step mode on or off.
    #[wasm_bindgen(js_name = setFixedStep)]
    pub fn set_fixed_step(&mut self, fixed: bool) -> Result<(), String> {
        self.edit_settings(|s| s.fixed_step = fixed)
    }

    /// The classic "iterations": steps of the max step per frame (0: paced by the clock).
    #[wasm_bindgen(js_name = stepsPerFrame)]
    pub fn steps_per_frame(&self) -> u32 {
        self.world.settings().steps_per_frame.unwrap_or(0)
    }

    /// Sets the steps per frame (0: paced by the clock, the default).
    #[wasm_bindgen(js_name = setStepsPerFrame)]
    pub fn set_steps_per_frame(&mut self, n: u32) -> Result<(), String> {
        self.edit_settings(|s| s.steps_per_frame = (n > 0).then_some(n))
    }

    /// Relative error tolerance of the adaptive methods.
    pub fn rtol(&self) -> f64 {
        self.world.step_control().rtol
    }

    /// Absolute error tolerance of the adaptive methods, m and m/s.
    pub fn atol(&self) -> f64 {
        self.world.step_control().atol
    }

    /// Smallest step an adaptive method may take, s (below it the integrator fails).
    #[wasm_bindgen(js_name = minStep)]
    pub fn min_step(&self) -> f64 {
        self.world.step_control().min_step
    }

    /// Sets the adaptive methods' tolerances (both finite, > 0); kept across method changes.
    #[wasm_bindgen(js_name = setTolerances)]
    pub fn set_tolerances(&mut self, rtol: f64, atol: f64) -> Result<(), String> {
        self.edit_settings(|s| {
            s.step.rtol = rtol;
            s.step.atol = atol;
        })?;
        self.checkpoint_now();
        Ok(())
    }

    /// Substeps per step of the position-based solvers (xpbd, pbd, soft-step).
    pub fn substeps(&self) -> u32 {
        self.world.step_control().substeps
    }

    /// Constraint sweeps per substep of the position-based solvers.
    #[wasm_bindgen(js_name = constraintIterations)]
    pub fn constraint_iterations(&self) -> u32 {
        self.world.step_control().constraint_iterations
    }

    /// PBD's projection stiffness k, 0 to 1 (dimensionless).
    #[wasm_bindgen(js_name = pbdStiffness)]
    pub fn pbd_stiffness(&self) -> f64 {
        self.world.step_control().pbd_stiffness
    }

    /// Whether soft-step ends each substep with Box2D's relax pass.
    #[wasm_bindgen(js_name = softStepRelax)]
    pub fn soft_step_relax(&self) -> bool {
        self.world.step_control().soft_step_relax
    }

    /// Sets the position-based solvers' settings (checked by the engine: substeps and iterations
    /// 1 to 10000, k in [0, 1]); kept across method changes.
    #[wasm_bindgen(js_name = setPositionBased)]
    pub fn set_position_based(
        &mut self,
        substeps: u32,
        iterations: u32,
        pbd_stiffness: f64,
        soft_step_relax: bool,
    ) -> Result<(), String> {
        self.edit_settings(|s| {
            s.step.substeps = substeps;
            s.step.constraint_iterations = iterations;
            s.step.pbd_stiffness = pbd_stiffness;
            s.step.soft_step_relax = soft_step_relax;
        })?;
        self.checkpoint_now();
        Ok(())
    }

    /// How xpbd sweeps its constraints: `gauss-seidel`, `jacobi` or `coloured-gauss-seidel`
    /// (`StepControl::constraint_solver`).
    #[wasm_bindgen(js_name = constraintSolver)]
    pub fn constraint_solver(&self) -> String {
        self.world.step_control().constraint_solver.name().to_string()
    }

    /// Sets how xpbd sweeps its constraints (one of [`Sim::constraint_solver`]'s names); kept
    /// across method changes.
    #[wasm_bindgen(js_name = setConstraintSolver)]
    pub fn set_constraint_solver(&mut self, name: &str) -> Result<(), String> {
        let solver =
            softstep::ode::ConstraintSolver::ALL.into_iter().find(|c| c.name() == name).ok_or_else(|| {
                let names: Vec<_> = softstep::ode::ConstraintSolver::ALL.iter().map(|c| c.name()).collect();
                format!("constraint solver: expected one of {}, got {name:?}", names.join(", "))
            })?;
        self.edit_settings(|s| s.step.constraint_solver = solver)?;
        self.checkpoint_now();
        Ok(())
    }

    /// Projective dynamics' local–global iterations per step.
    #[wasm_bindgen(js_name = projectiveIterations)]
    pub fn projective_iterations(&self) -> u32 {
        self.world.step_control().projective_iterations
    }

    /// Sets projective dynamics' local–global iterations per step (checked by the engine: 1 to
    /// 10000); kept across method changes.
    #[wasm_bindgen(js_name = setProjectiveIterations)]
    pub fn set_projective_iterations(&mut self, n: u32) -> Result<(), String> {
        self.edit_settings(|s| s.step.projective_iterations = n)?;
        self.checkpoint_now();
        Ok(())
    }

    /// Simulated time, s.
    pub fn time(&self) -> f64 {
        self.world.state().t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gona_blow_under_euler_explodes_and_rk4_survives() {
        let mut euler = Sim::from_preset("gona-blow").unwrap();
        let mut exploded = false;
        for _ in 0..600 {
            let frame = euler.advance(1.0 / 60.0, 1000);
            assert!(!frame.failed);
            if frame.exploded {
                exploded = true;
                break;
            }
        }
        assert!(exploded, "euler at 0.01 s should blow up within 60 frames × 10");
        let mut rk4 = Sim::from_preset("gona-blow").unwrap();
        rk4.set_method("rk4").unwrap();
        for _ in 0..6000 {
            assert!(!rk4.advance(0.01, 1000).exploded);
        }
        assert!(rk4.time() >= 59.9);
    }

    #[test]
    fn steps_per_frame_is_the_engines_pacing() {
        let mut sim = Sim::from_preset("jello-3").unwrap();
        sim.set_steps_per_frame(3).unwrap();
        assert_eq!(sim.steps_per_frame(), 3);
        let h = sim.max_step();
        let frame = sim.advance(1.0, 1000);
        assert_eq!((frame.steps, frame.requested), (3, 3.0 * h));
        // The budget still caps the frame.
        assert_eq!(sim.advance(1.0, 2).steps, 2);
        sim.set_steps_per_frame(0).unwrap();
        assert_eq!(sim.steps_per_frame(), 0);
    }

    #[test]
    fn step_once_takes_the_max_step_and_run_steps_counts() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        assert!(sim.step_once());
        assert_eq!(sim.time(), sim.max_step());
        assert_eq!(sim.run_steps(10, 0.005), 10);
        assert!((sim.time() - 0.06).abs() < 1e-12);
        assert_eq!(sim.run(0.1, 0.03), 4.0, "three of 0.03 and one shortened to land on 0.1 s later");
        assert!((sim.time() - 0.16).abs() < 1e-12);
    }

    #[test]
    fn a_refused_setting_is_the_engines_message_and_changes_nothing() {
        let mut sim = Sim::from_preset("box-good").unwrap();
        let e = sim.set_max_step(-1.0).unwrap_err();
        assert!(e.contains("max_step") && e.contains("-1"), "{e}");
        assert_eq!(sim.max_step(), 0.01);
        assert!(sim.set_tolerances(0.0, 1e-9).is_err());
        assert!(sim.set_method("rk5").is_err());
    }
}
