//! SCENE arguments: a scene file, or a preset name.

use std::path::Path;

use softstep::presets;
use softstep::Scene;

use crate::error::CliError;

/// A scene and the name it goes by in messages.
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// The file path, or `preset NAME`.
    pub origin: String,
}

/// Loads a scene file if `arg` names an existing path, else the preset of that name.
pub fn scene(arg: &str) -> Result<Loaded, CliError> {
    let path = Path::new(arg);
    if path.exists() {
        return Ok(Loaded { scene: Scene::load(path)?, origin: arg.to_string() });
    }
    let looks_like_file = arg.contains('/') || arg.contains('\\') || arg.ends_with(".json");
    match presets::preset(arg) {
        Some(scene) => Ok(Loaded { scene, origin: format!("preset {arg}") }),
        None if looks_like_file => Err(CliError::file(path, "no such file")),
        None => Err(CliError::Input(presets::unknown_preset_message(arg))),
    }
}
