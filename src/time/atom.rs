//! Atoms of certified times (crate-internal): polynomial roots in isolating intervals with
//! shared, lazily refined state; square roots; squares; products.

use super::certified::CertifiedTime;
use super::error::TimeError;
use super::poly::Poly;
use crate::numerics::interval::{BigInterval, Dyadic, F64Interval, Rounding};
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_traits::{One, Zero};
use std::cmp::Ordering;
use std::hash::{DefaultHasher, Hash, Hasher};
use std::sync::{Arc, Mutex, MutexGuard};

pub(super) fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    m.lock().unwrap_or_else(|e| e.into_inner())
}

pub(super) fn top(x: &Exact) -> i64 {
    if x.is_zero() {
        i64::MIN / 4
    } else {
        x.numer().bits() as i64 - x.denom().bits() as i64 + 1
    }
}

/// `2^e` as an exact rational.
pub(super) fn pow2(e: i64) -> Exact {
    if e >= 0 {
        Exact::from_integer(BigInt::one() << e as u64)
    } else {
        Exact::new(BigInt::one(), BigInt::one() << e.unsigned_abs())
    }
}

// ---------------------------------------------------------------------------------------------
// Roots of polynomials
// ---------------------------------------------------------------------------------------------

pub(super) struct PolyData {
    pub(super) poly: Poly,
    pub(super) sturm: Vec<Poly>,
}

#[derive(Clone)]
pub(super) struct RootState {
    pub(super) lo: Exact,
    pub(super) hi: Exact,
    /// The sign of the polynomial at `lo` (never zero while `exact` is `None`).
    pub(super) sign_lo: Ordering,
    /// Set when a bisection point hit the root exactly.
    pub(super) exact: Option<Exact>,
}

pub(super) struct RootCell {
    pub(super) data: Arc<PolyData>,
    /// The isolating interval as given (after normalisation), for reports.
    pub(super) initial: (Exact, Exact),
    pub(super) state: Mutex<RootState>,
}

/// Grid resolution (bits) below which root refinement bisects before Newton takes over.
const NEWTON_FROM_BITS: u64 = 64;
/// Bits given up per Newton step (room for the step's own error before verification).
const NEWTON_MARGIN_BITS: u64 = 8;

fn grid(m: &BigInt, k: u64) -> Exact {
    Exact::new(m.clone(), BigInt::one() << k)
}

/// Bisects the isolating interval on the grid of multiples of `2^-k` until it is one grid
/// step wide (or the root is hit exactly).
fn bisect_to(poly: &Poly, s: &mut RootState, k: u64) {
    if s.exact.is_some() {
        return;
    }
    let scale = Exact::from_integer(BigInt::one() << k);
    let mut a = (&s.lo * &scale).ceil().to_integer();
    let mut b = (&s.hi * &scale).floor().to_integer();
    if a > b {
        return; // already narrower than the grid
    }
    let sa = poly.sign_at_dyadic(&a, k);
    if sa == Ordering::Equal {
        s.exact = Some(grid(&a, k));
        return;
    }
    if sa != s.sign_lo {
        s.hi = grid(&a, k); // the root is in [lo, a·2^-k], narrower than 2^-k
        return;
    }
    let sb = poly.sign_at_dyadic(&b, k);
    if sb == Ordering::Equal {
        s.exact = Some(grid(&b, k));
        return;
    }
    if sb == s.sign_lo {
        s.lo = grid(&b, k); // the root is in [b·2^-k, hi]
        return;
    }
    while &b - &a > BigInt::one() {
        let m: BigInt = (&a + &b) >> 1u32;
        match poly.sign_at_dyadic(&m, k) {
            Ordering::Equal => {
                s.exact = Some(grid(&m, k));
                return;
            }
            o if o == s.sign_lo => a = m,
            _ => b = m,
        }
    }
    s.lo = grid(&a, k);
    s.hi = grid(&b, k);
}

/// One Newton step from the interval's midpoint, rounded to the grid `2^-k`; accepted (and
/// `true` returned) only when the signs at the grid neighbours `X ± 1` bracket the root
/// inside the current interval.
fn newton_step(poly: &Poly, s: &mut RootState, k: u64) -> bool {
    let j = k + 4;
    let mid = (&s.lo + &s.hi) / Exact::from_integer(BigInt::from(2));
    let m = (&mid * Exact::from_integer(BigInt::one() << j))
        .floor()
        .to_integer();
    // x = m − P(m)/P'(m) with m = M·2^-j: P(m)·2^(jd) = A, P'(m)·2^(j(d−1)) = B, so
    // x = (M·B − A)/(B·2^j) and X = round(x·2^k) = round((M·B − A)/(B·2^(j−k))).
    let a = poly.value_at_dyadic(&m, j);
    let b = poly.derivative_at_dyadic(&m, j);
    if b.is_zero() {
        return false;
    }
    let x = Exact::new(&m * &b - &a, &b << (j - k) as usize)
        .round()
        .to_integer();
    let (l, r) = (&x - 1, &x + 1);
    let (gl, gr) = (grid(&l, k), grid(&r, k));
    if gl < s.lo || gr > s.hi {
        return false;
    }
    let sl = poly.sign_at_dyadic(&l, k);
    let sr = poly.sign_at_dyadic(&r, k);
    if sl == Ordering::Equal {
        s.exact = Some(gl);
        return true;
    }
    if sr == Ordering::Equal {
        s.exact = Some(gr);
        return true;
    }
    if sl == s.sign_lo && sr != s.sign_lo {
        s.lo = gl;
        s.hi = gr;
        true
    } else {
        false
    }
}

impl RootCell {
    pub(super) fn interval(&self) -> (Exact, Exact) {
        let s = lock(&self.state);
        match &s.exact {
            Some(x) => (x.clone(), x.clone()),
            None => (s.lo.clone(), s.hi.clone()),
        }
    }

    /// Shrinks the isolating interval to at most `width`: integer bisection on a grid of
    /// `2^-64` first, then Newton steps that double the grid resolution, each accepted only
    /// when exact signs at the neighbouring grid points bracket the root (otherwise the step
    /// falls back to bisection). Every state is a proven isolating interval.
    pub(super) fn refine(&self, width: &Exact) {
        let mut s = lock(&self.state);
        if s.exact.is_some() || &s.hi - &s.lo <= *width {
            return;
        }
        let target = (4 - top(width)).max(1) as u64;
        let first = target.min(NEWTON_FROM_BITS.max((4 - top(&(&s.hi - &s.lo))).max(1) as u64));
        bisect_to(&self.data.poly, &mut s, first);
        let mut k = first;
        while s.exact.is_none() && k < target {
            let next = target.min(2 * k - NEWTON_MARGIN_BITS);
            if !newton_step(&self.data.poly, &mut s, next) {
                bisect_to(&self.data.poly, &mut s, next);
            }
            k = next;
        }
    }

    /// An enclosure whose width is about `2^-prec` relative to the root's magnitude.
    pub(super) fn enclosure(&self, prec: u64) -> BigInterval {
        let (lo, hi) = self.interval();
        let t = top(&lo).max(top(&hi)).max(1);
        let width = pow2(t - prec as i64);
        if &hi - &lo > width {
            self.refine(&width);
        }
        let (lo, hi) = self.interval();
        let wp = prec + 8;
        let l = Dyadic::from_exact(&lo, wp, Rounding::Down);
        let h = Dyadic::from_exact(&hi, wp, Rounding::Up);
        BigInterval::new(l.clone(), h).unwrap_or_else(|| BigInterval::point(l))
    }

    /// Whether two roots of the same polynomial are the same root: their isolating
    /// intervals intersect in an interval that holds a root.
    pub(super) fn same_root(&self, other: &RootCell) -> bool {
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

pub(super) enum AtomKind {
    Root(RootCell),
    Sqrt(CertifiedTime),
    Square(CertifiedTime),
    Product(CertifiedTime, CertifiedTime),
}

pub(super) struct AtomNode {
    pub(super) kind: AtomKind,
    pub(super) hash: u64,
    pub(super) depth: u32,
    /// The best enclosure computed so far and its precision.
    cache: Mutex<Option<(u64, BigInterval)>>,
}

#[derive(Clone)]
pub(super) struct Atom(pub(super) Arc<AtomNode>);

impl Atom {
    pub(super) fn new(kind: AtomKind) -> Atom {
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

    pub(super) fn same(&self, other: &Atom) -> bool {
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

    pub(super) fn enclosure(&self, prec: u64) -> Result<BigInterval, TimeError> {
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

    pub(super) fn f64_bounds(&self) -> F64Interval {
        self.enclosure(64)
            .map(|e| e.to_f64_interval())
            .unwrap_or(F64Interval::ENTIRE)
    }

    pub(super) fn text(&self) -> String {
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

/// A read-only view of an atom, for the report module.
pub(crate) struct AtomView<'a>(pub(super) &'a Atom);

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
