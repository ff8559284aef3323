//! Diffuse wavefronts (the module docs of [`super`]): light scattered by Lambertian segments,
//! after one diffuse bounce and after two and three.
//!
//! # Earliest arrivals
//!
//! The k-bounce diffuse front at time t is the envelope of the circles around every point x
//! of a Lambertian segment that the (k − 1)-bounce light reaches, of radius t/n − A_k(x),
//! where A_k(x) is the earliest arrival (geometric path length; times are n·A) at x of light
//! that has scattered diffusely k − 1 times ([`DiffuseArrivals`]):
//!
//! - A_1(x) = |a − x| on the parts of each segment lit by the emitter a. Those parts are
//!   exact: the segment is cut at the shadow lines through every occluder's ends, where an
//!   occluder crosses it and at a cone's edges, and each piece is classified at its
//!   midpoint (`f64` arithmetic, no sampling).
//! - A_2(x) = min over lit y of the other segments of |a − y| + |y − x|, y seen from x,
//!   the scattering at y sending light to x's side (ρ) or through (τ). On each piece of
//!   segment i that is lit and seen from x (the same exact cuts, from x) the function of y
//!   is convex (a sum of two distances along a line), and its minimum on the whole line is
//!   where the segment from x to a (or to a's mirror image in i's line, when a and x are
//!   on the same side) crosses it; clamped to the piece, that is the exact minimum: A_2 is
//!   closed form at every x.
//! - A_3(x) = min over y of A_2(y) + |y − x|: the minimum over the bounce-2 samples of the
//!   other segments (with y seen from x), refined by a golden-section search with exact A_2
//!   between the neighbours of the best sample. That is exact (to 10⁻¹² of the bracket)
//!   where A_2 is one mirror image's distance there, which makes the function convex; near
//!   a kink of A_2 it is the better of the sample and the search.
//!
//! On the envelope the outgoing direction keeps the tangential component of the incoming
//! one (dA/ds = w·τ̂, w the unit direction from the minimising y to x), so, as for the single
//! bounce, each x's front point is x + (t/n − A(x))·(w reflected in the segment) — through
//! it for a diffuse transmitter — and at each end of a reached run (a segment's end, a
//! visibility edge, a jump of A) the front goes on as an arc around the end to grazing.
//! Where A_k has a kink (its minimiser jumps between segments or pieces) the two families'
//! fronts cross; the points behind the other family's front are dropped: a front point p
//! of x is kept only if no sample x′ of the same segment side reaches p earlier,
//! A(x′) + |p − x′| < t/n, with p seen from x′.
//!
//! For k ≥ 2 the runs are found on `multi_samples` evenly spaced points per segment side
//! (where light of k − 1 bounces stops reaching a segment is placed to that resolution), and
//! the fronts carry no density (`NaN`): they show where the light is, not how much.

use super::Front;
use crate::plane::energy::WorldBox;
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;

type P = (f64, f64);

fn sub(a: P, b: P) -> P {
    (a.0 - b.0, a.1 - b.1)
}
fn dot(a: P, b: P) -> f64 {
    a.0 * b.0 + a.1 * b.1
}
fn cross(a: P, b: P) -> f64 {
    a.0 * b.1 - a.1 * b.0
}
fn dist(a: P, b: P) -> f64 {
    (a.0 - b.0).hypot(a.1 - b.1)
}

/// The onset coefficient C of the single-bounce fluence at a point of a diffuse mirror-like
/// front (module docs): h(t) ≈ C/√(t − t_front) just behind the front, for diffuse
/// coefficient `k`, source intensity `intensity` per radian, incidence cosine `cos`, legs
/// `ra` and `rb` and refractive index `n`.
///
/// # Example
/// Source 1 above a Lambertian floor (ρ = 1/2), the front point 1 above the floor at normal
/// incidence: r_a = r_b = 1, so C = (1/2)·I/√(2·1·1·2) = I/4.
/// ```
/// let c = tprf::plane::flight::onset_coefficient(0.5, 1.0, 1.0, 1.0, 1.0, 1.0);
/// assert!((c - 0.25).abs() < 1e-15);
/// ```
pub fn onset_coefficient(k: f64, intensity: f64, cos: f64, ra: f64, rb: f64, n: f64) -> f64 {
    k * intensity * cos / (2.0 * n * ra * rb * (ra + rb)).sqrt()
}

/// A point emitter's apex, intensity per radian and window (`None`: every direction); `None`
/// for collimated emitters.
type Apex = ((f64, f64), f64, Option<((f64, f64), (f64, f64))>);

fn apex_of(e: &crate::plane::Emitter) -> Option<Apex> {
    use crate::plane::EmitterShape;
    let energy = exact_to_f64(&e.energy);
    match &e.shape {
        EmitterShape::Point { position } => Some((
            position.to_f64(),
            energy / (2.0 * std::f64::consts::PI),
            None,
        )),
        EmitterShape::Cone { position, from, to } => {
            let (a, b) = (from.to_f64(), to.to_f64());
            let mut angle = (a.0 * b.1 - a.1 * b.0).atan2(a.0 * b.0 + a.1 * b.1);
            if angle <= 0.0 {
                angle += 2.0 * std::f64::consts::PI;
            }
            Some((position.to_f64(), energy / angle, Some((a, b))))
        }
        EmitterShape::Collimated { .. } => None,
    }
}

/// Whether direction `v` lies in the counter-clockwise window from `a` to `b`.
fn in_window(v: (f64, f64), (a, b): ((f64, f64), (f64, f64))) -> bool {
    let ang = |p: (f64, f64)| {
        let x = (a.0 * p.1 - a.1 * p.0).atan2(a.0 * p.0 + a.1 * p.1);
        if x < 0.0 {
            x + 2.0 * std::f64::consts::PI
        } else {
            x
        }
    };
    let w = ang(b);
    let w = if w == 0.0 {
        2.0 * std::f64::consts::PI
    } else {
        w
    };
    ang(v) <= w
}

/// Whether the open segment from `p` to `q` crosses no segment of the scene that is not
/// virtual, other than `skip` (an `f64` test, for drawing).
fn clear(scene: &Scene, p: (f64, f64), q: (f64, f64), skip: usize) -> bool {
    let d = (q.0 - p.0, q.1 - p.1);
    for (i, s) in scene.segments().iter().enumerate() {
        if i == skip || matches!(s.material, crate::plane::Material::Virtual) {
            continue;
        }
        let (a, b) = (s.a.to_f64(), s.b.to_f64());
        let e = (b.0 - a.0, b.1 - a.1);
        let den = d.0 * e.1 - d.1 * e.0;
        if den == 0.0 {
            continue;
        }
        let w = (a.0 - p.0, a.1 - p.1);
        let t = (w.0 * e.1 - w.1 * e.0) / den;
        let u = (w.0 * d.1 - w.1 * d.0) / den;
        if t > 1e-9 && t < 1.0 - 1e-9 && (0.0..=1.0).contains(&u) {
            return false;
        }
    }
    true
}

/// A segment's line: start, direction (not normalised), length, unit tangent and the unit
/// normal of the diffuse fronts (−τ̂.y, τ̂.x).
#[derive(Clone, Copy)]
struct Line {
    p0: P,
    d: P,
    len: f64,
    tau: P,
    normal: P,
}

impl Line {
    fn of(scene: &Scene, j: usize) -> Option<Line> {
        let s = &scene.segments()[j];
        let (p0, p1) = (s.a.to_f64(), s.b.to_f64());
        let d = sub(p1, p0);
        let len = d.0.hypot(d.1);
        if !(len > 0.0 && len.is_finite()) {
            return None;
        }
        let tau = (d.0 / len, d.1 / len);
        Some(Line {
            p0,
            d,
            len,
            tau,
            normal: (-tau.1, tau.0),
        })
    }
    fn at(&self, u: f64) -> P {
        (self.p0.0 + u * self.d.0, self.p0.1 + u * self.d.1)
    }
    /// The signed distance of p from the line (positive on the normal's side).
    fn side(&self, p: P) -> f64 {
        dot(sub(p, self.p0), self.normal)
    }
    /// The parameter where the line through `a` with direction `v` meets this line.
    fn meet(&self, a: P, v: P) -> Option<f64> {
        let den = cross(v, self.d);
        if den == 0.0 {
            return None;
        }
        let u = cross(sub(self.p0, a), v) / den;
        u.is_finite().then_some(u)
    }
    fn reflect(&self, p: P) -> P {
        let s = self.side(p);
        (p.0 - 2.0 * s * self.normal.0, p.1 - 2.0 * s * self.normal.1)
    }
}

/// The parts of segment `j` (parameter intervals in [0, 1]) seen from `from` through the
/// window `window` (exact cuts: module docs); `from` may lie on another segment.
fn visible_intervals(scene: &Scene, from: P, j: usize, window: Option<(P, P)>) -> Vec<(f64, f64)> {
    let Some(line) = Line::of(scene, j) else {
        return Vec::new();
    };
    let mut cuts = vec![0.0, 1.0];
    for (i, s) in scene.segments().iter().enumerate() {
        if i == j || matches!(s.material, crate::plane::Material::Virtual) {
            continue;
        }
        let (a, b) = (s.a.to_f64(), s.b.to_f64());
        for q in [a, b] {
            if let Some(u) = line.meet(from, sub(q, from)) {
                cuts.push(u);
            }
        }
        if let Some(u) = line.meet(a, sub(b, a)) {
            cuts.push(u);
        }
    }
    if let Some((w0, w1)) = window {
        for v in [w0, w1] {
            if let Some(u) = line.meet(from, v) {
                cuts.push(u);
            }
        }
    }
    cuts.retain(|u| (0.0..=1.0).contains(u));
    cuts.sort_by(f64::total_cmp);
    cuts.dedup_by(|a, b| (*a - *b).abs() <= 1e-13);
    let mut out: Vec<(f64, f64)> = Vec::new();
    for w in cuts.windows(2) {
        let (u0, u1) = (w[0], w[1]);
        if u1 - u0 <= 1e-13 {
            continue;
        }
        let x = line.at(0.5 * (u0 + u1));
        let r = sub(x, from);
        let seen = r.0.hypot(r.1) > 0.0
            && window.is_none_or(|w| in_window(r, w))
            && clear(scene, from, x, j);
        if seen {
            match out.last_mut() {
                Some(last) if (last.1 - u0).abs() <= 1e-13 => last.1 = u1,
                _ => out.push((u0, u1)),
            }
        }
    }
    out
}

/// The intersection of two sorted lists of disjoint intervals.
fn intersect(a: &[(f64, f64)], b: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    for &(a0, a1) in a {
        for &(b0, b1) in b {
            let (lo, hi) = (a0.max(b0), a1.min(b1));
            if hi > lo {
                out.push((lo, hi));
            }
        }
    }
    out
}

/// The earliest arrival at one point ([`DiffuseArrivals::earliest`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EarliestArrival {
    /// A_k: the geometric length of the shortest path (the time is n·A).
    pub length: f64,
    /// The unit direction in which that path arrives.
    pub direction: (f64, f64),
    /// The point of the last diffuse scattering before (the emitter for k = 1).
    pub from: (f64, f64),
}

/// One sample of a field.
#[derive(Clone, Copy)]
struct Sample {
    u: f64,
    x: P,
    /// A_k(x) and the arrival's direction and origin; `None` where no light of k − 1
    /// diffuse bounces arrives.
    arrival: Option<EarliestArrival>,
}

/// The earliest arrivals of k-bounce light on one side of one segment, from one emitter.
struct Field {
    emitter: usize,
    bounces: u32,
    segment: usize,
    /// The side the light arrives at: +1 the normal's side, −1 the other.
    side: f64,
    /// The exact lit intervals (k = 1 only).
    lit: Vec<(f64, f64)>,
    /// Runs of samples (each a maximal stretch where A is finite and continuous).
    runs: Vec<Vec<Sample>>,
}

/// The earliest arrival times of light after one, two and three diffuse bounces on every
/// Lambertian segment side of a scene, for each point or cone emitter, and the diffuse
/// wavefronts they imply at any time (module docs of [`crate::plane::flight`]'s diffuse
/// part: exact lit intervals; A_2 in closed form; A_3 by samples and golden-section search).
///
/// Computed once per scene; [`DiffuseArrivals::fronts`] then gives the fronts at each time.
///
/// # Example
/// The seed's two walls x = ±2 (12 long, ρ = 1/2) with the light at the origin: light
/// that scattered off the left wall first reaches the right wall's point (2, y) along the
/// straight line from the left wall's mirror image of the light, (−4, 0): A_2 = √(36 + y²).
/// ```
/// use tprf::plane::*;
/// let half = Material::lambertian(tprf::scalar::ratio(1, 2));
/// let scene = SceneSpec::new("walls")
///     .segment(SegmentSpec::new("left", Point::new_i(-2, 6), Point::new_i(-2, -6), half.clone()))
///     .segment(SegmentSpec::new("right", Point::new_i(2, -6), Point::new_i(2, 6), half))
///     .emitter(Emitter::point("light", Point::new_i(0, 0)))
///     .build().unwrap();
/// let arr = flight::DiffuseArrivals::new(&scene, 100, 50, 3);
/// // The right wall's parameter 3/4 is (2, 3).
/// let a2 = arr.earliest(&scene, 0, 1, 2, (2.0, 3.0)).unwrap();
/// assert!((a2.length - 45f64.sqrt()).abs() < 1e-12);
/// assert!((a2.from.1 - 1.0).abs() < 1e-12); // through (−2, 1), a third of the way
/// ```
pub struct DiffuseArrivals {
    fields: Vec<Field>,
    max_bounces: u32,
}

/// The emitter data the fields need: apex, intensity per radian, window, index n.
struct Source {
    a: P,
    intensity: f64,
    window: Option<(P, P)>,
    n: f64,
}

fn sources(scene: &Scene) -> Vec<Option<Source>> {
    scene
        .emitters()
        .iter()
        .enumerate()
        .map(|(ei, e)| {
            let (a, intensity, window) = apex_of(e)?;
            let medium = scene.emitter_media()[ei];
            let n = exact_to_f64(&scene.media()[medium].properties.index);
            Some(Source {
                a,
                intensity,
                window,
                n,
            })
        })
        .collect()
}

/// The (ρ, τ) of segment `j` for light arriving at side `side` (+1: the normal's side of
/// [`Line`]); `None` if it is not Lambertian.
fn coefficients(scene: &Scene, j: usize, side: f64) -> Option<(f64, f64)> {
    let c = scene.segments()[j].material.diffuse(side > 0.0)?;
    Some((exact_to_f64(&c.reflectance), exact_to_f64(&c.transmittance)))
}

/// Whether light that arrived at segment `i`'s side `side` scatters to the point x (on
/// the same side: ρ > 0; on the other: τ > 0).
fn scatters_to(scene: &Scene, i: usize, line: &Line, side: f64, x: P) -> bool {
    let Some((rho, tau)) = coefficients(scene, i, side) else {
        return false;
    };
    let sx = line.side(x);
    (sx * side > 0.0 && rho > 0.0) || (sx * side < 0.0 && tau > 0.0)
}

/// Clips the intervals of segment `line` to the open half-plane side·(side of `of`) > 0.
fn clip_to_side(ints: &[(f64, f64)], line: &Line, of: &Line, side: f64) -> Vec<(f64, f64)> {
    let f0 = side * of.side(line.at(0.0));
    let f1 = side * of.side(line.at(1.0));
    let (lo, hi) = if f0 > 0.0 && f1 > 0.0 {
        (0.0, 1.0)
    } else if f0 <= 0.0 && f1 <= 0.0 {
        return Vec::new();
    } else {
        let u = f0 / (f0 - f1);
        if f0 > 0.0 {
            (0.0, u)
        } else {
            (u, 1.0)
        }
    };
    intersect(ints, &[(lo, hi)])
}

/// Runs of samples: split where A is undefined or jumps (A is 1-Lipschitz along a segment
/// where it is continuous).
fn runs_of(samples: Vec<Sample>, len: f64) -> Vec<Vec<Sample>> {
    let mut runs: Vec<Vec<Sample>> = Vec::new();
    let mut run: Vec<Sample> = Vec::new();
    for s in samples {
        let Some(a) = s.arrival else {
            if !run.is_empty() {
                runs.push(std::mem::take(&mut run));
            }
            continue;
        };
        if let Some(Sample {
            u,
            arrival: Some(b),
            ..
        }) = run.last()
        {
            let gap = (s.u - u) * len;
            if (a.length - b.length).abs() > gap * (1.0 + 1e-6) + 1e-9 {
                runs.push(std::mem::take(&mut run));
            }
        }
        run.push(s);
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs.retain(|r| r.len() >= 2);
    runs
}

impl DiffuseArrivals {
    /// The earliest arrivals of light after 1..=`max_bounces` (at most 3) diffuse bounces:
    /// `samples` (at least 2) points per unit of each exact lit interval's parameter for
    /// k = 1, `multi_samples` (at least 2) evenly spaced points per segment side for k ≥ 2.
    pub fn new(scene: &Scene, samples: usize, multi_samples: usize, max_bounces: u32) -> Self {
        let samples = samples.max(2);
        let multi = multi_samples.max(2);
        let max_bounces = max_bounces.min(3);
        let srcs = sources(scene);
        let nseg = scene.segments().len();
        let lines: Vec<Option<Line>> = (0..nseg).map(|j| Line::of(scene, j)).collect();
        let mut fields: Vec<Field> = Vec::new();
        if max_bounces == 0 {
            return DiffuseArrivals {
                fields,
                max_bounces,
            };
        }
        // k = 1: exact lit intervals.
        for (ei, src) in srcs.iter().enumerate() {
            let Some(src) = src else { continue };
            for (j, line) in lines.iter().enumerate() {
                let Some(line) = line else { continue };
                let side = line.side(src.a);
                if side == 0.0 || coefficients(scene, j, side).is_none() {
                    continue;
                }
                let side = side.signum();
                let lit = visible_intervals(scene, src.a, j, src.window);
                let mut runs = Vec::new();
                for &(u0, u1) in &lit {
                    let m = ((u1 - u0) * samples as f64).ceil().max(2.0) as usize;
                    let run: Vec<Sample> = (0..=m)
                        .map(|q| {
                            let u = if q == m {
                                u1
                            } else {
                                u0 + (u1 - u0) * q as f64 / m as f64
                            };
                            let x = line.at(u);
                            let r = dist(x, src.a);
                            Sample {
                                u,
                                x,
                                arrival: (r > 0.0).then(|| EarliestArrival {
                                    length: r,
                                    direction: ((x.0 - src.a.0) / r, (x.1 - src.a.1) / r),
                                    from: src.a,
                                }),
                            }
                        })
                        .collect();
                    runs.push(run);
                }
                fields.push(Field {
                    emitter: ei,
                    bounces: 1,
                    segment: j,
                    side,
                    lit,
                    runs,
                });
            }
        }
        let mut this = DiffuseArrivals {
            fields,
            max_bounces,
        };
        // k = 2, 3: per segment side, evenly spaced samples.
        for k in 2..=max_bounces {
            let mut new = Vec::new();
            for (ei, src) in srcs.iter().enumerate() {
                if src.is_none() {
                    continue;
                }
                for (j, line) in lines.iter().enumerate() {
                    let Some(line) = line else { continue };
                    for side in [1.0, -1.0] {
                        if coefficients(scene, j, side).is_none() {
                            continue;
                        }
                        let samples: Vec<Sample> = (0..=multi)
                            .map(|q| {
                                let u = q as f64 / multi as f64;
                                let x = line.at(u);
                                Sample {
                                    u,
                                    x,
                                    arrival: this.compute(scene, &srcs, &lines, ei, k, j, side, x),
                                }
                            })
                            .collect();
                        if samples.iter().any(|s| s.arrival.is_some()) {
                            new.push(Field {
                                emitter: ei,
                                bounces: k,
                                segment: j,
                                side,
                                lit: Vec::new(),
                                runs: runs_of(samples, line.len),
                            });
                        }
                    }
                }
            }
            this.fields.extend(new);
        }
        this
    }

    /// The highest bounce count computed.
    pub fn max_bounces(&self) -> u32 {
        self.max_bounces
    }

    /// The exact lit intervals (parameters in [0, 1] from the segment's `a` to its `b`) of
    /// segment `segment` from emitter `emitter` (empty if it is not Lambertian or unlit).
    pub fn lit_intervals(&self, emitter: usize, segment: usize) -> Vec<(f64, f64)> {
        self.fields
            .iter()
            .filter(|f| f.bounces == 1 && f.emitter == emitter && f.segment == segment)
            .flat_map(|f| f.lit.iter().copied())
            .collect()
    }

    /// The earliest arrival A_k at the point `x` of segment `segment` (on the segment; its
    /// side is the one the light comes from, the earlier if both) of light from emitter
    /// `emitter` after k − 1 diffuse bounces (k = `bounces`, 1..=[`Self::max_bounces`]);
    /// `None` if none arrives. k = 1, 2 are exact; k = 3 as the module docs say.
    pub fn earliest(
        &self,
        scene: &Scene,
        emitter: usize,
        segment: usize,
        bounces: u32,
        x: (f64, f64),
    ) -> Option<EarliestArrival> {
        if bounces == 0 || bounces > self.max_bounces || segment >= scene.segments().len() {
            return None;
        }
        let srcs = sources(scene);
        let lines: Vec<Option<Line>> = (0..scene.segments().len())
            .map(|j| Line::of(scene, j))
            .collect();
        let mut best: Option<EarliestArrival> = None;
        for side in [1.0, -1.0] {
            if coefficients(scene, segment, side).is_none() {
                continue;
            }
            let a = self.compute(scene, &srcs, &lines, emitter, bounces, segment, side, x);
            if let Some(a) = a {
                if best.is_none_or(|b| a.length < b.length) {
                    best = Some(a);
                }
            }
        }
        best
    }

    /// A_k at x on segment j's side `side` (module docs).
    #[allow(clippy::too_many_arguments)]
    fn compute(
        &self,
        scene: &Scene,
        srcs: &[Option<Source>],
        lines: &[Option<Line>],
        ei: usize,
        k: u32,
        j: usize,
        side: f64,
        x: P,
    ) -> Option<EarliestArrival> {
        let src = srcs.get(ei)?.as_ref()?;
        let lj = lines.get(j)?.as_ref()?;
        match k {
            1 => {
                if lj.side(src.a) * side <= 0.0 {
                    return None;
                }
                let u = dot(sub(x, lj.p0), lj.d) / (lj.len * lj.len);
                let lit = self
                    .fields
                    .iter()
                    .filter(|f| f.bounces == 1 && f.emitter == ei && f.segment == j)
                    .any(|f| f.lit.iter().any(|&(u0, u1)| u >= u0 && u <= u1));
                let r = dist(x, src.a);
                (lit && r > 0.0).then(|| EarliestArrival {
                    length: r,
                    direction: ((x.0 - src.a.0) / r, (x.1 - src.a.1) / r),
                    from: src.a,
                })
            }
            2 => self.second(scene, src, lines, ei, j, side, x),
            _ => self.third(scene, src, lines, ei, j, side, x),
        }
    }

    /// A_2 in closed form (module docs).
    #[allow(clippy::too_many_arguments)]
    fn second(
        &self,
        scene: &Scene,
        src: &Source,
        lines: &[Option<Line>],
        ei: usize,
        j: usize,
        side: f64,
        x: P,
    ) -> Option<EarliestArrival> {
        let lj = lines[j].as_ref()?;
        let mut best: Option<EarliestArrival> = None;
        for f in self
            .fields
            .iter()
            .filter(|f| f.bounces == 1 && f.emitter == ei && f.segment != j)
        {
            let i = f.segment;
            let Some(li) = lines[i].as_ref() else {
                continue;
            };
            if !scatters_to(scene, i, li, f.side, x) || li.side(x) == 0.0 {
                continue;
            }
            let seen = visible_intervals(scene, x, i, None);
            let ints = clip_to_side(&intersect(&f.lit, &seen), li, lj, side);
            if ints.is_empty() {
                continue;
            }
            // The unconstrained minimiser on i's line: where the segment from x to a (or to
            // a's image, a and x on the same side) crosses it.
            let target = if li.side(src.a) * li.side(x) > 0.0 {
                li.reflect(src.a)
            } else {
                src.a
            };
            let Some(ustar) = li.meet(x, sub(target, x)) else {
                continue;
            };
            for (u0, u1) in ints {
                let y = li.at(ustar.clamp(u0, u1));
                let (ra, rb) = (dist(src.a, y), dist(y, x));
                if rb <= 0.0 {
                    continue;
                }
                let length = ra + rb;
                if best.is_none_or(|b| length < b.length) {
                    best = Some(EarliestArrival {
                        length,
                        direction: ((x.0 - y.0) / rb, (x.1 - y.1) / rb),
                        from: y,
                    });
                }
            }
        }
        best
    }

    /// A_3 by the bounce-2 samples and golden-section search (module docs).
    #[allow(clippy::too_many_arguments)]
    fn third(
        &self,
        scene: &Scene,
        src: &Source,
        lines: &[Option<Line>],
        ei: usize,
        j: usize,
        side: f64,
        x: P,
    ) -> Option<EarliestArrival> {
        let lj = lines[j].as_ref()?;
        let mut best: Option<EarliestArrival> = None;
        for f in self
            .fields
            .iter()
            .filter(|f| f.bounces == 2 && f.emitter == ei && f.segment != j)
        {
            let i = f.segment;
            let Some(li) = lines[i].as_ref() else {
                continue;
            };
            if !scatters_to(scene, i, li, f.side, x) || li.side(x) == 0.0 {
                continue;
            }
            let ok = |y: P| side * lj.side(y) > 0.0 && clear(scene, y, x, i);
            // The value through the point of parameter u of segment i, exact A_2 there.
            let through = |u: f64| -> Option<(f64, P, f64)> {
                let y = li.at(u);
                if !ok(y) {
                    return None;
                }
                let a2 = self.second(scene, src, lines, ei, i, f.side, y)?;
                let rb = dist(y, x);
                (rb > 0.0).then_some((a2.length + rb, y, rb))
            };
            for run in &f.runs {
                let mut arg: Option<(usize, f64)> = None;
                for (q, s) in run.iter().enumerate() {
                    let Some(a) = s.arrival else { continue };
                    if !ok(s.x) {
                        continue;
                    }
                    let v = a.length + dist(s.x, x);
                    if arg.is_none_or(|(_, b)| v < b) {
                        arg = Some((q, v));
                    }
                }
                let Some((q, _)) = arg else { continue };
                let (mut lo, mut hi) = (
                    run[q.saturating_sub(1)].u,
                    run[(q + 1).min(run.len() - 1)].u,
                );
                let mut cands = vec![run[q].u];
                // Golden-section search on [lo, hi].
                let g = 0.5 * (5f64.sqrt() - 1.0);
                let val = |u: f64| through(u).map_or(f64::INFINITY, |v| v.0);
                let (mut c, mut d) = (hi - g * (hi - lo), lo + g * (hi - lo));
                let (mut fc, mut fd) = (val(c), val(d));
                for _ in 0..60 {
                    if hi - lo <= 1e-12 {
                        break;
                    }
                    if fc < fd {
                        hi = d;
                        d = c;
                        fd = fc;
                        c = hi - g * (hi - lo);
                        fc = val(c);
                    } else {
                        lo = c;
                        c = d;
                        fc = fd;
                        d = lo + g * (hi - lo);
                        fd = val(d);
                    }
                }
                cands.push(0.5 * (lo + hi));
                for u in cands {
                    if let Some((length, y, rb)) = through(u) {
                        if best.is_none_or(|b| length < b.length) {
                            best = Some(EarliestArrival {
                                length,
                                direction: ((x.0 - y.0) / rb, (x.1 - y.1) / rb),
                                from: y,
                            });
                        }
                    }
                }
            }
        }
        best
    }

    /// The diffuse wavefronts at time `t` (optical path length) of every computed bounce
    /// count, each [`Front`] with `diffuse` set and `bounces` = k. Single-bounce fronts carry
    /// the energy density of the first `shell` of optical path behind them (module docs of
    /// [`crate::plane::flight`]); fronts of k ≥ 2 carry `NaN` (no density). Fronts are cut
    /// where the scattered light is occluded or leaves the scene's box.
    pub fn fronts(&self, scene: &Scene, t: f64, shell: f64) -> Vec<Front> {
        let world = WorldBox::of(scene);
        let inside = |p: P| {
            let m = 1e-9 * (1.0 + (world.max.0 - world.min.0).abs() + (world.max.1 - world.min.1));
            p.0 >= world.min.0 - m
                && p.0 <= world.max.0 + m
                && p.1 >= world.min.1 - m
                && p.1 <= world.max.1 + m
        };
        let shell = if shell.is_finite() && shell > 0.0 {
            shell
        } else {
            0.0
        };
        let srcs = sources(scene);
        let mut out = Vec::new();
        for f in &self.fields {
            let Some(src) = srcs.get(f.emitter).and_then(|s| s.as_ref()) else {
                continue;
            };
            let Some(line) = Line::of(scene, f.segment) else {
                continue;
            };
            let Some((rho, tau)) = coefficients(scene, f.segment, f.side) else {
                continue;
            };
            let (n, intensity) = (src.n, src.intensity);
            let reach = t / n;
            let normal = line.normal;
            let tang = line.tau;
            let toward = (f.side * normal.0, f.side * normal.1);
            let j = f.segment;
            // Whether a sample of this field reaches p before `reach` (the fronts of k ≥ 2
            // only: module docs).
            let earlier = |p: P, out_side: P| {
                f.bounces >= 2
                    && f.runs.iter().flatten().any(|s| {
                        s.arrival.is_some_and(|a| {
                            a.length + dist(p, s.x) < reach - 1e-9 * (1.0 + reach)
                                && dot(sub(p, s.x), out_side) > 0.0
                                && clear(scene, s.x, p, j)
                        })
                    })
            };
            for (k, transmit) in [(rho, false), (tau, true)] {
                if k <= 0.0 {
                    continue;
                }
                let out_side = if transmit {
                    (-toward.0, -toward.1)
                } else {
                    toward
                };
                let specular = |w: P| {
                    if transmit {
                        w
                    } else {
                        let wn = dot(w, normal);
                        (w.0 - 2.0 * wn * normal.0, w.1 - 2.0 * wn * normal.1)
                    }
                };
                let dens1 = |cos: f64, ra: f64, rb: f64| {
                    if f.bounces == 1 {
                        2.0 * onset_coefficient(k, intensity, cos, ra, rb, n) * shell.sqrt()
                    } else {
                        f64::NAN
                    }
                };
                let empty = Front {
                    points: Vec::new(),
                    density: Vec::new(),
                    bounces: f.bounces,
                    diffuse: true,
                };
                let mut push = |fr: &mut Front, y: Option<(P, f64)>| match y {
                    Some((p, dens)) => {
                        fr.points.push(p);
                        fr.density.push(dens);
                    }
                    None => {
                        if fr.points.len() >= 2 {
                            out.push(fr.clone());
                        }
                        fr.points.clear();
                        fr.density.clear();
                    }
                };
                for run in &f.runs {
                    let lits: Vec<(P, EarliestArrival)> = run
                        .iter()
                        .filter_map(|s| s.arrival.map(|a| (s.x, a)))
                        .collect();
                    if lits.len() < 2 {
                        continue;
                    }
                    let mut fr = empty.clone();
                    for &(x, a) in &lits {
                        let rb = reach - a.length;
                        let u = specular(a.direction);
                        let y = (x.0 + rb * u.0, x.1 + rb * u.1);
                        let cos = dot(a.direction, normal).abs();
                        let ok =
                            rb > 0.0 && inside(y) && clear(scene, x, y, j) && !earlier(y, out_side);
                        push(&mut fr, ok.then_some((y, dens1(cos, a.length, rb))));
                    }
                    push(&mut fr, None);
                    let ends = [(lits[0], (-tang.0, -tang.1)), (lits[lits.len() - 1], tang)];
                    for ((x, a), out_tau) in ends {
                        let rb = reach - a.length;
                        if rb <= 0.0 {
                            continue;
                        }
                        let u = specular(a.direction);
                        let along = dot(u, out_tau);
                        let across = dot(u, out_side);
                        let psi0 = across.atan2(along);
                        if psi0.is_nan() || psi0 <= 0.0 {
                            continue;
                        }
                        let cos = dot(a.direction, normal).abs();
                        let steps = 32;
                        let mut fr = empty.clone();
                        for q in 0..=steps {
                            let psi = psi0 * (1.0 - q as f64 / steps as f64);
                            let w = (
                                psi.cos() * out_tau.0 + psi.sin() * out_side.0,
                                psi.cos() * out_tau.1 + psi.sin() * out_side.1,
                            );
                            let y = (x.0 + rb * w.0, x.1 + rb * w.1);
                            let ok = inside(y) && clear(scene, x, y, j) && !earlier(y, out_side);
                            let dens = if f.bounces >= 2 {
                                f64::NAN
                            } else if q == 0 {
                                dens1(cos, a.length, rb)
                            } else {
                                // g per unit length over |dL/dℓ| (module docs), times the shell.
                                let cos_out = psi.sin();
                                let g = 0.5 * k * intensity * cos / a.length * cos_out / rb;
                                let slope = dot(a.direction, out_tau) - dot(w, out_tau);
                                g / (n * slope.abs()) * shell
                            };
                            push(&mut fr, ok.then_some((y, dens)));
                        }
                        push(&mut fr, None);
                    }
                }
            }
        }
        out
    }
}

/// The diffuse wavefronts at time `t` (optical path length) of light scattered once by the
/// scene's Lambertian segments, straight from each point or cone emitter (module docs):
/// the mirror-like envelope across every exactly lit interval, sampled at `samples` (at
/// least 2) points per unit of the segment's parameter, and the arcs around each
/// interval's ends, with the energy density of the first `shell` of optical path behind
/// the front. Fronts are cut where the scattered light is occluded or leaves the scene's
/// box. ([`DiffuseArrivals::fronts`] adds the fronts after two and three bounces.)
///
/// The lit intervals are exact: shadow edges are cut at the shadow lines through the
/// occluders' ends (module docs of the diffuse part). Emitter and segment are taken in the
/// emitter's medium (index n), other media are not crossed. Light reaching a Lambertian
/// segment through mirrors has no fronts here.
///
/// # Example
/// A point source 1 above a long Lambertian floor: at t = 3 the reflected front is the
/// circle of radius 3 around the image source (0, −1), above the floor.
/// ```
/// use tprf::plane::*;
/// let scene = SceneSpec::new("floor")
///     .segment(SegmentSpec::new("floor", Point::new_i(10, 0), Point::new_i(-10, 0), Material::lambertian(tprf::scalar::ratio(1, 2))))
///     .emitter(Emitter::point("e", Point::new_i(0, 1)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(0, 5))))
///     .build().unwrap();
/// let fronts = flight::diffuse_wavefronts(&scene, 3.0, 200, 0.1);
/// assert!(!fronts.is_empty() && fronts.iter().all(|f| f.diffuse));
/// for f in fronts.iter().filter(|f| f.points.len() > 30) {
///     for &(x, y) in &f.points {
///         assert!(y >= 0.0 && ((x * x + (y + 1.0) * (y + 1.0)).sqrt() - 3.0).abs() < 1e-9);
///     }
/// }
/// ```
pub fn diffuse_wavefronts(scene: &Scene, t: f64, samples: usize, shell: f64) -> Vec<Front> {
    DiffuseArrivals::new(scene, samples, 2, 1).fronts(scene, t, shell)
}
