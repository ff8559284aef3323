//! Transport: the seed's `Propagate` and `Scatter` operators, and the Neumann series
//! R* = Σ Gᵏ R0 realised as a merged wavefront tree.
//!
//! A wavefront is a Dirac pulse of energy travelling in one direction. [`propagate`] carries
//! a wavefront that leaves a point across the cells to the next real interface (passing
//! observers and virtual interfaces, losing energy to absorbing media); [`scatter`] splits a
//! wavefront arriving at a real interface into its reflected and transmitted children. One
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
use crate::train::{LayeredImpulse, LayeredTrain};
use crate::world::{ScatteringKernel, World};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};
use rustc_hash::FxHashMap;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fmt::Debug;
use std::hash::Hash;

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

    fn index(self) -> usize {
        match self {
            Direction::Left => 0,
            Direction::Right => 1,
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
    fn zero(interfaces: usize, media: usize) -> Self {
        Self {
            emitted: S::zero(),
            absorbed_by_interface: vec![S::zero(); interfaces],
            absorbed_by_medium: vec![S::zero(); media],
            escaped_by_interface: vec![S::zero(); interfaces],
            in_flight: S::zero(),
        }
    }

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

// ---------------------------------------------------------------------------------------
// Exact time: integer ticks of a quantum, in i64 (checked) or BigInt.

/// Integer tick counts: `i64` with checked arithmetic, or `BigInt`.
trait Tick: Clone + Ord + Hash + Debug + Send + Sync {
    fn from_big(b: &BigInt) -> Option<Self>;
    fn to_big(&self) -> BigInt;
    fn plus(&self, other: &Self) -> Option<Self>;
    fn to_f64(&self) -> f64;
}

impl Tick for i64 {
    fn from_big(b: &BigInt) -> Option<Self> {
        b.to_i64()
    }
    fn to_big(&self) -> BigInt {
        BigInt::from(*self)
    }
    #[inline]
    fn plus(&self, other: &Self) -> Option<Self> {
        self.checked_add(*other)
    }
    fn to_f64(&self) -> f64 {
        *self as f64
    }
}

impl Tick for BigInt {
    fn from_big(b: &BigInt) -> Option<Self> {
        Some(b.clone())
    }
    fn to_big(&self) -> BigInt {
        self.clone()
    }
    fn plus(&self, other: &Self) -> Option<Self> {
        Some(self + other)
    }
    fn to_f64(&self) -> f64 {
        crate::scalar::exact_to_f64(&Exact::from_integer(self.clone()))
    }
}

/// The rational gcd of a set of non-negative rationals: the largest q with every x = k·q.
fn rational_gcd<'a>(values: impl IntoIterator<Item = &'a Exact>) -> Exact {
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
            let distance = index.clone() * abs(&(x - &position));
            if !sensitivity.is_zero() {
                hop.observers.push((
                    i,
                    hop.length.clone() + distance,
                    hop.factor.clone() * sensitivity.clone(),
                ));
            }
        }
        hop.length += &(index.clone() * abs(&(end.clone() - &position)));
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

fn abs(x: &Exact) -> Exact {
    if *x < Exact::zero() {
        -x.clone()
    } else {
        x.clone()
    }
}

#[derive(Debug, Clone)]
enum HopStart {
    Interface(usize),
    Point { medium: usize, position: Exact },
}

/// A hop in the run's scalar and tick types.
#[derive(Debug, Clone)]
struct Hop<S, T> {
    direction: Direction,
    target: Option<u32>,
    escape_at: Option<usize>,
    ticks: T,
    factor: S,
    absorbed: Vec<(usize, S)>,
    observers: Vec<(usize, T, S)>,
}

/// The coefficients of one real interface for one side, in the run's scalar.
#[derive(Debug, Clone)]
struct Side<S> {
    reflectance: S,
    transmittance: S,
    absorptance: S,
}

#[derive(Debug, Clone)]
enum Node<S> {
    Scatter { sides: [Side<S>; 2] },
    Escape,
}

/// Everything a run needs, converted to its scalar and tick types.
struct Prepared<S, T> {
    quantum: Exact,
    /// Per interface (only real ones are used).
    nodes: Vec<Option<Node<S>>>,
    /// hops[interface][direction]
    hops: Vec<[Option<Hop<S, T>>; 2]>,
    /// Emissions: (start ticks, hop, energy).
    emissions: Vec<(T, Hop<S, T>, S)>,
    emitted: S,
    horizon: Option<T>,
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

fn convert_hop<S: Scalar, T: Tick>(h: &ExactHop, quantum: &Exact) -> Option<Hop<S, T>> {
    let ticks = |x: &Exact| -> Option<T> {
        let k = x / quantum;
        debug_assert!(k.is_integer());
        T::from_big(&k.to_integer())
    };
    Some(Hop {
        direction: h.direction,
        target: h.target.map(|t| t as u32),
        escape_at: h.escape_at,
        ticks: ticks(&h.length)?,
        factor: S::from_exact(&h.factor),
        absorbed: h
            .absorbed
            .iter()
            .map(|(m, f)| (*m, S::from_exact(f)))
            .collect(),
        observers: h
            .observers
            .iter()
            .map(|(o, len, f)| Some((*o, ticks(len)?, S::from_exact(f))))
            .collect::<Option<Vec<_>>>()?,
    })
}

/// The time quantum of a world: the rational gcd of every optical length between
/// consecutive points (interfaces, emitters, observers) and every start time.
fn time_quantum(world: &World) -> Exact {
    let (hops, emissions) = exact_hops(world);
    let mut values: Vec<Exact> = Vec::new();
    for h in hops.iter().flatten().flatten() {
        values.push(h.length.clone());
        values.extend(h.observers.iter().map(|o| o.1.clone()));
    }
    for (_, start, h, _) in &emissions {
        values.push(abs(start));
        values.push(h.length.clone());
        values.extend(h.observers.iter().map(|o| o.1.clone()));
    }
    rational_gcd(values.iter())
}

fn prepare<S: Scalar, T: Tick>(world: &World, budget: &Budget) -> Option<Prepared<S, T>> {
    let quantum = time_quantum(world);
    let (ehops, eemissions) = exact_hops(world);
    let mut nodes = Vec::new();
    for k in world.kernels() {
        nodes.push(match k {
            ScatteringKernel::Identity => None,
            ScatteringKernel::Escape => Some(Node::Escape),
            ScatteringKernel::Scatter {
                from_left,
                from_right,
            } => {
                let side = |c: &crate::world::Coefficients| Side {
                    reflectance: S::from_exact(&c.reflectance),
                    transmittance: S::from_exact(&c.transmittance),
                    absorptance: S::from_exact(&c.absorptance()),
                };
                // sides[d] is for light travelling in direction d: travelling right means
                // arriving from the left.
                Some(Node::Scatter {
                    sides: [side(from_right), side(from_left)],
                })
            }
        });
    }
    let mut hops = Vec::new();
    for pair in &ehops {
        let mut out: [Option<Hop<S, T>>; 2] = [None, None];
        for d in 0..2 {
            if let Some(h) = &pair[d] {
                out[d] = Some(convert_hop(h, &quantum)?);
            }
        }
        hops.push(out);
    }
    let mut emissions = Vec::new();
    let mut emitted = S::zero();
    for (_, start, h, energy) in &eemissions {
        let k = start / &quantum;
        emissions.push((
            T::from_big(&k.to_integer())?,
            convert_hop(h, &quantum)?,
            S::from_exact(energy),
        ));
    }
    for e in world.emitters() {
        emitted += &S::from_exact(&e.to_left);
        emitted += &S::from_exact(&e.to_right);
    }
    let horizon = match &budget.horizon {
        Some(h) => Some(T::from_big(&(h / &quantum).floor().to_integer())?),
        None => None,
    };
    Some(Prepared {
        quantum,
        nodes,
        hops,
        emissions,
        emitted,
        horizon,
    })
}

// ---------------------------------------------------------------------------------------
// The run.

#[derive(Debug, Clone, PartialEq, Eq, Hash, PartialOrd, Ord)]
struct Key<T> {
    ticks: T,
    interface: u32,
    direction: u8,
    bounces: u32,
}

/// The state of a run: the live wavefront front, the ledger and the observers' terms.
struct Run<'a, S, T> {
    prep: &'a Prepared<S, T>,
    budget: &'a Budget,
    queue: BinaryHeap<Reverse<Key<T>>>,
    live: FxHashMap<Key<T>, S>,
    parked: S,
    any_parked: bool,
    ledger: EnergyLedger<S>,
    /// Energy already absorbed or escaped (kept only when an energy threshold is set).
    settled: S,
    track_settled: bool,
    seen: Vec<FxHashMap<(T, u32), S>>,
    terms: usize,
    events: u64,
    peak_live: usize,
}

struct Overflow;

impl<'a, S: Scalar, T: Tick> Run<'a, S, T> {
    fn new(prep: &'a Prepared<S, T>, budget: &'a Budget, world: &World) -> Self {
        let mut ledger = EnergyLedger::zero(world.interfaces().len(), world.media().len());
        ledger.emitted = prep.emitted.clone();
        Run {
            prep,
            budget,
            queue: BinaryHeap::new(),
            live: FxHashMap::default(),
            parked: S::zero(),
            any_parked: false,
            ledger,
            settled: S::zero(),
            track_settled: budget.energy_threshold.is_some(),
            seen: vec![FxHashMap::default(); world.observers().len()],
            terms: 0,
            events: 0,
            peak_live: 0,
        }
    }

    fn settle(&mut self, amount: &S) {
        if self.track_settled {
            self.settled += amount;
        }
    }

    /// `Propagate`: a wavefront of energy `weight` leaves along `hop` in `direction` at
    /// `ticks`, with `bounces` scatterings behind it. Observers on the way read it; media
    /// absorb their share; it arrives at the next real interface or leaves the world.
    fn propagate(
        &mut self,
        hop: &Hop<S, T>,
        ticks: &T,
        bounces: u32,
        weight: S,
    ) -> Result<(), Overflow> {
        for (o, offset, factor) in &hop.observers {
            let t = ticks.plus(offset).ok_or(Overflow)?;
            if self.prep.horizon.as_ref().is_some_and(|h| t > *h) {
                continue;
            }
            let contribution = weight.clone() * factor.clone();
            let map = &mut self.seen[*o];
            match map.get_mut(&(t.clone(), bounces)) {
                Some(w) => *w += &contribution,
                None => {
                    map.insert((t, bounces), contribution);
                    self.terms += 1;
                }
            }
        }
        for (m, fraction) in &hop.absorbed {
            let lost = weight.clone() * fraction.clone();
            self.ledger.absorbed_by_medium[*m] += &lost;
            self.settle(&lost);
        }
        let arriving = if hop.factor.is_one() {
            weight
        } else {
            weight * hop.factor.clone()
        };
        if arriving.is_zero() {
            return Ok(());
        }
        match hop.target {
            Some(k) => {
                let key = Key {
                    ticks: ticks.plus(&hop.ticks).ok_or(Overflow)?,
                    interface: k,
                    direction: hop.direction.index() as u8,
                    bounces,
                };
                match self.live.get_mut(&key) {
                    Some(w) => *w += &arriving,
                    None => {
                        self.live.insert(key.clone(), arriving);
                        self.queue.push(Reverse(key));
                        self.peak_live = self.peak_live.max(self.live.len());
                    }
                }
            }
            None => {
                let j = hop
                    .escape_at
                    .expect("a hop without a target leaves the world");
                self.ledger.escaped_by_interface[j] += &arriving;
                self.settle(&arriving);
            }
        }
        Ok(())
    }

    /// `Scatter`: a wavefront arriving at a real interface is split into its reflected and
    /// transmitted children (each one bounce deeper); the rest is absorbed. At a boundary
    /// interface (S = 0) it leaves the world.
    fn scatter(&mut self, key: Key<T>, weight: S) -> Result<(), Overflow> {
        let j = key.interface as usize;
        let direction = if key.direction == 0 {
            Direction::Left
        } else {
            Direction::Right
        };
        let prep = self.prep;
        match prep.nodes[j]
            .as_ref()
            .expect("only real interfaces are targets")
        {
            Node::Escape => {
                self.ledger.escaped_by_interface[j] += &weight;
                self.settle(&weight);
            }
            Node::Scatter { sides } => {
                if self.budget.max_bounces.is_some_and(|m| key.bounces >= m) {
                    self.parked += &weight;
                    self.any_parked = true;
                    return Ok(());
                }
                let side = &sides[direction.index()];
                if !side.absorptance.is_zero() {
                    let lost = weight.clone() * side.absorptance.clone();
                    self.ledger.absorbed_by_interface[j] += &lost;
                    self.settle(&lost);
                }
                let bounces = key.bounces + 1;
                let hops = &prep.hops[j];
                if !side.reflectance.is_zero() {
                    let back = direction.reversed();
                    let hop = hops[back.index()]
                        .as_ref()
                        .expect("real interfaces have hops");
                    self.propagate(
                        hop,
                        &key.ticks,
                        bounces,
                        weight.clone() * side.reflectance.clone(),
                    )?;
                }
                if !side.transmittance.is_zero() {
                    let hop = hops[direction.index()]
                        .as_ref()
                        .expect("real interfaces have hops");
                    self.propagate(
                        hop,
                        &key.ticks,
                        bounces,
                        weight * side.transmittance.clone(),
                    )?;
                }
            }
        }
        Ok(())
    }

    /// Runs the series in time order until a budget binds.
    fn run(&mut self) -> Result<StopReason, Overflow> {
        let prep = self.prep;
        for (start, hop, energy) in &prep.emissions {
            self.propagate(hop, start, 0, energy.clone())?;
        }
        let threshold = self.budget.energy_threshold.as_ref().map(S::from_exact);
        loop {
            let Some(Reverse(next)) = self.queue.peek() else {
                return Ok(if self.any_parked {
                    StopReason::BounceLimit
                } else {
                    StopReason::Exhausted
                });
            };
            if prep.horizon.as_ref().is_some_and(|h| next.ticks > *h) {
                return Ok(StopReason::Horizon);
            }
            if let Some(threshold) = &threshold {
                let in_flight = self.prep.emitted.clone() - self.settled.clone();
                if in_flight <= *threshold {
                    return Ok(StopReason::EnergyThreshold);
                }
            }
            if self.events >= self.budget.max_events {
                return Ok(StopReason::EventLimit);
            }
            if self.budget.max_terms.is_some_and(|m| self.terms >= m) {
                return Ok(StopReason::TermLimit);
            }
            let Reverse(key) = self.queue.pop().expect("peeked");
            let weight = self.live.remove(&key).expect("queued keys are live");
            self.events += 1;
            self.scatter(key, weight)?;
        }
    }
}

fn run_with<S: Scalar, T: Tick>(world: &World, budget: &Budget) -> Option<Render<S>> {
    let prep: Prepared<S, T> = prepare(world, budget)?;
    let mut run = Run::new(&prep, budget, world);
    let reason = run.run().ok()?;
    // In flight: everything still queued, plus what the bounce limit held back.
    let mut in_flight = run.parked.clone();
    for w in run.live.values() {
        in_flight += w;
    }
    run.ledger.in_flight = in_flight;
    let q = &prep.quantum;
    let q_f64 = crate::scalar::exact_to_f64(q);
    let time_of = |t: &T| -> S {
        if S::EXACT {
            S::from_exact(&(Exact::from_integer(t.to_big()) * q))
        } else {
            S::from_f64(t.to_f64() * q_f64)
        }
    };
    let complete_until = match reason {
        StopReason::Exhausted | StopReason::BounceLimit => None,
        StopReason::Horizon => budget.horizon.clone(),
        _ => run
            .queue
            .peek()
            .map(|Reverse(k)| Exact::from_integer(k.ticks.to_big()) * q),
    };
    let tprfs = world
        .observers()
        .iter()
        .zip(run.seen.iter())
        .map(|(o, seen)| {
            let mut terms: Vec<(T, u32, &S)> =
                seen.iter().map(|((t, b), w)| (t.clone(), *b, w)).collect();
            terms.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
            Tprf {
                observer: o.name.clone(),
                terms: LayeredTrain::from_terms(
                    terms
                        .into_iter()
                        .map(|(t, b, w)| LayeredImpulse {
                            time: time_of(&t),
                            bounces: b,
                            weight: w.clone(),
                        })
                        .collect(),
                ),
            }
        })
        .collect();
    Some(Render {
        mode: S::MODE,
        tprfs,
        ledger: run.ledger,
        stop: Stop {
            reason,
            events: run.events,
            peak_live_wavefronts: run.peak_live,
            complete_until,
        },
        time_quantum: prep.quantum.clone(),
    })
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
    if let Some(r) = run_with::<S, i64>(world, budget) {
        return Ok(r);
    }
    Ok(run_with::<S, BigInt>(world, budget).expect("arbitrary-precision ticks cannot overflow"))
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
