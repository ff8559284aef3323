//! The single-bounce terms of a scene: for every point or cone emitter, every Lambertian
//! segment and every observer channel, the visible pieces of the segment with exact rational
//! cuts, as [`SingleBounce`] terms.

use super::single::{Meter, Piece, SingleBounce};
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::{contact, dot_sign, line_intersection, Contact, Point};
use crate::plane::material::Material;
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
    /// [`crate::plane::PlaneRender`]), its continuous terms (bounce count 1).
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
/// `skip` and virtual ones).
fn clear(scene: &Scene, skip: usize, from: &Point, x: &Point) -> bool {
    scene.segments().iter().enumerate().all(|(j, s)| {
        j == skip
            || matches!(s.material, Material::Virtual)
            || contact(from, x, &s.a, &s.b) == Contact::Disjoint
    })
}

/// The single-bounce diffuse terms of every observer channel of `scene` (module docs of
/// [`super`]), with light of path length above `horizon` left out.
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
        for &j in &diffuse {
            let seg = &scene.segments()[j];
            let sa = seg.side(&apex);
            if sa == Ordering::Equal {
                continue;
            }
            let a_front = sa == Ordering::Greater;
            let a_medium = if a_front {
                seg.front_medium
            } else {
                seg.back_medium
            };
            let emitter_medium = scene.emitter_media()[ei];
            if scene.media()[a_medium].properties != scene.media()[emitter_medium].properties {
                return Err(DiffuseError::Unsupported {
                    what: format!("emitters[{ei}] and segments[{j}]"),
                    why: "the emitter and the segment's side are in media of different properties; a diffuse leg across a virtual segment between unlike media is not supported".into(),
                });
            }
            let coeff = seg.material.diffuse(a_front).cloned().unwrap_or_else(|| {
                crate::plane::material::Coefficients::new(Exact::zero(), Exact::zero())
            });
            let mut slot = 0usize;
            for (k, o) in scene.observers().iter().enumerate() {
                let first = slot;
                slot += o.channels();
                let b = o.position().clone();
                let sb = seg.side(&b);
                if sb == Ordering::Equal {
                    continue;
                }
                let same = sb == sa;
                let k_coef = if same {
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
                if scene.media()[b_medium].properties
                    != scene.media()[scene.observer_media()[k]].properties
                {
                    return Err(DiffuseError::Unsupported {
                        what: format!("observers[{k}] and segments[{j}]"),
                        why: "the observer and the segment's side are in media of different properties".into(),
                    });
                }
                // The exact cuts.
                let (p, u) = (&seg.a, &seg.dir);
                let mut cuts = vec![Exact::zero(), Exact::one()];
                for (i, s) in scene.segments().iter().enumerate() {
                    if i == j || matches!(s.material, Material::Virtual) {
                        continue;
                    }
                    for c in [&apex, &b] {
                        cut(p, u, c, &(&s.a - c), &mut cuts);
                        cut(p, u, c, &(&s.b - c), &mut cuts);
                    }
                    cut(p, u, &s.a, &(&s.b - &s.a), &mut cuts);
                }
                if let Some((from, to)) = &window {
                    cut(p, u, &apex, from, &mut cuts);
                    cut(p, u, &apex, to, &mut cuts);
                }
                let meter = match o {
                    Observer::Point(po) => {
                        for sec in &po.sectors {
                            cut(p, u, &b, &sec.from, &mut cuts);
                            cut(p, u, &b, &sec.to, &mut cuts);
                        }
                        let normal = po.normal.as_ref().map(|n| {
                            let (x, y) = n.to_f64();
                            [x, y]
                        });
                        if let Some(n) = &po.normal {
                            cut(p, u, &b, &n.perp(), &mut cuts);
                        }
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
                    if !clear(scene, j, &apex, &x) || !clear(scene, j, &b, &x) {
                        continue;
                    }
                    if let Some((from, to)) = &window {
                        if ccw_angle_cmp(from, &(&x - &apex), to) != Ordering::Less {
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
                        f2(&apex),
                        f2(&b),
                        f2(&seg.a),
                        f2(&seg.b),
                        intensity,
                        exact_to_f64(k_coef),
                        meter,
                        pcs,
                    )
                    .with_media(
                        [exact_to_f64(&pa.index), exact_to_f64(&pb.index)],
                        [exact_to_f64(&pa.absorption), exact_to_f64(&pb.absorption)],
                        horizon,
                    );
                    set.channels[first + ch].push(Continuous::new(Some(1), term));
                }
            }
        }
    }
    Ok(set)
}
