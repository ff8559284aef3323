//! Closed `f64` intervals with outward rounding: the certified arithmetic of the 2D model.
//!
//! Every operation rounds to nearest (IEEE 754) and then widens the result by one ulp on each
//! side, so the true result of the operation on any points of the operands lies inside. `+`,
//! `−`, `×`, `÷` and `√` are correctly rounded in IEEE 754, so one ulp is enough. A NaN (from
//! `∞ − ∞`, `0 × ∞` or an empty square root) becomes the whole line, so no enclosure is ever
//! wrong, only wide.
//!
//! This is the minimal interval type the 2D model needs (the shared interval layer of
//! `numerics` replaces it once it lands).

use crate::scalar::Exact;
use crate::time::Time;
use std::cmp::Ordering;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// A closed interval `[lo, hi]` of reals, `lo ≤ hi`.
///
/// # Example
/// ```
/// use tprf::plane::interval::Interval;
/// let x = Interval::point(2.0);
/// let r = x.sqrt();
/// assert!(r.lo() <= std::f64::consts::SQRT_2 && std::f64::consts::SQRT_2 <= r.hi());
/// assert_eq!((r * r).sign(), Some(std::cmp::Ordering::Greater));
/// assert_eq!((r * r - x).sign(), None); // 0 is inside the enclosure of √2·√2 − 2
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    lo: f64,
    hi: f64,
}

impl Interval {
    /// The whole real line (what a NaN becomes).
    pub const ENTIRE: Interval = Interval {
        lo: f64::NEG_INFINITY,
        hi: f64::INFINITY,
    };

    /// The degenerate interval `[x, x]` (the whole line for a NaN).
    pub fn point(x: f64) -> Self {
        if x.is_nan() {
            Self::ENTIRE
        } else {
            Self { lo: x, hi: x }
        }
    }

    /// `[lo, hi]`, or the whole line if the bounds are NaN or out of order.
    pub fn new(lo: f64, hi: f64) -> Self {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            Self::ENTIRE
        } else {
            Self { lo, hi }
        }
    }

    /// An enclosure of an exact rational (its correctly rounded neighbours).
    pub fn of_exact(x: &Exact) -> Self {
        let (lo, hi) = x.bounds();
        Self::new(lo, hi)
    }

    fn widened(lo: f64, hi: f64) -> Self {
        if lo.is_nan() || hi.is_nan() {
            return Self::ENTIRE;
        }
        Self {
            lo: lo.next_down(),
            hi: hi.next_up(),
        }
    }

    /// The lower bound.
    pub fn lo(&self) -> f64 {
        self.lo
    }

    /// The upper bound.
    pub fn hi(&self) -> f64 {
        self.hi
    }

    /// The midpoint (finite when both bounds are).
    pub fn mid(&self) -> f64 {
        if self.lo == self.hi {
            self.lo
        } else {
            self.lo / 2.0 + self.hi / 2.0
        }
    }

    /// `hi − lo` (rounded up).
    pub fn width(&self) -> f64 {
        (self.hi - self.lo).next_up().max(0.0)
    }

    /// The sign of every point of the interval, or `None` when it contains 0 (or is
    /// `[0, 0]`, which has no strict sign: then `Some(Equal)`).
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

    /// Whether `x` lies in the interval.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// Whether the two intervals share a point.
    pub fn overlaps(&self, other: &Interval) -> bool {
        self.lo <= other.hi && other.lo <= self.hi
    }

    /// The smallest interval holding both.
    pub fn hull(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The square root, with negative parts clipped to 0 (the caller knows the true value is
    /// ≥ 0; a wholly negative interval becomes the whole line).
    pub fn sqrt(&self) -> Interval {
        if self.hi < 0.0 {
            return Self::ENTIRE;
        }
        let lo = self.lo.max(0.0).sqrt();
        let hi = self.hi.sqrt();
        Interval {
            lo: lo.next_down().max(0.0),
            hi: hi.next_up(),
        }
    }

    /// `x²` (tighter than `x·x` when the interval contains 0).
    pub fn square(&self) -> Interval {
        let a = self.lo * self.lo;
        let b = self.hi * self.hi;
        if self.lo <= 0.0 && self.hi >= 0.0 {
            Interval {
                lo: 0.0,
                hi: a.max(b).next_up(),
            }
        } else {
            let w = Self::widened(a.min(b), a.max(b));
            Interval {
                lo: w.lo.max(0.0),
                hi: w.hi,
            }
        }
    }

    /// `|x|`.
    pub fn abs(&self) -> Interval {
        if self.lo >= 0.0 {
            *self
        } else if self.hi <= 0.0 {
            -*self
        } else {
            Interval {
                lo: 0.0,
                hi: (-self.lo).max(self.hi),
            }
        }
    }

    /// The larger of the two, pointwise.
    pub fn max(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.max(other.lo),
            hi: self.hi.max(other.hi),
        }
    }

    /// The smaller of the two, pointwise.
    pub fn min(&self, other: &Interval) -> Interval {
        Interval {
            lo: self.lo.min(other.lo),
            hi: self.hi.min(other.hi),
        }
    }

    /// `exp(x)`, widened by four ulps on each side (libm's `exp` is not correctly rounded,
    /// but is within one ulp).
    pub fn exp(&self) -> Interval {
        let mut lo = self.lo.exp();
        let mut hi = self.hi.exp();
        for _ in 0..4 {
            lo = lo.next_down();
            hi = hi.next_up();
        }
        Interval::new(lo.max(0.0), hi)
    }
}

impl From<f64> for Interval {
    fn from(x: f64) -> Self {
        Interval::point(x)
    }
}

impl Add for Interval {
    type Output = Interval;
    fn add(self, o: Interval) -> Interval {
        Interval::widened(self.lo + o.lo, self.hi + o.hi)
    }
}

impl Sub for Interval {
    type Output = Interval;
    fn sub(self, o: Interval) -> Interval {
        Interval::widened(self.lo - o.hi, self.hi - o.lo)
    }
}

impl Neg for Interval {
    type Output = Interval;
    fn neg(self) -> Interval {
        Interval {
            lo: -self.hi,
            hi: -self.lo,
        }
    }
}

impl Mul for Interval {
    type Output = Interval;
    fn mul(self, o: Interval) -> Interval {
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        if p.iter().any(|x| x.is_nan()) {
            return Interval::ENTIRE;
        }
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::widened(lo, hi)
    }
}

impl Div for Interval {
    type Output = Interval;
    fn div(self, o: Interval) -> Interval {
        if o.lo <= 0.0 && o.hi >= 0.0 {
            return Interval::ENTIRE;
        }
        let p = [
            self.lo / o.lo,
            self.lo / o.hi,
            self.hi / o.lo,
            self.hi / o.hi,
        ];
        if p.iter().any(|x| x.is_nan()) {
            return Interval::ENTIRE;
        }
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Interval::widened(lo, hi)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    #[test]
    fn enclosures_contain_exact_values() {
        // 1/3 + 1/3 + 1/3 = 1 exactly; the enclosure must contain 1.
        let third = Interval::of_exact(&ratio(1, 3));
        let s = third + third + third;
        assert!(s.contains(1.0) && s.width() < 1e-15);
        // (1/10)·10 = 1.
        let p = Interval::of_exact(&ratio(1, 10)) * Interval::point(10.0);
        assert!(p.contains(1.0));
        // 1/(1/3) = 3.
        assert!((Interval::point(1.0) / third).contains(3.0));
        // Division by an interval containing zero is the whole line.
        assert_eq!(
            Interval::point(1.0) / Interval::new(-1.0, 1.0),
            Interval::ENTIRE
        );
        assert_eq!(Interval::point(f64::NAN), Interval::ENTIRE);
        assert_eq!(Interval::new(-2.0, 3.0).square().lo(), 0.0);
        assert_eq!(Interval::new(-2.0, 1.0).abs().hi(), 2.0);
    }
}
