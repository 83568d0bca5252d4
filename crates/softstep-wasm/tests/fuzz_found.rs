//! Inputs the fuzzers found (fuzz/, `make fuzz`), kept as regression tests: the page's settings
//! with any values are applied or refused with a message, and a frame stays bounded.

use std::sync::mpsc;
use std::time::Duration;

use softstep_wasm::Sim;

/// Runs `f` on its own thread; fails if it takes longer than `limit` (a hang must fail the test,
/// not stall the suite).
fn within(limit: Duration, f: impl FnOnce() + Send + 'static) {
    let (done, wait) = mpsc::channel();
    std::thread::spawn(move || {
        f();
        let _ = done.send(());
    });
    wait.recv_timeout(limit).expect("finished in time, without a panic");
}

#[test]
fn a_huge_max_step_under_an_adaptive_method_gives_a_bounded_frame() {
    // url_params, timeout: rope-8, maxStep 5.6e112, doubling-euler, 3.6e9 steps per frame.
    within(Duration::from_secs(10), || {
        let mut sim = Sim::from_preset("rope-8").unwrap();
        let _ = sim.set_max_step(5.613338459844751e112);
        let _ = sim.set_gravity(-3.1296743780594755e105, -3.1299510524099795e105, -3.1299510524099795e105);
        let _ = sim.set_method("doubling-euler");
        let _ = sim.set_steps_per_frame(3_587_560_917);
        let _ = sim.set_gravity(1.021074482e-314, 0.0, 0.0);
        let _ = sim.advance(1.0 / 60.0, 64);
        let failure = sim.failure_json();
        assert!(failure.contains("too-many-substeps"), "the failure is named: {failure}");
    });
}

#[test]
fn a_huge_max_step_on_a_lattice_fails_once_within_a_bounded_frame() {
    // url_params, timeout: jello-3 under doubling-euler, maxStep 5.6e112, frames of any length
    // (NaN, negative, 5.6e112 s) between setters, 3.5e9 steps per frame.
    within(Duration::from_secs(10), || {
        let mut sim = Sim::from_preset("jello-3").unwrap();
        let _ = sim.set_method("doubling-euler");
        for frame in [f64::NAN, -1.1660692417704552e304, 5.6136393668630466e112] {
            let _ = sim.advance(frame, 16);
        }
        let _ = sim.set_max_step(5.613338459844751e112);
        let _ = sim.set_steps_per_frame(3_486_502_863);
        for frame in [f64::NAN, -2.8776580341919888e76, 1.0 / 60.0] {
            let _ = sim.advance(frame, 16);
        }
        let failure = sim.failure_json();
        assert!(failure.contains("too-many-substeps"), "the failure is named: {failure}");
    });
}

#[test]
fn bulirsch_stoer_at_a_huge_fixed_step_fails_within_a_bounded_frame() {
    // url_params, slow input: jello-3, bulirsch-stoer, fixed step, maxStep 1.08e16, a frame of
    // 1.12e16 s: ~10^4 substeps of 37 evaluations, then the failure.
    within(Duration::from_secs(30), || {
        let mut sim = Sim::from_preset("jello-3").unwrap();
        let _ = sim.set_fixed_step(true);
        let _ = sim.set_method("bulirsch-stoer");
        let _ = sim.set_max_step(1.0843961455673344e16);
        let _ = sim.advance(1.1210620556804094e16, 16);
        let _ = sim.advance(1.0843460982538238e16, 16);
        let failure = sim.failure_json();
        assert!(failure.contains("too-many-substeps"), "the failure is named: {failure}");
    });
}
