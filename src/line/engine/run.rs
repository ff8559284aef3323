//! The run: the Neumann series in time order, until a budget binds.

use super::arith::{exact_arith, Arith, FloatArith};
use super::frontier::{Entry, Frontier, Kind};
use super::plan::{ChildPlan, ExactPrep, Plan, Prepared};
use super::ticks::{Overflow, Tick, I256};
use crate::line::world::World;
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{exact_to_f64, Exact, Scalar};
use crate::transport::{memory, Budget, EnergyLedger, Interrupt, Render, Stop, StopReason, Tprf};
use num_bigint::{BigInt, BigUint};
use rustc_hash::FxHashMap;

/// Per-level accumulators: acc[element][level].
struct Levels<W> {
    pub(super) acc: Vec<Vec<W>>,
    /// The number of accumulators, for the memory estimate.
    pub(super) slots: u64,
}

impl<W: Clone> Levels<W> {
    pub(super) fn new(elements: usize) -> Self {
        Self {
            acc: vec![Vec::new(); elements],
            slots: 0,
        }
    }

    #[inline]
    pub(super) fn add<A: Arith<W = W>>(&mut self, arith: &A, element: usize, level: u32, x: &W) {
        let row = &mut self.acc[element];
        let level = level as usize;
        if row.len() <= level {
            self.slots += (level + 1 - row.len()) as u64;
            row.resize(level + 1, arith.zero());
        }
        arith.add(&mut row[level], x);
    }

    pub(super) fn values<A: Arith<W = W>, S: Scalar>(&self, arith: &A) -> Vec<S> {
        self.acc
            .iter()
            .map(|row| {
                let mut total = S::zero();
                for (level, w) in row.iter().enumerate() {
                    if !arith.is_zero(w) {
                        total += &arith.value::<S>(w, level as u32);
                    }
                }
                total
            })
            .collect()
    }
}

struct Run<'a, A: Arith, T> {
    pub(super) prep: &'a Prepared<A, T>,
    pub(super) budget: &'a Budget,
    pub(super) frontier: Frontier<A::W, T>,
    pub(super) absorbed_interface: Levels<A::W>,
    pub(super) absorbed_medium: Levels<A::W>,
    pub(super) escaped: Levels<A::W>,
    pub(super) parked: Levels<A::W>,
    /// Energy absorbed or escaped so far, approximately (only with an energy threshold).
    pub(super) settled: f64,
    pub(super) track_settled: bool,
    pub(super) seen: Vec<FxHashMap<(T, u32), A::W>>,
    pub(super) terms: usize,
    pub(super) events: u64,
    pub(super) peak_live: usize,
    /// Whether a reading was dropped because it is after the horizon.
    pub(super) beyond_horizon: bool,
    /// The time of the batch a budget stopped the run in (event, term and energy limits).
    pub(super) stopped_at: Option<T>,
    /// The highest bounce level reached.
    pub(super) max_level: u32,
    /// The estimated bytes of the stored terms (see [`crate::transport::memory`]).
    pub(super) term_bytes: u64,
}

impl<'a, A: Arith, T: Tick> Run<'a, A, T> {
    pub(super) fn new(prep: &'a Prepared<A, T>, budget: &'a Budget, world: &World) -> Self {
        let frontier = match (prep.ring, &prep.first_start) {
            (Some((shift, slots)), Some(start)) => Frontier::ring(shift, slots, start),
            _ => Frontier::heap(),
        };
        let interfaces = world.interfaces().len();
        Run {
            prep,
            budget,
            frontier,
            absorbed_interface: Levels::new(interfaces),
            absorbed_medium: Levels::new(world.media().len()),
            escaped: Levels::new(interfaces),
            parked: Levels::new(1),
            settled: 0.0,
            track_settled: budget.energy_threshold.is_some(),
            seen: vec![FxHashMap::default(); world.observers().len()],
            terms: 0,
            events: 0,
            peak_live: 0,
            beyond_horizon: false,
            stopped_at: None,
            max_level: 0,
            term_bytes: 0,
        }
    }

    /// The estimated memory of the run so far and of its result (see
    /// [`crate::transport::memory`]): live wavefronts, per-level accounts and denominators,
    /// stored terms.
    fn memory_estimate(&self) -> u64 {
        let arith = &self.prep.arith;
        let digits = arith.weight_bytes(self.max_level);
        let fixed = std::mem::size_of::<A::W>() as u64;
        let live = (self.frontier.entries() as u64).saturating_mul(memory::LIVE_BYTES + digits);
        let slots = self.absorbed_interface.slots
            + self.absorbed_medium.slots
            + self.escaped.slots
            + self.parked.slots;
        // Accounts at level k hold about k/K of the top level's digits: half on average.
        let accounts = slots.saturating_mul(fixed + digits / 2 + 1);
        live.saturating_add(accounts)
            .saturating_add(arith.cache_bytes(self.max_level))
            .saturating_add(self.term_bytes)
    }

    #[inline]
    pub(super) fn settle(&mut self, w: &A::W, level: u32) {
        if self.track_settled {
            self.settled += self.prep.arith.approx(w, level);
        }
    }

    /// Books energy that reaches medium or interface `site` at `ticks`: now when that is
    /// now (`offset` zero), else as a settlement entry of the frontier, booked when the run's
    /// time reaches it.
    #[allow(clippy::too_many_arguments)]
    fn settle_at(
        &mut self,
        kind: Kind,
        site: usize,
        ticks: &T,
        offset: &T,
        level: u32,
        x: A::W,
    ) -> Result<(), Overflow> {
        if self.prep.arith.is_zero(&x) {
            return Ok(());
        }
        if offset.is_zero() {
            self.book(kind, site, level, &x);
        } else {
            let t = ticks.plus(offset).ok_or(Overflow)?;
            self.frontier.push(
                &self.prep.arith,
                t,
                Entry {
                    site: site as u32,
                    kind,
                    bounces: level,
                    weight: x,
                },
            );
        }
        Ok(())
    }

    /// Books absorbed or escaped energy in the ledger.
    fn book(&mut self, kind: Kind, site: usize, level: u32, x: &A::W) {
        let arith = &self.prep.arith;
        match kind {
            Kind::Absorbed => self.absorbed_medium.add(arith, site, level, x),
            Kind::Escaped => self.escaped.add(arith, site, level, x),
            Kind::Arrival(_) => unreachable!("arrivals are scattered, not booked"),
        }
        self.settle(x, level);
    }

    /// `Propagate`: a child of a parent of weight `w` (at `level − 1`, or the emission) leaves
    /// along its plan at `ticks`; observers read it, media absorb their share when it enters
    /// them, and it arrives at the next real interface or leaves the world.
    pub(super) fn propagate(
        &mut self,
        child: &ChildPlan<A::W, T>,
        ticks: &T,
        level: u32,
        w: &A::W,
    ) -> Result<(), Overflow> {
        let arith = &self.prep.arith;
        for (o, offset, m) in &child.observers {
            let t = ticks.plus(offset).ok_or(Overflow)?;
            if self.prep.horizon.as_ref().is_some_and(|h| t > *h) {
                self.beyond_horizon = true;
                continue;
            }
            let x = arith.mul(w, m);
            if arith.is_zero(&x) {
                // Nothing to read (an f64 underflow): no term.
                continue;
            }
            let map = &mut self.seen[*o];
            match map.get_mut(&(t.clone(), level)) {
                Some(acc) => arith.add(acc, &x),
                None => {
                    map.insert((t, level), x);
                    self.terms += 1;
                    self.term_bytes = self
                        .term_bytes
                        .saturating_add(memory::TERM_BYTES + 3 * arith.weight_bytes(level));
                }
            }
        }
        for (k, offset, m) in &child.media {
            let x = arith.mul(w, m);
            self.settle_at(Kind::Absorbed, *k, ticks, offset, level, x)?;
        }
        if let Some((j, m)) = &child.escape {
            let x = self.prep.arith.mul(w, m);
            self.settle_at(Kind::Escaped, *j, ticks, &child.ticks, level, x)?;
        }
        if let Some((k, d, m)) = &child.target {
            let arith = &self.prep.arith;
            let x = arith.mul(w, m);
            if !arith.is_zero(&x) {
                let t = ticks.plus(&child.ticks).ok_or(Overflow)?;
                self.frontier.push(
                    arith,
                    t,
                    Entry {
                        site: *k,
                        kind: Kind::Arrival(*d),
                        bounces: level,
                        weight: x,
                    },
                );
            }
        }
        Ok(())
    }

    /// `Scatter`: a merged wavefront arriving at a real interface at `ticks`.
    pub(super) fn scatter(&mut self, ticks: &T, e: &Entry<A::W>) -> Result<(), Overflow> {
        let prep = self.prep;
        let arith = &prep.arith;
        let j = e.site as usize;
        let Kind::Arrival(d) = e.kind else {
            self.book(e.kind, j, e.bounces, &e.weight);
            return Ok(());
        };
        let plan = &prep.plans[j]
            .as_ref()
            .expect("only real interfaces are targets")[d as usize];
        match plan {
            Plan::Escape => {
                self.escaped.add(arith, j, e.bounces, &e.weight);
                self.settle(&e.weight, e.bounces);
            }
            Plan::Scatter { absorbed, children } => {
                if self.budget.max_bounces.is_some_and(|m| e.bounces >= m) {
                    self.parked.add(arith, 0, e.bounces, &e.weight);
                    return Ok(());
                }
                let level = e.bounces + 1;
                self.max_level = self.max_level.max(level);
                if let Some(m) = absorbed {
                    let x = arith.mul(&e.weight, m);
                    self.absorbed_interface.add(arith, j, level, &x);
                    self.settle(&x, level);
                }
                for child in children {
                    self.propagate(child, ticks, level, &e.weight)?;
                }
            }
        }
        Ok(())
    }

    /// Runs until a budget binds.
    pub(super) fn run(&mut self, emitted: f64) -> Result<StopReason, Overflow> {
        let prep = self.prep;
        // Emission multipliers already include the energy: the parent weight is 1.
        let unit = prep.arith.one();
        for (start, child) in &prep.emissions {
            self.propagate(child, start, 0, &unit)?;
        }
        self.peak_live = self.frontier.wavefronts();
        let threshold = self.budget.energy_threshold.as_ref().map(exact_to_f64);
        let mut batch: Vec<Entry<A::W>> = Vec::new();
        loop {
            let Some(t) = self.frontier.next_time() else {
                // Nothing left to process. Readings dropped past the horizon mean the train
                // is not complete: the horizon stopped it.
                return Ok(if self.beyond_horizon {
                    StopReason::Horizon
                } else if self.parked.acc[0].is_empty() {
                    StopReason::Exhausted
                } else {
                    StopReason::BounceLimit
                });
            };
            if prep.horizon.as_ref().is_some_and(|h| t > *h) {
                return Ok(StopReason::Horizon);
            }
            self.frontier.take(&prep.arith, &t, &mut batch);
            // Settlements first: they are booked whatever budget binds at this time.
            batch.retain(|e| {
                if e.is_settlement() {
                    self.book(e.kind, e.site as usize, e.bounces, &e.weight);
                    false
                } else {
                    true
                }
            });
            let mut stop = None;
            let mut done = 0;
            for e in batch.iter() {
                if let Some(threshold) = threshold {
                    if emitted - self.settled <= threshold {
                        stop = Some(StopReason::EnergyThreshold);
                        break;
                    }
                }
                if self.events >= self.budget.max_events {
                    stop = Some(StopReason::EventLimit);
                    break;
                }
                if self.budget.max_terms.is_some_and(|m| self.terms >= m) {
                    stop = Some(StopReason::TermLimit);
                    break;
                }
                if self
                    .budget
                    .max_memory
                    .is_some_and(|m| self.memory_estimate() > m)
                {
                    stop = Some(StopReason::MemoryLimit);
                    break;
                }
                if self.events.is_multiple_of(Interrupt::EVERY)
                    && self
                        .budget
                        .interrupt
                        .as_ref()
                        .is_some_and(|i| i.requested())
                {
                    stop = Some(StopReason::Interrupted);
                    break;
                }
                self.events += 1;
                self.scatter(&t, e)?;
                done += 1;
            }
            self.peak_live = self
                .peak_live
                .max(self.frontier.wavefronts() + batch.len() - done);
            if let Some(reason) = stop {
                for e in batch.drain(done..) {
                    self.frontier.push(&prep.arith, t.clone(), e);
                }
                self.stopped_at = Some(t);
                return Ok(reason);
            }
        }
    }
}

fn run_with<S: Scalar, A: Arith, T: Tick>(
    world: &World,
    budget: &Budget,
    exact: &ExactPrep,
    make_arith: impl Fn(&BigUint, &BigUint) -> A,
) -> Option<Render<Exact, S>> {
    let prep: Prepared<A, T> = exact.convert(make_arith)?;
    let mut run = Run::new(&prep, budget, world);
    let emitted_f64 = exact_to_f64(&world.emitted_energy());
    let reason = run.run(emitted_f64).ok()?;
    let arith = &prep.arith;
    // In flight: everything still live, plus what the bounce limit held back.
    // Summed per level in the run's arithmetic first, then converted once per level.
    let mut live = Levels::new(1);
    for (level, w) in run.frontier.weights() {
        live.add(arith, 0, level, &w);
    }
    let mut in_flight: S = run.parked.values::<A, S>(arith).remove(0);
    in_flight += &live.values::<A, S>(arith).remove(0);
    let ledger = EnergyLedger::line(
        S::from_exact(&world.emitted_energy()),
        run.absorbed_interface.values(arith),
        run.absorbed_medium.values(arith),
        run.escaped.values(arith),
        in_flight,
    );
    let q = &prep.quantum;
    // Times are exact in both modes: ticks × quantum.
    let time_of = |t: &T| -> Exact { Exact::from_integer(t.to_big()) * q };
    let complete_until = match reason {
        StopReason::Exhausted | StopReason::BounceLimit => None,
        StopReason::Horizon => budget.horizon.clone(),
        _ => run
            .stopped_at
            .as_ref()
            .map(|t| Exact::from_integer(t.to_big()) * q),
    };
    let tprfs = world
        .observers()
        .iter()
        .zip(run.seen.iter())
        .map(|(o, seen)| {
            let mut terms: Vec<(&T, u32, &A::W)> =
                seen.iter().map(|((t, b), w)| (t, *b, w)).collect();
            terms.sort_unstable_by(|a, b| (a.0, a.1).cmp(&(b.0, b.1)));
            Tprf::impulses(
                &o.name,
                LayeredTrain::from_terms(
                    terms
                        .into_iter()
                        .map(|(t, b, w)| LayeredImpulse {
                            time: time_of(t),
                            bounces: b,
                            weight: arith.value::<S>(w, b),
                        })
                        .collect(),
                ),
            )
        })
        .collect();
    Some(Render {
        mode: S::MODE,
        dimension: 1,
        tprfs,
        ledger,
        stop: Stop {
            reason,
            events: run.events,
            peak_live_wavefronts: run.peak_live,
            complete_until,
            omitted: Vec::new(),
        },
        time_quantum: Some(prep.quantum.clone()),
    })
}

/// Runs the series for `world` in the scalar `S`: with integer-numerator arithmetic in exact
/// mode and `f64` otherwise.
///
/// Ticks are `i64` when the run's reach (the horizon plus a hop, or 2³² of the longest hops
/// without a horizon) fits, else `i128`, else 256 bits inline, else `BigInt`; if a tick count
/// overflows anyway the run is repeated with the next wider ticks (the result is the same).
/// So a fine quantum (positions written as long decimals) costs only wider inline integers
/// on the same calendar ring (up to quanta about 2⁻²⁰⁰ of the world's times), and arbitrary
/// precision beyond.
pub(crate) fn render<S: Scalar>(world: &World, budget: &Budget) -> Render<Exact, S> {
    let exact = ExactPrep::new(world, budget);
    let emitted = world.emitted_energy().ceil().to_integer().bits();
    let exact_arith = |d0: &BigUint, d: &BigUint| exact_arith(d0, d, emitted);
    let widths = [i64::MAX.into(), i128::MAX.into(), I256::max_big()];
    let first = widths
        .iter()
        .take_while(|max: &&BigInt| exact.reach > **max)
        .count();
    let run = |width: usize| -> Option<Render<Exact, S>> {
        match (S::EXACT, width) {
            (true, 0) => run_with::<S, _, i64>(world, budget, &exact, exact_arith),
            (true, 1) => run_with::<S, _, i128>(world, budget, &exact, exact_arith),
            (true, 2) => run_with::<S, _, I256>(world, budget, &exact, exact_arith),
            (true, _) => run_with::<S, _, BigInt>(world, budget, &exact, exact_arith),
            (false, 0) => run_with::<S, _, i64>(world, budget, &exact, |_, _| FloatArith),
            (false, 1) => run_with::<S, _, i128>(world, budget, &exact, |_, _| FloatArith),
            (false, 2) => run_with::<S, _, I256>(world, budget, &exact, |_, _| FloatArith),
            (false, _) => run_with::<S, _, BigInt>(world, budget, &exact, |_, _| FloatArith),
        }
    };
    (first..=3)
        .find_map(run)
        .expect("arbitrary-precision ticks cannot overflow")
}
