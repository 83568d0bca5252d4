//! PBD, position-based dynamics (Müller, Heidelberger, Hennix & Ratcliff, "Position Based
//! Dynamics", VRIPHYS 2006 / J. Vis. Commun. Image Represent. 18(2), 2007): what game engines ran
//! before XPBD, kept here to show what XPBD fixed.
//!
//! Each spring is a distance constraint `C = |x_a − x_b| − L`, projected with one dimensionless
//! stiffness `k ∈ [0, 1]` for every spring ([`StepControl::pbd_stiffness`], default 1: rigid
//! rods): the spring's own ks and kd are not used (a spring with ks = 0 is skipped), because PBD
//! has no material stiffness — its stiffness is a fraction of the constraint error removed per
//! projection, so what it means depends on the substep and the iteration count. A step of `h` is
//! `n` substeps of `hₛ = h/n` ([`StepControl::substeps`]); each substep
//!
//! 1. predicts with the forces that are not springs: `v ← v + hₛ a_ext(x, v)`, `xₚ = x`,
//!    `x ← x + hₛ v`;
//! 2. sweeps the springs in order (Gauss–Seidel, [`StepControl::constraint_iterations`] times):
//!    `Δ = −k C / (w_a + w_b)`, `x_a ← x_a + w_a Δ n`, `x_b ← x_b − w_b Δ n` (the paper's
//!    eqs. 10–11 scaled by k, §3.3);
//! 3. takes the velocity from the motion: `v = (x − xₚ)/hₛ`.
//!
//! The paper's correction `k' = 1 − (1 − k)^(1/iterations)` (§3.3, which makes the error left
//! after all sweeps of one constraint `(1 − k)` whatever the count) is not applied: `k` is used as
//! given in every sweep, the plain method whose stiffness grows with the iteration count (set
//! `pbd_stiffness` to `1 − (1 − k)^(1/iterations)` to get the corrected value). Neither the
//! corrected nor the plain k is independent of the substep: a spring of k per substep of `hₛ` acts
//! like ks ≈ k m_eff / hₛ², so halving the substep halves its period.
//!
//! - Order 0 of the scene's equations: it does not converge to them (at fixed k, as hₛ → 0 its
//!   springs become rigid rods; measured slope 0.00 on the pendulum's convergence figure). Each
//!   substep is a first-order step of a system whose stiffness is set by `k`, `hₛ` and the
//!   iterations, not by the scene's springs.
//! - Stability: unconditional for springs (a projection of `k ≤ 1` never overshoots its
//!   constraint); the explicit prediction of the other forces is symplectic Euler's.
//! - Cost per step: `n × iterations` sweeps over the springs (a square root and a few flops each)
//!   and `n` evaluations of the non-spring accelerations, like [`super::xpbd`].
//! - Always the in-order sweep: [`StepControl::constraint_solver`](crate::ode::StepControl::constraint_solver) (Jacobi, coloured) is
//!   `xpbd`'s and is ignored here.
//!
//! The world box, restitution and friction act inside every substep as for [`super::xpbd`]; the
//! energy audit watches it like any other method (measuring the scene's spring energies with
//! their ks).

use super::position_based::{axis, constraints, move_ends, substeps};
use super::{Integrator, Method, Ode, Start, StepReport, StepResult, Workspace};
use crate::model::Springs;

/// PBD with substeps. Stateless.
#[derive(Clone, Copy, Debug, Default)]
pub struct Pbd;

impl Integrator for Pbd {
    built_in!(Method::Pbd);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let sys = constraints(sys, Method::Pbd)?;
        let k = control.pbd_stiffness;
        substeps(
            sys,
            y,
            t,
            h,
            control,
            ws,
            |sys, _, x, _, _| project(sys.springs(), sys.inverse_masses(), k, x),
            |_, _, _, _, _| {},
        );
        Ok(StepReport::fixed(h))
    }
}

/// One Gauss–Seidel sweep of every spring, each moved a fraction `k` of the way to its rest length.
fn project(springs: Springs<'_>, inv_mass: &[f64], k: f64, x: &mut [f64]) {
    for s in springs.iter().filter(|s| s.stiffness > 0.0) {
        let Some((wa, wb, n, c)) = axis(s, inv_mass, x) else { continue };
        move_ends(x, s, wa, wb, -k * c / (wa + wb), n);
    }
}
