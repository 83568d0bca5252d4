//! The classical fourth-order Runge–Kutta method, the column's RK4:
//! `k₁ = f(t, y)`, `k₂ = f(t + h/2, y + h/2 k₁)`, `k₃ = f(t + h/2, y + h/2 k₂)`,
//! `k₄ = f(t + h, y + h k₃)`, `y₁ = y + h/6 (k₁ + 2k₂ + 2k₃ + k₄)`.
//!
//! - Order 4 (Kutta 1901; Hairer, Nørsett & Wanner, "Solving Ordinary Differential Equations I",
//!   1993, §II.1, Table 1.2).
//! - Stability: amplification `1 + z + z²/2 + z³/6 + z⁴/24`; the region meets the negative real
//!   axis at h·λ ≈ −2.785 and the imaginary axis at h·ω = 2√2 ≈ 2.828.
//! - Force evaluations per step: 4 (the caller's `f0` is k₁).

use super::{
    axpy_into, Chunked, Integrator, Method, Ode, SecondOrder, Start, StepReport, StepResult, Workspace,
};

/// Classical RK4. Stateless.
#[derive(Clone, Copy, Debug, Default)]
pub struct Rk4;

impl Integrator for Rk4 {
    built_in!(Method::Rk4);

    fn step(&mut self, sys: &mut dyn Ode, y: &mut [f64], at: Start<'_>, ws: &mut Workspace) -> StepResult {
        let Start { t, f0, h, .. } = at;
        let [tmp, k2, k3, k4] = ws.buffers::<4>(y.len());
        let k1 = f0;
        let c = h / 6.0;
        if let Some(second) = sys.second_order() {
            stages_second_order(second, t, y, k1, h, tmp, [&mut *k2, &mut *k3, &mut *k4]);
            let len = y.len();
            let out = Chunked::new(y);
            second.for_chunks(len, &|r| {
                // SAFETY: `for_chunks` gives each range to one worker.
                let y = unsafe { out.chunk(r.clone()) };
                combine(y, c, [&k1[r.clone()], &k2[r.clone()], &k3[r.clone()], &k4[r]]);
            });
        } else {
            stages(sys, t, y, k1, h, tmp, [&mut *k2, &mut *k3, &mut *k4]);
            combine(y, c, [k1, k2, k3, k4]);
        }
        Ok(StepReport::fixed(h))
    }
}

/// `y += c (k₁ + 2 (k₂ + k₃) + k₄)`, element by element.
fn combine(y: &mut [f64], c: f64, [k1, k2, k3, k4]: [&[f64]; 4]) {
    for i in 0..y.len() {
        y[i] += c * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
    }
}

/// k₂, k₃, k₄ of any `y' = f(t, y)`.
fn stages(sys: &mut dyn Ode, t: f64, y: &[f64], k1: &[f64], h: f64, tmp: &mut [f64], k: [&mut [f64]; 3]) {
    let [k2, k3, k4] = k;
    axpy_into(tmp, y, 0.5 * h, k1);
    sys.rhs(t + 0.5 * h, tmp, k2);
    axpy_into(tmp, y, 0.5 * h, k2);
    sys.rhs(t + 0.5 * h, tmp, k3);
    axpy_into(tmp, y, h, k3);
    sys.rhs(t + h, tmp, k4);
}

/// The same stages for `x' = v, v' = a(t, x, v)` (y = [x, v]), without copying: a stage's
/// velocity is its k's position part (`k_x = v_stage`), so it is written there directly and the
/// accelerations are evaluated at (stage x, k_x). The same operations on the same values as
/// [`stages`], so the same bits, with three fewer passes over the state. The stage vectors are
/// made on the system's workers ([`SecondOrder::for_chunks`]), element by element.
fn stages_second_order(
    sys: &mut dyn SecondOrder,
    t: f64,
    y: &[f64],
    k1: &[f64],
    h: f64,
    tmp: &mut [f64],
    k: [&mut [f64]; 3],
) {
    let n = y.len() / 2;
    let (x, v) = y.split_at(n);
    let xt = &mut tmp[..n];
    let mut prev = k1;
    // Stage i+1 sits at t + c and starts from y + c kᵢ.
    for (k, c) in k.into_iter().zip([0.5 * h, 0.5 * h, h]) {
        let (kx, kv) = k.split_at_mut(n);
        let (xo, ko) = (Chunked::new(xt), Chunked::new(kx));
        sys.for_chunks(n, &|r| {
            let (px, pv) = (&prev[r.clone()], &prev[n + r.start..n + r.end]);
            // SAFETY: `for_chunks` gives each range to one worker.
            let (xr, kr) = unsafe { (xo.chunk(r.clone()), ko.chunk(r.clone())) };
            axpy_into(xr, &x[r.clone()], c, px);
            axpy_into(kr, &v[r], c, pv);
        });
        sys.accel(t + c, xt, kx, kv);
        prev = k;
    }
}
