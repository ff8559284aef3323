//! Tracing one beam: its sub-beams, their arrivals at observers, their energy legs and the
//! children they scatter into.

use super::BeamLeg;
use crate::plane::arrival::{arrive_exact, arrive_traced, coefficient_exact, Arrival};
use crate::plane::beam::{candidates, split_exact, split_traced, Beam, Param, Sub, Undecided};
use crate::plane::chain::{push, Event, EventKind, Launch};
use crate::plane::energy::{clip_intervals, critical_rays, leg_energy, LegEnergy, WorldBox};
use crate::plane::fan::ExactFan;
use crate::plane::geometry::{dot_sign, Point};
use crate::plane::material::Material;
use crate::plane::scene::Scene;
use crate::scalar::{exact_to_f64, Exact};
use crate::time::Time;
use num_traits::{One, Zero};
use std::cmp::Ordering;
use std::sync::Arc;

/// What tracing one beam produced.
/// Where a term's chain came from: its launch, its events and its ray parameter.
pub(crate) type Origin = (Arc<Launch>, Vec<Event>, f64);

/// An arrival with its origin, bounces, emitter and the segments met.
pub(super) type Found = (Arrival, Arc<Origin>, u32, usize, Vec<usize>);

/// A reflected or refracted child of a sub-beam: its kind, energy, exact fan and ray ranges.
pub(super) type Kid = (EventKind, f64, Option<ExactFan>, Vec<(Param, Param)>);

#[derive(Default)]
pub(super) struct Out {
    /// Arrivals with their origin, bounces, emitter and segments met.
    pub(super) arrivals: Vec<Found>,
    pub(super) children: Vec<Beam>,
    pub(super) held: Vec<Beam>,
    pub(super) absorbed_seg: Vec<(usize, f64)>,
    pub(super) diffused_seg: Vec<(usize, f64)>,
    pub(super) absorbed_med: Vec<(usize, f64)>,
    pub(super) escaped_seg: Vec<(usize, f64)>,
    pub(super) escaped_inf: f64,
    pub(super) pending: f64,
    pub(super) residual: f64,
    pub(super) qerr: f64,
    pub(super) undecided: u64,
    pub(super) subs: u64,
    pub(super) legs: Vec<BeamLeg>,
}

pub(super) struct Ctx<'a> {
    pub(super) scene: &'a Arc<Scene>,
    pub(super) world: WorldBox,
    pub(super) horizon: Option<Exact>,
    pub(super) horizon_f64: Option<f64>,
    pub(super) max_bounces: Option<u32>,
    pub(super) scale: f64,
    pub(super) record: bool,
}

/// A lower bound of the time at which the rays of `beam` that reach segment `seg` leave it: the
/// beam's own [`Beam::min_time`] plus the medium's index times the least distance from where
/// its rays start (its window segment, or its emitter's apex or launch line) to `seg`. The
/// distance is [`lowered_distance`], so the bound errs low, never high. It lets a render stopped by a budget say up to
/// when its response is complete ([`Stop::complete_until`](crate::transport::Stop)).
fn leg_floor(scene: &Scene, beam: &Beam, seg: usize) -> f64 {
    let s = &scene.segments()[seg];
    let index = exact_to_f64(&scene.media()[beam.medium].properties.index);
    beam.min_time + index * lowered_distance(beam_start(scene, beam), (s.a.to_f64(), s.b.to_f64()))
}

/// A lower bound of the time at which light still carried by `beam` (unexpanded when a
/// budget stopped the render) can reach any observer: its [`Beam::min_time`] plus the least
/// refractive index of the scene times the least distance from its window to an observer (any
/// path from the window to an observer is at least that long). `beam.min_time` without
/// observers.
pub(super) fn arrival_floor(scene: &Scene, beam: &Beam) -> f64 {
    let from = beam_start(scene, beam);
    let d = scene
        .observers()
        .iter()
        .map(|o| {
            let p = o.position().to_f64();
            lowered_distance(from, (p, p))
        })
        .fold(f64::INFINITY, f64::min);
    let n = scene
        .media()
        .iter()
        .map(|m| exact_to_f64(&m.properties.index))
        .fold(f64::INFINITY, f64::min);
    if d.is_finite() && n.is_finite() {
        beam.min_time + n * d
    } else {
        beam.min_time
    }
}

/// Where the rays of `beam` start, as a segment (a point twice for a point emitter's apex):
/// its window segment, or its emitter's apex or launch line.
fn beam_start(scene: &Scene, beam: &Beam) -> ((f64, f64), (f64, f64)) {
    use crate::plane::chain::LaunchKind;
    match (&beam.window, &beam.launch.kind) {
        (Some((w, _)), _) => {
            let w = &scene.segments()[*w];
            (w.a.to_f64(), w.b.to_f64())
        }
        (None, LaunchKind::Point { apex, .. }) => (apex.to_f64(), apex.to_f64()),
        (None, LaunchKind::Parallel { o0, o1, .. }) => (o0.to_f64(), o1.to_f64()),
    }
}

/// [`segment_distance`] lowered by a relative margin of 1e-9 and an absolute one of 1e-9 of
/// the points' scale, and at least 0: the f64 rounding of the ends and of the distance cannot
/// make it exceed the exact distance.
fn lowered_distance(p: ((f64, f64), (f64, f64)), q: ((f64, f64), (f64, f64))) -> f64 {
    let scale = [p.0, p.1, q.0, q.1]
        .iter()
        .map(|x| x.0.abs().max(x.1.abs()))
        .fold(1.0, f64::max);
    let d = segment_distance(p, q) * (1.0 - 1e-9) - 1e-9 * scale;
    if d.is_finite() {
        d.max(0.0)
    } else {
        0.0
    }
}

/// The least distance between two closed segments (a segment may be a point), in f64: zero
/// when they cross, otherwise the least of the four endpoint-to-segment distances.
fn segment_distance(p: ((f64, f64), (f64, f64)), q: ((f64, f64), (f64, f64))) -> f64 {
    fn orient(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
        (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0)
    }
    fn point_segment(x: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((x.0 - a.0) * dx + (x.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (x.0 - a.0 - t * dx).hypot(x.1 - a.1 - t * dy)
    }
    let (o1, o2) = (orient(p.0, p.1, q.0), orient(p.0, p.1, q.1));
    let (o3, o4) = (orient(q.0, q.1, p.0), orient(q.0, q.1, p.1));
    if o1 * o2 < 0.0 && o3 * o4 < 0.0 {
        return 0.0;
    }
    point_segment(p.0, q.0, q.1)
        .min(point_segment(p.1, q.0, q.1))
        .min(point_segment(q.0, p.0, p.1))
        .min(point_segment(q.1, p.0, p.1))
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
        let Some(r) = crate::plane::chain::trace(scene, &beam.launch, events, &m) else {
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

pub(super) fn process(ctx: &Ctx, beam: &Beam) -> Out {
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
            Material::Lambertian { .. } => {
                // No specular part: ρ + τ of what arrives is handed to diffuse transport
                // (the ledger's diffused account), the rest absorbed.
                let k = s.material.diffuse(front).map_or(0.0, |c| {
                    exact_to_f64(&c.reflectance) + exact_to_f64(&c.transmittance)
                });
                out.diffused_seg.push((seg, le.arrived * k));
                out.absorbed_seg.push((seg, le.arrived - le.arrived * k));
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
                    crate::plane::material::Coefficients::new(Exact::zero(), Exact::one())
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
                crate::plane::arrival::coefficient(scene, &event, ci)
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
                    min_time: leg_floor(scene, beam, seg),
                    kinks: kinks.clone(),
                    started: le
                        .reached_by
                        .as_ref()
                        .map(|v| Arc::new(clip_intervals(v, ca, cb))),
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
