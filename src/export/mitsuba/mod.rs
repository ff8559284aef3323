//! A 1D world as a mitransient (transient Mitsuba 3) scene, with the exact histogram that a
//! render of it converges to.
//!
//! A layered 1D world is exactly a 3D stack of infinite slabs seen at normal incidence: every
//! interface becomes a large plane z = position, the emitter a planar area light, the observer
//! an orthographic camera looking along the axis. With specular-only surfaces a camera ray
//! never leaves the axis, so the camera sees exactly the 1D paths, at their optical path
//! lengths, with their 1D weights (the scale factor is 1: a pixel reads radiance, the area
//! light emits radiance E·s for an emitter energy E and an observer sensitivity s).
//!
//! | 1D | 3D (Mitsuba 3 plugins) |
//! |---|---|
//! | `partial` (R, T) | `mask` (opacity 1 − T: straight transmission T) around `twosided` `blendbsdf` (weight R/(1 − T)) of a perfect mirror (`conductor`, material `none`) and a delta absorber (`conductor` with reflectance 0); a different R from each side gives a front and a back BSDF |
//! | `fresnel` | `dielectric` with `int_ior` = the index on the left, `ext_ior` = on the right (the plane's normal points right) |
//! | `boundary` | a black `diffuse` plane (S = 0) |
//! | `virtual`, a Fresnel or partial interface that does nothing | no geometry |
//! | emitter | a `rectangle` with an `area` emitter facing the emission direction, with a black BSDF (or a `null` one when light must cross it: an observer or a reflector behind it) |
//! | observer | an `orthographic` camera at the observer looking towards the side it reads, its near clip compensated so that rays start at the observer |
//!
//! Every scattering event is *analog*: a BSDF picks reflection, transmission or absorption with
//! the 1D probabilities and weight 1 (mixing a delta lobe with a smooth one, as a
//! `blendbsdf` of a mirror and a black `diffuse` would, loses about 10% to MIS weights, so the
//! absorber is a delta lobe). Russian roulette is off (`rr_depth` = `max_depth`) and
//! `max_depth` is large enough that no path ending inside the histogram is truncated. So each
//! camera sample adds either 0 or exactly the [`MitsubaScene::sample_weight`] C to one bin, and
//! after N samples bin b has mean μ_b (the exact expectation) and variance μ_b (C − μ_b) / N:
//! the Monte Carlo variance the Python `tprf.mitsuba.compare` tests against.
//!
//! What cannot be exported is refused with an [`ExportError`] naming the field: absorbing
//! media (`transient_path` has no participating media), index changes across non-Fresnel
//! interfaces (Mitsuba changes the index only at a dielectric), an observer or emitter in a
//! medium of index ≠ 1 (`transient_path` starts a path at index 1), several emitters, an
//! emitter sending light both ways or at t ≠ 0, an observer reading both directions, a partial
//! interface whose transmittance differs by side, and impulses within float32 reach of a bin
//! edge.
//!
//! # Example
//! ```
//! use tprf::export::mitsuba::{MitsubaOptions, MitsubaScene};
//! let world = tprf::io::parse_world(r#"{
//!   "interfaces": [ {"position": -1, "type": "virtual"},
//!                   {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}} ],
//!   "emitters": [ {"position": 0, "to_right": 1} ],
//!   "observers": [ {"name": "o", "position": "1/4", "from_right": 1} ]
//! }"#)?;
//! // Light leaves the emitter at 0, reflects at 1 and reaches the observer at t = 7/4.
//! let bins = "1.5,0.5,2".parse()?;
//! let s = MitsubaScene::new(&world, bins, &MitsubaOptions::default())?;
//! assert_eq!(s.expected, vec![tprf::parse_exact("1/2")?, tprf::parse_exact("0")?]);
//! assert!(s.to_xml().contains(r#"<integrator type="transient_path" id="integrator">"#));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use crate::line::{render, InterfaceKind, ScatteringKernel, World};
use crate::scalar::{exact_to_f64, format_exact, Exact};
use crate::sensor::{Bins, Envelope, Sensor};
use crate::transport::{Budget, Stop, StopReason};
use num_traits::{One, Signed, ToPrimitive, Zero};
use plugin::xml_escape;
use serde_json::Value as Json;
use std::fmt::Write as _;

mod plugin;
pub use plugin::{Plugin, TransformOp, Value};

#[cfg(test)]
mod tests;

/// The default sample count of the exported sampler.
pub const DEFAULT_SPP: u32 = 1024;

/// The default film size: `DEFAULT_PIXELS` × `DEFAULT_PIXELS`.
pub const DEFAULT_PIXELS: u32 = 8;

/// The largest `max_depth` an export derives by itself.
pub const MAX_DEPTH_CAP: u32 = 100_000;

/// What to export and how.
#[derive(Debug, Clone, PartialEq)]
pub struct MitsubaOptions {
    /// The observer to turn into the camera (default: the world's first).
    pub observer: Option<String>,
    /// The sampler's sample count per pixel.
    pub spp: u32,
    /// The film is `pixels` × `pixels` (all pixels see the same histogram; more pixels are
    /// more independent samples per render call).
    pub pixels: u32,
    /// The integrator's `max_depth`; `None` derives the smallest that truncates no path
    /// ending inside the histogram. A smaller value is refused.
    pub max_depth: Option<u32>,
    /// The event budget of the exact render.
    pub max_events: u64,
}

impl Default for MitsubaOptions {
    fn default() -> Self {
        MitsubaOptions {
            observer: None,
            spp: DEFAULT_SPP,
            pixels: DEFAULT_PIXELS,
            max_depth: None,
            max_events: Budget::new().max_events,
        }
    }
}

/// Why a world cannot be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// Part of the world has no exact counterpart in the exported scene.
    #[error("{field} = {value}: {why}")]
    Unsupported {
        /// The field, e.g. `media[1].transmittance`.
        field: String,
        /// Its value.
        value: String,
        /// Why it cannot be exported, and what to do instead.
        why: String,
    },
    /// An impulse so close to a bin edge that float32 path lengths may put it in either bin.
    #[error("bins: the impulse at t = {time} lies {distance} from the bin edge {edge}, closer than {margin}; mitransient's float32 path lengths and ray offsets can put it in either bin. Move start_opl by a fraction of bin_width_opl (for example by half a bin)")]
    EdgeImpulse {
        /// The impulse's time.
        time: String,
        /// Its distance to the edge.
        distance: String,
        /// The edge.
        edge: String,
        /// The margin required.
        margin: String,
    },
    /// The exact render or its histogram failed.
    #[error("the exact histogram: {0}")]
    Render(String),
    /// The exact render stopped before the end of the histogram.
    #[error("the exact render stopped ({reason}) before the end of the bins at {end}; raise max_events (now {max_events})")]
    Incomplete {
        /// Why it stopped.
        reason: String,
        /// The end of the histogram.
        end: String,
        /// The event budget.
        max_events: u64,
    },
}

/// A world exported for mitransient: the scene, and the exact histogram it converges to.
#[derive(Debug, Clone, PartialEq)]
pub struct MitsubaScene {
    /// The scene (category `scene`): integrator, sensor, the emitter plane and one plane per
    /// interface that does something.
    pub scene: Plugin,
    /// The world's name.
    pub world: String,
    /// The observer that became the camera.
    pub observer: String,
    /// The histogram: bin i covers [start + i·w, start + (i + 1)·w) in optical path length.
    pub bins: Bins,
    /// The sampler's sample count per pixel.
    pub spp: u32,
    /// The film is `pixels` × `pixels`.
    pub pixels: u32,
    /// The integrator's `max_depth` (and `rr_depth`: no Russian roulette).
    pub max_depth: u32,
    /// What one camera sample adds to the bin it lands in (the area light's radiance E·s):
    /// bin b after N samples has variance μ_b (C − μ_b) / N.
    pub sample_weight: Exact,
    /// The exact expected value of every bin (what mitransient converges to).
    pub expected: Vec<Exact>,
    /// How many impulses of the exact train fall inside the histogram.
    pub impulses: usize,
    /// How the exact render stopped (at the end of the bins).
    pub stop: Stop,
    /// One line per element of the world: what it became in the scene.
    pub mapping: Vec<String>,
}

fn unsupported(
    field: impl Into<String>,
    value: impl Into<String>,
    why: impl Into<String>,
) -> ExportError {
    ExportError::Unsupported {
        field: field.into(),
        value: value.into(),
        why: why.into(),
    }
}

fn f(x: &Exact) -> f64 {
    exact_to_f64(x)
}

fn black() -> Plugin {
    Plugin::new("bsdf", "diffuse").float("reflectance", 0.0)
}

/// A delta lobe that absorbs everything (a mirror of reflectance 0): mixed with a mirror in a
/// `blendbsdf`, both lobes are delta, so the MIS weights stay 1.
fn delta_black() -> Plugin {
    Plugin::new("bsdf", "conductor")
        .with("material", Value::String("none".into()))
        .float("specular_reflectance", 0.0)
}

fn mirror() -> Plugin {
    Plugin::new("bsdf", "conductor").with("material", Value::String("none".into()))
}

/// Reflects with probability `w`, absorbs otherwise, weight 1 (front side only).
fn reflector(w: &Exact) -> Plugin {
    if w.is_zero() {
        delta_black()
    } else if w.is_one() {
        mirror()
    } else {
        Plugin::new("bsdf", "blendbsdf")
            .float("weight", f(w))
            .object("bsdf_0", delta_black())
            .object("bsdf_1", mirror())
    }
}

fn plane(z: f64, half: f64, facing_left: bool, bsdf: Plugin) -> Plugin {
    let mut ops = vec![TransformOp::Scale([half, half, 1.0])];
    if facing_left {
        ops.push(TransformOp::Rotate {
            axis: [1.0, 0.0, 0.0],
            angle: 180.0,
        });
    }
    ops.push(TransformOp::Translate([0.0, 0.0, z]));
    Plugin::new("shape", "rectangle")
        .with("to_world", Value::Transform(ops))
        .object("bsdf", bsdf)
}

impl MitsubaScene {
    /// Exports `world` with the histogram `bins` (module docs for what is supported).
    pub fn new(
        world: &World,
        bins: Bins,
        options: &MitsubaOptions,
    ) -> Result<MitsubaScene, ExportError> {
        let spec = world.spec();
        let n = spec.interfaces.len();
        let index_left = |i: usize| -> &Exact {
            if i == 0 {
                &spec.exterior_index
            } else {
                &world.media()[i - 1].index
            }
        };
        let index_right = |i: usize| -> &Exact {
            if i + 1 == n {
                &spec.exterior_index
            } else {
                &world.media()[i].index
            }
        };
        if options.spp == 0 {
            return Err(unsupported(
                "spp",
                "0",
                "a render needs at least one sample",
            ));
        }
        if options.pixels == 0 {
            return Err(unsupported(
                "pixels",
                "0",
                "the film needs at least one pixel",
            ));
        }

        // The observer: the camera.
        let observers = world.observers();
        let oi = match &options.observer {
            None if observers.is_empty() => {
                return Err(unsupported(
                    "observers",
                    "[]",
                    "the world has no observer to turn into the camera",
                ))
            }
            None => 0,
            Some(name) => observers
                .iter()
                .position(|o| &o.name == name)
                .ok_or_else(|| {
                    unsupported(
                        "observer",
                        name.clone(),
                        format!(
                            "no such observer; the world has {}",
                            observers
                                .iter()
                                .map(|o| o.name.as_str())
                                .collect::<Vec<_>>()
                                .join(", ")
                        ),
                    )
                })?,
        };
        let obs = &observers[oi];
        let of = format!("observers[{oi}]");
        let (looks_right, sensitivity) = match (obs.from_left.is_zero(), obs.from_right.is_zero()) {
            (true, false) => (true, obs.from_right.clone()),
            (false, true) => (false, obs.from_left.clone()),
            (true, true) => {
                return Err(unsupported(
                    format!("{of}.from_left, {of}.from_right"),
                    "0, 0",
                    "the observer reads nothing",
                ))
            }
            (false, false) => {
                return Err(unsupported(
                    format!("{of}.from_left, {of}.from_right"),
                    format!(
                        "{}, {}",
                        format_exact(&obs.from_left),
                        format_exact(&obs.from_right)
                    ),
                    "a camera looks one way: set one sensitivity to 0 (export each direction separately and add the histograms)",
                ))
            }
        };

        // The emitter: one, one-way, at t = 0.
        let emitters = world.emitters();
        if emitters.len() != 1 {
            return Err(unsupported(
                "emitters",
                format!("{} emitters", emitters.len()),
                "the export supports exactly one emitter (a planar area light)",
            ));
        }
        let em = &emitters[0];
        if !em.start_time.is_zero() {
            return Err(unsupported(
                "emitters[0].start_time",
                format_exact(&em.start_time),
                "mitransient's lights all emit at t = 0",
            ));
        }
        let (emits_right, energy) = match (em.to_left.is_zero(), em.to_right.is_zero()) {
            (true, false) => (true, em.to_right.clone()),
            (false, true) => (false, em.to_left.clone()),
            (true, true) => {
                return Err(unsupported(
                    "emitters[0].to_left, emitters[0].to_right",
                    "0, 0",
                    "the emitter sends nothing",
                ))
            }
            (false, false) => {
                return Err(unsupported(
                    "emitters[0].to_left, emitters[0].to_right",
                    format!(
                        "{}, {}",
                        format_exact(&em.to_left),
                        format_exact(&em.to_right)
                    ),
                    "an area light emits from one face: send light one way (export each direction separately and add the histograms)",
                ))
            }
        };

        // Media: clear, and index 1 where paths start and end.
        for (j, m) in world.media().iter().enumerate() {
            if !m.transmittance.is_one() {
                return Err(unsupported(
                    format!("media[{j}].transmittance"),
                    format_exact(&m.transmittance),
                    "mitransient's transient_path has no participating media; only clear media (transmittance 1) can be exported",
                ));
            }
        }
        let index_at = |x: &Exact| -> Exact {
            world
                .medium_at(x)
                .map(|j| world.media()[j].index.clone())
                .unwrap_or_else(Exact::one)
        };
        for (field, x) in [
            (format!("{of}.position"), &obs.position),
            ("emitters[0].position".to_string(), &em.position),
        ] {
            let idx = index_at(x);
            if !idx.is_one() {
                return Err(unsupported(
                    field,
                    format_exact(x),
                    format!(
                        "it lies in a medium of index {}; transient_path starts every path at index 1 (and radiance changes by n² across interfaces), so the camera and the light must be in cells of index 1",
                        format_exact(&idx)
                    ),
                ));
            }
        }

        // Interfaces: one plane per interface that does something.
        let extent = spec
            .interfaces
            .iter()
            .map(|i| f(&i.position).abs())
            .fold(f(&em.position).abs().max(f(&obs.position).abs()), f64::max);
        let half = 100.0 * (1.0 + extent);
        let mut mapping = Vec::new();
        let mut shapes: Vec<(String, Exact, Plugin)> = Vec::new();
        for (i, (iface, kernel)) in spec.interfaces.iter().zip(world.kernels()).enumerate() {
            let field = format!("interfaces[{i}]");
            let z = f(&iface.position);
            let inner = i > 0 && i + 1 < n;
            match (&iface.kind, kernel) {
                (InterfaceKind::Virtual, _) | (_, ScatteringKernel::Identity) => {
                    if inner && index_left(i) != index_right(i) {
                        return Err(unsupported(
                            field,
                            format!(
                                "virtual between indices {} and {}",
                                format_exact(index_left(i)),
                                format_exact(index_right(i))
                            ),
                            "in Mitsuba only a dielectric changes the index; make it a fresnel interface or give both media the same index",
                        ));
                    }
                    mapping.push(format!("{field} (virtual) → no geometry"));
                }
                (InterfaceKind::Boundary, _) | (_, ScatteringKernel::Escape) => {
                    shapes.push((
                        format!("interface_{i}"),
                        iface.position.clone(),
                        plane(z, half, false, black()),
                    ));
                    mapping.push(format!(
                        "{field} (boundary, S = 0) → black diffuse plane at z = {z}"
                    ));
                }
                (InterfaceKind::Fresnel, _) => {
                    let (nl, nr) = (index_left(i), index_right(i));
                    if nl == nr {
                        mapping.push(format!(
                            "{field} (fresnel between equal indices {}: R = 0) → no geometry",
                            format_exact(nl)
                        ));
                    } else {
                        let bsdf = Plugin::new("bsdf", "dielectric")
                            .float("int_ior", f(nl))
                            .float("ext_ior", f(nr));
                        shapes.push((
                            format!("interface_{i}"),
                            iface.position.clone(),
                            plane(z, half, false, bsdf),
                        ));
                        mapping.push(format!(
                            "{field} (fresnel, index {} | {}) → dielectric plane at z = {z} (int_ior {}, ext_ior {})",
                            format_exact(nl),
                            format_exact(nr),
                            f(nl),
                            f(nr)
                        ));
                    }
                }
                (InterfaceKind::Partial { .. }, ScatteringKernel::Scatter(sides)) => {
                    let (from_left, from_right) = (&sides.minus, &sides.plus);
                    if inner && index_left(i) != index_right(i) {
                        return Err(unsupported(
                            field,
                            format!(
                                "partial between indices {} and {}",
                                format_exact(index_left(i)),
                                format_exact(index_right(i))
                            ),
                            "in Mitsuba only a dielectric changes the index, so the optical path in the next cell would be wrong; give both media the same index",
                        ));
                    }
                    if from_left.transmittance != from_right.transmittance {
                        return Err(unsupported(
                            format!("{field}.from_right.transmittance"),
                            format_exact(&from_right.transmittance),
                            format!(
                                "it differs from from_left.transmittance = {}; the straight transmission is a mask whose opacity is the same from both sides",
                                format_exact(&from_left.transmittance)
                            ),
                        ));
                    }
                    let t = &from_left.transmittance;
                    let (rl, rr) = (&from_left.reflectance, &from_right.reflectance);
                    if rl.is_zero() && rr.is_zero() && t.is_one() {
                        mapping.push(format!("{field} (partial, R = 0, T = 1) → no geometry"));
                        continue;
                    }
                    let opaque = Exact::one() - t.clone();
                    // The plane's normal points right: its front faces light that arrives
                    // from the right (travelling left), its back faces light from the left.
                    let (wf, wb) = if opaque.is_zero() {
                        (Exact::zero(), Exact::zero())
                    } else {
                        (rr.clone() / opaque.clone(), rl.clone() / opaque.clone())
                    };
                    let mut sided = Plugin::new("bsdf", "twosided").object("bsdf", reflector(&wf));
                    if wf != wb {
                        sided = sided.object("bsdf_back", reflector(&wb));
                    }
                    let bsdf = if t.is_zero() {
                        sided
                    } else {
                        Plugin::new("bsdf", "mask")
                            .float("opacity", f(&opaque))
                            .object("bsdf", sided)
                    };
                    shapes.push((
                        format!("interface_{i}"),
                        iface.position.clone(),
                        plane(z, half, false, bsdf),
                    ));
                    mapping.push(format!(
                        "{field} (partial, R = {} from the left, {} from the right, T = {}) → plane at z = {z}: {}twosided reflector (P(reflect | not transmitted) = {} / {})",
                        format_exact(rl),
                        format_exact(rr),
                        format_exact(t),
                        if t.is_zero() { String::new() } else { format!("mask (opacity {}) around a ", f(&opaque)) },
                        f(&wb),
                        f(&wf),
                    ));
                }
            }
        }

        // The emitter plane: black, unless light must cross it (null).
        let behind_real = spec.interfaces.iter().zip(world.kernels()).any(|(i, k)| {
            let behind = if emits_right {
                i.position < em.position
            } else {
                i.position > em.position
            };
            behind && matches!(k, ScatteringKernel::Scatter(_))
        });
        let observer_behind = if emits_right {
            obs.position < em.position
        } else {
            obs.position > em.position
        };
        let crossed = behind_real || observer_behind;
        let radiance = energy.clone() * sensitivity.clone();
        let emitter_bsdf = if crossed {
            Plugin::new("bsdf", "null")
        } else {
            black()
        };
        let emitter_plane = plane(f(&em.position), half, !emits_right, emitter_bsdf).object(
            "emitter",
            Plugin::new("emitter", "area").float("radiance", f(&radiance)),
        );
        mapping.insert(
            0,
            format!(
                "emitters[0] (energy {} to the {}) → area light at z = {}, facing {}, radiance {} = energy × observer sensitivity, {} BSDF",
                format_exact(&energy),
                if emits_right { "right" } else { "left" },
                f(&em.position),
                if emits_right { "+z" } else { "−z" },
                f(&radiance),
                if crossed { "null (light crosses it: a reflector or the observer is behind it)" } else { "black" }
            ),
        );

        // The histogram must not need a truncated path: derive max_depth.
        let mut planes: Vec<Exact> = shapes.iter().map(|s| s.1.clone()).collect();
        planes.push(em.position.clone());
        planes.sort();
        let gap = planes
            .windows(2)
            .map(|p| world.optical_distance(&p[0], &p[1]))
            .min();
        let end = bins.end();
        let needed: u64 = match gap {
            Some(g) if end.is_positive() => {
                let hops = (end.clone() / g.clone()).floor().to_integer();
                hops.to_u64()
                    .map(|h| h.saturating_add(2))
                    .filter(|&d| d <= MAX_DEPTH_CAP as u64)
                    .ok_or_else(|| {
                        unsupported(
                            "bins",
                            format!("end {}", format_exact(&end)),
                            format!(
                                "the closest surfaces are {} apart in optical path length, so paths of up to {} scatterings end inside the histogram, more than the cap of {MAX_DEPTH_CAP}; shorten the histogram",
                                format_exact(&g),
                                hops
                            ),
                        )
                    })?
            }
            _ => 2,
        };
        let max_depth = match options.max_depth {
            None => needed as u32,
            Some(d) if (d as u64) < needed => {
                return Err(unsupported(
                    "max_depth",
                    d.to_string(),
                    format!(
                        "paths with up to {} vertices end inside the histogram; a smaller max_depth truncates them, which the exact histogram does not",
                        needed
                    ),
                ))
            }
            Some(d) => d,
        };

        // The camera.
        let o = &obs.position;
        let nearest = spec
            .interfaces
            .iter()
            .map(|i| (i.position.clone() - o.clone()).abs())
            .chain(std::iter::once((em.position.clone() - o.clone()).abs()))
            .min()
            .map(|d| f(&d))
            .unwrap_or(1.0);
        let near_clip = (nearest / 4.0).min(1e-3);
        let dir = if looks_right { 1.0 } else { -1.0 };
        let cam_z = f(o) - near_clip * dir;
        let film = Plugin::new("film", "transient_hdr_film")
            .int("width", options.pixels as i64)
            .int("height", options.pixels as i64)
            .int("temporal_bins", bins.count() as i64)
            .float("start_opl", f(bins.start()))
            .float("bin_width_opl", f(bins.width()))
            .object("rfilter", Plugin::new("rfilter", "box"));
        let sensor = Plugin::new("sensor", "orthographic")
            .float("near_clip", near_clip)
            .float("far_clip", 1e6 * (1.0 + extent))
            .with(
                "to_world",
                Value::Transform(vec![
                    TransformOp::Scale([0.01, 0.01, 1.0]),
                    TransformOp::LookAt {
                        origin: [0.0, 0.0, cam_z],
                        target: [0.0, 0.0, cam_z + dir],
                        up: [0.0, 1.0, 0.0],
                    },
                ]),
            )
            .object("film", film)
            .object(
                "sampler",
                Plugin::new("sampler", "independent").int("sample_count", options.spp as i64),
            );
        mapping.push(format!(
            "{of} ({}, reading light from the {} with sensitivity {}) → orthographic camera at z = {}, looking {}, near clip {near_clip} (compensated: rays start at the observer)",
            obs.name,
            if looks_right { "right" } else { "left" },
            format_exact(&sensitivity),
            f(o),
            if looks_right { "+z" } else { "−z" },
        ));
        let integrator = Plugin::new("integrator", "transient_path")
            .int("max_depth", max_depth as i64)
            .int("rr_depth", max_depth as i64);
        let mut scene = Plugin::new("scene", "scene")
            .object("integrator", integrator)
            .object("sensor", sensor)
            .object("emitter_plane", emitter_plane);
        for (id, _, p) in shapes {
            scene = scene.object(&id, p);
        }

        // The exact histogram.
        let budget = Budget::new()
            .with_horizon(end.clone())
            .with_max_events(options.max_events);
        let r = render::<Exact>(world, &budget).map_err(|e| ExportError::Render(e.to_string()))?;
        match r.stop.reason {
            StopReason::Horizon | StopReason::Exhausted => {}
            other => {
                return Err(ExportError::Incomplete {
                    reason: format!("{other:?}"),
                    end: format_exact(&end),
                    max_events: options.max_events,
                })
            }
        }
        let train = r.tprfs[oi].terms.train();
        let margin =
            Exact::from_float(max_depth as f64 * (1.0 + extent + f(&end)) * 2f64.powi(-14))
                .unwrap_or_else(Exact::zero);
        let start = bins.start().clone();
        let width = bins.width().clone();
        let mut impulses = 0;
        for term in train.terms() {
            let t = &term.time;
            if *t < start.clone() - margin.clone() || *t > end.clone() + margin.clone() {
                continue;
            }
            if *t >= start && *t < end {
                impulses += 1;
            }
            // The nearest edge: start + k·w with k = round((t − start) / w), clamped.
            let k = ((t.clone() - start.clone()) / width.clone())
                .round()
                .to_integer()
                .clamp(0.into(), (bins.count() as i64).into());
            let edge = start.clone() + width.clone() * Exact::from_integer(k);
            let distance = (t.clone() - edge.clone()).abs();
            if distance < margin {
                return Err(ExportError::EdgeImpulse {
                    time: format_exact(t),
                    distance: format_exact(&distance),
                    edge: format_exact(&edge),
                    margin: format!("{:.3e}", f(&margin)),
                });
            }
        }
        let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into())
            .map_err(|e| ExportError::Render(e.to_string()))?;
        let expected = sensor
            .expected(&train)
            .map_err(|e| ExportError::Render(e.to_string()))?
            .exact
            .ok_or_else(|| ExportError::Render("the Dirac histogram is not exact".into()))?;
        Ok(MitsubaScene {
            scene,
            world: world.name().to_string(),
            observer: obs.name.clone(),
            bins,
            spp: options.spp,
            pixels: options.pixels,
            max_depth,
            sample_weight: radiance,
            expected,
            impulses,
            stop: r.stop,
            mapping,
        })
    }

    /// The expected histogram in `f64`.
    pub fn expected_f64(&self) -> Vec<f64> {
        self.expected.iter().map(exact_to_f64).collect()
    }

    /// The scene as Mitsuba 3 XML (`mi.load_file`).
    pub fn to_xml(&self) -> String {
        let mut out = format!(
            "<!-- tprf export of \"{}\" (observer {}): load with mitransient, e.g.\n     import mitsuba as mi; mi.set_variant(\"llvm_ad_mono\"); import mitransient\n     steady, transient = mi.render(mi.load_file(\"scene.xml\"))\n     Bin i covers [start_opl + i*bin_width_opl, start_opl + (i+1)*bin_width_opl); see README.md. -->\n",
            xml_escape(&self.world).replace("--", "- -"),
            xml_escape(&self.observer).replace("--", "- -")
        );
        self.scene.write_xml(&mut out, 0, None, None);
        out
    }

    /// The scene as the JSON tree of a `mi.load_dict` dictionary ([`Plugin::to_json`]).
    pub fn to_json(&self) -> Json {
        self.scene.to_json()
    }

    /// A README of the conventions: units, binning, the shape of the outputs, the mapping, the
    /// variance model, and how to render and compare.
    pub fn notes(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# mitransient export of \"{}\" (observer {})\n",
            self.world, self.observer
        );
        let _ = writeln!(s, "Written by `tprf export mitsuba`. Files:\n");
        let _ = writeln!(
            s,
            "- `scene.xml`: the scene for mitransient (Mitsuba 3 XML, `mi.load_file`)."
        );
        let _ = writeln!(s, "- `expected.npy`: the exact expected histogram as float64, shaped like mitransient's transient output `(width, height, temporal_bins, 1)` = ({0}, {0}, {1}, 1); every pixel sees the same histogram.", self.pixels, self.bins.count());
        let _ = writeln!(s, "- `expected_exact.json`: the same values as exact rationals (`\"p/q\"`), with the bins and the sample weight.\n");
        let _ = writeln!(s, "## Conventions\n");
        let _ = writeln!(
            s,
            "- Time is optical path length (c = 1); every light emits at t = 0."
        );
        let _ = writeln!(s, "- Bins: `start_opl` = {}, `bin_width_opl` = {}, `temporal_bins` = {}; bin i covers [start + i·w, start + (i + 1)·w).", format_exact(self.bins.start()), format_exact(self.bins.width()), self.bins.count());
        let _ = writeln!(s, "- The world's line is the z axis; every plane is a square 200 × (1 + the world's extent) wide, far larger than anything the camera sees (specular paths stay on the axis).");
        let _ = writeln!(s, "- Integrator `transient_path` with `max_depth` = `rr_depth` = {}: no Russian roulette, and no path that ends inside the histogram is truncated.", self.max_depth);
        let _ = writeln!(s, "- Render in a monochrome or RGB variant (`llvm_ad_mono` was used to verify); Dr.Jit's LLVM backend needs a system libLLVM (e.g. `DRJIT_LIBLLVM_PATH=/usr/lib/x86_64-linux-gnu/libLLVM-19.so`).\n");
        let _ = writeln!(s, "## What became what\n");
        for m in &self.mapping {
            let _ = writeln!(s, "- {m}");
        }
        let _ = writeln!(s, "\n## Comparing a render\n");
        let _ = writeln!(s, "Every scattering is analog (probabilities as in 1D, weight 1), so each camera sample adds 0 or exactly C = {} to one bin. After N samples (spp × pixels) bin b has mean μ_b = expected[b] and variance μ_b (C − μ_b) / N. The L1 relative error is Σ|rendered − μ| / Σ μ; `tprf.mitsuba.compare(expected, rendered, spp)` also runs a χ² test with this variance and lists the bins beyond k·σ.", format_exact(&self.sample_weight));
        let _ = writeln!(s, "\nmitransient's film accumulates in float32: beyond ~10⁴ samples per pixel in one render call the rounding shows at the 10⁻³ level, so render large sample counts in passes (different seeds) and average in float64, as `tprf.mitsuba.render` does.");
        s
    }
}
