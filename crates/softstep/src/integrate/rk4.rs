//! The classical fourth-order Runge–Kutta method, the article's RK4:
//! `k₁ = f(t, y)`, `k₂ = f(t + h/2, y + h/2 k₁)`, `k₃ = f(t + h/2, y + h/2 k₂)`,
//! `k₄ = f(t + h, y + h k₃)`, `y₁ = y + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`.
//!
//! - Order 4 (Kutta 1901; Hairer, Nørsett & Wanner, "Solving Ordinary Differential Equations I",
//!   1993, §II.1, Table 1.2).
//! - Stability: amplification `1 + z + z²/2 + z³/6 + z⁴/24`; the region meets the negative real
//!   axis at h·λ ≈ −2.785 and the imaginary axis at h·ω = 2√2 ≈ 2.828.
//! - Force evaluations per step: 4 (the caller's `f0` is k₁).

use super::{axpy_into, IntegrateError, Integrator, Method, Ode, StepReport, Workspace};

/// Classical RK4. Stateless.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rk4;

impl Integrator for Rk4 {
    fn method(&self) -> Method {
        Method::Rk4
    }

    fn step(
        &mut self,
        sys: &mut dyn Ode,
        t: f64,
        y: &mut [f64],
        f0: &[f64],
        h: f64,
        ws: &mut Workspace,
    ) -> Result<StepReport, IntegrateError> {
        let [tmp, k2, k3, k4] = ws.buffers::<4>(y.len());
        let k1 = f0;
        axpy_into(tmp, y, 0.5 * h, k1);
        sys.rhs(t + 0.5 * h, tmp, k2);
        axpy_into(tmp, y, 0.5 * h, k2);
        sys.rhs(t + 0.5 * h, tmp, k3);
        axpy_into(tmp, y, h, k3);
        sys.rhs(t + h, tmp, k4);
        let c = h / 6.0;
        for i in 0..y.len() {
            y[i] += c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        Ok(StepReport::fixed(h))
    }
}
