//! `softstep._softstep`: the engine for Python (PyO3, abi3). The Python package (`python/`) wraps
//! this module: `softstep.Scene`, `softstep.World`, the laboratory's measurements and the sweep's
//! cell runner, each the engine's own code; every scene problem becomes `softstep.SceneError`
//! naming the field path. The engine runs with the GIL released.

use pyo3::create_exception;
use pyo3::prelude::*;

mod lab;
mod scene;
mod sweep;
mod world;

// The convex hull volume of the `run` report: the CLI's one function, shared as a file (the
// engine stays free of a geometry dependency).
#[path = "../../softstep-cli/src/hull.rs"]
mod hull;

create_exception!(
    _softstep,
    SceneError,
    pyo3::exceptions::PyValueError,
    "A problem with a scene, a setting or a sweep spec: `origin` (the file, or `preset NAME`), \
     `path` (the field, e.g. `springs[12].b`; empty for the whole input) and `problem`."
);

/// A `SceneError` exception from the engine's error, its fields as attributes.
pub(crate) fn scene_error(e: softstep::SceneError) -> PyErr {
    let err = SceneError::new_err(e.to_string());
    Python::attach(|py| {
        let v = err.value(py);
        // Setting attributes on a fresh exception instance cannot fail.
        let _ = v.setattr("origin", e.origin);
        let _ = v.setattr("path", e.path);
        let _ = v.setattr("problem", e.problem);
    });
    err
}

/// A `SceneError` for a bad argument (`field`: the argument's name).
pub(crate) fn argument_error(field: &str, problem: impl Into<String>) -> PyErr {
    scene_error(softstep::SceneError {
        origin: "argument".into(),
        path: field.to_string(),
        problem: problem.into(),
    })
}

/// An integrator by name, or `SceneError` listing the names.
pub(crate) fn method(name: &str) -> PyResult<softstep::Method> {
    name.parse().map_err(|e: softstep::integrate::UnknownMethod| argument_error("integrator", e.to_string()))
}

#[pymodule]
fn _softstep(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("SceneError", m.py().get_type::<SceneError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_class::<scene::Scene>()?;
    m.add_class::<world::World>()?;
    m.add_class::<sweep::Sweep>()?;
    m.add_function(wrap_pyfunction!(lab::diagnose, m)?)?;
    m.add_function(wrap_pyfunction!(lab::convergence, m)?)?;
    m.add_function(wrap_pyfunction!(lab::stability, m)?)?;
    m.add_function(wrap_pyfunction!(lab::integrators, m)?)?;
    m.add_function(wrap_pyfunction!(lab::presets, m)?)?;
    Ok(())
}
