//! Projective dynamics for mass–spring systems: Liu, Bargteil, O'Brien & Kavan, "Fast Simulation
//! of Mass-Spring Systems" (SIGGRAPH Asia 2013, ACM TOG 32(6) 214). Implicit Euler written as a
//! minimisation, `x₁ = argmin ½ h⁻² ‖x − y‖²_M + E(x)` with `y = x₀ + h v₀`, solved by
//! alternating two steps from the inertial guess `x = y + h² M⁻¹ F_ext`:
//!
//! 1. **local**: each spring's current vector `r = x_a − x_b` projected to its rest length,
//!    `d = L r/|r|` (the spring's energy `½ ks (|r| − L)²` is `min_{|d| = L} ½ ks |r − d|²`);
//! 2. **global**: `(M/h² + L) x = M y/h² + F_ext + J d`, with `L = Σ ks Aᵢ Aᵢᵀ` (Aᵢ the spring's
//!    incidence vector) and `J d = Σ ks Aᵢ dᵢ`. The matrix is the same for x, y and z and does
//!    not depend on the state: it is factorised once by a sparse Cholesky (faer's simplicial
//!    `LLᵀ` with an AMD ordering), and each iteration is one triangular solve pair with three
//!    right-hand sides, done together as four-lane rows ([`Lower`]).
//!
//! Each iteration lowers the implicit-Euler objective (both steps minimise it over their own
//! variables), so the iteration converges to backward Euler's solution:
//! [`crate::ode::StepControl::projective_iterations`] (default 10) is the knob between a cheap
//! approximation and `implicit-euler` solved to convergence.
//!
//! - **Damping** (the same material as under every method: the spring's dashpot
//!   `−kd (n·Δv) n` along its direction n, kd in N·s/m): backward Euler's dashpot at the new
//!   state, `−(kd/h) n nᵀ (r − r₀)`, is split as `(kd/h) Aᵢ Aᵢᵀ` in the constant matrix (so
//!   `L = Σ (ks + kd/h) Aᵢ Aᵢᵀ`) and the remainder `(kd/h)(I − n nᵀ)(r − r₀)` on the right-hand
//!   side at the current iterate, with n the local step's direction. The matrix part dominates the
//!   true damping (it damps transverse motion as well), so this splitting converges for every
//!   kd, and at convergence it is backward Euler's dashpot exactly. With few iterations the
//!   dashpot is approximated: transverse relative motion is damped too, less with every iteration.
//! - **Other forces** (gravity, drag, the user force, the mouse spring) are evaluated at the
//!   current iterate (`x`, `v = (x − x₀)/h`), so at convergence they are implicit too; drag's and
//!   the mouse spring's contribution to the iteration's contraction is `drag · h/m` and
//!   `ks_mouse h²/m`, small at game steps.
//! - **Pinned particles** (inverse mass 0) are eliminated: they move on with their velocity
//!   (`x₁ = x₀ + h v₀`, the same as under every method), and their springs' coupling goes to the
//!   right-hand side.
//! - **Walls** are met after the iterations, once a step, as the substepping solvers meet them
//!   once a substep ([`DistanceConstraints::contacts`]: projection, restitution threshold,
//!   push-out cap, friction): the world does not cut the step at a contact, which would change
//!   `h` and so force a refactorisation at every bounce.
//! - Order 1 (backward Euler's, once the iterations converge). Stability: unconditionally stable
//!   for the springs at any iteration count (every iteration lowers a bounded-below objective);
//!   like implicit Euler it damps, ∝ hω.
//! - Cost per step: per iteration one pass over the springs and the particles and a sparse
//!   forward and backward substitution with three right-hand sides (`≈ 12 nnz(L)` flops); no
//!   force evaluation besides the world's `f0` at the step's start (counted as the one
//!   evaluation). The factorisation (assembly, AMD ordering, symbolic and numeric `LLᵀ`) is paid
//!   only when what the matrix depends on changes — the springs' ends, ks, kd, the masses, the
//!   pins or h — which each step checks by comparing them with the factorisation's copy (a pass
//!   over springs and particles). Only a refactorisation allocates; it is counted in
//!   [`crate::ode::StepReport::factorizations`].
//!
//! The simplicial factorisation and the solves are IEEE operations (lane by lane) in a fixed order, so a
//! step gives the same bits natively and in wasm (faer's supernodal path would use the CPU's
//! fused multiply–add).

// Numerical loops index several arrays of one length in step.
#![allow(clippy::needless_range_loop)]

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::simplicial::SymbolicSimplicialCholesky;
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, SparseColMatRef, Triplet};
use faer::{Par, Side};
use glam::DVec3;

use super::{
    DistanceConstraints, Integrator, Method, Ode, Start, StepError, StepReport, StepResult, Workspace,
};
use crate::forces::COINCIDENT_LEN2;

/// Marks a pinned particle in [`Factor::index`].
const PINNED: usize = usize::MAX;

/// Projective dynamics (Liu et al. 2013). Its memory is the factorisation of the global matrix,
/// reused while the model and the step stay the same.
#[derive(Debug, Default)]
pub struct ProjectiveDynamics {
    factor: Option<Factor>,
}

/// What the global matrix depends on (the key), its Cholesky factor and the solve's scratch.
struct Factor {
    /// The step the matrix is for, s.
    h: f64,
    /// The inverse masses it was built from, 1/kg.
    inv_mass: Vec<f64>,
    /// Each spring's ends, ks and kd.
    springs: Vec<(u32, u32, f64, f64)>,
    /// Particle → its row of the factor, in the fill-reducing order ([`PINNED`] for pinned
    /// particles), so the right-hand sides are written where the triangular solves read them.
    index: Vec<usize>,
    /// Each particle's mass, kg (0 for pinned ones).
    mass: Vec<f64>,
    /// The Cholesky factor `L`, laid out for the solves.
    lower: Lower,
    /// Right-hand sides, then solutions: one row of (x, y, z) per row of the factor.
    rhs: Vec<Row>,
}

/// The Cholesky factor `L` (lower triangular, by columns) as the solves stream it: each column's
/// entries below the diagonal (32-bit rows beside their values) and the reciprocal of its
/// diagonal. faer factorises; the solves are written here because each iteration's two
/// triangular solves are most of a step, and with the three coordinates of a row padded to four
/// lanes ([`Row`]) each entry is one vector operation instead of three scalar ones. They do
/// faer's operations in faer's order (the reciprocal of the diagonal multiplied, the backward
/// sums from a column's last entry), so the bits are faer's.
struct Lower {
    /// Column j's entries are `rows[start[j]..start[j + 1]]`.
    start: Vec<u32>,
    rows: Vec<u32>,
    values: Vec<f64>,
    /// `1 / L[j][j]`.
    inv_diag: Vec<f64>,
}

/// One row of the three right-hand sides (x, y, z) and a pad lane, kept 0.
type Row = [f64; 4];

impl Lower {
    /// Copies faer's simplicial factor; `None` if it has more entries than 32-bit rows index.
    fn new(symbolic: &SymbolicSimplicialCholesky<usize>, values: &[f64]) -> Option<Lower> {
        let l = SparseColMatRef::<usize, f64>::new(symbolic.factor(), values);
        let n = l.ncols();
        let entries = l.compute_nnz().checked_sub(n)?;
        u32::try_from(entries).ok()?;
        let mut lower = Lower {
            start: Vec::with_capacity(n + 1),
            rows: Vec::with_capacity(entries),
            values: Vec::with_capacity(entries),
            inv_diag: Vec::with_capacity(n),
        };
        for j in 0..n {
            lower.start.push(lower.rows.len() as u32);
            let mut column = l.row_idx_of_col(j).zip(l.val_of_col(j));
            // faer keeps the diagonal first in each column.
            let (i, &d) = column.next()?;
            debug_assert_eq!(i, j);
            lower.inv_diag.push(d.recip());
            for (i, &v) in column {
                lower.rows.push(i as u32);
                lower.values.push(v);
            }
        }
        lower.start.push(lower.rows.len() as u32);
        Some(lower)
    }

    /// Solves `L Lᵀ x = b` for the rows `x` (one per row of the factor), in place.
    fn solve(&self, x: &mut [Row]) {
        let n = self.inv_diag.len();
        assert_eq!(x.len(), n);
        let column = |j: usize| {
            let range = self.start[j] as usize..self.start[j + 1] as usize;
            self.rows[range.clone()].iter().zip(&self.values[range])
        };
        // L y = b, by columns: y_j is final once the columns before it are subtracted.
        for j in 0..n {
            let d = self.inv_diag[j];
            let y = x[j].map(|b| b * d);
            x[j] = y;
            for (&i, &l) in column(j) {
                let xi = &mut x[i as usize];
                for k in 0..4 {
                    xi[k] -= l * y[k];
                }
            }
        }
        // Lᵀ x = y, by columns from the last: x_j = (y_j − Σᵢ L_ij x_i) / L_jj.
        for j in (0..n).rev() {
            let mut sum = [0.0; 4];
            for (&i, &l) in column(j).rev() {
                let xi = &x[i as usize];
                for k in 0..4 {
                    sum[k] += l * xi[k];
                }
            }
            let d = self.inv_diag[j];
            for k in 0..4 {
                x[j][k] = (x[j][k] - sum[k]) * d;
            }
        }
    }
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factor").field("h", &self.h).field("rows", &self.rhs.len()).finish()
    }
}

impl Factor {
    /// True when the factorisation was made for these springs, masses and step.
    fn fits(&self, sys: &dyn DistanceConstraints, h: f64) -> bool {
        self.h == h
            && self.inv_mass == sys.inverse_masses()
            && self.springs.len() == sys.springs().len()
            && self
                .springs
                .iter()
                .zip(sys.springs())
                .all(|(&(a, b, ks, kd), s)| a == s.a && b == s.b && ks == s.stiffness && kd == s.damping)
    }

    /// Assembles `M/h² + Σ (ks + kd/h) Aᵢ Aᵢᵀ` on the free particles and factorises it. `None`
    /// when that fails (it is positive definite for every valid model; a non-finite entry fails).
    fn new(sys: &dyn DistanceConstraints, h: f64) -> Option<Factor> {
        let w = sys.inverse_masses();
        let mut index = vec![PINNED; w.len()];
        let mut rows = 0;
        for (i, &wi) in w.iter().enumerate() {
            if wi > 0.0 {
                index[i] = rows;
                rows += 1;
            }
        }
        let mut triplets = Vec::with_capacity(rows + 3 * sys.springs().len());
        for (i, &wi) in w.iter().enumerate() {
            if wi > 0.0 {
                triplets.push(Triplet::new(index[i], index[i], 1.0 / (wi * h * h)));
            }
        }
        for s in sys.springs() {
            // ks + kd/h, N/m, as the step computes it.
            let c = s.stiffness + s.damping * (1.0 / h);
            let (a, b) = (index[s.a as usize], index[s.b as usize]);
            for end in [a, b] {
                if end != PINNED {
                    triplets.push(Triplet::new(end, end, c));
                }
            }
            if a != PINNED && b != PINNED {
                // The upper triangle only (row ≤ column): faer's Cholesky reads that side.
                triplets.push(Triplet::new(a.min(b), a.max(b), -c));
            }
        }
        let matrix = SparseColMat::<usize, f64>::try_new_from_triplets(rows, rows, &triplets).ok()?;
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: SupernodalThreshold::FORCE_SIMPLICIAL,
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(matrix.symbolic(), Side::Upper, SymmetricOrdering::Amd, params)
                .ok()?;
        let mut values = vec![0.0; symbolic.len_val()];
        let mut stack =
            MemBuffer::new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()));
        symbolic
            .factorize_numeric_llt(
                &mut values,
                matrix.as_ref(),
                Side::Upper,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut stack),
                Default::default(),
            )
            .ok()?;
        let SymbolicCholeskyRaw::Simplicial(simplicial) = symbolic.raw() else {
            return None;
        };
        let lower = Lower::new(simplicial, &values)?;
        // Row r of the matrix is row inv[r] of the factor, where the solves read it.
        if let Some(perm) = symbolic.perm() {
            let inv = perm.arrays().1;
            for row in index.iter_mut().filter(|r| **r != PINNED) {
                *row = inv[*row];
            }
        }
        let springs = sys.springs().iter().map(|s| (s.a, s.b, s.stiffness, s.damping)).collect();
        let mass = w.iter().map(|&wi| if wi > 0.0 { 1.0 / wi } else { 0.0 }).collect();
        Some(Factor { h, inv_mass: w.to_vec(), springs, index, mass, lower, rhs: vec![[0.0; 4]; rows] })
    }

    /// Solves the global system for the right-hand sides in `rhs`, in place (already in the
    /// factor's order: a forward and a backward substitution, which allocate nothing).
    fn solve(&mut self) {
        self.lower.solve(&mut self.rhs);
    }
}

impl ProjectiveDynamics {
    /// Makes sure the factorisation fits the system and the step `h` (s), factorising anew when
    /// it does not (what every step does first; public for benchmarks, which time it alone).
    /// True when it factorised; `t` (s) only labels a failure.
    pub fn prepare(&mut self, sys: &dyn DistanceConstraints, h: f64, t: f64) -> Result<bool, StepError> {
        if self.factor.as_ref().is_some_and(|f| f.fits(sys, h)) {
            return Ok(false);
        }
        self.factor = Factor::new(sys, h);
        match self.factor {
            Some(_) => Ok(true),
            // The model's checks (masses > 0, ks and kd ≥ 0) make the matrix positive definite;
            // only an overflow (a step so small that M/h² is not finite) can end here.
            None => {
                Err(StepError::SolverFailed { t, iterations: 0, residual: f64::INFINITY, tolerance: 0.0 })
            }
        }
    }
}

impl ProjectiveDynamics {
    /// The rows of the factorised matrix (free particles) and the stored entries of its
    /// Cholesky factor, when factorised.
    pub fn factor_size(&self) -> Option<(usize, usize)> {
        self.factor.as_ref().map(|f| (f.rhs.len(), f.lower.values.len() + f.lower.inv_diag.len()))
    }
}

impl Integrator for ProjectiveDynamics {
    built_in!(Method::ProjectiveDynamics);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, h, control, .. } = at;
        let Some(sys) = sys.second_order().and_then(|s| s.constraints()) else {
            return Err(StepError::NeedsConstraints(Method::ProjectiveDynamics.name()));
        };
        let refactored = self.prepare(sys, h, t)?;
        let factor = self.factor.as_mut().expect("factorised above");
        let half = y.len() / 2;
        let [x0, a, v, inertia] = ws.buffers::<4>(half);
        let (x, v0) = y.split_at_mut(half);
        x0.copy_from_slice(x);
        // The inertial guess x = x₀ + h v₀ + h² a_ext(x₀, v₀) (pinned particles: x₀ + h v₀,
        // where they stay), and M (x₀ + h v₀)/h², the same in every iteration.
        sys.external_accel(t, x0, v0, a);
        let (h2, inv_h) = (h * h, 1.0 / h);
        for i in 0..half {
            let inertial = x0[i] + h * v0[i];
            x[i] = inertial + h2 * a[i];
            inertia[i] = factor.mass[i / 3] * inertial / h2;
        }
        let point = |q: &[f64], i: usize| DVec3::new(q[3 * i], q[3 * i + 1], q[3 * i + 2]);
        for _ in 0..control.projective_iterations.max(1) {
            for i in 0..half {
                v[i] = (x[i] - x0[i]) * inv_h;
            }
            sys.external_accel(t + h, x, v, a);
            // M (x₀ + h v₀)/h² + F_ext on the free rows.
            for (p, &row) in factor.index.iter().enumerate() {
                if row != PINNED {
                    let m = factor.mass[p];
                    for k in 0..3 {
                        factor.rhs[row][k] = inertia[3 * p + k] + m * a[3 * p + k];
                    }
                }
            }
            // Each spring's projection and damping remainder; a pinned end's coupling.
            for s in sys.springs() {
                let (pa, pb) = (s.a as usize, s.b as usize);
                let (ra, rb) = (factor.index[pa], factor.index[pb]);
                if ra == PINNED && rb == PINNED {
                    continue;
                }
                let (xa, xb) = (point(x, pa), point(x, pb));
                let r = xa - xb;
                let len2 = r.length_squared();
                // Coincident ends have no direction: d = r (no elastic force) and no dashpot.
                let (d, n) = if len2 > COINCIDENT_LEN2 {
                    let n = r * (1.0 / len2.sqrt());
                    (s.rest_length * n, n)
                } else {
                    (r, DVec3::ZERO)
                };
                let r0 = point(x0, pa) - point(x0, pb);
                let kdh = s.damping * inv_h;
                let push = s.stiffness * d + kdh * (r - n * n.dot(r - r0));
                let c = s.stiffness + kdh;
                if ra != PINNED {
                    let f = if rb == PINNED { push + c * xb } else { push };
                    for k in 0..3 {
                        factor.rhs[ra][k] += f[k];
                    }
                }
                if rb != PINNED {
                    let f = if ra == PINNED { c * xa - push } else { -push };
                    for k in 0..3 {
                        factor.rhs[rb][k] += f[k];
                    }
                }
            }
            factor.solve();
            for (p, &row) in factor.index.iter().enumerate() {
                if row != PINNED {
                    x[3 * p..3 * p + 3].copy_from_slice(&factor.rhs[row][..3]);
                }
            }
        }
        for i in 0..half {
            v0[i] = (x[i] - x0[i]) * inv_h;
        }
        // The walls, once a step, as the substepping solvers meet them once a substep: the
        // step's own velocity carried the points in (`a` is free again: its copy is the one
        // `contacts` reads).
        a.copy_from_slice(v0);
        sys.contacts(x, v0, x0, a, h, control);
        Ok(StepReport {
            solver_iterations: control.projective_iterations.max(1),
            factorizations: refactored as u32,
            ..StepReport::fixed(h)
        })
    }
}
