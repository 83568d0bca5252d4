//! Work against precision: the error reached against the right-hand-side evaluations spent, on
//! the Brusselator (first order, so the methods that need `y = [x, v]` do not run on it).
//! Fixed-step methods at a series of steps, adaptive ones at a series of tolerances.

use crate::integrate::{IntegrateError, Method, Tolerances};

use super::problems::Brusselator;
use super::solve::integrate;

/// One run.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WorkPoint {
    /// The step (fixed-step methods) or the tolerance rtol = atol (adaptive ones).
    pub parameter: f64,
    /// Right-hand-side evaluations.
    pub evaluations: u64,
    /// Euclidean error at t = 20 against the reference.
    pub error: f64,
    /// Accepted and rejected steps.
    pub accepted: u64,
    /// Rejected steps.
    pub rejected: u64,
}

/// The Brusselator's error at t = 20 of `method` with steps `h` or tolerances `tol` (rtol = atol).
pub fn brusselator(method: Method, parameter: f64) -> Result<WorkPoint, IntegrateError> {
    let mut sys = Brusselator;
    let mut integ = method.integrator();
    let h = if method.is_adaptive() {
        integ.set_tolerances(Tolerances { h_min: 1e-12, ..Tolerances::new(parameter, parameter) });
        Brusselator::T_END
    } else {
        parameter
    };
    let run = integrate(&mut sys, integ.as_mut(), 0.0, &Brusselator::Y0, Brusselator::T_END, h)?;
    let r = Brusselator::REFERENCE;
    let error = ((run.y[0] - r[0]).powi(2) + (run.y[1] - r[1]).powi(2)).sqrt();
    Ok(WorkPoint {
        parameter,
        evaluations: run.evaluations,
        error,
        accepted: run.accepted,
        rejected: run.rejected,
    })
}

/// The default series: steps 2⁻²…2⁻¹⁰ for fixed-step methods, tolerances 1e-3…1e-10 for adaptive.
pub fn default_parameters(method: Method) -> Vec<f64> {
    if method.is_adaptive() {
        (3..=10).map(|k| 10f64.powi(-k)).collect()
    } else {
        (2..=10).map(|k| 0.5f64.powi(k)).collect()
    }
}

/// Methods that run on a first-order system.
pub fn methods() -> Vec<Method> {
    Method::ALL.iter().copied().filter(|m| !m.needs_second_order()).collect()
}
