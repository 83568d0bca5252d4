//! The world: a model, its state, the chosen integrator, and the step.
//!
//! One step of size h, in this order (the only place the order is written):
//!
//! 1. **accumulate forces** at the start state: `f0 = f(t, y)`, with the state's energy terms;
//! 2. **integrate** from `y` over what is left of the step (an adaptive method may cover less:
//!    then stages 1–3 repeat until the step is covered);
//! 3. **resolve collisions**: (the position-based solvers meet the walls inside their substeps
//!    instead) if a free particle crossed a wall, search for the time of contact,
//!    re-integrating from the same start (step 2 again, reusing `f0`), bounce there, re-accumulate
//!    forces and integrate the rest of the step (bounded number of contacts per step); after a
//!    bounce the integrator restarts (adaptive and multistep methods forget their history);
//! 4. **audit energy**: book losses and work, check for an explosion.

use std::ops::ControlFlow;

use glam::DVec3;

use crate::collide;
use crate::energy::{shadow_energy, AuditSettings, EnergyAudit, EnergyTerms, Explosion, ExplosionReason};
use crate::forces::{
    accelerations, accelerations_with, ExternalForces, ForceTotals, ParallelForces, ParticleSystem,
};
use crate::integrate::Method;
use crate::model::Model;
use crate::ode::{
    check_positive, ConstraintSolver, ControlError, SolveError, Solver, StepControl, StepError, StepReport,
};
use crate::state::State;

/// How many contact events one step may split into before the rest is resolved by projection.
pub const MAX_CONTACT_EVENTS: usize = 4;

/// Most substeps an adaptive method may take within one world step. A step that needs more is
/// far larger than the error control allows (a max step of 10¹¹² s, found by fuzzing the page's
/// settings, needed ~10¹¹⁵ and froze the page): it fails with
/// [`crate::ode::StepError::TooManySubsteps`] instead, in bounded time.
pub const MAX_SUBSTEPS: u32 = 10_000;
/// Trials to locate one time of contact, at most (aimed ones, or halvings: h / 2¹⁶ at worst).
pub const CONTACT_BISECTIONS: usize = 16;
/// The contact tolerance, as a fraction of the box's largest half-size (0.75 mm in the classic
/// 15 m box). A particle that starts a step within it of a wall is touching the wall, and one found
/// past a wall by less than it is projected back: neither calls for a search of the time of contact.
/// The search stops once the state is within it.
pub const CONTACT_TOLERANCE: f64 = 1e-4;

/// How time is stepped: the step settings of the ODE layer, how frames are paced, and the
/// explosion thresholds. Each lives in one place in the world (the step control in its solver,
/// the thresholds in its audit); this is their value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// Every step setting; `step.max_step` is the world's step, s (default 0.01, the classic
    /// demo's), the tolerances those of adaptive methods and implicit solvers.
    pub step: StepControl,
    /// Simulated seconds per wall-clock second in [`World::advance`]. Default 10 (the classic demo
    /// ran at 10).
    pub time_scale: f64,
    /// Fixed-step pacing: `advance` takes only whole steps of `max_step`, carrying the remainder to
    /// the next frame; otherwise each frame is split into equal steps of at most `max_step`.
    /// Multistep methods are always paced this way (their history needs equal steps).
    /// Default false.
    pub fixed_step: bool,
    /// The classic demo's "iterations": `advance` takes exactly this many steps of `max_step` a
    /// frame, whatever the frame's duration (`None`: paced by the clock). Default `None`.
    pub steps_per_frame: Option<u32>,
    /// Explosion thresholds.
    pub audit: AuditSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            step: StepControl::default(),
            time_scale: 10.0,
            fixed_step: false,
            steps_per_frame: None,
            audit: AuditSettings::default(),
        }
    }
}

impl Settings {
    /// The world's step, s (`step.max_step`).
    pub fn max_step(&self) -> f64 {
        self.step.max_step
    }

    /// Checks every field; the error names the first one out of range.
    pub fn validate(&self) -> Result<(), ControlError> {
        self.step.validate()?;
        if !self.step.max_step.is_finite() {
            return Err(ControlError {
                field: "max_step",
                problem: format!(
                    "must be a finite positive number of seconds (> 0), got {}",
                    self.step.max_step
                ),
            });
        }
        check_positive(self.time_scale).map_err(|problem| ControlError { field: "time_scale", problem })?;
        if self.steps_per_frame == Some(0) {
            return Err(ControlError { field: "steps_per_frame", problem: "must be at least 1".into() });
        }
        self.audit.validate()
    }
}

/// Counters since the world was made.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct Stats {
    /// Steps taken.
    pub steps: u64,
    /// Force (right-hand-side) evaluations, including contact searches.
    pub force_evaluations: u64,
    /// Wall bounces.
    pub contacts: u64,
    /// Integrator steps accepted (one per step for fixed-step methods without contacts; adaptive
    /// methods may take several per step).
    pub accepted_steps: u64,
    /// Steps rejected by adaptive methods.
    pub rejected_steps: u64,
    /// Inner solver iterations (implicit methods).
    pub solver_iterations: u64,
    /// Jacobians evaluated (radau5).
    pub jacobians: u64,
    /// LU factorisations (radau5).
    pub factorizations: u64,
    /// Smallest integrator step taken, s.
    pub smallest_step_taken: f64,
    /// Largest integrator step taken, s.
    pub largest_step_taken: f64,
    /// Where Hairer's stiffness test (dormand-prince, dop853) first found the world stiff: a
    /// suggestion (an implicit method — radau5, implicit-euler — would take far larger steps),
    /// never a stop. `None` when it did not, or the method does not test.
    pub stiffness: Option<crate::ode::Stiffness>,
    /// The test's running count.
    #[serde(skip)]
    pub stiffness_monitor: crate::ode::StiffnessMonitor,
}

/// Why the world stopped stepping.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Stop {
    /// The energy audit flagged an explosion (the detector's verdict).
    #[error("{0}")]
    Exploded(Explosion),
    /// The integrator could not go on: a step-size underflow, a failed inner solve, or the step
    /// budget ran out. Not an explosion: nothing is known to have blown up.
    #[error("the integrator stopped at t = {time:.4} s: {error}")]
    Failed {
        /// Simulated time of the last good state, s.
        time: f64,
        /// What failed.
        error: SolveError,
    },
}

impl Stop {
    /// Simulated time where the world stopped, s.
    pub fn time(&self) -> f64 {
        match self {
            Stop::Exploded(e) => e.time,
            Stop::Failed { time, .. } => *time,
        }
    }

    /// The explosion, when that is why.
    pub fn explosion(&self) -> Option<&Explosion> {
        match self {
            Stop::Exploded(e) => Some(e),
            Stop::Failed { .. } => None,
        }
    }
}

impl From<Explosion> for Stop {
    fn from(e: Explosion) -> Self {
        Stop::Exploded(e)
    }
}

/// What [`World::advance`] did with one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Advance {
    /// Steps taken.
    pub steps: u32,
    /// Simulated time covered, s.
    pub simulated: f64,
    /// Simulated time asked for (frame time × time scale, or the steps per frame), s.
    pub requested: f64,
    /// Set when a step exploded or its integrator failed: the world stops there until
    /// [`World::clear_explosion`].
    pub stop: Option<Stop>,
}

/// How [`World::run`] ended without a [`Stop`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Finished {
    /// Steps taken by this run.
    pub steps: u64,
    /// True when the observer ended the run before its end.
    pub interrupted: bool,
}

/// What the world carries from one step to the next besides its state and its integrator's own
/// memory: the energy ledger, the counters, why it stopped, the explosion it was let run past, the
/// clock's remainder and the last step's length. With the state it is what a timeline keeps of a
/// moment to come back to ([`World::bookkeeping_into`], [`World::rewind`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Bookkeeping {
    audit: EnergyAudit,
    stats: Stats,
    stop: Option<Stop>,
    passed: Option<Explosion>,
    accumulator: f64,
    last_h: f64,
    /// Under a constraint solver, the springs' energy by the tensions it applied last (the
    /// watched quantity's spring term, [`World::solver_spring_energy`]), J.
    solver_spring: Option<f64>,
}

/// Buffers reused by every step: nothing is allocated inside a step.
#[derive(Default)]
struct Scratch {
    /// f(t, y) at the start of the current (sub)step.
    f0: Vec<f64>,
    /// The state at the start of the current (sub)step, for contact searches.
    y0: Vec<f64>,
    /// The time at the start of the current (sub)step, s.
    t0: f64,
    /// True while the state still equals `y0` (nothing integrated since the snapshot).
    at_snapshot: bool,
    /// Particles clear of the walls at the start of the (sub)step.
    free: Vec<bool>,
    /// The spring pass's scratch and workers (always `Some` once the world is built).
    parallel: Option<ParallelForces>,
}

/// A simulated world.
pub struct World {
    model: Model,
    state: State,
    /// User and mouse forces; set them between steps.
    pub external: ExternalForces,
    method: Method,
    /// The integrator, its workspace and the step control.
    solver: Solver,
    /// Pacing of [`World::advance`]: `time_scale`, `fixed_step`, `steps_per_frame`.
    time_scale: f64,
    fixed_step: bool,
    steps_per_frame: Option<u32>,
    scratch: Scratch,
    audit: EnergyAudit,
    stats: Stats,
    stop: Option<Stop>,
    /// The explosion the user chose to run past ([`World::keep_going`]): from then on the
    /// detector only watches for a non-finite state.
    passed: Option<Explosion>,
    accumulator: f64,
    /// The last step's length, s (the step the modified-energy correction is measured at).
    last_h: f64,
}

impl World {
    /// A world at the given state, stepped with `method`; `settings` are checked
    /// ([`Settings::validate`]).
    pub fn new(model: Model, state: State, method: Method, settings: Settings) -> Result<Self, ControlError> {
        assert_eq!(model.len(), state.len(), "model and state must have the same particles");
        settings.validate()?;
        let external = ExternalForces::default();
        model.spring_blocks(); // made here, not in the first step
        if settings.step.constraint_solver != ConstraintSolver::GaussSeidel {
            model.spring_colours(); // the same
        }
        let (mut terms, totals, a) = measure(&model, &external, &state);
        let h = settings.step.max_step;
        terms.shadow = shadow_energy(method, &model, state.v(), &a, &totals, h);
        let audit = EnergyAudit::new(settings.audit, &model, state.x(), terms);
        Ok(World {
            model,
            state,
            external,
            method,
            solver: Solver::new(method.integrator(), settings.step)?,
            time_scale: settings.time_scale,
            fixed_step: settings.fixed_step,
            steps_per_frame: settings.steps_per_frame,
            scratch: Scratch { parallel: Some(ParallelForces::single()), ..Scratch::default() },
            audit,
            stats: Stats { smallest_step_taken: f64::INFINITY, ..Stats::default() },
            stop: None,
            passed: None,
            accumulator: 0.0,
            last_h: h,
        })
    }

    /// Bytes the world holds on the heap, by structure (allocated capacity): the model's
    /// ([`Model::heap_bytes`]), the state, the step's scratch (the start state and its
    /// derivative) and the integrator's workspace. For the memory
    /// breakdown of `softstep bench`.
    pub fn heap_bytes(&self) -> Vec<(&'static str, usize)> {
        let f64s = |v: &Vec<f64>| v.capacity() * std::mem::size_of::<f64>();
        let s = &self.scratch;
        let mut parts = self.model.heap_bytes();
        parts.push(("state", std::mem::size_of_val(self.state.y())));
        parts.push((
            "step scratch (start state, its derivative)",
            f64s(&s.f0) + f64s(&s.y0) + s.free.capacity(),
        ));
        parts.push(("integrator workspace", self.solver.heap_bytes()));
        parts
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Edits the model between steps — constants, springs, masses, pins, walls — and returns what
    /// `edit` returns. An edit is not the integrator's doing: the energy it changes at the
    /// present state is booked as edit work ([`EnergyAudit::edit_work`]), so the detector's
    /// balance stays continuous and its tolerance applies to the integrator's own error only; the
    /// energy scale grows to the edited scene's where that is larger; the integrator restarts.
    pub fn edit_model<R>(&mut self, edit: impl FnOnce(&mut Model) -> R) -> R {
        let before = self.energy();
        let result = edit(&mut self.model);
        self.book_edit(before);
        result
    }

    /// The state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// Edits the model and the state together between steps (a particle pinned and stopped, or
    /// moved by the user), booked like [`World::edit_model`].
    pub fn edit<R>(&mut self, edit: impl FnOnce(&mut Model, &mut State) -> R) -> R {
        let before = self.energy();
        let result = edit(&mut self.model, &mut self.state);
        self.book_edit(before);
        result
    }

    /// Books an edit whose state had energy `before`: the audit's edit work, scale and powers
    /// now describe the edited world.
    fn book_edit(&mut self, before: EnergyTerms) {
        self.model.spring_blocks(); // made here, not in the next step
        if self.solver.control().constraint_solver != ConstraintSolver::GaussSeidel {
            self.model.spring_colours(); // the same
        }
        let (after, totals) = self.measure();
        self.audit.book_edit(self.state.t, before, after, totals, &self.model, self.state.x());
        self.solver.restart();
    }

    /// Adds a particle between steps; returns its index.
    pub fn add_particle(
        &mut self,
        x: DVec3,
        v: DVec3,
        mass: f64,
        pinned: bool,
    ) -> Result<u32, crate::ModelError> {
        let before = self.energy();
        let i = self.model.add_particle(mass, pinned)?;
        self.state.push(x, if pinned { DVec3::ZERO } else { v });
        self.book_edit(before);
        Ok(i)
    }

    /// Removes particles between steps, and every spring that touches them
    /// ([`Model::remove_particles`]: on error nothing changes); the user and mouse forces keep
    /// acting on the particles they held that remain. Booked like [`World::edit_model`]. Returns
    /// each old index's new one (`None`: removed).
    pub fn remove_particles(&mut self, remove: &[usize]) -> Result<Vec<Option<u32>>, crate::ModelError> {
        let before = self.energy();
        let map = self.model.remove_particles(remove)?;
        self.state.retain_particles(&map);
        let remap = |list: &mut Vec<u32>| {
            *list = list.iter().filter_map(|&i| map.get(i as usize).copied().flatten()).collect();
        };
        remap(&mut self.external.user_particles);
        if let Some(mouse) = &mut self.external.mouse {
            remap(&mut mouse.particles);
        }
        self.book_edit(before);
        Ok(map)
    }

    /// The stepping settings.
    pub fn settings(&self) -> Settings {
        Settings {
            step: *self.solver.control(),
            time_scale: self.time_scale,
            fixed_step: self.fixed_step,
            steps_per_frame: self.steps_per_frame,
            audit: self.audit.settings,
        }
    }

    /// Changes the stepping settings, checked first (on error nothing changes); the audit
    /// thresholds apply from the next step.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), ControlError> {
        settings.validate()?;
        self.solver.set_control(settings.step)?;
        if settings.step.constraint_solver != ConstraintSolver::GaussSeidel {
            self.model.spring_colours(); // made here, not in the next step
        }
        if settings.step.max_step != self.last_h {
            // The modified energy is measured at the step in use: a new step redefines it here.
            let before = self.measure().0.shadow;
            self.last_h = settings.step.max_step;
            self.audit.redefine(self.measure().0.shadow - before);
        }
        self.time_scale = settings.time_scale;
        self.fixed_step = settings.fixed_step;
        self.steps_per_frame = settings.steps_per_frame;
        self.audit.settings = settings.audit;
        Ok(())
    }

    /// The step control (the tolerances of adaptive methods and implicit solvers included).
    pub fn step_control(&self) -> &StepControl {
        self.solver.control()
    }

    /// Changes the step control only (checked; kept across method changes).
    pub fn set_step_control(&mut self, control: StepControl) -> Result<(), ControlError> {
        self.set_settings(Settings { step: control, ..self.settings() })
    }

    /// Splits the spring pass of every force evaluation over `workers` threads (1: the calling
    /// thread alone). Every number of workers gives the same bits.
    pub fn set_threads(&mut self, workers: usize) -> Result<(), String> {
        self.scratch.parallel = Some(ParallelForces::new(workers)?);
        Ok(())
    }

    /// Worker threads of the spring pass.
    pub fn threads(&self) -> usize {
        self.scratch.parallel.as_ref().map_or(1, |p| p.workers())
    }

    /// The integration method in use.
    pub fn method(&self) -> Method {
        self.method
    }

    /// Switches the integration method; allowed between any two steps (the step settings stay).
    pub fn set_method(&mut self, method: Method) {
        if method != self.method {
            // The detector's watched quantity is the method's (its modified energy, a constraint
            // solver's springs): the same state measured the new way is a redefinition.
            let before = self.measure().0;
            self.method = method;
            self.solver.set_integrator(method.integrator());
            let after = self.measure().0;
            self.audit.redefine((after.total() + after.shadow) - (before.total() + before.shadow));
        }
    }

    /// What the world carries between steps besides its state ([`Bookkeeping`]).
    pub fn bookkeeping(&self) -> Bookkeeping {
        Bookkeeping {
            audit: self.audit.clone(),
            stats: self.stats,
            stop: self.stop.clone(),
            passed: self.passed.clone(),
            accumulator: self.accumulator,
            last_h: self.last_h,
            solver_spring: self.solver_spring_energy(),
        }
    }

    /// [`World::bookkeeping`] into `out`, reusing its memory (a timeline's every frame: no
    /// allocation while the world has not stopped).
    pub fn bookkeeping_into(&self, out: &mut Bookkeeping) {
        out.audit.clone_from(&self.audit);
        out.stats = self.stats;
        out.stop.clone_from(&self.stop);
        out.passed.clone_from(&self.passed);
        out.accumulator = self.accumulator;
        out.last_h = self.last_h;
        out.solver_spring = self.solver_spring_energy();
    }

    /// Back to an earlier moment of this run — the same model and particles: its time `t`, its
    /// `y` and its [`Bookkeeping`] (the ledger, counters and verdict as they were; the audit
    /// thresholds in use stay). The integrator starts afresh, as when the moment is loaded from a
    /// scene file: a method without memory between steps then continues bit for bit as it did
    /// from there; one with memory ([`Method::keeps_memory`]) restarts, as after a wall contact.
    /// A fresh constraint solver measures the springs by their stretch until its first step: the
    /// change of the watched quantity is a redefinition, booked as such.
    pub fn rewind(&mut self, t: f64, y: &[f64], book: &Bookkeeping) {
        assert_eq!(y.len(), self.state.y().len(), "a moment of the same particles");
        self.state.y_mut().copy_from_slice(y);
        self.state.t = t;
        let thresholds = self.audit.settings;
        self.audit.clone_from(&book.audit);
        self.audit.settings = thresholds;
        self.stats = book.stats;
        self.stop.clone_from(&book.stop);
        self.passed.clone_from(&book.passed);
        self.accumulator = book.accumulator;
        self.last_h = book.last_h;
        self.solver.set_integrator(self.method.integrator());
        if let Some(by_tension) = book.solver_spring {
            let by_stretch = self.measure().0.spring;
            self.audit.redefine(by_stretch - by_tension);
        }
    }

    /// The energy ledger.
    pub fn audit(&self) -> &EnergyAudit {
        &self.audit
    }

    /// The counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The explosion that stopped the world, if that is why it stopped.
    pub fn explosion(&self) -> Option<&Explosion> {
        self.stop.as_ref().and_then(Stop::explosion)
    }

    /// Why the world stopped (an explosion or a failed integrator), if it did.
    pub fn stopped(&self) -> Option<&Stop> {
        self.stop.as_ref()
    }

    /// Lets a stopped world step again (after the user changed the step or the method), and
    /// restarts the energy ledger from the present state.
    pub fn clear_explosion(&mut self) {
        self.stop = None;
        self.passed = None;
        let terms = self.measure().0;
        self.audit = EnergyAudit::new(self.audit.settings, &self.model, self.state.x(), terms);
        self.solver.restart();
    }

    /// Lets an exploded world go on past its explosion ("let it blow"): the verdict stands
    /// ([`World::passed_explosion`] keeps it), the ledger keeps counting, and from here on only a
    /// non-finite state stops the world. Returns false (and changes nothing) unless the world is
    /// stopped by an explosion with a finite state; a failed integrator cannot go on.
    pub fn keep_going(&mut self) -> bool {
        match &self.stop {
            Some(Stop::Exploded(e)) if e.reason != ExplosionReason::NonFinite => {
                self.passed = Some(e.clone());
                self.stop = None;
                true
            }
            _ => false,
        }
    }

    /// Each spring's tension in the last substep of a constraint solver, N (what the solver
    /// applied: its multipliers, not the springs' stretch); `None` under force-based methods or
    /// before the first step.
    pub fn constraint_forces(&self) -> Option<&[f64]> {
        self.solver.integrator().constraint_forces().filter(|f| f.len() == self.model.springs().len())
    }

    /// The explosion this world was let run past ([`World::keep_going`]), if any.
    pub fn passed_explosion(&self) -> Option<&Explosion> {
        self.passed.as_ref()
    }

    /// The detector's verdict on an audit: after [`World::keep_going`] only a non-finite state
    /// counts.
    fn verdict(&self, audited: Result<(), Explosion>) -> Result<(), Explosion> {
        match audited {
            Err(e) if self.passed.is_some() && e.reason != ExplosionReason::NonFinite => Ok(()),
            other => other,
        }
    }

    /// Energy of the present state (one force evaluation, not counted in the stats).
    pub fn energy(&self) -> EnergyTerms {
        self.measure().0
    }

    /// The present state's energy terms and kernel totals, the spring potential the method's
    /// own ([`World::solver_spring_energy`] where it has one)
    /// (and its modified-energy correction at the last step taken, [`shadow_energy`]).
    fn measure(&self) -> (EnergyTerms, ForceTotals) {
        let (mut terms, totals, a) = measure(&self.model, &self.external, &self.state);
        if let Some(spring) = self.solver_spring_energy() {
            terms.spring = spring;
        }
        terms.shadow = shadow_energy(self.method, &self.model, self.state.v(), &a, &totals, self.last_h);
        (terms, totals)
    }

    /// Under a constraint solver, the springs' potential energy by the tensions f it applied in
    /// its last substep: Σ ½ f (|d| − L), J — the energy of the spring it is simulating (stiffness
    /// f/(|d| − L)). At convergence f = ks (|d| − L) and this is Σ ½ ks (|d| − L)²; when the
    /// sweeps have not converged (a stiff chain under few iterations, a heavy end mass) the springs
    /// stretch far more than their material allows while carrying only the tension the solver
    /// gave them: the stretch's material energy is not energy the motion has, and the audit must
    /// not call it injected.
    fn solver_spring_energy(&self) -> Option<f64> {
        let tensions = self.constraint_forces()?;
        let x = self.state.x();
        let springs = self.model.springs();
        Some(
            springs
                .iter()
                .zip(tensions)
                .map(|(s, &f)| 0.5 * f * ((x[s.a as usize] - x[s.b as usize]).length() - s.rest_length))
                .sum(),
        )
    }

    /// Audits the present state once more, so a run's last step is checked too.
    pub fn audit_final(&mut self) -> Result<(), Stop> {
        if let Some(e) = &self.stop {
            return Err(e.clone());
        }
        let (terms, totals) = self.measure();
        let checked = if self.state.is_finite() {
            let audited = self.audit.check(self.state.t, terms, totals);
            self.verdict(audited)
        } else {
            Err(Explosion { time: self.state.t, reason: ExplosionReason::NonFinite })
        };
        checked.map_err(Stop::Exploded).inspect_err(|e| self.stop = Some(e.clone()))
    }

    /// Takes one step of `h` seconds (finite, > 0). Once a step has exploded or failed, the
    /// world refuses to step until [`World::clear_explosion`]; the state stays the last good one.
    pub fn step(&mut self, h: f64) -> Result<(), Stop> {
        if let Some(e) = &self.stop {
            return Err(e.clone());
        }
        if let Err(problem) = crate::ode::check_positive_seconds(h) {
            let error = SolveError::Control(ControlError { field: "h", problem });
            return Err(Stop::Failed { time: self.state.t, error });
        }
        let start_t = self.state.t;
        let mut start = self.accumulate_forces::<true>();
        start.0.shadow = self.start_shadow(h, &start.1);
        let integrated = self.integrate_and_collide(h);
        self.stats.steps += 1;
        let Err(error) = integrated else { return self.audit_energy(start_t, start) };
        // Keep the start of the failed (sub)step: the last state the method vouched for. Its
        // audit comes first: a world that is blowing up often fails its integrator too (an
        // adaptive step shrinking to nothing), and then the verdict is the explosion.
        self.restore_snapshot();
        let audited = self.audit.check(start_t, start.0, start.1);
        let stop = match self.verdict(audited) {
            Err(explosion) => Stop::Exploded(explosion),
            // No trial down to the smallest step gave a finite state.
            Ok(()) if matches!(error, StepError::StepSizeUnderflow { error, .. } if !error.is_finite()) => {
                Stop::Exploded(Explosion { time: self.state.t, reason: ExplosionReason::NonFinite })
            }
            Ok(()) => Stop::Failed { time: self.state.t, error: error.into() },
        };
        self.stop = Some(stop.clone());
        Err(stop)
    }

    /// The modified-energy correction of the step about to be taken from the state in the
    /// scratch (its `f0`); a step of another length than the last redefines the watched
    /// quantity at this state, booked as such.
    fn start_shadow(&mut self, h: f64, totals: &ForceTotals) -> f64 {
        let half = self.scratch.f0.len() / 2;
        let a: &[DVec3] = bytemuck::cast_slice(&self.scratch.f0[half..]);
        let v = self.state.v();
        let shadow = |h| shadow_energy(self.method, &self.model, v, a, totals, h);
        let now = shadow(h);
        if h != self.last_h {
            let delta = now - shadow(self.last_h);
            self.audit.redefine(delta);
            self.last_h = h;
        }
        now
    }

    /// Back to the start of the current (sub)step: its state and its time.
    fn restore_snapshot(&mut self) {
        self.state.y_mut().copy_from_slice(&self.scratch.y0);
        self.state.t = self.scratch.t0;
    }

    /// The world's step, [`World::step_control`]'s `max_step` (the sandbox's Step button).
    pub fn step_once(&mut self) -> Result<(), Stop> {
        self.step(self.solver.control().max_step)
    }

    /// Stages 2 and 3 over `h`: integrate, resolve collisions, and again from each contact until
    /// the step is covered.
    fn integrate_and_collide(&mut self, h: f64) -> Result<(), StepError> {
        let mut left = h;
        let mut events = 0;
        let mut substeps = 0;
        loop {
            let cut = if events < MAX_CONTACT_EVENTS { self.predicted_contact(left) } else { None };
            let report = self.integrate(cut.unwrap_or(left))?;
            substeps += 1;
            if substeps > MAX_SUBSTEPS && left - report.h > h * 1e-12 {
                let t = self.state.t;
                return Err(StepError::TooManySubsteps { t, h, substeps: MAX_SUBSTEPS, last: report.h });
            }
            let (taken, bounced) = self.resolve_collisions(report.h, events == MAX_CONTACT_EVENTS)?;
            self.state.t += taken;
            left -= taken;
            if bounced || cut.is_some() {
                events += 1;
            }
            if bounced {
                self.solver.restart();
            }
            // Adaptive methods progress by at least min(min_step, left) a substep (or fail), at
            // most MAX_SUBSTEPS times; fixed-step ones cover `left` unless a contact or a
            // predicted contact cuts it (together at most MAX_CONTACT_EVENTS times): bounded.
            if left <= h * 1e-12 || !self.state.is_finite() {
                return Ok(());
            }
            self.accumulate_forces::<false>();
        }
    }

    /// Stage 1: `f0 = f(t, y)` into the scratch, and a snapshot of `y` for contact searches.
    /// With `MEASURE`, returns the state's energy terms and kernel totals.
    fn accumulate_forces<const MEASURE: bool>(&mut self) -> (EnergyTerms, ForceTotals) {
        let Scratch { f0, y0, t0, free, parallel, at_snapshot, .. } = &mut self.scratch;
        let y = self.state.y();
        f0.resize(y.len(), 0.0);
        y0.clear();
        y0.extend_from_slice(y);
        *t0 = self.state.t;
        *at_snapshot = true;
        let half = y.len() / 2;
        let (x, v) = (self.state.x(), self.state.v());
        let (dx, dv) = f0.split_at_mut(half);
        dx.copy_from_slice(&y[half..]);
        let totals = accelerations_with::<MEASURE>(
            &self.model,
            &self.external,
            x,
            v,
            bytemuck::cast_slice_mut(dv),
            parallel.as_mut(),
        );
        self.stats.force_evaluations += 1;
        free.resize(x.len(), false);
        if let Some(half_box) = collide::half_extent(self.model.env()) {
            let band = CONTACT_TOLERANCE * half_box.max_element();
            collide::mark_free(half_box, band, x, self.model.inv_mass(), free);
        }
        let terms = if MEASURE {
            let spring = self.solver_spring_energy().unwrap_or(totals.spring_energy);
            EnergyTerms::of(&self.model, x, v, spring)
        } else {
            EnergyTerms::default()
        };
        (terms, totals)
    }

    /// Stage 2: integrates from the snapshot `y0` (with `f0`) over `h`, into the state.
    fn integrate(&mut self, h: f64) -> Result<StepReport, StepError> {
        let Scratch { f0, y0, parallel, at_snapshot, .. } = &mut self.scratch;
        let t = self.state.t;
        let y = self.state.y_mut();
        if !*at_snapshot {
            y.copy_from_slice(y0);
        }
        *at_snapshot = false;
        let mut sys = ParticleSystem::new(&self.model, &self.external);
        sys.parallel = parallel.as_mut();
        let attempt = self.solver.attempt(&mut sys, t, y, f0, h);
        self.stats.force_evaluations += sys.evaluations;
        // A position-based solver met the walls inside its substeps.
        self.stats.contacts += sys.contacts;
        self.audit.book_restitution(sys.contact_loss);
        let report = attempt?;
        self.stats.rejected_steps += report.rejected as u64;
        self.stats.accepted_steps += 1;
        self.stats.solver_iterations += report.solver_iterations as u64;
        self.stats.jacobians += report.jacobians as u64;
        self.stats.factorizations += report.factorizations as u64;
        self.stats.stiffness =
            self.stats.stiffness_monitor.book(t + report.h, self.solver.integrator().stiffness());
        Ok(report)
    }

    /// Where a free particle will meet a wall within `left`, on a constant-acceleration model from
    /// the snapshot (`f0`): the integrate stage stops there, so a contact costs no integration past
    /// it and no search back. `None` without walls or when no particle gets there.
    fn predicted_contact(&self, left: f64) -> Option<f64> {
        if self.walls_in_substeps() {
            return None;
        }
        let half = collide::half_extent(self.model.env())?;
        let tolerance = CONTACT_TOLERANCE * half.max_element();
        let n = self.model.len();
        let a: &[DVec3] = bytemuck::cast_slice(&self.scratch.f0[3 * n..]);
        let (x, v) = (self.state.x(), self.state.v());
        collide::predicted_contact(half, 0.5 * tolerance, x, v, a, &self.scratch.free, left)
    }

    /// Stage 3: walls. If a free particle crossed one during the last `h`, search the time of
    /// contact (aimed along the velocities, else halving), re-integrating from the snapshot, and
    /// stop the step there. Then bounce and
    /// project everything touching a wall. Returns the time actually covered and whether any
    /// particle bounced.
    fn resolve_collisions(&mut self, h: f64, last_event: bool) -> Result<(f64, bool), StepError> {
        let half = collide::half_extent(self.model.env()).filter(|_| !self.walls_in_substeps());
        let Some(half) = half else {
            self.record_step(h);
            return Ok((h, false));
        };
        // How deep the free particles are past a wall now; within `tolerance` a crossing is
        // simply projected back at the end of the step, so resting and grazing particles never
        // trigger a search.
        let depth =
            |world: &World| collide::deepest_free_penetration(half, world.state.x(), &world.scratch.free);
        let tolerance = CONTACT_TOLERANCE * half.max_element();
        let mut taken = h;
        if !last_event && depth(self) > tolerance {
            // Invariant: no free particle has crossed at `lo`; one has at `hi`. Stop as soon as
            // the state at `hi` is within the tolerance of the wall.
            let (mut lo, mut hi) = (0.0, h);
            let mut state_at_hi = false;
            let mut trials = 0;
            // The state is at `hi` (someone too deep): aim where the particles' motion says they
            // were half the tolerance deep; otherwise, or when that falls outside (lo, hi), halve.
            let mut at_hi = true;
            while trials < CONTACT_BISECTIONS {
                let mid = 0.5 * (lo + hi);
                let aim = if at_hi {
                    let (x, v) = (self.state.x(), self.state.v());
                    let v_start: &[DVec3] = bytemuck::cast_slice(&self.scratch.y0[x.len() * 3..]);
                    collide::contact_backoff(half, x, v, v_start, hi, &self.scratch.free, 0.5 * tolerance)
                        .map(|back| hi - back)
                        .filter(|&t| t > lo && t < hi)
                        .unwrap_or(mid)
                } else {
                    mid
                };
                self.integrate(aim)?;
                let mid = aim;
                trials += 1;
                let d = depth(self);
                at_hi = d > 0.0;
                if d > 0.0 {
                    hi = mid;
                    if d <= tolerance {
                        state_at_hi = true;
                        break;
                    }
                } else {
                    lo = mid;
                }
            }
            // An adaptive method may cover less than asked: the step ends where it got to.
            taken = if state_at_hi {
                hi
            } else {
                trials += 1;
                self.integrate(hi)?.h
            };
            self.stats.accepted_steps -= trials as u64;
        }
        self.record_step(taken);
        let (x, v) = self.state.xv_mut();
        let (contacts, lost) =
            collide::resolve_contacts(self.model.env(), half, x, v, self.model.mass(), self.model.inv_mass());
        self.stats.contacts += contacts as u64;
        self.audit.book_restitution(lost);
        Ok((taken, contacts > 0))
    }

    /// True when the integrator meets the walls inside its own step ([`Method::walls_inside`]:
    /// the position-based solvers, as game engines do): then the world neither cuts its step at
    /// a predicted contact nor searches for the time of contact, and projects nothing after it.
    fn walls_in_substeps(&self) -> bool {
        self.method.walls_inside()
    }

    fn record_step(&mut self, h: f64) {
        self.stats.smallest_step_taken = self.stats.smallest_step_taken.min(h);
        self.stats.largest_step_taken = self.stats.largest_step_taken.max(h);
    }

    /// Stage 4: check the new state is finite and audit the start state's energy. On failure the
    /// world keeps the last finite state and remembers the explosion.
    fn audit_energy(
        &mut self,
        start_t: f64,
        (terms, totals): (EnergyTerms, ForceTotals),
    ) -> Result<(), Stop> {
        let result = if !self.state.is_finite() {
            // Keep the start of the failed (sub)step: finite, and where the trouble began.
            self.restore_snapshot();
            Err(Explosion { time: self.state.t, reason: ExplosionReason::NonFinite })
        } else {
            let audited = self.audit.check(start_t, terms, totals);
            self.verdict(audited)
        };
        result.map_err(Stop::Exploded).inspect_err(|e| self.stop = Some(e.clone()))
    }

    /// Advances by one frame of `frame_seconds` wall-clock time (scaled by the time scale), taking
    /// at most `max_steps` steps: when that budget runs out the rest of the frame is dropped, so
    /// a caller that cannot keep up slows simulated time instead of freezing. With
    /// [`Settings::steps_per_frame`] the frame is that many steps of `max_step` instead.
    pub fn advance(&mut self, frame_seconds: f64, max_steps: u32) -> Advance {
        let max_step = self.solver.control().max_step;
        let (requested, count, h) = if let Some(n) = self.steps_per_frame {
            (n as f64 * max_step, n as u64, max_step)
        } else {
            // A frame that took no time, or a clock that went wrong, asks for nothing.
            let frame = if frame_seconds.is_finite() { frame_seconds.max(0.0) } else { 0.0 };
            let requested = frame * self.time_scale;
            let (count, h) = if self.fixed_step || self.method.is_multistep() {
                self.accumulator += requested;
                let whole = (self.accumulator / max_step).floor();
                self.accumulator -= whole * max_step;
                (whole as u64, max_step)
            } else {
                let n = (requested / max_step).ceil().max(0.0);
                (n as u64, if n > 0.0 { requested / n } else { 0.0 })
            };
            (requested, count, h)
        };
        if count > max_steps as u64 {
            self.accumulator = 0.0;
        }
        // The frame's own budget bounds it; the run budget (`max_steps`) is for runs.
        let count = count.min(max_steps as u64);
        let mut taken = 0;
        let result = self.drive(u64::MAX, counted(count, h, &mut taken), |_| ControlFlow::Continue(()));
        let steps = result.as_ref().map_or(taken.saturating_sub(1), |done| done.steps);
        Advance { steps: steps as u32, simulated: steps as f64 * h, requested, stop: result.err() }
    }

    /// Steps the world for `duration` simulated seconds in steps of `dt` (the last one shortened
    /// to land on the end), calling `observe` after every step; an observer that returns `Break`
    /// ends the run there. The state's last audit is checked too. A run that needs more than
    /// [`StepControl::max_steps`] steps is refused before its first ([`SolveError::BudgetExhausted`]);
    /// a `dt` longer than `duration` is one step of `duration`.
    pub fn run(
        &mut self,
        duration: f64,
        dt: f64,
        observe: impl FnMut(&World) -> ControlFlow<()>,
    ) -> Result<Finished, Stop> {
        self.check_run("dt", dt)?;
        if !(duration.is_finite() && duration >= 0.0) {
            let problem = format!("must be a finite number of seconds ≥ 0, got {duration}");
            return Err(Stop::Failed {
                time: self.state.t,
                error: ControlError { field: "duration", problem }.into(),
            });
        }
        let end = self.state.t + duration;
        let budget = self.solver.control().max_steps;
        // Refused before the first step, not after a billion of them.
        let needed = crate::budget::steps_needed(duration, dt);
        if needed > budget as f64 {
            let error = SolveError::BudgetExhausted { t: self.state.t, steps: needed as u64, budget };
            return Err(Stop::Failed { time: self.state.t, error });
        }
        // The time left below which the run is over: the rounding of summed steps (relative to
        // the end time), never as much as half the duration, so a step longer than the whole
        // run is one step of the duration, not none.
        let slack = (1e-12 * end.abs().max(dt.min(duration))).min(0.5 * duration);
        let done = self.drive(
            budget,
            |w| {
                let t = w.state.t;
                (t < end - slack).then(|| dt.min(end - t))
            },
            observe,
        )?;
        self.audit_final()?;
        Ok(done)
    }

    /// Takes `count` steps of `h` (fewer when one explodes or fails), calling `observe` after
    /// each; an observer that returns `Break` ends the run there. A `count` over
    /// [`StepControl::max_steps`] is refused before the first step.
    pub fn run_steps(
        &mut self,
        count: u64,
        h: f64,
        observe: impl FnMut(&World) -> ControlFlow<()>,
    ) -> Result<Finished, Stop> {
        self.check_run("h", h)?;
        let budget = self.solver.control().max_steps;
        if count > budget {
            let error = SolveError::BudgetExhausted { t: self.state.t, steps: count, budget };
            return Err(Stop::Failed { time: self.state.t, error });
        }
        let mut taken = 0;
        self.drive(budget, counted(count, h, &mut taken), observe)
    }

    /// A run's step must be finite and positive (the engine's one check).
    fn check_run(&self, field: &'static str, h: f64) -> Result<(), Stop> {
        crate::ode::check_positive_seconds(h).map_err(|problem| Stop::Failed {
            time: self.state.t,
            error: ControlError { field, problem }.into(),
        })
    }

    /// The one stepping loop: steps of `next(world)` until it says `None` or `observe` says
    /// `Break`, at most `budget` of them.
    fn drive(
        &mut self,
        budget: u64,
        mut next: impl FnMut(&World) -> Option<f64>,
        mut observe: impl FnMut(&World) -> ControlFlow<()>,
    ) -> Result<Finished, Stop> {
        let mut steps = 0;
        // An adaptive method may take many integrator steps in one world step: they count too
        // (a fixed-step method's contact splits, at most MAX_CONTACT_EVENTS a step, do not).
        let accepted_before = self.stats.accepted_steps;
        let adaptive = self.method.is_adaptive();
        while let Some(h) = next(self) {
            let substeps = if adaptive { self.stats.accepted_steps - accepted_before } else { 0 };
            if steps == budget || substeps > budget {
                let error =
                    SolveError::BudgetExhausted { t: self.state.t, steps: steps.max(substeps), budget };
                return Err(Stop::Failed { time: self.state.t, error });
            }
            self.step(h)?;
            steps += 1;
            if observe(self).is_break() {
                return Ok(Finished { steps, interrupted: true });
            }
        }
        Ok(Finished { steps, interrupted: false })
    }
}

/// `count` steps of `h`, counting them in `taken` (the steps asked for, the last one included
/// when it fails).
fn counted(count: u64, h: f64, taken: &mut u64) -> impl FnMut(&World) -> Option<f64> + '_ {
    move |_| {
        (*taken < count).then(|| {
            *taken += 1;
            h
        })
    }
}

/// Energy terms totals and accelerations of a state (one measuring force evaluation).
fn measure(
    model: &Model,
    external: &ExternalForces,
    state: &State,
) -> (EnergyTerms, ForceTotals, Vec<DVec3>) {
    let mut a = vec![DVec3::ZERO; state.len()];
    let totals = accelerations::<true>(model, external, state.x(), state.v(), &mut a);
    (EnergyTerms::of(model, state.x(), state.v(), totals.spring_energy), totals, a)
}
