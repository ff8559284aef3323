//! Files: world JSON in, render and steady-state reports out (and back in).
//!
//! World files are [`WorldSpec`] in JSON. Numbers may be integers, `"p/q"` strings, decimal
//! strings or plain JSON numbers, all read exactly. Unknown fields are errors. Every error
//! names where it is (a JSON path, and the line and column for syntax errors) and what is
//! wrong.
//!
//! Reports are in [`report`]: the versioned render report [`RenderReport`]
//! (`tprf-render/2`, any dimension, any time type), the legacy 1D report [`RenderReportV1`]
//! (`tprf-render/1`, still written on request and read), and the steady-state report.

mod report;
pub mod solve;

pub use report::{
    steady_json, AccountReport, ContinuousEntry, DispersionReport, LedgerReport, LedgerReportV1,
    Number, ObserverReport, ObserverReportV1, RenderReport, RenderReportV1, ReportError,
    SteadyReport, TermReport, TermReportV1, TimeReport, WavelengthReport, CLOSED_FORM_LAYER_COST,
    CLOSED_FORM_TAIL_BITS, RENDER_FORMAT, RENDER_FORMAT_V1,
};

use crate::line::world::{World, WorldError, WorldSpec};
use serde::Deserialize;
use std::path::Path;

pub mod json;
pub mod output;

/// Parses and validates a world from JSON text.
///
/// # Example
/// ```
/// let world = tprf::io::parse_world(r#"{
///   "name": "one wall",
///   "interfaces": [
///     {"position": 0, "type": "virtual"},
///     {"position": "1", "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0.25}}
///   ],
///   "emitters": [{"position": "1/2", "to_right": 1}],
///   "observers": [{"name": "o", "position": "0.25", "from_right": 1}]
/// }"#).unwrap();
/// assert_eq!(world.interfaces().len(), 2);
///
/// let err = tprf::io::parse_world(r#"{"interfaces": [], "colour": "red"}"#).unwrap_err();
/// assert!(err.to_string().contains("unknown field `colour`"));
/// ```
pub fn parse_world(text: &str) -> Result<World, WorldError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let spec: WorldSpec = json::from_str(text).map_err(|e| WorldError::Parse {
        path: e.location(),
        message: e.message,
    })?;
    World::new(spec)
}

/// Reads, parses and validates a world file (at most [`json::MAX_INPUT_BYTES`]); every error
/// names the file.
pub fn load_world(path: &Path) -> Result<World, WorldError> {
    let file = path.display().to_string();
    let text = json::read_input(path).map_err(|e| WorldError::Parse {
        path: file.clone(),
        message: match e {
            json::InputError::Read { message, .. } => format!("cannot read the file: {message}"),
            other => other
                .to_string()
                .strip_prefix(&format!("{file}: "))
                .map(str::to_string)
                .unwrap_or_else(|| other.to_string()),
        },
    })?;
    parse_world_file(path, &text)
}

/// Parses and validates the text of the world file `path` (already read, for example with
/// [`json::read_input`]); every error names the file.
pub fn parse_world_file(path: &Path, text: &str) -> Result<World, WorldError> {
    parse_world(text).map_err(|e| WorldError::InFile {
        file: path.display().to_string(),
        error: Box::new(e),
    })
}

/// Writes `contents` to `path` under the output policy of [`output`]: atomically for a
/// regular file or a new path (nothing is half-written on failure), written through for a
/// device or FIFO, missing folders created.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    output::write(path, contents).map_err(std::io::Error::other)
}

/// Why a measurement file cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{location}: {message}")]
pub struct MeasurementError {
    /// Where: the file, then the JSON path and line and column when known.
    pub location: String,
    /// What is wrong.
    pub message: String,
}

/// The measurement file format, read strictly: the fields of a
/// [`Measurement`](crate::sensor::Measurement), plus the provenance fields that
/// `tprf measure` writes before them. Any other field is an error.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct MeasurementFile {
    #[serde(default)]
    #[allow(dead_code)]
    world: Option<String>,
    #[serde(default)]
    #[allow(dead_code)]
    observer: Option<String>,
    #[serde(default)]
    #[allow(dead_code)]
    mode: Option<String>,
    #[serde(default)]
    #[allow(dead_code)]
    stop: Option<serde::de::IgnoredAny>,
    #[serde(default)]
    #[allow(dead_code)]
    train_terms: Option<u64>,
    pulse: crate::sensor::Envelope,
    response: crate::sensor::Envelope,
    sampling: crate::sensor::Sampling,
    #[serde(with = "crate::scalar::serde_exact")]
    ambient: crate::scalar::Exact,
    noise: Vec<crate::sensor::Noise>,
    seed: u64,
    expected: Vec<f64>,
    #[serde(default)]
    expected_exact: Option<Vec<ExactText>>,
    #[serde(default)]
    expected_error: Option<Vec<f64>>,
    noisy: Vec<f64>,
    evaluations: u64,
    #[serde(default)]
    completeness: Option<crate::sensor::Completeness>,
}

/// One exact value of a list.
#[derive(Deserialize)]
#[serde(transparent)]
struct ExactText(#[serde(with = "crate::scalar::serde_exact")] crate::scalar::Exact);

/// Parses and checks a measurement document (what `tprf measure` writes as JSON): unknown
/// fields, trailing data, mismatched lengths, non-finite values and invalid envelopes,
/// sampling or noise are errors that name the field.
///
/// # Example
/// ```
/// let e = tprf::io::parse_measurement("{\"pulse\": {\"kind\": \"dirac\"}, \"colour\": 1}").unwrap_err();
/// assert!(e.to_string().contains("unknown field `colour`"), "{e}");
/// ```
pub fn parse_measurement(text: &str) -> Result<crate::sensor::Measurement, MeasurementError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let f: MeasurementFile = json::from_str(text).map_err(|e| MeasurementError {
        location: e.location(),
        message: e.message,
    })?;
    let err = |location: &str, message: String| MeasurementError {
        location: location.to_string(),
        message,
    };
    f.sampling
        .validate()
        .map_err(|e| err("sampling", e.to_string()))?;
    let n = f.sampling.len();
    for (name, len) in [("expected", f.expected.len()), ("noisy", f.noisy.len())] {
        if len != n {
            return Err(err(
                name,
                format!("{len} values for {n} samples; there must be one per sample"),
            ));
        }
    }
    if let Some(x) = &f.expected_error {
        if x.len() != n {
            return Err(err(
                "expected_error",
                format!(
                    "{} values for {n} samples; there must be one per sample",
                    x.len()
                ),
            ));
        }
        if let Some(i) = x.iter().position(|v| !v.is_finite() || *v < 0.0) {
            return Err(err(
                &format!("expected_error[{i}]"),
                format!("{} is not a finite non-negative bound", x[i]),
            ));
        }
    }
    if let Some(x) = &f.expected_exact {
        if x.len() != n {
            return Err(err(
                "expected_exact",
                format!(
                    "{} values for {n} samples; there must be one per sample",
                    x.len()
                ),
            ));
        }
    }
    for (name, values) in [("expected", &f.expected), ("noisy", &f.noisy)] {
        if let Some(i) = values.iter().position(|v| !v.is_finite()) {
            return Err(err(
                &format!("{name}[{i}]"),
                format!("{} is not a finite number", values[i]),
            ));
        }
    }
    if let Some(c) = &f.completeness {
        if c.missing_energy < crate::scalar::Exact::from_integer(0.into())
            || !c.missing_energy_f64.is_finite()
        {
            return Err(err(
                "completeness.missing_energy",
                format!(
                    "{} is not a non-negative energy",
                    crate::scalar::shorten(&crate::format_exact(&c.missing_energy))
                ),
            ));
        }
    }
    crate::sensor::Sensor::new(f.pulse.clone(), f.response.clone(), f.sampling.clone())
        .and_then(|s| s.with_ambient(f.ambient.clone()))
        .map_err(|e| err("pulse, response, ambient", e.to_string()))?;
    Ok(crate::sensor::Measurement {
        pulse: f.pulse,
        response: f.response,
        sampling: f.sampling,
        ambient: f.ambient,
        noise: f.noise,
        seed: f.seed,
        expected: f.expected,
        expected_exact: f
            .expected_exact
            .map(|v| v.into_iter().map(|q| q.0).collect()),
        expected_error: f.expected_error,
        noisy: f.noisy,
        evaluations: f.evaluations,
        completeness: f.completeness,
    })
}

/// Reads and checks a measurement file (at most [`json::MAX_INPUT_BYTES`]); errors name the
/// file.
pub fn load_measurement(path: &Path) -> Result<crate::sensor::Measurement, MeasurementError> {
    let file = path.display().to_string();
    let text = json::read_input(path).map_err(|e| MeasurementError {
        location: file.clone(),
        message: e
            .to_string()
            .strip_prefix(&format!("{file}: "))
            .map(str::to_string)
            .unwrap_or_else(|| e.to_string()),
    })?;
    parse_measurement(&text).map_err(|e| MeasurementError {
        location: format!("{file}: {}", e.location),
        message: e.message,
    })
}
