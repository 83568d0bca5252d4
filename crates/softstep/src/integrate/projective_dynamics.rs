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
//! On the system's workers (`World::set_threads`) the local step runs in two halves, each cut
//! into ranges: every spring's push (by springs), then every row's right-hand side summed from
//! its springs' pushes in the model's order (by rows); and the solves take the elimination tree's
//! two subtrees one per worker ([`Split`]). No range's or row's result depends on who computes
//! it: the same bits on any number of workers.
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
    Chunked, DistanceConstraints, Integrator, Method, Ode, Start, StepError, StepReport, StepResult,
    Workspace,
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
    /// Each spring's push (the local step's first half), one row per spring.
    pushes: Vec<Row>,
    /// Row r of the factor is particle `particle[r]`.
    particle: Vec<u32>,
    /// The springs ending at row r, in the model's order: `ends[ends_of[r]..ends_of[r + 1]]`,
    /// each `spring << 2 | AT_B (this row is its b end) | OTHER_PINNED`.
    ends_of: Vec<u32>,
    ends: Vec<u32>,
}

/// In [`Factor::ends`]: the row is the spring's b end (its push is subtracted).
const AT_B: u32 = 1;
/// In [`Factor::ends`]: the spring's other end is pinned (its coupling `c x_pinned` is added).
const OTHER_PINNED: u32 = 2;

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
    /// The backward solve's sums for one supernode's columns, one buffer per task.
    sums: [Vec<Row>; 2],
    /// Two subtrees the workers solve at once, when the factor has them.
    split: Option<Split>,
}

/// Two subtrees of the elimination tree and their ancestors: supernodes `0..s1` (columns
/// `0..m1`) and `s1..s2` (columns `m1..m2`) share no row below their runs but the ancestors'
/// (`m2..`), which the forward solve's deferred updates split at row `mid`.
struct Split {
    s1: usize,
    s2: usize,
    m1: usize,
    m2: usize,
    mid: usize,
    /// For each supernode before the ancestors, how many of its rows below are in its own
    /// subtree (the first ones: the rows are in increasing order).
    own: Vec<u32>,
}

/// One row of the three right-hand sides (x, y, z) and a pad lane, kept 0.
type Row = [f64; 4];

/// Runs a task's two halves, `task(0)` and `task(1)`, on the workers (or one after the other),
/// and returns when both are done.
type Two<'a> = &'a dyn Fn(&(dyn Fn(usize) + Sync));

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
            sums: [Vec::new(), Vec::new()],
            split: None,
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
        lower.sums = [vec![[0.0; 4]; widest], vec![[0.0; 4]; widest]];
        lower.split = lower.split();
        Some(lower)
    }

    /// The two subtrees: where the elimination tree first branches below its root, its children
    /// cut into two runs of near-equal work (stored entries); `None` for a chain, or when the
    /// order does not keep each subtree's columns together (checked, not assumed).
    fn split(&self) -> Option<Split> {
        let supernodes = self.first.len() - 1;
        let n = self.inv_diag.len();
        let mut of_column = vec![0u32; n];
        for s in 0..supernodes {
            of_column[self.first[s] as usize..self.first[s + 1] as usize].fill(s as u32);
        }
        let rows_of = |s: usize| &self.rows[self.below[s] as usize..self.below[s + 1] as usize];
        // A supernode's parent holds its first row below; the roots have none.
        let parent: Vec<Option<usize>> =
            (0..supernodes).map(|s| rows_of(s).first().map(|&i| of_column[i as usize] as usize)).collect();
        let mut children = vec![Vec::new(); supernodes];
        let mut roots = Vec::new();
        for (s, p) in parent.iter().enumerate() {
            match p {
                Some(p) => children[*p].push(s),
                None => roots.push(s),
            }
        }
        // Down the chain from the root (the forest's roots: a virtual one) to the first branching.
        let (mut kids, mut top) = (roots, n);
        while kids.len() == 1 {
            top = self.first[kids[0]] as usize;
            kids = std::mem::take(&mut children[kids[0]]);
        }
        if kids.len() < 2 {
            return None;
        }
        let work = |s: usize| {
            let w = (self.first[s + 1] - self.first[s]) as usize;
            w * (w + 1) / 2 + rows_of(s).len() * w
        };
        // The work of each child's subtree: its supernodes are those before it, back to the
        // previous child's (checked below).
        let (mut cuts, mut works, mut from) = (Vec::new(), Vec::new(), 0);
        for &c in &kids {
            works.push((from..=c).map(work).sum::<usize>());
            cuts.push(c + 1);
            from = c + 1;
        }
        let (s2, total) = (from, works.iter().sum::<usize>());
        let mut best = (usize::MAX, 0);
        let mut left = 0;
        for i in 0..kids.len() - 1 {
            left += works[i];
            best = best.min(((2 * left).abs_diff(total), cuts[i]));
        }
        let s1 = best.1;
        let (m1, m2) = (self.first[s1] as usize, self.first[s2] as usize);
        if m2 != top {
            return None;
        }
        let mut own = Vec::with_capacity(s2);
        for s in 0..s2 {
            let rows = rows_of(s);
            let mine = rows.partition_point(|&i| (i as usize) < m2);
            // A subtree's rows below are its own or the ancestors'.
            let end = if s < s1 { m1 } else { m2 };
            if rows[..mine].last().is_some_and(|&i| i as usize >= end) {
                return None;
            }
            own.push(mine as u32);
        }
        // The deferred updates' rows cut where half their entries are on each side.
        let mut count = vec![0usize; n - m2];
        for s in 0..s2 {
            let w = (self.first[s + 1] - self.first[s]) as usize;
            for &i in &rows_of(s)[own[s] as usize..] {
                count[i as usize - m2] += w;
            }
        }
        let half = count.iter().sum::<usize>() / 2;
        let mut mid = m2;
        let mut seen = 0;
        for c in &count {
            if seen >= half {
                break;
            }
            seen += c;
            mid += 1;
        }
        Some(Split { s1, s2, m1, m2, mid, own })
    }

    /// Solves `L Lᵀ x = b` for the rows `x` (one per row of the factor), in place. `two` runs
    /// a task's two halves, `task(0)` and `task(1)`, on the workers (or one after the other).
    ///
    /// Split ([`Split`]): the forward solve runs the two subtrees at once, each on its own rows;
    /// their updates to the ancestors' rows wait, and are then made at once by rows (each row's
    /// updates in the order of the columns, as in the serial solve); then the ancestors alone.
    /// The backward solve runs the ancestors, then the two subtrees at once (they read only the
    /// ancestors' rows and write only their own). Every row receives the serial solve's
    /// operations in its order: the same bits on any number of workers.
    fn solve(&mut self, x: &mut [Row], two: Two<'_>) {
        let n = self.inv_diag.len();
        assert_eq!(x.len(), n);
        let supernodes = self.first.len() - 1;
        // The scratch taken out (no allocation), so the tasks can share the rest of `self`.
        let mut scratch = std::mem::take(&mut self.sums);
        let [sums0, sums1] = &mut scratch;
        let this = &*self;
        let Some(split) = &this.split else {
            this.forward(0..supernodes, x, 0, None);
            this.backward(Backward { sn: 0..supernodes, x, o: 0, own: None, far: &[], sums: sums0 });
            self.sums = scratch;
            return;
        };
        let Split { s1, s2, m1, m2, mid, .. } = *split;
        let sums = [Chunked::new(sums0), Chunked::new(sums1)];
        let xs = Chunked::new(x);
        // SAFETY (each task below): the tasks' windows of x are disjoint where written, and
        // only read where both use them; the scratch is one per task.
        two(&|t| {
            let (sn, lo, hi) = if t == 0 { (0..s1, 0, m1) } else { (s1..s2, m1, m2) };
            this.forward(sn, unsafe { xs.chunk(lo..hi) }, lo, Some(&split.own));
        });
        two(&|t| {
            let (lo, hi) = if t == 0 { (m2, mid) } else { (mid, n) };
            let (y, out) = unsafe { (xs.shared(0..m2), xs.chunk(lo..hi)) };
            this.deferred(0..s2, y, out, lo, hi);
        });
        // The ancestors alone (x through the pointer the tasks used too).
        let (all, sums0) = unsafe { (xs.chunk(0..n), sums[0].chunk(0..sums[0].len())) };
        this.forward(s2..supernodes, all, 0, None);
        this.backward(Backward { sn: s2..supernodes, x: all, o: 0, own: None, far: &[], sums: sums0 });
        two(&|t| {
            let (sn, lo, hi) = if t == 0 { (0..s1, 0, m1) } else { (s1..s2, m1, m2) };
            let (own, far) = unsafe { (xs.chunk(lo..hi), xs.shared(m2..n)) };
            let sums = unsafe { sums[t].chunk(0..sums[t].len()) };
            this.backward(Backward { sn, x: own, o: lo, own: Some(&split.own), far, sums });
        });
        self.sums = scratch;
    }

    /// The forward solve `L y = b` of supernodes `sn` (in order) on the window `x` of the rows
    /// from row `o`; with `own`, only each supernode's rows in its own subtree (the first
    /// `own[s]` of its rows below).
    fn forward(&self, sn: std::ops::Range<usize>, x: &mut [Row], o: usize, own: Option<&[u32]>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { self.forward_avx(sn, x, o, own) };
        }
        self.forward_lanes(sn, x, o, own)
    }

    /// [`Lower::forward_lanes`] compiled for AVX: a row's four lanes are one register (the same
    /// operations: the same bits).
    ///
    /// # Safety
    /// The CPU supports AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn forward_avx(&self, sn: std::ops::Range<usize>, x: &mut [Row], o: usize, own: Option<&[u32]>) {
        self.forward_lanes(sn, x, o, own)
    }

    #[inline(always)]
    fn forward_lanes(&self, sn: std::ops::Range<usize>, x: &mut [Row], o: usize, own: Option<&[u32]>) {
        for s in sn {
            let (g0, g1) = (self.first[s] as usize, self.first[s + 1] as usize);
            let (j0, j1) = (g0 - o, g1 - o);
            // y_j is final once the columns before it are subtracted.
            for j in j0..j1 {
                let d = self.inv_diag[j + o];
                let y = x[j].map(|b| b * d);
                x[j] = y;
                let inside = &self.values[self.inside[j + o] as usize..][..j1 - j - 1];
                for (xi, &l) in x[j + 1..j1].iter_mut().zip(inside) {
                    for k in 0..4 {
                        xi[k] -= l * y[k];
                    }
                }
            }
            let all = self.below[s] as usize..self.below[s + 1] as usize;
            let count = own.map_or(all.len(), |own| own[s] as usize);
            let rows = &self.rows[all.start..][..count];
            let block = &self.values[self.block[s] as usize..][..rows.len() * (j1 - j0)];
            let (run, rest) = x.split_at_mut(j1);
            block_update(rows, block, &run[j0..], rest, g1);
        }
    }

    /// The forward solve's updates from supernodes `sn` (all before the ancestors) to the
    /// ancestors' rows `lo..hi` (the window `out`), the run's values from `y` (the rows from 0).
    fn deferred(&self, sn: std::ops::Range<usize>, y: &[Row], out: &mut [Row], lo: usize, hi: usize) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { self.deferred_avx(sn, y, out, lo, hi) };
        }
        self.deferred_lanes(sn, y, out, lo, hi)
    }

    /// [`Lower::deferred_lanes`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU supports AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn deferred_avx(
        &self,
        sn: std::ops::Range<usize>,
        y: &[Row],
        out: &mut [Row],
        lo: usize,
        hi: usize,
    ) {
        self.deferred_lanes(sn, y, out, lo, hi)
    }

    #[inline(always)]
    fn deferred_lanes(&self, sn: std::ops::Range<usize>, y: &[Row], out: &mut [Row], lo: usize, hi: usize) {
        let own = &self.split.as_ref().expect("a split factor").own;
        for s in sn {
            let (j0, j1) = (self.first[s] as usize, self.first[s + 1] as usize);
            let w = j1 - j0;
            let rows = &self.rows[self.below[s] as usize..self.below[s + 1] as usize];
            let theirs = &rows[own[s] as usize..];
            // The rows are in increasing order.
            let a = own[s] as usize + theirs.partition_point(|&i| (i as usize) < lo);
            let b = own[s] as usize + theirs.partition_point(|&i| (i as usize) < hi);
            if a < b {
                let block = &self.values[self.block[s] as usize + a * w..][..(b - a) * w];
                block_update(&rows[a..b], block, &y[j0..j1], out, lo);
            }
        }
    }

    /// The backward solve `Lᵀ x = y` of [`Backward`]'s supernodes, the last first.
    fn backward(&self, job: Backward<'_>) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { self.backward_avx(job) };
        }
        self.backward_lanes(job)
    }

    /// [`Lower::backward_lanes`] compiled for AVX.
    ///
    /// # Safety
    /// The CPU supports AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn backward_avx(&self, job: Backward<'_>) {
        self.backward_lanes(job)
    }

    #[inline(always)]
    fn backward_lanes(&self, job: Backward<'_>) {
        let Backward { sn, x, o, own, far, sums } = job;
        // The far rows are numbered from the first ancestor's row.
        let fo = self.split.as_ref().map_or(0, |s| s.m2);
        // x_j = (y_j − Σᵢ L_ij x_i) / L_jj, the sum from the column's last entry (the rows below
        // the run, last first, then those inside it).
        for s in sn.rev() {
            let (g0, g1) = (self.first[s] as usize, self.first[s + 1] as usize);
            let (j0, j1) = (g0 - o, g1 - o);
            let w = j1 - j0;
            let rows = &self.rows[self.below[s] as usize..self.below[s + 1] as usize];
            let block = &self.values[self.block[s] as usize..][..rows.len() * w];
            let mine = own.map_or(rows.len(), |own| own[s] as usize);
            let parts = Parts {
                near: (&rows[..mine], &block[..mine * w], &*x, o),
                far: (&rows[mine..], &block[mine * w..], far, fo),
            };
            let sums = &mut sums[..w];
            // Four columns' sums at a time, held in registers over the rows: each sum is a chain
            // of additions (in faer's order, the last row first), which through memory would
            // wait on a store and a load per entry.
            let mut c = 0;
            while c + 4 <= w {
                sums[c..c + 4].copy_from_slice(&parts.sums::<4>(w, c));
                c += 4;
            }
            match w - c {
                3 => sums[c..].copy_from_slice(&parts.sums::<3>(w, c)),
                2 => sums[c..].copy_from_slice(&parts.sums::<2>(w, c)),
                1 => sums[c..].copy_from_slice(&parts.sums::<1>(w, c)),
                _ => {}
            }
            for j in (j0..j1).rev() {
                let sum = &mut sums[j - j0];
                let inside = &self.values[self.inside[j + o] as usize..][..j1 - j - 1];
                for (xi, &l) in x[j + 1..j1].iter().zip(inside).rev() {
                    for k in 0..4 {
                        sum[k] += l * xi[k];
                    }
                }
                let d = self.inv_diag[j + o];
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

/// `target[i − o] −= Σ_j L_ij y_j` for the supernode's rows `rows` (its block `block`, a row's
/// entries by column) and its run's solved values `run`, the subtractions by increasing column.
/// Four rows at a time: a row's subtractions are a chain (their order is faer's), four rows are
/// four chains the CPU overlaps.
#[inline(always)]
fn block_update(rows: &[u32], block: &[f64], run: &[Row], target: &mut [Row], o: usize) {
    let w = run.len();
    let mut quads = rows.chunks_exact(4).zip(block.chunks_exact(4 * w));
    for (four, ls) in &mut quads {
        let r = [four[0], four[1], four[2], four[3]].map(|i| i as usize - o);
        let mut acc = [target[r[0]], target[r[1]], target[r[2]], target[r[3]]];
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
            target[r] = acc[q];
        }
    }
    let done = rows.len() / 4 * 4;
    for (&i, ls) in rows[done..].iter().zip(block[done * w..].chunks_exact(w)) {
        let xi = &mut target[i as usize - o];
        let mut acc = *xi;
        for (y, &l) in run.iter().zip(ls) {
            for k in 0..4 {
                acc[k] -= l * y[k];
            }
        }
        *xi = acc;
    }
}

/// A backward solve's work: supernodes `sn` on the window `x` of the rows from row `o`; with
/// `own`, each supernode's rows after its first `own[s]` are read from `far` (the ancestors'
/// rows, already solved, from the first of them); `sums` the scratch.
struct Backward<'a> {
    sn: std::ops::Range<usize>,
    x: &'a mut [Row],
    o: usize,
    own: Option<&'a [u32]>,
    far: &'a [Row],
    sums: &'a mut [Row],
}

/// A supernode's rows below its run for the backward sums, in two parts by increasing row:
/// `near` then `far`, each (rows, their block, the window of x holding them, its first row).
struct Parts<'a> {
    near: (&'a [u32], &'a [f64], &'a [Row], usize),
    far: (&'a [u32], &'a [f64], &'a [Row], usize),
}

impl Parts<'_> {
    /// The backward solve's sums `Σᵢ L_ij x_i` over the rows, for the columns `c..c + C` of the
    /// supernode (`w` of them), the last row first.
    #[inline(always)]
    fn sums<const C: usize>(&self, w: usize, c: usize) -> [Row; C] {
        let mut sums = [[0.0; 4]; C];
        for (rows, block, x, o) in [self.far, self.near] {
            for (&i, ls) in rows.iter().zip(block.chunks_exact(w)).rev() {
                let xi = x[i as usize - o];
                let ls = &ls[c..c + C];
                for q in 0..C {
                    for k in 0..4 {
                        sums[q][k] += ls[q] * xi[k];
                    }
                }
            }
        }
        sums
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
        // A spring pinned at both ends adds nothing (no row lists it among its ends), but it
        // stays in the list, which is then the model's springs one for one: the matrix's key.
        let local: Vec<LocalSpring> = sys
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
        let mut particle = vec![0u32; rows];
        for (p, &r) in index.iter().enumerate() {
            if r != PINNED {
                particle[r] = p as u32;
            }
        }
        // Counted, then filled in the springs' order, so each row's list is in the model's order.
        let mut ends_of = vec![0u32; rows + 1];
        for s in &local {
            for r in [s.ra, s.rb] {
                if r != PINNED_ROW {
                    ends_of[r as usize + 1] += 1;
                }
            }
        }
        for r in 0..rows {
            ends_of[r + 1] += ends_of[r];
        }
        let mut fill = ends_of.clone();
        let mut ends = vec![0u32; ends_of[rows] as usize];
        u32::try_from(local.len()).ok().filter(|&n| n < 1 << 30)?;
        for (i, s) in local.iter().enumerate() {
            let i = (i as u32) << 2;
            if s.ra != PINNED_ROW {
                let other = if s.rb == PINNED_ROW { OTHER_PINNED } else { 0 };
                ends[fill[s.ra as usize] as usize] = i | other;
                fill[s.ra as usize] += 1;
            }
            if s.rb != PINNED_ROW {
                let other = if s.ra == PINNED_ROW { OTHER_PINNED } else { 0 };
                ends[fill[s.rb as usize] as usize] = i | AT_B | other;
                fill[s.rb as usize] += 1;
            }
        }
        let pushes = vec![[0.0; 4]; local.len()];
        Some(Factor {
            h,
            inv_mass: w.to_vec(),
            index,
            mass,
            lower,
            rhs: vec![[0.0; 4]; rows],
            local,
            pushes,
            particle,
            ends_of,
            ends,
        })
    }

    /// Solves the global system for the right-hand sides in `rhs`, in place (already in the
    /// factor's order: a forward and a backward substitution, which allocate nothing).
    fn solve(&mut self, two: Two<'_>) {
        self.lower.solve(&mut self.rhs, two);
    }
}

/// The local step's first half: each spring's push, `push = ks d + (kd/h)(r − n (n·(r − r₀)))`
/// with `d = L n` its vector projected to its rest length and n its direction, into `pushes`
/// (one row per spring, the pad lane 0).
fn project_all(springs: &[LocalSpring], x: &[f64], x0: &[f64], pushes: &mut [Row]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX.
        return unsafe { project_all_avx(springs, x, x0, pushes) };
    }
    for (s, out) in springs.iter().zip(pushes) {
        let [p0, p1, p2] = project(s, x, x0);
        *out = [p0, p1, p2, 0.0];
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

/// [`project_all`] with four springs at a time in AVX lanes: the same IEEE operations in the
/// same order as [`project`] (the coincident case selected per lane), so the same bits.
///
/// # Safety
/// The CPU supports AVX.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
unsafe fn project_all_avx(springs: &[LocalSpring], x: &[f64], x0: &[f64], pushes: &mut [Row]) {
    use std::arch::x86_64::*;
    assert!(pushes.len() == springs.len() && x0.len() == x.len());
    let mut fours = springs.chunks_exact(4);
    for (four, out) in (&mut fours).zip(pushes.chunks_exact_mut(4)) {
        let (mut ia, mut ib) = ([0usize; 4], [0usize; 4]);
        for l in 0..4 {
            (ia[l], ib[l]) = (3 * four[l].a as usize, 3 * four[l].b as usize);
            // Checked here, so the lanes' loads below are in bounds.
            assert!(ia[l] + 3 <= x.len() && ib[l] + 3 <= x.len());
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
        let mut push = [_mm256_setzero_pd(); 3];
        for k in 0..3 {
            push[k] = _mm256_add_pd(
                _mm256_mul_pd(ks, d[k]),
                _mm256_mul_pd(kdh, _mm256_sub_pd(r[k], _mm256_mul_pd(n[k], along))),
            );
        }
        // The four lanes' (x, y, z) made four rows, the pad lane 0.
        let zero = _mm256_setzero_pd();
        let (t0, t1) = (_mm256_unpacklo_pd(push[0], push[1]), _mm256_unpackhi_pd(push[0], push[1]));
        let (t2, t3) = (_mm256_unpacklo_pd(push[2], zero), _mm256_unpackhi_pd(push[2], zero));
        let out = out.as_mut_ptr().cast::<f64>();
        _mm256_storeu_pd(out, _mm256_permute2f128_pd::<0x20>(t0, t2));
        _mm256_storeu_pd(out.add(4), _mm256_permute2f128_pd::<0x20>(t1, t3));
        _mm256_storeu_pd(out.add(8), _mm256_permute2f128_pd::<0x31>(t0, t2));
        _mm256_storeu_pd(out.add(12), _mm256_permute2f128_pd::<0x31>(t1, t3));
    }
    let done = springs.len() / 4 * 4;
    for (s, out) in springs[done..].iter().zip(&mut pushes[done..]) {
        let [p0, p1, p2] = project(s, x, x0);
        *out = [p0, p1, p2, 0.0];
    }
}

/// What the local step's second half reads: the factor's rows, their springs and pushes, and
/// the iteration's inertial and external terms.
struct Gather<'a> {
    factor: &'a Factor,
    /// `M (x₀ + h v₀)/h²`, by coordinate.
    inertia: &'a [f64],
    /// The external accelerations at the iterate, m/s².
    a: &'a [f64],
    /// The iterate, m.
    x: &'a [f64],
}

impl Gather<'_> {
    /// Row r of the global system's right-hand side: `M (x₀ + h v₀)/h² + m a_ext`, then its
    /// springs' pushes in the model's order (`+push` at a spring's a end, `−push` at its b end)
    /// with a pinned other end's coupling `c x_pinned`: the sums a scatter over the springs in
    /// their order makes, in a register instead of through memory.
    #[inline(always)]
    fn row(&self, r: usize) -> Row {
        let f = self.factor;
        let p = f.particle[r] as usize;
        let m = f.mass[p];
        let mut acc = [0.0; 4];
        for k in 0..3 {
            acc[k] = self.inertia[3 * p + k] + m * self.a[3 * p + k];
        }
        for &e in &f.ends[f.ends_of[r] as usize..f.ends_of[r + 1] as usize] {
            let push = f.pushes[(e >> 2) as usize];
            if e & OTHER_PINNED == 0 {
                // −push as push × −1 (exact): a select instead of a branch.
                let sign = if e & AT_B == 0 { 1.0 } else { -1.0 };
                for k in 0..4 {
                    acc[k] += sign * push[k];
                }
            } else {
                let LocalSpring { a, b, c, .. } = f.local[(e >> 2) as usize];
                for k in 0..3 {
                    acc[k] += if e & AT_B == 0 {
                        push[k] + c * self.x[3 * b as usize + k]
                    } else {
                        c * self.x[3 * a as usize + k] - push[k]
                    };
                }
            }
        }
        acc
    }

    /// Rows `range` of the right-hand side into `out` (as long as the range).
    fn rows(&self, range: std::ops::Range<usize>, out: &mut [Row]) {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx") {
            // SAFETY: the CPU has AVX.
            return unsafe { self.rows_avx(range, out) };
        }
        for (r, o) in range.zip(out) {
            *o = self.row(r);
        }
    }

    /// [`Gather::rows`] compiled for AVX (the same operations: the same bits).
    ///
    /// # Safety
    /// The CPU supports AVX.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx")]
    unsafe fn rows_avx(&self, range: std::ops::Range<usize>, out: &mut [Row]) {
        for (r, o) in range.zip(out) {
            *o = self.row(r);
        }
    }
}

/// Springs per range of the local step's first half on the workers.
const CHUNK_SPRINGS: usize = 4096;
/// Rows per range of its second half.
const CHUNK_ROWS: usize = 1024;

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
            // Each spring's projection and damping remainder, then each row's right-hand side:
            // M (x₀ + h v₀)/h² + F_ext and its springs' pushes (a pinned end's coupling).
            // Both halves on the system's workers: each range's result depends on the range
            // alone, so on no thread count.
            let xs: &[f64] = x;
            let (local, pushes) = (&factor.local, Chunked::new(&mut factor.pushes));
            sys.for_spring_chunks(local.len(), CHUNK_SPRINGS, &|range| {
                // SAFETY: each range is one worker's.
                let out = unsafe { pushes.chunk(range.clone()) };
                project_all(&local[range], xs, x0, out);
            });
            let mut rhs = std::mem::take(&mut factor.rhs);
            let gather = Gather { factor, inertia, a, x: xs };
            let rows = rhs.len();
            let out = Chunked::new(&mut rhs);
            sys.for_spring_chunks(rows, CHUNK_ROWS, &|range| {
                // SAFETY: each range is one worker's.
                gather.rows(range.clone(), unsafe { out.chunk(range) });
            });
            factor.rhs = rhs;
            factor.solve(&|task| sys.for_spring_chunks(2, 1, &|range| range.for_each(task)));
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
    //! the same bits as the plain column solves on a real cloth's factor, with the two subtrees
    //! on two threads at once or one after the other; the local step in lanes and by rows gives
    //! the bits of one spring at a time scattered in the model's order.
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
            let widest = lower.sums[0].len();
            assert!(widest > 8, "{name}: supernodes of at most {widest} columns");
            let split = lower.split.as_ref().expect("the elimination tree branches");
            let n = lower.inv_diag.len();
            // Both subtrees and the ancestors have work, the subtrees near-equal.
            assert!(
                0 < split.m1 && split.m1 < split.m2 && split.m2 < n,
                "{name}: {} {} {n}",
                split.m1,
                split.m2
            );
            assert!(split.m2 <= split.mid && split.mid <= n);
            // Scattered values (an integer hash, no transcendental functions: the determinism
            // scan reads this file): every entry of every row differs, none is a round number.
            let b: Vec<Row> = (0..lower.inv_diag.len() as u64)
                .map(|i| {
                    let v = |k: u64| ((i * 2_654_435_761 + k * 40_503) % 100_003) as f64 / 7.3 - 6_850.0;
                    [v(1), v(2) * 1e-3, v(3) * 1e2, 0.0]
                })
                .collect();
            let (mut fast, mut slow) = (b.clone(), b.clone());
            // The two subtrees' tasks on two threads at once.
            lower.solve(&mut fast, &|task| {
                std::thread::scope(|scope| {
                    scope.spawn(|| task(1));
                    task(0);
                })
            });
            column_solve(&lower, &mut slow);
            for (i, (f, s)) in fast.iter().zip(&slow).enumerate() {
                for k in 0..4 {
                    assert_eq!(f[k].to_bits(), s[k].to_bits(), "{name}: row {i}, lane {k}");
                }
            }
            // And without the split, one supernode after the other.
            let mut serial = b.clone();
            lower.split = None;
            lower.solve(&mut serial, &|task| {
                task(0);
                task(1)
            });
            assert!(serial
                .iter()
                .flatten()
                .zip(fast.iter().flatten())
                .all(|(s, f)| s.to_bits() == f.to_bits()));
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

    /// The scatter the gather replaces (the reference): one spring's push added at its free
    /// ends, `+push` at a, `−push` at b, with a pinned other end's coupling.
    fn scatter(s: &LocalSpring, push: [f64; 3], x: &[f64], rhs: &mut [Row]) {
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

    #[test]
    fn the_local_step_in_lanes_and_by_row_gives_the_one_spring_at_a_time_scatters_bits() {
        for name in ["cloth-16", "cloth-64", "jello-5"] {
            let (world, mut factor) = factor_of(name);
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
            let inertia: Vec<f64> = (0..x.len()).map(|i| jiggle(i, 3) * 1e3).collect();
            let a: Vec<f64> = (0..x.len()).map(|i| jiggle(i, 4) - 9.81).collect();
            let rows = factor.rhs.len();
            // The reference: each row's inertial and external terms, then the springs' pushes
            // one spring at a time, in the model's order.
            let mut one = vec![[0.0; 4]; rows];
            for (p, &r) in factor.index.iter().enumerate() {
                if r != PINNED {
                    for k in 0..3 {
                        one[r][k] = inertia[3 * p + k] + factor.mass[p] * a[3 * p + k];
                    }
                }
            }
            for s in &factor.local {
                scatter(s, project(s, &x, &x0), &x, &mut one);
            }
            let mut pushes = std::mem::take(&mut factor.pushes);
            project_all(&factor.local, &x, &x0, &mut pushes);
            factor.pushes = pushes;
            let mut lanes = vec![[0.0; 4]; rows];
            Gather { factor: &factor, inertia: &inertia, a: &a, x: &x }.rows(0..rows, &mut lanes);
            for (i, (l, o)) in lanes.iter().zip(&one).enumerate() {
                for k in 0..4 {
                    assert_eq!(
                        l[k].to_bits(),
                        o[k].to_bits(),
                        "{name} ({pinned} springs at a pin): row {i}, lane {k}"
                    );
                }
            }
            assert!(pinned > 0 || name == "jello-5", "{name}: the pinned ends are checked");
        }
    }
}
