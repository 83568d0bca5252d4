//! The driver: one [`Solver`] owns an integrator, its workspace, the `f0`/FSAL bookkeeping and the
//! [`StepControl`], runs the stepping loop and says how it ended.
//!
//! - Fixed-step methods take `n = ⌈(t₁ − t₀)/max_step⌉` equal steps (so the last step is not a
//!   sliver) and land exactly on `t₁`; adaptive methods are offered `min(max_step, t₁ − t)` and
//!   choose.
//! - The first `f0` costs one evaluation; later ones come from the method's FSAL stage when it
//!   has one ([`Integrator::fsal`]).
//! - Output at requested times ([`Solver::solve_at`]) comes from the method's dense output where
//!   it has one, so the steps are the ones the method would take anyway; other methods land on
//!   each requested time.
//! - Stiffness is reported, not fatal: [`Counters::stiffness`] says where Hairer's test of a
//!   method that has one ([`Integrator::stiffness`]) first found the problem stiff.
//! - A run ends `Ok` at `t₁`, or with a typed [`SolveError`]: the step size underflowed, the step
//!   budget ran out, the state became non-finite, or an inner solver failed. The state is then
//!   the last one reached.

use std::ops::ControlFlow;

use super::control::{ControlError, StepControl, Stiffness, StiffnessMonitor};
use super::{
    DistanceConstraints, ForceJacobian, Integrator, Ode, SecondOrder, Start, StepError, StepReport, Workspace,
};

/// Counters of a solver's work since it was made (or [`Solver::reset_counters`]).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Counters {
    /// Right-hand-side (force) evaluations.
    pub evaluations: u64,
    /// Accepted steps.
    pub accepted: u64,
    /// Rejected trial steps.
    pub rejected: u64,
    /// Inner solver iterations (implicit methods: conjugate-gradient or Newton iterations).
    pub solver_iterations: u64,
    /// Jacobians evaluated (radau5: analytic, assembled from force Jacobians, or by differences).
    pub jacobians: u64,
    /// LU factorisations (radau5: one real and one complex matrix count as two).
    pub factorizations: u64,
    /// Smallest accepted step, s (∞ before the first).
    pub smallest_step_taken: f64,
    /// Largest accepted step, s (0 before the first).
    pub largest_step_taken: f64,
    /// Where Hairer's stiffness test first found the problem stiff (methods that test:
    /// dormand-prince, dop853), else `None`: a suggestion to use an implicit method (radau5,
    /// implicit-euler), not an error — the run goes on.
    pub stiffness: Option<Stiffness>,
    /// The test's running count.
    #[serde(skip)]
    pub stiffness_monitor: StiffnessMonitor,
}

impl Default for Counters {
    fn default() -> Self {
        Counters {
            evaluations: 0,
            accepted: 0,
            rejected: 0,
            solver_iterations: 0,
            jacobians: 0,
            factorizations: 0,
            smallest_step_taken: f64::INFINITY,
            largest_step_taken: 0.0,
            stiffness: None,
            stiffness_monitor: StiffnessMonitor::default(),
        }
    }
}

impl Counters {
    /// Books one accepted step.
    pub fn book(&mut self, report: &StepReport) {
        self.accepted += 1;
        self.rejected += report.rejected as u64;
        self.solver_iterations += report.solver_iterations as u64;
        self.jacobians += report.jacobians as u64;
        self.factorizations += report.factorizations as u64;
        self.smallest_step_taken = self.smallest_step_taken.min(report.h);
        self.largest_step_taken = self.largest_step_taken.max(report.h);
    }
}

/// How a run that did not reach its end stopped.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolveError {
    /// A step setting is out of range.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The integrator could not step: a step-size underflow, a failed inner solve, or a system
    /// that lacks what the method needs.
    #[error(transparent)]
    Step(#[from] StepError),
    /// [`StepControl::max_steps`] steps were taken (or would be needed) before the end.
    #[error("step budget exhausted at t = {t:.6} s: max_steps = {budget} ({steps} steps taken or needed)")]
    BudgetExhausted {
        /// Where the run stopped, s.
        t: f64,
        /// Steps taken, or (for fixed steps, refused before starting) steps the run needs.
        steps: u64,
        /// The budget, [`StepControl::max_steps`].
        budget: u64,
    },
    /// A component of the state became NaN or infinite.
    #[error("the state became non-finite at t = {t:.6} s")]
    NonFinite {
        /// The time of the non-finite state, s.
        t: f64,
    },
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
    fn dense_jacobian(&mut self, t: f64, y: &[f64], jac: &mut [f64]) -> bool {
        self.inner.dense_jacobian(t, y, jac)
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
    fn constraints(&mut self) -> Option<&mut dyn DistanceConstraints> {
        self.inner.second_order().and_then(|s| s.constraints())
    }
}

/// What the loop calls after each accepted step: the integrator (for its dense output), t and y.
type StepObserver<'a> = dyn FnMut(&dyn Integrator, f64, &[f64]) -> ControlFlow<()> + 'a;

/// The stepping driver of any [`Ode`].
pub struct Solver {
    integrator: Box<dyn Integrator>,
    control: StepControl,
    ws: Workspace,
    f0: Vec<f64>,
    counters: Counters,
}

impl Solver {
    /// A solver stepping with `integrator` under `control` (checked here, once).
    pub fn new(integrator: Box<dyn Integrator>, control: StepControl) -> Result<Solver, ControlError> {
        control.validate()?;
        Ok(Solver {
            integrator,
            control,
            ws: Workspace::new(),
            f0: Vec::new(),
            counters: Counters::default(),
        })
    }

    /// The step settings.
    pub fn control(&self) -> &StepControl {
        &self.control
    }

    /// Changes the step settings (checked; on error nothing changes) and restarts the integrator.
    pub fn set_control(&mut self, control: StepControl) -> Result<(), ControlError> {
        control.validate()?;
        self.control = control;
        self.integrator.restart();
        Ok(())
    }

    /// Bytes of the integrator's workspace and the solver's buffers (capacity).
    pub fn heap_bytes(&self) -> usize {
        self.ws.heap_bytes() + self.f0.capacity() * std::mem::size_of::<f64>()
    }

    /// The integrator.
    pub fn integrator(&self) -> &dyn Integrator {
        self.integrator.as_ref()
    }

    /// Replaces the integrator (the step settings stay).
    pub fn set_integrator(&mut self, integrator: Box<dyn Integrator>) {
        self.integrator = integrator;
    }

    /// Forgets the integrator's history (after an edit of the system or a jump of the state).
    pub fn restart(&mut self) {
        self.integrator.restart();
    }

    /// The work done so far.
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Zeroes the counters.
    pub fn reset_counters(&mut self) {
        self.counters = Counters::default();
    }

    /// One call of the integrator from `(t, y)` with the caller's `f0 = f(t, y)`, offering `h`:
    /// no counting, no bookkeeping. For drivers of their own step structure (the particle world
    /// re-integrates one step from the same start while it searches a time of contact).
    pub fn attempt(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &mut [f64],
        f0: &[f64],
        h: f64,
    ) -> Result<StepReport, StepError> {
        self.integrator.step(sys, y, Start { t, f0, h, control: &self.control }, &mut self.ws)
    }

    /// Integrates `sys` from `(t, y)` to `t_end`; `t` and `y` end where the run got to.
    pub fn integrate(
        &mut self,
        sys: &mut dyn Ode,
        t: &mut f64,
        y: &mut [f64],
        t_end: f64,
    ) -> Result<(), SolveError> {
        self.integrate_observed(sys, t, y, t_end, |_, _| ControlFlow::Continue(()))
    }

    /// [`Solver::integrate`], calling `observe(t, y)` after every accepted step; an observer
    /// that returns `Break` ends the run there (`Ok`).
    pub fn integrate_observed(
        &mut self,
        sys: &mut dyn Ode,
        t: &mut f64,
        y: &mut [f64],
        t_end: f64,
        mut observe: impl FnMut(f64, &[f64]) -> ControlFlow<()>,
    ) -> Result<(), SolveError> {
        let mut sys = Counting { inner: sys, count: 0 };
        let result = self.run(&mut sys, t, y, t_end, &mut |_, tn, yn| observe(tn, yn));
        self.counters.evaluations += sys.count;
        result
    }

    /// Integrates from `(t, y)` through the increasing `times` (each ≥ `t`), calling
    /// `out(k, times[k], y(times[k]))` for each: from the method's dense output where it has one
    /// (the steps are then those the method chooses), else by landing on each time.
    pub fn solve_at(
        &mut self,
        sys: &mut dyn Ode,
        t: &mut f64,
        y: &mut [f64],
        times: &[f64],
        mut out: impl FnMut(usize, f64, &[f64]),
    ) -> Result<(), SolveError> {
        let Some(&t_end) = times.last() else { return Ok(()) };
        let mut next = 0;
        while next < times.len() && times[next] <= *t {
            out(next, times[next], y);
            next += 1;
        }
        let caps = self.integrator.capabilities();
        if caps.dense_output && caps.adaptive && self.control.error_control {
            self.integrator.set_dense_output(true);
            let mut buf = vec![0.0; y.len()];
            let mut sys = Counting { inner: sys, count: 0 };
            let result = self.run(&mut sys, t, y, t_end, &mut |integrator, tn, yn| {
                while next < times.len() && times[next] <= tn {
                    let tk = times[next];
                    if tk == tn || !integrator.dense_output(tk, &mut buf) {
                        out(next, tk, yn);
                    } else {
                        out(next, tk, &buf);
                    }
                    next += 1;
                }
                ControlFlow::Continue(())
            });
            self.counters.evaluations += sys.count;
            self.integrator.set_dense_output(false);
            result?;
            // The run ends within round-off of the last time.
            for (k, &tk) in times.iter().enumerate().skip(next) {
                out(k, tk, y);
            }
            return Ok(());
        }
        for (k, &tk) in times.iter().enumerate().skip(next) {
            self.integrate(sys, t, y, tk)?;
            out(k, tk, y);
        }
        Ok(())
    }

    /// The loop.
    fn run(
        &mut self,
        sys: &mut dyn Ode,
        t: &mut f64,
        y: &mut [f64],
        t_end: f64,
        observe: &mut StepObserver<'_>,
    ) -> Result<(), SolveError> {
        if !t_end.is_finite() {
            let problem = format!("must be a finite time in seconds, got {t_end}");
            return Err(ControlError { field: "t_end", problem }.into());
        }
        let dim = y.len();
        self.f0.resize(dim, 0.0);
        let adaptive = self.integrator.capabilities().adaptive && self.control.error_control;
        let t0 = *t;
        let span = t_end - t0;
        let budget = self.control.max_steps;
        let (fixed_n, fixed_h) = if adaptive {
            (0, 0.0)
        } else {
            let n = (span / self.control.max_step - 1e-9).ceil().max(1.0);
            if n > budget as f64 {
                return Err(SolveError::BudgetExhausted { t: t0, steps: n as u64, budget });
            }
            (n as u64, span / n)
        };
        if span <= 0.0 {
            return Ok(());
        }
        let mut taken = 0u64;
        let mut need_f0 = true;
        loop {
            let h = if adaptive {
                let left = t_end - *t;
                if left <= span.abs() * 1e-13 {
                    return Ok(());
                }
                if taken == budget {
                    return Err(SolveError::BudgetExhausted { t: *t, steps: taken, budget });
                }
                self.control.max_step.min(left)
            } else {
                if taken == fixed_n {
                    return Ok(());
                }
                fixed_h
            };
            if need_f0 {
                sys.rhs(*t, y, &mut self.f0);
            }
            let at = Start { t: *t, f0: &self.f0, h, control: &self.control };
            let report = self.integrator.step(sys, y, at, &mut self.ws)?;
            taken += 1;
            *t = if !adaptive && taken == fixed_n { t_end } else { *t + report.h };
            self.counters.book(&report);
            self.counters.stiffness = self.counters.stiffness_monitor.book(*t, self.integrator.stiffness());
            if !y.iter().all(|v| v.is_finite()) {
                return Err(SolveError::NonFinite { t: *t });
            }
            if observe(self.integrator.as_ref(), *t, y).is_break() {
                return Ok(());
            }
            need_f0 = match self.integrator.fsal() {
                Some(f) => {
                    self.f0.copy_from_slice(f);
                    false
                }
                None => true,
            };
        }
    }
}

/// Integrates a copy of `y0` from `t0` to `t1` with a new solver of `integrator` under `control`:
/// the final state and the work it took.
pub fn solve(
    sys: &mut dyn Ode,
    integrator: Box<dyn Integrator>,
    control: StepControl,
    t0: f64,
    y0: &[f64],
    t1: f64,
) -> Result<(Vec<f64>, Counters), SolveError> {
    let mut solver = Solver::new(integrator, control)?;
    let (mut t, mut y) = (t0, y0.to_vec());
    solver.integrate(sys, &mut t, &mut y, t1)?;
    Ok((y, *solver.counters()))
}
