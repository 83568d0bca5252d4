//! The stability predictor against the measurement. Linearised at its start, a scene's stiffest
//! mode (ω, ζ) and each method's stability region predict the largest stable step before the
//! scene runs; on scenes that never touch a wall the column's "halve the step" bisection
//! (`diagnose`, which runs the scene and watches the explosion detector) must find the same step
//! within 20%. Methods unstable on an undamped mode at every step are predicted so.

mod common;

use softstep::lab::diagnose::{diagnose, Verdict};
use softstep::lab::predict::{predict, stiffest_mode};
use softstep::Method;

fn predicted(scene: &str, method: Method) -> Option<f64> {
    let world = common::world(&common::scene(scene), method);
    let mode = stiffest_mode(world.model(), &world.external, world.state());
    predict(mode, world.step_control()).into_iter().find(|p| p.method == method).unwrap().largest_stable_step
}

#[test]
fn the_predicted_largest_stable_step_matches_the_measured_one_within_20_percent() {
    let mut rows = Vec::new();
    for (scene, methods) in [
        ("pendulum", &[Method::Rk4][..]),
        ("rope-20", &[Method::Euler, Method::Midpoint, Method::Rk4][..]),
        ("cloth-16", &[Method::Euler, Method::Midpoint, Method::Rk4][..]),
    ] {
        for &method in methods {
            let p = predicted(scene, method).expect("an explicit method has a limit");
            let d = diagnose(&common::scene(scene), scene, method, 2.0 * p, 5.0).unwrap();
            assert_eq!(
                d.verdict,
                Verdict::NumericalInstability,
                "{scene} {method}: twice the predicted step must explode"
            );
            let measured = d.largest_stable_step.unwrap();
            rows.push(format!("{scene} {method}: predicted {p:.4e} s, measured {measured:.4e} s"));
            assert!(
                (p / measured - 1.0).abs() < 0.2,
                "{scene} {method}: predicted {p} vs measured {measured}"
            );
        }
    }
    println!("{}", rows.join("\n"));
}

#[test]
fn undamped_euler_and_midpoint_are_unstable_at_every_step_and_implicit_methods_at_none() {
    // The pendulum's spring has no damping and the scene no drag.
    assert_eq!(predicted("pendulum", Method::Euler), Some(0.0));
    assert_eq!(predicted("pendulum", Method::Midpoint), Some(0.0));
    assert_eq!(predicted("pendulum", Method::ImplicitEuler), None);
    assert_eq!(predicted("pendulum", Method::ImplicitMidpoint), None);
    assert_eq!(predicted("pendulum", Method::Xpbd), None, "springs cannot make xpbd unstable");
    // ω² = ks / m for one free 1 kg bob on a 50 N/m spring.
    let world = common::world(&common::scene("pendulum"), Method::Rk4);
    let mode = stiffest_mode(world.model(), &world.external, world.state());
    assert!((mode.omega - 50f64.sqrt()).abs() < 1e-9, "{mode:?}");
    assert_eq!(mode.zeta, 0.0);
}
