//! Plans: `Propagate` and `Scatter`, precomputed per (real interface, side of arrival).

use super::arith::Arith;
use super::frontier::ring_layout;
use super::ticks::{time_quantum, Tick};
use crate::line::propagate::{exact_hops, Direction, ExactHop};
use crate::line::world::{ScatteringKernel, World};
use crate::scalar::Exact;
use crate::transport::Budget;
use num_bigint::{BigInt, BigUint};
use num_integer::Integer;
use num_traits::{One, Signed, Zero};

/// One `Propagate` step of a child, with every multiplier relative to its parent's weight.
#[derive(Debug, Clone)]
pub(super) struct ChildPlan<W, T> {
    /// (real interface, direction index) reached, with the arriving multiplier.
    pub(super) target: Option<(u32, u8, W)>,
    pub(super) ticks: T,
    /// (observer, tick offset, multiplier).
    pub(super) observers: Vec<(usize, T, W)>,
    /// (medium, tick offset of its entry, multiplier absorbed).
    pub(super) media: Vec<(usize, T, W)>,
    /// (interface, multiplier) that leaves the world, at the end of the hop (`ticks`).
    pub(super) escape: Option<(usize, W)>,
}

/// What happens to a wavefront arriving at a real interface from one side.
#[derive(Debug, Clone)]
pub(super) enum Plan<W, T> {
    /// S = 0: it leaves the world.
    Escape,
    /// It scatters into children; `absorbed` is the interface's share.
    Scatter {
        absorbed: Option<W>,
        children: Vec<ChildPlan<W, T>>,
    },
}

/// The two plans of a real interface, by direction of travel.
pub(super) type PlanPair<W, T> = [Plan<W, T>; 2];

/// Everything a run needs.
pub(super) struct Prepared<A: Arith, T> {
    pub(super) arith: A,
    pub(super) quantum: Exact,
    /// plans[interface][direction of travel]; `None` for virtual interfaces.
    pub(super) plans: Vec<Option<PlanPair<A::W, T>>>,
    /// Emission children at level 0, with their start ticks.
    pub(super) emissions: Vec<(T, ChildPlan<A::W, T>)>,
    /// The calendar ring's layout (shift, slots) for fixed-width ticks, from the longest hop
    /// plus the spread of start times; `None` for arbitrary-precision ticks (the heap).
    pub(super) ring: Option<(u32, usize)>,
    /// The earliest start tick (where the ring starts).
    pub(super) first_start: Option<T>,
    pub(super) horizon: Option<T>,
}

/// The exact multipliers of a child: `coefficient` times what its hop does.
pub(super) struct ExactChild {
    pub(super) target: Option<(u32, u8, Exact)>,
    pub(super) length: Exact,
    pub(super) observers: Vec<(usize, Exact, Exact)>,
    pub(super) media: Vec<(usize, Exact, Exact)>,
    pub(super) escape: Option<(usize, Exact)>,
}

/// The exact child of `hop` sent with `coefficient`. Parts with a zero multiplier (behind a
/// medium of transmittance 0) are left out: they would only carry zeros.
pub(super) fn exact_child(hop: &ExactHop, coefficient: &Exact) -> ExactChild {
    let c = |x: &Exact| coefficient.clone() * x.clone();
    let arriving = c(&hop.factor);
    let (target, escape) = match hop.target {
        _ if arriving.is_zero() => (None, None),
        Some(k) => (
            Some((k as u32, hop.direction.index() as u8, arriving)),
            None,
        ),
        None => (
            None,
            Some((
                hop.escape_at
                    .expect("a hop without a target leaves the world"),
                arriving,
            )),
        ),
    };
    ExactChild {
        target,
        length: hop.length.clone(),
        observers: hop
            .observers
            .iter()
            .map(|(o, l, f)| (*o, l.clone(), c(f)))
            .filter(|o| !o.2.is_zero())
            .collect(),
        media: hop
            .absorbed
            .iter()
            .map(|(m, l, f)| (*m, l.clone(), c(f)))
            .filter(|m| !m.2.is_zero())
            .collect(),
        escape,
    }
}

pub(super) fn multipliers(child: &ExactChild) -> impl Iterator<Item = &Exact> {
    child
        .target
        .iter()
        .map(|t| &t.2)
        .chain(child.observers.iter().map(|o| &o.2))
        .chain(child.media.iter().map(|m| &m.2))
        .chain(child.escape.iter().map(|e| &e.1))
}

pub(super) enum ExactPlan {
    Escape,
    Scatter {
        absorbed: Exact,
        children: Vec<ExactChild>,
    },
}

pub(super) fn exact_plans(
    world: &World,
    hops: &[[Option<ExactHop>; 2]],
) -> Vec<Option<[ExactPlan; 2]>> {
    world
        .kernels()
        .iter()
        .enumerate()
        .map(|(j, kernel)| match kernel {
            ScatteringKernel::Identity => None,
            ScatteringKernel::Escape => Some([ExactPlan::Escape, ExactPlan::Escape]),
            ScatteringKernel::Scatter(sides) => {
                let plan = |d: Direction| {
                    let side = sides.side(d.arrival_side());
                    let mut children = Vec::new();
                    for (coefficient, out) in
                        [(&side.reflectance, d.reversed()), (&side.transmittance, d)]
                    {
                        if coefficient.is_zero() {
                            continue;
                        }
                        let hop = hops[j][out.index()]
                            .as_ref()
                            .expect("real interfaces have hops");
                        children.push(exact_child(hop, coefficient));
                    }
                    ExactPlan::Scatter {
                        absorbed: side.absorptance(),
                        children,
                    }
                };
                Some([plan(Direction::Left), plan(Direction::Right)])
            }
        })
        .collect()
}

pub(super) fn lcm_of_denominators<'a>(values: impl Iterator<Item = &'a Exact>) -> BigUint {
    let mut l = BigInt::one();
    for v in values {
        l = l.lcm(v.denom());
    }
    l.to_biguint().expect("positive")
}

pub(super) fn convert_child<A: Arith, T: Tick>(
    arith: &A,
    child: &ExactChild,
    quantum: &Exact,
    emission: bool,
) -> Option<ChildPlan<A::W, T>> {
    let ticks = |x: &Exact| -> Option<T> {
        let t = x / quantum;
        debug_assert!(t.is_integer(), "every length is a multiple of the quantum");
        T::from_big(&t.to_integer())
    };
    let m = |x: &Exact| {
        if emission {
            arith.emission_multiplier(x)
        } else {
            arith.event_multiplier(x)
        }
    };
    Some(ChildPlan {
        target: child.target.as_ref().map(|(k, d, f)| (*k, *d, m(f))),
        ticks: ticks(&child.length)?,
        observers: child
            .observers
            .iter()
            .map(|(o, l, f)| Some((*o, ticks(l)?, m(f))))
            .collect::<Option<Vec<_>>>()?,
        media: child
            .media
            .iter()
            .map(|(k, l, f)| Some((*k, ticks(l)?, m(f))))
            .collect::<Option<Vec<_>>>()?,
        escape: child.escape.as_ref().map(|(j, f)| (*j, m(f))),
    })
}

/// The exact part of a run's preparation, shared by every tick width and arithmetic: the
/// hops, the quantum, the exact plans and the common denominators.
pub(super) struct ExactPrep {
    quantum: Exact,
    plans: Vec<Option<[ExactPlan; 2]>>,
    emissions: Vec<(Exact, ExactChild)>,
    d0: BigUint,
    d: BigUint,
    /// The largest tick count the run can reach in `budget.horizon` (plus one hop), or, with
    /// no horizon, in 2³² of its longest hops: what chooses the tick width.
    pub(super) reach: BigInt,
    /// The longest hop plus the spread of start times, in ticks: what lays out the ring.
    span: BigInt,
    horizon: Option<Exact>,
}

impl ExactPrep {
    /// Builds the plans of `world` in exact arithmetic.
    pub(super) fn new(world: &World, budget: &Budget) -> ExactPrep {
        let (hops, emissions) = exact_hops(world);
        let quantum = time_quantum(&hops, &emissions);
        let plans = exact_plans(world, &hops);
        let emissions: Vec<(Exact, ExactChild)> = emissions
            .iter()
            .map(|(_, start, hop, energy)| (start.clone(), exact_child(hop, energy)))
            .collect();
        let d0 = lcm_of_denominators(emissions.iter().flat_map(|(_, c)| multipliers(c)));
        let d = lcm_of_denominators(plans.iter().flatten().flatten().flat_map(|p| {
            match p {
                ExactPlan::Escape => Vec::new(),
                ExactPlan::Scatter { absorbed, children } => std::iter::once(absorbed)
                    .chain(children.iter().flat_map(multipliers))
                    .collect(),
            }
        }));
        let ticks = |x: &Exact| (x / &quantum).ceil().to_integer().abs();
        let children = plans
            .iter()
            .flatten()
            .flatten()
            .flat_map(|p| match p {
                ExactPlan::Escape => &[][..],
                ExactPlan::Scatter { children, .. } => &children[..],
            })
            .chain(emissions.iter().map(|e| &e.1));
        let longest = children.map(|c| ticks(&c.length)).max().unwrap_or_default();
        let latest_start = emissions
            .iter()
            .map(|e| ticks(&e.0))
            .max()
            .unwrap_or_default();
        let starts = emissions
            .iter()
            .map(|e| (&e.0 / &quantum).floor().to_integer());
        let (lo, hi) = starts.fold(
            (None, None),
            |(lo, hi): (Option<BigInt>, Option<BigInt>), s| {
                (
                    Some(lo.map_or(s.clone(), |l| l.min(s.clone()))),
                    Some(hi.map_or(s.clone(), |h| h.max(s))),
                )
            },
        );
        let spread = match (lo, hi) {
            (Some(lo), Some(hi)) => hi - lo,
            _ => BigInt::zero(),
        };
        let span = &longest + spread;
        let reach = match &budget.horizon {
            Some(h) => latest_start.max(ticks(h)) + &longest,
            None => latest_start + longest * BigInt::from(1u64 << 32),
        };
        ExactPrep {
            quantum,
            plans,
            emissions,
            d0,
            d,
            reach,
            span,
            horizon: budget.horizon.clone(),
        }
    }

    /// The plans in the run's arithmetic and tick width, or `None` if a tick count does not
    /// fit `T`.
    pub(super) fn convert<A: Arith, T: Tick>(
        &self,
        make_arith: impl Fn(&BigUint, &BigUint) -> A,
    ) -> Option<Prepared<A, T>> {
        let quantum = &self.quantum;
        let arith = make_arith(&self.d0, &self.d);
        let mut out_plans = Vec::with_capacity(self.plans.len());
        for p in &self.plans {
            let Some(pair) = p else {
                out_plans.push(None);
                continue;
            };
            let mut converted = Vec::with_capacity(2);
            for plan in pair {
                converted.push(match plan {
                    ExactPlan::Escape => Plan::Escape,
                    ExactPlan::Scatter { absorbed, children } => {
                        let mut cs = Vec::new();
                        for c in children {
                            cs.push(convert_child(&arith, c, quantum, false)?);
                        }
                        Plan::Scatter {
                            absorbed: (!absorbed.is_zero())
                                .then(|| arith.event_multiplier(absorbed)),
                            children: cs,
                        }
                    }
                });
            }
            let right = converted.pop().expect("two plans");
            let left = converted.pop().expect("two plans");
            out_plans.push(Some([left, right]));
        }
        let mut out_emissions: Vec<(T, ChildPlan<A::W, T>)> = Vec::new();
        for (start, c) in &self.emissions {
            let start_ticks = T::from_big(&(start / quantum).to_integer())?;
            out_emissions.push((start_ticks, convert_child(&arith, c, quantum, true)?));
        }
        let first_start = out_emissions.iter().map(|e| &e.0).min().cloned();
        let horizon = match &self.horizon {
            Some(h) => Some(T::from_big(&(h / quantum).floor().to_integer())?),
            None => None,
        };
        Some(Prepared {
            arith,
            quantum: quantum.clone(),
            plans: out_plans,
            emissions: out_emissions,
            ring: T::FIXED.then(|| ring_layout(&self.span)),
            first_start,
            horizon,
        })
    }
}
