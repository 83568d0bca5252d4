//! radau5 on stiff systems: Robertson's kinetics to t = 10¹¹ (the concentrations stay
//! non-negative and their sum stays 1 to the tolerance), Van der Pol at μ = 10⁶ to t = 2, HIRES
//! against the published end values, the Brusselator line against an explicit method's tight run
//! (at a fraction of its work), reuse of Jacobians and factorisations, and the typed failures:
//! Newton failing at the smallest step, a generic system too large for the dense solve. On the
//! particle world: the springs' pair blocks are the exact force Jacobian, the sparse
//! velocity-sized solve (the position block eliminated) takes the same steps as the dense solve
//! of the whole state, and a cloth's trajectory agrees with rk4's at a tiny step.

use std::ops::ControlFlow;

use softstep::forces::ParticleSystem;
use softstep::lab::stiff::{stiff_point, BrusselatorLine, StiffProblem};
use softstep::ode::{
    solve, ForceJacobian, JacobianMode, Ode, PairBlocks, SecondOrder, SolveError, Solver, StepControl,
    StepError,
};
use softstep::{ExternalForces, Method};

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
fn a_generic_system_too_large_for_the_dense_solve_stops_with_the_size_limit() {
    // 400 grid points, 800 components, and no pair blocks: only the dense path could take it.
    let p = BrusselatorLine { n: 400 };
    match solve(&mut p.clone(), Method::Radau5.integrator(), loose(1e-4, 1e-4), 0.0, &p.y0(), 1.0) {
        Err(SolveError::Step(StepError::TooLarge { dim, limit, .. })) => assert!(dim > limit),
        other => panic!("expected the size limit, got {other:?}"),
    }
}

/// A particle world's state and system, straight from a preset (no walls: the solver alone).
fn cloth(name: &str) -> (softstep::Model, Vec<f64>) {
    let world = softstep::presets::preset(name).unwrap().world(name).unwrap();
    (world.model().clone(), world.state().y().to_vec())
}

/// The particle world with its force Jacobians but without their pair blocks: radau5 takes its
/// dense path on it.
struct WithoutPairBlocks<'a>(ParticleSystem<'a>);

impl Ode for WithoutPairBlocks<'_> {
    fn dim(&self) -> usize {
        self.0.dim()
    }
    fn rhs(&mut self, t: f64, y: &[f64], d: &mut [f64]) {
        self.0.rhs(t, y, d)
    }
    fn second_order(&mut self) -> Option<&mut dyn SecondOrder> {
        Some(self)
    }
}

impl SecondOrder for WithoutPairBlocks<'_> {
    fn accel(&mut self, t: f64, x: &[f64], v: &[f64], a: &mut [f64]) {
        self.0.accel(t, x, v, a)
    }
    fn jacobian(&mut self) -> Option<&mut dyn ForceJacobian> {
        Some(self)
    }
}

impl ForceJacobian for WithoutPairBlocks<'_> {
    fn inverse_mass(&self, w: &mut [f64]) {
        self.0.inverse_mass(w)
    }
    fn apply(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        u: &[f64],
        a: f64,
        b: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        self.0.apply(t, x, v, u, a, b, mode, out)
    }
    fn diagonal(
        &mut self,
        t: f64,
        x: &[f64],
        v: &[f64],
        a: f64,
        b: f64,
        mode: JacobianMode,
        out: &mut [f64],
    ) {
        self.0.diagonal(t, x, v, a, b, mode, out)
    }
}

fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
}

#[test]
fn the_pair_blocks_are_the_exact_force_jacobian() {
    // A swinging, stretched cloth with a mouse spring: every term of ∂F/∂x and ∂F/∂v.
    let (model, mut y) = cloth("cloth-4");
    let half = y.len() / 2;
    for (i, q) in y.iter_mut().enumerate() {
        *q += 0.05 * ((i * 7 % 11) as f64 - 5.0) / 5.0 * if i < half { 1.0 } else { 4.0 };
    }
    let mouse = softstep::MouseSpring { particles: vec![5], target: glam::DVec3::ONE, stiffness: 3.0 };
    let external = ExternalForces { mouse: Some(mouse), ..ExternalForces::default() };
    let mut sys = ParticleSystem::new(&model, &external);
    let (x, v) = y.split_at(half);
    let mut blocks = PairBlocks::default();
    assert!(sys.pair_blocks(0.0, x, v, &mut blocks));
    let u: Vec<f64> = (0..half).map(|i| ((i * 5 % 13) as f64 - 6.0) / 6.0).collect();
    for (alpha, beta) in [(1.0, 0.0), (0.0, 1.0)] {
        let mut exact = vec![0.0; half];
        sys.apply(0.0, x, v, &u, alpha, beta, JacobianMode::Exact, &mut exact);
        // The blocks' product: diag·u + Σ (eₐ − e_b) ⊗ B (uₐ − u_b).
        let diag = if alpha == 1.0 { &blocks.diag_x } else { &blocks.diag_v };
        let mut from_blocks: Vec<f64> = diag.iter().zip(&u).map(|(d, u)| d * u).collect();
        for (k, &[a, b]) in blocks.pairs.iter().enumerate() {
            let block = if alpha == 1.0 { &blocks.dx[k] } else { &blocks.dv[k] };
            for r in 0..3 {
                let f: f64 =
                    (0..3).map(|c| block[3 * r + c] * (u[3 * a as usize + c] - u[3 * b as usize + c])).sum();
                from_blocks[3 * a as usize + r] += f;
                from_blocks[3 * b as usize + r] -= f;
            }
        }
        let scale = exact.iter().fold(0.0f64, |m, e| m.max(e.abs()));
        assert!(scale > 0.01, "a product worth comparing ({scale})");
        let e = largest_difference(&exact, &from_blocks);
        assert!(
            e <= 1e-12 * scale,
            "∂F/∂{}: the blocks' product is {e:e} from apply's",
            if alpha == 1.0 { "x" } else { "v" }
        );
    }
}

#[test]
fn the_sparse_world_solve_follows_the_dense_one() {
    // cloth-8: 384 components, small enough for the dense path; half a second of its fall.
    let (model, y0) = cloth("cloth-8");
    let external = ExternalForces::default();
    let control = StepControl { max_step: 0.05, ..loose(1e-6, 1e-6) };
    let run = |sys: &mut dyn Ode| solve(sys, Method::Radau5.integrator(), control, 0.0, &y0, 0.5).unwrap();
    let (sparse, ws) = run(&mut ParticleSystem::new(&model, &external));
    let (dense, wd) = run(&mut WithoutPairBlocks(ParticleSystem::new(&model, &external)));
    // The same method on the same matrices, eliminated or not: equal up to rounding, so the same
    // steps, and the same counts.
    let e = largest_difference(&sparse, &dense);
    assert!(e <= 1e-9, "the sparse and the dense path end {e:e} apart");
    assert!(largest_difference(&sparse, &y0) > 0.01, "the cloth moved");
    for (what, a, b) in [
        ("accepted", ws.accepted, wd.accepted),
        ("rejected", ws.rejected, wd.rejected),
        ("jacobians", ws.jacobians, wd.jacobians),
        ("factorizations", ws.factorizations, wd.factorizations),
    ] {
        assert_eq!(a, b, "{what}: sparse {a}, dense {b}");
    }
}

#[test]
fn radau5_on_a_cloth_agrees_with_rk4_at_a_tiny_step() {
    let (model, y0) = cloth("cloth-16");
    let external = ExternalForces::default();
    let t_end = 0.2;
    let (r, work) = solve(
        &mut ParticleSystem::new(&model, &external),
        Method::Radau5.integrator(),
        StepControl { max_step: 0.05, ..loose(1e-7, 1e-7) },
        0.0,
        &y0,
        t_end,
    )
    .unwrap();
    let fixed = StepControl::fixed(2e-4);
    let (k, _) =
        solve(&mut ParticleSystem::new(&model, &external), Method::Rk4.integrator(), fixed, 0.0, &y0, t_end)
            .unwrap();
    let e = largest_difference(&r, &k);
    assert!(e <= 1e-5, "radau5 ends {e:e} from rk4 at h = 2e-4");
    assert!(work.factorizations > 0 && work.jacobians > 0, "{work:?}");
}
