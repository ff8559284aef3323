//! The 2D transport: beam tracing from every emitter, level by level in bounce count, with
//! every observer's arrivals, the energy ledger, budgets and stop reasons.
//!
//! Each level's beams are traced in parallel (rayon); a level's children form the next level
//! (virtual segments do not scatter, so what passes them stays in the level). Memory holds
//! the live beams of two levels, not the paths explored.
//!
//! **Budgets** are those of [`Budget`]: the horizon (every arrival with τ ≤ horizon is in the
//! result; rays still on their way at the horizon are in flight), the bounce limit (beams that
//! would scatter more often are held, in flight), the energy threshold (checked after each
//! level: stop once the energy in flight is at most it), `max_events` (beams traced) and
//! `max_terms` (arrivals), also checked after each level.
//!
//! **The ledger**: emitted = absorbed (per segment and per medium) + escaped (per boundary
//! segment, and out of the world's bounding box) + in flight, up to the stated error
//! ([`LedgerError::bound`]): the quadrature error estimates of varying sub-beams and the
//! rounding of the sums (closed forms where nothing varies along a beam). The residual
//! between a beam's energy and the sum over its sub-beams ([`LedgerError::residual`]) is not
//! part of the bound: both are quadratures of the same rays' energy, so it is covered by
//! their error estimates, and a lost or doubled ray range shows as an unbalanced ledger.

use crate::plane::arrival::Arrival;
use crate::plane::beam::{Beam, Param};
use crate::plane::chain::{Event, Launch};
use crate::plane::chain_time::ChainTime;
use crate::plane::energy::WorldBox;
use crate::plane::geometry::Point;
use crate::plane::scene::Scene;
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{exact_to_f64, Exact};
use crate::time::Time;
use crate::transport::{
    check_budget, Account, Budget, Element, EnergyLedger, Interrupt, Render, Stop, StopReason,
    Tprf, TransportError,
};
use num_traits::{One, Zero};
use rayon::prelude::*;
use std::sync::Arc;

mod launch;
mod process;

use launch::launches;
pub(crate) use process::Origin;
use process::{process, Ctx, Out};

/// How to run a 2D render.
///
/// # Example
/// ```
/// use tprf::plane::RenderOptions;
/// let o = RenderOptions::new(tprf::Budget::new().with_max_bounces(4)).with_tree(1000);
/// assert_eq!(o.tree_limit, Some(1000));
/// ```
#[derive(Debug, Clone)]
pub struct RenderOptions {
    /// The budgets.
    pub budget: Budget,
    /// Record the beam tree (every traced sub-beam) up to this many legs, for figures.
    pub tree_limit: Option<usize>,
    /// Trace each level's beams in parallel.
    pub parallel: bool,
    /// Compute the multi-bounce diffuse layers k = 2..=K of the Lambertian segments
    /// ([`crate::plane::diffuse::diffuse_layers`]) and add them to every channel as
    /// continuous terms of bounce count k, their energy to the ledger's accounts (`None`:
    /// the single bounce only). K is the smaller of the layers' and the budget's bounce
    /// limits; the layers' bins must end at or before the budget's horizon.
    pub diffuse: Option<crate::plane::diffuse::LayerOptions>,
}

impl RenderOptions {
    /// Options with a budget, no tree, in parallel.
    pub fn new(budget: Budget) -> Self {
        Self {
            budget,
            tree_limit: None,
            parallel: true,
            diffuse: None,
        }
    }

    /// Adds the multi-bounce diffuse layers (builder style; see [`RenderOptions::diffuse`]).
    pub fn with_diffuse_layers(mut self, layers: crate::plane::diffuse::LayerOptions) -> Self {
        self.diffuse = Some(layers);
        self
    }

    /// Records the beam tree up to `limit` legs (builder style).
    pub fn with_tree(mut self, limit: usize) -> Self {
        self.tree_limit = Some(limit);
        self
    }

    /// Runs on one thread (builder style).
    pub fn sequential(mut self) -> Self {
        self.parallel = false;
        self
    }
}

/// What is known about the chains behind one term of a 2D response: its segments, how many
/// chains merged into it (at a proven-equal time), its exact weight when rational.
#[derive(Debug, Clone)]
pub struct ChainInfo {
    /// The emitter.
    pub emitter: usize,
    /// The segments met, in order (of the first chain when several merged).
    pub segments: Vec<usize>,
    /// How many chains were merged into this term (0 if they could not be matched).
    pub chains: usize,
    /// The reading as an exact rational, when every factor of every merged chain is
    /// rational (a collimated beam through rational coefficients).
    pub weight_exact: Option<Exact>,
    /// Whether the observer lies exactly on a beam edge or a grazed endpoint (read at half
    /// weight from each side).
    pub edge: bool,
    /// Whether some decision behind this term could not be certified.
    pub undecided: bool,
    pub(crate) origin: Option<Arc<Origin>>,
}

impl ChainInfo {
    /// The vertices of the (first) chain's path, from the emitter to `observer` (`f64`).
    pub fn path(&self, scene: &Scene, observer: &Point) -> Vec<(f64, f64)> {
        let mut pts = Vec::new();
        let Some(origin) = &self.origin else {
            return pts;
        };
        let (launch, events, u) = &**origin;
        let Some(mut r) = crate::plane::chain::start(launch, u) else {
            return pts;
        };
        pts.push((r.ox, r.oy));
        for e in events {
            if crate::plane::chain::step(scene, &mut r, e).is_none() {
                break;
            }
            pts.push((r.ox, r.oy));
        }
        pts.push(observer.to_f64());
        pts
    }
}

/// One term of a 2D response (a view into a [`PlaneRender`]): the shared term (time,
/// bounces, weight) and, through `Deref`, its [`ChainInfo`].
#[derive(Debug, Clone, Copy)]
pub struct TermView<'a> {
    /// When it arrives.
    pub time: &'a ChainTime,
    /// Scattering events on its chains.
    pub bounces: u32,
    /// The reading.
    pub weight: f64,
    /// The chains behind it.
    pub info: &'a ChainInfo,
}

impl std::ops::Deref for TermView<'_> {
    type Target = ChainInfo;
    fn deref(&self) -> &ChainInfo {
        self.info
    }
}

/// The error the 2D ledger balances to: |imbalance| ≤ [`LedgerError::bound`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LedgerError {
    /// Σ |quadrature error estimates| of the sub-beams whose energies were integrated
    /// numerically (Fresnel coefficients, absorption or the horizon varying along them).
    pub quadrature_error: f64,
    /// Σ (a beam's energy − Σ its sub-beams' energies): zero in exact arithmetic, rounding and
    /// quadrature differences here.
    pub residual: f64,
    /// How many energies were summed into the ledger (sub-beams and launches), for the
    /// rounding part of the bound.
    pub sums: u64,
}

impl LedgerError {
    /// The stated bound on |imbalance|: the quadrature error estimates, plus the rounding of
    /// `sums` recursive summations of energies that total at most the emitted energy per
    /// generation (≤ 8·ε·(sums + accounts)·max(emitted, 1), with a factor 8 for the few
    /// rounded operations behind each energy).
    ///
    /// The imbalance is the residual between beams and their sub-beams plus that rounding; the
    /// residual is the difference of two quadratures of the same rays' energy (the parent's
    /// reflected or transmitted part, the child's own integral), so its size is covered by
    /// their error estimates. The estimates are Gauss–Kronrod (7–15) differences on pieces
    /// split at every kink of the integrand (critical angles met now or earlier, horizon
    /// crossings): estimates, not proofs, but reliable on such smooth pieces.
    pub fn bound(&self, ledger: &EnergyLedger<f64>) -> f64 {
        let n = (ledger.absorbed.len() + ledger.escaped.len()) as f64 + self.sums as f64;
        self.quadrature_error + 8.0 * f64::EPSILON * n * ledger.emitted.abs().max(1.0)
    }
}

/// Counts of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlaneStats {
    /// Beams traced.
    pub beams: u64,
    /// Sub-beams (legs from a window to a segment).
    pub sub_beams: u64,
    /// Arrivals at observers (before merging).
    pub arrivals: u64,
    /// The most beams alive at once.
    pub peak_live_beams: usize,
    /// Decisions that could not be certified (counted, resolved by the midpoint).
    pub undecided: u64,
    /// Neighbouring terms whose times could neither be separated nor proven equal.
    pub unmerged_pairs: u64,
}

/// One leg of the beam tree: a sub-beam from its window to the segment it meets.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BeamLeg {
    /// The beam it belongs to.
    pub beam: u64,
    /// The beam's parent.
    pub parent: Option<u64>,
    /// Scattering events before it.
    pub bounces: u32,
    /// The segment met (`None`: out of the world).
    pub hit: Option<usize>,
    /// The energy that left the window.
    pub energy: f64,
    /// Its emission parameters.
    pub lo: f64,
    /// Its emission parameters.
    pub hi: f64,
    /// The segments met before it.
    pub chain: Vec<usize>,
    #[serde(skip)]
    pub(crate) launch: Arc<Launch>,
    #[serde(skip)]
    pub(crate) events: Vec<Event>,
    /// The medium it travels in.
    pub medium: usize,
}

/// The recorded beam tree (the seed's wavefront tree in 2D), serialisable for figures.
#[derive(Debug, Clone, Default, serde::Serialize)]
pub struct BeamTree {
    /// The legs, level by level.
    pub legs: Vec<BeamLeg>,
    /// Whether the limit cut the recording short.
    pub truncated: bool,
}

/// The result of a 2D render: the shared [`Render`] (one TPRF per point observer and per
/// camera pixel, the ledger with accounts per segment, medium and the outside, the stop),
/// and what only 2D has: the chains behind each term, the ledger's stated error, counts and
/// the beam tree.
#[derive(Debug, Clone)]
pub struct PlaneRender {
    /// The render, in the shared result type (dimension 2, `f64` weights).
    pub render: Render<ChainTime, f64>,
    /// For each TPRF, for each of its terms (in order), the chains behind it.
    pub chains: Vec<Vec<ChainInfo>>,
    /// The error the ledger balances to.
    pub ledger_error: LedgerError,
    /// Counts.
    pub stats: PlaneStats,
    /// The beam tree, when asked for.
    pub tree: Option<BeamTree>,
    /// The scene observer behind each TPRF.
    pub observer_of: Vec<usize>,
    /// The multi-bounce diffuse layers, when asked for ([`RenderOptions::diffuse`]): their
    /// refinement levels, stop reason, per-bin errors and tail bound.
    pub diffuse: Option<crate::plane::diffuse::DiffuseLayers>,
}

impl PlaneRender {
    /// The terms of TPRF `i` with their chains.
    pub fn terms(&self, i: usize) -> Vec<TermView<'_>> {
        self.render.tprfs[i]
            .terms
            .terms()
            .iter()
            .zip(&self.chains[i])
            .map(|(t, info)| TermView {
                time: &t.time,
                bounces: t.bounces,
                weight: t.weight,
                info,
            })
            .collect()
    }

    /// The ledger.
    pub fn ledger(&self) -> &EnergyLedger<f64> {
        &self.render.ledger
    }

    /// The stop.
    pub fn stop(&self) -> &Stop {
        &self.render.stop
    }

    /// The stated bound on the ledger's imbalance.
    pub fn error_bound(&self) -> f64 {
        self.ledger_error.bound(&self.render.ledger)
    }

    /// Whether the ledger balances to its stated error.
    pub fn balanced(&self) -> bool {
        self.render.ledger.imbalance().abs() <= self.error_bound()
    }

    /// The TPRFs of scene observer `k` (one, or one per pixel), with their indices.
    pub fn of(&self, k: usize) -> impl Iterator<Item = (usize, &Tprf<ChainTime, f64>)> {
        self.render
            .tprfs
            .iter()
            .enumerate()
            .filter(move |(i, _)| self.observer_of[*i] == k)
    }
}

/// The estimated bytes of one live beam of a 2D render, for the memory budget
/// ([`Budget::max_memory`](crate::Budget::max_memory)): the beam, its share of the chain and
/// launch it points to, its exact ray parameters and the per-level work it causes.
///
/// Calibrated on the mirror box (`examples/scenes/mirror-box.json`, `--horizon 200
/// --bounces 40`): with 1 KiB per beam, budgets of 8, 16 and 32 MiB stopped at a peak
/// resident size of 76, 124 and 255 MiB, about 8 KiB per counted beam above the 8 MiB of an
/// empty render. 10 KiB leaves a margin over that.
pub const PLANE_BEAM_BYTES: u64 = 10 * 1024;
/// The estimated bytes of one arrival of a 2D render: the arrival, its term and its report
/// text, beyond its chain's events ([`PLANE_EVENT_BYTES`] each).
///
/// Calibrated on a mirror box with 322 point observers (`--horizon 80 --bounces 12`):
/// unbudgeted runs grew by about 1.3 KiB per term; with 1 KiB per arrival and nothing per
/// event, budgets of 8, 32 and 64 MiB stopped at a peak resident size of 22, 64 and 122 MiB,
/// and with this figure and [`PLANE_EVENT_BYTES`] at 22, 38 and 65 MiB (an empty render is
/// about 8 MiB).
pub const PLANE_ARRIVAL_BYTES: u64 = 1536;
/// The estimated bytes of one recorded leg of a beam tree, with its JSON text, beyond its
/// chain's events ([`PLANE_EVENT_BYTES`] each).
pub const PLANE_LEG_BYTES: u64 = 1024;
/// The estimated bytes of one scattering event in the chain behind an arrival or a recorded
/// leg (the event, the chain's segment list and their report text).
///
/// Measured on a collimated beam between two lossless mirrors, whose k-th arrival and k-th
/// leg carry k events (so a run of B bounces holds about B²/2): peak resident size grew by
/// 64 bytes per arrival event (render) and 75 per leg event (`tprf tree`) between B = 1000,
/// 2000 and 4000. Without this term that render at an 8 MiB budget reached 2 GiB (and a
/// 10⁵-bounce tree passed the 2 GiB budget and grew past 12 GiB); with it, budgets of 8, 32
/// and 64 MiB stop at 14, 30 and 51 MiB.
pub const PLANE_EVENT_BYTES: u64 = 96;

/// Renders every observer's response of a 2D scene.
///
/// # Example
/// A point source between two parallel mirrors (the image method): the observer sees the
/// direct light, then one reflection from each mirror, at the unfolded distances.
/// ```
/// use tprf::plane::*;
/// use tprf::time::Time;
/// let half = tprf::parse_exact("1/2").unwrap();
/// let scene = SceneSpec::new("two mirrors")
///     .segment(SegmentSpec::new("top", Point::new_i(-100, 1), Point::new_i(100, 1), Material::mirror(half.clone())))
///     .segment(SegmentSpec::new("bottom", Point::new_i(100, -1), Point::new_i(-100, -1), Material::mirror(half)))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(3, 0))))
///     .build().unwrap();
/// let r = render(&scene, &RenderOptions::new(tprf::Budget::new().with_max_bounces(1))).unwrap();
/// let terms = r.terms(0);
/// assert_eq!(terms[0].time.exact_text().as_deref(), Some("3"));
/// // Both one-bounce images (0, ±2) are at distance √13 and merge into one term.
/// assert_eq!(terms[1].time.exact_text().as_deref(), Some("sqrt(13)"));
/// assert_eq!(terms[1].chains, 2);
/// let i = 1.0 / (2.0 * std::f64::consts::PI);
/// assert!((terms[1].weight - 2.0 * i * 0.5 / 13f64.sqrt()).abs() < 1e-14);
/// assert!(r.balanced());
/// // The shared result type: dimension 2, one TPRF per observer.
/// assert_eq!(r.render.dimension, 2);
/// assert_eq!(r.render.tprfs[0].terms.len(), terms.len());
/// ```
pub fn render(scene: &Scene, opts: &RenderOptions) -> Result<PlaneRender, TransportError> {
    check_budget(&opts.budget)?;
    let scene = Arc::new(scene.clone());
    let budget = &opts.budget;
    let emitted: f64 = scene
        .emitters()
        .iter()
        .map(|e| exact_to_f64(&e.energy))
        .sum();
    let ctx = Ctx {
        scene: &scene,
        world: WorldBox::of(&scene),
        horizon: budget.horizon.clone(),
        horizon_f64: budget.horizon.as_ref().map(exact_to_f64),
        max_bounces: budget.max_bounces,
        scale: emitted.max(1e-300),
        record: opts.tree_limit.is_some(),
    };
    let nseg = scene.segments().len();
    let mut ledger = Acc {
        emitted,
        absorbed_by_segment: vec![0.0; nseg],
        absorbed_by_medium: vec![0.0; scene.media().len()],
        escaped_by_segment: vec![0.0; nseg],
        diffused_by_segment: vec![0.0; nseg],
        escaped_to_infinity: 0.0,
        in_flight: 0.0,
        quadrature_error: 0.0,
        residual: 0.0,
    };
    let mut stats = PlaneStats::default();
    let mut tree = opts.tree_limit.map(|_| BeamTree::default());
    let mut next_id = 0u64;
    let mut level: Vec<Beam> = Vec::new();
    let mut root_energy = 0.0;
    for (launch, fan) in launches(&scene) {
        let energy = launch.energy_between(0.0, 1.0);
        root_energy += energy;
        level.push(Beam {
            id: next_id,
            parent: None,
            launch: Arc::new(launch.clone()),
            chain: None,
            lo: Param::exact_of(Exact::zero()),
            hi: Param::exact_of(Exact::one()),
            window: None,
            medium: launch.medium,
            fan: Some(fan),
            bounces: 0,
            energy,
            factor: 1.0,
            factor_exact: Some(Exact::one()),
            varying: false,
            min_time: 0.0,
            kinks: Arc::new(Vec::new()),
            started: None,
        });
        next_id += 1;
    }
    ledger.residual += emitted - root_energy;
    let mut arrivals = Vec::new();
    let mut held: Vec<Beam> = Vec::new();
    let mut stop_reason: Option<StopReason> = None;
    let mut unexpanded: Vec<Beam> = Vec::new();
    let mut next: Vec<Beam> = Vec::new();
    let mut since_poll = 0u64; // beams traced since the interrupt was last polled
                               // The estimated bytes of the arrivals and of the recorded legs (memory budget).
    let (mut arrival_bytes, mut leg_bytes) = (0u64, 0u64);
    while !level.is_empty() {
        let mut work = std::mem::take(&mut level);
        while !work.is_empty() {
            if stats.beams + work.len() as u64 > budget.max_events {
                let allowed = budget.max_events.saturating_sub(stats.beams) as usize;
                unexpanded.extend(work.drain(allowed.min(work.len())..));
                stop_reason = Some(StopReason::EventLimit);
            }
            if work.is_empty() {
                break; // the beam limit was reached exactly at the end of the last batch
            }
            stats.peak_live_beams = stats.peak_live_beams.max(work.len() + next.len());
            // Traced in chunks that end every `Interrupt::EVERY` beams, where the interrupt
            // is polled (Ctrl-C, the CLI's progress bar); a stop leaves the rest unexpanded.
            let mut outs: Vec<Out> = Vec::with_capacity(work.len());
            while outs.len() < work.len() {
                let end = work
                    .len()
                    .min(outs.len() + (Interrupt::EVERY - since_poll) as usize);
                let chunk = &work[outs.len()..end];
                since_poll += chunk.len() as u64;
                if opts.parallel && chunk.len() > 1 {
                    outs.par_extend(chunk.par_iter().map(|b| process(&ctx, b)));
                } else {
                    outs.extend(chunk.iter().map(|b| process(&ctx, b)));
                }
                if since_poll == Interrupt::EVERY {
                    since_poll = 0;
                    if budget.interrupt.as_ref().is_some_and(|i| i.requested()) {
                        unexpanded.extend(work.drain(outs.len()..));
                        stop_reason = Some(StopReason::Interrupted);
                        break;
                    }
                }
            }
            stats.beams += work.len() as u64;
            let level_bounces = work[0].bounces;
            let mut same = Vec::new();
            for (b, o) in work.iter().zip(outs) {
                // Each arrival keeps its chain (events, segment list, report text).
                let events = b.chain.as_ref().map_or(0, |c| c.len) as u64;
                arrival_bytes = arrival_bytes.saturating_add(
                    (o.arrivals.len() as u64).saturating_mul(
                        PLANE_ARRIVAL_BYTES
                            .saturating_add(events.saturating_mul(PLANE_EVENT_BYTES)),
                    ),
                );
                stats.sub_beams += o.subs;
                stats.undecided += o.undecided;
                stats.arrivals += o.arrivals.len() as u64;
                arrivals.extend(o.arrivals);
                for (s, e) in o.absorbed_seg {
                    ledger.absorbed_by_segment[s] += e;
                }
                for (m, e) in o.absorbed_med {
                    ledger.absorbed_by_medium[m] += e;
                }
                for (s, e) in o.escaped_seg {
                    ledger.escaped_by_segment[s] += e;
                }
                for (s, e) in o.diffused_seg {
                    ledger.diffused_by_segment[s] += e;
                }
                ledger.escaped_to_infinity += o.escaped_inf;
                ledger.in_flight += o.pending;
                ledger.residual += o.residual;
                ledger.quadrature_error += o.qerr;
                held.extend(o.held);
                if let (Some(t), Some(limit)) = (tree.as_mut(), opts.tree_limit) {
                    for leg in o.legs {
                        if t.legs.len() < limit {
                            leg_bytes = leg_bytes.saturating_add(PLANE_LEG_BYTES.saturating_add(
                                (leg.events.len() as u64).saturating_mul(PLANE_EVENT_BYTES),
                            ));
                            t.legs.push(leg);
                        } else {
                            t.truncated = true;
                        }
                    }
                }
                for mut c in o.children {
                    c.id = next_id;
                    next_id += 1;
                    if c.bounces == level_bounces {
                        same.push(c);
                    } else {
                        next.push(c);
                    }
                }
            }
            // The memory budget: the live beams (this level's children and the next
            // level's), the beams the bounce limit holds, the arrivals and the tree's legs
            // with their chains.
            if let Some(limit) = budget.max_memory {
                let beams = (same.len() + next.len() + held.len()) as u64;
                let used = beams
                    .saturating_mul(PLANE_BEAM_BYTES)
                    .saturating_add(arrival_bytes)
                    .saturating_add(leg_bytes);
                if used > limit && stop_reason.is_none() {
                    stop_reason = Some(StopReason::MemoryLimit);
                }
            }
            if stop_reason.is_some() {
                unexpanded.extend(same);
                break;
            }
            work = same;
        }
        if stop_reason.is_some() {
            unexpanded.append(&mut next);
            break;
        }
        level = std::mem::take(&mut next);
        // Budgets checked between levels.
        let in_flight_now: f64 = ledger.in_flight
            + level.iter().map(|b| b.energy).sum::<f64>()
            + held.iter().map(|b| b.energy).sum::<f64>();
        if let Some(max) = budget.max_terms {
            if arrivals.len() >= max && !level.is_empty() {
                stop_reason = Some(StopReason::TermLimit);
            }
        }
        if let Some(th) = &budget.energy_threshold {
            if in_flight_now <= exact_to_f64(th) && !level.is_empty() {
                stop_reason = Some(StopReason::EnergyThreshold);
            }
        }
        if stop_reason.is_some() {
            unexpanded.append(&mut level);
            break;
        }
    }
    let held_energy: f64 = held.iter().map(|b| b.energy).sum();
    let unexpanded_energy: f64 = unexpanded.iter().map(|b| b.energy).sum();
    let pending = ledger.in_flight;
    ledger.in_flight += held_energy + unexpanded_energy;
    let reason = stop_reason.unwrap_or(if held_energy > 0.0 {
        StopReason::BounceLimit
    } else if pending > 0.0 {
        StopReason::Horizon
    } else {
        StopReason::Exhausted
    });
    let complete_until = match reason {
        StopReason::Exhausted | StopReason::BounceLimit => None,
        StopReason::Horizon => budget.horizon.clone(),
        _ => {
            let t = unexpanded
                .iter()
                .map(|b| process::arrival_floor(&scene, b))
                .fold(f64::INFINITY, f64::min);
            let t = budget
                .horizon
                .as_ref()
                .map_or(t, |h| t.min(exact_to_f64(h)));
            Exact::from_float(t.max(0.0).next_down().max(0.0))
        }
    };
    let mut stop = Stop {
        reason,
        events: stats.beams,
        peak_live_wavefronts: stats.peak_live_beams,
        complete_until,
        omitted: Vec::new(),
    };
    let ledger_error = LedgerError {
        quadrature_error: ledger.quadrature_error,
        residual: ledger.residual,
        sums: stats.sub_beams + stats.beams + 1,
    };
    let accounts = |v: &[f64], element: fn(usize) -> Element| {
        v.iter()
            .enumerate()
            .map(|(i, &energy)| Account {
                element: element(i),
                energy,
            })
            .collect::<Vec<_>>()
    };
    let mut absorbed = accounts(&ledger.absorbed_by_segment, Element::Segment);
    absorbed.extend(accounts(&ledger.absorbed_by_medium, Element::Medium));
    let mut escaped = accounts(&ledger.escaped_by_segment, Element::Segment);
    escaped.push(Account {
        element: Element::Outside,
        energy: ledger.escaped_to_infinity,
    });
    let energy_ledger = EnergyLedger {
        emitted: ledger.emitted,
        absorbed,
        escaped,
        in_flight: ledger.in_flight,
        work: Vec::new(),
        // Accounts for the Lambertian segments only (none without them).
        diffused: ledger
            .diffused_by_segment
            .iter()
            .enumerate()
            .filter(|(i, _)| scene.segments()[*i].material.is_diffuse())
            .map(|(i, &energy)| Account {
                element: Element::Segment(i),
                energy,
            })
            .collect(),
    };
    let mut energy_ledger = energy_ledger;
    let (mut tprfs, chains, observer_of) = collect(&scene, arrivals, &mut stats);
    // The diffuse single bounce (one scattering event) of every Lambertian segment, as
    // continuous terms of each channel.
    // Chains of specular reflections before and after it are in, within the bounce budget;
    // what the solver leaves out is listed in the stop information.
    if budget.max_bounces.is_none_or(|m| m >= 1) {
        let opts = super::diffuse::ChainOptions::new(
            budget.horizon.as_ref().map(exact_to_f64),
            budget.max_bounces,
        );
        let set = super::diffuse::single_bounce_chains(&scene, &opts).map_err(|e| {
            TransportError::Unsupported {
                what: "diffuse transport".into(),
                why: e.to_string(),
            }
        })?;
        for (t, terms) in tprfs.iter_mut().zip(set.channels) {
            t.continuous.extend(terms);
        }
        stop.omitted = set.omitted;
    }
    let diffuse = match &opts.diffuse {
        Some(layer_opts) => {
            multi_bounce(&scene, budget, layer_opts, &mut tprfs, &mut energy_ledger)?
        }
        None => None,
    };
    Ok(PlaneRender {
        render: Render {
            mode: "f64",
            dimension: 2,
            tprfs,
            ledger: energy_ledger,
            stop,
            time_quantum: None,
        },
        chains,
        ledger_error,
        stats,
        tree,
        observer_of,
        diffuse,
    })
}

/// The multi-bounce diffuse layers of a render: terms k = 2..=K into every channel, their
/// energy into the ledger (`None` when the bounce limit leaves no layer of k ≥ 2).
fn multi_bounce(
    scene: &Scene,
    budget: &Budget,
    opts: &crate::plane::diffuse::LayerOptions,
    tprfs: &mut [Tprf<ChainTime, f64>],
    ledger: &mut EnergyLedger<f64>,
) -> Result<Option<crate::plane::diffuse::DiffuseLayers>, TransportError> {
    let k = budget
        .max_bounces
        .map_or(opts.max_bounces, |m| m.min(opts.max_bounces));
    if k < 2 {
        return Ok(None);
    }
    let unsupported = |why: String| TransportError::Unsupported {
        what: "multi-bounce diffuse transport".into(),
        why,
    };
    if let Some(h) = &budget.horizon {
        if opts.bins.end() > *h {
            return Err(unsupported(format!(
                "the layers' bins end at {}, after the horizon {}; end them at or before it",
                exact_to_f64(&opts.bins.end()),
                exact_to_f64(h)
            )));
        }
    }
    let d = super::diffuse::diffuse_layers(scene, &opts.clone().with_max_bounces(k))
        .map_err(|e| unsupported(e.to_string()))?;
    for layer in d.layers.iter().skip(1) {
        for (t, term) in tprfs.iter_mut().zip(&layer.terms) {
            t.continuous.push(crate::response::Continuous::new(
                Some(layer.bounces),
                term.clone(),
            ));
        }
    }
    d.ledger.apply(ledger);
    Ok(Some(d))
}

/// The ledger while tracing.
struct Acc {
    emitted: f64,
    absorbed_by_segment: Vec<f64>,
    absorbed_by_medium: Vec<f64>,
    escaped_by_segment: Vec<f64>,
    diffused_by_segment: Vec<f64>,
    escaped_to_infinity: f64,
    in_flight: f64,
    quadrature_error: f64,
    residual: f64,
}

type Raw = (
    Arrival,
    Arc<(Arc<Launch>, Vec<Event>, f64)>,
    u32,
    usize,
    Vec<usize>,
);

type Collected = (Vec<Tprf<ChainTime, f64>>, Vec<Vec<ChainInfo>>, Vec<usize>);

/// Sorts arrivals into one TPRF per observer and pixel. The shared canonical form
/// ([`LayeredTrain`]) merges arrivals at proven-equal times with equal bounce counts; each
/// canonical term then collects the chains that merged into it.
fn collect(scene: &Scene, arrivals: Vec<Raw>, stats: &mut PlaneStats) -> Collected {
    let mut names = Vec::new();
    let mut slot = Vec::new();
    for (k, o) in scene.observers().iter().enumerate() {
        let name = if o.name().is_empty() {
            format!("o{k}")
        } else {
            o.name().to_string()
        };
        slot.push(names.len());
        let camera = matches!(o, crate::plane::observer::Observer::Camera(_));
        for p in 0..o.channels() {
            names.push((k, name.clone(), camera.then_some(p)));
        }
    }
    let mut raw: Vec<Vec<Raw>> = vec![Vec::new(); names.len()];
    for a in arrivals {
        let idx = slot[a.0.observer] + a.0.pixel.unwrap_or(0);
        raw[idx].push(a);
    }
    let mut tprfs = Vec::with_capacity(names.len());
    let mut chains = Vec::with_capacity(names.len());
    let mut observer_of = Vec::with_capacity(names.len());
    for ((k, name, pixel), list) in names.into_iter().zip(raw) {
        let train = LayeredTrain::from_terms(
            list.iter()
                .map(|(a, _, b, _, _)| LayeredImpulse {
                    time: a.time.clone(),
                    bounces: *b,
                    weight: a.weight,
                })
                .collect(),
        );
        stats.unmerged_pairs += train.unresolved() as u64;
        // Each arrival belongs to the canonical term with its bounces and a proven-equal
        // time; terms are sorted by time, so search around the arrival's place.
        let terms = train.terms();
        let mut infos: Vec<Option<ChainInfo>> = vec![None; terms.len()];
        for (a, origin, bounces, emitter, segments) in list {
            let start = terms.partition_point(|t| t.time.bounds().1 < a.time.bounds().0);
            let matches = |t: &LayeredImpulse<ChainTime, f64>| {
                t.bounces == bounces && t.time.proven_equal(&a.time)
            };
            let found = terms[start..]
                .iter()
                .position(matches)
                .map(|i| i + start)
                .or_else(|| terms.iter().position(matches));
            let Some(i) = found else { continue };
            match &mut infos[i] {
                Some(info) => {
                    info.chains += 1;
                    info.weight_exact = match (&info.weight_exact, &a.weight_exact) {
                        (Some(x), Some(y)) => Some(x + y),
                        _ => None,
                    };
                    info.edge |= a.edge != 1.0;
                    info.undecided |= a.undecided;
                }
                slot @ None => {
                    *slot = Some(ChainInfo {
                        emitter,
                        segments,
                        chains: 1,
                        weight_exact: a.weight_exact.clone(),
                        edge: a.edge != 1.0,
                        undecided: a.undecided,
                        origin: Some(origin),
                    })
                }
            }
        }
        // Every canonical term comes from at least one arrival; should one not be matched, it
        // is marked (no chains, undecided) rather than dropped.
        let infos: Vec<ChainInfo> = infos
            .into_iter()
            .map(|i| {
                i.unwrap_or(ChainInfo {
                    emitter: 0,
                    segments: Vec::new(),
                    chains: 0,
                    weight_exact: None,
                    edge: false,
                    undecided: true,
                    origin: None,
                })
            })
            .collect();
        tprfs.push(Tprf {
            observer: name,
            pixel,
            terms: train,
            continuous: Vec::new(),
        });
        chains.push(infos);
        observer_of.push(k);
    }
    (tprfs, chains, observer_of)
}
