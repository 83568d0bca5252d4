//! The scene format: defaults, a bit-exact round trip, and a clear error naming the field for
//! every kind of bad input — the physics must never start from a value nobody meant.

mod common;

use softstep::presets::{preset, FILE_PRESETS};
use softstep::{Method, Scene};

const MINIMAL: &str = r#"{"format": "softstep-scene/1", "name": "two",
  "particles": [{"position": [0, 0, 0]}, {"position": [3, 4, 0], "pinned": true}],
  "springs": [{"a": 0, "b": 1, "stiffness": 5, "damping": 0.1}]}"#;

#[test]
fn omitted_fields_take_the_classic_defaults() {
    let s = Scene::from_json(MINIMAL, "minimal.json").unwrap();
    let (model, state, method, settings) = s.build("minimal.json").unwrap();
    assert_eq!(model.mass(), &[1.0, 1.0]);
    assert!(model.is_pinned(1) && !model.is_pinned(0));
    assert_eq!(state.v()[0], glam::DVec3::ZERO);
    assert_eq!(model.springs().get(0).rest_length, 5.0, "rest length defaults to the initial distance");
    assert_eq!(model.env().gravity, glam::DVec3::new(0.0, -0.2, 0.0));
    assert_eq!((model.env().drag, model.env().restitution, model.env().friction), (0.04, 0.8, 0.0));
    assert_eq!(model.env().world_box, Some(glam::DVec3::splat(15.0)));
    assert_eq!((method, settings.max_step()), (Method::Euler, 0.01));
}

#[test]
fn a_null_box_means_no_walls() {
    let text = MINIMAL.replace(r#""name": "two","#, r#""name": "two", "environment": {"box": null},"#);
    let (model, ..) = Scene::from_json(&text, "t").unwrap().build("t").unwrap();
    assert_eq!(model.env().world_box, None);
}

#[test]
fn the_scene_format_round_trips_every_value() {
    // A state in the middle of a run has arbitrary bits in every coordinate.
    let mut w = common::world(&common::scene("diamond"), Method::Rk4);
    for _ in 0..1000 {
        w.step(0.01).unwrap();
    }
    let scene = Scene::from_world("diamond", Some("mid-flight".into()), &w);
    let text = scene.to_json();
    let back = Scene::from_json(&text, "round trip").unwrap();
    assert_eq!(back, scene);
    let w2 = back.world("round trip").unwrap();
    assert_eq!(w2.state().x(), w.state().x());
    assert_eq!(w2.state().v(), w.state().v());
    assert_eq!(w2.model().springs(), w.model().springs());
    assert_eq!(back.to_json(), text);
}

#[test]
fn scene_files_are_the_built_in_presets() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes");
    for name in FILE_PRESETS {
        let path = dir.join(format!("{name}.json"));
        let file = Scene::load(&path).unwrap_or_else(|e| panic!("{e} (regenerate with `make scenes`)"));
        assert_eq!(
            file,
            preset(name).unwrap(),
            "{} differs from the preset (run `make scenes`)",
            path.display()
        );
    }
}

#[test]
fn lattice_20_is_the_benchmark_lattice() {
    // ref_rk4.c's: 1 kg particles 0.1 m apart from (0, 1, 0), sheared by x += 0.02 y, ks 500,
    // kd 0.5, RK4 at 1 ms (`softstep bench` compares its checksum with the C program's).
    let s = common::scene("lattice-20");
    assert_eq!((s.particles.len(), s.springs.len()), (8000, 115_156));
    assert_eq!(common::scene("lattice-10").springs.len(), 12_876);
    assert_eq!((s.simulation.integrator, s.simulation.max_step), (softstep::Method::Rk4, 1e-3));
    assert!(s.particles.iter().all(|p| p.mass == 1.0));
    assert!(s.springs.iter().all(|sp| sp.stiffness == 500.0 && sp.damping == 0.5));
    assert_eq!(s.particles[1].position, [0.02, 1.0, 0.1]);
}

/// The error for `text`, which must name `path` and say `problem`.
fn rejects(text: &str, path: &str, problem: &str) {
    let e = Scene::from_json(text, "bad.json").expect_err(&format!("accepted: {text}"));
    let msg = e.to_string();
    assert!(msg.starts_with("bad.json: "), "no file in: {msg}");
    assert_eq!(e.path, path, "wrong field in: {msg}");
    assert!(msg.contains(problem), "`{problem}` missing from: {msg}");
}

fn with(field: &str, value: &str) -> String {
    MINIMAL.replacen(field, value, 1)
}

#[test]
fn every_kind_of_bad_input_is_named_by_its_field() {
    rejects("", "", "empty");
    rejects("{", "", "EOF");
    rejects("[1, 2]", "", "not a JSON object");
    rejects(&with(r#""format": "softstep-scene/1""#, r#""format": "other/2""#), "format", "expected");
    rejects(
        &with(r#""stiffness": 5"#, r#""stiffnes": 5"#),
        "springs[0].stiffnes",
        "unknown field `stiffnes`",
    );
    rejects(&with(r#""name": "two","#, r#""name": "two", "colour": 1,"#), "colour", "unknown field `colour`");
    rejects(&with(r#""b": 1"#, r#""b": 7"#), "springs[0].b", "does not exist");
    rejects(&with(r#""b": 1"#, r#""b": 0"#), "springs[0].b", "two different particles");
    rejects(&with(r#""b": 1"#, r#""b": -1"#), "springs[0].b", "invalid value");
    rejects(&with(r#""b": 1"#, r#""b": "one""#), "springs[0].b", "invalid type");
    rejects(&with(r#"[0, 0, 0]}"#, r#"[0, 0, 0], "mass": 0}"#), "particles[0].mass", "positive");
    rejects(&with(r#"[0, 0, 0]}"#, r#"[0, 0, 0], "mass": -2}"#), "particles[0].mass", "positive");
    rejects(&with(r#"[0, 0, 0]}"#, r#"[0, 0, 1e999]}"#), "particles[0].position[2]", "out of range");
    rejects(&with(r#""stiffness": 5"#, r#""stiffness": -5"#), "springs[0].stiffness", "≥ 0");
    rejects(&with(r#""damping": 0.1"#, r#""damping": -0.1"#), "springs[0].damping", "≥ 0");
    rejects(
        &with(r#""damping": 0.1"#, r#""damping": 0.1, "rest_length": -1"#),
        "springs[0].rest_length",
        "≥ 0",
    );
    let env = |e: &str| with(r#""name": "two","#, &format!(r#""name": "two", "environment": {{{e}}},"#));
    rejects(&env(r#""drag": -1"#), "environment.drag", "≥ 0");
    rejects(&env(r#""restitution": 1.5"#), "environment.restitution", "[0, 1]");
    rejects(&env(r#""box": [15, 0, 15]"#), "environment.box[1]", "positive");
    rejects(&env(r#""box": [1, 1, 1]"#), "particles[1].position[0]", "outside the world box");
    rejects(&env(r#""gravity": [0, -1]"#), "environment.gravity", "invalid length");
    let sim = |e: &str| with(r#""name": "two","#, &format!(r#""name": "two", "simulation": {{{e}}},"#));
    rejects(&sim(r#""max_step": 0"#), "simulation.max_step", "> 0");
    rejects(&sim(r#""integrator": "leapfrog""#), "simulation.integrator", "unknown variant `leapfrog`");
    rejects(
        &with(r#""pinned": true"#, r#""pinned": true, "velocity": [1, 0, 0]"#),
        "particles[1].velocity",
        "pinned",
    );
    rejects(
        r#"{"format": "softstep-scene/1", "name": "none", "particles": []}"#,
        "particles",
        "at least one",
    );
}

#[test]
fn a_missing_file_or_a_directory_is_named() {
    let e = Scene::load(std::path::Path::new("/no/such/scene.json")).unwrap_err();
    assert!(e.to_string().starts_with("/no/such/scene.json: cannot read"), "{e}");
    let e = Scene::load(std::path::Path::new(env!("CARGO_MANIFEST_DIR"))).unwrap_err();
    assert!(e.to_string().contains("is a directory"), "{e}");
}

#[test]
fn a_utf8_byte_order_mark_is_accepted_and_a_utf16_one_is_named() {
    let text = softstep::presets::preset("box-good").unwrap().to_json();
    let with_bom = format!("\u{feff}{text}");
    assert_eq!(
        Scene::from_json(&with_bom, "bom.json").unwrap(),
        Scene::from_json(&text, "plain.json").unwrap()
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("utf16.json");
    let mut bytes = vec![0xFF, 0xFE];
    bytes.extend(text.encode_utf16().flat_map(|u| u.to_le_bytes()));
    std::fs::write(&path, bytes).unwrap();
    let e = Scene::load(&path).unwrap_err();
    assert!(e.problem.contains("UTF-16 byte-order mark"), "{e}");
}

#[test]
fn a_default_rest_length_that_overflows_names_the_positions() {
    let text = r#"{"format": "softstep-scene/1", "name": "far",
        "particles": [{"position": [-1e308, 0, 0]}, {"position": [1e308, 0, 0]}],
        "springs": [{"a": 0, "b": 1, "stiffness": 1, "damping": 0}],
        "environment": {"box": null}}"#;
    let e = Scene::from_json(text, "far.json").unwrap_err();
    assert_eq!(e.path, "springs[0]", "{e}");
    assert!(e.problem.contains("particles[0].position and particles[1].position"), "{e}");
    assert!(e.problem.contains("no rest_length given"), "{e}");
}

#[test]
fn an_input_file_over_the_size_limit_is_refused_before_it_is_read() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("huge.json");
    // Sparse: no disk is used, and a reader that read it would take seconds.
    std::fs::File::create(&path).unwrap().set_len(softstep::budget::MAX_INPUT_BYTES + 1).unwrap();
    let started = std::time::Instant::now();
    let e = Scene::load(&path).unwrap_err();
    assert!(e.problem.contains("more than the 268435456 bytes (256 MiB)"), "{e}");
    assert!(started.elapsed().as_millis() < 100, "refused from its size, not read");
}
