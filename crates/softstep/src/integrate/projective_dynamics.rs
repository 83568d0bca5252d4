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
    /// Particle → its row of the factor, in the fill-reducing order ([`PINNED`] for pinned
    /// particles), so the right-hand sides are written where the triangular solves read them.
    index: Vec<usize>,
    /// Each particle's mass, kg (0 for pinned ones).
    mass: Vec<f64>,
    /// The Cholesky factor `L`, laid out for the solves.
    lower: Lower,
    /// Right-hand sides, then solutions: one row of (x, y, z) per row of the factor.
    rhs: Vec<Row>,
    /// Every spring as the local step reads it, in the model's order (with the matrix's key:
    /// ends, ks and kd).
    local: Vec<LocalSpring>,
}

/// A spring as the local step reads it: its ends, their rows of the factor and its constants.
#[derive(Clone, Copy, Debug)]
struct LocalSpring {
    /// The ends' particles.
    a: u32,
    b: u32,
    /// The ends' rows of the factor ([`PINNED_ROW`] for a pinned end).
    ra: u32,
    rb: u32,
    /// Rest length, m (made the model's every step: the matrix does not depend on it).
    rest: f64,
    /// ks, N/m.
    ks: f64,
    /// kd, N·s/m (the matrix's key).
    kd: f64,
    /// kd/h, N/m.
    kdh: f64,
    /// ks + kd/h, N/m: the spring's weight in the matrix.
    c: f64,
}

/// Marks a pinned end in [`LocalSpring`].
const PINNED_ROW: u32 = u32::MAX;

/// The Cholesky factor `L` as the solves stream it, in supernodes: runs of consecutive columns
/// `j0..j1` whose entries below the run are on the same rows `R` (each column's pattern is the
/// next column's plus that column's own row: faer's simplicial factor, grouped afterwards). A
/// supernode keeps its columns' entries inside the run (a dense lower triangle) and the block of
/// `R` × run row by row, so a row of `R` is read and written once per supernode instead of once
/// per column, and its row index once instead of once per entry.
///
/// faer factorises; the solves are written here because each iteration's two triangular solves
/// are most of a step. The three coordinates of a row are padded to four lanes ([`Row`]), so
/// each entry is one vector operation instead of three scalar ones. Every row receives the same
/// operations in the same order as in faer's column-by-column solves (the reciprocal of the
/// diagonal multiplied, a row's updates by increasing column, the backward sums from a column's
/// last entry), so the bits are faer's.
struct Lower {
    /// Supernode s is the columns `first[s]..first[s + 1]`.
    first: Vec<u32>,
    /// Its rows below the run: `rows[below[s]..below[s + 1]]`.
    below: Vec<u32>,
    rows: Vec<u32>,
    /// Column j's entries inside its run (rows j + 1 .. the run's end) start at `inside[j]`.
    inside: Vec<u32>,
    /// Supernode s's block below the run, row by row (a row's entries by column), starts at
    /// `block[s]`.
    block: Vec<u32>,
    values: Vec<f64>,
    /// `1 / L[j][j]`.
    inv_diag: Vec<f64>,
    /// The backward solve's sums for one supernode's columns.
    sums: Vec<Row>,
}

/// One row of the three right-hand sides (x, y, z) and a pad lane, kept 0.
type Row = [f64; 4];

impl Lower {
    /// Copies faer's simplicial factor into supernodes; `None` if it has more entries than 32-bit
    /// offsets index.
    fn new(symbolic: &SymbolicSimplicialCholesky<usize>, values: &[f64]) -> Option<Lower> {
        let l = SparseColMatRef::<usize, f64>::new(symbolic.factor(), values);
        let n = l.ncols();
        let entries = l.compute_nnz().checked_sub(n)?;
        u32::try_from(entries).ok()?;
        u32::try_from(n).ok()?;
        // faer keeps the diagonal first in each column; the rest is the column's pattern.
        let below_diag = |j: usize| &l.row_idx_of_col_raw(j)[1..];
        let mut first = vec![0u32];
        for j in 1..n {
            let (prev, this) = (below_diag(j - 1), below_diag(j));
            let continues = prev.first() == Some(&j) && prev[1..] == *this;
            if !continues {
                first.push(j as u32);
            }
        }
        first.push(n as u32);
        let mut lower = Lower {
            below: Vec::with_capacity(first.len()),
            rows: Vec::new(),
            inside: Vec::with_capacity(n),
            block: Vec::with_capacity(first.len()),
            values: Vec::with_capacity(entries),
            inv_diag: Vec::with_capacity(n),
            sums: Vec::new(),
            first,
        };
        let mut widest = 0;
        for s in 0..lower.first.len() - 1 {
            let (j0, j1) = (lower.first[s] as usize, lower.first[s + 1] as usize);
            widest = widest.max(j1 - j0);
            for j in j0..j1 {
                let (rows, vals) = (l.row_idx_of_col_raw(j), l.val_of_col(j));
                debug_assert_eq!(rows[0], j);
                lower.inv_diag.push(vals[0].recip());
                lower.inside.push(lower.values.len() as u32);
                lower.values.extend_from_slice(&vals[1..j1 - j]);
            }
            // The rows below the run are the last column's pattern.
            lower.below.push(lower.rows.len() as u32);
            let last = l.row_idx_of_col_raw(j1 - 1);
            lower.rows.extend(last[1..].iter().map(|&i| i as u32));
            lower.block.push(lower.values.len() as u32);
            for k in 1..last.len() {
                for j in j0..j1 {
                    lower.values.push(l.val_of_col(j)[j1 - j + k - 1]);
                }
            }
        }
        lower.below.push(lower.rows.len() as u32);
        lower.sums = vec![[0.0; 4]; widest];
        Some(lower)
    }

    /// Solves `L Lᵀ x = b` for the rows `x` (one per row of the factor), in place. With AVX a
    /// row's four lanes are one register (the same operations: the same bits).
    fn solve(&mut self, x: &mut [Row]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { self.solve_avx(x) };
        }
        self.solve_lanes(x)
    }

    /// [`Lower::solve_lanes`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU supports AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn solve_avx(&mut self, x: &mut [Row]) {
        self.solve_lanes(x)
    }

    #[inline(always)]
    fn solve_lanes(&mut self, x: &mut [Row]) {
        let n = self.inv_diag.len();
        assert_eq!(x.len(), n);
        let supernodes = self.first.len() - 1;
        // L y = b: y_j is final once the columns before it are subtracted.
        for s in 0..supernodes {
            let (j0, j1) = (self.first[s] as usize, self.first[s + 1] as usize);
            for j in j0..j1 {
                let d = self.inv_diag[j];
                let y = x[j].map(|b| b * d);
                x[j] = y;
                let inside = &self.values[self.inside[j] as usize..][..j1 - j - 1];
                for (xi, &l) in x[j + 1..j1].iter_mut().zip(inside) {
                    for k in 0..4 {
                        xi[k] -= l * y[k];
                    }
                }
            }
            let (run, rest) = x.split_at_mut(j1);
            let run = &run[j0..];
            let rows = &self.rows[self.below[s] as usize..self.below[s + 1] as usize];
            let block = &self.values[self.block[s] as usize..][..rows.len() * run.len()];
            // Four rows at a time: a row's subtractions are a chain (their order is faer's),
            // four rows are four chains the CPU overlaps.
            let w = run.len();
            let mut quads = rows.chunks_exact(4).zip(block.chunks_exact(4 * w));
            for (four, ls) in &mut quads {
                let r = [four[0], four[1], four[2], four[3]].map(|i| i as usize - j1);
                let mut acc = [rest[r[0]], rest[r[1]], rest[r[2]], rest[r[3]]];
                let (l0, l1, l2, l3) = (&ls[..w], &ls[w..2 * w], &ls[2 * w..3 * w], &ls[3 * w..]);
                for (j, y) in run.iter().enumerate() {
                    for k in 0..4 {
                        acc[0][k] -= l0[j] * y[k];
                        acc[1][k] -= l1[j] * y[k];
                        acc[2][k] -= l2[j] * y[k];
                        acc[3][k] -= l3[j] * y[k];
                    }
                }
                for (q, &r) in r.iter().enumerate() {
                    rest[r] = acc[q];
                }
            }
            let done = rows.len() / 4 * 4;
            for (&i, ls) in rows[done..].iter().zip(block[done * w..].chunks_exact(w)) {
                let xi = &mut rest[i as usize - j1];
                let mut acc = *xi;
                for (y, &l) in run.iter().zip(ls) {
                    for k in 0..4 {
                        acc[k] -= l * y[k];
                    }
                }
                *xi = acc;
            }
        }
        // Lᵀ x = y, from the last column: x_j = (y_j − Σᵢ L_ij x_i) / L_jj, the sum from the
        // column's last entry (the rows below the run, last first, then those inside it).
        for s in (0..supernodes).rev() {
            let (j0, j1) = (self.first[s] as usize, self.first[s + 1] as usize);
            let w = j1 - j0;
            let sums = &mut self.sums[..w];
            sums.fill([0.0; 4]);
            let rows = &self.rows[self.below[s] as usize..self.below[s + 1] as usize];
            let block = &self.values[self.block[s] as usize..][..rows.len() * w];
            for (&i, ls) in rows.iter().zip(block.chunks_exact(w)).rev() {
                let xi = x[i as usize];
                for (sum, &l) in sums.iter_mut().zip(ls) {
                    for k in 0..4 {
                        sum[k] += l * xi[k];
                    }
                }
            }
            for j in (j0..j1).rev() {
                let sum = &mut sums[j - j0];
                let inside = &self.values[self.inside[j] as usize..][..j1 - j - 1];
                for (xi, &l) in x[j + 1..j1].iter().zip(inside).rev() {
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

    /// Stored entries of `L` (below the diagonal and on it).
    fn entries(&self) -> usize {
        self.values.len() + self.inv_diag.len()
    }
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factor").field("h", &self.h).field("rows", &self.rhs.len()).finish()
    }
}

impl Factor {
    /// True when the factorisation was made for these springs, masses and step; the local
    /// step's rest lengths are made the model's on the way (the matrix does not depend on them).
    fn fits(&mut self, sys: &dyn DistanceConstraints, h: f64) -> bool {
        if self.h != h || self.inv_mass != sys.inverse_masses() || self.local.len() != sys.springs().len() {
            return false;
        }
        for (l, s) in self.local.iter_mut().zip(sys.springs()) {
            if (l.a, l.b, l.ks, l.kd) != (s.a, s.b, s.stiffness, s.damping) {
                return false;
            }
            l.rest = s.rest_length;
        }
        true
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
        let mass = w.iter().map(|&wi| if wi > 0.0 { 1.0 / wi } else { 0.0 }).collect();
        let row = |p: u32| match index[p as usize] {
            PINNED => PINNED_ROW,
            r => r as u32,
        };
        // kd/h as the step computed it, with 1/h.
        let inv_h = 1.0 / h;
        // A spring pinned at both ends adds nothing (add_push skips pinned rows), but it stays in
        // the list, which is then the model's springs one for one: the matrix's key.
        let local = sys
            .springs()
            .iter()
            .map(|s| {
                let kdh = s.damping * inv_h;
                let (ra, rb) = (row(s.a), row(s.b));
                LocalSpring {
                    a: s.a,
                    b: s.b,
                    ra,
                    rb,
                    rest: s.rest_length,
                    ks: s.stiffness,
                    kd: s.damping,
                    kdh,
                    c: s.stiffness + kdh,
                }
            })
            .collect();
        Some(Factor { h, inv_mass: w.to_vec(), index, mass, lower, rhs: vec![[0.0; 4]; rows], local })
    }

    /// Solves the global system for the right-hand sides in `rhs`, in place (already in the
    /// factor's order: a forward and a backward substitution, which allocate nothing).
    fn solve(&mut self) {
        self.lower.solve(&mut self.rhs);
    }
}

/// The local step's right-hand side: each spring projected to its rest length and its damping
/// remainder, `push = ks d + (kd/h)(r − n (n·(r − r₀)))` with `d = L n`, added at its free ends
/// in the model's order (`+push` at a, `−push` at b), and a pinned end's coupling `c x_pinned`.
fn local_step(springs: &[LocalSpring], x: &[f64], x0: &[f64], rhs: &mut [Row]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX.
        return unsafe { local_step_avx(springs, x, x0, rhs) };
    }
    for s in springs {
        let push = project(s, x, x0);
        add_push(s, push, x, rhs);
    }
}

/// One spring's push, by coordinate.
#[inline(always)]
fn project(s: &LocalSpring, x: &[f64], x0: &[f64]) -> [f64; 3] {
    let (a, b) = (3 * s.a as usize, 3 * s.b as usize);
    let (mut r, mut rel) = ([0.0; 3], [0.0; 3]);
    for k in 0..3 {
        r[k] = x[a + k] - x[b + k];
        // r − r₀, with r₀ the step's start.
        rel[k] = r[k] - (x0[a + k] - x0[b + k]);
    }
    let len2 = r[0] * r[0] + r[1] * r[1] + r[2] * r[2];
    // Coincident ends have no direction: d = r (no elastic force) and no dashpot.
    let apart = len2 > COINCIDENT_LEN2;
    let inv = 1.0 / len2.sqrt();
    let (mut n, mut d) = ([0.0; 3], [0.0; 3]);
    for k in 0..3 {
        n[k] = if apart { r[k] * inv } else { 0.0 };
        d[k] = if apart { s.rest * n[k] } else { r[k] };
    }
    let along = n[0] * rel[0] + n[1] * rel[1] + n[2] * rel[2];
    let mut push = [0.0; 3];
    for k in 0..3 {
        push[k] = s.ks * d[k] + s.kdh * (r[k] - n[k] * along);
    }
    push
}

/// Adds one spring's push at its free ends.
#[inline(always)]
fn add_push(s: &LocalSpring, push: [f64; 3], x: &[f64], rhs: &mut [Row]) {
    let LocalSpring { a, b, ra, rb, c, .. } = *s;
    if ra != PINNED_ROW {
        let row = &mut rhs[ra as usize];
        for k in 0..3 {
            row[k] += if rb == PINNED_ROW { push[k] + c * x[3 * b as usize + k] } else { push[k] };
        }
    }
    if rb != PINNED_ROW {
        let row = &mut rhs[rb as usize];
        for k in 0..3 {
            row[k] += if ra == PINNED_ROW { c * x[3 * a as usize + k] - push[k] } else { -push[k] };
        }
    }
}

/// [`local_step`] with four springs' pushes at a time in AVX lanes: the same IEEE operations in
/// the same order as [`project`] (the coincident case selected per lane), so the same bits; the
/// sums into the right-hand side one spring at a time, in order.
///
/// # Safety
/// The CPU supports AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn local_step_avx(springs: &[LocalSpring], x: &[f64], x0: &[f64], rhs: &mut [Row]) {
    use std::arch::x86_64::*;
    let mut fours = springs.chunks_exact(4);
    for four in &mut fours {
        let (mut ia, mut ib) = ([0usize; 4], [0usize; 4]);
        for l in 0..4 {
            (ia[l], ib[l]) = (3 * four[l].a as usize, 3 * four[l].b as usize);
            // Checked here, so the lanes' loads below are in bounds.
            assert!(ia[l] + 3 <= x.len() && ib[l] + 3 <= x.len() && x0.len() == x.len());
        }
        // Macros, not closures: a closure would not be compiled for AVX.
        macro_rules! lanes {
            ($q:expr, $i:expr, $k:expr) => {
                _mm256_set_pd(
                    *$q.get_unchecked($i[3] + $k),
                    *$q.get_unchecked($i[2] + $k),
                    *$q.get_unchecked($i[1] + $k),
                    *$q.get_unchecked($i[0] + $k),
                )
            };
        }
        macro_rules! field {
            ($f:ident) => {
                _mm256_set_pd(four[3].$f, four[2].$f, four[1].$f, four[0].$f)
            };
        }
        let (mut r, mut rel) = ([_mm256_setzero_pd(); 3], [_mm256_setzero_pd(); 3]);
        for k in 0..3 {
            r[k] = _mm256_sub_pd(lanes!(x, ia, k), lanes!(x, ib, k));
            rel[k] = _mm256_sub_pd(r[k], _mm256_sub_pd(lanes!(x0, ia, k), lanes!(x0, ib, k)));
        }
        let len2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(r[0], r[0]), _mm256_mul_pd(r[1], r[1])),
            _mm256_mul_pd(r[2], r[2]),
        );
        let apart = _mm256_cmp_pd::<_CMP_GT_OQ>(len2, _mm256_set1_pd(COINCIDENT_LEN2));
        let inv = _mm256_div_pd(_mm256_set1_pd(1.0), _mm256_sqrt_pd(len2));
        let rest = field!(rest);
        let (mut n, mut d) = ([_mm256_setzero_pd(); 3], [_mm256_setzero_pd(); 3]);
        for k in 0..3 {
            n[k] = _mm256_blendv_pd(_mm256_setzero_pd(), _mm256_mul_pd(r[k], inv), apart);
            d[k] = _mm256_blendv_pd(r[k], _mm256_mul_pd(rest, n[k]), apart);
        }
        let along = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(n[0], rel[0]), _mm256_mul_pd(n[1], rel[1])),
            _mm256_mul_pd(n[2], rel[2]),
        );
        let (ks, kdh) = (field!(ks), field!(kdh));
        let mut push = [[0.0; 4]; 3];
        for k in 0..3 {
            let p = _mm256_add_pd(
                _mm256_mul_pd(ks, d[k]),
                _mm256_mul_pd(kdh, _mm256_sub_pd(r[k], _mm256_mul_pd(n[k], along))),
            );
            _mm256_storeu_pd(push[k].as_mut_ptr(), p);
        }
        for (l, s) in four.iter().enumerate() {
            add_push(s, [push[0][l], push[1][l], push[2][l]], x, rhs);
        }
    }
    for s in fours.remainder() {
        let push = project(s, x, x0);
        add_push(s, push, x, rhs);
    }
}

impl ProjectiveDynamics {
    /// Makes sure the factorisation fits the system and the step `h` (s), factorising anew when
    /// it does not (what every step does first; public for benchmarks, which time it alone).
    /// True when it factorised; `t` (s) only labels a failure.
    pub fn prepare(&mut self, sys: &dyn DistanceConstraints, h: f64, t: f64) -> Result<bool, StepError> {
        if self.factor.as_mut().is_some_and(|f| f.fits(sys, h)) {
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
        self.factor.as_ref().map(|f| (f.rhs.len(), f.lower.entries()))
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
            local_step(&factor.local, x, x0, &mut factor.rhs);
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

#[cfg(test)]
mod tests {
    //! The supernodal solves do, row by row, faer's column-by-column operations in faer's order:
    //! the same bits as the plain column solves on a real cloth's factor.
    use super::*;
    use crate::forces::{ExternalForces, ParticleSystem};

    /// A preset's world and its factorisation at h = 1/60 s.
    fn factor_of(name: &str) -> (crate::World, Factor) {
        let world = crate::presets::preset(name).expect("preset").world(name).expect("valid");
        let external = ExternalForces::default();
        let factor =
            Factor::new(&ParticleSystem::new(world.model(), &external), 1.0 / 60.0).expect("factorises");
        (world, factor)
    }

    /// The column-by-column solves the supernodes regroup (the reference).
    fn column_solve(lower: &Lower, x: &mut [Row]) {
        let n = lower.inv_diag.len();
        // Column j's entries below the diagonal, by row, in storage order.
        let mut columns: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
        for s in 0..lower.first.len() - 1 {
            let (j0, j1) = (lower.first[s] as usize, lower.first[s + 1] as usize);
            let rows = &lower.rows[lower.below[s] as usize..lower.below[s + 1] as usize];
            for j in j0..j1 {
                for (k, i) in (j + 1..j1).enumerate() {
                    columns[j].push((i, lower.values[lower.inside[j] as usize + k]));
                }
                for (k, &i) in rows.iter().enumerate() {
                    columns[j]
                        .push((i as usize, lower.values[lower.block[s] as usize + k * (j1 - j0) + j - j0]));
                }
            }
        }
        for j in 0..n {
            let d = lower.inv_diag[j];
            let y = x[j].map(|b| b * d);
            x[j] = y;
            for &(i, l) in &columns[j] {
                for k in 0..4 {
                    x[i][k] -= l * y[k];
                }
            }
        }
        for j in (0..n).rev() {
            let mut sum = [0.0; 4];
            for &(i, l) in columns[j].iter().rev() {
                for k in 0..4 {
                    sum[k] += l * x[i][k];
                }
            }
            for k in 0..4 {
                x[j][k] = (x[j][k] - sum[k]) * lower.inv_diag[j];
            }
        }
    }

    #[test]
    fn supernodal_solves_give_the_column_solves_bits() {
        for name in ["cloth-16", "cloth-64", "jello-5"] {
            let (_, factor) = factor_of(name);
            let mut lower = factor.lower;
            let widest = lower.sums.len();
            assert!(widest > 8, "{name}: supernodes of at most {widest} columns");
            // Scattered values (an integer hash, no transcendental functions: the determinism
            // scan reads this file): every entry of every row differs, none is a round number.
            let b: Vec<Row> = (0..lower.inv_diag.len() as u64)
                .map(|i| {
                    let v = |k: u64| ((i * 2_654_435_761 + k * 40_503) % 100_003) as f64 / 7.3 - 6_850.0;
                    [v(1), v(2) * 1e-3, v(3) * 1e2, 0.0]
                })
                .collect();
            let (mut fast, mut slow) = (b.clone(), b.clone());
            lower.solve(&mut fast);
            column_solve(&lower, &mut slow);
            for (i, (f, s)) in fast.iter().zip(&slow).enumerate() {
                for k in 0..4 {
                    assert_eq!(f[k].to_bits(), s[k].to_bits(), "{name}: row {i}, lane {k}");
                }
            }
            // And it is the solution: (M/h² + Σ (ks + kd/h) Aᵢ Aᵢᵀ) x = b, to round-off.
            let h = factor.h;
            let mut ax: Vec<Row> = factor.index.iter().filter(|&&r| r != PINNED).map(|_| [0.0; 4]).collect();
            for (p, &r) in factor.index.iter().enumerate() {
                if r != PINNED {
                    for k in 0..3 {
                        ax[r][k] += factor.mass[p] / (h * h) * fast[r][k];
                    }
                }
            }
            for &LocalSpring { a, b, ks, kd, .. } in &factor.local {
                let c = ks + kd / h;
                let (ra, rb) = (factor.index[a as usize], factor.index[b as usize]);
                let at = |r: usize| if r == PINNED { [0.0; 4] } else { fast[r] };
                let (xa, xb) = (at(ra), at(rb));
                for k in 0..3 {
                    if ra != PINNED {
                        ax[ra][k] += c * (xa[k] - xb[k]);
                    }
                    if rb != PINNED {
                        ax[rb][k] += c * (xb[k] - xa[k]);
                    }
                }
            }
            let scale = b.iter().flat_map(|r| r.iter()).fold(0.0f64, |m, v| m.max(v.abs()));
            for (r, (got, want)) in ax.iter().zip(&b).enumerate() {
                for k in 0..3 {
                    assert!(
                        (got[k] - want[k]).abs() <= 1e-9 * scale,
                        "{name}: row {r}: {} against {}",
                        got[k],
                        want[k]
                    );
                }
            }
        }
    }

    #[test]
    fn the_local_step_in_lanes_gives_the_one_spring_at_a_time_bits() {
        for name in ["cloth-16", "cloth-64", "jello-5"] {
            let (world, factor) = factor_of(name);
            // The scene's positions moved by an integer hash (and the step's start a little
            // less), with one spring's ends made to coincide.
            let x0: Vec<f64> = world.state().x().iter().flat_map(|p| [p.x, p.y, p.z]).collect();
            let jiggle = |i: usize, k: u64| ((i as u64 * 2_654_435_761 + k) % 10_007) as f64 * 1e-6;
            let mut x: Vec<f64> = x0.iter().enumerate().map(|(i, v)| v + jiggle(i, 17)).collect();
            let x0: Vec<f64> = x0.iter().enumerate().map(|(i, v)| v + jiggle(i, 5) * 0.5).collect();
            let s = factor.local[factor.local.len() / 2];
            for k in 0..3 {
                x[3 * s.b as usize + k] = x[3 * s.a as usize + k];
            }
            let pinned = factor.local.iter().filter(|s| s.ra == PINNED_ROW || s.rb == PINNED_ROW).count();
            let start: Vec<Row> =
                (0..factor.rhs.len()).map(|i| [jiggle(i, 3), jiggle(i, 4), jiggle(i, 9), 0.0]).collect();
            let (mut lanes, mut one) = (start.clone(), start);
            local_step(&factor.local, &x, &x0, &mut lanes);
            for s in &factor.local {
                add_push(s, project(s, &x, &x0), &x, &mut one);
            }
            for (i, (l, o)) in lanes.iter().zip(&one).enumerate() {
                for k in 0..4 {
                    assert_eq!(
                        l[k].to_bits(),
                        o[k].to_bits(),
                        "{name} ({pinned} springs at a pin): row {i}, lane {k}"
                    );
                }
            }
        }
    }
}
