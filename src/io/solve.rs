//! The reports of `tprf solve range|layers|sss` as typed, serialisable structs.
//!
//! Every report carries the format tag [`SOLVE_FORMAT`] and the name of its application, so
//! a reader can tell what it holds before it reads the rest. The CLI writes exactly these
//! structs (with `serde_json`), and [`SolveReport::from_json`] reads them back.
//!
//! ```
//! use tprf::io::solve::{SolveReport, SOLVE_FORMAT};
//!
//! // A report as `tprf solve layers --exact` writes it (trimmed to its fields).
//! let text = r#"{
//!   "format": "tprf-solve/1", "application": "layers", "method": "exact peeling",
//!   "estimate": {"positions": ["1/4", "5/8"], "reflectances": ["1/3", "1/2"]},
//!   "uncertainty": "none: exact",
//!   "truth": {"positions": [0.25, 0.625], "reflectances": [0.3333333333333333, 0.5]},
//!   "recovered_world_equals_original": true, "stop": "exact"
//! }"#;
//! let report = SolveReport::from_json(text).unwrap();
//! let SolveReport::ExactLayers(r) = &report else { panic!("not an exact layers report") };
//! assert_eq!(r.format, SOLVE_FORMAT);
//! assert_eq!(r.estimate.positions, ["1/4", "5/8"]);
//! assert!(r.recovered_world_equals_original);
//! ```

use crate::inverse::layers::LayersEstimate;
use crate::inverse::matching::{MatchReport, MatchStop};
use crate::line::world::{InterfaceKind, World};
use crate::scalar::exact_to_f64;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::collections::BTreeMap;
use std::fmt;

/// The format tag of every `tprf solve` report.
pub const SOLVE_FORMAT: &str = "tprf-solve/1";

/// Parameter values by name (e.g. `{"depth": 0.75, "reflectance": 0.3}`).
pub type Named = BTreeMap<String, f64>;

/// Names values in the order of `names` (the parameters of a [`MatchReport`]).
pub fn named(names: &[&str], values: &[f64]) -> Named {
    names
        .iter()
        .zip(values)
        .map(|(n, v)| (n.to_string(), *v))
        .collect()
}

/// The application a report belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Application {
    /// Range to the first surface.
    Range,
    /// Hidden interfaces of a stack.
    Layers,
    /// Subsurface scattering of a rod.
    Sss,
    /// Velocity of a moving mirror from multi-bounce echoes.
    Velocity,
}

/// The uncertainty of a matched estimate.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Uncertainty {
    /// Cramér–Rao standard deviations (None when the Fisher information is singular).
    pub crb_std: Option<Named>,
    /// 1/√(∂²NLL/∂θᵢ²) by central differences (None when the curvature is ≤ 0).
    pub curvature_std: Option<Named>,
}

/// A likelihood slice through the estimate along one parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfileReport {
    /// The parameter.
    pub parameter: String,
    /// (θᵢ, NLL) pairs, increasing θᵢ.
    pub points: Vec<(f64, f64)>,
}

/// What a candidate match reports: the serialisable part of a [`MatchReport`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MatchSummary {
    /// The maximum-likelihood estimate by parameter name.
    pub estimate: Named,
    /// Its uncertainty.
    pub uncertainty: Uncertainty,
    /// The negative log-likelihood at the estimate.
    pub nll: f64,
    /// Why the search stopped.
    pub stop: MatchStop,
    /// Forward-model evaluations on the grid.
    pub grid_evaluations: usize,
    /// Forward-model evaluations in all.
    pub evaluations: usize,
    /// One likelihood slice per parameter.
    pub profiles: Vec<ProfileReport>,
}

impl From<&MatchReport> for MatchSummary {
    fn from(r: &MatchReport) -> Self {
        let n = |v: &Option<Vec<f64>>| v.as_ref().map(|c| named(&r.parameters, c));
        MatchSummary {
            estimate: named(&r.parameters, &r.estimate),
            uncertainty: Uncertainty {
                crb_std: n(&r.crb_std),
                curvature_std: n(&r.curvature_std),
            },
            nll: r.nll,
            stop: r.stop,
            grid_evaluations: r.grid_evaluations,
            evaluations: r.evaluations,
            profiles: r
                .profiles
                .iter()
                .map(|p| ProfileReport {
                    parameter: p.parameter.to_string(),
                    points: p.points.clone(),
                })
                .collect(),
        }
    }
}

/// The outcome of one range estimator: a depth, or why it found none.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DepthOutcome {
    /// The estimated depth.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub depth: Option<f64>,
    /// Why the estimator failed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl From<&Result<f64, String>> for DepthOutcome {
    fn from(r: &Result<f64, String>) -> Self {
        match r {
            Ok(d) => DepthOutcome {
                depth: Some(*d),
                error: None,
            },
            Err(e) => DepthOutcome {
                depth: None,
                error: Some(e.clone()),
            },
        }
    }
}

/// The three range estimators side by side.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeEstimators {
    /// Constant-fraction timing.
    pub cfd: DepthOutcome,
    /// Gaussian decomposition.
    pub gaussian_fit: DepthOutcome,
    /// Candidate matching over (depth, R).
    pub matching: DepthOutcome,
}

/// The first surface of a simulated world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeTruth {
    /// Its depth.
    pub depth: f64,
    /// The weight of its first return.
    pub reflectance: f64,
}

/// `tprf solve range`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RangeReport {
    /// [`SOLVE_FORMAT`].
    pub format: String,
    /// [`Application::Range`].
    pub application: Application,
    /// Every estimator's depth.
    pub estimators: RangeEstimators,
    /// The truth of a simulation.
    pub truth: Option<RangeTruth>,
    /// The candidate match, when it ran.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub matching: Option<MatchSummary>,
    /// The matched estimate (copied from `matching`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub estimate: Option<Named>,
    /// Its uncertainty (copied from `matching`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub uncertainty: Option<Uncertainty>,
    /// Why the match stopped (copied from `matching`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stop: Option<MatchStop>,
}

impl RangeReport {
    /// The report of the estimators, with the match's estimate, uncertainty and stop
    /// copied to the top level when there is one.
    pub fn new(
        estimators: RangeEstimators,
        truth: Option<RangeTruth>,
        matching: Option<&MatchReport>,
    ) -> Self {
        let matching = matching.map(MatchSummary::from);
        RangeReport {
            format: SOLVE_FORMAT.into(),
            application: Application::Range,
            estimators,
            truth,
            estimate: matching.as_ref().map(|m| m.estimate.clone()),
            uncertainty: matching.as_ref().map(|m| m.uncertainty.clone()),
            stop: matching.as_ref().map(|m| m.stop),
            matching,
        }
    }
}

/// Positions and reflectances of a stack, one entry per interface.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stack<V> {
    /// Interface positions.
    pub positions: Vec<V>,
    /// Reflectances from the left.
    pub reflectances: Vec<V>,
}

impl Stack<f64> {
    /// The partial interfaces of a world, in order: (position, reflectance from the left),
    /// the `truth` of a layers report of a simulated world.
    pub fn partials(world: &World) -> Self {
        let (positions, reflectances) = world
            .interfaces()
            .iter()
            .filter_map(|i| match &i.kind {
                InterfaceKind::Partial { from_left, .. } => Some((
                    exact_to_f64(&i.position),
                    exact_to_f64(&from_left.reflectance),
                )),
                _ => None,
            })
            .unzip();
        Stack {
            positions,
            reflectances,
        }
    }
}

/// The stop of an exact recovery.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ExactStop {
    /// Exact: every interface was peeled from the exact train.
    Exact,
}

/// `tprf solve layers --exact`: the stack peeled from the exact train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExactLayersReport {
    /// [`SOLVE_FORMAT`].
    pub format: String,
    /// [`Application::Layers`].
    pub application: Application,
    /// `"exact peeling"`.
    pub method: String,
    /// The recovered stack, as exact rationals ("1/4").
    pub estimate: Stack<String>,
    /// `"none: exact"`.
    pub uncertainty: String,
    /// The world's stack.
    pub truth: Stack<f64>,
    /// The recovered world is the original one, interface for interface.
    pub recovered_world_equals_original: bool,
    /// [`ExactStop::Exact`].
    pub stop: ExactStop,
}

impl ExactLayersReport {
    /// The method name of exact recoveries.
    pub const METHOD: &'static str = "exact peeling";

    /// The report of an exact recovery.
    pub fn new(estimate: Stack<String>, truth: Stack<f64>, equal: bool) -> Self {
        ExactLayersReport {
            format: SOLVE_FORMAT.into(),
            application: Application::Layers,
            method: Self::METHOD.into(),
            estimate,
            uncertainty: "none: exact".into(),
            truth,
            recovered_world_equals_original: equal,
            stop: ExactStop::Exact,
        }
    }
}

/// `tprf solve layers` from a measurement.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayersReport {
    /// [`SOLVE_FORMAT`].
    pub format: String,
    /// [`Application::Layers`].
    pub application: Application,
    /// The pipeline that produced it.
    pub method: String,
    /// The deconvolved impulses (time, weight).
    pub deconvolved_impulses: Vec<(f64, f64)>,
    /// Approximate peeling of the impulses.
    pub initial: Stack<f64>,
    /// After refinement by matching.
    pub estimate: Stack<f64>,
    /// The world's stack, when simulated.
    pub truth: Option<Stack<f64>>,
    /// estimate − truth, when the truth has as many interfaces as were recovered.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub errors: Option<Stack<f64>>,
    /// The candidate match.
    pub matching: MatchSummary,
    /// Its uncertainty (copied from `matching`).
    pub uncertainty: Uncertainty,
    /// Why the match stopped.
    pub stop: MatchStop,
}

impl LayersReport {
    /// The method name of noisy recoveries.
    pub const METHOD: &'static str = "Gaussian deconvolution, approximate peeling, matching";

    /// The report of a noisy recovery, with `errors` = estimate − truth when the truth has
    /// as many interfaces as were recovered.
    pub fn new(est: &LayersEstimate, truth: Option<Stack<f64>>) -> Self {
        let n = est.positions.len();
        let errors = truth
            .as_ref()
            .filter(|t| t.positions.len() == n)
            .map(|t| Stack {
                positions: (0..n).map(|j| est.positions[j] - t.positions[j]).collect(),
                reflectances: (0..n)
                    .map(|j| est.reflectances[j] - t.reflectances[j])
                    .collect(),
            });
        let matching = MatchSummary::from(&est.report);
        LayersReport {
            format: SOLVE_FORMAT.into(),
            application: Application::Layers,
            method: Self::METHOD.into(),
            deconvolved_impulses: est.impulses.clone(),
            initial: Stack {
                positions: est.initial_positions.clone(),
                reflectances: est.initial_reflectances.clone(),
            },
            estimate: Stack {
                positions: est.positions.clone(),
                reflectances: est.reflectances.clone(),
            },
            truth,
            errors,
            uncertainty: matching.uncertainty.clone(),
            stop: matching.stop,
            matching,
        }
    }
}

/// The truth of a subsurface simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SssTruth {
    /// Absorption μa.
    pub mu_a: f64,
    /// Scattering μb.
    pub mu_b: f64,
    /// The stated bound on the binning error of the rod's continuous term.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub binning_error_bound: Option<f64>,
    /// How the simulated world relates to the rod.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub note: Option<String>,
}

/// `tprf solve sss`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SssReport {
    /// [`SOLVE_FORMAT`].
    pub format: String,
    /// [`Application::Sss`].
    pub application: Application,
    /// The truth of a simulation.
    pub truth: Option<SssTruth>,
    /// (μa, μb) (copied from `matching`).
    pub estimate: Named,
    /// Its uncertainty.
    pub uncertainty: Uncertainty,
    /// Why the match stopped.
    pub stop: MatchStop,
    /// 1/(μa + μb) at the estimate.
    pub mean_free_path: f64,
    /// The candidate match.
    pub matching: MatchSummary,
}

impl SssReport {
    /// The report of a match over (mu_a, mu_b).
    pub fn new(truth: Option<SssTruth>, matching: &MatchReport) -> Self {
        let m = MatchSummary::from(matching);
        let total: f64 = matching.estimate.iter().take(2).sum();
        SssReport {
            format: SOLVE_FORMAT.into(),
            application: Application::Sss,
            truth,
            estimate: m.estimate.clone(),
            uncertainty: m.uncertainty.clone(),
            stop: m.stop,
            mean_free_path: 1.0 / total,
            matching: m,
        }
    }
}

/// One row of the precision table of a velocity report: the CRB standard deviations of β
/// when the first `returns` returns are used.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VelocityPrecision {
    /// Returns used (1 = the first return only).
    pub returns: usize,
    /// From the time train.
    pub crb_time: f64,
    /// From the returns' wavelengths.
    pub crb_spectral: f64,
}

/// The spectral estimate of a velocity report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpectralEstimate {
    /// The measured wavelengths of the returns used (nm).
    pub wavelengths: Vec<f64>,
    /// The matched estimate and its uncertainty.
    pub matching: MatchSummary,
}

/// The report of `tprf solve velocity`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VelocityReport {
    /// Always [`SOLVE_FORMAT`].
    pub format: String,
    /// Always `velocity`.
    pub application: Application,
    /// How β was estimated.
    pub method: String,
    /// The simulated truth, when known.
    pub truth: Option<Named>,
    /// The time-train estimate (`beta`).
    pub estimate: Named,
    /// Its uncertainty.
    pub uncertainty: Uncertainty,
    /// Why its search stopped.
    pub stop: MatchStop,
    /// Returns used by the estimates.
    pub returns_used: usize,
    /// The time-train match in full.
    pub matching: MatchSummary,
    /// The estimate from the returns' wavelengths.
    pub spectral: SpectralEstimate,
    /// CRBs of β against the number of returns used.
    pub precision: Vec<VelocityPrecision>,
}

impl VelocityReport {
    /// The method text.
    pub const METHOD: &'static str =
        "matching on the time train (sensor histogram) and on the returns' wavelengths";

    /// A report from the two matches.
    pub fn new(
        truth: Option<f64>,
        returns_used: usize,
        time: &MatchReport,
        spectral: SpectralEstimate,
        precision: Vec<VelocityPrecision>,
    ) -> Self {
        let m = MatchSummary::from(time);
        VelocityReport {
            format: SOLVE_FORMAT.into(),
            application: Application::Velocity,
            method: Self::METHOD.into(),
            truth: truth.map(|b| named(&["beta"], &[b])),
            estimate: m.estimate.clone(),
            uncertainty: m.uncertainty.clone(),
            stop: m.stop,
            returns_used,
            matching: m,
            spectral,
            precision,
        }
    }
}

/// Any `tprf solve` report.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum SolveReport {
    /// `solve range`.
    Range(RangeReport),
    /// `solve layers --exact`.
    ExactLayers(ExactLayersReport),
    /// `solve layers`.
    Layers(LayersReport),
    /// `solve sss`.
    Sss(SssReport),
    /// `tprf solve velocity`.
    Velocity(VelocityReport),
}

/// Why a solve report could not be read.
#[derive(Debug, Clone, PartialEq)]
pub struct SolveReportError(String);

impl fmt::Display for SolveReportError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for SolveReportError {}

impl SolveReport {
    /// Reads a report: checks `format`, dispatches on `application` (and, for layers, on
    /// `method`), then reads the typed struct.
    pub fn from_json(text: &str) -> Result<Self, SolveReportError> {
        let e = |m: String| SolveReportError(m);
        let v: Value =
            serde_json::from_str(text).map_err(|x| e(format!("not a JSON document: {x}")))?;
        match v.get("format").and_then(Value::as_str) {
            Some(SOLVE_FORMAT) => {}
            Some(f) => {
                return Err(e(format!(
                    "format = \"{f}\" is not supported: expected \"{SOLVE_FORMAT}\""
                )))
            }
            None => return Err(e(format!("format is missing: expected \"{SOLVE_FORMAT}\""))),
        }
        let typed = |r: Result<SolveReport, serde_json::Error>| {
            r.map_err(|x| e(format!("not a {SOLVE_FORMAT} report: {x}")))
        };
        match v.get("application").and_then(Value::as_str) {
            Some("range") => typed(serde_json::from_value(v).map(SolveReport::Range)),
            Some("sss") => typed(serde_json::from_value(v).map(SolveReport::Sss)),
            Some("velocity") => typed(serde_json::from_value(v).map(SolveReport::Velocity)),
            Some("layers") => {
                if v.get("method").and_then(Value::as_str) == Some(ExactLayersReport::METHOD) {
                    typed(serde_json::from_value(v).map(SolveReport::ExactLayers))
                } else {
                    typed(serde_json::from_value(v).map(SolveReport::Layers))
                }
            }
            Some(a) => Err(e(format!(
                "application = \"{a}\" is unknown: expected range, layers, sss or velocity"
            ))),
            None => Err(e("application is missing".into())),
        }
    }

    /// The report as pretty-printed JSON.
    pub fn to_json_pretty(&self) -> String {
        // The structs hold only maps with string keys, numbers, strings and vectors:
        // serialisation cannot fail.
        serde_json::to_string_pretty(self).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A range report written and read back is the same report, and a wrong tag is named.
    #[test]
    fn range_report_round_trips_and_rejects_other_formats() {
        let r = SolveReport::Range(RangeReport::new(
            RangeEstimators {
                cfd: (&Ok(0.5)).into(),
                gaussian_fit: (&Err("no peak".to_string())).into(),
                matching: (&Ok(0.51)).into(),
            },
            Some(RangeTruth {
                depth: 0.5,
                reflectance: 0.3,
            }),
            None,
        ));
        let text = r.to_json_pretty();
        assert_eq!(SolveReport::from_json(&text).unwrap(), r);
        let v: Value = serde_json::from_str(&text).unwrap();
        assert_eq!(v["format"], SOLVE_FORMAT);
        assert_eq!(v["estimators"]["gaussian_fit"]["error"], "no peak");
        assert!(v.get("estimate").is_none());
        let other = text.replace(SOLVE_FORMAT, "tprf-solve/9");
        let err = SolveReport::from_json(&other).unwrap_err().to_string();
        assert!(err.contains("tprf-solve/9"), "{err}");
    }
}
