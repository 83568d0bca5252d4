//! Determinism you can resume: a run saved as a scene (`Scene::from_world`, what `--save-final`
//! writes, the simulated time included) and continued from the file gives the same bits as the
//! uninterrupted run for every method without memory between steps. The others
//! ([`Method::keeps_memory`]: adaptive controllers, the multistep history, the implicit methods'
//! warm start) restart when a scene is loaded: a resumed run is then bit for bit the
//! uninterrupted run with its integrator restarted at the save time (as after a wall contact or
//! an edit), which this checks. A world rewound to an earlier moment of its own run
//! (`World::rewind`, the page's timeline) continues the same way, its ledger and counters as
//! they were then.

mod common;

use std::ops::ControlFlow;

use softstep::{Method, Scene, World};

/// A step exact in binary, so the saved time lies on the uninterrupted run's step grid.
const DT: f64 = 1.0 / 128.0;

fn run(world: &mut World, duration: f64) {
    world.run(duration, DT, |_| ControlFlow::Continue(())).expect("the run holds");
}

fn world_of(scene: &Scene, method: Method) -> World {
    let mut w = common::world(scene, method);
    let control = softstep::ode::StepControl { max_step: DT, ..*w.step_control() };
    w.set_step_control(control).unwrap();
    w
}

/// Saves the world as scene JSON and loads it back.
fn saved_and_loaded(world: &World) -> World {
    let json = Scene::from_world("saved", None, world).to_json();
    Scene::from_json(&json, "saved.json").unwrap().world("saved.json").unwrap()
}

#[test]
fn a_resumed_run_gives_the_bits_of_the_uninterrupted_one() {
    let scene = common::wobbling_brick();
    for &method in Method::ALL {
        let mut whole = world_of(&scene, method);
        run(&mut whole, 1.0);

        let mut first = world_of(&scene, method);
        run(&mut first, 0.5);
        let mut resumed = saved_and_loaded(&first);
        assert_eq!(resumed.method(), method);
        assert_eq!(resumed.state().t, 0.5, "{method}: the time is saved");
        run(&mut resumed, 0.5);

        let expected = if method.keeps_memory() {
            // The claim for the methods that restart: the uninterrupted run, restarted at 0.5 s.
            let mut restarted = world_of(&scene, method);
            run(&mut restarted, 0.5);
            restarted.set_step_control(*restarted.step_control()).unwrap(); // restarts the integrator
            run(&mut restarted, 0.5);
            restarted
        } else {
            whole
        };
        assert_eq!(resumed.state().hash_bits(), expected.state().hash_bits(), "{method}");
        assert_eq!(resumed.state().t, expected.state().t, "{method}");
    }
}

#[test]
fn a_rewound_run_replays_the_bits_and_the_verdict_it_had() {
    let scene = common::wobbling_brick();
    for &method in Method::ALL {
        let mut world = world_of(&scene, method);
        run(&mut world, 0.5);
        let (t, y, book) = (world.state().t, world.state().y().to_vec(), world.bookkeeping());
        let steps = world.stats().steps;
        run(&mut world, 0.5);
        let (hash, t_end) = (world.state().hash_bits(), world.state().t);
        world.rewind(t, &y, &book);
        assert_eq!(
            (world.state().t, world.stats().steps),
            (t, steps),
            "{method}: back at the moment, its counters too"
        );
        run(&mut world, 0.5);
        assert_eq!(world.state().t, t_end, "{method}");
        assert!(world.stopped().is_none(), "{method}: no verdict the first run did not have");
        if !method.keeps_memory() {
            assert_eq!(world.state().hash_bits(), hash, "{method}: the same bits");
        }
    }
}
