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
    /// Whether these ticks have a fixed width, so that a run may use the radix heap.
    const RADIX: bool;
    fn from_big(b: &BigInt) -> Option<Self>;
    fn to_big(&self) -> BigInt;
    fn plus(&self, other: &Self) -> Option<Self>;
    fn as_i64(&self) -> Option<i64>;
    fn is_zero(&self) -> bool;
    /// `self − origin` as a radix-heap key, for fixed-width ticks (`None` for `BigInt`, or
    /// before the origin).
    fn radix_key(&self, origin: &Self) -> Option<u128>;
    /// The tick `origin + key`.
    fn from_radix_key(origin: &Self, key: u128) -> Option<Self>;
}

impl Tick for i64 {
    const RING: bool = true;
    const RADIX: bool = true;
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
    #[inline]
    fn radix_key(&self, origin: &Self) -> Option<u128> {
        (*self >= *origin).then(|| (*self as i128 - *origin as i128) as u128)
    }
    #[inline]
    fn from_radix_key(origin: &Self, key: u128) -> Option<Self> {
        i64::try_from(*origin as i128 + i128::try_from(key).ok()?).ok()
    }
}

impl Tick for i128 {
    const RING: bool = false;
    const RADIX: bool = true;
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
    #[inline]
    fn radix_key(&self, origin: &Self) -> Option<u128> {
        (*self >= *origin).then(|| self.wrapping_sub(*origin) as u128)
    }
    #[inline]
    fn from_radix_key(origin: &Self, key: u128) -> Option<Self> {
        origin.checked_add_unsigned(key)
    }
}

impl Tick for BigInt {
    const RING: bool = false;
    const RADIX: bool = false;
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
    fn radix_key(&self, _origin: &Self) -> Option<u128> {
        None
    }
    fn from_radix_key(_origin: &Self, _key: u128) -> Option<Self> {
        None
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
