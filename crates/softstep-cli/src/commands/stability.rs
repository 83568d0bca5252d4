//! `softstep stability --integrator NAME`: the largest stable step of a method on three linear
//! test problems of unit rate, by bisection (5000 steps; unstable = |y| grows 1000-fold), next to
//! the theory: the negative real axis (`v' = −v`, h·λ), the undamped oscillator (`x'' = −x`, h·ω)
//! and a damped one (`x'' = −x − 2ζx'`, ζ = 0.2). Adaptive methods run at fixed steps (the limit
//! of their formula). "unbounded" means stable up to h·ω = 100 (A-stable methods).

use std::process::ExitCode;

use softstep::lab::stability::{stability_report, DAMPING_RATIO};
use softstep::Method;

use crate::error::CliResult;

/// Arguments of `softstep stability`.
#[derive(clap::Args)]
#[command(after_long_help = crate::methods_help())]
pub struct Args {
    /// Integrator.
    #[arg(long)]
    pub integrator: Method,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let report = stability_report(args.integrator);
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report).expect("report serialises"))?;
    } else {
        let show = |v: Option<f64>| v.map_or_else(|| "unbounded".to_string(), |x| format!("{x:.4}"));
        crate::outln!("{}: largest stable h·|λ| (bisection, 5000 steps)", report.integrator)?;
        for l in &report.limits {
            let problem = match l.problem {
                "real-axis" => "real axis (v' = −v)".to_string(),
                "undamped" => "undamped oscillator (x'' = −x)".to_string(),
                _ => format!("damped oscillator (ζ = {DAMPING_RATIO})"),
            };
            let theory = l.theory.map_or_else(|| "—".to_string(), |x| format!("{x:.4}"));
            crate::outln!("  {problem:<34} measured {:>10}   theory {theory:>8}", show(l.measured))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
