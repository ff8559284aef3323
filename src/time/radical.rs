//! Exact sums of square roots: `Σ cᵢ·√bᵢ`, the times of mirror chains in 2D.
//!
//! # Canonical form
//! A [`RadicalSum`] is a list of terms `cᵢ·√bᵢ` with
//!
//! - `cᵢ` a non-zero rational,
//! - `bᵢ` a positive square-free integer, the `bᵢ` distinct and sorted, `b = 1` being the
//!   rational part.
//!
//! Square roots of distinct square-free integers are linearly independent over the rationals
//! (Besicovitch), so this form is unique: equal values are structurally equal and hash
//! equal. Construction brings every input into it: `√8 = 2√2`, `√2 + √2 = √8`,
//! `√(1/2) = (1/2)·√2`, `√(p/q) = √(pq)/q`.
//!
//! # Factoring and its limit
//! Square-freeness needs factoring. Radicands (for `√(p/q)`, the numerator and denominator
//! separately) are factored completely and provably below 2⁶⁴: trial division,
//! deterministic Miller–Rabin, Pollard–Brent rho until it splits (microseconds). Above 2⁶⁴
//! the factoring is best-effort, with a bounded cost per radicand: trial division by the
//! primes below 1000, one Pollard–Brent attempt of 2¹⁰ iterations per split (u128
//! Montgomery arithmetic below 2¹²⁷, which finds most prime factors below about 2²⁰), and
//! Miller–Rabin with 16 bases (deterministic below 3.3·10²⁴ ≈ 2⁸¹, a probable-prime test
//! above); a perfect square is always recognised. Measured on random 16-digit decimal
//! coordinates (radicands ≈ 2¹⁰⁸), about 40 % of radicands are fully decomposed. A cofactor
//! that is composite but could not be split is kept whole and the term is marked
//! *uncertified*
//! ([`RadicalSum::is_certified`]). Then:
//!
//! - the sum's radicands are refined jointly into a pairwise coprime basis with no perfect
//!   squares in it (gcds between the radicands, exact), and every radicand is a product of
//!   distinct basis elements. Square roots of such products are still linearly independent,
//!   so **equality and order stay decided exactly** (a sum is zero iff it has no terms);
//! - but structural equality (`==`, [`Hash`]) is then only up to that basis: two equal
//!   values whose uncertified radicands were never refined against each other (for example
//!   `√(p²q)` and `p·√q` for primes `p, q` beyond the rho budget) can be structurally
//!   different. Mirror chains with equal lengths usually have identical radicands (the
//!   reduced `dx² + dy²` differs only by factors that trial division removes), so they still
//!   match structurally. Use
//!   [`RadicalSum::compare`] (or subtract) to decide equality in that case.
//!
//! Soundness never rests on factoring: equality is proven only by exact cancellation, and
//! order only by disjoint enclosures. Factoring decides only how canonical the structure is
//! and whether refinement is guaranteed to terminate.
//!
//! # Order and the precision cap
//! The sign of a non-zero sum is found by evaluating enclosures ([`BigInterval`]) at
//! precisions 128, 256, … bits until zero is excluded. A non-zero sum is never zero, and a
//! norm bound gives the precision at which it must separate
//! ([`RadicalSum::separation_bits`]): for a sum spanning a field of degree 2ʳ and scaled to
//! integer coefficients with conjugates bounded by M, `|S| ≥ M^-(2ʳ−1)`. Refinement stops at
//! that precision or at [`RADICAL_PRECISION_CAP_BITS`], whichever is lower; beyond the cap
//! the answer is the error [`TimeError::Undecided`], never a guess. Below the cap it is
//! always decided (for example, the difference of two sums of two square roots of 60-bit
//! integers spans a field of degree at most 16 and needs at most about 550 bits).
//!
//! # Example
//! ```
//! use std::cmp::Ordering;
//! use tprf::parse_exact as q;
//! use tprf::time::RadicalSum;
//! let r = |s: &str| RadicalSum::sqrt(&q(s).unwrap()).unwrap();
//! assert_eq!(r("8"), r("2").scale(&q("2").unwrap())); // √8 = 2√2
//! assert_eq!(&r("2") + &r("2"), r("8")); // √2 + √2 = √8
//! assert_eq!(&r("12") - &r("3"), r("3")); // √12 − √3 = √3
//! assert_eq!(r("1/2").to_string(), "1/2*sqrt(2)");
//! // √2 + √3 < √10 (5 + 2√6 < 10 since √6 < 5/2).
//! assert_eq!((&r("2") + &r("3")).compare(&r("10")).unwrap(), Ordering::Less);
//! ```

mod text;

use super::error::TimeError;
use super::factor::{decompose_over_basis, square_free};
use crate::numerics::interval::{BigInterval, Dyadic, F64Interval};
use crate::scalar::{format_exact, Exact};
use num_bigint::{BigInt, BigUint};
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::hash::{Hash, Hasher};

/// The highest precision, in bits, to which a radical sum's enclosure is refined when its
/// sign is asked for (≈ 4900 decimal digits).
///
/// # Example
/// ```
/// use tprf::time::{RadicalSum, RADICAL_PRECISION_CAP_BITS};
/// // The norm bound says how many bits the sign of √2 + √3 − √10 can need, at most.
/// let s: RadicalSum = "sqrt(2)+sqrt(3)-sqrt(10)".parse().unwrap();
/// assert!(s.separation_bits() < RADICAL_PRECISION_CAP_BITS);
/// assert!(s.sign().is_ok());
/// ```
pub const RADICAL_PRECISION_CAP_BITS: u64 = 1 << 14;

/// No enclosure is ever computed beyond this precision (2²⁰ bits ≈ 315 000 digits): larger
/// requested precisions and caps are clamped to it, so absurd requests cannot exhaust memory.
///
/// # Example
/// ```
/// use tprf::time::{RadicalSum, MAX_PRECISION_BITS};
/// let s: RadicalSum = "sqrt(2)".parse().unwrap();
/// let a = s.enclosure(u64::MAX); // clamped
/// assert_eq!(a, s.enclosure(MAX_PRECISION_BITS));
/// ```
pub const MAX_PRECISION_BITS: u64 = 1 << 20;

/// The most terms a product of radical sums may produce (the number of term pairs).
///
/// # Example
/// ```
/// use tprf::time::{RadicalSum, TimeError, MAX_PRODUCT_TERMS};
/// // Σ √p over the first 70 primes squared has 70² = 4900 term pairs: too many.
/// let primes: Vec<u32> = (2u32..).filter(|n| (2..*n).all(|d| n % d != 0)).take(70).collect();
/// let mut s = RadicalSum::zero();
/// for p in &primes {
///     s = &s + &RadicalSum::sqrt(&tprf::Exact::from_integer((*p).into())).unwrap();
/// }
/// assert!(primes.len() * primes.len() > MAX_PRODUCT_TERMS);
/// assert!(matches!(s.mul(&s), Err(TimeError::TooManyTerms { .. })));
/// ```
pub const MAX_PRODUCT_TERMS: usize = 4096;

/// One term `coefficient·√radicand`.
#[derive(Debug, Clone)]
struct Term {
    radicand: BigUint,
    coeff: Exact,
    /// Whether the radicand is proven (or, above 2⁶⁴, probably) square-free.
    certified: bool,
}

/// An exact sum of square roots `Σ cᵢ·√bᵢ` in canonical form (see the
/// [module documentation](self)).
///
/// `==` and [`Hash`] are structural; they agree with value equality whenever
/// [`RadicalSum::is_certified`] holds for both sides (always, for radicands below 2⁶⁴).
/// [`RadicalSum::compare`] decides order and equality exactly in every case.
///
/// # Example
/// ```
/// use tprf::parse_exact as q;
/// use tprf::time::RadicalSum;
/// // The optical length 3/2·|(0,0) − (1,2)| = 3/2·√5.
/// let t = RadicalSum::optical_length(&q("3/2").unwrap(), [&q("0").unwrap(), &q("0").unwrap()],
///                                    [&q("1").unwrap(), &q("2").unwrap()]).unwrap();
/// assert_eq!(t.to_string(), "3/2*sqrt(5)");
/// let u = &t + &RadicalSum::from_rational(q("3/2").unwrap());
/// assert_eq!(u.to_string(), "3/2+3/2*sqrt(5)");
/// assert_eq!(u.to_string().parse::<RadicalSum>().unwrap(), u);
/// ```
#[derive(Debug, Clone, Default)]
pub struct RadicalSum {
    terms: Vec<Term>,
}

impl PartialEq for RadicalSum {
    fn eq(&self, other: &Self) -> bool {
        self.terms.len() == other.terms.len()
            && self
                .terms
                .iter()
                .zip(&other.terms)
                .all(|(a, b)| a.radicand == b.radicand && a.coeff == b.coeff)
    }
}

impl Eq for RadicalSum {}

impl Hash for RadicalSum {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.terms.len().hash(state);
        for t in &self.terms {
            t.radicand.hash(state);
            t.coeff.hash(state);
        }
    }
}

fn q_int(n: BigUint) -> Exact {
    Exact::from_integer(BigInt::from(n))
}

impl RadicalSum {
    /// Zero (no terms).
    ///
    /// # Example
    /// ```
    /// assert!(tprf::time::RadicalSum::zero().is_zero());
    /// ```
    pub fn zero() -> Self {
        RadicalSum { terms: Vec::new() }
    }

    /// A rational.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = RadicalSum::from_rational(tprf::parse_exact("3/2").unwrap());
    /// assert_eq!(x.as_rational(), Some(tprf::parse_exact("3/2").unwrap()));
    /// ```
    pub fn from_rational(x: Exact) -> Self {
        if x.is_zero() {
            return Self::zero();
        }
        RadicalSum {
            terms: vec![Term {
                radicand: BigUint::one(),
                coeff: x,
                certified: true,
            }],
        }
    }

    /// The square root of a non-negative rational, in canonical form; an error for a
    /// negative one.
    ///
    /// # Example
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::time::RadicalSum;
    /// assert_eq!(RadicalSum::sqrt(&q("9/4").unwrap()).unwrap().as_rational(), Some(q("3/2").unwrap()));
    /// assert_eq!(RadicalSum::sqrt(&q("2/3").unwrap()).unwrap().to_string(), "1/3*sqrt(6)");
    /// assert!(RadicalSum::sqrt(&q("-1").unwrap()).is_err());
    /// ```
    pub fn sqrt(r: &Exact) -> Result<Self, TimeError> {
        Self::scaled_sqrt(&Exact::one(), r)
    }

    /// `n·√r` for rationals `n` (any sign) and `r ≥ 0`.
    ///
    /// # Example
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::time::RadicalSum;
    /// let x = RadicalSum::scaled_sqrt(&q("3").unwrap(), &q("8").unwrap()).unwrap();
    /// assert_eq!(x.to_string(), "6*sqrt(2)");
    /// ```
    pub fn scaled_sqrt(n: &Exact, r: &Exact) -> Result<Self, TimeError> {
        if r.is_negative() {
            return Err(TimeError::NegativeRadicand {
                value: format_exact(r),
            });
        }
        if r.is_zero() || n.is_zero() {
            return Ok(Self::zero());
        }
        // √(p/q) = (sp / (sq·fq))·√(fp·fq) with p = sp²·fp, q = sq²·fq (p, q coprime, so
        // fp, fq coprime and fp·fq square-free).
        let p = square_free(r.numer().magnitude());
        let q = square_free(r.denom().magnitude());
        let coeff = n * Exact::new(BigInt::from(p.root), BigInt::from(q.root * &q.free));
        let radicand = p.free * q.free;
        let mut s = RadicalSum {
            terms: vec![Term {
                radicand,
                coeff,
                certified: p.certified && q.certified,
            }],
        };
        if !s.is_certified() {
            s.normalize();
        }
        Ok(s)
    }

    /// The optical length `n·|p − q|` between two rational points: exact, as `n·√(dx² + dy²)`.
    /// An error when `n < 0`.
    ///
    /// # Example
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::time::RadicalSum;
    /// let (o, p) = ([q("0").unwrap(), q("0").unwrap()], [q("3").unwrap(), q("4").unwrap()]);
    /// let t = RadicalSum::optical_length(&q("1").unwrap(), [&o[0], &o[1]], [&p[0], &p[1]]).unwrap();
    /// assert_eq!(t.as_rational(), Some(q("5").unwrap()));
    /// ```
    pub fn optical_length(n: &Exact, p: [&Exact; 2], q: [&Exact; 2]) -> Result<Self, TimeError> {
        if n.is_negative() {
            return Err(TimeError::NegativeIndex {
                field: "n",
                value: format_exact(n),
            });
        }
        if n.is_zero() {
            return Ok(Self::zero());
        }
        // √((a/b)² + (c/d)²) = √(a²d² + c²b²)/(bd): the denominator is a perfect square, so
        // only the numerator needs a square-free decomposition.
        let dx = p[0] - q[0];
        let dy = p[1] - q[1];
        let (a, b) = (dx.numer(), dx.denom());
        let (c, d) = (dy.numer(), dy.denom());
        let ad = a * d;
        let cb = c * b;
        let num = ad.magnitude() * ad.magnitude() + cb.magnitude() * cb.magnitude();
        if num.is_zero() {
            return Ok(Self::zero());
        }
        let sf = square_free(&num);
        let coeff = n * Exact::new(BigInt::from(sf.root), b * d);
        let mut s = RadicalSum {
            terms: vec![Term {
                radicand: sf.free,
                coeff,
                certified: sf.certified,
            }],
        };
        if !s.is_certified() {
            s.normalize();
        }
        Ok(s)
    }

    /// Whether the sum is zero (has no terms; exact, by linear independence).
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let r = RadicalSum::sqrt(&tprf::parse_exact("12").unwrap()).unwrap();
    /// let s = RadicalSum::sqrt(&tprf::parse_exact("3").unwrap()).unwrap();
    /// assert!((&(&r - &s) - &s).is_zero()); // √12 − 2√3 = 0
    /// ```
    pub fn is_zero(&self) -> bool {
        self.terms.is_empty()
    }

    /// The number of terms (the rational part counts as one).
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// assert_eq!("1+sqrt(2)".parse::<RadicalSum>().unwrap().term_count(), 2);
    /// ```
    pub fn term_count(&self) -> usize {
        self.terms.len()
    }

    /// Whether the sum is rational (no term with a radicand other than 1).
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// assert!("3/2".parse::<RadicalSum>().unwrap().is_rational());
    /// assert!(!"sqrt(2)".parse::<RadicalSum>().unwrap().is_rational());
    /// ```
    pub fn is_rational(&self) -> bool {
        self.terms.iter().all(|t| t.radicand.is_one())
    }

    /// The value as a rational, when it is one.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// assert_eq!("sqrt(2)".parse::<RadicalSum>().unwrap().as_rational(), None);
    /// ```
    pub fn as_rational(&self) -> Option<Exact> {
        if self.is_rational() {
            Some(self.rational_part())
        } else {
            None
        }
    }

    /// The coefficient of `√1`.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = "1/2-sqrt(3)".parse::<RadicalSum>().unwrap();
    /// assert_eq!(x.rational_part(), tprf::parse_exact("1/2").unwrap());
    /// ```
    pub fn rational_part(&self) -> Exact {
        match self.terms.first() {
            Some(t) if t.radicand.is_one() => t.coeff.clone(),
            _ => Exact::zero(),
        }
    }

    /// The terms `(radicand, coefficient)`, radicands increasing, the rational part first.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = "2*sqrt(3)+1".parse::<RadicalSum>().unwrap();
    /// let t: Vec<String> = x.terms().map(|(b, c)| format!("{c}@{b}")).collect();
    /// assert_eq!(t, ["1@1", "2@3"]);
    /// ```
    pub fn terms(&self) -> impl Iterator<Item = (&BigUint, &Exact)> {
        self.terms.iter().map(|t| (&t.radicand, &t.coeff))
    }

    /// Whether every radicand is proven square-free (below 2⁶⁴: always; above, when the
    /// factoring succeeded). When it holds, structural equality is value equality.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// assert!("sqrt(6)".parse::<RadicalSum>().unwrap().is_certified());
    /// ```
    pub fn is_certified(&self) -> bool {
        self.terms.iter().all(|t| t.certified)
    }

    /// Merges equal radicands, drops zero coefficients and sorts; when a radicand is
    /// uncertified, first refines all radicands into a common coprime basis (see the
    /// module docs), which keeps the terms linearly independent.
    fn normalize(&mut self) {
        let mut terms = std::mem::take(&mut self.terms);
        if terms.iter().any(|t| !t.certified) {
            let values: Vec<BigUint> = terms.iter().map(|t| t.radicand.clone()).collect();
            let (basis, exps) = decompose_over_basis(&values);
            let mut basis_certified = vec![false; basis.len()];
            for (t, row) in terms.iter().zip(&exps) {
                if t.certified {
                    for &(j, _) in row {
                        basis_certified[j] = true;
                    }
                }
            }
            terms = terms
                .into_iter()
                .zip(&exps)
                .map(|(t, row)| {
                    let (mut root, mut rad, mut cert) = (BigUint::one(), BigUint::one(), true);
                    for &(j, e) in row {
                        root *= basis[j].pow(e / 2);
                        if e % 2 == 1 {
                            rad *= &basis[j];
                            cert &= basis_certified[j];
                        }
                    }
                    Term {
                        radicand: rad,
                        coeff: t.coeff * q_int(root),
                        certified: cert,
                    }
                })
                .collect();
        }
        let mut map: BTreeMap<BigUint, (Exact, bool)> = BTreeMap::new();
        for t in terms {
            let e = map
                .entry(t.radicand)
                .or_insert_with(|| (Exact::zero(), true));
            e.0 += t.coeff;
            e.1 &= t.certified;
        }
        self.terms = map
            .into_iter()
            .filter(|(_, (c, _))| !c.is_zero())
            .map(|(radicand, (coeff, certified))| Term {
                radicand,
                coeff,
                certified,
            })
            .collect();
    }

    /// Merges two sorted term lists (both canonical) with coefficients `a + sign·b`.
    fn combine(&self, other: &RadicalSum, negate: bool) -> RadicalSum {
        let mut out = Vec::with_capacity(self.terms.len() + other.terms.len());
        let (mut i, mut j) = (0, 0);
        let neg = |c: &Exact| if negate { -c } else { c.clone() };
        while i < self.terms.len() || j < other.terms.len() {
            let ord = match (self.terms.get(i), other.terms.get(j)) {
                (Some(a), Some(b)) => a.radicand.cmp(&b.radicand),
                (Some(_), None) => Ordering::Less,
                _ => Ordering::Greater,
            };
            match ord {
                Ordering::Less => {
                    out.push(self.terms[i].clone());
                    i += 1;
                }
                Ordering::Greater => {
                    let b = &other.terms[j];
                    out.push(Term {
                        radicand: b.radicand.clone(),
                        coeff: neg(&b.coeff),
                        certified: b.certified,
                    });
                    j += 1;
                }
                Ordering::Equal => {
                    let (a, b) = (&self.terms[i], &other.terms[j]);
                    let c = &a.coeff + neg(&b.coeff);
                    if !c.is_zero() {
                        out.push(Term {
                            radicand: a.radicand.clone(),
                            coeff: c,
                            certified: a.certified && b.certified,
                        });
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        let mut s = RadicalSum { terms: out };
        if !s.is_certified() {
            s.normalize();
        }
        s
    }

    /// The sum multiplied by a rational.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = "1+sqrt(2)".parse::<RadicalSum>().unwrap();
    /// assert_eq!(x.scale(&tprf::parse_exact("-2").unwrap()).to_string(), "-2-2*sqrt(2)");
    /// ```
    pub fn scale(&self, k: &Exact) -> RadicalSum {
        if k.is_zero() {
            return Self::zero();
        }
        RadicalSum {
            terms: self
                .terms
                .iter()
                .map(|t| Term {
                    radicand: t.radicand.clone(),
                    coeff: &t.coeff * k,
                    certified: t.certified,
                })
                .collect(),
        }
    }

    /// The sum divided by a rational; an error for zero.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = "2*sqrt(2)".parse::<RadicalSum>().unwrap();
    /// assert_eq!(x.div_rational(&tprf::parse_exact("4").unwrap()).unwrap().to_string(), "1/2*sqrt(2)");
    /// assert!(x.div_rational(&tprf::parse_exact("0").unwrap()).is_err());
    /// ```
    pub fn div_rational(&self, k: &Exact) -> Result<RadicalSum, TimeError> {
        if k.is_zero() {
            return Err(TimeError::DivisionByZero {
                what: self.to_string(),
            });
        }
        Ok(self.scale(&k.recip()))
    }

    /// The product of two radical sums: `√a·√b = g·√(ab/g²)` with `g = gcd(a, b)`. An error
    /// when the product would have more than [`MAX_PRODUCT_TERMS`] term pairs.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let x = "1+sqrt(2)".parse::<RadicalSum>().unwrap();
    /// assert_eq!(x.mul(&x).unwrap().to_string(), "3+2*sqrt(2)");
    /// let y = "sqrt(6)".parse::<RadicalSum>().unwrap();
    /// let z = "sqrt(10)".parse::<RadicalSum>().unwrap();
    /// assert_eq!(y.mul(&z).unwrap().to_string(), "2*sqrt(15)");
    /// ```
    pub fn mul(&self, other: &RadicalSum) -> Result<RadicalSum, TimeError> {
        let pairs = self.terms.len().saturating_mul(other.terms.len());
        if pairs > MAX_PRODUCT_TERMS {
            return Err(TimeError::TooManyTerms {
                terms: pairs,
                limit: MAX_PRODUCT_TERMS,
            });
        }
        let mut terms = Vec::with_capacity(pairs);
        for a in &self.terms {
            for b in &other.terms {
                let g = a.radicand.gcd(&b.radicand);
                let radicand = (&a.radicand / &g) * (&b.radicand / &g);
                terms.push(Term {
                    radicand,
                    coeff: &a.coeff * &b.coeff * q_int(g),
                    certified: a.certified && b.certified,
                });
            }
        }
        let mut s = RadicalSum { terms };
        s.normalize();
        Ok(s)
    }

    /// An enclosure of the value, with bounds rounded outwards at `prec` bits.
    ///
    /// # Example
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::time::RadicalSum;
    /// let x = "sqrt(2)".parse::<RadicalSum>().unwrap();
    /// let (lo, hi) = x.enclosure(200).to_exact_bounds();
    /// assert!(&lo * &lo < q("2").unwrap() && q("2").unwrap() < &hi * &hi);
    /// assert!(&hi - &lo < q("1e-58").unwrap());
    /// ```
    pub fn enclosure(&self, prec: u64) -> BigInterval {
        let prec = prec.min(MAX_PRECISION_BITS);
        let k = self.terms.len() as u64;
        let wp = prec + 4 + 64 - k.leading_zeros() as u64;
        let mut acc = BigInterval::point(Dyadic::zero());
        for t in &self.terms {
            let v = if t.radicand.is_one() {
                BigInterval::from_exact(&t.coeff, wp)
            } else {
                match BigInterval::from_integer(&BigInt::from(t.radicand.clone()), wp).sqrt(wp) {
                    Ok(r) => r.mul_exact(&t.coeff, wp),
                    // Unreachable (radicands are positive); keep an enclosure anyway.
                    Err(_) => return crate_entire(),
                }
            };
            acc = acc.add(&v, wp);
        }
        acc
    }

    /// An `f64` enclosure (a few ulps wide unless terms cancel).
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// let b = "sqrt(2)".parse::<RadicalSum>().unwrap().f64_bounds();
    /// assert!(b.lo() < std::f64::consts::SQRT_2 && std::f64::consts::SQRT_2 < b.hi());
    /// ```
    pub fn f64_bounds(&self) -> F64Interval {
        let mut acc = match F64Interval::point(0.0) {
            Ok(z) => z,
            Err(_) => return F64Interval::ENTIRE,
        };
        for t in &self.terms {
            let c = F64Interval::from_exact(&t.coeff);
            let v = if t.radicand.is_one() {
                c
            } else {
                let b = F64Interval::from_exact(&q_int(t.radicand.clone()));
                match b.sqrt() {
                    Ok(r) => r * c,
                    Err(_) => return F64Interval::ENTIRE,
                }
            };
            acc = acc + v;
        }
        acc
    }

    /// The precision in bits at which an enclosure of this non-zero sum is guaranteed to
    /// exclude zero (from the norm bound in the module docs); 0 for a rational.
    ///
    /// # Example
    /// ```
    /// use tprf::time::RadicalSum;
    /// // √2 + √3 − √10: degree 8 field, so at most 8 times the bits of the conjugate bound.
    /// let s = "sqrt(2)+sqrt(3)-sqrt(10)".parse::<RadicalSum>().unwrap();
    /// assert!(s.separation_bits() < 100);
    /// ```
    pub fn separation_bits(&self) -> u64 {
        let irr: Vec<&Term> = self.terms.iter().filter(|t| !t.radicand.is_one()).collect();
        if irr.is_empty() {
            return 0;
        }
        // Scale to integer coefficients; M bounds every conjugate of the scaled sum.
        let mut den = BigInt::one();
        for t in &self.terms {
            den = den.lcm(t.coeff.denom());
        }
        let mut m = BigUint::zero();
        for t in &self.terms {
            let a = (t.coeff.numer() * (&den / t.coeff.denom()))
                .magnitude()
                .clone();
            m += a * (t.radicand.sqrt() + 1u32);
        }
        let rank = f2_rank(&irr.iter().map(|t| t.radicand.clone()).collect::<Vec<_>>());
        let k = self.terms.len() as u64;
        let log_k = 64 - (8 + 4 * k).leading_zeros() as u64;
        if rank >= 40 {
            return u64::MAX;
        }
        (1u64 << rank)
            .saturating_mul(m.bits())
            .saturating_add(log_k + 8)
    }

    /// The sign of the value, decided exactly: zero iff there are no terms, otherwise by
    /// refining enclosures (up to [`RADICAL_PRECISION_CAP_BITS`]).
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::RadicalSum;
    /// // √(10²⁰+1) − 10¹⁰ − 1/(2·10¹⁰) < 0: (n + 1/(2n))² = n² + 1 + 1/(4n²).
    /// let s: RadicalSum = "sqrt(100000000000000000001)-10000000000-1/20000000000".parse().unwrap();
    /// assert_eq!(s.sign().unwrap(), Ordering::Less);
    /// ```
    pub fn sign(&self) -> Result<Ordering, TimeError> {
        self.sign_with_cap(RADICAL_PRECISION_CAP_BITS)
    }

    /// [`RadicalSum::sign`] with an explicit precision cap in bits.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{RadicalSum, TimeError};
    /// // The gap is about 1/(8n³) = 1.25·10⁻³¹ ≈ 2⁻¹⁰²; 64 bits cannot see it.
    /// let s: RadicalSum = "sqrt(100000000000000000001)-10000000000-1/20000000000".parse().unwrap();
    /// assert!(matches!(s.sign_with_cap(64), Err(TimeError::Undecided { .. })));
    /// ```
    pub fn sign_with_cap(&self, cap_bits: u64) -> Result<Ordering, TimeError> {
        if self.terms.is_empty() {
            return Ok(Ordering::Equal);
        }
        let first = self.terms[0].coeff.is_positive();
        if self.terms.iter().all(|t| t.coeff.is_positive() == first) {
            return Ok(if first {
                Ordering::Greater
            } else {
                Ordering::Less
            });
        }
        if let Some(s) = self.f64_bounds().sign() {
            if s != Ordering::Equal {
                return Ok(s);
            }
        }
        let limit = self
            .separation_bits()
            .min(cap_bits)
            .clamp(64, MAX_PRECISION_BITS);
        let mut prec = 128u64.min(limit);
        loop {
            if let Some(s) = self.enclosure(prec).sign() {
                if s != Ordering::Equal {
                    return Ok(s);
                }
            }
            if prec >= limit {
                return Err(TimeError::Undecided {
                    what: "the sign of a radical sum",
                    bits: prec,
                });
            }
            prec = prec.saturating_mul(2).min(limit);
        }
    }

    /// The exact order of two radical sums (the sign of their difference).
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::RadicalSum;
    /// let a: RadicalSum = "sqrt(2)+sqrt(3)".parse().unwrap();
    /// let b: RadicalSum = "sqrt(10)".parse().unwrap();
    /// assert_eq!(a.compare(&b).unwrap(), Ordering::Less);
    /// assert_eq!(a.compare(&a).unwrap(), Ordering::Equal);
    /// ```
    pub fn compare(&self, other: &RadicalSum) -> Result<Ordering, TimeError> {
        if self == other {
            return Ok(Ordering::Equal);
        }
        if let Some(o) = self.f64_bounds().order(&other.f64_bounds()) {
            if o != Ordering::Equal {
                return Ok(o);
            }
        }
        (self - other).sign()
    }

    /// The exact order of the sum against a rational.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::RadicalSum;
    /// let a: RadicalSum = "sqrt(2)".parse().unwrap();
    /// assert_eq!(a.compare_rational(&tprf::parse_exact("1.4142").unwrap()).unwrap(), Ordering::Greater);
    /// ```
    pub fn compare_rational(&self, x: &Exact) -> Result<Ordering, TimeError> {
        (self - &RadicalSum::from_rational(x.clone())).sign()
    }

    /// A structural total order (by radicands, then coefficients); not the numeric order.
    /// Used to break ties deterministically.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::RadicalSum;
    /// let a: RadicalSum = "sqrt(2)".parse().unwrap();
    /// assert_eq!(a.structural_cmp(&a), Ordering::Equal);
    /// ```
    pub fn structural_cmp(&self, other: &RadicalSum) -> Ordering {
        for (a, b) in self.terms.iter().zip(&other.terms) {
            match a
                .radicand
                .cmp(&b.radicand)
                .then_with(|| a.coeff.cmp(&b.coeff))
            {
                Ordering::Equal => {}
                o => return o,
            }
        }
        self.terms.len().cmp(&other.terms.len())
    }
}

fn crate_entire() -> BigInterval {
    // A wide enclosure of anything this crate evaluates: ±2^(2^40).
    let big = Dyadic::new(BigInt::one(), 1 << 40);
    BigInterval::new(-&big, big).unwrap_or_else(|| BigInterval::point(Dyadic::zero()))
}

/// The rank over GF(2) of the radicands' square classes: the field they generate has degree
/// 2^rank.
fn f2_rank(radicands: &[BigUint]) -> u32 {
    let (basis, exps) = decompose_over_basis(radicands);
    // Each radicand is a vector of exponent parities over the (independent) basis.
    let words = basis.len().div_ceil(64).max(1);
    let mut rows: Vec<Vec<u64>> = exps
        .iter()
        .map(|row| {
            let mut v = vec![0u64; words];
            for &(j, e) in row {
                if e % 2 == 1 {
                    v[j / 64] |= 1 << (j % 64);
                }
            }
            v
        })
        .collect();
    let mut rank = 0u32;
    let mut r = 0usize;
    for col in 0..basis.len() {
        let (w, bit) = (col / 64, 1u64 << (col % 64));
        if let Some(p) = (r..rows.len()).find(|&i| rows[i][w] & bit != 0) {
            rows.swap(r, p);
            let pivot = rows[r].clone();
            for (i, row) in rows.iter_mut().enumerate() {
                if i != r && row[w] & bit != 0 {
                    for (x, y) in row.iter_mut().zip(&pivot) {
                        *x ^= y;
                    }
                }
            }
            r += 1;
            rank += 1;
        }
    }
    rank
}

impl std::ops::Add for &RadicalSum {
    type Output = RadicalSum;
    fn add(self, other: &RadicalSum) -> RadicalSum {
        self.combine(other, false)
    }
}

impl std::ops::Sub for &RadicalSum {
    type Output = RadicalSum;
    fn sub(self, other: &RadicalSum) -> RadicalSum {
        self.combine(other, true)
    }
}

impl std::ops::Neg for &RadicalSum {
    type Output = RadicalSum;
    fn neg(self) -> RadicalSum {
        self.scale(&-Exact::one())
    }
}

impl std::ops::Add for RadicalSum {
    type Output = RadicalSum;
    fn add(self, other: RadicalSum) -> RadicalSum {
        &self + &other
    }
}

impl std::ops::Sub for RadicalSum {
    type Output = RadicalSum;
    fn sub(self, other: RadicalSum) -> RadicalSum {
        &self - &other
    }
}

impl std::ops::Neg for RadicalSum {
    type Output = RadicalSum;
    fn neg(self) -> RadicalSum {
        -&self
    }
}

impl From<Exact> for RadicalSum {
    fn from(x: Exact) -> Self {
        RadicalSum::from_rational(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn r(s: &str) -> RadicalSum {
        s.parse().unwrap()
    }

    #[test]
    fn canonical_forms_by_hand() {
        assert_eq!(r("sqrt(8)"), r("2*sqrt(2)"));
        assert_eq!(&r("sqrt(2)") + &r("sqrt(2)"), r("sqrt(8)"));
        assert_eq!(r("sqrt(1/2)"), r("1/2*sqrt(2)"));
        assert_eq!(r("sqrt(2/3)"), r("1/3*sqrt(6)")); // √(2/3) = √6/3
        assert_eq!(&r("sqrt(12)") - &r("sqrt(3)"), r("sqrt(3)"));
        assert_eq!(r("sqrt(18)+sqrt(50)"), r("8*sqrt(2)")); // 3√2 + 5√2
        assert!(r("sqrt(12)-2*sqrt(3)").is_zero());
        assert_eq!(r("sqrt(0)"), RadicalSum::zero());
        assert_eq!(r("0").to_string(), "0");
        assert_eq!(r("-sqrt(5)+3/2").to_string(), "3/2-sqrt(5)");
        assert_eq!(r("1.5e-1*sqrt(4)").to_string(), "3/10");
    }

    #[test]
    fn parse_errors_name_the_problem() {
        for bad in [
            "",
            "sqrt(-2)",
            "sqrt(2",
            "2*sqrt(x)",
            "abc",
            "1+",
            "sqrt(2))",
        ] {
            assert!(bad.parse::<RadicalSum>().is_err(), "{bad:?}");
        }
    }

    #[test]
    fn uncertified_radicands_stay_independent() {
        // p = 2^89 − 1 and q = 2^107 − 1 are (Mersenne) primes, far beyond the rho budget,
        // so p²·q and p·q cannot be split and are kept whole (uncertified).
        let p = (BigUint::one() << 89u32) - 1u32;
        let qq = (BigUint::one() << 107u32) - 1u32;
        let int = |n: BigUint| Exact::from_integer(BigInt::from(n));
        let a = RadicalSum::sqrt(&int(&p * &p * &qq)).unwrap(); // √(p²q), unsplit
        assert!(!a.is_certified());
        let b = RadicalSum::scaled_sqrt(&int(p.clone()), &int(qq.clone())).unwrap(); // p·√q
        assert!(b.is_certified());
        // Structurally different, yet proven equal by cancellation in a common coprime basis.
        assert_ne!(a, b);
        assert!((&a - &b).is_zero());
        assert_eq!(a.compare(&b).unwrap(), Ordering::Equal);
        // √(pq)·√p = p·√q, exactly.
        let c = RadicalSum::sqrt(&int(&p * &qq)).unwrap();
        let d = RadicalSum::sqrt(&int(p.clone())).unwrap();
        assert!((&c.mul(&d).unwrap() - &b).is_zero());
        // A sign with an unsplit radicand: √(pq) against e = √p + 2^44·√q.
        let e =
            &d + &RadicalSum::scaled_sqrt(&int(BigUint::one() << 44u32), &int(qq.clone())).unwrap();
        // (√p + 2^44√q)² − pq = p + 2^45·√(pq) + 2^88·q − pq = p + 2^45√(pq) − q·(p − 2^88),
        // with p − 2^88 = 2^88 − 1 and √(pq) ≈ 2^98: 2^45·2^98 = 2^143 ≪ q·2^88 ≈ 2^195, so
        // the square is smaller than pq: √(pq) > e.
        assert_eq!(c.compare(&e).unwrap(), Ordering::Greater);
    }

    #[test]
    fn separation_bound_is_reached() {
        // √(n²+1) vs n + 1/(2n) with n = 10^15: gap ≈ 1/(8n³) = 1.25e-46. Decided within
        // the bound (and the bound is far below the cap).
        let n = BigInt::from(10u64.pow(15));
        let s = RadicalSum::sqrt(&Exact::from_integer(&n * &n + 1)).unwrap();
        let t = RadicalSum::from_rational(
            Exact::from_integer(n.clone()) + Exact::new(BigInt::one(), 2 * &n),
        );
        let d = &s - &t;
        assert!(d.separation_bits() < RADICAL_PRECISION_CAP_BITS);
        assert_eq!(d.sign().unwrap(), Ordering::Less);
    }

    #[test]
    fn f2_rank_by_hand() {
        let v = |xs: &[u32]| xs.iter().map(|&x| BigUint::from(x)).collect::<Vec<_>>();
        assert_eq!(f2_rank(&v(&[2, 3, 6])), 2); // √6 = √2·√3
        assert_eq!(f2_rank(&v(&[2, 3, 5])), 3);
        assert_eq!(f2_rank(&v(&[6, 10, 15])), 2); // 6·10·15 = 900 = 30²
    }
}
