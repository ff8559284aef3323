//! Files: world JSON in, render and steady-state reports out (and back in).
//!
//! World files are [`WorldSpec`] in JSON. Numbers may be integers, `"p/q"` strings, decimal
//! strings or plain JSON numbers, all read exactly. Unknown fields are errors. Every error
//! names where it is (a JSON path, and the line and column for syntax errors) and what is
//! wrong.
//!
//! Render reports ([`RenderReport`]) hold each observer's terms with exact values as strings
//! (`"3/8"`) beside `f64` approximations, per-term bounce counts, the energy ledger and the
//! stop reason; [`RenderReport::to_render`] reads one back into an identical [`Render`].

use crate::line::steady::SteadyState;
use crate::line::world::{World, WorldError, WorldSpec};
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{format_exact, parse_exact, Scalar};
use crate::transport::{Budget, EnergyLedger, Render, Stop, Tprf};
use serde::{Deserialize, Serialize};
use std::path::Path;

pub mod json;
pub mod output;

/// The format tag of render reports.
pub const RENDER_FORMAT: &str = "tprf-render/1";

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
    parse_world(&text).map_err(|e| WorldError::InFile {
        file,
        error: Box::new(e),
    })
}

/// Writes `contents` to `path` under the output policy of [`output`]: atomically for a
/// regular file or a new path (nothing is half-written on failure), written through for a
/// device or FIFO, missing folders created.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    output::write(path, contents).map_err(std::io::Error::other)
}

/// A number in a report: its exact value as a `"p/q"` string (in exact mode) and its `f64`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Number {
    /// The exact value, when the run was exact.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exact: Option<String>,
    /// The nearest `f64`.
    pub f64: f64,
}

impl Number {
    /// The report form of a scalar.
    pub fn of<S: Scalar>(x: &S) -> Self {
        Self {
            exact: if S::EXACT {
                x.to_exact().map(|e| format_exact(&e))
            } else {
                None
            },
            f64: x.to_f64(),
        }
    }

    /// The scalar back from its report form.
    pub fn value<S: Scalar>(&self, field: &str) -> Result<S, ReportError> {
        if S::EXACT {
            let text = self
                .exact
                .as_ref()
                .ok_or_else(|| ReportError::MissingExact {
                    field: field.to_string(),
                })?;
            let x = parse_exact(text).map_err(|e| ReportError::BadNumber {
                field: field.to_string(),
                message: e.to_string(),
            })?;
            Ok(S::from_exact(&x))
        } else {
            Ok(S::from_f64(self.f64))
        }
    }
}

/// One term of a TPRF in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermReport {
    /// Exact arrival time (exact mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time: Option<String>,
    /// Arrival time as `f64`.
    pub time_f64: f64,
    /// Bounce count (Neumann order).
    pub bounces: u32,
    /// Exact weight (exact mode only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub weight: Option<String>,
    /// Weight as `f64`.
    pub weight_f64: f64,
}

/// One observer's TPRF in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverReport {
    /// The observer's name.
    pub name: String,
    /// Σ wᵢ of the terms.
    pub total: Number,
    /// The steady-state total (the whole series), when it was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_total: Option<Number>,
    /// total / steady_total: how much of the whole the truncated train holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction_of_steady: Option<f64>,
    /// The terms, sorted by (time, bounces).
    pub terms: Vec<TermReport>,
}

/// The energy ledger in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LedgerReport {
    /// Emitted energy.
    pub emitted: Number,
    /// Absorbed in all.
    pub absorbed: Number,
    /// Escaped in all.
    pub escaped: Number,
    /// In flight at the stop.
    pub in_flight: Number,
    /// emitted − absorbed − escaped − in flight (exactly 0 in exact mode).
    pub imbalance: Number,
    /// Absorbed at each interface.
    pub absorbed_by_interface: Vec<Number>,
    /// Absorbed in each medium.
    pub absorbed_by_medium: Vec<Number>,
    /// Escaped at each interface.
    pub escaped_by_interface: Vec<Number>,
}

impl LedgerReport {
    /// The report form of a ledger.
    pub fn of<S: Scalar>(ledger: &EnergyLedger<S>) -> Self {
        let list = |v: &Vec<S>| v.iter().map(Number::of).collect();
        Self {
            emitted: Number::of(&ledger.emitted),
            absorbed: Number::of(&ledger.absorbed()),
            escaped: Number::of(&ledger.escaped()),
            in_flight: Number::of(&ledger.in_flight),
            imbalance: Number::of(&ledger.imbalance()),
            absorbed_by_interface: list(&ledger.absorbed_by_interface),
            absorbed_by_medium: list(&ledger.absorbed_by_medium),
            escaped_by_interface: list(&ledger.escaped_by_interface),
        }
    }

    /// The ledger back from its report form.
    pub fn to_ledger<S: Scalar>(&self) -> Result<EnergyLedger<S>, ReportError> {
        let list = |v: &Vec<Number>, name: &str| -> Result<Vec<S>, ReportError> {
            v.iter()
                .enumerate()
                .map(|(i, n)| n.value(&format!("ledger.{name}[{i}]")))
                .collect()
        };
        Ok(EnergyLedger {
            emitted: self.emitted.value("ledger.emitted")?,
            absorbed_by_interface: list(&self.absorbed_by_interface, "absorbed_by_interface")?,
            absorbed_by_medium: list(&self.absorbed_by_medium, "absorbed_by_medium")?,
            escaped_by_interface: list(&self.escaped_by_interface, "escaped_by_interface")?,
            in_flight: self.in_flight.value("ledger.in_flight")?,
        })
    }
}

/// The steady state in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SteadyReport {
    /// Each observer's total.
    pub observers: Vec<(String, Number)>,
    /// Where all the energy ends up.
    pub ledger: LedgerReport,
}

impl SteadyReport {
    /// The report form of a steady state.
    pub fn of(steady: &SteadyState) -> Self {
        Self {
            observers: steady
                .observers
                .iter()
                .map(|(n, x)| (n.clone(), Number::of(x)))
                .collect(),
            ledger: LedgerReport::of(&steady.ledger),
        }
    }
}

/// A render as JSON: what `tprf render` writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderReport {
    /// Always [`RENDER_FORMAT`].
    pub format: String,
    /// The world's name.
    pub world: String,
    /// `"exact"` or `"f64"`.
    pub mode: String,
    /// The unit of time.
    pub time_unit: String,
    /// Every time is an integer multiple of this.
    pub time_quantum: String,
    /// The budget the run had.
    pub budget: Budget,
    /// Why and when it stopped.
    pub stop: Stop,
    /// One TPRF per observer.
    pub observers: Vec<ObserverReport>,
    /// Where the energy went.
    pub ledger: LedgerReport,
}

/// Why a report cannot be read back.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ReportError {
    /// Not JSON of the right shape.
    #[error("{path}: {message}")]
    Parse {
        /// Where.
        path: String,
        /// What.
        message: String,
    },
    /// Not a render report.
    #[error("format: {0:?} is not {RENDER_FORMAT:?}")]
    Format(String),
    /// An exact value is needed but absent (an f64-mode report read as exact).
    #[error("{field}: no exact value; this report was written in f64 mode")]
    MissingExact {
        /// The field.
        field: String,
    },
    /// A number does not parse.
    #[error("{field}: {message}")]
    BadNumber {
        /// The field.
        field: String,
        /// What.
        message: String,
    },
}

impl RenderReport {
    /// The report of a render of `world` under `budget`; with `steady`, each observer also
    /// gets its steady-state total and the fraction of it the train holds.
    pub fn new<S: Scalar>(
        world: &World,
        budget: &Budget,
        render: &Render<S>,
        steady: Option<&SteadyState>,
    ) -> Self {
        let observers = render
            .tprfs
            .iter()
            .enumerate()
            .map(|(i, tprf)| {
                let total = tprf.terms.total_weight();
                let steady_total = steady.map(|s| &s.observers[i].1);
                ObserverReport {
                    name: tprf.observer.clone(),
                    total: Number::of(&total),
                    steady_total: steady_total.map(Number::of),
                    fraction_of_steady: steady_total.and_then(|s| {
                        let s = s.to_f64();
                        (s != 0.0).then(|| total.to_f64() / s)
                    }),
                    terms: tprf
                        .terms
                        .terms()
                        .iter()
                        .map(|t| TermReport {
                            time: Number::of(&t.time).exact,
                            time_f64: t.time.to_f64(),
                            bounces: t.bounces,
                            weight: Number::of(&t.weight).exact,
                            weight_f64: t.weight.to_f64(),
                        })
                        .collect(),
                }
            })
            .collect();
        Self {
            format: RENDER_FORMAT.to_string(),
            world: world.name().to_string(),
            mode: S::MODE.to_string(),
            time_unit: "optical path length (c = 1)".to_string(),
            time_quantum: format_exact(&render.time_quantum),
            budget: budget.clone(),
            stop: render.stop.clone(),
            observers,
            ledger: LedgerReport::of(&render.ledger),
        }
    }

    /// Parses a report from JSON.
    pub fn from_json(text: &str) -> Result<Self, ReportError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let report: RenderReport = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = e.path().to_string();
            ReportError::Parse {
                path,
                message: e.into_inner().to_string(),
            }
        })?;
        if report.format != RENDER_FORMAT {
            return Err(ReportError::Format(report.format));
        }
        Ok(report)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports always serialise")
    }

    /// The render back: identical to the one the report was made from (in the same mode).
    pub fn to_render<S: Scalar>(&self) -> Result<Render<S>, ReportError> {
        let number = |exact: &Option<String>, f: f64| Number {
            exact: exact.clone(),
            f64: f,
        };
        let mut tprfs = Vec::new();
        for (i, o) in self.observers.iter().enumerate() {
            let mut terms = Vec::with_capacity(o.terms.len());
            for (k, t) in o.terms.iter().enumerate() {
                let field = format!("observers[{i}].terms[{k}]");
                terms.push(LayeredImpulse {
                    time: number(&t.time, t.time_f64).value(&format!("{field}.time"))?,
                    bounces: t.bounces,
                    weight: number(&t.weight, t.weight_f64).value(&format!("{field}.weight"))?,
                });
            }
            tprfs.push(Tprf {
                observer: o.name.clone(),
                terms: LayeredTrain::from_terms(terms),
            });
        }
        Ok(Render {
            mode: S::MODE,
            tprfs,
            ledger: self.ledger.to_ledger()?,
            stop: self.stop.clone(),
            time_quantum: parse_exact(&self.time_quantum).map_err(|e| ReportError::BadNumber {
                field: "time_quantum".to_string(),
                message: e.to_string(),
            })?,
        })
    }
}

/// A steady state as JSON: what `tprf steady` writes.
pub fn steady_json(world: &World, steady: &SteadyState) -> String {
    #[derive(Serialize)]
    struct Out<'a> {
        format: &'static str,
        world: &'a str,
        #[serde(flatten)]
        steady: SteadyReport,
    }
    serde_json::to_string_pretty(&Out {
        format: "tprf-steady/1",
        world: world.name(),
        steady: SteadyReport::of(steady),
    })
    .expect("reports always serialise")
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
    noisy: Vec<f64>,
    evaluations: u64,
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
        noisy: f.noisy,
        evaluations: f.evaluations,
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
