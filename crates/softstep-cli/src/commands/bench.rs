//! `softstep bench`: spring evaluations per second on a scene (default lattice-20 with RK4), the
//! figure `make bench` compares with the plain C reference `shared/bench/ref_rk4.c`.

use std::process::ExitCode;

use serde::Serialize;
use softstep::forces::{set_kernel, Kernel};
use softstep::Method;

use crate::error::{CliError, CliResult};
use crate::load;

/// Arguments of `softstep bench`.
#[derive(clap::Args)]
#[command(after_long_help = crate::methods_help())]
pub struct Args {
    /// Scene file or preset name.
    #[arg(long, default_value = "lattice-20")]
    pub scene: String,
    /// Integrator.
    #[arg(long, default_value = "rk4")]
    pub integrator: Method,
    /// Steps to time (of the scene's max_step).
    #[arg(long, default_value = "200", value_parser = crate::error::count)]
    pub steps: u64,
    /// Most steps a benchmark may take: more `--steps` are refused before it starts (exit 2).
    #[arg(long, value_name = "N", default_value_t = softstep::budget::MAX_STEPS, value_parser = crate::error::count)]
    pub max_steps: u64,
    /// Worker threads for the force evaluation, xpbd's coloured and Jacobi sweeps and
    /// projective dynamics' local step and solves (the calling thread and N − 1 helpers; every N
    /// gives the same bits).
    #[arg(long, default_value = "1")]
    pub threads: usize,
    /// Spring loop: the fastest this CPU supports (auto), or the one named. All give the same bits.
    #[arg(long, value_enum, default_value_t = KernelChoice::Auto)]
    pub kernel: KernelChoice,
    #[command(flatten)]
    pub knobs: crate::knobs::SolverKnobs,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// `--kernel`: which spring loop to time.
#[derive(Clone, Copy, Debug, clap::ValueEnum)]
pub enum KernelChoice {
    /// The fastest one this CPU supports (`Kernel::best`).
    Auto,
    /// One spring at a time.
    Scalar,
    /// Four springs in AVX registers (x86-64 with AVX).
    Avx,
}

/// The measurement.
#[derive(Serialize)]
pub struct Bench {
    pub scene: String,
    pub integrator: Method,
    pub particles: usize,
    pub springs: usize,
    pub steps: u64,
    pub threads: usize,
    /// The spring loop that ran: "avx", "scalar" or "simd128".
    pub kernel: Kernel,
    pub seconds: f64,
    pub force_evaluations: u64,
    pub spring_evals_per_second: f64,
    /// The position-based solvers' spring projections per second (springs × substeps ×
    /// sweeps × steps / seconds): their counterpart of `spring_evals_per_second`, the same
    /// memory traffic per spring. `null` for the other methods.
    pub projections_per_second: Option<f64>,
    /// Wall time per step, ms.
    pub ms_per_step: f64,
    /// Σ of final coordinates and Σ of their squares: compare with ref_rk4's checksum and sumsq.
    pub checksum: f64,
    pub sumsq: f64,
    /// The process's peak resident memory so far (scene, world and run), bytes: Linux's
    /// `VmHWM`; `null` where the system does not say.
    pub peak_rss_bytes: Option<u64>,
    /// `peak_rss_bytes` / `springs`.
    pub bytes_per_spring: Option<f64>,
    /// The peak resident memory while the benchmark ran (the world built and the scene
    /// dropped, the peak mark reset through `/proc/self/clear_refs`), bytes; `null` where the
    /// system cannot reset the mark.
    pub run_peak_rss_bytes: Option<u64>,
    /// `run_peak_rss_bytes` / `springs`.
    pub run_bytes_per_spring: Option<f64>,
    /// The process's resident memory once the world was built, before the run, bytes (Linux's
    /// `VmRSS`); `null` where the system does not say.
    pub built_rss_bytes: Option<u64>,
    /// What the world holds on the heap after the run, by structure (`World::heap_bytes`).
    pub heap: Vec<HeapPart>,
}

/// One structure of the world and its size.
#[derive(Serialize)]
pub struct HeapPart {
    pub structure: &'static str,
    pub bytes: usize,
    pub bytes_per_spring: f64,
}

fn springs_of(world: &softstep::World) -> usize {
    world.model().springs().len().max(1)
}

/// Resets the peak resident set size to the present one (Linux: "5" to `/proc/self/clear_refs`).
fn reset_peak_rss() -> bool {
    std::fs::write("/proc/self/clear_refs", "5").is_ok()
}

/// The process's peak resident set size, bytes (`VmHWM` of `/proc/self/status`), where known.
fn peak_rss_bytes() -> Option<u64> {
    status_bytes("VmHWM:")
}

/// A `kB` line of `/proc/self/status` in bytes, where known.
fn status_bytes(key: &str) -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with(key))?;
    let kb: u64 = line.trim_start_matches(key).trim().trim_end_matches("kB").trim().parse().ok()?;
    Some(kb * 1024)
}

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    softstep::budget::check(args.steps as f64, args.max_steps, "steps").map_err(|e| {
        CliError::Input(format!("--steps {}: the benchmark {e}: raise --max-steps", args.steps))
    })?;
    let kernel = match args.kernel {
        KernelChoice::Auto => Kernel::best(),
        KernelChoice::Scalar => Kernel::Scalar,
        KernelChoice::Avx => Kernel::Avx,
    };
    set_kernel(kernel).map_err(|e| CliError::Input(format!("--kernel {kernel}: {e}")))?;
    // A preset is built straight into its world: no scene's copy of its springs.
    let (mut world, name) = load::world(&args.scene)?;
    world.set_method(args.integrator);
    let mut control = softstep::ode::StepControl { max_steps: args.max_steps, ..*world.step_control() };
    args.knobs.apply(&mut control);
    world.set_step_control(control).map_err(crate::knobs::flag_error)?;
    world
        .set_threads(args.threads)
        .map_err(|e| CliError::Input(format!("--threads {}: {e}", args.threads)))?;
    let h = world.settings().max_step();
    let built_rss = status_bytes("VmRSS:");
    let setup_peak = peak_rss_bytes();
    let reset = reset_peak_rss();
    let started = std::time::Instant::now();
    let stopped = world.run_steps(args.steps, h, |_| std::ops::ControlFlow::Continue(())).err();
    let seconds = started.elapsed().as_secs_f64();
    let run_peak = if reset { peak_rss_bytes() } else { None };
    let whole_peak = match (setup_peak, peak_rss_bytes()) {
        (Some(a), Some(b)) => Some(a.max(b)),
        (a, b) => a.or(b),
    };
    let per_spring = |b: Option<u64>| b.map(|b| b as f64 / springs_of(&world) as f64);
    let evals = world.stats().force_evaluations;
    let springs = world.model().springs().len();
    let x = world.state().x();
    let b = Bench {
        scene: name,
        integrator: args.integrator,
        particles: world.model().len(),
        springs,
        steps: world.stats().steps,
        threads: args.threads,
        kernel: Kernel::active(),
        seconds,
        force_evaluations: evals,
        spring_evals_per_second: springs as f64 * evals as f64 / seconds,
        projections_per_second: args.integrator.substeps_inside().then(|| {
            let sweeps = control.substeps.max(1) as f64 * control.constraint_iterations.max(1) as f64;
            springs as f64 * sweeps * world.stats().steps as f64 / seconds
        }),
        ms_per_step: 1e3 * seconds / world.stats().steps.max(1) as f64,
        checksum: x.iter().map(|p| p.x + p.y + p.z).sum(),
        sumsq: x.iter().map(|p| p.length_squared()).sum(),
        peak_rss_bytes: whole_peak,
        bytes_per_spring: per_spring(whole_peak),
        run_peak_rss_bytes: run_peak,
        run_bytes_per_spring: per_spring(run_peak),
        built_rss_bytes: built_rss,
        heap: world
            .heap_bytes()
            .into_iter()
            .map(|(structure, bytes)| HeapPart {
                structure,
                bytes,
                bytes_per_spring: bytes as f64 / springs_of(&world) as f64,
            })
            .collect(),
    };
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&b).expect("bench serialises"))?;
    } else {
        crate::outln!(
            "{} {} : {} particles, {} springs, {} steps in {:.4} s ({:.3} ms/step): {:.3e} spring evaluations/s{}, {} kernel (checksum {:.9}, sumsq {:.9})",
            crate::output::printable(&b.scene), b.integrator, b.particles, b.springs, b.steps, b.seconds, b.ms_per_step, b.spring_evals_per_second,
            b.projections_per_second.map(|p| format!(", {p:.3e} spring projections/s")).unwrap_or_default(),
            b.kernel, b.checksum, b.sumsq
        )?;
    }
    if let Some(e) = stopped {
        use std::io::Write;
        let _ = writeln!(std::io::stderr(), "softstep: warning: the benchmark run stopped early ({e})");
    }
    Ok(ExitCode::SUCCESS)
}
