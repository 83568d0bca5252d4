//! The column's test, "halve the step": if a run explodes, rerun with h/2, h/4, … to see whether
//! smaller steps fix it; if one does, bisect (geometrically) between the last unstable and the
//! first stable step for the largest stable one. One diagnosis serves the CLI's `diagnose` and
//! the page.
//!
//! The verdicts: `stable`; `numerical-instability` (smaller steps fix it: the integrator at this
//! step is to blame); `not-fixed-by-smaller-steps` (h/2⁸ still stops: look at the scene — its
//! physics, a spring stretched apart — not the step); `integrator-failed` (no explosion, but the
//! integrator could not go on: a tolerance it cannot meet, a linear solve that does not converge).
//!
//! A remedy is offered only when a trial of its own ran clean: the largest stable step found;
//! another method (RK4, implicit Euler, adaptive Dormand–Prince) at the same step; springs four
//! times stiffer. So the advice never names a fix that was not seen to work on this scene.

use std::ops::ControlFlow;

use serde::Serialize;

use crate::integrate::Method;
use crate::ode::{ControlError, StepControl};
use crate::scene::{Scene, SceneError};
use crate::world::Stop;

/// How many halvings to try before concluding that smaller steps do not help.
pub const HALVINGS: u32 = 8;
/// Bisection iterations for the largest stable step (resolves it to 2⁻⁸ of the bracket).
pub const BISECTIONS: u32 = 8;

/// One trial run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Trial {
    /// Its step, s.
    pub dt: f64,
    /// When the detector flagged an explosion, s.
    pub exploded_at: Option<f64>,
    /// When the integrator could not go on (step-size underflow, a failed inner solve), s.
    pub failed_at: Option<f64>,
    /// What stopped it: the detector's reason (energy gain, stretch, non-finite) or the failure.
    pub reason: Option<String>,
}

impl Trial {
    /// Ran to its end.
    pub fn stable(&self) -> bool {
        self.exploded_at.is_none() && self.failed_at.is_none()
    }
}

/// What the trials say.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Verdict {
    /// The first run reached its end.
    Stable,
    /// A smaller step fixes it.
    NumericalInstability,
    /// Even h/2⁸ stops: the scene, not the step.
    NotFixedBySmallerSteps,
    /// No explosion, but the integrator could not go on.
    IntegratorFailed,
}

/// What a remedy changes.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Action {
    /// Take steps of `dt` seconds (the largest stable step found).
    Step {
        /// The step, s.
        dt: f64,
    },
    /// Switch to `method` at the same step.
    Method {
        /// The method.
        method: Method,
    },
    /// Make every spring `factor` times as stiff as the first (the page's one stiffness).
    Stiffer {
        /// The factor.
        factor: f64,
    },
}

/// A remedy, with the trial that showed it works.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Remedy {
    /// What to change.
    pub action: Action,
    /// Its trial (stable: only remedies that ran clean are offered).
    pub trial: Trial,
}

/// Methods tried as remedies, in the order offered: the column's RK4, then the A-stable implicit
/// Euler, then the adaptive Dormand–Prince (its step at most the step diagnosed).
const REMEDY_METHODS: [Method; 3] = [Method::Rk4, Method::ImplicitEuler, Method::DormandPrince];
/// The stiffness factor tried when smaller steps do not help.
pub const STIFFER: f64 = 4.0;

/// The diagnosis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    /// The scene's name.
    pub scene: String,
    /// The method diagnosed.
    pub integrator: Method,
    /// The step diagnosed, s.
    pub dt: f64,
    /// Simulated seconds per trial.
    pub duration: f64,
    /// The verdict.
    pub verdict: Verdict,
    /// The largest step found stable (numerical-instability only), s.
    pub largest_stable_step: Option<f64>,
    /// Every trial of the step, in the order run.
    pub trials: Vec<Trial>,
    /// The remedies seen to work, best first (none for `stable` and `integrator-failed`).
    pub remedies: Vec<Remedy>,
}

fn trial(scene: &Scene, origin: &str, method: Method, dt: f64, duration: f64) -> Result<Trial, SceneError> {
    let mut world = scene.world(origin)?;
    world.set_method(method);
    // The trial's step is the world's step (adaptive methods: their largest), as in `run`.
    world.set_step_control(StepControl { max_step: dt, ..*world.step_control() }).map_err(
        |e: ControlError| SceneError {
            origin: origin.to_string(),
            path: format!("simulation.{}", e.field),
            problem: e.problem,
        },
    )?;
    let stop = world.run(duration, dt, |_| ControlFlow::Continue(())).err();
    Ok(Trial {
        dt,
        exploded_at: stop.as_ref().and_then(Stop::explosion).map(|e| e.time),
        failed_at: stop.as_ref().filter(|s| s.explosion().is_none()).map(|s| s.time()),
        reason: stop.as_ref().map(|s| match s {
            Stop::Exploded(e) => e.reason.to_string(),
            Stop::Failed { error, .. } => error.to_string(),
        }),
    })
}

/// The most steps a diagnosis at `dt` for `duration` can take, summed over its trials (every
/// halving, then every bisection at the smallest halved step): a budget check before it starts.
pub fn steps_needed(dt: f64, duration: f64) -> f64 {
    let halved: f64 =
        (0..=HALVINGS).map(|k| crate::budget::steps_needed(duration, dt / (1u64 << k) as f64)).sum();
    halved + BISECTIONS as f64 * crate::budget::steps_needed(duration, dt / (1u64 << HALVINGS) as f64)
}

/// Diagnoses `method` at step `dt` on `scene` with trials of `duration` simulated seconds; a bad
/// scene or step is an error naming the field (`simulation.max_step` for `dt`).
pub fn diagnose(
    scene: &Scene,
    origin: &str,
    method: Method,
    dt: f64,
    duration: f64,
) -> Result<Diagnosis, SceneError> {
    let run = |scene: &Scene, method: Method, dt: f64| trial(scene, origin, method, dt, duration);
    let mut trials = vec![run(scene, method, dt)?];
    let mut verdict = Verdict::Stable;
    let mut largest = None;
    if trials[0].exploded_at.is_none() && trials[0].failed_at.is_some() {
        verdict = Verdict::IntegratorFailed;
    } else if !trials[0].stable() {
        verdict = Verdict::NotFixedBySmallerSteps;
        let mut unstable = dt;
        for k in 1..=HALVINGS {
            let h = dt / (1u64 << k) as f64;
            let t = run(scene, method, h)?;
            let stable = t.stable();
            trials.push(t);
            if stable {
                // Bisect (geometrically) between the stable h and the unstable step above it.
                let mut stable = h;
                for _ in 0..BISECTIONS {
                    let mid = (stable * unstable).sqrt();
                    let t = run(scene, method, mid)?;
                    if !t.stable() {
                        unstable = mid;
                    } else {
                        stable = mid;
                    }
                    trials.push(t);
                }
                verdict = Verdict::NumericalInstability;
                largest = Some(stable);
                break;
            }
            unstable = h;
        }
    }
    let mut remedies = Vec::new();
    if let Some(h) = largest {
        let trial = trials.iter().rev().find(|t| t.dt == h).expect("the stable step's trial").clone();
        remedies.push(Remedy { action: Action::Step { dt: h }, trial });
    }
    if matches!(verdict, Verdict::NumericalInstability | Verdict::NotFixedBySmallerSteps) {
        for m in REMEDY_METHODS.into_iter().filter(|&m| m != method) {
            let t = run(scene, m, dt)?;
            if t.stable() {
                remedies.push(Remedy { action: Action::Method { method: m }, trial: t });
            }
        }
    }
    if verdict == Verdict::NotFixedBySmallerSteps {
        if let Some(first) = scene.springs.first() {
            let mut stiffer = scene.clone();
            let ks = STIFFER * first.stiffness;
            for s in &mut stiffer.springs {
                s.stiffness = ks;
            }
            let t = run(&stiffer, method, dt)?;
            if t.stable() {
                remedies.push(Remedy { action: Action::Stiffer { factor: STIFFER }, trial: t });
            }
        }
    }
    Ok(Diagnosis {
        scene: scene.name.clone(),
        integrator: method,
        dt,
        duration,
        verdict,
        largest_stable_step: largest,
        trials,
        remedies,
    })
}
