//! The world: a model, its state, the chosen integrator, and the step.
//!
//! One step of size h, in this order (the only place the order is written):
//!
//! 1. **accumulate forces** at the start state: `f0 = f(t, y)`, with the state's energy terms;
//! 2. **integrate** from `y` over what is left of the step (an adaptive method may cover less:
//!    then stages 1–3 repeat until the step is covered);
//! 3. **resolve collisions**: if a free particle crossed a wall, search for the time of contact,
//!    re-integrating from the same start (step 2 again, reusing `f0`), bounce there, re-accumulate
//!    forces and integrate the rest of the step (bounded number of contacts per step); after a
//!    bounce the integrator restarts (adaptive and multistep methods forget their history);
//! 4. **audit energy**: book losses and work, check for an explosion.

use glam::DVec3;

use crate::collide;
use crate::energy::{AuditSettings, EnergyAudit, EnergyTerms, Explosion, ExplosionReason};
use crate::forces::{
    accelerations, accelerations_with, ExternalForces, ForceTotals, ParallelForces, ParticleSystem,
};
use crate::integrate::{Integrator, Method, StepReport, Tolerances, Workspace};
use crate::model::Model;
use crate::state::State;

/// How many contact events one step may split into before the rest is resolved by projection.
pub const MAX_CONTACT_EVENTS: usize = 4;
/// Trials to locate one time of contact, at most (aimed ones, or halvings: h / 2¹⁶ at worst).
pub const CONTACT_BISECTIONS: usize = 16;
/// The contact tolerance, as a fraction of the box's largest half-size (0.75 mm in the classic
/// 15 m box). A particle that starts a step within it of a wall is touching the wall, and one found
/// past a wall by less than it is projected back: neither calls for a search of the time of contact.
/// The search stops once the state is within it.
pub const CONTACT_TOLERANCE: f64 = 1e-4;

/// How time is stepped.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settings {
    /// Largest step, s. Default 0.01 (the classic demo's).
    pub max_step: f64,
    /// Simulated seconds per wall-clock second in [`World::advance`]. Default 10 (the classic demo
    /// ran at 10).
    pub time_scale: f64,
    /// Fixed-step mode: `advance` takes only whole steps of `max_step`, carrying the remainder to
    /// the next frame; otherwise each frame is split into equal steps of at most `max_step`.
    /// Default false.
    pub fixed_step: bool,
    /// Explosion thresholds.
    pub audit: AuditSettings,
}

impl Default for Settings {
    fn default() -> Self {
        Settings { max_step: 0.01, time_scale: 10.0, fixed_step: false, audit: AuditSettings::default() }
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
    /// Smallest and largest step taken, s.
    pub min_step: f64,
    /// Largest step taken, s.
    pub max_step: f64,
}

/// What [`World::advance`] did with one frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Advance {
    /// Steps taken.
    pub steps: u32,
    /// Simulated time covered, s.
    pub simulated: f64,
    /// Simulated time asked for (frame time × time scale), s.
    pub requested: f64,
    /// Set when a step exploded; the world stops there.
    pub explosion: Option<Explosion>,
}

/// Buffers reused by every step: nothing is allocated inside a step.
#[derive(Default)]
struct Scratch {
    /// f(t, y) at the start of the current (sub)step.
    f0: Vec<f64>,
    /// The state at the start of the current (sub)step, for contact searches.
    y0: Vec<f64>,
    /// True while the state still equals `y0` (nothing integrated since the snapshot).
    at_snapshot: bool,
    /// Particles clear of the walls at the start of the (sub)step.
    free: Vec<bool>,
    /// Stage storage of the integrators.
    stages: Workspace,
    /// Worker threads for the spring pass (`None`: the calling thread alone).
    parallel: Option<ParallelForces>,
}

/// A simulated world.
pub struct World {
    model: Model,
    state: State,
    /// User and mouse forces; set them between steps.
    pub external: ExternalForces,
    integrator: Box<dyn Integrator>,
    tolerances: Tolerances,
    settings: Settings,
    scratch: Scratch,
    audit: EnergyAudit,
    stats: Stats,
    explosion: Option<Explosion>,
    accumulator: f64,
}

impl World {
    /// A world at the given state, stepped with `method`.
    pub fn new(model: Model, state: State, method: Method, settings: Settings) -> Self {
        assert_eq!(model.len(), state.len(), "model and state must have the same particles");
        let external = ExternalForces::default();
        let (terms, _) = measure(&model, &external, &state);
        let audit = EnergyAudit::new(settings.audit, &model, state.x(), terms);
        World {
            model,
            state,
            external,
            integrator: method.integrator(),
            tolerances: Tolerances::default(),
            settings,
            scratch: Scratch::default(),
            audit,
            stats: Stats { min_step: f64::INFINITY, ..Stats::default() },
            explosion: None,
            accumulator: 0.0,
        }
    }

    /// The model.
    pub fn model(&self) -> &Model {
        &self.model
    }

    /// The model, to edit between steps (restarts the integrator's history).
    pub fn model_mut(&mut self) -> &mut Model {
        self.integrator.restart();
        &mut self.model
    }

    /// The state.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The state, to edit between steps (restarts the integrator's history).
    pub fn state_mut(&mut self) -> &mut State {
        self.integrator.restart();
        &mut self.state
    }

    /// Adds a particle between steps; returns its index.
    pub fn add_particle(
        &mut self,
        x: DVec3,
        v: DVec3,
        mass: f64,
        pinned: bool,
    ) -> Result<u32, crate::ModelError> {
        let i = self.model.add_particle(mass, pinned)?;
        self.state.push(x, if pinned { DVec3::ZERO } else { v });
        self.integrator.restart();
        Ok(i)
    }

    /// The stepping settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Changes the stepping settings (the audit thresholds apply from the next step).
    pub fn set_settings(&mut self, settings: Settings) {
        self.settings = settings;
        self.audit.settings = settings.audit;
        self.integrator.restart();
    }

    /// Splits the spring pass of every force evaluation over `workers` threads (1: none). The
    /// result is deterministic for a given number of workers.
    pub fn set_threads(&mut self, workers: usize) -> Result<(), String> {
        self.scratch.parallel = if workers == 1 { None } else { Some(ParallelForces::new(workers)?) };
        Ok(())
    }

    /// Worker threads of the spring pass.
    pub fn threads(&self) -> usize {
        self.scratch.parallel.as_ref().map_or(1, |p| p.workers())
    }

    /// The integration method in use.
    pub fn method(&self) -> Method {
        self.integrator.method()
    }

    /// Switches the integration method; allowed between any two steps.
    pub fn set_method(&mut self, method: Method) {
        if method != self.method() {
            self.integrator = method.integrator();
            self.integrator.set_tolerances(self.tolerances);
        }
    }

    /// The tolerances of adaptive methods and implicit solvers.
    pub fn tolerances(&self) -> Tolerances {
        self.tolerances
    }

    /// Sets the tolerances of adaptive methods and implicit solvers (kept across method changes).
    pub fn set_tolerances(&mut self, tolerances: Tolerances) {
        self.tolerances = tolerances;
        self.integrator.set_tolerances(tolerances);
        self.integrator.restart();
    }

    /// The energy ledger.
    pub fn audit(&self) -> &EnergyAudit {
        &self.audit
    }

    /// The counters.
    pub fn stats(&self) -> &Stats {
        &self.stats
    }

    /// The explosion that stopped the world, if any.
    pub fn explosion(&self) -> Option<&Explosion> {
        self.explosion.as_ref()
    }

    /// Lets a stopped world step again (after the user changed the step or the method), and
    /// restarts the energy ledger from the present state.
    pub fn clear_explosion(&mut self) {
        self.explosion = None;
        let (terms, _) = measure(&self.model, &self.external, &self.state);
        self.audit = EnergyAudit::new(self.settings.audit, &self.model, self.state.x(), terms);
        self.integrator.restart();
    }

    /// Energy of the present state (one force evaluation, not counted in the stats).
    pub fn energy(&self) -> EnergyTerms {
        measure(&self.model, &self.external, &self.state).0
    }

    /// Audits the present state once more, so a run's last step is checked too.
    pub fn audit_final(&mut self) -> Result<(), Explosion> {
        if let Some(e) = &self.explosion {
            return Err(e.clone());
        }
        let (terms, totals) = measure(&self.model, &self.external, &self.state);
        let checked = if self.state.is_finite() {
            self.audit.check(self.state.t, terms, totals)
        } else {
            Err(Explosion { time: self.state.t, reason: ExplosionReason::NonFinite })
        };
        checked.inspect_err(|e| self.explosion = Some(e.clone()))
    }

    /// Takes one step of `h` seconds. Once a step has exploded, the world refuses to step until
    /// [`World::clear_explosion`]; the state stays the last finite one.
    pub fn step(&mut self, h: f64) -> Result<(), Explosion> {
        if let Some(e) = &self.explosion {
            return Err(e.clone());
        }
        let start_t = self.state.t;
        let start = self.accumulate_forces::<true>();
        let mut left = h;
        let mut events = 0;
        loop {
            let cut = if events < MAX_CONTACT_EVENTS { self.predicted_contact(left) } else { None };
            let report = self.integrate(cut.unwrap_or(left));
            let (taken, bounced) = self.resolve_collisions(report.h, events == MAX_CONTACT_EVENTS);
            self.state.t += taken;
            left -= taken;
            if bounced || cut.is_some() {
                events += 1;
            }
            if bounced {
                self.integrator.restart();
            }
            // Adaptive methods progress by at least min(h_min, left) a substep, fixed-step ones
            // cover `left` unless a contact or a predicted contact cuts it (together at most
            // MAX_CONTACT_EVENTS times): bounded.
            if left <= h * 1e-12 || !self.state.is_finite() {
                break;
            }
            self.accumulate_forces::<false>();
        }
        self.stats.steps += 1;
        self.audit_energy(start_t, start)
    }

    /// Stage 1: `f0 = f(t, y)` into the scratch, and a snapshot of `y` for contact searches.
    /// With `MEASURE`, returns the state's energy terms and kernel totals.
    fn accumulate_forces<const MEASURE: bool>(&mut self) -> (EnergyTerms, ForceTotals) {
        let Scratch { f0, y0, free, parallel, at_snapshot, .. } = &mut self.scratch;
        let y = self.state.y();
        f0.resize(y.len(), 0.0);
        y0.clear();
        y0.extend_from_slice(y);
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
        if let Some(half_box) = collide::half_extent(&self.model.env) {
            let band = CONTACT_TOLERANCE * half_box.max_element();
            collide::mark_free(half_box, band, x, self.model.inv_mass(), free);
        }
        let terms = if MEASURE {
            EnergyTerms::of(&self.model, x, v, totals.spring_energy)
        } else {
            EnergyTerms::default()
        };
        (terms, totals)
    }

    /// Stage 2: integrates from the snapshot `y0` (with `f0`) over `h`, into the state.
    fn integrate(&mut self, h: f64) -> StepReport {
        let Scratch { f0, y0, stages, parallel, at_snapshot, .. } = &mut self.scratch;
        let t = self.state.t;
        let y = self.state.y_mut();
        if !*at_snapshot {
            y.copy_from_slice(y0);
        }
        *at_snapshot = false;
        let mut sys = ParticleSystem::new(&self.model, &self.external);
        sys.parallel = parallel.as_mut();
        let report = self
            .integrator
            .step(&mut sys, t, y, f0, h, stages)
            .expect("the particle system offers the second-order view every method may need");
        self.stats.force_evaluations += sys.evaluations;
        self.stats.rejected_steps += report.rejected as u64;
        self.stats.accepted_steps += 1;
        self.stats.solver_iterations += report.solver_iterations as u64;
        report
    }

    /// Where a free particle will meet a wall within `left`, on a constant-acceleration model from
    /// the snapshot (`f0`): the integrate stage stops there, so a contact costs no integration past
    /// it and no search back. `None` without walls or when no particle gets there.
    fn predicted_contact(&self, left: f64) -> Option<f64> {
        let half = collide::half_extent(&self.model.env)?;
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
    fn resolve_collisions(&mut self, h: f64, last_event: bool) -> (f64, bool) {
        let Some(half) = collide::half_extent(&self.model.env) else {
            self.record_step(h);
            return (h, false);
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
                self.integrate(aim);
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
                self.integrate(hi).h
            };
            self.stats.accepted_steps -= trials as u64;
        }
        self.record_step(taken);
        let (x, v) = self.state.xv_mut();
        let (contacts, lost) =
            collide::resolve_contacts(&self.model.env, half, x, v, self.model.mass(), self.model.inv_mass());
        self.stats.contacts += contacts as u64;
        self.audit.book_restitution(lost);
        (taken, contacts > 0)
    }

    fn record_step(&mut self, h: f64) {
        self.stats.min_step = self.stats.min_step.min(h);
        self.stats.max_step = self.stats.max_step.max(h);
    }

    /// Stage 4: check the new state is finite and audit the start state's energy. On failure the
    /// world keeps the last finite state and remembers the explosion.
    fn audit_energy(
        &mut self,
        start_t: f64,
        (terms, totals): (EnergyTerms, ForceTotals),
    ) -> Result<(), Explosion> {
        let result = if !self.state.is_finite() {
            // Keep the start of the failed (sub)step: finite, and where the trouble began.
            self.state.y_mut().copy_from_slice(&self.scratch.y0);
            Err(Explosion { time: self.state.t, reason: ExplosionReason::NonFinite })
        } else {
            self.audit.check(start_t, terms, totals)
        };
        result.inspect_err(|e| self.explosion = Some(e.clone()))
    }

    /// Advances by one frame of `frame_seconds` wall-clock time (scaled by the time scale), taking
    /// at most `max_steps` steps: when that budget runs out the rest of the frame is dropped, so
    /// a caller that cannot keep up slows simulated time instead of freezing.
    pub fn advance(&mut self, frame_seconds: f64, max_steps: u32) -> Advance {
        let requested = frame_seconds * self.settings.time_scale;
        let max_step = self.settings.max_step;
        let mut out = Advance { steps: 0, simulated: 0.0, requested, explosion: None };
        let (count, h) = if self.settings.fixed_step {
            self.accumulator += requested;
            let whole = (self.accumulator / max_step).floor();
            self.accumulator -= whole * max_step;
            (whole as u64, max_step)
        } else {
            let n = (requested / max_step).ceil().max(0.0);
            (n as u64, if n > 0.0 { requested / n } else { 0.0 })
        };
        if count > max_steps as u64 {
            self.accumulator = 0.0;
        }
        for _ in 0..count.min(max_steps as u64) {
            if let Err(e) = self.step(h) {
                out.explosion = Some(e);
                break;
            }
            out.steps += 1;
            out.simulated += h;
        }
        out
    }
}

/// Energy terms and kernel totals of a state (one measuring force evaluation).
fn measure(model: &Model, external: &ExternalForces, state: &State) -> (EnergyTerms, ForceTotals) {
    let mut a = vec![DVec3::ZERO; state.len()];
    let totals = accelerations::<true>(model, external, state.x(), state.v(), &mut a);
    (EnergyTerms::of(model, state.x(), state.v(), totals.spring_energy), totals)
}
