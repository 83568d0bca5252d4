//! Runs and scenes are bounded before they start: a run that needs more steps than its budget
//! is refused before its first step (not after a billion), a step longer than the run is one
//! step of the run (never zero steps that look stable), and a scene larger than the memory
//! budget is refused with its count.

mod common;

use std::ops::ControlFlow;

use softstep::budget;
use softstep::ode::{SolveError, StepControl};
use softstep::world::Stop;
use softstep::Method;

#[test]
fn a_step_longer_than_the_run_is_one_step_of_the_run() {
    for dt in [1.0, 2.0, 1e300] {
        let mut w = common::world(&common::scene("box-good"), Method::Rk4);
        let done = w.run(1.0, dt, |_| ControlFlow::Continue(())).unwrap();
        assert_eq!(done.steps, 1, "dt = {dt}");
        assert_eq!(w.state().t, 1.0, "dt = {dt}: the run covers its duration");
    }
    // A tiny run late in simulated time is still a step.
    let mut w = common::world(&common::scene("drag"), Method::Rk4);
    w.run(1000.0, 0.5, |_| ControlFlow::Continue(())).unwrap();
    let done = w.run(1e-9, 0.01, |_| ControlFlow::Continue(())).unwrap();
    assert_eq!(done.steps, 1);
    assert!(w.state().t > 1000.0);
}

#[test]
fn a_run_over_its_step_budget_is_refused_before_its_first_step() {
    let mut w = common::world(&common::scene("box-good"), Method::Euler);
    w.set_step_control(StepControl { max_steps: 999, ..*w.step_control() }).unwrap();
    for (duration, dt) in [(10.0, 0.01), (1e300, 0.01), (10.0, 1e-300)] {
        let stop = w.run(duration, dt, |_| ControlFlow::Continue(())).unwrap_err();
        assert!(
            matches!(stop, Stop::Failed { error: SolveError::BudgetExhausted { budget: 999, .. }, .. }),
            "{stop:?}"
        );
        assert_eq!(w.stats().steps, 0, "refused before the first step");
    }
    let stop = w.run_steps(1_000_000_000_000_000, 0.01, |_| ControlFlow::Continue(())).unwrap_err();
    assert!(matches!(stop, Stop::Failed { error: SolveError::BudgetExhausted { .. }, .. }), "{stop:?}");
    assert_eq!(w.stats().steps, 0);
    // At the budget, it runs.
    assert_eq!(w.run(9.99, 0.01, |_| ControlFlow::Continue(())).unwrap().steps, 999);
}

#[test]
fn budgets_refuse_what_overflows_and_name_both_numbers() {
    assert!(budget::check(f64::NAN, 10, "steps").is_err(), "a NaN need is over every budget");
    assert!(budget::check(f64::INFINITY, u64::MAX, "steps").is_err());
    let e = budget::check(1e302, 100, "steps").unwrap_err();
    assert_eq!(e.to_string(), "needs 1e302 steps, more than the budget of 100 steps");
    assert_eq!(budget::steps_needed(1.0, 1e300), 1.0);
    assert_eq!(budget::steps_needed(1.0, 0.3), 4.0);
    assert!(budget::check_scene(budget::MAX_PARTICLES as f64, 0.0).is_ok());
    let e = budget::check_scene(1e7 + 1.0, 0.0).unwrap_err();
    assert_eq!(e.unit, "particles");
    // 20,000 vertices all connected: 2 × 10⁸ springs, refused before any is made.
    let e = budget::check_scene(20_000.0, 20_000.0 * 19_999.0 / 2.0).unwrap_err();
    assert_eq!(e.to_string(), "needs 199990000 springs, more than the budget of 50000000 springs");
}

#[test]
fn an_adaptive_methods_substeps_count_against_the_step_budget() {
    // 100 world steps of 0.01 s, each split by dormand-prince at a tight tolerance into several.
    let mut w = common::world(&common::wobbling_brick(), Method::DormandPrince);
    let tight = StepControl { max_steps: 100, ..StepControl::tolerances(1e-12, 1e-12) };
    w.set_step_control(tight).unwrap();
    let stop = w.run(1.0, 0.01, |_| ControlFlow::Continue(())).unwrap_err();
    assert!(
        matches!(stop, Stop::Failed { error: SolveError::BudgetExhausted { budget: 100, .. }, .. }),
        "{stop:?}"
    );
    assert!(w.stats().accepted_steps > 100 && w.stats().steps < 100, "{:?}", w.stats());
}
