//! Soft step, Catto's soft constraints solved at the velocity level in substeps, as Box2D v3 runs
//! them (E. Catto, "Solver2D" and "Soft Step", box2d.org blog, 2024; Box2D v3 `src/solver.c`
//! `b2SolverStage`, `b2MakeSoft` in `src/solver.h`, the spring of `b2SolveDistanceJoint` in
//! `src/distance_joint.c`); Rapier's soft constraints are the same idea.
//!
//! Each spring is a soft distance constraint `C = |x_a − x_b| − L` along `n = (x_a − x_b)/|…|`.
//! Box2D describes one by a frequency ω and a damping ratio ζ; here they come from the spring's
//! ks (N/m) and kd (N·s/m) and its ends' inverse masses, so the same scene means the same
//! material as under the force-based methods: with the effective mass `m_eff = 1/(w_a + w_b)`,
//! `ω = √(ks/m_eff)` and `ζ = kd / (2 √(ks m_eff))` — the frequency and damping ratio of the two
//! ends' relative motion, `m_eff C̈ = −ks C − kd Ċ`. With the substep `hₛ`, Box2D's softness is
//!
//! - bias rate `ω / (2ζ + hₛω)` (1/s), mass scale `hₛω(2ζ + hₛω) / (1 + hₛω(2ζ + hₛω))`,
//!   impulse scale `1 / (1 + hₛω(2ζ + hₛω))`,
//!
//! written here through `ω² = ks (w_a + w_b)` and `2ζω = kd (w_a + w_b)`, which needs no division
//! by ω or ζ (a pure damper, ks = 0, keeps its damping, where `b2MakeSoft` drops the constraint):
//! `a = hₛ(2ζω + hₛω²)`, mass scale `a/(1 + a)`, mass scale × bias rate `hₛω²/(1 + a)`, impulse
//! scale `1/(1 + a)`. The impulse of one solve is
//! `Δλ = −m_eff (mass scale · Ċ + mass scale · bias rate · C) − impulse scale · λ` (N·s), applied as
//! `v_a ← v_a + w_a Δλ n`, `v_b ← v_b − w_b Δλ n`, `λ ← λ + Δλ`. On one spring, one solve from
//! `λ = 0` is exactly the implicit-Euler step of `m_eff C̈ = −ks C − kd Ċ`; the impulse-scale term
//! makes further solves at the same state change nothing, so warm starting and iterating converge
//! to that soft solution.
//!
//! A step of `h` is `n` substeps of `hₛ = h/n` ([`StepControl::substeps`]), each Box2D's stages:
//!
//! 1. integrate velocities: `v ← v + hₛ a_ext(x, v)` (the forces that are not springs);
//! 2. warm start: apply every spring's accumulated impulse `λ` along its present axis;
//! 3. solve: [`StepControl::constraint_iterations`] Gauss–Seidel sweeps of the springs (Box2D: 1);
//! 4. integrate positions: `x ← x + hₛ v`, then the walls (projection, restitution with its
//!    threshold, friction, the push-out speed cap; [`crate::collide::substep_contacts`], shared
//!    with the position-based solvers — not Box2D's soft contact constraints);
//! 5. relax ([`StepControl::soft_step_relax`], default on): one more sweep at the new positions.
//!    Box2D's relax pass solves its rigid constraints without the position bias; its springs keep
//!    theirs, so for springs the pass is a sweep at the end-of-substep positions, which adds a
//!    damping of about `(hₛω)²` a substep (measured in `tests/position_based.rs`).
//!
//! The accumulated impulses are warm-started from substep to substep and set to zero at the start
//! of every step, so the method keeps no memory between steps (Box2D also carries them from step
//! to step; with one spring that changes nothing, as the warm start cancels).
//!
//! - Order 1 (implicit Euler per spring, symplectic Euler for the other forces).
//! - Stability: each spring alone is its implicit-Euler step, stable at any ks and hₛ; the
//!   Gauss–Seidel coupling of many springs has no proof of stability (Box2D relies on it in
//!   practice; so do the tests here, on stiff cloth and gona-blow-2 ×1000).
//! - Cost per step: `n × (iterations + 2)` passes over the springs (warm start, solves, relax: a
//!   square root and a few flops each), `n` evaluations of the non-spring accelerations, and one
//!   pass computing each spring's softness.
//!
//! The energy audit watches it like any other method.

use super::position_based::{axis, constraints, move_ends, point};
use super::{Integrator, Method, Ode, Start, StepReport, StepResult, Workspace};
use crate::model::Springs;

/// Box2D's soft step. Stateless between steps (the impulses live for one step).
#[derive(Clone, Copy, Debug, Default)]
pub struct SoftStep;

/// Every spring's softness at the substep, in the form one solve uses: `Δλ = −mass · Ċ − bias · C
/// − scale · λ`.
struct Softness<'a> {
    /// `m_eff · mass scale`, kg.
    mass: &'a [f64],
    /// `m_eff · mass scale · bias rate`, kg/s.
    bias: &'a [f64],
    /// The impulse scale, dimensionless.
    scale: &'a [f64],
}

impl Integrator for SoftStep {
    built_in!(Method::SoftStep);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let sys = constraints(sys, Method::SoftStep)?;
        let half = y.len() / 2;
        let n = control.substeps.max(1);
        let sweeps = control.constraint_iterations.max(1);
        let hs = h / n as f64;
        let springs = sys.springs().len();
        let [a, prev, lambda, mass, bias, scale] = ws.buffers::<6>(half.max(springs));
        let (a, prev) = (&mut a[..half], &mut prev[..half]);
        let lambda = &mut lambda[..springs];
        let (mass, bias, scale) = (&mut mass[..springs], &mut bias[..springs], &mut scale[..springs]);
        soften(sys.springs(), sys.inverse_masses(), hs, mass, bias, scale);
        let soft = Softness { mass, bias, scale };
        lambda.fill(0.0);
        for k in 0..n {
            let (x, v) = y.split_at_mut(half);
            sys.external_accel(t + k as f64 * hs, x, v, a);
            for (vi, &ai) in v.iter_mut().zip(a.iter()) {
                *vi += hs * ai;
            }
            warm_start(sys.springs(), sys.inverse_masses(), x, v, lambda);
            for _ in 0..sweeps {
                solve(sys.springs(), sys.inverse_masses(), &soft, x, v, lambda);
            }
            prev.copy_from_slice(x);
            for (xi, &vi) in x.iter_mut().zip(v.iter()) {
                *xi += hs * vi;
            }
            // The velocities carried the points exactly to x: they are the motion's too.
            a.copy_from_slice(v);
            sys.contacts(x, v, prev, a, hs, control);
            if control.soft_step_relax {
                solve(sys.springs(), sys.inverse_masses(), &soft, x, v, lambda);
            }
        }
        Ok(StepReport::fixed(h))
    }
}

/// Each spring's softness at the substep `hs` from its ks, kd and its ends' inverse masses (0
/// for a spring between two held points, which is skipped).
fn soften(
    springs: Springs<'_>,
    inv_mass: &[f64],
    hs: f64,
    mass: &mut [f64],
    bias: &mut [f64],
    scale: &mut [f64],
) {
    for (i, s) in springs.iter().enumerate() {
        let w = inv_mass[s.a as usize] + inv_mass[s.b as usize];
        if w == 0.0 {
            (mass[i], bias[i], scale[i]) = (0.0, 0.0, 0.0);
            continue;
        }
        // ω² and 2ζω of the ends' relative motion.
        let (omega2, two_zeta_omega) = (s.stiffness * w, s.damping * w);
        let a = hs * (two_zeta_omega + hs * omega2);
        let inv = 1.0 / (1.0 + a);
        (mass[i], bias[i], scale[i]) = (a * inv / w, hs * omega2 * inv / w, inv);
    }
}

/// Box2D's warm start: every spring's accumulated impulse, applied along its present axis.
fn warm_start(springs: Springs<'_>, inv_mass: &[f64], x: &[f64], v: &mut [f64], lambda: &[f64]) {
    for (s, &l) in springs.iter().zip(lambda) {
        if l != 0.0 {
            if let Some((wa, wb, n, _)) = axis(s, inv_mass, x) {
                move_ends(v, s, wa, wb, l, n);
            }
        }
    }
}

/// One Gauss–Seidel sweep of the springs' soft constraints at the positions `x`.
fn solve(
    springs: Springs<'_>,
    inv_mass: &[f64],
    soft: &Softness<'_>,
    x: &[f64],
    v: &mut [f64],
    lambda: &mut [f64],
) {
    for (i, (s, l)) in springs.iter().zip(lambda.iter_mut()).enumerate() {
        let Some((wa, wb, n, c)) = axis(s, inv_mass, x) else { continue };
        let cdot = n.dot(point(v, s.a as usize) - point(v, s.b as usize));
        let dl = -soft.mass[i] * cdot - soft.bias[i] * c - soft.scale[i] * *l;
        *l += dl;
        move_ends(v, s, wa, wb, dl, n);
    }
}
