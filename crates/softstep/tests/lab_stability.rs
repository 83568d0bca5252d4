//! Stability limits measured by bisection on linear test problems with unit rate agree with the
//! theory of each method's amplification factor to within 2%: explicit Euler h·λ = 2 on the
//! negative real axis; classical RK4 2.785 on the real and 2√2 ≈ 2.828 on the imaginary axis;
//! symplectic Euler and velocity Verlet h·ω < 2 on the undamped oscillator; the implicit
//! methods stay stable at any step.

use softstep::integrate::Method;
use softstep::lab::stability::{is_stable, stability_limit, StabilityProblem};

fn assert_limit(method: Method, problem: StabilityProblem, theory: f64) {
    let measured = stability_limit(method, problem, 10.0).expect("an explicit method has a limit");
    let rel = (measured - theory).abs() / theory;
    assert!(
        rel <= 0.02,
        "{method} on {problem:?}: measured {measured:.4}, theory {theory}, off by {:.2}%",
        rel * 100.0
    );
}

#[test]
fn euler_is_stable_up_to_h_lambda_2_on_the_real_axis() {
    assert_limit(Method::Euler, StabilityProblem::RealAxis, 2.0);
}

#[test]
fn rk4_is_stable_up_to_2_785_real_and_2_828_imaginary() {
    assert_limit(Method::Rk4, StabilityProblem::RealAxis, 2.785293563405282);
    assert_limit(Method::Rk4, StabilityProblem::Undamped, 8f64.sqrt());
}

#[test]
fn symplectic_euler_and_verlet_are_stable_for_h_omega_below_2() {
    for m in [Method::SymplecticEuler, Method::Verlet] {
        assert_limit(m, StabilityProblem::Undamped, 2.0);
        assert!(is_stable(m, StabilityProblem::Undamped, 1.98), "{m} at hω = 1.98");
        assert!(!is_stable(m, StabilityProblem::Undamped, 2.02), "{m} at hω = 2.02");
    }
}

#[test]
fn theory_table_matches_the_measured_limits() {
    for &m in Method::ALL.iter().filter(|m| !m.is_adaptive()) {
        for p in [StabilityProblem::RealAxis, StabilityProblem::Undamped] {
            if let Some(theory) = p.theory(m) {
                if theory > 0.0 {
                    assert_limit(m, p, theory);
                }
            }
        }
    }
}

#[test]
fn implicit_methods_are_stable_at_any_step() {
    for m in [Method::ImplicitEuler, Method::ImplicitMidpoint] {
        for p in [StabilityProblem::RealAxis, StabilityProblem::Undamped, StabilityProblem::Damped(0.5)] {
            assert_eq!(stability_limit(m, p, 1e3), None, "{m} on {p:?}");
        }
    }
}
