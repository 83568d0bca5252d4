//! `softstep import`: an OBJ file's vertices become particles, optionally connected by springs
//! (the engine's importer, [`softstep::obj`]).

use std::path::PathBuf;
use std::process::ExitCode;

use softstep::obj::{self, Connect, ObjOptions};
use softstep::Scene;

use crate::error::{positive, CliError, CliResult};

/// Arguments of `softstep import`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true)]
pub struct Args {
    /// The OBJ file.
    pub file: PathBuf,
    /// Springs: none, edges (the faces' edges, polygons fan-triangulated, and polylines; default
    /// when it has any), k-nearest=K (each vertex to its K nearest other positions), radius=R
    /// (every pair at most R metres apart); both through a spatial index (10^6 vertices with
    /// K = 12 take seconds).
    #[arg(long)]
    pub connect: Option<Connect>,
    /// Spring stiffness, N/m.
    #[arg(long, default_value_t = obj::STIFFNESS, value_parser = positive)]
    pub stiffness: f64,
    /// Spring damping, N·s/m.
    #[arg(long, default_value_t = obj::DAMPING)]
    pub damping: f64,
    /// Mass of each particle, kg.
    #[arg(long, default_value_t = obj::MASS, value_parser = positive)]
    pub mass: f64,
    /// Write the scene here instead of stdout.
    #[arg(long, value_name = "FILE.json")]
    pub out: Option<PathBuf>,
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    if !args.damping.is_finite() || args.damping < 0.0 {
        return Err(CliError::Input(format!("--damping: must be a finite number ≥ 0, got {}", args.damping)));
    }
    let scene = import(&args)?;
    match &args.out {
        Some(path) => crate::output::write_text(path, &scene.to_json())?,
        None => print!("{}", scene.to_json()),
    }
    Ok(ExitCode::SUCCESS)
}

/// Reads the file and builds the scene.
pub fn import(args: &Args) -> Result<Scene, CliError> {
    let path = &args.file;
    if path.is_dir() {
        return Err(CliError::file(path, "is a directory, not an OBJ file"));
    }
    let bytes = std::fs::read(path).map_err(|e| CliError::file(path, format!("cannot read: {e}")))?;
    let options = ObjOptions {
        connect: args.connect,
        stiffness: args.stiffness,
        damping: args.damping,
        mass: args.mass,
        ..ObjOptions::default()
    };
    Ok(obj::import(&String::from_utf8_lossy(&bytes), &path.display().to_string(), &options)?)
}
