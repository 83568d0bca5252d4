//! Projective dynamics (Liu, Bargteil, O'Brien & Kavan 2013) is implicit Euler solved by
//! local–global iterations: as the iterations grow, its state after N steps approaches backward
//! Euler's solved to convergence (`implicit-euler` with full Newton) at the same step; every
//! iteration lowers implicit Euler's objective, so on an undamped scene the energy never grows;
//! and its one constant matrix is factorised once and again only when what it depends on — the
//! springs, the masses, the pins, the step — changes (counted in the run's `factorizations`);
//! only a refactorisation allocates. It meets the walls inside its step, so bounces on the
//! floor change neither the step nor the matrix. Its results do not depend on the number of
//! worker threads.

mod common;

use std::ops::ControlFlow;

use softstep::edit::Edit;
use softstep::ode::StepControl;
use softstep::{Method, Scene, World};

/// Counts this thread's allocations (tests run on several threads at once).
struct Counting;

thread_local! {
    static ALLOCATIONS: std::cell::Cell<u64> = const { std::cell::Cell::new(0) };
}

unsafe impl std::alloc::GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: std::alloc::Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        unsafe { std::alloc::System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: std::alloc::Layout) {
        unsafe { std::alloc::System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(|a| a.get())
}

fn go_on(_: &World) -> ControlFlow<()> {
    ControlFlow::Continue(())
}

fn projective(scene: &Scene, iterations: u32) -> World {
    let mut w = common::world(scene, Method::ProjectiveDynamics);
    let control = StepControl { projective_iterations: iterations, ..*w.step_control() };
    w.set_step_control(control).unwrap();
    w
}

/// The largest coordinate difference between two worlds' positions, m.
fn distance(a: &World, b: &World) -> f64 {
    a.state().y().iter().zip(b.state().y()).map(|(p, q)| (p - q).abs()).fold(0.0, f64::max)
}

#[test]
fn it_converges_to_implicit_euler_as_the_iterations_grow() {
    let scene = common::scene("cloth-16");
    let (h, steps) = (1.0 / 60.0, 30);
    // Backward Euler solved to convergence: Newton to 1e-9 of |h F|, CG to 1e-12.
    let mut exact = common::world(&scene, Method::ImplicitEuler);
    let control = StepControl { newton_iterations: 50, linear_tolerance: 1e-12, ..*exact.step_control() };
    exact.set_step_control(control).unwrap();
    exact.run_steps(steps, h, go_on).unwrap();
    let mut errors = Vec::new();
    for iterations in [1, 10, 100] {
        let mut w = projective(&scene, iterations);
        w.run_steps(steps, h, go_on).unwrap();
        let e = distance(&w, &exact);
        println!("cloth-16, {steps} steps of 1/60 s: {iterations:>3} iterations, |x, v − implicit Euler's| = {e:.3e}");
        errors.push(e);
    }
    assert!(errors[1] < 0.5 * errors[0] && errors[2] < 0.5 * errors[1], "falling: {errors:?}");
    assert!(errors[2] < 1e-4, "100 iterations agree with implicit Euler: {errors:?}");
}

#[test]
fn energy_never_grows_on_an_undamped_scene() {
    let mut scene = common::scene("cloth-16");
    for s in &mut scene.springs {
        s.damping = 0.0;
    }
    scene.environment.drag = 0.0;
    for iterations in [1, 3, 10] {
        let mut w = projective(&scene, iterations);
        let start = w.audit().current.total();
        let (mut last, mut worst) = (start, f64::NEG_INFINITY);
        w.run_steps(120, 1.0 / 60.0, |w| {
            let e = w.audit().current.total();
            worst = worst.max(e - last);
            last = e;
            ControlFlow::Continue(())
        })
        .unwrap();
        println!(
            "{iterations} iterations: largest one-step energy change {worst:.3e} J, {start:.4} J → {last:.4} J in 2 s"
        );
        assert!(worst <= 1e-9 * start.abs(), "{iterations} iterations: energy grew by {worst} J in a step");
        assert!(last < start, "implicit Euler damps");
    }
}

#[test]
fn a_model_edit_or_a_new_step_refactorises_and_nothing_else_does() {
    let scene = common::scene("cloth-16");
    let mut w = projective(&scene, 5);
    let h = 1.0 / 60.0;
    let run = |w: &mut World, h: f64| {
        w.run_steps(10, h, go_on).unwrap();
        w.stats().factorizations
    };
    assert_eq!(run(&mut w, h), 1, "the first step factorises once, the next nine reuse it");
    assert_eq!(run(&mut w, h), 1, "nothing changed");
    Edit::Drag(0.1).apply(&mut w).unwrap();
    assert_eq!(run(&mut w, h), 1, "drag is not in the matrix");
    Edit::Stiffness(150.0).apply(&mut w).unwrap();
    assert_eq!(run(&mut w, h), 2, "new stiffness");
    Edit::Damping(0.5).apply(&mut w).unwrap();
    assert_eq!(run(&mut w, h), 3, "new damping");
    Edit::Mass { particle: 100, mass: 0.01 }.apply(&mut w).unwrap();
    assert_eq!(run(&mut w, h), 4, "new mass");
    Edit::Pin(200).apply(&mut w).unwrap();
    assert_eq!(run(&mut w, h), 5, "a new pin");
    assert_eq!(run(&mut w, h / 2.0), 6, "a new step");
    w.edit_model(|m| {
        let s = m.springs().get(0);
        m.set_spring(0, softstep::model::Spring { rest_length: 1.1 * s.rest_length, ..s }).unwrap()
    });
    assert_eq!(run(&mut w, h / 2.0), 6, "rest lengths are in the local step, not the matrix");
}

#[test]
fn bouncing_on_the_floor_never_refactorises() {
    // jello-5 dropped 0.5 m onto the floor: it lands, bounces and comes to rest.
    let scene = common::scene("jello-5");
    let mut w = projective(&scene, 10);
    let floor = -scene.environment.world_box.expect("jello has walls")[1] / 2.0;
    w.run(3.0, 1.0 / 60.0, go_on).expect("no verdict");
    let stats = w.stats();
    println!("jello-5, 3 s at 1/60 s: {} contacts, {} factorisations", stats.contacts, stats.factorizations);
    assert!(stats.contacts > 0, "it reached the floor");
    assert_eq!(stats.factorizations, 1, "the step is never cut at a contact");
    let lowest = w.state().x().iter().map(|p| p.y).fold(f64::INFINITY, f64::min);
    assert!(lowest >= floor - 1e-9, "nothing below the floor: {lowest} < {floor}");
    assert!(w.audit().current.kinetic < 1.0, "at rest: {} J", w.audit().current.kinetic);
}

#[test]
fn an_ordinary_step_allocates_nothing_and_a_refactorisation_does() {
    let mut w = projective(&common::scene("cloth-16"), 10);
    let h = 1.0 / 60.0;
    w.run_steps(2, h, go_on).unwrap();
    let before = allocations();
    w.run_steps(20, h, go_on).unwrap();
    assert_eq!(allocations() - before, 0, "20 ordinary steps allocated");
    Edit::Stiffness(150.0).apply(&mut w).unwrap();
    let before = allocations();
    w.run_steps(1, h, go_on).unwrap();
    assert!(allocations() > before, "a refactorisation allocates its factor");
}

#[test]
fn pinned_particles_move_only_with_their_own_velocity() {
    let mut scene = common::scene("cloth-16");
    let pinned: Vec<usize> = (0..scene.particles.len()).filter(|&i| scene.particles[i].pinned).collect();
    assert!(!pinned.is_empty());
    let start: Vec<_> = pinned.iter().map(|&i| scene.particles[i].position).collect();
    scene.simulation.max_step = 1.0 / 60.0;
    let mut w = projective(&scene, 10);
    w.run_steps(60, 1.0 / 60.0, go_on).unwrap();
    for (&i, p) in pinned.iter().zip(&start) {
        assert_eq!(w.state().x()[i].to_array(), *p, "pinned particle {i} moved");
    }
}

#[test]
fn the_iteration_count_is_checked() {
    let mut w = common::world(&common::scene("box-good"), Method::ProjectiveDynamics);
    for iterations in [0, 20_000] {
        let c = StepControl { projective_iterations: iterations, ..*w.step_control() };
        let e = w.set_step_control(c).unwrap_err();
        assert_eq!(e.field, "projective_iterations", "{e}");
    }
}

/// The local step's two halves are cut into ranges by the springs and the rows alone, and the
/// solves' two subtrees make every row's operations in the serial order: the workers change
/// nothing but the time. cloth-32 falls onto its pins' line and jello-5 bounces on the floor.
#[cfg(feature = "parallel")]
#[test]
fn every_number_of_workers_gives_the_same_bits() {
    for (name, steps) in [("cloth-32", 60), ("jello-5", 120)] {
        let scene = common::scene(name);
        let bits = |threads: usize| {
            let mut w = projective(&scene, 10);
            w.set_threads(threads).unwrap();
            w.run_steps(steps, 1.0 / 60.0, go_on).unwrap();
            w.state().hash_bits()
        };
        let one = bits(1);
        for threads in [2, 3] {
            assert_eq!(bits(threads), one, "{name}: {threads} workers give other bits than one");
        }
    }
}
