//! Certified enclosures of single terms for indices too large for exact values: the same
//! x^k mod χ(x) computation as the exact method, in midpoint–radius ("ball") arithmetic with
//! 256-bit integer mantissas and exact error bookkeeping.
//!
//! A ball is m·2^e ± r·2^e with an integer m of at most [`PREC`] bits and a radius r ≥ 0
//! (an `f64` upper bound, rounded up at every step). Products and sums are exact on the
//! mantissas, then rounded back to [`PREC`] bits, the rounding added to the radius. The
//! squarings of x^k mod χ lose a few bits each (the remainder's coefficients have mixed
//! signs); 256 bits leave well over 100 after the 30 squarings of k = 10⁹.

use crate::scalar::Exact;
use num_bigint::BigInt;
use num_traits::{FromPrimitive, Signed, ToPrimitive, Zero};

/// Mantissa bits kept.
pub(crate) const PREC: u64 = 256;

/// m·2^e ± r·2^e.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ball {
    m: BigInt,
    e: i64,
    r: f64,
}

/// |x| as an f64 rounded up.
fn abs_up(x: &BigInt) -> f64 {
    x.abs().to_f64().unwrap_or(f64::INFINITY).next_up()
}

impl Ball {
    pub(crate) fn zero() -> Ball {
        Ball {
            m: BigInt::zero(),
            e: 0,
            r: 0.0,
        }
    }

    /// The ball around an exact rational (radius one unit of the last place kept).
    pub(crate) fn of_exact(x: &Exact) -> Ball {
        if x.is_zero() {
            return Ball::zero();
        }
        // Scale so the quotient has PREC + 1 bits: m = ⌊x·2^s⌋, e = −s.
        let s = PREC as i64 + 1 - (x.numer().bits() as i64 - x.denom().bits() as i64);
        let (n, d) = if s >= 0 {
            (x.numer() << (s as u64), x.denom().clone())
        } else {
            (x.numer().clone(), x.denom() << ((-s) as u64))
        };
        let exact = (&n % &d).is_zero();
        let m = num_integer::Integer::div_floor(&n, &d);
        Ball {
            m,
            e: -s,
            r: if exact { 0.0 } else { 1.0 },
        }
        .normalized()
    }

    /// Rounds the mantissa to at most PREC bits.
    fn normalized(mut self) -> Ball {
        let b = self.m.bits();
        if b > PREC {
            let s = b - PREC;
            // Floor division by 2^s: error < 1 unit of the new last place.
            self.m >>= s;
            self.r = (self.r / 2f64.powi(s.min(2000) as i32)).next_up() + 1.0;
            self.r = self.r.next_up();
            self.e += s as i64;
        }
        self
    }

    /// Brings the ball to exponent `e` ≥ self.e (dropping low bits into the radius).
    fn at_exponent(&self, e: i64) -> Ball {
        debug_assert!(e >= self.e);
        let s = (e - self.e) as u64;
        if s == 0 {
            return self.clone();
        }
        let mask: BigInt = (BigInt::from(1) << s) - 1;
        let dropped = !(&self.m & mask).is_zero();
        Ball {
            m: &self.m >> s,
            e,
            r: ((self.r / 2f64.powi(s.min(2000) as i32)).next_up()
                + if dropped { 1.0 } else { 0.0 })
            .next_up(),
        }
    }

    pub(crate) fn add(&self, o: &Ball) -> Ball {
        if self.m.is_zero() && self.r == 0.0 {
            return o.clone();
        }
        if o.m.is_zero() && o.r == 0.0 {
            return self.clone();
        }
        // Align exactly to the finer exponent, unless the two are more than 2·PREC bits apart:
        // then the smaller operand is rounded to 2·PREC bits below the larger's exponent.
        let lo = self.e.min(o.e);
        let hi = self.e.max(o.e);
        let e = if hi - lo > 2 * PREC as i64 {
            hi - 2 * PREC as i64
        } else {
            lo
        };
        let shift_up = |b: &Ball| -> Ball {
            if b.e >= e {
                let s = (b.e - e) as u64;
                Ball {
                    m: &b.m << s,
                    e,
                    r: b.r * 2f64.powi(s.min(2000) as i32),
                }
            } else {
                b.at_exponent(e)
            }
        };
        let a = shift_up(self);
        let b = shift_up(o);
        Ball {
            m: a.m + b.m,
            e,
            r: (a.r + b.r).next_up(),
        }
        .normalized()
    }

    pub(crate) fn neg(&self) -> Ball {
        Ball {
            m: -self.m.clone(),
            e: self.e,
            r: self.r,
        }
    }

    pub(crate) fn mul(&self, o: &Ball) -> Ball {
        if (self.m.is_zero() && self.r == 0.0) || (o.m.is_zero() && o.r == 0.0) {
            return Ball::zero();
        }
        let r = (abs_up(&self.m) * o.r).next_up()
            + (abs_up(&o.m) * self.r).next_up()
            + (self.r * o.r).next_up();
        Ball {
            m: &self.m * &o.m,
            e: self.e + o.e,
            r: (r.next_up()).next_up(),
        }
        .normalized()
    }

    /// Whether the radius is finite.
    pub(crate) fn is_finite(&self) -> bool {
        self.r.is_finite()
    }

    /// (lo, hi, exp2) with lo·2^exp2 ≤ every point of the ball ≤ hi·2^exp2.
    pub(crate) fn bounds(&self) -> (f64, f64, i64) {
        let r = BigInt::from_f64(self.r.ceil()).expect("a finite radius");
        let lo = &self.m - &r;
        let hi = &self.m + &r;
        let bits = lo.bits().max(hi.bits()) as i64;
        let s = (bits - 60).max(0);
        // ⌊x / 2^s⌋ ≤ x/2^s < ⌊x / 2^s⌋ + 1, then outward rounding to f64.
        let down = |x: &BigInt| -> f64 {
            let f: BigInt = num_integer::Integer::div_floor(x, &(BigInt::from(1) << s as u64));
            f.to_f64().unwrap_or(f64::NEG_INFINITY).next_down()
        };
        let up = |x: &BigInt| -> f64 {
            let f: BigInt = num_integer::Integer::div_floor(x, &(BigInt::from(1) << s as u64)) + 1;
            f.to_f64().unwrap_or(f64::INFINITY).next_up()
        };
        // The integers have at most 61 bits: scale the mantissas near 1 (exact in f64).
        let k = 2f64.powi(-60);
        (down(&lo) * k, up(&hi) * k, self.e + s + 60)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    fn contains(b: &Ball, x: &Exact) -> bool {
        let (lo, hi, e) = b.bounds();
        let scale = |f: f64| {
            let v = Exact::from_float(f).unwrap();
            if e >= 0 {
                v * Exact::from_integer(BigInt::from(1) << e as u64)
            } else {
                v / Exact::from_integer(BigInt::from(1) << (-e) as u64)
            }
        };
        scale(lo) <= *x && *x <= scale(hi)
    }

    #[test]
    fn balls_contain_exact_results() {
        let a = ratio(1, 3);
        let b = ratio(-2, 7);
        let c = Exact::new(BigInt::from(1), BigInt::from(1) << 400u32);
        let (ba, bb, bc) = (Ball::of_exact(&a), Ball::of_exact(&b), Ball::of_exact(&c));
        assert!(contains(&ba, &a) && contains(&bb, &b) && contains(&bc, &c));
        assert!(contains(&ba.mul(&bb), &(a.clone() * b.clone())));
        assert!(contains(&ba.add(&bb), &(a.clone() + b.clone())));
        assert!(contains(&ba.add(&bc), &(a.clone() + c.clone())));
        assert!(contains(&bc.add(&bb.neg()), &(c.clone() - b.clone())));
        // A long product chain stays tight: (1/3)^200.
        let mut p = Ball::of_exact(&Exact::from_integer(1.into()));
        let mut exact = Exact::from_integer(1.into());
        for _ in 0..200 {
            p = p.mul(&ba);
            exact *= a.clone();
        }
        assert!(contains(&p, &exact));
        let (lo, hi, _) = p.bounds();
        assert!((hi - lo) / lo.abs() < 1e-15);
    }
}
