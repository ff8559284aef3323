//! [`BigInterval`]: dyadic bounds rounded outwards to a requested precision.

use super::{Dyadic, F64Interval, IntervalError, Rounding};
use crate::scalar::Exact;
use num_bigint::BigInt;
use std::cmp::Ordering;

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
        let level = self.lo.exponent().min(self.hi.exponent());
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
        F64Interval::new(lo, hi).unwrap_or(F64Interval::ENTIRE)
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
