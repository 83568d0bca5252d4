//! Convergence: the error at a final time against the step size, and the order as the slope of
//! log(error) against log(h) (least squares). A method of order p has error ≈ C hᵖ for small h.

use crate::integrate::{IntegrateError, Method, Ode, Tolerances};

use super::solve::integrate;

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
/// fixed steps here ([`Tolerances::fixed`]).
pub fn convergence(
    sys: &mut dyn Ode,
    method: Method,
    y0: &[f64],
    t1: f64,
    reference: &[f64],
    hs: &[f64],
) -> Result<Vec<ConvergencePoint>, IntegrateError> {
    hs.iter()
        .map(|&h| {
            let mut integrator = method.integrator();
            if method.is_adaptive() {
                // The formula's own convergence: exactly the steps asked for.
                integrator.set_tolerances(Tolerances::fixed());
            }
            let run = integrate(sys, integrator.as_mut(), 0.0, y0, t1, h)?;
            let error = run.y.iter().zip(reference).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            Ok(ConvergencePoint { h: (t1 / (t1 / h - 1e-9).ceil()), error, evaluations: run.evaluations })
        })
        .collect()
}

/// A highly accurate final state (Bulirsch–Stoer at rtol = atol = 1e-14), for references.
pub fn reference(sys: &mut dyn Ode, y0: &[f64], t1: f64) -> Result<Vec<f64>, IntegrateError> {
    let mut bs = Method::BulirschStoer.integrator();
    bs.set_tolerances(Tolerances { h_min: 1e-14, ..Tolerances::new(1e-14, 1e-14) });
    Ok(integrate(sys, bs.as_mut(), 0.0, y0, t1, t1)?.y)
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
