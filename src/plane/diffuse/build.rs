//! The single-bounce terms of a scene: for every point or cone emitter (and its mirror images
//! in every specular reflector), every Lambertian segment and every observer channel, the
//! visible pieces of the segment with exact rational cuts, as [`SingleBounce`] terms.

use super::single::{Meter, Piece, SingleBounce};
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::{contact, dot_sign, line_intersection, reflect_point, Contact, Point};
use crate::plane::material::{Coefficients, Material};
use crate::plane::observer::{ccw_angle_cmp, Definition, Observer};
use crate::plane::scene::Scene;
use crate::response::Continuous;
use crate::scalar::{exact_to_f64, Exact};
use num_traits::{One, Zero};
use std::cmp::Ordering;

/// Why the diffuse terms of a scene cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiffuseError {
    /// A configuration the single-bounce solver does not handle (yet).
    #[error("{what}: {why}")]
    Unsupported {
        /// The element involved.
        what: String,
        /// Why.
        why: String,
    },
}

/// One channel's single-bounce terms, and what the solver left out.
#[derive(Debug, Clone, Default)]
pub struct SingleBounceSet {
    /// Per TPRF channel (observer by observer, pixel by pixel, as in
    /// [`crate::plane::PlaneRender`]), its continuous terms: the diffuse bounce seen
    /// directly (bounce count 1) and by way of one mirror before it (bounce count 2).
    pub channels: Vec<Vec<Continuous>>,
    /// Light the solver does not compute, in words (e.g. collimated emitters on diffuse
    /// segments).
    pub omitted: Vec<String>,
}

/// A point emitter's apex, intensity per radian and window (`None`: every direction).
type PointSource = (Point, f64, Option<(Point, Point)>);

/// The emitter's apex, intensity per radian and window (`None`: every direction).
fn point_source(shape: &EmitterShape, energy: f64) -> Option<PointSource> {
    match shape {
        EmitterShape::Point { position } => Some((
            position.clone(),
            energy / (2.0 * std::f64::consts::PI),
            None,
        )),
        EmitterShape::Cone { position, from, to } => {
            let (ax, ay) = from.to_f64();
            let (bx, by) = to.to_f64();
            let mut angle = (ax * by - ay * bx).atan2(ax * bx + ay * by);
            if angle <= 0.0 {
                angle += 2.0 * std::f64::consts::PI;
            }
            Some((
                position.clone(),
                energy / angle,
                Some((from.clone(), to.clone())),
            ))
        }
        EmitterShape::Collimated { .. } => None,
    }
}

/// The parameters s ∈ (0, 1) of the segment p + s·u where the line through `c` with
/// direction `v` meets it.
fn cut(p: &Point, u: &Point, c: &Point, v: &Point, out: &mut Vec<Exact>) {
    if v.is_zero() {
        return;
    }
    if let Some(s) = line_intersection(p, u, c, v) {
        if s > Exact::zero() && s < Exact::one() {
            out.push(s);
        }
    }
}

/// Whether the open path from `from` to `x` is clear of every occluder (all segments but
/// those in `skip` and virtual ones).
fn clear(scene: &Scene, skip: &[usize], from: &Point, x: &Point) -> bool {
    scene.segments().iter().enumerate().all(|(j, s)| {
        skip.contains(&j)
            || matches!(s.material, Material::Virtual)
            || contact(from, x, &s.a, &s.b) == Contact::Disjoint
    })
}

/// A source as the diffuse segment sees it: the emitter itself, or its mirror image.
struct Source<'a> {
    /// The emitter index.
    emitter: usize,
    /// The real apex.
    apex: &'a Point,
    /// The apparent apex (the image in the mirror, or the apex).
    image: Point,
    /// The mirror (segment index) and its reflectance on the emitter's side.
    mirror: Option<(usize, f64)>,
    intensity: f64,
    window: &'a Option<(Point, Point)>,
}

/// The point where the path from the image to `x` meets the mirror, if it does so inside
/// both (the reflection point), for a source by way of a mirror.
fn mirror_point(scene: &Scene, src: &Source, x: &Point) -> Option<Point> {
    let (m, _) = src.mirror?;
    let ms = &scene.segments()[m];
    let d = x - &src.image;
    let t = line_intersection(&src.image, &d, &ms.a, &ms.dir)?;
    let q = line_intersection(&ms.a, &ms.dir, &src.image, &d)?;
    (t > Exact::zero() && t < Exact::one() && q > Exact::zero() && q < Exact::one())
        .then(|| Point::lerp(&ms.a, &ms.b, &q))
}

/// The terms of one source, one Lambertian segment `j` and every observer channel.
fn source_terms(
    scene: &Scene,
    src: &Source,
    j: usize,
    horizon: Option<f64>,
    set: &mut SingleBounceSet,
) -> Result<(), DiffuseError> {
    let seg = &scene.segments()[j];
    let sa = seg.side(&src.image);
    if sa == Ordering::Equal {
        return Ok(());
    }
    let a_front = sa == Ordering::Greater;
    let a_medium = if a_front {
        seg.front_medium
    } else {
        seg.back_medium
    };
    let ei = src.emitter;
    let emitter_medium = scene.emitter_media()[ei];
    if scene.media()[a_medium].properties != scene.media()[emitter_medium].properties {
        if src.mirror.is_some() {
            // Light by way of a mirror into another medium is blocked by the boundary
            // between (every non-virtual segment occludes), unless a virtual segment
            // separates unlike media, which the check on the direct path reports.
            return Ok(());
        }
        return Err(DiffuseError::Unsupported {
            what: format!("emitters[{ei}] and segments[{j}]"),
            why: "the emitter and the segment's side are in media of different properties; a diffuse leg across a virtual segment between unlike media is not supported".into(),
        });
    }
    let coeff = seg
        .material
        .diffuse(a_front)
        .cloned()
        .unwrap_or_else(|| Coefficients::new(Exact::zero(), Exact::zero()));
    let (p, u) = (&seg.a, &seg.dir);
    // The cuts that depend on the source only.
    let mut source_cuts = vec![Exact::zero(), Exact::one()];
    let occluders: Vec<usize> = (0..scene.segments().len())
        .filter(|&i| i != j && !matches!(scene.segments()[i].material, Material::Virtual))
        .collect();
    for &i in &occluders {
        let s = &scene.segments()[i];
        cut(p, u, &src.image, &(&s.a - &src.image), &mut source_cuts);
        cut(p, u, &src.image, &(&s.b - &src.image), &mut source_cuts);
        cut(p, u, &s.a, &(&s.b - &s.a), &mut source_cuts);
    }
    if let Some((m, _)) = src.mirror {
        // The shadows on the mirror of the real leg apex → mirror, and the window's edges
        // on the mirror, seen from the image.
        let ms = &scene.segments()[m];
        let mut on_mirror: Vec<Point> = Vec::new();
        // The diffuse segment itself can shade the mirror from the apex.
        for &i in occluders.iter().chain(std::iter::once(&j)) {
            if i == m {
                continue;
            }
            let s = &scene.segments()[i];
            for e in [&s.a, &s.b] {
                if let Some(q) = line_intersection(&ms.a, &ms.dir, src.apex, &(e - src.apex)) {
                    on_mirror.push(Point::lerp(&ms.a, &ms.b, &q));
                }
            }
            if let Some(q) = line_intersection(&ms.a, &ms.dir, &s.a, &s.dir) {
                on_mirror.push(Point::lerp(&ms.a, &ms.b, &q));
            }
        }
        if let Some((from, to)) = src.window {
            for d in [from, to] {
                if let Some(q) = line_intersection(&ms.a, &ms.dir, src.apex, d) {
                    on_mirror.push(Point::lerp(&ms.a, &ms.b, &q));
                }
            }
        }
        for q in &on_mirror {
            cut(p, u, &src.image, &(q - &src.image), &mut source_cuts);
        }
    } else if let Some((from, to)) = src.window {
        cut(p, u, &src.image, from, &mut source_cuts);
        cut(p, u, &src.image, to, &mut source_cuts);
    }
    let scale = src.mirror.map_or(1.0, |(_, r)| r);
    let bounces = 1 + src.mirror.is_some() as u32;
    let mut slot = 0usize;
    for (k, o) in scene.observers().iter().enumerate() {
        let first = slot;
        slot += o.channels();
        let b = o.position().clone();
        let sb = seg.side(&b);
        if sb == Ordering::Equal {
            continue;
        }
        let k_coef = if sb == sa {
            &coeff.reflectance
        } else {
            &coeff.transmittance
        };
        if k_coef.is_zero() {
            continue;
        }
        let b_medium = if sb == Ordering::Greater {
            seg.front_medium
        } else {
            seg.back_medium
        };
        if scene.media()[b_medium].properties != scene.media()[scene.observer_media()[k]].properties
        {
            return Err(DiffuseError::Unsupported {
                what: format!("observers[{k}] and segments[{j}]"),
                why: "the observer and the segment's side are in media of different properties"
                    .into(),
            });
        }
        let mut cuts = source_cuts.clone();
        for &i in &occluders {
            let s = &scene.segments()[i];
            cut(p, u, &b, &(&s.a - &b), &mut cuts);
            cut(p, u, &b, &(&s.b - &b), &mut cuts);
        }
        let meter = match o {
            Observer::Point(po) => {
                for sec in &po.sectors {
                    cut(p, u, &b, &sec.from, &mut cuts);
                    cut(p, u, &b, &sec.to, &mut cuts);
                }
                if let Some(n) = &po.normal {
                    cut(p, u, &b, &n.perp(), &mut cuts);
                }
                let normal = po.normal.as_ref().map(|n| {
                    let (x, y) = n.to_f64();
                    [x, y]
                });
                match (po.definition, normal) {
                    (Definition::Cosine, Some(normal)) => Meter::Cosine { normal },
                    (Definition::TwoSided, Some(normal)) => Meter::TwoSided { normal },
                    _ => Meter::Fluence,
                }
            }
            Observer::Camera(c) => {
                for edge in 0..=c.pixels {
                    cut(p, u, &b, &c.edge_direction(edge), &mut cuts);
                }
                cut(p, u, &b, &c.look.perp(), &mut cuts);
                let (x, y) = c.look.to_f64();
                Meter::Cosine { normal: [x, y] }
            }
        };
        cuts.sort();
        cuts.dedup();
        // Classify each sub-interval at its exact midpoint.
        let mut pieces: Vec<Vec<Piece>> = vec![Vec::new(); o.channels()];
        for w in cuts.windows(2) {
            let m = (&w[0] + &w[1]) / Exact::from_integer(2.into());
            let x = p + &u.scaled(&m);
            if !clear(scene, &[j], &b, &x) {
                continue;
            }
            // The real light path to x and the direction it leaves the apex in.
            let leaves = match src.mirror {
                None => {
                    if !clear(scene, &[j], src.apex, &x) {
                        continue;
                    }
                    &x - src.apex
                }
                Some((mi, _)) => {
                    let Some(q) = mirror_point(scene, src, &x) else {
                        continue;
                    };
                    if !clear(scene, &[mi], src.apex, &q) || !clear(scene, &[mi, j], &q, &x) {
                        continue;
                    }
                    &q - src.apex
                }
            };
            if let Some((from, to)) = src.window {
                if ccw_angle_cmp(from, &leaves, to) != Ordering::Less {
                    continue;
                }
            }
            let omega = &x - &b;
            let (channel, factor) = match o {
                Observer::Point(po) => {
                    if po.definition == Definition::Cosine {
                        if let Some(n) = &po.normal {
                            if dot_sign(n, &omega) != Ordering::Greater {
                                continue;
                            }
                        }
                    }
                    (0, exact_to_f64(&po.sensitivity(&omega)))
                }
                Observer::Camera(c) => match c.pixel_of(&omega) {
                    Some(px) => (px, 1.0),
                    None => continue,
                },
            };
            if factor == 0.0 {
                continue;
            }
            let (s0, s1) = (exact_to_f64(&w[0]), exact_to_f64(&w[1]));
            match pieces[channel].last_mut() {
                Some(last) if last.s1 == s0 && last.factor == factor => last.s1 = s1,
                _ => pieces[channel].push(Piece { s0, s1, factor }),
            }
        }
        let f2 = |q: &Point| {
            let (x, y) = q.to_f64();
            [x, y]
        };
        let pa = &scene.media()[a_medium].properties;
        let pb = &scene.media()[b_medium].properties;
        for (ch, pcs) in pieces.into_iter().enumerate() {
            if pcs.is_empty() {
                continue;
            }
            let term = SingleBounce::new(
                f2(&src.image),
                f2(&b),
                f2(&seg.a),
                f2(&seg.b),
                src.intensity,
                exact_to_f64(k_coef) * scale,
                meter,
                pcs,
            )
            .with_media(
                [exact_to_f64(&pa.index), exact_to_f64(&pb.index)],
                [exact_to_f64(&pa.absorption), exact_to_f64(&pb.absorption)],
                horizon,
            );
            set.channels[first + ch].push(Continuous::new(Some(bounces), term));
        }
    }
    Ok(())
}

/// The single-bounce diffuse terms of every observer channel of `scene` (module docs of
/// [`super`]), with light of path length above `horizon` left out: each Lambertian segment
/// lit directly (bounce count 1), and lit by way of one specular reflector — a mirror or a
/// thin sheet's reflection — through the emitter's image in it (bounce count 2).
///
/// Errors: a leg through media of different properties without a segment that occludes it
/// (a virtual segment between unlike media).
pub fn single_bounce_terms(
    scene: &Scene,
    horizon: Option<f64>,
) -> Result<SingleBounceSet, DiffuseError> {
    let mut set = SingleBounceSet::default();
    let channels: usize = scene.observers().iter().map(|o| o.channels()).sum();
    set.channels = vec![Vec::new(); channels];
    let diffuse: Vec<usize> = (0..scene.segments().len())
        .filter(|&j| scene.segments()[j].material.is_diffuse())
        .collect();
    if diffuse.is_empty() {
        return Ok(set);
    }
    for (ei, e) in scene.emitters().iter().enumerate() {
        let Some((apex, intensity, window)) = point_source(&e.shape, exact_to_f64(&e.energy))
        else {
            set.omitted.push(format!(
                "emitters[{ei}] ({}): a collimated emitter's diffuse bounces are not computed",
                e.name
            ));
            continue;
        };
        let mut sources = vec![Source {
            emitter: ei,
            apex: &apex,
            image: apex.clone(),
            mirror: None,
            intensity,
            window: &window,
        }];
        // Mirror images: every mirror or sheet that reflects on the emitter's side.
        for (m, ms) in scene.segments().iter().enumerate() {
            if !matches!(ms.material, Material::Mirror { .. } | Material::Thin { .. }) {
                continue;
            }
            let side = ms.side(&apex);
            if side == Ordering::Equal {
                continue;
            }
            let Some(c) = ms.material.coefficients(side == Ordering::Greater) else {
                continue;
            };
            if c.reflectance.is_zero() {
                continue;
            }
            sources.push(Source {
                emitter: ei,
                apex: &apex,
                image: reflect_point(&apex, &ms.a, &ms.dir),
                mirror: Some((m, exact_to_f64(&c.reflectance))),
                intensity,
                window: &window,
            });
        }
        for src in &sources {
            for &j in &diffuse {
                source_terms(scene, src, j, horizon, &mut set)?;
            }
        }
    }
    if scene.segments().iter().any(|s| {
        !matches!(
            s.material,
            Material::Virtual | Material::Black | Material::Boundary | Material::Lambertian { .. }
        )
    }) {
        set.omitted.push("chains with a specular event after the diffuse bounce, with two or more specular events before it, or through a sheet's transmission or a refraction, are not computed".into());
    }
    Ok(set)
}
