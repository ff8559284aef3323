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

/// The onset coefficient C of the single-bounce fluence at a point of a diffuse mirror-like
/// front (module docs): h(t) ≈ C/√(t − t_front) just behind the front, for diffuse
/// coefficient `k`, source intensity `intensity` per radian, incidence cosine `cos`, legs
/// `ra` and `rb` and refractive index `n`.
///
/// # Example
/// Source 1 above a Lambertian floor (ρ = 1/2), the front point 1 above the floor at normal
/// incidence: r_a = r_b = 1, so C = (1/2)·I/√(2·1·1·2) = I/4.
/// ```
/// let c = tprf::plane::flight::onset_coefficient(0.5, 1.0, 1.0, 1.0, 1.0, 1.0);
/// assert!((c - 0.25).abs() < 1e-15);
/// ```
pub fn onset_coefficient(k: f64, intensity: f64, cos: f64, ra: f64, rb: f64, n: f64) -> f64 {
    k * intensity * cos / (2.0 * n * ra * rb * (ra + rb)).sqrt()
}

/// A point emitter's apex, intensity per radian and window (`None`: every direction); `None`
/// for collimated emitters.
type Apex = ((f64, f64), f64, Option<((f64, f64), (f64, f64))>);

fn apex_of(e: &super::Emitter) -> Option<Apex> {
    use super::EmitterShape;
    let energy = exact_to_f64(&e.energy);
    match &e.shape {
        EmitterShape::Point { position } => Some((
            position.to_f64(),
            energy / (2.0 * std::f64::consts::PI),
            None,
        )),
        EmitterShape::Cone { position, from, to } => {
            let (a, b) = (from.to_f64(), to.to_f64());
            let mut angle = (a.0 * b.1 - a.1 * b.0).atan2(a.0 * b.0 + a.1 * b.1);
            if angle <= 0.0 {
                angle += 2.0 * std::f64::consts::PI;
            }
            Some((position.to_f64(), energy / angle, Some((a, b))))
        }
        EmitterShape::Collimated { .. } => None,
    }
}

/// Whether direction `v` lies in the counter-clockwise window from `a` to `b`.
fn in_window(v: (f64, f64), (a, b): ((f64, f64), (f64, f64))) -> bool {
    let ang = |p: (f64, f64)| {
        let x = (a.0 * p.1 - a.1 * p.0).atan2(a.0 * p.0 + a.1 * p.1);
        if x < 0.0 {
            x + 2.0 * std::f64::consts::PI
        } else {
            x
        }
    };
    let w = ang(b);
    let w = if w == 0.0 {
        2.0 * std::f64::consts::PI
    } else {
        w
    };
    ang(v) <= w
}

/// Whether the open segment from `p` to `q` crosses no segment of the scene that is not
/// virtual, other than `skip` (an `f64` test, for drawing).
fn clear(scene: &Scene, p: (f64, f64), q: (f64, f64), skip: usize) -> bool {
    let d = (q.0 - p.0, q.1 - p.1);
    for (i, s) in scene.segments().iter().enumerate() {
        if i == skip || matches!(s.material, super::Material::Virtual) {
            continue;
        }
        let (a, b) = (s.a.to_f64(), s.b.to_f64());
        let e = (b.0 - a.0, b.1 - a.1);
        let den = d.0 * e.1 - d.1 * e.0;
        if den == 0.0 {
            continue;
        }
        let w = (a.0 - p.0, a.1 - p.1);
        let t = (w.0 * e.1 - w.1 * e.0) / den;
        let u = (w.0 * d.1 - w.1 * d.0) / den;
        if t > 1e-9 && t < 1.0 - 1e-9 && (0.0..=1.0).contains(&u) {
            return false;
        }
    }
    true
}

/// One lit sample of a Lambertian segment: its point, leg from the source, unit incoming
/// direction and incidence cosine.
#[derive(Clone, Copy)]
struct Lit {
    x: (f64, f64),
    ra: f64,
    v: (f64, f64),
    cos: f64,
}

/// The diffuse wavefronts at time `t` (optical path length) of light scattered once by the
/// scene's Lambertian segments, straight from each point or cone emitter (module docs):
/// the mirror-like envelope of every lit run of `samples` (at least 2) sample points per
/// segment, and the arcs around each run's ends, with the energy density of the first
/// `shell` of optical path behind the front. Fronts are cut where the scattered light is
/// occluded or leaves the scene's box.
///
/// The lit runs are found at sample resolution (a shadow's edge is placed to 1/`samples`
/// of the segment); emitter and segment are taken in the emitter's medium (index n), other
/// media are not crossed. Light reaching a Lambertian segment through mirrors, and second
/// and later diffuse bounces, have no fronts here.
///
/// # Example
/// A point source 1 above a long Lambertian floor: at t = 3 the reflected front is the
/// circle of radius 3 around the image source (0, −1), above the floor.
/// ```
/// use tprf::plane::*;
/// let scene = SceneSpec::new("floor")
///     .segment(SegmentSpec::new("floor", Point::new_i(10, 0), Point::new_i(-10, 0), Material::lambertian(tprf::scalar::ratio(1, 2))))
///     .emitter(Emitter::point("e", Point::new_i(0, 1)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(0, 5))))
///     .build().unwrap();
/// let fronts = flight::diffuse_wavefronts(&scene, 3.0, 200, 0.1);
/// assert!(!fronts.is_empty() && fronts.iter().all(|f| f.diffuse));
/// for f in fronts.iter().filter(|f| f.points.len() > 30) {
///     for &(x, y) in &f.points {
///         assert!(y >= 0.0 && ((x * x + (y + 1.0) * (y + 1.0)).sqrt() - 3.0).abs() < 1e-9);
///     }
/// }
/// ```
pub fn diffuse_wavefronts(scene: &Scene, t: f64, samples: usize, shell: f64) -> Vec<Front> {
    let world = WorldBox::of(scene);
    let inside = |p: (f64, f64)| {
        let m = 1e-9 * (1.0 + (world.max.0 - world.min.0).abs() + (world.max.1 - world.min.1));
        p.0 >= world.min.0 - m
            && p.0 <= world.max.0 + m
            && p.1 >= world.min.1 - m
            && p.1 <= world.max.1 + m
    };
    let samples = samples.max(2);
    let shell = if shell.is_finite() && shell > 0.0 {
        shell
    } else {
        0.0
    };
    let mut out = Vec::new();
    for (ei, e) in scene.emitters().iter().enumerate() {
        let Some((a, intensity, window)) = apex_of(e) else {
            continue;
        };
        let medium = scene.emitter_media()[ei];
        let n = exact_to_f64(&scene.media()[medium].properties.index);
        let reach = t / n;
        for (j, seg) in scene.segments().iter().enumerate() {
            let (p0, p1) = (seg.a.to_f64(), seg.b.to_f64());
            let d = (p1.0 - p0.0, p1.1 - p0.1);
            let len = d.0.hypot(d.1);
            if len == 0.0 {
                continue;
            }
            let tau = (d.0 / len, d.1 / len);
            let normal = (-tau.1, tau.0);
            let side = (a.0 - p0.0) * normal.0 + (a.1 - p0.1) * normal.1;
            if side == 0.0 {
                continue;
            }
            let Some(c) = seg.material.diffuse(side > 0.0) else {
                continue;
            };
            let toward = if side > 0.0 {
                normal
            } else {
                (-normal.0, -normal.1)
            };
            // The lit samples, in runs.
            let mut runs: Vec<Vec<Lit>> = Vec::new();
            let mut run: Vec<Lit> = Vec::new();
            for i in 0..=samples {
                let s = i as f64 / samples as f64;
                let x = (p0.0 + s * d.0, p0.1 + s * d.1);
                let r = (x.0 - a.0, x.1 - a.1);
                let ra = r.0.hypot(r.1);
                let lit =
                    ra > 0.0 && window.is_none_or(|w| in_window(r, w)) && clear(scene, a, x, j);
                if lit {
                    let v = (r.0 / ra, r.1 / ra);
                    let cos = (v.0 * normal.0 + v.1 * normal.1).abs();
                    run.push(Lit { x, ra, v, cos });
                } else if !run.is_empty() {
                    runs.push(std::mem::take(&mut run));
                }
            }
            runs.push(run);
            // A run of one sample is lit only at a point (e.g. a corner seen past the
            // shared vertex of its neighbour): no light there.
            runs.retain(|r| r.len() >= 2);
            for (k, transmit) in [
                (exact_to_f64(&c.reflectance), false),
                (exact_to_f64(&c.transmittance), true),
            ] {
                if k <= 0.0 {
                    continue;
                }
                // The side the scattered light leaves to, and the specular direction.
                let out_side = if transmit {
                    (-toward.0, -toward.1)
                } else {
                    toward
                };
                let specular = |l: &Lit| {
                    if transmit {
                        l.v
                    } else {
                        let vn = l.v.0 * normal.0 + l.v.1 * normal.1;
                        (l.v.0 - 2.0 * vn * normal.0, l.v.1 - 2.0 * vn * normal.1)
                    }
                };
                let mut push = |f: &mut Front, y: Option<((f64, f64), f64)>| match y {
                    Some((p, dens)) => {
                        f.points.push(p);
                        f.density.push(dens);
                    }
                    None => {
                        if f.points.len() >= 2 {
                            out.push(f.clone());
                        }
                        f.points.clear();
                        f.density.clear();
                    }
                };
                let empty = Front {
                    points: Vec::new(),
                    density: Vec::new(),
                    bounces: 1,
                    diffuse: true,
                };
                for run in &runs {
                    // The mirror-like envelope across the run.
                    let mut f = empty.clone();
                    for l in run {
                        let rb = reach - l.ra;
                        let u = specular(l);
                        let y = (l.x.0 + rb * u.0, l.x.1 + rb * u.1);
                        let ok = rb > 0.0 && inside(y) && clear(scene, l.x, y, j);
                        let dens = 2.0
                            * onset_coefficient(k, intensity, l.cos, l.ra, rb, n)
                            * shell.sqrt();
                        push(&mut f, ok.then_some((y, dens)));
                    }
                    push(&mut f, None);
                    // The arcs around the run's ends, from the specular direction to the
                    // grazing direction beyond the end.
                    let ends = [(run[0], (-tau.0, -tau.1)), (run[run.len() - 1], tau)];
                    for (l, out_tau) in ends {
                        let rb = reach - l.ra;
                        if rb <= 0.0 {
                            continue;
                        }
                        let u = specular(&l);
                        let along = u.0 * out_tau.0 + u.1 * out_tau.1;
                        let across = u.0 * out_side.0 + u.1 * out_side.1;
                        let psi0 = across.atan2(along);
                        if psi0.is_nan() || psi0 <= 0.0 {
                            continue;
                        }
                        let steps = 32;
                        let mut f = empty.clone();
                        for q in 0..=steps {
                            let psi = psi0 * (1.0 - q as f64 / steps as f64);
                            let w = (
                                psi.cos() * out_tau.0 + psi.sin() * out_side.0,
                                psi.cos() * out_tau.1 + psi.sin() * out_side.1,
                            );
                            let y = (l.x.0 + rb * w.0, l.x.1 + rb * w.1);
                            let ok = inside(y) && clear(scene, l.x, y, j);
                            let dens = if q == 0 {
                                2.0 * onset_coefficient(k, intensity, l.cos, l.ra, rb, n)
                                    * shell.sqrt()
                            } else {
                                // g per unit length over |dL/dℓ| (module docs), times the shell.
                                let cos_out = psi.sin();
                                let g = 0.5 * k * intensity * l.cos / l.ra * cos_out / rb;
                                let slope = (l.v.0 * out_tau.0 + l.v.1 * out_tau.1)
                                    - (w.0 * out_tau.0 + w.1 * out_tau.1);
                                g / (n * slope.abs()) * shell
                            };
                            push(&mut f, ok.then_some((y, dens)));
                        }
                        push(&mut f, None);
                    }
                }
            }
        }
    }
    out
}
