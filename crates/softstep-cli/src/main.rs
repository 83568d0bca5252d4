//! `softstep`: the command line of the softstep engine and integrator laboratory.
//!
//! Exit codes: 0 done, 1 an output could not be written (a full disk, a closed pipe), 2 bad
//! input or a run over its budget (a message names the file, the field or the flag, and the
//! problem), 3 the run stopped early (the report is still printed), 128 + N stopped by signal N
//! (SIGINT, SIGTERM, SIGHUP; temporary files removed).

mod commands;
mod edits;
mod error;
mod hull;
mod knobs;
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

/// The integrators, from the engine's one table of their facts (for `--help`), and the exit
/// codes.
pub fn methods_help() -> String {
    format!("Integrators (--integrator NAME):\n{}\n\n{EXIT_CODES}", softstep::integrate::help_table())
}

/// Exit codes, budgets and signals (for `--help`; the README says the same).
const EXIT_CODES: &str = "\
Exit codes: 0 done; 1 an output could not be written (full disk, file-size limit, closed pipe);
2 bad input, or a run over its budget (refused before it starts); 3 the run exploded or its
integrator could not go on (the report is still printed); 128+N stopped by signal N (SIGINT,
SIGTERM, SIGHUP: temporary files removed, no output half-written).
Budgets: --max-steps (default 1e8 steps; run, bench, diagnose, convergence), --max-output
(default 1G of CSV for run --out); input files up to 256 MiB; scenes up to 1e7 particles and
5e7 springs. `-` as an output file is standard output.";

fn main() -> ExitCode {
    #[cfg(unix)]
    if let Err(e) = output::handle_signals() {
        return fail(e);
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
    // What is still buffered for standard output must reach it, or the command failed.
    match result.and_then(|code| output::flush_stdout().map(|()| code)) {
        Ok(code) => code,
        Err(e) => fail(e),
    }
}

/// Reports `e` on standard error (a closed standard error is no reason to panic) and gives its
/// exit code.
fn fail(e: error::CliError) -> ExitCode {
    use std::io::Write;
    // Names from files may hold control characters: escaped, the message cannot drive the terminal.
    let message = e.to_string();
    let shown: String =
        message.lines().map(|l| output::printable(l).into_owned()).collect::<Vec<_>>().join("\n");
    let _ = writeln!(std::io::stderr(), "softstep: {shown}");
    e.exit_code()
}
