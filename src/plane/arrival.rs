//! What an observer reads from a beam: the chain's coefficients, the ray-tube spreading, the
//! observer's definition and sensitivity; and whether the ray to the observer is blocked.

use super::beam::{locate_traced, traced_side, Beam, Param, Undecided};
use super::chain::{trace, EventKind, Launch, LaunchKind, Traced};
use super::chain_time::{ChainTime, Refiner, TracedTime};
use super::fan::{hits_before, ExactFan};
use super::fresnel::{reflectance, reflectance_exact};
use super::geometry::{cross_sign, exact_sqrt, Point};
use super::material::Material;
use super::observer::{Definition, Observer};
use super::scene::Scene;
use crate::numerics::interval::F64Interval;
use crate::scalar::{exact_to_f64, Exact};
use num_traits::{One, Signed, Zero};
use std::cmp::Ordering;
use std::sync::Arc;

/// The fraction of energy a chain event passes on, for |cos θi| = `cos_i`.
pub(crate) fn coefficient(scene: &Scene, e: &super::chain::Event, cos_i: f64) -> f64 {
    let seg = &scene.segments()[e.seg];
    let cache = scene.trace_cache();
    match &seg.material {
        Material::Dielectric => {
            let n1 = cache.index_f64[e.medium_before];
            let other = if e.from_front {
                seg.back_medium
            } else {
                seg.front_medium
            };
            let n2 = cache.index_f64[other];
            if n1 == n2 {
                return match e.kind {
                    EventKind::Reflect => 0.0,
                    _ => 1.0,
                };
            }
            let r = reflectance(n1, n2, cos_i);
            match e.kind {
                EventKind::Reflect => r,
                _ => 1.0 - r,
            }
        }
        _ => match cache.coef_f64[e.seg][e.from_front as usize] {
            Some((r, t)) => match e.kind {
                EventKind::Reflect => r,
                _ => t,
            },
            None => 0.0,
        },
    }
}

/// The exact coefficient when it is rational (`cos_i2` = cos² θi, exact), else `None`.
pub(crate) fn coefficient_exact(
    scene: &Scene,
    e: &super::chain::Event,
    cos_i2: Option<&Exact>,
) -> Option<Exact> {
    let seg = &scene.segments()[e.seg];
    match &seg.material {
        Material::Dielectric => {
            let n1 = &scene.media()[e.medium_before].properties.index;
            let other = if e.from_front {
                seg.back_medium
            } else {
                seg.front_medium
            };
            let n2 = &scene.media()[other].properties.index;
            if n1 == n2 {
                return Some(match e.kind {
                    EventKind::Reflect => Exact::zero(),
                    _ => Exact::one(),
                });
            }
            let r = reflectance_exact(n1, n2, cos_i2?)?;
            Some(match e.kind {
                EventKind::Reflect => r,
                _ => Exact::one() - r,
            })
        }
        m => m.coefficients(e.from_front).map(|c| match e.kind {
            EventKind::Reflect => c.reflectance,
            _ => c.transmittance,
        }),
    }
}

/// Π of the chain's coefficients and of the media's transmittance exp(−μℓ) along its legs,
/// for a traced ray.
pub(crate) fn chain_factor<N: super::arith::Num>(
    scene: &Scene,
    events: &[super::chain::Event],
    r: &Traced<N>,
) -> f64 {
    let mut f = 1.0;
    for (e, ci) in events.iter().zip(&r.cos_in) {
        f *= coefficient(scene, e, ci.mid().clamp(0.0, 1.0));
    }
    for (m, len) in &r.legs {
        let mu = scene.trace_cache().absorption_f64[*m];
        if mu > 0.0 {
            f *= (-mu * len.mid().max(0.0)).exp();
        }
    }
    f
}

/// One arrival of a beam at an observer.
#[derive(Debug, Clone)]
pub(crate) struct Arrival {
    pub observer: usize,
    pub pixel: Option<usize>,
    pub time: ChainTime,
    pub weight: f64,
    pub weight_exact: Option<Exact>,
    /// The parameter of the ray (midpoint).
    pub u: f64,
    /// 1, or 1/2 when the observer lies exactly on the beam's edge or a graze.
    pub edge: f64,
    /// Whether some decision was not certified.
    pub undecided: bool,
}

/// The reading weight W(ω)·O(ω) of an observer for light coming from `omega` (`None`: not
/// seen), with the camera pixel.
fn reading(obs: &Observer, omega: &Point) -> Option<(Option<usize>, f64, Option<Exact>)> {
    let (ox, oy) = omega.to_f64();
    let olen = (ox * ox + oy * oy).sqrt();
    match obs {
        Observer::Point(p) => {
            let o = p.sensitivity(omega);
            if o.is_zero() {
                return None;
            }
            let (c, c_exact) = match (&p.normal, p.definition) {
                (_, Definition::Fluence) | (None, _) => (1.0, Some(Exact::one())),
                (Some(n), def) => {
                    let (nx, ny) = n.to_f64();
                    let c = (nx * ox + ny * oy) / ((nx * nx + ny * ny).sqrt() * olen);
                    let d = Point::dot(n, omega);
                    let ce = exact_sqrt(&(n.norm2() * omega.norm2())).map(|l| &d / l);
                    match def {
                        Definition::Cosine => {
                            if !d.is_positive() {
                                return None;
                            }
                            (c.max(0.0), ce)
                        }
                        _ => (c.abs(), ce.map(|x| x.abs())),
                    }
                }
            };
            Some((None, c * exact_to_f64(&o), c_exact.map(|c| c * o)))
        }
        Observer::Camera(cam) => {
            let pixel = cam.pixel_of(omega)?;
            let (lx, ly) = cam.look.to_f64();
            let c = (lx * ox + ly * oy) / ((lx * lx + ly * ly).sqrt() * olen);
            let d = Point::dot(&cam.look, omega);
            let ce = exact_sqrt(&(cam.look.norm2() * omega.norm2())).map(|l| &d / l);
            Some((Some(pixel), c, ce))
        }
    }
}

/// The reading for an enclosed direction: certified when every corner classifies alike.
fn reading_iv(
    obs: &Observer,
    dx: F64Interval,
    dy: F64Interval,
) -> Option<(Option<usize>, f64, bool)> {
    let corner = |x: f64, y: f64| Point::from_f64(-x, -y);
    let mid = corner(dx.midpoint(), dy.midpoint())?;
    let (pix, w, _) = reading(obs, &mid)?;
    let mut undecided = false;
    for (x, y) in [
        (dx.lo(), dy.lo()),
        (dx.lo(), dy.hi()),
        (dx.hi(), dy.lo()),
        (dx.hi(), dy.hi()),
    ] {
        if let Some(p) = corner(x, y) {
            match reading(obs, &p) {
                Some((q, _, _)) if q == pix => {}
                _ => undecided = true,
            }
        }
    }
    Some((pix, w, undecided))
}

/// The factor by which segments grazed at their endpoints before the observer dim a ray
/// (1: clear, 1/2: one side blocked at one graze, 0: blocked), exact.
fn graze_factor(scene: &Scene, d: &Point, x: &Point) -> f64 {
    let (mut left, mut right) = (false, false);
    for s in scene.segments() {
        let other = if &s.a == x {
            &s.b
        } else if &s.b == x {
            &s.a
        } else {
            if super::geometry::in_segment_interior(x, &s.a, &s.b) {
                return 0.0;
            }
            continue;
        };
        match cross_sign(d, &(other - x)) {
            Ordering::Greater => left = true,
            Ordering::Less => right = true,
            Ordering::Equal => {
                left = true;
                right = true;
            }
        }
    }
    ((!left) as u8 as f64 + (!right) as u8 as f64) / 2.0
}

/// The arrival of an exact-fan beam at observer `k`, if its rays reach it unblocked.
pub(crate) fn arrive_exact(
    scene: &Scene,
    beam: &Beam,
    fan: &ExactFan,
    k: usize,
    all: &[usize],
) -> Option<Arrival> {
    let obs = &scene.observers()[k];
    let q = obs.position();
    let u = fan.locate(q)?;
    let (lo, hi) = (beam.lo.exact()?, beam.hi.exact()?);
    if u < *lo || u > *hi {
        return None;
    }
    let mut edge = if u == *lo || u == *hi { 0.5 } else { 1.0 };
    let ray = fan.ray(&u);
    let tq = Point::dot(&(q - &ray.o), &ray.d) / ray.d.norm2();
    let exclude = beam.window.map(|w| w.0);
    let mut grazed: Vec<Point> = Vec::new();
    for h in hits_before(&ray, scene, all, exclude, &tq) {
        let one = Exact::one();
        if h.v.is_positive() && h.v < one {
            return None;
        }
        let s = &scene.segments()[h.seg];
        let x = if h.v.is_zero() {
            s.a.clone()
        } else {
            s.b.clone()
        };
        if !grazed.contains(&x) {
            edge *= graze_factor(scene, &ray.d, &x);
            grazed.push(x);
        }
    }
    if edge == 0.0 {
        return None;
    }
    let omega = -&ray.d;
    let (pixel, w_obs, w_obs_exact) = reading(obs, &omega)?;
    let time = ChainTime::Certified(fan.time_at(q, &u)?);
    let events = beam.events();
    let uf = exact_to_f64(&u);
    let (weight, _) = spread_weight(scene, &beam.launch, &events, q, uf)?;
    let weight = weight * w_obs * edge;
    let weight_exact = exact_weight(scene, beam, fan, q, &u, w_obs_exact, edge);
    Some(Arrival {
        observer: k,
        pixel,
        time,
        weight,
        weight_exact,
        u: uf,
        edge,
        undecided: false,
    })
}

/// flux · Π / w at `q` for ray `u` (evaluated in `f64`): (weight, tube width).
fn spread_weight(
    scene: &Scene,
    launch: &Launch,
    events: &[super::chain::Event],
    q: &Point,
    u: f64,
) -> Option<(f64, f64)> {
    let r = trace(scene, launch, events, &u)?;
    let (qx, qy) = q.to_f64();
    let dist = ((qx - r.ox).powi(2) + (qy - r.oy).powi(2)).sqrt();
    let w = r.w + dist * r.sigma;
    // Also refuses a NaN width.
    if w.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    let mut f = chain_factor(scene, events, &r);
    let mu = exact_to_f64(&scene.media()[r.medium].properties.absorption);
    if mu > 0.0 {
        f *= (-mu * dist).exp();
    }
    Some((launch.flux_per_u(u) * f / w, w))
}

/// The exact weight of an exact-fan arrival, when every factor is rational: a collimated beam
/// with rational coefficients, clear media, a rational beam width and a rational cosine.
fn exact_weight(
    scene: &Scene,
    beam: &Beam,
    fan: &ExactFan,
    _q: &Point,
    _u: &Exact,
    w_obs: Option<Exact>,
    edge: f64,
) -> Option<Exact> {
    let LaunchKind::Parallel { o0, o1, dir } = &beam.launch.kind else {
        return None;
    };
    let _ = fan;
    let density = beam.launch.density_exact.as_ref()?;
    let factor = beam.factor_exact.as_ref()?;
    if beam.varying {
        return None;
    }
    for e in beam.events() {
        if !scene.media()[e.medium_before]
            .properties
            .absorption
            .is_zero()
        {
            return None;
        }
    }
    if !scene.media()[beam.medium].properties.absorption.is_zero() {
        return None;
    }
    // Width across the beam: |(o1 − o0) × e| / |e|.
    let cross = Point::cross(&(o1 - o0), dir).abs();
    let len = exact_sqrt(&dir.norm2())?;
    let w = cross / len;
    if w.is_zero() {
        return None;
    }
    let edge = if edge == 1.0 {
        Exact::one()
    } else if edge == 0.5 {
        Exact::new(1.into(), 2.into())
    } else {
        return None;
    };
    Some(density * factor / w * w_obs? * edge)
}

/// The arrival of a traced beam at observer `k`.
pub(crate) fn arrive_traced(
    scene: &Arc<Scene>,
    beam: &Beam,
    k: usize,
    all: &[usize],
    und: &mut Undecided,
) -> Option<Arrival> {
    let obs = &scene.observers()[k];
    let q = obs.position();
    if let Some((w, side)) = beam.window {
        let ws = &scene.segments()[w];
        if super::geometry::side_of_line(&ws.a, &ws.dir, q) != side {
            return None;
        }
    }
    let events = beam.events();
    let launch = &beam.launch;
    let (alo, ahi) = beam.lo.bounds();
    let (blo, bhi) = beam.hi.bounds();
    let mut edge = 1.0;
    let mut undecided = false;
    let (x, y, side_lo) = match locate_traced(scene, launch, &events, ahi, blo, q) {
        Some(v) => v,
        None => {
            // On an edge of the beam (inside an end's enclosure)?
            let s = |u: f64| traced_side(scene, launch, &events, u, q);
            let at_lo = s(alo) != s(ahi) && alo < ahi || s(alo) == Some(Ordering::Equal);
            let at_hi = s(blo) != s(bhi) && blo < bhi || s(bhi) == Some(Ordering::Equal);
            if !(at_lo || at_hi) {
                return None;
            }
            edge = 0.5;
            if matches!(beam.lo, Param::Approx(..)) || matches!(beam.hi, Param::Approx(..)) {
                undecided = true;
                und.count += 1;
            }
            if at_lo {
                (alo, ahi, s(alo).unwrap_or(Ordering::Less))
            } else {
                (blo, bhi, s(blo).unwrap_or(Ordering::Less))
            }
        }
    };
    let uiv = F64Interval::new(x, y).ok()?;
    let r = trace(scene, launch, &events, &uiv)?;
    let (qx, qy) = q.intervals();
    let dist = ((qx - r.ox).square() + (qy - r.oy).square()).sqrt().ok()?;
    // Blocked before the observer?
    let exclude = beam.window.map(|w| w.0);
    for &s in all {
        if Some(s) == exclude {
            continue;
        }
        let Some((t, v)) = r.hit(scene, s) else {
            continue;
        };
        let before = t.hi() < dist.lo() && t.lo() > 0.0;
        let inside = v.lo() > 0.0 && v.hi() < 1.0;
        let miss = t.lo() >= dist.hi() || t.hi() <= 0.0 || v.hi() < 0.0 || v.lo() > 1.0;
        if miss {
            continue;
        }
        if before && inside {
            return None;
        }
        undecided = true;
        und.count += 1;
        if t.midpoint() < dist.midpoint() && (0.0..=1.0).contains(&v.midpoint()) {
            return None;
        }
    }
    let (pixel, w_obs, und_dir) = reading_iv(obs, r.dx, r.dy)?;
    if und_dir {
        undecided = true;
        und.count += 1;
    }
    let n = F64Interval::from_exact(&scene.media()[r.medium].properties.index);
    let t = r.optical + dist * n;
    let uc = uiv.midpoint();
    let (weight, _) = spread_weight(scene, launch, &events, q, uc)?;
    let refiner = Arc::new(Refiner::new(
        scene.clone(),
        launch.clone(),
        events.clone(),
        q.clone(),
        (Exact::from_float(x)?, Exact::from_float(y)?),
        side_lo,
    ));
    let time = super::refract::single_refraction_time(scene, beam, &events, q, x, y)
        .map(ChainTime::Certified)
        .unwrap_or_else(|| ChainTime::Traced(TracedTime::new(t.lo(), t.hi(), refiner)));
    Some(Arrival {
        observer: k,
        pixel,
        time,
        weight: weight * w_obs * edge,
        weight_exact: None,
        u: uc,
        edge,
        undecided,
    })
}
