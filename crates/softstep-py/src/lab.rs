//! The laboratory's measurements as the CLI's `diagnose`, `convergence` and `stability` report
//! them (the engine's [`softstep::lab`] functions, the same JSON fields), and the catalogues.

use pyo3::prelude::*;
use serde::Serialize;
use softstep::lab::convergence::{convergence_report, convergence_steps};
use softstep::lab::stability::stability_report;
use softstep::Method;

use crate::scene::Scene;
use crate::{argument_error, method, scene_error};

/// A serialisable value as Python data (through JSON: the CLI's `--json` shape).
pub(crate) fn to_py<'py>(py: Python<'py>, v: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v).expect("reports serialise");
    py.import("json")?.call_method1("loads", (text,))
}

fn seconds(field: &str, x: f64) -> PyResult<f64> {
    softstep::ode::check_positive_seconds(x).map_err(|p| argument_error(field, p))?;
    Ok(x)
}

/// The column's test, "halve the step", as `softstep diagnose --json`: the verdict, the largest
/// stable step, every trial and the remedies seen to work.
#[pyfunction]
pub fn diagnose<'py>(
    py: Python<'py>,
    scene: &Scene,
    integrator: &str,
    dt: f64,
    duration: f64,
) -> PyResult<Bound<'py, PyAny>> {
    let (m, dt, duration) = (method(integrator)?, seconds("dt", dt)?, seconds("duration", duration)?);
    let d = py
        .detach(|| softstep::lab::diagnose::diagnose(&scene.scene, &scene.origin, m, dt, duration))
        .map_err(scene_error)?;
    to_py(py, &d)
}

/// An integrator's convergence on a collision-free scene, as `softstep convergence --json`: the
/// error at `duration` against each step (default 2⁻⁸…2⁻¹² s, 2⁻⁶…2⁻¹⁰ s for order ≥ 4) and
/// the fitted order, against a Bulirsch–Stoer reference at 1e-14 (walls ignored).
#[pyfunction]
#[pyo3(signature = (scene, integrator, duration = 2.0, steps = None))]
pub fn convergence<'py>(
    py: Python<'py>,
    scene: &Scene,
    integrator: &str,
    duration: f64,
    steps: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyAny>> {
    let (m, duration) = (method(integrator)?, seconds("duration", duration)?);
    let steps = steps.unwrap_or_else(|| convergence_steps(m));
    for (i, &h) in steps.iter().enumerate() {
        seconds(&format!("steps[{i}]"), h)?;
    }
    if steps.len() < 2 {
        return Err(argument_error("steps", "give at least two steps to fit a slope"));
    }
    let report = py
        .detach(|| convergence_report(&scene.scene, m, duration, &steps))
        .map_err(|e| argument_error("integrator", format!("{m}: {e}")))?;
    to_py(py, &report)
}

/// An integrator's stability limits on the three linear test problems, as
/// `softstep stability --json` (largest stable h·|λ|; None: unbounded up to `cap`).
#[pyfunction]
pub fn stability<'py>(py: Python<'py>, integrator: &str) -> PyResult<Bound<'py, PyAny>> {
    let m = method(integrator)?;
    let report = py.detach(|| stability_report(m));
    to_py(py, &report)
}

#[derive(Serialize)]
struct MethodInfo {
    name: &'static str,
    order: u32,
    evaluations_per_step: u32,
    stability: &'static str,
    summary: &'static str,
    adaptive: bool,
    implicit: bool,
    multistep: bool,
}

/// Every integrator, from the engine's table: name, order, evaluations per step, stability,
/// summary, adaptive, implicit, multistep.
#[pyfunction]
pub fn integrators<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
    let all: Vec<MethodInfo> = Method::ALL
        .iter()
        .map(|&m| MethodInfo {
            name: m.name(),
            order: m.order(),
            evaluations_per_step: m.evaluations_per_step(),
            stability: m.stability(),
            summary: m.summary(),
            adaptive: m.is_adaptive(),
            implicit: m.is_implicit(),
            multistep: m.is_multistep(),
        })
        .collect();
    to_py(py, &all)
}

/// The built-in presets: `(name, description)`, sized ones with `N`.
#[pyfunction]
pub fn presets() -> Vec<(&'static str, &'static str)> {
    softstep::presets::PRESETS.to_vec()
}
