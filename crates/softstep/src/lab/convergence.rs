//! Convergence: the error at a final time against the step size, and the order as the slope of
//! log(error) against log(h) (least squares). A method of order p has error ≈ C hᵖ for small h.

use crate::forces::{ExternalForces, ParticleSystem};
use crate::integrate::Method;
use crate::ode::{solve, Ode, SolveError, Solver, StepControl};
use crate::Scene;

/// One measurement.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct ConvergencePoint {
    /// Step size.
    pub h: f64,
    /// Max-norm error of the final state against the reference.
    pub error: f64,
    /// Right-hand-side evaluations used.
    pub evaluations: u64,
}

/// Runs `method` with each step in `hs` from `(0, y0)` to `t1` and measures the max-norm error
/// against `reference` (the exact or a much more accurate final state). Adaptive methods run at
/// fixed steps here ([`StepControl::fixed`]).
pub fn convergence(
    sys: &mut dyn Ode,
    method: Method,
    y0: &[f64],
    t1: f64,
    reference: &[f64],
    hs: &[f64],
) -> Result<Vec<ConvergencePoint>, SolveError> {
    hs.iter()
        .map(|&h| {
            // Adaptive methods without error control: the formula's own convergence.
            let mut solver = Solver::new(method.integrator(), StepControl::fixed(h))?;
            let (mut t, mut y) = (0.0, y0.to_vec());
            match solver.integrate(sys, &mut t, &mut y, t1) {
                // A run that diverged is a point too: its error is not finite.
                Ok(()) | Err(SolveError::NonFinite { .. }) => {}
                Err(e) => return Err(e),
            }
            let work = *solver.counters();
            let error = y.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            Ok(ConvergencePoint { h: (t1 / (t1 / h - 1e-9).ceil()), error, evaluations: work.evaluations })
        })
        .collect()
}

/// A highly accurate final state (Bulirsch–Stoer at rtol = atol = 1e-14), for references.
pub fn reference(sys: &mut dyn Ode, y0: &[f64], t1: f64) -> Result<Vec<f64>, SolveError> {
    let control = StepControl { max_step: t1, min_step: 1e-14, ..StepControl::tolerances(1e-14, 1e-14) };
    Ok(solve(sys, Method::BulirschStoer.integrator(), control, 0.0, y0, t1)?.0)
}

/// Least-squares slope of `log y` against `log x` (points with a non-positive or non-finite
/// value are skipped). NaN with fewer than two usable points.
pub fn fit_slope(points: &[(f64, f64)]) -> f64 {
    let pts: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| *x > 0.0 && *y > 0.0 && x.is_finite() && y.is_finite())
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
    let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    sxy / sxx
}

/// The fitted order of a set of convergence points.
pub fn order(points: &[ConvergencePoint]) -> f64 {
    fit_slope(&points.iter().map(|p| (p.h, p.error)).collect::<Vec<_>>())
}

/// One method's convergence on a scene.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MethodConvergence {
    /// The method.
    pub method: Method,
    /// Its nominal order.
    pub order: u32,
    /// Least-squares slope of log error against log h.
    pub slope: f64,
    /// The measurements.
    pub points: Vec<ConvergencePoint>,
}

/// Steps of the convergence study: 2⁻⁸ … 2⁻¹² s (2⁻⁶ … 2⁻¹⁰ s for fourth order and up, whose
/// errors reach round-off sooner).
pub fn convergence_steps(method: Method) -> Vec<f64> {
    let (a, b) = if method.order() >= 4 { (6, 10) } else { (8, 12) };
    (a..=b).map(|k| 0.5f64.powi(k)).collect()
}

/// Convergence of `method` on a collision-free scene (its box is never reached) over `t_end`,
/// against a Bulirsch–Stoer reference at tolerance 1e-14. `scene` must be valid ([`Scene::validate`]).
pub fn scene_convergence(
    scene: &Scene,
    method: Method,
    t_end: f64,
    hs: &[f64],
) -> Result<MethodConvergence, SolveError> {
    let (model, state, _, _) = scene.build("scene").expect("a valid scene");
    let ext = ExternalForces::default();
    let mut sys = ParticleSystem::new(&model, &ext);
    let r = reference(&mut sys, state.y(), t_end)?;
    let points = convergence(&mut sys, method, state.y(), t_end, &r, hs)?;
    Ok(MethodConvergence { method, order: method.order(), slope: order(&points), points })
}

/// Errors below this (relative to 1 m, the scale of every preset) are round-off, not truncation.
pub const ROUND_OFF: f64 = 1e-11;

/// A method's convergence on a scene: the report of `softstep convergence --json` and Python's
/// `softstep.convergence`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct ConvergenceReport {
    /// The scene's name.
    pub scene: String,
    /// The method.
    pub integrator: Method,
    /// Final time, s.
    pub duration: f64,
    /// The method's nominal order.
    pub nominal_order: u32,
    /// The fitted log–log slope.
    pub measured_order: f64,
    /// True when every error is within a few hundred ulps of the state's size: the motion is too
    /// simple (free fall, rigid drift) for the method to make an error, and the slope means nothing.
    pub at_round_off: bool,
    /// The measurements.
    pub points: Vec<ConvergencePoint>,
}

/// [`scene_convergence`] as its report (`scene` valid, at least two steps).
pub fn convergence_report(
    scene: &Scene,
    method: Method,
    duration: f64,
    hs: &[f64],
) -> Result<ConvergenceReport, SolveError> {
    let m = scene_convergence(scene, method, duration, hs)?;
    Ok(ConvergenceReport {
        scene: scene.name.clone(),
        integrator: method,
        duration,
        nominal_order: m.order,
        measured_order: m.slope,
        at_round_off: m.points.iter().all(|p| p.error < ROUND_OFF),
        points: m.points,
    })
}
