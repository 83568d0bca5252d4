//! What the position-based solvers (`xpbd`, `pbd`) share: the substep loop of Müller et al. 2007
//! (§3.1, "Algorithm 1") as Macklin et al. 2019 ("Small Steps", Algorithm 1) run it — predict
//! with the forces that are not springs, project the springs, take the velocity from the motion —
//! around each method's own projection sweep.

use glam::DVec3;

use super::{DistanceConstraints, Method, Ode, StepControl, StepError, Workspace};
use crate::model::Spring;

/// The point `i` of a flat coordinate array.
#[inline]
pub(crate) fn point(q: &[f64], i: usize) -> DVec3 {
    DVec3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2])
}

/// The distance-constraint view of `sys`, which `method` needs.
pub(crate) fn constraints(
    sys: &mut dyn Ode,
    method: Method,
) -> Result<&mut dyn DistanceConstraints, StepError> {
    sys.second_order().and_then(|s| s.constraints()).ok_or(StepError::NeedsConstraints(method.name()))
}

/// Spring `s`'s ends' inverse masses, its unit axis `n = (x_a − x_b)/|…|` and its length error
/// `C = |x_a − x_b| − L`; `None` when both ends are held or they coincide (no direction).
#[inline]
pub(crate) fn axis(s: Spring, inv_mass: &[f64], x: &[f64]) -> Option<(f64, f64, DVec3, f64)> {
    let (ia, ib) = (s.a as usize, s.b as usize);
    let (wa, wb) = (inv_mass[ia], inv_mass[ib]);
    let d = point(x, ia) - point(x, ib);
    let len = d.length();
    (wa + wb > 0.0 && len >= 1e-12).then(|| (wa, wb, d / len, len - s.rest_length))
}

/// Moves the ends of spring `s` by `w_a Δ n` and `−w_b Δ n`.
#[inline]
pub(crate) fn move_ends(x: &mut [f64], s: Spring, wa: f64, wb: f64, delta: f64, n: DVec3) {
    let (ia, ib) = (s.a as usize, s.b as usize);
    let (da, db) = (wa * delta * n, wb * delta * n);
    for k in 0..3 {
        x[3 * ia + k] += da[k];
        x[3 * ib + k] -= db[k];
    }
}

/// Steps `y = [x, v]` from `t` over `h` in [`StepControl::substeps`] substeps, each
///
/// 1. `v ← v + hₛ a_ext(x, v)`, `xₚ = x`, `x ← x + hₛ v` (the prediction);
/// 2. the multipliers set to 0 and [`StepControl::constraint_iterations`] calls of `sweep`, one
///    pass of the method over every spring: `sweep(the system, hₛ, x, xₚ, a multiplier per
///    spring)` (the system for its springs, inverse masses, colours and workers);
/// 3. `v = (x − xₚ)/hₛ`;
/// 4. the walls ([`DistanceConstraints::contacts`]: projection, restitution, friction), given the
///    predicted velocities that carried the points into them.
///
/// After the last substep's sweeps, `last(the system, hₛ, x, xₚ, multipliers)` sees them (XPBD
/// keeps its tensions from there).
#[allow(clippy::too_many_arguments)]
pub(crate) fn substeps(
    sys: &mut dyn DistanceConstraints,
    y: &mut [f64],
    t: f64,
    h: f64,
    control: &StepControl,
    ws: &mut Workspace,
    mut sweep: impl FnMut(&dyn DistanceConstraints, f64, &mut [f64], &[f64], &mut [f64]),
    mut last: impl FnMut(&dyn DistanceConstraints, f64, &[f64], &[f64], &[f64]),
) {
    let half = y.len() / 2;
    let n = control.substeps.max(1);
    let sweeps = control.constraint_iterations.max(1);
    let hs = h / n as f64;
    let springs = sys.springs().len();
    // Accelerations, the substep's start and the velocities that carried the points (a
    // coordinate each), a multiplier per spring.
    let [a, prev, carried, lambda] = ws.buffers::<4>(half.max(springs));
    let (a, prev, carried) = (&mut a[..half], &mut prev[..half], &mut carried[..half]);
    let lambda = &mut lambda[..springs];
    for k in 0..n {
        let (x, v) = y.split_at_mut(half);
        sys.external_accel(t + k as f64 * hs, x, v, a);
        prev.copy_from_slice(x);
        for ((xi, vi), &ai) in x.iter_mut().zip(v.iter_mut()).zip(a.iter()) {
            *vi += hs * ai;
            *xi += hs * *vi;
        }
        lambda.fill(0.0);
        for _ in 0..sweeps {
            sweep(&*sys, hs, x, prev, lambda);
        }
        if k + 1 == n {
            last(&*sys, hs, x, prev, lambda);
        }
        carried.copy_from_slice(v);
        for ((vi, &xi), &pi) in v.iter_mut().zip(x.iter()).zip(prev.iter()) {
            *vi = (xi - pi) / hs;
        }
        sys.contacts(x, v, prev, carried, hs, control);
    }
}
