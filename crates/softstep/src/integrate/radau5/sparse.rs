//! radau5's linear algebra for a second-order system `x' = v`, `v' = a(x, v)` whose forces are
//! pairwise between points ([`PairBlocks`]: the particle world's springs), in systems the size
//! of `v` instead of the whole state's, sparse with the springs' pattern.
//!
//! RADAU5's two matrices are `σ I − J` with `J = [[0, I], [K, D]]`, `K = M⁻¹ ∂F/∂x`,
//! `D = M⁻¹ ∂F/∂v` (rows of held points zero) and `σ = γ/h` (real) or `(α − iβ)/h` (complex).
//! Eliminating the position block of `(σ I − J) [X; V] = [bₓ; bᵥ]` (its first row says
//! `σ X − V = bₓ`) leaves
//!
//! `(σ² I − σ D − K) V = σ bᵥ + K bₓ`, then `X = (bₓ + V) / σ`,
//!
//! the same solution as the full system's, from a matrix of a third of its dimension with the
//! pattern of the point graph (a 3×3 block per point and per pair of points joined by a spring).
//! It is not symmetric (the dampers' position term, and `M⁻¹` on the left), so it is factorised
//! by faer's simplicial sparse LU with partial pivoting (Gilbert–Peierls, left-looking), in
//! `f64` for the real matrix and in `c64` for the complex one, after a fill-reducing column order
//! (approximate minimum degree on the point graph, each point's three coordinates kept
//! together). The order and the pattern are kept while the pairs stay the same; the numeric
//! factorisations are redone only when RADAU5 asks (a new h or a new Jacobian).
//!
//! The simplicial factorisation and its triangular solves are scalar IEEE operations in a fixed
//! order (complex products as `re·re − im·im`, no fused multiply–add), so a step gives the same
//! bits natively and in wasm. Cost: the Jacobian is one pass over the springs; a factorisation is
//! that of the LU's fill (for a cloth of N×N points about `N³` flops per matrix, the complex one
//! four times the real one); a solve is a sparse product with K and two triangular solves.
//! Only a factorisation (and a new pattern) allocates.

// Numerical loops index several arrays of one length.
#![allow(clippy::needless_range_loop)]

use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::perm::PermRef;
use faer::sparse::linalg::amd;
use faer::sparse::linalg::lu::simplicial::{
    factorize_simplicial_numeric_lu, factorize_simplicial_numeric_lu_scratch, solve_in_place_scratch,
    SimplicialLu,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::traits::math_utils::{abs1, is_finite};
use faer::traits::ComplexField;
use faer::{c64, Conj, MatMut, Par};

use crate::ode::{ForceJacobian, PairBlocks};

/// Where a 3×3 block sits in the values: entry (r, c) of the block at `start + c · stride + r`.
#[derive(Clone, Copy, Debug, Default)]
struct Slot {
    start: usize,
    stride: usize,
}

/// One numeric LU (real or complex) with its row pivoting.
#[derive(Debug, Default)]
struct Lu<T> {
    values: Vec<T>,
    lu: SimplicialLu<usize, T>,
    row_fwd: Vec<usize>,
    row_inv: Vec<usize>,
}

/// The reduced systems of one Jacobian: the pattern, `K` and `D` in it, and both factorisations.
#[derive(Default)]
pub(super) struct SecondOrderLu {
    /// Coordinates of x (3 per point).
    m: usize,
    blocks: PairBlocks,
    /// The pairs the pattern was built for.
    pattern: Vec<[u32; 2]>,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Each point's diagonal block, each pair's (a, b) and (b, a) blocks.
    diag_slot: Vec<Slot>,
    pair_slot: Vec<(Slot, Slot)>,
    /// The position of every diagonal entry in the values.
    diag: Vec<usize>,
    /// The column order (coordinates), forward and inverse.
    col_fwd: Vec<usize>,
    col_inv: Vec<usize>,
    /// `K = M⁻¹ ∂F/∂x` and `D = M⁻¹ ∂F/∂v` in the pattern, 1/s² and 1/s.
    k: Vec<f64>,
    d: Vec<f64>,
    /// Inverse mass per coordinate, 1/kg.
    w: Vec<f64>,
    real: Lu<f64>,
    complex: Lu<c64>,
    /// The shifts the factorisations are for.
    sigma: f64,
    sigma_c: c64,
    /// Scratch for the factorisations and solves (sized for the complex ones).
    stack: Option<MemBuffer>,
    /// `K bₓ` (real and imaginary parts), and the complex right-hand side.
    kb: Vec<f64>,
    kb_im: Vec<f64>,
    rhs: Vec<c64>,
}

impl std::fmt::Debug for SecondOrderLu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SecondOrderLu").field("m", &self.m).field("nnz", &self.row_idx.len()).finish()
    }
}

impl SecondOrderLu {
    /// Evaluates `K` and `D` at the state `y = [x, v]` from the system's pair blocks (rebuilding
    /// the pattern when the pairs changed). False when the system offers no pair blocks.
    pub(super) fn evaluate(&mut self, jf: &mut dyn ForceJacobian, t: f64, y: &[f64]) -> bool {
        let m = y.len() / 2;
        let (x, v) = y.split_at(m);
        if m % 3 != 0 || !jf.pair_blocks(t, x, v, &mut self.blocks) || self.blocks.diag_x.len() != m {
            return false;
        }
        if self.m != m || self.pattern != self.blocks.pairs {
            self.build_pattern(m);
        }
        self.w.resize(m, 0.0);
        jf.inverse_mass(&mut self.w);
        let (k, d) = (&mut self.k, &mut self.d);
        k.fill(0.0);
        d.fill(0.0);
        let add = |vals: &mut [f64], s: Slot, b: &[f64; 9], sign: f64| {
            for r in 0..3 {
                for c in 0..3 {
                    vals[s.start + c * s.stride + r] += sign * b[3 * r + c];
                }
            }
        };
        for (p, s) in self.diag_slot.iter().enumerate() {
            for c in 0..3 {
                k[s.start + c * s.stride + c] += self.blocks.diag_x[3 * p + c];
                d[s.start + c * s.stride + c] += self.blocks.diag_v[3 * p + c];
            }
        }
        for (q, &[a, b]) in self.blocks.pairs.iter().enumerate() {
            let (ab, ba) = self.pair_slot[q];
            let (bx, bv) = (&self.blocks.dx[q], &self.blocks.dv[q]);
            for s in [self.diag_slot[a as usize], self.diag_slot[b as usize]] {
                add(k, s, bx, 1.0);
                add(d, s, bv, 1.0);
            }
            for s in [ab, ba] {
                add(k, s, bx, -1.0);
                add(d, s, bv, -1.0);
            }
        }
        // Rows times the inverse masses: accelerations (held points' rows vanish).
        for (e, &row) in self.row_idx.iter().enumerate() {
            k[e] *= self.w[row];
            d[e] *= self.w[row];
        }
        self.sigma = 0.0;
        true
    }

    /// The block pattern of the point graph, its column order and the scratch.
    fn build_pattern(&mut self, m: usize) {
        let points = m / 3;
        let mut rows: Vec<Vec<u32>> = (0..points as u32).map(|p| vec![p]).collect();
        for &[a, b] in &self.blocks.pairs {
            rows[a as usize].push(b);
            rows[b as usize].push(a);
        }
        for r in &mut rows {
            r.sort_unstable();
            r.dedup();
        }
        // The point graph for the ordering, then the coordinates' pattern: column 3j + c holds
        // rows 3r..3r + 3 of every point r beside j.
        let mut pcol = Vec::with_capacity(points + 1);
        let mut prow = Vec::new();
        pcol.push(0usize);
        for r in &rows {
            prow.extend(r.iter().map(|&i| i as usize));
            pcol.push(prow.len());
        }
        let mut perm = vec![0usize; points];
        let mut perm_inv = vec![0usize; points];
        let graph = SymbolicSparseColMatRef::new_checked(points, points, &pcol, None, &prow);
        let mut mem = MemBuffer::new(amd::order_scratch::<usize>(points, prow.len()));
        if amd::order(&mut perm, &mut perm_inv, graph, amd::Control::default(), MemStack::new(&mut mem))
            .is_err()
        {
            // The ordering only saves work: keep the natural order.
            perm.iter_mut().enumerate().for_each(|(i, p)| *p = i);
        }
        self.col_fwd = perm.iter().flat_map(|&p| [3 * p, 3 * p + 1, 3 * p + 2]).collect();
        self.col_inv = vec![0; m];
        for (new, &old) in self.col_fwd.iter().enumerate() {
            self.col_inv[old] = new;
        }
        self.col_ptr = Vec::with_capacity(m + 1);
        self.row_idx = Vec::with_capacity(9 * prow.len());
        self.col_ptr.push(0);
        self.diag_slot = vec![Slot::default(); points];
        for (j, r) in rows.iter().enumerate() {
            let stride = 3 * r.len();
            let start = self.row_idx.len();
            for _ in 0..3 {
                for &i in r {
                    let i = 3 * i as usize;
                    self.row_idx.extend([i, i + 1, i + 2]);
                }
                self.col_ptr.push(self.row_idx.len());
            }
            let at = r.binary_search(&(j as u32)).expect("a point is in its own column");
            self.diag_slot[j] = Slot { start: start + 3 * at, stride };
        }
        let slot = |row: u32, col: u32| {
            let r = &rows[col as usize];
            let start = self.col_ptr[3 * col as usize] + 3 * r.binary_search(&row).expect("in its column");
            Slot { start, stride: 3 * r.len() }
        };
        self.pair_slot = self.blocks.pairs.iter().map(|&[a, b]| (slot(a, b), slot(b, a))).collect();
        self.diag = (0..m)
            .map(|i| {
                let s = self.diag_slot[i / 3];
                s.start + (i % 3) * s.stride + i % 3
            })
            .collect();
        let nnz = self.row_idx.len();
        self.k = vec![0.0; nnz];
        self.d = vec![0.0; nnz];
        self.real = Lu { values: vec![0.0; nnz], row_fwd: vec![0; m], row_inv: vec![0; m], ..Lu::default() };
        self.complex = Lu {
            values: vec![c64::new(0.0, 0.0); nnz],
            row_fwd: vec![0; m],
            row_inv: vec![0; m],
            ..Lu::default()
        };
        self.stack = Some(MemBuffer::new(StackReq::any_of(&[
            factorize_simplicial_numeric_lu_scratch::<usize, c64>(m, m),
            solve_in_place_scratch::<usize, c64>(m, 1, Par::Seq),
        ])));
        self.kb = vec![0.0; m];
        self.kb_im = vec![0.0; m];
        self.rhs = vec![c64::new(0.0, 0.0); m];
        self.pattern.clone_from(&self.blocks.pairs);
        self.m = m;
    }

    /// Factorises `σ² I − σ D − K` for `σ = γ/h` and for `σ = (α − iβ)/h` (γ, α, β RADAU5's
    /// eigenvalues of A⁻¹). False when either is singular or not finite.
    pub(super) fn factorise(&mut self, gamma: f64, alpha: f64, beta: f64, h: f64) -> bool {
        let s = gamma / h;
        let sc = c64::new(alpha / h, -beta / h);
        let s2 = s * s;
        let sc2 = sc * sc;
        for e in 0..self.k.len() {
            let (k, d) = (self.k[e], self.d[e]);
            self.real.values[e] = -(s * d) - k;
            self.complex.values[e] = c64::new(-(sc.re * d) - k, -(sc.im * d));
        }
        for &e in &self.diag {
            self.real.values[e] += s2;
            self.complex.values[e] += sc2;
        }
        self.sigma = 0.0;
        let stack = self.stack.as_mut().expect("pattern built");
        // SAFETY: built by `build_pattern`: col_ptr increasing from 0 to row_idx's length, every
        // row index below m and sorted within its column.
        let symbolic = unsafe {
            SymbolicSparseColMatRef::new_unchecked(self.m, self.m, &self.col_ptr, None, &self.row_idx)
        };
        // SAFETY: col_fwd and col_inv are inverse permutations of 0..m (build_pattern).
        let col = unsafe { PermRef::new_unchecked(&self.col_fwd, &self.col_inv, self.m) };
        if !factor(&mut self.real, symbolic, col, stack) || !factor(&mut self.complex, symbolic, col, stack) {
            return false;
        }
        self.sigma = s;
        self.sigma_c = sc;
        true
    }

    /// Solves `(σ I − J) [X; V] = b` (the real σ) in place, `b = [bₓ, bᵥ]` the whole state's length.
    pub(super) fn solve_real(&mut self, b: &mut [f64]) {
        let m = self.m;
        let s = self.sigma;
        let (bx, bv) = b.split_at_mut(m);
        product(&self.col_ptr, &self.row_idx, &self.k, bx, &mut self.kb);
        for i in 0..m {
            bv[i] = s * bv[i] + self.kb[i];
        }
        let stack = self.stack.as_mut().expect("pattern built");
        // SAFETY: inverse permutations of 0..m (build_pattern; the factorisation's pivoting).
        let col = unsafe { PermRef::new_unchecked(&self.col_fwd, &self.col_inv, m) };
        let row = unsafe { PermRef::new_unchecked(&self.real.row_fwd, &self.real.row_inv, m) };
        self.real.lu.solve_in_place_with_conj(
            row,
            col,
            Conj::No,
            MatMut::from_column_major_slice_mut(bv, m, 1),
            Par::Seq,
            MemStack::new(stack),
        );
        for i in 0..m {
            bx[i] = (bx[i] + bv[i]) / s;
        }
    }

    /// Solves `(σ I − J) w = b` for the complex σ in place, `b = re + i·im` (each the state's
    /// length).
    pub(super) fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        let m = self.m;
        let s = self.sigma_c;
        let (xr, vr) = re.split_at_mut(m);
        let (xi, vi) = im.split_at_mut(m);
        product(&self.col_ptr, &self.row_idx, &self.k, xr, &mut self.kb);
        product(&self.col_ptr, &self.row_idx, &self.k, xi, &mut self.kb_im);
        for i in 0..m {
            self.rhs[i] = s * c64::new(vr[i], vi[i]) + c64::new(self.kb[i], self.kb_im[i]);
        }
        let stack = self.stack.as_mut().expect("pattern built");
        // SAFETY: as in `solve_real`.
        let col = unsafe { PermRef::new_unchecked(&self.col_fwd, &self.col_inv, m) };
        let row = unsafe { PermRef::new_unchecked(&self.complex.row_fwd, &self.complex.row_inv, m) };
        self.complex.lu.solve_in_place_with_conj(
            row,
            col,
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut self.rhs, m, 1),
            Par::Seq,
            MemStack::new(stack),
        );
        // 1/σ = conj(σ) / |σ|².
        let n2 = s.re * s.re + s.im * s.im;
        let inv = c64::new(s.re / n2, -s.im / n2);
        for i in 0..m {
            let v = self.rhs[i];
            let x = (c64::new(xr[i], xi[i]) + v) * inv;
            (xr[i], xi[i], vr[i], vi[i]) = (x.re, x.im, v.re, v.im);
        }
    }
}

/// `out = K u` (K in the pattern `col_ptr`, `row_idx`, column by column).
fn product(col_ptr: &[usize], row_idx: &[usize], k: &[f64], u: &[f64], out: &mut [f64]) {
    out.fill(0.0);
    for j in 0..u.len() {
        let uj = u[j];
        for e in col_ptr[j]..col_ptr[j + 1] {
            out[row_idx[e]] += k[e] * uj;
        }
    }
}

/// Factorises `lu.values` (in `pattern`) with the column order `col`. False when a value is not
/// finite or a pivot vanishes.
fn factor<T: ComplexField<Real = f64> + Copy>(
    lu: &mut Lu<T>,
    pattern: SymbolicSparseColMatRef<'_, usize>,
    col: PermRef<'_, usize>,
    stack: &mut MemBuffer,
) -> bool {
    if !lu.values.iter().all(is_finite) {
        return false;
    }
    let a = SparseColMatRef::new(pattern, &lu.values);
    if factorize_simplicial_numeric_lu(
        &mut lu.row_fwd,
        &mut lu.row_inv,
        &mut lu.lu,
        a,
        col,
        MemStack::new(stack),
    )
    .is_err()
    {
        return false;
    }
    // Each column of U ends with its diagonal: a zero or non-finite pivot leaves the factors useless.
    let u = lu.lu.u_factor_unsorted();
    (0..pattern.ncols()).all(|j| {
        u.val_of_col(j).last().is_some_and(|p| {
            let p = abs1(p);
            p > 0.0 && p.is_finite()
        })
    })
}
