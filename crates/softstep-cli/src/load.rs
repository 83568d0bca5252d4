//! SCENE arguments: a scene file, or a preset name.
//!
//! A name that exists in the file system is a file (the file wins: `softstep scene box-good >
//! box-good` then `softstep run box-good` runs what was written, edits included); a note on
//! standard error reports when it is also a preset's name. `preset:NAME` always means the
//! preset. A name that does not exist is a preset, or an error naming both possibilities.

use std::path::Path;

use softstep::presets;
use softstep::Scene;

use crate::error::CliError;
use crate::output::{follow, printable};

/// A scene and the name it goes by in messages.
pub struct Loaded {
    /// The scene.
    pub scene: Scene,
    /// The file path, or `preset NAME`.
    pub origin: String,
}

/// Loads a scene file if `arg` names an existing path, else the preset of that name.
pub fn scene(arg: &str) -> Result<Loaded, CliError> {
    let preset =
        |name: &str| presets::preset(name).map(|scene| Loaded { scene, origin: format!("preset {name}") });
    if let Some(name) = arg.strip_prefix("preset:") {
        return preset(name).ok_or_else(|| CliError::Input(presets::unknown_preset_message(name)));
    }
    let path = Path::new(arg);
    if std::fs::symlink_metadata(path).is_ok() {
        match follow(path)? {
            (target, None) => {
                return Err(CliError::file(
                    path,
                    format!("is a symlink to {}, which does not exist", target.display()),
                ))
            }
            (_, Some(_)) => {
                if presets::preset(arg).is_some() {
                    use std::io::Write;
                    let _ = writeln!(
                        std::io::stderr(),
                        "softstep: note: `{}` is a file here and a preset; reading the file (preset:{} is the preset)",
                        printable(arg),
                        printable(arg)
                    );
                }
                return Ok(Loaded { scene: Scene::load(path)?, origin: arg.to_string() });
            }
        }
    }
    let looks_like_file = arg.contains('/') || arg.contains('\\') || arg.ends_with(".json");
    match preset(arg) {
        Some(loaded) => Ok(loaded),
        None if looks_like_file => Err(CliError::file(path, "no such file")),
        None => Err(CliError::Input(presets::unknown_preset_message(arg))),
    }
}

/// The world of a SCENE argument, resolved as [`scene`] does; a preset is built straight into its
/// world ([`presets::world`]: `lattice-N` never holds a scene's copy of its springs, which at
/// lattice-40 would be most of the process's memory). Returns the world and the scene's name.
pub fn world(arg: &str) -> Result<(softstep::World, String), CliError> {
    let name = arg.strip_prefix("preset:").unwrap_or(arg);
    let file = name.len() == arg.len() && std::fs::symlink_metadata(Path::new(arg)).is_ok();
    if !file {
        if let Some(world) = presets::world(name) {
            return Ok((world?, name.to_string()));
        }
    }
    let loaded = scene(arg)?;
    let world = loaded.scene.world(&loaded.origin)?;
    Ok((world, loaded.scene.name))
}
