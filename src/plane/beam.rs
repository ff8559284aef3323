//! Beams and how they split: the 2D beam tree (the seed's wavefront tree in the plane).
//!
//! A beam is an interval of rays of one launch that have met the same segments in the same
//! order (its chain). Tracing a beam finds what its rays meet next: the endpoints of every
//! segment that lies inside the beam cut it into sub-beams, and each sub-beam's rays all hit
//! one segment first (found along one ray strictly inside it), or leave the world.
//!
//! Exact fans (no bending refraction so far) do this in exact rationals. Other beams ("traced")
//! locate endpoints by certified bisection on the emission parameter: the ray family of a
//! beam never crosses itself in front of its window (the ray-tube width only grows), so the
//! side of a point relative to ray u changes exactly once, and a bracket whose two ends have
//! certified opposite sides contains the one ray through the point.

use super::chain::{trace_ray, ChainNode, Event, Launch, Traced};
use super::fan::{first_hit, first_hit_iv, ExactFan, IvRay};
use super::geometry::{dot_sign, Point};
use super::scene::Scene;
use crate::numerics::interval::F64Interval;
use crate::scalar::Exact;
use std::cmp::Ordering;
use std::sync::Arc;

/// A parameter of a launch's rays: exact, or a certified enclosure.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Param {
    /// An exact rational, with its outward `f64` bounds.
    Exact(Exact, f64, f64),
    /// An enclosure [lo, hi] of an algebraic parameter.
    Approx(f64, f64),
}

impl Param {
    /// Outward `f64` bounds.
    pub fn bounds(&self) -> (f64, f64) {
        match self {
            Param::Exact(_, a, b) | Param::Approx(a, b) => (*a, *b),
        }
    }

    /// The midpoint as `f64`.
    pub fn mid(&self) -> f64 {
        let (a, b) = self.bounds();
        a / 2.0 + b / 2.0
    }

    /// An exact parameter.
    pub fn exact_of(u: Exact) -> Self {
        let i = F64Interval::from_exact(&u);
        Param::Exact(u, i.lo(), i.hi())
    }

    /// The exact value, when known.
    pub fn exact(&self) -> Option<&Exact> {
        match self {
            Param::Exact(u, ..) => Some(u),
            Param::Approx(..) => None,
        }
    }
}

/// A beam of the tree.
#[derive(Debug, Clone)]
pub(crate) struct Beam {
    pub id: u64,
    pub parent: Option<u64>,
    pub launch: Arc<Launch>,
    pub chain: Option<Arc<ChainNode>>,
    /// The rays u ∈ [lo, hi].
    pub lo: Param,
    pub hi: Param,
    /// The rays in exact rationals, when the chain has no bending refraction.
    pub fan: Option<ExactFan>,
    /// The segment the rays start from and the side they go to (`None` at the emitter).
    pub window: Option<(usize, Ordering)>,
    /// The medium the rays travel in.
    pub medium: usize,
    /// Scattering events so far.
    pub bounces: u32,
    /// The energy of the rays (that left their window by the horizon).
    pub energy: f64,
    /// The product of the chain's coefficients when it does not vary along the beam.
    pub factor: f64,
    /// The same product as an exact rational, when every coefficient is rational.
    pub factor_exact: Option<Exact>,
    /// Whether the coefficients (or absorption) vary along the beam.
    pub varying: bool,
    /// A lower bound of the time at which its rays leave the window.
    pub min_time: f64,
    /// Ray parameters inside (lo, hi) where the chain's coefficients are not smooth (rays that
    /// met an earlier dielectric at exactly the critical angle), increasing: quadrature over
    /// the beam's rays is split there.
    pub kinks: Arc<Vec<f64>>,
    /// With a horizon: the rays (disjoint increasing u-intervals) that left the window by it,
    /// as the parent's quadrature decided (its [`LegEnergy::reached_by`](super::energy::LegEnergy)).
    /// `None`: every ray of the beam did.
    pub started: Option<Arc<Vec<(f64, f64)>>>,
}

impl Beam {
    /// The chain's events, first to last.
    pub fn events(&self) -> Vec<Event> {
        super::chain::events(&self.chain)
    }
}

/// A piece of a beam whose rays all meet `hit` first.
#[derive(Debug, Clone)]
pub(crate) struct Sub {
    pub lo: Param,
    pub hi: Param,
    /// The segment met and whether from its front; `None` when the rays leave the world.
    pub hit: Option<(usize, bool)>,
}

/// Decisions a traced split could not certify (reported, never hidden).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Undecided {
    pub count: u64,
}

/// Segments that may lie in the beam: not entirely behind the window, and (for exact fans)
/// not entirely outside one edge of the wedge.
pub(crate) fn candidates(scene: &Scene, beam: &Beam) -> Vec<usize> {
    let segs = scene.segments();
    let mut out = Vec::with_capacity(segs.len());
    let window = beam.window;
    let edges = beam.fan.as_ref().and_then(|f| {
        let (a, _) = beam.lo.bounds();
        let (_, b) = beam.hi.bounds();
        let r0 = f.ray_iv(F64Interval::new(a, a).ok()?)?;
        let r1 = f.ray_iv(F64Interval::new(b, b).ok()?)?;
        Some((r0, r1))
    });
    for (k, s) in segs.iter().enumerate() {
        if Some(k) == beam.window.map(|w| w.0) {
            continue;
        }
        if let Some((w, side)) = window {
            let fa = scene.endpoint_side(w, k, 0) == side;
            let fb = scene.endpoint_side(w, k, 1) == side;
            if !fa && !fb {
                continue;
            }
        }
        if let Some((r0, r1)) = &edges {
            if outside_edges(r0, r1, &s.a, &s.b) {
                continue;
            }
        }
        out.push(k);
    }
    out
}

/// Whether both points are certainly beyond one edge ray of a beam (conservative: `false`
/// when undecided). The edge rays bound the beam's rays on their outer sides.
fn outside_edges(r0: &IvRay, r1: &IvRay, a: &Point, b: &Point) -> bool {
    let side = |r: &IvRay, p: &Point| {
        let (px, py) = p.intervals();
        (r.dx * (py - r.oy) - r.dy * (px - r.ox)).sign()
    };
    // The inner side of r0 is where r1's origin or direction points.
    let inner0 = match (r0.dx * r1.dy - r0.dy * r1.dx).sign() {
        Some(Ordering::Greater) => Ordering::Greater,
        Some(Ordering::Less) => Ordering::Less,
        _ => {
            let (px, py) = (r1.ox, r1.oy);
            match (r0.dx * (py - r0.oy) - r0.dy * (px - r0.ox)).sign() {
                Some(Ordering::Greater) => Ordering::Greater,
                Some(Ordering::Less) => Ordering::Less,
                _ => return false,
            }
        }
    };
    let out0 = |p: &Point| side(r0, p) == Some(inner0.reverse());
    let out1 = |p: &Point| side(r1, p) == Some(inner0);
    out0(a) && out0(b) || out1(a) && out1(b)
}

/// Whether the light of ray direction `d` arrives at segment `seg` from its front.
fn from_front(scene: &Scene, seg: usize, d: &Point) -> bool {
    dot_sign(d, &scene.segments()[seg].normal) == Ordering::Less
}

/// Splits an exact fan into sub-beams.
pub(crate) fn split_exact(scene: &Scene, beam: &Beam, fan: &ExactFan, cands: &[usize]) -> Vec<Sub> {
    let (lo, hi) = match (beam.lo.exact(), beam.hi.exact()) {
        (Some(a), Some(b)) => (a.clone(), b.clone()),
        _ => return Vec::new(),
    };
    let (lo_lo, _) = beam.lo.bounds();
    let (_, hi_hi) = beam.hi.bounds();
    let mut cuts: Vec<Exact> = Vec::new();
    for &k in cands {
        let s = &scene.segments()[k];
        for p in [&s.a, &s.b] {
            // Interval filter: certainly outside the range?
            if let Some(u) = fan.locate_iv(p) {
                if u.hi() < lo_lo || u.lo() > hi_hi {
                    continue;
                }
            }
            if let Some(u) = fan.locate(p) {
                if u > lo && u < hi {
                    cuts.push(u);
                }
            }
        }
    }
    cuts.sort();
    cuts.dedup();
    let mut bounds = Vec::with_capacity(cuts.len() + 2);
    bounds.push(lo);
    bounds.extend(cuts);
    bounds.push(hi);
    let two = Exact::from_integer(2.into());
    let exclude = beam.window.map(|w| w.0);
    let mut subs: Vec<Sub> = Vec::new();
    for w in bounds.windows(2) {
        if w[0] == w[1] {
            continue;
        }
        // A sample ray strictly inside the gap: an f64 midpoint when one exists, decided in
        // intervals when they can; exactly otherwise.
        let (a_lo, a_hi) = (exact_to_f64_bounds(&w[0]), exact_to_f64_bounds(&w[1]));
        let mf = a_lo.1 / 2.0 + a_hi.0 / 2.0;
        let fast = if a_lo.1 < mf && mf < a_hi.0 {
            F64Interval::point(mf)
                .ok()
                .and_then(|u| fan.ray_iv(u))
                .and_then(|r| first_hit_iv(&r, scene, cands, exclude).ok())
        } else {
            None
        };
        let hit = match fast {
            Some(h) => h,
            None => {
                let m = (&w[0] + &w[1]) / &two;
                let ray = fan.ray(&m);
                first_hit(&ray, scene, cands, exclude)
                    .map(|h| (h.seg, from_front(scene, h.seg, &ray.d)))
            }
        };
        match subs.last_mut() {
            Some(last) if last.hit == hit => last.hi = Param::exact_of(w[1].clone()),
            _ => subs.push(Sub {
                lo: Param::exact_of(w[0].clone()),
                hi: Param::exact_of(w[1].clone()),
                hit,
            }),
        }
    }
    subs
}

fn exact_to_f64_bounds(u: &Exact) -> (f64, f64) {
    let i = F64Interval::from_exact(u);
    (i.lo(), i.hi())
}

/// The side of `p` relative to ray `u` of a traced beam (`None`: undecided).
pub(crate) fn traced_side(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    u: f64,
    p: &Point,
) -> Option<Ordering> {
    let r = trace_ray(scene, launch, events, &F64Interval::point(u).ok()?)?;
    r.side(p)
}

/// Locates the ray of a traced beam through `p` strictly inside `(a, b)`: a certified
/// bracket and the side at its low end, or `None` when `p` is not strictly inside.
pub(crate) fn locate_traced(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    a: f64,
    b: f64,
    p: &Point,
) -> Option<(f64, f64, Ordering)> {
    // An end where the side is undecided (a grazing ray at the critical angle) is nudged
    // inwards until it is decided.
    let decided = |u0: f64, toward: f64| -> Option<(f64, Ordering)> {
        if let Some(s) = traced_side(scene, launch, events, u0, p) {
            return Some((u0, s));
        }
        for k in [1e-14, 1e-12, 1e-10, 1e-8] {
            let u = u0 + (toward - u0) * k;
            if let Some(s) = traced_side(scene, launch, events, u, p) {
                return Some((u, s));
            }
        }
        None
    };
    let (a, sa) = decided(a, b)?;
    let (b, sb) = decided(b, a)?;
    if sa == Ordering::Equal || sb == Ordering::Equal || sa == sb {
        return None;
    }
    let side = |u: f64| traced_side(scene, launch, events, u, p);
    bisect_sides(&side, (a, b), sa)
}

/// The certified bisection of [`locate_traced`] from `[a, b]`, whose low end is on side `sa`
/// of the point, with `side(u)` the side of ray u (`None`: undecided).
fn bisect_sides(
    side: &dyn Fn(f64) -> Option<Ordering>,
    (a, b): (f64, f64),
    sa: Ordering,
) -> Option<(f64, f64, Ordering)> {
    let (mut x, mut y) = (a, b);
    for _ in 0..80 {
        let m = x / 2.0 + y / 2.0;
        if m <= x || m >= y {
            break;
        }
        match side(m) {
            Some(s) if s == sa => x = m,
            Some(Ordering::Equal) => return Some((m, m, sa)),
            Some(_) => y = m,
            None => {
                // The ray through m passes within rounding of p (for instance a symmetric
                // scene whose middle ray aims at a vertex): enclose the cut by the nearest
                // decided rays on either side of m, widening until they are found.
                let mut d = (y - x) * 1e-12;
                while d < y - x {
                    let (l, r) = ((m - d).max(x), (m + d).min(y));
                    let (sl, sr) = (side(l), side(r));
                    if sl == Some(sa) && sr.is_some_and(|s| s != sa && s != Ordering::Equal) {
                        return Some((l, r, sa));
                    }
                    d *= 16.0;
                }
                break;
            }
        }
    }
    Some((x, y, sa))
}

/// [`locate_traced`] for the cuts of a traced beam, with the rays at the beam's ends traced
/// once (`ends`) and the ray through `p` found by the Illinois variant of regula falsi on
/// `dir × (p − origin)` in plain `f64` instead of bisection, then a bracket around it
/// certified in `f64` intervals ([`illinois_f64`]). The
/// bisection of [`locate_traced`] is then replayed from `[a, b]`: its decisions at rays
/// outside the certified bracket follow from the side changing once along the beam, and only
/// rays inside it are traced, so the result is [`locate_traced`]'s bracket, bit for bit
/// whenever that bisection's decisions outside the bracket were certified (rays farther from
/// `p` than certified ones; the sub-beams and every term downstream are then unchanged), at a
/// fraction of the traces. Ends
/// whose side is undecided defer to [`locate_traced`].
fn locate_cut(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    (a, b): (f64, f64),
    ends: &(Option<Traced<F64Interval>>, Option<Traced<F64Interval>>),
    p: &Point,
) -> Option<(f64, f64, Ordering)> {
    let sa = ends.0.as_ref().and_then(|r| r.side(p));
    let sb = ends.1.as_ref().and_then(|r| r.side(p));
    let (sa, sb) = match (sa, sb) {
        (Some(x), Some(y)) if x != Ordering::Equal && y != Ordering::Equal => (x, y),
        _ => return locate_traced(scene, launch, events, a, b, p),
    };
    if sa == sb {
        return None;
    }
    let mid = |r: &Option<Traced<F64Interval>>| r.as_ref().map(|r| r.side_value(p).midpoint());
    let (Some(fx), Some(fy)) = (mid(&ends.0), mid(&ends.1)) else {
        return locate_traced(scene, launch, events, a, b, p);
    };
    let plain = |u: f64| -> Option<f64> {
        let v = trace_ray(scene, launch, events, &u)?.side_value(p);
        v.is_finite().then_some(v)
    };
    let (xc, yc) = illinois_f64(&plain, (a, b), (fx, fy), sa, &|u| {
        let r = trace_ray(scene, launch, events, &F64Interval::point(u).ok()?)?;
        Some(r.side_value(p))
    })?;
    if xc == yc {
        // The ray through xc meets p exactly: bisect as [`locate_traced`] does.
        return locate_traced(scene, launch, events, a, b, p);
    }
    // Rays inside the bracket are traced once each: the bisection's widening around an
    // undecided ray starts far below an ulp, so it asks for the same rays again and again
    // (memoised; the answers are the same, so is the bracket).
    let memo: std::cell::RefCell<Vec<(f64, Option<Ordering>)>> = Default::default();
    let side = |u: f64| {
        if u <= xc {
            Some(sa)
        } else if u >= yc {
            Some(sb)
        } else {
            if let Some(&(_, s)) = memo.borrow().iter().find(|(v, _)| *v == u) {
                return s;
            }
            let s = traced_side(scene, launch, events, u, p);
            memo.borrow_mut().push((u, s));
            s
        }
    };
    bisect_sides(&side, (a, b), sa)
}

/// A certified bracket `(x, y)` of the one sign change of the side of the point along the
/// beam on `[a, b]` (whose ends' sides are certified `sa` and its opposite), or `(z, z)` when
/// the ray through z meets the point exactly.
///
/// The root is found by the Illinois variant of regula falsi on `plain`, the side value
/// traced in plain `f64` (a third of the cost of an interval trace), to adjacent floats or
/// to the end of the iteration. Only then is a bracket certified around that estimate z, by
/// interval traces (`certified`, the enclosure of the side value): the enclosure's width at
/// z over the secant slope is how far from z the sign is rounding noise, so the bracket
/// starts at twice that (at least 4 ulps) and widens fourfold until both of its ends have
/// certified opposite sides (the beam's ends do). The plain iterates are never trusted:
/// the bracket is certified as before (when the iteration ran on interval traces, 15 per
/// cut on the benchmark), in two to four interval traces.
fn illinois_f64(
    plain: &dyn Fn(f64) -> Option<f64>,
    (a, b): (f64, f64),
    (mut fx, mut fy): (f64, f64),
    sa: Ordering,
    certified: &dyn Fn(f64) -> Option<F64Interval>,
) -> Option<(f64, f64)> {
    let (mut x, mut y) = (a, b);
    // The last values actually computed at the bracket's ends (for the slope).
    let (mut vx, mut vy) = (fx, fy);
    let neg_x = sa == Ordering::Less;
    let mut last = 0i8;
    let mut z = x / 2.0 + y / 2.0;
    for _ in 0..200 {
        let m = x / 2.0 + y / 2.0;
        if m <= x || m >= y {
            break;
        }
        z = x - fx * (y - x) / (fy - fx);
        if !(z > x && z < y) {
            z = m;
        }
        let Some(v) = plain(z) else { break };
        if v == 0.0 {
            break;
        }
        if (v < 0.0) == neg_x {
            (x, fx, vx) = (z, v, v);
            if last == 1 {
                fy /= 2.0;
            }
            last = 1;
        } else {
            (y, fy, vy) = (z, v, v);
            if last == -1 {
                fx /= 2.0;
            }
            last = -1;
        }
    }
    let slope = ((vy - vx) / (y - x)).abs();
    let sb = sa.reverse();
    let side = |u: f64| certified(u).and_then(|v| v.sign());
    let at_z = certified(z);
    if at_z.is_some_and(|v| v.lo() == 0.0 && v.hi() == 0.0) {
        return Some((z, z));
    }
    let width = at_z.map_or(0.0, |v| v.hi() - v.lo());
    let ulps = 4.0 * f64::EPSILON * z.abs().max(f64::MIN_POSITIVE);
    let mut d = if slope > 0.0 && slope.is_finite() {
        (2.0 * width / slope).max(ulps)
    } else {
        ulps
    };
    if !d.is_finite() {
        d = b - a;
    }
    loop {
        let (l, r) = ((z - d).max(a), (z + d).min(b));
        let sl = if l <= a { Some(sa) } else { side(l) };
        let sr = if r >= b { Some(sb) } else { side(r) };
        if sl == Some(sa) && sr == Some(sb) {
            return Some((l, r));
        }
        if l <= a && r >= b {
            return Some((a, b));
        }
        d *= 4.0;
    }
}

/// The first hit of traced ray `u` among `cands` (t > 0, hit inside the segment), with a
/// count of undecided comparisons.
pub(crate) fn first_hit_traced(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    u: f64,
    cands: &[usize],
    exclude: Option<usize>,
    und: &mut Undecided,
) -> Option<(usize, bool)> {
    let r = trace_ray(scene, launch, events, &F64Interval::point(u).ok()?)?;
    let mut best: Option<(F64Interval, usize)> = None;
    for &k in cands {
        if Some(k) == exclude {
            continue;
        }
        let Some((t, v)) = r.hit(scene, k) else {
            continue;
        };
        let certain = t.lo() > 0.0 && v.lo() > 0.0 && v.hi() < 1.0;
        let miss = t.hi() <= 0.0 || v.hi() < 0.0 || v.lo() > 1.0;
        if miss {
            continue;
        }
        if !certain {
            und.count += 1;
            let (tm, vm) = (t.midpoint(), v.midpoint());
            if !(tm > 0.0 && (0.0..=1.0).contains(&vm)) {
                continue;
            }
        }
        best = match best {
            None => Some((t, k)),
            Some((bt, bk)) => {
                if t.hi() < bt.lo() {
                    Some((t, k))
                } else if t.lo() > bt.hi() {
                    Some((bt, bk))
                } else {
                    und.count += 1;
                    if t.midpoint() < bt.midpoint() {
                        Some((t, k))
                    } else {
                        Some((bt, bk))
                    }
                }
            }
        };
    }
    let (_, k) = best?;
    let n = &scene.segments()[k].normal;
    let (nx, ny) = n.intervals();
    let dn = r.dx * nx + r.dy * ny;
    let front = match dn.sign() {
        Some(Ordering::Less) => true,
        Some(_) => false,
        None => {
            und.count += 1;
            dn.midpoint() < 0.0
        }
    };
    Some((k, front))
}

/// Splits a traced beam into sub-beams.
pub(crate) fn split_traced(
    scene: &Scene,
    beam: &Beam,
    events: &[Event],
    cands: &[usize],
    und: &mut Undecided,
) -> Vec<Sub> {
    let (_, a) = beam.lo.bounds();
    let (b, _) = beam.hi.bounds();
    if a.partial_cmp(&b) != Some(Ordering::Less) {
        return Vec::new();
    }
    let launch = &*beam.launch;
    let window = beam.window;
    let ray = |u: f64| trace_ray(scene, launch, events, &F64Interval::point(u).ok()?);
    let ends = (ray(a), ray(b));
    let mut cuts: Vec<(f64, f64)> = Vec::new();
    for &k in cands {
        let s = &scene.segments()[k];
        for (end, p) in [&s.a, &s.b].into_iter().enumerate() {
            if let Some((w, side)) = window {
                if scene.endpoint_side(w, k, end) != side {
                    continue;
                }
            }
            if let Some((x, y, _)) = locate_cut(scene, launch, events, (a, b), &ends, p) {
                cuts.push((x, y));
            }
        }
    }
    cuts.sort_by(|p, q| p.0.total_cmp(&q.0));
    // Merge overlapping enclosures (one cut, counted as undecided when distinct points).
    let mut merged: Vec<(f64, f64)> = Vec::new();
    for c in cuts {
        match merged.last_mut() {
            Some(last) if c.0 <= last.1 => {
                if c != *last {
                    und.count += 1;
                }
                last.1 = last.1.max(c.1);
            }
            _ => merged.push(c),
        }
    }
    let mut bounds: Vec<Param> = vec![beam.lo.clone()];
    bounds.extend(merged.iter().map(|&(x, y)| Param::Approx(x, y)));
    bounds.push(beam.hi.clone());
    let exclude = window.map(|w| w.0);
    let mut subs: Vec<Sub> = Vec::new();
    for w in bounds.windows(2) {
        let (_, x) = w[0].bounds();
        let (y, _) = w[1].bounds();
        if x.partial_cmp(&y) != Some(Ordering::Less) {
            continue;
        }
        let m = x / 2.0 + y / 2.0;
        let hit = first_hit_traced(scene, launch, events, m, cands, exclude, und);
        match subs.last_mut() {
            Some(last) if last.hit == hit => last.hi = w[1].clone(),
            _ => subs.push(Sub {
                lo: w[0].clone(),
                hi: w[1].clone(),
                hit,
            }),
        }
    }
    subs
}
