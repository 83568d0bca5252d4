//! The stability predictor: which integrators will survive a scene, before running it.
//!
//! Linearised at a state, the world is `M ẍ = K δx + D δẋ` with `K = ∂F/∂x` and `D = ∂F/∂v`
//! (the spring Jacobians of [`crate::forces::jacobian`], compressed springs' transverse term
//! dropped so `−K` is positive semidefinite). Mass-weighted, `A = M^{-1/2}(−K)M^{-1/2}` has the
//! squared angular frequencies of the scene's modes as eigenvalues and `B = M^{-1/2}(−D)M^{-1/2}`
//! their damping rates. Lanczos iterations (matrix-free, full reorthogonalisation, the largest
//! Ritz value of the tridiagonal found by Sturm bisection) give the stiffest mode's ω² = λ_max(A)
//! and the largest damping rate d = λ_max(B); pinned particles are held (their rows are zero).
//! For springs whose damping is proportional to their stiffness the stiffest mode carries that
//! damping, so it is the damped oscillator `ẍ = −ω²x − 2ζω ẋ` with ζ = d / (2ω) — an assumption
//! that holds exactly for a uniform kd/ks and is conservative otherwise.
//!
//! Each method's largest stable step is then its own stability limit on that oscillator, divided
//! by ω: for one-step methods the largest h·ω at which the one-step map's spectral radius stays
//! ≤ 1 ([`super::stability::amplification_limit`]: exact, so undamped Euler is unstable at every
//! step), for the multistep Adams–Bashforth–Moulton the bisection on growth over 5000 steps
//! ([`super::stability::stability_limit`]). So the predictor knows every method's region without
//! a formula of its own. Adaptive methods are predicted at a fixed step (their formula's limit). Implicit methods are stable at
//! every step; for every method the predictor also reports how much amplitude the stiffest mode
//! keeps per second at a given step, from the one-step map's spectral radius (a damped mode
//! decays in the exact solution too: compare with `exp(−ζω)`).
//!
//! Contacts are not in the linearisation: on scenes that bounce off walls the prediction is the
//! free-flight one.

use glam::DVec3;
use serde::Serialize;

use super::stability::{
    amplification_limit, amplification_radius, spectral_radius, stability_limit, StabilityProblem,
};
use crate::forces::{jacobian, ExternalForces};
use crate::integrate::{JacobianMode, Method};
use crate::model::{Environment, Model, Spring};
use crate::ode::StepControl;
use crate::state::State;
use crate::world::{Settings, World};

/// Lanczos steps (at most; fewer for small scenes): enough for the extreme Ritz value of a
/// lattice's dense spectrum to settle to about 1%.
pub const LANCZOS_STEPS: usize = 60;
/// Largest h·ω searched for a stability limit: beyond every explicit method's region.
const LIMIT_CAP: f64 = 10.0;

/// The scene's stiffest mode, from the linearisation at one state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StiffestMode {
    /// Its angular frequency ω = √λ_max(A), rad/s.
    pub omega: f64,
    /// Its damping ratio ζ = d / (2ω) (d: the largest damping rate, 1/s).
    pub zeta: f64,
    /// Lanczos steps taken.
    pub lanczos_steps: usize,
}

/// One method's prediction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Prediction {
    /// The method.
    pub method: Method,
    /// Largest stable step, s (`None`: stable at every step — the implicit methods; 0: unstable
    /// at every step, e.g. explicit Euler on an undamped mode).
    pub largest_stable_step: Option<f64>,
    /// Fraction of the stiffest mode's amplitude one step map keeps per second at the step asked
    /// about (> 1: it grows, the run will explode).
    pub amplitude_per_second: f64,
    /// The exact solution's, `exp(−ζω)`, for comparison.
    pub exact_amplitude_per_second: f64,
}

/// The stiffest mode of `model` at `state` (and the external forces' Jacobian: drag, the mouse
/// spring). A scene with no free particle or no stiffness has ω = 0.
pub fn stiffest_mode(model: &Model, ext: &ExternalForces, state: &State) -> StiffestMode {
    let (x, v) = (state.x(), state.v());
    let w: Vec<f64> = model.inv_mass().iter().map(|&im| im.sqrt()).collect();
    // y = W (−J) W u with W = M^{-1/2} (zero for pinned particles), J = α ∂F/∂x + β ∂F/∂v.
    let product = |alpha: f64, beta: f64| {
        let w = &w;
        let mut wu = vec![DVec3::ZERO; model.len()];
        let mut ju = vec![DVec3::ZERO; model.len()];
        move |u: &[DVec3], out: &mut [DVec3]| {
            for ((o, &ui), &wi) in wu.iter_mut().zip(u).zip(w) {
                *o = wi * ui;
            }
            jacobian::apply(model, ext, x, v, &wu, alpha, beta, JacobianMode::Definite, &mut ju);
            for ((o, &ji), &wi) in out.iter_mut().zip(&ju).zip(w) {
                *o = -wi * ji;
            }
        }
    };
    let (omega2, steps) = largest_eigenvalue(model.len(), &w, product(1.0, 0.0));
    let (damping, _) = largest_eigenvalue(model.len(), &w, product(0.0, 1.0));
    let omega = omega2.max(0.0).sqrt();
    let zeta = if omega > 0.0 { damping.max(0.0) / (2.0 * omega) } else { 0.0 };
    StiffestMode { omega, zeta, lanczos_steps: steps }
}

/// Predicts every method at the step of `control` (its `max_step`, s; the position-based
/// solvers with its substeps and sweeps) for a scene whose stiffest mode is `mode`.
pub fn predict(mode: StiffestMode, control: &StepControl) -> Vec<Prediction> {
    let h = control.max_step;
    let problem = StabilityProblem::Damped(mode.zeta);
    Method::ALL
        .iter()
        .map(|&method| {
            let limit = if mode.omega <= 0.0 {
                None
            } else if method.is_multistep() {
                stability_limit(method, problem, LIMIT_CAP)
            } else {
                // A region narrower than h·ω = 1e-2 is the comparison's round-off, not a region:
                // such a mode grows at every step (undamped Euler, midpoint).
                amplification_limit(method, problem, LIMIT_CAP).map(|l| if l < 1e-2 { 0.0 } else { l })
            };
            let radius = if mode.omega <= 0.0 {
                1.0
            } else if method.is_position_based() {
                position_based_radius(method, mode, control)
            } else {
                amplification_radius(method, problem, h * mode.omega)
            };
            Prediction {
                method,
                largest_stable_step: limit.map(|l| l / mode.omega),
                amplitude_per_second: radius.powf(1.0 / h),
                exact_amplitude_per_second: (-mode.zeta * mode.omega).exp(),
            }
        })
        .collect()
}

/// The spectral radius of one step of a position-based solver on the stiffest mode: a 1 kg point
/// on one spring (ks = ω², kd = 2ζω) from a held anchor, displaced along the spring — where the
/// distance constraint is linear — stepped once from a unit displacement and from a unit velocity.
fn position_based_radius(method: Method, mode: StiffestMode, control: &StepControl) -> f64 {
    let (ks, kd) = (mode.omega * mode.omega, 2.0 * mode.zeta * mode.omega);
    let column = |x0: f64, v0: f64| {
        let scale = 1e-6;
        let env = Environment { gravity: DVec3::ZERO, drag: 0.0, world_box: None, ..Environment::default() };
        let Ok(mut model) = Model::new(env) else { return [f64::NAN; 2] };
        if model.add_particle(1.0, true).is_err() || model.add_particle(1.0, false).is_err() {
            return [f64::NAN; 2];
        }
        if model.add_spring(Spring { a: 0, b: 1, rest_length: 1.0, stiffness: ks, damping: kd }).is_err() {
            return [f64::NAN; 2];
        }
        let x = [DVec3::ZERO, DVec3::new(1.0 + scale * x0, 0.0, 0.0)];
        let v = [DVec3::ZERO, DVec3::new(scale * v0 * mode.omega, 0.0, 0.0)];
        let settings = Settings { step: *control, ..Settings::default() };
        let Ok(mut world) = World::new(model, State::new(&x, &v), method, settings) else {
            return [f64::NAN; 2];
        };
        if world.step(control.max_step).is_err() {
            return [f64::NAN; 2];
        }
        let p = world.state();
        [(p.x()[1].x - 1.0) / scale, p.v()[1].x / (scale * mode.omega)]
    };
    let (c0, c1) = (column(1.0, 0.0), column(0.0, 1.0));
    spectral_radius([c0, c1])
}

/// λ_max of the symmetric operator `apply` on the free particles (`w` ≠ 0) by Lanczos with full
/// reorthogonalisation; returns it with the steps taken.
fn largest_eigenvalue(n: usize, w: &[f64], mut apply: impl FnMut(&[DVec3], &mut [DVec3])) -> (f64, usize) {
    let dot = |a: &[DVec3], b: &[DVec3]| a.iter().zip(b).map(|(p, q)| p.dot(*q)).sum::<f64>();
    // A fixed, deterministic start with a component along every free degree of freedom.
    let mut q: Vec<DVec3> = (0..n)
        .map(|i| {
            let s = if w[i] > 0.0 { 1.0 } else { 0.0 };
            let k = i as f64;
            s * DVec3::new(
                1.0 + 0.37 * (k * 0.7).sin(),
                1.0 + 0.41 * (k * 1.3).cos(),
                1.0 + 0.29 * (k * 2.1).sin(),
            )
        })
        .collect();
    let norm = dot(&q, &q).sqrt();
    if norm == 0.0 {
        return (0.0, 0);
    }
    q.iter_mut().for_each(|p| *p /= norm);
    let m = LANCZOS_STEPS.min(3 * n);
    let mut basis: Vec<Vec<DVec3>> = Vec::with_capacity(m);
    let (mut alpha, mut beta) = (Vec::with_capacity(m), Vec::with_capacity(m));
    let mut r = vec![DVec3::ZERO; n];
    let mut previous = f64::NAN;
    for k in 0..m {
        apply(&q, &mut r);
        let a = dot(&q, &r);
        basis.push(q.clone());
        alpha.push(a);
        // Full reorthogonalisation against the whole basis keeps the Ritz values honest.
        for b in &basis {
            let c = dot(b, &r);
            r.iter_mut().zip(b).for_each(|(ri, bi)| *ri -= c * *bi);
        }
        let top = tridiagonal_max(&alpha, &beta);
        let b = dot(&r, &r).sqrt();
        let settled = (top - previous).abs() <= 1e-6 * top.abs();
        if b <= 1e-12 * top.abs().max(1e-300) || settled {
            return (top, k + 1);
        }
        previous = top;
        beta.push(b);
        q.iter_mut().zip(&r).for_each(|(qi, ri)| *qi = *ri / b);
    }
    (tridiagonal_max(&alpha, &beta), m)
}

/// The largest eigenvalue of the symmetric tridiagonal matrix with diagonal `a` and off-diagonal
/// `b` (`b.len() ≥ a.len() − 1`), by bisection on the Sturm count.
fn tridiagonal_max(a: &[f64], b: &[f64]) -> f64 {
    let k = a.len();
    // Gershgorin bounds.
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..k {
        let r = if i > 0 { b[i - 1].abs() } else { 0.0 } + if i + 1 < k { b[i].abs() } else { 0.0 };
        lo = lo.min(a[i] - r);
        hi = hi.max(a[i] + r);
    }
    // Eigenvalues below x (the Sturm sequence's sign changes).
    let below = |x: f64| {
        let mut count = 0;
        let mut d = 1.0;
        for i in 0..k {
            let off = if i > 0 { b[i - 1] * b[i - 1] } else { 0.0 };
            d = a[i] - x - if i > 0 { off / d } else { 0.0 };
            if d == 0.0 {
                d = -1e-300;
            }
            if d < 0.0 {
                count += 1;
            }
        }
        count
    };
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if below(mid) < k {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tridiagonal_maximum_is_found_by_sturm_bisection() {
        // [[2, 1], [1, 2]]: eigenvalues 1 and 3.
        assert!((tridiagonal_max(&[2.0, 2.0], &[1.0]) - 3.0).abs() < 1e-12);
        assert!((tridiagonal_max(&[5.0], &[]) - 5.0).abs() < 1e-12);
    }
}
