//! Moving interfaces: 1D worlds whose interfaces move at constant velocities, rendered by an
//! exact rational event engine with Doppler factors and the work of the moving interfaces in
//! the ledger.
//!
//! **Model.**
//! - Interface i sits at pᵢ + βᵢ·t, with pᵢ its position at t = 0 and βᵢ its velocity in
//!   units of c, rational with |βᵢ| < 1. Emitters and observers are fixed.
//! - A moving interface has vacuum on both sides (index 1, transmittance 1, at every
//!   wavelength in a spectral world; the exterior index is 1 when it is an end). Media with other indices or absorption are allowed
//!   between static interfaces. Light moving +x from x₀ at t₀ in a medium of index n meets
//!   the interface at t = (p − x₀ + t₀/n)/(1/n − β) (for −x: (x₀ − p + t₀/n)/(1/n + β)); with
//!   n = 1 this is REFERENCE.md §9's (m₀ − x₀ + t₀)/(1 − β). Every time is an exact rational.
//! - Reflection from an interface moving with velocity β, of light travelling in direction
//!   s = ±1, scales frequency and energy by D = (1 − sβ)/(1 + sβ): below 1 for a receding
//!   interface, above 1 for an approaching one (photon number is conserved, so energy
//!   scales like frequency; a pulse's duration scales by 1/D). Transmission through a thin
//!   moving interface in vacuum leaves the frequency unchanged.
//! - R and T are the interface's rest-frame coefficients. In a plain world they are
//!   constants. In a spectral world with moving interfaces ([`MotionWorld::spectral`]) a
//!   moving interface's coefficients may be tables over wavelength, evaluated at the
//!   wavelength the light has in its rest frame, λ/√d (λ the light's lab wavelength, d the
//!   reflection's Doppler factor; the rest-frame frequency is ν·√d): exact when d is the
//!   square of a rational, else λ/√d rounded to the nearest `f64` and counted in
//!   [`MotionRender::approximate_rest_wavelengths`]. Static parts of a spectral world are
//!   resolved at each term's lab wavelength λ₀/D.
//! - The ledger gains the work of each moving interface, w·R·(D − 1) per reflection of a
//!   wavefront of energy w, so that emitted + work = absorbed + escaped + in flight exactly.
//! - Every term carries its Doppler factor (the product of the factors of its reflections),
//!   hence its wavelength λ₀/D for an emitted wavelength λ₀ and its pulse duration scale
//!   1/D. [`MotionRender::measure`] applies that scale in the sensor (each term's light
//!   envelope stretched by 1/D); [`MotionRender::measure_by_wavelength`] also bins by
//!   wavelength.
//!
//! **Validation.** Interfaces may not cross each other, an emitter or an observer between
//! t = min(0, earliest pulse) and the horizon; the error names the time and the two
//! elements. A world with a crossing in the future needs a horizon before it.
//!
//! **Engine.** Wavefronts are events (time, interface, side, bounce count, Doppler factor)
//! in a time-ordered map; events that agree on all five are merged, so with every β = 0 the
//! engine reproduces the static engine's trains and ledger exactly (tested). Arithmetic is
//! exact (`BigRational`); `f64` results are the exact ones rounded.
//!
//! # Example
//! A mirror at 1 receding at β = 1/3 (a pulse at 0, an observer at 1/2 reading the
//! reflection): they meet at t = 1/(1 − 1/3) = 3/2 at x = 3/2; the echo reaches 1/2 at
//! t = 5/2 with energy and frequency scaled by D = (2/3)/(4/3) = 1/2.
//! ```
//! use tprf::{Budget, Exact, parse_exact as q};
//! use tprf::line::motion::{render_motion, MotionWorld};
//! use tprf::line::{Emitter, Interface, Observer, WorldSpec};
//! let spec = WorldSpec::new("receding mirror")
//!     .interface(Interface::boundary(q("-1")?))
//!     .interface(Interface::partial(q("1")?, q("1")?, q("0")?))
//!     .emitter(Emitter::new(q("0")?, q("0")?, q("1")?))
//!     .observer(Observer::new("o", q("1/2")?, q("0")?, q("1")?));
//! let world = MotionWorld::new(spec, vec![q("0")?, q("1/3")?]).unwrap();
//! let r = render_motion::<Exact>(&world, &Budget::new()).unwrap();
//! let term = &r.doppler[0][0];
//! assert_eq!((term.time.clone(), term.doppler.clone(), term.weight.clone()), (q("5/2")?, q("1/2")?, q("1/2")?));
//! assert_eq!(r.render.ledger.work(), q("-1/2")?);
//! assert!(r.render.ledger.imbalance() == Exact::from_integer(0.into()));
//! # Ok::<(), tprf::scalar::ParseRationalError>(())
//! ```

mod engine;
pub use engine::render_motion;

use crate::line::spectral::{IndexModel, SpectralValue, SpectralWorld};
use crate::line::world::{ScatteringKernel, World, WorldError, WorldSpec};
use crate::response::{ImpulseTrain, LayeredImpulse, LayeredTrain};
use crate::scalar::{format_exact, serde_exact, Exact, Scalar};
use crate::sensor::{Measurement, Sensor};
use crate::transport::{
    check_budget, memory, Account, Budget, Element, EnergyLedger, Render, Stop, StopReason, Tprf,
    TransportError,
};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashMap};

/// A world with moving interfaces as a user writes it (JSON): a [`WorldSpec`] (positions are
/// those at t = 0) and one velocity per interface.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotionWorldSpec {
    /// The world at t = 0.
    pub world: WorldSpec,
    /// One velocity per interface (units of c, |β| < 1); empty means all static.
    #[serde(default)]
    pub velocities: Vec<Velocity>,
    /// The emitted wavelength in nm (optional; terms then carry λ₀/D).
    #[serde(
        with = "serde_exact::option",
        default,
        skip_serializing_if = "Option::is_none"
    )]
    pub emitted_wavelength: Option<Exact>,
}

/// An exact velocity in a JSON list.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Velocity(#[serde(with = "serde_exact")] pub Exact);

/// A validated world with moving interfaces: a plain [`World`] (positions at t = 0), or a
/// spectral world ([`SpectralWorld`] with velocities) at one emitted wavelength.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionWorld {
    world: World,
    velocities: Vec<Exact>,
    emitted_wavelength: Option<Exact>,
    spectral: Option<SpectralWorld>,
}

/// Errors of worlds with moving interfaces.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum MotionError {
    /// The static part of the world is invalid.
    #[error(transparent)]
    World(#[from] WorldError),
    /// The velocity list has the wrong length.
    #[error("velocities: {actual} given for {interfaces} interfaces; give none (all static) or one per interface")]
    VelocityCount {
        /// Given.
        actual: usize,
        /// Interfaces.
        interfaces: usize,
    },
    /// |β| ≥ 1.
    #[error("{field}: velocity {value} has |β| ≥ 1; an interface must move slower than light (|β| < 1, in units of c)")]
    FasterThanLight {
        /// The field.
        field: String,
        /// Its value.
        value: String,
    },
    /// A moving interface next to a medium that is not vacuum.
    #[error("{field}: interfaces[{interface}] moves (β = {velocity}) but {medium} is not vacuum (index 1, transmittance 1); moving interfaces need vacuum on both sides")]
    MovingNextToMedium {
        /// The offending field.
        field: String,
        /// The interface.
        interface: usize,
        /// Its velocity.
        velocity: String,
        /// The medium (or the exterior).
        medium: String,
    },
    /// Two elements would cross before the horizon.
    #[error("{first} and {second} would meet at t = {time}, {limit}; moving interfaces must not cross each other, an emitter or an observer")]
    Crossing {
        /// The element on the left.
        first: String,
        /// The element on the right.
        second: String,
        /// When they meet.
        time: String,
        /// "before the horizon H" or "and no horizon is set".
        limit: String,
    },
    /// The emitted wavelength is not positive.
    #[error("emitted_wavelength: {0} nm is not positive; it must be > 0")]
    Wavelength(String),
    /// A spectral model could not be evaluated at a wavelength the light reaches (e.g. a
    /// table that does not cover a Doppler-shifted wavelength).
    #[error("{message}")]
    Spectral {
        /// The spectral error, naming the field and the wavelength.
        message: String,
    },
    /// A budget error.
    #[error(transparent)]
    Transport(#[from] TransportError),
    /// A measurement of the render could not be made (the field and why).
    #[error("{field}: {message}")]
    Measure {
        /// The argument or field.
        field: String,
        /// What is wrong.
        message: String,
    },
}

impl MotionWorld {
    /// Validates a spec (positions at t = 0) with one velocity per interface (or none).
    pub fn new(spec: WorldSpec, velocities: Vec<Exact>) -> Result<Self, MotionError> {
        let world = World::new(spec)?;
        let n = world.interfaces().len();
        let velocities = if velocities.is_empty() {
            vec![Exact::zero(); n]
        } else if velocities.len() == n {
            velocities
        } else {
            return Err(MotionError::VelocityCount {
                actual: velocities.len(),
                interfaces: n,
            });
        };
        for (i, b) in velocities.iter().enumerate() {
            if b.abs() >= Exact::one() {
                return Err(MotionError::FasterThanLight {
                    field: format!("velocities[{i}]"),
                    value: format_exact(b),
                });
            }
            if b.is_zero() {
                continue;
            }
            let vacuum = |m: &crate::line::Medium| m.index.is_one() && m.transmittance.is_one();
            let sides = [i.checked_sub(1), (i + 1 < n).then_some(i)];
            for side in sides {
                match side {
                    Some(j) if !vacuum(&world.media()[j]) => {
                        return Err(MotionError::MovingNextToMedium {
                            field: format!("media[{j}]"),
                            interface: i,
                            velocity: format_exact(b),
                            medium: format!("media[{j}]"),
                        })
                    }
                    None if !world.spec().exterior_index.is_one() => {
                        return Err(MotionError::MovingNextToMedium {
                            field: "exterior_index".into(),
                            interface: i,
                            velocity: format_exact(b),
                            medium: "the exterior".into(),
                        })
                    }
                    _ => {}
                }
            }
        }
        Ok(MotionWorld {
            world,
            velocities,
            emitted_wavelength: None,
            spectral: None,
        })
    }

    /// A spectral world with moving interfaces (its `velocities`), emitting at `emitted` nm.
    /// Media on both sides of a moving interface must be vacuum at every wavelength (a
    /// constant index 1 and a constant transmittance 1; the exterior too at an end); the
    /// interface's own coefficients may depend on the wavelength and are evaluated at the
    /// wavelength seen in its rest frame. With no velocity this renders like
    /// [`crate::line::spectral::render_spectral`] at `emitted`.
    pub fn spectral(world: SpectralWorld, emitted: &Exact) -> Result<Self, MotionError> {
        if !emitted.is_positive() {
            return Err(MotionError::Wavelength(format_exact(emitted)));
        }
        let base = world
            .lab_world_at(emitted)
            .map_err(|e| MotionError::Spectral {
                message: e.to_string(),
            })?;
        let spec = world.spec();
        let velocities: Vec<Exact> = spec.velocities.iter().map(|v| v.0.clone()).collect();
        let n = spec.interfaces.len();
        let vacuum = |m: &IndexModel| matches!(m, IndexModel::Constant { n } if n.is_one());
        let clear = |v: &SpectralValue| matches!(v, SpectralValue::Constant(t) if t.is_one());
        for (i, b) in velocities.iter().enumerate() {
            if b.is_zero() {
                continue;
            }
            for side in [i.checked_sub(1), (i + 1 < n).then_some(i)] {
                let (ok, field, medium) = match side {
                    Some(j) => match spec.media.get(j) {
                        Some(m) => (
                            vacuum(&m.index) && clear(&m.transmittance),
                            format!("media[{j}]"),
                            format!("media[{j}]"),
                        ),
                        None => (true, String::new(), String::new()),
                    },
                    None => (
                        vacuum(&spec.exterior_index),
                        "exterior_index".to_string(),
                        "the exterior".to_string(),
                    ),
                };
                if !ok {
                    return Err(MotionError::MovingNextToMedium {
                        field,
                        interface: i,
                        velocity: format_exact(b),
                        medium: format!(
                            "{medium} (a constant index 1 and transmittance 1 at every wavelength)"
                        ),
                    });
                }
            }
        }
        let mut w = Self::new(base.spec().clone(), velocities)?;
        w.emitted_wavelength = Some(emitted.clone());
        w.spectral = Some(world);
        Ok(w)
    }

    /// The same world emitting at `nm` instead (spectral worlds are resolved again there).
    pub fn at_wavelength(&self, nm: &Exact) -> Result<Self, MotionError> {
        match &self.spectral {
            Some(s) => Self::spectral(s.clone(), nm),
            None => {
                if !nm.is_positive() {
                    return Err(MotionError::Wavelength(format_exact(nm)));
                }
                let mut w = self.clone();
                w.emitted_wavelength = Some(nm.clone());
                Ok(w)
            }
        }
    }

    /// The spectral world, for spectral worlds with moving interfaces.
    pub fn spectral_world(&self) -> Option<&SpectralWorld> {
        self.spectral.as_ref()
    }

    /// Validates a [`MotionWorldSpec`].
    pub fn from_spec(spec: MotionWorldSpec) -> Result<Self, MotionError> {
        let mut w = Self::new(
            spec.world,
            spec.velocities.into_iter().map(|v| v.0).collect(),
        )?;
        if let Some(l) = spec.emitted_wavelength {
            if !l.is_positive() {
                return Err(MotionError::Wavelength(format_exact(&l)));
            }
            w.emitted_wavelength = Some(l);
        }
        Ok(w)
    }

    /// The world at t = 0.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The velocities, one per interface.
    pub fn velocities(&self) -> &[Exact] {
        &self.velocities
    }

    /// The emitted wavelength (nm), if given.
    pub fn emitted_wavelength(&self) -> Option<&Exact> {
        self.emitted_wavelength.as_ref()
    }

    /// Sets the emitted wavelength (nm), builder style (ignored unless positive; for a
    /// spectral world use [`MotionWorld::at_wavelength`], which resolves the media again).
    pub fn with_emitted_wavelength(mut self, nm: Exact) -> Self {
        if nm.is_positive() && self.spectral.is_none() {
            self.emitted_wavelength = Some(nm);
        }
        self
    }

    /// The position of interface `i` at time `t`.
    pub fn position(&self, i: usize, t: &Exact) -> Exact {
        self.world.interfaces()[i].position.clone() + self.velocities[i].clone() * t
    }

    /// Checks that no interface crosses another, an emitter or an observer between
    /// min(0, earliest pulse) and `horizon` (`None`: for all later times).
    pub fn check_crossings(&self, horizon: Option<&Exact>) -> Result<(), MotionError> {
        let mut elements: Vec<(Exact, Exact, String)> = Vec::new();
        for (i, f) in self.world.interfaces().iter().enumerate() {
            elements.push((
                f.position.clone(),
                self.velocities[i].clone(),
                format!("interfaces[{i}]"),
            ));
        }
        let mut start = Exact::zero();
        for (e, em) in self.world.emitters().iter().enumerate() {
            elements.push((em.position.clone(), Exact::zero(), format!("emitters[{e}]")));
            if em.start_time < start {
                start = em.start_time.clone();
            }
        }
        for (o, ob) in self.world.observers().iter().enumerate() {
            elements.push((
                ob.position.clone(),
                Exact::zero(),
                format!("observers[{o}]"),
            ));
        }
        elements.sort_by(|a, b| a.0.cmp(&b.0));
        // The first crossing, if any, is between neighbours at the start.
        let mut first: Option<(Exact, usize)> = None;
        for (k, pair) in elements.windows(2).enumerate() {
            let closing = pair[0].1.clone() - pair[1].1.clone();
            if !closing.is_positive() {
                continue;
            }
            let t = (pair[1].0.clone() - pair[0].0.clone()) / closing;
            if t < start {
                continue;
            }
            if first.as_ref().is_none_or(|(best, _)| t < *best) {
                first = Some((t, k));
            }
        }
        if let Some((t, k)) = first {
            let limit = match horizon {
                Some(h) if t > *h => return Ok(()),
                Some(h) => format!("before the horizon {}", format_exact(h)),
                None => "and no horizon is set (give one before that time)".to_string(),
            };
            return Err(MotionError::Crossing {
                first: elements[k].2.clone(),
                second: elements[k + 1].2.clone(),
                time: format_exact(&t),
                limit,
            });
        }
        Ok(())
    }
}

/// One term of a moving world's train, with its Doppler factor.
#[derive(Debug, Clone, PartialEq)]
pub struct DopplerTerm<S> {
    /// The arrival time.
    pub time: Exact,
    /// The Neumann order (scatterings at real interfaces).
    pub bounces: u32,
    /// The product of the Doppler factors of its reflections: its frequency (and, per
    /// photon, energy) relative to the emitted light. Its wavelength is λ₀/doppler and its
    /// duration scales by 1/doppler.
    pub doppler: Exact,
    /// The energy.
    pub weight: S,
}

impl<S> DopplerTerm<S> {
    /// The term's wavelength for an emitted wavelength λ₀.
    pub fn wavelength(&self, emitted: &Exact) -> Exact {
        emitted.clone() / self.doppler.clone()
    }
}

/// The render of a world with moving interfaces: the shared [`Render`] (trains merged over
/// Doppler factors, the ledger with its work accounts, the stop), and every observer's terms
/// with their Doppler factors.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRender<S> {
    /// The render (one TPRF per observer; the ledger has one work account per interface).
    pub render: Render<Exact, S>,
    /// Per observer, its terms sorted by (time, bounces, doppler).
    pub doppler: Vec<Vec<DopplerTerm<S>>>,
    /// The emitted wavelength (nm), if the world gives one.
    pub emitted_wavelength: Option<Exact>,
    /// Spectral worlds: how many rest-frame wavelengths of wavelength-dependent moving
    /// interfaces were rounded to the nearest `f64` (taken exactly from there), because the
    /// reflection's Doppler factor d is not the square of a rational (λ_rest = λ/√d). 0 means
    /// every coefficient is the exact value of its model.
    pub approximate_rest_wavelengths: usize,
    /// Spectral worlds: the phase and group index of every medium at the emitted wavelength
    /// (empty for plain worlds).
    pub dispersion: Vec<crate::line::spectral::Dispersion>,
}

impl<S: Scalar> MotionRender<S> {
    /// Observer `observer`'s terms measured with `sensor`, each term's light pulse stretched
    /// by the inverse of its Doppler factor (a reflection of Doppler factor D scales the
    /// pulse's duration by 1/D; [`Sensor::measure_stretched`]); the detector response is
    /// not stretched. With every β = 0 this is `sensor.measure` of the observer's train.
    pub fn measure(
        &self,
        observer: usize,
        sensor: &Sensor,
        seed: u64,
    ) -> Result<Measurement, MotionError> {
        let terms = self.observer_terms(observer)?;
        self.measure_terms(terms.iter(), sensor, seed)
    }

    /// Observer `observer`'s terms binned by time and by wavelength: band i holds the terms
    /// whose wavelength λ₀/D lies in [edges[i], edges[i+1]) (nm; λ₀ the world's emitted
    /// wavelength), each band measured as [`MotionRender::measure`] does, with the seed
    /// `seed + i` (wrapping). Terms outside every band are not measured.
    pub fn measure_by_wavelength(
        &self,
        observer: usize,
        sensor: &Sensor,
        edges: &[Exact],
        seed: u64,
    ) -> Result<Vec<Measurement>, MotionError> {
        let terms = self.observer_terms(observer)?;
        let emitted = self
            .emitted_wavelength
            .as_ref()
            .ok_or_else(|| MotionError::Measure {
                field: "emitted_wavelength".into(),
                message: "binning by wavelength needs the world's emitted wavelength".into(),
            })?;
        if edges.len() < 2 {
            return Err(MotionError::Measure {
                field: "edges".into(),
                message: format!("{} band edges given; need at least 2", edges.len()),
            });
        }
        for (i, pair) in edges.windows(2).enumerate() {
            if pair[1] <= pair[0] || !pair[0].is_positive() {
                return Err(MotionError::Measure {
                    field: format!("edges[{}]", i + 1),
                    message: format!(
                        "{} nm after {} nm; band edges must be positive and strictly increasing",
                        format_exact(&pair[1]),
                        format_exact(&pair[0])
                    ),
                });
            }
        }
        (0..edges.len() - 1)
            .map(|i| {
                let band = terms.iter().filter(|t| {
                    let l = t.wavelength(emitted);
                    l >= edges[i] && l < edges[i + 1]
                });
                self.measure_terms(band, sensor, seed.wrapping_add(i as u64))
            })
            .collect()
    }

    fn observer_terms(&self, observer: usize) -> Result<&[DopplerTerm<S>], MotionError> {
        self.doppler
            .get(observer)
            .map(Vec::as_slice)
            .ok_or_else(|| MotionError::Measure {
                field: "observer".into(),
                message: format!(
                    "index {observer}, but the world has {} observers",
                    self.doppler.len()
                ),
            })
    }

    fn measure_terms<'a>(
        &self,
        terms: impl Iterator<Item = &'a DopplerTerm<S>>,
        sensor: &Sensor,
        seed: u64,
    ) -> Result<Measurement, MotionError> {
        let mut groups: BTreeMap<Exact, Vec<(Exact, S)>> = BTreeMap::new();
        for t in terms {
            groups
                .entry(t.doppler.clone())
                .or_default()
                .push((t.time.clone(), t.weight.clone()));
        }
        let groups: Vec<(Exact, ImpulseTrain<Exact, S>)> = groups
            .into_iter()
            .map(|(d, pairs)| (Exact::one() / d, ImpulseTrain::from_pairs(pairs)))
            .collect();
        sensor
            .measure_stretched(&groups, seed)
            .map_err(|e| MotionError::Measure {
                field: "sensor".into(),
                message: e.to_string(),
            })
    }
}

/// Renders a world with moving interfaces once per emitted wavelength (nm), each as
/// [`render_motion`] of [`MotionWorld::at_wavelength`]: for a spectral world the media and
/// static interfaces are resolved at each term's lab wavelength λ₀/D and the coefficients of
/// moving interfaces at the wavelength seen in their rest frame.
pub fn render_motion_spectral<S: Scalar>(
    world: &MotionWorld,
    wavelengths: &[Exact],
    budget: &Budget,
) -> Result<Vec<MotionRender<S>>, MotionError> {
    if wavelengths.is_empty() {
        return Err(MotionError::Spectral {
            message: "wavelengths: none given; pass a list in nm (e.g. 450,550,650) or a band"
                .into(),
        });
    }
    wavelengths
        .iter()
        .enumerate()
        .map(|(k, l)| {
            if !l.is_positive() {
                return Err(MotionError::Spectral {
                    message: format!(
                        "wavelengths[{k}]: wavelength {} nm is not positive; wavelengths must be > 0",
                        format_exact(l)
                    ),
                });
            }
            render_motion(&world.at_wavelength(l)?, budget)
        })
        .collect()
}

/// Observer `observer`'s terms of every render in `renders` (e.g. one per emitted wavelength,
/// as a panchromatic detector with a flat spectral response sees them) measured with
/// `sensor` through [`Sensor::measure_stretched`]: each term's light pulse stretched by 1/D.
/// One render gives [`MotionRender::measure`].
pub fn measure_renders<S: Scalar>(
    renders: &[MotionRender<S>],
    observer: usize,
    sensor: &Sensor,
    seed: u64,
) -> Result<Measurement, MotionError> {
    let first = renders.first().ok_or_else(|| MotionError::Measure {
        field: "renders".into(),
        message: "no render to measure".into(),
    })?;
    let mut terms = Vec::new();
    for r in renders {
        terms.extend(r.observer_terms(observer)?.iter());
    }
    first.measure_terms(terms.into_iter(), sensor, seed)
}

/// The Doppler factor D = (1 − sβ)/(1 + sβ) of a reflection of light travelling in direction
/// s (+1: towards +x) from an interface moving at β.
///
/// # Example
/// ```
/// use tprf::line::motion::doppler_factor;
/// use tprf::parse_exact as q;
/// assert_eq!(doppler_factor(1, &q("1/3").unwrap()), q("1/2").unwrap()); // receding
/// assert_eq!(doppler_factor(-1, &q("1/3").unwrap()), q("2").unwrap()); // approaching
/// ```
pub fn doppler_factor(direction: i8, beta: &Exact) -> Exact {
    let sb = Exact::from_integer(direction.signum().into()) * beta.clone();
    (Exact::one() - sb.clone()) / (Exact::one() + sb)
}
