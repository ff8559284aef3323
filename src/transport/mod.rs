//! Transport, shared by every dimension: the budgets of a run, why it stopped, the energy
//! ledger, and the result type that every solver produces.
//!
//! The seed's operators themselves live with the scene they act on: the 1D `Propagate`,
//! `Scatter` and the merged Neumann series are in [`crate::line`].
//!
//! Runs stop at the first budget that binds ([`Budget`]) and say why ([`StopReason`]);
//! every run carries an [`EnergyLedger`] with emitted = absorbed + escaped + in flight.

use crate::response::LayeredTrain;
use crate::scalar::{Exact, Scalar};
use num_traits::Zero;
use serde::{Deserialize, Serialize};

/// The budgets of a run. Every field is a limit; the first that binds stops the run.
///
/// # Example
/// ```
/// use tprf::{Budget, parse_exact as q};
/// let b = Budget::new().with_horizon(q("10").unwrap()).with_max_bounces(8);
/// assert_eq!(b.max_bounces, Some(8));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Budget {
    /// Process only arrivals at times ≤ horizon; the train holds every term with τ ≤ horizon.
    #[serde(with = "crate::scalar::serde_exact::option", default)]
    pub horizon: Option<Exact>,
    /// Scatter no wavefront more than this many times (the Neumann series truncated after
    /// G^max_bounces).
    #[serde(default)]
    pub max_bounces: Option<u32>,
    /// Stop once the energy still in flight is ≤ this amount.
    #[serde(with = "crate::scalar::serde_exact::option", default)]
    pub energy_threshold: Option<Exact>,
    /// Stop after this many propagation events (arrivals processed).
    pub max_events: u64,
    /// Stop once the observers' trains hold this many terms in all.
    #[serde(default)]
    pub max_terms: Option<usize>,
}

impl Default for Budget {
    fn default() -> Self {
        Self::new()
    }
}

impl Budget {
    /// The default budget: no horizon, no bounce limit, no energy threshold, at most
    /// 10⁷ events.
    pub fn new() -> Self {
        Self {
            horizon: None,
            max_bounces: None,
            energy_threshold: None,
            max_events: 10_000_000,
            max_terms: None,
        }
    }

    /// Sets the time horizon (builder style).
    pub fn with_horizon(mut self, horizon: Exact) -> Self {
        self.horizon = Some(horizon);
        self
    }

    /// Sets the bounce limit (builder style).
    pub fn with_max_bounces(mut self, bounces: u32) -> Self {
        self.max_bounces = Some(bounces);
        self
    }

    /// Sets the remaining-energy threshold (builder style).
    pub fn with_energy_threshold(mut self, energy: Exact) -> Self {
        self.energy_threshold = Some(energy);
        self
    }

    /// Sets the event limit (builder style).
    pub fn with_max_events(mut self, events: u64) -> Self {
        self.max_events = events;
        self
    }

    /// Sets the output term limit (builder style).
    pub fn with_max_terms(mut self, terms: usize) -> Self {
        self.max_terms = Some(terms);
        self
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No energy is left in flight: the series is summed completely.
    Exhausted,
    /// The next arrival is after the time horizon.
    Horizon,
    /// Every wavefront left would exceed the bounce limit.
    BounceLimit,
    /// The energy in flight fell to the threshold.
    EnergyThreshold,
    /// The event budget ran out.
    EventLimit,
    /// The output term budget ran out.
    TermLimit,
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stop {
    /// Why it stopped.
    pub reason: StopReason,
    /// Propagation events processed: arrivals of (merged) wavefronts at real interfaces.
    pub events: u64,
    /// The largest number of wavefronts alive at once (what the run's memory follows).
    pub peak_live_wavefronts: usize,
    /// Every term before this time is final: no later event can add to it. `None` when the
    /// train is complete for all times (within the bounce limit, if any).
    #[serde(with = "crate::scalar::serde_exact::option", default)]
    pub complete_until: Option<Exact>,
}

/// Where the energy went: emitted = absorbed + escaped + in flight.
///
/// Absorption by a medium is booked when a wavefront enters it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger<S> {
    /// The energy the emitters sent out.
    pub emitted: S,
    /// Absorbed at each interface (1 − R − T of what arrived).
    pub absorbed_by_interface: Vec<S>,
    /// Absorbed in each medium (1 − a of what entered).
    pub absorbed_by_medium: Vec<S>,
    /// Left the world at each interface: at boundary interfaces, and through the first and
    /// last interfaces outwards.
    pub escaped_by_interface: Vec<S>,
    /// Still travelling when the run stopped (including wavefronts held at the bounce limit).
    pub in_flight: S,
}

impl<S: Scalar> EnergyLedger<S> {
    /// All energy absorbed, by interfaces and media.
    pub fn absorbed(&self) -> S {
        let mut total = S::zero();
        for x in self
            .absorbed_by_interface
            .iter()
            .chain(&self.absorbed_by_medium)
        {
            total += x;
        }
        total
    }

    /// All energy that left the world.
    pub fn escaped(&self) -> S {
        let mut total = S::zero();
        for x in &self.escaped_by_interface {
            total += x;
        }
        total
    }

    /// emitted − absorbed − escaped − in flight: zero in exact mode, rounding-small in f64.
    pub fn imbalance(&self) -> S {
        self.emitted.clone() - self.absorbed() - self.escaped() - self.in_flight.clone()
    }

    /// The same ledger in `f64`.
    pub fn to_f64(&self) -> EnergyLedger<f64> {
        let f = |v: &Vec<S>| v.iter().map(|x| x.to_f64()).collect();
        EnergyLedger {
            emitted: self.emitted.to_f64(),
            absorbed_by_interface: f(&self.absorbed_by_interface),
            absorbed_by_medium: f(&self.absorbed_by_medium),
            escaped_by_interface: f(&self.escaped_by_interface),
            in_flight: self.in_flight.to_f64(),
        }
    }
}

/// The TPRF seen by one observer, with every term's bounce count.
#[derive(Debug, Clone, PartialEq)]
pub struct Tprf<S> {
    /// The observer's name.
    pub observer: String,
    /// The terms; [`LayeredTrain::train`] gives the TPRF itself.
    pub terms: LayeredTrain<S>,
}

/// The result of a run: one TPRF per observer, the ledger and the stop.
#[derive(Debug, Clone, PartialEq)]
pub struct Render<S> {
    /// The scalar mode: `"exact"` or `"f64"`.
    pub mode: &'static str,
    /// One TPRF per observer, in the world's order.
    pub tprfs: Vec<Tprf<S>>,
    /// Where the energy went.
    pub ledger: EnergyLedger<S>,
    /// Why and when the run stopped.
    pub stop: Stop,
    /// The time quantum: every time in the result is an integer multiple of it.
    pub time_quantum: Exact,
}

/// Errors of transport runs.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TransportError {
    /// The explicit (unmerged) wavefront tree would exceed its node budget.
    #[error("wavefront tree: more than {limit} nodes at max_bounces = {max_bounces}; lower max_bounces or raise the node limit")]
    TreeTooLarge {
        /// The node limit.
        limit: usize,
        /// The bounce limit asked for.
        max_bounces: u32,
    },
    /// A negative horizon or threshold.
    #[error("{field}: {value} is negative; it must be ≥ 0")]
    NegativeBudget {
        /// The field.
        field: &'static str,
        /// Its value.
        value: String,
    },
}

/// Rejects negative horizons and thresholds.
pub(crate) fn check_budget(budget: &Budget) -> Result<(), TransportError> {
    if let Some(h) = &budget.horizon {
        if *h < Exact::zero() {
            return Err(TransportError::NegativeBudget {
                field: "horizon",
                value: crate::format_exact(h),
            });
        }
    }
    if let Some(e) = &budget.energy_threshold {
        if *e < Exact::zero() {
            return Err(TransportError::NegativeBudget {
                field: "energy_threshold",
                value: crate::format_exact(e),
            });
        }
    }
    Ok(())
}
