//! Determinism: the same scene, method and steps give the same bits — run after run, after a
//! switch of integrator, and for a fixed number of worker threads.

mod common;

use softstep::Method;

fn hash_after(scene: &str, method: Method, steps: usize, threads: usize) -> (u64, Vec<f64>) {
    let mut w = common::world(&common::scene(scene), method);
    w.set_threads(threads).expect("threads");
    let h = w.settings().max_step();
    for _ in 0..steps {
        w.step(h).expect("stable");
    }
    (w.state().hash_bits(), w.state().y().to_vec())
}

#[test]
fn the_same_run_gives_the_same_bits() {
    for method in [Method::Euler, Method::Rk4, Method::DormandPrince, Method::ImplicitEuler] {
        assert_eq!(
            hash_after("diamond", method, 500, 1).0,
            hash_after("diamond", method, 500, 1).0,
            "{method}"
        );
    }
}

#[test]
fn integrators_can_be_switched_between_any_two_steps() {
    let mut w = common::world(&common::scene("box-good"), Method::Euler);
    for (k, &m) in Method::ALL.iter().cycle().take(3 * Method::ALL.len()).enumerate() {
        w.set_method(m);
        assert_eq!(w.method(), m);
        for _ in 0..(10 + k % 7) {
            w.step(0.01).unwrap_or_else(|e| panic!("{m}: {e}"));
        }
    }
    assert!(w.state().is_finite());
}

/// The spring pass is cut into blocks by the springs alone (lattice-12's 23,108 springs: three
/// blocks of 8192; lattice-6: one), so every number of workers adds every force in the same order.
#[cfg(feature = "parallel")]
#[test]
fn every_number_of_workers_gives_the_same_bits() {
    for (scene, steps) in [("lattice-6", 200), ("lattice-12", 60)] {
        let (one, _) = hash_after(scene, Method::Rk4, steps, 1);
        for workers in [2, 3, 2] {
            let (many, _) = hash_after(scene, Method::Rk4, steps, workers);
            assert_eq!(one, many, "{scene}: {workers} workers give other bits than one");
        }
    }
}

/// Functions whose last bit depends on the platform's maths library or on the CPU's fused
/// multiply–add: none may enter a step or a step-size decision (the portable
/// `softstep::ode::control::pow` stands in for powers).
const PLATFORM_DEPENDENT: &[&str] = &[
    ".powf(",
    ".powi(",
    ".exp(",
    ".exp2(",
    ".ln(",
    ".log",
    ".sin(",
    ".cos(",
    ".tan(",
    ".cbrt(",
    ".hypot(",
    ".mul_add(",
];

#[test]
fn no_platform_dependent_maths_enters_a_step() {
    let src = concat!(env!("CARGO_MANIFEST_DIR"), "/src");
    let mut files = vec![format!("{src}/world.rs"), format!("{src}/collide.rs"), format!("{src}/energy.rs")];
    for dir in ["integrate", "integrate/radau5", "ode", "forces", "forces/springs"] {
        for entry in std::fs::read_dir(format!("{src}/{dir}")).expect("source folder") {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "rs") {
                files.push(path.display().to_string());
            }
        }
    }
    assert!(files.len() > 20, "the step's sources were found: {files:?}");
    for file in &files {
        let text = std::fs::read_to_string(file).unwrap();
        for (n, line) in text.lines().enumerate() {
            let code = line.split("//").next().unwrap_or("");
            for f in PLATFORM_DEPENDENT {
                assert!(!code.contains(f), "{file}:{}: `{f}` in the step's code: {line}", n + 1);
            }
        }
    }
}
