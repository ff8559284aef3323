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
//!
//! # Caps
//! [`ALGEBRAIC_PRECISION_CAP_BITS`] (refinement of times with atoms),
//! [`RADICAL_PRECISION_CAP_BITS`] (radical signs), [`MAX_EXPRESSION_DEPTH`] (nesting of
//! square roots and products), [`MAX_POLYNOMIAL_DEGREE`] (root polynomials), and the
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
//! // A root of x⁴ − 4x² + 2 in [1, 2]: √(2 + √2) ≈ 1.8478, held as an enclosure.
//! let coeffs: Vec<_> = ["2", "0", "-4", "0", "1"].iter().map(|s| q(s).unwrap()).collect();
//! let r = CertifiedTime::polynomial_root(&coeffs, &q("1").unwrap(), &q("2").unwrap()).unwrap();
//! assert!(!r.is_exact());
//! assert_eq!(r.compare_rational(&q("1.8478").unwrap()), Some(Ordering::Greater));
//! assert_eq!(r.compare_rational(&q("1.8479").unwrap()), Some(Ordering::Less));
//! // r² − √2 = 2 exactly, but that is not structural: the comparison is reported undecided.
//! let two = r.mul(&r).unwrap() - CertifiedTime::sqrt_rational(&q("2").unwrap()).unwrap();
//! assert_eq!(two.compare_rational_with_caps(&q("2").unwrap(), 4096, 256), None);
//! // …while the same root minus itself cancels exactly.
//! assert_eq!((&r - &r).as_rational(), Some(q("0").unwrap()));
//! ```

use super::error::TimeError;
use super::poly::{simplest_rational, Poly, MAX_ISOLATION_DEPTH, MAX_POLYNOMIAL_DEGREE};
use super::radical::{RadicalSum, RADICAL_PRECISION_CAP_BITS};
use super::Time;
use crate::numerics::interval::{rational_to_f64, BigInterval, Dyadic, F64Interval, Rounding};
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

/// The highest precision, in bits, to which a time with atoms (roots, nested square roots,
/// products) is refined before a comparison is reported undecided (≈ 308 decimal digits).
pub const ALGEBRAIC_PRECISION_CAP_BITS: u64 = 1024;

/// The deepest nesting of square roots and products in a certified time.
pub const MAX_EXPRESSION_DEPTH: u32 = 64;

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

fn top(x: &Exact) -> i64 {
    if x.is_zero() {
        i64::MIN / 4
    } else {
        x.numer().bits() as i64 - x.denom().bits() as i64 + 1
    }
}

/// `2^e` as an exact rational.
fn pow2(e: i64) -> Exact {
    if e >= 0 {
        Exact::from_integer(BigInt::one() << e as u64)
    } else {
        Exact::new(BigInt::one(), BigInt::one() << e.unsigned_abs())
    }
}

// ---------------------------------------------------------------------------------------------
// Roots of polynomials
// ---------------------------------------------------------------------------------------------

struct PolyData {
    poly: Poly,
    sturm: Vec<Poly>,
}

#[derive(Clone)]
struct RootState {
    lo: Exact,
    hi: Exact,
    /// The sign of the polynomial at `lo` (never zero while `exact` is `None`).
    sign_lo: Ordering,
    /// Set when a bisection point hit the root exactly.
    exact: Option<Exact>,
}

struct RootCell {
    data: Arc<PolyData>,
    /// The isolating interval as given (after normalisation), for reports.
    initial: (Exact, Exact),
    state: Mutex<RootState>,
}

impl RootCell {
    fn interval(&self) -> (Exact, Exact) {
        let s = lock(&self.state);
        match &s.exact {
            Some(x) => (x.clone(), x.clone()),
            None => (s.lo.clone(), s.hi.clone()),
        }
    }

    /// Bisects until the interval is at most `width` wide (or `max_steps` steps).
    fn refine(&self, width: &Exact, max_steps: u64) {
        let mut s = lock(&self.state);
        let mut steps = 0u64;
        while s.exact.is_none() && &s.hi - &s.lo > *width && steps < max_steps {
            let w = &s.hi - &s.lo;
            let mid = (&s.lo + &s.hi) / Exact::from_integer(BigInt::from(2));
            // A short dyadic point within a quarter width of the midpoint.
            let bits = (top(&mid) - top(&w) + 4).max(2) as u64;
            let m = Dyadic::from_exact(&mid, bits, Rounding::Down).to_exact();
            let m = if m > s.lo && m < s.hi { m } else { mid };
            match self.data.poly.sign_at(&m) {
                Ordering::Equal => s.exact = Some(m),
                o if o == s.sign_lo => s.lo = m,
                _ => s.hi = m,
            }
            steps += 1;
        }
    }

    /// An enclosure whose width is about `2^-prec` relative to the root's magnitude.
    fn enclosure(&self, prec: u64) -> BigInterval {
        let (lo, hi) = self.interval();
        let t = top(&lo).max(top(&hi)).max(1);
        let width = pow2(t - prec as i64);
        if &hi - &lo > width {
            self.refine(&width, prec + MAX_ISOLATION_DEPTH as u64);
        }
        let (lo, hi) = self.interval();
        let wp = prec + 8;
        let l = Dyadic::from_exact(&lo, wp, Rounding::Down);
        let h = Dyadic::from_exact(&hi, wp, Rounding::Up);
        BigInterval::new(l.clone(), h).unwrap_or_else(|| BigInterval::point(l))
    }

    /// Whether two roots of the same polynomial are the same root: their isolating
    /// intervals intersect in an interval that holds a root.
    fn same_root(&self, other: &RootCell) -> bool {
        if self.data.poly != other.data.poly {
            return false;
        }
        let (l1, h1) = self.interval();
        let (l2, h2) = other.interval();
        let lo = if l1 > l2 { l1 } else { l2 };
        let hi = if h1 < h2 { h1 } else { h2 };
        lo <= hi && Poly::count_roots(&self.data.sturm, &lo, &hi) == 1
    }
}

// ---------------------------------------------------------------------------------------------
// Atoms
// ---------------------------------------------------------------------------------------------

enum AtomKind {
    Root(RootCell),
    Sqrt(CertifiedTime),
    Square(CertifiedTime),
    Product(CertifiedTime, CertifiedTime),
}

struct AtomNode {
    kind: AtomKind,
    hash: u64,
    depth: u32,
    /// The best enclosure computed so far and its precision.
    cache: Mutex<Option<(u64, BigInterval)>>,
}

#[derive(Clone)]
struct Atom(Arc<AtomNode>);

impl Atom {
    fn new(kind: AtomKind) -> Atom {
        let mut h = DefaultHasher::new();
        let depth = match &kind {
            AtomKind::Root(r) => {
                0u8.hash(&mut h);
                r.data.poly.hash(&mut h);
                1
            }
            AtomKind::Sqrt(x) => {
                1u8.hash(&mut h);
                x.structural_hash().hash(&mut h);
                x.depth() + 1
            }
            AtomKind::Square(x) => {
                2u8.hash(&mut h);
                x.structural_hash().hash(&mut h);
                x.depth() + 1
            }
            AtomKind::Product(x, y) => {
                3u8.hash(&mut h);
                let (a, b) = (x.structural_hash(), y.structural_hash());
                a.min(b).hash(&mut h);
                a.max(b).hash(&mut h);
                x.depth().max(y.depth()) + 1
            }
        };
        Atom(Arc::new(AtomNode {
            kind,
            hash: h.finish(),
            depth,
            cache: Mutex::new(None),
        }))
    }

    fn same(&self, other: &Atom) -> bool {
        if Arc::ptr_eq(&self.0, &other.0) {
            return true;
        }
        if self.0.hash != other.0.hash {
            return false;
        }
        match (&self.0.kind, &other.0.kind) {
            (AtomKind::Root(a), AtomKind::Root(b)) => a.same_root(b),
            (AtomKind::Sqrt(a), AtomKind::Sqrt(b)) => a == b,
            (AtomKind::Square(a), AtomKind::Square(b)) => a == b,
            (AtomKind::Product(a1, b1), AtomKind::Product(a2, b2)) => {
                (a1 == a2 && b1 == b2) || (a1 == b2 && b1 == a2)
            }
            _ => false,
        }
    }

    fn enclosure(&self, prec: u64) -> Result<BigInterval, TimeError> {
        if let Some((p, iv)) = lock(&self.0.cache).as_ref() {
            if *p >= prec {
                return Ok(iv.clone());
            }
        }
        let iv = match &self.0.kind {
            AtomKind::Root(r) => r.enclosure(prec),
            AtomKind::Sqrt(x) => x.enclosure(prec + 4)?.sqrt(prec)?,
            AtomKind::Square(x) => x.enclosure(prec + 4)?.square(prec),
            AtomKind::Product(x, y) => x.enclosure(prec + 4)?.mul(&y.enclosure(prec + 4)?, prec),
        };
        let mut c = lock(&self.0.cache);
        if c.as_ref().is_none_or(|(p, _)| *p < prec) {
            *c = Some((prec, iv.clone()));
        }
        Ok(iv)
    }

    fn f64_bounds(&self) -> F64Interval {
        self.enclosure(64)
            .map(|e| e.to_f64_interval())
            .unwrap_or(F64Interval::ENTIRE)
    }

    fn text(&self) -> String {
        match &self.0.kind {
            AtomKind::Root(r) => format!(
                "root({}, [{}, {}])",
                r.data.poly.text(),
                format_exact(&r.initial.0),
                format_exact(&r.initial.1)
            ),
            AtomKind::Sqrt(x) => format!("sqrt({x})"),
            AtomKind::Square(x) => format!("({x})^2"),
            AtomKind::Product(x, y) => format!("({x})*({y})"),
        }
    }
}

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
        let mut bounds = rad.f64_bounds();
        for (c, a) in &terms {
            bounds = bounds + a.f64_bounds() * F64Interval::from_exact(c);
        }
        CertifiedTime {
            rad,
            terms,
            bounds,
            nearest: OnceLock::new(),
        }
    }

    fn from_atom(kind: AtomKind) -> Self {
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
    fn structural_hash(&self) -> u64 {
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
        let cap = algebraic_cap.max(64);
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
        cell.refine(&width, u64::MAX);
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

    /// The nearest `f64`, by refinement until both ends of the enclosure round alike.
    fn nearest_f64(&self) -> f64 {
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

/// A read-only view of an atom, for the report module.
pub(crate) struct AtomView<'a>(&'a Atom);

/// What an atom is, for reports.
pub(crate) enum AtomShape<'a> {
    Root {
        poly: &'a [BigInt],
        lo: &'a Exact,
        hi: &'a Exact,
    },
    Sqrt(&'a CertifiedTime),
    Square(&'a CertifiedTime),
    Product(&'a CertifiedTime, &'a CertifiedTime),
}

impl<'a> AtomView<'a> {
    pub(crate) fn shape(&self) -> AtomShape<'a> {
        match &self.0 .0.kind {
            AtomKind::Root(r) => AtomShape::Root {
                poly: r.data.poly.coefficients(),
                lo: &r.initial.0,
                hi: &r.initial.1,
            },
            AtomKind::Sqrt(x) => AtomShape::Sqrt(x),
            AtomKind::Square(x) => AtomShape::Square(x),
            AtomKind::Product(x, y) => AtomShape::Product(x, y),
        }
    }
}

/// √(a + b√c) = √x + sign(b)·√y when a² − b²c = s² is a rational square, with
/// x = (a + s)/2 and y = (a − s)/2.
fn denest(r: &RadicalSum) -> Option<RadicalSum> {
    if r.len() != 2 {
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

    fn to_f64(&self) -> f64 {
        *self.nearest.get_or_init(|| self.nearest_f64())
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
        if self.terms.is_empty() {
            return Self::from_radical(rad);
        }
        CertifiedTime {
            rad,
            terms: self.terms.clone(),
            bounds: self.bounds + F64Interval::from_exact(delay),
            nearest: OnceLock::new(),
        }
    }

    fn exact_text(&self) -> Option<String> {
        self.terms.is_empty().then(|| self.rad.to_string())
    }

    fn proven_equal(&self, other: &Self) -> bool {
        self == other || self.compare(other) == Some(Ordering::Equal)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
