//! Exact fans: the rays of a beam whose chain has no bending refraction, in exact rationals.
//!
//! Such a beam is a linear family of rays: origin `o(u) = o0 + u·(o1 − o0)`, direction
//! `e(u) = e0 + u·(e1 − e0)`, where either `o0 = o1` (a point fan from the virtual source: the
//! emitter's image in the chain's mirrors) or `e0 = e1` (a parallel fan from a collimated
//! beam). Images of rational points in rational lines are rational, so every ray through a
//! rational point has a rational parameter, every hit is a rational point, and every
//! predicate is exact. The rays start where they cross the *window* (the line of the last
//! segment met, or the collimated source), on its forward side.

use super::geometry::{cross_sign, dot_sign, side_of_line, Point};
use super::scene::Scene;
use crate::numerics::interval::F64Interval;
use crate::scalar::Exact;
use crate::time::CertifiedTime;
use num_traits::{Signed, Zero};
use std::cmp::Ordering;

/// The line rays start from: they begin where they cross it, going to its `side`.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Window {
    /// A point of the line.
    pub p: Point,
    /// Its direction.
    pub d: Point,
    /// The side (of `d × (x − p)`) the rays go into.
    pub side: Ordering,
    /// The segment it is the line of, if any (excluded from hits).
    pub seg: Option<usize>,
}

/// A beam's rays in exact rationals.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ExactFan {
    pub o0: Point,
    pub o1: Point,
    pub e0: Point,
    pub e1: Point,
    /// Whether this is a parallel fan (`e0 = e1`); otherwise a point fan (`o0 = o1`).
    pub parallel: bool,
    /// Where the rays start (`None`: at the apex of a point fan).
    pub window: Option<Window>,
    /// The refractive index of the medium the rays are in.
    pub index: Exact,
    /// Parallel fans: optical offsets at u = 0 and u = 1, in units of 1/|e|: the time at a
    /// point p of ray u is `(k(u) + n·(p − o(u))·e)/|e|`.
    pub k0: Exact,
    pub k1: Exact,
}

/// An exact ray: origin and (unnormalised) direction.
#[derive(Debug, Clone)]
pub(crate) struct Ray {
    pub o: Point,
    pub d: Point,
}

/// Where an exact ray meets a segment.
#[derive(Debug, Clone)]
pub(crate) struct Hit {
    pub seg: usize,
    /// The ray parameter (distance in units of |d|).
    pub t: Exact,
    /// The position along the segment, in [0, 1].
    pub v: Exact,
}

fn lerp_exact(a: &Exact, b: &Exact, u: &Exact) -> Exact {
    a + (b - a) * u
}

impl ExactFan {
    /// The origin and direction of ray `u` before moving to the window.
    fn raw(&self, u: &Exact) -> Ray {
        Ray {
            o: if self.parallel {
                Point::lerp(&self.o0, &self.o1, u)
            } else {
                self.o0.clone()
            },
            d: if self.parallel {
                self.e0.clone()
            } else {
                Point::lerp(&self.e0, &self.e1, u)
            },
        }
    }

    /// Ray `u`, starting on the window.
    pub fn ray(&self, u: &Exact) -> Ray {
        let mut r = self.raw(u);
        if let Some(w) = &self.window {
            if let Some(t) = super::geometry::line_intersection(&r.o, &r.d, &w.p, &w.d) {
                r.o = &r.o + &r.d.scaled(&t);
            }
        }
        r
    }

    /// Whether `p` is strictly on the forward side of the window (past the rays' start).
    pub fn forward(&self, p: &Point) -> bool {
        match &self.window {
            Some(w) => side_of_line(&w.p, &w.d, p) == w.side,
            None => p != &self.o0,
        }
    }

    /// The parameter of the ray through `p` (any real u, not only the beam's range), if `p`
    /// is forward and on some ray of the family.
    pub fn locate(&self, p: &Point) -> Option<Exact> {
        if !self.forward(p) {
            return None;
        }
        let c0 = Point::cross(&self.e0, &(p - &self.o0));
        let c1 = Point::cross(&self.e1, &(p - &self.o1));
        let den = &c0 - &c1;
        if den.is_zero() {
            return None;
        }
        let u = c0 / den;
        if !self.parallel && self.window.is_none() {
            // A point fan from its apex: p must be ahead of the apex, not behind it.
            let d = Point::lerp(&self.e0, &self.e1, &u);
            if dot_sign(&d, &(p - &self.o0)) != Ordering::Greater {
                return None;
            }
        }
        Some(u)
    }

    /// The exact time at a point `p` of ray `u`.
    pub fn time_at(&self, p: &Point, u: &Exact) -> Option<CertifiedTime> {
        if !self.parallel {
            return CertifiedTime::optical_length(
                &self.index,
                [self.o0.x(), self.o0.y()],
                [p.x(), p.y()],
            )
            .ok();
        }
        let o = Point::lerp(&self.o0, &self.o1, u);
        let k = lerp_exact(&self.k0, &self.k1, u);
        let e2 = self.e0.norm2();
        let q = k + &self.index * Point::dot(&(p - &o), &self.e0);
        let root = CertifiedTime::sqrt_rational(&e2).ok()?;
        Some(root.scale(&(q / e2)))
    }

    /// The image of this fan in segment `seg`'s line (a reflection), starting on that line and
    /// going to `side`.
    pub fn reflected(&self, scene: &Scene, seg: usize, side: Ordering) -> ExactFan {
        let s = &scene.segments()[seg];
        let m = &scene.trace_cache().reflections[seg];
        let rp = |p: &Point| m.point(p);
        let rv = |v: &Point| m.vector(v);
        let o0 = rp(&self.o0);
        // A point fan's two origins are its apex: reflect it once.
        let o1 = if self.o1 == self.o0 {
            o0.clone()
        } else {
            rp(&self.o1)
        };
        let e0 = rv(&self.e0);
        let e1 = if self.e1 == self.e0 {
            e0.clone()
        } else {
            rv(&self.e1)
        };
        ExactFan {
            o0,
            o1,
            e0,
            e1,
            parallel: self.parallel,
            window: Some(Window {
                p: s.a.clone(),
                d: s.dir.clone(),
                side,
                seg: Some(seg),
            }),
            index: self.index.clone(),
            k0: self.k0.clone(),
            k1: self.k1.clone(),
        }
    }

    /// The same fan continuing through segment `seg` into a medium of index `index` (a pass,
    /// or a refraction at normal incidence for a parallel fan).
    pub fn passed(&self, scene: &Scene, seg: usize, side: Ordering, index: &Exact) -> ExactFan {
        let s = &scene.segments()[seg];
        let mut f = self.clone();
        if self.parallel && *index != self.index {
            // Normal incidence: restart the rays on the segment's line, carrying the time so
            // far in k.
            let r0 = self.ray(&Exact::zero());
            let r1 = self.ray(&Exact::from_integer(1.into()));
            let x0 = hit_line(&r0, &s.a, &s.dir).unwrap_or_else(|| r0.o.clone());
            let x1 = hit_line(&r1, &s.a, &s.dir).unwrap_or_else(|| r1.o.clone());
            let raw0 = self.raw(&Exact::zero());
            let raw1 = self.raw(&Exact::from_integer(1.into()));
            f.k0 = &self.k0 + &self.index * Point::dot(&(&x0 - &raw0.o), &self.e0);
            f.k1 = &self.k1 + &self.index * Point::dot(&(&x1 - &raw1.o), &self.e0);
            f.o0 = x0;
            f.o1 = x1;
            f.index = index.clone();
        }
        f.window = Some(Window {
            p: s.a.clone(),
            d: s.dir.clone(),
            side,
            seg: Some(seg),
        });
        f
    }
}

/// Where ray `r` meets the line `a + v·d`.
fn hit_line(r: &Ray, a: &Point, d: &Point) -> Option<Point> {
    let t = super::geometry::line_intersection(&r.o, &r.d, a, d)?;
    Some(&r.o + &r.d.scaled(&t))
}

/// Interval enclosures of the hit of `r` with a segment: (t, v) or `None` when the
/// denominator's sign is unknown.
fn hit_iv(r: &Ray, a: &Point, sd: &Point) -> Option<(F64Interval, F64Interval, Ordering)> {
    let (ox, oy) = r.o.intervals();
    let (dx, dy) = r.d.intervals();
    let (ax, ay) = a.intervals();
    let (sx, sy) = sd.intervals();
    let den = dx * sy - dy * sx;
    let ds = den.sign()?;
    if ds == Ordering::Equal {
        return None;
    }
    let (qx, qy) = (ax - ox, ay - oy);
    let t = (qx * sy - qy * sx).div(&den).ok()?;
    let v = (qx * dy - qy * dx).div(&den).ok()?;
    Some((t, v, ds))
}

/// The exact hit of `r` with segment `seg`, if the ray meets it at t > 0 with v ∈ [0, 1].
fn hit_exact(r: &Ray, scene: &Scene, seg: usize) -> Option<Hit> {
    let s = &scene.segments()[seg];
    let den = Point::cross(&r.d, &s.dir);
    if den.is_zero() {
        return None;
    }
    let q = &s.a - &r.o;
    let t = Point::cross(&q, &s.dir) / &den;
    let v = Point::cross(&q, &r.d) / &den;
    if !t.is_positive() || v.is_negative() || v > Exact::from_integer(1.into()) {
        return None;
    }
    Some(Hit { seg, t, v })
}

/// The hit of `r` with segment `seg`: filtered in intervals, exact where they cannot decide.
/// Returns the hit with its t enclosure; `t_exact` is set when the exact path was taken.
pub(crate) fn hit_filtered(
    r: &Ray,
    scene: &Scene,
    seg: usize,
) -> Option<(F64Interval, Option<Hit>)> {
    let s = &scene.segments()[seg];
    if let Some((t, v, _)) = hit_iv(r, &s.a, &s.dir) {
        // Certain miss?
        if t.hi() <= 0.0 && t.sign() != Some(Ordering::Equal) && t.hi() < 0.0
            || v.hi() < 0.0
            || v.lo() > 1.0
        {
            return None;
        }
        // Certain hit?
        if t.lo() > 0.0 && v.lo() > 0.0 && v.hi() < 1.0 {
            return Some((t, None));
        }
    } else if cross_sign(&r.d, &s.dir) == Ordering::Equal {
        return None;
    }
    let h = hit_exact(r, scene, seg)?;
    Some((F64Interval::from_exact(&h.t), Some(h)))
}

/// The first segment ray `r` meets among `candidates` (t > 0), excluding `exclude`.
pub(crate) fn first_hit(
    r: &Ray,
    scene: &Scene,
    candidates: &[usize],
    exclude: Option<usize>,
) -> Option<Hit> {
    let mut best: Option<(F64Interval, Option<Hit>, usize)> = None;
    for &seg in candidates {
        if Some(seg) == exclude {
            continue;
        }
        let Some((t, exact)) = hit_filtered(r, scene, seg) else {
            continue;
        };
        best = match best {
            None => Some((t, exact, seg)),
            Some((bt, bexact, bseg)) => {
                if t.hi() < bt.lo() {
                    Some((t, exact, seg))
                } else if t.lo() > bt.hi() {
                    Some((bt, bexact, bseg))
                } else {
                    // Overlapping enclosures: decide exactly.
                    let he = exact.or_else(|| hit_exact(r, scene, seg));
                    let hb = bexact.or_else(|| hit_exact(r, scene, bseg));
                    match (he, hb) {
                        (Some(a), Some(b)) => {
                            if a.t < b.t {
                                Some((F64Interval::from_exact(&a.t), Some(a), seg))
                            } else {
                                Some((F64Interval::from_exact(&b.t), Some(b), bseg))
                            }
                        }
                        (Some(a), None) => Some((F64Interval::from_exact(&a.t), Some(a), seg)),
                        (None, Some(b)) => Some((F64Interval::from_exact(&b.t), Some(b), bseg)),
                        (None, None) => None,
                    }
                }
            }
        };
    }
    let (_, exact, seg) = best?;
    match exact {
        Some(h) => Some(h),
        None => hit_exact(r, scene, seg),
    }
}

/// Every segment that ray `r` meets strictly before the ray parameter `limit` (t in (0,
/// limit)), with exact hits.
pub(crate) fn hits_before(
    r: &Ray,
    scene: &Scene,
    candidates: &[usize],
    exclude: Option<usize>,
    limit: &Exact,
) -> Vec<Hit> {
    let lim = F64Interval::from_exact(limit);
    let mut out = Vec::new();
    for &seg in candidates {
        if Some(seg) == exclude {
            continue;
        }
        let Some((t, exact)) = hit_filtered(r, scene, seg) else {
            continue;
        };
        if t.lo() > lim.hi() {
            continue;
        }
        let h = match exact {
            Some(h) => h,
            None => match hit_exact(r, scene, seg) {
                Some(h) => h,
                None => continue,
            },
        };
        if h.t < *limit {
            out.push(h);
        }
    }
    out
}

/// A ray in interval arithmetic.
#[derive(Debug, Clone, Copy)]
pub(crate) struct IvRay {
    pub ox: F64Interval,
    pub oy: F64Interval,
    pub dx: F64Interval,
    pub dy: F64Interval,
}

fn lerp_iv(a: F64Interval, b: F64Interval, u: F64Interval) -> F64Interval {
    a + u * (b - a)
}

impl ExactFan {
    /// Ray `u` in intervals, starting on the window (`None` when undecided).
    pub fn ray_iv(&self, u: F64Interval) -> Option<IvRay> {
        let (o0x, o0y) = self.o0.intervals();
        let (e0x, e0y) = self.e0.intervals();
        let (mut ox, mut oy, dx, dy) = if self.parallel {
            let (o1x, o1y) = self.o1.intervals();
            (lerp_iv(o0x, o1x, u), lerp_iv(o0y, o1y, u), e0x, e0y)
        } else {
            let (e1x, e1y) = self.e1.intervals();
            (o0x, o0y, lerp_iv(e0x, e1x, u), lerp_iv(e0y, e1y, u))
        };
        if let Some(w) = &self.window {
            let (px, py) = w.p.intervals();
            let (wx, wy) = w.d.intervals();
            let den = dx * wy - dy * wx;
            let t = ((px - ox) * wy - (py - oy) * wx).div(&den).ok()?;
            ox = ox + t * dx;
            oy = oy + t * dy;
        }
        Some(IvRay { ox, oy, dx, dy })
    }

    /// An enclosure of the parameter of the ray through `p` (without the forward test), or
    /// `None` when the enclosure is unbounded.
    pub fn locate_iv(&self, p: &Point) -> Option<F64Interval> {
        let (px, py) = p.intervals();
        let (o0x, o0y) = self.o0.intervals();
        let (o1x, o1y) = self.o1.intervals();
        let (e0x, e0y) = self.e0.intervals();
        let (e1x, e1y) = self.e1.intervals();
        let c0 = e0x * (py - o0y) - e0y * (px - o0x);
        let c1 = e1x * (py - o1y) - e1y * (px - o1x);
        c0.div(&(c0 - c1)).ok()
    }
}

/// The first segment interval ray `r` meets among `candidates`, and whether from its front:
/// `Err(())` when the intervals cannot decide (the caller then decides exactly).
pub(crate) fn first_hit_iv(
    r: &IvRay,
    scene: &Scene,
    candidates: &[usize],
    exclude: Option<usize>,
) -> Result<Option<(usize, bool)>, ()> {
    let mut best: Option<(F64Interval, usize)> = None;
    for &seg in candidates {
        if Some(seg) == exclude {
            continue;
        }
        let s = &scene.segments()[seg];
        let (ax, ay) = s.a.intervals();
        let (sx, sy) = s.dir.intervals();
        let den = r.dx * sy - r.dy * sx;
        let (qx, qy) = (ax - r.ox, ay - r.oy);
        let tn = qx * sy - qy * sx;
        let vn = qx * r.dy - qy * r.dx;
        let (t, v) = match den.sign() {
            Some(Ordering::Greater) | Some(Ordering::Less) => {
                (tn.div(&den).map_err(|_| ())?, vn.div(&den).map_err(|_| ())?)
            }
            _ => {
                // Nearly parallel: a miss only if the ray is certainly not on the segment's
                // line... leave it to the exact path.
                return Err(());
            }
        };
        if t.hi() <= 0.0 || v.hi() < 0.0 || v.lo() > 1.0 {
            continue;
        }
        if !(t.lo() > 0.0 && v.lo() > 0.0 && v.hi() < 1.0) {
            return Err(());
        }
        best = match best {
            None => Some((t, seg)),
            Some((bt, bs)) => {
                if t.hi() < bt.lo() {
                    Some((t, seg))
                } else if t.lo() > bt.hi() {
                    Some((bt, bs))
                } else {
                    return Err(());
                }
            }
        };
    }
    let Some((_, seg)) = best else {
        return Ok(None);
    };
    let (nx, ny) = scene.segments()[seg].normal.intervals();
    match (r.dx * nx + r.dy * ny).sign() {
        Some(Ordering::Less) => Ok(Some((seg, true))),
        Some(Ordering::Greater) => Ok(Some((seg, false))),
        _ => Err(()),
    }
}
