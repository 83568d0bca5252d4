//! Energy behaviour of the integrators on an undamped oscillator: the symplectic methods keep the
//! energy error bounded over 10⁵ steps, explicit Euler's grows; and the audit books it all.

mod common;

use softstep::{Method, World};

/// The pendulum preset as a pure undamped spring oscillator: no gravity, no drag, no walls.
fn oscillator(method: Method) -> World {
    let mut s = common::scene("pendulum");
    s.environment.gravity = [0.0; 3];
    s.environment.drag = 0.0;
    s.environment.world_box = None;
    s.particles[1].position = [1.3, 2.0, 0.0]; // stretched 0.3 m beyond its rest length of 1 m
    s.springs[0].rest_length = Some(1.0);
    s.simulation.energy_tolerance = 1e9; // watch the energy, don't stop on it
    common::world(&s, method)
}

/// Largest relative energy error over `steps` steps of `h`.
fn worst_energy_error(method: Method, h: f64, steps: usize) -> (f64, f64) {
    let mut w = oscillator(method);
    let e0 = w.energy().total();
    let mut worst: f64 = 0.0;
    for _ in 0..steps {
        w.step(h).unwrap();
        worst = worst.max((w.energy().total() - e0).abs() / e0);
    }
    (worst, (w.energy().total() - e0) / e0)
}

#[test]
fn symplectic_euler_and_verlet_keep_undamped_energy_bounded() {
    // ω = √50 ≈ 7.07 rad/s, h·ω ≈ 0.07: well inside the stability limit of 2.
    for method in [Method::SymplecticEuler, Method::Verlet] {
        let (short, _) = worst_energy_error(method, 0.01, 1_000);
        let (long, _) = worst_energy_error(method, 0.01, 100_000);
        assert!(long < 0.1, "{method}: energy error {long} over 10^5 steps");
        // Bounded: a hundred times longer does not mean a larger worst error (beyond a margin).
        assert!(long < 1.5 * short.max(1e-6), "{method}: error grew from {short} to {long}");
    }
}

#[test]
fn explicit_euler_energy_grows_on_an_undamped_oscillator() {
    // Each step multiplies the energy by about 1 + (hω)²: at h·ω ≈ 0.0035 that is e^1.25 over 10⁵ steps.
    let (_, after_1k) = worst_energy_error(Method::Euler, 0.0005, 1_000);
    let (_, after_100k) = worst_energy_error(Method::Euler, 0.0005, 100_000);
    assert!(after_1k > 0.0 && after_100k > 100.0 * after_1k, "Euler energy: {after_1k} then {after_100k}");
}

#[test]
fn the_energy_ledger_balances_under_rk4() {
    // gona-blow lands, bounces and settles: initial = final + dissipated (to 1% of what was lost).
    let mut w = common::world(&common::scene("gona-blow"), Method::Rk4);
    assert_eq!(common::run(&mut w, 0.005, 60.0), None);
    let a = w.audit();
    let lost = a.initial.total() - w.energy().total();
    assert!(lost > 1.0, "the brick must have lost energy landing, lost {lost}");
    assert!((a.dissipated() - lost).abs() < 0.01 * lost, "dissipated {} vs lost {lost}", a.dissipated());
    assert!(a.dissipated_drag > 0.0 && a.dissipated_damping > 0.0 && a.dissipated_restitution > 0.0);
}

#[test]
fn mouse_work_is_booked_as_external_work() {
    let mut w = oscillator(Method::Rk4);
    w.external.mouse = Some(softstep::MouseSpring {
        stiffness: 5.0,
        target: glam::DVec3::new(1.0, 4.0, 0.0),
        particles: vec![1],
    });
    let e0 = w.energy().total();
    for _ in 0..2000 {
        w.step(1e-3).unwrap();
    }
    w.audit_final().unwrap(); // books the last step's work
                              // The mouse spring is not part of the system's energy: its work explains the change.
    let change = w.energy().total() - e0;
    let work = w.audit().external_work;
    assert!(work.abs() > 0.1, "the mouse did work {work}");
    assert!((change - work).abs() < 1e-3 * work.abs().max(1.0), "energy change {change} vs work {work}");
}
