//! Ticks: times as exact integer multiples of the world's time quantum.

use crate::line::propagate::{ExactEmission, ExactHop};
use crate::scalar::{rational_gcd, Exact};
use num_bigint::BigInt;
use num_traits::{Signed, ToPrimitive};
use std::fmt::Debug;
use std::hash::Hash;

/// Integer tick counts: `i64` or `i128` with checked arithmetic, or `BigInt`.
pub(super) trait Tick: Clone + Ord + Hash + Debug + Send + Sync {
    /// Whether a run on these ticks may use the calendar ring (only `i64`: the ring is for
    /// coarse quanta, whose tick counts stay small).
    const RING: bool;
    fn from_big(b: &BigInt) -> Option<Self>;
    fn to_big(&self) -> BigInt;
    fn plus(&self, other: &Self) -> Option<Self>;
    fn as_i64(&self) -> Option<i64>;
    fn is_zero(&self) -> bool;
}

impl Tick for i64 {
    const RING: bool = true;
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
    #[inline]
    fn is_zero(&self) -> bool {
        *self == 0
    }
}

impl Tick for i128 {
    const RING: bool = false;
    fn from_big(b: &BigInt) -> Option<Self> {
        b.to_i128()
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
        None
    }
    #[inline]
    fn is_zero(&self) -> bool {
        *self == 0
    }
}

impl Tick for BigInt {
    const RING: bool = false;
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
    fn is_zero(&self) -> bool {
        num_traits::Zero::is_zero(self)
    }
}

/// A tick count overflowed its integer type: the run is repeated with wider ticks.
pub(super) struct Overflow;

/// The time quantum of a world: the rational gcd of every start time, every hop's optical
/// length, and the optical lengths from a hop's start to every observer it passes and every
/// absorbing medium it enters (where readings and absorptions happen).
pub(super) fn time_quantum(hops: &[[Option<ExactHop>; 2]], emissions: &[ExactEmission]) -> Exact {
    let mut values: Vec<Exact> = emissions.iter().map(|e| e.1.abs()).collect();
    let all_hops = hops
        .iter()
        .flatten()
        .flatten()
        .chain(emissions.iter().map(|e| &e.2));
    for h in all_hops {
        values.push(h.length.clone());
        values.extend(h.observers.iter().map(|o| o.1.clone()));
        values.extend(h.absorbed.iter().map(|m| m.1.clone()));
    }
    rational_gcd(values.iter())
}
