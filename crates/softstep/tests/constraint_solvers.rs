//! XPBD's constraint solvers ([`StepControl::constraint_solver`]): the in-order Gauss–Seidel
//! sweep, the Jacobi sweep (every constraint from the same positions, each particle's mass split
//! among its springs and over-relaxed by ω) and coloured Gauss–Seidel (the same projections,
//! colour by colour). All three iterate towards the same constrained equilibrium, so a static
//! answer must not depend on the choice: a 1 kg body on α = 0.01 m/N under g = 10 hangs 0.1 m
//! below its rest length (m g α), and the top link of a hanging chain carries the weight of
//! everything below it. None may inject energy into a quiet scene (the audit watches). The
//! coloured and Jacobi sweeps share a colour among the threads, so their bits must not depend on
//! the thread count. The choice is a scene-file field with a default (files without it keep
//! their bits), and a relaxation factor out of (0, 2) is refused by name.

mod common;

use std::ops::ControlFlow;

use common::{hanging, substepped};
use softstep::lab::game::{chain, chain_run};
use softstep::ode::{ConstraintSolver, StepControl};
use softstep::{Method, Scene, World};

const FRAME: f64 = 1.0 / 60.0;

fn with_solver(mut w: World, solver: ConstraintSolver) -> World {
    w.set_step_control(StepControl { constraint_solver: solver, ..*w.step_control() }).unwrap();
    w
}

#[test]
fn every_solver_hangs_the_body_by_weight_times_compliance() {
    // m g α = 1 kg × 10 m/s² × 0.01 m/N = 0.1 m, damped (5 N·s/m) so it settles.
    let scene = hanging(100.0, 5.0, 10.0, 0.0);
    for solver in ConstraintSolver::ALL {
        for (substeps, iterations) in [(20, 1), (5, 4)] {
            let mut w = with_solver(substepped(&scene, Method::Xpbd, FRAME, substeps, iterations), solver);
            assert!(w.run(20.0, FRAME, |_| ControlFlow::Continue(())).is_ok(), "{solver:?}");
            let stretch = -w.state().x()[1].y - 1.0;
            println!("{}: {substeps} × {iterations}: stretch {stretch:.6} m", solver.name());
            assert!((stretch - 0.1).abs() < 1e-3, "{solver:?}, {substeps} × {iterations}: stretch {stretch}");
        }
    }
}

#[test]
fn every_solver_carries_the_chains_weight_in_its_top_link() {
    // 20 particles, 19 free of 1 kg under g = 10: the top link carries 190 N. Compliance 1e-4 m/N
    // (a 0.019 m stretch of the top link, 0.19 m in all), 100 substeps a frame, 2 s to settle,
    // 1 s measured. The force alone balances whatever the stiffness; the stretch says the
    // compliance is each link's own.
    let mut forces = Vec::new();
    for solver in ConstraintSolver::ALL {
        let mut scene = chain(20, 0.1, 1.0, 1.0, 1e-4, 10.0);
        scene.simulation.constraint_solver = solver;
        let r = chain_run(&scene, Method::Xpbd, FRAME, 100, 1, 2.0, 1.0);
        println!(
            "{}: top link {:.4} N of {} N, error {:.4} %; stretch error {:.4} %",
            solver.name(),
            r.top_force,
            r.weight,
            100.0 * r.error,
            100.0 * r.stretch_error
        );
        assert!(r.stopped_at.is_none(), "{solver:?}: {r:?}");
        assert!(r.stretch_error < 0.01, "{solver:?}: {r:?}");
        assert!((r.top_force - r.weight).abs() < 0.01 * r.weight, "{solver:?}: {r:?}");
        forces.push(r.top_force);
    }
    // The same equilibrium: the three agree far closer than either is to a wrong answer.
    for f in &forces {
        assert!((f - forces[0]).abs() < 0.01 * forces[0], "{forces:?}");
    }
}

#[test]
fn the_audit_does_not_flag_any_solver_on_a_quiet_scene() {
    for name in ["cloth-16", "jello-5"] {
        let scene = common::scene(name);
        for solver in ConstraintSolver::ALL {
            let mut w = with_solver(common::world(&scene, Method::Xpbd), solver);
            let h = w.step_control().max_step;
            let run = w.run(5.0, h, |_| ControlFlow::Continue(()));
            assert!(run.is_ok(), "{name}, {solver:?}: {:?}", w.stopped());
        }
    }
}

#[cfg(feature = "parallel")]
#[test]
fn the_parallel_sweeps_give_the_same_bits_on_one_and_two_threads() {
    // jello-20: 115,156 springs, some thousands a colour, so a colour is cut among the workers.
    let scene = common::scene("jello-20");
    let bits = |solver: ConstraintSolver, threads: usize| {
        let mut w = with_solver(substepped(&scene, Method::Xpbd, 0.01, 20, 1), solver);
        w.set_threads(threads).unwrap();
        for _ in 0..3 {
            w.step(0.01).unwrap();
        }
        (w.state().hash_bits(), w.constraint_forces().unwrap().to_vec())
    };
    for solver in ConstraintSolver::ALL {
        let (one, two) = (bits(solver, 1), bits(solver, 2));
        assert_eq!(one.0, two.0, "{solver:?}: positions and velocities");
        assert!(one.1.iter().zip(&two.1).all(|(a, b)| a.to_bits() == b.to_bits()), "{solver:?}: tensions");
    }
    // And the choice is not a no-op: each sweep order has its own bits.
    let hashes: Vec<u64> = ConstraintSolver::ALL.iter().map(|&s| bits(s, 1).0).collect();
    assert!(hashes[0] != hashes[1] && hashes[1] != hashes[2] && hashes[0] != hashes[2], "{hashes:?}");
}

#[test]
fn the_scene_file_keeps_the_solver_and_refuses_a_bad_one_by_name() {
    let mut scene = hanging(100.0, 5.0, 10.0, 0.0);
    // The default is not written: existing files and their bits stay as they were.
    let plain = scene.to_json();
    assert!(!plain.contains("constraint_solver") && !plain.contains("jacobi_relaxation"), "{plain}");
    scene.simulation.constraint_solver = ConstraintSolver::Jacobi;
    scene.simulation.jacobi_relaxation = 1.25;
    let text = scene.to_json();
    assert!(text.contains("\"constraint_solver\":\"jacobi\""), "{text}");
    let back = Scene::from_json(&text, "test").unwrap();
    assert_eq!(back, scene);
    let w = back.world("test").unwrap();
    assert_eq!(w.step_control().constraint_solver, ConstraintSolver::Jacobi);
    assert_eq!(w.step_control().jacobi_relaxation, 1.25);
    let coloured = text.replace("\"jacobi\"", "\"coloured-gauss-seidel\"");
    let w = Scene::from_json(&coloured, "test").unwrap().world("test").unwrap();
    assert_eq!(w.step_control().constraint_solver, ConstraintSolver::ColouredGaussSeidel);

    let e = Scene::from_json(&text.replace("\"jacobi\"", "\"sor\""), "test").unwrap_err().to_string();
    println!("{e}");
    assert!(e.contains("constraint_solver") && e.contains("gauss-seidel") && e.contains("sor"), "{e}");
    let e = Scene::from_json(&text.replace("1.25", "2.0"), "test").unwrap_err();
    println!("{e}");
    assert_eq!(e.path, "simulation.jacobi_relaxation", "{e}");
    assert!(e.problem.contains("between 0 and 2"), "{e}");
}

#[test]
fn the_jacobi_relaxation_is_checked() {
    let mut w = common::world(&common::scene("box-good"), Method::Xpbd);
    for omega in [0.0, -0.5, 2.0, 3.0, f64::NAN, f64::INFINITY] {
        let e =
            w.set_step_control(StepControl { jacobi_relaxation: omega, ..*w.step_control() }).unwrap_err();
        assert_eq!(e.field, "jacobi_relaxation", "{e}");
        assert!(e.problem.contains("between 0 and 2"), "{e}");
    }
    for omega in [0.1, 1.0, 1.9] {
        assert!(w.set_step_control(StepControl { jacobi_relaxation: omega, ..*w.step_control() }).is_ok());
    }
}
