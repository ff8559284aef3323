//! Transport, shared by every dimension: the budgets of a run, why it stopped, the energy
//! ledger, and the result type that every solver produces.
//!
//! The seed's operators themselves live with the scene they act on: the 1D `Propagate`,
//! `Scatter` and the merged Neumann series are in [`crate::line`].
//!
//! Runs stop at the first budget that binds ([`Budget`]) and say why ([`StopReason`]);
//! every run carries an [`EnergyLedger`] with emitted = absorbed + escaped + in flight.

use crate::response::{AsResponse, Continuous, ImpulseTrain, LayeredTrain};
use crate::scalar::{Exact, Scalar};
use crate::time::Time;
use num_traits::Zero;
use serde::{Deserialize, Serialize};
use std::borrow::Cow;
use std::sync::Arc;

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
    /// Stop before the run's estimated memory (live wavefronts, per-bounce accounts, stored
    /// terms and their report text) exceeds this many bytes ([`StopReason::MemoryLimit`]).
    /// The estimate is documented in [`memory`]; `None` means no limit.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_memory: Option<u64>,
    /// Polled now and then by long runs; when it answers `true` the run stops with
    /// [`StopReason::Interrupted`] (Ctrl-C in the Python bindings). Not part of the
    /// serialised budget.
    #[serde(skip)]
    pub interrupt: Option<Interrupt>,
}

/// The default memory budget of a run: 2 GiB.
pub const DEFAULT_MAX_MEMORY: u64 = 2 << 30;

/// How runs estimate their memory against [`Budget::max_memory`].
///
/// The estimate is a deliberate over-count of what the run holds and will write, so that a
/// run stops before an allocation could fail:
/// - every live wavefront costs [`memory::LIVE_BYTES`] plus its weight's digits;
/// - every stored term costs [`memory::TERM_BYTES`] (its map entry, the converted term and
///   its report text) plus three times its weight's digits (stored, reduced, printed);
/// - every per-bounce account (absorbed, escaped, held) costs one weight per element and
///   bounce level reached.
///
/// An exact weight at bounce level k has at most bits(D0) + k·bits(D) bits (see the
/// engine's arithmetic); an `f64` weight has none beyond its fixed size.
pub mod memory {
    /// Estimated bytes of one live wavefront, beyond its weight's digits.
    pub const LIVE_BYTES: u64 = 128;
    /// Estimated bytes of one stored term (map entry, converted term, report text), beyond
    /// its weight's digits.
    pub const TERM_BYTES: u64 = 512;
}

/// A request to stop a run early, polled by the engine every [`Interrupt::EVERY`] events.
///
/// # Example
/// ```
/// use std::sync::{Arc, atomic::{AtomicBool, Ordering}};
/// use tprf::{Budget, StopReason};
/// use tprf::transport::Interrupt;
/// let stop = Arc::new(AtomicBool::new(true)); // already requested: the run stops at once
/// let flag = stop.clone();
/// let budget = Budget::new().with_interrupt(Interrupt::new(move || flag.load(Ordering::Relaxed)));
/// let world = tprf::builtin::world("seed-two-walls").unwrap(); // an endless series
/// let r = tprf::line::render::<f64>(&world, &budget).unwrap();
/// assert_eq!(r.stop.reason, StopReason::Interrupted);
/// stop.store(false, Ordering::Relaxed);
/// let r = tprf::line::render::<f64>(&world, &budget.clone().with_max_bounces(8)).unwrap();
/// assert_eq!(r.stop.reason, StopReason::BounceLimit);
/// ```
#[derive(Clone)]
pub struct Interrupt(Arc<dyn Fn() -> bool + Send + Sync>);

impl Interrupt {
    /// How many propagation events pass between two polls.
    pub const EVERY: u64 = 4096;

    /// An interrupt that asks `check` (`true`: stop).
    pub fn new(check: impl Fn() -> bool + Send + Sync + 'static) -> Self {
        Interrupt(Arc::new(check))
    }

    /// Whether a stop is requested now.
    pub fn requested(&self) -> bool {
        (self.0)()
    }
}

impl std::fmt::Debug for Interrupt {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.write_str("Interrupt")
    }
}

/// Budgets compare by their limits: any two interrupts are equal.
impl PartialEq for Interrupt {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Default for Budget {
    fn default() -> Self {
        Self::new()
    }
}

impl Budget {
    /// The default budget: no horizon, no bounce limit, no energy threshold, at most
    /// 10⁷ events and [`DEFAULT_MAX_MEMORY`] bytes.
    pub fn new() -> Self {
        Self {
            horizon: None,
            max_bounces: None,
            energy_threshold: None,
            max_events: 10_000_000,
            max_terms: None,
            max_memory: Some(DEFAULT_MAX_MEMORY),
            interrupt: None,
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

    /// Sets the memory budget in bytes, or removes it with `None` (builder style).
    ///
    /// ```
    /// use tprf::Budget;
    /// let b = Budget::new().with_max_memory(Some(64 << 20));
    /// assert_eq!(b.max_memory, Some(67_108_864));
    /// ```
    pub fn with_max_memory(mut self, bytes: Option<u64>) -> Self {
        self.max_memory = bytes;
        self
    }

    /// Sets the interrupt check (builder style).
    pub fn with_interrupt(mut self, interrupt: Interrupt) -> Self {
        self.interrupt = Some(interrupt);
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
    /// Going on would exceed the memory budget ([`Budget::max_memory`]).
    MemoryLimit,
    /// The budget's [`Interrupt`] asked the run to stop.
    Interrupted,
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
    /// Light the run did not compute, in words (e.g. the diffuse chains of a 2D scene beyond
    /// the solver's reach); absent from reports when empty.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub omitted: Vec<String>,
}

/// An element of a scene that can absorb energy or let it leave the world.
///
/// 1D worlds have interfaces and media (cells); 2D scenes have segments and media regions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind", content = "index")]
pub enum Element {
    /// A 1D interface, by index in the world.
    Interface(usize),
    /// A medium (a 1D cell between interfaces, or a 2D region), by index.
    Medium(usize),
    /// A 2D segment, by index in the scene.
    Segment(usize),
    /// The open outside of a 2D scene (light that leaves without meeting a boundary segment).
    Outside,
}

impl std::fmt::Display for Element {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        match self {
            Element::Interface(i) => write!(f, "interfaces[{i}]"),
            Element::Medium(i) => write!(f, "media[{i}]"),
            Element::Segment(i) => write!(f, "segments[{i}]"),
            Element::Outside => f.write_str("outside"),
        }
    }
}

/// The energy booked to one element.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Account<S> {
    /// The element.
    pub element: Element,
    /// The energy.
    pub energy: S,
}

/// Where the energy went: emitted + work = absorbed + escaped + in flight.
///
/// Accounts are kept per element ([`Element`]), in the scene's order, every element listed
/// (zeros included) so that two ledgers of one scene line up.
///
/// `work` is the energy that moving elements gave to the light (negative when the light
/// did work on them, e.g. reflection from a receding mirror); it is empty for static
/// scenes, where the ledger reads emitted = absorbed + escaped + in flight.
///
/// # Example
/// ```
/// use tprf::transport::{EnergyLedger, Element};
/// let l = EnergyLedger::line(4.0, vec![1.0, 1.5], vec![0.5], vec![0.0, 0.75], 0.25);
/// assert_eq!(l.absorbed(), 3.0);
/// assert_eq!(l.absorbed_by(Element::Medium(0)), 0.5);
/// assert_eq!(l.imbalance(), 0.0); // 4 = 3 + 0.75 + 0.25
/// assert_eq!(l.by_kind_absorbed(|e| matches!(e, Element::Interface(_))), vec![1.0, 1.5]);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EnergyLedger<S> {
    /// The energy the emitters sent out.
    pub emitted: S,
    /// Absorbed by each element (interfaces absorb 1 − R − T of what arrives, media 1 − a
    /// of what crosses them).
    pub absorbed: Vec<Account<S>>,
    /// Left the world at each element (boundary interfaces, the ends of a 1D world, boundary
    /// segments, the outside).
    pub escaped: Vec<Account<S>>,
    /// Still travelling when the run stopped (including wavefronts held at the bounce limit).
    pub in_flight: S,
    /// The work done on the light by each moving element (signed; empty in static scenes).
    #[serde(default = "Vec::new", skip_serializing_if = "Vec::is_empty")]
    pub work: Vec<Account<S>>,
    /// Handed to diffuse transport at each element (2D Lambertian segments): the part of
    /// the arriving energy (ρ + τ) that a Lambertian segment scatters diffusely. The
    /// specular tracer stops there; the diffuse transport
    /// ([`crate::plane::diffuse`]) carries it on. Empty without diffuse segments.
    #[serde(default = "Vec::new", skip_serializing_if = "Vec::is_empty")]
    pub diffused: Vec<Account<S>>,
}

impl<S: Scalar> EnergyLedger<S> {
    /// The ledger of a 1D world from per-interface absorption, per-medium absorption and
    /// per-interface escape.
    pub fn line(
        emitted: S,
        absorbed_by_interface: Vec<S>,
        absorbed_by_medium: Vec<S>,
        escaped_by_interface: Vec<S>,
        in_flight: S,
    ) -> Self {
        let accounts = |v: Vec<S>, element: fn(usize) -> Element| {
            v.into_iter()
                .enumerate()
                .map(|(i, energy)| Account {
                    element: element(i),
                    energy,
                })
                .collect::<Vec<_>>()
        };
        let mut absorbed = accounts(absorbed_by_interface, Element::Interface);
        absorbed.extend(accounts(absorbed_by_medium, Element::Medium));
        EnergyLedger {
            emitted,
            absorbed,
            escaped: accounts(escaped_by_interface, Element::Interface),
            in_flight,
            work: Vec::new(),
            diffused: Vec::new(),
        }
    }

    /// All energy handed to diffuse transport.
    pub fn diffused(&self) -> S {
        sum(&self.diffused)
    }

    /// All work done on the light by moving elements (zero in static scenes).
    pub fn work(&self) -> S {
        sum(&self.work)
    }

    /// All energy absorbed.
    pub fn absorbed(&self) -> S {
        sum(&self.absorbed)
    }

    /// All energy that left the world.
    pub fn escaped(&self) -> S {
        sum(&self.escaped)
    }

    /// The energy absorbed by one element (zero if it has no account).
    pub fn absorbed_by(&self, element: Element) -> S {
        sum(self.absorbed.iter().filter(|a| a.element == element))
    }

    /// The energy that left the world at one element (zero if it has no account).
    pub fn escaped_by(&self, element: Element) -> S {
        sum(self.escaped.iter().filter(|a| a.element == element))
    }

    /// The absorbed energies of the elements `keep` selects, in ledger order.
    pub fn by_kind_absorbed(&self, keep: impl Fn(&Element) -> bool) -> Vec<S> {
        self.absorbed
            .iter()
            .filter(|a| keep(&a.element))
            .map(|a| a.energy.clone())
            .collect()
    }

    /// The escaped energies of the elements `keep` selects, in ledger order.
    pub fn by_kind_escaped(&self, keep: impl Fn(&Element) -> bool) -> Vec<S> {
        self.escaped
            .iter()
            .filter(|a| keep(&a.element))
            .map(|a| a.energy.clone())
            .collect()
    }

    /// emitted + work − absorbed − escaped − in flight − handed to diffuse transport: zero
    /// in exact mode, rounding-small in f64.
    pub fn imbalance(&self) -> S {
        self.emitted.clone() + self.work()
            - self.absorbed()
            - self.escaped()
            - self.in_flight.clone()
            - self.diffused()
    }

    /// The same ledger in `f64`.
    pub fn to_f64(&self) -> EnergyLedger<f64> {
        let f = |v: &Vec<Account<S>>| {
            v.iter()
                .map(|a| Account {
                    element: a.element,
                    energy: a.energy.to_f64(),
                })
                .collect()
        };
        EnergyLedger {
            emitted: self.emitted.to_f64(),
            absorbed: f(&self.absorbed),
            escaped: f(&self.escaped),
            in_flight: self.in_flight.to_f64(),
            work: f(&self.work),
            diffused: f(&self.diffused),
        }
    }
}

fn sum<'a, S: Scalar>(accounts: impl IntoIterator<Item = &'a Account<S>>) -> S {
    let mut total = S::zero();
    for a in accounts {
        total += &a.energy;
    }
    total
}

/// The TPRF seen by one observer (or one camera pixel): its Dirac terms with their bounce
/// counts, and its continuous terms.
///
/// `T` is the time type (rational in 1D), `W` the weight type (exact or `f64`).
#[derive(Debug, Clone, PartialEq)]
pub struct Tprf<T, W = T> {
    /// The observer's name.
    pub observer: String,
    /// The camera pixel, for observers that are cameras.
    pub pixel: Option<usize>,
    /// The Dirac terms; [`LayeredTrain::train`] gives them summed over bounce counts.
    pub terms: LayeredTrain<T, W>,
    /// The continuous terms (densities over time).
    pub continuous: Vec<Continuous>,
}

impl<T: Time, W: Scalar> Tprf<T, W> {
    /// A TPRF of Dirac terms only.
    pub fn impulses(observer: &str, terms: LayeredTrain<T, W>) -> Self {
        Tprf {
            observer: observer.to_string(),
            pixel: None,
            terms,
            continuous: Vec::new(),
        }
    }
}

impl<T: Time, W: Scalar> AsResponse for Tprf<T, W> {
    type Time = T;
    type Weight = W;
    fn impulses(&self) -> Cow<'_, ImpulseTrain<T, W>> {
        Cow::Owned(self.terms.train())
    }
    fn continuous(&self) -> &[Continuous] {
        &self.continuous
    }
}

/// The result of a run, the one result type of every solver: one TPRF per observer (or
/// pixel), the ledger and the stop.
///
/// `T` is the time type, `W` the weight type: the 1D engine gives `Render<Exact, Exact>` in
/// exact mode and `Render<Exact, f64>` in `f64` mode (exact times, float weights).
#[derive(Debug, Clone, PartialEq)]
pub struct Render<T, W = T> {
    /// The weight mode: `"exact"` or `"f64"`.
    pub mode: &'static str,
    /// The scene's dimension: 1 or 2.
    pub dimension: u8,
    /// One TPRF per observer (or pixel), in the scene's order.
    pub tprfs: Vec<Tprf<T, W>>,
    /// Where the energy went.
    pub ledger: EnergyLedger<W>,
    /// Why and when the run stopped.
    pub stop: Stop,
    /// The time quantum, when every time in the result is an integer multiple of one (1D).
    pub time_quantum: Option<Exact>,
}

impl<T: Time, W: Scalar> Render<T, W> {
    /// The TPRF of the observer called `name` (the first pixel of a camera).
    pub fn tprf(&self, name: &str) -> Option<&Tprf<T, W>> {
        self.tprfs.iter().find(|t| t.observer == name)
    }
}

/// A scene that can be rendered: what every solver (1D, 2D) implements, so that the sensor
/// and the inverse problems can work with any of them.
///
/// # Example
/// ```
/// use tprf::transport::{Budget, Renderer};
/// let world = tprf::builtin::world("seed-two-walls").unwrap();
/// let r = world.render_f64(&Budget::new().with_horizon(tprf::parse_exact("5")?))?;
/// assert_eq!(r.dimension, 1);
/// assert_eq!(r.tprfs[0].terms.train().terms()[0].weight, 1.0);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub trait Renderer: Sync {
    /// The time type of the scene's responses.
    type Time: Time;

    /// The scene's name.
    fn name(&self) -> &str;

    /// Renders with exact weights.
    fn render_exact(&self, budget: &Budget) -> Result<Render<Self::Time, Exact>, TransportError>;

    /// Renders with `f64` weights.
    fn render_f64(&self, budget: &Budget) -> Result<Render<Self::Time, f64>, TransportError>;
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
    /// The explicit wavefront tree would exceed its memory budget.
    #[error("wavefront tree: {nodes} nodes at max_bounces = {max_bounces} already reach the memory budget of {limit} bytes (--max-memory); lower max_bounces or raise the budget")]
    TreeOverMemory {
        /// The memory budget in bytes.
        limit: u64,
        /// The nodes grown when it was reached.
        nodes: usize,
        /// The bounce limit asked for.
        max_bounces: u32,
    },
    /// A configuration a solver does not handle.
    #[error("{what}: {why}")]
    Unsupported {
        /// The solver or element involved.
        what: String,
        /// Why.
        why: String,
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
