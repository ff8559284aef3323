//! Index models (constant, table, Cauchy, Sellmeier) and wavelength-dependent values: the
//! phase index n(λ) and group index n_g = n − λ·dn/dλ of a medium.

use super::SpectralError;
use crate::scalar::{exact_to_f64, format_exact, serde_exact, Exact};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};

/// One point of a table over wavelength.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TablePoint {
    /// The wavelength in nm.
    #[serde(with = "serde_exact")]
    pub wavelength: Exact,
    /// The value there.
    #[serde(with = "serde_exact")]
    pub value: Exact,
}

impl TablePoint {
    /// A point (λ, value).
    pub fn new(wavelength: Exact, value: Exact) -> Self {
        Self { wavelength, value }
    }
}

/// One Sellmeier term Bᵢ λ²/(λ² − Cᵢ), with Cᵢ in µm².
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SellmeierTerm {
    /// The oscillator strength Bᵢ (dimensionless).
    #[serde(with = "crate::scalar::serde_f64")]
    pub b: f64,
    /// The resonance Cᵢ = λᵢ² in µm².
    #[serde(with = "crate::scalar::serde_f64")]
    pub c: f64,
}

/// How a medium's refractive index depends on the wavelength.
///
/// In JSON: `{"model": "constant", "n": "3/2"}`, `{"model": "table", "points":
/// [{"wavelength": 400, "value": "1.53"}, …]}`, `{"model": "cauchy", "a": "1.5", "b": 4200,
/// "c": 0}` or `{"model": "sellmeier", "terms": [{"b": 1.0396, "c": 0.0060}, …]}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum IndexModel {
    /// n(λ) = n, so n_g = n.
    Constant {
        /// The index.
        #[serde(with = "serde_exact")]
        n: Exact,
    },
    /// A table of (λ, n), strictly increasing in λ, interpolated by a piecewise cubic
    /// Hermite curve whose node slopes are the three-point (parabolic) finite differences,
    /// one-sided at the two ends (with two points: the straight line). The curve is C¹, so
    /// n_g is continuous; it is exact in rationals. Wavelengths outside the table are errors.
    Table {
        /// The points, strictly increasing in wavelength.
        points: Vec<TablePoint>,
    },
    /// Cauchy: n = A + B/λ² + C/λ⁴, so n_g = A + 3B/λ² + 5C/λ⁴ (λ in nm, B in nm², C in
    /// nm⁴). Exact at rational λ.
    Cauchy {
        /// A.
        #[serde(with = "serde_exact")]
        a: Exact,
        /// B in nm².
        #[serde(with = "serde_exact", default = "Exact::zero")]
        b: Exact,
        /// C in nm⁴.
        #[serde(with = "serde_exact", default = "Exact::zero")]
        c: Exact,
    },
    /// Sellmeier: n² = 1 + Σ Bᵢ λ²/(λ² − Cᵢ), λ in µm; evaluated in `f64`.
    Sellmeier {
        /// The terms.
        terms: Vec<SellmeierTerm>,
    },
}

impl Default for IndexModel {
    fn default() -> Self {
        IndexModel::constant(Exact::one())
    }
}

/// The phase and group index of a medium at one wavelength.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Dispersion {
    /// The phase index n (Fresnel coefficients use it).
    pub n: Exact,
    /// The group index n_g = n − λ dn/dλ (delays use it).
    pub n_g: Exact,
    /// Whether n and n_g are the exact values of the model (false: `f64` evaluation).
    pub exact: bool,
}

impl IndexModel {
    /// A constant index.
    pub fn constant(n: Exact) -> Self {
        IndexModel::Constant { n }
    }

    /// A Cauchy model A + B/λ² + C/λ⁴ (λ in nm).
    pub fn cauchy(a: Exact, b: Exact, c: Exact) -> Self {
        IndexModel::Cauchy { a, b, c }
    }

    /// A table of (λ, n) points.
    pub fn table(points: Vec<TablePoint>) -> Self {
        IndexModel::Table { points }
    }

    /// Checks the model itself (tables strictly increasing with positive wavelengths,
    /// finite Sellmeier terms). `field` names it in errors.
    pub fn validate(&self, field: &str) -> Result<(), SpectralError> {
        match self {
            IndexModel::Table { points } => check_table(field, points),
            IndexModel::Sellmeier { terms } => {
                for (i, t) in terms.iter().enumerate() {
                    if !t.b.is_finite() || !t.c.is_finite() {
                        return Err(SpectralError::BadModel {
                            field: format!("{field}.terms[{i}]"),
                            message: format!("b = {}, c = {} must be finite", t.b, t.c),
                        });
                    }
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// The phase index n and group index n_g at `wavelength` (nm), checked: n > 0 and
    /// n_g ≥ 1 (a group index below 1 would carry energy faster than light).
    ///
    /// # Example
    /// ```
    /// use tprf::{parse_exact as q};
    /// use tprf::line::spectral::IndexModel;
    /// let glass = IndexModel::cauchy(q("3/2")?, q("4500")?, q("0")?);
    /// let d = glass.at("m", &q("500")?).unwrap();
    /// assert_eq!((d.n, d.n_g), (q("759/500")?, q("777/500")?)); // A + B/λ², A + 3B/λ²
    /// assert!(IndexModel::cauchy(q("1")?, q("-1e6")?, q("0")?).at("m", &q("500")?).is_err()); // n ≤ 0
    /// # Ok::<(), tprf::scalar::ParseRationalError>(())
    /// ```
    pub fn at(&self, field: &str, wavelength: &Exact) -> Result<Dispersion, SpectralError> {
        check_wavelength(field, wavelength)?;
        let d = match self {
            IndexModel::Constant { n } => Dispersion {
                n: n.clone(),
                n_g: n.clone(),
                exact: true,
            },
            IndexModel::Cauchy { a, b, c } => {
                let inv2 = Exact::one() / (wavelength.clone() * wavelength.clone());
                let inv4 = inv2.clone() * inv2.clone();
                Dispersion {
                    n: a.clone() + b.clone() * inv2.clone() + c.clone() * inv4.clone(),
                    n_g: a.clone()
                        + Exact::from_integer(3.into()) * b.clone() * inv2
                        + Exact::from_integer(5.into()) * c.clone() * inv4,
                    exact: true,
                }
            }
            IndexModel::Table { points } => {
                let (n, slope) = hermite(field, points, wavelength)?;
                Dispersion {
                    n_g: n.clone() - wavelength.clone() * slope,
                    n,
                    exact: true,
                }
            }
            IndexModel::Sellmeier { terms } => sellmeier(field, terms, wavelength)?,
        };
        if !d.n.is_positive() {
            return Err(SpectralError::NonPositiveIndex {
                field: field.to_string(),
                wavelength: format_exact(wavelength),
                value: format_exact(&d.n),
            });
        }
        if d.n_g < Exact::one() {
            return Err(SpectralError::GroupIndexBelowOne {
                field: field.to_string(),
                wavelength: format_exact(wavelength),
                value: format_exact(&d.n_g),
            });
        }
        Ok(d)
    }
}

pub(super) fn check_wavelength(field: &str, wavelength: &Exact) -> Result<(), SpectralError> {
    if !wavelength.is_positive() {
        return Err(SpectralError::NonPositiveWavelength {
            field: field.to_string(),
            value: format_exact(wavelength),
        });
    }
    Ok(())
}

pub(super) fn check_table(field: &str, points: &[TablePoint]) -> Result<(), SpectralError> {
    if points.is_empty() {
        return Err(SpectralError::BadModel {
            field: format!("{field}.points"),
            message: "a table needs at least one point".into(),
        });
    }
    for (i, p) in points.iter().enumerate() {
        check_wavelength(&format!("{field}.points[{i}].wavelength"), &p.wavelength)?;
        if i > 0 && p.wavelength <= points[i - 1].wavelength {
            return Err(SpectralError::TableNotIncreasing {
                field: format!("{field}.points[{i}].wavelength"),
                value: format_exact(&p.wavelength),
                previous: format_exact(&points[i - 1].wavelength),
            });
        }
    }
    Ok(())
}

fn outside(field: &str, points: &[TablePoint], wavelength: &Exact) -> SpectralError {
    SpectralError::OutsideTable {
        field: field.to_string(),
        wavelength: format_exact(wavelength),
        lo: format_exact(&points[0].wavelength),
        hi: format_exact(&points[points.len() - 1].wavelength),
    }
}

/// The segment k with points[k].λ ≤ λ ≤ points[k+1].λ (k = 0 for a one-point table at it).
fn segment(field: &str, points: &[TablePoint], wavelength: &Exact) -> Result<usize, SpectralError> {
    let n = points.len();
    if *wavelength < points[0].wavelength || *wavelength > points[n - 1].wavelength {
        return Err(outside(field, points, wavelength));
    }
    if n == 1 {
        return Ok(0);
    }
    Ok((0..n - 1)
        .find(|&k| *wavelength <= points[k + 1].wavelength)
        .unwrap_or(n - 2))
}

/// Piecewise-linear interpolation (for coefficient tables).
fn linear(field: &str, points: &[TablePoint], wavelength: &Exact) -> Result<Exact, SpectralError> {
    let k = segment(field, points, wavelength)?;
    if points.len() == 1 {
        return Ok(points[0].value.clone());
    }
    let (a, b) = (&points[k], &points[k + 1]);
    let t = (wavelength.clone() - &a.wavelength) / (b.wavelength.clone() - &a.wavelength);
    Ok(a.value.clone() + t * (b.value.clone() - &a.value))
}

/// The cubic Hermite value and slope dn/dλ.
fn hermite(
    field: &str,
    points: &[TablePoint],
    wavelength: &Exact,
) -> Result<(Exact, Exact), SpectralError> {
    let k = segment(field, points, wavelength)?;
    let n = points.len();
    if n == 1 {
        return Ok((points[0].value.clone(), Exact::zero()));
    }
    let secant = |i: usize| {
        (points[i + 1].value.clone() - &points[i].value)
            / (points[i + 1].wavelength.clone() - &points[i].wavelength)
    };
    let width = |i: usize| points[i + 1].wavelength.clone() - &points[i].wavelength;
    let slope = |i: usize| -> Exact {
        if i == 0 {
            secant(0)
        } else if i == n - 1 {
            secant(n - 2)
        } else {
            let (h0, h1) = (width(i - 1), width(i));
            (secant(i - 1) * h1.clone() + secant(i) * h0.clone()) / (h0 + h1)
        }
    };
    let h = width(k);
    let t = (wavelength.clone() - &points[k].wavelength) / h.clone();
    let (y0, y1) = (points[k].value.clone(), points[k + 1].value.clone());
    let (m0, m1) = (slope(k) * h.clone(), slope(k + 1) * h.clone());
    let c = |v: i64| Exact::from_integer(v.into());
    let t2 = t.clone() * t.clone();
    let t3 = t2.clone() * t.clone();
    let value = (c(2) * t3.clone() - c(3) * t2.clone() + c(1)) * y0.clone()
        + (t3.clone() - c(2) * t2.clone() + t.clone()) * m0.clone()
        + (c(3) * t2.clone() - c(2) * t3.clone()) * y1.clone()
        + (t3 - t2.clone()) * m1.clone();
    let derivative = ((c(6) * t2.clone() - c(6) * t.clone()) * (y0 - y1.clone())
        + (c(3) * t2.clone() - c(4) * t.clone() + c(1)) * m0
        + (c(3) * t2 - c(2) * t) * m1)
        / h;
    Ok((value, derivative))
}

fn sellmeier(
    field: &str,
    terms: &[SellmeierTerm],
    wavelength: &Exact,
) -> Result<Dispersion, SpectralError> {
    let l = exact_to_f64(wavelength) / 1000.0; // µm
    let l2 = l * l;
    let mut n2 = 1.0;
    let mut s = 0.0; // Σ Bᵢ Cᵢ / (λ² − Cᵢ)²
    for t in terms {
        let d = l2 - t.c;
        if d == 0.0 || !d.is_finite() {
            return Err(SpectralError::BadModel {
                field: field.to_string(),
                message: format!(
                    "at {} nm, λ² = {l2} µm² is at the resonance c = {} µm², where the Sellmeier index is infinite",
                    format_exact(wavelength),
                    t.c
                ),
            });
        }
        n2 += t.b * l2 / d;
        s += t.b * t.c / (d * d);
    }
    if !(n2 > 0.0 && n2.is_finite()) {
        return Err(SpectralError::NonPositiveIndex {
            field: field.to_string(),
            wavelength: format_exact(wavelength),
            value: format!("sqrt({n2})"),
        });
    }
    let n = n2.sqrt();
    // dn/dλ = −λ Σ BᵢCᵢ/(λ² − Cᵢ)² / n, so n_g = n + λ² Σ BᵢCᵢ/(λ² − Cᵢ)² / n.
    let n_g = n + l2 * s / n;
    Ok(Dispersion {
        n: Exact::from_float(n).unwrap_or_else(Exact::zero),
        n_g: Exact::from_float(n_g).unwrap_or_else(Exact::zero),
        exact: false,
    })
}

/// A value that may depend on the wavelength: a transmittance, reflectance, ….
///
/// In JSON: a number (a constant) or `{"table": [{"wavelength": 400, "value": "0.9"}, …]}`,
/// interpolated linearly between points (so a value in [0, 1] stays in [0, 1]); wavelengths
/// outside the table are errors.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SpectralValue {
    /// The same at every wavelength.
    Constant(#[serde(with = "serde_exact")] Exact),
    /// Linear interpolation in a table.
    Table {
        /// The points, strictly increasing in wavelength.
        table: Vec<TablePoint>,
    },
}

impl SpectralValue {
    /// Its value at `wavelength`.
    pub fn at(&self, field: &str, wavelength: &Exact) -> Result<Exact, SpectralError> {
        match self {
            SpectralValue::Constant(x) => Ok(x.clone()),
            SpectralValue::Table { table } => linear(field, table, wavelength),
        }
    }

    pub(super) fn validate(&self, field: &str) -> Result<(), SpectralError> {
        match self {
            SpectralValue::Constant(_) => Ok(()),
            SpectralValue::Table { table } => check_table(field, table),
        }
    }
}

impl From<Exact> for SpectralValue {
    fn from(x: Exact) -> Self {
        SpectralValue::Constant(x)
    }
}
