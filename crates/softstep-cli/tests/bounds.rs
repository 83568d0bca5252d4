//! Nothing runs unbounded by accident, and bad input is named as it is in the file: runs over
//! their step or output budget are refused at once (exit 2, naming the flag that raises the
//! budget); an adaptive method at its smallest step and a step longer than the run are reported
//! as what they are; inputs over the size limit, symlink loops, byte-order marks, control
//! characters in names and a file that shadows a preset are each named.

mod common;

use std::path::Path;
use std::time::{Duration, Instant};

use common::{json, preset_json, softstep, softstep_in, stderr};

/// Exit 2 within a second, no panic, every piece in the message.
fn refused(args: &[&str], pieces: &[&str]) {
    let started = Instant::now();
    let o = softstep(args);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    assert!(started.elapsed() < Duration::from_secs(2), "{args:?} was refused only after running");
    for p in pieces {
        assert!(err.contains(p), "{args:?}: `{p}` missing from: {err}");
    }
}

#[test]
fn runs_over_the_step_budget_are_refused_before_they_start_naming_max_steps() {
    refused(&["run", "box-good", "--duration", "1e300"], &["--max-steps", "1e302 steps"]);
    refused(&["run", "box-good", "--dt", "1e-300"], &["--max-steps", "dt = 1e-300 s"]);
    refused(&["run", "box-good", "--duration", "20", "--max-steps", "1999"], &["--max-steps", "2000 steps"]);
    refused(&["bench", "--scene", "box-good", "--steps", "1e15"], &["--max-steps", "1000000000000000 steps"]);
    refused(
        &["diagnose", "gona-blow", "--integrator", "euler", "--dt", "0.01", "--duration", "1e6"],
        &["--max-steps"],
    );
    refused(
        &["convergence", "pendulum", "--integrator", "rk4", "--steps", "1e-300,1e-299"],
        &["--max-steps"],
    );
    let dir = tempfile::tempdir().unwrap();
    let scene = preset_json("box-good");
    let tiny = dir.path().join("tiny-step.json");
    std::fs::write(&tiny, scene.replace("\"max_step\":0.01", "\"max_step\":1e-300")).unwrap();
    refused(&["run", tiny.to_str().unwrap()], &["--max-steps", "dt = 1e-300 s"]);
    // At the budget, it runs.
    let o = softstep(&["run", "box-good", "--duration", "20", "--max-steps", "2000", "--json"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert_eq!(json(&o)["steps"], 2000);
}

#[test]
fn a_trajectory_over_the_output_budget_is_refused_before_it_starts_naming_max_output() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("t.csv");
    let csv = csv.to_str().unwrap();
    // jello-20 every step for 100 s: about 120 GB of CSV.
    refused(&["run", "jello-20", "--duration", "100", "--out", csv], &["--max-output", "--every", "bytes"]);
    refused(&["run", "box-good", "--duration", "20", "--out", csv, "--max-output", "10k"], &["--max-output"]);
    assert!(!Path::new(csv).exists());
    let o = softstep(&[
        "run",
        "box-good",
        "--duration",
        "20",
        "--out",
        csv,
        "--max-output",
        "200k",
        "--every",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(0), "sampling less often fits the budget: {}", stderr(&o));
}

#[test]
fn a_step_longer_than_the_run_is_one_step_not_a_stable_nothing() {
    let o = softstep(&[
        "run",
        "gona-blow",
        "--integrator",
        "euler",
        "--dt",
        "1e300",
        "--duration",
        "1",
        "--json",
    ]);
    let r = json(&o);
    assert_eq!(r["steps"], 1, "{r}");
    assert!(r["force_evaluations"].as_u64().unwrap() >= 1);
}

#[test]
fn an_adaptive_method_at_its_smallest_step_reports_underflow_with_t_and_h() {
    let o = softstep(&[
        "run",
        "pendulum",
        "--integrator",
        "dormand-prince",
        "--rtol",
        "1e-300",
        "--atol",
        "1e-300",
        "--json",
    ]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let r = json(&o);
    assert_eq!(r["failed"], true);
    let reason = r["reason"].as_str().unwrap();
    assert!(reason.contains("step-size underflow at t = ") && reason.contains("h = 1e-9 s"), "{reason}");
}

#[test]
fn an_input_over_the_size_limit_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let big = dir.path().join("big.json");
    std::fs::File::create(&big).unwrap().set_len(300 << 20).unwrap(); // sparse
    refused(&["run", big.to_str().unwrap()], &["big.json", "314572800 bytes, more than the 268435456 bytes"]);
}

#[test]
fn a_utf8_byte_order_mark_is_accepted() {
    let dir = tempfile::tempdir().unwrap();
    let scene = preset_json("box-good");
    let path = dir.path().join("bom.json");
    std::fs::write(&path, format!("\u{feff}{scene}")).unwrap();
    let o = softstep(&["run", path.to_str().unwrap(), "--duration", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
}

#[test]
fn control_characters_in_a_name_are_escaped_in_text_output() {
    let dir = tempfile::tempdir().unwrap();
    let scene = preset_json("box-good");
    let path = dir.path().join("evil.json");
    std::fs::write(&path, scene.replace("\"name\": \"box-good\"", "\"name\": \"evil\\u001b[2J\"")).unwrap();
    let o = softstep(&["run", path.to_str().unwrap(), "--duration", "0.1"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let text = String::from_utf8(o.stdout).unwrap();
    assert!(!text.contains('\u{1b}'), "a raw escape reached the terminal: {text:?}");
    assert!(text.contains("evil\\u{1b}[2J with euler"), "{text}");
    // Error messages too: a preset name with an escape in it.
    let o = softstep(&["run", "jello-\u{1b}[2J"]);
    assert!(!stderr(&o).contains('\u{1b}') && stderr(&o).contains("\\u{1b}"), "{}", stderr(&o));
}

#[test]
fn a_file_with_a_preset_name_is_read_and_the_clash_reported() {
    let dir = tempfile::tempdir().unwrap();
    let scene = preset_json("pendulum");
    std::fs::write(
        dir.path().join("box-good"),
        scene.replace("\"name\": \"pendulum\"", "\"name\": \"mine\""),
    )
    .unwrap();
    let o = softstep_in(dir.path(), &["run", "box-good", "--duration", "0.1", "--json"]);
    assert_eq!(json(&o)["scene"], "mine", "the file wins");
    assert!(
        stderr(&o).contains("is a file here and a preset") && stderr(&o).contains("preset:box-good"),
        "{}",
        stderr(&o)
    );
    let o = softstep_in(dir.path(), &["run", "preset:box-good", "--duration", "0.1", "--json"]);
    assert_eq!(json(&o)["scene"], "box-good", "preset: always means the preset");
}
