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
    let mut de = serde_json::Deserializer::from_str(text);
    let spec: WorldSpec = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        WorldError::Parse {
            path: if path == "." {
                format!("line {} column {}", inner.line(), inner.column())
            } else {
                format!("{path} (line {} column {})", inner.line(), inner.column())
            },
            message: inner.to_string(),
        }
    })?;
    World::new(spec)
}

/// Reads, parses and validates a world file.
pub fn load_world(path: &Path) -> Result<World, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|e| WorldError::Parse {
        path: path.display().to_string(),
        message: format!("cannot read the file: {e}"),
    })?;
    parse_world(&text).map_err(|e| match e {
        WorldError::Parse { path: p, message } => WorldError::Parse {
            path: format!("{}: {p}", path.display()),
            message,
        },
        other => other,
    })
}

/// Writes `contents` to `path` atomically: to a temporary file beside it, then renamed, so
/// nothing is half-written on failure.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".to_string());
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, contents)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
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
    /// The steady state given with a render is not of the rendered world.
    #[error("{field}: {value} does not match the rendered world \"{world}\", which has {expected}; pass the steady state of the same world")]
    SteadyOfAnotherWorld {
        /// The field of the steady state that differs.
        field: &'static str,
        /// Its value.
        value: String,
        /// The rendered world's name.
        world: String,
        /// What the rendered world has instead.
        expected: String,
    },
}

/// Checks that `steady` is the steady state of the world that `render` rendered: the same
/// observers (by name, in order), the same number of interfaces and media, the same
/// emitted energy.
fn check_steady<S: Scalar>(
    world: &World,
    render: &Render<S>,
    steady: &SteadyState,
) -> Result<(), ReportError> {
    let mismatch = |field, value: String, expected: String| ReportError::SteadyOfAnotherWorld {
        field,
        value,
        world: world.name().to_string(),
        expected,
    };
    let names: Vec<&str> = steady.observers.iter().map(|(n, _)| n.as_str()).collect();
    let rendered: Vec<&str> = render.tprfs.iter().map(|t| t.observer.as_str()).collect();
    if names != rendered {
        return Err(mismatch(
            "steady.observers",
            format!("{names:?}"),
            format!("observers {rendered:?}"),
        ));
    }
    let ledger = &steady.ledger;
    let (interfaces, media) = (world.interfaces().len(), world.media().len());
    if ledger.absorbed_by_interface.len() != interfaces || ledger.absorbed_by_medium.len() != media
    {
        return Err(mismatch(
            "steady.ledger",
            format!(
                "a ledger over {} interfaces and {} media",
                ledger.absorbed_by_interface.len(),
                ledger.absorbed_by_medium.len()
            ),
            format!("{interfaces} interfaces and {media} media"),
        ));
    }
    if ledger.emitted != world.emitted_energy() {
        return Err(mismatch(
            "steady.ledger.emitted",
            format_exact(&ledger.emitted),
            format!("emitted = {}", format_exact(&world.emitted_energy())),
        ));
    }
    Ok(())
}

impl RenderReport {
    /// The report of a render of `world` under `budget`; with `steady`, each observer also
    /// gets its steady-state total and the fraction of it the train holds.
    ///
    /// Errors: [`ReportError::SteadyOfAnotherWorld`] when `steady` is not the steady state
    /// of `world` (other observers, interfaces, media or emitted energy).
    pub fn new<S: Scalar>(
        world: &World,
        budget: &Budget,
        render: &Render<S>,
        steady: Option<&SteadyState>,
    ) -> Result<Self, ReportError> {
        if let Some(s) = steady {
            check_steady(world, render, s)?;
        }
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
        Ok(Self {
            format: RENDER_FORMAT.to_string(),
            world: world.name().to_string(),
            mode: S::MODE.to_string(),
            time_unit: "optical path length (c = 1)".to_string(),
            time_quantum: format_exact(&render.time_quantum),
            budget: budget.clone(),
            stop: render.stop.clone(),
            observers,
            ledger: LedgerReport::of(&render.ledger),
        })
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
