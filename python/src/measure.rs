//! `measure` and `Measurement`: the sensor model, the same path as `tprf measure`.

use crate::convert::{
    detached_interruptible, error, exact_text, fraction, fractions, opt_exact, repr, to_py,
    SensorError, TprfError,
};
use crate::render::BudgetArgs;
use crate::world::World;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use pyo3::types::{PyList, PyString, PyTuple};
use serde::Serialize;
use std::path::PathBuf;
use tprf::line::render as line_render;
use tprf::sensor::{
    output, Bins, Envelope, Measurement as SensorMeasurement, Noise, OutputFormat, Sampling, Sensor,
};
use tprf::{Exact, Scalar, Stop};

/// The JSON of `tprf measure`: where the train came from, then the measurement (flattened).
/// The same fields in the same order as the command line's, so the files are identical.
#[derive(Serialize)]
struct MeasureReport<'a> {
    world: &'a str,
    observer: &'a str,
    mode: &'a str,
    stop: &'a Stop,
    train_terms: usize,
    #[serde(flatten)]
    measurement: &'a SensorMeasurement,
}

/// The JSON of `tprf measure SCENE.json` for a point observer of a 2D scene: the CLI's
/// 2D header (scene, observer, definition), then the measurement (flattened).
#[derive(Serialize)]
struct SceneMeasureReport<'a> {
    scene: &'a str,
    observer: &'a str,
    definition: &'a str,
    mode: &'a str,
    stop: &'a Stop,
    train_terms: usize,
    #[serde(flatten)]
    measurement: &'a SensorMeasurement,
}

/// Where a measurement's train came from (absent for a measurement read from a file).
#[derive(Clone)]
struct Origin {
    /// The world's (or 2D scene's) name.
    world: String,
    /// A 2D scene's observer definition (`"fluence"`, …); None for 1D worlds.
    definition: Option<&'static str>,
    observer: String,
    mode: &'static str,
    stop: Stop,
    train_terms: usize,
}

/// A simulated (or loaded) sensor measurement: the setup, the noise-free expectation and the
/// noisy samples. `measure()` makes one; `Measurement.from_json()` reads `tprf measure`'s JSON.
#[pyclass(module = "tprf._tprf", name = "Measurement", frozen)]
pub struct Measurement {
    pub inner: SensorMeasurement,
    origin: Option<Origin>,
    warnings: Vec<String>,
}

/// Parses `bins`: a `"START,WIDTH,COUNT"` string (units allowed: `0,10ps,2000`) or a
/// `(start, width, count)` tuple of numbers or strings.
pub fn parse_bins(py: Python<'_>, bins: &Bound<'_, PyAny>) -> PyResult<Bins> {
    let text = if let Ok(s) = bins.cast::<PyString>() {
        s.to_str()?.to_string()
    } else if bins.cast::<PyTuple>().is_ok() || bins.cast::<PyList>().is_ok() {
        let items: Vec<Bound<'_, PyAny>> = bins.try_iter()?.collect::<PyResult<_>>()?;
        if items.len() != 3 {
            return Err(error::<SensorError>(
                py,
                format!(
                    "bins: {} has {} entries; give (start_opl, bin_width_opl, temporal_bins)",
                    repr(bins),
                    items.len()
                ),
                Some("bins"),
            ));
        }
        let count = items[2].extract::<u64>().map_err(|_| {
            error::<SensorError>(
                py,
                format!(
                    "bins: the bin count {} must be a non-negative integer",
                    repr(&items[2])
                ),
                Some("bins"),
            )
        })?;
        format!(
            "{},{},{count}",
            exact_text(&items[0], "bins")?,
            exact_text(&items[1], "bins")?
        )
    } else {
        return Err(error::<SensorError>(
            py,
            format!(
                "bins: {} is not \"START,WIDTH,COUNT\" or (start, width, count)",
                repr(bins)
            ),
            Some("bins"),
        ));
    };
    text.parse::<Bins>()
        .map_err(|e| error::<SensorError>(py, format!("bins: {e}"), Some("bins")))
}

/// Parses an envelope spec (`"dirac"`, `"box:0.1"`, `"gaussian:50ps"`, `"exp:0.2"`).
pub fn parse_envelope(py: Python<'_>, spec: &str, field: &str) -> PyResult<Envelope> {
    spec.parse::<Envelope>()
        .map_err(|e| error::<SensorError>(py, format!("{field}: {e}"), Some(field)))
}

/// Parses noise specs (`"gaussian:0.001"`, `"shot:scale=1e5"`, …).
pub fn parse_noise(py: Python<'_>, noise: &[String]) -> PyResult<Vec<Noise>> {
    noise
        .iter()
        .enumerate()
        .map(|(i, n)| {
            n.parse::<Noise>().map_err(|e| {
                let field = format!("noise[{i}]");
                error::<SensorError>(py, format!("{field}: {e}"), Some(&field))
            })
        })
        .collect()
}

/// The index of the observer named `observer` among `names` (the first when `None`), or a
/// `SensorError` naming the `owner` (a world or scene called `owner_name`) and the names it
/// has.
pub fn observer_index(
    py: Python<'_>,
    names: &[&str],
    owner_name: &str,
    owner: &str,
    observer: Option<&str>,
) -> PyResult<usize> {
    match observer {
        None if names.is_empty() => Err(error::<SensorError>(
            py,
            format!("{owner_name}: the {owner} has no observer to measure"),
            Some("observer"),
        )),
        None => Ok(0),
        Some(name) => names.iter().position(|n| *n == name).ok_or_else(|| {
            error::<SensorError>(
                py,
                format!(
                    "observer {name}: no such observer in {owner_name}; it has {}",
                    names.join(", ")
                ),
                Some("observer"),
            )
        }),
    }
}

/// The sensor of the options, with the command line's messages.
pub fn make_sensor(
    py: Python<'_>,
    pulse: &Envelope,
    response: &Envelope,
    sampling: Sampling,
    ambient: Option<&Exact>,
    noise: &[Noise],
) -> PyResult<Sensor> {
    let mut s = Sensor::new(pulse.clone(), response.clone(), sampling).map_err(|e| {
        error::<SensorError>(
            py,
            format!("pulse {pulse}, response {response}: {e}"),
            Some("pulse"),
        )
    })?;
    if let Some(flux) = ambient {
        s = s.with_ambient(flux.clone()).map_err(|e| {
            error::<SensorError>(
                py,
                format!("ambient {}: {e}", tprf::format_exact(flux)),
                Some("ambient"),
            )
        })?;
    }
    for (i, n) in noise.iter().enumerate() {
        s = s.with_noise(n.clone()).map_err(|e| {
            let field = format!("noise[{i}]");
            error::<SensorError>(py, format!("{field}: {e}"), Some(&field))
        })?;
    }
    Ok(s)
}

fn measure_with<S: Scalar>(
    py: Python<'_>,
    world: &World,
    index: usize,
    sensor: Sensor,
    budget: tprf::Budget,
    seed: u64,
) -> PyResult<(SensorMeasurement, Origin)> {
    let w = world.inner.clone();
    let out = detached_interruptible(py, move |i| {
        let r = line_render::<S>(&w, &budget.with_interrupt(i)).map_err(|e| e.to_string())?;
        let tprf = &r.tprfs[index];
        let train = tprf.terms.train();
        let m = sensor
            .measure(&train, seed)
            .map_err(|e| format!("measuring observer {}: {e}", tprf.observer))?;
        Ok::<_, String>((
            m,
            Origin {
                world: w.name().to_string(),
                observer: tprf.observer.clone(),
                definition: None,
                mode: r.mode,
                stop: r.stop.clone(),
                train_terms: train.terms().len(),
            },
        ))
    })?;
    out.map_err(|e| error::<SensorError>(py, e, None))
}

/// Measures one observer's TPRF with a simulated sensor (see `tprf.measure`).
#[pyfunction]
#[pyo3(signature = (world, bins, pulse="dirac", response="dirac", ambient=None, noise=Vec::new(), seed=0, observer=None, horizon=None, bounces=Some(64), energy_threshold=None, max_events=10_000_000, max_terms=None, exact=true))]
#[allow(clippy::too_many_arguments)]
pub fn measure<'py>(
    py: Python<'py>,
    world: &World,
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
    exact: bool,
) -> PyResult<Measurement> {
    let bins = parse_bins(py, bins)?;
    let pulse = parse_envelope(py, pulse, "pulse")?;
    let response = parse_envelope(py, response, "response")?;
    let noise = parse_noise(py, &noise)?;
    let ambient = opt_exact(ambient, "ambient")?;
    let names: Vec<&str> = world
        .inner
        .observers()
        .iter()
        .map(|o| o.name.as_str())
        .collect();
    let index = observer_index(py, &names, world.inner.name(), "world", observer)?;
    let sensor = make_sensor(
        py,
        &pulse,
        &response,
        bins.clone().into(),
        ambient.as_ref(),
        &noise,
    )?;
    let mut budget = BudgetArgs {
        horizon,
        bounces,
        energy_threshold,
        max_events,
        max_terms,
    }
    .budget(py)?;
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
    let (m, origin) = if exact {
        measure_with::<Exact>(py, world, index, sensor, budget, seed)?
    } else {
        measure_with::<f64>(py, world, index, sensor, budget, seed)?
    };
    Ok(Measurement {
        inner: m,
        origin: Some(origin),
        warnings,
    })
}

impl Measurement {
    /// The measurement of a render's observer (the 2D path: `plane::measure_scene`).
    #[allow(clippy::too_many_arguments)]
    pub fn of_render(
        inner: SensorMeasurement,
        world: &str,
        observer: &str,
        definition: &'static str,
        mode: &'static str,
        stop: Stop,
        train_terms: usize,
        warnings: Vec<String>,
    ) -> Self {
        Measurement {
            inner,
            origin: Some(Origin {
                world: world.to_string(),
                observer: observer.to_string(),
                definition: Some(definition),
                mode,
                stop,
                train_terms,
            }),
            warnings,
        }
    }
}

fn json_err(e: impl std::fmt::Display) -> PyErr {
    pyo3::exceptions::PyRuntimeError::new_err(format!("serialising the measurement: {e}"))
}

#[pymethods]
impl Measurement {
    /// Reads a measurement from `tprf measure`'s JSON (a file path or JSON text).
    #[staticmethod]
    fn from_json(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Measurement> {
        let (text, what) = if let Ok(s) = source.cast::<PyString>() {
            let s = s.to_str()?;
            if s.trim_start().starts_with('{') {
                (s.to_string(), "the JSON text".to_string())
            } else {
                let path = PathBuf::from(s);
                (read(py, &path)?, path.display().to_string())
            }
        } else {
            let path: PathBuf = source.extract()?;
            (read(py, &path)?, path.display().to_string())
        };
        let m: SensorMeasurement = tprf::io::json::from_str(&text).map_err(|e| {
            error::<SensorError>(py, format!("{what}: not a measurement: {e}"), None)
        })?;
        Ok(Measurement {
            inner: m,
            origin: None,
            warnings: Vec::new(),
        })
    }

    /// The noise-free expected samples (ambient light included), float64.
    #[getter]
    fn expected<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.expected)
    }

    /// The noisy samples, float64.
    #[getter]
    fn noisy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.inner.noisy)
    }

    /// The exact expected samples as `Fraction`s, when the train and kernel are exact
    /// (Dirac and box envelopes), else None.
    #[getter]
    fn expected_exact<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyList>>> {
        self.inner
            .expected_exact
            .as_ref()
            .map(|v| fractions(py, v))
            .transpose()
    }

    /// A bound per sample on |true expectation − expected| when part of the response is not
    /// exact (continuous terms), else None.
    #[getter]
    fn expected_error<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.inner
            .expected_error
            .as_ref()
            .map(|v| PyArray1::from_slice(py, v))
    }

    /// The windows as a (samples, 2) float64 array of [start, end) in optical path length.
    #[getter]
    fn windows<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let rows: Vec<Vec<f64>> = self
            .inner
            .sampling
            .windows_f64()
            .into_iter()
            .map(|(a, b)| vec![a, b])
            .collect();
        PyArray2::from_vec2(py, &rows)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// (start_opl, bin_width_opl, temporal_bins) as (Fraction, Fraction, int), or None when
    /// the windows are not a uniform histogram.
    #[getter]
    fn bins<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyTuple>>> {
        match &self.inner.sampling {
            Sampling::Bins(b) => Ok(Some(PyTuple::new(
                py,
                [
                    fraction(py, b.start())?,
                    fraction(py, b.width())?,
                    b.count().into_pyobject(py)?.into_any(),
                ],
            )?)),
            Sampling::Windows(_) => Ok(None),
        }
    }

    /// The light pulse envelope, as a spec string (`"gaussian:1/20"`).
    #[getter]
    fn pulse(&self) -> String {
        self.inner.pulse.to_string()
    }

    /// The detector response, as a spec string.
    #[getter]
    fn response(&self) -> String {
        self.inner.response.to_string()
    }

    /// The ambient flux, as a `Fraction`.
    #[getter]
    fn ambient<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        fraction(py, &self.inner.ambient)
    }

    /// The noise sources, as dicts (their JSON form).
    #[getter]
    fn noise<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.inner.noise)
    }

    /// The σ of the Gaussian read noise, if there is one.
    #[getter]
    fn gaussian_sigma(&self) -> Option<f64> {
        self.inner.noise.iter().find_map(|n| match n {
            Noise::Gaussian { sigma } => Some(*sigma),
            _ => None,
        })
    }

    /// The seed of the noise.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// The world's name (None for a measurement read from a file).
    #[getter]
    fn world(&self) -> Option<String> {
        self.origin.as_ref().map(|o| o.world.clone())
    }

    /// The observer measured (None for a measurement read from a file).
    #[getter]
    fn observer(&self) -> Option<String> {
        self.origin.as_ref().map(|o| o.observer.clone())
    }

    /// `"exact"` or `"f64"`: how the train was computed (None when read from a file).
    #[getter]
    fn mode(&self) -> Option<&'static str> {
        self.origin.as_ref().map(|o| o.mode)
    }

    /// How the render stopped, as a dict (None when read from a file).
    #[getter]
    fn stop<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.origin.as_ref().map(|o| to_py(py, &o.stop)).transpose()
    }

    /// How many impulses the measured train had (None when read from a file).
    #[getter]
    fn train_terms(&self) -> Option<usize> {
        self.origin.as_ref().map(|o| o.train_terms)
    }

    /// What the command line would have printed as notes (e.g. a horizon before the last bin).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    /// The JSON `tprf measure` writes (`-o FILE.json`): the same fields, the same text (for a
    /// 2D scene's point observer, the 2D header: `scene`, `observer`, `definition`).
    fn to_json(&self) -> PyResult<String> {
        match &self.origin {
            Some(o) if o.definition.is_some() => {
                serde_json::to_string_pretty(&SceneMeasureReport {
                    scene: &o.world,
                    observer: &o.observer,
                    definition: o.definition.unwrap_or_default(),
                    mode: o.mode,
                    stop: &o.stop,
                    train_terms: o.train_terms,
                    measurement: &self.inner,
                })
                .map_err(json_err)
            }
            Some(o) => serde_json::to_string_pretty(&MeasureReport {
                world: &o.world,
                observer: &o.observer,
                mode: o.mode,
                stop: &o.stop,
                train_terms: o.train_terms,
                measurement: &self.inner,
            })
            .map_err(json_err),
            None => serde_json::to_string_pretty(&self.inner).map_err(json_err),
        }
    }

    /// Writes the measurement as `tprf measure -o PATH` would: JSON, CSV or `.npy` (from
    /// `format`, else from the extension), atomically (nothing is half-written on failure).
    #[pyo3(signature = (path, format=None))]
    fn save(&self, py: Python<'_>, path: PathBuf, format: Option<&str>) -> PyResult<()> {
        let format = match format {
            Some(f) => f.parse::<OutputFormat>().map_err(|e| {
                error::<SensorError>(py, format!("format: {e}"), Some("format"))
            })?,
            None => match path.extension().and_then(|e| e.to_str()) {
                Some(ext) => ext.parse().map_err(|_| {
                    error::<SensorError>(
                        py,
                        format!(
                            "{}: cannot tell the format from the extension {ext:?}; give format='json', 'csv' or 'npy'",
                            path.display()
                        ),
                        Some("format"),
                    )
                })?,
                None => OutputFormat::Json,
            },
        };
        let io = |e: String| pyo3::exceptions::PyOSError::new_err(e);
        match format {
            OutputFormat::Json => {
                let text = self.to_json()?;
                crate::export::check_destination(&path).map_err(io)?;
                tprf::io::write_atomic(&path, text.as_bytes())
                    .map_err(|e| io(format!("{}: cannot write: {e}", path.display())))
            }
            f => {
                crate::export::check_destination(&path).map_err(io)?;
                output::write(&self.inner, f, &path).map_err(|e| io(e.to_string()))
            }
        }
    }

    fn __len__(&self) -> usize {
        self.inner.len()
    }

    fn __repr__(&self) -> String {
        format!(
            "Measurement({} samples, pulse {}, response {}{})",
            self.inner.len(),
            self.inner.pulse,
            self.inner.response,
            match &self.origin {
                Some(o) => format!(", {} observer {}", o.world, o.observer),
                None => String::new(),
            }
        )
    }
}

fn read(py: Python<'_>, path: &std::path::Path) -> PyResult<String> {
    std::fs::read_to_string(path)
        .map_err(|e| error::<TprfError>(py, format!("{}: cannot read: {e}", path.display()), None))
}
