//! XPBD, extended position-based dynamics (Macklin, Müller & Chentanez, "XPBD: Position-Based
//! Simulation of Compliant Constrained Dynamics", Motion in Games 2016), with substeps (Macklin,
//! Storey, Lu, Terdiman, Chentanez, Jeschke & Müller, "Small Steps in Physics Simulation", SCA
//! 2019): what Jolt, Ten Minute Physics and Houdini's Vellum run.
//!
//! Each spring is a distance constraint `C = |x_a − x_b| − L` with compliance `α = 1/ks` and
//! Rayleigh damping `β = kd` (N·s/m, the spring's damping coefficient), so a scene means the same
//! material here as under the force-based methods. A step of `h` is `n` substeps of `hₛ = h/n`
//! ([`StepControl::substeps`]); each substep
//!
//! 1. predicts with the forces that are not springs: `v ← v + hₛ a_ext(x, v)`, `xₚ = x`,
//!    `x ← x + hₛ v`;
//! 2. sweeps the springs in order (Gauss–Seidel, [`StepControl::constraint_iterations`] times),
//!    with `α̃ = α/hₛ²`, `γ = α̃ β̃ / hₛ = α β / hₛ` (β̃ = hₛ² β) and the multiplier λ of each
//!    spring (0 at the substep's start):
//!    `Δλ = (−C − α̃ λ − γ ∇C·(x − xₚ)) / ((1 + γ)(w_a + w_b) + α̃)` (the paper's eq. 26),
//!    `λ ← λ + Δλ`, `x_a ← x_a + w_a Δλ n`, `x_b ← x_b − w_b Δλ n`;
//! 3. takes the velocity from the motion: `v = (x − xₚ)/hₛ`.
//!
//! - Order 1 (each substep is a symplectic-Euler prediction and an implicit-Euler-like
//!   projection); with one sweep per substep the error falls with the substep count, the Small
//!   Steps regime.
//! - Stability: unconditionally stable for the springs (the compliance term keeps each
//!   projection bounded whatever ks or h); the explicit prediction of the other forces is
//!   symplectic Euler's. Like implicit Euler it damps the stiffest modes at large substeps.
//! - Cost per step: `n × iterations` sweeps over the springs (each a few flops, no force
//!   evaluation) and `n` evaluations of the non-spring accelerations; the world's own force pass
//!   at the start of the step (for the audit and the contact prediction) is the one evaluation
//!   counted.
//!
//! The world box, restitution and friction act inside every substep
//! ([`crate::collide::substep_contacts`]: no time-of-contact search, a restitution threshold
//! against jitter, a push-out speed cap); the energy audit watches it like any other method.

use super::position_based::{axis, constraints, move_ends, point, substeps};
use super::{Integrator, Method, Ode, Start, StepReport, StepResult, Workspace};

/// XPBD with substeps. The multipliers live for one substep; the last substep's, as elastic
/// tensions (−λ/hₛ² less the damping term, N), are kept for [`Integrator::constraint_forces`]
/// (grown when the spring count changes, reused otherwise).
#[derive(Clone, Debug, Default)]
pub struct Xpbd {
    tensions: Vec<f64>,
}

impl Integrator for Xpbd {
    built_in!(Method::Xpbd);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let sys = constraints(sys, Method::Xpbd)?;
        let tensions = &mut self.tensions;
        substeps(sys, y, t, h, control, ws, project, |springs, hs, x, prev, lambda| {
            // The elastic part of each multiplier's force: −λ/hₛ² less the Rayleigh damping
            // term kd ∇C·(x − xₚ)/hₛ (at convergence exactly ks C).
            tensions.resize(springs.len(), 0.0);
            for ((f, &l), s) in tensions.iter_mut().zip(lambda).zip(springs) {
                let (ia, ib) = (s.a as usize, s.b as usize);
                let d = point(x, ia) - point(x, ib);
                let moved = (point(x, ia) - point(prev, ia)) - (point(x, ib) - point(prev, ib));
                let rate = if d.length() > 1e-12 { d.normalize().dot(moved) / hs } else { 0.0 };
                *f = -l / (hs * hs) - s.damping * rate;
            }
        });
        Ok(StepReport::fixed(h))
    }

    fn constraint_forces(&self) -> Option<&[f64]> {
        Some(&self.tensions)
    }
}

/// One Gauss–Seidel sweep of every spring as a compliant, damped distance constraint.
fn project(
    springs: crate::model::Springs<'_>,
    inv_mass: &[f64],
    hs: f64,
    x: &mut [f64],
    prev: &[f64],
    lambda: &mut [f64],
) {
    for (s, l) in springs.iter().zip(lambda.iter_mut()) {
        if s.stiffness <= 0.0 {
            continue;
        }
        let Some((wa, wb, nrm, c)) = axis(s, inv_mass, x) else { continue };
        let (ia, ib) = (s.a as usize, s.b as usize);
        let alpha = 1.0 / (s.stiffness * hs * hs);
        let gamma = s.damping / (s.stiffness * hs);
        let moved = (point(x, ia) - point(prev, ia)) - (point(x, ib) - point(prev, ib));
        let dl = (-c - alpha * *l - gamma * nrm.dot(moved)) / ((1.0 + gamma) * (wa + wb) + alpha);
        *l += dl;
        move_ends(x, s, wa, wb, dl, nrm);
    }
}
