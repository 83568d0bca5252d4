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
//! 2. sweeps the springs ([`StepControl::constraint_iterations`] times), with `α̃ = α/hₛ²`,
//!    `γ = α̃ β̃ / hₛ = α β / hₛ` (β̃ = hₛ² β) and the multiplier λ of each spring (0 at the
//!    substep's start):
//!    `Δλ = (−C − α̃ λ − γ ∇C·(x − xₚ)) / ((1 + γ)(w_a + w_b) + α̃)` (the paper's eq. 26),
//!    `λ ← λ + Δλ`, `x_a ← x_a + w_a Δλ n`, `x_b ← x_b − w_b Δλ n`;
//! 3. takes the velocity from the motion: `v = (x − xₚ)/hₛ`.
//!
//! The sweep of step 2 is [`StepControl::constraint_solver`](crate::ode::StepControl::constraint_solver)'s:
//!
//! - [`ConstraintSolver::GaussSeidel`] (the default): every spring in the model's order, each
//!   from the positions the one before left — the paper's sweep. A serial chain: consecutive
//!   springs share particles, so each projection waits for the previous one's stores.
//! - [`ConstraintSolver::ColouredGaussSeidel`]: the same projection, colour by colour
//!   ([`crate::model::SpringColours`]: no two springs of a colour share a particle, greedy
//!   colouring in the model's order, made once when the springs change). A colour's projections
//!   are independent, so the processor overlaps them and the workers share them
//!   ([`DistanceConstraints::for_spring_chunks`]); the bits do not depend on the thread count.
//!   Another order of the same Gauss–Seidel iteration: the same fixed point, other bits than
//!   the in-order sweep's (a rate of convergence of its own; Jolt's soft bodies group their
//!   edges the same way, `SoftBodySharedSettings::Optimize`). It multiplies by `1/|d|` where
//!   the in-order sweep divides by `|d|` three times. Four springs of a colour go through
//!   lanes (an AVX copy when the CPU has it), the same arithmetic in the same order, so the
//!   same bits on every path.
//! - [`ConstraintSolver::Jacobi`]: every spring from the positions at the sweep's start; the
//!   corrections `w_a Δλ n` are summed per particle and added at its end. Alone that
//!   overshoots (a particle takes the full correction of each of its n springs), so each
//!   particle's mass is split among its springs (Tonge, Benevolenski & Voroshilov 2012, "Mass
//!   splitting for jitter-free parallel rigid body simulation") and the split part
//!   over-relaxed by ω ([`StepControl::jacobi_relaxation`](crate::ode::StepControl::jacobi_relaxation), default 1.5): the denominator is
//!   `(1 + γ)(n_a w_a + n_b w_b)/ω + α̃`. For rigid springs with the same n at both ends that
//!   is Macklin, Müller, Chentanez & Kim 2014 ("Unified Particle Physics for Real-Time
//!   Applications", §4.2, constraint averaging: `ω/n` of each correction); unlike averaging the
//!   positions alone it leaves λ and x consistent, so the compliance term α̃ keeps each spring's
//!   own stiffness (a hanging mass stretches `m g α`, up to `O(hₛ² g)`). Convergent for
//!   0 < ω < 2 (Gershgorin: the split masses bound the sweep's largest eigenvalue by 1), slower
//!   per sweep than Gauss–Seidel (a correction crosses one spring per sweep). Swept colour by
//!   colour for a fixed summation order (the same bits for every thread count).
//!
//! - Order 1 (each substep is a symplectic-Euler prediction and an implicit-Euler-like
//!   projection); with one sweep per substep the error falls with the substep count, the Small
//!   Steps regime.
//! - Stability: unconditionally stable for the springs (the compliance term keeps each
//!   projection bounded whatever ks or h); the explicit prediction of the other forces is
//!   symplectic Euler's. Like implicit Euler it damps the stiffest modes at large substeps.
//! - Cost per step: `n × iterations` sweeps over the springs (each a square root, two or four
//!   divisions and a few dozen flops, no force evaluation) and `n` evaluations of the non-spring
//!   accelerations; the world's own force pass at the start of the step (for the audit and the
//!   contact prediction) is the one evaluation counted. The per-spring constants (`α̃`, `γ`,
//!   `1 + γ`, the rest length) are computed once per step for each row of the model's constants
//!   table, not per spring. Nothing is allocated in a step of the particle world once the
//!   scratch has grown (it keeps the colours; a system that keeps none has them made again at
//!   every step). Measured rates on jello-20 are in `docs/game-solvers.md`.
//!
//! The world box, restitution and friction act inside every substep
//! ([`crate::collide::substep_contacts`]: no time-of-contact search, a restitution threshold
//! against jitter, a push-out speed cap); the energy audit watches it like any other method.

use glam::DVec3;

use super::position_based::{constraints, point, substeps};
use super::{
    ConstraintSolver, DistanceConstraints, Integrator, Method, Ode, Start, StepReport, StepResult, Workspace,
};
use crate::model::{ColouredSpring, SpringColours, Springs};

/// Springs per unit of work handed to a worker within a colour.
const CHUNK_SPRINGS: usize = 2048;
/// Points per unit of work of the Jacobi sweep's closing pass.
const CHUNK_POINTS: usize = 4096;

/// XPBD with substeps. The multipliers live for one substep; the last substep's, as elastic
/// tensions (−λ/hₛ² less the damping term, N), are kept for [`Integrator::constraint_forces`]
/// (grown when the spring count changes, reused otherwise). The rest is scratch, grown once:
/// each row of constants at the step's substep, the Jacobi sweep's split masses and sums, and
/// colours for a system that keeps none.
#[derive(Clone, Debug, Default)]
pub struct Xpbd {
    tensions: Vec<f64>,
    rows: Vec<Row>,
    split: Vec<f64>,
    sums: Vec<f64>,
    colours: SpringColours,
}

/// A row of the model's spring constants at one substep of `hₛ`, for the sweeps.
#[derive(Clone, Copy, Debug, Default)]
struct Row {
    rest_length: f64,
    /// α̃ = 1/(ks hₛ²).
    alpha: f64,
    /// γ = kd/(ks hₛ).
    gamma: f64,
    /// 1 + γ.
    one_gamma: f64,
    /// ks > 0 (a spring of ks = 0 is skipped).
    active: bool,
}

impl Integrator for Xpbd {
    built_in!(Method::Xpbd);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let sys = constraints(sys, Method::Xpbd)?;
        let hs = h / control.substeps.max(1) as f64;
        // The same expressions the paper's sweep evaluates per spring, once per row.
        self.rows.clear();
        self.rows.extend(sys.springs().materials().iter().map(|m| {
            let gamma = m.damping / (m.stiffness * hs);
            Row {
                rest_length: m.rest_length,
                alpha: 1.0 / (m.stiffness * hs * hs),
                gamma,
                one_gamma: 1.0 + gamma,
                active: m.stiffness > 0.0,
            }
        }));
        let solver = control.constraint_solver;
        if solver != ConstraintSolver::GaussSeidel && sys.spring_colours().is_none() {
            self.colours.rebuild(sys.springs(), sys.inverse_masses().len());
        }
        if solver == ConstraintSolver::Jacobi {
            let degree = sys.spring_colours().unwrap_or(&self.colours).degree();
            let omega = control.jacobi_relaxation;
            self.split.clear();
            self.split.extend(sys.inverse_masses().iter().zip(degree).map(|(&w, &n)| n as f64 * w / omega));
            self.sums.clear();
            self.sums.resize(y.len() / 2, 0.0);
        }
        let Xpbd { tensions, rows, split, sums, colours } = self;
        let (rows, split, sums, own) = (&rows[..], &split[..], &mut sums[..], &*colours);
        let sweep = |sys: &dyn DistanceConstraints,
                     _hs: f64,
                     x: &mut [f64],
                     prev: &[f64],
                     lambda: &mut [f64]| {
            let colours = sys.spring_colours().unwrap_or(own);
            match solver {
                ConstraintSolver::GaussSeidel => {
                    project(sys.springs(), rows, sys.inverse_masses(), x, prev, lambda)
                }
                ConstraintSolver::ColouredGaussSeidel => coloured::<false>(
                    sys,
                    colours,
                    rows,
                    (sys.inverse_masses(), &[]),
                    x,
                    prev,
                    lambda,
                    &mut [],
                ),
                ConstraintSolver::Jacobi => {
                    coloured::<true>(sys, colours, rows, (sys.inverse_masses(), split), x, prev, lambda, sums)
                }
            }
        };
        substeps(sys, y, t, h, control, ws, sweep, |sys, hs, x, prev, lambda| {
            // The elastic part of each multiplier's force: −λ/hₛ² less the Rayleigh damping
            // term kd ∇C·(x − xₚ)/hₛ (at convergence exactly ks C).
            let springs = sys.springs();
            tensions.resize(springs.len(), 0.0);
            let tension = |s: crate::model::Spring, l: f64| {
                let (ia, ib) = (s.a as usize, s.b as usize);
                let d = point(x, ia) - point(x, ib);
                let moved = (point(x, ia) - point(prev, ia)) - (point(x, ib) - point(prev, ib));
                let rate = if d.length() > 1e-12 { d.normalize().dot(moved) / hs } else { 0.0 };
                -l / (hs * hs) - s.damping * rate
            };
            if solver == ConstraintSolver::GaussSeidel {
                for ((f, &l), s) in tensions.iter_mut().zip(lambda).zip(springs) {
                    *f = tension(s, l);
                }
            } else {
                // The coloured sweeps keep their multipliers in colour order.
                let colours = sys.spring_colours().unwrap_or(own);
                for (s, &l) in colours.in_order().zip(lambda) {
                    tensions[s] = tension(springs.get(s), l);
                }
            }
        });
        Ok(StepReport::fixed(h))
    }

    fn constraint_forces(&self) -> Option<&[f64]> {
        Some(&self.tensions)
    }
}

/// One Gauss–Seidel sweep of every spring in the model's order as a compliant, damped distance
/// constraint (the paper's arithmetic, each row's constants computed once).
fn project(
    springs: Springs<'_>,
    rows: &[Row],
    inv_mass: &[f64],
    x: &mut [f64],
    prev: &[f64],
    lambda: &mut [f64],
) {
    let x: &mut [[f64; 3]] = bytemuck::cast_slice_mut(x);
    let prev: &[[f64; 3]] = bytemuck::cast_slice(prev);
    for (s, l) in springs.packed().iter().zip(lambda.iter_mut()) {
        let m = rows[s.material as usize];
        if !m.active {
            continue;
        }
        let (ia, ib) = (s.a as usize, s.b as usize);
        let (wa, wb) = (inv_mass[ia], inv_mass[ib]);
        let (xa, xb) = (DVec3::from_array(x[ia]), DVec3::from_array(x[ib]));
        let d = xa - xb;
        let len = d.length();
        if !(wa + wb > 0.0 && len >= 1e-12) {
            continue;
        }
        let (nrm, c) = (d / len, len - m.rest_length);
        let moved = (xa - DVec3::from_array(prev[ia])) - (xb - DVec3::from_array(prev[ib]));
        let dl = (-c - m.alpha * *l - m.gamma * nrm.dot(moved)) / (m.one_gamma * (wa + wb) + m.alpha);
        *l += dl;
        let (da, db) = (wa * dl * nrm, wb * dl * nrm);
        for k in 0..3 {
            x[ia][k] += da[k];
            x[ib][k] -= db[k];
        }
    }
}

/// Raw views of the buffers a colour's workers share: a colour's springs touch disjoint
/// particles and have distinct indices, so no two workers touch the same element.
#[derive(Clone, Copy)]
struct Shared {
    /// The positions the projections read.
    x: *const [f64; 3],
    /// The points the corrections go to: the positions (Gauss–Seidel) or the sums (Jacobi).
    out: *mut [f64; 3],
    lambda: *mut f64,
}

impl Shared {
    /// The same buffers with the multipliers from the `k`-th on.
    ///
    /// # Safety
    /// `k` is within the multipliers.
    unsafe fn from(self, k: usize) -> Shared {
        Shared { lambda: self.lambda.add(k), ..self }
    }
}

// SAFETY: see `Shared`; the workers of one colour write disjoint elements and the colours
// follow one another (each `for_spring_chunks` returns when all its work is done).
unsafe impl Send for Shared {}
unsafe impl Sync for Shared {}

/// One sweep colour by colour: coloured Gauss–Seidel (`JACOBI = false`: each correction into
/// the positions at once) or Jacobi (into `sums`, every spring from the sweep's starting
/// positions, the sums added to the positions at the end; `w.1` the split masses
/// `n w / ω`).
#[allow(clippy::too_many_arguments)]
fn coloured<const JACOBI: bool>(
    sys: &dyn DistanceConstraints,
    colours: &SpringColours,
    rows: &[Row],
    w: (&[f64], &[f64]),
    x: &mut [f64],
    prev: &[f64],
    lambda: &mut [f64],
    sums: &mut [f64],
) {
    let points = x.len() / 3;
    // Every spring's ends are below the degree table's length (its colouring indexed them):
    // with every buffer as long, the unchecked accesses below stay in bounds.
    assert!(colours.degree().len() == points && w.0.len() == points && prev.len() == 3 * points);
    assert!(!JACOBI || (w.1.len() == points && sums.len() == 3 * points));
    assert!(lambda.len() >= colours.len());
    let prev: &[[f64; 3]] = bytemuck::cast_slice(prev);
    let x: *mut [f64; 3] = x.as_mut_ptr().cast();
    let out = if JACOBI { sums.as_mut_ptr().cast() } else { x };
    let shared = Shared { x: x.cast_const(), out, lambda: lambda.as_mut_ptr() };
    let mut start = 0;
    for c in 0..colours.colours() {
        let springs = colours.colour(c);
        sys.for_spring_chunks(springs.len(), CHUNK_SPRINGS, &|range| {
            // SAFETY: see `Shared` and the checks above; the multipliers in colour order, the
            // range's from its first spring's place.
            unsafe {
                let shared = shared.from(start + range.start);
                project_range::<JACOBI>(&springs[range], rows, w, prev, shared)
            }
        });
        start += springs.len();
    }
    if JACOBI {
        // The positions as `out`, the sums as `x` (read and cleared).
        let shared = Shared { x: shared.out.cast_const(), out: x, lambda: std::ptr::null_mut() };
        // SAFETY: each point is in one range, every range below `points`.
        sys.for_spring_chunks(points, CHUNK_POINTS, &|range| unsafe { add_sums(shared, range) });
    }
}

/// `x += sums`, `sums = 0` over the points of `range`: `shared.out` the positions, `shared.x`
/// the sums.
///
/// # Safety
/// `range` is within both buffers and no other thread touches its points meanwhile.
unsafe fn add_sums(shared: Shared, range: std::ops::Range<usize>) {
    for i in range {
        let (xi, si) = (&mut *shared.out.add(i), &mut *shared.x.cast_mut().add(i));
        for k in 0..3 {
            xi[k] += si[k];
        }
        *si = [0.0; 3];
    }
}

/// Projects `springs` (see [`project_colour`]) four at a time in lanes ([`project_four`]), the
/// rest one at a time: the same operations in the same order either way, so the same bits
/// whichever path (and whichever instruction set) runs a spring. With AVX the lanes are one
/// register.
///
/// # Safety
/// As [`project_colour`].
unsafe fn project_range<const JACOBI: bool>(
    springs: &[ColouredSpring],
    rows: &[Row],
    w: (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        return project_range_avx::<JACOBI>(springs, rows, w, prev, shared);
    }
    project_range_lanes::<JACOBI>(springs, rows, w, prev, shared)
}

/// [`project_range_lanes`] compiled for AVX.
///
/// # Safety
/// As [`project_colour`]; the CPU supports AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn project_range_avx<const JACOBI: bool>(
    springs: &[ColouredSpring],
    rows: &[Row],
    w: (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) {
    project_range_lanes::<JACOBI>(springs, rows, w, prev, shared)
}

/// # Safety
/// As [`project_colour`].
#[inline(always)]
unsafe fn project_range_lanes<const JACOBI: bool>(
    springs: &[ColouredSpring],
    rows: &[Row],
    w: (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) {
    let mut quads = springs.chunks_exact(4);
    let mut done = 0;
    for quad in &mut quads {
        project_four::<JACOBI>(quad.try_into().expect("four"), rows, w, prev, shared.from(done));
        done += 4;
    }
    project_colour::<JACOBI>(quads.remainder(), rows, w, prev, shared.from(done));
}

/// Four springs of one colour in lanes: [`project_colour`]'s arithmetic, lane by lane.
///
/// # Safety
/// As [`project_colour`].
#[inline(always)]
unsafe fn project_four<const JACOBI: bool>(
    s: &[ColouredSpring; 4],
    rows: &[Row],
    (inv_mass, split): (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) {
    let x = shared.x;
    // Loops over the lanes, no closures or `array::map` (compiled without AVX, they might not
    // inline into the AVX copy).
    let mut m = [Row::default(); 4];
    let (mut ia, mut ib) = ([0usize; 4], [0usize; 4]);
    let (mut xa, mut xb, mut pa, mut pb) = ([[0.0; 4]; 3], [[0.0; 4]; 3], [[0.0; 4]; 3], [[0.0; 4]; 3]);
    let (mut wa, mut wb, mut mass, mut lambda) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    for l in 0..4 {
        m[l] = rows[s[l].material as usize];
        (ia[l], ib[l]) = (s[l].a as usize, s[l].b as usize);
        let (qa, qb) = (*x.add(ia[l]), *x.add(ib[l]));
        let (ra, rb) = (*prev.get_unchecked(ia[l]), *prev.get_unchecked(ib[l]));
        for k in 0..3 {
            (xa[k][l], xb[k][l], pa[k][l], pb[k][l]) = (qa[k], qb[k], ra[k], rb[k]);
        }
        (wa[l], wb[l]) = (*inv_mass.get_unchecked(ia[l]), *inv_mass.get_unchecked(ib[l]));
        mass[l] =
            if JACOBI { *split.get_unchecked(ia[l]) + *split.get_unchecked(ib[l]) } else { wa[l] + wb[l] };
        lambda[l] = *shared.lambda.add(l);
    }
    let (mut d, mut n, mut mv) = ([[0.0; 4]; 3], [[0.0; 4]; 3], [[0.0; 4]; 3]);
    let (mut len, mut inv, mut dot, mut dl) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    for k in 0..3 {
        for l in 0..4 {
            d[k][l] = xa[k][l] - xb[k][l];
            mv[k][l] = (xa[k][l] - pa[k][l]) - (xb[k][l] - pb[k][l]);
        }
    }
    for l in 0..4 {
        len[l] = (d[0][l] * d[0][l] + d[1][l] * d[1][l] + d[2][l] * d[2][l]).sqrt();
        inv[l] = 1.0 / len[l];
    }
    for k in 0..3 {
        for l in 0..4 {
            n[k][l] = d[k][l] * inv[l];
        }
    }
    for l in 0..4 {
        dot[l] = n[0][l] * mv[0][l] + n[1][l] * mv[1][l] + n[2][l] * mv[2][l];
        let c = len[l] - m[l].rest_length;
        dl[l] = (-c - m[l].alpha * lambda[l] - m[l].gamma * dot[l]) / (m[l].one_gamma * mass[l] + m[l].alpha);
    }
    for l in 0..4 {
        if !(m[l].active && wa[l] + wb[l] > 0.0 && len[l] >= 1e-12) {
            continue;
        }
        *shared.lambda.add(l) = lambda[l] + dl[l];
        let (ta, tb) = (wa[l] * dl[l], wb[l] * dl[l]);
        let (oa, ob) = (&mut *shared.out.add(ia[l]), &mut *shared.out.add(ib[l]));
        for k in 0..3 {
            oa[k] += ta * n[k][l];
            ob[k] -= tb * n[k][l];
        }
    }
}

/// Projects `springs`, none of which shares a particle with another (one colour's, or a range
/// of them).
///
/// # Safety
/// Every spring's ends are below the length of `shared.x`, `w.0` (and with `JACOBI`, `w.1`) and
/// `shared.out`; `shared.lambda` holds a multiplier for each of `springs`, in their order; no
/// other thread touches these springs'
/// particles or multipliers in `shared` meanwhile.
#[inline(never)]
unsafe fn project_colour<const JACOBI: bool>(
    springs: &[ColouredSpring],
    rows: &[Row],
    (inv_mass, split): (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) {
    let x = shared.x;
    for (k, s) in springs.iter().enumerate() {
        let m = rows[s.material as usize];
        if !m.active {
            continue;
        }
        let (ia, ib) = (s.a as usize, s.b as usize);
        let (wa, wb) = (*inv_mass.get_unchecked(ia), *inv_mass.get_unchecked(ib));
        let (xa, xb) = (DVec3::from_array(*x.add(ia)), DVec3::from_array(*x.add(ib)));
        let d = xa - xb;
        let len = d.length();
        if !(wa + wb > 0.0 && len >= 1e-12) {
            continue;
        }
        let nrm = d * (1.0 / len);
        let c = len - m.rest_length;
        let moved = (xa - DVec3::from_array(*prev.get_unchecked(ia)))
            - (xb - DVec3::from_array(*prev.get_unchecked(ib)));
        let mass = if JACOBI { *split.get_unchecked(ia) + *split.get_unchecked(ib) } else { wa + wb };
        let l = &mut *shared.lambda.add(k);
        let dl = (-c - m.alpha * *l - m.gamma * nrm.dot(moved)) / (m.one_gamma * mass + m.alpha);
        *l += dl;
        let (da, db) = (wa * dl * nrm, wb * dl * nrm);
        let (oa, ob) = (&mut *shared.out.add(ia), &mut *shared.out.add(ib));
        for k in 0..3 {
            oa[k] += da[k];
            ob[k] -= db[k];
        }
    }
}
