//! `tprf.World`: a validated 1D world.

use crate::convert::{error, fraction, repr, to_json, world_err, WorldError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::PathBuf;
use std::sync::Arc;
use tprf::line::{World as LineWorld, WorldError as LineWorldError, WorldSpec};

/// A validated 1D world: interfaces on a line, the media between them, pulse emitters and
/// observers (see the README for the JSON format).
///
/// Build one with `World.from_json(path_or_text)`, `World.from_dict(d)` or
/// `World.builtin(name)`. Invalid worlds raise `tprf.WorldError`, whose message is the
/// command line's and whose `field` is the JSON path of the offending field.
///
/// >>> w = World.from_dict({"interfaces": [{"position": 0, "type": "boundary"},
/// ...     {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}}],
/// ...     "emitters": [{"position": "1/2", "to_right": 1}],
/// ...     "observers": [{"name": "o", "position": "1/4", "from_right": 1}]})
/// >>> w.observers
/// ['o']
#[pyclass(module = "tprf._tprf", name = "World", frozen)]
pub struct World {
    pub inner: Arc<LineWorld>,
}

#[pymethods]
impl World {
    /// Reads a world from a JSON file path (str or os.PathLike) or from JSON text (a str
    /// whose first non-blank character is `{`).
    #[staticmethod]
    fn from_json(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<World> {
        let world = if let Ok(s) = source.cast::<PyString>() {
            let s = s.to_str()?;
            if s.trim_start().starts_with('{') {
                let text = s.to_string();
                py.detach(move || tprf::io::parse_world(&text))
            } else {
                let path = PathBuf::from(s);
                py.detach(move || tprf::io::load_world(&path))
            }
        } else if source.hasattr("__fspath__")? {
            let path: PathBuf = source.extract()?;
            py.detach(move || tprf::io::load_world(&path))
        } else {
            return Err(error::<WorldError>(
                py,
                format!("from_json takes a path or JSON text, not {}", repr(source)),
                None,
            ));
        };
        world
            .map(|w| World { inner: Arc::new(w) })
            .map_err(|e| world_err(py, &e))
    }

    /// Builds a world from a dict in the JSON world format. Numbers may be ints, floats (read
    /// as the shortest decimal that round-trips, as JSON numbers are: 0.1 is exactly 1/10),
    /// `fractions.Fraction`s, `decimal.Decimal`s or strings (`"1/2"`, `"0.375"`).
    #[staticmethod]
    fn from_dict(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<World> {
        if spec.cast::<PyDict>().is_err() {
            return Err(error::<WorldError>(
                py,
                format!("from_dict takes a dict, not {}", repr(spec)),
                None,
            ));
        }
        let value = to_json(spec, "")?;
        let parsed: Result<LineWorld, LineWorldError> = py.detach(move || {
            let spec: WorldSpec = serde_path_to_error::deserialize(value).map_err(|e| {
                let path = e.path().to_string();
                LineWorldError::Parse {
                    path,
                    message: e.into_inner().to_string(),
                }
            })?;
            LineWorld::new(spec)
        });
        parsed
            .map(|w| World { inner: Arc::new(w) })
            .map_err(|e| world_err(py, &e))
    }

    /// One of the built-in worlds (`tprf demo`'s), by name: see `World.builtin_names()`.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<World> {
        match tprf::builtin::world(name) {
            Some(w) => Ok(World { inner: Arc::new(w) }),
            None => Err(error::<WorldError>(
                py,
                format!(
                    "builtin: no world called {name:?}; the built-in worlds are {}",
                    builtin_names().join(", ")
                ),
                Some("name"),
            )),
        }
    }

    /// The names of the built-in worlds.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        builtin_names()
    }

    /// The world's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name().to_string()
    }

    /// The observers' names, in order.
    #[getter]
    fn observers(&self) -> Vec<String> {
        self.inner
            .observers()
            .iter()
            .map(|o| o.name.clone())
            .collect()
    }

    /// The interface positions, as `Fraction`s.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let items = self
            .inner
            .interfaces()
            .iter()
            .map(|i| fraction(py, &i.position))
            .collect::<PyResult<Vec<_>>>()?;
        PyList::new(py, items)
    }

    /// The total emitted energy, as a `Fraction`.
    #[getter]
    fn emitted_energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        fraction(py, &self.inner.emitted_energy())
    }

    /// The world in the JSON world format (numbers as exact strings).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(self.inner.spec())
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// The world as a dict in the JSON world format (`World.from_dict(w.to_dict())` gives
    /// the same world).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::to_py(py, self.inner.spec())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<World>() {
            Ok(o) => *self.inner == *o.get().inner,
            Err(_) => false,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "World({:?}: {} interfaces, {} emitters, observers {:?})",
            self.inner.name(),
            self.inner.interfaces().len(),
            self.inner.emitters().len(),
            self.observers()
        )
    }
}

fn builtin_names() -> Vec<&'static str> {
    tprf::builtin::WORLD_FILES.iter().map(|(n, _)| *n).collect()
}
