//! Chains: how a family of rays left an emitter (its [`Launch`]) and the segments it met in
//! order ([`Event`]s), and the evaluator that follows one ray of the family through the chain
//! in certified interval arithmetic.
//!
//! Rays of a launch are labelled by a parameter u ∈ [0, 1]: for a point emitter the ray in
//! direction `d0 + u·(d1 − d0)` (a wedge narrower than a half turn), for a collimated beam the
//! ray from `o0 + u·(o1 − o0)` along the beam direction. Every flat reflection, pass and
//! refraction maps rays to rays, so a beam is an interval of u.
//!
//! The evaluator also keeps the ray-tube bookkeeping of REFERENCE §8 per unit u: the
//! transverse width `w` and its growth rate `σ = dw/dℓ`; free flight adds `ℓ·σ`, a mirror
//! leaves both, a refraction maps `w → w·cos θt/cos θi` and `σ → σ·n₁cos θi/(n₂cos θt)`.
//! The energy density arriving at a point is then `flux_per_u · Π / w`.

use super::arith::Num;
use super::geometry::Point;
use super::scene::Scene;
use crate::numerics::interval::F64Interval;
use crate::scalar::Exact;
use std::cmp::Ordering;
use std::sync::Arc;

/// How a launch's rays are parametrised.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum LaunchKind {
    /// Rays from `apex` in the directions `d0 + u·(d1 − d0)` (counter-clockwise, < π), with
    /// `d0 × d1` and its enclosure (built once by [`LaunchKind::point`]: every traced ray
    /// needs it, and an exact rational product per ray dominated the tracing time).
    Point {
        apex: Point,
        d0: Point,
        d1: Point,
        cross: Exact,
        cross_iv: F64Interval,
    },
    /// Rays from `o0 + u·(o1 − o0)` in direction `dir`.
    Parallel { o0: Point, o1: Point, dir: Point },
}

impl LaunchKind {
    /// The rays from `apex` in the directions `d0 + u·(d1 − d0)`.
    pub fn point(apex: Point, d0: Point, d1: Point) -> Self {
        let cross = Point::cross(&d0, &d1);
        let cross_iv = F64Interval::from_exact(&cross);
        LaunchKind::Point {
            apex,
            d0,
            d1,
            cross,
            cross_iv,
        }
    }
}

/// One wedge (or the whole source segment) of an emitter.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Launch {
    /// The emitter's index in the scene.
    pub emitter: usize,
    /// The rays.
    pub kind: LaunchKind,
    /// The medium it starts in.
    pub medium: usize,
    /// Point emitters: the intensity I per radian. Collimated: the energy Φ (per unit u).
    pub density: f64,
    /// The same, when exact (collimated beams: Φ).
    pub density_exact: Option<Exact>,
}

impl Launch {
    /// The energy per unit u at parameter u (I·dφ/du, or Φ).
    pub fn flux_per_u(&self, u: f64) -> f64 {
        match &self.kind {
            LaunchKind::Point { d0, d1, .. } => {
                let (ax, ay) = d0.to_f64();
                let (bx, by) = d1.to_f64();
                let (dx, dy) = (ax + u * (bx - ax), ay + u * (by - ay));
                self.density * (ax * by - ay * bx) / (dx * dx + dy * dy)
            }
            LaunchKind::Parallel { .. } => self.density,
        }
    }

    /// The energy of the rays with u in `[a, b]` when nothing on their way varies with u:
    /// I·Δφ or Φ·Δu.
    pub fn energy_between(&self, a: f64, b: f64) -> f64 {
        match &self.kind {
            LaunchKind::Point { d0, d1, .. } => {
                let (ax, ay) = d0.to_f64();
                let (bx, by) = d1.to_f64();
                let dir = |u: f64| (ax + u * (bx - ax), ay + u * (by - ay));
                let (p, q) = (dir(a), dir(b));
                let angle = (p.0 * q.1 - p.1 * q.0).atan2(p.0 * q.0 + p.1 * q.1);
                self.density * angle
            }
            LaunchKind::Parallel { .. } => self.density * (b - a),
        }
    }
}

/// What a chain did at a segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) enum EventKind {
    /// Specular reflection (mirror, thin sheet, dielectric, total internal reflection).
    Reflect,
    /// Straight through (thin sheet, virtual, a dielectric between equal indices).
    Pass,
    /// Snell refraction into the medium on the other side.
    Refract,
}

/// One segment met by a chain.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub(crate) struct Event {
    /// The segment.
    pub seg: usize,
    /// What happened.
    pub kind: EventKind,
    /// Whether the light arrived from the segment's front.
    pub from_front: bool,
    /// The medium before.
    pub medium_before: usize,
    /// The medium after.
    pub medium_after: usize,
}

/// A chain as a persistent list (children share their parent's prefix).
#[derive(Debug)]
pub(crate) struct ChainNode {
    pub event: Event,
    pub prev: Option<Arc<ChainNode>>,
    pub len: usize,
}

/// Appends an event to a chain.
pub(crate) fn push(chain: &Option<Arc<ChainNode>>, event: Event) -> Option<Arc<ChainNode>> {
    Some(Arc::new(ChainNode {
        event,
        prev: chain.clone(),
        len: chain.as_ref().map_or(0, |c| c.len) + 1,
    }))
}

/// The events of a chain, first to last.
pub(crate) fn events(chain: &Option<Arc<ChainNode>>) -> Vec<Event> {
    let mut out = Vec::with_capacity(chain.as_ref().map_or(0, |c| c.len));
    let mut cur = chain.as_ref();
    while let Some(node) = cur {
        out.push(node.event);
        cur = node.prev.as_ref();
    }
    out.reverse();
    out
}

/// One ray followed through a chain.
#[derive(Debug, Clone)]
pub(crate) struct Traced<N> {
    /// Where the ray leaves the last segment (or the emitter).
    pub ox: N,
    pub oy: N,
    /// Its unit direction.
    pub dx: N,
    pub dy: N,
    /// The optical length so far.
    pub optical: N,
    /// The ray-tube width per unit u, and its growth per unit length.
    pub w: N,
    pub sigma: N,
    /// (medium, geometric length) of every leg so far.
    pub legs: Vec<(usize, N)>,
    /// |cos θ| of incidence at every event, and of the outgoing ray (θt for refractions).
    pub cos_in: Vec<N>,
    pub cos_out: Vec<N>,
    /// The medium the ray is in now.
    pub medium: usize,
}

fn pt<N: Num>(ctx: N::Ctx, p: &Point) -> (N, N) {
    let (ix, iy) = p.intervals();
    (N::cached(ctx, ix, p.x()), N::cached(ctx, iy, p.y()))
}

/// Medium `k`'s refractive index.
fn index<N: Num>(ctx: N::Ctx, scene: &Scene, k: usize) -> N {
    pt::<N>(ctx, scene.index_point(k)).0
}

/// Starts ray `u` of a launch.
pub(crate) fn start<N: Num>(launch: &Launch, u: &N) -> Option<Traced<N>> {
    start_ray::<N, true>(launch, u)
}

/// [`start`]; with `FULL = false` only the ray itself (origin and direction) is computed, not
/// its tube (σ). That never changes whether it succeeds: σ's divisor `|d|²` contains zero
/// exactly when `|d|` does, which the direction's normalisation divides by.
fn start_ray<N: Num, const FULL: bool>(launch: &Launch, u: &N) -> Option<Traced<N>> {
    let ctx = u.ctx();
    let (ox, oy, dx, dy, w, sigma) = match &launch.kind {
        LaunchKind::Point {
            apex,
            d0,
            d1,
            cross,
            cross_iv,
        } => {
            let (ax, ay) = pt::<N>(ctx, apex);
            let (x0, y0) = pt::<N>(ctx, d0);
            let (x1, y1) = pt::<N>(ctx, d1);
            let dx = x0.add(&u.mul(&x1.sub(&x0)));
            let dy = y0.add(&u.mul(&y1.sub(&y0)));
            let len2 = dx.square().add(&dy.square());
            let len = len2.sqrt()?;
            let sigma = if FULL {
                N::cached(ctx, *cross_iv, cross).div(&len2)?
            } else {
                N::int(ctx, 0)
            };
            (ax, ay, dx.div(&len)?, dy.div(&len)?, N::int(ctx, 0), sigma)
        }
        LaunchKind::Parallel { o0, o1, dir } => {
            let (x0, y0) = pt::<N>(ctx, o0);
            let (x1, y1) = pt::<N>(ctx, o1);
            let (ex, ey) = pt::<N>(ctx, dir);
            let len = ex.square().add(&ey.square()).sqrt()?;
            let (dx, dy) = (ex.div(&len)?, ey.div(&len)?);
            let (sx, sy) = (x1.sub(&x0), y1.sub(&y0));
            let w = sx.mul(&dy).sub(&sy.mul(&dx)).abs();
            (
                x0.add(&u.mul(&sx)),
                y0.add(&u.mul(&sy)),
                dx,
                dy,
                w,
                N::int(ctx, 0),
            )
        }
    };
    Some(Traced {
        ox,
        oy,
        dx,
        dy,
        optical: N::int(ctx, 0),
        w,
        sigma,
        legs: Vec::new(),
        cos_in: Vec::new(),
        cos_out: Vec::new(),
        medium: launch.medium,
    })
}

/// Follows the ray through one more event. `None` when an enclosure is too wide to decide
/// (the caller treats that as undecided) or the refraction is total.
pub(crate) fn step<N: Num>(scene: &Scene, r: &mut Traced<N>, e: &Event) -> Option<()> {
    step_ray::<N, true>(scene, r, e)
}

/// [`step`]; with `FULL = false` only the ray's origin and direction are followed (not its
/// optical length, tube, legs and cosines: [`trace_ray`]). For `f64` intervals and `f64` that
/// never changes whether it succeeds or the ray it gives (the skipped quantities only feed
/// each other, and their failures there are replaced by the whole line, not `None`).
#[inline]
fn step_ray<N: Num, const FULL: bool>(scene: &Scene, r: &mut Traced<N>, e: &Event) -> Option<()> {
    let ctx = r.ox.ctx();
    let seg = &scene.segments()[e.seg];
    let (ax, ay) = pt::<N>(ctx, &seg.a);
    let (sx, sy) = pt::<N>(ctx, &seg.dir);
    let den = r.dx.mul(&sy).sub(&r.dy.mul(&sx));
    let t = ax
        .sub(&r.ox)
        .mul(&sy)
        .sub(&ay.sub(&r.oy).mul(&sx))
        .div(&den)?;
    let t = t.max_zero();
    r.ox = r.ox.add(&t.mul(&r.dx));
    r.oy = r.oy.add(&t.mul(&r.dy));
    let n1n = index::<N>(ctx, scene, e.medium_before);
    if FULL {
        r.optical = r.optical.add(&t.mul(&n1n));
        r.w = r.w.add(&t.mul(&r.sigma));
        r.legs.push((e.medium_before, t));
    }
    let (nx, ny) = N::seg_normal(scene, e.seg, &sx, &sy)?;
    let c = r.dx.mul(&nx).add(&r.dy.mul(&ny));
    let ci = c.abs();
    if FULL {
        r.cos_in.push(ci.clone());
    }
    match e.kind {
        EventKind::Reflect => {
            let two_c = c.add(&c);
            r.dx = r.dx.sub(&two_c.mul(&nx));
            r.dy = r.dy.sub(&two_c.mul(&ny));
            if FULL {
                r.cos_out.push(ci);
            }
        }
        EventKind::Pass => {
            if FULL {
                r.cos_out.push(ci)
            }
        }
        EventKind::Refract => {
            let n2n = index::<N>(ctx, scene, e.medium_after);
            let eta = n1n.div(&n2n)?;
            let one = N::int(ctx, 1);
            let st2 = eta.square().mul(&one.sub(&ci.square()));
            let ct2 = one.sub(&st2);
            if ct2.sign() == Some(Ordering::Less) {
                return None;
            }
            let ct = ct2.max_zero().sqrt()?;
            // The normal pointing back towards the incident side.
            let (mx, my) = match c.sign()? {
                Ordering::Less => (nx, ny),
                Ordering::Greater => (nx.neg(), ny.neg()),
                Ordering::Equal => return None,
            };
            let k = eta.mul(&ci).sub(&ct);
            r.dx = eta.mul(&r.dx).add(&k.mul(&mx));
            r.dy = eta.mul(&r.dy).add(&k.mul(&my));
            if !FULL {
                r.medium = e.medium_after;
                return Some(());
            }
            // The tube at grazing emergence (θt → 90°) is unbounded; the ray itself is not.
            match (ct.div(&ci), n1n.mul(&ci).div(&n2n.mul(&ct))) {
                (Some(a), Some(b)) => {
                    r.w = r.w.mul(&a);
                    r.sigma = r.sigma.mul(&b);
                }
                _ => {
                    r.w = N::entire(ctx)?;
                    r.sigma = N::entire(ctx)?;
                }
            }
            r.cos_out.push(ct);
        }
    }
    r.medium = e.medium_after;
    Some(())
}

/// Follows ray `u` of a launch through every event.
pub(crate) fn trace<N: Num>(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    u: &N,
) -> Option<Traced<N>> {
    let mut r = start(launch, u)?;
    // One more for the step to the segment a leg meets (the energy quadrature's).
    r.legs.reserve_exact(events.len() + 1);
    r.cos_in.reserve_exact(events.len() + 1);
    r.cos_out.reserve_exact(events.len() + 1);
    for e in events {
        step(scene, &mut r, e)?;
    }
    Some(r)
}

/// [`trace`] of the ray alone: its origin and direction after every event (the rest of
/// [`Traced`] is left empty or zero), for the side and hit tests of beam splitting. It
/// succeeds exactly when [`trace`] does (for `f64` intervals and `f64`), with the same ray.
pub(crate) fn trace_ray<N: Num>(
    scene: &Scene,
    launch: &Launch,
    events: &[Event],
    u: &N,
) -> Option<Traced<N>> {
    let mut r = start_ray::<N, false>(launch, u)?;
    for e in events {
        step_ray::<N, false>(scene, &mut r, e)?;
    }
    Some(r)
}

impl<N: Num> Traced<N> {
    /// The sign of `dir × (p − origin)`: which side of the ray `p` is on.
    pub fn side(&self, p: &Point) -> Option<Ordering> {
        self.side_value(p).sign()
    }

    /// `dir × (p − origin)`, whose sign is [`Traced::side`].
    pub fn side_value(&self, p: &Point) -> N {
        let ctx = self.ox.ctx();
        let (px, py) = pt::<N>(ctx, p);
        self.dx
            .mul(&py.sub(&self.oy))
            .sub(&self.dy.mul(&px.sub(&self.ox)))
    }

    /// Where the ray meets segment `seg`'s line: (distance along the ray, position along the
    /// segment in [0, 1] at its ends), or `None` when parallel (or undecided).
    pub fn hit(&self, scene: &Scene, seg: usize) -> Option<(N, N)> {
        let ctx = self.ox.ctx();
        let s = &scene.segments()[seg];
        let (ax, ay) = pt::<N>(ctx, &s.a);
        let (sx, sy) = pt::<N>(ctx, &s.dir);
        let den = self.dx.mul(&sy).sub(&self.dy.mul(&sx));
        let (qx, qy) = (ax.sub(&self.ox), ay.sub(&self.oy));
        let t = qx.mul(&sy).sub(&qy.mul(&sx)).div(&den)?;
        let v = qx.mul(&self.dy).sub(&qy.mul(&self.dx)).div(&den)?;
        Some((t, v))
    }
}
