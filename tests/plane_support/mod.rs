//! Test-only, independent estimators for 2D scenes: a brute-force `f64` ray tracer that
//! shoots many rays from a point source and counts what crosses a small detector, and an
//! independent segment-intersection test. Written from the physics (REFERENCE §5, §8, §11),
//! sharing nothing with the crate's transport but the validated scene data.

#![allow(dead_code)]

use std::collections::HashMap;
use tprf::plane::{Material, Scene};
use tprf::scalar::exact_to_f64;

type V = (f64, f64);

/// A ray on the stack: origin, direction, energy, segments met, bounces, the segment it
/// left from.
type Ray = (V, V, f64, Vec<usize>, u32, Option<usize>);

fn sub(a: V, b: V) -> V {
    (a.0 - b.0, a.1 - b.1)
}
fn dot(a: V, b: V) -> f64 {
    a.0 * b.0 + a.1 * b.1
}
fn cross(a: V, b: V) -> f64 {
    a.0 * b.1 - a.1 * b.0
}

/// Where two segments cross properly, with both parameters strictly inside (margin `eps`).
pub fn crosses(a: V, b: V, c: V, d: V, eps: f64) -> bool {
    let r = sub(b, a);
    let s = sub(d, c);
    let den = cross(r, s);
    if den.abs() < 1e-300 {
        return false;
    }
    let t = cross(sub(c, a), s) / den;
    let u = cross(sub(c, a), r) / den;
    t > eps && t < 1.0 - eps && u > eps && u < 1.0 - eps
}

struct Seg {
    a: V,
    b: V,
    n: V,
    material: Material,
    n_front: f64,
    n_back: f64,
}

fn fresnel(n1: f64, n2: f64, ci: f64) -> (f64, Option<f64>) {
    let st2 = (n1 / n2).powi(2) * (1.0 - ci * ci);
    if st2 >= 1.0 {
        return (1.0, None);
    }
    let ct = (1.0 - st2).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    ((rs * rs + rp * rp) / 2.0, Some(ct))
}

/// A small cosine-meter detector: a segment of length `eps` centred at `c`, perpendicular to
/// its normal `n`, counting light that crosses it from its front (travelling against `n`).
#[derive(Clone, Copy)]
pub struct Detector {
    pub c: V,
    pub n: V,
    pub eps: f64,
}

/// What the brute force found: per chain (the segments met, in order), the detector reading
/// (deposited energy / eps) and the number of rays that crossed it.
pub struct Counts {
    pub reading: HashMap<Vec<usize>, f64>,
    pub rays: HashMap<Vec<usize>, u64>,
}

/// Shoots `m` rays, stratified in angle, from an isotropic point source of energy `phi` at
/// `src` (in the ambient medium of index `n0`), following mirrors, sheets and dielectrics
/// (splitting into reflected and transmitted rays with their weights) up to `depth` scatterings.
/// Rays whose chain has passed on less than 10⁻⁴ of their energy are dropped (so only chains
/// with Π < 10⁻⁴ are missed).
pub fn brute_force(scene: &Scene, src: V, phi: f64, m: usize, det: Detector, depth: u32) -> Counts {
    let segs: Vec<Seg> = scene
        .segments()
        .iter()
        .map(|s| {
            let a = s.a.to_f64();
            let b = s.b.to_f64();
            let d = sub(b, a);
            let len = dot(d, d).sqrt();
            Seg {
                a,
                b,
                n: (-d.1 / len, d.0 / len),
                material: s.material.clone(),
                n_front: exact_to_f64(&scene.media()[s.front_medium].properties.index),
                n_back: exact_to_f64(&scene.media()[s.back_medium].properties.index),
            }
        })
        .collect();
    let nlen = dot(det.n, det.n).sqrt();
    let dn = (det.n.0 / nlen, det.n.1 / nlen);
    let tangent = (-dn.1, dn.0);
    let p0 = (
        det.c.0 - tangent.0 * det.eps / 2.0,
        det.c.1 - tangent.1 * det.eps / 2.0,
    );
    let p1 = (
        det.c.0 + tangent.0 * det.eps / 2.0,
        det.c.1 + tangent.1 * det.eps / 2.0,
    );
    let mut counts = Counts {
        reading: HashMap::new(),
        rays: HashMap::new(),
    };
    let w0 = phi / m as f64;
    let mut stack: Vec<Ray> = Vec::new();
    for j in 0..m {
        let phi_j = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / m as f64;
        stack.push((src, (phi_j.cos(), phi_j.sin()), w0, Vec::new(), 0, None));
        while let Some((o, d, w, chain, k, from)) = stack.pop() {
            if w < 1e-4 * w0 {
                continue;
            }
            // Nearest segment.
            let mut best: Option<(f64, usize)> = None;
            for (i, s) in segs.iter().enumerate() {
                if Some(i) == from {
                    continue;
                }
                let sd = sub(s.b, s.a);
                let den = cross(d, sd);
                if den.abs() < 1e-300 {
                    continue;
                }
                let t = cross(sub(s.a, o), sd) / den;
                let v = cross(sub(s.a, o), d) / den;
                if t > 1e-12 && (0.0..=1.0).contains(&v) && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i));
                }
            }
            let t_hit = best.map_or(1e30, |b| b.0);
            // The detector, before the hit.
            let dd = sub(p1, p0);
            let den = cross(d, dd);
            if den.abs() > 1e-300 && dot(d, dn) < 0.0 {
                let t = cross(sub(p0, o), dd) / den;
                let v = cross(sub(p0, o), d) / den;
                if t > 0.0 && t < t_hit && (0.0..=1.0).contains(&v) {
                    *counts.reading.entry(chain.clone()).or_insert(0.0) += w / det.eps;
                    *counts.rays.entry(chain.clone()).or_insert(0) += 1;
                }
            }
            let Some((t, i)) = best else { continue };
            let s = &segs[i];
            let x = (o.0 + t * d.0, o.1 + t * d.1);
            let c = dot(d, s.n);
            let front = c < 0.0;
            let ci = c.abs();
            let refl = (d.0 - 2.0 * c * s.n.0, d.1 - 2.0 * c * s.n.1);
            let mut ch = chain.clone();
            ch.push(i);
            let scatters = !matches!(s.material, Material::Virtual);
            let k2 = k + scatters as u32;
            if k2 > depth {
                continue;
            }
            match &s.material {
                Material::Mirror {
                    from_front,
                    from_back,
                } => {
                    let r = exact_to_f64(if front { from_front } else { from_back });
                    stack.push((x, refl, w * r, ch, k2, Some(i)));
                }
                Material::Thin {
                    from_front,
                    from_back,
                } => {
                    let cf = if front { from_front } else { from_back };
                    stack.push((
                        x,
                        refl,
                        w * exact_to_f64(&cf.reflectance),
                        ch.clone(),
                        k2,
                        Some(i),
                    ));
                    stack.push((x, d, w * exact_to_f64(&cf.transmittance), ch, k2, Some(i)));
                }
                Material::Virtual => stack.push((x, d, w, ch, k2, Some(i))),
                Material::Dielectric => {
                    let (n1, n2) = if front {
                        (s.n_front, s.n_back)
                    } else {
                        (s.n_back, s.n_front)
                    };
                    let (r, ct) = fresnel(n1, n2, ci);
                    stack.push((x, refl, w * r, ch.clone(), k2, Some(i)));
                    if let Some(ct) = ct {
                        let eta = n1 / n2;
                        let m = if c < 0.0 { s.n } else { (-s.n.0, -s.n.1) };
                        let kk = eta * ci - ct;
                        let td = (eta * d.0 + kk * m.0, eta * d.1 + kk * m.1);
                        stack.push((x, td, w * (1.0 - r), ch, k2, Some(i)));
                    }
                }
                _ => {}
            }
        }
    }
    counts
}

/// What [`brute_ledger`] found: the energy that left the world, that was absorbed, and that
/// was still in flight when a ray's next scattering would pass the bounce limit.
#[derive(Debug, Clone, Copy, Default)]
pub struct BruteLedger {
    pub escaped: f64,
    pub absorbed: f64,
    pub in_flight: f64,
}

/// An independent ledger of a point source's energy `phi` at `src`: `m` rays, stratified in
/// angle (midpoint rule), each split at every mirror, sheet and dielectric into its reflected
/// and transmitted parts (unpolarised Fresnel, Snell, total internal reflection) with no
/// energy threshold. A ray part that meets nothing escapes; the part of a ray whose next
/// scattering would be number `depth + 1` is in flight (the crate's bounce limit holds such
/// beams back with the energy they carry on); black segments and the unreflected part at a
/// mirror or sheet are absorbed. Clear media only.
pub fn brute_ledger(scene: &Scene, src: V, phi: f64, m: usize, depth: u32) -> BruteLedger {
    let segs: Vec<Seg> = scene
        .segments()
        .iter()
        .map(|s| {
            let a = s.a.to_f64();
            let b = s.b.to_f64();
            let d = sub(b, a);
            let len = dot(d, d).sqrt();
            Seg {
                a,
                b,
                n: (-d.1 / len, d.0 / len),
                material: s.material.clone(),
                n_front: exact_to_f64(&scene.media()[s.front_medium].properties.index),
                n_back: exact_to_f64(&scene.media()[s.back_medium].properties.index),
            }
        })
        .collect();
    let mut out = BruteLedger::default();
    let w0 = phi / m as f64;
    // Origin, direction, energy, bounces, the segment left from.
    let mut stack: Vec<(V, V, f64, u32, Option<usize>)> = Vec::new();
    for j in 0..m {
        let phi_j = 2.0 * std::f64::consts::PI * (j as f64 + 0.5) / m as f64;
        stack.push((src, (phi_j.cos(), phi_j.sin()), w0, 0, None));
        while let Some((o, d, w, k, from)) = stack.pop() {
            let mut best: Option<(f64, usize)> = None;
            for (i, s) in segs.iter().enumerate() {
                if Some(i) == from {
                    continue;
                }
                let sd = sub(s.b, s.a);
                let den = cross(d, sd);
                if den.abs() < 1e-300 {
                    continue;
                }
                let t = cross(sub(s.a, o), sd) / den;
                let v = cross(sub(s.a, o), d) / den;
                if t > 1e-12 && (0.0..=1.0).contains(&v) && best.is_none_or(|(bt, _)| t < bt) {
                    best = Some((t, i));
                }
            }
            let Some((t, i)) = best else {
                out.escaped += w;
                continue;
            };
            let s = &segs[i];
            let x = (o.0 + t * d.0, o.1 + t * d.1);
            let c = dot(d, s.n);
            let front = c < 0.0;
            let ci = c.abs();
            let refl = (d.0 - 2.0 * c * s.n.0, d.1 - 2.0 * c * s.n.1);
            let k2 = k + !matches!(s.material, Material::Virtual) as u32;
            // (direction, fraction) of the parts carried on.
            let mut parts: Vec<(V, f64)> = Vec::new();
            match &s.material {
                Material::Mirror {
                    from_front,
                    from_back,
                } => parts.push((
                    refl,
                    exact_to_f64(if front { from_front } else { from_back }),
                )),
                Material::Thin {
                    from_front,
                    from_back,
                } => {
                    let cf = if front { from_front } else { from_back };
                    parts.push((refl, exact_to_f64(&cf.reflectance)));
                    parts.push((d, exact_to_f64(&cf.transmittance)));
                }
                Material::Virtual => parts.push((d, 1.0)),
                Material::Dielectric => {
                    let (n1, n2) = if front {
                        (s.n_front, s.n_back)
                    } else {
                        (s.n_back, s.n_front)
                    };
                    let (r, ct) = fresnel(n1, n2, ci);
                    parts.push((refl, r));
                    if let Some(ct) = ct {
                        let eta = n1 / n2;
                        let mm = if c < 0.0 { s.n } else { (-s.n.0, -s.n.1) };
                        let kk = eta * ci - ct;
                        parts.push(((eta * d.0 + kk * mm.0, eta * d.1 + kk * mm.1), 1.0 - r));
                    }
                }
                Material::Boundary => {
                    out.escaped += w;
                    continue;
                }
                _ => {}
            }
            let carried: f64 = parts.iter().map(|p| p.1).sum();
            out.absorbed += w * (1.0 - carried);
            for (dir, f) in parts {
                if k2 > depth {
                    out.in_flight += w * f;
                } else {
                    stack.push((x, dir, w * f, k2, Some(i)));
                }
            }
        }
    }
    out
}
