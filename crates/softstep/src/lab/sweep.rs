//! Parameter sweeps: a grid over scenes, scene overrides, integrators and steps, each cell a run
//! (and in `diagnose` mode also the column's diagnosis), each cell one row of a table. The one
//! cell runner of `softstep sweep` and of Python's `softstep.sweep`: whatever distributes the
//! cells (rayon threads here, processes or Dask on the Python side) calls [`Sweep::row`].
//!
//! ```json
//! {
//!   "format": "softstep-sweep/1",
//!   "scenes": ["box-good", "gona-blow"],
//!   "integrators": ["euler", "midpoint", "rk4"],
//!   "steps": [0.01, 0.005],
//!   "duration": 1,
//!   "mode": "run",
//!   "overrides": {"springs.stiffness": {"logspace": [1, 1000, 7]}, "environment.drag": [0, 0.1]}
//! }
//! ```
//!
//! `scenes` are preset names, scene files (relative to the spec's folder) or inline scene
//! objects; `steps` default to each scene's `simulation.max_step`; `mode` is `run` (default) or
//! `diagnose`. An override is a scene field path (`environment.drag`, `environment.gravity[1]`,
//! `particles[3].mass`); a path through a list without an index sets the field of every element
//! (`springs.stiffness`: every spring). Its values are a list of numbers, `{"linspace": [a, b, n]}`
//! or `{"logspace": [a, b, n]}` (n points from a to b, evenly in value or in log). Every
//! overridden scene goes through the engine's own validation, its errors naming the override.
//!
//! The grid's order (its cell indices): scenes, then the overrides (in the order of their paths,
//! sorted), then integrators, then steps, the last varying fastest.

use std::collections::BTreeMap;
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};
use serde_json::Value;

use crate::integrate::Method;
use crate::lab::diagnose::diagnose;
use crate::ode::StepControl;
use crate::presets;
use crate::scene::{Scene, SceneError};
use crate::world::Stop;

/// The format tag every sweep spec carries.
pub const FORMAT: &str = "softstep-sweep/1";
/// Most cells one sweep may have (a bound on an accidental grid, not on the machine).
pub const MAX_CELLS: usize = 10_000_000;
/// Most points one `linspace` or `logspace` may ask for.
pub const MAX_POINTS: usize = 1_000_000;

/// What each cell does.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Mode {
    /// One run of `duration` at the cell's step.
    #[default]
    Run,
    /// The run, then the column's diagnosis (`softstep diagnose`) at the cell's step.
    Diagnose,
}

/// A sweep spec as written in a file.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    format: String,
    scenes: Vec<Value>,
    integrators: Vec<Method>,
    #[serde(default)]
    steps: Vec<f64>,
    duration: f64,
    #[serde(default)]
    mode: Mode,
    #[serde(default)]
    overrides: BTreeMap<String, Value>,
}

/// One override axis: a scene field path and its values.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Axis {
    /// The field path, e.g. `springs.stiffness`.
    pub path: String,
    /// Its values, in order.
    pub values: Vec<f64>,
}

/// A checked sweep: its scenes loaded, its axes expanded, every override value seen to give a
/// valid scene.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// Where the spec came from (a file, or `the sweep spec`).
    pub origin: String,
    /// The scenes, loaded and validated.
    pub scenes: Vec<Scene>,
    /// The override axes, by path.
    pub axes: Vec<Axis>,
    /// The integrators.
    pub integrators: Vec<Method>,
    /// The steps, s (empty: each scene's own `max_step`).
    pub steps: Vec<f64>,
    /// Simulated seconds per run.
    pub duration: f64,
    /// What each cell does.
    pub mode: Mode,
    /// Each scene as a JSON value, the overrides' starting point.
    values: Vec<Value>,
}

/// One cell of the grid: which scene, which override values, method and step.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The cell's index in the grid.
    pub index: usize,
    /// Index into [`Sweep::scenes`].
    pub scene: usize,
    /// One value per axis, in the axes' order.
    pub overrides: Vec<f64>,
    /// The method.
    pub integrator: Method,
    /// The step, s.
    pub dt: f64,
}

/// One row of the results table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Row {
    /// The cell's index in the grid.
    pub index: usize,
    /// The scene's name.
    pub scene: String,
    /// The method.
    pub integrator: Method,
    /// The step, s.
    pub dt: f64,
    /// Simulated seconds asked for.
    pub duration: f64,
    /// The override values, one per axis (the table's columns are named by the paths).
    pub overrides: Vec<f64>,
    /// `run`: `stable`, `exploded` or `failed` (the integrator could not go on); `diagnose`:
    /// the diagnosis's verdict (`stable`, `numerical-instability`, `not-fixed-by-smaller-steps`,
    /// `integrator-failed`).
    pub verdict: String,
    /// When the run exploded, s.
    pub exploded_at: Option<f64>,
    /// When the run's integrator failed, s.
    pub failed_at: Option<f64>,
    /// The diagnosis's largest stable step, s (`diagnose` mode, numerical instability only).
    pub largest_stable_step: Option<f64>,
    /// The run's energy error: |E − E₀ + dissipated − external work − edit work| at its end over
    /// the detector's energy scale (dimensionless; not finite after an explosion: `None`).
    pub energy_error: Option<f64>,
    /// Steps the run took.
    pub steps: u64,
    /// Force evaluations of the run (the diagnosis's trials not included).
    pub force_evaluations: u64,
    /// Wall-clock seconds of the cell (run and diagnosis), s.
    pub wall_seconds: f64,
}

fn spec_error(origin: &str, path: impl Into<String>, problem: impl Into<String>) -> SceneError {
    SceneError { origin: origin.to_string(), path: path.into(), problem: problem.into() }
}

impl Sweep {
    /// Reads and checks a sweep spec file; scene files in it are relative to its folder.
    pub fn load(path: &Path) -> Result<Sweep, SceneError> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| spec_error(&origin, "", format!("cannot read: {e}")))?;
        let folder = path.parent().map(Path::to_path_buf).unwrap_or_default();
        Sweep::from_json(&text, &origin, &folder)
    }

    /// Parses and checks sweep spec JSON; `origin` names it in errors, scene files are relative
    /// to `folder`.
    pub fn from_json(text: &str, origin: &str, folder: &Path) -> Result<Sweep, SceneError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let spec: SpecFile = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            let path = if path == "." || path == "?" { String::new() } else { path };
            spec_error(origin, path, e.into_inner().to_string())
        })?;
        de.end().map_err(|e| spec_error(origin, "", format!("trailing characters after the spec: {e}")))?;
        Sweep::check(spec, origin, folder)
    }

    fn check(spec: SpecFile, origin: &str, folder: &Path) -> Result<Sweep, SceneError> {
        if spec.format != FORMAT {
            return Err(spec_error(
                origin,
                "format",
                format!("expected \"{FORMAT}\", got \"{}\"", spec.format),
            ));
        }
        if spec.scenes.is_empty() {
            return Err(spec_error(origin, "scenes", "name at least one scene"));
        }
        if spec.integrators.is_empty() {
            return Err(spec_error(origin, "integrators", "name at least one integrator"));
        }
        for (i, &h) in spec.steps.iter().enumerate() {
            crate::ode::check_positive_seconds(h)
                .map_err(|p| spec_error(origin, format!("steps[{i}]"), p))?;
        }
        if !(spec.duration.is_finite() && spec.duration > 0.0) {
            return Err(spec_error(
                origin,
                "duration",
                format!("must be a finite positive number of seconds, got {}", spec.duration),
            ));
        }
        let scenes = spec
            .scenes
            .iter()
            .enumerate()
            .map(|(i, s)| load_scene(s, origin, &format!("scenes[{i}]"), folder))
            .collect::<Result<Vec<_>, _>>()?;
        let axes = spec
            .overrides
            .iter()
            .map(|(path, v)| {
                Ok(Axis { path: path.clone(), values: values(v, origin, &format!("overrides.{path}"))? })
            })
            .collect::<Result<Vec<_>, SceneError>>()?;
        let sweep = Sweep {
            origin: origin.to_string(),
            values: scenes.iter().map(|s| serde_json::to_value(s).expect("a scene serialises")).collect(),
            scenes,
            axes,
            integrators: spec.integrators,
            steps: spec.steps,
            duration: spec.duration,
            mode: spec.mode,
        };
        let cells = sweep.grid_sizes().iter().try_fold(1usize, |n, &k| n.checked_mul(k));
        if cells.is_none_or(|n| n > MAX_CELLS) {
            return Err(spec_error(origin, "", format!("the grid has more than {MAX_CELLS} cells")));
        }
        // Each value on its own must give a valid scene (a combination is checked when its cell
        // runs, with the same message). One axis writes the same places for every value, so one
        // copy of the scene's JSON per axis (per thread) serves all its values.
        for (s, scene) in sweep.scenes.iter().enumerate() {
            for (a, axis) in sweep.axes.iter().enumerate() {
                sweep.check_axis(s, a).map_err(|(v, e)| SceneError {
                    path: format!(
                        "overrides.{} = {v} on scenes[{s}] ({}): {}",
                        axis.path, scene.name, e.path
                    ),
                    ..e
                })?;
            }
        }
        Ok(sweep)
    }

    /// Checks every value of axis `a` on scene `s`; the first bad value in the axis' order and its
    /// error. The values are checked on the thread pool where there is one (the up-front check is
    /// the serial part of a distributed sweep: 10,000 values cost about 0.1 s on one core), the
    /// same first error whatever the thread count.
    fn check_axis(&self, s: usize, a: usize) -> Result<(), (f64, SceneError)> {
        let values = &self.axes[a].values;
        let check = |json: &mut Value, v: f64| self.check_override(json, s, (a, v)).map_err(|e| (v, e));
        #[cfg(feature = "parallel")]
        if values.len() >= 256 {
            use rayon::prelude::*;
            return values
                .par_iter()
                .enumerate()
                .map_init(|| self.values[s].clone(), |json, (k, &v)| check(json, v).map_err(|e| (k, e)))
                .filter_map(Result::err)
                .min_by_key(|(k, _)| *k)
                .map_or(Ok(()), |(_, e)| Err(e));
        }
        let mut json = self.values[s].clone();
        values.iter().try_for_each(|&v| check(&mut json, v))
    }

    /// The number of choices along each dimension: scenes, each axis, integrators, steps.
    fn grid_sizes(&self) -> Vec<usize> {
        let mut sizes = vec![self.scenes.len()];
        sizes.extend(self.axes.iter().map(|a| a.values.len()));
        sizes.push(self.integrators.len());
        sizes.push(self.steps.len().max(1));
        sizes
    }

    /// Cells in the grid.
    pub fn len(&self) -> usize {
        self.grid_sizes().iter().product()
    }

    /// True for a grid without cells (never, once checked).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell at `index` (< [`Sweep::len`]).
    pub fn cell(&self, index: usize) -> Cell {
        assert!(index < self.len(), "cell {index} of a grid of {}", self.len());
        let sizes = self.grid_sizes();
        let mut digits = vec![0; sizes.len()];
        let mut rest = index;
        for (d, &n) in digits.iter_mut().zip(&sizes).rev() {
            *d = rest % n;
            rest /= n;
        }
        let scene = digits[0];
        let overrides = self.axes.iter().zip(&digits[1..]).map(|(a, &k)| a.values[k]).collect();
        let integrator = self.integrators[digits[sizes.len() - 2]];
        let dt = match self.steps.get(digits[sizes.len() - 1]) {
            Some(&h) => h,
            None => self.scenes[scene].simulation.max_step,
        };
        Cell { index, scene, overrides, integrator, dt }
    }

    /// Scene `index` with the override values `set` (axis index, value) applied, validated by
    /// the engine (the file format's parser, then the scene's checks).
    fn overridden(&self, index: usize, set: &[(usize, f64)]) -> Result<Scene, SceneError> {
        let scene = self.unchecked_override(index, set)?;
        if !set.is_empty() {
            scene.validate("").map_err(|e| SceneError { origin: self.override_origin(index, set), ..e })?;
        }
        Ok(scene)
    }

    /// Checks scene `index` with one override applied, written into `value` (its JSON, which
    /// holds the axis' previous value or none).
    fn check_override(
        &self,
        value: &mut Value,
        index: usize,
        (a, v): (usize, f64),
    ) -> Result<(), SceneError> {
        let path = &self.axes[a].path;
        let n = serde_json::Number::from_f64(v).expect("override values are finite");
        assign(value, path, &Value::Number(n))
            .map_err(|p| spec_error(&self.origin, format!("overrides.{path}"), p))?;
        match Scene::deserialize(&*value) {
            Ok(scene) => scene.validate(""),
            // Read again, from the scene itself, for the message with its path.
            Err(_) => self.unchecked_override(index, &[(a, v)]).map(drop),
        }
        .map_err(|e| SceneError { origin: self.override_origin(index, &[(a, v)]), ..e })
    }

    /// The scene `index` with the values `set` (axis, value) applied, its fields read but the
    /// scene not yet checked (what building its world checks). The error names the overrides.
    fn unchecked_override(&self, index: usize, set: &[(usize, f64)]) -> Result<Scene, SceneError> {
        if set.is_empty() {
            return Ok(self.scenes[index].clone());
        }
        let mut value = self.values[index].clone();
        for &(a, v) in set {
            let path = &self.axes[a].path;
            let n = serde_json::Number::from_f64(v).expect("override values are finite");
            assign(&mut value, path, &Value::Number(n))
                .map_err(|p| spec_error(&self.origin, format!("overrides.{path}"), p))?;
        }
        // Read without tracking the path (the cost of a cell in a large sweep); a failure is
        // read again with it, for the message.
        if let Ok(scene) = Scene::deserialize(&value) {
            return Ok(scene);
        }
        let e = serde_path_to_error::deserialize::<_, Scene>(value).expect_err("it failed untracked");
        let path = e.path().to_string();
        Err(spec_error(
            &self.override_origin(index, set),
            if path == "." { String::new() } else { path },
            e.into_inner().to_string(),
        ))
    }

    /// "ORIGIN (SCENE with PATH = V, …)": where an overridden scene's problem is reported.
    fn override_origin(&self, index: usize, set: &[(usize, f64)]) -> String {
        let label: Vec<String> = set.iter().map(|&(a, v)| format!("{} = {v}", self.axes[a].path)).collect();
        format!("{} ({} with {})", self.origin, self.scenes[index].name, label.join(", "))
    }

    /// The scene of `cell`: its scene with its override values applied and validated.
    pub fn cell_scene(&self, cell: &Cell) -> Result<Scene, SceneError> {
        self.overridden(cell.scene, &Self::settings_of(cell))
    }

    fn settings_of(cell: &Cell) -> Vec<(usize, f64)> {
        cell.overrides.iter().copied().enumerate().collect()
    }

    /// Runs one cell: its scene with its overrides, a run of [`Sweep::duration`] at its step with
    /// its method, and in `diagnose` mode the diagnosis too. A combination of overrides that
    /// makes an invalid scene is an error naming them.
    pub fn row(&self, cell: &Cell) -> Result<Row, SceneError> {
        let started = Instant::now();
        // Building the world checks the scene: once per cell.
        let set = Self::settings_of(cell);
        let scene = self.unchecked_override(cell.scene, &set)?;
        let origin = format!("{} ({})", self.origin, scene.name);
        let mut world = scene.world(&origin).map_err(|e| {
            if set.is_empty() {
                e
            } else {
                SceneError { origin: self.override_origin(cell.scene, &set), ..e }
            }
        })?;
        world.set_method(cell.integrator);
        world
            .set_step_control(StepControl { max_step: cell.dt, ..*world.step_control() })
            .map_err(|e| spec_error(&origin, format!("steps ({}): {}", cell.dt, e.field), e.problem))?;
        let stop = world.run(self.duration, cell.dt, |_| ControlFlow::Continue(())).err();
        let explosion = stop.as_ref().and_then(Stop::explosion);
        let failed_at = stop.as_ref().filter(|s| s.explosion().is_none()).map(Stop::time);
        let audit = world.audit();
        let error = (world.energy().total() - audit.initial.total() + audit.dissipated()
            - audit.external_work
            - audit.edit_work)
            .abs()
            / audit.effective_scale();
        let stats = *world.stats();
        let (verdict, largest_stable_step) = match self.mode {
            Mode::Run => {
                let v = if explosion.is_some() {
                    "exploded"
                } else if failed_at.is_some() {
                    "failed"
                } else {
                    "stable"
                };
                (v.to_string(), None)
            }
            Mode::Diagnose => {
                let d = diagnose(&scene, &origin, cell.integrator, cell.dt, self.duration)?;
                let v = serde_json::to_value(d.verdict).expect("a verdict serialises");
                (v.as_str().expect("a verdict is a name").to_string(), d.largest_stable_step)
            }
        };
        Ok(Row {
            index: cell.index,
            scene: scene.name.clone(),
            integrator: cell.integrator,
            dt: cell.dt,
            duration: self.duration,
            overrides: cell.overrides.clone(),
            verdict,
            exploded_at: explosion.map(|e| e.time),
            failed_at,
            largest_stable_step,
            energy_error: (explosion.is_none() && error.is_finite()).then_some(error),
            steps: stats.steps,
            force_evaluations: stats.force_evaluations,
            wall_seconds: started.elapsed().as_secs_f64(),
        })
    }

    /// The rows of the cells `indices`, in that order, on `threads` worker threads (rayon; 1 or
    /// 0: the calling thread; feature `parallel` for more). The first invalid cell's error ends it.
    pub fn rows(&self, indices: &[usize], threads: usize) -> Result<Vec<Row>, SceneError> {
        let one = |&i: &usize| self.row(&self.cell(i));
        #[cfg(feature = "parallel")]
        if threads > 1 {
            use rayon::prelude::*;
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .map_err(|e| spec_error(&self.origin, "", format!("cannot start {threads} threads: {e}")))?;
            return pool.install(|| indices.par_iter().map(one).collect());
        }
        #[cfg(not(feature = "parallel"))]
        let _ = threads;
        indices.iter().map(one).collect()
    }

    /// The spec with every scene inline (no file paths left): what to ship to another machine.
    pub fn to_json(&self) -> String {
        let mut overrides = serde_json::Map::new();
        for a in &self.axes {
            overrides.insert(a.path.clone(), serde_json::to_value(&a.values).expect("numbers serialise"));
        }
        serde_json::json!({
            "format": FORMAT,
            "scenes": self.scenes,
            "integrators": self.integrators,
            "steps": self.steps,
            "duration": self.duration,
            "mode": self.mode,
            "overrides": overrides,
        })
        .to_string()
    }

    /// The table's column names, in order: the parameters (the overrides by path), then the
    /// results.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["index", "scene", "integrator", "dt", "duration"].map(String::from).into();
        c.extend(self.axes.iter().map(|a| a.path.clone()));
        c.extend(
            [
                "mode",
                "verdict",
                "exploded_at",
                "failed_at",
                "largest_stable_step",
                "energy_error",
                "steps",
                "force_evaluations",
                "wall_seconds",
            ]
            .map(String::from),
        );
        c
    }

    /// One row as CSV fields in [`Sweep::columns`]' order (absent values empty).
    pub fn csv_fields(&self, r: &Row) -> Vec<String> {
        let opt = |x: Option<f64>| x.map_or(String::new(), |v| v.to_string());
        let mut f = vec![
            r.index.to_string(),
            r.scene.clone(),
            r.integrator.to_string(),
            r.dt.to_string(),
            r.duration.to_string(),
        ];
        f.extend(r.overrides.iter().map(f64::to_string));
        let mode = serde_json::to_value(self.mode).expect("a mode serialises");
        f.push(mode.as_str().expect("a mode is a name").to_string());
        f.push(r.verdict.clone());
        f.extend([r.exploded_at, r.failed_at, r.largest_stable_step, r.energy_error].map(opt));
        f.extend([r.steps.to_string(), r.force_evaluations.to_string(), r.wall_seconds.to_string()]);
        f
    }
}

/// A scene entry of a spec: a preset name, a file (relative to `folder`), or an inline scene.
fn load_scene(v: &Value, origin: &str, path: &str, folder: &Path) -> Result<Scene, SceneError> {
    match v {
        Value::String(name) => {
            let file: PathBuf = folder.join(name);
            if file.is_file() {
                return Scene::load(&file);
            }
            presets::preset(name)
                .ok_or_else(|| spec_error(origin, path, presets::unknown_preset_message(name)))
        }
        Value::Object(_) => Scene::from_json(&v.to_string(), &format!("{origin}: {path}")),
        _ => Err(spec_error(origin, path, "expected a preset name, a scene file or a scene object")),
    }
}

/// The values of one override: a list of numbers, `{"linspace": [a, b, n]}` or
/// `{"logspace": [a, b, n]}`.
fn values(v: &Value, origin: &str, path: &str) -> Result<Vec<f64>, SceneError> {
    let number = |x: &Value, at: String| -> Result<f64, SceneError> {
        x.as_f64()
            .filter(|x| x.is_finite())
            .ok_or_else(|| spec_error(origin, at, format!("expected a finite number, got {x}")))
    };
    let out: Vec<f64> = match v {
        Value::Array(items) => items
            .iter()
            .enumerate()
            .map(|(i, x)| number(x, format!("{path}[{i}]")))
            .collect::<Result<_, _>>()?,
        Value::Object(m) if m.len() == 1 && (m.contains_key("linspace") || m.contains_key("logspace")) => {
            let (kind, args) = m.iter().next().expect("one entry");
            let at = format!("{path}.{kind}");
            let bad = || spec_error(origin, at.clone(), "expected [from, to, count]");
            let args = args.as_array().filter(|a| a.len() == 3).ok_or_else(bad)?;
            let a = number(&args[0], format!("{at}[0]"))?;
            let b = number(&args[1], format!("{at}[1]"))?;
            let n = args[2].as_u64().filter(|&n| n >= 1 && n as usize <= MAX_POINTS).ok_or_else(|| {
                spec_error(
                    origin,
                    format!("{at}[2]"),
                    format!("the count must be a whole number from 1 to {MAX_POINTS}"),
                )
            })? as usize;
            if kind == "logspace" && !(a > 0.0 && b > 0.0) {
                return Err(spec_error(origin, at, "a logspace needs positive ends"));
            }
            let frac = |k: usize| if n == 1 { 0.0 } else { k as f64 / (n - 1) as f64 };
            (0..n)
                .map(|k| match kind.as_str() {
                    "linspace" => a + (b - a) * frac(k),
                    // Powers of ten land on round values (1, 10, 100) where ln/exp would not.
                    _ => 10f64.powf(a.log10() + (b.log10() - a.log10()) * frac(k)),
                })
                .collect()
        }
        _ => {
            return Err(spec_error(
                origin,
                path,
                "expected a list of numbers, {\"linspace\": [a, b, n]} or {\"logspace\": [a, b, n]}",
            ))
        }
    };
    if out.is_empty() {
        return Err(spec_error(origin, path, "give at least one value"));
    }
    Ok(out)
}

/// Sets the field at `path` (`a.b[2].c`; a list met without an index: every element) in
/// `target` to `value`. Unknown fields are left to the scene's own validation to name.
fn assign(target: &mut Value, path: &str, value: &Value) -> Result<(), String> {
    let segments: Vec<&str> = path.split('.').collect();
    if segments.iter().any(|s| s.is_empty()) {
        return Err("an empty field name in the path".into());
    }
    assign_at(target, &segments, value)
}

fn assign_at(target: &mut Value, path: &[&str], value: &Value) -> Result<(), String> {
    let Some((head, rest)) = path.split_first() else {
        *target = value.clone();
        return Ok(());
    };
    if let Value::Array(items) = target {
        if !head.starts_with('[') {
            return items.iter_mut().try_for_each(|item| assign_at(item, path, value));
        }
    }
    let (name, index) = match head.find('[') {
        Some(i) => {
            let inner = head[i..].strip_prefix('[').and_then(|s| s.strip_suffix(']'));
            let k: usize =
                inner.and_then(|s| s.parse().ok()).ok_or_else(|| format!("`{head}`: bad index"))?;
            (&head[..i], Some(k))
        }
        None => (*head, None),
    };
    let mut node = target;
    if !name.is_empty() {
        let Value::Object(map) = node else { return Err(format!("`{name}`: not a field of a value here")) };
        node = map.entry(name.to_string()).or_insert(Value::Null);
    }
    if let Some(k) = index {
        let Value::Array(items) = node else { return Err(format!("`{head}`: not a list")) };
        let n = items.len();
        node = items.get_mut(k).ok_or_else(|| format!("`{head}`: index out of range (the list has {n})"))?;
    }
    if rest.is_empty() {
        *node = value.clone();
        Ok(())
    } else {
        assign_at(node, rest, value)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(text: &str) -> Result<Sweep, SceneError> {
        Sweep::from_json(text, "spec.json", Path::new("."))
    }

    #[test]
    fn a_grid_enumerates_scenes_overrides_integrators_and_steps_last_fastest() {
        let s = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler", "rk4"],
                "steps": [0.01, 0.02], "duration": 0.1,
                "overrides": {"springs.stiffness": {"logspace": [1, 100, 3]}}}"#,
        )
        .unwrap();
        assert_eq!(s.len(), 12);
        let c = s.cell(7);
        assert_eq!((c.overrides[0], c.integrator, c.dt), (10.0, Method::Rk4, 0.02));
        let r = s.row(&c).unwrap();
        assert_eq!(r.verdict, "stable");
        assert_eq!(r.steps, 5);
    }

    #[test]
    fn an_override_sets_every_spring_and_the_run_sees_it() {
        let s = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler"],
                "duration": 20, "overrides": {"springs.stiffness": [5, 2000]}}"#,
        )
        .unwrap();
        let soft = s.row(&s.cell(0)).unwrap();
        let stiff = s.row(&s.cell(1)).unwrap();
        assert_eq!(soft.verdict, "stable");
        assert_eq!(stiff.verdict, "exploded", "euler at 0.01 s cannot hold ks 2000");
        assert!(stiff.energy_error.is_none() && soft.energy_error.unwrap() < 0.5);
    }

    #[test]
    fn a_bad_override_is_refused_naming_its_path_and_the_scene_field() {
        let e = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler"],
                "duration": 1, "overrides": {"springs.stiffness": [5, -1]}}"#,
        )
        .unwrap_err();
        assert!(
            e.path.contains("overrides.springs.stiffness = -1") && e.path.contains("springs[0].stiffness"),
            "{e}"
        );
        let e = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler"],
                "duration": 1, "overrides": {"springs.stifness": [5]}}"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("stifness"), "{e}");
        let e = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["nope"], "integrators": ["euler"], "duration": 1}"#,
        )
        .unwrap_err();
        assert_eq!(e.path, "scenes[0]");
    }

    #[test]
    fn the_first_bad_value_of_a_long_axis_is_the_one_named() {
        // 2000 values (checked on the pool where there is one): -1 at 1200 and -5 at 1700.
        let values: Vec<String> = (0..2000)
            .map(|k| match k {
                1200 => "-1".to_string(),
                1700 => "-5".to_string(),
                _ => format!("{}", 1 + k),
            })
            .collect();
        let text = format!(
            r#"{{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["euler"],
                "duration": 1, "overrides": {{"springs.stiffness": [{}]}}}}"#,
            values.join(", ")
        );
        let e = spec(&text).unwrap_err();
        assert!(e.path.contains("overrides.springs.stiffness = -1 "), "{e}");
    }

    #[test]
    fn a_diagnosis_cell_finds_the_largest_stable_step() {
        let s = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["gona-blow"], "integrators": ["euler"],
                "steps": [0.01], "duration": 20, "mode": "diagnose"}"#,
        )
        .unwrap();
        let r = s.row(&s.cell(0)).unwrap();
        assert_eq!(r.verdict, "numerical-instability");
        assert!(r.largest_stable_step.unwrap() < 0.01 && r.exploded_at.is_some());
    }

    #[test]
    fn threads_give_the_rows_of_one_thread_in_order() {
        let s = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good", "gona-blow"], "integrators": ["euler", "midpoint"],
                "duration": 0.5, "overrides": {"environment.drag": {"linspace": [0, 0.2, 3]}}}"#,
        )
        .unwrap();
        let all: Vec<usize> = (0..s.len()).collect();
        let strip =
            |rows: Vec<Row>| rows.into_iter().map(|r| Row { wall_seconds: 0.0, ..r }).collect::<Vec<_>>();
        assert_eq!(strip(s.rows(&all, 1).unwrap()), strip(s.rows(&all, 2).unwrap()));
    }

    #[test]
    fn the_inline_spec_gives_the_same_grid() {
        let s = spec(
            r#"{"format": "softstep-sweep/1", "scenes": ["box-good"], "integrators": ["rk4"],
                "duration": 0.5, "overrides": {"springs.damping": {"linspace": [0, 1, 4]}}}"#,
        )
        .unwrap();
        let again = spec(&s.to_json()).unwrap();
        assert_eq!(again.len(), s.len());
        assert_eq!(again.scenes, s.scenes);
        assert_eq!(again.cell(3), s.cell(3));
    }
}
