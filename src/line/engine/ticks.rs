//! Ticks: times as exact integer multiples of the world's time quantum.

use crate::line::propagate::{ExactEmission, ExactHop};
use crate::scalar::{rational_gcd, Exact};
use num_bigint::BigInt;
use num_traits::{Signed, ToPrimitive};
use std::fmt::Debug;
use std::hash::Hash;

/// Integer tick counts: `i64` or `i128` with checked arithmetic, or `BigInt`.
pub(super) trait Tick: Clone + Ord + Hash + Debug + Send + Sync {
    /// Whether these ticks have a fixed width, so that a run may use the calendar ring (whose
    /// slots are found by a shift).
    const FIXED: bool;
    fn from_big(b: &BigInt) -> Option<Self>;
    fn to_big(&self) -> BigInt;
    fn plus(&self, other: &Self) -> Option<Self>;
    fn is_zero(&self) -> bool;
    /// The calendar slot of this tick: ⌊self / 2^shift⌋ modulo 2⁶⁴ (only used for
    /// fixed-width ticks).
    fn slot(&self, shift: u32) -> u64;
}

impl Tick for i64 {
    const FIXED: bool = true;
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
    fn is_zero(&self) -> bool {
        *self == 0
    }
    #[inline]
    fn slot(&self, shift: u32) -> u64 {
        (*self >> shift.min(63)) as u64
    }
}

impl Tick for i128 {
    const FIXED: bool = true;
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
    fn is_zero(&self) -> bool {
        *self == 0
    }
    #[inline]
    fn slot(&self, shift: u32) -> u64 {
        (*self >> shift.min(127)) as u64
    }
}

impl Tick for BigInt {
    const FIXED: bool = false;
    fn from_big(b: &BigInt) -> Option<Self> {
        Some(b.clone())
    }
    fn to_big(&self) -> BigInt {
        self.clone()
    }
    fn plus(&self, other: &Self) -> Option<Self> {
        Some(self + other)
    }
    fn is_zero(&self) -> bool {
        num_traits::Zero::is_zero(self)
    }
    fn slot(&self, shift: u32) -> u64 {
        let s: BigInt = self >> shift as usize;
        let m: BigInt = s & BigInt::from(u64::MAX);
        m.to_u64().unwrap_or(0)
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
