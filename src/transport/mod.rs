//! Transport: the seed's `Propagate` and `Scatter` operators, and the Neumann series
//! R* = Σ Gᵏ R0 realised as a merged wavefront tree.
//!
//! A wavefront is a Dirac pulse of energy travelling in one direction. `Propagate`
//! (`Run::propagate` in the engine) carries a wavefront that leaves a point across the cells
//! to the next real interface (passing observers and virtual interfaces, losing energy to
//! absorbing media); `Scatter` (`Run::scatter`) splits a wavefront arriving at a real
//! interface into its reflected and transmitted children. One
//! application of both is one application of `Global = Scatter ∘ Propagate`, and a term that
//! has been scattered k times belongs to Gᵏ R0: its *bounce count*.
//!
//! [`render`] runs the series in time order. Wavefronts that arrive at the same interface,
//! from the same side, at the same exact time and with the same bounce count are merged into
//! one, so the cost grows with the number of distinct arrival events rather than with the
//! exponential number of paths. Times are kept as exact integer multiples of a time quantum
//! (the rational gcd of every optical length in the world), in `i64` with checked arithmetic
//! that promotes to arbitrary precision on overflow, so equal times merge exactly in both
//! exact and `f64` mode.
//!
//! Runs stop at the first budget that binds ([`Budget`]) and say why ([`StopReason`]);
//! every run carries an [`EnergyLedger`] with emitted = absorbed + escaped + in flight.

use crate::scalar::{Exact, Scalar};
use crate::train::LayeredTrain;
use crate::world::{ScatteringKernel, World};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::hash::Hash;

mod engine;

/// The direction a wavefront travels along the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Towards decreasing positions.
    Left,
    /// Towards increasing positions.
    Right,
}

impl Direction {
    /// The opposite direction.
    pub fn reversed(self) -> Self {
        match self {
            Direction::Left => Direction::Right,
            Direction::Right => Direction::Left,
        }
    }
}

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

/// The rational gcd of a set of non-negative rationals: the largest q with every x = k·q.
pub(crate) fn rational_gcd<'a>(values: impl IntoIterator<Item = &'a Exact>) -> Exact {
    let mut num = BigInt::zero();
    let mut den = BigInt::one();
    for v in values {
        if v.is_zero() {
            continue;
        }
        num = num.gcd(v.numer());
        den = den.lcm(v.denom());
    }
    if num.is_zero() {
        Exact::one()
    } else {
        Exact::new(num, den)
    }
}

// ---------------------------------------------------------------------------------------
// Propagate: precomputed hops from each departure point to the next real interface.

/// A real interface is one whose kernel is not the identity.
pub(crate) fn is_real(kernel: &ScatteringKernel) -> bool {
    !matches!(kernel, ScatteringKernel::Identity)
}

/// The exact description of one `Propagate` step: a wavefront leaving a point in a direction.
#[derive(Debug, Clone)]
pub(crate) struct ExactHop {
    /// The direction of travel.
    pub(crate) direction: Direction,
    /// The real interface reached, or `None` if the wavefront leaves the world.
    pub(crate) target: Option<usize>,
    /// Where it leaves the world when `target` is `None`.
    pub(crate) escape_at: Option<usize>,
    /// The optical length travelled to the target (or to the exit).
    pub(crate) length: Exact,
    /// The fraction of the departing energy that arrives (product of media transmittances).
    pub(crate) factor: Exact,
    /// (medium, fraction of the departing energy it absorbs).
    pub(crate) absorbed: Vec<(usize, Exact)>,
    /// (observer, optical length to it, transmittance so far × the observer's sensitivity).
    pub(crate) observers: Vec<(usize, Exact, Exact)>,
}

/// Walks from `start` (an interface index or, for an emitter, a position inside medium
/// `medium`) in direction `dir` to the next real interface.
fn exact_hop(world: &World, from: HopStart, dir: Direction) -> ExactHop {
    let interfaces = world.interfaces();
    let n = interfaces.len();
    let media = world.media();
    // Index of the next interface in direction dir, and the position we start at.
    let (mut next, mut position): (Option<usize>, Exact) = match from {
        HopStart::Interface(j) => (
            match dir {
                Direction::Right => (j + 1 < n).then_some(j + 1),
                Direction::Left => j.checked_sub(1),
            },
            interfaces[j].position.clone(),
        ),
        HopStart::Point {
            medium,
            ref position,
        } => (
            Some(match dir {
                Direction::Right => medium + 1,
                Direction::Left => medium,
            }),
            position.clone(),
        ),
    };
    let mut hop = ExactHop {
        direction: dir,
        target: None,
        escape_at: None,
        length: Exact::zero(),
        factor: Exact::one(),
        absorbed: Vec::new(),
        observers: Vec::new(),
    };
    if let (None, HopStart::Interface(j)) = (next, &from) {
        hop.escape_at = Some(*j);
        return hop;
    }
    while let Some(k) = next {
        // Cross the medium between `position` and interface k.
        let medium = match dir {
            Direction::Right => k - 1,
            Direction::Left => k,
        };
        let end = interfaces[k].position.clone();
        let index = &media[medium].index;
        // Observers strictly between position and end, in order of travel.
        let mut passed: Vec<(usize, Exact)> = world
            .observers()
            .iter()
            .enumerate()
            .filter(|(_, o)| match dir {
                Direction::Right => o.position > position && o.position < end,
                Direction::Left => o.position < position && o.position > end,
            })
            .map(|(i, o)| (i, o.position.clone()))
            .collect();
        passed.sort_by(|a, b| match dir {
            Direction::Right => a.1.cmp(&b.1),
            Direction::Left => b.1.cmp(&a.1),
        });
        for (i, x) in passed {
            let observer = &world.observers()[i];
            let sensitivity = match dir {
                Direction::Right => &observer.from_left,
                Direction::Left => &observer.from_right,
            };
            let distance = index.clone() * (x - &position).abs();
            if !sensitivity.is_zero() {
                hop.observers.push((
                    i,
                    hop.length.clone() + distance,
                    hop.factor.clone() * sensitivity.clone(),
                ));
            }
        }
        hop.length += &(index.clone() * (end.clone() - &position).abs());
        let a = &media[medium].transmittance;
        if !a.is_one() {
            hop.absorbed
                .push((medium, hop.factor.clone() * (Exact::one() - a.clone())));
            hop.factor *= a;
        }
        position = end;
        if is_real(&world.kernels()[k]) {
            hop.target = Some(k);
            return hop;
        }
        // A virtual interface: pass through, or leave the world if it is the last one.
        next = match dir {
            Direction::Right => (k + 1 < n).then_some(k + 1),
            Direction::Left => k.checked_sub(1),
        };
        if next.is_none() {
            hop.escape_at = Some(k);
        }
    }
    hop
}

#[derive(Debug, Clone)]
enum HopStart {
    Interface(usize),
    Point { medium: usize, position: Exact },
}

/// The exact hops of every real interface (per direction), and of every emission
/// (emitter index, start time, hop, energy).
pub(crate) type ExactEmission = (usize, Exact, ExactHop, Exact);

/// Precomputes every `Propagate` step of a world in exact arithmetic.
pub(crate) fn exact_hops(world: &World) -> (Vec<[Option<ExactHop>; 2]>, Vec<ExactEmission>) {
    let mut hops = Vec::new();
    for (j, k) in world.kernels().iter().enumerate() {
        if is_real(k) {
            hops.push([
                Some(exact_hop(world, HopStart::Interface(j), Direction::Left)),
                Some(exact_hop(world, HopStart::Interface(j), Direction::Right)),
            ]);
        } else {
            hops.push([None, None]);
        }
    }
    let mut emissions = Vec::new();
    for (index, e) in world.emitters().iter().enumerate() {
        let medium = world
            .medium_at(&e.position)
            .expect("validated: emitters lie inside a medium");
        for (dir, energy) in [
            (Direction::Left, &e.to_left),
            (Direction::Right, &e.to_right),
        ] {
            if energy.is_zero() {
                continue;
            }
            let hop = exact_hop(
                world,
                HopStart::Point {
                    medium,
                    position: e.position.clone(),
                },
                dir,
            );
            emissions.push((index, e.start_time.clone(), hop, energy.clone()));
        }
    }
    (hops, emissions)
}

/// Renders the TPRF of every observer of `world`: the Neumann series summed in time order,
/// with merging, until a budget binds.
///
/// Times are tracked as exact integer multiples of the world's time quantum, in `i64` with
/// checked arithmetic; if a time would overflow, the run is repeated with arbitrary-precision
/// ticks (the result is the same, only slower).
///
/// # Example
/// The seed's two-wall world (REFERENCE.md §2): walls at ±1 with R = 1/2, a pulse at 0, an
/// observer at 1/2 reading right-travelling light sees 1, 1/2, 1/4, … at 1/2, 5/2, 9/2, ….
/// ```
/// use tprf::{render, Budget, Exact, WorldSpec, Interface, Emitter, Observer, parse_exact as q};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let r = render::<Exact>(&world, &Budget::new().with_horizon(q("9")?)).unwrap();
/// let train = r.tprfs[0].terms.train();
/// let times: Vec<String> = train.terms().iter().map(|t| tprf::format_exact(&t.time)).collect();
/// assert_eq!(times, ["1/2", "5/2", "9/2", "13/2", "17/2"]);
/// assert_eq!(train.terms()[2].weight, q("1/4")?);
/// assert!(r.ledger.imbalance() == Exact::from_integer(0.into())); // exact balance
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn render<S: Scalar>(world: &World, budget: &Budget) -> Result<Render<S>, TransportError> {
    check_budget(budget)?;
    Ok(engine::render(world, budget))
}

fn check_budget(budget: &Budget) -> Result<(), TransportError> {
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
