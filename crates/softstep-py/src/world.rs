//! `softstep.World`: a scene's world stepped by the engine's own driver ([`softstep::World::run`])
//! with the GIL released; between chunks of steps the observer takes the GIL back to check for
//! Ctrl-C and to report progress. Positions and velocities are NumPy views of the engine's state.

use std::ops::ControlFlow;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use numpy::ndarray::{ArrayView2, Ix2};
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use softstep::ode::ConstraintSolver;
use softstep::report::{HullReport, RunReport};
use softstep::world::Stop;

use crate::scene::Scene;
use crate::{argument_error, hull, scene_error};

/// How often a run takes the GIL back (Ctrl-C, progress), wall-clock.
const CHECK_EVERY: Duration = Duration::from_millis(100);
/// Steps between looks at the clock.
const CLOCK_EVERY: u64 = 64;
/// Most numbers a run's trajectory may keep (positions, velocities, energies: 8 GiB… would be
/// an accident, so a run asking for more is refused before it starts): 2²⁸ floats, 2 GiB.
const MAX_SAMPLED: f64 = (1u64 << 28) as f64;

/// A simulated world: the scene's model and state, an integrator and a step.
#[pyclass(module = "softstep._softstep", subclass)]
pub struct World {
    /// The engine's world, behind a lock only because a Python class must be shareable between
    /// threads (the world is `Send`, not `Sync`); `&mut self` methods reach it without locking.
    world: Mutex<softstep::World>,
    scene: String,
    /// The run step, s (the step control's `max_step`).
    dt: f64,
}

/// The trajectory of a run, sampled.
#[derive(Default)]
struct Samples {
    every: Option<f64>,
    next: f64,
    times: Vec<f64>,
    x: Vec<f64>,
    v: Vec<f64>,
    /// kinetic, gravity, spring, total, dissipated, external_work: the CLI's CSV columns.
    energy: [Vec<f64>; 6],
}

const ENERGY_COLUMNS: [&str; 6] = ["kinetic", "gravity", "spring", "total", "dissipated", "external_work"];

impl Samples {
    /// A sample every `every` simulated seconds (`None`: every step), as `softstep run --every`.
    fn sample(&mut self, world: &softstep::World) {
        let t = world.state().t;
        if let Some(every) = self.every {
            if t + 1e-9 * every < self.next {
                return;
            }
            self.next += every * ((t - self.next) / every).floor().max(0.0) + every;
        }
        self.times.push(t);
        let y = world.state().y();
        let (x, v) = y.split_at(y.len() / 2);
        self.x.extend_from_slice(x);
        self.v.extend_from_slice(v);
        let e = world.energy();
        let a = world.audit();
        for (col, value) in self.energy.iter_mut().zip([
            e.kinetic,
            e.gravity,
            e.spring,
            e.total(),
            a.dissipated(),
            a.external_work,
        ]) {
            col.push(value);
        }
    }
}

/// Takes the GIL back every [`CHECK_EVERY`]: a pending Ctrl-C (or any signal handler's
/// exception) ends the run, and `progress(t)` is called when given.
struct Watch<'a> {
    progress: Option<&'a Py<PyAny>>,
    last: Instant,
    steps: u64,
    error: Option<PyErr>,
}

impl<'a> Watch<'a> {
    fn new(progress: Option<&'a Py<PyAny>>) -> Self {
        Watch { progress, last: Instant::now(), steps: 0, error: None }
    }

    fn observe(&mut self, t: f64) -> ControlFlow<()> {
        self.steps += 1;
        if self.steps % CLOCK_EVERY != 0 || self.last.elapsed() < CHECK_EVERY {
            return ControlFlow::Continue(());
        }
        self.last = Instant::now();
        let checked = Python::attach(|py| {
            py.check_signals()?;
            if let Some(p) = self.progress {
                p.call1(py, (t,))?;
            }
            Ok::<(), PyErr>(())
        });
        match checked {
            Ok(()) => ControlFlow::Continue(()),
            Err(e) => {
                self.error = Some(e);
                ControlFlow::Break(())
            }
        }
    }
}

impl World {
    /// The world, for reading.
    fn get(&self) -> MutexGuard<'_, softstep::World> {
        self.world.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The world, for stepping.
    fn get_mut(&mut self) -> &mut softstep::World {
        self.world.get_mut().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Runs `duration` seconds in steps of `dt` without the GIL, sampling into `samples`; a bad
    /// `duration` is an error naming the argument `argument`.
    fn drive(
        &mut self,
        py: Python<'_>,
        argument: &str,
        duration: f64,
        progress: Option<&Py<PyAny>>,
        mut samples: Option<&mut Samples>,
    ) -> PyResult<(Option<Stop>, f64)> {
        let dt = self.dt;
        let world = self.get_mut();
        let (stop, watch, wall) = py.detach(|| {
            let mut watch = Watch::new(progress);
            let started = Instant::now();
            let stop = world
                .run(duration, dt, |w| {
                    if let Some(s) = samples.as_deref_mut() {
                        s.sample(w);
                    }
                    watch.observe(w.state().t)
                })
                .err();
            (stop, watch, started.elapsed().as_secs_f64())
        });
        if let Some(e) = watch.error {
            return Err(e);
        }
        if let Some(p) = progress {
            // The last word: where the run ended (a bar ends full, or where it stopped).
            p.call1(py, (self.get_mut().state().t,))?;
        }
        if let Some(Stop::Failed { error: softstep::ode::SolveError::Control(c), .. }) = &stop {
            // A bad duration is the caller's argument, not a failed integrator.
            if c.field == "duration" {
                return Err(argument_error(argument, c.problem.clone()));
            }
        }
        Ok((stop, wall))
    }

    fn report(&self, duration: f64, initial_hull: f64, stop: Option<&Stop>, wall_seconds: f64) -> RunReport {
        let world = &*self.get();
        let hull = HullReport { initial: initial_hull, r#final: hull::volume(world.state().x()) };
        RunReport::new(&self.scene, world, self.dt, duration, stop, hull, wall_seconds)
    }

    /// A read-only NumPy view of `n × 3` floats at `offset` in the state's `y`, kept alive by `slf`.
    fn view<'py>(slf: Bound<'py, Self>, offset: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (ptr, n) = {
            let w = slf.borrow();
            let world = w.get();
            let y = world.state().y();
            (y[offset * y.len() / 2..].as_ptr(), y.len() / 6)
        };
        // SAFETY: `ptr` points at n × 3 initialised f64 inside the world's state, which lives as
        // long as `slf` (the array's base object). The Python API never adds particles, so the
        // buffer is never reallocated: stepping rewrites it in place, which the view then shows.
        let view = unsafe { ArrayView2::from_shape_ptr(Ix2(n, 3), ptr) };
        let array = unsafe { PyArray2::borrow_from_array(&view, slf.into_any()) };
        array.getattr("flags")?.setattr("writeable", false)?;
        Ok(array)
    }
}

fn stop_dict<'py>(py: Python<'py>, stop: &Stop) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("kind", if stop.explosion().is_some() { "exploded" } else { "failed" })?;
    d.set_item("time", stop.time())?;
    d.set_item(
        "reason",
        match stop {
            Stop::Exploded(e) => e.reason.to_string(),
            Stop::Failed { error, .. } => error.to_string(),
        },
    )?;
    Ok(d)
}

#[pymethods]
impl World {
    /// A world of `scene`, stepped with `integrator` (default: the scene's) at steps of `dt`
    /// seconds (default: the scene's `max_step`); `rtol` and `atol` set adaptive methods'
    /// tolerances; `substeps`, `iterations`, `pbd_stiffness`, `soft_step_relax`,
    /// `constraint_solver` (`"gauss-seidel"`, `"jacobi"`, `"coloured-gauss-seidel"`) and
    /// `jacobi_relaxation` the position-based solvers' settings (the CLI's flags of the same
    /// names).
    #[new]
    #[pyo3(signature = (scene, integrator = None, dt = None, rtol = None, atol = None, substeps = None,
                        iterations = None, pbd_stiffness = None, soft_step_relax = None,
                        constraint_solver = None, jacobi_relaxation = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        scene: &Scene,
        integrator: Option<&str>,
        dt: Option<f64>,
        rtol: Option<f64>,
        atol: Option<f64>,
        substeps: Option<u32>,
        iterations: Option<u32>,
        pbd_stiffness: Option<f64>,
        soft_step_relax: Option<bool>,
        constraint_solver: Option<&str>,
        jacobi_relaxation: Option<f64>,
    ) -> PyResult<Self> {
        let mut world = scene.scene.world(&scene.origin).map_err(scene_error)?;
        if let Some(name) = integrator {
            world.set_method(crate::method(name)?);
        }
        let mut control = *world.step_control();
        control.max_step = dt.unwrap_or(control.max_step);
        control.rtol = rtol.unwrap_or(control.rtol);
        control.atol = atol.unwrap_or(control.atol);
        control.substeps = substeps.unwrap_or(control.substeps);
        control.constraint_iterations = iterations.unwrap_or(control.constraint_iterations);
        control.pbd_stiffness = pbd_stiffness.unwrap_or(control.pbd_stiffness);
        control.soft_step_relax = soft_step_relax.unwrap_or(control.soft_step_relax);
        if let Some(name) = constraint_solver {
            control.constraint_solver =
                ConstraintSolver::ALL.into_iter().find(|c| c.name() == name).ok_or_else(|| {
                    let names: Vec<_> = ConstraintSolver::ALL.iter().map(|c| c.name()).collect();
                    argument_error(
                        "constraint_solver",
                        format!("must be one of {}, got {name:?}", names.join(", ")),
                    )
                })?;
        }
        control.jacobi_relaxation = jacobi_relaxation.unwrap_or(control.jacobi_relaxation);
        let field = |f: &str| match f {
            "max_step" => "dt".to_string(),
            "constraint_iterations" => "iterations".to_string(),
            f => f.to_string(),
        };
        world.set_step_control(control).map_err(|e| argument_error(&field(e.field), e.problem))?;
        Ok(World { world: Mutex::new(world), scene: scene.scene.name.clone(), dt: control.max_step })
    }

    /// One step of `dt`. True while the world can go on; False once it exploded or its
    /// integrator failed (see `stop`).
    fn step(&mut self, py: Python<'_>) -> bool {
        let dt = self.dt;
        let world = self.get_mut();
        py.detach(|| world.step(dt).is_ok())
    }

    /// Steps `seconds` of simulated time in steps of `dt` (the last one shortened). True while
    /// the world can go on. Ctrl-C interrupts it between steps (KeyboardInterrupt).
    fn advance(&mut self, py: Python<'_>, seconds: f64) -> PyResult<bool> {
        let (stop, _) = self.drive(py, "seconds", seconds, None, None)?;
        Ok(stop.is_none())
    }

    /// Runs `duration` seconds; returns `(report_json, times, positions, velocities, energy)`
    /// sampled every `every` simulated seconds (default: every step), the start included.
    /// `progress(t)` is called about ten times a second when given, and once at the end. (`softstep.World.run`
    /// wraps this.)
    #[pyo3(signature = (duration, every = None, progress = None))]
    #[allow(clippy::type_complexity)]
    fn _run<'py>(
        &mut self,
        py: Python<'py>,
        duration: f64,
        every: Option<f64>,
        progress: Option<Py<PyAny>>,
    ) -> PyResult<(String, Bound<'py, PyArray1<f64>>, Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyDict>)>
    {
        if let Some(e) = every {
            softstep::ode::check_positive_seconds(e).map_err(|p| argument_error("every", p))?;
        }
        let n = self.get_mut().model().len();
        let count = (duration / every.unwrap_or(self.dt)).ceil() + 1.0;
        if count * (6 * n + ENERGY_COLUMNS.len()) as f64 > MAX_SAMPLED {
            let problem = format!(
                "{duration} s sampled every {} s keeps {count:.3e} samples of {n} particles, over \
                 {MAX_SAMPLED:e} numbers: sample less often (a larger `every`) or use advance()",
                every.unwrap_or(self.dt)
            );
            return Err(argument_error("every", problem));
        }
        let mut samples = Samples { every, ..Samples::default() };
        let initial_hull = {
            let world = self.get_mut();
            samples.next = world.state().t;
            samples.sample(world);
            hull::volume(world.state().x())
        };
        let (stop, wall) = self.drive(py, "duration", duration, progress.as_ref(), Some(&mut samples))?;
        let report = self.report(duration, initial_hull, stop.as_ref(), wall);
        let json = serde_json::to_string(&report).expect("the report serialises");
        let t = samples.times.len();
        let shape = |data: Vec<f64>| PyArray1::from_vec(py, data).reshape([t, n, 3]).map(Bound::into_any);
        let energy = PyDict::new(py);
        for (name, col) in ENERGY_COLUMNS.iter().zip(samples.energy) {
            energy.set_item(name, PyArray1::from_vec(py, col))?;
        }
        let times = PyArray1::from_vec(py, samples.times);
        Ok((json, times, shape(samples.x)?, shape(samples.v)?, energy))
    }

    /// Particle positions, m: a read-only `(N, 3)` NumPy view of the engine's state (no copy;
    /// it shows every later step).
    #[getter]
    fn positions<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        World::view(slf, 0)
    }

    /// Particle velocities, m/s: a read-only `(N, 3)` NumPy view of the engine's state.
    #[getter]
    fn velocities<'py>(slf: Bound<'py, Self>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        World::view(slf, 1)
    }

    /// Simulated time, s.
    #[getter]
    fn time(&self) -> f64 {
        self.get().state().t
    }

    /// The run step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    /// The integrator's name; set it to switch methods between any two steps.
    #[getter]
    fn get_integrator(&self) -> &'static str {
        self.get().method().name()
    }

    #[setter]
    fn set_integrator(&mut self, name: &str) -> PyResult<()> {
        let m = crate::method(name)?;
        self.get_mut().set_method(m);
        Ok(())
    }

    /// Why the world stopped (`{"kind": "exploded" | "failed", "time", "reason"}`), or None.
    #[getter]
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        self.get().stopped().map(|s| stop_dict(py, s)).transpose()
    }

    /// Energy terms of the present state, J: kinetic, gravity, spring, total.
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let e = self.get().energy();
        let d = PyDict::new(py);
        for (k, v) in
            [("kinetic", e.kinetic), ("gravity", e.gravity), ("spring", e.spring), ("total", e.total())]
        {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The counters since the world was made (steps, force evaluations, contacts, …), as JSON.
    fn _stats(&self) -> String {
        serde_json::to_string(self.get().stats()).expect("stats serialise")
    }

    /// The present state as a scene (every rest length written out).
    fn to_scene(&self) -> Scene {
        let scene = softstep::Scene::from_world(&self.scene, None, &self.get());
        Scene { scene, origin: format!("the state of {}", self.scene) }
    }

    fn __repr__(&self) -> String {
        let world = self.get();
        format!(
            "World({:?}, integrator={:?}, dt={}, t={})",
            self.scene,
            world.method().name(),
            self.dt,
            world.state().t
        )
    }
}
