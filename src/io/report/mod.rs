//! Reports: renders and steady states as typed, versioned JSON, and back.
//!
//! - [`RenderReport`] (`tprf-render/2`) is the one render report of every dimension. It
//!   names its dimension; each time is written as exact text where exact (`"3/2"`, or a
//!   radical form such as `"3/2+1/4*sqrt(5)"` for certified 2D times) together with an
//!   enclosure [lo, hi] and its `f64`; weights as exact strings beside their `f64`;
//!   continuous terms as typed entries; the ledger as accounts per element.
//! - [`RenderReportV1`] (`tprf-render/1`) is the original 1D report. It is still written
//!   (`tprf render --report-format 1`) byte for byte as before, and read back.
//! - [`steady_json`] writes the 1D steady state (`tprf-steady/1`).

use crate::line::steady::SteadyState;
use crate::line::world::World;
use crate::response::{ContinuousReport, LayeredImpulse, LayeredTrain};
use crate::scalar::{exact_to_f64, format_exact, parse_exact, Exact, Scalar};
use crate::time::Time;
use crate::transport::{Account, Budget, Element, EnergyLedger, Render, Stop, Tprf};
use serde::{Deserialize, Serialize};

/// The format tag of render reports.
pub const RENDER_FORMAT: &str = "tprf-render/2";

/// The largest exact tail (in bits of its integers, see
/// [`crate::line::closed_form::Transfer::tail_cost_bits`]) [`RenderReport::with_closed_form`]
/// computes.
pub const CLOSED_FORM_TAIL_BITS: u64 = 1 << 20;

/// The largest bounce-layer computation (in rational operations, see
/// [`crate::line::closed_form::ClosedForm::bounce_layers_cost`])
/// [`RenderReport::with_closed_form`] does.
pub const CLOSED_FORM_LAYER_COST: u128 = 20_000_000;

/// The format tag of the legacy 1D render reports.
pub const RENDER_FORMAT_V1: &str = "tprf-render/1";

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
            Ok(S::from_exact(&parse_field(field, text)?))
        } else {
            Ok(S::from_f64(self.f64))
        }
    }
}

fn parse_field(field: &str, text: &str) -> Result<Exact, ReportError> {
    parse_exact(text).map_err(|e| ReportError::BadNumber {
        field: field.to_string(),
        message: e.to_string(),
    })
}

/// A time in a report: exact text where the value is exact, and always its `f64` and an
/// enclosure.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeReport {
    /// The exact value (`"3/2"`, `"3/2+1/4*sqrt(5)"`), or `null` when only enclosed.
    pub exact: Option<String>,
    /// The nearest `f64`.
    pub f64: f64,
    /// Lower bound (outward rounded).
    pub lo: f64,
    /// Upper bound (outward rounded).
    pub hi: f64,
    /// The exact algebraic description of an enclosed time (time types that have one).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub algebraic: Option<serde_json::Value>,
}

impl TimeReport {
    /// The report form of a time.
    pub fn of<T: Time>(t: &T) -> Self {
        let (lo, hi) = t.bounds();
        TimeReport {
            exact: t.exact_text(),
            f64: t.nearest_f64(),
            lo,
            hi,
            algebraic: t.description(),
        }
    }
}

/// One term of a TPRF in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TermReport {
    /// The arrival time.
    pub time: TimeReport,
    /// Bounce count (Neumann order).
    pub bounces: u32,
    /// The weight.
    pub weight: Number,
    /// Worlds with moving interfaces: the term's Doppler factor D, the product of the factors
    /// (1 − sβ)/(1 + sβ) of its reflections: its frequency (and energy per photon) relative
    /// to the emitted light; its pulse is stretched by 1/D.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub doppler: Option<Number>,
    /// Worlds with moving interfaces that emit at a wavelength: the term's wavelength λ₀/D
    /// (nm).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelength: Option<Number>,
}

/// A continuous term in a report (a typed entry; see [`ContinuousReport`]).
pub type ContinuousEntry = ContinuousReport;

/// One observer's (or pixel's) TPRF in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserverReport {
    /// The observer's name.
    pub observer: String,
    /// The camera pixel, for cameras.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pixel: Option<usize>,
    /// The wavelength (nm) of this train, in spectral reports (one train per wavelength and
    /// observer).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub wavelength: Option<Number>,
    /// What the observer's reading means (REFERENCE §12), where the scene says: `"cosine"`,
    /// `"two_sided"` or `"fluence"` with a sentence, e.g. `"cosine: one-sided cosine meter:
    /// …"` (2D scenes; 1D observers read the energy passing them).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub definition: Option<String>,
    /// Σ wᵢ of the Dirac terms.
    pub total: Number,
    /// The total mass of the continuous terms, when there are any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub continuous_total: Option<f64>,
    /// The steady-state total (the whole series), when it was computed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub steady_total: Option<Number>,
    /// total / steady_total: how much of the whole the truncated train holds.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fraction_of_steady: Option<f64>,
    /// The exact energy this observer still reads after the budget's horizon,
    /// T(1) − Σ_{t ≤ horizon} w, from the closed form's exact tail (1D renders with a
    /// horizon; see [`RenderReport::with_closed_form`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub after_horizon: Option<Number>,
    /// The exact energy of the paths with more scatterings than the bounce limit that arrive
    /// by the horizon (at any time, without one): what the bounce limit left out (1D renders
    /// with a bounce limit; from the closed form's bounce layers).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beyond_bounce_limit: Option<Number>,
    /// Pairs of terms whose order or equality could not be decided (kept apart).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub unresolved_times: usize,
    /// The Dirac terms, sorted by (time, bounces).
    pub terms: Vec<TermReport>,
    /// The continuous terms.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub continuous: Vec<ContinuousEntry>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The energy booked to one element, in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AccountReport {
    /// The element.
    pub element: Element,
    /// Its energy.
    pub energy: Number,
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
    /// emitted + work − absorbed − escaped − in flight − handed to diffuse transport
    /// (exactly 0 in exact mode).
    pub imbalance: Number,
    /// A bound on |imbalance| the render proves, where it is not exact (2D: the certified
    /// error of the beams' energies).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error_bound: Option<f64>,
    /// Absorbed by each element.
    pub absorbed_by: Vec<AccountReport>,
    /// Escaped at each element.
    pub escaped_by: Vec<AccountReport>,
    /// The work done on the light by each moving element (absent for static scenes).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub work_by: Vec<AccountReport>,
    /// Handed to diffuse transport at each Lambertian segment (absent without them); the
    /// imbalance subtracts it too.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub diffused_by: Vec<AccountReport>,
}

impl LedgerReport {
    /// The report form of a ledger.
    pub fn of<S: Scalar>(ledger: &EnergyLedger<S>) -> Self {
        let list = |v: &Vec<Account<S>>| {
            v.iter()
                .map(|a| AccountReport {
                    element: a.element,
                    energy: Number::of(&a.energy),
                })
                .collect()
        };
        Self {
            emitted: Number::of(&ledger.emitted),
            absorbed: Number::of(&ledger.absorbed()),
            escaped: Number::of(&ledger.escaped()),
            in_flight: Number::of(&ledger.in_flight),
            imbalance: Number::of(&ledger.imbalance()),
            error_bound: None,
            absorbed_by: list(&ledger.absorbed),
            escaped_by: list(&ledger.escaped),
            work_by: list(&ledger.work),
            diffused_by: list(&ledger.diffused),
        }
    }

    /// The ledger back from its report form.
    pub fn to_ledger<S: Scalar>(&self) -> Result<EnergyLedger<S>, ReportError> {
        let list = |v: &Vec<AccountReport>, name: &str| -> Result<Vec<Account<S>>, ReportError> {
            v.iter()
                .enumerate()
                .map(|(i, a)| {
                    Ok(Account {
                        element: a.element,
                        energy: a.energy.value(&format!("ledger.{name}[{i}]"))?,
                    })
                })
                .collect()
        };
        Ok(EnergyLedger {
            emitted: self.emitted.value("ledger.emitted")?,
            absorbed: list(&self.absorbed_by, "absorbed_by")?,
            escaped: list(&self.escaped_by, "escaped_by")?,
            in_flight: self.in_flight.value("ledger.in_flight")?,
            work: list(&self.work_by, "work_by")?,
            diffused: list(&self.diffused_by, "diffused_by")?,
        })
    }
}

/// A render as JSON (`tprf-render/2`): what `tprf render` writes, for any dimension.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RenderReport {
    /// Always [`RENDER_FORMAT`].
    pub format: String,
    /// The scene's dimension (1 or 2).
    pub dimension: u8,
    /// The scene's name.
    pub scene: String,
    /// The weights: `"exact"` or `"f64"`.
    pub mode: String,
    /// The kind of times ([`Time::KIND`]): `"rational"`, `"certified"`, ….
    pub time_kind: String,
    /// The unit of time.
    pub time_unit: String,
    /// Every time is an integer multiple of this (1D), or `null`.
    pub time_quantum: Option<String>,
    /// The budget the run had.
    pub budget: Budget,
    /// Why and when it stopped.
    pub stop: Stop,
    /// One TPRF per observer (or pixel).
    pub observers: Vec<ObserverReport>,
    /// Where the energy went (spectral reports: summed over the wavelengths, each of which
    /// emits the emitters' energy once).
    pub ledger: LedgerReport,
    /// Spectral reports: per wavelength, the media's indices, the stop and the ledger.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub spectral: Vec<WavelengthReport>,
}

/// One wavelength of a spectral render, in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WavelengthReport {
    /// The wavelength (nm).
    pub wavelength: Number,
    /// Whether every index was the model's exact value (false: a Sellmeier `f64`
    /// evaluation).
    pub exact_indices: bool,
    /// Per medium, the phase index n (Fresnel) and group index n_g (delays).
    pub media: Vec<DispersionReport>,
    /// Why and when this wavelength's run stopped.
    pub stop: Stop,
    /// Its ledger.
    pub ledger: LedgerReport,
    /// Worlds with moving interfaces: how many rest-frame wavelengths were rounded to `f64`
    /// (see [`crate::line::motion::MotionRender::approximate_rest_wavelengths`]; absent when
    /// none was).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub approximate_rest_wavelengths: usize,
}

/// One wavelength of a render, before it is written into a report.
struct Part<W: Scalar> {
    wavelength: Exact,
    report: RenderReport,
    dispersion: Vec<crate::line::spectral::Dispersion>,
    approximate: usize,
    render_stop: Stop,
    ledger: EnergyLedger<W>,
    time_quantum: Option<Exact>,
}

/// A medium's indices at one wavelength, in a report.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DispersionReport {
    /// The phase index.
    pub n: Number,
    /// The group index.
    pub n_g: Number,
}

/// The sum of ledgers of one scene (accounts line up element by element).
fn sum_ledgers<S: Scalar>(ledgers: &[&EnergyLedger<S>]) -> EnergyLedger<S> {
    let add = |a: &mut Vec<Account<S>>, b: &Vec<Account<S>>| {
        for acc in b {
            match a.iter_mut().find(|x| x.element == acc.element) {
                Some(x) => x.energy = x.energy.clone() + acc.energy.clone(),
                None => a.push(acc.clone()),
            }
        }
    };
    let mut total = EnergyLedger {
        emitted: S::zero(),
        absorbed: Vec::new(),
        escaped: Vec::new(),
        in_flight: S::zero(),
        work: Vec::new(),
        diffused: Vec::new(),
    };
    for l in ledgers {
        total.emitted = total.emitted.clone() + l.emitted.clone();
        total.in_flight = total.in_flight.clone() + l.in_flight.clone();
        add(&mut total.absorbed, &l.absorbed);
        add(&mut total.escaped, &l.escaped);
        add(&mut total.work, &l.work);
        add(&mut total.diffused, &l.diffused);
    }
    total
}

/// Why a report cannot be written or read back.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ReportError {
    /// Not JSON of the right shape.
    #[error("{path}: {message}")]
    Parse {
        /// Where.
        path: String,
        /// What.
        message: String,
    },
    /// Not a render report of the expected version.
    #[error("format: {found:?} is not {expected:?}")]
    Format {
        /// The format tag found.
        found: String,
        /// The format tag expected.
        expected: &'static str,
    },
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
    /// A continuous term could not be summarised (its mass did not integrate).
    #[error("{0}")]
    Continuous(String),
    /// The steady state belongs to another world (its observers do not match).
    #[error("steady state: {0}")]
    SteadyMismatch(String),
}

/// The steady totals per observer, checked against the render's observers.
fn steady_totals<'a>(
    steady: Option<&'a SteadyState>,
    names: impl Iterator<Item = &'a str> + Clone,
) -> Result<Option<&'a [(String, Exact)]>, ReportError> {
    let Some(s) = steady else { return Ok(None) };
    let count = names.clone().count();
    if s.observers.len() != count || s.observers.iter().zip(names).any(|((n, _), m)| n != m) {
        return Err(ReportError::SteadyMismatch(format!(
            "it has {} observers ({}), the render {count}; it is the steady state of another world",
            s.observers.len(),
            s.observers
                .iter()
                .map(|(n, _)| n.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )));
    }
    Ok(Some(&s.observers))
}

impl RenderReport {
    /// The report of a render of the scene `name` under `budget`; with `steady` (1D), each
    /// observer also gets its steady-state total and the fraction of it the train holds.
    ///
    /// Errors: a steady state of another world, or a continuous term whose mass does not
    /// integrate.
    pub fn new<T: Time, W: Scalar>(
        name: &str,
        budget: &Budget,
        render: &Render<T, W>,
        steady: Option<&SteadyState>,
    ) -> Result<Self, ReportError> {
        let steady = steady_totals(steady, render.tprfs.iter().map(|t| t.observer.as_str()))?;
        let mut observers = Vec::with_capacity(render.tprfs.len());
        for (i, tprf) in render.tprfs.iter().enumerate() {
            let total = tprf.terms.total_weight();
            let steady_total = steady.map(|s| &s[i].1);
            let continuous = tprf
                .continuous
                .iter()
                .map(ContinuousReport::of)
                .collect::<Result<Vec<_>, _>>()
                .map_err(|e| ReportError::Continuous(e.to_string()))?;
            let continuous_total = (!continuous.is_empty())
                .then(|| continuous.iter().map(|c| c.mass.value).sum::<f64>());
            observers.push(ObserverReport {
                observer: tprf.observer.clone(),
                pixel: tprf.pixel,
                wavelength: None,
                definition: None,
                total: Number::of(&total),
                continuous_total,
                // In f64 mode the exact steady state is written as its f64 only.
                steady_total: steady_total.map(|s| Number::of(&W::from_exact(s))),
                fraction_of_steady: steady_total.and_then(|s| {
                    let s = exact_to_f64(s);
                    (s != 0.0).then(|| total.to_f64() / s)
                }),
                after_horizon: None,
                beyond_bounce_limit: None,
                unresolved_times: tprf.terms.unresolved(),
                terms: tprf
                    .terms
                    .terms()
                    .iter()
                    .map(|t| TermReport {
                        time: TimeReport::of(&t.time),
                        bounces: t.bounces,
                        weight: Number::of(&t.weight),
                        doppler: None,
                        wavelength: None,
                    })
                    .collect(),
                continuous,
            });
        }
        Ok(Self {
            format: RENDER_FORMAT.to_string(),
            dimension: render.dimension,
            scene: name.to_string(),
            mode: W::MODE.to_string(),
            time_kind: T::KIND.to_string(),
            time_unit: "optical path length (c = 1)".to_string(),
            time_quantum: render.time_quantum.as_ref().map(format_exact),
            budget: budget.clone(),
            stop: render.stop.clone(),
            observers,
            ledger: LedgerReport::of(&render.ledger),
            spectral: Vec::new(),
        })
    }

    /// The report of a spectral render (1D): one train per wavelength and observer (each
    /// observer entry names its `wavelength`), wavelength by wavelength in the render's order;
    /// `spectral` holds each wavelength's indices, stop and ledger. The top-level ledger is
    /// their sum (every wavelength emits the emitters' energy once, so it balances as each
    /// does); the top-level stop is that of the wavelength complete for the shortest time
    /// (the first one if all are complete), with the events summed and the peak the largest.
    ///
    /// # Example
    /// ```
    /// use tprf::io::RenderReport;
    /// use tprf::line::spectral::{render_spectral, SpectralInterface, SpectralWorldSpec};
    /// use tprf::line::{Emitter, Observer};
    /// use tprf::{Budget, Exact, parse_exact as q};
    /// let world = SpectralWorldSpec::new("gap")
    ///     .interface(SpectralInterface::virtual_at(q("0")?))
    ///     .interface(SpectralInterface::virtual_at(q("2")?))
    ///     .emitter(Emitter::new(q("1/2")?, q("0")?, q("1")?))
    ///     .observer(Observer::new("o", q("3/2")?, q("1")?, q("0")?))
    ///     .build()?;
    /// let budget = Budget::new();
    /// let r = render_spectral::<Exact>(&world, &[q("450")?, q("650")?], &budget)?;
    /// let report = RenderReport::spectral("gap", &budget, &r)?;
    /// assert_eq!(report.observers.len(), 2);
    /// assert_eq!(report.observers[1].wavelength.as_ref().unwrap().exact.as_deref(), Some("650"));
    /// assert_eq!(report.ledger.emitted.exact.as_deref(), Some("2"));
    /// assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn spectral<W: Scalar>(
        name: &str,
        budget: &Budget,
        render: &crate::line::spectral::SpectralRender<W>,
    ) -> Result<Self, ReportError> {
        let mut parts = Vec::new();
        for (k, r) in render.renders.iter().enumerate() {
            parts.push(Part {
                wavelength: render.wavelengths[k].clone(),
                report: Self::new(name, budget, r, None)?,
                dispersion: render.dispersion.get(k).cloned().unwrap_or_default(),
                approximate: 0,
                render_stop: r.stop.clone(),
                ledger: r.ledger.clone(),
                time_quantum: r.time_quantum.clone(),
            });
        }
        Self::of_parts(name, budget, parts)
    }

    /// The report of a world with moving interfaces: each term carries its Doppler factor
    /// (`doppler`) and, when the world emits at a wavelength, its wavelength λ₀/D
    /// (`wavelength`); the ledger has the work of each moving interface (`work_by`).
    ///
    /// One render with `by_wavelength` false gives a plain report (no `spectral` section).
    /// Otherwise (a render per emitted wavelength, as
    /// [`crate::line::motion::render_motion_spectral`] gives) it is laid out as
    /// [`RenderReport::spectral`]: one train per wavelength and observer, a `spectral`
    /// section (media indices at the emitted wavelength for spectral worlds), the summed
    /// ledger.
    ///
    /// # Example
    /// A mirror at 1 receding at β = 1/3: its echo has D = 1/2, so 1000 nm for 500 nm light.
    /// ```
    /// use tprf::io::RenderReport;
    /// use tprf::line::motion::{render_motion, MotionWorld};
    /// use tprf::line::{Emitter, Interface, Observer, WorldSpec};
    /// use tprf::{Budget, Exact, parse_exact as q};
    /// let spec = WorldSpec::new("receding mirror")
    ///     .interface(Interface::boundary(q("-1")?))
    ///     .interface(Interface::partial(q("1")?, q("1")?, q("0")?))
    ///     .emitter(Emitter::new(q("0")?, q("0")?, q("1")?))
    ///     .observer(Observer::new("o", q("1/2")?, q("0")?, q("1")?));
    /// let world = MotionWorld::new(spec, vec![q("0")?, q("1/3")?])?.with_emitted_wavelength(q("500")?);
    /// let budget = Budget::new();
    /// let r = render_motion::<Exact>(&world, &budget)?;
    /// let report = RenderReport::motion("receding mirror", &budget, &[r], false)?;
    /// let term = &report.observers[0].terms[0];
    /// assert_eq!(term.doppler.as_ref().unwrap().exact.as_deref(), Some("1/2"));
    /// assert_eq!(term.wavelength.as_ref().unwrap().exact.as_deref(), Some("1000"));
    /// assert_eq!(report.ledger.work_by[1].energy.exact.as_deref(), Some("-1/2"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn motion<W: Scalar>(
        name: &str,
        budget: &Budget,
        renders: &[crate::line::motion::MotionRender<W>],
        by_wavelength: bool,
    ) -> Result<Self, ReportError> {
        let mut parts = Vec::new();
        for r in renders {
            let mut one = Self::new(name, budget, &r.render, None)?;
            for (o, terms) in one.observers.iter_mut().zip(&r.doppler) {
                o.terms = terms
                    .iter()
                    .map(|t| TermReport {
                        time: TimeReport::of(&t.time),
                        bounces: t.bounces,
                        weight: Number::of(&t.weight),
                        doppler: Some(Number::of(&t.doppler)),
                        wavelength: r
                            .emitted_wavelength
                            .as_ref()
                            .map(|l| Number::of(&t.wavelength(l))),
                    })
                    .collect();
            }
            if !by_wavelength && renders.len() == 1 {
                return Ok(one);
            }
            let wavelength = r
                .emitted_wavelength
                .clone()
                .ok_or_else(|| ReportError::Parse {
                    path: "emitted_wavelength".into(),
                    message: "a render per wavelength needs each render's emitted wavelength"
                        .into(),
                })?;
            parts.push(Part {
                wavelength,
                report: one,
                dispersion: r.dispersion.clone(),
                approximate: r.approximate_rest_wavelengths,
                render_stop: r.render.stop.clone(),
                ledger: r.render.ledger.clone(),
                time_quantum: r.render.time_quantum.clone(),
            });
        }
        Self::of_parts(name, budget, parts)
    }

    /// One report of the renders at several wavelengths (see [`RenderReport::spectral`]).
    fn of_parts<W: Scalar>(
        name: &str,
        budget: &Budget,
        parts: Vec<Part<W>>,
    ) -> Result<Self, ReportError> {
        let mut observers = Vec::new();
        let mut spectral = Vec::new();
        let mut stop: Option<Stop> = None;
        let (mut events, mut peak) = (0u64, 0usize);
        let quantum = parts.first().and_then(|p| p.time_quantum.clone());
        let same_quantum = parts.iter().all(|p| p.time_quantum == quantum);
        let ledgers: Vec<EnergyLedger<W>> = parts.iter().map(|p| p.ledger.clone()).collect();
        for part in parts {
            let wavelength = Number::of(&part.wavelength);
            for mut o in part.report.observers {
                o.wavelength = Some(wavelength.clone());
                observers.push(o);
            }
            let r_stop = part.render_stop;
            spectral.push(WavelengthReport {
                wavelength,
                exact_indices: part.dispersion.iter().all(|d| d.exact),
                media: part
                    .dispersion
                    .iter()
                    .map(|d| DispersionReport {
                        n: Number::of(&d.n),
                        n_g: Number::of(&d.n_g),
                    })
                    .collect(),
                stop: r_stop.clone(),
                ledger: part.report.ledger,
                approximate_rest_wavelengths: part.approximate,
            });
            events = events.saturating_add(r_stop.events);
            peak = peak.max(r_stop.peak_live_wavefronts);
            let earlier = match (&stop, &r_stop.complete_until) {
                (None, _) => true,
                (Some(s), Some(c)) => s.complete_until.as_ref().is_none_or(|b| c < b),
                (Some(_), None) => false,
            };
            if earlier {
                stop = Some(r_stop);
            }
        }
        let mut stop = stop.ok_or_else(|| ReportError::Parse {
            path: "wavelengths".into(),
            message: "a spectral render with no wavelength".into(),
        })?;
        stop.events = events;
        stop.peak_live_wavefronts = peak;
        let ledgers: Vec<&EnergyLedger<W>> = ledgers.iter().collect();
        Ok(Self {
            format: RENDER_FORMAT.to_string(),
            dimension: 1,
            scene: name.to_string(),
            mode: W::MODE.to_string(),
            time_kind: <Exact as Time>::KIND.to_string(),
            time_unit: "optical path length (c = 1)".to_string(),
            time_quantum: quantum.as_ref().filter(|_| same_quantum).map(format_exact),
            budget: budget.clone(),
            stop,
            observers,
            ledger: LedgerReport::of(&sum_ledgers(&ledgers)),
            spectral,
        })
    }

    /// Adds what the closed form of the 1D world knows exactly about the energy the train
    /// misses: each observer's [`ObserverReport::after_horizon`] (with a horizon) and
    /// [`ObserverReport::beyond_bounce_limit`] (with a bounce limit). In an exact render
    /// that is complete up to its horizon, total + after_horizon + beyond_bounce_limit is
    /// the steady total, exactly; the ledger's in-flight energy is only a bound on it.
    ///
    /// Where the closed form is not available the fields stay absent: 2D reports, worlds
    /// past the default degree limit, lossless loops (no finite total), horizons whose exact
    /// tail needs integers of more than [`CLOSED_FORM_TAIL_BITS`] bits, and bounce limits
    /// whose layers cost more than [`CLOSED_FORM_LAYER_COST`] rational operations.
    pub fn with_closed_form(mut self, world: &World, budget: &Budget) -> Self {
        use crate::line::closed_form::{ClosedForm, ClosedFormOptions, Transfer};
        if self.dimension != 1 {
            return self;
        }
        let Ok(cf) = ClosedForm::new(world, &ClosedFormOptions::default()) else {
            return self;
        };
        let affordable = |t: &Transfer, h: &Exact| {
            t.tail_cost_bits(h) <= num_bigint::BigUint::from(CLOSED_FORM_TAIL_BITS)
        };
        let layers = budget.max_bounces.and_then(|k| {
            (cf.bounce_layers_cost(k) <= CLOSED_FORM_LAYER_COST)
                .then(|| cf.bounce_layers(k).ok())
                .flatten()
        });
        for o in &mut self.observers {
            let Some(i) = cf
                .transfers()
                .iter()
                .position(|t| t.observer() == o.observer)
            else {
                continue;
            };
            let t = &cf.transfers()[i];
            if let Some(h) = &budget.horizon {
                if affordable(t, h) {
                    o.after_horizon = t.tail(h).map(|x| Number::of(&x));
                }
            }
            if let Some(layers) = &layers {
                let beyond = layers[i].beyond();
                o.beyond_bounce_limit = match &budget.horizon {
                    Some(h) if affordable(beyond, h) => Some(Number::of(&beyond.partial_sum(h))),
                    Some(_) => None,
                    None => beyond.steady().map(|x| Number::of(&x)),
                };
            }
        }
        self
    }

    /// Parses a report from JSON.
    pub fn from_json(text: &str) -> Result<Self, ReportError> {
        let report: RenderReport = parse_json(text)?;
        if report.format != RENDER_FORMAT {
            return Err(ReportError::Format {
                found: report.format,
                expected: RENDER_FORMAT,
            });
        }
        Ok(report)
    }

    /// Pretty JSON text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(self).expect("reports always serialise")
    }

    /// The render back, for reports whose times are rational (every 1D report): identical
    /// to the one the report was made from, in the same weight mode. Continuous terms are
    /// summarised in a report, not restored.
    pub fn to_render<W: Scalar>(&self) -> Result<Render<Exact, W>, ReportError> {
        let mut tprfs = Vec::new();
        for (i, o) in self.observers.iter().enumerate() {
            let mut terms = Vec::with_capacity(o.terms.len());
            for (k, t) in o.terms.iter().enumerate() {
                let field = format!("observers[{i}].terms[{k}]");
                let text = t
                    .time
                    .exact
                    .as_ref()
                    .ok_or_else(|| ReportError::MissingExact {
                        field: format!("{field}.time"),
                    })?;
                terms.push(LayeredImpulse {
                    time: parse_field(&format!("{field}.time"), text)?,
                    bounces: t.bounces,
                    weight: t.weight.value(&format!("{field}.weight"))?,
                });
            }
            let mut tprf = Tprf::impulses(&o.observer, LayeredTrain::from_terms(terms));
            tprf.pixel = o.pixel;
            tprfs.push(tprf);
        }
        Ok(Render {
            mode: W::MODE,
            dimension: self.dimension,
            tprfs,
            ledger: self.ledger.to_ledger()?,
            stop: self.stop.clone(),
            time_quantum: self
                .time_quantum
                .as_ref()
                .map(|q| parse_field("time_quantum", q))
                .transpose()?,
        })
    }
}

fn parse_json<T: serde::de::DeserializeOwned>(text: &str) -> Result<T, ReportError> {
    let mut de = serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(&mut de).map_err(|e| ReportError::Parse {
        path: e.path().to_string(),
        message: e.into_inner().to_string(),
    })
}

mod v1;
pub use v1::*;
