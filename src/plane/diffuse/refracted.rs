//! Diffuse bounces with a refraction on a leg: source → [dielectric boundary] → diffuse point
//! → [dielectric boundary] → observer, one refraction on either leg or on both (module docs
//! of [`super`]).
//!
//! No point image exists through a refraction. For each s the leg's vertex on the interface
//! solves Snell's law (the Fermat minimum along the interface line,
//! [`Refraction`](super::Refraction)), and the term's L(s) and g(s) go through it; L stays
//! convex, so the monotone parts, roots and bins of [`SingleBounce`] apply unchanged.
//!
//! **Windows.** A refracted leg is valid where its vertex lies strictly inside the interface
//! segment, the apex and x lie on opposite sides of the interface line, and both straight
//! parts (apex → vertex, vertex → x) are unoccluded. Its cuts on the diffuse segment are the
//! refracted rays through the interface's ends, through every segment end and every point
//! where a segment's line meets the interface's or the diffuse segment's line, and the
//! apex's window directions (an emitter's cone, an observer's sectors, horizon and pixel
//! edges) refracted at the interface; total internal reflection needs no cut of its own
//! (every point beyond the interface has a vertex below the critical angle; the rays past it
//! never leave). These cuts are `f64` (the refracted rays are algebraic, not rational): each
//! sub-interval between them is classified at its midpoint, with the vertex rounded to the
//! nearest rational point and the exact occlusion tests of the straight legs.

use super::build::{chain_cuts, point_source, transmission, ChainOptions, SingleBounceSet};
use super::images::{ImageChain, Wedge};
use super::single::{refraction_vertex, Meter, Piece, Refraction, SingleBounce};
use crate::plane::geometry::{dot_sign, Point};
use crate::plane::material::Material;
use crate::plane::observer::{ccw_angle_cmp, Definition, Observer};
use crate::plane::scene::Scene;
use crate::response::Continuous;
use crate::scalar::{exact_to_f64, Exact};
use std::cmp::Ordering;

/// One leg's shape: straight from its apex, or refracted at a dielectric segment.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    Direct,
    Refracted(usize),
}

/// A refracted leg's interface as seen from its apex.
struct Interface {
    seg: usize,
    p0: [f64; 2],
    d: [f64; 2],
    /// The side of the interface the apex is on.
    near: Ordering,
    /// Index and absorption on the apex's side, and the index on the other.
    n1: f64,
    mu1: f64,
    n2: f64,
    /// The medium properties on the other side.
    far_medium: usize,
}

fn f2(p: &Point) -> [f64; 2] {
    let (x, y) = p.to_f64();
    [x, y]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

/// The parameter along p + s·u where the line q + t·v meets it (`None`: parallel).
fn meet(p: [f64; 2], u: [f64; 2], q: [f64; 2], v: [f64; 2]) -> Option<f64> {
    let den = cross(u, v);
    if den == 0.0 || !den.is_finite() {
        return None;
    }
    let w = [q[0] - p[0], q[1] - p[1]];
    let s = cross(w, v) / den;
    s.is_finite().then_some(s)
}

/// The refracted direction of the unit ray `d` through a line of direction `line` from
/// index `n1` into `n2`, or `None` under total internal reflection.
fn refract(d: [f64; 2], line: [f64; 2], n1: f64, n2: f64) -> Option<[f64; 2]> {
    let l = line[0].hypot(line[1]);
    let mut n = [-line[1] / l, line[0] / l];
    let mut c = d[0] * n[0] + d[1] * n[1];
    if c < 0.0 {
        n = [-n[0], -n[1]];
        c = -c;
    }
    let eta = n1 / n2;
    let t2 = eta * eta * (1.0 - c * c).max(0.0);
    if t2 >= 1.0 {
        return None;
    }
    let ct = (1.0 - t2).sqrt();
    let tx = [d[0] - c * n[0], d[1] - c * n[1]];
    Some([eta * tx[0] + ct * n[0], eta * tx[1] + ct * n[1]])
}

impl Interface {
    fn new(scene: &Scene, i: usize, apex: &Point, apex_medium: usize) -> Option<Self> {
        let s = &scene.segments()[i];
        if !matches!(s.material, Material::Dielectric) {
            return None;
        }
        let near = s.side(apex);
        let (nm, fm) = match near {
            Ordering::Greater => (s.front_medium, s.back_medium),
            Ordering::Less => (s.back_medium, s.front_medium),
            Ordering::Equal => return None,
        };
        let media = scene.media();
        if media[nm].properties != media[apex_medium].properties {
            return None;
        }
        let (pn, pf) = (&media[nm].properties, &media[fm].properties);
        Some(Self {
            seg: i,
            p0: f2(&s.a),
            d: f2(&s.dir),
            near,
            n1: exact_to_f64(&pn.index),
            mu1: exact_to_f64(&pn.absorption),
            n2: exact_to_f64(&pf.index),
            far_medium: fm,
        })
    }

    /// The s on the line p + s·u where the ray from `a` through the interface-line point
    /// `q` meets it after refracting at q.
    fn through(&self, a: [f64; 2], q: [f64; 2], p: [f64; 2], u: [f64; 2]) -> Option<f64> {
        let (dx, dy) = (q[0] - a[0], q[1] - a[1]);
        let l = dx.hypot(dy);
        if l == 0.0 {
            return None;
        }
        let t = refract([dx / l, dy / l], self.d, self.n1, self.n2)?;
        meet(p, u, q, t)
    }

    /// The interface-line point where the ray from `a` in direction `v` meets it.
    fn hit(&self, a: [f64; 2], v: [f64; 2]) -> Option<[f64; 2]> {
        let t = meet(self.p0, self.d, a, v)?;
        Some([self.p0[0] + t * self.d[0], self.p0[1] + t * self.d[1]])
    }

    /// The refraction vertex for light between `a` and `x`, and its interface parameter.
    fn vertex(&self, a: [f64; 2], x: [f64; 2]) -> (f64, [f64; 2]) {
        let t = refraction_vertex(a, x, self.p0, self.d, self.n1, self.n2);
        (t, [self.p0[0] + t * self.d[0], self.p0[1] + t * self.d[1]])
    }

    fn refraction(&self) -> Refraction {
        Refraction {
            p0: self.p0,
            p1: [self.p0[0] + self.d[0], self.p0[1] + self.d[1]],
            index: self.n1,
            absorption: self.mu1,
        }
    }
}

/// The cuts on segment `j` that a refracted leg from `apex` through `it` makes (module docs),
/// with the apex's window directions `dirs`.
fn refracted_cuts(
    scene: &Scene,
    it: &Interface,
    apex: &Point,
    j: usize,
    dirs: &[Point],
) -> Vec<f64> {
    let seg = &scene.segments()[j];
    let (p, u) = (f2(&seg.a), f2(&seg.dir));
    let a = f2(apex);
    let is = &scene.segments()[it.seg];
    let mut out = Vec::new();
    let via = |q: [f64; 2], out: &mut Vec<f64>| {
        if let Some(s) = it.through(a, q, p, u) {
            out.push(s);
        }
    };
    via(f2(&is.a), &mut out);
    via(f2(&is.b), &mut out);
    // Where the diffuse segment's line meets the interface's.
    if let Some(s) = meet(p, u, it.p0, it.d) {
        out.push(s);
    }
    for d in dirs {
        if let Some(q) = it.hit(a, f2(d)) {
            via(q, &mut out);
        }
    }
    for (k, s) in scene.segments().iter().enumerate() {
        if matches!(s.material, Material::Virtual) || k == it.seg {
            continue;
        }
        let (sa, sd) = (f2(&s.a), f2(&s.dir));
        // The segment's ends, on either side of the interface.
        for e in [&s.a, &s.b] {
            let ef = f2(e);
            if is.side(e) == it.near {
                if let Some(q) = it.hit(a, [ef[0] - a[0], ef[1] - a[1]]) {
                    via(q, &mut out);
                }
            } else {
                let (_, q) = it.vertex(a, ef);
                if let Some(s) = meet(p, u, q, [ef[0] - q[0], ef[1] - q[1]]) {
                    out.push(s);
                }
            }
        }
        // Where its line crosses the interface's line, and the diffuse segment's.
        if let Some(t) = meet(sa, sd, it.p0, it.d) {
            if (0.0..=1.0).contains(&t) {
                via([sa[0] + t * sd[0], sa[1] + t * sd[1]], &mut out);
            }
        }
        if k != j {
            if let Some(t) = meet(sa, sd, p, u) {
                if (0.0..=1.0).contains(&t) {
                    if let Some(s) = meet(p, u, sa, sd) {
                        out.push(s);
                    }
                }
            }
        }
    }
    out.retain(|s| s.is_finite() && *s > 0.0 && *s < 1.0);
    out
}

/// A leg at a point x of the diffuse segment: its last vertex before x (the apex, or the
/// refraction vertex), the direction it leaves the apex in, the thin sheets it crosses, and
/// the medium at x.
struct LegAt {
    last: Point,
    leaves: Point,
    sheets: (f64, u32),
    medium: usize,
}

/// The leg from `apex` (in medium `apex_medium`) to `x` on segment `j`, if it is real there.
fn leg_at(
    scene: &Scene,
    shape: Shape,
    it: Option<&Interface>,
    apex: &Point,
    apex_medium: usize,
    j: usize,
    x: &Point,
) -> Option<LegAt> {
    match (shape, it) {
        (Shape::Direct, _) => {
            let sheets = transmission(scene, &[j], apex, x)?;
            Some(LegAt {
                last: apex.clone(),
                leaves: x - apex,
                sheets,
                medium: apex_medium,
            })
        }
        (Shape::Refracted(_), Some(it)) => {
            let is = &scene.segments()[it.seg];
            let side = is.side(x);
            if side == Ordering::Equal || side == it.near {
                return None;
            }
            let (t, q) = it.vertex(f2(apex), f2(x));
            if !(t > 0.0 && t < 1.0) {
                return None;
            }
            let q = Point::from_f64(q[0], q[1])?;
            let (ta, na) = transmission(scene, &[it.seg], apex, &q)?;
            let (tb, nb) = transmission(scene, &[it.seg, j], &q, x)?;
            Some(LegAt {
                leaves: &q - apex,
                last: q,
                sheets: (ta * tb, na + nb),
                medium: it.far_medium,
            })
        }
        _ => None,
    }
}

/// The observer's window directions (sectors, a one-sided meter's horizon, pixel edges) and
/// its meter.
fn observer_windows(o: &Observer) -> (Vec<Point>, Meter) {
    let mut dirs = Vec::new();
    let f = |n: &Point| {
        let (x, y) = n.to_f64();
        [x, y]
    };
    let meter = match o {
        Observer::Point(po) => {
            for sec in &po.sectors {
                dirs.push(sec.from.clone());
                dirs.push(sec.to.clone());
            }
            if let Some(n) = &po.normal {
                dirs.push(n.perp());
            }
            match (po.definition, &po.normal) {
                (Definition::Cosine, Some(n)) => Meter::Cosine { normal: f(n) },
                (Definition::TwoSided, Some(n)) => Meter::TwoSided { normal: f(n) },
                _ => Meter::Fluence,
            }
        }
        Observer::Camera(c) => {
            for edge in 0..=c.pixels {
                dirs.push(c.edge_direction(edge));
            }
            dirs.push(c.look.perp());
            Meter::Cosine { normal: f(&c.look) }
        }
    };
    (dirs, meter)
}

/// The cuts one leg makes on segment `j`.
fn leg_cuts(
    scene: &Scene,
    shape: Shape,
    it: Option<&Interface>,
    apex: &Point,
    j: usize,
    dirs: &[Point],
) -> Vec<f64> {
    match (shape, it) {
        (Shape::Refracted(_), Some(it)) => refracted_cuts(scene, it, apex, j, dirs),
        _ => {
            let mut c = Vec::new();
            let refs: Vec<&Point> = dirs.iter().collect();
            chain_cuts(
                scene,
                &ImageChain::direct(apex, Wedge::full()),
                j,
                &refs,
                &mut c,
            );
            c.iter().map(exact_to_f64).collect()
        }
    }
}

/// Adds the single-bounce terms with a refraction on a leg (module docs) to `set`: for each
/// point or cone emitter, Lambertian segment and observer, one refraction on the source's
/// leg, on the observer's, or on both, the other leg straight.
pub(super) fn refracted_terms(scene: &Scene, opts: &ChainOptions, set: &mut SingleBounceSet) {
    let dielectrics: Vec<usize> = (0..scene.segments().len())
        .filter(|&i| matches!(scene.segments()[i].material, Material::Dielectric))
        .collect();
    if dielectrics.is_empty() || opts.max_bounces.is_some_and(|m| m < 2) {
        return;
    }
    let mut shapes = vec![Shape::Direct];
    shapes.extend(dielectrics.iter().map(|&i| Shape::Refracted(i)));
    let diffuse: Vec<usize> = (0..scene.segments().len())
        .filter(|&j| scene.segments()[j].material.is_diffuse())
        .collect();
    let mut first_channel = Vec::new();
    let mut slot = 0;
    for o in scene.observers() {
        first_channel.push(slot);
        slot += o.channels();
    }
    let media = scene.media();
    for (ei, e) in scene.emitters().iter().enumerate() {
        let Some((apex, intensity, window)) = point_source(&e.shape, exact_to_f64(&e.energy))
        else {
            continue;
        };
        let a_medium = scene.emitter_media()[ei];
        let a_dirs: Vec<Point> = window
            .iter()
            .flat_map(|(f, t)| [f.clone(), t.clone()])
            .collect();
        for &j in &diffuse {
            let seg = &scene.segments()[j];
            for &sa in &shapes {
                let ia = match sa {
                    Shape::Refracted(i) => match Interface::new(scene, i, &apex, a_medium) {
                        Some(it) => Some(it),
                        None => continue,
                    },
                    Shape::Direct => None,
                };
                let cuts_a = leg_cuts(scene, sa, ia.as_ref(), &apex, j, &a_dirs);
                for (k, o) in scene.observers().iter().enumerate() {
                    let b = o.position();
                    let b_medium = scene.observer_media()[k];
                    let (b_dirs, meter) = observer_windows(o);
                    for &sb in &shapes {
                        if sa == Shape::Direct && sb == Shape::Direct {
                            continue;
                        }
                        let refractions =
                            u32::from(sa != Shape::Direct) + u32::from(sb != Shape::Direct);
                        if opts.max_bounces.is_some_and(|m| 1 + refractions > m) {
                            continue;
                        }
                        let ib = match sb {
                            Shape::Refracted(i) => match Interface::new(scene, i, b, b_medium) {
                                Some(it) => Some(it),
                                None => continue,
                            },
                            Shape::Direct => None,
                        };
                        let mut cuts = vec![0.0, 1.0];
                        cuts.extend_from_slice(&cuts_a);
                        cuts.extend(leg_cuts(scene, sb, ib.as_ref(), b, j, &b_dirs));
                        cuts.sort_by(f64::total_cmp);
                        cuts.dedup();
                        // Per (channel, bounce count, the side the source lights, whether the
                        // observer is on it), the pieces.
                        type Key = (usize, u32, bool, bool);
                        let mut pieces: Vec<(Key, Vec<Piece>)> = Vec::new();
                        for w in cuts.windows(2) {
                            let (s0, s1) = (w[0], w[1]);
                            if s1 <= s0 {
                                continue;
                            }
                            let Some(m) = Exact::from_float(0.5 * (s0 + s1)) else {
                                continue;
                            };
                            let x = &seg.a + &seg.dir.scaled(&m);
                            let Some(la) = leg_at(scene, sa, ia.as_ref(), &apex, a_medium, j, &x)
                            else {
                                continue;
                            };
                            let Some(lb) = leg_at(scene, sb, ib.as_ref(), b, b_medium, j, &x)
                            else {
                                continue;
                            };
                            let (side_a, side_b) = (seg.side(&la.last), seg.side(&lb.last));
                            if side_a == Ordering::Equal || side_b == Ordering::Equal {
                                continue;
                            }
                            // Each leg's medium at x is the one on its side of the segment.
                            let at = |side: Ordering| {
                                if side == Ordering::Greater {
                                    seg.front_medium
                                } else {
                                    seg.back_medium
                                }
                            };
                            if media[at(side_a)].properties != media[la.medium].properties
                                || media[at(side_b)].properties != media[lb.medium].properties
                            {
                                continue;
                            }
                            if let Some((from, to)) = &window {
                                if ccw_angle_cmp(from, &la.leaves, to) != Ordering::Less {
                                    continue;
                                }
                            }
                            let omega = &lb.leaves;
                            let (channel, factor) = match o {
                                Observer::Point(po) => {
                                    if po.definition == Definition::Cosine {
                                        if let Some(n) = &po.normal {
                                            if dot_sign(n, omega) != Ordering::Greater {
                                                continue;
                                            }
                                        }
                                    }
                                    (0, exact_to_f64(&po.sensitivity(omega)))
                                }
                                Observer::Camera(c) => match c.pixel_of(omega) {
                                    Some(px) => (px, 1.0),
                                    None => continue,
                                },
                            };
                            let factor = factor * la.sheets.0 * lb.sheets.0;
                            if factor == 0.0 {
                                continue;
                            }
                            let bounces = 1 + refractions + la.sheets.1 + lb.sheets.1;
                            if opts.max_bounces.is_some_and(|mb| bounces > mb) {
                                continue;
                            }
                            let key = (
                                channel,
                                bounces,
                                side_a == Ordering::Greater,
                                side_a == side_b,
                            );
                            let list = match pieces.iter().position(|(q, _)| *q == key) {
                                Some(i) => &mut pieces[i].1,
                                None => {
                                    pieces.push((key, Vec::new()));
                                    &mut pieces.last_mut().expect("just pushed").1
                                }
                            };
                            match list.last_mut() {
                                Some(last) if last.s1 == s0 && last.factor == factor => {
                                    last.s1 = s1
                                }
                                _ => list.push(Piece { s0, s1, factor }),
                            }
                        }
                        for ((ch, bounces, front, same), pcs) in pieces {
                            let Some(c) = seg.material.diffuse(front) else {
                                continue;
                            };
                            let k_coef = if same {
                                &c.reflectance
                            } else {
                                &c.transmittance
                            };
                            let kf = exact_to_f64(k_coef);
                            if kf == 0.0 {
                                continue;
                            }
                            let side_b = if same == front {
                                Ordering::Greater
                            } else {
                                Ordering::Less
                            };
                            let ma = if front {
                                seg.front_medium
                            } else {
                                seg.back_medium
                            };
                            let mb = if side_b == Ordering::Greater {
                                seg.front_medium
                            } else {
                                seg.back_medium
                            };
                            let (pa, pb) = (&media[ma].properties, &media[mb].properties);
                            let mut term = SingleBounce::new(
                                f2(&apex),
                                f2(b),
                                f2(&seg.a),
                                f2(&seg.b),
                                intensity,
                                kf,
                                meter,
                                pcs,
                            )
                            .with_media(
                                [exact_to_f64(&pa.index), exact_to_f64(&pb.index)],
                                [exact_to_f64(&pa.absorption), exact_to_f64(&pb.absorption)],
                                opts.horizon,
                            );
                            if let Some(it) = &ia {
                                term = term.with_refraction(0, it.refraction());
                            }
                            if let Some(it) = &ib {
                                term = term.with_refraction(1, it.refraction());
                            }
                            set.channels[first_channel[k] + ch]
                                .push(Continuous::new(Some(bounces), term));
                        }
                    }
                }
            }
        }
    }
}
