//! The column's "halve the step" test and the advice it gives. When smaller steps fix a run, the
//! integrator at that step is to blame and the largest stable step is found by bisection; when
//! even h/256 stops, the scene itself is coming apart, and no smaller step is advised. Every
//! remedy offered has a trial of its own that ran clean — the advice never names a fix that was
//! not seen to work — and the method already running is never offered.

mod common;

use softstep::lab::diagnose::{diagnose, Action, Verdict};
use softstep::Method;

#[test]
fn an_integrator_at_fault_is_fixed_by_the_step_found_and_by_other_methods_each_seen_to_work() {
    let d = diagnose(&common::scene("gona-blow"), "gona-blow", Method::Euler, 0.01, 30.0).unwrap();
    assert_eq!(d.verdict, Verdict::NumericalInstability);
    let h = d.largest_stable_step.unwrap();
    assert_eq!(d.remedies[0].action, Action::Step { dt: h }, "the step found comes first");
    for r in &d.remedies {
        assert!(r.trial.stable(), "{r:?}");
        assert_ne!(r.action, Action::Method { method: Method::Euler }, "never the method running");
        if let Action::Method { method } = r.action {
            // Its trial is its own: the same verdict when run again.
            let again = diagnose(&common::scene("gona-blow"), "gona-blow", method, 0.01, 30.0).unwrap();
            assert_eq!(again.verdict, Verdict::Stable, "{method}");
        }
    }
    let methods: Vec<Action> = d.remedies.iter().skip(1).map(|r| r.action).collect();
    assert!(methods.contains(&Action::Method { method: Method::Rk4 }), "{methods:?}");
}

#[test]
fn a_scene_coming_apart_gets_no_smaller_step_and_only_remedies_that_held() {
    // A pendulum under 600 m/s² with no walls stretches its spring past 10× at any step.
    let mut scene = common::scene("pendulum");
    scene.environment.gravity = [0.0, -600.0, 0.0];
    scene.environment.world_box = None;
    let d = diagnose(&scene, "heavy pendulum", Method::Rk4, 0.001, 3.0).unwrap();
    assert_eq!(d.verdict, Verdict::NotFixedBySmallerSteps);
    assert_eq!(d.largest_stable_step, None);
    assert!(d.remedies.iter().all(|r| !matches!(r.action, Action::Step { .. })), "{:?}", d.remedies);
    assert!(d.remedies.iter().all(|r| r.trial.stable()));
    // Four times stiffer holds the bob within 10× of the rest length (600 / 200 + 1 = 4×).
    assert!(d.remedies.iter().any(|r| r.action == Action::Stiffer { factor: 4.0 }), "{:?}", d.remedies);
    // At 2400 m/s² not even that: nothing is offered.
    scene.environment.gravity = [0.0, -2400.0, 0.0];
    let d = diagnose(&scene, "heavier pendulum", Method::Rk4, 0.001, 3.0).unwrap();
    assert_eq!(d.verdict, Verdict::NotFixedBySmallerSteps);
    assert!(d.remedies.is_empty(), "{:?}", d.remedies);
}

#[test]
fn a_stable_run_gets_no_remedies() {
    let d = diagnose(&common::scene("box-good"), "box-good", Method::Rk4, 0.01, 10.0).unwrap();
    assert_eq!(d.verdict, Verdict::Stable);
    assert!(d.remedies.is_empty());
}
