//! `softstep diagnose`: the column's test, "halve the step" ([`softstep::lab::diagnose`]), printed.

use std::process::ExitCode;

use softstep::lab::diagnose::{diagnose, Verdict};
use softstep::Method;

use crate::error::{positive_seconds, CliError, CliResult};
use crate::load;

/// Arguments of `softstep diagnose`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true, after_long_help = crate::methods_help())]
pub struct Args {
    /// Scene file or preset name.
    pub scene: String,
    /// Integrator to diagnose.
    #[arg(long)]
    pub integrator: Method,
    /// Step size in seconds.
    #[arg(long, value_parser = positive_seconds)]
    pub dt: f64,
    /// Simulated seconds per trial run.
    #[arg(long, value_parser = positive_seconds)]
    pub duration: f64,
    /// Print one JSON report.
    #[arg(long)]
    pub json: bool,
    /// Most steps the diagnosis may take over all its trials (every halving and bisection,
    /// counted before it starts): one that could need more is refused (exit 2).
    #[arg(long, value_name = "N", default_value_t = softstep::budget::MAX_STEPS, value_parser = crate::error::count)]
    pub max_steps: u64,
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let loaded = load::scene(&args.scene)?;
    let needed = softstep::lab::diagnose::steps_needed(args.dt, args.duration);
    softstep::budget::check(needed, args.max_steps, "steps").map_err(|e| {
        CliError::Input(format!(
            "--duration {} at --dt {}: the diagnosis (trials down to dt/{}) {e}: raise --max-steps, or shorten the run or lengthen the step",
            crate::error::short(args.duration),
            crate::error::short(args.dt),
            1u64 << softstep::lab::diagnose::HALVINGS
        ))
    })?;
    let d = diagnose(&loaded.scene, &loaded.origin, args.integrator, args.dt, args.duration)?;
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&d).expect("diagnosis serialises"))?;
    } else {
        for t in &d.trials {
            let why = t.reason.as_deref().unwrap_or("");
            match (t.exploded_at, t.failed_at) {
                (Some(at), _) => crate::outln!("dt = {:<12.6e} exploded at t = {at:.3} s: {why}", t.dt)?,
                (_, Some(at)) => {
                    crate::outln!("dt = {:<12.6e} the integrator failed at t = {at:.3} s: {why}", t.dt)?
                }
                _ => crate::outln!("dt = {:<12.6e} stable for {} s", t.dt, d.duration)?,
            }
        }
        match d.verdict {
            Verdict::Stable => crate::outln!("verdict: stable — {} at dt = {} does not explode in {} s", d.integrator, d.dt, d.duration)?,
            Verdict::NumericalInstability => crate::outln!(
                "verdict: numerical-instability — smaller steps fix it; largest stable step found ≈ {:.6e} s",
                d.largest_stable_step.unwrap_or(f64::NAN)
            )?,
            Verdict::IntegratorFailed => crate::outln!(
                "verdict: integrator-failed — {} did not explode but could not go on ({}): not a question of the step; loosen its tolerance or choose another method",
                d.integrator,
                d.trials[0].reason.as_deref().unwrap_or("")
            )?,
            Verdict::NotFixedBySmallerSteps => {
                let last = d.trials.last().expect("at least one trial");
                let what = if last.exploded_at.is_some() { "still explodes" } else { "its integrator still fails" };
                crate::outln!(
                    "verdict: not-fixed-by-smaller-steps — {what} at dt = {:.3e} ({}): look at the scene, not the step",
                    last.dt,
                    last.reason.as_deref().unwrap_or("")
                )?
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
