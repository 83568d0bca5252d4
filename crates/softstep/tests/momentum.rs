//! Newton's third law and infinite mass: internal spring forces conserve linear momentum, and a
//! pinned particle never moves whatever pulls on it.

mod common;

use glam::DVec3;
use proptest::prelude::*;
use softstep::{Method, MouseSpring};

const EXPLICIT: [Method; 6] =
    [Method::Euler, Method::SymplecticEuler, Method::Verlet, Method::Midpoint, Method::Heun, Method::Rk4];

fn momentum(w: &softstep::World) -> DVec3 {
    w.state().v().iter().zip(w.model().mass()).map(|(v, m)| *v * *m).sum()
}

#[test]
fn springs_conserve_momentum() {
    // The explicit methods apply the spring forces exactly; the implicit ones stop their linear
    // solver at a tolerance, so their momentum is conserved only to that tolerance.
    for method in EXPLICIT {
        let mut scene = common::wobbling_brick();
        scene.environment.drag = 0.0; // drag is external: switch it off
        let mut w = common::world(&scene, method);
        let p0 = momentum(&w);
        for _ in 0..2000 {
            w.step(0.002).unwrap();
        }
        let drift = (momentum(&w) - p0).length();
        assert!(drift < 1e-12, "{method}: momentum drifted by {drift:e}");
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(24))]
    /// Any pair of particles, any positions and velocities: the spring forces sum to zero.
    #[test]
    fn spring_forces_sum_to_zero(
        xs in proptest::collection::vec(-3.0f64..3.0, 24),
        vs in proptest::collection::vec(-2.0f64..2.0, 24),
    ) {
        let mut scene = common::scene("box-good");
        scene.environment.drag = 0.0;
        scene.environment.gravity = [0.0; 3];
        scene.environment.world_box = None;
        for (i, p) in scene.particles.iter_mut().enumerate() {
            p.position = [xs[3 * i], xs[3 * i + 1], xs[3 * i + 2]];
            p.velocity = [vs[3 * i], vs[3 * i + 1], vs[3 * i + 2]];
        }
        let mut w = common::world(&scene, Method::Euler);
        let p0 = momentum(&w);
        w.step(1e-3).unwrap();
        prop_assert!((momentum(&w) - p0).length() < 1e-12);
    }
}

#[test]
fn pinned_particle_never_moves() {
    for &method in Method::ALL {
        // rope-6: its springs (ks 150) are soft enough that even Euler, unstable on every undamped
        // oscillator, grows too little in 0.5 s at 1 ms for the detector (rope-10, ks 450, does not).
        let scene = common::scene("rope-6");
        let mut w = common::world(&scene, method);
        let anchor = w.state().x()[0];
        assert!(w.model().is_pinned(0));
        // Pull on the pinned end with the mouse and push it with the user force.
        w.external.mouse = Some(MouseSpring {
            stiffness: 50.0,
            target: anchor + DVec3::new(1.0, 1.0, 0.0),
            particles: vec![0, 5],
        });
        w.external.user_force = DVec3::new(3.0, 0.0, 1.0);
        w.external.user_particles = vec![0];
        for _ in 0..500 {
            w.step(1e-3).unwrap_or_else(|e| panic!("{method}: {e}"));
        }
        assert_eq!(w.state().x()[0], anchor, "{method} moved the pinned particle");
        assert_eq!(w.state().v()[0], DVec3::ZERO, "{method} gave the pinned particle a velocity");
    }
}

#[test]
fn a_spring_whose_ends_coincide_exerts_no_force_and_no_nan() {
    // Exactly together, and closer than 1.5e-154 m (where 1/|d|² would overflow): no direction,
    // no force. At 1e-100 m the compressed spring still pushes its ends apart along x.
    for (gap, pushes) in [(0.0, false), (1e-160, false), (1e-100, true)] {
        let mut scene = common::scene("pendulum");
        let mut end = scene.particles[0].position; // both ends at the pivot
        end[0] += gap;
        scene.particles[1].position = end;
        scene.springs[0].rest_length = Some(1.0);
        scene.environment.gravity = [0.0; 3];
        let mut w = common::world(&scene, Method::Rk4);
        w.step(1e-3).expect("no explosion, no NaN");
        assert!(w.state().is_finite(), "gap {gap}");
        let v = w.state().v()[1];
        if pushes {
            assert!(v.x > 0.0 && v.y == 0.0 && v.z == 0.0, "gap {gap}: {v}");
        } else {
            assert_eq!(v, DVec3::ZERO, "gap {gap}: no direction, so no force");
        }
    }
}
