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

pub mod colour;
mod index;
mod streak;
mod wavelengths;

use index::check_wavelength;
pub use index::{Dispersion, IndexModel, SellmeierTerm, SpectralValue, TablePoint};
pub use streak::{spectral_streak, SpectralStreak};
pub use wavelengths::{parse_wavelengths, NAMED_LINES};

use crate::line::world::{
    check_coefficients, fresnel_normal, Coefficients, Emitter, Interface, InterfaceKind, Medium,
    Observer, World, WorldError, WorldSpec,
};
use crate::scalar::{format_exact, serde_exact, Exact, Scalar};
use crate::sided::TwoSided;
use crate::transport::{check_budget, Budget, Render, TransportError};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};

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
    /// Whether its coefficients depend on the wavelength (a partial interface with a table).
    pub fn depends_on_wavelength(&self) -> bool {
        let table = |v: &SpectralValue| matches!(v, SpectralValue::Table { .. });
        [&self.from_left, &self.from_right]
            .into_iter()
            .flatten()
            .any(|c| table(&c.reflectance) || table(&c.transmittance))
    }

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
    /// None (all static) or one velocity per interface (units of c, |β| < 1, positions at
    /// t = 0): a spectral world with moving interfaces, rendered by
    /// [`crate::line::motion::render_motion_spectral`] (media next to a moving interface are
    /// vacuum; its coefficients are evaluated in its rest frame).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub velocities: Vec<SerdeExact>,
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
            velocities: Vec::new(),
        }
    }

    /// Sets one velocity per interface (builder style).
    pub fn with_velocities(mut self, velocities: Vec<Exact>) -> Self {
        self.velocities = velocities.into_iter().map(SerdeExact).collect();
        self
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
        let n = spec.interfaces.len();
        if !spec.velocities.is_empty() && spec.velocities.len() != n {
            return Err(SpectralError::BadModel {
                field: "velocities".into(),
                message: format!(
                    "{} given for {n} interfaces; give none (all static) or one per interface",
                    spec.velocities.len()
                ),
            });
        }
        for (i, b) in spec.velocities.iter().enumerate() {
            if b.0.abs() >= Exact::one() {
                return Err(SpectralError::BadModel {
                    field: format!("velocities[{i}]"),
                    message: format!(
                        "velocity {} has |β| ≥ 1; an interface must move slower than light (|β| < 1, in units of c)",
                        format_exact(&b.0)
                    ),
                });
            }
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

    /// Whether any interface moves (a non-zero velocity).
    pub fn is_moving(&self) -> bool {
        self.spec.velocities.iter().any(|b| !b.0.is_zero())
    }

    /// The coefficients of the partial interface `i` (from each side) at `wavelength`,
    /// checked (0 ≤ R, T and R + T ≤ 1 there). Other kinds are an error.
    pub fn coefficients_at(
        &self,
        i: usize,
        wavelength: &Exact,
    ) -> Result<TwoSided<Coefficients>, SpectralError> {
        let f = self
            .spec
            .interfaces
            .get(i)
            .ok_or_else(|| SpectralError::BadModel {
                field: format!("interfaces[{i}]"),
                message: format!(
                    "no such interface; the world has {}",
                    self.spec.interfaces.len()
                ),
            })?;
        let (Some(left), SpectralKind::Partial) = (&f.from_left, f.kind) else {
            return Err(SpectralError::BadModel {
                field: format!("interfaces[{i}]"),
                message: "only a \"partial\" interface has its own coefficients".into(),
            });
        };
        let eval = |side: &str, c: &SpectralCoefficients| -> Result<Coefficients, SpectralError> {
            let field = format!("interfaces[{i}].{side}");
            let c = Coefficients::new(
                c.reflectance
                    .at(&format!("{field}.reflectance"), wavelength)?,
                c.transmittance
                    .at(&format!("{field}.transmittance"), wavelength)?,
            );
            check_coefficients(&field, &c).map_err(|source| SpectralError::AtWavelength {
                wavelength: format_exact(wavelength),
                source: Box::new(source),
            })?;
            Ok(c)
        };
        let l = eval("from_left", left)?;
        let r = match &f.from_right {
            Some(c) => eval("from_right", c)?,
            None => l.clone(),
        };
        Ok(TwoSided::new(l, r))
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
        self.resolve(wavelength, false)
    }

    /// [`SpectralWorld::world_at`] for the light of a world with moving interfaces: the
    /// wavelength-dependent coefficients of moving interfaces are not evaluated (they are
    /// taken in the interface's rest frame, see [`SpectralWorld::coefficients_at`]) and stand
    /// as R = 0, T = 1 in the resolved world.
    pub fn lab_world_at(&self, wavelength: &Exact) -> Result<World, SpectralError> {
        self.resolve(wavelength, true)
    }

    fn resolve(&self, wavelength: &Exact, skip_moving: bool) -> Result<World, SpectralError> {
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
                SpectralKind::Partial
                    if skip_moving
                        && f.depends_on_wavelength()
                        && self.spec.velocities.get(i).is_some_and(|b| !b.0.is_zero()) =>
                {
                    Interface::partial(p, Exact::zero(), Exact::one())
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
    /// The sensor rejected a measurement (its message).
    #[error("sensor: {0}")]
    Sensor(String),
    /// No observer of that name.
    #[error("observer {name:?}: no such observer; the world has: {available}")]
    UnknownObserver {
        /// The name asked for.
        name: String,
        /// The observers there are.
        available: String,
    },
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
    if world.is_moving() {
        return Err(SpectralError::BadModel {
            field: "velocities".into(),
            message: "the world has moving interfaces: render it with line::motion::render_motion_spectral (tprf render)".into(),
        });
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
