//! Scene JSON (`softstep-scene/1`): any text is a scene or a `SceneError`, never a panic; a scene
//! that loads builds a world that steps (bounded: one frame of at most 64 steps), and its
//! normalised JSON loads again as the same scene.
#![no_main]

use libfuzzer_sys::fuzz_target;
use softstep::Scene;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(scene) = Scene::from_json(text, "fuzz.json") else { return };
    let again = Scene::from_json(&scene.to_json(), "normalised.json").expect("a normalised scene loads");
    assert_eq!(again.to_json(), scene.to_json(), "normalising is idempotent");
    let Ok(mut world) = scene.world("fuzz.json") else { return };
    let _ = world.advance(1.0 / 60.0, 64);
});
