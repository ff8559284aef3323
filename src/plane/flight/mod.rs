//! Light in flight: where every wavefront of a rendered scene is at a time t.
//!
//! The wavefronts are the beams' fronts (the seed's "piece-of-circle wavefronts"): a beam's
//! rays, at time t, are at optical distance t from the emitter along their chains. For a
//! mirror chain that is an arc around the virtual source; through refraction, a curve. Each
//! recorded leg of the beam tree ([`BeamTree`]) is sampled across its rays, and where the
//! front lies on the leg (between leaving its window and reaching the segment it meets) its
//! points are joined into polylines, each point carrying the energy density there
//! (energy per unit length of front: flux·Π/w, the irradiance a fluence meter would read).
//!
//! **Diffuse fronts** ([`diffuse_wavefronts`]): light scattered once by a Lambertian segment
//! is not a beam. Every lit point s re-emits at time n·|a − s| (a the emitter), so at time t
//! the scattered light lies on the circles around every lit s of radius t/n − |a − s|; its
//! front is their envelope. On the envelope the outgoing direction u keeps the incoming
//! tangential component (dT/ds = u·τ̂), so inside a lit run the envelope point of s is s
//! advanced by t/n − |a − s| along the *specular* direction (reflection to the source's
//! side with albedo ρ; straight on through a diffuse transmitter with τ): Huygens' mirror
//! front, a circle around the image source. At each end e of a lit run (the segment's end or
//! a shadow's edge) the envelope continues as an arc of the circle around e, from e's
//! specular direction to the grazing direction beyond the end. Behind the front the light
//! fills the region until the last lit point's circle: the flatland single bounce is a
//! density, not a Dirac (REFERENCE §5).
//!
//! A diffuse front's `density` is the energy per unit length that crosses a point in the
//! first `shell` of optical path after the front passes (the time integral of the fluence
//! over [t_front, t_front + shell]), in the same units as the specular fronts' density. On
//! the mirror-like part the fluence has the 1/√(t − t_front) onset of the Fermat point,
//! h ≈ C/√(t − t_front) with
//!
//! C = k·I·cos θ / √(2·n·r_a·r_b·(r_a + r_b))
//!
//! (k = ρ or τ, I the source intensity per radian, θ the incidence angle, r_a = |a − s|,
//! r_b = |s − x|; from h = g(s*)·√(2/L''(s*)) with L'' = n·cos²θ·(1/r_a + 1/r_b) per unit
//! length), so the shell holds 2C√shell; on the end arcs the fluence jumps to
//! g/|dL/dℓ| and the shell holds that times `shell`.
//!
//! **Later diffuse bounces** ([`DiffuseArrivals`]): the k-bounce diffuse front is the
//! envelope of the circles around every point x that (k − 1)-bounce light reaches, of
//! radius t/n − A_k(x), A_k(x) the earliest arrival there; A_1 on exact lit intervals, A_2
//! in closed form, A_3 by samples and golden-section search (see [`DiffuseArrivals`]). Its
//! fronts show where the light is; they carry no density.

use super::arrival::chain_factor;
use super::chain::{step, trace, Event, EventKind};
use super::energy::WorldBox;
use super::render::BeamTree;
use super::scene::Scene;
use crate::scalar::exact_to_f64;

mod diffuse;
pub use diffuse::{diffuse_wavefronts, onset_coefficient, DiffuseArrivals, EarliestArrival};

/// A piece of wavefront: points along it and the energy density at each.
#[derive(Debug, Clone, PartialEq)]
pub struct Front {
    /// Its points, in order across the beam.
    pub points: Vec<(f64, f64)>,
    /// The energy density (per unit length of front) at each point; `NaN` on diffuse
    /// fronts after two or more bounces (not computed).
    pub density: Vec<f64>,
    /// The bounce count of the beam it belongs to.
    pub bounces: u32,
    /// Whether it is a diffuse front ([`diffuse_wavefronts`]) rather than a beam's.
    pub diffuse: bool,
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
            diffuse: false,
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
