//! Edits are bookkept, not mistaken for injection. Changing the world while it runs — gravity,
//! drag, stiffness, damping, rest lengths, a mass, a pin, the walls, restitution, friction, a
//! spring added or removed, a particle moved — changes its energy at that instant; the audit books
//! that change as edit work, so the balance the detector watches (E − external work − edit work)
//! stays continuous and its tolerance applies to the integrator's own error only. A stable method
//! stays unflagged for 100 s after a large edit; an unstable one still explodes where it should.

mod common;

use std::ops::ControlFlow;

use glam::DVec3;
use softstep::{Method, Spring, World};

type Edit = (&'static str, fn(&mut World));

fn edits() -> Vec<Edit> {
    vec![
        ("gravity ×10", |w| w.edit_model(|m| set_env(m, |e| e.gravity *= 10.0))),
        ("gravity sideways 0.3", |w| w.edit_model(|m| set_env(m, |e| e.gravity.x = 0.3))),
        ("drag ×10", |w| w.edit_model(|m| set_env(m, |e| e.drag *= 10.0))),
        ("restitution 0.2", |w| w.edit_model(|m| set_env(m, |e| e.restitution = 0.2))),
        ("friction 0.5", |w| w.edit_model(|m| set_env(m, |e| e.friction = 0.5))),
        ("box ×2", |w| w.edit_model(|m| set_env(m, |e| e.world_box = e.world_box.map(|b| 2.0 * b)))),
        ("stiffness ×4", |w| {
            let (ks, kd) = (w.model().springs().get(0).stiffness, w.model().springs().get(0).damping);
            w.edit_model(|m| m.set_all_springs(4.0 * ks, kd)).unwrap()
        }),
        ("damping ×10", |w| {
            let (ks, kd) = (w.model().springs().get(0).stiffness, w.model().springs().get(0).damping);
            w.edit_model(|m| m.set_all_springs(ks, 10.0 * kd)).unwrap()
        }),
        ("rest lengths ×1.5", |w| {
            w.edit_model(|m| {
                for s in 0..m.springs().len() {
                    let spring =
                        Spring { rest_length: 1.5 * m.springs().get(s).rest_length, ..m.springs().get(s) };
                    m.set_spring(s, spring).unwrap();
                }
            })
        }),
        ("mass ×4", |w| w.edit_model(|m| m.set_mass(0, 4.0 * m.mass()[0])).unwrap()),
        ("pin", |w| {
            w.edit(|m, s| {
                m.set_pinned(0, true);
                s.xv_mut().1[0] = DVec3::ZERO;
            })
        }),
        ("spring added", |w| {
            let x = w.state().x();
            let spring =
                Spring { a: 0, b: 6, rest_length: x[0].distance(x[6]), ..w.model().springs().get(0) };
            w.edit_model(|m| m.add_spring(spring)).unwrap();
        }),
        ("spring removed", |w| {
            w.edit_model(|m| m.remove_spring(0)).unwrap();
        }),
        ("particle moved up 1 m", |w| w.edit(|_, s| s.xv_mut().0[0].y += 1.0)),
        ("two particles removed", |w| {
            w.remove_particles(&[0, 3]).unwrap();
        }),
    ]
}

fn set_env(m: &mut softstep::Model, change: impl FnOnce(&mut softstep::Environment)) {
    let mut env = *m.env();
    change(&mut env);
    m.set_env(env).expect("a valid environment");
}

/// `scene` under `method` at `dt`: 3 s, the edit, then up to `total` s; the time it stopped, if
/// it did.
fn run_with_edit(
    scene: &str,
    method: Method,
    dt: f64,
    edit: fn(&mut World),
    total: f64,
) -> (World, Option<f64>) {
    let mut w = common::world(&common::scene(scene), method);
    let go_on = |_: &World| ControlFlow::Continue(());
    if let Err(stop) = w.run(3.0, dt, go_on) {
        return (w, Some(stop.time()));
    }
    edit(&mut w);
    let stopped = w.run(total - 3.0, dt, go_on).err().map(|s| s.time());
    (w, stopped)
}

#[test]
fn every_kind_of_edit_is_booked_and_never_flagged_under_a_stable_method() {
    for scene in ["box-good", "gona-blow-2"] {
        for (name, edit) in edits() {
            let (w, stopped) = run_with_edit(scene, Method::Rk4, 0.01, edit, 100.0);
            assert_eq!(stopped, None, "{scene}, rk4, {name} at t = 3 s: {:?}", w.stopped());
            assert!((w.state().t - 100.0).abs() < 1e-9);
        }
    }
}

#[test]
fn a_large_edit_would_have_tripped_the_detector_had_it_not_been_booked() {
    // Gravity ×10 on box-good while it bounces: the edit changes the energy by more than the
    // detector's tolerance, so booking it is what keeps the verdict true.
    let (w, stopped) = run_with_edit("box-good", Method::Rk4, 0.01, edits()[0].1, 3.5);
    assert_eq!(stopped, None);
    let audit = w.audit();
    let tolerance = audit.settings.energy_tolerance * audit.effective_scale();
    assert!(
        audit.edit_work.abs() > tolerance,
        "edit work {:.3e} J against a tolerance of {tolerance:.3e} J",
        audit.edit_work
    );
}

#[test]
fn an_unstable_method_still_explodes_after_an_edit() {
    // gona-blow under euler at 0.01 explodes after landing (t ≈ 13 s) with or without a harmless
    // edit at 3 s; gona-blow-2 (ks 200) under euler explodes whatever is edited.
    let (_, untouched) = run_with_edit("gona-blow", Method::Euler, 0.01, |_| {}, 100.0);
    let (_, edited) = run_with_edit("gona-blow", Method::Euler, 0.01, edits()[4].1, 100.0);
    let (t0, t1) = (untouched.expect("the column's explosion"), edited.expect("still explodes"));
    assert!(t0 > 3.0 && t1 > 3.0 && (t1 - t0).abs() < 5.0, "untouched {t0} s, edited {t1} s");
    for (name, edit) in edits() {
        let (_, stopped) = run_with_edit("gona-blow-2", Method::Euler, 0.01, edit, 100.0);
        assert!(stopped.is_some(), "gona-blow-2, euler, {name}: not flagged");
    }
}
