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

/// A 256-bit signed tick count, hi·2¹²⁸ + lo (two's complement), with checked addition:
/// for quanta too fine for `i128` (positions written with 30 or more decimal digits), so
/// that they still run on inline integers and the calendar ring.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(super) struct I256 {
    // The field order makes the derived order the numeric one: hi (signed) first, then lo.
    hi: i128,
    lo: u128,
}

impl I256 {
    /// The largest value, 2²⁵⁵ − 1.
    pub(super) fn max_big() -> BigInt {
        (BigInt::from(1) << 255usize) - 1
    }
}

impl Tick for I256 {
    const FIXED: bool = true;
    fn from_big(b: &BigInt) -> Option<Self> {
        // ⌊b / 2¹²⁸⌋ (the shift rounds towards −∞) and the remainder in [0, 2¹²⁸).
        let hi_big: BigInt = b >> 128usize;
        let hi = hi_big.to_i128()?;
        let lo = (b - (hi_big << 128usize)).to_u128()?;
        Some(I256 { hi, lo })
    }
    fn to_big(&self) -> BigInt {
        (BigInt::from(self.hi) << 128usize) + BigInt::from(self.lo)
    }
    #[inline]
    fn plus(&self, other: &Self) -> Option<Self> {
        let (lo, carry) = self.lo.overflowing_add(other.lo);
        let hi = self.hi.checked_add(other.hi)?.checked_add(carry as i128)?;
        Some(I256 { hi, lo })
    }
    #[inline]
    fn is_zero(&self) -> bool {
        self.hi == 0 && self.lo == 0
    }
    #[inline]
    fn slot(&self, shift: u32) -> u64 {
        // Bits shift .. shift + 63 of the two's complement value.
        match shift {
            0 => self.lo as u64,
            1..=127 => ((self.lo >> shift) | ((self.hi as u128) << (128 - shift))) as u64,
            _ => (self.hi >> (shift - 128).min(127)) as u64,
        }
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
pub(crate) fn time_quantum(hops: &[[Option<ExactHop>; 2]], emissions: &[ExactEmission]) -> Exact {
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Values around the 2¹²⁸ limb boundary and the ends of the range, both signs.
    fn samples() -> Vec<BigInt> {
        let two128: BigInt = BigInt::from(1) << 128usize;
        let mut v = vec![
            BigInt::from(0),
            BigInt::from(1),
            BigInt::from(-1),
            BigInt::from(u128::MAX),
            two128.clone(),
            -two128.clone(),
            -two128.clone() - 1,
            two128.clone() * BigInt::from(12345) + 678,
            -(two128 * BigInt::from(12345)) - 678,
            I256::max_big(),
            -I256::max_big() - 1,
        ];
        v.push(BigInt::from(10).pow(40) + 7);
        v
    }

    #[test]
    fn i256_round_trips_orders_and_adds_like_bigint() {
        let xs = samples();
        for a in &xs {
            let ta = I256::from_big(a).unwrap();
            assert_eq!(&ta.to_big(), a);
            for b in &xs {
                let tb = I256::from_big(b).unwrap();
                assert_eq!(ta.cmp(&tb), a.cmp(b), "{a} vs {b}");
                let sum = a + b;
                match ta.plus(&tb) {
                    Some(t) => assert_eq!(t.to_big(), sum),
                    None => assert!(sum > I256::max_big() || sum < -I256::max_big() - 1),
                }
            }
        }
        assert!(I256::from_big(&(I256::max_big() + 1)).is_none());
        assert!(I256::from_big(&(-I256::max_big() - 2)).is_none());
    }

    #[test]
    fn slots_are_the_floor_quotient_modulo_2_to_the_64() {
        let m: BigInt = BigInt::from(u64::MAX) + 1;
        for a in samples() {
            let t = I256::from_big(&a).unwrap();
            for shift in [0u32, 1, 42, 63, 64, 127, 128, 129, 200, 255] {
                let q: BigInt = &a >> shift as usize; // floor
                let expected = ((q % &m) + &m) % &m;
                assert_eq!(BigInt::from(t.slot(shift)), expected, "{a} >> {shift}");
                assert_eq!(
                    BigInt::from(a.slot(shift)),
                    expected,
                    "BigInt {a} >> {shift}"
                );
            }
        }
    }
}
