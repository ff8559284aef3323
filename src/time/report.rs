//! The serialisable report form of a certified time.
//!
//! ```json
//! { "exact": "3/2+1/4*sqrt(5)", "lo": 2.059016994374947, "hi": 2.0590169943749475 }
//! { "exact": null, "lo": 1.8477590650225735, "hi": 1.8477590650225737,
//!   "algebraic": { "text": "root(x^4-4*x^2+2, [1, 2])",
//!                  "expression": { "radical": "0", "terms": [ { "coefficient": "1",
//!                    "atom": { "kind": "root", "polynomial": ["2", "0", "-4", "0", "1"],
//!                              "lo": "1", "hi": "2" } } ] } } }
//! ```
//!
//! `lo` and `hi` are outward-rounded `f64` bounds (from a 128-bit enclosure). `exact` is the
//! radical form, or `null` for a time with atoms, whose exact algebraic description is then
//! in `algebraic`: a readable `text` and a structured `expression` (the radical part plus
//! rational multiples of atoms: polynomial roots with integer coefficients, lowest degree
//! first, and their isolating intervals; square roots; squares; products). Reading a report
//! back rebuilds the time from `exact` or `expression` (validating every root interval and
//! square-root argument) and checks that the stated bounds are consistent with it.

use super::atom::AtomShape;
use super::certified::CertifiedTime;
use super::{RadicalSum, Time, TimeError};
use crate::scalar::{format_exact, parse_exact, Exact};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// A certified time as written in reports.
///
/// # Example
/// ```
/// use tprf::time::{CertifiedTime, CertifiedTimeReport};
/// let t = CertifiedTime::sqrt_rational(&tprf::parse_exact("5/4").unwrap()).unwrap();
/// let r: CertifiedTimeReport = t.report();
/// assert_eq!(r.exact.as_deref(), Some("1/2*sqrt(5)"));
/// let (lo, hi) = (tprf::Exact::from_float(r.lo).unwrap(), tprf::Exact::from_float(r.hi).unwrap());
/// let five_quarters = tprf::parse_exact("5/4").unwrap();
/// assert!(&lo * &lo <= five_quarters && five_quarters <= &hi * &hi); // lo ≤ √5/2 ≤ hi
/// let json = serde_json::to_string(&t).unwrap();
/// let back: CertifiedTime = serde_json::from_str(&json).unwrap();
/// assert_eq!(back, t);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CertifiedTimeReport {
    /// The exact value as text (`"3/2+1/4*sqrt(5)"`), or `null` when the time has atoms.
    pub exact: Option<String>,
    /// A lower bound, rounded down to `f64`.
    pub lo: f64,
    /// An upper bound, rounded up to `f64`.
    pub hi: f64,
    /// The exact algebraic description of a time with atoms.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub algebraic: Option<AlgebraicReport>,
}

/// The algebraic description of a time with atoms.
///
/// # Example
/// ```
/// use tprf::time::CertifiedTime;
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
/// assert_eq!(r.report().algebraic.unwrap().text, "root(x^3-2, [1, 2])");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AlgebraicReport {
    /// A readable form, e.g. `"2*sqrt(1+(root(x^4-4*x^2+2, [1, 2]))^2)"`.
    pub text: String,
    /// The structured form, from which the time is rebuilt exactly.
    pub expression: ExpressionReport,
}

/// `radical + Σ coefficient·atom`.
///
/// # Example
/// ```
/// use tprf::time::{AtomReport, CertifiedTime};
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
/// let e = r.report().algebraic.unwrap().expression;
/// assert_eq!(e.radical, "0");
/// assert!(matches!(e.terms[0].atom, AtomReport::Root { .. }));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ExpressionReport {
    /// The exact radical part, as text.
    pub radical: String,
    /// The atoms with their rational coefficients.
    pub terms: Vec<AtomTermReport>,
}

/// One `coefficient·atom` of an [`ExpressionReport`].
///
/// # Example
/// ```
/// use tprf::time::CertifiedTime;
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
/// let t = r.scale(&q("3/2")).report().algebraic.unwrap().expression.terms[0].clone();
/// assert_eq!(t.coefficient, "3/2");
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct AtomTermReport {
    /// The rational coefficient, as text.
    pub coefficient: String,
    /// The atom.
    pub atom: AtomReport,
}

/// An atom of a certified time.
///
/// # Example
/// ```
/// use tprf::time::{AtomReport, CertifiedTime};
/// let q = |s: &str| tprf::parse_exact(s).unwrap();
/// let r = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2")).unwrap();
/// match &r.report().algebraic.unwrap().expression.terms[0].atom {
///     AtomReport::Root { polynomial, lo, hi } => {
///         assert_eq!(polynomial, &["-2", "0", "0", "1"]);
///         assert_eq!((lo.as_str(), hi.as_str()), ("1", "2"));
///     }
///     _ => unreachable!(),
/// }
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum AtomReport {
    /// The unique root of `Σ polynomial[i]·xⁱ` (integers) in `[lo, hi]`.
    Root {
        /// Integer coefficients, lowest degree first (square-free, primitive).
        polynomial: Vec<String>,
        /// The isolating interval's lower end (a rational, as text).
        lo: String,
        /// The isolating interval's upper end.
        hi: String,
    },
    /// The square root of a positive value.
    Sqrt {
        /// The argument.
        of: Box<ExpressionReport>,
    },
    /// The square of a value.
    Square {
        /// The argument.
        of: Box<ExpressionReport>,
    },
    /// The product of two values.
    Product {
        /// The first factor.
        left: Box<ExpressionReport>,
        /// The second factor.
        right: Box<ExpressionReport>,
    },
}

fn expression(t: &CertifiedTime) -> ExpressionReport {
    ExpressionReport {
        radical: t.radical_part().to_string(),
        terms: t
            .terms_for_report()
            .into_iter()
            .map(|(c, a)| AtomTermReport {
                coefficient: format_exact(&c),
                atom: match a.shape() {
                    AtomShape::Root { poly, lo, hi } => AtomReport::Root {
                        polynomial: poly.iter().map(|c| c.to_string()).collect(),
                        lo: format_exact(lo),
                        hi: format_exact(hi),
                    },
                    AtomShape::Sqrt(x) => AtomReport::Sqrt {
                        of: Box::new(expression(x)),
                    },
                    AtomShape::Square(x) => AtomReport::Square {
                        of: Box::new(expression(x)),
                    },
                    AtomShape::Product(x, y) => AtomReport::Product {
                        left: Box::new(expression(x)),
                        right: Box::new(expression(y)),
                    },
                },
            })
            .collect(),
    }
}

fn rational(text: &str, field: &str) -> Result<Exact, TimeError> {
    parse_exact(text).map_err(|e| TimeError::Report {
        why: format!("{field} = \"{text}\" is not a rational ({})", e.why),
    })
}

fn build(e: &ExpressionReport, depth: u32) -> Result<CertifiedTime, TimeError> {
    if depth > super::certified::MAX_EXPRESSION_DEPTH {
        return Err(TimeError::TooDeep {
            depth,
            limit: super::certified::MAX_EXPRESSION_DEPTH,
        });
    }
    let rad: RadicalSum = e.radical.parse()?;
    let mut t = CertifiedTime::from_radical(rad);
    for term in &e.terms {
        let c = rational(&term.coefficient, "coefficient")?;
        let atom = match &term.atom {
            AtomReport::Root { polynomial, lo, hi } => {
                let coeffs = polynomial
                    .iter()
                    .map(|s| rational(s, "polynomial coefficient"))
                    .collect::<Result<Vec<_>, _>>()?;
                CertifiedTime::polynomial_root(&coeffs, &rational(lo, "lo")?, &rational(hi, "hi")?)?
            }
            AtomReport::Sqrt { of } => build(of, depth + 1)?.sqrt()?,
            AtomReport::Square { of } => {
                let x = build(of, depth + 1)?;
                x.mul(&x)?
            }
            AtomReport::Product { left, right } => {
                build(left, depth + 1)?.mul(&build(right, depth + 1)?)?
            }
        };
        t = &t + &atom.scale(&c);
    }
    Ok(t)
}

impl CertifiedTime {
    /// The report form: exact text or `null`, outward `f64` bounds from a 128-bit
    /// enclosure, and the algebraic description of a time with atoms.
    ///
    /// # Example
    /// ```
    /// use tprf::time::CertifiedTime;
    /// let t = CertifiedTime::rational(tprf::parse_exact("3/2").unwrap());
    /// let r = t.report();
    /// assert_eq!((r.exact.as_deref(), r.lo, r.hi), (Some("3/2"), 1.5, 1.5));
    /// assert!(r.algebraic.is_none());
    /// ```
    pub fn report(&self) -> CertifiedTimeReport {
        let b = self.f64_bounds();
        let (lo, hi) = match self.enclosure(128) {
            Ok(e) => {
                let (l, h) = e.to_f64_bounds();
                (l.max(b.lo()), h.min(b.hi()))
            }
            Err(_) => (b.lo(), b.hi()),
        };
        CertifiedTimeReport {
            exact: self.exact_text(),
            lo,
            hi,
            algebraic: (!self.is_exact()).then(|| AlgebraicReport {
                text: self.to_string(),
                expression: expression(self),
            }),
        }
    }

    /// Rebuilds a time from its report (see [`CertifiedTimeReport`]); an error when the
    /// report is inconsistent (no value, a bad root interval, bounds that exclude the value).
    ///
    /// # Example
    /// ```
    /// use tprf::time::{CertifiedTime, CertifiedTimeReport};
    /// let r = CertifiedTimeReport { exact: Some("sqrt(2)".into()), lo: 1.0, hi: 2.0, algebraic: None };
    /// assert!(CertifiedTime::from_report(&r).is_ok());
    /// let bad = CertifiedTimeReport { exact: Some("sqrt(2)".into()), lo: 1.5, hi: 2.0, algebraic: None };
    /// assert!(CertifiedTime::from_report(&bad).is_err());
    /// ```
    pub fn from_report(r: &CertifiedTimeReport) -> Result<CertifiedTime, TimeError> {
        let t = match (&r.exact, &r.algebraic) {
            (Some(text), None) => CertifiedTime::from_radical(text.parse()?),
            (None, Some(a)) => build(&a.expression, 0)?,
            (Some(_), Some(_)) => {
                return Err(TimeError::Report {
                    why: "both \"exact\" and \"algebraic\" are given; an exact time has no algebraic part".into(),
                })
            }
            (None, None) => {
                return Err(TimeError::Report {
                    why: "neither \"exact\" nor \"algebraic\" is given: an enclosure alone cannot be read back as a certified time".into(),
                })
            }
        };
        if r.lo.is_nan() || r.hi.is_nan() || r.lo > r.hi {
            return Err(TimeError::Report {
                why: format!(
                    "bounds lo = {}, hi = {} do not form an interval",
                    r.lo, r.hi
                ),
            });
        }
        if let Some(lo) = Exact::from_float(r.lo) {
            if t.compare_rational(&lo) == Some(Ordering::Less) {
                return Err(TimeError::Report {
                    why: format!("lo = {} is above the value {}", r.lo, t),
                });
            }
        }
        if let Some(hi) = Exact::from_float(r.hi) {
            if t.compare_rational(&hi) == Some(Ordering::Greater) {
                return Err(TimeError::Report {
                    why: format!("hi = {} is below the value {}", r.hi, t),
                });
            }
        }
        Ok(t)
    }
}

impl From<CertifiedTime> for CertifiedTimeReport {
    fn from(t: CertifiedTime) -> Self {
        t.report()
    }
}

impl TryFrom<CertifiedTimeReport> for CertifiedTime {
    type Error = TimeError;
    fn try_from(r: CertifiedTimeReport) -> Result<Self, TimeError> {
        CertifiedTime::from_report(&r)
    }
}
