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

use super::arrival::{arrive_exact, arrive_traced, coefficient_exact, Arrival};
use super::beam::{candidates, split_exact, split_traced, Beam, Param, Sub, Undecided};
use super::chain::{push, Event, EventKind, Launch, LaunchKind};
use super::chain_time::ChainTime;
use super::emitter::EmitterShape;
use super::energy::{critical_rays, leg_energy, LegEnergy, WorldBox};
use super::fan::{ExactFan, Window};
use super::geometry::{cross_sign, dot_sign, Point};
use super::material::Material;
use super::scene::Scene;
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{exact_to_f64, Exact};
use crate::time::Time;
use crate::transport::{
    check_budget, Account, Budget, Element, EnergyLedger, Render, Stop, StopReason, Tprf,
    TransportError,
};
use num_traits::{One, Zero};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::sync::Arc;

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
}

impl RenderOptions {
    /// Options with a budget, no tree, in parallel.
    pub fn new(budget: Budget) -> Self {
        Self {
            budget,
            tree_limit: None,
            parallel: true,
        }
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
        let Some(mut r) = super::chain::start(launch, u) else {
            return pts;
        };
        pts.push((r.ox, r.oy));
        for e in events {
            if super::chain::step(scene, &mut r, e).is_none() {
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

const AXES: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// Four directions a quarter turn apart that cut a point emitter's full turn into wedges:
/// the axes, turned by a small rational rotation if an observer lies on one of them (so that
/// no observer sits on the seam between two wedges and reads half of one ray from each).
fn split_directions(scene: &Scene, apex: &Point) -> [Point; 4] {
    for k in 0..64i64 {
        // tan(θ/2) = k/997: the direction (1 − t², 2t), scaled to integers.
        let (a, b) = (997 * 997 - k * k, 2 * 997 * k);
        let dirs = [
            Point::new_i(a, b),
            Point::new_i(-b, a),
            Point::new_i(-a, -b),
            Point::new_i(b, -a),
        ];
        let clear = scene.observers().iter().all(|o| {
            let v = o.position() - apex;
            dirs.iter().all(|d| {
                !(cross_sign(d, &v) == Ordering::Equal && dot_sign(d, &v) == Ordering::Greater)
            })
        });
        if clear {
            return dirs;
        }
    }
    AXES.map(|(x, y)| Point::new_i(x, y))
}

/// The wedges (each under a half turn) of every emitter.
fn launches(scene: &Scene) -> Vec<(Launch, ExactFan)> {
    let mut out = Vec::new();
    for (i, e) in scene.emitters().iter().enumerate() {
        let medium = scene.emitter_media()[i];
        let index = scene.media()[medium].properties.index.clone();
        let energy = exact_to_f64(&e.energy);
        let point_fan = |apex: &Point, d0: &Point, d1: &Point| ExactFan {
            o0: apex.clone(),
            o1: apex.clone(),
            e0: d0.clone(),
            e1: d1.clone(),
            parallel: false,
            window: None,
            index: index.clone(),
            k0: Exact::zero(),
            k1: Exact::zero(),
        };
        match &e.shape {
            EmitterShape::Point { position } => {
                let density = energy / (2.0 * std::f64::consts::PI);
                let axes = split_directions(scene, position);
                for k in 0..4 {
                    let d0 = axes[k].clone();
                    let d1 = axes[(k + 1) % 4].clone();
                    out.push((
                        Launch {
                            emitter: i,
                            kind: LaunchKind::Point {
                                apex: position.clone(),
                                d0: d0.clone(),
                                d1: d1.clone(),
                            },
                            medium,
                            density,
                            density_exact: None,
                        },
                        point_fan(position, &d0, &d1),
                    ));
                }
            }
            EmitterShape::Cone { position, from, to } => {
                // Cut the window at the axis directions inside it.
                let mut dirs = vec![from.clone()];
                let mut axes: Vec<Point> = AXES
                    .iter()
                    .map(|&(x, y)| Point::new_i(x, y))
                    .filter(|a| {
                        super::observer::ccw_angle_cmp(from, from, a) == Ordering::Less
                            && super::observer::ccw_angle_cmp(from, a, to) == Ordering::Less
                    })
                    .collect();
                axes.sort_by(|a, b| super::observer::ccw_angle_cmp(from, a, b));
                dirs.extend(axes);
                dirs.push(to.clone());
                let angle = |a: &Point, b: &Point| {
                    let (ax, ay) = a.to_f64();
                    let (bx, by) = b.to_f64();
                    let t = (ax * by - ay * bx).atan2(ax * bx + ay * by);
                    if t < 0.0 {
                        t + 2.0 * std::f64::consts::PI
                    } else {
                        t
                    }
                };
                let total: f64 = dirs.windows(2).map(|w| angle(&w[0], &w[1])).sum();
                let density = if total > 0.0 { energy / total } else { 0.0 };
                for w in dirs.windows(2) {
                    out.push((
                        Launch {
                            emitter: i,
                            kind: LaunchKind::Point {
                                apex: position.clone(),
                                d0: w[0].clone(),
                                d1: w[1].clone(),
                            },
                            medium,
                            density,
                            density_exact: None,
                        },
                        point_fan(position, &w[0], &w[1]),
                    ));
                }
            }
            EmitterShape::Collimated {
                from,
                to,
                direction,
            } => {
                let d = to - from;
                let side = cross_sign(&d, direction);
                out.push((
                    Launch {
                        emitter: i,
                        kind: LaunchKind::Parallel {
                            o0: from.clone(),
                            o1: to.clone(),
                            dir: direction.clone(),
                        },
                        medium,
                        density: energy,
                        density_exact: Some(e.energy.clone()),
                    },
                    ExactFan {
                        o0: from.clone(),
                        o1: to.clone(),
                        e0: direction.clone(),
                        e1: direction.clone(),
                        parallel: true,
                        window: Some(Window {
                            p: from.clone(),
                            d,
                            side,
                            seg: None,
                        }),
                        index,
                        k0: Exact::zero(),
                        k1: Exact::zero(),
                    },
                ));
            }
        }
    }
    out
}

/// What tracing one beam produced.
/// Where a term's chain came from: its launch, its events and its ray parameter.
pub(crate) type Origin = (Arc<Launch>, Vec<Event>, f64);

/// An arrival with its origin, bounces, emitter and the segments met.
type Found = (Arrival, Arc<Origin>, u32, usize, Vec<usize>);

/// A reflected or refracted child of a sub-beam: its kind, energy, exact fan and ray ranges.
type Kid = (EventKind, f64, Option<ExactFan>, Vec<(Param, Param)>);

#[derive(Default)]
struct Out {
    /// Arrivals with their origin, bounces, emitter and segments met.
    arrivals: Vec<Found>,
    children: Vec<Beam>,
    held: Vec<Beam>,
    absorbed_seg: Vec<(usize, f64)>,
    absorbed_med: Vec<(usize, f64)>,
    escaped_seg: Vec<(usize, f64)>,
    escaped_inf: f64,
    pending: f64,
    residual: f64,
    qerr: f64,
    undecided: u64,
    subs: u64,
    legs: Vec<BeamLeg>,
}

struct Ctx<'a> {
    scene: &'a Arc<Scene>,
    world: WorldBox,
    horizon: Option<Exact>,
    horizon_f64: Option<f64>,
    max_bounces: Option<u32>,
    scale: f64,
    record: bool,
}

/// The part of sub-beam `sub` whose rays meet segment `seg` below the critical angle (not
/// totally reflected), with the critical rays found by [`critical_rays`]. The sine of
/// incidence is monotone along a sub-beam, so that part is one interval (or empty).
fn critical_cut(
    scene: &Scene,
    beam: &Beam,
    events: &[Event],
    sub: &Sub,
    seg: usize,
    n_ratio: f64,
    roots: &[(f64, f64)],
) -> Vec<(Param, Param)> {
    let mut bounds: Vec<Param> = vec![sub.lo.clone()];
    bounds.extend(roots.iter().map(|&(x, y)| Param::Approx(x, y)));
    bounds.push(sub.hi.clone());
    let mut out: Vec<(Param, Param)> = Vec::new();
    for w in bounds.windows(2) {
        let (x, y) = (w[0].mid(), w[1].mid());
        if x.partial_cmp(&y) != Some(Ordering::Less) {
            continue;
        }
        let m = x / 2.0 + y / 2.0;
        let Some(r) = super::chain::trace(scene, &beam.launch, events, &m) else {
            continue;
        };
        let (nx, ny) = scene.segments()[seg].normal.to_f64();
        let sine = (r.dx * ny - r.dy * nx) / (r.dx.hypot(r.dy) * nx.hypot(ny));
        if sine.abs() >= n_ratio {
            continue;
        }
        match out.last_mut() {
            Some(last) if last.1 == w[0] => last.1 = w[1].clone(),
            _ => out.push((w[0].clone(), w[1].clone())),
        }
    }
    out
}

fn process(ctx: &Ctx, beam: &Beam) -> Out {
    let scene: &Scene = ctx.scene;
    let mut out = Out::default();
    let mut und = Undecided::default();
    let events = beam.events();
    let cands = candidates(scene, beam);
    // Arrivals at observers in this beam's medium.
    for k in 0..scene.observers().len() {
        if scene.observer_media()[k] != beam.medium {
            continue;
        }
        let a = match &beam.fan {
            Some(f) => arrive_exact(scene, beam, f, k, &cands),
            None => arrive_traced(ctx.scene, beam, k, &cands, &mut und),
        };
        if let Some(a) = a {
            if let Some(h) = &ctx.horizon {
                if a.time.compare_rational(h) == Some(Ordering::Greater) {
                    continue;
                }
            }
            let origin = Arc::new((beam.launch.clone(), events.clone(), a.u));
            let segs = events.iter().map(|e| e.seg).collect();
            out.arrivals
                .push((a, origin, beam.bounces, beam.launch.emitter, segs));
        }
    }
    // Sub-beams.
    let subs = match &beam.fan {
        Some(f) => split_exact(scene, beam, f, &cands),
        None => split_traced(scene, beam, &events, &cands, &mut und),
    };
    out.subs = subs.len() as u64;
    let mut start_sum = 0.0;
    for sub in &subs {
        let le: LegEnergy = leg_energy(
            scene,
            beam,
            &events,
            sub,
            ctx.world,
            ctx.horizon_f64,
            ctx.scale,
        );
        start_sum += le.start;
        out.qerr += le.error;
        out.pending += le.start - le.reached;
        out.absorbed_med
            .push((beam.medium, le.reached - le.arrived));
        if ctx.record {
            out.legs.push(BeamLeg {
                beam: beam.id,
                parent: beam.parent,
                bounces: beam.bounces,
                hit: sub.hit.map(|h| h.0),
                energy: le.start,
                lo: sub.lo.mid(),
                hi: sub.hi.mid(),
                chain: events.iter().map(|e| e.seg).collect(),
                launch: beam.launch.clone(),
                events: events.clone(),
                medium: beam.medium,
            });
        }
        let Some((seg, front)) = sub.hit else {
            out.escaped_inf += le.arrived;
            continue;
        };
        let s = &scene.segments()[seg];
        let other = if front { s.back_medium } else { s.front_medium };
        let arrival_side = if front {
            Ordering::Greater
        } else {
            Ordering::Less
        };
        let n1 = &scene.media()[beam.medium].properties.index;
        let n2 = &scene.media()[other].properties.index;
        let clear = scene.media()[beam.medium].properties.absorption.is_zero();
        let normal_parallel = beam
            .fan
            .as_ref()
            .is_some_and(|f| f.parallel && dot_sign(&f.e0, &s.dir) == Ordering::Equal);
        let mut kids: Vec<Kid> = Vec::new();
        let mut booked = 0.0;
        // The rays at the critical angle of this hit (a kink of every descendant's chain
        // factor), and the kinks of this sub-beam's rays so far.
        let (sa, sb) = (sub.lo.mid(), sub.hi.mid());
        let roots = match &s.material {
            Material::Dielectric if n1 != n2 && !normal_parallel => {
                let ratio = exact_to_f64(n2) / exact_to_f64(n1);
                if ratio < 1.0 {
                    critical_rays(scene, beam, &events, seg, (sa, sb), ratio)
                } else {
                    Vec::new()
                }
            }
            _ => Vec::new(),
        };
        let mut sub_kinks: Vec<f64> = beam
            .kinks
            .iter()
            .copied()
            .filter(|&k| sa < k && k < sb)
            .collect();
        sub_kinks.extend(roots.iter().map(|&(x, y)| x / 2.0 + y / 2.0));
        sub_kinks.sort_by(f64::total_cmp);
        match &s.material {
            Material::Boundary => {
                out.escaped_seg.push((seg, le.arrived));
                continue;
            }
            Material::Black => {
                out.absorbed_seg.push((seg, le.arrived));
                continue;
            }
            Material::Dielectric if n1 != n2 => {
                let refl = beam
                    .fan
                    .as_ref()
                    .map(|f| f.reflected(scene, seg, arrival_side));
                kids.push((
                    EventKind::Reflect,
                    le.reflected,
                    refl,
                    vec![(sub.lo.clone(), sub.hi.clone())],
                ));
                if le.transmitted > 0.0 {
                    let (fan, ranges) = if normal_parallel {
                        let f = beam
                            .fan
                            .as_ref()
                            .map(|f| f.passed(scene, seg, arrival_side.reverse(), n2));
                        (f, vec![(sub.lo.clone(), sub.hi.clone())])
                    } else {
                        let ratio = exact_to_f64(n2) / exact_to_f64(n1);
                        let ranges = if ratio < 1.0 {
                            critical_cut(scene, beam, &events, sub, seg, ratio, &roots)
                        } else {
                            vec![(sub.lo.clone(), sub.hi.clone())]
                        };
                        (None, ranges)
                    };
                    kids.push((EventKind::Refract, le.transmitted, fan, ranges));
                }
            }
            _ => {
                let c = s.material.coefficients(front).unwrap_or_else(|| {
                    super::material::Coefficients::new(Exact::zero(), Exact::one())
                });
                if !c.reflectance.is_zero() {
                    let refl = beam
                        .fan
                        .as_ref()
                        .map(|f| f.reflected(scene, seg, arrival_side));
                    kids.push((
                        EventKind::Reflect,
                        le.reflected,
                        refl,
                        vec![(sub.lo.clone(), sub.hi.clone())],
                    ));
                }
                if !c.transmittance.is_zero() {
                    let pass = beam
                        .fan
                        .as_ref()
                        .map(|f| f.passed(scene, seg, arrival_side.reverse(), n1));
                    kids.push((
                        EventKind::Pass,
                        le.transmitted,
                        pass,
                        vec![(sub.lo.clone(), sub.hi.clone())],
                    ));
                }
            }
        }
        for (kind, energy, fan, ranges) in kids {
            booked += energy;
            if energy <= 0.0 && ctx.horizon.is_some() {
                continue;
            }
            let event = Event {
                seg,
                kind,
                from_front: front,
                medium_before: beam.medium,
                medium_after: if kind == EventKind::Reflect {
                    beam.medium
                } else {
                    other
                },
            };
            let scatters = s.material.scatters();
            let bounces = beam.bounces + scatters as u32;
            // Does the coefficient vary along the beam? Not off a mirror or sheet, nor for an
            // exact parallel fan, whose rays all meet the segment at one angle.
            let parallel = beam.fan.as_ref().is_some_and(|f| f.parallel);
            let constant = !matches!(s.material, Material::Dielectric) || n1 == n2 || parallel;
            let cos2 = beam.fan.as_ref().and_then(|f| {
                f.parallel.then(|| {
                    let d = Point::dot(&f.e0, &s.normal);
                    &d * &d / (f.e0.norm2() * s.normal.norm2())
                })
            });
            let coef_exact = if constant {
                coefficient_exact(scene, &event, cos2.as_ref())
            } else {
                None
            };
            let coef_f64 = if constant {
                let ci = cos2
                    .as_ref()
                    .map_or(1.0, |c| exact_to_f64(c).max(0.0).sqrt());
                super::arrival::coefficient(scene, &event, ci)
            } else {
                1.0
            };
            let fan = fan.filter(|_| kind != EventKind::Refract || normal_parallel);
            let n_ranges = ranges.len().max(1) as f64;
            if ranges.is_empty() {
                // Energy the quadrature gave to rays that do not exist (every ray totally
                // reflected): a difference between a beam and its children.
                out.residual += energy;
            }
            for (lo, hi) in ranges {
                let (ca, cb) = (lo.mid(), hi.mid());
                let kinks: Arc<Vec<f64>> = Arc::new(
                    sub_kinks
                        .iter()
                        .copied()
                        .filter(|&k| ca < k && k < cb)
                        .collect(),
                );
                let child = Beam {
                    id: 0,
                    parent: Some(beam.id),
                    launch: beam.launch.clone(),
                    chain: push(&beam.chain, event),
                    lo,
                    hi,
                    fan: fan.clone(),
                    window: Some((
                        seg,
                        if kind == EventKind::Reflect {
                            arrival_side
                        } else {
                            arrival_side.reverse()
                        },
                    )),
                    medium: event.medium_after,
                    bounces,
                    energy: energy / n_ranges,
                    factor: beam.factor * coef_f64,
                    factor_exact: match (&beam.factor_exact, &coef_exact) {
                        (Some(a), Some(b)) => Some(a * b),
                        _ => None,
                    },
                    varying: beam.varying || !clear || !constant,
                    min_time: beam.min_time,
                    kinks: kinks.clone(),
                };
                if ctx.max_bounces.is_some_and(|m| bounces > m) {
                    out.held.push(child);
                } else {
                    out.children.push(child);
                }
            }
        }
        out.absorbed_seg.push((seg, le.arrived - booked));
    }
    out.residual += beam.energy - start_sum;
    out.undecided = und.count;
    out
}

/// The estimated bytes of one live beam of a 2D render, for the memory budget
/// ([`Budget::max_memory`](crate::Budget::max_memory)): the beam, its share of the chain and
/// launch it points to, and its exact ray parameters (an over-count).
pub const PLANE_BEAM_BYTES: u64 = 1024;
/// The estimated bytes of one arrival of a 2D render: the arrival, its term and its report
/// text.
pub const PLANE_ARRIVAL_BYTES: u64 = 1024;
/// The estimated bytes of one recorded leg of a beam tree, with its JSON text.
pub const PLANE_LEG_BYTES: u64 = 1024;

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
        });
        next_id += 1;
    }
    ledger.residual += emitted - root_energy;
    let mut arrivals = Vec::new();
    let mut held: Vec<Beam> = Vec::new();
    let mut stop_reason: Option<StopReason> = None;
    let mut unexpanded: Vec<Beam> = Vec::new();
    let mut next: Vec<Beam> = Vec::new();
    while !level.is_empty() {
        let mut work = std::mem::take(&mut level);
        while !work.is_empty() {
            if stats.beams + work.len() as u64 > budget.max_events {
                let allowed = budget.max_events.saturating_sub(stats.beams) as usize;
                unexpanded.extend(work.drain(allowed.min(work.len())..));
                stop_reason = Some(StopReason::EventLimit);
            }
            stats.peak_live_beams = stats.peak_live_beams.max(work.len() + next.len());
            let outs: Vec<Out> = if opts.parallel && work.len() > 1 {
                work.par_iter().map(|b| process(&ctx, b)).collect()
            } else {
                work.iter().map(|b| process(&ctx, b)).collect()
            };
            stats.beams += work.len() as u64;
            let level_bounces = work[0].bounces;
            let mut same = Vec::new();
            for o in outs {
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
                ledger.escaped_to_infinity += o.escaped_inf;
                ledger.in_flight += o.pending;
                ledger.residual += o.residual;
                ledger.quadrature_error += o.qerr;
                held.extend(o.held);
                if let (Some(t), Some(limit)) = (tree.as_mut(), opts.tree_limit) {
                    for leg in o.legs {
                        if t.legs.len() < limit {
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
            // level's), the beams the bounce limit holds, the arrivals and the tree's legs.
            if let Some(limit) = budget.max_memory {
                let beams = (same.len() + next.len() + held.len()) as u64;
                let legs = tree.as_ref().map_or(0, |t| t.legs.len()) as u64;
                let used = beams
                    .saturating_mul(PLANE_BEAM_BYTES)
                    .saturating_add((arrivals.len() as u64).saturating_mul(PLANE_ARRIVAL_BYTES))
                    .saturating_add(legs.saturating_mul(PLANE_LEG_BYTES));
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
                .map(|b| b.min_time)
                .fold(f64::INFINITY, f64::min);
            let t = budget
                .horizon
                .as_ref()
                .map_or(t, |h| t.min(exact_to_f64(h)));
            Exact::from_float(t.max(0.0).next_down().max(0.0))
        }
    };
    let stop = Stop {
        reason,
        events: stats.beams,
        peak_live_wavefronts: stats.peak_live_beams,
        complete_until,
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
    };
    let (tprfs, chains, observer_of) = collect(&scene, arrivals, &mut stats);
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
    })
}

/// The ledger while tracing.
struct Acc {
    emitted: f64,
    absorbed_by_segment: Vec<f64>,
    absorbed_by_medium: Vec<f64>,
    escaped_by_segment: Vec<f64>,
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
        let camera = matches!(o, super::observer::Observer::Camera(_));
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
