//! The world box: no particle ever ends a step outside it, bounces lose energy by restitution,
//! and resting particles neither tunnel nor stick.

mod common;

use proptest::prelude::*;
use softstep::Method;

proptest! {
    #![proptest_config(ProptestConfig::with_cases(16))]
    /// Fast random throws, any method: every step ends with every particle inside the box.
    #[test]
    fn no_particle_ends_a_step_outside_the_box(
        vs in proptest::collection::vec(-40.0f64..40.0, 24),
        method_index in 0usize..6,
        restitution in 0.0f64..1.0,
    ) {
        let methods = [Method::Euler, Method::SymplecticEuler, Method::Verlet, Method::Midpoint, Method::Heun, Method::Rk4];
        let mut scene = common::scene("box-good");
        scene.environment.restitution = restitution;
        scene.simulation.energy_tolerance = 1e9;
        for (i, p) in scene.particles.iter_mut().enumerate() {
            p.velocity = [vs[3 * i], vs[3 * i + 1], vs[3 * i + 2]];
        }
        let mut w = common::world(&scene, methods[method_index]);
        let half = 7.5;
        for _ in 0..300 {
            if w.step(0.01).is_err() {
                break;
            }
            for x in w.state().x() {
                prop_assert!(x.abs().max_element() <= half, "particle at {x} outside ±{half}");
            }
        }
    }
}

/// One particle at rest 3 m above the floor (y = −2) of a 4 m box, gravity 9.81 m/s², no drag,
/// under RK4.
fn dropped_particle(restitution: f64) -> softstep::World {
    let mut s = common::scene("drag");
    s.environment.drag = 0.0;
    s.environment.gravity = [0.0, -9.81, 0.0];
    s.environment.restitution = restitution;
    s.environment.world_box = Some([4.0, 4.0, 4.0]);
    s.particles[0].velocity = [0.0; 3];
    s.particles[0].position = [0.0, 1.0, 0.0];
    common::world(&s, Method::Rk4)
}

#[test]
fn a_bounce_reverses_the_normal_velocity_scaled_by_restitution() {
    // One free particle dropped straight down, no drag: it must come back up to e² of its height.
    let mut w = dropped_particle(0.5);
    let mut peak_after = f64::NEG_INFINITY;
    let mut bounced = false;
    for _ in 0..3000 {
        w.step(1e-3).unwrap();
        let v = w.state().v()[0].y;
        if v > 0.0 {
            bounced = true;
        }
        if bounced {
            peak_after = peak_after.max(w.state().x()[0].y);
        }
        if bounced && v < 0.0 {
            break;
        }
    }
    // Height above the floor after the bounce: e² × 3 m = 0.75 m.
    let rebound = peak_after + 2.0;
    assert!((rebound - 0.75).abs() < 0.01, "rebound height {rebound}, expected 0.75");
    assert!(w.audit().dissipated_restitution > 0.0);
}

#[test]
fn a_resting_brick_stays_on_the_floor_without_sinking_or_sticking() {
    let mut w = common::world(&common::scene("box-good"), Method::Rk4);
    assert_eq!(common::run(&mut w, 0.01, 60.0), None);
    let min_y = w.state().x().iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    assert!((-7.5..-7.4).contains(&min_y), "bottom at {min_y}: resting on the floor at −7.5");
    let speed = w.state().v().iter().map(|v| v.length()).fold(0.0, f64::max);
    assert!(speed < 0.05, "settled, fastest particle {speed} m/s");
}

#[test]
fn a_falling_particle_meets_the_floor_without_a_search() {
    // A particle falls onto the floor at about 7.7 m/s with a 10 ms step: it would cross up to
    // 77 mm in a step, 385 times the contact tolerance (1e-4 of the 2 m half-box), which halving
    // needs 9 trials to resolve. Under gravity alone the constant-acceleration prediction is
    // exact, so the step stops at the contact itself: the step that meets the floor costs its 4
    // evaluations to the contact and 4 for the rest of the step after the bounce, no search.
    let mut w = dropped_particle(1.0);
    for _ in 0..200 {
        let (evals, contacts) = (w.stats().force_evaluations, w.stats().contacts);
        let v_before = w.state().v()[0].y;
        w.step(0.01).unwrap();
        if w.stats().contacts > contacts {
            assert_eq!(w.stats().force_evaluations - evals, 8, "evaluations in the contact step");
            // Elastic: the speed after the bounce is the speed at impact, up to the gravity
            // gained over the rest of the step and the tolerance's worth of fall.
            let v_after = w.state().v()[0].y;
            assert!(
                v_after > 0.0 && (v_after - (-v_before)).abs() < 9.81 * 0.01 + 0.05,
                "{v_before} → {v_after}"
            );
            assert!(w.state().x()[0].y >= -2.0 && w.state().x()[0].y < -2.0 + 0.1);
            return;
        }
    }
    panic!("the particle never reached the floor");
}
