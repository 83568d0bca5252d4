//! `softstep diagnose`: the column's test, "halve the step" ([`softstep::lab::diagnose`]), printed.

use std::process::ExitCode;

use softstep::lab::diagnose::{diagnose, Action, Verdict};
use softstep::lab::predict::{predict as predict_methods, stiffest_mode};
use softstep::ode::StepControl;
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
    #[arg(long, required_unless_present = "predict")]
    pub integrator: Option<Method>,
    /// Step size in seconds (with --predict alone: default the scene's own step).
    #[arg(long, value_parser = positive_seconds, required_unless_present = "predict")]
    pub dt: Option<f64>,
    /// Simulated seconds per trial run.
    #[arg(long, value_parser = positive_seconds, required_unless_present = "predict")]
    pub duration: Option<f64>,
    /// Predict instead: the scene's stiffest mode (linearised at its start, Lanczos) and every
    /// method's largest stable step on it, without running the scene.
    #[arg(long)]
    pub predict: bool,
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
    if args.predict {
        return predict(&loaded, args.dt, args.json);
    }
    let (Some(integrator), Some(dt), Some(duration)) = (args.integrator, args.dt, args.duration) else {
        unreachable!("clap requires --integrator, --dt and --duration without --predict")
    };
    let needed = softstep::lab::diagnose::steps_needed(dt, duration);
    softstep::budget::check(needed, args.max_steps, "steps").map_err(|e| {
        CliError::Input(format!(
            "--duration {} at --dt {}: the diagnosis (trials down to dt/{}) {e}: raise --max-steps, or shorten the run or lengthen the step",
            crate::error::short(duration),
            crate::error::short(dt),
            1u64 << softstep::lab::diagnose::HALVINGS
        ))
    })?;
    let d = diagnose(&loaded.scene, &loaded.origin, integrator, dt, duration)?;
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
        if matches!(d.verdict, Verdict::NumericalInstability | Verdict::NotFixedBySmallerSteps) {
            if d.remedies.is_empty() {
                crate::outln!(
                    "remedies: none of those tried ran clean (other methods at this step, stiffer springs)"
                )?;
            }
            for r in &d.remedies {
                let what = match r.action {
                    Action::Step { dt } => format!("a step of {dt:.6e} s"),
                    Action::Method { method } => format!("--integrator {method} at dt = {}", d.dt),
                    Action::Stiffer { factor } => format!("springs {factor}× stiffer, same step"),
                };
                crate::outln!("remedy: {what} — ran clean for {} s", d.duration)?;
            }
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// `--predict`: the stiffest mode and each method's predicted largest stable step.
fn predict(loaded: &load::Loaded, dt: Option<f64>, json: bool) -> CliResult {
    let world = loaded.scene.world(&loaded.origin)?;
    let h = dt.unwrap_or(world.step_control().max_step);
    let mode = stiffest_mode(world.model(), &world.external, world.state());
    let predictions = predict_methods(mode, &StepControl { max_step: h, ..*world.step_control() });
    if json {
        let report = serde_json::json!({ "scene": loaded.scene.name, "dt": h, "stiffest_mode": mode, "methods": predictions });
        crate::outln!("{}", serde_json::to_string_pretty(&report).expect("a prediction serialises"))?;
        return Ok(ExitCode::SUCCESS);
    }
    crate::outln!(
        "{}: stiffest mode ω = {:.4e} rad/s, damping ratio ζ = {:.3e} ({} Lanczos steps); at dt = {h}:",
        loaded.scene.name,
        mode.omega,
        mode.zeta,
        mode.lanczos_steps
    )?;
    for p in &predictions {
        let limit = match p.largest_stable_step {
            None => "stable at every step".to_string(),
            Some(0.0) => "unstable at every step".to_string(),
            Some(s) if p.method.is_adaptive() => format!("largest stable step {s:.4e} s (formula)"),
            Some(s) => format!("largest stable step {s:.4e} s"),
        };
        let verdict =
            if p.largest_stable_step.is_some_and(|s| h > s) { "  ← explodes at this step" } else { "" };
        crate::outln!(
            "  {:<24} {limit:<46} keeps {:.4e} of the stiffest mode per second (exact {:.4e}){verdict}",
            p.method.name(),
            p.amplitude_per_second,
            p.exact_amplitude_per_second
        )?;
    }
    Ok(ExitCode::SUCCESS)
}
