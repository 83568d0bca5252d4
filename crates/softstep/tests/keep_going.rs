//! Letting it blow. After the detector's verdict a user may choose to watch the explosion: the
//! world goes on past it, keeping the verdict it ran past, and stops cleanly — at its last finite
//! state — once a value is no longer finite. A failed integrator or a non-finite state cannot go
//! on, and a remedy (clearing the stop) re-arms the detector.

mod common;

use std::ops::ControlFlow;

use softstep::energy::ExplosionReason;
use softstep::world::Stop;
use softstep::Method;

#[test]
fn a_world_let_past_its_explosion_runs_until_its_state_is_no_longer_finite() {
    // Without walls nothing bounds the growth (in the box, restitution and the walls keep the
    // tumbling brick finite for good).
    let mut scene = common::scene("gona-blow-2");
    scene.environment.world_box = None;
    let mut w = common::world(&scene, Method::Euler);
    let first = match w.run(100.0, 0.01, |_| ControlFlow::Continue(())) {
        Err(Stop::Exploded(e)) => e,
        other => panic!("gona-blow-2 under euler at 0.01 should explode: {other:?}"),
    };
    assert_ne!(first.reason, ExplosionReason::NonFinite, "the first verdict is energy or stretch: {first}");
    assert!(w.keep_going(), "an explosion with a finite state can be run past");
    assert_eq!(w.passed_explosion(), Some(&first));
    let end = match w.run(10_000.0, 0.01, |_| ControlFlow::Continue(())) {
        Err(Stop::Exploded(e)) => e,
        other => panic!("the blown-up world should end non-finite: {other:?}"),
    };
    assert_eq!(end.reason, ExplosionReason::NonFinite, "only a non-finite state stops it now: {end}");
    assert!(end.time > first.time + 0.5, "it ran on past the verdict: {} then {}", first.time, end.time);
    assert!(w.state().is_finite(), "the world keeps its last finite state");
    assert!(!w.keep_going(), "a non-finite state cannot go on");
    assert_eq!(w.passed_explosion(), Some(&first), "the verdict run past is kept");
}

#[test]
fn a_remedy_rearms_the_detector_after_keeping_going() {
    let mut w = common::world(&common::scene("gona-blow-2"), Method::Euler);
    assert!(w.run(100.0, 0.01, |_| ControlFlow::Continue(())).is_err());
    assert!(w.keep_going());
    w.clear_explosion();
    assert_eq!(w.passed_explosion(), None);
    // Still euler at 0.01: the re-armed detector flags it again (not only at a non-finite state).
    match w.run(100.0, 0.01, |_| ControlFlow::Continue(())) {
        Err(Stop::Exploded(e)) => assert_ne!(e.reason, ExplosionReason::NonFinite, "{e}"),
        other => panic!("the re-armed detector should flag it: {other:?}"),
    }
}

#[test]
fn a_stable_world_cannot_keep_going_past_nothing() {
    let mut w = common::world(&common::scene("box-good"), Method::Rk4);
    assert!(w.run(1.0, 0.01, |_| ControlFlow::Continue(())).is_ok());
    assert!(!w.keep_going());
    assert_eq!(w.passed_explosion(), None);
}
