//! An independent 2D Monte Carlo transient path tracer (REFERENCE §11), to cross-check the
//! deterministic solvers and to render what they do not.
//!
//! It shares nothing with the beam tracer or the diffuse solver but the scene description:
//! its own `f64` ray–segment intersection, its own Fresnel, its own sampling.
//!
//! - **Emission.** An emitter is picked with probability proportional to its energy; every
//!   path starts with the total energy Φ. A point source samples φ uniformly on [0, 2π), a
//!   cone uniformly in its window, a collimated beam a uniform point of its source segment.
//! - **Scattering.** A mirror or thin sheet multiplies the weight by R + T and picks
//!   reflection with probability R/(R + T); a dielectric picks reflection with the
//!   unpolarised Fresnel probability (total internal reflection: always) and refracts by
//!   Snell otherwise; a Lambertian segment multiplies by ρ + τ, picks the side with
//!   probability ρ/(ρ + τ), and samples the direction with sin θ uniform on [−1, 1] (pdf
//!   cos θ/2: cosine-weighted in flatland). Black segments absorb, boundaries let it leave,
//!   virtual segments pass it on (changing the medium). Media absorb e^{−μd}; the time is
//!   Σ n·d. Paths stop after `max_bounces` scattering events.
//! - **Estimators.** Light reaching a point observer or camera pinhole directly from the
//!   emitter, or from a Lambertian vertex, is scored by next-event estimation (deterministic
//!   for the emitter; e·(k/2)·cos θx·W(ω)/r from a vertex x, if unoccluded). Light whose last
//!   event was specular cannot hit a point: it is scored by a small detector of width
//!   `detector` around the observer (a track-length disc of radius `detector`/2 for fluence,
//!   a crossing segment for cosine meters and camera apertures, which deposits e/width), a
//!   bias of order width².
//! - **Histograms** in the shared bins (`start_opl`, `bin_width_opl`, `bins`), per channel and
//!   per bounce count, with per-bin standard errors over the paths. Paths run in fixed-size
//!   chunks, each with its own generator seeded from (`seed`, chunk), so the result does not
//!   depend on the thread count.

use crate::plane::emitter::EmitterShape;
use crate::plane::material::Material;
use crate::plane::observer::{Definition, Observer};
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;
use crate::sensor::Bins;
use crate::Exact;
use num_traits::Zero;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;
use std::f64::consts::PI;

/// How to run the Monte Carlo tracer.
#[derive(Debug, Clone, PartialEq)]
pub struct McOptions {
    /// The number of paths.
    pub paths: u64,
    /// The seed.
    pub seed: u64,
    /// The most scattering events a path has.
    pub max_bounces: u32,
    /// The detector width for specular paths (module docs); `0` leaves them out.
    pub detector: f64,
    /// The time bins.
    pub bins: Bins,
}

/// Why a Monte Carlo run cannot start.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{field}: {value}: {why}")]
pub struct McError {
    /// The field.
    pub field: &'static str,
    /// Its value.
    pub value: String,
    /// Why it is wrong.
    pub why: &'static str,
}

/// One channel's histograms: the mean per bin and its standard error, in all and per bounce
/// count.
#[derive(Debug, Clone, PartialEq)]
pub struct McChannel {
    /// The observer's name.
    pub observer: String,
    /// The camera pixel, if any.
    pub pixel: Option<usize>,
    /// The estimated energy per bin.
    pub mean: Vec<f64>,
    /// Its standard error.
    pub std_error: Vec<f64>,
    /// Per bounce count k = 0..=max_bounces, the mean per bin.
    pub layers: Vec<Vec<f64>>,
    /// Per bounce count, the standard error per bin.
    pub layer_std_error: Vec<Vec<f64>>,
}

/// The result of a Monte Carlo run.
#[derive(Debug, Clone, PartialEq)]
pub struct McResult {
    /// One per observer channel (observer by observer, pixel by pixel).
    pub channels: Vec<McChannel>,
    /// The paths traced.
    pub paths: u64,
}

const CHUNK: u64 = 4096;

#[derive(Clone, Copy)]
struct Seg {
    a: [f64; 2],
    d: [f64; 2],
    /// Unit front normal.
    n: [f64; 2],
}

struct World<'a> {
    scene: &'a Scene,
    segs: Vec<Seg>,
    index: Vec<f64>,
    absorption: Vec<f64>,
    /// Per channel: (observer index, pixel).
    channels: Vec<(usize, Option<usize>)>,
    start: f64,
    width: f64,
    bins: usize,
    layers: usize,
    detector: f64,
}

fn dot(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

fn cross(a: [f64; 2], b: [f64; 2]) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}

fn f2(p: &crate::plane::Point) -> [f64; 2] {
    let (x, y) = p.to_f64();
    [x, y]
}

impl World<'_> {
    /// The first segment the ray o + t·d (t > `eps`, |d| = 1) meets, other than `skip`:
    /// (segment, t, front side hit).
    fn hit(&self, o: [f64; 2], d: [f64; 2], skip: Option<usize>) -> Option<(usize, f64, bool)> {
        let mut best: Option<(usize, f64, bool)> = None;
        for (i, s) in self.segs.iter().enumerate() {
            if Some(i) == skip {
                continue;
            }
            let den = cross(d, s.d);
            if den == 0.0 {
                continue;
            }
            let w = [s.a[0] - o[0], s.a[1] - o[1]];
            let t = cross(w, s.d) / den;
            let u = cross(w, d) / den;
            if t > 1e-12 && (0.0..=1.0).contains(&u) && best.is_none_or(|b| t < b.1) {
                best = Some((i, t, dot(d, s.n) < 0.0));
            }
        }
        best
    }

    /// Whether the open path from `o` to `p` meets no segment that is not virtual (other than
    /// `skip`).
    fn visible(&self, o: [f64; 2], p: [f64; 2], skip: Option<usize>) -> bool {
        let v = [p[0] - o[0], p[1] - o[1]];
        let r = v[0].hypot(v[1]);
        let d = [v[0] / r, v[1] / r];
        let mut o = o;
        let mut skip = skip;
        let mut left = r;
        loop {
            match self.hit(o, d, skip) {
                Some((i, t, _)) if t < left => {
                    if !matches!(self.scene.segments()[i].material, Material::Virtual) {
                        return false;
                    }
                    o = [o[0] + t * d[0], o[1] + t * d[1]];
                    left -= t;
                    skip = Some(i);
                }
                _ => return true,
            }
        }
    }

    fn bin(&self, t: f64) -> Option<usize> {
        let k = ((t - self.start) / self.width).floor();
        (k >= 0.0 && k < self.bins as f64).then_some(k as usize)
    }

    /// Next-event estimation from `x` (energy per radian `per_radian` towards the observer
    /// already times the source's angular factor) at path time `t0` in medium `medium`.
    #[allow(clippy::too_many_arguments)]
    fn connect(
        &self,
        x: [f64; 2],
        skip: Option<usize>,
        per_radian: impl Fn([f64; 2]) -> f64,
        t0: f64,
        medium: usize,
        bounces: usize,
        out: &mut Vec<(usize, usize, usize, f64)>,
    ) {
        for (c, &(k, pixel)) in self.channels.iter().enumerate() {
            if self.scene.observer_media()[k] != medium {
                continue;
            }
            let o = &self.scene.observers()[k];
            let b = f2(o.position());
            let v = [x[0] - b[0], x[1] - b[1]];
            let r = v[0].hypot(v[1]);
            if r == 0.0 {
                continue;
            }
            let omega = [v[0] / r, v[1] / r];
            let w = match o {
                Observer::Point(po) => {
                    let n = po.normal.as_ref().map(f2);
                    let cos = n.map(|n| dot(n, omega) / n[0].hypot(n[1]));
                    let base = match (po.definition, cos) {
                        (Definition::Cosine, Some(c)) => c.max(0.0),
                        (Definition::TwoSided, Some(c)) => c.abs(),
                        _ => 1.0,
                    };
                    if base == 0.0 {
                        continue;
                    }
                    let om = crate::plane::Point::from_f64(v[0], v[1]);
                    let sens = om.map_or(0.0, |om| exact_to_f64(&po.sensitivity(&om)));
                    base * sens
                }
                Observer::Camera(cam) => {
                    let Some(om) = crate::plane::Point::from_f64(v[0], v[1]) else {
                        continue;
                    };
                    if cam.pixel_of(&om) != pixel {
                        continue;
                    }
                    let l = f2(&cam.look);
                    (dot(l, omega) / l[0].hypot(l[1])).max(0.0)
                }
            };
            if w == 0.0 || !self.visible(x, b, skip) {
                continue;
            }
            let value =
                per_radian([-omega[0], -omega[1]]) * w / r * (-self.absorption[medium] * r).exp();
            let t = t0 + self.index[medium] * r;
            if let Some(bin) = self.bin(t) {
                out.push((c, bin, bounces, value));
            }
        }
    }

    /// Scores a specular-origin flight from `o` along `d` over length `len` on the
    /// detectors (module docs).
    #[allow(clippy::too_many_arguments)]
    fn detect(
        &self,
        o: [f64; 2],
        d: [f64; 2],
        len: f64,
        e: f64,
        t0: f64,
        medium: usize,
        bounces: usize,
        out: &mut Vec<(usize, usize, usize, f64)>,
    ) {
        let h = 0.5 * self.detector;
        for (c, &(k, pixel)) in self.channels.iter().enumerate() {
            if self.scene.observer_media()[k] != medium {
                continue;
            }
            let ob = &self.scene.observers()[k];
            let b = f2(ob.position());
            let w = [b[0] - o[0], b[1] - o[1]];
            let along = dot(w, d);
            let normal = match ob {
                Observer::Point(po) => match (po.definition, &po.normal) {
                    (Definition::Fluence, _) | (_, None) => None,
                    (_, Some(n)) => Some(f2(n)),
                },
                Observer::Camera(cam) => Some(f2(&cam.look)),
            };
            match normal {
                None => {
                    // Track length in the disc of radius h around b.
                    let perp = cross(d, w);
                    if perp.abs() >= h {
                        continue;
                    }
                    let half = (h * h - perp * perp).sqrt();
                    let (t1, t2) = ((along - half).max(0.0), (along + half).min(len));
                    if t2 <= t1 {
                        continue;
                    }
                    let atten = (-self.absorption[medium] * 0.5 * (t1 + t2)).exp();
                    let value = e * atten * (t2 - t1) / (PI * h * h);
                    let t = t0 + self.index[medium] * along;
                    let omega = [-d[0], -d[1]];
                    let sens = match ob {
                        Observer::Point(po) => crate::plane::Point::from_f64(omega[0], omega[1])
                            .map_or(0.0, |om| exact_to_f64(&po.sensitivity(&om))),
                        Observer::Camera(_) => 1.0,
                    };
                    if let Some(bin) = self.bin(t) {
                        out.push((c, bin, bounces, value * sens));
                    }
                }
                Some(n) => {
                    let nl = n[0].hypot(n[1]);
                    let n = [n[0] / nl, n[1] / nl];
                    // The detector segment through b, perpendicular to n, of width 2h; light
                    // counts when it crosses it from the front (moving against n), or from
                    // either side for a two-sided meter.
                    let dn = dot(d, n);
                    let two =
                        matches!(ob, Observer::Point(po) if po.definition == Definition::TwoSided);
                    if dn == 0.0 || (!two && dn > 0.0) {
                        continue;
                    }
                    let t = dot(w, n) / dn;
                    if !(t > 0.0 && t <= len) {
                        continue;
                    }
                    let p = [o[0] + t * d[0], o[1] + t * d[1]];
                    let off = cross(n, [p[0] - b[0], p[1] - b[1]]);
                    if off.abs() > h {
                        continue;
                    }
                    let omega = [-d[0], -d[1]];
                    let sens = match ob {
                        Observer::Point(po) => crate::plane::Point::from_f64(omega[0], omega[1])
                            .map_or(0.0, |om| exact_to_f64(&po.sensitivity(&om))),
                        Observer::Camera(cam) => {
                            match crate::plane::Point::from_f64(omega[0], omega[1]) {
                                Some(om) if cam.pixel_of(&om) == pixel => 1.0,
                                _ => 0.0,
                            }
                        }
                    };
                    let value = e * (-self.absorption[medium] * t).exp() * sens / self.detector;
                    if let Some(bin) = self.bin(t0 + self.index[medium] * t) {
                        out.push((c, bin, bounces, value));
                    }
                }
            }
        }
    }
}

/// Unpolarised Fresnel reflectance from index n1 into n2 at |cos θi| = ci (1 under total
/// internal reflection).
fn fresnel(n1: f64, n2: f64, ci: f64) -> (f64, f64) {
    let si2 = (1.0 - ci * ci).max(0.0);
    let st2 = (n1 / n2).powi(2) * si2;
    if st2 >= 1.0 {
        return (1.0, 0.0);
    }
    let ct = (1.0 - st2).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    (0.5 * (rs * rs + rp * rp), ct)
}

/// Traces `opts.paths` paths through `scene` (module docs).
///
/// Errors: no paths, no bins or a bin width that is not positive, a negative or non-finite
/// detector width.
///
/// # Example
/// A point source and a fluence observer: only the direct light, I/r, scored by next-event
/// estimation — exactly, with zero standard error.
/// ```
/// use tprf::plane::*;
/// use tprf::plane::montecarlo::{trace, McOptions};
/// let scene = SceneSpec::new("direct")
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(2, 0))))
///     .build().unwrap();
/// let bins: tprf::sensor::Bins = "0,1,4".parse().unwrap();
/// let r = trace(&scene, &McOptions { paths: 100, seed: 1, max_bounces: 3, detector: 0.0, bins }).unwrap();
/// let want = 1.0 / (2.0 * std::f64::consts::PI) / 2.0;
/// assert!((r.channels[0].mean[2] - want).abs() < 1e-15);
/// assert_eq!(r.channels[0].std_error[2], 0.0);
/// ```
pub fn trace(scene: &Scene, opts: &McOptions) -> Result<McResult, McError> {
    if opts.paths == 0 {
        return Err(McError {
            field: "paths",
            value: "0".into(),
            why: "at least one path is needed",
        });
    }
    if !(opts.detector.is_finite() && opts.detector >= 0.0) {
        return Err(McError {
            field: "detector",
            value: opts.detector.to_string(),
            why: "the detector width must be finite and ≥ 0",
        });
    }
    let (start, width, bins) = (
        opts.bins.start_f64(),
        opts.bins.width_f64(),
        opts.bins.count(),
    );
    if width.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) || bins == 0 {
        return Err(McError {
            field: "bins",
            value: format!("{start},{width},{bins}"),
            why: "the bins need a positive width and a count ≥ 1",
        });
    }
    let segs = scene
        .segments()
        .iter()
        .map(|s| {
            let a = f2(&s.a);
            let b = f2(&s.b);
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = d[0].hypot(d[1]);
            Seg {
                a,
                d,
                n: [-d[1] / len, d[0] / len],
            }
        })
        .collect();
    let mut channels = Vec::new();
    for (k, o) in scene.observers().iter().enumerate() {
        match o {
            Observer::Point(_) => channels.push((k, None)),
            Observer::Camera(c) => channels.extend((0..c.pixels).map(|p| (k, Some(p)))),
        }
    }
    let world = World {
        scene,
        segs,
        index: scene
            .media()
            .iter()
            .map(|m| exact_to_f64(&m.properties.index))
            .collect(),
        absorption: scene
            .media()
            .iter()
            .map(|m| exact_to_f64(&m.properties.absorption))
            .collect(),
        channels,
        start,
        width,
        bins,
        layers: opts.max_bounces as usize + 1,
        detector: opts.detector,
    };
    let energies: Vec<f64> = scene
        .emitters()
        .iter()
        .map(|e| exact_to_f64(&e.energy))
        .collect();
    let total: f64 = energies.iter().sum();
    let nch = world.channels.len();
    let cells = nch * bins * world.layers;
    let chunks = opts.paths.div_ceil(CHUNK);
    // Per chunk: Σx and Σx² per (channel, bin, layer) and per (channel, bin).
    let sums = (0..chunks)
        .into_par_iter()
        .map(|ci| {
            let mut rng = StdRng::seed_from_u64(opts.seed ^ ci.wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let n = CHUNK.min(opts.paths - ci * CHUNK);
            let mut s1 = vec![0.0; cells];
            let mut s2 = vec![0.0; cells];
            let mut t1 = vec![0.0; nch * bins];
            let mut t2 = vec![0.0; nch * bins];
            let mut out = Vec::new();
            let mut merged: Vec<((usize, usize, usize), f64)> = Vec::new();
            for _ in 0..n {
                out.clear();
                path(
                    &world,
                    scene,
                    &energies,
                    total,
                    opts.max_bounces,
                    &mut rng,
                    &mut out,
                );
                // One path's total per cell (its scores in one cell add before squaring).
                merged.clear();
                for &(c, b, l, v) in &out {
                    match merged.iter_mut().find(|(key, _)| *key == (c, b, l)) {
                        Some((_, x)) => *x += v,
                        None => merged.push(((c, b, l), v)),
                    }
                }
                for &((c, b, l), v) in &merged {
                    let i = (c * bins + b) * world.layers + l;
                    s1[i] += v;
                    s2[i] += v * v;
                }
                let mut per_bin: Vec<((usize, usize), f64)> = Vec::new();
                for &((c, b, _), v) in &merged {
                    match per_bin.iter_mut().find(|(key, _)| *key == (c, b)) {
                        Some((_, x)) => *x += v,
                        None => per_bin.push(((c, b), v)),
                    }
                }
                for ((c, b), v) in per_bin {
                    t1[c * bins + b] += v;
                    t2[c * bins + b] += v * v;
                }
            }
            (s1, s2, t1, t2)
        })
        .reduce(
            || {
                (
                    vec![0.0; cells],
                    vec![0.0; cells],
                    vec![0.0; nch * bins],
                    vec![0.0; nch * bins],
                )
            },
            |mut a, b| {
                for (x, y) in a.0.iter_mut().zip(&b.0) {
                    *x += y;
                }
                for (x, y) in a.1.iter_mut().zip(&b.1) {
                    *x += y;
                }
                for (x, y) in a.2.iter_mut().zip(&b.2) {
                    *x += y;
                }
                for (x, y) in a.3.iter_mut().zip(&b.3) {
                    *x += y;
                }
                a
            },
        );
    let n = opts.paths as f64;
    // The sample variance; a difference q/n − m² within the rounding of its two terms
    // (8ε·m²: every path scored the same) is zero.
    let stat = |s: f64, q: f64| {
        let m = s / n;
        let raw = q / n - m * m;
        let var = if n > 1.0 && raw > 8.0 * f64::EPSILON * m * m {
            raw * n / (n - 1.0)
        } else {
            0.0
        };
        (m, (var / n).sqrt())
    };
    let mut out = Vec::with_capacity(nch);
    for (c, &(k, pixel)) in world.channels.iter().enumerate() {
        let mut mean = vec![0.0; bins];
        let mut se = vec![0.0; bins];
        let mut layers = vec![vec![0.0; bins]; world.layers];
        let mut lse = vec![vec![0.0; bins]; world.layers];
        for b in 0..bins {
            let (m, e) = stat(sums.2[c * bins + b], sums.3[c * bins + b]);
            mean[b] = m;
            se[b] = e;
            for l in 0..world.layers {
                let i = (c * bins + b) * world.layers + l;
                let (m, e) = stat(sums.0[i], sums.1[i]);
                layers[l][b] = m;
                lse[l][b] = e;
            }
        }
        let name = scene.observers()[k].name();
        out.push(McChannel {
            observer: if name.is_empty() {
                format!("o{k}")
            } else {
                name.to_string()
            },
            pixel,
            mean,
            std_error: se,
            layers,
            layer_std_error: lse,
        });
    }
    Ok(McResult {
        channels: out,
        paths: opts.paths,
    })
}

/// One path: its scores (channel, bin, bounces, value).
fn path(
    world: &World,
    scene: &Scene,
    energies: &[f64],
    total: f64,
    max_bounces: u32,
    rng: &mut StdRng,
    out: &mut Vec<(usize, usize, usize, f64)>,
) {
    if total <= 0.0 {
        return;
    }
    // Pick the emitter.
    let mut u = rng.random::<f64>() * total;
    let mut ei = energies.len() - 1;
    for (i, &e) in energies.iter().enumerate() {
        if u < e {
            ei = i;
            break;
        }
        u -= e;
    }
    let em = &scene.emitters()[ei];
    let mut medium = scene.emitter_media()[ei];
    // The direct light by next-event estimation from the source (deterministic), and the
    // first ray.
    let (mut o, mut d) = match &em.shape {
        EmitterShape::Point { position } => {
            let a = f2(position);
            // Scored on every path that picked this emitter (probability Φᵢ/Φ): the total
            // energy Φ over 2π makes its expectation Φᵢ/2π.
            let e_i = total / (2.0 * PI);
            world.connect(a, None, |_| e_i, 0.0, medium, 0, out);
            let phi = rng.random::<f64>() * 2.0 * PI;
            (a, [phi.cos(), phi.sin()])
        }
        EmitterShape::Cone { position, from, to } => {
            let a = f2(position);
            let (f, t) = (f2(from), f2(to));
            let f0 = f[1].atan2(f[0]);
            let mut span = cross(f, t).atan2(dot(f, t));
            if span <= 0.0 {
                span += 2.0 * PI;
            }
            let e_i = total / span;
            world.connect(
                a,
                None,
                |dir| {
                    let ang = cross(f, dir).atan2(dot(f, dir));
                    let ang = if ang < 0.0 { ang + 2.0 * PI } else { ang };
                    if ang < span {
                        e_i
                    } else {
                        0.0
                    }
                },
                0.0,
                medium,
                0,
                out,
            );
            let phi = f0 + rng.random::<f64>() * span;
            (a, [phi.cos(), phi.sin()])
        }
        EmitterShape::Collimated {
            from,
            to,
            direction,
        } => {
            let (f, t) = (f2(from), f2(to));
            let v = rng.random::<f64>();
            let dir = f2(direction);
            let l = dir[0].hypot(dir[1]);
            (
                [f[0] + v * (t[0] - f[0]), f[1] + v * (t[1] - f[1])],
                [dir[0] / l, dir[1] / l],
            )
        }
    };
    let mut e = total;
    let mut time = 0.0;
    let mut skip: Option<usize> = None;
    let mut bounces = 0u32;
    let mut specular_origin = false;
    loop {
        let hit = world.hit(o, d, skip);
        let len = hit.map_or(f64::INFINITY, |h| h.1);
        if specular_origin && world.detector > 0.0 && (bounces as usize) < world.layers {
            world.detect(o, d, len, e, time, medium, bounces as usize, out);
        }
        let Some((si, t, front)) = hit else { return };
        e *= (-world.absorption[medium] * t).exp();
        time += world.index[medium] * t;
        let x = [o[0] + t * d[0], o[1] + t * d[1]];
        let seg = &scene.segments()[si];
        let s = world.segs[si];
        // Normal pointing back to where the light came from.
        let n_in = if front { s.n } else { [-s.n[0], -s.n[1]] };
        let other = if front {
            seg.back_medium
        } else {
            seg.front_medium
        };
        let ci = -dot(d, s.n);
        let reflect = |d: [f64; 2]| {
            let k = 2.0 * dot(d, s.n);
            [d[0] - k * s.n[0], d[1] - k * s.n[1]]
        };
        match &seg.material {
            Material::Virtual => {
                o = x;
                skip = Some(si);
                medium = other;
                continue;
            }
            Material::Boundary | Material::Black => return,
            _ => {}
        }
        if bounces >= max_bounces {
            return;
        }
        bounces += 1;
        match &seg.material {
            Material::Mirror { .. } | Material::Thin { .. } => {
                let c = seg.material.coefficients(front).unwrap_or_else(|| {
                    crate::plane::material::Coefficients::new(Exact::zero(), Exact::zero())
                });
                let (r, tr) = (exact_to_f64(&c.reflectance), exact_to_f64(&c.transmittance));
                if r + tr <= 0.0 {
                    return;
                }
                e *= r + tr;
                if rng.random::<f64>() * (r + tr) < r {
                    d = reflect(d);
                } else {
                    medium = other;
                }
                specular_origin = true;
            }
            Material::Dielectric => {
                let (n1, n2) = (world.index[medium], world.index[other]);
                let (r, ct) = fresnel(n1, n2, ci.abs());
                if rng.random::<f64>() < r {
                    d = reflect(d);
                } else {
                    // Snell: the tangential part scales by n1/n2.
                    let eta = n1 / n2;
                    let nn = [-n_in[0], -n_in[1]];
                    let cos_i = dot(d, nn);
                    let tx = [d[0] - cos_i * nn[0], d[1] - cos_i * nn[1]];
                    d = [eta * tx[0] + ct * nn[0], eta * tx[1] + ct * nn[1]];
                    let l = d[0].hypot(d[1]);
                    d = [d[0] / l, d[1] / l];
                    medium = other;
                }
                specular_origin = true;
            }
            Material::Lambertian { .. } => {
                let c = seg.material.diffuse(front).cloned().unwrap_or_else(|| {
                    crate::plane::material::Coefficients::new(Exact::zero(), Exact::zero())
                });
                let (rho, tau) = (exact_to_f64(&c.reflectance), exact_to_f64(&c.transmittance));
                // Next-event estimation from the vertex, to the observers on either side.
                for (k, side_n, side_medium) in
                    [(rho, n_in, medium), (tau, [-n_in[0], -n_in[1]], other)]
                {
                    if k > 0.0 {
                        world.connect(
                            x,
                            Some(si),
                            |dir| {
                                let cx = dot(dir, side_n);
                                if cx > 0.0 {
                                    e * 0.5 * k * cx
                                } else {
                                    0.0
                                }
                            },
                            time,
                            side_medium,
                            bounces as usize,
                            out,
                        );
                    }
                }
                if rho + tau <= 0.0 {
                    return;
                }
                e *= rho + tau;
                let (side_n, side_medium) = if rng.random::<f64>() * (rho + tau) < rho {
                    (n_in, medium)
                } else {
                    ([-n_in[0], -n_in[1]], other)
                };
                medium = side_medium;
                // sin θ uniform on [−1, 1].
                let sn = 2.0 * rng.random::<f64>() - 1.0;
                let cs = (1.0 - sn * sn).max(0.0).sqrt();
                let tang = [-side_n[1], side_n[0]];
                d = [cs * side_n[0] + sn * tang[0], cs * side_n[1] + sn * tang[1]];
                specular_origin = false;
            }
            _ => return,
        }
        o = x;
        skip = Some(si);
    }
}
