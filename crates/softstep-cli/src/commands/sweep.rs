//! `softstep sweep SPEC`: a grid of runs or diagnoses over scenes, scene overrides, integrators
//! and steps ([`softstep::lab::sweep`], the runner Python's `softstep.sweep` shares), one CSV row
//! per cell.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use softstep::lab::sweep::Sweep;

use crate::error::CliResult;
use crate::output::OutputFile;

/// Arguments of `softstep sweep`.
#[derive(clap::Args)]
#[command(after_long_help = SPEC_HELP)]
pub struct Args {
    /// Sweep spec (softstep-sweep/1 JSON).
    pub spec: PathBuf,
    /// Write the table as CSV here (default: stdout).
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Worker threads, one cell each at a time (default: every core).
    #[arg(long, value_parser = clap::value_parser!(u16).range(1..))]
    pub threads: Option<u16>,
}

const SPEC_HELP: &str = "A spec (softstep-sweep/1):
  {\"format\": \"softstep-sweep/1\", \"scenes\": [\"box-good\"], \"integrators\": [\"euler\", \"rk4\"],
   \"steps\": [0.01, 0.005], \"duration\": 1, \"mode\": \"run\" | \"diagnose\",
   \"overrides\": {\"springs.stiffness\": {\"logspace\": [1, 1000, 7]}, \"environment.drag\": [0, 0.1]}}
Columns: index, scene, integrator, dt, duration, one per override path, mode, verdict, exploded_at,
failed_at, largest_stable_step, energy_error, steps, force_evaluations, wall_seconds.";

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let sweep = Sweep::load(&args.spec)?;
    let threads = match args.threads {
        Some(n) => usize::from(n),
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    // The output is opened before the work, so a bad path fails at once, not after the sweep.
    let mut out = args.out.as_deref().map(OutputFile::create).transpose()?;
    let started = Instant::now();
    let all: Vec<usize> = (0..sweep.len()).collect();
    let rows = sweep.rows(&all, threads)?;
    let wall = started.elapsed().as_secs_f64();
    let mut text = sweep.columns().join(",");
    text.push('\n');
    for r in &rows {
        let fields: Vec<String> = sweep.csv_fields(r).into_iter().map(|f| csv_field(&f)).collect();
        text.push_str(&fields.join(","));
        text.push('\n');
    }
    match (out.take(), &args.out) {
        (Some(mut f), Some(path)) => {
            f.write_all(text.as_bytes())?;
            f.commit()?;
            let count = |v: &str| rows.iter().filter(|r| r.verdict == v).count();
            eprintln!(
                "{} cells on {threads} threads in {wall:.3} s: {} stable, {} exploded, {} failed; table in {}",
                rows.len(),
                count("stable"),
                rows.iter().filter(|r| r.exploded_at.is_some()).count(),
                rows.iter().filter(|r| r.failed_at.is_some()).count(),
                path.display()
            );
        }
        _ => crate::output::stdout_text(&text)?,
    }
    Ok(ExitCode::SUCCESS)
}

/// A CSV field, quoted when it holds a comma, a quote or a line break (scene names may).
fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
