//! The version-1 formats of the 1D model: the legacy render report `tprf-render/1`
//! ([`RenderReportV1`]) and the steady state `tprf-steady/1` ([`steady_json`]).

use super::{parse_field, parse_json, steady_totals, Number, ReportError, RENDER_FORMAT_V1};
use crate::line::steady::SteadyState;
use crate::line::world::World;
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{exact_to_f64, format_exact, Exact, Scalar};
use crate::transport::{Budget, Element, EnergyLedger, Render, Stop, Tprf};
use serde::{Deserialize, Serialize};

/// One term of a TPRF in a `tprf-render/1` report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermReportV1 {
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

/// One observer's TPRF in a `tprf-render/1` report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverReportV1 {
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
    pub terms: Vec<TermReportV1>,
}

/// The energy ledger in a `tprf-render/1` report (and in `tprf-steady/1`): per-interface and
/// per-medium vectors.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LedgerReportV1 {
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

fn is_interface(e: &Element) -> bool {
    matches!(e, Element::Interface(_))
}

fn is_medium(e: &Element) -> bool {
    matches!(e, Element::Medium(_))
}

impl LedgerReportV1 {
    /// The report form of a 1D ledger.
    pub fn of<S: Scalar>(ledger: &EnergyLedger<S>) -> Self {
        let list = |v: Vec<S>| v.iter().map(Number::of).collect();
        Self {
            emitted: Number::of(&ledger.emitted),
            absorbed: Number::of(&ledger.absorbed()),
            escaped: Number::of(&ledger.escaped()),
            in_flight: Number::of(&ledger.in_flight),
            imbalance: Number::of(&ledger.imbalance()),
            absorbed_by_interface: list(ledger.by_kind_absorbed(is_interface)),
            absorbed_by_medium: list(ledger.by_kind_absorbed(is_medium)),
            escaped_by_interface: list(ledger.by_kind_escaped(is_interface)),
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
        Ok(EnergyLedger::line(
            self.emitted.value("ledger.emitted")?,
            list(&self.absorbed_by_interface, "absorbed_by_interface")?,
            list(&self.absorbed_by_medium, "absorbed_by_medium")?,
            list(&self.escaped_by_interface, "escaped_by_interface")?,
            self.in_flight.value("ledger.in_flight")?,
        ))
    }
}

/// A 1D render as `tprf-render/1` JSON, the original format (`tprf render --report-format 1`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderReportV1 {
    /// Always [`RENDER_FORMAT_V1`].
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
    pub observers: Vec<ObserverReportV1>,
    /// Where the energy went.
    pub ledger: LedgerReportV1,
}

impl RenderReportV1 {
    /// The `tprf-render/1` report of a render of `world` under `budget`; with `steady`, each
    /// observer also gets its steady-state total and the fraction of it the train holds.
    /// In `f64` mode only the `f64` values are written.
    ///
    /// Errors: a steady state of another world.
    pub fn new<S: Scalar>(
        world: &World,
        budget: &Budget,
        render: &Render<Exact, S>,
        steady: Option<&SteadyState>,
    ) -> Result<Self, ReportError> {
        let steady = steady_totals(steady, render.tprfs.iter().map(|t| t.observer.as_str()))?;
        let observers = render
            .tprfs
            .iter()
            .enumerate()
            .map(|(i, tprf)| {
                let total = tprf.terms.total_weight();
                let steady_total = steady.map(|s| &s[i].1);
                ObserverReportV1 {
                    name: tprf.observer.clone(),
                    total: Number::of(&total),
                    // In f64 mode the exact steady state is written as its f64 only.
                    steady_total: steady_total.map(|s| Number::of(&S::from_exact(s))),
                    fraction_of_steady: steady_total.and_then(|s| {
                        let s = exact_to_f64(s);
                        (s != 0.0).then(|| total.to_f64() / s)
                    }),
                    terms: tprf
                        .terms
                        .terms()
                        .iter()
                        .map(|t| TermReportV1 {
                            time: S::EXACT.then(|| format_exact(&t.time)),
                            time_f64: exact_to_f64(&t.time),
                            bounces: t.bounces,
                            weight: Number::of(&t.weight).exact,
                            weight_f64: t.weight.to_f64(),
                        })
                        .collect(),
                }
            })
            .collect();
        Ok(Self {
            format: RENDER_FORMAT_V1.to_string(),
            world: world.name().to_string(),
            mode: S::MODE.to_string(),
            time_unit: "optical path length (c = 1)".to_string(),
            time_quantum: render
                .time_quantum
                .as_ref()
                .map(format_exact)
                .unwrap_or_else(|| "1".to_string()),
            // The original format predates the memory budget and does not record it.
            budget: Budget {
                max_memory: None,
                ..budget.clone()
            },
            stop: render.stop.clone(),
            observers,
            ledger: LedgerReportV1::of(&render.ledger),
        })
    }

    /// Parses a `tprf-render/1` report from JSON.
    pub fn from_json(text: &str) -> Result<Self, ReportError> {
        let report: RenderReportV1 = parse_json(text)?;
        if report.format != RENDER_FORMAT_V1 {
            return Err(ReportError::Format {
                found: report.format,
                expected: RENDER_FORMAT_V1,
            });
        }
        Ok(report)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports always serialise")
    }

    /// The render back: identical to the one the report was made from (in the same mode;
    /// in `f64` mode the times are the `f64` values written).
    pub fn to_render<S: Scalar>(&self) -> Result<Render<Exact, S>, ReportError> {
        let mut tprfs = Vec::new();
        for (i, o) in self.observers.iter().enumerate() {
            let mut terms = Vec::with_capacity(o.terms.len());
            for (k, t) in o.terms.iter().enumerate() {
                let field = format!("observers[{i}].terms[{k}]");
                let time = match &t.time {
                    Some(text) => parse_field(&format!("{field}.time"), text)?,
                    None => {
                        Exact::from_float(t.time_f64).ok_or_else(|| ReportError::BadNumber {
                            field: format!("{field}.time_f64"),
                            message: format!("{} is not finite", t.time_f64),
                        })?
                    }
                };
                let weight = Number {
                    exact: t.weight.clone(),
                    f64: t.weight_f64,
                };
                terms.push(LayeredImpulse {
                    time,
                    bounces: t.bounces,
                    weight: weight.value(&format!("{field}.weight"))?,
                });
            }
            tprfs.push(Tprf::impulses(&o.name, LayeredTrain::from_terms(terms)));
        }
        Ok(Render {
            mode: S::MODE,
            dimension: 1,
            tprfs,
            ledger: self.ledger.to_ledger()?,
            stop: self.stop.clone(),
            time_quantum: Some(parse_field("time_quantum", &self.time_quantum)?),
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
    pub ledger: LedgerReportV1,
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
            ledger: LedgerReportV1::of(&steady.ledger),
        }
    }
}

/// A steady state as JSON: what `tprf steady` writes (`tprf-steady/1`).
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
