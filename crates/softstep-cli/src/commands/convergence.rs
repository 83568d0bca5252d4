//! `softstep convergence SCENE --integrator NAME`: the error at the final time against the step
//! size, and the fitted order (log–log slope), for one method on one scene.
//!
//! The study integrates the scene's forces alone (walls are ignored, so pick a scene whose
//! particles never reach one, like `pendulum`) against a Bulirsch–Stoer reference at tolerance
//! 1e-14. Adaptive methods run at fixed steps: their formula's own order is measured.

use std::process::ExitCode;

use softstep::lab::convergence::{convergence_report, convergence_steps};
use softstep::Method;

use crate::error::{positive_seconds, CliError, CliResult};
use crate::load;

/// Arguments of `softstep convergence`.
#[derive(clap::Args)]
#[command(after_long_help = crate::methods_help())]
pub struct Args {
    /// Scene file or preset name (collision-free: walls are ignored).
    pub scene: String,
    /// Integrator.
    #[arg(long)]
    pub integrator: Method,
    /// Final time, s.
    #[arg(long, default_value = "2", value_parser = positive_seconds)]
    pub duration: f64,
    /// Steps to try, s (comma-separated; default 2⁻⁸…2⁻¹², or 2⁻⁶…2⁻¹⁰ for order ≥ 4).
    #[arg(long, value_delimiter = ',', value_parser = positive_seconds)]
    pub steps: Vec<f64>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Most steps the study may take over all its steps (duration / h each, counted before it
    /// starts): one that needs more is refused (exit 2).
    #[arg(long, value_name = "N", default_value_t = softstep::budget::MAX_STEPS, value_parser = crate::error::count)]
    pub max_steps: u64,
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let loaded = load::scene(&args.scene)?;
    loaded.scene.build(&loaded.origin)?;
    let steps = if args.steps.is_empty() { convergence_steps(args.integrator) } else { args.steps.clone() };
    if steps.len() < 2 {
        return Err(CliError::Input("--steps: give at least two steps to fit a slope".into()));
    }
    let needed: f64 = steps.iter().map(|&h| softstep::budget::steps_needed(args.duration, h)).sum();
    softstep::budget::check(needed, args.max_steps, "steps").map_err(|e| {
        CliError::Input(format!(
            "--duration {} over --steps: the study {e}: raise --max-steps",
            crate::error::short(args.duration)
        ))
    })?;
    let report = convergence_report(&loaded.scene, args.integrator, args.duration, &steps)
        .map_err(|e| CliError::Input(format!("--integrator {}: {e}", args.integrator)))?;
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report).expect("report serialises"))?;
    } else {
        crate::outln!(
            "{} on {} to t = {} s (walls ignored; reference: bulirsch-stoer at 1e-14)",
            report.integrator,
            crate::output::printable(&report.scene),
            report.duration
        )?;
        crate::outln!("{:>12} {:>14} {:>12}", "h (s)", "error", "evaluations")?;
        for p in &report.points {
            crate::outln!("{:>12.6e} {:>14.6e} {:>12}", p.h, p.error, p.evaluations)?;
        }
        crate::outln!("measured order {:.3} (nominal {})", report.measured_order, report.nominal_order)?;
        if report.at_round_off {
            crate::outln!(
                "note: every error is at round-off: {} moves too simply in {} s (free fall, no deformation) \
                 for the slope to mean anything; give it a deforming start or a longer --duration",
                crate::output::printable(&report.scene),
                report.duration
            )?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
