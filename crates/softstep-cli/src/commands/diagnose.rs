//! `softstep diagnose`: the column's test, "halve the step" ([`softstep::lab::diagnose`]), printed.

use std::process::ExitCode;

use softstep::lab::diagnose::{diagnose, Action, Verdict};
use softstep::Method;

use crate::error::{positive_seconds, CliResult};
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
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let loaded = load::scene(&args.scene)?;
    let d = diagnose(&loaded.scene, &loaded.origin, args.integrator, args.dt, args.duration)?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&d).expect("diagnosis serialises"));
    } else {
        for t in &d.trials {
            let why = t.reason.as_deref().unwrap_or("");
            match (t.exploded_at, t.failed_at) {
                (Some(at), _) => println!("dt = {:<12.6e} exploded at t = {at:.3} s: {why}", t.dt),
                (_, Some(at)) => {
                    println!("dt = {:<12.6e} the integrator failed at t = {at:.3} s: {why}", t.dt)
                }
                _ => println!("dt = {:<12.6e} stable for {} s", t.dt, d.duration),
            }
        }
        match d.verdict {
            Verdict::Stable => println!("verdict: stable — {} at dt = {} does not explode in {} s", d.integrator, d.dt, d.duration),
            Verdict::NumericalInstability => println!(
                "verdict: numerical-instability — smaller steps fix it; largest stable step found ≈ {:.6e} s",
                d.largest_stable_step.unwrap_or(f64::NAN)
            ),
            Verdict::IntegratorFailed => println!(
                "verdict: integrator-failed — {} did not explode but could not go on ({}): not a question of the step; loosen its tolerance or choose another method",
                d.integrator,
                d.trials[0].reason.as_deref().unwrap_or("")
            ),
            Verdict::NotFixedBySmallerSteps => {
                let last = d.trials.last().expect("at least one trial");
                let what = if last.exploded_at.is_some() { "still explodes" } else { "its integrator still fails" };
                println!(
                    "verdict: not-fixed-by-smaller-steps — {what} at dt = {:.3e} ({}): look at the scene, not the step",
                    last.dt,
                    last.reason.as_deref().unwrap_or("")
                )
            }
        }
        if matches!(d.verdict, Verdict::NumericalInstability | Verdict::NotFixedBySmallerSteps) {
            if d.remedies.is_empty() {
                println!(
                    "remedies: none of those tried ran clean (other methods at this step, stiffer springs)"
                );
            }
            for r in &d.remedies {
                let what = match r.action {
                    Action::Step { dt } => format!("a step of {dt:.6e} s"),
                    Action::Method { method } => format!("--integrator {method} at dt = {}", d.dt),
                    Action::Stiffer { factor } => format!("springs {factor}× stiffer, same step"),
                };
                println!("remedy: {what} — ran clean for {} s", d.duration);
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}
