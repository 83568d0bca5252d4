//! `softstep sweep` writes one CSV row per cell of the grid, in grid order, with the verdicts the
//! engine's runs give (euler at 0.01 s holds box-good's ks 5 springs and not ks 2000, which RK4, stable
//! up to h·ω ≈ 2.83, still holds: ω_max ≈ 110 rad/s, 2.83 / ω_max ≈ 0.026 s); a bad
//! spec is exit 2 naming the file and the field, and leaves no table behind.

use std::process::Command;

fn softstep(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_softstep")).args(args).output().expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn a_sweep_writes_one_row_per_cell_with_the_runs_verdicts() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.json");
    std::fs::write(
        &spec,
        r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler", "rk4"],
            "steps": [0.01], "duration": 20, "overrides": {"springs.stiffness": [5, 2000]}}"#,
    )
    .unwrap();
    let out = dir.path().join("table.csv");
    let (code, _, err) = softstep(&["sweep", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("4 cells"), "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(
        lines[0].starts_with("index,scene,integrator,dt,duration,springs.stiffness,mode,verdict,exploded_at")
    );
    let verdicts: Vec<(&str, &str, &str)> = lines[1..]
        .iter()
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[2], f[5], f[7])
        })
        .collect();
    assert_eq!(
        verdicts,
        [
            ("euler", "5", "stable"),
            ("rk4", "5", "stable"),
            ("euler", "2000", "exploded"),
            ("rk4", "2000", "stable")
        ]
    );
}

#[test]
fn a_bad_spec_is_exit_2_naming_the_field_and_leaves_no_table() {
    let dir = tempfile::tempdir().unwrap();
    let spec = dir.path().join("spec.json");
    std::fs::write(
        &spec,
        r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler"],
            "duration": 1, "overrides": {"environment.restitution": [0.5, 2]}}"#,
    )
    .unwrap();
    let out = dir.path().join("table.csv");
    let (code, _, err) = softstep(&["sweep", spec.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("spec.json") && err.contains("overrides.environment.restitution = 2"), "{err}");
    assert!(err.contains("environment.restitution: must be in [0, 1]"), "{err}");
    assert!(!out.exists());
}
