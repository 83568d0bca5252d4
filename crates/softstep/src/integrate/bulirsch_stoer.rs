//! Bulirsch–Stoer: Gragg's modified midpoint rule with polynomial extrapolation in h², adaptive
//! in order and step (the extrapolation code ODEX of Hairer, Nørsett & Wanner, "Solving ODEs I",
//! 2nd ed., 1993, §II.9, in a simplified form; Bulirsch & Stoer, Numer. Math. 8, 1966).
//!
//! - Gragg: with `n` substeps of `H/n`, `z₀ = y`, `z₁ = z₀ + (H/n) f(z₀)`,
//!   `zₘ₊₁ = zₘ₋₁ + 2 (H/n) f(zₘ)`; `T_{j,1} = z_n` has an asymptotic error expansion in even powers
//!   of H/n (for even n), so Aitken–Neville extrapolation
//!   `T_{j,k+1} = T_{j,k} + (T_{j,k} − T_{j−1,k}) / ((n_j / n_{j−k})² − 1)` gains two orders a column.
//! - Step-number sequence n = 2, 4, 6, 8, … (Deuflhard's harmonic sequence ×2), at most 8 rows:
//!   `T_{k,k}` has order 2k. The error estimate of column k is `|T_{k,k} − T_{k,k−1}|`, trusted
//!   only when the table converges: a step is accepted on column k only if that estimate is at
//!   most 1 (in tolerances) and at most 0.1 of column k − 1's, or at most 0.1 outright
//!   (Deuflhard's convergence monitor,
//!   Numer. Math. 41, 1983; ODEX checks the same window k − 1, k, k + 1).
//! - Order and step: after each accepted step, the work per unit step `W_k = A_k / H_k` (A_k the
//!   evaluations to build row k, `H_k = H · 0.94 (0.65 / err_k)^(1/(2k−1))`) picks the next column
//!   and step (ODEX's rule: go one column up when that promises less work).
//! - Force evaluations per step: n₁ + … + n_k − k + 1 (the caller's `f0` starts every row).
//!   At fixed steps ([`crate::ode::StepControl::error_control`] off) it builds the starting 6 rows: order 12, 37
//!   evaluations (the numbers in [`Method::order`] and [`Method::evaluations_per_step`]).
//! - Stability: adaptive. Very efficient at tight tolerances on smooth problems.

use super::{Integrator, Method, Ode, Start, StepReport, StepResult, Workspace};
use crate::ode::control::{error_norm, first_trial, initial_step, keep_trial, pow};

/// Most rows of the extrapolation table.
pub const MAX_ROWS: usize = 8;

/// How much a column's error estimate must fall below the previous column's before a step is
/// accepted on it: in the asymptotic regime each column gains a factor ~ (H/n)², and only there is
/// `|T_{k,k} − T_{k,k−1}|` an estimate of the error. Without this test, large steps taken outside
/// that regime (the apocentre of an eccentric orbit) were accepted on an estimate up to 10× too
/// small: DETEST D5 ended 2,300 tolerances off at 1e-7 (now ~320, for 6 % more evaluations).
const CONVERGED: f64 = 0.1;

fn substeps(j: usize) -> usize {
    2 * (j + 1)
}

/// Evaluations to build rows 0..=j (f0 shared by all rows, counted once).
fn work(j: usize) -> f64 {
    1.0 + (0..=j).map(|i| substeps(i) as f64 - 1.0).sum::<f64>()
}

/// Bulirsch–Stoer extrapolation with adaptive order and step.
#[derive(Clone, Debug)]
pub struct BulirschStoer {
    next_h: Option<f64>,
    /// Target column (0-based row index of the final row).
    k_target: usize,
}

impl Default for BulirschStoer {
    fn default() -> Self {
        BulirschStoer { next_h: None, k_target: 4 }
    }
}

impl Integrator for BulirschStoer {
    built_in!(Method::BulirschStoer);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, f0, h, control } = at;
        let dim = y.len();
        let tol = control;
        let [y0, mut cur, mut nxt, mut za, mut zb, fz, t0, t1, t2, t3, t4, t5, t6, t7] =
            ws.buffers::<14>(dim);
        let table: [&mut [f64]; MAX_ROWS] = [t0, t1, t2, t3, t4, t5, t6, t7];
        let order = 2 * self.k_target as u32 + 2;
        let mut h_try =
            first_trial(tol, self.next_h, h, |h| initial_step(sys, t, y, f0, order, h, tol, za, zb));
        y0.copy_from_slice(y);
        let mut rejected = 0;
        let mut errs = [f64::INFINITY; MAX_ROWS];
        loop {
            let last_row = (self.k_target + 1).min(MAX_ROWS - 1);
            let mut accepted_row = None;
            for j in 0..=last_row {
                // Gragg's modified midpoint with n substeps into `cur`.
                let n = substeps(j);
                let hs = h_try / n as f64;
                za.copy_from_slice(y0);
                for d in 0..dim {
                    zb[d] = y0[d] + hs * f0[d];
                }
                for m in 1..n {
                    sys.rhs(t + m as f64 * hs, zb, fz);
                    for d in 0..dim {
                        za[d] += 2.0 * hs * fz[d];
                    }
                    std::mem::swap(&mut za, &mut zb);
                }
                cur.copy_from_slice(zb);
                // Aitken–Neville: fold the new row into the table.
                for l in 1..=j {
                    let q = n as f64 / substeps(j - l) as f64;
                    let r = q * q - 1.0;
                    for d in 0..dim {
                        nxt[d] = cur[d] + (cur[d] - table[l - 1][d]) / r;
                    }
                    table[l - 1].copy_from_slice(cur);
                    if l == j {
                        for d in 0..dim {
                            za[d] = nxt[d] - cur[d];
                        }
                        errs[j] = error_norm(za, y0, nxt, tol);
                    }
                    std::mem::swap(&mut cur, &mut nxt);
                }
                table[j].copy_from_slice(cur);
                // The estimate is trusted only once the table converges (Deuflhard's convergence
                // monitor): the new column must gain a factor CONVERGED over the last one — or
                // be so small that even an estimate CONVERGED times too small meets the tolerance
                // (near round-off the columns stop gaining).
                let converging = j >= 1 && (errs[j] <= CONVERGED * errs[j - 1] || errs[j] <= CONVERGED);
                if tol.error_control && converging && j + 1 >= self.k_target && errs[j] <= 1.0 {
                    accepted_row = Some(j);
                    break;
                }
            }
            let h_of = |j: usize| -> f64 {
                let e = errs[j].max(1e-10);
                let expo = 1.0 / (2 * j + 1) as f64;
                let fac = (0.94 * pow(0.65 / e, expo)).clamp(0.02, 4.0);
                h_try * fac
            };
            // No row met the tolerance: keep the last one anyway (no error control, or the
            // smallest step under MinStepPolicy::Accept), fail at the smallest step, or retry.
            let keep_last = accepted_row.is_none()
                && keep_trial(tol, false, errs[last_row], t, h_try).inspect_err(|_| y.copy_from_slice(y0))?;
            match accepted_row {
                Some(k) => {
                    y.copy_from_slice(&table[k][..]);
                    // Order and step selection by work per unit step.
                    let mut best = k;
                    if k >= 2 && work(k - 1) / h_of(k - 1) < 0.9 * work(k) / h_of(k) {
                        best = k - 1;
                    }
                    let mut h_new = h_of(best);
                    if best == k && k + 1 < MAX_ROWS && rejected == 0 {
                        let w_prev = if k >= 2 { work(k - 1) / h_of(k - 1) } else { f64::INFINITY };
                        if work(k) / h_of(k) < 0.9 * w_prev {
                            best = k + 1;
                            h_new = h_of(k) * work(k + 1) / work(k);
                        }
                    }
                    if rejected > 0 {
                        h_new = h_new.min(h_try);
                    }
                    self.k_target = best.clamp(2, MAX_ROWS - 2);
                    let h_new = h_new.max(tol.min_step);
                    self.next_h = Some(h_new);
                    return Ok(StepReport::adaptive(h_try, h_new, rejected));
                }
                None if keep_last => {
                    y.copy_from_slice(&table[last_row][..]);
                    self.next_h = Some(tol.min_step);
                    return Ok(StepReport::adaptive(h_try, tol.min_step, rejected));
                }
                None => {
                    rejected += 1;
                    let h_new = h_of(last_row).min(0.5 * h_try);
                    h_try = if h_new.is_finite() { h_new } else { 0.2 * h_try };
                    h_try = h_try.max(tol.min_step);
                }
            }
        }
    }

    fn restart(&mut self) {
        self.next_h = None;
        self.k_target = 4;
    }
}
