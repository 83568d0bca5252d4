//! `softstep run`: simulate a scene, report, optionally write the trajectory and final state.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use softstep::report::HullReport;
use softstep::{budget, Method, Scene, World};

use crate::error::{positive_seconds, short, CliError, CliResult};
use crate::output::{self, OutputFile};
use crate::runner::{simulate_with_edits, Outcome};
use crate::{hull, load};

/// Arguments of `softstep run`.
#[derive(clap::Args)]
#[command(allow_negative_numbers = true, after_long_help = crate::methods_help())]
pub struct Args {
    /// Scene file or preset name.
    pub scene: String,
    /// Integrator (default: the scene's), e.g. euler, midpoint, rk4.
    #[arg(long)]
    pub integrator: Option<Method>,
    /// Step size in seconds (default: the scene's max_step).
    #[arg(long, value_parser = positive_seconds)]
    pub dt: Option<f64>,
    /// Simulated seconds.
    #[arg(long, default_value = "10", value_parser = positive_seconds)]
    pub duration: f64,
    /// Write a CSV trajectory: time, every particle's position and velocity, the energy terms.
    #[arg(long, value_name = "FILE.csv")]
    pub out: Option<PathBuf>,
    /// Sample the CSV every S simulated seconds (default: every step).
    #[arg(long, value_name = "S", value_parser = positive_seconds)]
    pub every: Option<f64>,
    /// Write the final state as a scene file.
    #[arg(long, value_name = "FILE.json")]
    pub save_final: Option<PathBuf>,
    /// Edit the world at simulated time T (s from the start), as the page's controls do:
    /// `t=T,KEY=VALUE…` with keys gravity=X,Y,Z, drag, restitution, friction, box=X,Y,Z|none,
    /// stiffness, damping (all springs), mass=I:M, pin=I, unpin=I. Repeatable. The energy an
    /// edit changes is booked as edit work, not as the integrator's injection.
    #[arg(long, value_name = "t=T,KEY=VALUE…", value_parser = crate::edits::parse)]
    pub edit: Vec<crate::edits::Scheduled>,
    /// Print one JSON report on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
    /// Relative tolerance of adaptive methods (the implicit methods' linear solve has its own).
    #[arg(long, value_parser = crate::error::positive)]
    pub rtol: Option<f64>,
    /// Absolute tolerance of adaptive methods, m and m/s.
    #[arg(long, value_parser = crate::error::positive)]
    pub atol: Option<f64>,
    /// Most steps the run may take: a run that needs more (duration / dt) is refused before it
    /// starts (exit 2).
    #[arg(long, value_name = "N", default_value_t = softstep::budget::MAX_STEPS, value_parser = crate::error::count)]
    pub max_steps: u64,
    /// Largest CSV trajectory, bytes (suffixes k, M, G, T: powers of 1000), estimated before the
    /// run at 25 bytes a number: a larger one is refused before it starts (exit 2).
    #[arg(long, value_name = "BYTES", default_value = "1G", value_parser = crate::error::bytes)]
    pub max_output: u64,
    /// β of the PI step-size controller of the embedded pairs (bogacki-shampine, dormand-prince,
    /// dop853), unit-less, 0 to 0.2 (0: the elementary controller). Default: each method's own
    /// (Hairer's: 0.04 for dormand-prince and bogacki-shampine, 0 for dop853).
    #[arg(long, value_name = "BETA")]
    pub pi_beta: Option<f64>,
    #[command(flatten)]
    pub knobs: crate::knobs::SolverKnobs,
    /// The projection stiffness k of pbd, 0 to 1 (dimensionless: the fraction of each spring's
    /// length error one projection removes, the same for every spring). Default 1.
    #[arg(long, value_name = "K")]
    pub pbd_stiffness: Option<f64>,
    /// Whether soft-step ends each substep with Box2D's relax pass (true or false). Default true.
    #[arg(long, value_name = "BOOL")]
    pub soft_step_relax: Option<bool>,
    /// The position-based solvers' walls: a point hitting one slower than this (m/s) stops
    /// instead of bouncing. Default 1.
    #[arg(long, value_name = "M/S")]
    pub restitution_threshold: Option<f64>,
    /// The position-based solvers' walls: the fastest a point already past one is moved back
    /// out, m/s. Default 3.
    #[arg(long, value_name = "M/S")]
    pub contact_push_speed: Option<f64>,
}

/// The `--json` report: the engine's one run report.
pub use softstep::report::RunReport as Report;

/// Runs the command.
pub fn main(args: Args) -> CliResult {
    let loaded = load::scene(&args.scene)?;
    let mut world = loaded.scene.world(&loaded.origin)?;
    if let Some(m) = args.integrator {
        world.set_method(m);
    }
    // The flags become the world's own step control: one home for the step and tolerances.
    let mut control = *world.step_control();
    control.max_step = args.dt.unwrap_or(control.max_step);
    control.rtol = args.rtol.unwrap_or(control.rtol);
    control.atol = args.atol.unwrap_or(control.atol);
    control.max_steps = args.max_steps;
    control.pi_beta = args.pi_beta.or(control.pi_beta);
    args.knobs.apply(&mut control);
    control.pbd_stiffness = args.pbd_stiffness.unwrap_or(control.pbd_stiffness);
    control.soft_step_relax = args.soft_step_relax.unwrap_or(control.soft_step_relax);
    control.restitution_threshold = args.restitution_threshold.unwrap_or(control.restitution_threshold);
    control.contact_push_speed = args.contact_push_speed.unwrap_or(control.contact_push_speed);
    world.set_step_control(control).map_err(crate::knobs::flag_error)?;
    let dt = control.max_step;
    check_budgets(&args, &world, dt)?;
    let initial_hull = hull::volume(world.state().x());
    let mut schedule = args.edit.clone();
    schedule.sort_by(|a, b| a.t.total_cmp(&b.t));
    check_schedule(&loaded, &schedule, args.duration)?;

    // Every output is opened before the first step: a bad second path fails now, not after the
    // run has written the first.
    let outputs: Vec<(&str, &Path)> = [("--out", &args.out), ("--save-final", &args.save_final)]
        .into_iter()
        .filter_map(|(flag, p)| Some((flag, p.as_deref()?)))
        .collect();
    output::check_distinct(&outputs)?;
    let mut csv = args.out.as_deref().map(OutputFile::create).transpose()?;
    let final_file = args.save_final.as_deref().map(OutputFile::create).transpose()?;
    let to_stdout = csv.iter().chain(&final_file).any(OutputFile::is_stdout);
    if to_stdout && args.json {
        return Err(CliError::Input(
            "--json and an output of `-` would both write standard output: give the output a file".into(),
        ));
    }
    let mut trajectory = csv.as_mut().map(|f| Trajectory::new(f, &world, args.every));
    let progress = Progress::new(world.state().t, args.duration);
    let outcome = simulate_with_edits(&mut world, dt, args.duration, &schedule, |w| {
        progress.tick(w.state().t);
        // A trajectory that cannot be written (a full disk) ends the run at once.
        let written = trajectory.as_mut().is_none_or(|t| t.sample(w));
        if written {
            ControlFlow::Continue(())
        } else {
            ControlFlow::Break(())
        }
    });
    progress.finish();
    if let Some(t) = trajectory {
        t.finish()?;
    }
    if let Some(f) = csv {
        f.commit()?;
    }
    if let Some(mut f) = final_file {
        let scene = Scene::from_world(&loaded.scene.name, loaded.scene.description.clone(), &world);
        f.write_all(scene.to_json().as_bytes())?;
        f.commit()?;
    }

    let report = report(&loaded.scene.name, &world, dt, args.duration, initial_hull, &outcome);
    if args.json {
        crate::outln!("{}", serde_json::to_string_pretty(&report).expect("report serialises"))?;
    } else if to_stdout {
        // Standard output holds the data: the summary goes beside it, to standard error.
        use std::io::Write;
        let _ = write!(std::io::stderr(), "{}", summary(&report));
    } else {
        output::stdout_text(&summary(&report))?;
    }
    Ok(if report.exploded || report.failed { ExitCode::from(3) } else { ExitCode::SUCCESS })
}

/// Every scheduled edit applied, in order, to a fresh copy of the scene's world, so a bad value is
/// refused before the run starts (exit 2 naming the edit and the field).
fn check_schedule(
    loaded: &load::Loaded,
    schedule: &[crate::edits::Scheduled],
    duration: f64,
) -> Result<(), CliError> {
    let mut trial = loaded.scene.world(&loaded.origin)?;
    for s in schedule {
        if s.t > duration {
            return Err(CliError::Input(format!(
                "--edit t={}: after the run's end (--duration {duration})",
                s.t
            )));
        }
        for e in &s.edits {
            e.apply(&mut trial).map_err(|err| CliError::Input(format!("--edit t={}: {err}", s.t)))?;
        }
    }
    Ok(())
}

/// The run's budgets, checked before anything is written: its steps (`--max-steps`) and its
/// trajectory's size (`--max-output`).
fn check_budgets(args: &Args, world: &World, dt: f64) -> Result<(), CliError> {
    let steps = budget::steps_needed(args.duration, dt);
    budget::check(steps, args.max_steps, "steps").map_err(|e| {
        CliError::Input(format!(
            "--duration {} at dt = {} s: the run {e}: raise --max-steps, or shorten the run or lengthen the step",
            short(args.duration),
            short(dt)
        ))
    })?;
    if let Some(out) = &args.out {
        let rows = 1.0 + args.every.map_or(steps, |every| steps.min((args.duration / every).ceil() + 1.0));
        let columns = 7.0 + 6.0 * world.model().len() as f64;
        budget::check(rows * columns * 25.0, args.max_output, "bytes").map_err(|e| {
            CliError::Input(format!(
                "--out {}: the trajectory ({} rows of {columns} numbers) {e}: raise --max-output, or sample less often with --every",
                out.display(),
                short(rows)
            ))
        })?;
    }
    Ok(())
}

/// The report of a finished run.
pub fn report(
    name: &str,
    world: &World,
    dt: f64,
    duration: f64,
    initial_hull: f64,
    outcome: &Outcome,
) -> Report {
    let hull = HullReport { initial: initial_hull, r#final: hull::volume(world.state().x()) };
    Report::new(name, world, dt, duration, outcome.stop.as_ref(), hull, outcome.wall_seconds)
}

/// The human-readable summary of a report.
fn summary(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let scene = output::printable(&r.scene);
    let _ = writeln!(
        s,
        "{} with {} at dt = {} s for {} s: {} steps, {} force evaluations",
        scene, r.integrator, r.dt, r.duration, r.steps, r.force_evaluations
    );
    let _ = writeln!(
        s,
        "integrator steps: {} accepted, {} rejected, step range {:.3e} .. {:.3e} s; {} solver iterations",
        r.accepted_steps, r.rejected_steps, r.smallest_step_taken, r.largest_step_taken, r.solver_iterations
    );
    if r.jacobians > 0 {
        let _ = writeln!(s, "{} Jacobians, {} LU factorisations", r.jacobians, r.factorizations);
    } else if r.factorizations > 0 {
        let _ = writeln!(s, "{} factorisations", r.factorizations);
    }
    let why = r.reason.as_deref().unwrap_or("");
    let _ = match (r.exploded_at, r.failed_at) {
        (Some(t), _) => writeln!(s, "EXPLODED at t = {t:.4} s: {why}"),
        (_, Some(t)) => writeln!(s, "STOPPED at t = {t:.4} s: {why}"),
        _ => writeln!(s, "stable: no explosion"),
    };
    if let Some(st) = &r.stiffness {
        let _ = writeln!(s, "{}", st.advice());
    }
    let _ = writeln!(
        s,
        "energy: initial {:.6e} J, final {:.6e} J, max {:.6e} J, dissipated {:.6e} J, external work {:.6e} J",
        r.energy.initial, r.energy.r#final, r.energy.max, r.energy.dissipated, r.energy.external_work
    );
    let _ = writeln!(
        s,
        "largest stretch {:.4}; hull volume {:.6} -> {:.6} m³; {:.3} s wall; state {}",
        r.largest_stretch_seen, r.hull_volume.initial, r.hull_volume.r#final, r.wall_seconds, r.state_hash
    );
    s
}

/// The CSV trajectory writer.
struct Trajectory<'a> {
    file: &'a mut OutputFile,
    every: Option<f64>,
    next: f64,
    error: Option<CliError>,
}

impl<'a> Trajectory<'a> {
    fn new(file: &'a mut OutputFile, world: &World, every: Option<f64>) -> Self {
        let mut header = String::from("time");
        for i in 0..world.model().len() {
            for c in ["x", "y", "z", "vx", "vy", "vz"] {
                header.push_str(&format!(",{c}{i}"));
            }
        }
        header.push_str(",kinetic,gravity,spring,total,dissipated,external_work\n");
        let mut t = Trajectory { file, every, next: world.state().t, error: None };
        t.write(header.as_bytes());
        t.sample(world);
        t
    }

    fn write(&mut self, bytes: &[u8]) {
        if self.error.is_none() {
            self.error = self.file.write_all(bytes).err();
        }
    }

    /// Writes a row when one is due; false once a write has failed.
    fn sample(&mut self, world: &World) -> bool {
        let t = world.state().t;
        if let Some(every) = self.every {
            if t + 1e-9 * every < self.next {
                return self.error.is_none();
            }
            self.next += every * ((t - self.next) / every).floor().max(0.0) + every;
        }
        let mut line = format!("{t}");
        for (x, v) in world.state().x().iter().zip(world.state().v()) {
            line.push_str(&format!(",{},{},{},{},{},{}", x.x, x.y, x.z, v.x, v.y, v.z));
        }
        let e = world.energy();
        let a = world.audit();
        line.push_str(&format!(
            ",{},{},{},{},{},{}\n",
            e.kinetic,
            e.gravity,
            e.spring,
            e.total(),
            a.dissipated(),
            a.external_work
        ));
        self.write(line.as_bytes());
        self.error.is_none()
    }

    fn finish(self) -> Result<(), CliError> {
        self.error.map_or(Ok(()), Err)
    }
}

/// A progress bar on a terminal, shown once a run has taken a second.
struct Progress {
    bar: ProgressBar,
    started: Instant,
    /// Simulated time at the start (a scene saved mid-run starts late), s.
    start: f64,
    duration: f64,
    terminal: bool,
}

impl Progress {
    fn new(start: f64, duration: f64) -> Self {
        let bar = ProgressBar::hidden();
        Progress {
            bar,
            started: Instant::now(),
            start,
            duration,
            terminal: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        }
    }

    fn tick(&self, t: f64) {
        if self.bar.is_hidden() {
            if !self.terminal || self.started.elapsed() < Duration::from_secs(1) {
                return;
            }
            self.bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
            self.bar.set_length(1000);
            self.bar.set_style(
                ProgressStyle::with_template("{bar:40} {percent:>3}% simulated {msg} [{elapsed} < {eta}]")
                    .expect("valid template"),
            );
        }
        self.bar.set_position((1000.0 * (t - self.start) / self.duration) as u64);
        self.bar.set_message(format!("{:.2} s", t - self.start));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
