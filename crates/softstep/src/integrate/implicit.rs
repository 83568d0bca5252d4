//! The linearly implicit solve shared by [`super::implicit_euler`] and [`super::implicit_midpoint`].
//!
//! Both are one-parameter schemes for `M x'' = F(x, v)` in the unknown `Δv = v₁ − v₀`, with
//! `c = 1` (backward Euler) or `c = ½` (implicit midpoint):
//!
//! `v* = v₀ + c Δv`, `x* = x₀ + c h v*` (so `x* = x₀ + c h v₀ + c² h Δv`),
//! `R(Δv) = M Δv − h F(x*, v*) = 0`, then `v₁ = v₀ + Δv`, `x₁ = x₀ + h (v₀ + c Δv)`.
//!
//! Newton's matrix is `J = ∂R/∂Δv = M − c h ∂F/∂v − c² h² ∂F/∂x`. The first iteration linearises
//! F at the start state, which for `c = 1` is exactly Baraff & Witkin's step (1998, eq. 6):
//! `(M − h ∂F/∂v − h² ∂F/∂x) Δv = h (F₀ + h ∂F/∂x v₀)`. Further (optional) iterations are full
//! Newton steps `J(Δvₖ) δ = −R(Δvₖ)`, one force evaluation each, stopping when `|R|` falls below
//! 1e-9 of `|h F|`.
//!
//! Each linear system is solved matrix-free by conjugate gradients with a Jacobi (diagonal)
//! preconditioner. Constrained (pinned, inverse mass 0) coordinates are held at `Δv = 0` by
//! filtering the residual and search directions (Baraff & Witkin §5.3, "modified PCG"). J is
//! built from the symmetric Jacobian ([`JacobianMode::Symmetric`]); if CG meets a direction of
//! non-positive curvature (compressed springs can make J indefinite at large h), the solve is
//! restarted with [`JacobianMode::Definite`].

// Numerical loops index several arrays of one length in step.
#![allow(clippy::needless_range_loop)]

use super::{
    ForceJacobian, JacobianMode, Method, Ode, Start, StepControl, StepError, StepReport, StepResult,
    Workspace,
};

/// CG scratch (each the length of x) and the integrator's own cache of spring blocks.
struct Cg<'a> {
    cache: &'a mut Vec<f64>,
    r: &'a mut [f64],
    z: &'a mut [f64],
    p: &'a mut [f64],
    q: &'a mut [f64],
    diag: &'a mut [f64],
}

/// Solves `(M − β ∂F/∂v − α ∂F/∂x) δ = b` at `(x, v)` for the free coordinates (`mask = 1`),
/// with `δ = 0` on constrained ones (`mask = 0`). `m` holds the masses (1 where constrained).
/// `delta` holds the initial guess. Returns the iterations and, when the relative residual did not
/// reach [`StepControl::linear_tolerance`] (iteration limit, or no descent direction left), the
/// relative residual it stopped at.
#[allow(clippy::too_many_arguments)]
fn pcg(
    jac: &mut dyn ForceJacobian,
    t: f64,
    x: &[f64],
    v: &[f64],
    alpha: f64,
    beta: f64,
    mask: &[f64],
    m: &[f64],
    b: &[f64],
    delta: &mut [f64],
    cg: &mut Cg<'_>,
    tol: &StepControl,
) -> (u32, Option<f64>) {
    let n = b.len();
    let dot = |a: &[f64], c: &[f64]| a.iter().zip(c).map(|(p, q)| p * q).sum::<f64>();
    let bnorm = dot(b, b).sqrt();
    if bnorm == 0.0 {
        delta.fill(0.0);
        return (0, None);
    }
    if !bnorm.is_finite() {
        // A right-hand side that overflowed or is not a number: nothing to solve honestly.
        return (0, Some(f64::INFINITY));
    }
    let goal = tol.linear_tolerance * bnorm;
    let goal2 = goal * goal;
    let mut mode = JacobianMode::Symmetric;
    let mut iterations = 0;
    'solve: loop {
        // Jacobi preconditioner: 1 / diag(M − β ∂F/∂v − α ∂F/∂x), kept in `diag`.
        jac.diagonal(t, x, v, alpha, beta, mode, cg.diag);
        for i in 0..n {
            let d = m[i] - cg.diag[i];
            cg.diag[i] = if d > 0.0 { 1.0 / d } else { 1.0 / m[i] };
        }
        let cached = jac.prepare(t, x, v, alpha, beta, mode, cg.cache);
        let cache = &*cg.cache;
        let apply = |jac: &mut dyn ForceJacobian, u: &[f64], out: &mut [f64]| {
            if cached {
                jac.apply_prepared(cache, u, out);
            } else {
                jac.apply(t, x, v, u, alpha, beta, mode, out);
            }
            for i in 0..n {
                out[i] = mask[i] * (m[i] * u[i] - out[i]);
            }
        };
        for i in 0..n {
            delta[i] *= mask[i];
        }
        if delta.iter().any(|&d| d != 0.0) {
            apply(jac, delta, cg.q);
            for i in 0..n {
                cg.r[i] = mask[i] * (b[i] - cg.q[i]);
            }
        } else {
            for i in 0..n {
                cg.r[i] = mask[i] * b[i];
            }
        }
        let mut rz = 0.0;
        let mut rr = 0.0;
        for i in 0..n {
            cg.z[i] = cg.r[i] * cg.diag[i];
            cg.p[i] = cg.z[i];
            rz += cg.r[i] * cg.z[i];
            rr += cg.r[i] * cg.r[i];
        }
        for _ in 0..tol.linear_max_iterations {
            if rr <= goal2 {
                return (iterations, None);
            }
            iterations += 1;
            apply(jac, cg.p, cg.q);
            let pq = dot(cg.p, cg.q);
            if pq <= 0.0 || !pq.is_finite() {
                if mode != JacobianMode::Definite {
                    // Negative curvature: J is indefinite here; solve the definite system instead.
                    mode = JacobianMode::Definite;
                    delta.fill(0.0);
                    continue 'solve;
                }
                // The definite system has no direction of zero curvature: a zero here is the
                // underflow of a vanishing search direction (a state decayed to ~1e-160), which
                // is converged; a negative or non-finite one is a failure.
                return if pq == 0.0 { (iterations, None) } else { (iterations, Some(rr.sqrt() / bnorm)) };
            }
            let a = rz / pq;
            let mut rz_new = 0.0;
            rr = 0.0;
            for i in 0..n {
                delta[i] += a * cg.p[i];
                let r = cg.r[i] - a * cg.q[i];
                cg.r[i] = r;
                let z = r * cg.diag[i];
                cg.z[i] = z;
                rz_new += r * z;
                rr += r * r;
            }
            let bcg = rz_new / rz;
            rz = rz_new;
            for i in 0..n {
                cg.p[i] = cg.z[i] + bcg * cg.p[i];
            }
        }
        return if rr <= goal2 { (iterations, None) } else { (iterations, Some(rr.sqrt() / bnorm)) };
    }
}

/// What an implicit integrator keeps between steps: the spring-block cache and the last Δv, the
/// initial guess of the next solve (a warm start: consecutive steps change velocity alike).
#[derive(Clone, Debug, Default)]
pub(crate) struct ImplicitMemory {
    cache: Vec<f64>,
    last_dv: Vec<f64>,
}

impl ImplicitMemory {
    pub fn restart(&mut self) {
        self.last_dv.clear();
    }
}

/// One step of the `c`-scheme above with at most `newton` iterations (≥ 1).
#[allow(clippy::too_many_arguments)]
pub(crate) fn implicit_step(
    memory: &mut ImplicitMemory,
    method: Method,
    c: f64,
    newton: u32,
    sys: &mut dyn Ode,
    y: &mut [f64],
    at: Start<'_>,
    ws: &mut Workspace,
) -> StepResult {
    let Start { t, f0, h, control: tol } = at;
    let Some(so) = sys.second_order() else {
        return Err(StepError::NeedsSecondOrder(method.name()));
    };
    if so.jacobian().is_none() {
        return Err(StepError::NeedsJacobian(method.name()));
    }
    let half = y.len() / 2;
    let [w, m, dv, rhs, delta, xe, ve, ae, r, z, p, q, diag] = ws.buffers::<13>(half);
    // From here on `w` is the mask of free coordinates (1 free, 0 constrained).
    let mut cg = Cg { cache: &mut memory.cache, r, z, p, q, diag };
    let (x0, v0) = y.split_at_mut(half);
    let a0 = &f0[half..];
    let jac = so.jacobian().expect("checked above");
    jac.inverse_mass(w);
    for i in 0..half {
        m[i] = if w[i] > 0.0 { 1.0 / w[i] } else { 1.0 };
        w[i] = if w[i] > 0.0 { 1.0 } else { 0.0 };
    }
    let (alpha, beta) = (c * c * h * h, c * h);
    // Iteration 1 (Baraff–Witkin): J₀ Δv = h (F₀ + c h ∂F/∂x v₀), F₀ = M a₀.
    jac.apply(t, x0, v0, v0, c * h, 0.0, JacobianMode::Symmetric, rhs);
    for i in 0..half {
        rhs[i] = if w[i] == 0.0 { 0.0 } else { h * (m[i] * a0[i] + rhs[i]) };
    }
    if memory.last_dv.len() == half {
        dv.copy_from_slice(&memory.last_dv);
    } else {
        dv.fill(0.0);
    }
    let failed = |iterations: u32, residual: f64| StepError::SolverFailed {
        t,
        iterations,
        residual,
        tolerance: tol.linear_tolerance,
    };
    let (mut iterations, stuck) = pcg(jac, t, x0, v0, alpha, beta, w, m, rhs, dv, &mut cg, tol);
    if let Some(residual) = stuck {
        return Err(failed(iterations, residual));
    }
    // Further Newton iterations on R(Δv) = M Δv − h F(x*, v*).
    for _ in 1..newton.max(1) {
        for i in 0..half {
            ve[i] = v0[i] + c * dv[i];
            xe[i] = x0[i] + c * h * ve[i];
        }
        so.accel(t + c * h, xe, ve, ae);
        let (mut rn, mut fnorm) = (0.0, 0.0);
        for i in 0..half {
            let hf = if w[i] == 0.0 { 0.0 } else { h * m[i] * ae[i] };
            let res = if w[i] == 0.0 { 0.0 } else { m[i] * dv[i] - hf };
            rhs[i] = -res;
            rn += res * res;
            fnorm += hf * hf;
        }
        if !rn.is_finite() {
            // The forces at the Newton iterate are not finite: the iteration cannot go on.
            return Err(failed(iterations, f64::INFINITY));
        }
        if rn.sqrt() <= 1e-9 * fnorm.sqrt() {
            break;
        }
        let jac = so.jacobian().expect("checked above");
        delta.fill(0.0);
        let (more, stuck) = pcg(jac, t + c * h, xe, ve, alpha, beta, w, m, rhs, delta, &mut cg, tol);
        iterations += more;
        if let Some(residual) = stuck {
            return Err(failed(iterations, residual));
        }
        for i in 0..half {
            dv[i] += delta[i];
        }
    }
    for i in 0..half {
        x0[i] += h * (v0[i] + c * dv[i]);
        v0[i] += dv[i];
    }
    memory.last_dv.clear();
    memory.last_dv.extend_from_slice(dv);
    Ok(StepReport { solver_iterations: iterations, ..StepReport::fixed(h) })
}

/// Defines a one-parameter implicit method (`c = 1` backward Euler, `c = ½` implicit midpoint)
/// with its default Newton iteration count ([`StepControl::newton_iterations`] 0 means it).
macro_rules! implicit_method {
    ($(#[$doc:meta])* $name:ident, $method:expr, c = $c:expr, newton = $newton:expr) => {
        $(#[$doc])*
        #[derive(Clone, Debug, Default)]
        pub struct $name {
            memory: $crate::integrate::implicit::ImplicitMemory,
        }

        impl $crate::integrate::Integrator for $name {
            $crate::integrate::built_in!($method);

            fn step(
                &mut self,
                sys: &mut dyn $crate::integrate::Ode,
                y: &mut [f64],
                at: $crate::integrate::Start<'_>,
                ws: &mut $crate::integrate::Workspace,
            ) -> $crate::integrate::StepResult {
                let newton = match at.control.newton_iterations {
                    0 => $newton,
                    n => n,
                };
                $crate::integrate::implicit::implicit_step(&mut self.memory, $method, $c, newton, sys, y, at, ws)
            }

            fn restart(&mut self) {
                self.memory.restart();
            }
        }
    };
}
pub(crate) use implicit_method;
