//! Certified times from polynomial roots: one root in an isolating interval, or all roots
//! in an interval, each exact when rational or quadratic.

use super::atom::{AtomKind, PolyData, RootCell, RootState};
use super::certified::CertifiedTime;
use super::error::TimeError;
use super::poly::{simplest_rational, Poly, MAX_ISOLATION_DEPTH, MAX_POLYNOMIAL_DEGREE};
use super::radical::RadicalSum;
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use std::cmp::Ordering;
use std::sync::{Arc, Mutex};

impl CertifiedTime {
    /// The unique real root of the polynomial `Σ coeffs[i]·xⁱ` in the closed interval
    /// `[lo, hi]`. Exact when the root is rational (decided exactly) or quadratic; otherwise
    /// an atom holding the square-free integer polynomial and the isolating interval. An
    /// error when the polynomial is constant, its degree exceeds [`MAX_POLYNOMIAL_DEGREE`],
    /// `lo > hi`, or the interval does not contain exactly one distinct root.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// // x² − 2 on [0, 2]: √2, exact.
    /// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("1")], &q("0"), &q("2")).unwrap();
    /// assert_eq!(r.exact_text().as_deref(), Some("sqrt(2)"));
    /// // (x − 1/3)(x² − 2) on [0, 1]: the rational root is found exactly.
    /// let r = CertifiedTime::polynomial_root(&[q("2/3"), q("-2"), q("-1/3"), q("1")], &q("0"), &q("1")).unwrap();
    /// assert_eq!(r.as_rational(), Some(q("1/3")));
    /// // Two roots in [−2, 2]: an error.
    /// assert!(CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("1")], &q("-2"), &q("2")).is_err());
    /// ```
    pub fn polynomial_root(coeffs: &[Exact], lo: &Exact, hi: &Exact) -> Result<Self, TimeError> {
        if lo > hi {
            return Err(TimeError::EmptyInterval {
                lo: format_exact(lo),
                hi: format_exact(hi),
            });
        }
        let poly = Poly::square_free_from(coeffs)?;
        let sturm = poly.sturm();
        let n = Poly::count_roots(&sturm, lo, hi);
        if n != 1 {
            let c: Vec<String> = coeffs.iter().map(format_exact).collect();
            return Err(TimeError::NotIsolating {
                poly: format!("[{}]", c.join(", ")),
                lo: format_exact(lo),
                hi: format_exact(hi),
                roots: n,
            });
        }
        Self::isolated_root(Arc::new(PolyData { poly, sturm }), lo.clone(), hi.clone())
    }

    /// Every distinct real root of `Σ coeffs[i]·xⁱ` in `[lo, hi]`, increasing (isolated by
    /// Sturm counts and bisection, then built as [`CertifiedTime::polynomial_root`] does).
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// // x⁴ − 4x² + 2 = 0: x = ±√(2 ± √2), four roots.
    /// let c = [q("2"), q("0"), q("-4"), q("0"), q("1")];
    /// let roots = CertifiedTime::polynomial_roots(&c, &q("-2"), &q("2")).unwrap();
    /// assert_eq!(roots.len(), 4);
    /// assert!(roots.windows(2).all(|w| w[0].compare(&w[1]) == Some(std::cmp::Ordering::Less)));
    /// ```
    pub fn polynomial_roots(
        coeffs: &[Exact],
        lo: &Exact,
        hi: &Exact,
    ) -> Result<Vec<Self>, TimeError> {
        if lo > hi {
            return Err(TimeError::EmptyInterval {
                lo: format_exact(lo),
                hi: format_exact(hi),
            });
        }
        let poly = Poly::square_free_from(coeffs)?;
        let sturm = poly.sturm();
        let data = Arc::new(PolyData { poly, sturm });
        let count = |a: &Exact, b: &Exact| Poly::count_roots(&data.sturm, a, b);
        let mut out = Vec::new();
        // Depth-first, left intervals first, so the roots come out increasing.
        let mut stack = vec![(lo.clone(), hi.clone(), count(lo, hi), 0u32)];
        while let Some((a, b, n, depth)) = stack.pop() {
            match n {
                0 => {}
                1 => out.push(Self::isolated_root(data.clone(), a, b)?),
                _ => {
                    if depth >= MAX_ISOLATION_DEPTH {
                        return Err(TimeError::Undecided {
                            what: "the isolation of polynomial roots",
                            bits: depth as u64,
                        });
                    }
                    // A split point that is not a root (at most `degree` candidates fail).
                    let w = &b - &a;
                    let m = (1..=MAX_POLYNOMIAL_DEGREE as i64 + 2)
                        .map(|k| &a + &w * Exact::new(BigInt::from(k), BigInt::from(2 * k + 1)))
                        .find(|m| data.poly.sign_at(m) != Ordering::Equal)
                        .unwrap_or_else(|| (&a + &b) / Exact::from_integer(BigInt::from(2)));
                    let left = count(&a, &m);
                    stack.push((m.clone(), b, n.saturating_sub(left), depth + 1));
                    stack.push((a, m, left, depth + 1));
                }
            }
        }
        Ok(out)
    }

    /// Every distinct real root of the polynomial, increasing (in the Cauchy bound).
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// let roots = CertifiedTime::real_roots(&[q("-1"), q("0"), q("1")]).unwrap(); // x² − 1
    /// let r: Vec<_> = roots.iter().map(|r| r.as_rational().unwrap()).collect();
    /// assert_eq!(r, [q("-1"), q("1")]);
    /// ```
    pub fn real_roots(coeffs: &[Exact]) -> Result<Vec<Self>, TimeError> {
        let b = Poly::square_free_from(coeffs)?.root_bound();
        Self::polynomial_roots(coeffs, &-b.clone(), &b)
    }

    /// The root of `data` isolated in `[lo, hi]` (exactly one distinct root there).
    fn isolated_root(data: Arc<PolyData>, lo: Exact, hi: Exact) -> Result<Self, TimeError> {
        let poly = &data.poly;
        let sign_lo = poly.sign_at(&lo);
        if sign_lo == Ordering::Equal {
            return Ok(Self::rational(lo));
        }
        if poly.sign_at(&hi) == Ordering::Equal {
            return Ok(Self::rational(hi));
        }
        let c = poly.coefficients();
        match poly.degree() {
            1 => {
                let r = Exact::new(-c[0].clone(), c[1].clone());
                return Ok(Self::rational(r));
            }
            2 => {
                // (−b ± √(b² − 4ac)) / 2a, a > 0; exactly one of the two lies in [lo, hi].
                let (a, b, cc) = (&c[2], &c[1], &c[0]);
                let disc = Exact::from_integer(b * b - BigInt::from(4) * a * cc);
                let two_a = Exact::from_integer(BigInt::from(2) * a);
                let base = RadicalSum::from_rational(-Exact::from_integer(b.clone()) / &two_a);
                let s = RadicalSum::scaled_sqrt(&two_a.recip(), &disc)?;
                let plus = &base + &s;
                let inside = plus.compare_rational(&lo)? != Ordering::Less
                    && plus.compare_rational(&hi)? != Ordering::Greater;
                return Ok(Self::from_radical(if inside { plus } else { &base - &s }));
            }
            _ => {}
        }
        let cell = RootCell {
            data: data.clone(),
            initial: (lo.clone(), hi.clone()),
            state: Mutex::new(RootState {
                lo,
                hi,
                sign_lo,
                exact: None,
            }),
        };
        // Rationality, decided exactly: a rational root p/q has q | lead. Once the interval
        // is narrower than 1/lead², it holds at most one rational with such a denominator,
        // and the simplest rational in it is that one if the root is rational.
        let lead = Exact::from_integer(c[c.len() - 1].clone());
        let width = (&lead * &lead).recip() / Exact::from_integer(BigInt::from(2));
        cell.refine(&width);
        let (l, h) = cell.interval();
        if l == h {
            return Ok(Self::rational(l));
        }
        let s = simplest_rational(&l, &h);
        if poly.sign_at(&s) == Ordering::Equal {
            return Ok(Self::rational(s));
        }
        Ok(Self::from_atom(AtomKind::Root(cell)))
    }
}
