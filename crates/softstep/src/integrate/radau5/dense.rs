//! radau5's dense linear algebra, for any `y' = f(t, y)` of at most [`super::DENSE_LIMIT`]
//! components: the Jacobian as a dense matrix (the system's own, assembled from force Jacobians,
//! or by forward differences) and `nalgebra`'s partial-pivoting LU of `γ/h − J` (real) and
//! `(α − iβ)/h − J` (complex). A factorisation allocates its permutation; solves allocate nothing.

// Numerical loops index several arrays of one length.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Complex, DMatrix, DVectorViewMut, Dyn, LU};

use super::UROUND;
use crate::ode::{JacobianMode, Ode};

/// The dense Jacobian and its two factorisations.
#[derive(Clone, Debug)]
pub(super) struct DenseLu {
    jac: DMatrix<f64>,
    lu_real: Option<LU<f64, Dyn, Dyn>>,
    lu_complex: Option<LU<Complex<f64>, Dyn, Dyn>>,
    /// Complex right-hand side / solution buffer.
    cbuf: Vec<Complex<f64>>,
}

impl DenseLu {
    /// Storage for a system of `n` components.
    pub(super) fn new(n: usize) -> Self {
        DenseLu {
            jac: DMatrix::zeros(n, n),
            lu_real: None,
            lu_complex: None,
            cbuf: vec![Complex::new(0.0, 0.0); n],
        }
    }

    /// Evaluates the Jacobian at `(t, y)` (`f0 = f(t, y)`), from the best source the system has:
    /// its own; else, for a second-order system with force Jacobians, their exact products,
    /// `J = [[0, I], [M⁻¹ ∂F/∂x, M⁻¹ ∂F/∂v]]`; else forward differences (one evaluation per
    /// component).
    pub(super) fn evaluate(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &[f64],
        f0: &[f64],
        ws: &mut [&mut [f64]; 2],
    ) {
        let n = y.len();
        let jac = self.jac.as_mut_slice();
        if sys.dense_jacobian(t, y, jac) {
            return;
        }
        let [yd, fd] = ws;
        if let Some(jf) = sys.second_order().and_then(|so| so.jacobian()) {
            // J = [[0, I], [W ∂F/∂x, W ∂F/∂v]], W the inverse masses; column k of ∂F/∂x (∂F/∂v)
            // is the product with the k-th unit vector.
            let m = n / 2;
            let (x, v) = y.split_at(m);
            let (w, rest) = yd.split_at_mut(m);
            let (u, _) = rest.split_at_mut(m);
            let (out, _) = fd.split_at_mut(m);
            jf.inverse_mass(w);
            jac.fill(0.0);
            u.fill(0.0);
            for k in 0..m {
                jac[k + (m + k) * n] = 1.0;
                u[k] = 1.0;
                for (part, (alpha, beta)) in [(0, (1.0, 0.0)), (m, (0.0, 1.0))] {
                    jf.apply(t, x, v, u, alpha, beta, JacobianMode::Exact, out);
                    let col = &mut jac[(part + k) * n..(part + k + 1) * n];
                    for i in 0..m {
                        col[m + i] = w[i] * out[i];
                    }
                }
                u[k] = 0.0;
            }
            return;
        }
        // Forward differences, RADAU5's increment √(u · max(1e-5, |yⱼ|)).
        yd.copy_from_slice(y);
        for j in 0..n {
            let delta = (UROUND * y[j].abs().max(1e-5)).sqrt();
            yd[j] = y[j] + delta;
            sys.rhs(t, yd, fd);
            yd[j] = y[j];
            for i in 0..n {
                jac[i + j * n] = (fd[i] - f0[i]) / delta;
            }
        }
    }

    /// Factorises `γ/h − J` and `(α − iβ)/h − J` (reusing the matrices' storage). False when
    /// either is singular.
    pub(super) fn factorise(&mut self, gamma: f64, alpha: f64, beta: f64, h: f64) -> bool {
        let n = self.jac.nrows();
        let mut real = match self.lu_real.take() {
            Some(lu) => lu.l_unpack(),
            None => DMatrix::zeros(n, n),
        };
        let mut complex = match self.lu_complex.take() {
            Some(lu) => lu.l_unpack(),
            None => DMatrix::zeros(n, n),
        };
        let (g, s) = (gamma / h, Complex::new(alpha / h, -beta / h));
        for ((r, c), &j) in real.iter_mut().zip(complex.iter_mut()).zip(self.jac.iter()) {
            *r = -j;
            *c = Complex::new(-j, 0.0);
        }
        for i in 0..n {
            real[(i, i)] += g;
            complex[(i, i)] += s;
        }
        let (lr, lc) = (LU::new(real), LU::new(complex));
        let ok = lr.is_invertible() && lc.is_invertible();
        self.lu_real = Some(lr);
        self.lu_complex = Some(lc);
        ok
    }

    /// Solves `(γ/h − J) x = b` in place.
    pub(super) fn solve_real(&self, b: &mut [f64]) {
        let n = b.len();
        let lu = self.lu_real.as_ref().expect("factorised before solving");
        lu.solve_mut(&mut DVectorViewMut::from_slice(b, n));
    }

    /// Solves `((α − iβ)/h − J) w = b` in place, `b = re + i·im`.
    pub(super) fn solve_complex(&mut self, re: &mut [f64], im: &mut [f64]) {
        let n = re.len();
        for i in 0..n {
            self.cbuf[i] = Complex::new(re[i], im[i]);
        }
        let lu = self.lu_complex.as_ref().expect("factorised before solving");
        lu.solve_mut(&mut DVectorViewMut::from_slice(&mut self.cbuf, n));
        for i in 0..n {
            re[i] = self.cbuf[i].re;
            im[i] = self.cbuf[i].im;
        }
    }
}
