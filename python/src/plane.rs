//! `tprf.Scene` and the 2D engine: scenes of segments in the plane, rendered and measured the
//! way `tprf render SCENE.json` and `tprf measure SCENE.json` do (src/bin/tprf/plane.rs).

use crate::convert::{
    detached_interruptible, error, repr, to_json, to_py, SensorError, WorldError,
};
use crate::measure::{
    make_sensor, observer_index, parse_bins, parse_envelope, parse_noise, Measurement,
};
use crate::render::{ledger_dict, BudgetArgs};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString};
use std::path::PathBuf;
use std::sync::Arc;
use tprf::io::TimeReport;
use tprf::plane::{
    load_scene, parse_scene, render as plane_render, Observer, PlaneRender, RenderOptions,
    Scene as PlaneScene, SceneError, SceneSpec,
};
use tprf::response::ContinuousReport;
use tprf::sensor::{Measurement as SensorMeasurement, Sampling};
use tprf::Budget;

/// The command line's default memory budget (`--max-memory 2GiB`).
pub const DEFAULT_MAX_MEMORY: u64 = 2 << 30;

/// The field of a scene error: its JSON path (without the file name, line and column).
pub fn scene_error_field(e: &SceneError) -> Option<String> {
    use SceneError as S;
    match e {
        S::Dimension { .. } => Some("dimension".into()),
        S::Invalid { field, .. }
        | S::ZeroLength { field, .. }
        | S::Overlap { field, .. }
        | S::Crossing { field, .. }
        | S::DuplicateName { field, .. }
        | S::UnknownSegment { field, .. }
        | S::UnclosedMedium { field, .. }
        | S::MediaOverlap { field, .. }
        | S::MixedSide { field, .. }
        | S::DielectricWithoutMedia { field, .. }
        | S::IndexJump { field, .. }
        | S::OnSegment { field, .. }
        | S::Coincident { field, .. } => Some(field.clone()),
        S::Parse { path, message } => {
            crate::convert::world_error_field(&tprf::line::WorldError::Parse {
                path: path.clone(),
                message: message.clone(),
            })
        }
    }
}

fn scene_err(py: Python<'_>, e: &SceneError) -> PyErr {
    error::<WorldError>(py, e.to_string(), scene_error_field(e).as_deref())
}

/// A validated 2D scene: line segments in the plane (mirrors, thin transmitters, dielectrics,
/// absorbers, virtual and boundary segments), media regions, point, cone and collimated
/// emitters, point observers and pinhole cameras (the JSON scene format with
/// `"dimension": 2`; see `examples/scenes/`).
///
/// Build one with `Scene.from_json(path_or_text)`, `Scene.from_dict(d)` or
/// `Scene.builtin(name)`. Invalid scenes raise `tprf.WorldError`, whose message is the
/// command line's and whose `field` is the JSON path of the offending field.
///
/// >>> s = Scene.from_dict({"dimension": 2, "name": "wall",
/// ...     "segments": [{"name": "m", "from": [-5, 3], "to": [5, 3],
/// ...                   "material": {"type": "mirror", "reflectance": "1/2"}}],
/// ...     "emitters": [{"type": "point", "name": "e", "position": [0, 0]}],
/// ...     "observers": [{"type": "point", "name": "o", "position": [1, 0], "definition": "fluence"}]})
/// >>> s.observers, s.segments
/// (['o'], ['m'])
#[pyclass(module = "tprf._tprf", name = "Scene", frozen)]
pub struct Scene {
    pub inner: Arc<PlaneScene>,
}

#[pymethods]
impl Scene {
    /// Reads a scene from a JSON file path (str or os.PathLike) or from JSON text (a str whose
    /// first non-blank character is `{`).
    #[staticmethod]
    fn from_json(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Scene> {
        let scene = if let Ok(s) = source.cast::<PyString>() {
            let s = s.to_str()?;
            if s.trim_start().starts_with('{') {
                let text = s.to_string();
                py.detach(move || parse_scene(&text))
            } else {
                let path = PathBuf::from(s);
                py.detach(move || load_scene(&path))
            }
        } else if source.hasattr("__fspath__")? {
            let path: PathBuf = source.extract()?;
            py.detach(move || load_scene(&path))
        } else {
            return Err(error::<WorldError>(
                py,
                format!("from_json takes a path or JSON text, not {}", repr(source)),
                None,
            ));
        };
        scene
            .map(|s| Scene { inner: Arc::new(s) })
            .map_err(|e| scene_err(py, &e))
    }

    /// Builds a scene from a dict in the JSON scene format (`"dimension": 2` may be left
    /// out). Numbers may be ints, floats (read as the shortest decimal that round-trips),
    /// `fractions.Fraction`s, `decimal.Decimal`s or strings (`"1/2"`).
    #[staticmethod]
    fn from_dict(py: Python<'_>, spec: &Bound<'_, PyAny>) -> PyResult<Scene> {
        if spec.cast::<PyDict>().is_err() {
            return Err(error::<WorldError>(
                py,
                format!("from_dict takes a dict, not {}", repr(spec)),
                None,
            ));
        }
        let value = to_json(spec, "")?;
        let parsed: Result<PlaneScene, SceneError> = py.detach(move || {
            let spec: SceneSpec = serde_path_to_error::deserialize(value).map_err(|e| {
                let path = e.path().to_string();
                SceneError::Parse {
                    path,
                    message: e.into_inner().to_string(),
                }
            })?;
            PlaneScene::new(spec)
        });
        parsed
            .map(|s| Scene { inner: Arc::new(s) })
            .map_err(|e| scene_err(py, &e))
    }

    /// One of the built-in scenes (`tprf demo`'s), by name: see `Scene.builtin_names()`.
    #[staticmethod]
    fn builtin(py: Python<'_>, name: &str) -> PyResult<Scene> {
        match tprf::builtin::scene(name) {
            Some(s) => Ok(Scene { inner: Arc::new(s) }),
            None => Err(error::<WorldError>(
                py,
                format!(
                    "builtin: no scene called {name:?}; the built-in scenes are {}",
                    builtin_names().join(", ")
                ),
                Some("name"),
            )),
        }
    }

    /// The names of the built-in scenes.
    #[staticmethod]
    fn builtin_names() -> Vec<&'static str> {
        builtin_names()
    }

    /// The scene's name.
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
            .map(|o| o.name().to_string())
            .collect()
    }

    /// The cameras' names with their pixel counts.
    #[getter]
    fn cameras(&self) -> Vec<(String, usize)> {
        self.inner
            .observers()
            .iter()
            .filter_map(|o| match o {
                Observer::Camera(c) => Some((c.name.clone(), c.pixels)),
                Observer::Point(_) => None,
            })
            .collect()
    }

    /// The segments' names, in order (polygon sides included).
    #[getter]
    fn segments(&self) -> Vec<String> {
        self.inner
            .segments()
            .iter()
            .map(|s| s.name.clone())
            .collect()
    }

    /// The scene in the JSON scene format (numbers as exact strings).
    fn to_json(&self) -> PyResult<String> {
        serde_json::to_string_pretty(self.inner.spec())
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// The scene as a dict in the JSON scene format (`Scene.from_dict(s.to_dict())` gives the
    /// same scene).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, self.inner.spec())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        match other.cast::<Scene>() {
            Ok(o) => *self.inner == *o.get().inner,
            Err(_) => false,
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Scene({:?}: {} segments, {} emitters, observers {:?})",
            self.inner.name(),
            self.inner.segments().len(),
            self.inner.emitters().len(),
            self.observers()
        )
    }
}

fn builtin_names() -> Vec<&'static str> {
    tprf::builtin::SCENE_FILES.iter().map(|(n, _)| *n).collect()
}

/// The budget of a 2D call: the shared options plus the memory budget (the CLI's 2 GiB).
fn budget_of(
    py: Python<'_>,
    args: BudgetArgs<'_, '_>,
    max_memory: Option<u64>,
) -> PyResult<Budget> {
    let b = args.budget(py)?;
    Ok(b.with_max_memory(max_memory))
}

fn run(py: Python<'_>, scene: &Scene, budget: Budget) -> PyResult<PlaneRender> {
    let s = scene.inner.clone();
    detached_interruptible(py, move |i| {
        plane_render(&s, &RenderOptions::new(budget.with_interrupt(i)))
    })?
    .map_err(|e| error::<crate::convert::BudgetError>(py, e.to_string(), None))
}

/// Renders every observer of a 2D scene (see `tprf.render`): per scene observer, its terms
/// (over every pixel, for a camera) with times as the report gives them.
#[pyfunction]
#[pyo3(signature = (scene, horizon=None, bounces=Some(64), energy_threshold=None, max_events=10_000_000, max_terms=None, max_memory=Some(DEFAULT_MAX_MEMORY)))]
#[allow(clippy::too_many_arguments)]
pub fn render_scene<'py>(
    py: Python<'py>,
    scene: &Scene,
    horizon: Option<&Bound<'py, PyAny>>,
    bounces: Option<u32>,
    energy_threshold: Option<&Bound<'py, PyAny>>,
    max_events: u64,
    max_terms: Option<usize>,
    max_memory: Option<u64>,
) -> PyResult<Bound<'py, PyDict>> {
    let budget = budget_of(
        py,
        BudgetArgs {
            horizon,
            bounces,
            energy_threshold,
            max_events,
            max_terms,
        },
        max_memory,
    )?;
    let r = run(py, scene, budget)?;
    let d = PyDict::new(py);
    d.set_item("mode", r.render.mode)?;
    d.set_item("dimension", r.render.dimension)?;
    d.set_item("time_quantum", py.None())?;
    let stop = PyDict::new(py);
    let s = r.stop();
    stop.set_item("reason", to_py(py, &s.reason)?)?;
    stop.set_item("events", s.events)?;
    stop.set_item("peak_live_wavefronts", s.peak_live_wavefronts)?;
    stop.set_item(
        "complete_until",
        crate::convert::opt_fraction(py, s.complete_until.as_ref())?,
    )?;
    d.set_item("stop", stop)?;
    let ledger = ledger_dict(py, r.ledger())?;
    ledger.set_item("error_bound", r.error_bound())?;
    d.set_item("ledger", ledger)?;
    let observers = PyList::empty(py);
    for (k, o) in scene.inner.observers().iter().enumerate() {
        let (mut times, mut lo, mut hi, mut weights) = (vec![], vec![], vec![], vec![]);
        let (mut bounces, mut pixels, mut text) = (vec![], vec![], vec![]);
        let continuous = PyList::empty(py);
        for (_, t) in r.of(k) {
            for x in t.terms.terms() {
                let tr = TimeReport::of(&x.time);
                times.push(tr.f64);
                lo.push(tr.lo);
                hi.push(tr.hi);
                text.push(tr.exact);
                weights.push(x.weight);
                bounces.push(x.bounces);
                pixels.push(t.pixel.unwrap_or(0) as i64);
            }
            for c in &t.continuous {
                let c = ContinuousReport::of(c)
                    .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
                let c = to_py(py, &c)?;
                if let Ok(cd) = c.cast::<PyDict>() {
                    cd.set_item("pixel", t.pixel)?;
                }
                continuous.append(c)?;
            }
        }
        let e = PyDict::new(py);
        e.set_item("name", o.name())?;
        e.set_item(
            "kind",
            if matches!(o, Observer::Camera(_)) {
                "camera"
            } else {
                "point"
            },
        )?;
        e.set_item("definition", o.definition().name())?;
        e.set_item("times", PyArray1::from_vec(py, times))?;
        e.set_item("time_lo", PyArray1::from_vec(py, lo))?;
        e.set_item("time_hi", PyArray1::from_vec(py, hi))?;
        e.set_item("time_exact", text)?;
        e.set_item("weights", PyArray1::from_vec(py, weights))?;
        e.set_item("bounces", PyArray1::from_vec(py, bounces))?;
        match o {
            Observer::Camera(c) => {
                e.set_item("pixels", PyArray1::from_vec(py, pixels))?;
                e.set_item("pixel_count", c.pixels)?;
            }
            Observer::Point(_) => {
                e.set_item("pixels", py.None())?;
                e.set_item("pixel_count", py.None())?;
            }
        }
        e.set_item("continuous", continuous)?;
        observers.append(e)?;
    }
    d.set_item("observers", observers)?;
    Ok(d)
}

/// The render's report exactly as `tprf render SCENE.json` writes it (`tprf-render/2`
/// JSON text), for the same budget.
#[pyfunction]
#[pyo3(signature = (scene, horizon=None, bounces=Some(64), energy_threshold=None, max_events=10_000_000, max_terms=None, max_memory=Some(DEFAULT_MAX_MEMORY)))]
#[allow(clippy::too_many_arguments)]
pub fn render_scene_report<'py>(
    py: Python<'py>,
    scene: &Scene,
    horizon: Option<&Bound<'py, PyAny>>,
    bounces: Option<u32>,
    energy_threshold: Option<&Bound<'py, PyAny>>,
    max_events: u64,
    max_terms: Option<usize>,
    max_memory: Option<u64>,
) -> PyResult<String> {
    let budget = budget_of(
        py,
        BudgetArgs {
            horizon,
            bounces,
            energy_threshold,
            max_events,
            max_terms,
        },
        max_memory,
    )?;
    let r = run(py, scene, budget.clone())?;
    let report = tprf::plane::report::render_report(&scene.inner, &budget, &r)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    Ok(report.to_json() + "\n")
}

/// Measures one observer of a 2D scene, as `tprf measure SCENE.json` does: a point observer
/// gives a `Measurement`; a camera gives a dict with `pixels × bins` arrays (see
/// `tprf.measure`).
#[pyfunction]
#[pyo3(signature = (scene, bins, pulse="dirac", response="dirac", ambient=None, noise=Vec::new(), seed=0, observer=None, horizon=None, bounces=Some(64), energy_threshold=None, max_events=10_000_000, max_terms=None, max_memory=Some(DEFAULT_MAX_MEMORY)))]
#[allow(clippy::too_many_arguments)]
pub fn measure_scene<'py>(
    py: Python<'py>,
    scene: &Scene,
    bins: &Bound<'py, PyAny>,
    pulse: &str,
    response: &str,
    ambient: Option<&Bound<'py, PyAny>>,
    noise: Vec<String>,
    seed: u64,
    observer: Option<&str>,
    horizon: Option<&Bound<'py, PyAny>>,
    bounces: Option<u32>,
    energy_threshold: Option<&Bound<'py, PyAny>>,
    max_events: u64,
    max_terms: Option<usize>,
    max_memory: Option<u64>,
) -> PyResult<Bound<'py, PyAny>> {
    let bins = parse_bins(py, bins)?;
    let pulse = parse_envelope(py, pulse, "pulse")?;
    let response = parse_envelope(py, response, "response")?;
    let noise = parse_noise(py, &noise)?;
    let ambient = crate::convert::opt_exact(ambient, "ambient")?;
    let names: Vec<&str> = scene.inner.observers().iter().map(|o| o.name()).collect();
    let k = observer_index(py, &names, scene.inner.name(), "scene", observer)?;
    let sensor = make_sensor(
        py,
        &pulse,
        &response,
        Sampling::Bins(bins.clone()),
        ambient.as_ref(),
        &noise,
    )?;
    let mut budget = budget_of(
        py,
        BudgetArgs {
            horizon,
            bounces,
            energy_threshold,
            max_events,
            max_terms,
        },
        max_memory,
    )?;
    let mut warnings = Vec::new();
    match &budget.horizon {
        None => budget.horizon = Some(sensor.horizon()),
        Some(h) if *h < bins.end() => warnings.push(format!(
            "horizon {} ends before the last bin ({}): later impulses are left out",
            tprf::format_exact(h),
            tprf::format_exact(&bins.end())
        )),
        Some(_) => {}
    }
    let s = scene.inner.clone();
    let out = detached_interruptible(py, move |i| {
        let r = plane_render(&s, &RenderOptions::new(budget.with_interrupt(i)))
            .map_err(|e| e.to_string())?;
        let o = &s.observers()[k];
        let tprfs: Vec<_> = r.of(k).map(|(_, t)| t).collect();
        let train_terms: usize = tprfs.iter().map(|t| t.terms.terms().len()).sum();
        let mut ms: Vec<SensorMeasurement> = Vec::with_capacity(tprfs.len());
        // Pixel p's noise uses the seed `seed + p`, as on the command line.
        for (p, t) in tprfs.iter().enumerate() {
            ms.push(
                sensor
                    .measure(*t, seed.wrapping_add(p as u64))
                    .map_err(|e| format!("measuring observer {}: {e}", o.name()))?,
            );
        }
        Ok::<_, String>((ms, r.render.mode, r.stop().clone(), train_terms))
    })?;
    let (ms, mode, stop, train_terms) = out.map_err(|e| error::<SensorError>(py, e, None))?;
    let o = &scene.inner.observers()[k];
    match o {
        Observer::Point(_) => {
            let m = ms.into_iter().next().ok_or_else(|| {
                pyo3::exceptions::PyRuntimeError::new_err("a point observer gave no response")
            })?;
            let m = Measurement::of_render(
                m,
                scene.inner.name(),
                o.name(),
                o.definition().name(),
                mode,
                stop,
                train_terms,
                warnings,
            );
            Ok(Py::new(py, m)?.into_bound(py).into_any())
        }
        Observer::Camera(_) => {
            let n = bins.count();
            let zeros = vec![0.0; n];
            let rows = |f: &dyn Fn(&SensorMeasurement) -> Vec<f64>| -> PyResult<_> {
                let rows: Vec<Vec<f64>> = ms.iter().map(f).collect();
                if rows.is_empty() {
                    return Ok(PyArray2::<f64>::zeros(py, [0, n], false));
                }
                PyArray2::from_vec2(py, &rows)
                    .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
            };
            let d = PyDict::new(py);
            d.set_item("scene", scene.inner.name())?;
            d.set_item("camera", o.name())?;
            d.set_item("definition", o.definition().name())?;
            d.set_item("mode", mode)?;
            d.set_item("stop", to_py(py, &stop)?)?;
            d.set_item("train_terms", train_terms)?;
            d.set_item("pixels", ms.len())?;
            d.set_item(
                "bins",
                (
                    crate::convert::fraction(py, bins.start())?,
                    crate::convert::fraction(py, bins.width())?,
                    n,
                ),
            )?;
            d.set_item("pulse", pulse.to_string())?;
            d.set_item("response", response.to_string())?;
            d.set_item("seed", seed)?;
            d.set_item("expected", rows(&|m| m.expected.clone())?)?;
            d.set_item(
                "expected_error",
                rows(&|m| m.expected_error.clone().unwrap_or_else(|| zeros.clone()))?,
            )?;
            d.set_item("noisy", rows(&|m| m.noisy.clone())?)?;
            d.set_item("warnings", warnings)?;
            Ok(d.into_any())
        }
    }
}
