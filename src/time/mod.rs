//! Times: when a term of a response arrives, in optical path length (c = 1).
//!
//! Every response is generic over its time type ([`Time`]):
//!
//! - [`Exact`] (a rational): every 1D time, and 2D times that happen to be rational.
//! - `f64`: float paths (fits, estimators), ordered by [`f64::total_cmp`] so that a NaN can
//!   never break a sort.
//! - [`CertifiedTime`]: the time of 2D transport. Exact where the value is a sum of square
//!   roots of rationals ([`RadicalSum`], canonical: mirror chains `n·|image − observer|` and
//!   their sums), and otherwise a certified enclosure refinable on demand, keeping its exact
//!   algebraic description (Snell refraction: a root of a quartic inside square roots). See
//!   [`certified`] for the soundness rules and caps, and [`radical`] for the canonical form.
//!
//! | module | contents |
//! |---|---|
//! | [`radical`] | [`RadicalSum`]: exact `Σ cᵢ√bᵢ`, canonical square-free form, exact sign |
//! | [`certified`] | [`CertifiedTime`]: radical part + atoms (roots, square roots, products) |
//! | (report) | [`CertifiedTimeReport`]: `{exact, lo, hi, algebraic}`, read back exactly |
//!
//! Enclosures come from [`crate::numerics::interval`] (outward-rounded `f64` and dyadic
//! intervals).
//!
//! A time type must decide order and equality *soundly*: two times merge only when they are
//! proven equal, and a time is put on one side of a bin edge only when it is proven to lie
//! there. [`Time::compare`] and [`Time::compare_rational`] return `None` when a time type
//! cannot decide (for enclosed algebraic times whose enclosures cannot be separated); the
//! consumers then keep the terms separate and count them, or book the weight into a stated
//! error bound, instead of guessing.

mod atom;
pub mod certified;
mod error;
mod factor;
mod poly;
pub mod radical;
mod report;
mod roots;

pub use certified::{CertifiedTime, ALGEBRAIC_PRECISION_CAP_BITS, MAX_EXPRESSION_DEPTH};
pub use error::TimeError;
pub use poly::MAX_POLYNOMIAL_DEGREE;
pub use radical::{RadicalSum, MAX_PRECISION_BITS, MAX_PRODUCT_TERMS, RADICAL_PRECISION_CAP_BITS};
pub use report::{
    AlgebraicReport, AtomReport, AtomTermReport, CertifiedTimeReport, ExpressionReport,
};

use crate::scalar::{exact_to_f64, format_exact, Exact};
use std::cmp::Ordering;
use std::fmt::Debug;

/// The time of a term: a number that can be ordered, compared with rational bin edges,
/// delayed by a rational amount and written out.
///
/// # Example
/// ```
/// use std::cmp::Ordering;
/// use tprf::time::Time;
/// use tprf::parse_exact as q;
/// let a = q("1/3").unwrap();
/// assert_eq!(a.compare(&q("1/2").unwrap()), Some(Ordering::Less));
/// assert_eq!(a.compare_rational(&q("1/3").unwrap()), Some(Ordering::Equal));
/// assert_eq!(a.delayed(&q("2/3").unwrap()), q("1").unwrap());
/// assert_eq!(a.exact_text().as_deref(), Some("1/3"));
/// assert_eq!(0.5f64.compare(&f64::NAN), Some(Ordering::Less)); // total order on f64
/// ```
pub trait Time: Clone + Debug + PartialEq + Send + Sync + 'static {
    /// What kind of time this is, as written in reports: `"rational"`, `"f64"`, ….
    const KIND: &'static str;

    /// Whether every value of this type is known exactly (no rounding, no enclosure).
    const EXACT: bool;

    /// The nearest `f64` (correctly rounded where the value is known exactly).
    fn nearest_f64(&self) -> f64;

    /// Bounds `lo ≤ value ≤ hi` in `f64`, rounded outwards.
    fn bounds(&self) -> (f64, f64);

    /// The order of two times, decided soundly; `None` only when the two could not be
    /// separated and are not proven equal.
    fn compare(&self, other: &Self) -> Option<Ordering>;

    /// A cheap total order used to sort terms before [`Time::compare`] settles neighbours.
    /// It agrees with `compare` wherever the enclosures of the two times are disjoint.
    fn sort_cmp(&self, other: &Self) -> Ordering;

    /// The position of this time relative to a rational (a bin edge or a horizon), decided
    /// soundly; `None` when it cannot be decided.
    fn compare_rational(&self, x: &Exact) -> Option<Ordering>;

    /// The time as an exact rational, when it is one.
    fn as_rational(&self) -> Option<Exact>;

    /// This time delayed by a rational amount.
    fn delayed(&self, delay: &Exact) -> Self;

    /// The exact value as text (`"3/2"`, or a radical form for certified times), or `None`
    /// when the value is known only through an enclosure or as a float.
    fn exact_text(&self) -> Option<String>;

    /// The exact algebraic description of a time known only through an enclosure (the
    /// polynomial and isolating interval of a root, …), for reports; `None` by default.
    fn description(&self) -> Option<serde_json::Value> {
        None
    }

    /// Whether the two times are proven equal.
    fn proven_equal(&self, other: &Self) -> bool {
        self.compare(other) == Some(Ordering::Equal)
    }
}

impl Time for Exact {
    const KIND: &'static str = "rational";
    const EXACT: bool = true;

    fn nearest_f64(&self) -> f64 {
        exact_to_f64(self)
    }

    fn bounds(&self) -> (f64, f64) {
        let x = exact_to_f64(self);
        let r = Exact::from_float(x);
        match r.map(|r| r.cmp(self)) {
            Some(Ordering::Equal) => (x, x),
            Some(Ordering::Less) => (x, x.next_up()),
            Some(Ordering::Greater) => (x.next_down(), x),
            None => (x.next_down(), x.next_up()),
        }
    }

    fn compare(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }

    fn sort_cmp(&self, other: &Self) -> Ordering {
        self.cmp(other)
    }

    fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
        Some(self.cmp(x))
    }

    fn as_rational(&self) -> Option<Exact> {
        Some(self.clone())
    }

    fn delayed(&self, delay: &Exact) -> Self {
        self + delay
    }

    fn exact_text(&self) -> Option<String> {
        Some(format_exact(self))
    }
}

impl Time for f64 {
    const KIND: &'static str = "f64";
    const EXACT: bool = false;

    fn nearest_f64(&self) -> f64 {
        *self
    }

    fn bounds(&self) -> (f64, f64) {
        (*self, *self)
    }

    fn compare(&self, other: &Self) -> Option<Ordering> {
        // −0 and +0 are the same time; NaNs (which a checked train never holds) fall back to
        // the total order so that nothing can panic.
        Some(
            self.partial_cmp(other)
                .unwrap_or_else(|| self.total_cmp(other)),
        )
    }

    fn sort_cmp(&self, other: &Self) -> Ordering {
        self.total_cmp(other)
    }

    fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
        Exact::from_float(*self).map(|v| v.cmp(x))
    }

    fn as_rational(&self) -> Option<Exact> {
        Exact::from_float(*self)
    }

    fn delayed(&self, delay: &Exact) -> Self {
        self + exact_to_f64(delay)
    }

    fn exact_text(&self) -> Option<String> {
        None
    }
}
