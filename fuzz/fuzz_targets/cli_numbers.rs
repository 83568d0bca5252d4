//! The CLI's number flags: the same parsers `softstep` gives clap (`--dt`, `--duration`,
//! `--every`, `--rtol`, `--atol`, `--stiffness`, `--mass` …, `--connect`, `--edit t=T,KEY=V…`),
//! compiled from the CLI's own sources. Any text is a value or a message, never a panic; an
//! accepted number is finite and positive; an accepted edit schedule is applied to a preset or
//! refused by the engine with a message, and the world still steps (bounded: 16 steps).
#![no_main]

use libfuzzer_sys::fuzz_target;

#[allow(dead_code)]
#[path = "../../crates/softstep-cli/src/edits.rs"]
mod edits;
#[allow(dead_code)]
#[path = "../../crates/softstep-cli/src/error.rs"]
mod error;

fuzz_target!(|data: &[u8]| {
    let Some((&flag, rest)) = data.split_first() else { return };
    let Ok(text) = std::str::from_utf8(rest) else { return };
    match flag % 4 {
        0 => {
            if let Ok(x) = error::positive_seconds(text) {
                assert!(x.is_finite() && x > 0.0, "{text:?} accepted as {x}");
            }
        }
        1 => {
            if let Ok(x) = error::positive(text) {
                assert!(x.is_finite() && x > 0.0, "{text:?} accepted as {x}");
            }
        }
        2 => {
            if let Ok(c) = text.parse::<softstep::obj::Connect>() {
                assert_eq!(c.to_string().parse::<softstep::obj::Connect>(), Ok(c), "{text:?}");
            }
        }
        _ => {
            let Ok(schedule) = edits::parse(text) else { return };
            assert!(schedule.t.is_finite() && schedule.t >= 0.0);
            let mut world = softstep::presets::preset("box-good").unwrap().world("box-good").unwrap();
            for edit in &schedule.edits {
                let _ = edit.apply(&mut world);
            }
            let _ = world.run_steps(16, 0.01, |_| std::ops::ControlFlow::Continue(()));
        }
    }
});
