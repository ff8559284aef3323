//! The energy a sub-beam carries, and where it goes: the integrals behind the 2D ledger.
//!
//! A sub-beam's rays u ∈ [a, b] carry `flux(u)·Π(u) du`, where `flux` is the emitter's energy
//! per unit u and Π the chain's coefficients and media transmittances so far. Over its leg the
//! medium keeps `exp(−μℓ(u))`; at the segment it meets, a fraction R(u) is reflected and T(u)
//! passed on (Fresnel at a dielectric, with total internal reflection). With a horizon H,
//! only rays that left the window by H (`T_start(u) ≤ H`, as the parent beam decided it:
//! [`Beam::started`]) or reached the segment by H (`T_hit(u) ≤ H`) count as such; the rest
//! is still in flight.
//!
//! When nothing varies along the sub-beam (constant coefficients, clear media, no horizon
//! inside it) the energies are closed forms, `Π·I·Δφ` or `Π·Φ·Δu`. Otherwise they are
//! integrated by adaptive Gauss–Kronrod (7–15) on pieces split at the critical angle and at
//! the horizon crossings (found on the pieces where the times are monotone, never by
//! sampling); all components share the nodes, so the split at each segment
//! balances to rounding, and the quadrature error estimate is reported.

use super::arrival::{chain_factor, coefficient};
use super::beam::{Beam, Sub};
use super::chain::{step, trace, Event, EventKind};
use super::material::Material;
use super::scene::Scene;
use crate::scalar::exact_to_f64;

/// The energies of one sub-beam.
#[derive(Debug, Clone, Default)]
pub(crate) struct LegEnergy {
    /// Energy that left the window by the horizon.
    pub start: f64,
    /// Of that, the part whose rays reached the segment by the horizon (before absorption).
    pub reached: f64,
    /// The same after the medium's absorption on the leg.
    pub arrived: f64,
    /// The reflected part of `arrived`.
    pub reflected: f64,
    /// The transmitted part of `arrived`.
    pub transmitted: f64,
    /// The quadrature error estimate (0 for closed forms).
    pub error: f64,
    /// With a horizon inside the sub-beam: the rays (disjoint, increasing u-intervals) that
    /// reached the segment by the horizon, the pieces `reached` was integrated over. Their
    /// children inherit them as the rays that left their window by the horizon
    /// ([`Beam::started`]). `None`: every ray that left the window reached it.
    pub reached_by: Option<Vec<(f64, f64)>>,
}

/// The world's bounding box (of every segment, emitter and observer): rays that meet nothing
/// leave the world where they cross it (the seed's "bound the world").
#[derive(Debug, Clone, Copy)]
pub(crate) struct WorldBox {
    pub min: (f64, f64),
    pub max: (f64, f64),
}

impl WorldBox {
    pub fn of(scene: &Scene) -> Self {
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for s in scene.segments() {
            pts.push(s.a.to_f64());
            pts.push(s.b.to_f64());
        }
        for e in scene.emitters() {
            pts.push(e.anchor().to_f64());
            if let super::emitter::EmitterShape::Collimated { to, .. } = &e.shape {
                pts.push(to.to_f64());
            }
        }
        for o in scene.observers() {
            pts.push(o.position().to_f64());
        }
        let (mut lo, mut hi) = (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        );
        for (x, y) in pts {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
        if !lo.0.is_finite() {
            return WorldBox {
                min: (-1.0, -1.0),
                max: (1.0, 1.0),
            };
        }
        WorldBox { min: lo, max: hi }
    }

    /// The distance from `(ox, oy)` along the unit direction `(dx, dy)` to the box's edge.
    pub fn exit(&self, (ox, oy): (f64, f64), (dx, dy): (f64, f64)) -> f64 {
        let mut t = f64::INFINITY;
        for (o, d, lo, hi) in [
            (ox, dx, self.min.0, self.max.0),
            (oy, dy, self.min.1, self.max.1),
        ] {
            if d > 0.0 {
                t = t.min((hi - o) / d);
            } else if d < 0.0 {
                t = t.min((lo - o) / d);
            }
        }
        t.max(0.0)
    }
}

/// The values integrated at one ray: [start, reached, arrived, reflected, transmitted].
type Values = [f64; 5];

/// What a sub-beam's rays see, per ray.
struct Integrand<'a> {
    scene: &'a Scene,
    beam: &'a Beam,
    events: &'a [Event],
    hit: Option<(usize, bool)>,
    world: WorldBox,
}

struct RayInfo {
    f: f64,
    absorb: f64,
    r: f64,
    t: f64,
    t_hit: f64,
}

impl Integrand<'_> {
    fn info(&self, u: f64) -> Option<RayInfo> {
        let mut r0 = trace(self.scene, &self.beam.launch, self.events, &u)?;
        let f = self.beam.launch.flux_per_u(u) * chain_factor(self.scene, self.events, &r0);
        let t_start = r0.optical;
        let cache = self.scene.trace_cache();
        let n = cache.index_f64[self.beam.medium];
        let mu = cache.absorption_f64[self.beam.medium];
        let (len, r, t) = match self.hit {
            Some((seg, front)) => {
                // r0 is not needed after this step (f and t_start are taken).
                let r1 = &mut r0;
                let e = Event {
                    seg,
                    kind: EventKind::Pass,
                    from_front: front,
                    medium_before: self.beam.medium,
                    medium_after: self.beam.medium,
                };
                step(self.scene, r1, &e)?;
                let len = r1.legs.last()?.1.max(0.0);
                let ci = r1.cos_in.last()?.clamp(0.0, 1.0);
                let (rr, tt) = split(self.scene, &e, ci);
                (len, rr, tt)
            }
            None => {
                let len = self.world.exit((r0.ox, r0.oy), (r0.dx, r0.dy));
                (len, 0.0, 0.0)
            }
        };
        let absorb = if mu > 0.0 { (-mu * len).exp() } else { 1.0 };
        Some(RayInfo {
            f,
            absorb,
            r,
            t,
            t_hit: t_start + n * len,
        })
    }

    fn values(&self, u: f64, mask0: f64, mask1: f64) -> Values {
        match self.info(u) {
            Some(i) => {
                let arrived = i.f * i.absorb * mask1;
                [
                    i.f * mask0,
                    i.f * mask1,
                    arrived,
                    arrived * i.r,
                    arrived * i.t,
                ]
            }
            None => [0.0; 5],
        }
    }
}

/// The reflected and transmitted fractions at a hit (|cos θi| = `ci`).
fn split(scene: &Scene, e: &Event, ci: f64) -> (f64, f64) {
    let seg = &scene.segments()[e.seg];
    match &seg.material {
        Material::Boundary | Material::Black => (0.0, 0.0),
        _ => {
            let mut er = *e;
            er.kind = EventKind::Reflect;
            let mut et = *e;
            et.kind = EventKind::Pass;
            (coefficient(scene, &er, ci), coefficient(scene, &et, ci))
        }
    }
}

// The published 33-digit Gauss–Kronrod nodes and weights, kept as written.
#[allow(clippy::excessive_precision)]
const GK_X: [f64; 8] = [
    0.991455371120812639206854697526329,
    0.949107912342758524526189684047851,
    0.864864423359769072789712788640926,
    0.741531185599394439863864773280788,
    0.586087235467691130294144845693013,
    0.405845151377397166906606412076961,
    0.207784955007898467600689403773245,
    0.000000000000000000000000000000000,
];
#[allow(clippy::excessive_precision)]
const GK_WK: [f64; 8] = [
    0.022935322010529224963732008058970,
    0.063092092629978553290700663189204,
    0.104790010322250183839876322541518,
    0.140653259715525918745189590510238,
    0.169004726639267902826583426598550,
    0.190350578064785409913256402421014,
    0.204432940075298892414161999234649,
    0.209482141084727828012999174891714,
];
#[allow(clippy::excessive_precision)]
const GK_WG: [f64; 4] = [
    0.129484966168869693270611432679082,
    0.279705391489276667901467771423780,
    0.381830050505118944950369775488975,
    0.417959183673469387755102040816327,
];

fn gk15(f: &dyn Fn(f64) -> Values, a: f64, b: f64) -> (Values, f64) {
    let c = a / 2.0 + b / 2.0;
    let h = (b - a) / 2.0;
    let mut k = [0.0; 5];
    let mut g = [0.0; 5];
    for i in 0..8 {
        let both = [c - h * GK_X[i], c + h * GK_X[i]];
        let pts: &[f64] = if i == 7 { &[c] } else { &both };
        for &x in pts {
            let v = f(x);
            for j in 0..5 {
                k[j] += GK_WK[i] * v[j];
                if i % 2 == 1 {
                    g[j] += GK_WG[i / 2] * v[j];
                }
            }
        }
    }
    let mut err = 0.0;
    for j in 0..5 {
        k[j] *= h;
        g[j] *= h;
        err += (k[j] - g[j]).abs();
    }
    (k, err)
}

fn adaptive(f: &dyn Fn(f64) -> Values, a: f64, b: f64, tol: f64, depth: u32) -> (Values, f64) {
    let (v, err) = gk15(f, a, b);
    if err <= tol
        || depth == 0
        || (b - a).partial_cmp(&(4.0 * f64::EPSILON * a.abs().max(b.abs())))
            != Some(std::cmp::Ordering::Greater)
    {
        return (v, err);
    }
    let m = a / 2.0 + b / 2.0;
    let (l, el) = adaptive(f, a, m, tol / 2.0, depth - 1);
    let (r, er) = adaptive(f, m, b, tol / 2.0, depth - 1);
    let mut s = [0.0; 5];
    for j in 0..5 {
        s[j] = l[j] + r[j];
    }
    (s, el + er)
}

/// A root of `g` on `[x, y]`, where `g(x) ≤ 0` is `neg_at_x` and `g(y)` has the other sign,
/// by bisection to adjacent floats (the midpoint of the final bracket).
fn bisect(g: &dyn Fn(f64) -> Option<f64>, mut x: f64, mut y: f64, neg_at_x: bool) -> f64 {
    for _ in 0..1100 {
        let m = x / 2.0 + y / 2.0;
        if m <= x || m >= y {
            break;
        }
        match g(m) {
            Some(v) if (v <= 0.0) == neg_at_x => x = m,
            Some(_) => y = m,
            None => break,
        }
    }
    x / 2.0 + y / 2.0
}

/// Where `g` changes sign on `[a, b]`, given points `splits` between which `g` is monotone:
/// on each monotone piece a sign change is one root, found by bisection, and a piece whose
/// ends have one sign has none. Nothing is sampled, so two roots close together (a time
/// dipping under the horizon between two samples) are not stepped over.
fn monotone_crossings(g: &dyn Fn(f64) -> Option<f64>, a: f64, b: f64, splits: &[f64]) -> Vec<f64> {
    let mut xs = vec![a];
    xs.extend(splits.iter().copied().filter(|&s| a < s && s < b));
    xs.push(b);
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let vs: Vec<Option<f64>> = xs.iter().map(|&x| g(x)).collect();
    let mut out = Vec::new();
    for i in 0..xs.len() - 1 {
        let (Some(va), Some(vb)) = (vs[i], vs[i + 1]) else {
            continue;
        };
        if (va <= 0.0) == (vb <= 0.0) {
            continue;
        }
        out.push(bisect(g, xs[i], xs[i + 1], va <= 0.0));
    }
    out
}

/// The rays of `[a, b]` where `g` (monotone along the sub-beam) changes sign: at most one,
/// found by bisection from ends of opposite signs.
fn monotone_root(g: &dyn Fn(f64) -> Option<f64>, a: f64, b: f64) -> Option<f64> {
    let (ga, gb) = (g(a)?, g(b)?);
    if ga == 0.0 || gb == 0.0 || (ga < 0.0) == (gb < 0.0) {
        return None;
    }
    Some(bisect(g, a, b, ga <= 0.0))
}

/// The rays of sub-beam `[a, b]` between which the time its rays reach the segment met (or
/// the world's box) is monotone in u.
///
/// The time at which the wavefront reaches a point of a line is the arrival-time field `T`
/// there, and along the line `dT/ds = n·(d · ŝ)` (the eikonal equation: rays are normal to
/// wavefronts, Malus–Dupin, through every flat reflection and refraction), with `d` the
/// ray's unit direction and `ŝ` the line's. A sub-beam's rays meet the line at points that
/// move one way as u grows, and their directions turn one way over less than a half turn,
/// so `d · ŝ` changes sign at most once: the time is unimodal, with its extremum at the ray
/// perpendicular to the line (found by bisection, [`monotone_root`]). Rays that meet no
/// segment leave through the world's box, whose exit edge changes where a ray passes one of
/// its corners (each corner is passed once: the rays sweep the plane one way); between such
/// rays and the rays parallel to the box's axes, the exit time is monotone too.
fn monotone_splits(ig: &Integrand, a: f64, b: f64) -> Vec<f64> {
    let ray = |u: f64| trace(ig.scene, &ig.beam.launch, ig.events, &u);
    let along = |sx: f64, sy: f64| {
        move |u: f64| {
            ray(u).and_then(|r| {
                let v = r.dx * sx + r.dy * sy;
                v.is_finite().then_some(v)
            })
        }
    };
    let mut lines: Vec<(f64, f64)> = Vec::new();
    let mut out = Vec::new();
    match ig.hit {
        Some((seg, _)) => lines.push(ig.scene.segments()[seg].dir.to_f64()),
        None => {
            lines.push((1.0, 0.0));
            lines.push((0.0, 1.0));
            let w = ig.world;
            for (cx, cy) in [
                (w.min.0, w.min.1),
                (w.max.0, w.min.1),
                (w.max.0, w.max.1),
                (w.min.0, w.max.1),
            ] {
                let side = |u: f64| {
                    ray(u).and_then(|r| {
                        let v = r.dx * (cy - r.oy) - r.dy * (cx - r.ox);
                        v.is_finite().then_some(v)
                    })
                };
                out.extend(monotone_root(&side, a, b));
            }
        }
    }
    for (sx, sy) in lines {
        out.extend(monotone_root(&along(sx, sy), a, b));
    }
    out
}

/// The signed sine of the angle of incidence of ray `u` of `beam` on segment `seg`:
/// `(d × n)/(|d||n|)` for the ray's unit direction `d` and the segment's front normal `n`.
///
/// Over a sub-beam it is monotone in `u`: the rays' directions turn one way (a point fan's
/// rotate; a flat mirror or a flat Snell interface maps incidence angles monotonically to
/// outgoing angles, and a beam's rays never cross in front of its window), and every ray
/// meets the segment from the same side.
fn incidence_sine(scene: &Scene, beam: &Beam, events: &[Event], seg: usize, u: f64) -> Option<f64> {
    let r = trace(scene, &beam.launch, events, &u)?;
    let (nx, ny) = scene.segments()[seg].normal.to_f64();
    let s = (r.dx * ny - r.dy * nx) / (r.dx.hypot(r.dy) * nx.hypot(ny));
    s.is_finite().then_some(s)
}

/// The rays of sub-beam `[a, b]` of `beam` that meet segment `seg` exactly at the critical
/// angle `sin θc = s_c` (at most two: `sin θ = ±s_c`; [`incidence_sine`] is monotone, so each
/// root is unique and is found by bisection from a bracket of opposite signs, never by
/// sampling, which can step over a narrow window between the two). Each root is returned as
/// its final bracket `(x, y)`, in increasing order.
pub(crate) fn critical_rays(
    scene: &Scene,
    beam: &Beam,
    events: &[Event],
    seg: usize,
    (a, b): (f64, f64),
    s_c: f64,
) -> Vec<(f64, f64)> {
    let sine = |u: f64| incidence_sine(scene, beam, events, seg, u);
    let (Some(sa), Some(sb)) = (sine(a), sine(b)) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    for target in [-s_c, s_c] {
        let (ga, gb) = (sa - target, sb - target);
        if ga == 0.0 || gb == 0.0 || (ga < 0.0) == (gb < 0.0) {
            continue;
        }
        let (mut x, mut y) = (a, b);
        for _ in 0..200 {
            let m = x / 2.0 + y / 2.0;
            if m <= x || m >= y {
                break;
            }
            match sine(m) {
                Some(v) if (v - target < 0.0) == (ga < 0.0) => x = m,
                Some(_) => y = m,
                None => break,
            }
        }
        out.push((x, y));
    }
    out.sort_by(|p, q| p.0.total_cmp(&q.0));
    out
}

/// The energies of sub-beam `sub` of `beam`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn leg_energy(
    scene: &Scene,
    beam: &Beam,
    events: &[Event],
    sub: &Sub,
    world: WorldBox,
    horizon: Option<f64>,
    scale: f64,
) -> LegEnergy {
    let a = sub.lo.mid();
    let b = sub.hi.mid();
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) {
        return LegEnergy::default();
    }
    let ig = Integrand {
        scene,
        beam,
        events,
        hit: sub.hit,
        world,
    };
    let medium = &scene.media()[beam.medium].properties;
    let clear = exact_to_f64(&medium.absorption) == 0.0;
    // Do the coefficients at the hit vary along the sub-beam?
    let (constant_hit, n_ratio) = match sub.hit {
        Some((seg, front)) => {
            let s = &scene.segments()[seg];
            if let Material::Dielectric = s.material {
                let other = if front { s.back_medium } else { s.front_medium };
                let n1 = &medium.index;
                let n2 = &scene.media()[other].properties.index;
                // An exact parallel fan meets the segment at one angle.
                let parallel = beam.fan.as_ref().is_some_and(|f| f.parallel);
                (n1 == n2 || parallel, exact_to_f64(n2) / exact_to_f64(n1))
            } else {
                (true, 1.0)
            }
        }
        None => (true, 1.0),
    };
    // The rays that left the window by the horizon, as the parent's quadrature decided them
    // (inherited, never re-decided: where the horizon touches the times' extremum, the sign
    // of t − h is rounding noise over a window ~√ε wide, and two independent decisions of it
    // would not agree), clipped to this sub-beam.
    let started: Option<Vec<(f64, f64)>> = beam.started.as_ref().and_then(|v| {
        let clipped = clip_intervals(v, a, b);
        (clipped != [(a, b)]).then_some(clipped)
    });
    // Times at the ends, to see whether the horizon cuts the sub-beam.
    let horizon_inside = match horizon {
        None => false,
        Some(h) => {
            started.is_some()
                || [a, b]
                    .iter()
                    .any(|&u| ig.info(u).is_none_or(|i| i.t_hit > h))
        }
    };
    if !beam.varying && clear && constant_hit && !horizon_inside {
        let e = beam.factor * beam.launch.energy_between(a, b);
        let i = ig.info(a / 2.0 + b / 2.0);
        let (r, t) = i.map_or((0.0, 0.0), |i| (i.r, i.t));
        return LegEnergy {
            start: e,
            reached: e,
            arrived: e,
            reflected: e * r,
            transmitted: e * t,
            error: 0.0,
            reached_by: None,
        };
    }
    // Breakpoints: where the chain's earlier coefficients have kinks (critical angles met
    // before: the Fresnel reflectance is not smooth there, and a quadrature rule whose nodes
    // all fall on one side reports no error for a window it never saw), the critical angle at
    // this hit, the horizon crossings.
    let mut cuts = vec![a, b];
    cuts.extend(beam.kinks.iter().copied().filter(|&k| a < k && k < b));
    if n_ratio < 1.0 {
        if let Some((seg, _)) = sub.hit {
            let roots = critical_rays(scene, beam, events, seg, (a, b), n_ratio);
            cuts.extend(roots.iter().map(|&(x, y)| x / 2.0 + y / 2.0));
        }
    }
    if let Some(h) = horizon {
        if horizon_inside {
            let splits = monotone_splits(&ig, a, b);
            cuts.extend(splits.iter().copied());
            if let Some(v) = &started {
                cuts.extend(v.iter().flat_map(|&(x, y)| [x, y]));
            }
            let hit = |u: f64| ig.info(u).map(|i| i.t_hit - h);
            cuts.extend(monotone_crossings(&hit, a, b, &splits));
        }
    }
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut total = [0.0; 5];
    let mut error = 0.0;
    let mut reached_by: Vec<(f64, f64)> = Vec::new();
    for w in cuts.windows(2) {
        let (x, y) = (w[0], w[1]);
        if x.partial_cmp(&y) != Some(std::cmp::Ordering::Less) {
            continue;
        }
        let mid = x / 2.0 + y / 2.0;
        // Rays that did not leave the window by the horizon reach nothing by it.
        let m0 = match &started {
            Some(v) => v.iter().any(|&(p, q)| p <= mid && mid <= q) as u8 as f64,
            None => 1.0,
        };
        let m1 = match horizon {
            Some(h) if horizon_inside && m0 > 0.0 => match ig.info(mid) {
                Some(i) => (i.t_hit <= h) as u8 as f64,
                None => 1.0,
            },
            _ => m0,
        };
        if m1 > 0.0 {
            match reached_by.last_mut() {
                Some(last) if last.1 == x => last.1 = y,
                _ => reached_by.push((x, y)),
            }
        }
        if m0 == 0.0 && m1 == 0.0 {
            continue;
        }
        let f = |u: f64| ig.values(u, m0, m1);
        let (v, e) = adaptive(&f, x, y, 1e-13 * scale, 24);
        for j in 0..5 {
            total[j] += v[j];
        }
        error += e;
    }
    let [start, reached, arrived, reflected, transmitted] = total;
    LegEnergy {
        start,
        reached,
        arrived,
        reflected,
        transmitted,
        error,
        reached_by: horizon_inside.then_some(reached_by),
    }
}

/// The parts of the disjoint increasing intervals `v` inside `[a, b]`.
pub(crate) fn clip_intervals(v: &[(f64, f64)], a: f64, b: f64) -> Vec<(f64, f64)> {
    v.iter()
        .map(|&(x, y)| (x.max(a), y.min(b)))
        .filter(|&(x, y)| x < y)
        .collect()
}
