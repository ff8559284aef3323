//! Integer polynomials for algebraic roots (crate-internal): normalisation, square-free
//! parts, Sturm sequences, exact sign evaluation, root isolation and rationality tests.

use super::error::TimeError;
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;

/// The highest polynomial degree accepted for algebraic roots.
///
/// # Example
/// ```
/// use tprf::time::{CertifiedTime, TimeError, MAX_POLYNOMIAL_DEGREE};
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// let mut c = vec![q("-2")];
/// c.resize(MAX_POLYNOMIAL_DEGREE + 1, q("0"));
/// c.push(q("1")); // x^(MAX+1) − 2
/// assert!(matches!(CertifiedTime::polynomial_root(&c, &q("1"), &q("2")), Err(TimeError::DegreeTooHigh { .. })));
/// ```
pub const MAX_POLYNOMIAL_DEGREE: usize = 64;

/// Bisection levels allowed when isolating the roots of one polynomial.
pub(crate) const MAX_ISOLATION_DEPTH: u32 = 4096;

/// A polynomial with integer coefficients, lowest degree first, primitive (content 1), with
/// a positive leading coefficient and degree ≥ 1.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub(crate) struct Poly {
    c: Vec<BigInt>,
}

/// Rational polynomial helpers (lowest degree first, no trailing zeros).
type QPoly = Vec<Exact>;

fn trim(mut p: QPoly) -> QPoly {
    while p.last().is_some_and(|c| c.is_zero()) {
        p.pop();
    }
    p
}

fn q_rem(a: &QPoly, b: &QPoly) -> QPoly {
    let mut r = a.clone();
    let db = b.len() - 1;
    let lead = &b[db];
    while r.len() > db {
        let k = r.len() - 1 - db;
        let f = &r[r.len() - 1] / lead;
        for (i, bc) in b.iter().enumerate() {
            r[k + i] -= &f * bc;
        }
        r.pop();
        r = trim(r);
    }
    trim(r)
}

fn q_div_exact(a: &QPoly, b: &QPoly) -> QPoly {
    let mut r = a.clone();
    let db = b.len() - 1;
    let lead = &b[db];
    let mut q = vec![Exact::zero(); a.len().saturating_sub(db)];
    while r.len() > db && !r.is_empty() {
        let k = r.len() - 1 - db;
        let f = &r[r.len() - 1] / lead;
        for (i, bc) in b.iter().enumerate() {
            r[k + i] -= &f * bc;
        }
        q[k] = f;
        r.pop();
    }
    trim(q)
}

fn q_gcd(a: &QPoly, b: &QPoly) -> QPoly {
    let (mut a, mut b) = (a.clone(), b.clone());
    while !b.is_empty() {
        let r = q_rem(&a, &b);
        a = b;
        b = r;
    }
    a
}

fn q_derivative(a: &QPoly) -> QPoly {
    trim(
        a.iter()
            .enumerate()
            .skip(1)
            .map(|(i, c)| c * Exact::from_integer(BigInt::from(i)))
            .collect(),
    )
}

fn coeff_text(c: &[Exact]) -> String {
    let parts: Vec<String> = c.iter().map(format_exact).collect();
    format!("[{}]", parts.join(", "))
}

impl Poly {
    /// Normalises rational coefficients (lowest degree first): clears denominators, divides
    /// by the content, makes the leading coefficient positive and takes the square-free part.
    pub(crate) fn square_free_from(coeffs: &[Exact]) -> Result<Poly, TimeError> {
        let p = trim(coeffs.to_vec());
        if p.len() <= 1 {
            return Err(TimeError::ConstantPolynomial {
                poly: coeff_text(coeffs),
            });
        }
        if p.len() - 1 > MAX_POLYNOMIAL_DEGREE {
            return Err(TimeError::DegreeTooHigh {
                degree: p.len() - 1,
                limit: MAX_POLYNOMIAL_DEGREE,
            });
        }
        let g = q_gcd(&p, &q_derivative(&p));
        let sf = if g.len() > 1 { q_div_exact(&p, &g) } else { p };
        Ok(Poly::from_q(&sf))
    }

    fn from_q(p: &QPoly) -> Poly {
        let mut den = BigInt::one();
        for c in p {
            den = den.lcm(c.denom());
        }
        let mut c: Vec<BigInt> = p.iter().map(|x| x.numer() * (&den / x.denom())).collect();
        let mut content = BigInt::zero();
        for x in &c {
            content = content.gcd(x);
        }
        if content.is_zero() {
            content = BigInt::one();
        }
        let neg = c.last().is_some_and(|x| x.is_negative());
        for x in c.iter_mut() {
            *x = &*x / &content;
            if neg {
                *x = -&*x;
            }
        }
        Poly { c }
    }

    fn to_q(&self) -> QPoly {
        self.c
            .iter()
            .map(|x| Exact::from_integer(x.clone()))
            .collect()
    }

    /// Coefficients, lowest degree first.
    pub(crate) fn coefficients(&self) -> &[BigInt] {
        &self.c
    }

    pub(crate) fn degree(&self) -> usize {
        self.c.len() - 1
    }

    /// The sign of `P(x)`, exactly (homogeneous integer evaluation, no gcds).
    pub(crate) fn sign_at(&self, x: &Exact) -> Ordering {
        let (p, q) = (x.numer(), x.denom()); // q > 0
        let d = self.degree();
        let mut qp = Vec::with_capacity(d + 1);
        qp.push(BigInt::one());
        for i in 1..=d {
            let next = &qp[i - 1] * q;
            qp.push(next);
        }
        let mut acc = self.c[d].clone();
        for i in (0..d).rev() {
            acc = acc * p + &self.c[i] * &qp[d - i];
        }
        acc.sign_cmp()
    }

    /// The sign of `P(m·2^-k)`, exactly.
    pub(crate) fn sign_at_dyadic(&self, m: &BigInt, k: u64) -> Ordering {
        self.value_at_dyadic(m, k).sign_cmp()
    }

    /// `P(m·2^-k)·2^(kd)`, exactly: `Σ cᵢ·mⁱ·2^(k(d−i))` by Horner with shifts.
    pub(crate) fn value_at_dyadic(&self, m: &BigInt, k: u64) -> BigInt {
        horner_dyadic(&self.c, m, k)
    }

    /// `P'(m·2^-k)·2^(k(d−1))`, exactly.
    pub(crate) fn derivative_at_dyadic(&self, m: &BigInt, k: u64) -> BigInt {
        let dc: Vec<BigInt> = self
            .c
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, c)| c * BigInt::from(i))
            .collect();
        horner_dyadic(&dc, m, k)
    }

    /// The Sturm sequence `P, P', −rem(P, P'), …` (each scaled to a primitive integer
    /// polynomial by a positive factor, which keeps signs).
    pub(crate) fn sturm(&self) -> Vec<Poly> {
        let mut seq = vec![self.clone()];
        let p0 = self.to_q();
        let p1 = q_derivative(&p0);
        if p1.is_empty() {
            return seq;
        }
        let mut a = p0;
        let mut b = p1;
        loop {
            seq.push(Poly::from_q_keep_sign(&b));
            let r = q_rem(&a, &b);
            if r.is_empty() {
                break;
            }
            let neg: QPoly = r.iter().map(|c| -c).collect();
            a = b;
            b = neg;
        }
        seq
    }

    /// Like `from_q` but scaled by a positive factor only (constants allowed).
    fn from_q_keep_sign(p: &QPoly) -> Poly {
        let mut den = BigInt::one();
        for c in p {
            den = den.lcm(c.denom());
        }
        let mut c: Vec<BigInt> = p.iter().map(|x| x.numer() * (&den / x.denom())).collect();
        let mut content = BigInt::zero();
        for x in &c {
            content = content.gcd(x);
        }
        if !content.is_zero() {
            for x in c.iter_mut() {
                *x = &*x / &content;
            }
        }
        Poly { c }
    }

    /// The number of distinct real roots in the closed interval `[lo, hi]` (Sturm: the
    /// sign-change count is right-continuous, so `V(lo) − V(hi)` counts `(lo, hi]`).
    pub(crate) fn count_roots(sturm: &[Poly], lo: &Exact, hi: &Exact) -> usize {
        let v = |x: &Exact| {
            let mut changes = 0usize;
            let mut last = Ordering::Equal;
            for p in sturm {
                let s = if p.c.len() == 1 {
                    p.c[0].sign_cmp()
                } else {
                    p.sign_at(x)
                };
                if s != Ordering::Equal {
                    if last != Ordering::Equal && s != last {
                        changes += 1;
                    }
                    last = s;
                }
            }
            changes
        };
        let at_lo = usize::from(sturm[0].sign_at(lo) == Ordering::Equal);
        v(lo).saturating_sub(v(hi)) + at_lo
    }

    /// A root bound: every real root lies in `[−B, B]` (Cauchy).
    pub(crate) fn root_bound(&self) -> Exact {
        let d = self.degree();
        let lead = Exact::from_integer(self.c[d].abs());
        let mut m = Exact::zero();
        for c in &self.c[..d] {
            let r = Exact::from_integer(c.abs()) / &lead;
            if r > m {
                m = r;
            }
        }
        m + Exact::one()
    }

    /// Text such as `"x^4-4*x^2+2"`.
    pub(crate) fn text(&self) -> String {
        let mut s = String::new();
        for (i, c) in self.c.iter().enumerate().rev() {
            if c.is_zero() {
                continue;
            }
            let mag = c.abs();
            let sign = if c.is_negative() {
                "-"
            } else if s.is_empty() {
                ""
            } else {
                "+"
            };
            let var = match i {
                0 => String::new(),
                1 => "x".to_string(),
                _ => format!("x^{i}"),
            };
            let body = if i == 0 {
                mag.to_string()
            } else if mag.is_one() {
                var
            } else {
                format!("{mag}*{var}")
            };
            s.push_str(sign);
            s.push_str(&body);
        }
        s
    }
}

/// `Σ cᵢ·mⁱ·2^(k(d−i))` for coefficients `c` of degree `d`.
fn horner_dyadic(c: &[BigInt], m: &BigInt, k: u64) -> BigInt {
    let d = c.len() - 1;
    let mut acc = c[d].clone();
    for i in (0..d).rev() {
        acc = acc * m + (&c[i] << (k * (d - i) as u64));
    }
    acc
}

trait SignCmp {
    fn sign_cmp(&self) -> Ordering;
}

impl SignCmp for BigInt {
    fn sign_cmp(&self) -> Ordering {
        if self.is_positive() {
            Ordering::Greater
        } else if self.is_negative() {
            Ordering::Less
        } else {
            Ordering::Equal
        }
    }
}

/// The rational with the smallest denominator in the closed interval `[lo, hi]` (`lo ≤ hi`),
/// by continued fractions.
pub(crate) fn simplest_rational(lo: &Exact, hi: &Exact) -> Exact {
    if !lo.is_positive() && !hi.is_negative() {
        return Exact::zero();
    }
    if hi.is_negative() {
        return -simplest_rational(&-hi, &-lo);
    }
    // 0 < lo ≤ hi.
    let mut terms: Vec<BigInt> = Vec::new();
    let (mut a, mut b) = (lo.clone(), hi.clone());
    loop {
        let c = a.ceil();
        if c <= b {
            terms.push(c.to_integer());
            break;
        }
        let f = a.floor();
        terms.push(f.to_integer());
        let fa = &a - &f;
        let fb = &b - &f;
        // Both fractional parts are in (0, 1) here; a < b so 1/fb < 1/fa.
        a = fb.recip();
        b = fa.recip();
        if terms.len() > 100_000 {
            break;
        }
    }
    let mut x = Exact::from_integer(terms.pop().unwrap_or_default());
    while let Some(t) = terms.pop() {
        x = Exact::from_integer(t) + x.recip();
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    fn q(s: &str) -> Exact {
        crate::parse_exact(s).unwrap()
    }

    fn poly(c: &[&str]) -> Poly {
        Poly::square_free_from(&c.iter().map(|s| q(s)).collect::<Vec<_>>()).unwrap()
    }

    #[test]
    fn normalisation_and_square_free_part() {
        // (x − 1)²(x + 2)/2 = (x³ − 3x + 2)/2 → square-free part (x − 1)(x + 2) = x² + x − 2.
        let p = poly(&["1", "-3/2", "0", "1/2"]);
        assert_eq!(p.coefficients(), &[BigInt::from(-2), 1.into(), 1.into()]);
        assert_eq!(p.text(), "x^2+x-2");
        // −2x + 4 → x − 2.
        assert_eq!(poly(&["4", "-2"]).text(), "x-2");
        assert!(Poly::square_free_from(&[q("3")]).is_err());
        assert!(Poly::square_free_from(&[q("0"), q("0")]).is_err());
    }

    #[test]
    fn sturm_counts_by_hand() {
        // x⁴ − 4x² + 2: roots ±√(2 ± √2) ≈ ±0.765, ±1.848.
        let p = poly(&["2", "0", "-4", "0", "1"]);
        let s = p.sturm();
        assert_eq!(Poly::count_roots(&s, &q("-10"), &q("10")), 4);
        assert_eq!(Poly::count_roots(&s, &q("0"), &q("1")), 1);
        assert_eq!(Poly::count_roots(&s, &q("1"), &q("2")), 1);
        assert_eq!(Poly::count_roots(&s, &q("0.8"), &q("1.8")), 0);
        // Closed ends: x² − 1 on [1, 2] and [−1, 1].
        let p = poly(&["-1", "0", "1"]);
        let s = p.sturm();
        assert_eq!(Poly::count_roots(&s, &q("1"), &q("2")), 1);
        assert_eq!(Poly::count_roots(&s, &q("-1"), &q("1")), 2);
        assert_eq!(Poly::count_roots(&s, &q("-1/2"), &q("1/2")), 0);
    }

    #[test]
    fn simplest_rationals_by_hand() {
        assert_eq!(simplest_rational(&q("0.3"), &q("0.4")), q("1/3"));
        assert_eq!(simplest_rational(&q("1.5"), &q("1.5")), q("3/2"));
        assert_eq!(simplest_rational(&q("-0.4"), &q("-0.3")), q("-1/3"));
        assert_eq!(simplest_rational(&q("2.1"), &q("3")), q("3"));
        assert_eq!(simplest_rational(&q("-1"), &q("1")), q("0"));
        // Between 355/113 − 10⁻⁹ and 355/113 + 10⁻⁹ the simplest is 355/113.
        let pi = q("355/113");
        let e = q("1e-9");
        assert_eq!(simplest_rational(&(&pi - &e), &(&pi + &e)), pi);
    }
}
