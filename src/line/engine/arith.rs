//! The weight arithmetic of a run: `f64`, or exact integer numerators over D0·Dᵏ.

use crate::scalar::{exact_to_f64, Exact, Scalar};
use num_bigint::{BigInt, BigUint};
use num_traits::{ToPrimitive, Zero};
use std::cell::RefCell;
use std::fmt::Debug;

/// The weight arithmetic of a run.
pub(super) trait Arith {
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
    /// An upper bound of the bytes of a weight's digits at `level`, beyond its fixed size
    /// (0 for `f64`), for the memory budget.
    fn weight_bytes(&self, level: u32) -> u64;
    /// The bytes of the per-level denominators cached up to `level` (0 for `f64`).
    fn cache_bytes(&self, level: u32) -> u64;
}

pub(super) struct FloatArith;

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
    fn weight_bytes(&self, _level: u32) -> u64 {
        0
    }
    fn cache_bytes(&self, _level: u32) -> u64 {
        0
    }
}

/// Limbs of the inline wide integers.
pub(super) const LIMBS: usize = 8;

/// A non-negative integer: `u128` while it fits, then up to 512 bits inline (no heap), then
/// arbitrary precision. Every operation is checked and promotes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(super) enum Num {
    Small(u128),
    Wide(Wide),
    Big(BigUint),
}

/// An inline little-endian integer of `len` 64-bit limbs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Wide {
    pub(super) len: usize,
    pub(super) limbs: [u64; LIMBS],
}

impl Wide {
    pub(super) fn from_u128(v: u128) -> Wide {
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
    pub(super) fn mul_u64(&self, m: u64) -> Option<Wide> {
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
    pub(super) fn add(&self, other: &Wide) -> Option<Wide> {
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

    pub(super) fn to_biguint(self) -> BigUint {
        let mut digits = Vec::with_capacity(self.len * 2);
        for limb in &self.limbs[..self.len] {
            digits.push(*limb as u32);
            digits.push((*limb >> 32) as u32);
        }
        BigUint::new(digits)
    }
}

impl Num {
    /// Whether the value is zero, in whichever representation it is held.
    pub(super) fn is_zero(&self) -> bool {
        match self {
            Num::Small(v) => *v == 0,
            Num::Wide(w) => w.limbs[..w.len].iter().all(|l| *l == 0),
            Num::Big(b) => b.is_zero(),
        }
    }

    pub(super) fn to_biguint(&self) -> BigUint {
        match self {
            Num::Small(v) => BigUint::from(*v),
            Num::Wide(w) => w.to_biguint(),
            Num::Big(b) => b.clone(),
        }
    }

    pub(super) fn from_biguint(b: BigUint) -> Num {
        match b.to_u128() {
            Some(v) => Num::Small(v),
            None => Num::Big(b),
        }
    }

    pub(super) fn as_wide(&self) -> Option<Wide> {
        match self {
            Num::Small(v) => Some(Wide::from_u128(*v)),
            Num::Wide(w) => Some(*w),
            Num::Big(_) => None,
        }
    }
}

/// Exact weights as integer numerators over D0·Dᵏ.
pub(super) struct ExactArith {
    pub(super) d0: BigUint,
    pub(super) d: BigUint,
    pub(super) powers: RefCell<Vec<BigUint>>,
    /// bits(D0) + bits(⌈emitted⌉) + 1 (every weight is at most the emitted energy) and
    /// bits(D), for the memory estimate.
    pub(super) bits0: u64,
    pub(super) bits_d: u64,
}

impl ExactArith {
    pub(super) fn denominator(&self, level: u32) -> BigUint {
        let mut powers = self.powers.borrow_mut();
        while powers.len() <= level as usize {
            let next = powers
                .last()
                .map_or_else(|| self.d0.clone(), |p| p * &self.d);
            powers.push(next);
        }
        powers[level as usize].clone()
    }

    pub(super) fn integer(x: &Exact, scale: &BigUint) -> Num {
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
        w.is_zero()
    }
    #[inline]
    fn mul(&self, w: &Num, m: &Num) -> Num {
        if let (Num::Small(a), Num::Small(b)) = (w, m) {
            if let Some(v) = a.checked_mul(*b) {
                return Num::Small(v);
            }
        }
        if w.is_zero() || m.is_zero() {
            return Num::Small(0);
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
    fn weight_bytes(&self, level: u32) -> u64 {
        // A numerator at level k is weight · D0 · Dᵏ ≤ emitted · D0 · Dᵏ.
        (self.bits0 + u64::from(level) * self.bits_d).div_ceil(8)
    }
    fn cache_bytes(&self, level: u32) -> u64 {
        // D0·Dᵏ for k = 0..=level: (level + 1) numbers of bits(D0) + k·bits(D) bits.
        let n = u64::from(level) + 1;
        let bits = n
            .saturating_mul(self.bits0)
            .saturating_add(n.saturating_mul(n - 1) / 2 * self.bits_d);
        bits / 8 + n * 32
    }
}

/// The exact arithmetic of a world with emission denominator `d0`, scattering denominator
/// `d`, and emitted energy of at most `emitted_bits` bits (for the memory estimate).
pub(super) fn exact_arith(d0: &BigUint, d: &BigUint, emitted_bits: u64) -> ExactArith {
    ExactArith {
        d0: d0.clone(),
        d: d.clone(),
        powers: RefCell::new(Vec::new()),
        bits0: d0.bits() + emitted_bits + 1,
        bits_d: d.bits(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn arith() -> ExactArith {
        exact_arith(&BigUint::from(1u32), &BigUint::from(1u32), 1)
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

    /// Zero is zero in every representation, and a product with zero is held small.
    #[test]
    fn zero_is_recognised_in_every_representation() {
        let x = arith();
        let wide = Num::Wide(Wide::from_u128(u128::MAX).mul_u64(u64::MAX).unwrap());
        let big = Num::Big(BigUint::from(u128::MAX) * BigUint::from(u128::MAX));
        for n in [&wide, &big] {
            assert!(!x.is_zero(n));
            assert_eq!(x.mul(n, &Num::Small(0)), Num::Small(0));
            assert_eq!(x.mul(&Num::Small(0), n), Num::Small(0));
        }
        let wide_zero = Num::Wide(Wide {
            len: 3,
            limbs: [0; LIMBS],
        });
        assert!(x.is_zero(&wide_zero));
        assert!(x.is_zero(&Num::Big(BigUint::zero())));
        assert!(x.is_zero(&Num::Small(0)));
    }

    #[test]
    fn values_divide_by_the_level_denominator() {
        // D0 = 3, D = 8: a numerator 6 at level 2 is 6 / (3·8²) = 1/32.
        let x = exact_arith(&BigUint::from(3u32), &BigUint::from(8u32), 1);
        let v: Exact = x.value(&Num::Small(6), 2);
        assert_eq!(v, crate::scalar::ratio(1, 32));
    }
}
