//! Projective dynamics (Liu et al. 2013) on cloth-64 (4096 particles, 23,938 springs) at
//! h = 1/60 s: milliseconds per step at 1, 10 and 30 local–global iterations with the
//! factorisation already made, on one thread and (10 iterations) on two, and the factorisation
//! itself (assembly, AMD ordering, symbolic and numeric sparse Cholesky) timed alone.
//!
//! Run with `cargo bench -p softstep --bench projective --features parallel` (a plain timing harness like
//! `benches/implicit.rs`: best of three runs of 60 steps each after 5 warm-up steps, the
//! factorisation best of three runs of ten; one thread timed by its CPU time where /proc has it,
//! else wall time, two threads by wall time;
//! prints one line per case, and JSON with `--json`).

mod common;

use std::time::Instant;

use common::thread_cpu_seconds;

use softstep::forces::{ExternalForces, ParticleSystem};
use softstep::integrate::projective_dynamics::ProjectiveDynamics;
use softstep::integrate::Method;
use softstep::presets::preset;
use softstep::Scene;

const H: f64 = 1.0 / 60.0;

fn cloth() -> Scene {
    let mut scene = preset("cloth-64").expect("preset");
    // Audit off: the soft preset stretches far under its own weight within half a second.
    scene.simulation.max_stretch = 1e9;
    scene
}

/// Seconds `f` takes, by this thread's CPU time where it can tell (10 ms granularity), else wall;
/// by wall time alone when other threads work too.
fn timed(threads: usize, f: impl FnOnce()) -> f64 {
    let start = Instant::now();
    let cpu0 = thread_cpu_seconds();
    f();
    let wall = start.elapsed().as_secs_f64();
    if threads > 1 {
        return wall;
    }
    match (cpu0, thread_cpu_seconds()) {
        (Some(a), Some(b)) if b > a => (b - a).min(wall),
        _ => wall,
    }
}

/// Milliseconds per step at `iterations` on `threads`, with the factorisation made in the warm-up;
/// `None` when this build has no thread pool for them.
fn step_ms(iterations: u32, threads: usize) -> Option<f64> {
    let scene = cloth();
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let mut world = scene.world("cloth-64").expect("valid");
        world.set_method(Method::ProjectiveDynamics);
        world.set_threads(threads).ok()?;
        let control =
            softstep::ode::StepControl { projective_iterations: iterations, ..*world.step_control() };
        world.set_step_control(control).expect("valid iterations");
        let go_on = |_: &softstep::World| std::ops::ControlFlow::Continue(());
        world.run_steps(5, H, go_on).expect("runs");
        let f0 = world.stats().factorizations;
        let steps = 60;
        let s = timed(threads, || {
            world.run_steps(steps, H, go_on).expect("runs");
        });
        assert_eq!(world.stats().factorizations, f0, "no refactorisation in ordinary steps");
        best = best.min(s * 1e3 / steps as f64);
    }
    Some(best)
}

/// Milliseconds of one factorisation from nothing, and the factor's rows and entries.
fn factorisation_ms() -> (f64, usize, usize) {
    let world = cloth().world("cloth-64").expect("valid");
    let external = ExternalForces::default();
    let sys = ParticleSystem::new(world.model(), &external);
    let mut best = f64::INFINITY;
    let mut size = (0, 0);
    for _ in 0..3 {
        let mut pds: Vec<ProjectiveDynamics> = (0..10).map(|_| ProjectiveDynamics::default()).collect();
        let s = timed(1, || {
            for pd in &mut pds {
                assert!(pd.prepare(&sys, H, 0.0).expect("factorises"));
            }
        });
        best = best.min(s * 1e3 / pds.len() as f64);
        size = pds[0].factor_size().expect("factorised");
    }
    (best, size.0, size.1)
}

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let (factor_ms, rows, entries) = factorisation_ms();
    let mut out = vec![format!(
        "{{\"case\": \"factorisation\", \"ms\": {factor_ms:.3}, \"rows\": {rows}, \"factor_entries\": {entries}}}"
    )];
    if !json {
        println!("projective-dynamics cloth-64 factorisation ({rows} rows, {entries} entries in L): {factor_ms:7.2} ms");
    }
    for (iterations, threads) in [(1, 1), (10, 1), (30, 1), (10, 2)] {
        let Some(ms) = step_ms(iterations, threads) else {
            eprintln!("projective-dynamics on {threads} threads: needs `--features parallel`");
            continue;
        };
        if !json {
            println!(
                "projective-dynamics cloth-64 h 1/60 {iterations:>2} iterations, {threads} thread{}: {ms:7.2} ms/step",
                if threads == 1 { " " } else { "s" }
            );
        }
        out.push(format!(
            "{{\"case\": \"step\", \"iterations\": {iterations}, \"threads\": {threads}, \"ms_per_step\": {ms:.3}}}"
        ));
    }
    if json {
        println!("[{}]", out.join(", "));
    }
}
