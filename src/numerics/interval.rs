//! Interval arithmetic with outward rounding: the enclosures behind certified times.
//!
//! Two interval types, used as a filter and its fallback (the CGAL pattern):
//!
//! - [`F64Interval`]: `f64` bounds. Every operation computes the bounds in round-to-nearest
//!   and then steps them one unit in the last place outwards ([`f64::next_down`] /
//!   [`f64::next_up`]), so the result contains the exact result of the operation on any
//!   points of the operands. IEEE 754 makes `+ − × ÷ √` correctly rounded, so one step is
//!   enough. Overflow gives infinite bounds (still an enclosure); nothing ever becomes NaN.
//! - [`BigInterval`]: bounds are [`Dyadic`] numbers `m·2^e` (arbitrary-precision mantissa).
//!   Every operation takes a precision in bits and rounds the lower bound down and the upper
//!   bound up to at most that many mantissa bits: square roots by integer square root,
//!   quotients by integer division, both rounded outwards. Enclosures shrink like `2^-prec`
//!   relative to the operands, so refining means re-evaluating at a higher precision.
//!
//! Directed conversions from exact rationals to `f64` ([`rational_to_f64`] with a
//! [`Rounding`]) are correctly rounded in all three modes, including subnormals and overflow.
//!
//! # Soundness
//! Every bound is rounded outwards; no operation ever narrows an enclosure below what exact
//! arithmetic on the operand bounds would give. Division by an interval containing zero and
//! the square root of an interval that is entirely negative are errors ([`IntervalError`]);
//! the square root of an interval straddling zero uses 0 as its lower bound (the square root
//! of its non-negative part).
//!
//! # Example
//! ```
//! use tprf::numerics::interval::{BigInterval, F64Interval};
//! use tprf::parse_exact as q;
//! // √2 in f64: an enclosure two ulps wide.
//! let two = F64Interval::point(2.0).unwrap();
//! let r = two.sqrt().unwrap();
//! assert!(r.lo() < std::f64::consts::SQRT_2 && std::f64::consts::SQRT_2 < r.hi());
//! // √2 to 200 bits: lo² ≤ 2 ≤ hi², exactly.
//! let r = BigInterval::from_exact(&q("2").unwrap(), 200).sqrt(200).unwrap();
//! let (lo, hi) = r.to_exact_bounds();
//! assert!(&lo * &lo <= q("2").unwrap() && q("2").unwrap() <= &hi * &hi);
//! assert!(r.width().to_exact() < q("1e-58").unwrap());
//! ```

mod big;
mod dyadic;
mod float;
#[cfg(test)]
mod tests;

pub use big::BigInterval;
pub use dyadic::Dyadic;
pub use float::F64Interval;

use crate::scalar::Exact;
use num_bigint::BigUint;
use num_integer::Integer;
use num_traits::{Signed, Zero};

/// A rounding direction for conversions and dyadic rounding.
///
/// # Example
/// ```
/// use tprf::numerics::interval::{rational_to_f64, Rounding};
/// let x = tprf::parse_exact("-1/3").unwrap();
/// assert!(rational_to_f64(&x, Rounding::Down) < rational_to_f64(&x, Rounding::Up));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Rounding {
    /// Towards −∞.
    Down,
    /// Towards +∞.
    Up,
    /// To the nearest representable value, ties to even.
    Nearest,
}

/// Why an interval operation has no enclosure.
///
/// # Example
/// ```
/// use tprf::numerics::interval::{F64Interval, IntervalError};
/// let e = F64Interval::point(-4.0).unwrap().sqrt().unwrap_err();
/// assert!(matches!(e, IntervalError::NegativeSqrt { .. }));
/// assert!(e.to_string().contains("-4"));
/// ```
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntervalError {
    /// The divisor's enclosure contains zero.
    #[error("division by an interval that contains zero: [{lo}, {hi}]")]
    DivisionByZero {
        /// The divisor's lower bound (rounded down to `f64`).
        lo: f64,
        /// The divisor's upper bound (rounded up to `f64`).
        hi: f64,
    },
    /// The argument of a square root is entirely negative.
    #[error("square root of a negative interval: [{lo}, {hi}]")]
    NegativeSqrt {
        /// The argument's lower bound (rounded down to `f64`).
        lo: f64,
        /// The argument's upper bound (rounded up to `f64`).
        hi: f64,
    },
    /// Bounds that do not form an interval.
    #[error("invalid interval bounds lo = {lo}, hi = {hi}: bounds must not be NaN, lo ≤ hi, lo < +∞ and hi > −∞")]
    InvalidBounds {
        /// The lower bound given.
        lo: f64,
        /// The upper bound given.
        hi: f64,
    },
}

// ---------------------------------------------------------------------------------------------
// Directed conversion to f64
// ---------------------------------------------------------------------------------------------

/// How a magnitude is rounded: the sign is applied afterwards.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum MagRound {
    Floor,
    Ceil,
    NearestEven,
}

pub(super) fn mag_round(negative: bool, r: Rounding) -> MagRound {
    match (r, negative) {
        (Rounding::Nearest, _) => MagRound::NearestEven,
        (Rounding::Down, false) | (Rounding::Up, true) => MagRound::Floor,
        (Rounding::Down, true) | (Rounding::Up, false) => MagRound::Ceil,
    }
}

fn low_bits_nonzero(m: &BigUint, s: u64) -> bool {
    match m.trailing_zeros() {
        Some(tz) => tz < s,
        None => false,
    }
}

/// Rounds `(m + f) / 2^s` to an integer, where `0 ≤ f < 1` and `f > 0` exactly when `sticky`.
/// Round-to-nearest needs `s ≥ 1` whenever `sticky` is set (callers keep enough bits).
pub(super) fn shift_round_mag(m: &BigUint, s: u64, mode: MagRound, sticky: bool) -> BigUint {
    if s == 0 {
        return match mode {
            MagRound::Ceil if sticky => m + 1u32,
            _ => m.clone(),
        };
    }
    let q = m >> s;
    match mode {
        MagRound::Floor => q,
        MagRound::Ceil => {
            if sticky || low_bits_nonzero(m, s) {
                q + 1u32
            } else {
                q
            }
        }
        MagRound::NearestEven => {
            // Compare the discarded part with one half.
            let half_bit = m.bit(s - 1);
            let below_half_nonzero = low_bits_nonzero(m, s - 1) || sticky;
            if half_bit && (below_half_nonzero || q.bit(0)) {
                q + 1u32
            } else {
                q
            }
        }
    }
}

/// A non-negative `(m + f)·2^e` (0 ≤ f < 1, f > 0 iff `sticky`) rounded to `f64`. When
/// `sticky` is set, `m` must have at least 55 bits.
pub(super) fn mag_to_f64(m: &BigUint, e: i64, sticky: bool, mode: MagRound) -> f64 {
    if m.is_zero() {
        // Only reached without sticky (callers scale up first).
        return 0.0;
    }
    let b = m.bits() as i64;
    let top = b - 1 + e; // value in [2^top, 2^(top+1))
    if top > 1023 {
        return match mode {
            MagRound::Floor => f64::MAX,
            _ => f64::INFINITY,
        };
    }
    if top < -1080 {
        // Below half the smallest subnormal.
        return match mode {
            MagRound::Ceil => f64::from_bits(1),
            _ => 0.0,
        };
    }
    let q = (top - 52).max(-1074); // exponent of the last mantissa bit
    let shift = q - e;
    let mut mant = if shift <= 0 {
        m << ((-shift) as u64)
    } else {
        shift_round_mag(m, shift as u64, mode, sticky)
    };
    let mut q = q;
    if mant.bits() > 53 {
        // Rounded up to 2^53.
        mant >>= 1u32;
        q += 1;
    }
    let mant = u64::try_from(&mant).unwrap_or(0);
    if mant == 0 {
        return 0.0;
    }
    if mant >= 1u64 << 52 {
        let biased = q + 52 + 1023;
        if biased >= 2047 {
            return match mode {
                MagRound::Floor => f64::MAX,
                _ => f64::INFINITY,
            };
        }
        f64::from_bits(((biased as u64) << 52) | (mant - (1u64 << 52)))
    } else {
        // Subnormal: q == -1074.
        f64::from_bits(mant)
    }
}

/// An exact rational rounded to `f64` in the given direction: correctly rounded in every
/// mode, including subnormal results and overflow (which gives ±∞ when rounding away from
/// zero and ±[`f64::MAX`] when rounding towards it).
///
/// # Example
/// ```
/// use tprf::numerics::interval::{rational_to_f64, Rounding};
/// use tprf::parse_exact as q;
/// let third = q("1/3").unwrap();
/// let (lo, hi) = (rational_to_f64(&third, Rounding::Down), rational_to_f64(&third, Rounding::Up));
/// assert_eq!(hi, lo.next_up());
/// assert_eq!(rational_to_f64(&third, Rounding::Nearest), 1.0 / 3.0);
/// assert_eq!(rational_to_f64(&q("0.5").unwrap(), Rounding::Down), 0.5);
/// ```
pub fn rational_to_f64(x: &Exact, rounding: Rounding) -> f64 {
    if x.is_zero() {
        return 0.0;
    }
    let negative = x.is_negative();
    let mode = mag_round(negative, rounding);
    let p = x.numer().magnitude();
    let d = x.denom().magnitude();
    // floor(p·2^k / d) with at least 55 bits.
    let k = 56 + d.bits() as i64 - p.bits() as i64;
    let (num, den) = if k >= 0 {
        (p << (k as u64), d.clone())
    } else {
        (p.clone(), d << ((-k) as u64))
    };
    let (quot, rem) = num.div_rem(&den);
    let v = mag_to_f64(&quot, -k, !rem.is_zero(), mode);
    if negative {
        -v
    } else {
        v
    }
}

pub(super) fn exact_of_f64(x: f64) -> Option<Exact> {
    Exact::from_float(x)
}
