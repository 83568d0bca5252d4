//! radau5 on stiff systems: Robertson's kinetics to t = 10¹¹ (the concentrations stay
//! non-negative and their sum stays 1 to the tolerance), Van der Pol at μ = 10⁶ to t = 2, HIRES
//! against the published end values, the Brusselator line against an explicit method's tight run
//! (at a fraction of its work), reuse of Jacobians and factorisations, and the typed failures:
//! Newton failing at the smallest step, a world too large for the dense solve.

use std::ops::ControlFlow;

use softstep::lab::stiff::{stiff_point, BrusselatorLine, StiffProblem};
use softstep::ode::{solve, Ode, SolveError, Solver, StepControl, StepError};
use softstep::Method;

fn loose(rtol: f64, atol: f64) -> StepControl {
    StepControl { max_step: f64::INFINITY, min_step: 1e-14, ..StepControl::tolerances(rtol, atol) }
}

#[test]
fn robertson_stays_positive_and_conserves_mass_to_t_1e11() {
    let (rtol, atol) = (1e-6, 1e-12);
    let mut solver = Solver::new(Method::Radau5.integrator(), loose(rtol, atol)).unwrap();
    let (mut t, mut y) = (0.0, vec![1.0, 0.0, 0.0]);
    let (mut worst_sum, mut most_negative) = (0.0f64, 0.0f64);
    solver
        .integrate_observed(&mut softstep::lab::stiff::Robertson, &mut t, &mut y, 1e11, |_, y| {
            worst_sum = worst_sum.max((y.iter().sum::<f64>() - 1.0).abs());
            most_negative = most_negative.min(y.iter().copied().fold(0.0, f64::min));
            ControlFlow::Continue(())
        })
        .unwrap();
    assert!(worst_sum <= 10.0 * rtol, "y₁ + y₂ + y₃ strayed {worst_sum:e} from 1");
    assert!(most_negative >= -atol, "a concentration went negative: {most_negative:e}");
    let r = StiffProblem::Robertson.reference().unwrap();
    for (k, (a, b)) in y.iter().zip(&r).enumerate() {
        let e = (a - b).abs() / (b.abs() + 1e-12);
        assert!(e <= 1e-3, "y{} = {a:e}, reference {b:e} (relative error {e:e})", k + 1);
    }
}

#[test]
fn every_stiff_problem_ends_within_a_thousand_tolerances_of_its_reference() {
    for p in StiffProblem::ALL {
        for rtol in [1e-4, 1e-7] {
            let run = stiff_point(p, rtol).unwrap();
            assert!(run.error <= 1e3 * rtol, "{} at rtol {rtol:e}: error {:e}", p.name(), run.error);
            // The Jacobian is reused, not renewed every step; at most one pair of factorisations
            // per trial step.
            let steps = run.accepted + run.rejected;
            assert!(run.jacobians < steps, "{}: {} Jacobians for {steps} steps", p.name(), run.jacobians);
            assert!(
                run.factorizations <= 2 * steps,
                "{}: {} LUs for {steps} steps",
                p.name(),
                run.factorizations
            );
        }
    }
}

#[test]
fn hires_matches_the_published_end_values() {
    let (y, _) = StiffProblem::Hires.run(1e-9).unwrap();
    for (k, (a, b)) in y.iter().zip(&StiffProblem::Hires.reference().unwrap()).enumerate() {
        assert!((a - b).abs() <= 1e-7 * b.abs().max(1e-4), "y{} = {a:e}, reference {b:e}", k + 1);
    }
}

#[test]
fn the_stiff_brusselator_line_agrees_with_dormand_prince_at_a_fraction_of_its_work() {
    let p = BrusselatorLine { n: 40 };
    let y0 = p.y0();
    let (y_dp, dp) =
        solve(&mut p.clone(), Method::DormandPrince.integrator(), loose(1e-11, 1e-11), 0.0, &y0, 10.0)
            .unwrap();
    let (y_r, r) =
        solve(&mut p.clone(), Method::Radau5.integrator(), loose(1e-6, 1e-6), 0.0, &y0, 10.0).unwrap();
    let e = y_r.iter().zip(&y_dp).map(|(a, b)| (a - b).abs() / (1.0 + b.abs())).fold(0.0, f64::max);
    assert!(e <= 1e-4, "radau5 at 1e-6 is {e:e} from dormand-prince at 1e-11");
    let (_, dp6) =
        solve(&mut p.clone(), Method::DormandPrince.integrator(), loose(1e-6, 1e-6), 0.0, &y0, 10.0).unwrap();
    assert!(
        r.evaluations * 2 < dp6.evaluations,
        "radau5 {} evaluations, dormand-prince {} at the same tolerance (and {} at 1e-11)",
        r.evaluations,
        dp6.evaluations,
        dp.evaluations
    );
}

#[test]
fn van_der_pol_at_mu_1e6_reaches_t_2_in_few_steps() {
    let run = stiff_point(StiffProblem::VanDerPol, 1e-6).unwrap();
    assert!(run.error <= 1e-4, "error {:e}", run.error);
    // Explicit methods need ~10⁶ steps here (stability h < 2ε·…); radau5 follows the solution.
    assert!(run.accepted < 2000, "{} steps", run.accepted);
}

/// y' = −10⁶ (y − cos t) with a Jacobian that lies (zero): simplified Newton cannot converge
/// at any step radau5 may take.
struct LyingJacobian;

impl Ode for LyingJacobian {
    fn dim(&self) -> usize {
        1
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) {
        d[0] = -1e6 * (y[0] - t.cos());
    }
    fn dense_jacobian(&mut self, _t: f64, _y: &[f64], j: &mut [f64]) -> bool {
        j[0] = 0.0;
        true
    }
}

#[test]
fn newton_failing_at_the_smallest_step_is_a_typed_error() {
    let control = StepControl { min_step: 1e-3, ..loose(1e-6, 1e-6) };
    match solve(&mut LyingJacobian, Method::Radau5.integrator(), control, 0.0, &[2.0], 1.0) {
        Err(SolveError::Step(StepError::NewtonFailed { h, .. })) => {
            assert!((1e-3..2e-3).contains(&h), "h = {h}")
        }
        other => panic!("expected a Newton failure, got {other:?}"),
    }
}

#[test]
fn a_world_too_large_for_the_dense_solve_stops_with_the_size_limit() {
    let scene = softstep::presets::preset("cloth-64").unwrap();
    let mut world = scene.world("cloth-64").unwrap();
    world.set_method(Method::Radau5);
    match world.run(0.01, 0.01, |_| ControlFlow::Continue(())) {
        Err(softstep::world::Stop::Failed {
            error: SolveError::Step(StepError::TooLarge { dim, limit, .. }),
            ..
        }) => {
            assert!(dim > limit)
        }
        other => panic!("expected the size limit, got {other:?}"),
    }
}
