//! Certified times: exact radical sums where possible, certified enclosures otherwise.
//!
//! A [`CertifiedTime`] is a value `r + Σ qᵢ·aᵢ`:
//!
//! - `r` is a [`RadicalSum`] (exact, canonical);
//! - each `aᵢ` is an *atom* with a rational coefficient `qᵢ`: a real root of an integer
//!   polynomial in an isolating interval, the square root of a certified value that is not
//!   a radical sum, or a product of two certified values.
//!
//! When there are no atoms the value is exact ([`CertifiedTime::is_exact`]), and
//! [`Time::exact_text`] gives its radical form, such as `"3/2+1/4*sqrt(5)"`. Mirror chains
//! (`n·|image − observer|` between rational points) and every sum of them stay exact.
//! Snell refraction makes atoms: the Fermat vertex is a root of a quartic, and the time
//! `n₁|a − x| + n₂|x − b|` becomes `n₁·√(…) + n₂·√(…)` over that root. The expression is
//! kept (for the report: [`CertifiedTime::report`]) and evaluated in dyadic interval
//! arithmetic ([`BigInterval`]) at increasing precision; root intervals are refined by exact
//! bisection and the refinement is shared by every clone of a time (the CGAL "lazy exact"
//! pattern: a cached `f64` filter first, then refinement only where it is needed).
//!
//! # Soundness rules
//! - **Equality is only ever proven, never guessed.** Two times are equal when their
//!   difference cancels exactly: the radical parts subtract exactly and atoms that are
//!   structurally identical (the same polynomial and the same root, decided by a Sturm count
//!   on the intersection of the isolating intervals; the same square root; the same product)
//!   cancel. Two times built from the same atoms therefore compare exactly, whatever their
//!   radical parts.
//! - **Order is decided only by disjoint enclosures.** A difference that is not proven zero
//!   is refined until its enclosure excludes zero.
//! - **Undecided is reported.** When the difference still has atoms and its enclosure still
//!   contains zero at [`ALGEBRAIC_PRECISION_CAP_BITS`], [`Time::compare`] returns `None`
//!   (and [`Time::compare_rational`] likewise for a bin edge); the caller keeps the two terms
//!   separate and counts them, or books the weight into a bin's error bound. This happens
//!   for two equal values whose equality is not structural (for example the same vertex
//!   found through two different polynomials), and for distinct values closer than about
//!   2^-1024 relative.
//! - Differences without atoms are radical sums, whose sign is always decided (up to
//!   [`RADICAL_PRECISION_CAP_BITS`], see [`super::radical`]).
//!
//! # Hashing
//! `==` and [`Hash`] are structural: equal radical parts (canonical, so for exact times this
//! is value equality whenever the radicals are certified square-free, always below 2⁶⁴) and
//! the same atoms with the same coefficients. A root atom hashes by its polynomial only, so
//! the same root given by different isolating intervals hashes and compares equal.
//! For times with atoms, `==` implies equal values but not conversely; use
//! [`Time::proven_equal`] to merge, which also tries the exact cancellation above.
//! Refinements are cached behind mutexes (shared by clones) and take no part in `==` or
//! [`Hash`], so a certified time is a sound hash-map key (the crate's `clippy.toml` tells
//! clippy's `mutable_key_type` lint so).
//!
//! # Caps
//! [`ALGEBRAIC_PRECISION_CAP_BITS`] (refinement of times with atoms),
//! [`RADICAL_PRECISION_CAP_BITS`] (radical signs), [`super::MAX_PRECISION_BITS`] (no
//! enclosure beyond it, whatever is asked), [`MAX_EXPRESSION_DEPTH`] (nesting of
//! square roots and products), [`super::MAX_POLYNOMIAL_DEGREE`] (root polynomials), and the
//! explicit-cap variants [`CertifiedTime::compare_with_caps`] and
//! [`CertifiedTime::compare_rational_with_caps`].
//!
//! # Example
//! ```
//! use std::cmp::Ordering;
//! use tprf::parse_exact as q;
//! use tprf::time::{CertifiedTime, Time};
//! // A mirror chain: 3/2·|(0,0) − (1,2)| = 3/2·√5, exact.
//! let o = [q("0").unwrap(), q("0").unwrap()];
//! let p = [q("1").unwrap(), q("2").unwrap()];
//! let t = CertifiedTime::optical_length(&q("3/2").unwrap(), [&o[0], &o[1]], [&p[0], &p[1]]).unwrap();
//! assert_eq!(t.exact_text().as_deref(), Some("3/2*sqrt(5)"));
//! // A root of x⁴ − 4x² + 2 in [1, 2]: √(2 + √2) = 1.84775906…, held as an enclosure.
//! let coeffs: Vec<_> = ["2", "0", "-4", "0", "1"].iter().map(|s| q(s).unwrap()).collect();
//! let r = CertifiedTime::polynomial_root(&coeffs, &q("1").unwrap(), &q("2").unwrap()).unwrap();
//! assert!(!r.is_exact());
//! assert_eq!(r.compare_rational(&q("1.84775906").unwrap()), Some(Ordering::Greater));
//! assert_eq!(r.compare_rational(&q("1.84775907").unwrap()), Some(Ordering::Less));
//! // r² − √2 = 2 exactly, but that is not structural: the comparison is reported undecided.
//! let two = r.mul(&r).unwrap() - CertifiedTime::sqrt_rational(&q("2").unwrap()).unwrap();
//! assert_eq!(two.compare_rational_with_caps(&q("2").unwrap(), 4096, 256), None);
//! // …while the same root minus itself cancels exactly.
//! assert_eq!((&r - &r).as_rational(), Some(q("0").unwrap()));
//! ```

use super::atom::{Atom, AtomKind, AtomView};
use super::error::TimeError;
use super::radical::{RadicalSum, MAX_PRECISION_BITS, RADICAL_PRECISION_CAP_BITS};
use super::Time;
use crate::numerics::interval::{rational_to_f64, BigInterval, F64Interval, Rounding};
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::OnceLock;

/// The highest precision, in bits, to which a time with atoms (roots, nested square roots,
/// products) is refined before a comparison is reported undecided (≈ 308 decimal digits).
///
/// # Example
/// ```
/// use tprf::time::{CertifiedTime, Time, ALGEBRAIC_PRECISION_CAP_BITS};
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// // The real cube root of 2, against a rational 2^-2000 above it: beyond the default cap
/// // (undecided), decided with a larger one.
/// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
/// let (lo, _) = r.enclosure(2100).unwrap().to_exact_bounds();
/// let edge = &lo - tprf::Exact::new(1.into(), num_bigint::BigInt::from(1) << 2000u32);
/// assert_eq!(r.compare_rational(&edge), None);
/// assert!(ALGEBRAIC_PRECISION_CAP_BITS < 2000);
/// assert_eq!(r.compare_rational_with_caps(&edge, 4096, 4096), Some(std::cmp::Ordering::Greater));
/// ```
pub const ALGEBRAIC_PRECISION_CAP_BITS: u64 = 1024;

/// The precision of the enclosure behind the cached `f64` bounds of a time with atoms.
const BOUNDS_BITS: u64 = 128;

/// The deepest nesting of square roots and products in a certified time.
///
/// # Example
/// ```
/// use tprf::time::{CertifiedTime, TimeError, MAX_EXPRESSION_DEPTH};
/// let mut t = CertifiedTime::from_radical("1+sqrt(2)".parse().unwrap());
/// for _ in 0..MAX_EXPRESSION_DEPTH {
///     t = t.sqrt().unwrap(); // √√…√(1 + √2), one level deeper each time
/// }
/// assert_eq!(t.depth(), MAX_EXPRESSION_DEPTH);
/// assert!(matches!(t.sqrt(), Err(TimeError::TooDeep { .. })));
/// ```
pub const MAX_EXPRESSION_DEPTH: u32 = 64;

// ---------------------------------------------------------------------------------------------
// CertifiedTime
// ---------------------------------------------------------------------------------------------

/// A time that is exact where the value is a sum of square roots of rationals, and a
/// certified, refinable enclosure otherwise (see the [module documentation](self)).
///
/// # Example
/// ```
/// use std::cmp::Ordering;
/// use tprf::parse_exact as q;
/// use tprf::time::{CertifiedTime, Time};
/// let a = CertifiedTime::sqrt_rational(&q("8").unwrap()).unwrap();
/// let b = CertifiedTime::sqrt_rational(&q("2").unwrap()).unwrap();
/// assert_eq!(a, &b + &b); // √8 = √2 + √2, structurally
/// assert_eq!(a.compare(&b), Some(Ordering::Greater));
/// assert_eq!(a.delayed(&q("1/2").unwrap()).exact_text().as_deref(), Some("1/2+2*sqrt(2)"));
/// ```
#[derive(Clone, serde::Serialize, serde::Deserialize)]
#[serde(
    into = "super::CertifiedTimeReport",
    try_from = "super::CertifiedTimeReport"
)]
pub struct CertifiedTime {
    rad: RadicalSum,
    terms: Vec<(Exact, Atom)>,
    bounds: F64Interval,
    nearest: OnceLock<f64>,
}

impl PartialEq for CertifiedTime {
    fn eq(&self, other: &Self) -> bool {
        self.rad == other.rad
            && self.terms.len() == other.terms.len()
            && self
                .terms
                .iter()
                .all(|(c, a)| other.terms.iter().any(|(d, b)| c == d && a.same(b)))
    }
}

impl Eq for CertifiedTime {}

impl Hash for CertifiedTime {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.structural_hash());
    }
}

impl std::fmt::Debug for CertifiedTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "CertifiedTime({} ∈ [{:e}, {:e}])",
            self,
            self.bounds.lo(),
            self.bounds.hi()
        )
    }
}

/// The exact radical form (`"3/2+1/4*sqrt(5)"`), or for times with atoms an expression such
/// as `"1/2*sqrt(5)+3*sqrt(1+(root(x^4-4*x^2+2, [1, 2]))^2)"`, where `root(P, [lo, hi])` is
/// the unique root of `P` in `[lo, hi]`.
impl std::fmt::Display for CertifiedTime {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let mut first = true;
        if !self.rad.is_zero() || self.terms.is_empty() {
            write!(f, "{}", self.rad)?;
            first = false;
        }
        for (c, a) in &self.terms {
            let atom = a.text();
            let text = if c.is_one() {
                atom
            } else if *c == -Exact::one() {
                format!("-{atom}")
            } else {
                format!("{}*{atom}", format_exact(c))
            };
            if !first && !text.starts_with('-') {
                write!(f, "+")?;
            }
            write!(f, "{text}")?;
            first = false;
        }
        Ok(())
    }
}

impl From<RadicalSum> for CertifiedTime {
    fn from(r: RadicalSum) -> Self {
        CertifiedTime::from_radical(r)
    }
}

impl From<Exact> for CertifiedTime {
    fn from(x: Exact) -> Self {
        CertifiedTime::rational(x)
    }
}

impl CertifiedTime {
    fn from_parts(rad: RadicalSum, terms: Vec<(Exact, Atom)>) -> Self {
        if terms.is_empty() {
            return Self::from_radical(rad);
        }
        let mut t = CertifiedTime {
            rad,
            terms,
            bounds: F64Interval::ENTIRE,
            nearest: OnceLock::new(),
        };
        // The filter bounds come from a 128-bit enclosure rounded outwards, so they are the
        // two doubles around the value (unless it lies within 2^-128 of a double): equal
        // values built differently get the same bounds and sort next to each other.
        t.bounds = match t.enclosure(BOUNDS_BITS) {
            Ok(e) => e.to_f64_interval(),
            Err(_) => {
                let mut b = t.rad.f64_bounds();
                for (c, a) in &t.terms {
                    b = b + a.f64_bounds() * F64Interval::from_exact(c);
                }
                b
            }
        };
        t
    }

    pub(super) fn from_atom(kind: AtomKind) -> Self {
        Self::from_parts(RadicalSum::zero(), vec![(Exact::one(), Atom::new(kind))])
    }

    /// A rational time.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let t = CertifiedTime::rational(tprf::parse_exact("3/2").unwrap());
    /// assert_eq!(t.as_rational(), Some(tprf::parse_exact("3/2").unwrap()));
    /// ```
    pub fn rational(x: Exact) -> Self {
        Self::from_radical(RadicalSum::from_rational(x))
    }

    /// An exact time from a radical sum.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, RadicalSum, Time};
    /// let t = CertifiedTime::from_radical("1+sqrt(2)".parse::<RadicalSum>().unwrap());
    /// assert_eq!(t.exact_text().as_deref(), Some("1+sqrt(2)"));
    /// ```
    pub fn from_radical(r: RadicalSum) -> Self {
        let bounds = r.f64_bounds();
        CertifiedTime {
            rad: r,
            terms: Vec::new(),
            bounds,
            nearest: OnceLock::new(),
        }
    }

    /// `√r` for a rational `r ≥ 0`; an error for a negative one.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("1/2").unwrap()).unwrap();
    /// assert_eq!(t.exact_text().as_deref(), Some("1/2*sqrt(2)"));
    /// assert!(CertifiedTime::sqrt_rational(&tprf::parse_exact("-1").unwrap()).is_err());
    /// ```
    pub fn sqrt_rational(r: &Exact) -> Result<Self, TimeError> {
        Ok(Self::from_radical(RadicalSum::sqrt(r)?))
    }

    /// The optical length `n·|p − q|` between rational points (exact); an error for `n < 0`.
    ///
    /// # Example
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::time::{CertifiedTime, Time};
    /// let (a, b) = ([q("0").unwrap(), q("1").unwrap()], [q("1").unwrap(), q("0").unwrap()]);
    /// let t = CertifiedTime::optical_length(&q("1").unwrap(), [&a[0], &a[1]], [&b[0], &b[1]]).unwrap();
    /// assert_eq!(t.exact_text().as_deref(), Some("sqrt(2)"));
    /// ```
    pub fn optical_length(n: &Exact, p: [&Exact; 2], q: [&Exact; 2]) -> Result<Self, TimeError> {
        Ok(Self::from_radical(RadicalSum::optical_length(n, p, q)?))
    }

    /// Whether the value is known exactly (a radical sum, no atoms).
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// assert!(CertifiedTime::rational(tprf::parse_exact("1").unwrap()).is_exact());
    /// ```
    pub fn is_exact(&self) -> bool {
        self.terms.is_empty()
    }

    /// The exact value, when there are no atoms.
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("3").unwrap()).unwrap();
    /// assert_eq!(t.radical().unwrap().to_string(), "sqrt(3)");
    /// ```
    pub fn radical(&self) -> Option<&RadicalSum> {
        self.terms.is_empty().then_some(&self.rad)
    }

    /// The radical part `r` of `r + Σ qᵢ·aᵢ` (the whole value when exact).
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// let root = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
    /// let t = root.delayed(&q("1/2"));
    /// assert_eq!(t.radical_part().to_string(), "1/2");
    /// ```
    pub fn radical_part(&self) -> &RadicalSum {
        &self.rad
    }

    /// The nesting depth of atoms (0 for exact times).
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// assert_eq!(CertifiedTime::rational(tprf::parse_exact("1").unwrap()).depth(), 0);
    /// ```
    pub fn depth(&self) -> u32 {
        self.terms.iter().map(|(_, a)| a.0.depth).max().unwrap_or(0)
    }

    /// The number of atoms (0 for exact times).
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// assert_eq!(CertifiedTime::rational(tprf::parse_exact("1").unwrap()).atoms(), 0);
    /// ```
    pub fn atoms(&self) -> usize {
        self.terms.len()
    }

    /// A structural hash (see the module docs: consistent with `==`).
    pub(super) fn structural_hash(&self) -> u64 {
        let mut h = DefaultHasher::new();
        self.rad.hash(&mut h);
        let mut acc = 0u64;
        for (c, a) in &self.terms {
            let mut t = DefaultHasher::new();
            c.hash(&mut t);
            a.0.hash.hash(&mut t);
            acc = acc.wrapping_add(t.finish());
        }
        acc.hash(&mut h);
        h.finish()
    }

    /// An enclosure of the value at about `prec` bits of relative precision.
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// // The real root of x³ − 2 (2^(1/3) ≈ 1.259921).
    /// let t = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
    /// let (lo, hi) = t.enclosure(100).unwrap().to_exact_bounds();
    /// assert!(&lo * &lo * &lo < q("2") && q("2") < &hi * &hi * &hi);
    /// assert!(&hi - &lo < q("1e-28"));
    /// ```
    pub fn enclosure(&self, prec: u64) -> Result<BigInterval, TimeError> {
        let prec = prec.min(MAX_PRECISION_BITS);
        let k = self.terms.len() as u64 + 1;
        let wp = prec + 8 + 64 - k.leading_zeros() as u64;
        let mut acc = self.rad.enclosure(wp);
        for (c, a) in &self.terms {
            acc = acc.add(&a.enclosure(wp)?.mul_exact(c, wp), wp);
        }
        Ok(acc)
    }

    /// The cached `f64` enclosure (the filter used before any refinement).
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("2").unwrap()).unwrap();
    /// assert!(t.f64_bounds().contains(std::f64::consts::SQRT_2));
    /// ```
    pub fn f64_bounds(&self) -> F64Interval {
        self.bounds
    }

    /// The sign of the value: exact for radical sums, by refinement otherwise; an error when
    /// undecided at the caps.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::CertifiedTime;
    /// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("2").unwrap()).unwrap();
    /// assert_eq!((-&t).sign().unwrap(), Ordering::Less);
    /// ```
    pub fn sign(&self) -> Result<Ordering, TimeError> {
        self.sign_with_caps(RADICAL_PRECISION_CAP_BITS, ALGEBRAIC_PRECISION_CAP_BITS)
    }

    /// [`CertifiedTime::sign`] with explicit caps (radical, algebraic) in bits.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::CertifiedTime;
    /// let t = CertifiedTime::rational(tprf::parse_exact("0").unwrap());
    /// assert_eq!(t.sign_with_caps(64, 64).unwrap(), Ordering::Equal);
    /// ```
    pub fn sign_with_caps(
        &self,
        radical_cap: u64,
        algebraic_cap: u64,
    ) -> Result<Ordering, TimeError> {
        if self.terms.is_empty() {
            return self.rad.sign_with_cap(radical_cap);
        }
        if let Some(s) = self.bounds.sign() {
            return Ok(s);
        }
        let cap = algebraic_cap.clamp(64, MAX_PRECISION_BITS);
        let mut prec = 64u64;
        loop {
            prec = prec.saturating_mul(2).min(cap);
            if let Some(s) = self.enclosure(prec)?.sign() {
                return Ok(s);
            }
            if prec >= cap {
                return Err(TimeError::Undecided {
                    what: "the sign of a certified time",
                    bits: prec,
                });
            }
        }
    }

    /// The order of two times with explicit caps; `None` when undecided.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::CertifiedTime;
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// let a = CertifiedTime::sqrt_rational(&q("2")).unwrap();
    /// let b = CertifiedTime::rational(q("1.41421356237309504880168872420969808"));
    /// assert_eq!(a.compare_with_caps(&b, 4096, 1024), Some(Ordering::Less));
    /// ```
    pub fn compare_with_caps(
        &self,
        other: &CertifiedTime,
        radical_cap: u64,
        algebraic_cap: u64,
    ) -> Option<Ordering> {
        if let Some(o) = self.bounds.order(&other.bounds) {
            return Some(o);
        }
        if self == other {
            return Some(Ordering::Equal);
        }
        (self - other)
            .sign_with_caps(radical_cap, algebraic_cap)
            .ok()
    }

    /// The order against a rational with explicit caps; `None` when undecided.
    ///
    /// # Example
    /// ```
    /// use std::cmp::Ordering;
    /// use tprf::time::CertifiedTime;
    /// let q = |s: &str| tprf::parse_exact(s).unwrap();
    /// let a = CertifiedTime::sqrt_rational(&q("4")).unwrap();
    /// assert_eq!(a.compare_rational_with_caps(&q("2"), 64, 64), Some(Ordering::Equal));
    /// ```
    pub fn compare_rational_with_caps(
        &self,
        x: &Exact,
        radical_cap: u64,
        algebraic_cap: u64,
    ) -> Option<Ordering> {
        if let Some(o) = self.bounds.order(&F64Interval::from_exact(x)) {
            if o != Ordering::Equal {
                return Some(o);
            }
        }
        self.delayed(&-x)
            .sign_with_caps(radical_cap, algebraic_cap)
            .ok()
    }

    /// `q·self` for a rational `q`.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, Time};
    /// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("2").unwrap()).unwrap();
    /// assert_eq!(t.scale(&tprf::parse_exact("3").unwrap()).exact_text().as_deref(), Some("3*sqrt(2)"));
    /// ```
    pub fn scale(&self, q: &Exact) -> CertifiedTime {
        if q.is_zero() {
            return CertifiedTime::rational(Exact::zero());
        }
        if self.terms.is_empty() {
            return Self::from_radical(self.rad.scale(q));
        }
        let terms = self.terms.iter().map(|(c, a)| (c * q, a.clone())).collect();
        Self::from_parts(self.rad.scale(q), terms)
    }

    fn combine(&self, other: &CertifiedTime, negate: bool) -> CertifiedTime {
        let rad = if negate {
            &self.rad - &other.rad
        } else {
            &self.rad + &other.rad
        };
        if self.terms.is_empty() && other.terms.is_empty() {
            return Self::from_radical(rad);
        }
        let mut terms = self.terms.clone();
        for (c, a) in &other.terms {
            let c = if negate { -c } else { c.clone() };
            match terms.iter_mut().find(|(_, b)| b.same(a)) {
                Some((d, _)) => *d += c,
                None => terms.push((c, a.clone())),
            }
        }
        terms.retain(|(c, _)| !c.is_zero());
        terms.sort_by_key(|(_, a)| a.0.hash);
        if terms.is_empty() {
            return Self::from_radical(rad);
        }
        Self::from_parts(rad, terms)
    }

    /// The product. Exact for radical sums (up to the product term cap, beyond which the
    /// product is kept as an atom); an error only when the expression would exceed
    /// [`MAX_EXPRESSION_DEPTH`].
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, RadicalSum, Time};
    /// let a = CertifiedTime::from_radical("1+sqrt(2)".parse::<RadicalSum>().unwrap());
    /// assert_eq!(a.mul(&a).unwrap().exact_text().as_deref(), Some("3+2*sqrt(2)"));
    /// ```
    pub fn mul(&self, other: &CertifiedTime) -> Result<CertifiedTime, TimeError> {
        if let Some(q) = self.as_rational() {
            return Ok(other.scale(&q));
        }
        if let Some(q) = other.as_rational() {
            return Ok(self.scale(&q));
        }
        if self.terms.is_empty() && other.terms.is_empty() {
            if let Ok(r) = self.rad.mul(&other.rad) {
                return Ok(Self::from_radical(r));
            }
        }
        // Pull single coefficients out: (c·A)(d·B) = (cd)·(A·B).
        let (cx, x) = self.split_coefficient();
        let (cy, y) = other.split_coefficient();
        let depth = x.depth().max(y.depth()) + 1;
        if depth > MAX_EXPRESSION_DEPTH {
            return Err(TimeError::TooDeep {
                depth,
                limit: MAX_EXPRESSION_DEPTH,
            });
        }
        let kind = if x == y {
            AtomKind::Square(x)
        } else if x.structural_hash() <= y.structural_hash() {
            AtomKind::Product(x, y)
        } else {
            AtomKind::Product(y, x)
        };
        Ok(Self::from_atom(kind).scale(&(cx * cy)))
    }

    /// `(c, X)` with `self = c·X` and `c` the coefficient of a lone atom (or 1).
    fn split_coefficient(&self) -> (Exact, CertifiedTime) {
        if self.rad.is_zero() && self.terms.len() == 1 {
            let (c, a) = &self.terms[0];
            return (
                c.clone(),
                Self::from_parts(RadicalSum::zero(), vec![(Exact::one(), a.clone())]),
            );
        }
        (Exact::one(), self.clone())
    }

    /// The square root. Exact for rationals and for denestable `a + b√c`
    /// (`√(3 + 2√2) = 1 + √2`); an atom otherwise. An error when the value is negative or
    /// its sign cannot be decided at the caps, or when the depth cap is exceeded.
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, RadicalSum, Time};
    /// let a = CertifiedTime::from_radical("3+2*sqrt(2)".parse::<RadicalSum>().unwrap());
    /// assert_eq!(a.sqrt().unwrap().exact_text().as_deref(), Some("1+sqrt(2)"));
    /// let b = CertifiedTime::from_radical("1+sqrt(2)".parse::<RadicalSum>().unwrap());
    /// assert!(!b.sqrt().unwrap().is_exact());
    /// assert!((-&b).sqrt().is_err());
    /// ```
    pub fn sqrt(&self) -> Result<CertifiedTime, TimeError> {
        match self.sign()? {
            Ordering::Less => {
                return Err(TimeError::NegativeRadicand {
                    value: self.to_string(),
                })
            }
            Ordering::Equal => return Ok(CertifiedTime::rational(Exact::zero())),
            Ordering::Greater => {}
        }
        if let Some(q) = self.as_rational() {
            return Self::sqrt_rational(&q);
        }
        if self.terms.is_empty() {
            if let Some(d) = denest(&self.rad) {
                return Ok(Self::from_radical(d));
            }
        }
        let depth = self.depth() + 1;
        if depth > MAX_EXPRESSION_DEPTH {
            return Err(TimeError::TooDeep {
                depth,
                limit: MAX_EXPRESSION_DEPTH,
            });
        }
        Ok(Self::from_atom(AtomKind::Sqrt(self.clone())))
    }

    /// The nearest `f64`, by refinement until both ends of the enclosure round alike.
    fn correctly_rounded_f64(&self) -> f64 {
        if let Some(q) = self.as_rational() {
            return rational_to_f64(&q, Rounding::Nearest);
        }
        let cap = if self.terms.is_empty() {
            RADICAL_PRECISION_CAP_BITS
        } else {
            ALGEBRAIC_PRECISION_CAP_BITS
        };
        let mut prec = 64u64;
        loop {
            prec = prec.saturating_mul(2).min(cap);
            match self.enclosure(prec) {
                Ok(e) => {
                    let a = e.lo().to_f64(Rounding::Nearest);
                    let b = e.hi().to_f64(Rounding::Nearest);
                    if a == b || prec >= cap {
                        return a;
                    }
                }
                Err(_) => return self.bounds.midpoint(),
            }
        }
    }

    pub(crate) fn terms_for_report(&self) -> Vec<(Exact, AtomView<'_>)> {
        self.terms
            .iter()
            .map(|(c, a)| (c.clone(), AtomView(a)))
            .collect()
    }
}

/// √(a + b√c) = √x + sign(b)·√y when a² − b²c = s² is a rational square, with
/// x = (a + s)/2 and y = (a − s)/2.
fn denest(r: &RadicalSum) -> Option<RadicalSum> {
    if r.term_count() != 2 {
        return None;
    }
    let terms: Vec<_> = r.terms().collect();
    if !terms[0].0.is_one() {
        return None;
    }
    let a = terms[0].1.clone();
    let (c, b) = (
        Exact::from_integer(BigInt::from(terms[1].0.clone())),
        terms[1].1.clone(),
    );
    let d = &a * &a - &b * &b * &c;
    if d.is_negative() {
        return None;
    }
    let s = RadicalSum::sqrt(&d).ok()?.as_rational()?;
    let two = Exact::from_integer(BigInt::from(2));
    let x = (&a + &s) / &two;
    let y = (&a - &s) / &two;
    if x.is_negative() || y.is_negative() {
        return None;
    }
    let sx = RadicalSum::sqrt(&x).ok()?;
    let sy = RadicalSum::sqrt(&y).ok()?;
    let out = if b.is_positive() {
        &sx + &sy
    } else {
        &sx - &sy
    };
    // Verify by squaring (exact).
    (out.mul(&out).ok()? == *r).then_some(out)
}

impl std::ops::Add for &CertifiedTime {
    type Output = CertifiedTime;
    fn add(self, other: &CertifiedTime) -> CertifiedTime {
        self.combine(other, false)
    }
}

impl std::ops::Sub for &CertifiedTime {
    type Output = CertifiedTime;
    fn sub(self, other: &CertifiedTime) -> CertifiedTime {
        self.combine(other, true)
    }
}

impl std::ops::Neg for &CertifiedTime {
    type Output = CertifiedTime;
    fn neg(self) -> CertifiedTime {
        self.scale(&-Exact::one())
    }
}

impl std::ops::Add for CertifiedTime {
    type Output = CertifiedTime;
    fn add(self, other: CertifiedTime) -> CertifiedTime {
        &self + &other
    }
}

impl std::ops::Sub for CertifiedTime {
    type Output = CertifiedTime;
    fn sub(self, other: CertifiedTime) -> CertifiedTime {
        &self - &other
    }
}

impl std::ops::Neg for CertifiedTime {
    type Output = CertifiedTime;
    fn neg(self) -> CertifiedTime {
        -&self
    }
}

/// Certified times as response times. `compare` and `compare_rational` are sound and return
/// `None` only for times with atoms that cannot be separated at
/// [`ALGEBRAIC_PRECISION_CAP_BITS`] (or radical sums beyond [`RADICAL_PRECISION_CAP_BITS`]);
/// `sort_cmp` orders by the cached `f64` enclosures, then structurally.
impl Time for CertifiedTime {
    const KIND: &'static str = "certified";
    const EXACT: bool = false;

    fn nearest_f64(&self) -> f64 {
        *self.nearest.get_or_init(|| self.correctly_rounded_f64())
    }

    fn bounds(&self) -> (f64, f64) {
        (self.bounds.lo(), self.bounds.hi())
    }

    fn compare(&self, other: &Self) -> Option<Ordering> {
        self.compare_with_caps(
            other,
            RADICAL_PRECISION_CAP_BITS,
            ALGEBRAIC_PRECISION_CAP_BITS,
        )
    }

    fn sort_cmp(&self, other: &Self) -> Ordering {
        self.bounds
            .lo()
            .total_cmp(&other.bounds.lo())
            .then_with(|| self.bounds.hi().total_cmp(&other.bounds.hi()))
            .then_with(|| self.rad.structural_cmp(&other.rad))
            .then_with(|| self.terms.len().cmp(&other.terms.len()))
            .then_with(|| {
                for ((c, a), (d, b)) in self.terms.iter().zip(&other.terms) {
                    match a.0.hash.cmp(&b.0.hash).then_with(|| c.cmp(d)) {
                        Ordering::Equal => {}
                        o => return o,
                    }
                }
                Ordering::Equal
            })
    }

    fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
        self.compare_rational_with_caps(x, RADICAL_PRECISION_CAP_BITS, ALGEBRAIC_PRECISION_CAP_BITS)
    }

    fn as_rational(&self) -> Option<Exact> {
        if self.terms.is_empty() {
            self.rad.as_rational()
        } else {
            None
        }
    }

    fn delayed(&self, delay: &Exact) -> Self {
        let rad = &self.rad + &RadicalSum::from_rational(delay.clone());
        Self::from_parts(rad, self.terms.clone())
    }

    fn exact_text(&self) -> Option<String> {
        self.terms.is_empty().then(|| self.rad.to_string())
    }

    /// The [`super::AlgebraicReport`] (readable text and structured expression) of a time
    /// with atoms, as JSON.
    fn description(&self) -> Option<serde_json::Value> {
        self.report()
            .algebraic
            .and_then(|a| serde_json::to_value(a).ok())
    }

    fn proven_equal(&self, other: &Self) -> bool {
        self == other || self.compare(other) == Some(Ordering::Equal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::time::atom::pow2;

    fn q(s: &str) -> Exact {
        crate::parse_exact(s).unwrap()
    }

    fn quartic() -> Vec<Exact> {
        // x⁴ − 4x² + 2 (Eisenstein at 2: irreducible), roots ±√(2 ± √2).
        ["2", "0", "-4", "0", "1"].iter().map(|s| q(s)).collect()
    }

    #[test]
    fn same_root_from_different_intervals_is_equal_and_hashes_equal() {
        let a = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
        let b = CertifiedTime::polynomial_root(&quartic(), &q("1.5"), &q("1.9")).unwrap();
        assert_eq!(a, b);
        // The same filter bounds (the doubles around the value), so they sort together.
        assert_eq!(a.bounds(), b.bounds());
        assert_eq!(a.bounds().1, a.bounds().0.next_up());
        let h = |t: &CertifiedTime| {
            let mut s = DefaultHasher::new();
            t.hash(&mut s);
            s.finish()
        };
        assert_eq!(h(&a), h(&b));
        // A different root of the same polynomial: same hash class, not equal, ordered.
        let c = CertifiedTime::polynomial_root(&quartic(), &q("0"), &q("1")).unwrap();
        assert_ne!(a, c);
        assert_eq!(a.compare(&c), Some(Ordering::Greater));
        // Delays on the same root compare exactly, with a tiny rational gap.
        let d = a.delayed(&q("1e-400"));
        assert_eq!(a.compare(&d), Some(Ordering::Less));
        assert_eq!(d.compare(&b.delayed(&q("1e-400"))), Some(Ordering::Equal));
    }

    #[test]
    fn root_atoms_are_refined_lazily_and_shared() {
        let a = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
        let b = a.clone();
        let _ = a.enclosure(600).unwrap();
        // The clone shares the refined interval.
        let (lo, hi) = match &b.terms[0].1 .0.kind {
            AtomKind::Root(r) => r.interval(),
            _ => unreachable!(),
        };
        assert!(&hi - &lo < pow2(-590));
    }

    #[test]
    fn depth_cap_is_an_error() {
        let mut t = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
        let mut err = None;
        for _ in 0..(MAX_EXPRESSION_DEPTH + 2) {
            match t.sqrt() {
                Ok(s) => t = s,
                Err(e) => {
                    err = Some(e);
                    break;
                }
            }
        }
        assert!(matches!(err, Some(TimeError::TooDeep { .. })));
    }
}
