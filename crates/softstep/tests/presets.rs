//! The sized presets are one body at every size. `jello-N`, `cloth-N` and `rope-N` keep their
//! total mass, their size and their settled sag whatever N (the per-particle mass, and the
//! stiffness where the lattice's dimension needs it, scale with N), and every size offered runs
//! under its own default integrator and step — a step each scene derives from its own stiffest
//! mode — without an explosion, an integrator failure or a collapse.
//!
//! Here: every size from 2 to 16 for 10 s, and a few large sizes for 2 s (each family's largest
//! and one between); `make presets-sweep` runs every size offered for 10 s.

mod common;

use std::ops::ControlFlow;

use glam::DVec3;
use softstep::lab::stability::{amplification_radius, StabilityProblem};
use softstep::presets::{default_step, fastest_rate, preset, FAMILIES, RK4_HALF_DISC};
use softstep::{Method, Scene, World};

/// The physical families (the lattice is the benchmark's, and grows with N by design).
const PHYSICAL: [&str; 3] = ["jello", "cloth", "rope"];

fn sizes(prefix: &str) -> std::ops::RangeInclusive<usize> {
    FAMILIES.iter().find(|f| f.prefix == prefix).expect("a family").sizes.clone()
}

/// The lowest and highest corners of the particles' positions.
fn bounds(x: impl IntoIterator<Item = DVec3>) -> (DVec3, DVec3) {
    x.into_iter().fold((DVec3::INFINITY, DVec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)))
}

fn centre_of_mass(world: &World) -> DVec3 {
    let m = world.model().mass();
    let total: f64 = m.iter().sum();
    world.state().x().iter().zip(m).map(|(&x, &m)| m * x).sum::<DVec3>() / total
}

/// Runs `name` for `duration` under its own integrator and step; panics with the reason if it
/// explodes or fails, or if the body collapsed (its height below half its start's, the jello's
/// failure mode: a lattice whose bottom cells inverted on landing). Returns the wall time.
fn runs_clean(name: &str, duration: f64) -> std::time::Duration {
    let scene = common::scene(name);
    let mut world = scene.world(name).expect("valid");
    let h = scene.simulation.max_step;
    let (lo0, hi0) = bounds(world.state().x().iter().copied());
    let t0 = std::time::Instant::now();
    if let Err(stop) = world.run(duration, h, |_| ControlFlow::Continue(())) {
        panic!("{name} under {} at its step {h} s stopped: {stop}", scene.simulation.integrator);
    }
    let wall = t0.elapsed();
    let (lo, hi) = bounds(world.state().x().iter().copied());
    if name.starts_with("jello") {
        assert!(hi.y - lo.y > 0.5 * (hi0.y - lo0.y), "{name} collapsed: {lo} … {hi}");
    }
    eprintln!(
        "{name:<9} step {h:<7} {duration} s in {:6.2} s wall, worst stretch {:.3}",
        wall.as_secs_f64(),
        world.audit().largest_stretch_seen
    );
    wall
}

fn every_small_size_runs_ten_seconds(prefix: &str) {
    for n in 2..=16 {
        runs_clean(&format!("{prefix}-{n}"), 10.0);
    }
}

#[test]
fn every_small_jello_runs_ten_seconds_under_its_own_defaults() {
    every_small_size_runs_ten_seconds("jello");
}

#[test]
fn every_small_cloth_runs_ten_seconds_under_its_own_defaults() {
    every_small_size_runs_ten_seconds("cloth");
}

#[test]
fn every_small_rope_runs_ten_seconds_under_its_own_defaults() {
    every_small_size_runs_ten_seconds("rope");
}

/// The large sizes cost as N⁴ (the jello: N³ springs, a step ∝ 1/N), so this runs a subset for
/// 2 s: the cloth's and the rope's largest and one between, and jello-20 (jello-24, the largest,
/// takes a minute of a busy machine per simulated second); `make presets-sweep` runs every size
/// offered for 10 s.
#[test]
fn large_sizes_run_two_seconds_under_their_own_defaults() {
    for name in ["jello-20", "cloth-40", "cloth-64", "rope-40", "rope-64"] {
        runs_clean(name, 2.0);
    }
}

#[test]
fn total_mass_and_size_do_not_depend_on_n() {
    for prefix in PHYSICAL {
        let one = |n: usize| {
            let s = common::scene(&format!("{prefix}-{n}"));
            let mass: f64 = s.particles.iter().map(|p| p.mass).sum();
            let (lo, hi) = bounds(s.particles.iter().map(|p| DVec3::from_array(p.position)));
            (mass, hi - lo)
        };
        let (mass0, size0) = one(*sizes(prefix).end());
        for n in sizes(prefix) {
            let (mass, size) = one(n);
            assert!(
                (mass - mass0).abs() <= 1e-12 * mass0,
                "{prefix}-{n}: {mass} kg, {prefix}-max {mass0} kg"
            );
            assert!(
                (size - size0).abs().max_element() <= 1e-12,
                "{prefix}-{n}: size {size}, {prefix}-max {size0}"
            );
        }
    }
}

/// The settled shape of `name`: statics do not depend on drag, so a heavy drag (5 s⁻¹, about
/// critical for the slowest swing) only hastens the settling. Returns the world after `seconds`.
fn settled(name: &str, seconds: f64) -> (Scene, World) {
    let mut scene = common::scene(name);
    let m = scene.particles[scene.particles.len() - 1].mass;
    scene.environment.drag = 5.0 * m;
    let mut world = scene.world(name).expect("valid");
    let h = scene.simulation.max_step;
    world.run(seconds, h, |_| ControlFlow::Continue(())).unwrap_or_else(|e| panic!("{name}: {e}"));
    (scene, world)
}

/// A sag per family, relative to the body's size: the cloth's centre of mass drop between its
/// clips; the rope's lowest point below its pin; the jello's centre of mass height above the
/// floor, as a fraction of its side (0.5 uncompressed).
fn sag(prefix: &str, n: usize) -> f64 {
    let name = format!("{prefix}-{n}");
    let (scene, world) = settled(&name, 8.0);
    let start = scene.world(&name).expect("valid");
    match prefix {
        "cloth" => (centre_of_mass(&start).y - centre_of_mass(&world).y) / 2.0,
        "rope" => (start.state().x()[0].y - bounds(world.state().x().iter().copied()).0.y) / 2.0,
        "jello" => (centre_of_mass(&world).y + 0.5 * scene.environment.world_box.expect("a box")[1]) / 1.0,
        _ => unreachable!(),
    }
}

/// Agreement of the settled sag across N, with the tolerances each discretisation allows: the
/// rope's hanging stretch is exact at every N (springs in series); the cloth's sag depends on how
/// many particles its clips hold (1 to 16), within a factor 1.5 of the finest for N ≥ 3 (cloth-2
/// is four particles, two of them pinned, and sags half as much); the jello's lattice is within
/// 0.03 of its side.
#[test]
fn the_settled_sag_does_not_depend_on_n() {
    let report = |prefix: &str, ns: &[usize]| -> Vec<(usize, f64)> {
        let got: Vec<(usize, f64)> = ns.iter().map(|&n| (n, sag(prefix, n))).collect();
        eprintln!("{prefix} sag: {got:?}");
        got
    };
    let rope = report("rope", &[2, 3, 5, 10, 20, 64]);
    let hanging = 1.0 + 1.0 * 9.81 * 2.0 / (2.0 * 100.0) / 2.0; // (L + M g L / 2 EA) / L
    for (n, s) in &rope {
        assert!((s - hanging).abs() < 2e-3, "rope-{n} hangs {s} of its length, statics say {hanging}");
    }
    let cloth = report("cloth", &[2, 3, 4, 8, 16, 32]);
    let finest = cloth.last().unwrap().1;
    assert!(finest > 0.05 && finest < 0.15, "cloth-32 sags {finest} of its side: visible, not collapsed");
    for &(n, s) in &cloth[1..] {
        assert!(s / finest > 1.0 / 1.5 && s / finest < 1.5, "cloth-{n} sags {s}, cloth-32 {finest}");
    }
    assert!(cloth[0].1 > 0.3 * finest, "cloth-2 sags {}", cloth[0].1);
    let jello = report("jello", &[2, 3, 4, 6, 8, 12]);
    let finest = jello.last().unwrap().1;
    assert!(finest > 0.4 && finest < 0.49, "jello-12's centre of mass settles at {finest} of its side");
    for &(n, s) in &jello {
        assert!((s - finest).abs() < 0.03, "jello-{n} settles at {s} of its side, jello-12 at {finest}");
    }
}

#[test]
fn default_steps_are_1_2_5_numbers_under_the_bound() {
    let mantissa_ok = |h: f64| {
        let e = h.log10().floor();
        let m = h / 10f64.powf(e);
        [1.0, 2.0, 5.0].iter().any(|&c| (m - c).abs() < 1e-9)
    };
    for family in FAMILIES.iter().filter(|f| PHYSICAL.contains(&f.prefix)) {
        for n in [*family.sizes.start(), 5, 16, *family.sizes.end()] {
            let s = preset(&format!("{}-{n}", family.prefix)).expect("offered");
            let h = s.simulation.max_step;
            let rate = fastest_rate(&s.particles, &s.springs, s.environment.drag);
            assert!(mantissa_ok(h), "{}: {h}", s.name);
            assert!(h * rate <= 0.5 * RK4_HALF_DISC && h <= 0.01, "{}: h {h}, rate {rate}", s.name);
            assert!(h * rate > 0.2 * 0.5 * RK4_HALF_DISC || h == 0.01, "{}: h {h} needlessly small", s.name);
        }
    }
    assert_eq!(default_step(2.6, 1000.0), 1e-3);
    assert_eq!(default_step(2.6, 600.0), 2e-3);
    assert_eq!(default_step(2.6, 0.0), 0.01);
}

/// RK4 is stable on the whole half disc of [`RK4_HALF_DISC`]: every damped oscillator's pair of
/// eigenvalues λ = −ζ ± i√(1 − ζ²) (|λ| = 1, from the imaginary axis to the real one) at
/// h = RK4_HALF_DISC amplifies by at most 1 — and not by much more just outside it.
#[test]
fn rk4_is_stable_on_its_half_disc() {
    let worst = |h: f64| {
        (0..=100)
            .map(|k| amplification_radius(Method::Rk4, StabilityProblem::Damped(k as f64 / 100.0), h))
            .fold(0.0, f64::max)
    };
    assert!(worst(RK4_HALF_DISC) <= 1.0, "{}", worst(RK4_HALF_DISC));
    assert!(worst(2.65) > 1.0, "the half disc is not much larger than {RK4_HALF_DISC}");
}

/// `softstep scenes`, the page and the error for an unknown name give the sizes that exist.
#[test]
fn the_descriptions_name_the_sizes_offered() {
    for f in FAMILIES {
        let (_, what) = softstep::presets::PRESETS
            .iter()
            .find(|(name, _)| name.strip_suffix("-N") == Some(f.prefix))
            .expect("described");
        let sizes = format!("N = {}–{}:", f.sizes.start(), f.sizes.end());
        assert!(what.starts_with(&sizes), "{}-N: `{what}` should start with `{sizes}`", f.prefix);
        let past = format!("{}-{}", f.prefix, f.sizes.end() + 1);
        assert!(preset(&past).is_none(), "{past} is offered");
        assert!(softstep::presets::unknown_preset_message(&past).contains(&format!(
            "{}-N for N from {} to {}",
            f.prefix,
            f.sizes.start(),
            f.sizes.end()
        )));
    }
}
