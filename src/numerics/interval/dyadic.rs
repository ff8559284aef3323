//! [`Dyadic`]: exact `m·2^e` numbers and their directed rounding.

use super::{mag_round, mag_to_f64, shift_round_mag, MagRound, Rounding};
use crate::scalar::Exact;
use num_bigint::{BigInt, Sign};
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;

/// An exact dyadic rational `m·2^e` with an arbitrary-precision mantissa. Kept normalised
/// (the mantissa odd, or zero with exponent 0), so equal values are structurally equal.
///
/// # Example
/// ```
/// use tprf::numerics::interval::{Dyadic, Rounding};
/// use tprf::parse_exact as q;
/// let x = Dyadic::new(12.into(), -3); // 12/8 = 3/2
/// assert_eq!(x.to_exact(), q("3/2").unwrap());
/// assert_eq!(x, Dyadic::new(3.into(), -1));
/// let third = Dyadic::from_exact(&q("1/3").unwrap(), 10, Rounding::Down);
/// assert!(third.to_exact() < q("1/3").unwrap());
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Dyadic {
    mantissa: BigInt,
    exponent: i64,
}

fn floor_shift(m: &BigInt, s: u64) -> BigInt {
    if m.sign() != Sign::Minus {
        m >> s
    } else {
        let mag = shift_round_mag(m.magnitude(), s, MagRound::Ceil, false);
        -BigInt::from(mag)
    }
}

fn ceil_shift(m: &BigInt, s: u64) -> BigInt {
    -floor_shift(&-m, s)
}

impl Dyadic {
    /// Zero.
    ///
    /// # Example
    /// ```
    /// assert!(tprf::numerics::interval::Dyadic::zero().is_zero());
    /// ```
    pub fn zero() -> Self {
        Dyadic {
            mantissa: BigInt::zero(),
            exponent: 0,
        }
    }

    /// The value `mantissa·2^exponent`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new(5.into(), 2).to_exact(), tprf::parse_exact("20").unwrap());
    /// ```
    pub fn new(mantissa: BigInt, exponent: i64) -> Self {
        if mantissa.is_zero() {
            return Self::zero();
        }
        let tz = mantissa.trailing_zeros().unwrap_or(0);
        if tz == 0 {
            Dyadic { mantissa, exponent }
        } else {
            Dyadic {
                mantissa: mantissa >> tz,
                exponent: exponent.saturating_add(tz as i64),
            }
        }
    }

    /// An integer.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::from_integer(&8.into()), Dyadic::new(1.into(), 3));
    /// ```
    pub fn from_integer(n: &BigInt) -> Self {
        Self::new(n.clone(), 0)
    }

    /// The exact value of a finite `f64`; `None` for NaN and infinities.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::from_f64(0.75).unwrap(), Dyadic::new(3.into(), -2));
    /// assert!(Dyadic::from_f64(f64::NAN).is_none());
    /// ```
    pub fn from_f64(x: f64) -> Option<Self> {
        if !x.is_finite() {
            return None;
        }
        if x == 0.0 {
            return Some(Self::zero());
        }
        let bits = x.to_bits();
        let negative = bits >> 63 == 1;
        let biased = ((bits >> 52) & 0x7ff) as i64;
        let frac = bits & ((1u64 << 52) - 1);
        let (m, e) = if biased == 0 {
            (frac, -1074)
        } else {
            (frac | (1u64 << 52), biased - 1075)
        };
        let m = BigInt::from(m);
        Some(Self::new(if negative { -m } else { m }, e))
    }

    /// `x` rounded to at most `prec` mantissa bits in the given direction.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{Dyadic, Rounding};
    /// let x = tprf::parse_exact("2/3").unwrap();
    /// let lo = Dyadic::from_exact(&x, 8, Rounding::Down);
    /// let hi = Dyadic::from_exact(&x, 8, Rounding::Up);
    /// assert!(lo.to_exact() < x && x < hi.to_exact());
    /// assert_eq!(lo.mantissa_bits(), 7); // 170/256 = 85/128
    /// ```
    pub fn from_exact(x: &Exact, prec: u64, rounding: Rounding) -> Self {
        if x.is_zero() {
            return Self::zero();
        }
        let prec = prec.max(2);
        let negative = x.is_negative();
        let mode = mag_round(negative, rounding);
        let p = x.numer().magnitude();
        let d = x.denom().magnitude();
        let k = prec as i64 + 2 + d.bits() as i64 - p.bits() as i64;
        let (num, den) = if k >= 0 {
            (p << (k as u64), d.clone())
        } else {
            (p.clone(), d << ((-k) as u64))
        };
        let (quot, rem) = num.div_rem(&den);
        // quot has ≥ prec + 2 bits, so round-to-nearest with a sticky bit is exact.
        let bits = quot.bits();
        let s = bits.saturating_sub(prec);
        let m = shift_round_mag(&quot, s, mode, !rem.is_zero());
        let m = BigInt::from(m);
        Self::new(if negative { -m } else { m }, s as i64 - k)
    }

    /// Whether the value is zero.
    ///
    /// # Example
    /// ```
    /// assert!(!tprf::numerics::interval::Dyadic::new(1.into(), 0).is_zero());
    /// ```
    pub fn is_zero(&self) -> bool {
        self.mantissa.is_zero()
    }

    /// The (odd, or zero) mantissa.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new(12.into(), 0).mantissa(), &3.into());
    /// ```
    pub fn mantissa(&self) -> &BigInt {
        &self.mantissa
    }

    /// The exponent.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new(12.into(), 0).exponent(), 2);
    /// ```
    pub fn exponent(&self) -> i64 {
        self.exponent
    }

    /// The number of bits of the mantissa's magnitude.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new(7.into(), 5).mantissa_bits(), 3);
    /// ```
    pub fn mantissa_bits(&self) -> u64 {
        self.mantissa.bits()
    }

    /// `e + bits(m)`: the value's magnitude is below `2^top` and at least `2^(top−1)`
    /// (`i64::MIN` for zero).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new(3.into(), 0).top(), 2); // 2 ≤ 3 < 4
    /// ```
    pub fn top(&self) -> i64 {
        if self.is_zero() {
            i64::MIN
        } else {
            self.exponent.saturating_add(self.mantissa.bits() as i64)
        }
    }

    /// The exact rational value.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::Dyadic;
    /// assert_eq!(Dyadic::new((-3).into(), -2).to_exact(), tprf::parse_exact("-3/4").unwrap());
    /// ```
    pub fn to_exact(&self) -> Exact {
        if self.exponent >= 0 {
            Exact::from_integer(&self.mantissa << (self.exponent as u64))
        } else {
            Exact::new(
                self.mantissa.clone(),
                BigInt::one() << self.exponent.unsigned_abs(),
            )
        }
    }

    /// The value rounded to `f64` in the given direction (correctly rounded).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{Dyadic, Rounding};
    /// let x = Dyadic::new(((1u64 << 53) + 1).into(), 0);
    /// assert_eq!(x.to_f64(Rounding::Down), 9007199254740992.0);
    /// assert_eq!(x.to_f64(Rounding::Up), 9007199254740994.0);
    /// ```
    pub fn to_f64(&self, rounding: Rounding) -> f64 {
        if self.is_zero() {
            return 0.0;
        }
        let negative = self.mantissa.is_negative();
        let v = mag_to_f64(
            self.mantissa.magnitude(),
            self.exponent,
            false,
            mag_round(negative, rounding),
        );
        if negative {
            -v
        } else {
            v
        }
    }

    /// The value rounded to at most `prec ≥ 2` mantissa bits in the given direction.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{Dyadic, Rounding};
    /// let x = Dyadic::new(0b1011.into(), 0);
    /// assert_eq!(x.round(2, Rounding::Down), Dyadic::new(2.into(), 2)); // 8
    /// assert_eq!(x.round(2, Rounding::Up), Dyadic::new(3.into(), 2)); // 12
    /// ```
    pub fn round(&self, prec: u64, rounding: Rounding) -> Dyadic {
        let prec = prec.max(2);
        let bits = self.mantissa.bits();
        if bits <= prec {
            return self.clone();
        }
        let s = bits - prec;
        let negative = self.mantissa.is_negative();
        let m = shift_round_mag(
            self.mantissa.magnitude(),
            s,
            mag_round(negative, rounding),
            false,
        );
        let m = BigInt::from(m);
        Dyadic::new(
            if negative { -m } else { m },
            self.exponent.saturating_add(s as i64),
        )
    }

    /// The mantissa expressed at exponent `level` (a multiple of `2^level`), rounded in the
    /// given direction when `level` is above the exponent.
    pub(super) fn at_level(&self, level: i64, rounding: Rounding) -> BigInt {
        if self.exponent >= level {
            &self.mantissa << ((self.exponent - level) as u64)
        } else {
            let s = (level - self.exponent) as u64;
            match rounding {
                Rounding::Up => ceil_shift(&self.mantissa, s),
                _ => floor_shift(&self.mantissa, s),
            }
        }
    }

    /// `a + b` rounded to `prec` bits in the given direction (`Down` or `Up`). Operands far
    /// below the sum's leading bit are first rounded in the same direction, so the work is
    /// bounded by the precision, not by the exponent gap.
    pub(super) fn add_round(a: &Dyadic, b: &Dyadic, prec: u64, rounding: Rounding) -> Dyadic {
        if a.is_zero() {
            return b.round(prec, rounding);
        }
        if b.is_zero() {
            return a.round(prec, rounding);
        }
        let top = a.top().max(b.top());
        let floor_level = top.saturating_sub(prec as i64 + 8);
        let level = a.exponent.min(b.exponent).max(floor_level);
        let s = a.at_level(level, rounding) + b.at_level(level, rounding);
        Dyadic::new(s, level).round(prec, rounding)
    }

    pub(super) fn mul_exact(a: &Dyadic, b: &Dyadic) -> Dyadic {
        if a.is_zero() || b.is_zero() {
            return Dyadic::zero();
        }
        Dyadic::new(
            &a.mantissa * &b.mantissa,
            a.exponent.saturating_add(b.exponent),
        )
    }

    /// `a / b` rounded to `prec` bits; `None` when `b = 0`.
    pub(super) fn div_round(
        a: &Dyadic,
        b: &Dyadic,
        prec: u64,
        rounding: Rounding,
    ) -> Option<Dyadic> {
        if b.is_zero() {
            return None;
        }
        if a.is_zero() {
            return Some(Dyadic::zero());
        }
        let negative = a.mantissa.is_negative() != b.mantissa.is_negative();
        let mode = mag_round(negative, rounding);
        let (am, bm) = (a.mantissa.magnitude(), b.mantissa.magnitude());
        let k = prec as i64 + 2 + bm.bits() as i64 - am.bits() as i64;
        let (num, den) = if k >= 0 {
            (am << (k as u64), bm.clone())
        } else {
            (am.clone(), bm << ((-k) as u64))
        };
        let (quot, rem) = num.div_rem(&den);
        let m = shift_round_mag(&quot, 0, mode, !rem.is_zero());
        let m = BigInt::from(m);
        let e = a.exponent.saturating_sub(b.exponent).saturating_sub(k);
        Some(Dyadic::new(if negative { -m } else { m }, e).round(prec, rounding))
    }

    /// `√a` rounded to `prec` bits (`Down` or `Up`); `None` when `a < 0`.
    pub(super) fn sqrt_round(a: &Dyadic, prec: u64, rounding: Rounding) -> Option<Dyadic> {
        if a.is_zero() {
            return Some(Dyadic::zero());
        }
        if a.mantissa.is_negative() {
            return None;
        }
        let m = a.mantissa.magnitude();
        let mut s = (2 * prec + 4).saturating_sub(m.bits());
        if (a.exponent - s as i64).rem_euclid(2) != 0 {
            s += 1;
        }
        let n = m << s;
        let r = n.sqrt();
        let r = if rounding == Rounding::Up && &r * &r != n {
            r + 1u32
        } else {
            r
        };
        Some(Dyadic::new(BigInt::from(r), (a.exponent - s as i64) / 2).round(prec, rounding))
    }
}

impl Ord for Dyadic {
    fn cmp(&self, other: &Self) -> Ordering {
        let (sa, sb) = (self.mantissa.sign(), other.mantissa.sign());
        let rank = |s: Sign| match s {
            Sign::Minus => 0,
            Sign::NoSign => 1,
            Sign::Plus => 2,
        };
        match rank(sa).cmp(&rank(sb)) {
            Ordering::Equal => {}
            o => return o,
        }
        if sa == Sign::NoSign {
            return Ordering::Equal;
        }
        // Same non-zero sign: compare magnitudes, then flip for negatives.
        let mag = match self.top().cmp(&other.top()) {
            Ordering::Equal => {
                let level = self.exponent.min(other.exponent);
                let a = self.mantissa.magnitude() << ((self.exponent - level) as u64);
                let b = other.mantissa.magnitude() << ((other.exponent - level) as u64);
                a.cmp(&b)
            }
            o => o,
        };
        if sa == Sign::Minus {
            mag.reverse()
        } else {
            mag
        }
    }
}

impl PartialOrd for Dyadic {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl std::ops::Neg for &Dyadic {
    type Output = Dyadic;
    fn neg(self) -> Dyadic {
        Dyadic {
            mantissa: -&self.mantissa,
            exponent: self.exponent,
        }
    }
}
