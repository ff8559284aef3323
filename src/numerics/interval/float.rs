//! [`F64Interval`]: `f64` bounds stepped outwards one ulp after every operation.

use super::{exact_of_f64, rational_to_f64, IntervalError, Rounding};
use crate::scalar::Exact;
use num_bigint::BigInt;
use std::cmp::Ordering;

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
    pub(super) lo: f64,
    pub(super) hi: f64,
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
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::interval::F64Interval;
    /// assert!(F64Interval::ENTIRE.contains(f64::MAX) && F64Interval::ENTIRE.sign().is_none());
    /// ```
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
        let (a, b) = (self.hi, -self.lo);
        let s = a + b;
        if !s.is_finite() {
            return f64::INFINITY;
        }
        // TwoSum: err is the exact rounding error of s (no overflow here).
        let bb = s - a;
        let err = (a - (s - bb)) + (b - bb);
        if err > 0.0 {
            up(s)
        } else {
            s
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
    ///
    /// When both factors have a strict sign, which two of the four products are the extremes
    /// is known in advance (rounding to nearest is monotone, and so are `down`/`up`), so only
    /// those two are formed: the same bounds, bit for bit, at half the work (the ray tracer's
    /// hot path). Otherwise all four are compared.
    #[inline]
    fn mul_interval(&self, other: &F64Interval) -> F64Interval {
        let (a, b) = (self, other);
        let pos = |x: &F64Interval| x.lo > 0.0;
        let neg = |x: &F64Interval| x.hi < 0.0;
        let corners = if pos(a) && pos(b) {
            Some(((a.lo, b.lo), (a.hi, b.hi)))
        } else if pos(a) && neg(b) {
            Some(((a.hi, b.lo), (a.lo, b.hi)))
        } else if neg(a) && pos(b) {
            Some(((a.lo, b.hi), (a.hi, b.lo)))
        } else if neg(a) && neg(b) {
            Some(((a.hi, b.hi), (a.lo, b.lo)))
        } else {
            None
        };
        if (a.lo == 0.0 && a.hi == 0.0) || (b.lo == 0.0 && b.hi == 0.0) {
            // Every bound product has a zero factor: `mul_bound` gives 0 for each.
            return F64Interval { lo: 0.0, hi: 0.0 };
        }
        if let Some(((p, q), (r, s))) = corners {
            // No bound is zero here (strict signs), so `mul_bound` is the rounded product.
            return F64Interval {
                lo: down(p * q),
                hi: up(r * s),
            };
        }
        self.mul_interval_general(other)
    }

    fn mul_interval_general(&self, other: &F64Interval) -> F64Interval {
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
        // Strict signs and finite bounds (so no ∞/∞): the extreme quotients are known in
        // advance, as in `mul_interval`; the same bounds bit for bit.
        let finite = self.lo.is_finite()
            && self.hi.is_finite()
            && other.lo.is_finite()
            && other.hi.is_finite();
        if finite && (self.lo > 0.0 || self.hi < 0.0) {
            let (n, d) = (self, other);
            let ((p, q), (r, s)) = match (n.lo > 0.0, d.lo > 0.0) {
                (true, true) => ((n.lo, d.hi), (n.hi, d.lo)),
                (true, false) => ((n.hi, d.hi), (n.lo, d.lo)),
                (false, true) => ((n.lo, d.lo), (n.hi, d.hi)),
                (false, false) => ((n.hi, d.lo), (n.lo, d.hi)),
            };
            return Ok(F64Interval {
                lo: down(p / q),
                hi: up(r / s),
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
    #[inline]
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
    #[inline]
    fn mul(self, other: F64Interval) -> F64Interval {
        self.mul_interval(&other)
    }
}
