//! 1D worlds after the seed's model: interfaces on a line, the media (cells) between them,
//! pulse emitters and observers.
//!
//! A [`WorldSpec`] is what a user writes (it is also the JSON format); [`World::new`]
//! validates it into a [`World`], whose invariants the transport code relies on.
//!
//! - Interfaces sit at strictly increasing exact positions. Each has a scattering kernel
//!   ([`ScatteringKernel`]): reflectance and transmittance from each side, with R + T ≤ 1
//!   (the rest is absorbed). A [`InterfaceKind::Fresnel`] interface takes them from the
//!   refractive indices on both sides; a [`InterfaceKind::Virtual`] one is the identity;
//!   a [`InterfaceKind::Boundary`] one is S = 0: light that reaches it leaves the world.
//! - Medium j lies between interfaces j and j+1, with a refractive index n (so crossing a
//!   length d takes time n·d: time is optical path length) and a one-way transmittance.
//! - Light transmitted outward through the first or last interface leaves the world there.

use crate::scalar::{format_exact, in_unit_interval, serde_exact, Exact};
use crate::sided::TwoSided;
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};

/// Reflectance and transmittance for light arriving from one side of an interface.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Coefficients {
    /// The fraction of arriving energy sent back.
    #[serde(with = "serde_exact")]
    pub reflectance: Exact,
    /// The fraction of arriving energy passed through.
    #[serde(with = "serde_exact")]
    pub transmittance: Exact,
}

impl Coefficients {
    /// Coefficients from a reflectance and a transmittance.
    pub fn new(reflectance: Exact, transmittance: Exact) -> Self {
        Self {
            reflectance,
            transmittance,
        }
    }

    /// The absorbed fraction 1 − R − T.
    pub fn absorptance(&self) -> Exact {
        Exact::one() - &self.reflectance - &self.transmittance
    }
}

/// What an interface does to the light that reaches it.
#[derive(Debug, Clone, PartialEq, Eq)]
#[allow(clippy::large_enum_variant)] // one per interface, built once: boxing would only add noise
pub enum InterfaceKind {
    /// A real interface with given coefficients from each side. `from_right` defaults to
    /// `from_left` (a side-symmetric interface).
    Partial {
        /// For light arriving from the left (travelling right).
        from_left: Coefficients,
        /// For light arriving from the right (travelling left); defaults to `from_left`.
        from_right: Option<Coefficients>,
    },
    /// A real interface between two media, with normal-incidence Fresnel coefficients
    /// R = ((n1 − n2)/(n1 + n2))², T = 1 − R on both sides.
    Fresnel,
    /// A virtual interface: S = identity. It only separates cells.
    Virtual,
    /// A boundary interface: S = 0. Light that reaches it leaves the world.
    Boundary,
}

/// One interface of a 1D world.
///
/// In JSON: `{"position": "1", "type": "partial", "from_left": {...}, "from_right": {...}}`,
/// `{"position": 0, "type": "fresnel"}`, `{"position": 0, "type": "virtual"}` or
/// `{"position": 0, "type": "boundary"}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawInterface", into = "RawInterface")]
pub struct Interface {
    /// Its position on the line.
    pub position: Exact,
    /// Its scattering behaviour.
    pub kind: InterfaceKind,
}

/// The JSON tag of an interface's kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum KindTag {
    Partial,
    Fresnel,
    Virtual,
    Boundary,
}

/// The flat JSON form of an interface.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawInterface {
    #[serde(with = "serde_exact")]
    position: Exact,
    #[serde(rename = "type")]
    kind: KindTag,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from_left: Option<Coefficients>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from_right: Option<Coefficients>,
}

impl TryFrom<RawInterface> for Interface {
    type Error = String;
    fn try_from(raw: RawInterface) -> Result<Self, String> {
        let kind = match raw.kind {
            KindTag::Partial => InterfaceKind::Partial {
                from_left: raw.from_left.ok_or_else(|| {
                    "a \"partial\" interface needs \"from_left\": {\"reflectance\": ..., \"transmittance\": ...}".to_string()
                })?,
                from_right: raw.from_right,
            },
            other => {
                if raw.from_left.is_some() || raw.from_right.is_some() {
                    return Err(format!(
                        "a {other:?} interface takes no coefficients; remove \"from_left\"/\"from_right\" or use \"type\": \"partial\""
                    )
                    .to_lowercase());
                }
                match other {
                    KindTag::Fresnel => InterfaceKind::Fresnel,
                    KindTag::Virtual => InterfaceKind::Virtual,
                    _ => InterfaceKind::Boundary,
                }
            }
        };
        Ok(Interface {
            position: raw.position,
            kind,
        })
    }
}

impl From<Interface> for RawInterface {
    fn from(i: Interface) -> Self {
        let (kind, from_left, from_right) = match i.kind {
            InterfaceKind::Partial {
                from_left,
                from_right,
            } => (KindTag::Partial, Some(from_left), from_right),
            InterfaceKind::Fresnel => (KindTag::Fresnel, None, None),
            InterfaceKind::Virtual => (KindTag::Virtual, None, None),
            InterfaceKind::Boundary => (KindTag::Boundary, None, None),
        };
        RawInterface {
            position: i.position,
            kind,
            from_left,
            from_right,
        }
    }
}

impl Interface {
    /// A side-symmetric partial reflector.
    ///
    /// # Example
    /// ```
    /// use tprf::{parse_exact as q};
    /// use tprf::line::Interface;
    /// let wall = Interface::partial(q("1").unwrap(), q("1/2").unwrap(), q("0").unwrap());
    /// assert_eq!(wall.position, q("1").unwrap());
    /// ```
    pub fn partial(position: Exact, reflectance: Exact, transmittance: Exact) -> Self {
        Self {
            position,
            kind: InterfaceKind::Partial {
                from_left: Coefficients::new(reflectance, transmittance),
                from_right: None,
            },
        }
    }

    /// A partial reflector with different coefficients from each side.
    pub fn asymmetric(position: Exact, from_left: Coefficients, from_right: Coefficients) -> Self {
        Self {
            position,
            kind: InterfaceKind::Partial {
                from_left,
                from_right: Some(from_right),
            },
        }
    }

    /// A Fresnel interface between the media on its two sides.
    pub fn fresnel(position: Exact) -> Self {
        Self {
            position,
            kind: InterfaceKind::Fresnel,
        }
    }

    /// A virtual interface (S = identity).
    pub fn virtual_at(position: Exact) -> Self {
        Self {
            position,
            kind: InterfaceKind::Virtual,
        }
    }

    /// A boundary interface (S = 0).
    pub fn boundary(position: Exact) -> Self {
        Self {
            position,
            kind: InterfaceKind::Boundary,
        }
    }
}

fn one() -> Exact {
    Exact::one()
}

fn zero() -> Exact {
    Exact::zero()
}

/// The cell between two neighbouring interfaces.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Medium {
    /// The refractive index n > 0: light moves at c/n, so a length d takes time n·d.
    #[serde(with = "serde_exact", default = "one")]
    pub index: Exact,
    /// The fraction of energy that survives one crossing of the whole cell (1 = clear).
    #[serde(with = "serde_exact", default = "one")]
    pub transmittance: Exact,
}

impl Default for Medium {
    fn default() -> Self {
        Self::vacuum()
    }
}

impl Medium {
    /// Vacuum: index 1, transmittance 1.
    pub fn vacuum() -> Self {
        Self {
            index: Exact::one(),
            transmittance: Exact::one(),
        }
    }

    /// A clear medium of the given index.
    pub fn with_index(index: Exact) -> Self {
        Self {
            index,
            transmittance: Exact::one(),
        }
    }
}

/// A pulse emitter: R0 = E δ(t − t0) at a point, with energy to each side.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Emitter {
    /// Its position, strictly inside the world and not on an interface.
    #[serde(with = "serde_exact")]
    pub position: Exact,
    /// Energy sent to the left.
    #[serde(with = "serde_exact", default = "zero")]
    pub to_left: Exact,
    /// Energy sent to the right.
    #[serde(with = "serde_exact", default = "zero")]
    pub to_right: Exact,
    /// The time of the pulse.
    #[serde(with = "serde_exact", default = "zero")]
    pub start_time: Exact,
}

impl Emitter {
    /// A pulse at t = 0 sending `to_left` and `to_right` to each side.
    pub fn new(position: Exact, to_left: Exact, to_right: Exact) -> Self {
        Self {
            position,
            to_left,
            to_right,
            start_time: Exact::zero(),
        }
    }
}

/// An observer: a point that reads the light passing it, without disturbing it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Observer {
    /// A name for reports.
    #[serde(default)]
    pub name: String,
    /// Its position, strictly inside the world and not on an interface or emitter.
    #[serde(with = "serde_exact")]
    pub position: Exact,
    /// Sensitivity to light arriving from the left (travelling right).
    #[serde(with = "serde_exact", default = "zero")]
    pub from_left: Exact,
    /// Sensitivity to light arriving from the right (travelling left).
    #[serde(with = "serde_exact", default = "zero")]
    pub from_right: Exact,
}

impl Observer {
    /// An observer with the given sensitivities.
    pub fn new(name: &str, position: Exact, from_left: Exact, from_right: Exact) -> Self {
        Self {
            name: name.to_string(),
            position,
            from_left,
            from_right,
        }
    }

    /// The two sensitivities by side: `minus` is `from_left`, `plus` is `from_right`.
    pub fn sensitivity(&self) -> TwoSided<&Exact> {
        TwoSided::new(&self.from_left, &self.from_right)
    }
}

/// A 1D world as written by a user: the JSON world format.
///
/// # Example
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build()
///     .unwrap();
/// assert_eq!(world.interfaces().len(), 2);
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// A short name.
    #[serde(default)]
    pub name: String,
    /// A sentence on what the world is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The interfaces, at strictly increasing positions.
    pub interfaces: Vec<Interface>,
    /// The media between neighbouring interfaces: either empty (all vacuum) or exactly one
    /// fewer than the interfaces.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub media: Vec<Medium>,
    /// The refractive index outside the world on both sides (for Fresnel interfaces at the
    /// ends).
    #[serde(with = "serde_exact", default = "one")]
    pub exterior_index: Exact,
    /// The pulse emitters.
    #[serde(default)]
    pub emitters: Vec<Emitter>,
    /// The observers.
    #[serde(default)]
    pub observers: Vec<Observer>,
}

impl WorldSpec {
    /// An empty spec with a name.
    pub fn new(name: &str) -> Self {
        Self {
            name: name.to_string(),
            description: String::new(),
            interfaces: Vec::new(),
            media: Vec::new(),
            exterior_index: Exact::one(),
            emitters: Vec::new(),
            observers: Vec::new(),
        }
    }

    /// Adds an interface (builder style).
    pub fn interface(mut self, interface: Interface) -> Self {
        self.interfaces.push(interface);
        self
    }

    /// Adds the medium after the last medium added (builder style).
    pub fn medium(mut self, medium: Medium) -> Self {
        self.media.push(medium);
        self
    }

    /// Adds an emitter (builder style).
    pub fn emitter(mut self, emitter: Emitter) -> Self {
        self.emitters.push(emitter);
        self
    }

    /// Adds an observer (builder style).
    pub fn observer(mut self, observer: Observer) -> Self {
        self.observers.push(observer);
        self
    }

    /// Sets the description (builder style).
    pub fn describe(mut self, description: &str) -> Self {
        self.description = description.to_string();
        self
    }

    /// Validates the spec into a [`World`].
    pub fn build(self) -> Result<World, WorldError> {
        World::new(self)
    }
}

/// Why a world spec is invalid. Every variant names the offending field and value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum WorldError {
    /// A world needs at least one interface.
    #[error("interfaces: the list is empty; a world needs at least one interface")]
    NoInterfaces,
    /// Positions must strictly increase.
    #[error("{field}: position {value} is not greater than the previous interface's {previous}; interface positions must be strictly increasing")]
    NotIncreasing {
        /// The field, e.g. `interfaces[2].position`.
        field: String,
        /// Its value.
        value: String,
        /// The previous interface's position.
        previous: String,
    },
    /// A coefficient, energy or sensitivity is negative.
    #[error("{field}: {value} is negative; it must be ≥ 0")]
    Negative {
        /// The field.
        field: String,
        /// Its value.
        value: String,
    },
    /// R + T > 1 would create energy.
    #[error("{field}: reflectance + transmittance = {sum} > 1, which would create energy; R + T must be ≤ 1")]
    CoefficientSum {
        /// The field.
        field: String,
        /// R + T.
        sum: String,
    },
    /// A transmittance above 1.
    #[error("{field}: {value} > 1; a transmittance must lie in [0, 1]")]
    AboveOne {
        /// The field.
        field: String,
        /// Its value.
        value: String,
    },
    /// A refractive index must be positive.
    #[error("{field}: refractive index {value} is not positive; it must be > 0")]
    NonPositiveIndex {
        /// The field.
        field: String,
        /// Its value.
        value: String,
    },
    /// The media list has the wrong length.
    #[error("media: {actual} media given for {interfaces} interfaces; give none (all vacuum) or exactly {expected}")]
    MediaCount {
        /// Media given.
        actual: usize,
        /// Interfaces given.
        interfaces: usize,
        /// Media expected.
        expected: usize,
    },
    /// An emitter or observer lies outside the open interval spanned by the interfaces.
    #[error("{field}: position {value} is outside the world ({left}, {right}); emitters and observers must lie strictly between the first and last interface")]
    OutsideWorld {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// The first interface's position.
        left: String,
        /// The last interface's position.
        right: String,
    },
    /// An emitter or observer sits exactly on an interface or on another point.
    #[error("{field}: position {value} coincides with {other}; move it off that point")]
    Coincident {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// What it coincides with.
        other: String,
    },
    /// Two observers share a name, so reports and `--observer` could not tell them apart.
    #[error(
        "{field}: the name {name:?} is also the name of {other}; give every observer its own name"
    )]
    DuplicateName {
        /// The field, e.g. `observers[2].name`.
        field: String,
        /// The name.
        name: String,
        /// The observer that has it already.
        other: String,
    },
    /// A number too large in magnitude for the `f64` side of reports and the sensor.
    #[error("{field}: {value} is too large; numbers in a world must lie within ±10^100, so that times, weights and their f64 values stay finite")]
    TooLarge {
        /// The field.
        field: String,
        /// Its value (shortened).
        value: String,
    },
    /// An emitter or observer inside an absorbing medium: the partial crossing would have an
    /// irrational transmittance a^f.
    #[error("{field}: position {value} lies inside medium {medium}, whose transmittance {transmittance} is not 1; a partial crossing would transmit a^f, which is not rational. Split the medium with a virtual interface and give each part its own transmittance")]
    InsideAbsorbingMedium {
        /// The field.
        field: String,
        /// Its value.
        value: String,
        /// The medium's index in `media`.
        medium: usize,
        /// Its transmittance.
        transmittance: String,
    },
    /// An error in a world file: the file, then the error.
    #[error("{file}: {error}")]
    InFile {
        /// The file.
        file: String,
        /// What is wrong in it.
        error: Box<WorldError>,
    },
    /// A world file could not be read or parsed.
    #[error("{path}: {message}")]
    Parse {
        /// Where in the input (a JSON path, with line and column when known).
        path: String,
        /// What is wrong.
        message: String,
    },
}

/// The resolved scattering kernel S of one interface.
#[derive(Debug, Clone, PartialEq, Eq)]
#[allow(clippy::large_enum_variant)] // one per interface, built once: boxing would only add noise
pub enum ScatteringKernel {
    /// Light is reflected and transmitted with the coefficients of the side it arrives from:
    /// `minus` for light arriving from the left (travelling right), `plus` for light
    /// arriving from the right. [`Direction::arrival_side`](crate::line::Direction::arrival_side)
    /// says which side a direction of travel reads.
    Scatter(TwoSided<Coefficients>),
    /// S = identity: light passes unchanged.
    Identity,
    /// S = 0: light leaves the world.
    Escape,
}

/// A validated 1D world. Build one with [`WorldSpec::build`] or [`World::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct World {
    spec: WorldSpec,
    kernels: Vec<ScatteringKernel>,
    media: Vec<Medium>,
}

impl World {
    /// Validates a spec: positions strictly increasing, 0 ≤ R, T and R + T ≤ 1, indices
    /// positive, emitters and observers strictly inside, and so on. The error names the
    /// field and value that are wrong.
    pub fn new(spec: WorldSpec) -> Result<World, WorldError> {
        let n = spec.interfaces.len();
        if n == 0 {
            return Err(WorldError::NoInterfaces);
        }
        for (i, pair) in spec.interfaces.windows(2).enumerate() {
            if pair[1].position <= pair[0].position {
                return Err(WorldError::NotIncreasing {
                    field: format!("interfaces[{}].position", i + 1),
                    value: short(&pair[1].position),
                    previous: short(&pair[0].position),
                });
            }
        }
        let media = if spec.media.is_empty() {
            vec![Medium::vacuum(); n - 1]
        } else if spec.media.len() == n - 1 {
            spec.media.clone()
        } else {
            return Err(WorldError::MediaCount {
                actual: spec.media.len(),
                interfaces: n,
                expected: n - 1,
            });
        };
        check_index("exterior_index", &spec.exterior_index)?;
        for (j, m) in media.iter().enumerate() {
            check_index(&format!("media[{j}].index"), &m.index)?;
            check_fraction(&format!("media[{j}].transmittance"), &m.transmittance)?;
        }
        let mut kernels = Vec::with_capacity(n);
        for (i, interface) in spec.interfaces.iter().enumerate() {
            let kernel = match &interface.kind {
                InterfaceKind::Partial {
                    from_left,
                    from_right,
                } => {
                    let from_right = from_right.clone().unwrap_or_else(|| from_left.clone());
                    check_coefficients(&format!("interfaces[{i}].from_left"), from_left)?;
                    check_coefficients(&format!("interfaces[{i}].from_right"), &from_right)?;
                    ScatteringKernel::Scatter(TwoSided::new(from_left.clone(), from_right))
                }
                InterfaceKind::Fresnel => {
                    let n1 = if i == 0 {
                        &spec.exterior_index
                    } else {
                        &media[i - 1].index
                    };
                    let n2 = if i == n - 1 {
                        &spec.exterior_index
                    } else {
                        &media[i].index
                    };
                    ScatteringKernel::Scatter(TwoSided::both(fresnel_normal(n1, n2)))
                }
                InterfaceKind::Virtual => ScatteringKernel::Identity,
                InterfaceKind::Boundary => ScatteringKernel::Escape,
            };
            kernels.push(kernel);
        }
        check_magnitudes(&spec, &media)?;
        let left = &spec.interfaces[0].position;
        let right = &spec.interfaces[n - 1].position;
        // Every emitter position, to find coincident points in O(n log n): two emitters, or
        // an observer and an emitter, may not share a point. Observers may share one when
        // they read it differently (they do not disturb the light: one reading each
        // direction is a common pair). Two observers at one point whose `from_left` and
        // `from_right` are in the same proportion read it the same way up to a gain (their
        // responses are multiples of each other): a duplicate, and an error.
        let mut points: std::collections::BTreeMap<Exact, String> = Default::default();
        let coincident = |points: &std::collections::BTreeMap<Exact, String>,
                          field: &str,
                          x: &Exact|
         -> Result<(), WorldError> {
            match points.get(x) {
                Some(other) => Err(WorldError::Coincident {
                    field: field.to_string(),
                    value: short(x),
                    other: other.clone(),
                }),
                None => Ok(()),
            }
        };
        for (e, emitter) in spec.emitters.iter().enumerate() {
            let field = format!("emitters[{e}]");
            check_point(
                &format!("{field}.position"),
                &emitter.position,
                &spec,
                &media,
                left,
                right,
            )?;
            check_nonnegative(&format!("{field}.to_left"), &emitter.to_left)?;
            check_nonnegative(&format!("{field}.to_right"), &emitter.to_right)?;
            coincident(&points, &format!("{field}.position"), &emitter.position)?;
            points.insert(emitter.position.clone(), field);
        }
        let mut names: std::collections::HashMap<&str, usize> = Default::default();
        // Keyed by (position, from_left / (from_left + from_right)); `None` for an observer
        // that reads nothing.
        let mut readings: std::collections::BTreeMap<(&Exact, Option<Exact>), usize> =
            Default::default();
        for (o, observer) in spec.observers.iter().enumerate() {
            let field = format!("observers[{o}]");
            check_point(
                &format!("{field}.position"),
                &observer.position,
                &spec,
                &media,
                left,
                right,
            )?;
            check_nonnegative(&format!("{field}.from_left"), &observer.from_left)?;
            check_nonnegative(&format!("{field}.from_right"), &observer.from_right)?;
            coincident(&points, &format!("{field}.position"), &observer.position)?;
            let sum = &observer.from_left + &observer.from_right;
            let share = (!sum.is_zero()).then(|| &observer.from_left / &sum);
            if let Some(first) = readings.insert((&observer.position, share), o) {
                return Err(WorldError::Coincident {
                    field: format!("{field}.position"),
                    value: short(&observer.position),
                    other: format!(
                        "observers[{first}], which reads it with from_left and from_right in \
                         the same proportion (a duplicate reading: its response would be a \
                         multiple of that one; observers may share a point only to read it \
                         differently, e.g. one per direction)"
                    ),
                });
            }
            if let Some(first) = names.insert(observer.name.as_str(), o) {
                return Err(WorldError::DuplicateName {
                    field: format!("{field}.name"),
                    name: observer.name.clone(),
                    other: format!("observers[{first}]"),
                });
            }
        }
        Ok(World {
            spec,
            kernels,
            media,
        })
    }

    /// The spec this world was built from.
    pub fn spec(&self) -> &WorldSpec {
        &self.spec
    }

    /// The world's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The interfaces, in order of position.
    pub fn interfaces(&self) -> &[Interface] {
        &self.spec.interfaces
    }

    /// The resolved scattering kernel of every interface.
    pub fn kernels(&self) -> &[ScatteringKernel] {
        &self.kernels
    }

    /// The media; medium j lies between interfaces j and j+1.
    pub fn media(&self) -> &[Medium] {
        &self.media
    }

    /// The emitters.
    pub fn emitters(&self) -> &[Emitter] {
        &self.spec.emitters
    }

    /// The observers.
    pub fn observers(&self) -> &[Observer] {
        &self.spec.observers
    }

    /// The total emitted energy Σ (to_left + to_right).
    pub fn emitted_energy(&self) -> Exact {
        let mut total = Exact::zero();
        for e in &self.spec.emitters {
            total += &e.to_left;
            total += &e.to_right;
        }
        total
    }

    /// The index of the medium containing the point `x` strictly between two interfaces, or
    /// `None` when `x` is outside or on an interface.
    pub fn medium_at(&self, x: &Exact) -> Option<usize> {
        medium_index(&self.spec, x)
    }

    /// The optical path length from `a` to `b` along the line (Σ n·d over the media
    /// crossed). Both points must lie within the world.
    ///
    /// # Example
    /// ```
    /// use tprf::{parse_exact as q};
    /// use tprf::line::{WorldSpec, Interface, Medium};
    /// let w = WorldSpec::new("glass")
    ///     .interface(Interface::virtual_at(q("0")?))
    ///     .interface(Interface::fresnel(q("1")?))
    ///     .interface(Interface::virtual_at(q("2")?))
    ///     .medium(Medium::vacuum())
    ///     .medium(Medium::with_index(q("3/2")?))
    ///     .build().unwrap();
    /// // Half a unit of vacuum, then one unit of glass.
    /// assert_eq!(w.optical_distance(&q("1/2")?, &q("2")?), q("2")?);
    /// # Ok::<(), tprf::scalar::ParseRationalError>(())
    /// ```
    pub fn optical_distance(&self, a: &Exact, b: &Exact) -> Exact {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        let mut total = Exact::zero();
        for (j, m) in self.media.iter().enumerate() {
            let start = &self.spec.interfaces[j].position;
            let end = &self.spec.interfaces[j + 1].position;
            let s = if lo > start { lo } else { start };
            let e = if hi < end { hi } else { end };
            if s < e {
                total += &(m.index.clone() * (e.clone() - s.clone()));
            }
        }
        total
    }
}

fn medium_index(spec: &WorldSpec, x: &Exact) -> Option<usize> {
    // Positions strictly increase in a validated world: binary search.
    match spec.interfaces.binary_search_by(|f| f.position.cmp(x)) {
        Err(k) if k >= 1 && k < spec.interfaces.len() => Some(k - 1),
        _ => None,
    }
}

fn check_point(
    field: &str,
    x: &Exact,
    spec: &WorldSpec,
    media: &[Medium],
    left: &Exact,
    right: &Exact,
) -> Result<(), WorldError> {
    // Interface positions are strictly increasing (checked first): binary search.
    let found = spec.interfaces.binary_search_by(|f| f.position.cmp(x));
    if let Ok(i) = found {
        return Err(WorldError::Coincident {
            field: field.to_string(),
            value: short(x),
            other: format!("interfaces[{i}]"),
        });
    }
    if x <= left || x >= right {
        return Err(WorldError::OutsideWorld {
            field: field.to_string(),
            value: short(x),
            left: short(left),
            right: short(right),
        });
    }
    // Strictly between interfaces j and j + 1.
    let j = match found {
        Err(k) if k >= 1 && k - 1 < media.len() => k - 1,
        _ => {
            return Err(WorldError::OutsideWorld {
                field: field.to_string(),
                value: short(x),
                left: short(left),
                right: short(right),
            })
        }
    };
    if !media[j].transmittance.is_one() {
        return Err(WorldError::InsideAbsorbingMedium {
            field: field.to_string(),
            value: short(x),
            medium: j,
            transmittance: short(&media[j].transmittance),
        });
    }
    Ok(())
}

/// The largest magnitude of a number in a world: 10¹⁰⁰.
fn max_magnitude() -> Exact {
    Exact::from_integer(num_traits::pow(num_bigint::BigInt::from(10), 100))
}

fn check_magnitudes(spec: &WorldSpec, media: &[Medium]) -> Result<(), WorldError> {
    let limit = max_magnitude();
    let check = |field: String, x: &Exact| -> Result<(), WorldError> {
        if x.abs() > limit {
            return Err(WorldError::TooLarge {
                field,
                value: crate::scalar::shorten(&format_exact(x)),
            });
        }
        Ok(())
    };
    check("exterior_index".into(), &spec.exterior_index)?;
    for (i, f) in spec.interfaces.iter().enumerate() {
        check(format!("interfaces[{i}].position"), &f.position)?;
    }
    for (j, m) in media.iter().enumerate() {
        check(format!("media[{j}].index"), &m.index)?;
    }
    for (e, x) in spec.emitters.iter().enumerate() {
        check(format!("emitters[{e}].position"), &x.position)?;
        check(format!("emitters[{e}].to_left"), &x.to_left)?;
        check(format!("emitters[{e}].to_right"), &x.to_right)?;
        check(format!("emitters[{e}].start_time"), &x.start_time)?;
    }
    for (o, x) in spec.observers.iter().enumerate() {
        check(format!("observers[{o}].position"), &x.position)?;
        check(format!("observers[{o}].from_left"), &x.from_left)?;
        check(format!("observers[{o}].from_right"), &x.from_right)?;
    }
    Ok(())
}

/// A number for a message: exact, shortened when long.
fn short(x: &Exact) -> String {
    crate::scalar::shorten(&format_exact(x))
}

fn check_nonnegative(field: &str, x: &Exact) -> Result<(), WorldError> {
    if x.is_negative() {
        return Err(WorldError::Negative {
            field: field.to_string(),
            value: short(x),
        });
    }
    Ok(())
}

fn check_fraction(field: &str, x: &Exact) -> Result<(), WorldError> {
    check_nonnegative(field, x)?;
    if !in_unit_interval(x) {
        return Err(WorldError::AboveOne {
            field: field.to_string(),
            value: short(x),
        });
    }
    Ok(())
}

fn check_index(field: &str, x: &Exact) -> Result<(), WorldError> {
    if !x.is_positive() {
        return Err(WorldError::NonPositiveIndex {
            field: field.to_string(),
            value: short(x),
        });
    }
    Ok(())
}

pub(crate) fn check_coefficients(field: &str, c: &Coefficients) -> Result<(), WorldError> {
    check_nonnegative(&format!("{field}.reflectance"), &c.reflectance)?;
    check_nonnegative(&format!("{field}.transmittance"), &c.transmittance)?;
    let sum = c.reflectance.clone() + c.transmittance.clone();
    if sum > Exact::one() {
        return Err(WorldError::CoefficientSum {
            field: field.to_string(),
            sum: short(&sum),
        });
    }
    Ok(())
}

/// Normal-incidence Fresnel coefficients between media of index `n1` and `n2`:
/// R = ((n1 − n2)/(n1 + n2))², T = 1 − R.
///
/// # Example
/// ```
/// use tprf::{line::world::fresnel_normal, parse_exact as q};
/// // Air to glass of index 3/2: R = (1/5)² = 1/25.
/// let c = fresnel_normal(&q("1").unwrap(), &q("3/2").unwrap());
/// assert_eq!(c.reflectance, q("1/25").unwrap());
/// assert_eq!(c.transmittance, q("24/25").unwrap());
/// ```
pub fn fresnel_normal(n1: &Exact, n2: &Exact) -> Coefficients {
    let r = (n1.clone() - n2.clone()) / (n1.clone() + n2.clone());
    let reflectance = r.clone() * r;
    Coefficients {
        transmittance: Exact::one() - reflectance.clone(),
        reflectance,
    }
}
