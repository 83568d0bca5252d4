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

impl Row {
    /// A material's row at substeps of `hs` (s).
    fn of(m: &crate::model::Material, hs: f64) -> Row {
        let gamma = m.damping / (m.stiffness * hs);
        Row {
            rest_length: m.rest_length,
            alpha: 1.0 / (m.stiffness * hs * hs),
            gamma,
            one_gamma: 1.0 + gamma,
            active: m.stiffness > 0.0,
        }
    }
}

impl Integrator for Xpbd {
    built_in!(Method::Xpbd);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let sys = constraints(sys, Method::Xpbd)?;
        let hs = h / control.substeps.max(1) as f64;
        // The same expressions the paper's sweep evaluates per spring, once per row.
        self.rows.clear();
        self.rows.extend(sys.springs().materials().iter().map(|m| Row::of(m, hs)));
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
    let mut quads = springs.chunks_exact(4);
    let mut done = 0;
    for quad in &mut quads {
        let at = shared.from(done);
        quad_avx::<JACOBI>(quad.try_into().expect("four"), rows, w, prev, at).apply(at);
        done += 4;
    }
    project_colour::<JACOBI>(quads.remainder(), rows, w, prev, shared.from(done));
}

/// [`project_four`]'s arithmetic in AVX registers, written out: the same IEEE operations in the
/// same order (so the same bits), which the compiler did not vectorise from the lanes' arrays.
/// Returns the projections for [`Quad::apply`].
///
/// # Safety
/// As [`project_colour`]; the CPU supports AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[inline]
unsafe fn quad_avx<const JACOBI: bool>(
    s: &[ColouredSpring; 4],
    rows: &[Row],
    (inv_mass, split): (&[f64], &[f64]),
    prev: &[[f64; 3]],
    shared: Shared,
) -> Quad {
    use std::arch::x86_64::*;
    let x = shared.x;
    let m = [0, 1, 2, 3].map(|l| rows[s[l].material as usize]);
    let (ia, ib) = ([0, 1, 2, 3].map(|l| s[l].a as usize), [0, 1, 2, 3].map(|l| s[l].b as usize));
    // Each lane's value loaded into its place of a register.
    macro_rules! lanes {
        ($q:expr, $i:expr) => {
            _mm256_set_pd($q($i[3]), $q($i[2]), $q($i[1]), $q($i[0]))
        };
    }
    macro_rules! field {
        ($f:ident) => {
            _mm256_set_pd(m[3].$f, m[2].$f, m[1].$f, m[0].$f)
        };
    }
    let (wa, wb) = (
        [0, 1, 2, 3].map(|l| *inv_mass.get_unchecked(ia[l])),
        [0, 1, 2, 3].map(|l| *inv_mass.get_unchecked(ib[l])),
    );
    let mass = if JACOBI {
        _mm256_add_pd(
            lanes!(|i: usize| *split.get_unchecked(i), ia),
            lanes!(|i: usize| *split.get_unchecked(i), ib),
        )
    } else {
        _mm256_add_pd(_mm256_loadu_pd(wa.as_ptr()), _mm256_loadu_pd(wb.as_ptr()))
    };
    let lambda = _mm256_loadu_pd(shared.lambda.cast_const());
    let (mut d, mut mv) = ([_mm256_setzero_pd(); 3], [_mm256_setzero_pd(); 3]);
    for k in 0..3 {
        let (qa, qb) = (lanes!(|i: usize| (*x.add(i))[k], ia), lanes!(|i: usize| (*x.add(i))[k], ib));
        let (ra, rb) = (
            lanes!(|i: usize| prev.get_unchecked(i)[k], ia),
            lanes!(|i: usize| prev.get_unchecked(i)[k], ib),
        );
        d[k] = _mm256_sub_pd(qa, qb);
        mv[k] = _mm256_sub_pd(_mm256_sub_pd(qa, ra), _mm256_sub_pd(qb, rb));
    }
    let len2 = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(d[0], d[0]), _mm256_mul_pd(d[1], d[1])),
        _mm256_mul_pd(d[2], d[2]),
    );
    let len = _mm256_sqrt_pd(len2);
    let inv = _mm256_div_pd(_mm256_set1_pd(1.0), len);
    let mut n = [[0.0; 4]; 3];
    let mut nv = [_mm256_setzero_pd(); 3];
    for k in 0..3 {
        nv[k] = _mm256_mul_pd(d[k], inv);
        _mm256_storeu_pd(n[k].as_mut_ptr(), nv[k]);
    }
    let dot = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(nv[0], mv[0]), _mm256_mul_pd(nv[1], mv[1])),
        _mm256_mul_pd(nv[2], mv[2]),
    );
    let c = _mm256_sub_pd(len, field!(rest_length));
    // −c: the sign flipped, as the scalar negation does.
    let minus_c = _mm256_xor_pd(c, _mm256_set1_pd(-0.0));
    let alpha = field!(alpha);
    let num = _mm256_sub_pd(
        _mm256_sub_pd(minus_c, _mm256_mul_pd(alpha, lambda)),
        _mm256_mul_pd(field!(gamma), dot),
    );
    let den = _mm256_add_pd(_mm256_mul_pd(field!(one_gamma), mass), alpha);
    let mut q = Quad {
        n,
        ia,
        ib,
        wa,
        wb,
        dl: [0.0; 4],
        len: [0.0; 4],
        lambda: [0.0; 4],
        active: m.map(|m| m.active),
    };
    _mm256_storeu_pd(q.dl.as_mut_ptr(), _mm256_div_pd(num, den));
    _mm256_storeu_pd(q.len.as_mut_ptr(), len);
    _mm256_storeu_pd(q.lambda.as_mut_ptr(), lambda);
    q
}

/// Four springs' projections, computed ([`project_four`], [`quad_avx`]) and not yet applied.
struct Quad {
    n: [[f64; 4]; 3],
    ia: [usize; 4],
    ib: [usize; 4],
    wa: [f64; 4],
    wb: [f64; 4],
    dl: [f64; 4],
    len: [f64; 4],
    lambda: [f64; 4],
    active: [bool; 4],
}

impl Quad {
    /// The corrections `± w Δλ n` and the multipliers `λ + Δλ`, where a spring takes part.
    ///
    /// # Safety
    /// As [`project_colour`], `shared.lambda` at the quad's first multiplier.
    #[inline(always)]
    unsafe fn apply(&self, shared: Shared) {
        let Quad { n, ia, ib, wa, wb, dl, len, lambda, active } = self;
        for l in 0..4 {
            if !(active[l] && wa[l] + wb[l] > 0.0 && len[l] >= 1e-12) {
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
    let mut active = [false; 4];
    for l in 0..4 {
        active[l] = m[l].active;
    }
    Quad { n, ia, ib, wa, wb, dl, len, lambda, active }.apply(shared)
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

#[cfg(test)]
mod tests {
    //! The coloured sweeps' lanes (and their AVX copy, two quads at a time) make each spring's
    //! projection with the operations of one spring at a time, in the same order: the same bits,
    //! coincident ends and pinned springs included.
    use super::*;

    #[test]
    fn the_lanes_give_the_one_spring_at_a_time_bits() {
        let world = crate::presets::preset("jello-5").expect("preset").world("jello-5").expect("valid");
        let model = world.model();
        let colours = model.spring_colours();
        let rows: Vec<Row> = model.springs().materials().iter().map(|m| Row::of(m, 0.01 / 20.0)).collect();
        let points = model.inv_mass().len();
        // A particle pinned (its springs project nothing when both ends are pinned), positions
        // moved by an integer hash, one spring's ends made to coincide.
        let mut inv_mass = model.inv_mass().to_vec();
        inv_mass[0] = 0.0;
        let jiggle = |i: usize, k: u64| ((i as u64 * 2_654_435_761 + k) % 10_007) as f64 * 1e-5;
        let prev: Vec<[f64; 3]> =
            world.state().x().iter().enumerate().map(|(i, p)| [p.x, p.y + jiggle(i, 1), p.z]).collect();
        let mut x0: Vec<[f64; 3]> =
            prev.iter().enumerate().map(|(i, p)| [p[0] + jiggle(i, 2), p[1], p[2] - jiggle(i, 3)]).collect();
        let first = colours.colour(0)[5];
        x0[first.b as usize] = x0[first.a as usize];
        let split: Vec<f64> =
            inv_mass.iter().zip(colours.degree()).map(|(&w, &n)| n as f64 * w / 1.5).collect();
        let lambda0: Vec<f64> = (0..model.springs().len()).map(|i| -jiggle(i, 4) * 1e-3).collect();
        for jacobi in [false, true] {
            let run = |lanes: bool| {
                let (mut x, mut sums, mut lambda) = (x0.clone(), vec![[0.0; 3]; points], lambda0.clone());
                let out: *mut [f64; 3] = if jacobi { sums.as_mut_ptr() } else { x.as_mut_ptr() };
                let shared = Shared { x: x.as_ptr(), out, lambda: lambda.as_mut_ptr() };
                let w = (&inv_mass[..], &split[..]);
                let mut start = 0;
                for c in 0..colours.colours() {
                    let springs = colours.colour(c);
                    // SAFETY: every end is a particle of the model; one multiplier per spring.
                    unsafe {
                        let shared = shared.from(start);
                        match (lanes, jacobi) {
                            (true, false) => project_range::<false>(springs, &rows, w, &prev, shared),
                            (true, true) => project_range::<true>(springs, &rows, w, &prev, shared),
                            (false, false) => project_colour::<false>(springs, &rows, w, &prev, shared),
                            (false, true) => project_colour::<true>(springs, &rows, w, &prev, shared),
                        }
                    }
                    start += springs.len();
                }
                (x, sums, lambda)
            };
            let (lanes, one) = (run(true), run(false));
            let bits = |v: &[[f64; 3]]| v.iter().flatten().map(|f| f.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&lanes.0), bits(&one.0), "jacobi {jacobi}: positions");
            assert_eq!(bits(&lanes.1), bits(&one.1), "jacobi {jacobi}: sums");
            assert!(lanes.2.iter().zip(&one.2).all(|(a, b)| a.to_bits() == b.to_bits()), "jacobi {jacobi}");
            // And the sweep did something.
            assert!(lanes.2 != lambda0, "jacobi {jacobi}: no multiplier moved");
        }
    }
}
