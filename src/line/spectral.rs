//! Spectral 1D worlds: media whose index (and absorption), and interfaces whose coefficients,
//! depend on the wavelength; a render over a list of wavelengths gives one train per
//! wavelength and observer.
//!
//! **Physics.** A pulse's energy travels at the group velocity c/n_g, with the group index
//! n_g = n − λ·dn/dλ. So a medium crossing of length d takes time **n_g·d**, while the
//! normal-incidence Fresnel coefficients R = ((n1 − n2)/(n1 + n2))², T = 1 − R use the
//! **phase index n** (REFERENCE.md §9).
//!
//! **How it is computed.** At each wavelength λ the spectral world is resolved into an
//! ordinary [`World`] with the same positions, emitters and observers: each medium's index
//! is its group index n_g(λ) (the engine only uses the index for delays), each Fresnel
//! interface becomes a partial interface with the Fresnel coefficients of the phase indices
//! n(λ) on its two sides, and wavelength-dependent transmittances and coefficients are
//! evaluated at λ. The exact static engine ([`crate::line::render`]) then renders it.
//!
//! **Exactness.** Constant indices, tables and Cauchy models at rational wavelengths give
//! rational n and n_g, so the trains are exact. Sellmeier models involve a square root: they
//! are evaluated in `f64`, and the resulting n and n_g are taken as the exact binary values
//! of those doubles (the transport after that is exact; the index itself carries the `f64`
//! rounding, about 1e-16 relative). [`Dispersion::exact`] says which.
//!
//! **Units.** Wavelengths are in nanometres. Cauchy coefficients: A (dimensionless), B in
//! nm², C in nm⁴. Sellmeier coefficients follow the usual glass catalogues: Bᵢ
//! dimensionless and Cᵢ in µm² (λ is converted to µm inside).
//!
//! # Example
//! A glass slab of Cauchy glass (A = 3/2, B = 4500 nm²) 1 unit thick: at 500 nm, n = 759/500
//! and n_g = 777/500, so the direct light arrives after 1/2 + 777/500 + 1/2.
//! ```
//! use tprf::{Budget, Exact, parse_exact as q};
//! use tprf::line::spectral::{render_spectral, IndexModel, SpectralWorldSpec, SpectralInterface, SpectralMedium};
//! use tprf::line::{Emitter, Observer};
//! let spec = SpectralWorldSpec::new("slab")
//!     .interface(SpectralInterface::virtual_at(q("-1")?))
//!     .interface(SpectralInterface::fresnel(q("0")?))
//!     .interface(SpectralInterface::fresnel(q("1")?))
//!     .interface(SpectralInterface::virtual_at(q("2")?))
//!     .medium(SpectralMedium::vacuum())
//!     .medium(SpectralMedium::new(IndexModel::cauchy(q("3/2")?, q("4500")?, q("0")?)))
//!     .medium(SpectralMedium::vacuum())
//!     .emitter(Emitter::new(q("-1/2")?, q("0")?, q("1")?))
//!     .observer(Observer::new("o", q("3/2")?, q("1")?, q("0")?));
//! let world = spec.build().unwrap();
//! let r = render_spectral::<Exact>(&world, &[q("500")?], &Budget::new().with_max_bounces(2)).unwrap();
//! let train = r.renders[0].tprfs[0].terms.train();
//! assert_eq!(train.terms()[0].time, q("1277/500")?);
//! # Ok::<(), tprf::scalar::ParseRationalError>(())
//! ```

use crate::line::world::{
    fresnel_normal, Coefficients, Emitter, Interface, InterfaceKind, Medium, Observer, World,
    WorldError, WorldSpec,
};
use crate::scalar::{exact_to_f64, format_exact, parse_exact, serde_exact, Exact, Scalar};
use crate::transport::{check_budget, Budget, Render, TransportError};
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

fn check_wavelength(field: &str, wavelength: &Exact) -> Result<(), SpectralError> {
    if !wavelength.is_positive() {
        return Err(SpectralError::NonPositiveWavelength {
            field: field.to_string(),
            value: format_exact(wavelength),
        });
    }
    Ok(())
}

fn check_table(field: &str, points: &[TablePoint]) -> Result<(), SpectralError> {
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

    fn validate(&self, field: &str) -> Result<(), SpectralError> {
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

/// Wavelength-dependent reflectance and transmittance for light from one side.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectralCoefficients {
    /// R(λ).
    pub reflectance: SpectralValue,
    /// T(λ).
    pub transmittance: SpectralValue,
}

/// The kind of a spectral interface (as [`InterfaceKind`], with spectral coefficients).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpectralKind {
    /// Given coefficients, possibly wavelength-dependent.
    Partial,
    /// Fresnel from the phase indices on both sides at each wavelength.
    Fresnel,
    /// S = identity.
    Virtual,
    /// S = 0.
    Boundary,
}

/// An interface of a spectral world.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectralInterface {
    /// Its position.
    #[serde(with = "serde_exact")]
    pub position: Exact,
    /// Its kind.
    #[serde(rename = "type")]
    pub kind: SpectralKind,
    /// For light from the left (partial interfaces).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_left: Option<SpectralCoefficients>,
    /// For light from the right (partial interfaces; defaults to `from_left`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub from_right: Option<SpectralCoefficients>,
}

impl SpectralInterface {
    fn of(position: Exact, kind: SpectralKind) -> Self {
        Self {
            position,
            kind,
            from_left: None,
            from_right: None,
        }
    }

    /// A Fresnel interface.
    pub fn fresnel(position: Exact) -> Self {
        Self::of(position, SpectralKind::Fresnel)
    }

    /// A virtual interface.
    pub fn virtual_at(position: Exact) -> Self {
        Self::of(position, SpectralKind::Virtual)
    }

    /// A boundary interface.
    pub fn boundary(position: Exact) -> Self {
        Self::of(position, SpectralKind::Boundary)
    }

    /// A side-symmetric partial interface.
    pub fn partial(
        position: Exact,
        reflectance: SpectralValue,
        transmittance: SpectralValue,
    ) -> Self {
        Self {
            from_left: Some(SpectralCoefficients {
                reflectance,
                transmittance,
            }),
            ..Self::of(position, SpectralKind::Partial)
        }
    }
}

/// A medium of a spectral world.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectralMedium {
    /// Its index model.
    #[serde(default)]
    pub index: IndexModel,
    /// Its one-way transmittance, possibly wavelength-dependent (default 1).
    #[serde(default = "clear")]
    pub transmittance: SpectralValue,
}

fn clear() -> SpectralValue {
    SpectralValue::Constant(Exact::one())
}

impl SpectralMedium {
    /// A clear medium with the given index model.
    pub fn new(index: IndexModel) -> Self {
        Self {
            index,
            transmittance: clear(),
        }
    }

    /// Vacuum.
    pub fn vacuum() -> Self {
        Self::new(IndexModel::default())
    }

    /// With a (spectral) transmittance, builder style.
    pub fn with_transmittance(mut self, t: SpectralValue) -> Self {
        self.transmittance = t;
        self
    }
}

/// A spectral 1D world as a user writes it (JSON): a [`WorldSpec`] whose media and
/// interfaces may depend on the wavelength.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpectralWorldSpec {
    /// A short name.
    #[serde(default)]
    pub name: String,
    /// The interfaces, strictly increasing in position.
    pub interfaces: Vec<SpectralInterface>,
    /// None (all vacuum) or one per gap.
    #[serde(default)]
    pub media: Vec<SpectralMedium>,
    /// The index outside the world (for Fresnel interfaces at the ends).
    #[serde(default)]
    pub exterior_index: IndexModel,
    /// The emitters.
    #[serde(default)]
    pub emitters: Vec<Emitter>,
    /// The observers.
    #[serde(default)]
    pub observers: Vec<Observer>,
    /// The wavelengths (nm) to render when none are given.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wavelengths: Vec<SerdeExact>,
}

/// An exact number in a JSON list.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct SerdeExact(#[serde(with = "serde_exact")] pub Exact);

impl SpectralWorldSpec {
    /// An empty spec.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            interfaces: Vec::new(),
            media: Vec::new(),
            exterior_index: IndexModel::default(),
            emitters: Vec::new(),
            observers: Vec::new(),
            wavelengths: Vec::new(),
        }
    }

    /// Adds an interface (builder style).
    pub fn interface(mut self, i: SpectralInterface) -> Self {
        self.interfaces.push(i);
        self
    }

    /// Adds a medium (builder style).
    pub fn medium(mut self, m: SpectralMedium) -> Self {
        self.media.push(m);
        self
    }

    /// Adds an emitter (builder style).
    pub fn emitter(mut self, e: Emitter) -> Self {
        self.emitters.push(e);
        self
    }

    /// Adds an observer (builder style).
    pub fn observer(mut self, o: Observer) -> Self {
        self.observers.push(o);
        self
    }

    /// Validates into a [`SpectralWorld`].
    pub fn build(self) -> Result<SpectralWorld, SpectralError> {
        SpectralWorld::new(self)
    }
}

/// A validated spectral world.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralWorld {
    spec: SpectralWorldSpec,
}

impl SpectralWorld {
    /// Validates the models (tables increasing, positive wavelengths, kinds and coefficients
    /// consistent) and the geometry (through [`World::new`] at the structural level).
    /// Wavelength-dependent checks (n > 0, n_g ≥ 1, R + T ≤ 1, table ranges) are made at
    /// each wavelength rendered.
    pub fn new(spec: SpectralWorldSpec) -> Result<Self, SpectralError> {
        spec.exterior_index.validate("exterior_index")?;
        for (j, m) in spec.media.iter().enumerate() {
            m.index.validate(&format!("media[{j}].index"))?;
            m.transmittance
                .validate(&format!("media[{j}].transmittance"))?;
        }
        for (i, f) in spec.interfaces.iter().enumerate() {
            match f.kind {
                SpectralKind::Partial => {
                    let Some(left) = &f.from_left else {
                        return Err(SpectralError::BadModel {
                            field: format!("interfaces[{i}]"),
                            message: "a \"partial\" interface needs \"from_left\"".into(),
                        });
                    };
                    for (side, c) in [
                        ("from_left", Some(left)),
                        ("from_right", f.from_right.as_ref()),
                    ] {
                        if let Some(c) = c {
                            c.reflectance
                                .validate(&format!("interfaces[{i}].{side}.reflectance"))?;
                            c.transmittance
                                .validate(&format!("interfaces[{i}].{side}.transmittance"))?;
                        }
                    }
                }
                _ => {
                    if f.from_left.is_some() || f.from_right.is_some() {
                        return Err(SpectralError::BadModel {
                            field: format!("interfaces[{i}]"),
                            message: format!(
                                "a {:?} interface takes no coefficients; use \"type\": \"partial\"",
                                f.kind
                            )
                            .to_lowercase(),
                        });
                    }
                }
            }
        }
        for (k, w) in spec.wavelengths.iter().enumerate() {
            check_wavelength(&format!("wavelengths[{k}]"), &w.0)?;
        }
        let world = SpectralWorld { spec };
        // Structural checks (positions, media count, points) on a wavelength-free skeleton.
        World::new(world.skeleton()).map_err(SpectralError::World)?;
        Ok(world)
    }

    /// The spec.
    pub fn spec(&self) -> &SpectralWorldSpec {
        &self.spec
    }

    /// The world's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The default wavelengths of the spec (nm).
    pub fn wavelengths(&self) -> Vec<Exact> {
        self.spec.wavelengths.iter().map(|w| w.0.clone()).collect()
    }

    /// The same geometry with vacuum and identity interfaces (for structural checks).
    fn skeleton(&self) -> WorldSpec {
        let mut spec = WorldSpec::new(&self.spec.name);
        for f in &self.spec.interfaces {
            spec = spec.interface(match f.kind {
                SpectralKind::Boundary => Interface::boundary(f.position.clone()),
                _ => Interface::virtual_at(f.position.clone()),
            });
        }
        if !self.spec.media.is_empty() {
            spec.media = vec![Medium::vacuum(); self.spec.media.len()];
        }
        spec.emitters = self.spec.emitters.clone();
        spec.observers = self.spec.observers.clone();
        spec
    }

    /// The phase and group index of every medium at `wavelength` (vacuum when the spec
    /// gives no media), and of the exterior.
    pub fn dispersion(
        &self,
        wavelength: &Exact,
    ) -> Result<(Vec<Dispersion>, Dispersion), SpectralError> {
        let gaps = self.spec.interfaces.len().saturating_sub(1);
        let media = if self.spec.media.is_empty() {
            let vacuum = IndexModel::default();
            (0..gaps)
                .map(|j| vacuum.at(&format!("media[{j}].index"), wavelength))
                .collect::<Result<Vec<_>, _>>()?
        } else {
            self.spec
                .media
                .iter()
                .enumerate()
                .map(|(j, m)| m.index.at(&format!("media[{j}].index"), wavelength))
                .collect::<Result<Vec<_>, _>>()?
        };
        let exterior = self.spec.exterior_index.at("exterior_index", wavelength)?;
        Ok((media, exterior))
    }

    /// The ordinary world this spectral world is at `wavelength` (nm): media indices are the
    /// group indices (delays), Fresnel interfaces carry the coefficients of the phase
    /// indices, spectral values are evaluated.
    pub fn world_at(&self, wavelength: &Exact) -> Result<World, SpectralError> {
        check_wavelength("wavelength", wavelength)?;
        let (media, exterior) = self.dispersion(wavelength)?;
        let n = self.spec.interfaces.len();
        let mut spec = WorldSpec::new(&self.spec.name);
        for (i, f) in self.spec.interfaces.iter().enumerate() {
            let p = f.position.clone();
            let interface = match f.kind {
                SpectralKind::Virtual => Interface::virtual_at(p),
                SpectralKind::Boundary => Interface::boundary(p),
                SpectralKind::Fresnel => {
                    let n1 = if i == 0 { &exterior.n } else { &media[i - 1].n };
                    let n2 = if i + 1 == n { &exterior.n } else { &media[i].n };
                    let c = fresnel_normal(n1, n2);
                    Interface {
                        position: p,
                        kind: InterfaceKind::Partial {
                            from_left: c,
                            from_right: None,
                        },
                    }
                }
                SpectralKind::Partial => {
                    let eval = |side: &str,
                                c: &SpectralCoefficients|
                     -> Result<Coefficients, SpectralError> {
                        Ok(Coefficients::new(
                            c.reflectance
                                .at(&format!("interfaces[{i}].{side}.reflectance"), wavelength)?,
                            c.transmittance
                                .at(&format!("interfaces[{i}].{side}.transmittance"), wavelength)?,
                        ))
                    };
                    let left = f
                        .from_left
                        .as_ref()
                        .ok_or_else(|| SpectralError::BadModel {
                            field: format!("interfaces[{i}]"),
                            message: "a \"partial\" interface needs \"from_left\"".into(),
                        })?;
                    Interface {
                        position: p,
                        kind: InterfaceKind::Partial {
                            from_left: eval("from_left", left)?,
                            from_right: match &f.from_right {
                                Some(c) => Some(eval("from_right", c)?),
                                None => None,
                            },
                        },
                    }
                }
            };
            spec = spec.interface(interface);
        }
        if n > 1 {
            for (j, d) in media.iter().enumerate() {
                let transmittance = match self.spec.media.get(j) {
                    Some(m) => m
                        .transmittance
                        .at(&format!("media[{j}].transmittance"), wavelength)?,
                    None => Exact::one(),
                };
                spec = spec.medium(Medium {
                    index: d.n_g.clone(),
                    transmittance,
                });
            }
        }
        spec.exterior_index = exterior.n_g.clone();
        spec.emitters = self.spec.emitters.clone();
        spec.observers = self.spec.observers.clone();
        World::new(spec).map_err(|source| SpectralError::AtWavelength {
            wavelength: format_exact(wavelength),
            source: Box::new(source),
        })
    }
}

/// Errors of spectral worlds.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SpectralError {
    /// A wavelength ≤ 0.
    #[error("{field}: wavelength {value} nm is not positive; wavelengths must be > 0")]
    NonPositiveWavelength {
        /// The field.
        field: String,
        /// Its value.
        value: String,
    },
    /// A table whose wavelengths do not strictly increase.
    #[error("{field}: wavelength {value} nm is not above the previous point's {previous} nm; a table must be strictly increasing in wavelength")]
    TableNotIncreasing {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// The previous point's wavelength.
        previous: String,
    },
    /// A wavelength outside a table's range.
    #[error("{field}: wavelength {wavelength} nm is outside the table's range [{lo}, {hi}] nm; tables are not extrapolated")]
    OutsideTable {
        /// The field.
        field: String,
        /// The wavelength.
        wavelength: String,
        /// The table's first wavelength.
        lo: String,
        /// Its last.
        hi: String,
    },
    /// n ≤ 0 at a wavelength.
    #[error("{field}: the phase index at {wavelength} nm is {value}, not positive; n must be > 0")]
    NonPositiveIndex {
        /// The field.
        field: String,
        /// The wavelength.
        wavelength: String,
        /// The index.
        value: String,
    },
    /// n_g < 1 at a wavelength: energy faster than light.
    #[error("{field}: the group index n − λ·dn/dλ at {wavelength} nm is {value} < 1, which would carry energy faster than light; n_g must be ≥ 1")]
    GroupIndexBelowOne {
        /// The field.
        field: String,
        /// The wavelength.
        wavelength: String,
        /// The group index.
        value: String,
    },
    /// A malformed model.
    #[error("{field}: {message}")]
    BadModel {
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// No wavelengths to render.
    #[error("wavelengths: none given; pass a list in nm (e.g. 450,550,650) or a band")]
    NoWavelengths,
    /// The world's geometry is invalid.
    #[error(transparent)]
    World(WorldError),
    /// The world resolved at one wavelength is invalid (e.g. R + T > 1 there).
    #[error("at {wavelength} nm: {source}")]
    AtWavelength {
        /// The wavelength.
        wavelength: String,
        /// The error.
        source: Box<WorldError>,
    },
    /// A budget error.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A wavelength list that could not be read.
    #[error("wavelengths: {0}")]
    Parse(String),
}

/// The render of a spectral world: one [`Render`] (one train per observer, a ledger, a stop)
/// per wavelength.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralRender<S> {
    /// The wavelengths (nm), in the order given.
    pub wavelengths: Vec<Exact>,
    /// The medium dispersion at each wavelength (one entry per medium).
    pub dispersion: Vec<Vec<Dispersion>>,
    /// The render at each wavelength.
    pub renders: Vec<Render<Exact, S>>,
}

impl<S: Scalar> SpectralRender<S> {
    /// Whether every index used was exact (no Sellmeier `f64` evaluation).
    pub fn exact_indices(&self) -> bool {
        self.dispersion.iter().flatten().all(|d| d.exact)
    }
}

/// Renders `world` at each wavelength (nm) with the exact static engine.
pub fn render_spectral<S: Scalar>(
    world: &SpectralWorld,
    wavelengths: &[Exact],
    budget: &Budget,
) -> Result<SpectralRender<S>, SpectralError> {
    check_budget(budget)?;
    if wavelengths.is_empty() {
        return Err(SpectralError::NoWavelengths);
    }
    let mut out = SpectralRender {
        wavelengths: Vec::new(),
        dispersion: Vec::new(),
        renders: Vec::new(),
    };
    for (k, w) in wavelengths.iter().enumerate() {
        check_wavelength(&format!("wavelengths[{k}]"), w)?;
        let resolved = world.world_at(w)?;
        out.dispersion.push(world.dispersion(w)?.0);
        out.renders
            .push(crate::line::render::<S>(&resolved, budget)?);
        out.wavelengths.push(w.clone());
    }
    Ok(out)
}

/// Named spectral lines (Fraunhofer designations, nm) for wavelength lists: `F` 486.13 (H),
/// `d` 587.56 (He), `C` 656.27 (H), `e` 546.07 (Hg), `g` 435.83 (Hg).
pub const NAMED_LINES: [(&str, &str); 5] = [
    ("F", "486.13"),
    ("d", "587.56"),
    ("C", "656.27"),
    ("e", "546.07"),
    ("g", "435.83"),
];

/// Parses a wavelength list: comma-separated exact numbers in nm and named lines
/// ([`NAMED_LINES`]), or a band `START:END:COUNT` (COUNT evenly spaced wavelengths from START
/// to END inclusive), e.g. `visible` = `400:700:31`.
///
/// # Example
/// ```
/// use tprf::line::spectral::parse_wavelengths;
/// use tprf::parse_exact as q;
/// assert_eq!(parse_wavelengths("450,F").unwrap(), vec![q("450")?, q("486.13")?]);
/// assert_eq!(parse_wavelengths("400:700:4").unwrap(), vec![q("400")?, q("500")?, q("600")?, q("700")?]);
/// assert!(parse_wavelengths("-5").is_err());
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn parse_wavelengths(text: &str) -> Result<Vec<Exact>, SpectralError> {
    let text = if text == "visible" {
        "400:700:31"
    } else {
        text
    };
    let number = |s: &str| -> Result<Exact, SpectralError> {
        let s = s.trim();
        let s = NAMED_LINES
            .iter()
            .find(|(name, _)| *name == s)
            .map_or(s, |(_, v)| *v);
        parse_exact(s).map_err(|e| SpectralError::Parse(format!("{s:?}: {e}")))
    };
    let list = if let [start, end, count] = text.split(':').collect::<Vec<_>>()[..] {
        let (a, b) = (number(start)?, number(end)?);
        let c: usize = count
            .trim()
            .parse()
            .map_err(|_| SpectralError::Parse(format!("count {count:?} is not a whole number")))?;
        if !(1..=100_000).contains(&c) || (c == 1 && a != b) || b < a {
            return Err(SpectralError::Parse(format!(
                "band {text:?}: need START ≤ END and 2 ≤ COUNT ≤ 100000 (or COUNT = 1 with START = END)"
            )));
        }
        (0..c)
            .map(|i| {
                if c == 1 {
                    a.clone()
                } else {
                    a.clone()
                        + (b.clone() - a.clone())
                            * Exact::new((i as i64).into(), ((c - 1) as i64).into())
                }
            })
            .collect()
    } else {
        text.split(',').map(number).collect::<Result<Vec<_>, _>>()?
    };
    for (k, w) in list.iter().enumerate() {
        check_wavelength(&format!("wavelengths[{k}]"), w)?;
    }
    if list.is_empty() {
        return Err(SpectralError::NoWavelengths);
    }
    Ok(list)
}
