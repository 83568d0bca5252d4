//! The sweep's cell runner for Python ([`softstep::lab::sweep`]): `softstep.sweep` hands it
//! chunks of cell indices, on local threads here or on Dask workers (each with its own copy of
//! the spec, every scene inline).

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use softstep::lab::sweep::Row;

use crate::scene_error;

/// A checked sweep spec.
#[pyclass(module = "softstep._softstep", frozen)]
pub struct Sweep {
    sweep: softstep::lab::sweep::Sweep,
}

#[pymethods]
impl Sweep {
    /// Parses and checks spec JSON (`softstep-sweep/1`); scene files are relative to `folder`.
    #[new]
    #[pyo3(signature = (text, origin = "the sweep spec", folder = None))]
    fn new(text: &str, origin: &str, folder: Option<PathBuf>) -> PyResult<Self> {
        let folder = folder.unwrap_or_default();
        let sweep = softstep::lab::sweep::Sweep::from_json(text, origin, &folder).map_err(scene_error)?;
        Ok(Sweep { sweep })
    }

    /// Cells in the grid.
    fn __len__(&self) -> usize {
        self.sweep.len()
    }

    /// The table's columns, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.sweep.columns()
    }

    /// The spec with every scene inline (what a remote worker needs).
    fn to_json(&self) -> String {
        self.sweep.to_json()
    }

    /// The rows of the cells `indices` as a dict of columns (lists; None where a value is
    /// absent), run on `threads` threads with the GIL released.
    #[pyo3(signature = (indices, threads = 1))]
    fn rows<'py>(
        &self,
        py: Python<'py>,
        indices: Vec<usize>,
        threads: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let n = self.sweep.len();
        if let Some(&bad) = indices.iter().find(|&&i| i >= n) {
            return Err(crate::argument_error("indices", format!("cell {bad} of a grid of {n}")));
        }
        let rows = py.detach(|| self.sweep.rows(&indices, threads)).map_err(scene_error)?;
        columns(py, &self.sweep, &rows)
    }
}

/// Rows as a dict of columns in [`softstep::lab::sweep::Sweep::columns`]' order.
fn columns<'py>(
    py: Python<'py>,
    sweep: &softstep::lab::sweep::Sweep,
    rows: &[Row],
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let names = sweep.columns();
    let mode = serde_json::to_value(sweep.mode).expect("a mode serialises");
    let mode = mode.as_str().expect("a mode is a name");
    let mut k = 0;
    let mut put = |values: Bound<'py, PyList>| -> PyResult<()> {
        d.set_item(&names[k], values)?;
        k += 1;
        Ok(())
    };
    put(PyList::new(py, rows.iter().map(|r| r.index))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.scene.as_str()))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.integrator.name()))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.dt))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.duration))?)?;
    for a in 0..sweep.axes.len() {
        put(PyList::new(py, rows.iter().map(|r| r.overrides[a]))?)?;
    }
    put(PyList::new(py, rows.iter().map(|_| mode))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.verdict.as_str()))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.exploded_at))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.failed_at))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.largest_stable_step))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.energy_error))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.steps))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.force_evaluations))?)?;
    put(PyList::new(py, rows.iter().map(|r| r.wall_seconds))?)?;
    Ok(d)
}
