//! Force Jacobians of the particle world, as matrix-free products, for the implicit integrators.
//!
//! For a spring with `d = x_a − x_b`, `l = |d|`, `n = d / l`, `dv = v_a − v_b`, rest length L,
//! stiffness ks and damping kd, the force on a is `F_a = −ks (l − L) n − kd (dv·n) n` and b gets
//! `−F_a`. Every block depends on `d` and `dv` only, so with `δ = u_a − u_b` the products are
//! `(J u)_a = B δ`, `(J u)_b = −B δ` for the 3×3 blocks (Baraff & Witkin, "Large Steps in Cloth
//! Simulation", SIGGRAPH 1998, §4–5; Witkin & Baraff, "Physically Based Modeling", 1997, §C):
//!
//! - elastic `∂F_a/∂x_a = −ks [n nᵀ + (1 − L/l)(I − n nᵀ)]` (symmetric);
//! - damping `∂F_a/∂v_a = −kd n nᵀ` (symmetric);
//! - damping, position part `∂F_a/∂x_a ⊃ −(kd / l) [n dvᵀ + (dv·n)(I − 2 n nᵀ)]` (not symmetric:
//!   only [`JacobianMode::Exact`] includes it; Baraff & Witkin drop it to keep the system symmetric).
//!
//! Drag `−drag v` gives `∂F/∂v = −drag I`; the mouse spring `ks_m (target − x)` gives
//! `∂F/∂x = −ks_m I` on its particles; gravity and the user force are constant. A spring whose
//! ends coincide (closer than `COINCIDENT_LEN2`) contributes nothing, as in the force kernel.
//!
//! [`JacobianMode::Definite`] clamps `1 − L/l` at 0 (a compressed spring's transverse stiffness is
//! dropped: Choi & Ko, "Stable but responsive cloth", SIGGRAPH 2002), which makes `−∂F/∂x`
//! positive semidefinite.

use glam::DVec3;

use super::{ExternalForces, COINCIDENT_LEN2};
use crate::integrate::JacobianMode;
use crate::model::Model;
use crate::ode::PairBlocks;

/// `out = α ∂F/∂x u + β ∂F/∂v u` at positions `x`, velocities `v` (all one `DVec3` per
/// particle). Forces in N, so `out` is in N per unit of `u`. No allocation.
#[allow(clippy::too_many_arguments)]
pub fn apply(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    u: &[DVec3],
    alpha: f64,
    beta: f64,
    mode: JacobianMode,
    out: &mut [DVec3],
) {
    let n = model.len();
    assert!(x.len() == n && v.len() == n && u.len() == n && out.len() == n, "sizes differ");
    let drag = model.env().drag;
    for (o, &ui) in out.iter_mut().zip(u) {
        *o = -beta * drag * ui;
    }
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            if let Some(o) = out.get_mut(i as usize) {
                *o -= alpha * mouse.stiffness * u[i as usize];
            }
        }
    }
    for sp in model.springs() {
        let (ia, ib) = (sp.a as usize, sp.b as usize);
        let d = x[ia] - x[ib];
        let len2 = d.length_squared();
        if len2 < COINCIDENT_LEN2 {
            continue;
        }
        let len = len2.sqrt();
        let nn = d / len;
        let du = u[ia] - u[ib];
        let ndu = nn.dot(du);
        let mut c = 1.0 - sp.rest_length / len;
        if mode == JacobianMode::Definite {
            c = c.max(0.0);
        }
        // elastic: −ks [n (n·δ) + c (δ − n (n·δ))]
        let elastic = -sp.stiffness * (nn * ndu + c * (du - nn * ndu));
        // damping, velocity part: −kd n (n·δ)
        let damp_v = -sp.damping * nn * ndu;
        let mut b = alpha * elastic + beta * damp_v;
        if mode == JacobianMode::Exact {
            let dv = v[ia] - v[ib];
            let r = dv.dot(nn);
            let damp_x = -(sp.damping / len) * (nn * dv.dot(du) + r * (du - 2.0 * nn * ndu));
            b += alpha * damp_x;
        }
        out[ia] += b;
        out[ib] -= b;
    }
}

/// The diagonal of `α ∂F/∂x + β ∂F/∂v` ([`JacobianMode::Exact`] is treated as `Symmetric`
/// plus the damper's position term's diagonal).
#[allow(clippy::too_many_arguments)]
pub fn diagonal(
    model: &Model,
    ext: &ExternalForces,
    x: &[DVec3],
    v: &[DVec3],
    alpha: f64,
    beta: f64,
    mode: JacobianMode,
    out: &mut [DVec3],
) {
    let n = model.len();
    assert!(x.len() == n && v.len() == n && out.len() == n, "sizes differ");
    let drag = model.env().drag;
    for o in out.iter_mut() {
        *o = DVec3::splat(-beta * drag);
    }
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            if let Some(o) = out.get_mut(i as usize) {
                *o -= DVec3::splat(alpha * mouse.stiffness);
            }
        }
    }
    for sp in model.springs() {
        let (ia, ib) = (sp.a as usize, sp.b as usize);
        let d = x[ia] - x[ib];
        let len2 = d.length_squared();
        if len2 < COINCIDENT_LEN2 {
            continue;
        }
        let len = len2.sqrt();
        let nn = d / len;
        let n2 = nn * nn;
        let mut c = 1.0 - sp.rest_length / len;
        if mode == JacobianMode::Definite {
            c = c.max(0.0);
        }
        let elastic = -sp.stiffness * (n2 + c * (DVec3::ONE - n2));
        let damp_v = -sp.damping * n2;
        let mut b = alpha * elastic + beta * damp_v;
        if mode == JacobianMode::Exact {
            let dv = v[ia] - v[ib];
            let r = dv.dot(nn);
            b += alpha * (-(sp.damping / len) * (nn * dv + r * (DVec3::ONE - 2.0 * n2)));
        }
        // The a–a and b–b blocks both equal B.
        out[ia] += b;
        out[ib] += b;
    }
}

/// The exact ([`JacobianMode::Exact`]) Jacobians as pairwise blocks (one pair per spring, in the
/// model's order; see [`PairBlocks`]) at positions `x` and velocities `v`: each spring's `Xₖ` is
/// `−ks [n nᵀ + c (I − n nᵀ)] − (kd / l) [n dvᵀ + (dv·n)(I − 2 n nᵀ)]` and its `Vₖ` is
/// `−kd n nᵀ` (the blocks [`apply`] multiplies by; zero for coincident ends), drag's `−drag` goes
/// to every coordinate's `diag_v` and the mouse spring's `−ks_m` to its particles' `diag_x`.
/// Allocates only when `out` is smaller than the model.
pub fn pair_blocks(model: &Model, ext: &ExternalForces, x: &[DVec3], v: &[DVec3], out: &mut PairBlocks) {
    let n = model.len();
    assert!(x.len() == n && v.len() == n, "sizes differ");
    let springs = model.springs();
    out.pairs.resize(springs.len(), [0, 0]);
    out.dx.resize(springs.len(), [0.0; 9]);
    out.dv.resize(springs.len(), [0.0; 9]);
    out.diag_x.resize(3 * n, 0.0);
    out.diag_v.resize(3 * n, 0.0);
    out.diag_x.fill(0.0);
    out.diag_v.fill(-model.env().drag);
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            if let Some(d) = out.diag_x.get_mut(3 * i as usize..3 * i as usize + 3) {
                for di in d {
                    *di -= mouse.stiffness;
                }
            }
        }
    }
    for (k, sp) in springs.iter().enumerate() {
        let (ia, ib) = (sp.a as usize, sp.b as usize);
        out.pairs[k] = [sp.a, sp.b];
        let (bx, bv) = (&mut out.dx[k], &mut out.dv[k]);
        let d = x[ia] - x[ib];
        let len2 = d.length_squared();
        if len2 < COINCIDENT_LEN2 {
            bx.fill(0.0);
            bv.fill(0.0);
            continue;
        }
        let len = len2.sqrt();
        let nn = (d / len).to_array();
        let dv = (v[ia] - v[ib]).to_array();
        let r = dv[0] * nn[0] + dv[1] * nn[1] + dv[2] * nn[2];
        let c = 1.0 - sp.rest_length / len;
        let kd_l = sp.damping / len;
        for i in 0..3 {
            for j in 0..3 {
                let delta = if i == j { 1.0 } else { 0.0 };
                let nij = nn[i] * nn[j];
                let elastic = -sp.stiffness * (nij + c * (delta - nij));
                let damp_x = -kd_l * (nn[i] * dv[j] + r * (delta - 2.0 * nij));
                bx[3 * i + j] = elastic + damp_x;
                bv[3 * i + j] = -sp.damping * nij;
            }
        }
    }
}

/// Numbers cached per spring by [`prepare`]: the two particle indices (as `f64` bit patterns),
/// the unit direction n and the two coefficients of `B = −p n nᵀ − q I`.
pub const CACHE_PER_SPRING: usize = 7;

/// Caches, for every spring, the block `B = α K_s + β D_s = −p n nᵀ − q I` with
/// `p = α ks (1 − c) + β kd`, `q = α ks c`, `c = 1 − L/l` (the symmetric modes only; `Exact`
/// returns false). After this a product costs one pass over the cache without square roots.
#[allow(clippy::too_many_arguments)]
pub fn prepare(
    model: &Model,
    x: &[DVec3],
    alpha: f64,
    beta: f64,
    mode: JacobianMode,
    cache: &mut Vec<f64>,
) -> bool {
    if mode == JacobianMode::Exact {
        return false;
    }
    let springs = model.springs();
    cache.resize(CACHE_PER_SPRING * springs.len(), 0.0);
    for (sp, c) in springs.iter().zip(cache.chunks_exact_mut(CACHE_PER_SPRING)) {
        c[0] = f64::from_bits(sp.a as u64);
        c[1] = f64::from_bits(sp.b as u64);
        let d = x[sp.a as usize] - x[sp.b as usize];
        let len2 = d.length_squared();
        if len2 < COINCIDENT_LEN2 {
            c[2..].fill(0.0);
            continue;
        }
        let len = len2.sqrt();
        let nn = d / len;
        let mut t = 1.0 - sp.rest_length / len;
        if mode == JacobianMode::Definite {
            t = t.max(0.0);
        }
        c[2] = nn.x;
        c[3] = nn.y;
        c[4] = nn.z;
        c[5] = alpha * sp.stiffness * (1.0 - t) + beta * sp.damping;
        c[6] = alpha * sp.stiffness * t;
    }
    true
}

/// `out = (α ∂F/∂x + β ∂F/∂v) u` from a [`prepare`]d cache (same α, β for the per-particle
/// drag and mouse terms).
///
/// Springs that share their first particle come one after another in the presets (each
/// particle's links are listed together), so that particle's sum is kept in registers until the
/// first particle changes: one store per run instead of one per spring.
pub fn apply_prepared(
    model: &Model,
    ext: &ExternalForces,
    alpha: f64,
    beta: f64,
    cache: &[f64],
    u: &[DVec3],
    out: &mut [DVec3],
) {
    let n = model.len();
    assert!(u.len() == n && out.len() == n, "sizes differ");
    assert_eq!(cache.len(), CACHE_PER_SPRING * model.springs().len(), "cache not prepared for this model");
    let drag = model.env().drag;
    for (o, &ui) in out.iter_mut().zip(u) {
        *o = -beta * drag * ui;
    }
    if let Some(mouse) = &ext.mouse {
        for &i in &mouse.particles {
            if let Some(o) = out.get_mut(i as usize) {
                *o -= alpha * mouse.stiffness * u[i as usize];
            }
        }
    }
    let up = u.as_ptr();
    let op = out.as_mut_ptr();
    let mut cur = usize::MAX;
    let mut ua = DVec3::ZERO;
    let mut acc = DVec3::ZERO;
    for c in cache.chunks_exact(CACHE_PER_SPRING) {
        let ia = c[0].to_bits() as usize;
        let ib = c[1].to_bits() as usize;
        assert!(ia < n && ib < n, "cache indices out of range");
        // SAFETY: just checked against n, the length of `u` and `out`.
        unsafe {
            if ia != cur {
                if cur != usize::MAX {
                    *op.add(cur) += acc;
                }
                cur = ia;
                ua = *up.add(ia);
                acc = DVec3::ZERO;
            }
            let du = ua - *up.add(ib);
            let nn = DVec3::new(c[2], c[3], c[4]);
            let b = -(c[5] * nn.dot(du)) * nn - c[6] * du;
            acc += b;
            *op.add(ib) -= b;
        }
    }
    if cur != usize::MAX {
        // SAFETY: `cur` was checked against n.
        unsafe { *op.add(cur) += acc };
    }
}
