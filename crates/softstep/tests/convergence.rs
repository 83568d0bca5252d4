//! Order of accuracy: each fixed-step method's error at a fixed time falls as hᵖ with p its order.

mod common;

use softstep::integrate::Method;

/// Final positions and velocities after `duration` with step `h`.
fn final_state(method: Method, h: f64, duration: f64) -> Vec<f64> {
    let scene = common::wobbling_brick();
    let mut w = common::world(&scene, method);
    let n = (duration / h).round() as usize;
    for _ in 0..n {
        w.step(h).expect("no explosion on the smooth scene");
    }
    w.state().y().to_vec()
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Log–log slope of error against h, the error measured against a much finer RK4 run.
fn measured_order(method: Method, hs: &[f64]) -> f64 {
    let duration = 2.0;
    let reference = final_state(Method::Rk4, 1e-4, duration);
    let pts: Vec<(f64, f64)> =
        hs.iter().map(|&h| (h.ln(), max_diff(&final_state(method, h, duration), &reference).ln())).collect();
    let n = pts.len() as f64;
    let (mx, my) = (pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n);
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

fn assert_order(method: Method, hs: &[f64]) {
    let p = measured_order(method, hs);
    let expected = method.order() as f64;
    assert!((p - expected).abs() <= 0.15, "{method}: measured order {p:.3}, expected {expected} ± 0.15");
}

#[test]
fn euler_converges_at_order_1() {
    assert_order(Method::Euler, &[0.004, 0.002, 0.001, 0.0005]);
}

#[test]
fn symplectic_euler_converges_at_order_1() {
    assert_order(Method::SymplecticEuler, &[0.004, 0.002, 0.001, 0.0005]);
}

#[test]
fn verlet_converges_at_order_2() {
    assert_order(Method::Verlet, &[0.02, 0.01, 0.005, 0.0025]);
}

#[test]
fn midpoint_converges_at_order_2() {
    assert_order(Method::Midpoint, &[0.02, 0.01, 0.005, 0.0025]);
}

#[test]
fn heun_converges_at_order_2() {
    assert_order(Method::Heun, &[0.02, 0.01, 0.005, 0.0025]);
}

#[test]
fn rk4_converges_at_order_4() {
    assert_order(Method::Rk4, &[0.04, 0.02, 0.01, 0.005]);
}
