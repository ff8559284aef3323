//! Light in flight: where every wavefront of a rendered scene is at a time t.
//!
//! The wavefronts are the beams' fronts (the seed's "piece-of-circle wavefronts"): a beam's
//! rays, at time t, are at optical distance t from the emitter along their chains. For a
//! mirror chain that is an arc around the virtual source; through refraction, a curve. Each
//! recorded leg of the beam tree ([`BeamTree`]) is sampled across its rays, and where the
//! front lies on the leg (between leaving its window and reaching the segment it meets) its
//! points are joined into polylines, each point carrying the energy density there
//! (energy per unit length of front: flux·Π/w, the irradiance a fluence meter would read).

use super::arrival::chain_factor;
use super::chain::{step, trace, Event, EventKind};
use super::energy::WorldBox;
use super::render::BeamTree;
use super::scene::Scene;
use crate::scalar::exact_to_f64;

/// A piece of wavefront: points along it and the energy density at each.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// Its points, in order across the beam.
    pub points: Vec<(f64, f64)>,
    /// The energy density (per unit length of front) at each point.
    pub density: Vec<f64>,
    /// The bounce count of the beam it belongs to.
    pub bounces: u32,
}

/// Every wavefront of the recorded beam tree at time `t`, sampling each leg with `samples`
/// rays (at least 2).
///
/// # Example
/// ```
/// use tprf::plane::*;
/// let scene = SceneSpec::new("free")
///     .segment(SegmentSpec::new("wall", Point::new_i(-10, 5), Point::new_i(10, 5), Material::Black))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .build().unwrap();
/// let r = render(&scene, &RenderOptions::new(tprf::Budget::new()).with_tree(100)).unwrap();
/// let fronts = flight::wavefronts(&scene, r.tree.as_ref().unwrap(), 2.0, 16);
/// // A circle of radius 2 around the source (it has not reached the wall yet).
/// let p = fronts[0].points[3];
/// assert!(((p.0 * p.0 + p.1 * p.1).sqrt() - 2.0).abs() < 1e-12);
/// ```
pub fn wavefronts(scene: &Scene, tree: &BeamTree, t: f64, samples: usize) -> Vec<Front> {
    let world = WorldBox::of(scene);
    let samples = samples.max(2);
    let mut out = Vec::new();
    for leg in &tree.legs {
        let mut current = Front {
            points: Vec::new(),
            density: Vec::new(),
            bounces: leg.bounces,
        };
        for j in 0..=samples {
            let u = leg.lo + (leg.hi - leg.lo) * j as f64 / samples as f64;
            match point_at(
                scene,
                &world,
                &leg.launch,
                &leg.events,
                leg.hit,
                leg.medium,
                u,
                t,
            ) {
                Some((p, d)) => {
                    current.points.push(p);
                    current.density.push(d);
                }
                None => {
                    if current.points.len() >= 2 {
                        out.push(current.clone());
                    }
                    current.points.clear();
                    current.density.clear();
                }
            }
        }
        if current.points.len() >= 2 {
            out.push(current);
        }
    }
    out
}

/// Where ray `u` of a leg is at time `t`, if it is on that leg then, with the energy density.
#[allow(clippy::too_many_arguments)]
fn point_at(
    scene: &Scene,
    world: &WorldBox,
    launch: &super::chain::Launch,
    events: &[Event],
    hit: Option<usize>,
    medium: usize,
    u: f64,
    t: f64,
) -> Option<((f64, f64), f64)> {
    let r = trace(scene, launch, events, &u)?;
    let props = &scene.media()[medium].properties;
    let n = exact_to_f64(&props.index);
    let len = match hit {
        Some(seg) => {
            let front = {
                let s = &scene.segments()[seg];
                let (nx, ny) = s.normal.to_f64();
                r.dx * nx + r.dy * ny < 0.0
            };
            let mut r1 = r.clone();
            step(
                scene,
                &mut r1,
                &Event {
                    seg,
                    kind: EventKind::Pass,
                    from_front: front,
                    medium_before: medium,
                    medium_after: medium,
                },
            )?;
            r1.legs.last()?.1
        }
        None => world.exit((r.ox, r.oy), (r.dx, r.dy)),
    };
    let s = (t - r.optical) / n;
    if !(s >= 0.0 && s < len) {
        return None;
    }
    let w = r.w + s * r.sigma;
    let mu = exact_to_f64(&props.absorption);
    let mut f = launch.flux_per_u(u) * chain_factor(scene, events, &r);
    if mu > 0.0 {
        f *= (-mu * s).exp();
    }
    let density = if w > 0.0 { f / w } else { f64::INFINITY };
    Some(((r.ox + s * r.dx, r.oy + s * r.dy), density))
}
