//! The run: the Neumann series summed in time order with merging.
//!
//! - **Plans.** Every `Propagate`/`Scatter` step is precomputed per (real interface, side of
//!   arrival): the multipliers of the reflected and transmitted children, what each child's
//!   hop gives to observers, media and the outside, and what the interface absorbs.
//! - **Arithmetic.** In f64 mode a weight is an `f64`. In exact mode a weight is a
//!   non-negative integer numerator N over the implicit denominator D0·Dᵏ, where k is the
//!   wavefront's bounce count, D0 the common denominator of the emissions and D that of every
//!   scattering multiplier. Scattering multiplies N by an integer and merging adds integers:
//!   no gcd, and `u128` with checked arithmetic that promotes to arbitrary precision. The
//!   result is converted to reduced rationals once, at the end.
//! - **Frontier.** Times are integer ticks. When every hop is short (in ticks) the live
//!   wavefronts sit in a ring of per-tick buckets (a calendar queue): O(1) insertion, and
//!   wavefronts that meet are merged when their bucket is processed (sorted by interface,
//!   side and bounce count). Otherwise (hops longer than `MAX_RING` ticks, on a fine time
//!   quantum) a binary heap with a hash map does the same.

use super::propagate::{exact_hops, Direction, ExactEmission, ExactHop};
use crate::line::world::{ScatteringKernel, World};
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::rational_gcd;
use crate::scalar::{exact_to_f64, Exact, Scalar};
use crate::transport::{Budget, EnergyLedger, Interrupt, Render, Stop, StopReason, Tprf};
use num_bigint::{BigInt, BigUint};
use num_integer::Integer;
use num_traits::{One, Signed, ToPrimitive, Zero};
use rustc_hash::FxHashMap;
use std::cell::RefCell;
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::fmt::Debug;
use std::hash::Hash;

// ---------------------------------------------------------------------------------------
// Ticks.

/// Integer tick counts: `i64` with checked arithmetic, or `BigInt`.
trait Tick: Clone + Ord + Hash + Debug + Send + Sync {
    fn from_big(b: &BigInt) -> Option<Self>;
    fn to_big(&self) -> BigInt;
    fn plus(&self, other: &Self) -> Option<Self>;
    fn as_i64(&self) -> Option<i64>;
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
    #[inline]
    fn as_i64(&self) -> Option<i64> {
        Some(*self)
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
    fn as_i64(&self) -> Option<i64> {
        None
    }
}

/// A tick count overflowed `i64`: the run is repeated with `BigInt` ticks.
struct Overflow;

/// The time quantum of a world: the rational gcd of every optical length between
/// consecutive points (interfaces, emitters, observers) and every start time.
fn time_quantum(hops: &[[Option<ExactHop>; 2]], emissions: &[ExactEmission]) -> Exact {
    let mut values: Vec<Exact> = Vec::new();
    for h in hops.iter().flatten().flatten() {
        values.push(h.length.clone());
        values.extend(h.observers.iter().map(|o| o.1.clone()));
    }
    for (_, start, h, _) in emissions {
        values.push(start.abs());
        values.push(h.length.clone());
        values.extend(h.observers.iter().map(|o| o.1.clone()));
    }
    rational_gcd(values.iter())
}

// ---------------------------------------------------------------------------------------
// Arithmetic.

/// The weight arithmetic of a run.
trait Arith {
    /// A weight, or a multiplier.
    type W: Clone + Debug;
    fn zero(&self) -> Self::W;
    /// The multiplicative identity.
    fn one(&self) -> Self::W;
    fn is_zero(&self, w: &Self::W) -> bool;
    fn mul(&self, w: &Self::W, m: &Self::W) -> Self::W;
    fn add(&self, acc: &mut Self::W, x: &Self::W);
    /// The multiplier of a scattering event (relative to the parent, one level deeper).
    fn event_multiplier(&self, x: &Exact) -> Self::W;
    /// The multiplier of an emission (relative to 1, at level 0).
    fn emission_multiplier(&self, x: &Exact) -> Self::W;
    /// The value of a weight at a level.
    fn value<S: Scalar>(&self, w: &Self::W, level: u32) -> S;
    /// Its approximate value, for threshold checks.
    fn approx(&self, w: &Self::W, level: u32) -> f64;
}

struct FloatArith;

impl Arith for FloatArith {
    type W = f64;
    #[inline]
    fn zero(&self) -> f64 {
        0.0
    }
    fn one(&self) -> f64 {
        1.0
    }
    #[inline]
    fn is_zero(&self, w: &f64) -> bool {
        *w == 0.0
    }
    #[inline]
    fn mul(&self, w: &f64, m: &f64) -> f64 {
        w * m
    }
    #[inline]
    fn add(&self, acc: &mut f64, x: &f64) {
        *acc += x
    }
    fn event_multiplier(&self, x: &Exact) -> f64 {
        exact_to_f64(x)
    }
    fn emission_multiplier(&self, x: &Exact) -> f64 {
        exact_to_f64(x)
    }
    fn value<S: Scalar>(&self, w: &f64, _level: u32) -> S {
        S::from_f64(*w)
    }
    fn approx(&self, w: &f64, _level: u32) -> f64 {
        *w
    }
}

/// Limbs of the inline wide integers.
const LIMBS: usize = 8;

/// A non-negative integer: `u128` while it fits, then up to 512 bits inline (no heap), then
/// arbitrary precision. Every operation is checked and promotes.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Num {
    Small(u128),
    Wide(Wide),
    Big(BigUint),
}

/// An inline little-endian integer of `len` 64-bit limbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Wide {
    len: usize,
    limbs: [u64; LIMBS],
}

impl Wide {
    fn from_u128(v: u128) -> Wide {
        let mut limbs = [0u64; LIMBS];
        limbs[0] = v as u64;
        limbs[1] = (v >> 64) as u64;
        Wide {
            len: if limbs[1] == 0 { 1 } else { 2 },
            limbs,
        }
    }

    /// self · m, or `None` if it needs more than `LIMBS` limbs.
    #[inline]
    fn mul_u64(&self, m: u64) -> Option<Wide> {
        let mut out = Wide {
            len: self.len,
            limbs: [0u64; LIMBS],
        };
        let mut carry: u128 = 0;
        for i in 0..self.len {
            let p = self.limbs[i] as u128 * m as u128 + carry;
            out.limbs[i] = p as u64;
            carry = p >> 64;
        }
        if carry != 0 {
            if self.len == LIMBS {
                return None;
            }
            out.limbs[self.len] = carry as u64;
            out.len += 1;
        }
        Some(out)
    }

    /// self + other, or `None` if it needs more than `LIMBS` limbs.
    #[inline]
    fn add(&self, other: &Wide) -> Option<Wide> {
        let len = self.len.max(other.len);
        let mut out = Wide {
            len,
            limbs: [0u64; LIMBS],
        };
        let mut carry = 0u64;
        for i in 0..len {
            let (a, c1) = self.limbs[i].overflowing_add(other.limbs[i]);
            let (b, c2) = a.overflowing_add(carry);
            out.limbs[i] = b;
            carry = (c1 as u64) + (c2 as u64);
        }
        if carry != 0 {
            if len == LIMBS {
                return None;
            }
            out.limbs[len] = carry;
            out.len += 1;
        }
        Some(out)
    }

    fn to_biguint(self) -> BigUint {
        let mut digits = Vec::with_capacity(self.len * 2);
        for limb in &self.limbs[..self.len] {
            digits.push(*limb as u32);
            digits.push((*limb >> 32) as u32);
        }
        BigUint::new(digits)
    }
}

impl Num {
    fn to_biguint(&self) -> BigUint {
        match self {
            Num::Small(v) => BigUint::from(*v),
            Num::Wide(w) => w.to_biguint(),
            Num::Big(b) => b.clone(),
        }
    }

    fn from_biguint(b: BigUint) -> Num {
        match b.to_u128() {
            Some(v) => Num::Small(v),
            None => Num::Big(b),
        }
    }

    fn as_wide(&self) -> Option<Wide> {
        match self {
            Num::Small(v) => Some(Wide::from_u128(*v)),
            Num::Wide(w) => Some(*w),
            Num::Big(_) => None,
        }
    }
}

/// Exact weights as integer numerators over D0·Dᵏ.
struct ExactArith {
    d0: BigUint,
    d: BigUint,
    powers: RefCell<Vec<BigUint>>,
}

impl ExactArith {
    fn denominator(&self, level: u32) -> BigUint {
        let mut powers = self.powers.borrow_mut();
        while powers.len() <= level as usize {
            let next = powers
                .last()
                .map_or_else(|| self.d0.clone(), |p| p * &self.d);
            powers.push(next);
        }
        powers[level as usize].clone()
    }

    fn integer(x: &Exact, scale: &BigUint) -> Num {
        let scaled = x * Exact::from_integer(BigInt::from(scale.clone()));
        debug_assert!(scaled.is_integer() && scaled >= Exact::zero());
        Num::from_biguint(scaled.to_integer().to_biguint().expect("non-negative"))
    }
}

impl Arith for ExactArith {
    type W = Num;
    fn zero(&self) -> Num {
        Num::Small(0)
    }
    fn one(&self) -> Num {
        Num::Small(1)
    }
    #[inline]
    fn is_zero(&self, w: &Num) -> bool {
        matches!(w, Num::Small(0))
    }
    #[inline]
    fn mul(&self, w: &Num, m: &Num) -> Num {
        if let (Num::Small(a), Num::Small(b)) = (w, m) {
            if let Some(v) = a.checked_mul(*b) {
                return Num::Small(v);
            }
        }
        if let (Some(a), Num::Small(b)) = (w.as_wide(), m) {
            if let Ok(b) = u64::try_from(*b) {
                if let Some(p) = a.mul_u64(b) {
                    return Num::Wide(p);
                }
            }
        }
        match (w, m) {
            (Num::Big(a), Num::Small(b)) => Num::Big(a * *b),
            (Num::Big(a), Num::Big(b)) => Num::Big(a * b),
            _ => Num::Big(w.to_biguint() * m.to_biguint()),
        }
    }
    #[inline]
    fn add(&self, acc: &mut Num, x: &Num) {
        if let (Num::Small(a), Num::Small(b)) = (&*acc, x) {
            if let Some(v) = a.checked_add(*b) {
                *acc = Num::Small(v);
                return;
            }
        }
        if let (Some(a), Some(b)) = (acc.as_wide(), x.as_wide()) {
            if let Some(s) = a.add(&b) {
                *acc = Num::Wide(s);
                return;
            }
        }
        match (&mut *acc, x) {
            (Num::Big(a), Num::Big(b)) => *a += b,
            (Num::Big(a), Num::Small(b)) => *a += *b,
            (Num::Big(a), Num::Wide(b)) => *a += b.to_biguint(),
            (_, Num::Big(b)) => *acc = Num::Big(b + acc.to_biguint()),
            _ => *acc = Num::Big(acc.to_biguint() + x.to_biguint()),
        }
    }
    fn event_multiplier(&self, x: &Exact) -> Num {
        Self::integer(x, &self.d)
    }
    fn emission_multiplier(&self, x: &Exact) -> Num {
        Self::integer(x, &self.d0)
    }
    fn value<S: Scalar>(&self, w: &Num, level: u32) -> S {
        let x = Exact::new(
            BigInt::from(w.to_biguint()),
            BigInt::from(self.denominator(level)),
        );
        S::from_exact(&x)
    }
    fn approx(&self, w: &Num, level: u32) -> f64 {
        exact_to_f64(&Exact::new(
            BigInt::from(w.to_biguint()),
            BigInt::from(self.denominator(level)),
        ))
    }
}

// ---------------------------------------------------------------------------------------
// Plans: Propagate and Scatter, precomputed.

/// One `Propagate` step of a child, with every multiplier relative to its parent's weight.
#[derive(Debug, Clone)]
struct ChildPlan<W, T> {
    /// (real interface, direction index) reached, with the arriving multiplier.
    target: Option<(u32, u8, W)>,
    ticks: T,
    /// (observer, tick offset, multiplier).
    observers: Vec<(usize, T, W)>,
    /// (medium, multiplier absorbed).
    media: Vec<(usize, W)>,
    /// (interface, multiplier) that leaves the world.
    escape: Option<(usize, W)>,
}

/// What happens to a wavefront arriving at a real interface from one side.
#[derive(Debug, Clone)]
enum Plan<W, T> {
    /// S = 0: it leaves the world.
    Escape,
    /// It scatters into children; `absorbed` is the interface's share.
    Scatter {
        absorbed: Option<W>,
        children: Vec<ChildPlan<W, T>>,
    },
}

/// The two plans of a real interface, by direction of travel.
type PlanPair<W, T> = [Plan<W, T>; 2];

/// Everything a run needs.
struct Prepared<A: Arith, T> {
    arith: A,
    quantum: Exact,
    /// plans[interface][direction of travel]; `None` for virtual interfaces.
    plans: Vec<Option<PlanPair<A::W, T>>>,
    /// Emission children at level 0, with their start ticks.
    emissions: Vec<(T, ChildPlan<A::W, T>)>,
    /// The longest hop, in ticks, and the spread of start times (for the ring).
    max_hop: Option<i64>,
    start_spread: Option<i64>,
    horizon: Option<T>,
}

fn dir_index(d: Direction) -> usize {
    match d {
        Direction::Left => 0,
        Direction::Right => 1,
    }
}

/// The exact multipliers of a child: `coefficient` times what its hop does.
struct ExactChild {
    target: Option<(u32, u8, Exact)>,
    length: Exact,
    observers: Vec<(usize, Exact, Exact)>,
    media: Vec<(usize, Exact)>,
    escape: Option<(usize, Exact)>,
}

fn exact_child(hop: &ExactHop, coefficient: &Exact) -> ExactChild {
    let c = |x: &Exact| coefficient.clone() * x.clone();
    ExactChild {
        target: hop
            .target
            .map(|k| (k as u32, dir_index(hop.direction) as u8, c(&hop.factor))),
        length: hop.length.clone(),
        observers: hop
            .observers
            .iter()
            .map(|(o, l, f)| (*o, l.clone(), c(f)))
            .collect(),
        media: hop.absorbed.iter().map(|(m, f)| (*m, c(f))).collect(),
        escape: match hop.target {
            None => Some((
                hop.escape_at
                    .expect("a hop without a target leaves the world"),
                c(&hop.factor),
            )),
            Some(_) => None,
        },
    }
}

fn multipliers(child: &ExactChild) -> impl Iterator<Item = &Exact> {
    child
        .target
        .iter()
        .map(|t| &t.2)
        .chain(child.observers.iter().map(|o| &o.2))
        .chain(child.media.iter().map(|m| &m.1))
        .chain(child.escape.iter().map(|e| &e.1))
}

enum ExactPlan {
    Escape,
    Scatter {
        absorbed: Exact,
        children: Vec<ExactChild>,
    },
}

fn exact_plans(world: &World, hops: &[[Option<ExactHop>; 2]]) -> Vec<Option<[ExactPlan; 2]>> {
    world
        .kernels()
        .iter()
        .enumerate()
        .map(|(j, kernel)| match kernel {
            ScatteringKernel::Identity => None,
            ScatteringKernel::Escape => Some([ExactPlan::Escape, ExactPlan::Escape]),
            ScatteringKernel::Scatter {
                from_left,
                from_right,
            } => {
                let plan = |d: Direction| {
                    // Travelling right means arriving from the left.
                    let side = match d {
                        Direction::Right => from_left,
                        Direction::Left => from_right,
                    };
                    let mut children = Vec::new();
                    for (coefficient, out) in
                        [(&side.reflectance, d.reversed()), (&side.transmittance, d)]
                    {
                        if coefficient.is_zero() {
                            continue;
                        }
                        let hop = hops[j][dir_index(out)]
                            .as_ref()
                            .expect("real interfaces have hops");
                        children.push(exact_child(hop, coefficient));
                    }
                    ExactPlan::Scatter {
                        absorbed: side.absorptance(),
                        children,
                    }
                };
                Some([plan(Direction::Left), plan(Direction::Right)])
            }
        })
        .collect()
}

fn lcm_of_denominators<'a>(values: impl Iterator<Item = &'a Exact>) -> BigUint {
    let mut l = BigInt::one();
    for v in values {
        l = l.lcm(v.denom());
    }
    l.to_biguint().expect("positive")
}

fn convert_child<A: Arith, T: Tick>(
    arith: &A,
    child: &ExactChild,
    quantum: &Exact,
    emission: bool,
) -> Option<ChildPlan<A::W, T>> {
    let ticks = |x: &Exact| -> Option<T> { T::from_big(&(x / quantum).to_integer()) };
    let m = |x: &Exact| {
        if emission {
            arith.emission_multiplier(x)
        } else {
            arith.event_multiplier(x)
        }
    };
    Some(ChildPlan {
        target: child.target.as_ref().map(|(k, d, f)| (*k, *d, m(f))),
        ticks: ticks(&child.length)?,
        observers: child
            .observers
            .iter()
            .map(|(o, l, f)| Some((*o, ticks(l)?, m(f))))
            .collect::<Option<Vec<_>>>()?,
        media: child.media.iter().map(|(k, f)| (*k, m(f))).collect(),
        escape: child.escape.as_ref().map(|(j, f)| (*j, m(f))),
    })
}

/// Builds the plans in exact arithmetic, then converts them to the run's arithmetic.
fn prepare<A: Arith, T: Tick>(
    world: &World,
    budget: &Budget,
    make_arith: impl FnOnce(&BigUint, &BigUint) -> A,
) -> Option<Prepared<A, T>> {
    let (hops, emissions) = exact_hops(world);
    let quantum = time_quantum(&hops, &emissions);
    let plans = exact_plans(world, &hops);
    let emission_children: Vec<(Exact, ExactChild)> = emissions
        .iter()
        .map(|(_, start, hop, energy)| (start.clone(), exact_child(hop, energy)))
        .collect();
    let d0 = lcm_of_denominators(emission_children.iter().flat_map(|(_, c)| multipliers(c)));
    let d = lcm_of_denominators(plans.iter().flatten().flatten().flat_map(|p| {
        match p {
            ExactPlan::Escape => Vec::new(),
            ExactPlan::Scatter { absorbed, children } => std::iter::once(absorbed)
                .chain(children.iter().flat_map(multipliers))
                .collect(),
        }
    }));
    let arith = make_arith(&d0, &d);
    let mut out_plans = Vec::with_capacity(plans.len());
    let mut max_hop: i64 = 0;
    let mut note = |ticks: &T| {
        if let Some(t) = ticks.as_i64() {
            max_hop = max_hop.max(t);
        }
    };
    for p in &plans {
        let Some(pair) = p else {
            out_plans.push(None);
            continue;
        };
        let mut converted = Vec::with_capacity(2);
        for plan in pair {
            converted.push(match plan {
                ExactPlan::Escape => Plan::Escape,
                ExactPlan::Scatter { absorbed, children } => {
                    let mut cs = Vec::new();
                    for c in children {
                        let cp: ChildPlan<A::W, T> = convert_child(&arith, c, &quantum, false)?;
                        note(&cp.ticks);
                        cs.push(cp);
                    }
                    Plan::Scatter {
                        absorbed: (!absorbed.is_zero()).then(|| arith.event_multiplier(absorbed)),
                        children: cs,
                    }
                }
            });
        }
        let right = converted.pop().expect("two plans");
        let left = converted.pop().expect("two plans");
        out_plans.push(Some([left, right]));
    }
    let mut out_emissions = Vec::new();
    let (mut lo, mut hi) = (i64::MAX, i64::MIN);
    for (start, c) in &emission_children {
        let start_ticks = T::from_big(&(start / &quantum).to_integer())?;
        if let Some(s) = start_ticks.as_i64() {
            lo = lo.min(s);
            hi = hi.max(s);
        }
        let cp: ChildPlan<A::W, T> = convert_child(&arith, c, &quantum, true)?;
        note(&cp.ticks);
        out_emissions.push((start_ticks, cp));
    }
    let horizon = match &budget.horizon {
        Some(h) => Some(T::from_big(&(h / &quantum).floor().to_integer())?),
        None => None,
    };
    let is_i64 = T::from_big(&BigInt::zero())
        .and_then(|t| t.as_i64())
        .is_some();
    Some(Prepared {
        arith,
        quantum,
        plans: out_plans,
        emissions: out_emissions,
        max_hop: is_i64.then_some(max_hop),
        start_spread: is_i64.then(|| if lo <= hi { hi - lo } else { 0 }),
        horizon,
    })
}

// ---------------------------------------------------------------------------------------
// The frontier of live wavefronts.

/// A live wavefront: where it arrives, from which side, with how many bounces, and its
/// weight. Its time is its bucket's.
#[derive(Debug, Clone)]
struct Entry<W> {
    interface: u32,
    direction: u8,
    bounces: u32,
    weight: W,
}

/// The largest ring the calendar queue may use (buckets). Finding the next live bucket scans
/// the empty ones, so a ring pays off only when hops span few ticks (a coarse time quantum);
/// worlds on fine quanta use the heap, whose cost does not depend on the quantum.
const MAX_RING: i64 = 1 << 16;

enum Frontier<W, T> {
    /// Per-tick buckets covering [base, base + len): every live wavefront is in the window.
    Ring {
        buckets: Vec<Vec<Entry<W>>>,
        base: i64,
        pending: usize,
    },
    /// A heap of keys and a map of merged weights.
    Heap {
        heap: BinaryHeap<Reverse<(T, u32, u8, u32)>>,
        map: FxHashMap<(T, u32, u8, u32), W>,
    },
}

impl<W: Clone, T: Tick> Frontier<W, T> {
    fn push<A: Arith<W = W>>(&mut self, arith: &A, ticks: T, e: Entry<W>) {
        match self {
            Frontier::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                buckets[t.rem_euclid(n) as usize].push(e);
                *pending += 1;
            }
            Frontier::Heap { heap, map } => {
                let key = (ticks, e.interface, e.direction, e.bounces);
                match map.get_mut(&key) {
                    Some(w) => arith.add(w, &e.weight),
                    None => {
                        map.insert(key.clone(), e.weight);
                        heap.push(Reverse(key));
                    }
                }
            }
        }
    }

    /// The time of the earliest live wavefront.
    fn next_time(&mut self) -> Option<T> {
        match self {
            Frontier::Ring {
                buckets,
                base,
                pending,
            } => {
                if *pending == 0 {
                    return None;
                }
                let n = buckets.len() as i64;
                while buckets[base.rem_euclid(n) as usize].is_empty() {
                    *base += 1;
                }
                T::from_big(&BigInt::from(*base))
            }
            Frontier::Heap { heap, .. } => heap.peek().map(|Reverse(k)| k.0.clone()),
        }
    }

    /// Removes every wavefront at `ticks` (the earliest time), merged and sorted.
    fn take<A: Arith<W = W>>(&mut self, arith: &A, ticks: &T, out: &mut Vec<Entry<W>>) {
        out.clear();
        match self {
            Frontier::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                let bucket = &mut buckets[t.rem_euclid(n) as usize];
                *pending -= bucket.len();
                bucket.sort_unstable_by_key(|e| (e.interface, e.direction, e.bounces));
                for e in bucket.drain(..) {
                    match out.last_mut() {
                        Some(last)
                            if last.interface == e.interface
                                && last.direction == e.direction
                                && last.bounces == e.bounces =>
                        {
                            arith.add(&mut last.weight, &e.weight)
                        }
                        _ => out.push(e),
                    }
                }
            }
            Frontier::Heap { heap, map } => {
                while let Some(Reverse(k)) = heap.peek() {
                    if k.0 != *ticks {
                        break;
                    }
                    let Reverse(k) = heap.pop().expect("peeked");
                    let weight = map.remove(&k).expect("queued keys are live");
                    out.push(Entry {
                        interface: k.1,
                        direction: k.2,
                        bounces: k.3,
                        weight,
                    });
                }
            }
        }
    }

    fn len(&self) -> usize {
        match self {
            Frontier::Ring { pending, .. } => *pending,
            Frontier::Heap { map, .. } => map.len(),
        }
    }

    /// Every live wavefront's (bounces, weight).
    fn weights(&self) -> Vec<(u32, W)> {
        match self {
            Frontier::Ring { buckets, .. } => buckets
                .iter()
                .flatten()
                .map(|e| (e.bounces, e.weight.clone()))
                .collect(),
            Frontier::Heap { map, .. } => map.iter().map(|(k, w)| (k.3, w.clone())).collect(),
        }
    }
}

// ---------------------------------------------------------------------------------------
// The run.

/// Per-level accumulators: acc[element][level].
struct Levels<W> {
    acc: Vec<Vec<W>>,
}

impl<W: Clone> Levels<W> {
    fn new(elements: usize) -> Self {
        Self {
            acc: vec![Vec::new(); elements],
        }
    }

    #[inline]
    fn add<A: Arith<W = W>>(&mut self, arith: &A, element: usize, level: u32, x: &W) {
        let row = &mut self.acc[element];
        let level = level as usize;
        if row.len() <= level {
            row.resize(level + 1, arith.zero());
        }
        arith.add(&mut row[level], x);
    }

    fn values<A: Arith<W = W>, S: Scalar>(&self, arith: &A) -> Vec<S> {
        self.acc
            .iter()
            .map(|row| {
                let mut total = S::zero();
                for (level, w) in row.iter().enumerate() {
                    if !arith.is_zero(w) {
                        total += &arith.value::<S>(w, level as u32);
                    }
                }
                total
            })
            .collect()
    }
}

struct Run<'a, A: Arith, T> {
    prep: &'a Prepared<A, T>,
    budget: &'a Budget,
    frontier: Frontier<A::W, T>,
    absorbed_interface: Levels<A::W>,
    absorbed_medium: Levels<A::W>,
    escaped: Levels<A::W>,
    parked: Levels<A::W>,
    /// Energy absorbed or escaped so far, approximately (only with an energy threshold).
    settled: f64,
    track_settled: bool,
    seen: Vec<FxHashMap<(T, u32), A::W>>,
    terms: usize,
    events: u64,
    peak_live: usize,
}

impl<'a, A: Arith, T: Tick> Run<'a, A, T> {
    fn new(prep: &'a Prepared<A, T>, budget: &'a Budget, world: &World) -> Self {
        let frontier = match (prep.max_hop, prep.start_spread) {
            (Some(h), Some(s)) if h.saturating_add(s) < MAX_RING => Frontier::Ring {
                buckets: (0..=(h + s)).map(|_| Vec::new()).collect(),
                base: prep
                    .emissions
                    .iter()
                    .filter_map(|(t, _)| t.as_i64())
                    .min()
                    .unwrap_or(0),
                pending: 0,
            },
            _ => Frontier::Heap {
                heap: BinaryHeap::new(),
                map: FxHashMap::default(),
            },
        };
        let interfaces = world.interfaces().len();
        Run {
            prep,
            budget,
            frontier,
            absorbed_interface: Levels::new(interfaces),
            absorbed_medium: Levels::new(world.media().len()),
            escaped: Levels::new(interfaces),
            parked: Levels::new(1),
            settled: 0.0,
            track_settled: budget.energy_threshold.is_some(),
            seen: vec![FxHashMap::default(); world.observers().len()],
            terms: 0,
            events: 0,
            peak_live: 0,
        }
    }

    #[inline]
    fn settle(&mut self, w: &A::W, level: u32) {
        if self.track_settled {
            self.settled += self.prep.arith.approx(w, level);
        }
    }

    /// `Propagate`: a child of a parent of weight `w` (at `level − 1`, or the emission) leaves
    /// along its plan at `ticks`; observers read it, media absorb their share, and it arrives
    /// at the next real interface or leaves the world.
    fn propagate(
        &mut self,
        child: &ChildPlan<A::W, T>,
        ticks: &T,
        level: u32,
        w: &A::W,
    ) -> Result<(), Overflow> {
        let arith = &self.prep.arith;
        for (o, offset, m) in &child.observers {
            let t = ticks.plus(offset).ok_or(Overflow)?;
            if self.prep.horizon.as_ref().is_some_and(|h| t > *h) {
                continue;
            }
            let x = arith.mul(w, m);
            let map = &mut self.seen[*o];
            match map.get_mut(&(t.clone(), level)) {
                Some(acc) => arith.add(acc, &x),
                None => {
                    map.insert((t, level), x);
                    self.terms += 1;
                }
            }
        }
        for (k, m) in &child.media {
            let x = arith.mul(w, m);
            self.absorbed_medium.add(arith, *k, level, &x);
            self.settle(&x, level);
        }
        if let Some((j, m)) = &child.escape {
            let x = arith.mul(w, m);
            self.escaped.add(arith, *j, level, &x);
            self.settle(&x, level);
        }
        if let Some((k, d, m)) = &child.target {
            let x = arith.mul(w, m);
            if !arith.is_zero(&x) {
                let t = ticks.plus(&child.ticks).ok_or(Overflow)?;
                self.frontier.push(
                    arith,
                    t,
                    Entry {
                        interface: *k,
                        direction: *d,
                        bounces: level,
                        weight: x,
                    },
                );
            }
        }
        Ok(())
    }

    /// `Scatter`: a merged wavefront arriving at a real interface at `ticks`.
    fn scatter(&mut self, ticks: &T, e: &Entry<A::W>) -> Result<(), Overflow> {
        let prep = self.prep;
        let arith = &prep.arith;
        let j = e.interface as usize;
        let plan = &prep.plans[j]
            .as_ref()
            .expect("only real interfaces are targets")[e.direction as usize];
        match plan {
            Plan::Escape => {
                self.escaped.add(arith, j, e.bounces, &e.weight);
                self.settle(&e.weight, e.bounces);
            }
            Plan::Scatter { absorbed, children } => {
                if self.budget.max_bounces.is_some_and(|m| e.bounces >= m) {
                    self.parked.add(arith, 0, e.bounces, &e.weight);
                    return Ok(());
                }
                let level = e.bounces + 1;
                if let Some(m) = absorbed {
                    let x = arith.mul(&e.weight, m);
                    self.absorbed_interface.add(arith, j, level, &x);
                    self.settle(&x, level);
                }
                for child in children {
                    self.propagate(child, ticks, level, &e.weight)?;
                }
            }
        }
        Ok(())
    }

    /// Runs until a budget binds.
    fn run(&mut self, emitted: f64) -> Result<StopReason, Overflow> {
        let prep = self.prep;
        // Emission multipliers already include the energy: the parent weight is 1.
        let unit = prep.arith.one();
        for (start, child) in &prep.emissions {
            self.propagate(child, start, 0, &unit)?;
        }
        self.peak_live = self.frontier.len();
        let threshold = self.budget.energy_threshold.as_ref().map(exact_to_f64);
        let mut batch: Vec<Entry<A::W>> = Vec::new();
        loop {
            let Some(t) = self.frontier.next_time() else {
                return Ok(if self.parked.acc[0].is_empty() {
                    StopReason::Exhausted
                } else {
                    StopReason::BounceLimit
                });
            };
            if prep.horizon.as_ref().is_some_and(|h| t > *h) {
                return Ok(StopReason::Horizon);
            }
            self.frontier.take(&prep.arith, &t, &mut batch);
            let mut stop = None;
            let mut done = 0;
            for e in batch.iter() {
                if let Some(threshold) = threshold {
                    if emitted - self.settled <= threshold {
                        stop = Some(StopReason::EnergyThreshold);
                        break;
                    }
                }
                if self.events >= self.budget.max_events {
                    stop = Some(StopReason::EventLimit);
                    break;
                }
                if self.budget.max_terms.is_some_and(|m| self.terms >= m) {
                    stop = Some(StopReason::TermLimit);
                    break;
                }
                if self.events.is_multiple_of(Interrupt::EVERY)
                    && self
                        .budget
                        .interrupt
                        .as_ref()
                        .is_some_and(|i| i.requested())
                {
                    stop = Some(StopReason::Interrupted);
                    break;
                }
                self.events += 1;
                self.scatter(&t, e)?;
                done += 1;
            }
            self.peak_live = self.peak_live.max(self.frontier.len() + batch.len() - done);
            if let Some(reason) = stop {
                for e in batch.drain(done..) {
                    self.frontier.push(&prep.arith, t.clone(), e);
                }
                return Ok(reason);
            }
        }
    }
}

fn run_with<S: Scalar, A: Arith, T: Tick>(
    world: &World,
    budget: &Budget,
    make_arith: impl FnOnce(&BigUint, &BigUint) -> A,
) -> Option<Render<Exact, S>> {
    let prep: Prepared<A, T> = prepare(world, budget, make_arith)?;
    let mut run = Run::new(&prep, budget, world);
    let emitted_f64 = exact_to_f64(&world.emitted_energy());
    let reason = run.run(emitted_f64).ok()?;
    let arith = &prep.arith;
    // In flight: everything still live, plus what the bounce limit held back.
    // Summed per level in the run's arithmetic first, then converted once per level.
    let mut live = Levels::new(1);
    for (level, w) in run.frontier.weights() {
        live.add(arith, 0, level, &w);
    }
    let mut in_flight: S = run.parked.values::<A, S>(arith).remove(0);
    in_flight += &live.values::<A, S>(arith).remove(0);
    let ledger = EnergyLedger::line(
        S::from_exact(&world.emitted_energy()),
        run.absorbed_interface.values(arith),
        run.absorbed_medium.values(arith),
        run.escaped.values(arith),
        in_flight,
    );
    let q = &prep.quantum;
    // Times are exact in both modes: ticks × quantum.
    let time_of = |t: &T| -> Exact { Exact::from_integer(t.to_big()) * q };
    let complete_until = match reason {
        StopReason::Exhausted | StopReason::BounceLimit => None,
        StopReason::Horizon => budget.horizon.clone(),
        _ => run
            .frontier
            .next_time()
            .map(|t| Exact::from_integer(t.to_big()) * q),
    };
    let tprfs = world
        .observers()
        .iter()
        .zip(run.seen.iter())
        .map(|(o, seen)| {
            let mut terms: Vec<(&T, u32, &A::W)> =
                seen.iter().map(|((t, b), w)| (t, *b, w)).collect();
            terms.sort_unstable_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)));
            Tprf::impulses(
                &o.name,
                LayeredTrain::from_terms(
                    terms
                        .into_iter()
                        .map(|(t, b, w)| LayeredImpulse {
                            time: time_of(t),
                            bounces: b,
                            weight: arith.value::<S>(w, b),
                        })
                        .collect(),
                ),
            )
        })
        .collect();
    Some(Render {
        mode: S::MODE,
        dimension: 1,
        tprfs,
        ledger,
        stop: Stop {
            reason,
            events: run.events,
            peak_live_wavefronts: run.peak_live,
            complete_until,
        },
        time_quantum: Some(prep.quantum.clone()),
    })
}

fn exact_arith(d0: &BigUint, d: &BigUint) -> ExactArith {
    ExactArith {
        d0: d0.clone(),
        d: d.clone(),
        powers: RefCell::new(Vec::new()),
    }
}

/// Runs the series for `world` in the scalar `S`: with integer-numerator arithmetic in exact
/// mode and `f64` otherwise, with `i64` ticks, or `BigInt` ticks if those overflow.
pub(super) fn render<S: Scalar>(world: &World, budget: &Budget) -> Render<Exact, S> {
    if S::EXACT {
        run_with::<S, _, i64>(world, budget, exact_arith)
            .or_else(|| run_with::<S, _, BigInt>(world, budget, exact_arith))
    } else {
        run_with::<S, _, i64>(world, budget, |_, _| FloatArith)
            .or_else(|| run_with::<S, _, BigInt>(world, budget, |_, _| FloatArith))
    }
    .expect("arbitrary-precision ticks cannot overflow")
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arith() -> ExactArith {
        exact_arith(&BigUint::from(1u32), &BigUint::from(1u32))
    }

    /// A Num of any representation, with its value as a BigUint (computed independently).
    fn num() -> impl Strategy<Value = (Num, BigUint)> {
        prop_oneof![
            any::<u128>().prop_map(|v| (Num::Small(v), BigUint::from(v))),
            prop::collection::vec(any::<u64>(), 1..=LIMBS).prop_map(|limbs| {
                let mut w = Wide {
                    len: limbs.len(),
                    limbs: [0; LIMBS],
                };
                w.limbs[..limbs.len()].copy_from_slice(&limbs);
                while w.len > 1 && w.limbs[w.len - 1] == 0 {
                    w.len -= 1;
                }
                let value = limbs
                    .iter()
                    .rev()
                    .fold(BigUint::zero(), |acc, l| (acc << 64u32) + BigUint::from(*l));
                (Num::Wide(w), value)
            }),
            prop::collection::vec(any::<u32>(), 1..40)
                .prop_map(|d| (Num::Big(BigUint::new(d.clone())), BigUint::new(d))),
        ]
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct(
                "proptest-regressions/engine.txt",
            ))),
            ..ProptestConfig::default()
        })]

        /// Checked arithmetic that promotes: products and sums agree with BigUint in every
        /// representation, across the u128 → inline → heap boundaries.
        #[test]
        fn numerators_agree_with_biguint((a, va) in num(), (b, vb) in num()) {
            let x = arith();
            prop_assert_eq!(x.mul(&a, &b).to_biguint(), &va * &vb);
            let mut s = a.clone();
            x.add(&mut s, &b);
            prop_assert_eq!(s.to_biguint(), &va + &vb);
        }
    }

    #[test]
    fn values_divide_by_the_level_denominator() {
        // D0 = 3, D = 8: a numerator 6 at level 2 is 6 / (3·8²) = 1/32.
        let x = exact_arith(&BigUint::from(3u32), &BigUint::from(8u32));
        let v: Exact = x.value(&Num::Small(6), 2);
        assert_eq!(v, crate::scalar::ratio(1, 32));
    }
}
