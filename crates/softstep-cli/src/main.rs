//! `softstep`: the command line of the softstep engine and integrator laboratory.
//!
//! Exit codes: 0 done, 2 bad input (a message names the file, the field and the problem),
//! 3 the run exploded (the report is still printed).

mod commands;
mod edits;
mod error;
mod hull;
mod load;
mod output;
mod runner;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Soft-body (mass–spring) physics engine and integrator laboratory.
///
/// SCENE arguments are a scene file (softstep-scene/1 JSON) or a preset name (see `softstep scenes`).
#[derive(Parser)]
#[command(name = "softstep", version, about, long_about = None, propagate_version = true,
          after_long_help = methods_help())]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Simulate a scene; optionally write a CSV trajectory, the final state, a JSON report.
    Run(commands::run::Args),
    /// The column's test: does a smaller step fix an explosion? Finds the largest stable step.
    Diagnose(commands::diagnose::Args),
    /// List the built-in presets.
    Scenes,
    /// Print a preset (or a scene file, normalised) as scene JSON.
    Scene(commands::scenes::SceneArgs),
    /// Turn an OBJ file's vertices into a scene, optionally connected by springs.
    Import(commands::import::Args),
    /// Measure spring evaluations per second on a scene.
    Bench(commands::bench::Args),
    /// Serve the browser sandbox (web/dist) on http://127.0.0.1:8080.
    Serve(commands::serve::Args),
    /// Write the integrator laboratory's figures (SVG and PNG) into a folder.
    Figures(commands::figures::Args),
    /// Measure an integrator's convergence order on a scene (error against step).
    Convergence(commands::convergence::Args),
    /// Measure an integrator's stability limits on linear test problems.
    Stability(commands::stability::Args),
    /// Run a grid of runs or diagnoses (scenes × overrides × integrators × steps) into a CSV table.
    Sweep(commands::sweep::Args),
}

/// The integrators, from the engine's one table of their facts (for `--help`).
pub fn methods_help() -> String {
    format!("Integrators (--integrator NAME):\n{}", softstep::integrate::help_table())
}

fn main() -> ExitCode {
    // A closed pipe (`softstep scene jello-20 | head`) ends the program quietly, as it ends other
    // Unix tools, instead of making `println!` panic.
    #[cfg(unix)]
    // SAFETY: called first, before any thread exists; SIG_DFL is a valid disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => commands::run::main(args),
        Command::Diagnose(args) => commands::diagnose::main(args),
        Command::Scenes => commands::scenes::list(),
        Command::Scene(args) => commands::scenes::show(args),
        Command::Import(args) => commands::import::main(args),
        Command::Bench(args) => commands::bench::main(args),
        Command::Serve(args) => commands::serve::main(args),
        Command::Figures(args) => commands::figures::main(args),
        Command::Convergence(args) => commands::convergence::main(args),
        Command::Stability(args) => commands::stability::main(args),
        Command::Sweep(args) => commands::sweep::main(args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("softstep: {e}");
            e.exit_code()
        }
    }
}
