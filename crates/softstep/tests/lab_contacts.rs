//! Walls work with every method: a brick dropped into the box bounces and settles under each
//! integrator (adaptive ones cut their steps at the contacts, multistep ones restart after them),
//! with no particle ever outside the box, no explosion, and every step covered exactly.

use softstep::integrate::Method;
use softstep::presets::preset;

#[test]
fn every_method_keeps_particles_inside_the_box_through_bounces() {
    let scene = preset("box-good").unwrap();
    let half = 7.5 + 1e-9;
    for &m in Method::ALL {
        let mut world = scene.world("box-good").unwrap();
        world.set_method(m);
        for i in 1..=1500 {
            world.step(0.01).unwrap_or_else(|e| panic!("{m}: exploded at step {i}: {e:?}"));
            for p in world.state().x() {
                assert!(p.abs().max_element() <= half, "{m}: particle at {p} outside the box at step {i}");
            }
        }
        assert!((world.state().t - 15.0).abs() < 1e-9, "{m}: t = {}", world.state().t);
        assert!(world.stats().contacts > 0, "{m}: the brick never touched the floor");
    }
}

#[test]
fn adams_bashforth_moulton_restarts_cleanly_after_a_switch_of_method_or_step() {
    let scene = preset("gona-blow").unwrap();
    let mut world = scene.world("gona-blow").unwrap();
    world.set_method(Method::AdamsBashforthMoulton);
    for _ in 0..300 {
        world.step(0.01).unwrap();
    }
    world.set_method(Method::Rk4);
    for _ in 0..10 {
        world.step(0.005).unwrap();
    }
    world.set_method(Method::AdamsBashforthMoulton);
    for _ in 0..300 {
        world.step(0.004).unwrap();
    }
    assert!(world.state().is_finite());
    world.audit_final().unwrap();
}
