//! Stability limits: the largest step `h` at which a fixed-step method stays bounded on a linear
//! test problem with unit rate, found by bisection — so the number is `h·|λ|` (or `h·ω`).
//!
//! A run of 5000 steps is called unstable when `|y|` grows past 1000 × its start: just beyond a
//! limit the amplification exceeds 1 by a margin proportional to the excess, which 5000 steps
//! magnify past any transient growth of a stable run (the bisection resolves limits to ≈ 0.1%).
//! Theory, from the amplification polynomials: Euler, midpoint, Heun 2 on the real axis and 0
//! on the imaginary axis; RK4 2.785 and 2√2 ≈ 2.828; symplectic Euler and Verlet h·ω < 2 on the
//! undamped oscillator; the implicit methods are stable for every h (reported as `None`).

use std::ops::ControlFlow;

use crate::integrate::Method;
use crate::ode::{Ode, Solver, StepControl};

use super::problems::{Decay, Oscillator};

/// Steps per stability run.
pub const STEPS: usize = 5000;
/// Growth of |y| that counts as unstable.
pub const GROWTH: f64 = 1e3;

/// A linear test problem with unit rate.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub enum StabilityProblem {
    /// `v' = −v` (with `x' = v`): the negative real axis, h·λ.
    RealAxis,
    /// `x'' = −x`: the imaginary axis, h·ω.
    Undamped,
    /// `x'' = −x − 2ζ x'` with damping ratio ζ: the ray `λ = −ζ ± i√(1 − ζ²)`.
    Damped(f64),
}

impl StabilityProblem {
    /// The theoretical limit of h·|λ| for `method`, where it is known in closed form or from the
    /// literature (`None`: unbounded, or not tabulated).
    pub fn theory(self, method: Method) -> Option<f64> {
        use Method::*;
        match (self, method) {
            (StabilityProblem::RealAxis, Euler | SymplecticEuler | Midpoint | Heun | Verlet) => Some(2.0),
            (StabilityProblem::RealAxis, Rk4) => Some(2.785293563405282),
            (StabilityProblem::Undamped, Euler | Midpoint | Heun) => Some(0.0),
            (StabilityProblem::Undamped, Rk4) => Some(8f64.sqrt()),
            (StabilityProblem::Undamped, SymplecticEuler | Verlet) => Some(2.0),
            _ => None,
        }
    }

    fn y0(self) -> [f64; 2] {
        match self {
            StabilityProblem::RealAxis => [0.0, 1.0],
            _ => [1.0, 0.0],
        }
    }

    fn system(self) -> Box<dyn Ode> {
        match self {
            StabilityProblem::RealAxis => Box::new(Decay { k: 1.0 }),
            StabilityProblem::Undamped => Box::new(Oscillator { omega: 1.0, zeta: 0.0 }),
            StabilityProblem::Damped(z) => Box::new(Oscillator { omega: 1.0, zeta: z }),
        }
    }
}

/// A solver of `method` at fixed steps of `h`; adaptive methods without error control, so the
/// limit is that of their formula.
fn fixed_step(method: Method, h: f64) -> Option<Solver> {
    Solver::new(method.integrator(), StepControl::fixed(h)).ok()
}

/// Whether `method` stays bounded at step `h` on `problem` over [`STEPS`] steps (adaptive
/// methods at fixed steps: the limit of their formula).
pub fn is_stable(method: Method, problem: StabilityProblem, h: f64) -> bool {
    let mut sys = problem.system();
    let Some(mut solver) = fixed_step(method, h) else { return false };
    let mut y = problem.y0();
    let n0 = (y[0] * y[0] + y[1] * y[1]).sqrt();
    let mut t = 0.0;
    let mut grew = false;
    let run = solver.integrate_observed(sys.as_mut(), &mut t, &mut y, STEPS as f64 * h, |_, y| {
        grew = (y[0] * y[0] + y[1] * y[1]).sqrt() > GROWTH * n0;
        if grew {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    });
    run.is_ok() && !grew
}

/// The largest stable h·|λ| of `method` on `problem`, by bisection to relative precision 1e-4,
/// searching below `cap`. `None` when stable at `cap` (A-stable methods).
pub fn stability_limit(method: Method, problem: StabilityProblem, cap: f64) -> Option<f64> {
    // The position-based solvers project springs as constraints: no linear test problem of
    // y' = f(t, y) speaks for them, and springs cannot make them unstable.
    if method.is_position_based() || is_stable(method, problem, cap) {
        return None;
    }
    let mut lo = 0.0;
    let mut hi = cap;
    while hi - lo > 1e-4 * hi.max(1e-3) {
        let mid = 0.5 * (lo + hi);
        if is_stable(method, problem, mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// The spectral radius of one step of `method` at `h` on `problem`: the one-step map of a
/// linear problem is a 2×2 matrix, found by stepping the two unit vectors.
pub fn amplification_radius(method: Method, problem: StabilityProblem, h: f64) -> f64 {
    let mut cols = [[0.0; 2]; 2];
    for (k, col) in cols.iter_mut().enumerate() {
        let mut sys = problem.system();
        let Some(mut solver) = fixed_step(method, h) else { return f64::INFINITY };
        let mut y = [0.0; 2];
        y[k] = 1.0;
        // One step of h.
        if solver.integrate(sys.as_mut(), &mut 0.0, &mut y, h).is_err() {
            return f64::INFINITY;
        }
        *col = y;
    }
    spectral_radius(cols)
}

/// The spectral radius of the 2×2 matrix with columns `cols[0] = (a, c)`, `cols[1] = (b, d)`.
pub fn spectral_radius(cols: [[f64; 2]; 2]) -> f64 {
    let (a, c) = (cols[0][0], cols[0][1]);
    let (b, d) = (cols[1][0], cols[1][1]);
    let tr = a + d;
    let det = a * d - b * c;
    let disc = tr * tr / 4.0 - det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        (tr / 2.0 + s).abs().max((tr / 2.0 - s).abs())
    } else {
        det.abs().sqrt()
    }
}

/// The largest h below `cap` with amplification spectral radius ≤ 1 (bisection from the first
/// unstable step found scanning up from 0), or `None` when stable throughout. One-step methods.
pub fn amplification_limit(method: Method, problem: StabilityProblem, cap: f64) -> Option<f64> {
    if method.is_position_based() {
        return None;
    }
    let stable = |h: f64| amplification_radius(method, problem, h) <= 1.0 + 1e-12;
    // Scan for the first unstable step (regions need not be intervals far out), then bisect.
    let n = 2000;
    let mut prev = 0.0;
    for i in 1..=n {
        let h = cap * i as f64 / n as f64;
        if !stable(h) {
            let (mut lo, mut hi) = (prev, h);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if stable(mid) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            return Some(lo);
        }
        prev = h;
    }
    None
}

/// One method's stability limits.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct MethodStability {
    /// The method.
    pub method: Method,
    /// Largest stable h·|λ| on the negative real axis (`None`: unbounded).
    pub real_axis: Option<f64>,
    /// Largest stable h·ω on the undamped oscillator (`None`: unbounded).
    pub undamped: Option<f64>,
    /// Largest stable h·ω on the damped oscillator with ζ = [`DAMPING_RATIO`].
    pub damped: Option<f64>,
    /// Theory for the real axis, where known.
    pub real_axis_theory: Option<f64>,
    /// Theory for the undamped oscillator, where known.
    pub undamped_theory: Option<f64>,
    /// Theory for the damped oscillator: from the eigenvalues of the one-step amplification
    /// matrix (one-step methods only).
    pub damped_theory: Option<f64>,
}

/// Damping ratio of the damped oscillator in the stability study.
pub const DAMPING_RATIO: f64 = 0.2;
/// Largest h·ω searched; beyond it a method counts as unconditionally stable.
pub const STABILITY_CAP: f64 = 100.0;

/// Stability limits of one fixed-step method.
pub fn method_stability(method: Method) -> MethodStability {
    let damped = StabilityProblem::Damped(DAMPING_RATIO);
    MethodStability {
        method,
        real_axis: stability_limit(method, StabilityProblem::RealAxis, STABILITY_CAP),
        undamped: stability_limit(method, StabilityProblem::Undamped, STABILITY_CAP),
        damped: stability_limit(method, damped, STABILITY_CAP),
        real_axis_theory: StabilityProblem::RealAxis.theory(method),
        undamped_theory: StabilityProblem::Undamped.theory(method),
        damped_theory: if method.is_multistep() {
            None
        } else {
            amplification_limit(method, damped, STABILITY_CAP)
        },
    }
}

/// One test problem's limit, as `softstep stability --json` reports it.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Limit {
    /// `real-axis`, `undamped` or `damped`.
    pub problem: &'static str,
    /// Largest stable h·|λ|; `None`: unbounded (stable up to [`STABILITY_CAP`]).
    pub measured: Option<f64>,
    /// Theory, where known.
    pub theory: Option<f64>,
}

/// A method's stability limits on the three test problems: the report of
/// `softstep stability --json` and Python's `softstep.stability`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct StabilityReport {
    /// The method.
    pub integrator: Method,
    /// Largest h·|λ| searched.
    pub cap: f64,
    /// ζ of the damped problem.
    pub damping_ratio: f64,
    /// Real axis, undamped, damped.
    pub limits: Vec<Limit>,
}

/// The stability report of `method`.
pub fn stability_report(method: Method) -> StabilityReport {
    let s = method_stability(method);
    StabilityReport {
        integrator: method,
        cap: STABILITY_CAP,
        damping_ratio: DAMPING_RATIO,
        limits: vec![
            Limit { problem: "real-axis", measured: s.real_axis, theory: s.real_axis_theory },
            Limit { problem: "undamped", measured: s.undamped, theory: s.undamped_theory },
            Limit { problem: "damped", measured: s.damped, theory: s.damped_theory },
        ],
    }
}
