//! The OBJ importer: any text is a scene or a `SceneError` naming the line, never a panic, under
//! every connection rule (the first byte picks it); an imported scene is valid, keeps every
//! vertex, and its JSON loads again.
#![no_main]

use libfuzzer_sys::fuzz_target;
use softstep::obj::{self, Connect, ObjOptions};
use softstep::Scene;

fuzz_target!(|data: &[u8]| {
    let Some((&rule, rest)) = data.split_first() else { return };
    let connect = match rule % 5 {
        0 => None,
        1 => Some(Connect::None),
        2 => Some(Connect::Edges),
        3 => Some(Connect::KNearest(usize::from(rule / 5 % 16) + 1)),
        _ => Some(Connect::Radius(f64::from(rule / 5 + 1) * 0.05)),
    };
    let text = String::from_utf8_lossy(rest);
    let options = ObjOptions { connect, triangulate: rule & 0x80 == 0, ..ObjOptions::default() };
    let Ok(scene) = obj::import(&text, "fuzz.obj", &options) else { return };
    let vertices = text
        .lines()
        .filter(|l| l.split('#').next().unwrap_or("").split_whitespace().next() == Some("v"))
        .count();
    assert_eq!(scene.particles.len(), vertices, "every vertex is a particle");
    assert!(scene.springs.iter().all(|s| s.a < s.b), "springs as (min, max)");
    Scene::from_json(&scene.to_json(), "imported.json").expect("an imported scene loads");
});
