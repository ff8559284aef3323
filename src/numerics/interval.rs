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

use crate::scalar::Exact;
use num_bigint::{BigInt, BigUint, Sign};
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;

/// A rounding direction for conversions and dyadic rounding.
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
enum MagRound {
    Floor,
    Ceil,
    NearestEven,
}

fn mag_round(negative: bool, r: Rounding) -> MagRound {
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
fn shift_round_mag(m: &BigUint, s: u64, mode: MagRound, sticky: bool) -> BigUint {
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
fn mag_to_f64(m: &BigUint, e: i64, sticky: bool, mode: MagRound) -> f64 {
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

fn exact_of_f64(x: f64) -> Option<Exact> {
    Exact::from_float(x)
}

// ---------------------------------------------------------------------------------------------
// F64Interval
// ---------------------------------------------------------------------------------------------

/// A closed interval `[lo, hi]` of reals with `f64` bounds, rounded outwards on every
/// operation. Bounds may be infinite after overflow; they are never NaN.
///
/// # Example
/// ```
/// use tprf::numerics::interval::F64Interval;
/// let a = F64Interval::point(0.1).unwrap();
/// let s = a + a + a; // contains the exact sum of three copies of the double nearest 0.1
/// assert!(s.lo() <= 0.30000000000000004 && 0.30000000000000004 <= s.hi());
/// assert!(s.width() < 1e-15);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct F64Interval {
    lo: f64,
    hi: f64,
}

fn down(x: f64) -> f64 {
    if x.is_nan() {
        f64::NEG_INFINITY
    } else {
        x.next_down()
    }
}

fn up(x: f64) -> f64 {
    if x.is_nan() {
        f64::INFINITY
    } else {
        x.next_up()
    }
}

impl F64Interval {
    /// The whole real line.
    pub const ENTIRE: F64Interval = F64Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// The interval `[lo, hi]`; an error if a bound is NaN, `lo > hi`, `lo = +∞` or `hi = −∞`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// assert!(F64Interval::new(1.0, 2.0).is_ok());
    /// assert!(F64Interval::new(2.0, 1.0).is_err());
    /// assert!(F64Interval::new(f64::NAN, 1.0).is_err());
    /// ```
    pub fn new(lo: f64, hi: f64) -> Result<Self, IntervalError> {
        if lo.is_nan() || hi.is_nan() || lo > hi || lo == f64::INFINITY || hi == f64::NEG_INFINITY {
            return Err(IntervalError::InvalidBounds { lo, hi });
        }
        Ok(F64Interval { lo, hi })
    }

    /// The point interval `[x, x]`; an error for NaN and infinities.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// assert_eq!(F64Interval::point(1.5).unwrap().width(), 0.0);
    /// assert!(F64Interval::point(f64::INFINITY).is_err());
    /// ```
    pub fn point(x: f64) -> Result<Self, IntervalError> {
        if !x.is_finite() {
            return Err(IntervalError::InvalidBounds { lo: x, hi: x });
        }
        Ok(F64Interval { lo: x, hi: x })
    }

    /// The tightest `f64` interval containing an exact rational.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let i = F64Interval::from_exact(&tprf::parse_exact("1/10").unwrap());
    /// assert_eq!(i.hi(), i.lo().next_up());
    /// assert!(i.contains_exact(&tprf::parse_exact("1/10").unwrap()));
    /// ```
    pub fn from_exact(x: &Exact) -> Self {
        F64Interval {
            lo: rational_to_f64(x, Rounding::Down),
            hi: rational_to_f64(x, Rounding::Up),
        }
    }

    /// The tightest `f64` interval containing an integer.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let i = F64Interval::from_integer(&num_bigint::BigInt::from(3));
    /// assert_eq!((i.lo(), i.hi()), (3.0, 3.0));
    /// ```
    pub fn from_integer(n: &BigInt) -> Self {
        Self::from_exact(&Exact::from_integer(n.clone()))
    }

    /// The lower bound.
    ///
    /// # Example
    /// ```
    /// assert_eq!(tprf::numerics::interval::F64Interval::new(1.0, 2.0).unwrap().lo(), 1.0);
    /// ```
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// The upper bound.
    ///
    /// # Example
    /// ```
    /// assert_eq!(tprf::numerics::interval::F64Interval::new(1.0, 2.0).unwrap().hi(), 2.0);
    /// ```
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// The width `hi − lo`, rounded up.
    ///
    /// # Example
    /// ```
    /// assert_eq!(tprf::numerics::interval::F64Interval::new(1.0, 3.0).unwrap().width(), 2.0);
    /// ```
    pub fn width(&self) -> f64 {
        let w = self.hi - self.lo;
        if w == 0.0 {
            0.0
        } else {
            up(w)
        }
    }

    /// The midpoint (rounded to nearest; not an enclosure).
    ///
    /// # Example
    /// ```
    /// assert_eq!(tprf::numerics::interval::F64Interval::new(1.0, 3.0).unwrap().midpoint(), 2.0);
    /// ```
    pub fn midpoint(&self) -> f64 {
        if self.lo.is_finite() && self.hi.is_finite() {
            self.lo / 2.0 + self.hi / 2.0
        } else if self.lo.is_finite() {
            f64::MAX
        } else if self.hi.is_finite() {
            f64::MIN
        } else {
            0.0
        }
    }

    /// Whether `x` lies in the interval.
    ///
    /// # Example
    /// ```
    /// assert!(tprf::numerics::interval::F64Interval::new(1.0, 3.0).unwrap().contains(3.0));
    /// ```
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether the exact rational `x` lies in the interval (decided exactly).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// use tprf::parse_exact as q;
    /// // The double nearest 0.1 is 0.1000000000000000055…, above 1/10:
    /// assert!(F64Interval::new(0.0, 0.1).unwrap().contains_exact(&q("1/10").unwrap()));
    /// // the double nearest 0.3 is 0.2999999999999999888…, below 3/10:
    /// assert!(!F64Interval::new(0.0, 0.3).unwrap().contains_exact(&q("3/10").unwrap()));
    /// ```
    pub fn contains_exact(&self, x: &Exact) -> bool {
        let above_lo = match exact_of_f64(self.lo) {
            Some(l) => l <= *x,
            None => self.lo == f64::NEG_INFINITY,
        };
        let below_hi = match exact_of_f64(self.hi) {
            Some(h) => *x <= h,
            None => self.hi == f64::INFINITY,
        };
        above_lo && below_hi
    }

    /// The sign of every point of the interval, when they all share one: `Some(Equal)` only
    /// for `[0, 0]`.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::numerics::interval::F64Interval;
    /// assert_eq!(F64Interval::new(1.0, 2.0).unwrap().sign(), Some(Ordering::Greater));
    /// assert_eq!(F64Interval::new(-1.0, 2.0).unwrap().sign(), None);
    /// ```
    pub fn sign(&self) -> Option<Ordering> {
        if self.lo > 0.0 {
            Some(Ordering::Greater)
        } else if self.hi < 0.0 {
            Some(Ordering::Less)
        } else if self.lo == 0.0 && self.hi == 0.0 {
            Some(Ordering::Equal)
        } else {
            None
        }
    }

    /// The order of every point of `self` against every point of `other`, when the intervals
    /// are disjoint (`Equal` only when both are the same point).
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::numerics::interval::F64Interval;
    /// let a = F64Interval::new(1.0, 2.0).unwrap();
    /// let b = F64Interval::new(3.0, 4.0).unwrap();
    /// assert_eq!(a.order(&b), Some(Ordering::Less));
    /// assert_eq!(a.order(&a), None);
    /// ```
    pub fn order(&self, other: &F64Interval) -> Option<Ordering> {
        if self.hi < other.lo {
            Some(Ordering::Less)
        } else if self.lo > other.hi {
            Some(Ordering::Greater)
        } else if self.lo == self.hi && other.lo == other.hi && self.lo == other.lo {
            Some(Ordering::Equal)
        } else {
            None
        }
    }

    /// The smallest interval containing both.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let h = F64Interval::point(1.0).unwrap().hull(&F64Interval::point(3.0).unwrap());
    /// assert_eq!((h.lo(), h.hi()), (1.0, 3.0));
    /// ```
    pub fn hull(&self, other: &F64Interval) -> F64Interval {
        F64Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    fn add_bound(a: f64, b: f64, round: fn(f64) -> f64) -> f64 {
        if a == 0.0 {
            b
        } else if b == 0.0 {
            a
        } else {
            round(a + b)
        }
    }

    fn mul_bound(a: f64, b: f64, round: fn(f64) -> f64) -> f64 {
        if a == 0.0 || b == 0.0 {
            0.0
        } else {
            round(a * b)
        }
    }

    /// `[a] · [b] ⊆` the result: the minimum and maximum of the four bound products.
    fn mul_interval(&self, other: &F64Interval) -> F64Interval {
        let c = [
            (self.lo, other.lo),
            (self.lo, other.hi),
            (self.hi, other.lo),
            (self.hi, other.hi),
        ];
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (a, b) in c {
            lo = lo.min(Self::mul_bound(a, b, down));
            hi = hi.max(Self::mul_bound(a, b, up));
        }
        F64Interval { lo, hi }
    }

    /// The square `{x² : x ∈ self}` (tighter than `self · self` when the interval straddles 0).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let s = F64Interval::new(-1.0, 2.0).unwrap().square();
    /// assert_eq!(s.lo(), 0.0);
    /// assert!(s.hi() >= 4.0);
    /// ```
    pub fn square(&self) -> F64Interval {
        let (a, b) = (self.lo.abs(), self.hi.abs());
        let (small, large) = if self.lo <= 0.0 && self.hi >= 0.0 {
            (0.0, a.max(b))
        } else {
            (a.min(b), a.max(b))
        };
        F64Interval {
            lo: Self::mul_bound(small, small, down).max(0.0),
            hi: Self::mul_bound(large, large, up),
        }
    }

    /// The quotient; an error when the divisor contains zero.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let one = F64Interval::point(1.0).unwrap();
    /// let three = F64Interval::point(3.0).unwrap();
    /// let t = one.div(&three).unwrap();
    /// assert!(t.contains_exact(&tprf::parse_exact("1/3").unwrap()));
    /// assert!(one.div(&F64Interval::new(-1.0, 1.0).unwrap()).is_err());
    /// ```
    pub fn div(&self, other: &F64Interval) -> Result<F64Interval, IntervalError> {
        if other.lo <= 0.0 && other.hi >= 0.0 {
            return Err(IntervalError::DivisionByZero {
                lo: other.lo,
                hi: other.hi,
            });
        }
        let c = [
            (self.lo, other.lo),
            (self.lo, other.hi),
            (self.hi, other.lo),
            (self.hi, other.hi),
        ];
        let mut lo = f64::INFINITY;
        let mut hi = f64::NEG_INFINITY;
        for (a, b) in c {
            if a == 0.0 {
                lo = lo.min(0.0);
                hi = hi.max(0.0);
                continue;
            }
            let q = a / b;
            if q.is_nan() {
                return Ok(F64Interval::ENTIRE);
            }
            lo = lo.min(down(q));
            hi = hi.max(up(q));
        }
        Ok(F64Interval { lo, hi })
    }

    /// The square root; an error when the interval is entirely negative. A lower bound below
    /// zero is treated as zero.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// let r = F64Interval::new(4.0, 9.0).unwrap().sqrt().unwrap();
    /// assert!(r.lo() <= 2.0 && 3.0 <= r.hi());
    /// assert!(F64Interval::point(-1.0).unwrap().sqrt().is_err());
    /// ```
    pub fn sqrt(&self) -> Result<F64Interval, IntervalError> {
        if self.hi < 0.0 {
            return Err(IntervalError::NegativeSqrt {
                lo: self.lo,
                hi: self.hi,
            });
        }
        let lo = if self.lo <= 0.0 {
            0.0
        } else {
            down(self.lo.sqrt()).max(0.0)
        };
        let hi = if self.hi == 0.0 {
            0.0
        } else {
            up(self.hi.sqrt())
        };
        Ok(F64Interval { lo, hi })
    }
}

impl std::ops::Add for F64Interval {
    type Output = F64Interval;
    fn add(self, other: F64Interval) -> F64Interval {
        F64Interval {
            lo: Self::add_bound(self.lo, other.lo, down),
            hi: Self::add_bound(self.hi, other.hi, up),
        }
    }
}

impl std::ops::Neg for F64Interval {
    type Output = F64Interval;
    fn neg(self) -> F64Interval {
        F64Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl std::ops::Sub for F64Interval {
    type Output = F64Interval;
    fn sub(self, other: F64Interval) -> F64Interval {
        self + (-other)
    }
}

impl std::ops::Mul for F64Interval {
    type Output = F64Interval;
    fn mul(self, other: F64Interval) -> F64Interval {
        self.mul_interval(&other)
    }
}

// ---------------------------------------------------------------------------------------------
// Dyadic numbers
// ---------------------------------------------------------------------------------------------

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
    fn at_level(&self, level: i64, rounding: Rounding) -> BigInt {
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
    fn add_round(a: &Dyadic, b: &Dyadic, prec: u64, rounding: Rounding) -> Dyadic {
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

    fn mul_exact(a: &Dyadic, b: &Dyadic) -> Dyadic {
        if a.is_zero() || b.is_zero() {
            return Dyadic::zero();
        }
        Dyadic::new(
            &a.mantissa * &b.mantissa,
            a.exponent.saturating_add(b.exponent),
        )
    }

    /// `a / b` rounded to `prec` bits; `None` when `b = 0`.
    fn div_round(a: &Dyadic, b: &Dyadic, prec: u64, rounding: Rounding) -> Option<Dyadic> {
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
    fn sqrt_round(a: &Dyadic, prec: u64, rounding: Rounding) -> Option<Dyadic> {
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

// ---------------------------------------------------------------------------------------------
// BigInterval
// ---------------------------------------------------------------------------------------------

/// A closed interval with [`Dyadic`] bounds; every operation rounds outwards to a requested
/// precision in bits.
///
/// # Example
/// ```
/// use tprf::numerics::interval::BigInterval;
/// use tprf::parse_exact as q;
/// // (1 + √5)/2 to 128 bits, then φ² − φ − 1 encloses zero.
/// let prec = 128;
/// let five = BigInterval::from_exact(&q("5").unwrap(), prec);
/// let one = BigInterval::from_exact(&q("1").unwrap(), prec);
/// let half = BigInterval::from_exact(&q("1/2").unwrap(), prec);
/// let phi = one.add(&five.sqrt(prec).unwrap(), prec).mul(&half, prec);
/// let z = phi.square(prec).sub(&phi, prec).sub(&one, prec);
/// assert!(z.contains_exact(&q("0").unwrap()));
/// assert!(z.width().to_exact() < q("1e-36").unwrap());
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct BigInterval {
    lo: Dyadic,
    hi: Dyadic,
}

impl BigInterval {
    /// The interval `[lo, hi]`; `None` when `lo > hi`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{BigInterval, Dyadic};
    /// assert!(BigInterval::new(Dyadic::zero(), Dyadic::new(1.into(), 0)).is_some());
    /// assert!(BigInterval::new(Dyadic::new(1.into(), 0), Dyadic::zero()).is_none());
    /// ```
    pub fn new(lo: Dyadic, hi: Dyadic) -> Option<Self> {
        (lo <= hi).then_some(BigInterval { lo, hi })
    }

    /// The point interval `[x, x]`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{BigInterval, Dyadic};
    /// assert!(BigInterval::point(Dyadic::zero()).width().is_zero());
    /// ```
    pub fn point(x: Dyadic) -> Self {
        BigInterval {
            lo: x.clone(),
            hi: x,
        }
    }

    /// An enclosure of a rational with bounds of at most `prec` bits (a point when the
    /// rational is such a dyadic).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let i = BigInterval::from_exact(&tprf::parse_exact("1/3").unwrap(), 64);
    /// assert!(i.contains_exact(&tprf::parse_exact("1/3").unwrap()));
    /// assert!(BigInterval::from_exact(&tprf::parse_exact("3/4").unwrap(), 64).width().is_zero());
    /// ```
    pub fn from_exact(x: &Exact, prec: u64) -> Self {
        BigInterval {
            lo: Dyadic::from_exact(x, prec, Rounding::Down),
            hi: Dyadic::from_exact(x, prec, Rounding::Up),
        }
    }

    /// An enclosure of an integer with bounds of at most `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// assert!(BigInterval::from_integer(&5.into(), 64).width().is_zero());
    /// ```
    pub fn from_integer(n: &BigInt, prec: u64) -> Self {
        let d = Dyadic::from_integer(n);
        BigInterval {
            lo: d.round(prec, Rounding::Down),
            hi: d.round(prec, Rounding::Up),
        }
    }

    /// The lower bound.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// assert!(BigInterval::from_integer(&0.into(), 8).lo().is_zero());
    /// ```
    pub fn lo(&self) -> &Dyadic {
        &self.lo
    }

    /// The upper bound.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// assert!(BigInterval::from_integer(&0.into(), 8).hi().is_zero());
    /// ```
    pub fn hi(&self) -> &Dyadic {
        &self.hi
    }

    /// The exact width `hi − lo`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{BigInterval, Dyadic};
    /// let i = BigInterval::new(Dyadic::zero(), Dyadic::new(3.into(), -1)).unwrap();
    /// assert_eq!(i.width().to_exact(), tprf::parse_exact("3/2").unwrap());
    /// ```
    pub fn width(&self) -> Dyadic {
        let level = self.lo.exponent.min(self.hi.exponent);
        let lo = self.lo.at_level(level, Rounding::Down);
        let hi = self.hi.at_level(level, Rounding::Up);
        Dyadic::new(hi - lo, level)
    }

    /// The bounds as exact rationals.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let (lo, hi) = BigInterval::from_integer(&7.into(), 8).to_exact_bounds();
    /// assert_eq!(lo, hi);
    /// ```
    pub fn to_exact_bounds(&self) -> (Exact, Exact) {
        (self.lo.to_exact(), self.hi.to_exact())
    }

    /// The bounds rounded outwards to `f64`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let i = BigInterval::from_exact(&tprf::parse_exact("1/3").unwrap(), 200);
    /// let (lo, hi) = i.to_f64_bounds();
    /// assert_eq!(hi, lo.next_up());
    /// ```
    pub fn to_f64_bounds(&self) -> (f64, f64) {
        (self.lo.to_f64(Rounding::Down), self.hi.to_f64(Rounding::Up))
    }

    /// The enclosure as an [`F64Interval`] (outwards).
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let i = BigInterval::from_integer(&2.into(), 8).to_f64_interval();
    /// assert_eq!((i.lo(), i.hi()), (2.0, 2.0));
    /// ```
    pub fn to_f64_interval(&self) -> F64Interval {
        let (lo, hi) = self.to_f64_bounds();
        F64Interval { lo, hi }
    }

    /// Whether the exact rational `x` lies in the interval.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let i = BigInterval::from_exact(&tprf::parse_exact("1/3").unwrap(), 8);
    /// assert!(i.contains_exact(&tprf::parse_exact("1/3").unwrap()));
    /// assert!(!i.contains_exact(&tprf::parse_exact("1/2").unwrap()));
    /// ```
    pub fn contains_exact(&self, x: &Exact) -> bool {
        matches!(self.compare_exact(x), None | Some(Ordering::Equal))
    }

    /// The position of the interval relative to the rational `x`: `Less` when every point is
    /// below it, `Greater` when every point is above it, `Equal` when the interval is the
    /// point `x`, `None` when `x` lies in a non-degenerate interval.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::numerics::interval::BigInterval;
    /// use tprf::parse_exact as q;
    /// let i = BigInterval::from_exact(&q("1/3").unwrap(), 64);
    /// assert_eq!(i.compare_exact(&q("1/2").unwrap()), Some(Ordering::Less));
    /// assert_eq!(i.compare_exact(&q("1/3").unwrap()), None);
    /// ```
    pub fn compare_exact(&self, x: &Exact) -> Option<Ordering> {
        let lo = self.lo.to_exact();
        if lo > *x {
            return Some(Ordering::Greater);
        }
        let hi = self.hi.to_exact();
        if hi < *x {
            return Some(Ordering::Less);
        }
        if lo == hi {
            return Some(Ordering::Equal);
        }
        None
    }

    /// The sign shared by every point (`Some(Equal)` only for `[0, 0]`), or `None` when the
    /// interval contains zero and other points.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::numerics::interval::BigInterval;
    /// assert_eq!(BigInterval::from_integer(&(-2).into(), 8).sign(), Some(Ordering::Less));
    /// ```
    pub fn sign(&self) -> Option<Ordering> {
        let zero = Dyadic::zero();
        if self.lo > zero {
            Some(Ordering::Greater)
        } else if self.hi < zero {
            Some(Ordering::Less)
        } else if self.lo.is_zero() && self.hi.is_zero() {
            Some(Ordering::Equal)
        } else {
            None
        }
    }

    /// The order of every point of `self` against every point of `other`, when the
    /// intervals are disjoint (`Equal` only when both are the same point).
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&1.into(), 8);
    /// let b = BigInterval::from_integer(&2.into(), 8);
    /// assert_eq!(a.order(&b), Some(Ordering::Less));
    /// ```
    pub fn order(&self, other: &BigInterval) -> Option<Ordering> {
        if self.hi < other.lo {
            Some(Ordering::Less)
        } else if self.lo > other.hi {
            Some(Ordering::Greater)
        } else if self.lo == self.hi && other.lo == other.hi && self.lo == other.lo {
            Some(Ordering::Equal)
        } else {
            None
        }
    }

    /// `−self`.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let i = BigInterval::from_integer(&2.into(), 8).neg();
    /// assert_eq!(i.hi().to_exact(), tprf::parse_exact("-2").unwrap());
    /// ```
    pub fn neg(&self) -> BigInterval {
        BigInterval {
            lo: -&self.hi,
            hi: -&self.lo,
        }
    }

    /// The sum, rounded outwards to `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&2.into(), 8);
    /// assert_eq!(a.add(&a, 8).lo().to_exact(), tprf::parse_exact("4").unwrap());
    /// ```
    pub fn add(&self, other: &BigInterval, prec: u64) -> BigInterval {
        BigInterval {
            lo: Dyadic::add_round(&self.lo, &other.lo, prec, Rounding::Down),
            hi: Dyadic::add_round(&self.hi, &other.hi, prec, Rounding::Up),
        }
    }

    /// The difference, rounded outwards to `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&2.into(), 8);
    /// assert!(a.sub(&a, 8).width().is_zero());
    /// ```
    pub fn sub(&self, other: &BigInterval, prec: u64) -> BigInterval {
        self.add(&other.neg(), prec)
    }

    /// The product, rounded outwards to `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&3.into(), 8);
    /// assert_eq!(a.mul(&a, 8).hi().to_exact(), tprf::parse_exact("9").unwrap());
    /// ```
    pub fn mul(&self, other: &BigInterval, prec: u64) -> BigInterval {
        let products = [
            Dyadic::mul_exact(&self.lo, &other.lo),
            Dyadic::mul_exact(&self.lo, &other.hi),
            Dyadic::mul_exact(&self.hi, &other.lo),
            Dyadic::mul_exact(&self.hi, &other.hi),
        ];
        let mut min = &products[0];
        let mut max = &products[0];
        for p in &products[1..] {
            if p < min {
                min = p;
            }
            if p > max {
                max = p;
            }
        }
        BigInterval {
            lo: min.round(prec, Rounding::Down),
            hi: max.round(prec, Rounding::Up),
        }
    }

    /// The product with an exact rational, rounded outwards to `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&3.into(), 64);
    /// let t = a.mul_exact(&tprf::parse_exact("1/3").unwrap(), 64);
    /// assert!(t.contains_exact(&tprf::parse_exact("1").unwrap()));
    /// ```
    pub fn mul_exact(&self, x: &Exact, prec: u64) -> BigInterval {
        if x.is_integer() {
            let d = Dyadic::from_integer(x.numer());
            if d.mantissa_bits() <= prec {
                return self.mul(&BigInterval::point(d), prec);
            }
        }
        let xi = BigInterval::from_exact(x, prec + 2);
        self.mul(&xi, prec)
    }

    /// The square `{x² : x ∈ self}`, rounded outwards to `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::{BigInterval, Dyadic};
    /// let i = BigInterval::new(Dyadic::new((-1).into(), 0), Dyadic::new(2.into(), 0)).unwrap();
    /// let s = i.square(8);
    /// assert!(s.lo().is_zero());
    /// assert_eq!(s.hi().to_exact(), tprf::parse_exact("4").unwrap());
    /// ```
    pub fn square(&self, prec: u64) -> BigInterval {
        let zero = Dyadic::zero();
        if self.lo >= zero {
            BigInterval {
                lo: Dyadic::mul_exact(&self.lo, &self.lo).round(prec, Rounding::Down),
                hi: Dyadic::mul_exact(&self.hi, &self.hi).round(prec, Rounding::Up),
            }
        } else if self.hi <= zero {
            BigInterval {
                lo: Dyadic::mul_exact(&self.hi, &self.hi).round(prec, Rounding::Down),
                hi: Dyadic::mul_exact(&self.lo, &self.lo).round(prec, Rounding::Up),
            }
        } else {
            let a = Dyadic::mul_exact(&self.lo, &self.lo);
            let b = Dyadic::mul_exact(&self.hi, &self.hi);
            BigInterval {
                lo: zero,
                hi: a.max(b).round(prec, Rounding::Up),
            }
        }
    }

    /// The quotient, rounded outwards to `prec` bits; an error when the divisor contains 0.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let one = BigInterval::from_integer(&1.into(), 64);
    /// let three = BigInterval::from_integer(&3.into(), 64);
    /// let t = one.div(&three, 64).unwrap();
    /// assert!(t.contains_exact(&tprf::parse_exact("1/3").unwrap()));
    /// assert!(one.div(&BigInterval::from_integer(&0.into(), 64), 64).is_err());
    /// ```
    pub fn div(&self, other: &BigInterval, prec: u64) -> Result<BigInterval, IntervalError> {
        let zero = Dyadic::zero();
        if other.lo <= zero && other.hi >= zero {
            let (lo, hi) = other.to_f64_bounds();
            return Err(IntervalError::DivisionByZero { lo, hi });
        }
        let (a, b) = if other.lo > zero {
            (self.clone(), other.clone())
        } else {
            (self.neg(), other.neg())
        };
        // b > 0: the quotient is monotone increasing in a, and its extremes use b's bounds.
        let q = |x: &Dyadic, y: &Dyadic, r: Rounding| Dyadic::div_round(x, y, prec, r);
        let lo_candidates = [
            q(&a.lo, &b.lo, Rounding::Down),
            q(&a.lo, &b.hi, Rounding::Down),
        ];
        let hi_candidates = [q(&a.hi, &b.lo, Rounding::Up), q(&a.hi, &b.hi, Rounding::Up)];
        let mut lo: Option<Dyadic> = None;
        for c in lo_candidates.into_iter().flatten() {
            lo = Some(match lo {
                Some(l) if l <= c => l,
                _ => c,
            });
        }
        let mut hi: Option<Dyadic> = None;
        for c in hi_candidates.into_iter().flatten() {
            hi = Some(match hi {
                Some(h) if h >= c => h,
                _ => c,
            });
        }
        match (lo, hi) {
            (Some(lo), Some(hi)) => Ok(BigInterval { lo, hi }),
            _ => {
                let (lo, hi) = other.to_f64_bounds();
                Err(IntervalError::DivisionByZero { lo, hi })
            }
        }
    }

    /// The square root, rounded outwards to `prec` bits (integer square roots of the scaled
    /// mantissas); an error when the interval is entirely negative. A lower bound below zero
    /// is treated as zero.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let r = BigInterval::from_integer(&2.into(), 100).sqrt(100).unwrap();
    /// let (lo, hi) = r.to_exact_bounds();
    /// let two = tprf::parse_exact("2").unwrap();
    /// assert!(&lo * &lo <= two && two <= &hi * &hi);
    /// assert!(BigInterval::from_integer(&(-1).into(), 8).sqrt(8).is_err());
    /// ```
    pub fn sqrt(&self, prec: u64) -> Result<BigInterval, IntervalError> {
        let zero = Dyadic::zero();
        if self.hi < zero {
            let (lo, hi) = self.to_f64_bounds();
            return Err(IntervalError::NegativeSqrt { lo, hi });
        }
        let lo = if self.lo <= zero {
            zero
        } else {
            Dyadic::sqrt_round(&self.lo, prec, Rounding::Down).unwrap_or_else(Dyadic::zero)
        };
        let hi = Dyadic::sqrt_round(&self.hi, prec, Rounding::Up).unwrap_or_else(Dyadic::zero);
        Ok(BigInterval { lo, hi })
    }

    /// The smallest interval containing both.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let h = BigInterval::from_integer(&1.into(), 8).hull(&BigInterval::from_integer(&3.into(), 8));
    /// assert_eq!(h.width().to_exact(), tprf::parse_exact("2").unwrap());
    /// ```
    pub fn hull(&self, other: &BigInterval) -> BigInterval {
        BigInterval {
            lo: (&self.lo).min(&other.lo).clone(),
            hi: (&self.hi).max(&other.hi).clone(),
        }
    }

    /// The intersection, or `None` when the intervals are disjoint.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::BigInterval;
    /// let a = BigInterval::from_integer(&1.into(), 8).hull(&BigInterval::from_integer(&3.into(), 8));
    /// let b = BigInterval::from_integer(&2.into(), 8).hull(&BigInterval::from_integer(&5.into(), 8));
    /// assert_eq!(a.intersect(&b).unwrap().width().to_exact(), tprf::parse_exact("1").unwrap());
    /// ```
    pub fn intersect(&self, other: &BigInterval) -> Option<BigInterval> {
        let lo = (&self.lo).max(&other.lo).clone();
        let hi = (&self.hi).min(&other.hi).clone();
        BigInterval::new(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn ex(x: f64) -> Exact {
        Exact::from_float(x).unwrap()
    }

    fn q(s: &str) -> Exact {
        crate::parse_exact(s).unwrap()
    }

    #[test]
    fn directed_rational_conversion_brackets_and_is_adjacent() {
        // 1/3, 2/3, 1/10 are not dyadic, so Down and Up are adjacent doubles around them.
        for s in ["1/3", "2/3", "1/10", "-1/10", "7/3", "1e-310", "-3e-320"] {
            let x = q(s);
            let lo = rational_to_f64(&x, Rounding::Down);
            let hi = rational_to_f64(&x, Rounding::Up);
            assert!(ex(lo) < x && x < ex(hi), "{s}");
            assert_eq!(hi, lo.next_up(), "{s}");
            let n = rational_to_f64(&x, Rounding::Nearest);
            assert!(n == lo || n == hi);
            // Nearest: the other candidate is not closer.
            let (dn, do_) = if n == lo {
                (&x - ex(lo), ex(hi) - &x)
            } else {
                (ex(hi) - &x, &x - ex(lo))
            };
            assert!(dn <= do_, "{s}");
        }
        // Dyadic values convert exactly in every mode.
        for s in ["1/2", "-3/4", "1024", "0"] {
            let x = q(s);
            for r in [Rounding::Down, Rounding::Up, Rounding::Nearest] {
                assert_eq!(ex(rational_to_f64(&x, r)), x);
            }
        }
        // Overflow: 2^1100.
        let big = Exact::from_integer(BigInt::one() << 1100u32);
        assert_eq!(rational_to_f64(&big, Rounding::Down), f64::MAX);
        assert_eq!(rational_to_f64(&big, Rounding::Up), f64::INFINITY);
        assert_eq!(rational_to_f64(&-big, Rounding::Up), f64::MIN);
        // Below the smallest subnormal: 2^-1100 rounds down to 0, up to 2^-1074.
        let tiny = Exact::new(BigInt::one(), BigInt::one() << 1100u32);
        assert_eq!(rational_to_f64(&tiny, Rounding::Down), 0.0);
        assert_eq!(rational_to_f64(&tiny, Rounding::Up), f64::from_bits(1));
        assert_eq!(rational_to_f64(&tiny, Rounding::Nearest), 0.0);
    }

    #[test]
    fn nearest_ties_go_to_even() {
        // 2^53 + 1 is halfway between 2^53 and 2^53 + 2: the even mantissa is 2^53.
        let x = Exact::from_integer(BigInt::from((1u64 << 53) + 1));
        assert_eq!(rational_to_f64(&x, Rounding::Nearest), 9007199254740992.0);
        // 2^53 + 3 is halfway between 2^53 + 2 and 2^53 + 4: the even one is 2^53 + 4.
        let x = Exact::from_integer(BigInt::from((1u64 << 53) + 3));
        assert_eq!(rational_to_f64(&x, Rounding::Nearest), 9007199254740996.0);
    }

    #[test]
    fn f64_errors_not_panics() {
        assert!(F64Interval::new(f64::NAN, 0.0).is_err());
        assert!(F64Interval::new(1.0, 0.0).is_err());
        assert!(F64Interval::point(f64::NEG_INFINITY).is_err());
        let z = F64Interval::new(-1.0, 0.0).unwrap();
        assert!(F64Interval::point(1.0).unwrap().div(&z).is_err());
        assert!(F64Interval::new(-2.0, -1.0).unwrap().sqrt().is_err());
        // Overflow gives an infinite bound, never NaN.
        let m = F64Interval::point(f64::MAX).unwrap();
        let s = m + m;
        assert_eq!(s.hi(), f64::INFINITY);
        assert!(s.lo() <= f64::MAX);
        let p = (m * m) - (m * m);
        assert!(!p.lo().is_nan() && !p.hi().is_nan());
    }

    #[test]
    fn big_errors_not_panics() {
        let z = BigInterval::from_integer(&BigInt::zero(), 8);
        let one = BigInterval::from_integer(&BigInt::one(), 8);
        assert!(one.div(&z, 8).is_err());
        assert!(one.neg().sqrt(8).is_err());
        // Straddling zero: the square root of the non-negative part.
        let s = one.neg().hull(&one).sqrt(8).unwrap();
        assert!(s.lo().is_zero());
        assert_eq!(s.hi().to_exact(), q("1"));
    }

    #[test]
    fn add_with_huge_exponent_gap_is_bounded_and_sound() {
        // 1 + 2^-100000 at 64 bits: the tiny addend only moves the upper bound one ulp.
        let one = BigInterval::point(Dyadic::from_integer(&BigInt::one()));
        let tiny = BigInterval::point(Dyadic::new(BigInt::one(), -100_000));
        let s = one.add(&tiny, 64);
        assert_eq!(s.lo().to_exact(), q("1"));
        assert!(s.hi().to_exact() > q("1"));
        assert!(s.width().to_exact() < q("1e-18"));
        let d = one.sub(&tiny, 64);
        assert!(d.lo().to_exact() < q("1"));
        assert_eq!(d.hi().to_exact(), q("1"));
    }

    fn finite() -> impl Strategy<Value = f64> {
        prop_oneof![
            -1e6f64..1e6,
            -1e-6f64..1e-6,
            (-1e300f64..1e300),
            Just(0.0),
            Just(1.0),
            Just(-0.5)
        ]
    }

    fn f64_interval() -> impl Strategy<Value = (f64, f64)> {
        (finite(), finite()).prop_map(|(a, b)| if a <= b { (a, b) } else { (b, a) })
    }

    fn contains(i: &F64Interval, x: &Exact) -> bool {
        i.contains_exact(x)
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 400,
            failure_persistence: Some(Box::new(
                proptest::test_runner::FileFailurePersistence::Direct(
                    "proptest-regressions/numerics_interval.txt",
                ),
            )),
            ..ProptestConfig::default()
        })]

        /// The exact result of each operation on the interval endpoints (computed in exact
        /// rationals) lies in the f64 result.
        #[test]
        fn f64_ops_enclose_exact_results(a in f64_interval(), b in f64_interval()) {
            let ia = F64Interval::new(a.0, a.1).unwrap();
            let ib = F64Interval::new(b.0, b.1).unwrap();
            let (ea, eb) = ([ex(a.0), ex(a.1)], [ex(b.0), ex(b.1)]);
            for x in &ea {
                for y in &eb {
                    prop_assert!(contains(&(ia + ib), &(x + y)));
                    prop_assert!(contains(&(ia - ib), &(x - y)));
                    prop_assert!(contains(&(ia * ib), &(x * y)));
                    if let Ok(d) = ia.div(&ib) {
                        prop_assert!(contains(&d, &(x / y)));
                    }
                }
                prop_assert!(contains(&ia.square(), &(x * x)));
                if let Ok(r) = ia.sqrt() {
                    if !x.is_negative() {
                        // lo² ≤ x ≤ hi², exactly.
                        let (l, h) = (ex(r.lo()), ex(r.hi()));
                        prop_assert!(&l * &l <= *x);
                        prop_assert!(r.hi().is_infinite() || *x <= &h * &h);
                    }
                }
            }
        }

        /// Big intervals: sums, products, quotients and roots of rationals at a random
        /// precision contain the exact value; square roots are checked by squaring.
        #[test]
        fn big_ops_enclose_exact_results(
            an in -10_000i64..10_000, ad in 1i64..1000,
            bn in -10_000i64..10_000, bd in 1i64..1000,
            prec in 8u64..300,
        ) {
            let x = Exact::new(an.into(), ad.into());
            let y = Exact::new(bn.into(), bd.into());
            let ix = BigInterval::from_exact(&x, prec);
            let iy = BigInterval::from_exact(&y, prec);
            prop_assert!(ix.contains_exact(&x));
            prop_assert!(ix.add(&iy, prec).contains_exact(&(&x + &y)));
            prop_assert!(ix.sub(&iy, prec).contains_exact(&(&x - &y)));
            prop_assert!(ix.mul(&iy, prec).contains_exact(&(&x * &y)));
            prop_assert!(ix.square(prec).contains_exact(&(&x * &x)));
            prop_assert!(ix.mul_exact(&y, prec).contains_exact(&(&x * &y)));
            if !y.is_zero() {
                if let Ok(d) = ix.div(&iy, prec) {
                    prop_assert!(d.contains_exact(&(&x / &y)));
                }
            }
            if !x.is_negative() {
                let r = ix.sqrt(prec).unwrap();
                let (l, h) = r.to_exact_bounds();
                prop_assert!(&l * &l <= x && x <= &h * &h);
                // Width: relative 2^-(prec-3) of the value (or absolute near 0).
                let w = r.width().to_exact();
                let bound = (&h + Exact::one()) * Exact::new(BigInt::one(), BigInt::one() << (prec - 3));
                prop_assert!(w <= bound, "width {} > {}", w, bound);
            }
            // f64 bounds of the big enclosure are outward.
            let (fl, fh) = ix.to_f64_bounds();
            prop_assert!(ex(fl) <= x && x <= ex(fh));
        }

        /// Dyadic ordering agrees with exact rational ordering.
        #[test]
        fn dyadic_order_is_exact(am in -1000i64..1000, ae in -80i64..80, bm in -1000i64..1000, be in -80i64..80) {
            let a = Dyadic::new(am.into(), ae);
            let b = Dyadic::new(bm.into(), be);
            prop_assert_eq!(a.cmp(&b), a.to_exact().cmp(&b.to_exact()));
        }

        /// Directed conversion brackets and Nearest is one of the brackets, for rationals
        /// across the whole exponent range.
        #[test]
        fn rational_to_f64_is_correct(n in 1u64..u64::MAX, d in 1u64..u64::MAX, shift in -1200i32..1100, neg in any::<bool>()) {
            let mut x = Exact::new(n.into(), d.into());
            x = if shift >= 0 { x * Exact::from_integer(BigInt::one() << shift as u32) }
                else { x / Exact::from_integer(BigInt::one() << (-shift) as u32) };
            if neg { x = -x; }
            let lo = rational_to_f64(&x, Rounding::Down);
            let hi = rational_to_f64(&x, Rounding::Up);
            let near = rational_to_f64(&x, Rounding::Nearest);
            prop_assert!(lo <= hi);
            if lo.is_finite() { prop_assert!(ex(lo) <= x); }
            if hi.is_finite() { prop_assert!(x <= ex(hi)); }
            prop_assert!(near == lo || near == hi);
            if lo.is_finite() && hi.is_finite() && lo != hi {
                prop_assert_eq!(hi, lo.next_up());
            }
        }
    }
}
