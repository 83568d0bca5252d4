//! Step doubling, the column's adaptive step size, for any fixed-step base method of order p.
//!
//! Take one step of h (result `y₁`) and two of h/2 (result `y₂`) from the same start. Their
//! difference estimates the local error of `y₂`: `e ≈ (y₂ − y₁) / (2ᵖ − 1)` (Richardson). If the
//! scaled norm of `e` ([`error_norm`]) exceeds 1 the trial is rejected and retried with a smaller h;
//! otherwise it is accepted with the extrapolated value `y₂ + e`, which is of order p + 1, and the
//! next step is `h · clamp(0.9 · err^(−1/(p+1)), 0.2, 5)` (no growth right after a rejection).
//! (Hairer, Nørsett & Wanner, "Solving ODEs I", 2nd ed., 1993, §II.4 "Richardson extrapolation";
//! Press et al., "Numerical Recipes", 3rd ed., 2007, §17.2.)
//!
//! Evaluations per accepted trial: those of three base steps minus the two that share `f0`,
//! plus one at the midpoint.

use super::{Capabilities, Integrator, Method, Ode, Start, StepReport, StepResult, Workspace};
use crate::ode::control::{elementary_factor, error_norm, first_trial, initial_step, keep_trial};

/// Step doubling around the base method `B` (of order `p`).
#[derive(Clone, Debug)]
pub struct StepDoubling<B> {
    base: B,
    method: Method,
    p: u32,
    next_h: Option<f64>,
    /// The base method's own stage storage (the outer workspace holds this method's buffers).
    inner: Workspace,
}

impl<B: Integrator> StepDoubling<B> {
    /// Step doubling of `base`, of order `p`, reported as `method`.
    pub fn new(base: B, method: Method, p: u32) -> Self {
        StepDoubling { base, method, p, next_h: None, inner: Workspace::new() }
    }

    /// The step the controller will try next (None before the first step or after a restart).
    pub fn next_step(&self) -> Option<f64> {
        self.next_h
    }
}

impl<B: Integrator> Integrator for StepDoubling<B> {
    fn name(&self) -> &'static str {
        self.method.name()
    }

    fn capabilities(&self) -> Capabilities {
        self.method.capabilities()
    }

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, f0, h, control } = at;
        let dim = y.len();
        let tol = control;
        let [y0, yfull, fmid, err] = ws.buffers::<4>(dim);
        let p = self.p;
        let mut h_try =
            first_trial(tol, self.next_h, h, |h| initial_step(sys, t, y, f0, p, h, tol, yfull, fmid));
        y0.copy_from_slice(y);
        let denom = (1u64 << self.p) as f64 - 1.0;
        let mut rejected = 0;
        loop {
            yfull.copy_from_slice(y0);
            self.base.step(sys, yfull, Start { h: h_try, ..at }, &mut self.inner)?;
            y.copy_from_slice(y0);
            let half = 0.5 * h_try;
            self.base.step(sys, y, Start { h: half, ..at }, &mut self.inner)?;
            sys.rhs(t + half, y, fmid);
            self.base.step(sys, y, Start { t: t + half, f0: fmid, h: half, control }, &mut self.inner)?;
            for i in 0..dim {
                err[i] = (y[i] - yfull[i]) / denom;
            }
            let e = error_norm(err, y0, y, tol);
            if keep_trial(tol, e <= 1.0, e, t, h_try).inspect_err(|_| y.copy_from_slice(y0))? {
                for (yi, &ei) in y.iter_mut().zip(err.iter()) {
                    *yi += ei;
                }
                let mut fac = elementary_factor(e, self.p as f64 + 1.0);
                if rejected > 0 {
                    fac = fac.min(1.0);
                }
                let next = (h_try * fac).max(tol.min_step);
                self.next_h = Some(next);
                return Ok(StepReport::adaptive(h_try, next, rejected));
            }
            rejected += 1;
            h_try = (h_try * elementary_factor(e, self.p as f64 + 1.0).min(0.9)).max(tol.min_step);
        }
    }

    fn restart(&mut self) {
        self.next_h = None;
        self.base.restart();
    }
}

/// Defines a named step-doubling method around a base method: the [`StepDoubling`] of that base,
/// made with the method's name and the base's order.
macro_rules! doubling_method {
    ($(#[$doc:meta])* $name:ident, $base:ty, $method:expr, $p:literal) => {
        $(#[$doc])*
        pub type $name = $crate::integrate::doubling::StepDoubling<$base>;

        impl Default for $crate::integrate::doubling::StepDoubling<$base> {
            fn default() -> Self {
                $crate::integrate::doubling::StepDoubling::new(<$base>::default(), $method, $p)
            }
        }
    };
}
pub(crate) use doubling_method;
