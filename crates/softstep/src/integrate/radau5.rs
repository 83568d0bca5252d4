//! RADAU5: the 3-stage Radau IIA collocation method of order 5 for stiff systems, after Hairer &
//! Wanner's code RADAU5 ("Solving Ordinary Differential Equations II", 2nd ed., 1996, §IV.8, and
//! their Fortran `radau5.f`).
//!
//! - Collocation at `c = ((4 − √6)/10, (4 + √6)/10, 1)`: order 5 (stage order 3), A-stable and
//!   L-stable (its stability function is the (2,3) Padé approximant of e^z, R(∞) = 0), so the step
//!   follows the solution, not the stiffness.
//! - The stage equations `Zᵢ = h Σⱼ aᵢⱼ f(t + cⱼh, y + Zⱼ)` are solved by simplified Newton with
//!   the Jacobian `J` frozen at the step's start. Transforming by `T⁻¹ A⁻¹ T = diag(γ, α ± iβ)`
//!   splits each iteration into one real system `(γ/h − J) x = b` and one complex
//!   `((α − iβ)/h − J) w = c` (dimension n each, instead of 3n). The iteration stops when its
//!   contraction `Θ` predicts an error below `κ = max(10 ε/rtol', min(0.03, √rtol'))`; it is
//!   abandoned (step halved, or shrunk by the predicted rate) when it diverges or would not
//!   converge within the iteration limit (7, or [`crate::ode::StepControl::newton_iterations`]).
//! - Error estimate (Hairer & Wanner, eq. IV.8.19–20): `err = (γ/h − J)⁻¹ (f₀ + (e·Z)/h)` with
//!   `e = (−13 − 7√6, −13 + 7√6, −1)/3`, an embedded formula of order 3; on the first step and
//!   after a rejection, one more evaluation filters it through `(γ/h − J)⁻¹` again (the "stiffly
//!   accurate" estimate that stays bounded as `hJ → ∞`).
//! - Step size: `h_new = h / clamp(err^¼ / fac, 1/8, 5)` with `fac = min(0.9, 0.9 (1 + 2 nit) /
//!   (newt + 2 nit))` (fewer steps when Newton worked hard), and Gustafsson's predictive controller
//!   (`h_new = h / max(quot, (h_acc/h) (err²/err_acc)^¼ / 0.9)`); no growth after a rejection.
//! - Tolerances as RADAU5 reads them: `rtol' = 0.1 rtol^(2/3)`, `atol' = rtol' · atol/rtol`, with
//!   the scale `atol' + rtol' |y₀|` of the step's start.
//! - Work saved: the Jacobian is re-evaluated only when Newton needed more than two iterations
//!   and converged slowly (`Θ > 0.001`, RADAU5's THET), or after a rejection with a stale one; the
//!   two matrices are refactorised only when h or J changes, and h is kept (no factorisation at
//!   all) when an accepted step proposes less than 1.2 h and the Jacobian is kept. That is SciPy's
//!   rule; RADAU5's default keeps h only for proposals in [h, 1.2 h], and refactorised 1.5–3× as
//!   often here on the stiff test problems (`scripts/bench-stiff.py`).
//! - Dense output: the collocation polynomial through `y₀, y₀ + Z₁, y₀ + Z₂, y₀ + Z₃`
//!   (RADAU5's `CONTR5`), order 3 uniformly; it also gives the next step's starting guess.
//! - The linear algebra (`radau5/dense.rs`, `radau5/sparse.rs`), chosen at the first Jacobian:
//!   - a second-order system whose forces are pairwise between points
//!     ([`crate::ode::ForceJacobian::pair_blocks`]: the particle world's springs) eliminates the
//!     position block, `(σ² I − σ D − K) V = σ bᵥ + K bₓ`, `X = (bₓ + V)/σ` with
//!     `K = M⁻¹ ∂F/∂x`, `D = M⁻¹ ∂F/∂v` and σ the real or complex shift, and factorises these
//!     velocity-sized systems with faer's simplicial sparse LU (the pattern and its fill-reducing
//!     order kept while the springs stay the same) — any size (cloth-64's 24,576 components);
//!   - any other system gets a dense Jacobian — its own ([`Ode::dense_jacobian`]); else, for a
//!     second-order system with force Jacobians ([`crate::ode::ForceJacobian`]), assembled from
//!     their exact products, `J = [[0, I], [M⁻¹ ∂F/∂x, M⁻¹ ∂F/∂v]]`; else forward differences
//!     (dim extra evaluations, counted with the others) — and `nalgebra`'s dense
//!     partial-pivoting LU, so the state may have at most [`DENSE_LIMIT`] components: larger
//!     systems end with [`StepError::TooLarge`].
//!
//!   A factorisation allocates; the Newton iterations and solves allocate nothing.
//! - Cost per step: 3 evaluations per Newton iteration, plus the driver's `f0`; per Jacobian, one
//!   evaluation per component when differenced; per factorisation `≈ (2/3) n³ + 4 · (2/3) n³`
//!   flops (real and complex LU) when dense, the LU's fill when sparse.
//! - Counts: Newton iterations in [`StepReport::solver_iterations`], Jacobians and
//!   factorisations (the real and the complex matrix each count one) in
//!   [`StepReport::jacobians`], [`StepReport::factorizations`]. A Newton failure at the smallest
//!   step ends with [`StepError::NewtonFailed`].
//!
//! Without error control ([`crate::ode::StepControl::error_control`] off) it takes the step
//! offered and iterates Newton to round-off (scale 1e-13, up to 30 iterations), for convergence
//! studies of the formula; a Newton failure there ends with [`StepError::NewtonFailed`].

// Numerical loops index several arrays of one length in step.
#![allow(clippy::needless_range_loop)]

mod dense;
mod sparse;

use super::{Integrator, Method, Ode, Start, StepError, StepReport, StepResult, Workspace};
use crate::ode::control::{first_trial, initial_step, pow, StepControl};
use crate::ode::MinStepPolicy;

/// Largest state dimension radau5 factorises densely (systems without pair blocks): a
/// real and a complex LU of this size cost about 7 · 10⁸ flops (~0.4 s natively), and a world that
/// lands refactorises often (jello-5, 750 components, took 127 s for 1 s of simulation).
pub const DENSE_LIMIT: usize = 600;

const SQ6: f64 = 2.449489742783178;
const C1: f64 = (4.0 - SQ6) / 10.0;
const C2: f64 = (4.0 + SQ6) / 10.0;
const C1M1: f64 = C1 - 1.0;
const C2M1: f64 = C2 - 1.0;
const C1MC2: f64 = C1 - C2;
/// The error estimator's weights e (Hairer & Wanner's DD1, DD2, DD3).
const E: [f64; 3] = [(-13.0 - 7.0 * SQ6) / 3.0, (-13.0 + 7.0 * SQ6) / 3.0, -1.0 / 3.0];
/// The real eigenvalue γ of A⁻¹: `3 + 3^(2/3) − 3^(1/3)`.
const GAMMA: f64 = 3.637834252744496;
/// The complex pair α ± iβ of A⁻¹: α = `3 + (3^(1/3) − 3^(2/3))/2`, β = `(3^(5/6) + 3^(7/6))/2`.
const ALPHA: f64 = 2.6810828736277523;
const BETA: f64 = 3.050430199247411;
/// `T` with `T⁻¹ A⁻¹ T = [[γ, 0, 0], [0, α, −β], [0, β, α]]` (the complex system is solved for
/// `W₂ + i W₃` with the eigenvalue α − iβ), and its inverse.
const T: [[f64; 3]; 3] = [
    [0.09443876248897524, -0.1412552950209542, 0.03002919410514742],
    [0.2502131229653333, 0.20412935229379994, -0.3829421127572619],
    [1.0, 1.0, 0.0],
];
const TI: [[f64; 3]; 3] = [
    [4.178718591551904, 0.32768282076106237, 0.5233764454994495],
    [-4.178718591551904, -0.32768282076106237, 0.47662355450055044],
    [0.5028726349457868, -2.571926949855605, 0.5960392048282249],
];
/// Newton's contraction below which the Jacobian is kept for the next step (RADAU5's THET).
const THETA_KEEP: f64 = 0.001;
/// The band of `h_new / h` inside which h is kept and nothing is refactorised (RADAU5's QUOT1,
/// QUOT2, here with SciPy's lower end: any accepted proposal below 1.2 h).
const KEEP_H: (f64, f64) = (0.0, 1.2);
/// Rounding unit (RADAU5's UROUND).
const UROUND: f64 = 1e-16;
/// Safety factor, and the bounds of h / h_new (RADAU5's SAFE, FACR, FACL).
const SAFE: f64 = 0.9;
const FAC_R: f64 = 1.0 / 8.0;
const FAC_L: f64 = 5.0;
/// Newton iterations per step by default (RADAU5's NIT).
const NEWTON_DEFAULT: u32 = 7;
/// Newton iterations per step without error control (converging to round-off takes more).
const NEWTON_FIXED_STEP: u32 = 30;

/// The Radau IIA (order 5) integrator: its Jacobian, factorisations, controller history and
/// collocation polynomial persist between steps.
#[derive(Debug)]
pub struct Radau5 {
    /// The Jacobian and its factorisations, dense or sparse (chosen at the first Jacobian).
    linear: Linear,
    /// The Jacobian holds a value (of this or an earlier step's start).
    have_jac: bool,
    /// The Jacobian was evaluated at the current step's start (RADAU5's CALJAC).
    jac_current: bool,
    /// The last step asked for a new Jacobian at the next start (Θ was large).
    want_jac: bool,
    /// The h the factorisations are for (0: none).
    lu_h: f64,
    /// The collocation polynomial of the last accepted step (4 × dim), its end and length.
    cont: Vec<f64>,
    t_sol: f64,
    h_sol: f64,
    /// `cont` may seed the next Newton iteration.
    have_poly: bool,
    next_h: Option<f64>,
    /// Newton's convergence history (RADAU5's FACCON, THETA).
    faccon: f64,
    theta: f64,
    /// No step accepted since the (re)start (RADAU5's FIRST).
    first: bool,
    /// The last trial was rejected (RADAU5's REJECT).
    rejected_last: bool,
    /// Gustafsson's memory: accepted steps, the last accepted h and its error.
    accepted: u64,
    h_acc: f64,
    err_acc: f64,
    dense: bool,
}

impl Default for Radau5 {
    fn default() -> Self {
        Radau5 {
            linear: Linear::Unknown,
            have_jac: false,
            jac_current: false,
            want_jac: true,
            lu_h: 0.0,
            cont: Vec::new(),
            t_sol: 0.0,
            h_sol: 0.0,
            have_poly: false,
            next_h: None,
            faccon: 1.0,
            theta: THETA_KEEP,
            first: true,
            rejected_last: false,
            accepted: 0,
            h_acc: 0.0,
            err_acc: 1e-2,
            dense: false,
        }
    }
}

/// RADAU5's reading of the tolerances: `rtol' = 0.1 rtol^(2/3)`, `atol' = rtol' atol / rtol`.
fn radau_tolerances(control: &StepControl) -> (f64, f64) {
    let rtol = 0.1 * pow(control.rtol, 2.0 / 3.0);
    (rtol, rtol * control.atol / control.rtol)
}

/// RMS of `v / scal` over `v`'s length.
fn scaled_rms(v: &[f64], scal: &[f64]) -> f64 {
    let s: f64 = v.iter().zip(scal).map(|(a, s)| (a / s) * (a / s)).sum();
    (s / v.len().max(1) as f64).sqrt()
}

/// Where the Jacobian and the factorisations live.
#[derive(Debug, Default)]
enum Linear {
    /// No Jacobian evaluated yet: the first one chooses.
    #[default]
    Unknown,
    /// The whole state's dense matrices (generic systems).
    Dense(Box<dense::DenseLu>),
    /// The velocity-sized sparse systems of a second-order system of pairwise forces.
    Sparse(Box<sparse::SecondOrderLu>),
}

/// Newton's outcome: converged after `newt` iterations, or abandoned, with the factor to shrink h.
enum Newton {
    Converged(u32),
    Failed(f64),
}

impl Radau5 {
    /// Evaluates the Jacobian at `(t, y)` (`f0 = f(t, y)`): the sparse second-order form when
    /// the system offers pair blocks ([`crate::ode::ForceJacobian::pair_blocks`]), else the
    /// dense one (at most [`DENSE_LIMIT`] components).
    fn evaluate_jacobian(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &[f64],
        f0: &[f64],
        ws: &mut [&mut [f64]; 2],
    ) -> Result<(), StepError> {
        let n = y.len();
        self.have_jac = true;
        self.jac_current = true;
        // A new Jacobian needs new factorisations.
        self.lu_h = 0.0;
        if !matches!(self.linear, Linear::Dense(_)) {
            if let Some(jf) = sys.second_order().and_then(|so| so.jacobian()) {
                if !matches!(self.linear, Linear::Sparse(_)) {
                    self.linear = Linear::Sparse(Box::default());
                }
                let Linear::Sparse(lu) = &mut self.linear else { unreachable!("set above") };
                if lu.evaluate(jf, t, y) {
                    return Ok(());
                }
            }
            if n > DENSE_LIMIT {
                self.have_jac = false;
                return Err(StepError::TooLarge {
                    method: Method::Radau5.name(),
                    dim: n,
                    limit: DENSE_LIMIT,
                    particles: DENSE_LIMIT / 6,
                });
            }
            self.linear = Linear::Dense(Box::new(dense::DenseLu::new(n)));
        }
        let Linear::Dense(lu) = &mut self.linear else { unreachable!("dense here") };
        lu.evaluate(sys, t, y, f0, ws);
        Ok(())
    }

    /// Factorises `γ/h − J` and `(α − iβ)/h − J` for the Jacobian held. False when either is
    /// singular.
    fn factorise(&mut self, h: f64) -> bool {
        let ok = match &mut self.linear {
            Linear::Dense(lu) => lu.factorise(GAMMA, ALPHA, BETA, h),
            Linear::Sparse(lu) => lu.factorise(GAMMA, ALPHA, BETA, h),
            Linear::Unknown => unreachable!("a Jacobian before a factorisation"),
        };
        self.lu_h = if ok { h } else { 0.0 };
        ok
    }

    /// Solves `(γ/h − J) x = b` in place.
    fn solve_real(&mut self, b: &mut [f64]) {
        match &mut self.linear {
            Linear::Dense(lu) => lu.solve_real(b),
            Linear::Sparse(lu) => lu.solve_real(b),
            Linear::Unknown => unreachable!("factorised before solving"),
        }
    }

    /// Solves `((α − iβ)/h − J) w = b` in place, `b = re + i·im`.
    fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        match &mut self.linear {
            Linear::Dense(lu) => lu.solve_complex(re, im),
            Linear::Sparse(lu) => lu.solve_complex(re, im),
            Linear::Unknown => unreachable!("factorised before solving"),
        }
    }

    /// One step's simplified Newton iteration from the starting guess in `z` (with `w = T⁻¹ z`).
    #[allow(clippy::too_many_arguments)]
    fn newton(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &[f64],
        h: f64,
        nit: u32,
        fnewt: f64,
        scal: &[f64],
        z: &mut [&mut [f64]; 3],
        w: &mut [&mut [f64]; 3],
        ytmp: &mut [f64],
        iterations: &mut u32,
    ) -> Newton {
        let n = y.len();
        self.faccon = pow(self.faccon.max(UROUND), 0.8);
        self.theta = THETA_KEEP;
        let (g, ar, ai) = (GAMMA / h, ALPHA / h, BETA / h);
        let mut dyno_old = 0.0;
        let mut thq_old = 0.0;
        let mut newt = 0;
        loop {
            if newt >= nit {
                return Newton::Failed(0.5);
            }
            // The stage values f(t + cᵢh, y + Zᵢ), into z (Z itself is T w).
            for (k, c) in [C1, C2, 1.0].into_iter().enumerate() {
                for i in 0..n {
                    ytmp[i] = y[i] + z[k][i];
                }
                sys.rhs(t + c * h, ytmp, z[k]);
            }
            *iterations += 1;
            if !z.iter().all(|zk| zk.iter().all(|v| v.is_finite())) {
                return Newton::Failed(0.5);
            }
            // Right-hand sides T⁻¹ F − Λ w, then the real and the complex solve.
            for i in 0..n {
                let (a1, a2, a3) = (z[0][i], z[1][i], z[2][i]);
                z[0][i] = TI[0][0] * a1 + TI[0][1] * a2 + TI[0][2] * a3 - g * w[0][i];
                let re = TI[1][0] * a1 + TI[1][1] * a2 + TI[1][2] * a3;
                let im = TI[2][0] * a1 + TI[2][1] * a2 + TI[2][2] * a3;
                // (α − iβ)/h · (w₂ + i w₃)
                let (wr, wi) = (w[1][i], w[2][i]);
                z[1][i] = re - (ar * wr + ai * wi);
                z[2][i] = im - (ar * wi - ai * wr);
            }
            self.solve_real(z[0]);
            let [_, z2, z3] = &mut *z;
            self.solve_complex(z2, z3);
            newt += 1;
            let mut s = 0.0;
            for k in 0..3 {
                for i in 0..n {
                    let r = z[k][i] / scal[i];
                    s += r * r;
                }
            }
            let dyno = (s / (3 * n).max(1) as f64).sqrt();
            if !dyno.is_finite() {
                return Newton::Failed(0.5);
            }
            if newt > 1 && newt < nit {
                let thq = dyno / dyno_old;
                self.theta = if newt == 2 { thq } else { (thq * thq_old).sqrt() };
                thq_old = thq;
                if self.theta < 0.99 {
                    self.faccon = self.theta / (1.0 - self.theta);
                    let left = (nit - 1 - newt) as f64;
                    let dyth = self.faccon * dyno * pow(self.theta, left) / fnewt;
                    if dyth >= 1.0 {
                        // It would not converge in the iterations left: shrink h by the rate.
                        let qnewt = dyth.clamp(1e-4, 20.0);
                        return Newton::Failed(0.8 * pow(qnewt, -1.0 / (4.0 + left)));
                    }
                } else {
                    return Newton::Failed(0.5);
                }
            }
            dyno_old = dyno.max(UROUND);
            for i in 0..n {
                w[0][i] += z[0][i];
                w[1][i] += z[1][i];
                w[2][i] += z[2][i];
                let (f1, f2, f3) = (w[0][i], w[1][i], w[2][i]);
                z[0][i] = T[0][0] * f1 + T[0][1] * f2 + T[0][2] * f3;
                z[1][i] = T[1][0] * f1 + T[1][1] * f2 + T[1][2] * f3;
                z[2][i] = T[2][0] * f1 + T[2][1] * f2;
            }
            if self.faccon * dyno <= fnewt {
                return Newton::Converged(newt);
            }
        }
    }

    /// The collocation polynomial's value at `t` (inside the last accepted step) into `out`.
    fn collocation(&self, t: f64, out: &mut [f64]) {
        let n = out.len();
        let s = (t - self.t_sol) / self.h_sol;
        for i in 0..n {
            let (c0, c1, c2, c3) =
                (self.cont[i], self.cont[n + i], self.cont[2 * n + i], self.cont[3 * n + i]);
            out[i] = c0 + s * (c1 + (s - C2M1) * (c2 + (s - C1M1) * c3));
        }
    }
}

impl Integrator for Radau5 {
    built_in!(Method::Radau5);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, f0, h, control } = at;
        let n = y.len();
        if self.cont.len() != 4 * n {
            *self = Radau5 { dense: self.dense, ..Radau5::default() };
            self.cont = vec![0.0; 4 * n];
        }
        // Without error control the formula itself is under study: Newton iterates to round-off.
        let (rtol, atol) = if control.error_control { radau_tolerances(control) } else { (1e-13, 1e-13) };
        let fnewt = (10.0 * UROUND / rtol).max(0.03f64.min(rtol.sqrt()));
        let nit = match control.newton_iterations {
            0 if control.error_control => NEWTON_DEFAULT,
            0 => NEWTON_FIXED_STEP,
            k => k,
        };
        let [z1, z2, z3, w1, w2, w3, scal, ytmp, ftmp] = ws.buffers::<9>(n);
        for i in 0..n {
            scal[i] = atol + rtol * y[i].abs();
        }
        let radau_tol = StepControl { rtol, atol, ..*control };
        let mut h_try = first_trial(control, self.next_h, h, |h| {
            initial_step(sys, t, y, f0, 3, h, &radau_tol, ytmp, ftmp)
        });
        let mut report = StepReport::fixed(h_try);
        self.jac_current = false;
        if self.want_jac || !self.have_jac {
            self.evaluate_jacobian(sys, t, y, f0, &mut [ytmp, ftmp])?;
            report.jacobians += 1;
            self.want_jac = false;
        }
        let mut singular = 0;
        loop {
            if self.lu_h != h_try {
                report.factorizations += 2;
                if !self.factorise(h_try) {
                    singular += 1;
                    if singular >= 5 || 0.5 * h_try < control.min_step {
                        return Err(StepError::NewtonFailed { t, h: h_try });
                    }
                    h_try *= 0.5;
                    report.rejected += 1;
                    continue;
                }
            }
            // Starting guess: zero after a (re)start, else the last collocation polynomial
            // extended over the new step.
            let mut z = [&mut *z1, &mut *z2, &mut *z3];
            let mut w = [&mut *w1, &mut *w2, &mut *w3];
            if self.first || !self.have_poly {
                for k in 0..3 {
                    z[k].fill(0.0);
                    w[k].fill(0.0);
                }
            } else {
                let c3q = h_try / self.h_sol;
                let (c1q, c2q) = (C1 * c3q, C2 * c3q);
                for i in 0..n {
                    let (ak1, ak2, ak3) = (self.cont[n + i], self.cont[2 * n + i], self.cont[3 * n + i]);
                    let ext = |q: f64| q * (ak1 + (q - C2M1) * (ak2 + (q - C1M1) * ak3));
                    let (a1, a2, a3) = (ext(c1q), ext(c2q), ext(c3q));
                    z[0][i] = a1;
                    z[1][i] = a2;
                    z[2][i] = a3;
                    w[0][i] = TI[0][0] * a1 + TI[0][1] * a2 + TI[0][2] * a3;
                    w[1][i] = TI[1][0] * a1 + TI[1][1] * a2 + TI[1][2] * a3;
                    w[2][i] = TI[2][0] * a1 + TI[2][1] * a2 + TI[2][2] * a3;
                }
            }
            let newt = match self.newton(
                sys,
                t,
                y,
                h_try,
                nit,
                fnewt,
                scal,
                &mut z,
                &mut w,
                ytmp,
                &mut report.solver_iterations,
            ) {
                Newton::Converged(newt) => newt,
                Newton::Failed(factor) => {
                    let h_new = h_try * factor;
                    if h_new < control.min_step || !control.error_control {
                        return Err(StepError::NewtonFailed { t, h: h_try });
                    }
                    h_try = h_new;
                    report.rejected += 1;
                    self.rejected_last = true;
                    if !self.jac_current {
                        self.evaluate_jacobian(sys, t, y, f0, &mut [ytmp, ftmp])?;
                        report.jacobians += 1;
                    }
                    continue;
                }
            };
            // Error estimate: (γ/h − J)⁻¹ (f₀ + (e·Z)/h), filtered once more on the first step
            // and after a rejection.
            let (e1, e2, e3) = (E[0] / h_try, E[1] / h_try, E[2] / h_try);
            for i in 0..n {
                w2[i] = e1 * z1[i] + e2 * z2[i] + e3 * z3[i];
                w1[i] = w2[i] + f0[i];
            }
            self.solve_real(w1);
            let mut err = scaled_rms(w1, scal).max(1e-10);
            if err >= 1.0 && (self.first || self.rejected_last) {
                for i in 0..n {
                    ytmp[i] = y[i] + w1[i];
                }
                sys.rhs(t, ytmp, ftmp);
                for i in 0..n {
                    w1[i] = ftmp[i] + w2[i];
                }
                self.solve_real(w1);
                err = scaled_rms(w1, scal).max(1e-10);
            }
            let fac = SAFE.min(SAFE * (1 + 2 * nit) as f64 / (newt + 2 * nit) as f64);
            let mut quot = (pow(err, 0.25) / fac).clamp(FAC_R, FAC_L);
            let mut h_new = h_try / quot;
            let at_floor = h_try <= control.min_step;
            if err < 1.0
                || !control.error_control
                || (at_floor && control.at_min_step == MinStepPolicy::Accept)
            {
                self.accepted += 1;
                if self.accepted > 1 {
                    // Gustafsson's predictive controller.
                    let gus = ((self.h_acc / h_try) * pow(err * err / self.err_acc, 0.25) / SAFE)
                        .clamp(FAC_R, FAC_L);
                    quot = quot.max(gus);
                    h_new = h_try / quot;
                }
                self.h_acc = h_try;
                self.err_acc = err.max(1e-2);
                for i in 0..n {
                    let (a1, a2, a3) = (z1[i], z2[i], z3[i]);
                    y[i] += a3;
                    let c1 = (a2 - a3) / C2M1;
                    let ak = (a1 - a2) / C1MC2;
                    let acont3 = (ak - a1 / C1) / C2;
                    let c2 = (ak - c1) / C1M1;
                    self.cont[i] = y[i];
                    self.cont[n + i] = c1;
                    self.cont[2 * n + i] = c2;
                    self.cont[3 * n + i] = c2 - acont3;
                }
                self.t_sol = t + h_try;
                self.h_sol = h_try;
                self.have_poly = true;
                self.first = false;
                if self.rejected_last {
                    h_new = h_new.min(h_try);
                }
                self.rejected_last = false;
                let qt = h_new / h_try;
                self.want_jac = newt > 2 && self.theta > THETA_KEEP;
                let keep = !self.want_jac && qt >= KEEP_H.0 && qt <= KEEP_H.1;
                let next = if keep { h_try } else { h_new.max(control.min_step) };
                self.next_h = Some(next);
                report.h = h_try;
                report.next_h = next;
                return Ok(report);
            }
            if at_floor {
                return Err(StepError::StepSizeUnderflow { t, h: h_try, error: err });
            }
            self.rejected_last = true;
            report.rejected += 1;
            h_try = if self.first { 0.1 * h_try } else { h_new }.max(control.min_step);
            if !self.jac_current {
                self.evaluate_jacobian(sys, t, y, f0, &mut [ytmp, ftmp])?;
                report.jacobians += 1;
            }
        }
    }

    fn restart(&mut self) {
        // The storage stays (the sparse pattern and its column order too: the next Jacobian
        // checks the pairs); the history and the Jacobian's value go.
        let dense = self.dense;
        let (linear, cont) = (std::mem::take(&mut self.linear), std::mem::take(&mut self.cont));
        *self = Radau5 { linear, cont, dense, ..Radau5::default() };
    }

    fn dense_output(&self, t: f64, out: &mut [f64]) -> bool {
        if !self.dense || !self.have_poly || self.cont.len() != 4 * out.len() {
            return false;
        }
        self.collocation(t, out);
        true
    }

    fn set_dense_output(&mut self, on: bool) {
        self.dense = on;
    }
}
