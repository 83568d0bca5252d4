//! `softstep.Scene`: a validated `softstep-scene/1` scene (the engine's [`softstep::Scene`]).

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::scene_error;

/// A scene in the `softstep-scene/1` format, validated by the engine.
#[pyclass(module = "softstep._softstep", frozen, eq)]
#[derive(Clone)]
pub struct Scene {
    pub(crate) scene: softstep::Scene,
    /// The file, `preset NAME` or `dict`: names the scene in errors.
    pub(crate) origin: String,
}

/// Two scenes are equal when their contents are, wherever they came from.
impl PartialEq for Scene {
    fn eq(&self, other: &Self) -> bool {
        self.scene == other.scene
    }
}

#[pymethods]
impl Scene {
    /// The built-in preset `name` (`box-good`, `jello-20`, …).
    #[staticmethod]
    fn preset(name: &str) -> PyResult<Scene> {
        let origin = format!("preset {name}");
        match softstep::presets::preset(name) {
            Some(scene) => Ok(Scene { scene, origin }),
            None => Err(scene_error(softstep::SceneError {
                origin,
                path: String::new(),
                problem: softstep::presets::unknown_preset_message(name),
            })),
        }
    }

    /// Reads and validates a scene file.
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Scene> {
        let scene = softstep::Scene::load(&path).map_err(scene_error)?;
        Ok(Scene { scene, origin: path.display().to_string() })
    }

    /// Parses and validates scene JSON.
    #[staticmethod]
    #[pyo3(signature = (text, origin = "json"))]
    fn from_json(text: &str, origin: &str) -> PyResult<Scene> {
        let scene = softstep::Scene::from_json(text, origin).map_err(scene_error)?;
        Ok(Scene { scene, origin: origin.to_string() })
    }

    /// Validates a scene given as a dict (the JSON object of a scene file).
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Scene> {
        if !d.is_instance_of::<PyDict>() {
            let problem = format!("expected a dict, got {}", d.get_type().name()?);
            return Err(crate::argument_error("", problem));
        }
        // Through JSON, so the engine's one parser names every field; NaN and infinities are
        // written as tokens it rejects with the field's path.
        let text: String = match py.import("json")?.call_method1("dumps", (d,)) {
            Ok(t) => t.extract()?,
            Err(e) => {
                let problem = format!("not JSON data: {}", e.value(py));
                return Err(crate::argument_error("", problem));
            }
        };
        Scene::from_json(&text, "dict")
    }

    /// The scene as JSON text (shortest round-trip numbers: a round trip keeps every bit).
    fn to_json(&self) -> String {
        self.scene.to_json()
    }

    /// The scene as a dict (the JSON object of a scene file).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        py.import("json")?.call_method1("loads", (self.scene.to_json(),))
    }

    /// The scene's name.
    #[getter]
    fn name(&self) -> &str {
        &self.scene.name
    }

    /// Its description, if any.
    #[getter]
    fn description(&self) -> Option<&str> {
        self.scene.description.as_deref()
    }

    /// Number of particles.
    #[getter]
    fn particle_count(&self) -> usize {
        self.scene.particles.len()
    }

    /// Number of springs.
    #[getter]
    fn spring_count(&self) -> usize {
        self.scene.springs.len()
    }

    /// The scene's integrator (`simulation.integrator`).
    #[getter]
    fn integrator(&self) -> &'static str {
        self.scene.simulation.integrator.name()
    }

    /// The scene's step, s (`simulation.max_step`).
    #[getter]
    fn max_step(&self) -> f64 {
        self.scene.simulation.max_step
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}: {} particles, {} springs, {} at {} s)",
            self.scene.name,
            self.scene.particles.len(),
            self.scene.springs.len(),
            self.scene.simulation.integrator,
            self.scene.simulation.max_step
        )
    }
}
