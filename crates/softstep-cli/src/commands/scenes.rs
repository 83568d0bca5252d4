//! `softstep scenes` and `softstep scene NAME`.

use std::process::ExitCode;

use softstep::presets::{FILE_PRESETS, PRESETS};

use crate::error::CliResult;
use crate::load;

/// Arguments of `softstep scene`.
#[derive(clap::Args)]
pub struct SceneArgs {
    /// A preset name (e.g. box-good, jello-10) or a scene file.
    pub scene: String,
}

/// Lists the presets.
pub fn list() -> CliResult {
    for (name, what) in PRESETS {
        crate::outln!("{name:<12} {what}")?;
    }
    crate::outln!("\nKept as files under scenes/: {}", FILE_PRESETS.join(", "))?;
    Ok(ExitCode::SUCCESS)
}

/// Prints one scene as JSON.
pub fn show(args: SceneArgs) -> CliResult {
    let loaded = load::scene(&args.scene)?;
    crate::output::stdout_text(&loaded.scene.to_json())?;
    Ok(ExitCode::SUCCESS)
}
