//! A driver: integrate any [`Ode`] from `t0` to `t1` with one integrator, counting right-hand-side
//! evaluations, accepted and rejected steps, solver iterations and the range of steps used.
//!
//! Fixed-step methods take `n = ⌈(t1 − t0)/h⌉` equal steps (so the last step is not a sliver);
//! adaptive methods are offered `min(h, t1 − t)` and choose. The first `f0` costs one evaluation;
//! later ones come from the method's FSAL stage when it has one ([`Integrator::fsal`]).

use crate::integrate::{ForceJacobian, IntegrateError, Integrator, Ode, SecondOrder, Workspace};

/// What a run did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Run {
    /// Final state.
    pub y: Vec<f64>,
    /// Final time.
    pub t: f64,
    /// Right-hand-side evaluations (force evaluations).
    pub evaluations: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected trial steps.
    pub rejected: u64,
    /// Inner solver iterations.
    pub solver_iterations: u64,
    /// Smallest accepted step.
    pub h_min: f64,
    /// Largest accepted step.
    pub h_max: f64,
}

/// Counts evaluations of the wrapped system, through either view.
struct Counting<'a> {
    inner: &'a mut dyn Ode,
    count: u64,
}

impl Ode for Counting<'_> {
    fn dim(&self) -> usize {
        self.inner.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], dydt: &mut [f64]) {
        self.count += 1;
        self.inner.rhs(t, y, dydt);
    }
    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        if self.inner.second_order().is_some() {
            Some(self)
        } else {
            None
        }
    }
}

impl SecondOrder for Counting<'_> {
    fn accel(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        self.count += 1;
        self.inner.second_order().expect("checked by second_order").accel(t, x, v, a);
    }
    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        self.inner.second_order().and_then(|s| s.jacobian())
    }
}

/// Integrates `sys` from `(t0, y0)` to `t1` with `integrator`, steps of (at most) `h`, calling
/// `observe(t, y)` after every accepted step.
pub fn integrate_observed(
    sys: &mut dyn Ode,
    integrator: &mut dyn Integrator,
    t0: f64,
    y0: &[f64],
    t1: f64,
    h: f64,
    mut observe: impl FnMut(f64, &[f64]),
) -> Result<Run, IntegrateError> {
    let mut sys = Counting { inner: sys, count: 0 };
    let dim = y0.len();
    let mut y = y0.to_vec();
    let mut f0 = vec![0.0; dim];
    let mut ws = Workspace::new();
    let adaptive = integrator.method().is_adaptive();
    let span = t1 - t0;
    let (fixed_n, fixed_h) = if adaptive {
        (0, h)
    } else {
        let n = (span / h - 1e-9).ceil().max(1.0);
        (n as u64, span / n)
    };
    let mut run = Run {
        y: Vec::new(),
        t: t0,
        evaluations: 0,
        accepted: 0,
        rejected: 0,
        solver_iterations: 0,
        h_min: f64::INFINITY,
        h_max: 0.0,
    };
    let mut t = t0;
    let mut need_f0 = true;
    loop {
        let h_step = if adaptive {
            let left = t1 - t;
            if left <= span.abs() * 1e-13 {
                break;
            }
            h.min(left)
        } else {
            if run.accepted == fixed_n {
                break;
            }
            fixed_h
        };
        if need_f0 {
            sys.rhs(t, &y, &mut f0);
        }
        let report = integrator.step(&mut sys, t, &mut y, &f0, h_step, &mut ws)?;
        t = if !adaptive && run.accepted + 1 == fixed_n { t1 } else { t + report.h };
        run.accepted += 1;
        run.rejected += report.rejected as u64;
        run.solver_iterations += report.solver_iterations as u64;
        run.h_min = run.h_min.min(report.h);
        run.h_max = run.h_max.max(report.h);
        observe(t, &y);
        if !y.iter().all(|v| v.is_finite()) {
            break;
        }
        need_f0 = match integrator.fsal() {
            Some(f) => {
                f0.copy_from_slice(f);
                false
            }
            None => true,
        };
    }
    run.y = y;
    run.t = t;
    run.evaluations = sys.count;
    Ok(run)
}

/// [`integrate_observed`] without an observer.
pub fn integrate(
    sys: &mut dyn Ode,
    integrator: &mut dyn Integrator,
    t0: f64,
    y0: &[f64],
    t1: f64,
    h: f64,
) -> Result<Run, IntegrateError> {
    integrate_observed(sys, integrator, t0, y0, t1, h, |_, _| {})
}
