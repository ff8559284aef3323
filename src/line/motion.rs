//! Moving interfaces: 1D worlds whose interfaces move at constant velocities, rendered by an
//! exact rational event engine with Doppler factors and the work of the moving interfaces in
//! the ledger.
//!
//! **Model.**
//! - Interface i sits at pᵢ + βᵢ·t, with pᵢ its position at t = 0 and βᵢ its velocity in
//!   units of c, rational with |βᵢ| < 1. Emitters and observers are fixed.
//! - A moving interface has vacuum on both sides (index 1, transmittance 1; the exterior
//!   index is 1 when it is an end). Media with other indices or absorption are allowed
//!   between static interfaces. Light moving +x from x₀ at t₀ in a medium of index n meets
//!   the interface at t = (p − x₀ + t₀/n)/(1/n − β) (for −x: (x₀ − p + t₀/n)/(1/n + β)); with
//!   n = 1 this is REFERENCE.md §9's (m₀ − x₀ + t₀)/(1 − β). Every time is an exact rational.
//! - Reflection from an interface moving with velocity β, of light travelling in direction
//!   s = ±1, scales frequency and energy by D = (1 − sβ)/(1 + sβ): below 1 for a receding
//!   interface, above 1 for an approaching one (photon number is conserved, so energy
//!   scales like frequency; a pulse's duration scales by 1/D). Transmission through a thin
//!   moving interface in vacuum leaves the frequency unchanged.
//! - R and T are the interface's rest-frame coefficients and are taken as independent of
//!   the frequency (the rest-frame frequency ν·√D is irrational in general, so
//!   wavelength-dependent coefficients at moving interfaces are not modelled).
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

/// A validated world with moving interfaces.
#[derive(Debug, Clone, PartialEq)]
pub struct MotionWorld {
    world: World,
    velocities: Vec<Exact>,
    emitted_wavelength: Option<Exact>,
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
        })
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

    /// Sets the emitted wavelength (nm), builder style (ignored unless positive).
    pub fn with_emitted_wavelength(mut self, nm: Exact) -> Self {
        if nm.is_positive() {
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

type Key = (usize, i8, u32, Exact); // interface, direction (+1/−1), bounces, doppler

/// Where pending energy settles.
#[derive(Debug, Clone, Copy)]
enum Settle {
    /// Absorbed by the medium of this cell.
    Medium,
    /// Escaped through this (virtual end) interface.
    Escape,
}

struct Engine<'a> {
    w: &'a MotionWorld,
    budget: &'a Budget,
    frontier: BTreeMap<Exact, HashMap<Key, Exact>>,
    /// Energy that reaches a medium or leaves the world after the moment it was launched
    /// (behind virtual interfaces): booked when the run's time reaches it, as the static
    /// engine does, so a horizon leaves it in flight.
    pending: BTreeMap<Exact, Vec<(Settle, usize, Exact)>>,
    absorbed_interface: Vec<Exact>,
    absorbed_medium: Vec<Exact>,
    escaped: Vec<Exact>,
    work: Vec<Exact>,
    parked: Exact,
    seen: Vec<HashMap<(Exact, u32, Exact), Exact>>,
    terms: usize,
    events: u64,
    peak: usize,
}

impl Engine<'_> {
    /// The estimated memory of the run, for [`Budget::max_memory`]: every live wavefront
    /// (the peak so far) and every stored term at [`memory::TERM_BYTES`] plus three times the
    /// digits of the current weight and its Doppler factor (those of the latest, deepest
    /// level: weights and factors only grow with the bounce count).
    fn memory_estimate(&self, weight: &Exact, doppler: &Exact) -> u64 {
        let bytes = |x: &Exact| (x.numer().bits() + x.denom().bits()).div_ceil(8);
        let per = memory::TERM_BYTES + 3 * (bytes(weight) + bytes(doppler));
        ((self.peak + self.terms) as u64).saturating_mul(per)
    }

    fn live(&self) -> usize {
        self.frontier.values().map(|m| m.len()).sum()
    }

    /// Light of energy `weight` leaves `x` at `t` in direction `s` inside cell `cell`; it is
    /// read by observers, loses energy to media and arrives at the next real interface (or
    /// leaves the world).
    #[allow(clippy::too_many_arguments)]
    fn propagate(
        &mut self,
        mut x: Exact,
        mut t: Exact,
        s: i8,
        mut cell: usize,
        level: u32,
        doppler: &Exact,
        mut weight: Exact,
    ) {
        let world = &self.w.world;
        let n = world.interfaces().len();
        let launched = t.clone();
        loop {
            let k = if s > 0 { cell + 1 } else { cell };
            let medium = &world.media()[cell];
            let index = &medium.index;
            let inv = Exact::one() / index.clone();
            let sign = Exact::from_integer(s.into());
            let p = &world.interfaces()[k].position;
            let beta = &self.w.velocities[k];
            let tm = (p.clone() - x.clone() + sign.clone() * t.clone() * inv.clone())
                / (sign.clone() * inv - beta.clone());
            let xm = p.clone() + beta.clone() * tm.clone();
            for (o, ob) in world.observers().iter().enumerate() {
                let between = if s > 0 {
                    ob.position > x && ob.position < xm
                } else {
                    ob.position < x && ob.position > xm
                };
                let sensitivity = if s > 0 { &ob.from_left } else { &ob.from_right };
                if !between || sensitivity.is_zero() || weight.is_zero() {
                    continue;
                }
                let at = t.clone() + index.clone() * (ob.position.clone() - x.clone()).abs();
                if self.budget.horizon.as_ref().is_some_and(|h| at > *h) {
                    continue;
                }
                let e = weight.clone() * sensitivity.clone();
                let entry = self.seen[o].entry((at, level, doppler.clone()));
                match entry {
                    std::collections::hash_map::Entry::Occupied(mut v) => *v.get_mut() += e,
                    std::collections::hash_map::Entry::Vacant(v) => {
                        v.insert(e);
                        self.terms += 1;
                    }
                }
            }
            if !medium.transmittance.is_one() {
                let lost = weight.clone() * (Exact::one() - medium.transmittance.clone());
                if t == launched {
                    self.absorbed_medium[cell] += lost;
                } else if !lost.is_zero() {
                    // Entered through a virtual interface at t: booked when t is reached.
                    self.pending
                        .entry(t.clone())
                        .or_default()
                        .push((Settle::Medium, cell, lost));
                }
                weight *= &medium.transmittance;
            }
            match &world.kernels()[k] {
                ScatteringKernel::Identity => {
                    let next = if s > 0 {
                        (k + 1 < n).then_some(k)
                    } else {
                        k.checked_sub(1)
                    };
                    match next {
                        Some(c) => {
                            cell = c;
                            x = xm;
                            t = tm;
                        }
                        None => {
                            // Leaves the world through a virtual end at tm: booked then.
                            if !weight.is_zero() {
                                self.pending.entry(tm).or_default().push((
                                    Settle::Escape,
                                    k,
                                    weight,
                                ));
                            }
                            return;
                        }
                    }
                }
                _ => {
                    if !weight.is_zero() {
                        let slot = self.frontier.entry(tm).or_default();
                        *slot
                            .entry((k, s, level, doppler.clone()))
                            .or_insert_with(Exact::zero) += weight;
                    }
                    return;
                }
            }
        }
    }

    /// Light leaving interface `j` at `t` in direction `s`.
    fn depart(&mut self, j: usize, t: &Exact, s: i8, level: u32, doppler: &Exact, weight: Exact) {
        let n = self.w.world.interfaces().len();
        let cell = if s > 0 {
            (j + 1 < n).then_some(j)
        } else {
            j.checked_sub(1)
        };
        match cell {
            Some(c) => self.propagate(
                self.w.position(j, t),
                t.clone(),
                s,
                c,
                level,
                doppler,
                weight,
            ),
            None => self.escaped[j] += weight,
        }
    }

    fn scatter(&mut self, t: &Exact, key: Key, weight: Exact) {
        let (j, s, bounces, doppler) = key;
        self.events += 1;
        match &self.w.world.kernels()[j] {
            ScatteringKernel::Escape | ScatteringKernel::Identity => self.escaped[j] += weight,
            ScatteringKernel::Scatter(sides) => {
                if self.budget.max_bounces.is_some_and(|m| bounces >= m) {
                    self.parked += weight;
                    return;
                }
                // Light travelling right (s > 0) arrives along the normal, on the left side.
                let c = sides.arriving(s > 0);
                let level = bounces + 1;
                self.absorbed_interface[j] += weight.clone() * c.absorptance();
                let beta = Exact::from_integer(s.into()) * self.w.velocities[j].clone();
                let d = (Exact::one() - beta.clone()) / (Exact::one() + beta);
                let reflected = weight.clone() * c.reflectance.clone();
                self.work[j] += reflected.clone() * (d.clone() - Exact::one());
                if !reflected.is_zero() {
                    let dop = doppler.clone() * d.clone();
                    self.depart(j, t, -s, level, &dop, reflected * d);
                }
                let transmitted = weight * c.transmittance.clone();
                if !transmitted.is_zero() {
                    self.depart(j, t, s, level, &doppler, transmitted);
                }
            }
        }
    }

    fn in_flight(&self) -> Exact {
        let mut total = self.parked.clone();
        for p in self.pending.values().flatten() {
            total += &p.2;
        }
        for m in self.frontier.values() {
            for w in m.values() {
                total += w;
            }
        }
        total
    }

    fn run(&mut self) -> StopReason {
        let one = Exact::one();
        for e in self.w.world.emitters() {
            let cell = self
                .w
                .world
                .medium_at(&e.position)
                .expect("validated: emitters lie inside a medium");
            for (s, energy) in [(-1i8, &e.to_left), (1, &e.to_right)] {
                if !energy.is_zero() {
                    self.propagate(
                        e.position.clone(),
                        e.start_time.clone(),
                        s,
                        cell,
                        0,
                        &one,
                        energy.clone(),
                    );
                }
            }
        }
        self.peak = self.live();
        let threshold = self.budget.energy_threshold.clone();
        loop {
            let next_event = self.frontier.first_key_value().map(|(t, _)| t.clone());
            let next_settle = self.pending.first_key_value().map(|(t, _)| t.clone());
            let next = match (&next_event, &next_settle) {
                (Some(a), Some(b)) => a.min(b).clone(),
                (Some(a), None) => a.clone(),
                (None, Some(b)) => b.clone(),
                (None, None) => {
                    return if self.parked.is_zero() {
                        StopReason::Exhausted
                    } else {
                        StopReason::BounceLimit
                    };
                }
            };
            if self.budget.horizon.as_ref().is_some_and(|h| next > *h) {
                return StopReason::Horizon;
            }
            // Settlements first: they are booked whatever budget binds at this time.
            if next_settle.as_ref() == Some(&next) {
                let (_, due) = self.pending.pop_first().expect("non-empty");
                for (kind, site, w) in due {
                    match kind {
                        Settle::Medium => self.absorbed_medium[site] += w,
                        Settle::Escape => self.escaped[site] += w,
                    }
                }
            }
            if next_event.as_ref() != Some(&next) {
                continue;
            }
            let (t, batch) = self.frontier.pop_first().expect("non-empty");
            let mut batch: Vec<(Key, Exact)> = batch.into_iter().collect();
            batch.sort_by(|a, b| {
                (a.0 .0, a.0 .1, a.0 .2, &a.0 .3).cmp(&(b.0 .0, b.0 .1, b.0 .2, &b.0 .3))
            });
            let mut rest = batch.into_iter();
            while let Some((key, weight)) = rest.next() {
                let stop = if threshold.as_ref().is_some_and(|th| {
                    // In flight now: what is still to be processed plus this entry.
                    let mut flying = self.in_flight() + weight.clone();
                    for (_, w) in rest.clone() {
                        flying += w;
                    }
                    flying <= *th
                }) {
                    Some(StopReason::EnergyThreshold)
                } else if self.events >= self.budget.max_events {
                    Some(StopReason::EventLimit)
                } else if self.budget.max_terms.is_some_and(|m| self.terms >= m) {
                    Some(StopReason::TermLimit)
                } else if self
                    .budget
                    .max_memory
                    .is_some_and(|m| self.memory_estimate(&weight, &key.3) > m)
                {
                    Some(StopReason::MemoryLimit)
                } else {
                    None
                };
                if let Some(reason) = stop {
                    let slot = self.frontier.entry(t.clone()).or_default();
                    slot.insert(key, weight);
                    for (k, w) in rest {
                        slot.insert(k, w);
                    }
                    return reason;
                }
                self.scatter(&t, key, weight);
                self.peak = self.peak.max(self.live() + rest.len());
            }
        }
    }
}

/// Renders a world with moving interfaces, exactly, until a budget binds (crossings are
/// checked up to the horizon first).
pub fn render_motion<S: Scalar>(
    world: &MotionWorld,
    budget: &Budget,
) -> Result<MotionRender<S>, MotionError> {
    check_budget(budget)?;
    world.check_crossings(budget.horizon.as_ref())?;
    let n = world.world.interfaces().len();
    let mut engine = Engine {
        w: world,
        budget,
        frontier: BTreeMap::new(),
        pending: BTreeMap::new(),
        absorbed_interface: vec![Exact::zero(); n],
        absorbed_medium: vec![Exact::zero(); world.world.media().len()],
        escaped: vec![Exact::zero(); n],
        work: vec![Exact::zero(); n],
        parked: Exact::zero(),
        seen: vec![HashMap::new(); world.world.observers().len()],
        terms: 0,
        events: 0,
        peak: 0,
    };
    let reason = engine.run();
    let conv = |v: &[Exact]| v.iter().map(S::from_exact).collect::<Vec<S>>();
    let mut ledger = EnergyLedger::line(
        S::from_exact(&world.world.emitted_energy()),
        conv(&engine.absorbed_interface),
        conv(&engine.absorbed_medium),
        conv(&engine.escaped),
        S::from_exact(&engine.in_flight()),
    );
    if world.velocities.iter().any(|b| !b.is_zero()) {
        ledger.work = engine
            .work
            .iter()
            .enumerate()
            .map(|(i, w)| Account {
                element: Element::Interface(i),
                energy: S::from_exact(w),
            })
            .collect();
    }
    let complete_until = match reason {
        StopReason::Exhausted | StopReason::BounceLimit => None,
        StopReason::Horizon => budget.horizon.clone(),
        _ => {
            let e = engine.frontier.first_key_value().map(|(t, _)| t.clone());
            let p = engine.pending.first_key_value().map(|(t, _)| t.clone());
            match (e, p) {
                (Some(a), Some(b)) => Some(a.min(b)),
                (a, b) => a.or(b),
            }
        }
    };
    let mut doppler = Vec::new();
    let mut tprfs = Vec::new();
    for (o, seen) in world.world.observers().iter().zip(&engine.seen) {
        let mut terms: Vec<DopplerTerm<S>> = seen
            .iter()
            .filter(|(_, w)| !w.is_zero())
            .map(|((t, b, d), w)| DopplerTerm {
                time: t.clone(),
                bounces: *b,
                doppler: d.clone(),
                weight: S::from_exact(w),
            })
            .collect();
        terms.sort_by(|a, b| {
            (&a.time, a.bounces, &a.doppler).cmp(&(&b.time, b.bounces, &b.doppler))
        });
        // The merged train sums exactly, then converts.
        let mut merged: BTreeMap<(Exact, u32), Exact> = BTreeMap::new();
        for ((t, b, _), w) in seen {
            *merged.entry((t.clone(), *b)).or_insert_with(Exact::zero) += w;
        }
        tprfs.push(Tprf::impulses(
            &o.name,
            LayeredTrain::from_terms(
                merged
                    .into_iter()
                    .map(|((time, bounces), w)| LayeredImpulse {
                        time,
                        bounces,
                        weight: S::from_exact(&w),
                    })
                    .collect(),
            ),
        ));
        doppler.push(terms);
    }
    Ok(MotionRender {
        render: Render {
            mode: S::MODE,
            dimension: 1,
            tprfs,
            ledger,
            stop: Stop {
                reason,
                events: engine.events,
                peak_live_wavefronts: engine.peak,
                complete_until,
            },
            time_quantum: None,
        },
        doppler,
        emitted_wavelength: world.emitted_wavelength.clone(),
    })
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
