//! The spring kernel chosen at run time does not change the physics: the same scenes stepped with
//! the AVX loop and with the scalar loop forced give the same bits — state hashes, energy audits,
//! step statistics and explosions (walls and contacts, an adaptive method, an implicit one with
//! its Jacobians, an explosion, two worker threads), and one measuring force pass with a user
//! force and a mouse spring gives the same forces and measurements.
//!
//! The kernel is a process-wide choice, so this binary has ONE test: nothing else steps a world
//! while it switches the kernel. Skipped, with a message, on a CPU without AVX.

mod common;

use glam::DVec3;
use softstep::forces::{accelerations, set_kernel, ExternalForces, Kernel, MouseSpring};
use softstep::Method;

/// What one run leaves behind, as exact text (shortest round-trip floats) and bits.
#[derive(Debug, PartialEq)]
struct Outcome {
    hash: u64,
    audit: String,
    stats: String,
    explosion: Option<String>,
    contacts: u64,
}

/// `steps` steps of the scene's own step size (stopping at an explosion), with `threads` workers.
fn run(scene: &str, method: Method, steps: usize, threads: usize) -> Outcome {
    let mut w = common::world(&common::scene(scene), method);
    w.set_threads(threads).expect("threads");
    let h = w.settings().max_step();
    let explosion =
        w.run_steps(steps as u64, h, |_| std::ops::ControlFlow::Continue(())).err().map(|e| format!("{e:?}"));
    Outcome {
        hash: w.state().hash_bits(),
        audit: serde_json::to_string(w.audit()).expect("audit serialises"),
        stats: format!("{:?}", w.stats()),
        explosion,
        contacts: w.stats().contacts,
    }
}

/// A measuring force pass: the accelerations' bits and the measurements' bits.
type Pass = (Vec<u64>, [u64; 6]);

/// One measuring force pass on lattice-5 after 300 steps (springs stretched and moving), with a user
/// force and a mouse spring.
fn measuring_pass() -> Pass {
    let mut w = common::world(&common::scene("lattice-5"), Method::Rk4);
    w.run_steps(300, w.settings().max_step(), |_| std::ops::ControlFlow::Continue(())).expect("stable");
    let ext = ExternalForces {
        user_force: DVec3::new(0.3, -0.1, 0.2),
        user_particles: vec![0, 7, 31],
        mouse: Some(MouseSpring {
            stiffness: 2.0,
            target: DVec3::new(0.5, 1.0, -0.2),
            particles: vec![3, 64],
        }),
    };
    let mut a = vec![DVec3::ZERO; w.model().len()];
    let t = accelerations::<true>(w.model(), &ext, w.state().x(), w.state().v(), &mut a);
    let bits = a.iter().flat_map(|p| p.to_array()).map(f64::to_bits).collect();
    (bits, t.to_bits())
}

/// Everything compared, in one value.
fn all_runs() -> (Vec<(&'static str, Outcome)>, Pass) {
    let mut runs = vec![
        ("lattice-5 rk4 (walls)", run("lattice-5", Method::Rk4, 1000, 1)),
        ("box-good rk4", run("box-good", Method::Rk4, 2000, 1)),
        ("gona-blow euler (explodes)", run("gona-blow", Method::Euler, 2000, 1)),
        ("diamond dormand-prince", run("diamond", Method::DormandPrince, 2000, 1)),
        ("cloth-8 implicit-euler", run("cloth-8", Method::ImplicitEuler, 200, 1)),
    ];
    if cfg!(feature = "parallel") {
        runs.push(("lattice-6 rk4, 2 threads", run("lattice-6", Method::Rk4, 200, 2)));
    }
    (runs, measuring_pass())
}

/// Puts the default kernel back when the test ends, passed or not.
struct RestoreDefault;

impl Drop for RestoreDefault {
    fn drop(&mut self) {
        set_kernel(Kernel::best()).expect("the best kernel is supported");
    }
}

#[test]
fn avx_and_scalar_spring_kernels_step_worlds_to_the_same_bits() {
    if !Kernel::Avx.is_supported() {
        assert!(set_kernel(Kernel::Avx).is_err(), "AVX must be refused where the CPU lacks it");
        eprintln!("skipped: this CPU has no AVX, so there is no AVX kernel to compare with the scalar one");
        return;
    }
    let restore = RestoreDefault;
    // The default on an AVX CPU, so a plain build runs the vector loop.
    assert_eq!(Kernel::best(), Kernel::Avx);
    assert_eq!(Kernel::active(), Kernel::Avx, "AVX is supported, so it is the default");

    set_kernel(Kernel::Avx).expect("AVX is supported");
    let (avx_runs, avx_pass) = all_runs();
    assert_eq!(Kernel::active(), Kernel::Avx, "the first runs used the AVX kernel throughout");

    set_kernel(Kernel::Scalar).expect("the scalar kernel is always supported natively");
    assert_eq!(Kernel::active(), Kernel::Scalar);
    let (scalar_runs, scalar_pass) = all_runs();
    assert_eq!(Kernel::active(), Kernel::Scalar, "the second runs used the scalar kernel throughout");

    // Not vacuous: the runs did hit walls and one exploded, as their scenes are meant to.
    let walls = &avx_runs[0].1;
    assert!(walls.contacts > 0, "lattice-5 should reach the floor in 1 s: {walls:?}");
    assert!(avx_runs[2].1.explosion.is_some(), "gona-blow with Euler should explode");
    for ((name, avx), (_, scalar)) in avx_runs.iter().zip(&scalar_runs) {
        assert_eq!(
            avx.hash, scalar.hash,
            "{name}: state hash, AVX {:016x} vs scalar {:016x}",
            avx.hash, scalar.hash
        );
        assert_eq!(avx, scalar, "{name}: audit, statistics or explosion differ");
    }
    assert_eq!(avx_pass.1, scalar_pass.1, "measuring pass: spring energy, powers, worst stretch");
    assert!(avx_pass.0 == scalar_pass.0, "measuring pass: accelerations differ");

    drop(restore);
    assert_eq!(Kernel::active(), Kernel::Avx, "the default is back");
}
