//! The DETEST non-stiff test set (Hull, Enright, Fellen & Sedgwick, "Comparing numerical methods
//! for ordinary differential equations", SIAM J. Numer. Anal. 9, 1972), on t ∈ [0, 20]: classes
//! A (single equations), B (small systems), C (linear chains), D (two-body orbits of
//! eccentricity 0.1 … 0.9) and E (second-order equations written as first-order systems).
//!
//! C5 (the five outer planets) and E1 (a Bessel equation) are left out: their constants could not
//! be checked against the paper here. References: the exact end values for A1–A4 and D1–D5
//! (Kepler's equation solved by Newton's method), else dormand-prince at rtol = atol = 1e-13 —
//! which matches the exact values of A1–A4 and D1–D5 to 1e-10 (a test checks that).

use crate::integrate::Ode;
use crate::ode::{solve, SolveError, StepControl};
use crate::Method;

/// One DETEST problem, by its name (`"A1"` … `"E5"`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Detest(pub &'static str);

/// The problems implemented, in order.
pub const PROBLEMS: [&str; 23] = [
    "A1", "A2", "A3", "A4", "A5", "B1", "B2", "B3", "B4", "B5", "C1", "C2", "C3", "C4", "D1", "D2", "D3",
    "D4", "D5", "E2", "E3", "E4", "E5",
];

/// The end of every DETEST interval.
pub const T_END: f64 = 20.0;

impl Detest {
    /// Every implemented problem.
    pub fn all() -> impl Iterator<Item = Detest> {
        PROBLEMS.iter().map(|&p| Detest(p))
    }

    fn eccentricity(self) -> f64 {
        match self.0 {
            "D1" => 0.1,
            "D2" => 0.3,
            "D3" => 0.5,
            "D4" => 0.7,
            _ => 0.9,
        }
    }

    /// The initial state.
    pub fn y0(self) -> Vec<f64> {
        match self.0 {
            "A1" | "A2" | "A3" | "A4" => vec![1.0],
            "A5" => vec![4.0],
            "B1" => vec![1.0, 3.0],
            "B2" => vec![2.0, 0.0, 1.0],
            "B3" => vec![1.0, 0.0, 0.0],
            "B4" => vec![3.0, 0.0, 0.0],
            "B5" => vec![0.0, 1.0, 1.0],
            "C1" | "C2" | "C3" => {
                let mut y = vec![0.0; 10];
                y[0] = 1.0;
                y
            }
            "C4" => {
                let mut y = vec![0.0; 51];
                y[0] = 1.0;
                y
            }
            "E2" => vec![2.0, 0.0],
            "E3" => vec![0.0, 0.0],
            "E4" => vec![30.0, 0.0],
            "E5" => vec![0.0, 0.0],
            _ => {
                let e = self.eccentricity();
                vec![1.0 - e, 0.0, 0.0, ((1.0 + e) / (1.0 - e)).sqrt()]
            }
        }
    }

    /// The exact end state, where it has a closed form.
    pub fn exact(self) -> Option<Vec<f64>> {
        let t = T_END;
        Some(match self.0 {
            "A1" => vec![(-t).exp()],
            "A2" => vec![1.0 / (t + 1.0).sqrt()],
            "A3" => vec![t.sin().exp()],
            "A4" => vec![20.0 / (1.0 + 19.0 * (-t / 4.0).exp())],
            "D1" | "D2" | "D3" | "D4" | "D5" => {
                // Kepler's equation E − e sin E = t (period 2π), by Newton from E = t.
                let e = self.eccentricity();
                let mut big_e = t;
                for _ in 0..50 {
                    big_e -= (big_e - e * big_e.sin() - t) / (1.0 - e * big_e.cos());
                }
                let (s, c) = big_e.sin_cos();
                let w = (1.0 - e * e).sqrt();
                let edot = 1.0 / (1.0 - e * c);
                vec![c - e, w * s, -s * edot, w * c * edot]
            }
            _ => return None,
        })
    }

    /// The reference end state: exact where known, else dormand-prince at rtol = atol = 1e-13.
    pub fn reference(self) -> Result<Vec<f64>, SolveError> {
        match self.exact() {
            Some(y) => Ok(y),
            None => self.tight_run(),
        }
    }

    /// dormand-prince at rtol = atol = 1e-13.
    pub fn tight_run(self) -> Result<Vec<f64>, SolveError> {
        let control =
            StepControl { max_step: T_END, min_step: 1e-14, ..StepControl::tolerances(1e-13, 1e-13) };
        let mut sys = self;
        Ok(solve(&mut sys, Method::DormandPrince.integrator(), control, 0.0, &self.y0(), T_END)?.0)
    }
}

impl Ode for Detest {
    fn dim(&self) -> usize {
        self.y0().len()
    }

    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) {
        match self.0 {
            "A1" => d[0] = -y[0],
            "A2" => d[0] = -0.5 * y[0] * y[0] * y[0],
            "A3" => d[0] = y[0] * t.cos(),
            "A4" => d[0] = 0.25 * y[0] * (1.0 - y[0] / 20.0),
            "A5" => d[0] = (y[0] - t) / (y[0] + t),
            "B1" => {
                d[0] = 2.0 * (y[0] - y[0] * y[1]);
                d[1] = -(y[1] - y[0] * y[1]);
            }
            "B2" => {
                d[0] = -y[0] + y[1];
                d[1] = y[0] - 2.0 * y[1] + y[2];
                d[2] = y[1] - y[2];
            }
            "B3" => {
                d[0] = -y[0];
                d[1] = y[0] - y[1] * y[1];
                d[2] = y[1] * y[1];
            }
            "B4" => {
                let r = (y[0] * y[0] + y[1] * y[1]).sqrt();
                d[0] = -y[1] - y[0] * y[2] / r;
                d[1] = y[0] - y[1] * y[2] / r;
                d[2] = y[0] / r;
            }
            "B5" => {
                d[0] = y[1] * y[2];
                d[1] = -y[0] * y[2];
                d[2] = -0.51 * y[0] * y[1];
            }
            "C1" => {
                d[0] = -y[0];
                for i in 1..9 {
                    d[i] = y[i - 1] - y[i];
                }
                d[9] = y[8];
            }
            "C2" => {
                d[0] = -y[0];
                for i in 1..9 {
                    d[i] = i as f64 * y[i - 1] - (i + 1) as f64 * y[i];
                }
                d[9] = 9.0 * y[8];
            }
            "C3" | "C4" => {
                let n = y.len();
                for i in 0..n {
                    let left = if i > 0 { y[i - 1] } else { 0.0 };
                    let right = if i + 1 < n { y[i + 1] } else { 0.0 };
                    d[i] = left - 2.0 * y[i] + right;
                }
            }
            "E2" => {
                d[0] = y[1];
                d[1] = (1.0 - y[0] * y[0]) * y[1] - y[0];
            }
            "E3" => {
                d[0] = y[1];
                d[1] = y[0] * y[0] * y[0] / 6.0 - y[0] + 2.0 * (2.78535 * t).sin();
            }
            "E4" => {
                d[0] = y[1];
                d[1] = 0.032 - 0.4 * y[1] * y[1];
            }
            "E5" => {
                d[0] = y[1];
                d[1] = (1.0 + y[1] * y[1]).sqrt() / (25.0 - t);
            }
            _ => {
                let r2 = y[0] * y[0] + y[1] * y[1];
                let r3 = r2 * r2.sqrt();
                d[0] = y[2];
                d[1] = y[3];
                d[2] = -y[0] / r3;
                d[3] = -y[1] / r3;
            }
        }
    }
}

/// How far `y` ends from `reference`, in tolerances: `max |yᵢ − refᵢ| / (tol (1 + |refᵢ|))`.
pub fn error_in_tolerances(y: &[f64], reference: &[f64], tol: f64) -> f64 {
    y.iter().zip(reference).map(|(a, b)| (a - b).abs() / (tol * (1.0 + b.abs()))).fold(0.0, f64::max)
}

/// `method` at rtol = atol = `tol` on `problem`: its end error in tolerances and its evaluations.
pub fn detest_run(
    problem: Detest,
    method: Method,
    tol: f64,
    reference: &[f64],
) -> Result<(f64, u64), SolveError> {
    let control = StepControl { max_step: T_END, min_step: 1e-14, ..StepControl::tolerances(tol, tol) };
    let mut sys = problem;
    let (y, work) = solve(&mut sys, method.integrator(), control, 0.0, &problem.y0(), T_END)?;
    Ok((error_in_tolerances(&y, reference, tol), work.evaluations))
}
