//! The page's URL parameters as the engine receives them: the page (web/src/engine/params.ts)
//! reads a number for each key and hands it to the `Sim` setter of that key (`apply`). Any
//! sequence of those setters with any values, on any preset, is applied or refused with a
//! message, never a panic, and the sim still advances a frame (bounded: at most 64 steps).
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use softstep_wasm::Sim;

/// One URL parameter, as `apply` passes it on.
#[derive(Arbitrary, Debug)]
enum Param {
    Method(u8),
    MaxStep(f64),
    TimeScale(f64),
    FixedStep(bool),
    Gravity(f64, f64, f64),
    Drag(f64),
    Restitution(f64),
    Friction(f64),
    Springs(f64, f64),
    MouseStiffness(f64),
    Tolerances(f64, f64),
    StepsPerFrame(u32),
    UserForce(f64),
    Frame(f64),
}

#[derive(Arbitrary, Debug)]
struct Url {
    preset: u8,
    params: Vec<Param>,
}

const PRESETS: &[&str] = &[
    "box-bad",
    "box-good",
    "gona-blow",
    "gona-blow-2",
    "diamond",
    "jello-3",
    "cloth-6",
    "rope-8",
    "pendulum",
    "drag",
];

fuzz_target!(|url: Url| {
    let preset = PRESETS[usize::from(url.preset) % PRESETS.len()];
    let mut sim = Sim::from_preset(preset).expect("a built-in preset loads");
    let methods = softstep::Method::ALL;
    for p in url.params.iter().take(32) {
        let _ = match *p {
            Param::Method(m) => sim.set_method(methods[usize::from(m) % methods.len()].name()),
            Param::MaxStep(h) => sim.set_max_step(h),
            Param::TimeScale(s) => sim.set_time_scale(s),
            Param::FixedStep(f) => sim.set_fixed_step(f),
            Param::Gravity(x, y, z) => sim.set_gravity(x, y, z),
            Param::Drag(d) => sim.set_drag(d),
            Param::Restitution(r) => sim.set_restitution(r),
            Param::Friction(f) => sim.set_friction(f),
            Param::Springs(ks, kd) => sim.set_all_springs(ks, kd),
            Param::MouseStiffness(k) => sim.set_mouse_stiffness(k),
            Param::Tolerances(r, a) => sim.set_tolerances(r, a),
            Param::StepsPerFrame(n) => sim.set_steps_per_frame(n),
            Param::UserForce(f) => {
                sim.set_user_force(f, 0.0, 0.0);
                Ok(())
            }
            Param::Frame(s) => {
                let _ = sim.advance(s, 16);
                Ok(())
            }
        };
    }
    let _ = sim.advance(1.0 / 60.0, 64);
});
