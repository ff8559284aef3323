//! The exact event engine of worlds with moving interfaces.

use super::*;
use crate::scalar::exact_to_f64;
use std::rc::Rc;

/// √x when x is the square of a rational, else `None`.
pub(super) fn exact_sqrt(x: &Exact) -> Option<Exact> {
    if x.is_negative() {
        return None;
    }
    let (p, q) = (x.numer(), x.denom());
    let (rp, rq) = (p.sqrt(), q.sqrt());
    (&rp * &rp == *p && &rq * &rq == *q).then(|| Exact::new(rp, rq))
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
    /// The world at t = 0 (plain worlds: the world at every wavelength).
    base: Rc<World>,
    /// Spectral worlds: the static world resolved at each lab wavelength λ₀/D met so far,
    /// keyed by D.
    lab: HashMap<Exact, Rc<World>>,
    /// Spectral worlds: the kernels of moving interfaces at the rest-frame wavelengths met
    /// so far, keyed by (interface, direction, D before the scattering).
    rest: HashMap<(usize, i8, Exact), ScatteringKernel>,
    /// How many rest-frame wavelengths were rounded to `f64` (D not a rational square).
    approximate: usize,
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
    /// (the peak so far) and every stored term at [`memory::TERM_BYTES`] plus ten times the
    /// bytes of the current weight and its Doppler factor (those of the latest, deepest
    /// level: weights and factors only grow with the bounce count).
    ///
    /// Ten, because each term holds and prints (in decimal, about 2.4 characters per byte)
    /// its weight, time, Doppler factor and wavelength, the last three of the factor's size.
    /// Measured on the receding cavity (`examples/worlds/receding-cavity.json`, unbounded
    /// bounces): with three, budgets of 8, 32 and 64 MiB stopped at a peak resident size of
    /// 34, 101 and 188 MiB (a term held about 9 to 10 times the bytes of the deepest weight
    /// and factor in resident memory); with ten, at 17, 40 and 67 MiB.
    fn memory_estimate(&self, weight: &Exact, doppler: &Exact) -> u64 {
        let bytes = |x: &Exact| (x.numer().bits() + x.denom().bits()).div_ceil(8);
        let per = memory::TERM_BYTES + 10 * (bytes(weight) + bytes(doppler));
        ((self.peak + self.terms) as u64).saturating_mul(per)
    }

    /// The static world seen by light of Doppler factor `doppler` (spectral worlds: resolved
    /// at its lab wavelength λ₀/D; indices are group indices there).
    fn lab_world(&mut self, doppler: &Exact) -> Result<Rc<World>, MotionError> {
        let Some(spectral) = self.w.spectral.as_ref() else {
            return Ok(self.base.clone());
        };
        if doppler.is_one() {
            return Ok(self.base.clone());
        }
        if let Some(w) = self.lab.get(doppler) {
            return Ok(w.clone());
        }
        let emitted = self
            .w
            .emitted_wavelength
            .as_ref()
            .expect("spectral worlds emit at λ₀");
        let lab = emitted.clone() / doppler.clone();
        let w = Rc::new(
            spectral
                .lab_world_at(&lab)
                .map_err(|e| MotionError::Spectral {
                    message: format!(
                        "light Doppler-shifted by D = {} (at {} nm): {e}",
                        format_exact(doppler),
                        format_exact(&lab)
                    ),
                })?,
        );
        self.lab.insert(doppler.clone(), w.clone());
        Ok(w)
    }

    /// The kernel of interface `k` for light travelling in direction `s` with Doppler factor
    /// `doppler`: a static interface's from the lab world; a moving interface's coefficients
    /// of a spectral world at the wavelength seen in its rest frame, λ₀/(D·√d) with d its
    /// reflection's Doppler factor.
    fn kernel(
        &mut self,
        k: usize,
        s: i8,
        doppler: &Exact,
        lab: &World,
    ) -> Result<ScatteringKernel, MotionError> {
        let beta = &self.w.velocities[k];
        let Some(spectral) = self.w.spectral.as_ref() else {
            return Ok(lab.kernels()[k].clone());
        };
        if beta.is_zero() || !spectral.spec().interfaces[k].depends_on_wavelength() {
            return Ok(lab.kernels()[k].clone());
        }
        let key = (k, s, doppler.clone());
        if let Some(kernel) = self.rest.get(&key) {
            return Ok(kernel.clone());
        }
        let emitted = self
            .w
            .emitted_wavelength
            .as_ref()
            .expect("spectral worlds emit at λ₀");
        let d = doppler_factor(s, beta);
        let lab_wavelength = emitted.clone() / doppler.clone();
        let rest = match exact_sqrt(&d) {
            Some(root) => lab_wavelength / root,
            None => {
                self.approximate += 1;
                let x = exact_to_f64(&lab_wavelength) / exact_to_f64(&d).sqrt();
                Exact::from_float(x).ok_or_else(|| MotionError::Spectral {
                    message: format!(
                        "interfaces[{k}]: the rest-frame wavelength of light at {} nm is not finite in f64",
                        format_exact(&lab_wavelength)
                    ),
                })?
            }
        };
        let c = spectral
            .coefficients_at(k, &rest)
            .map_err(|e| MotionError::Spectral {
                message: format!(
                    "interfaces[{k}] moves (β = {}): in its rest frame light of lab wavelength {} nm has {} nm: {e}",
                    format_exact(beta),
                    format_exact(&(emitted.clone() / doppler.clone())),
                    format_exact(&rest)
                ),
            })?;
        let kernel = ScatteringKernel::Scatter(c);
        self.rest.insert(key, kernel.clone());
        Ok(kernel)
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
    ) -> Result<(), MotionError> {
        let world = self.lab_world(doppler)?;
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
            // The kind of a kernel does not depend on the wavelength (the rest-frame
            // coefficients are evaluated when the light scatters, within the budget).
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
                            return Ok(());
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
                    return Ok(());
                }
            }
        }
    }

    /// Light leaving interface `j` at `t` in direction `s`.
    fn depart(
        &mut self,
        j: usize,
        t: &Exact,
        s: i8,
        level: u32,
        doppler: &Exact,
        weight: Exact,
    ) -> Result<(), MotionError> {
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
            None => {
                self.escaped[j] += weight;
                Ok(())
            }
        }
    }

    fn scatter(&mut self, t: &Exact, key: Key, weight: Exact) -> Result<(), MotionError> {
        let (j, s, bounces, doppler) = key;
        self.events += 1;
        let lab = self.lab_world(&doppler)?;
        match self.kernel(j, s, &doppler, &lab)? {
            ScatteringKernel::Escape | ScatteringKernel::Identity => self.escaped[j] += weight,
            ScatteringKernel::Scatter(sides) => {
                if self.budget.max_bounces.is_some_and(|m| bounces >= m) {
                    self.parked += weight;
                    return Ok(());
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
                    self.depart(j, t, -s, level, &dop, reflected * d)?;
                }
                let transmitted = weight * c.transmittance.clone();
                if !transmitted.is_zero() {
                    self.depart(j, t, s, level, &doppler, transmitted)?;
                }
            }
        }
        Ok(())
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

    fn run(&mut self) -> Result<StopReason, MotionError> {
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
                    )?;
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
                    return Ok(if self.parked.is_zero() {
                        StopReason::Exhausted
                    } else {
                        StopReason::BounceLimit
                    });
                }
            };
            if self.budget.horizon.as_ref().is_some_and(|h| next > *h) {
                return Ok(StopReason::Horizon);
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
                } else if self
                    .events
                    .is_multiple_of(crate::transport::Interrupt::EVERY)
                    && self
                        .budget
                        .interrupt
                        .as_ref()
                        .is_some_and(|i| i.requested())
                {
                    Some(StopReason::Interrupted) // polled every `EVERY` events (Ctrl-C, bars)
                } else {
                    None
                };
                if let Some(reason) = stop {
                    let slot = self.frontier.entry(t.clone()).or_default();
                    slot.insert(key, weight);
                    for (k, w) in rest {
                        slot.insert(k, w);
                    }
                    return Ok(reason);
                }
                self.scatter(&t, key, weight)?;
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
        base: Rc::new(world.world.clone()),
        lab: HashMap::new(),
        rest: HashMap::new(),
        approximate: 0,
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
    let reason = engine.run()?;
    let dispersion = match (&world.spectral, &world.emitted_wavelength) {
        (Some(s), Some(l)) => {
            s.dispersion(l)
                .map_err(|e| MotionError::Spectral {
                    message: e.to_string(),
                })?
                .0
        }
        _ => Vec::new(),
    };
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
                omitted: Vec::new(),
            },
            time_quantum: None,
        },
        doppler,
        emitted_wavelength: world.emitted_wavelength.clone(),
        approximate_rest_wavelengths: engine.approximate,
        dispersion,
    })
}
