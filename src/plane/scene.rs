//! 2D scenes after the seed's model: line segments with exact rational endpoints, each with
//! a material; media (regions with a refractive index and an absorption coefficient) bounded
//! by segments; emitters; observers and cameras.
//!
//! A [`SceneSpec`] is what a user writes (it is also the JSON format, tagged
//! `"dimension": 2`); [`Scene::new`] validates it into a [`Scene`], whose invariants the
//! transport relies on:
//!
//! - segments have distinct endpoints, never overlap collinearly and never cross: they meet
//!   only at endpoints (a segment's endpoint may lie inside another segment);
//! - every medium's boundary is a closed simple loop of segments, and media regions are
//!   nested or disjoint; a point belongs to the innermost region that contains it, or to the
//!   ambient medium;
//! - each side of each segment faces a single medium; a dielectric has different media on
//!   its two sides; a segment that lets light through unbent (thin, virtual) has the same
//!   index on both sides;
//! - emitters and observers are off every segment and apart from one another.

use super::emitter::{Emitter, EmitterShape};
use super::geometry::{
    contact, cross_sign, in_segment_interior, locate_in_polygon, on_segment, twice_signed_area,
    Contact, Location, Point,
};
use super::material::Material;
use super::observer::{Camera, Observer};
use crate::scalar::{format_exact, serde_exact, Exact};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

fn one() -> Exact {
    Exact::one()
}

fn zero() -> Exact {
    Exact::zero()
}

fn two() -> u8 {
    2
}

/// The optical properties of a medium: index and absorption.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MediumProperties {
    /// The refractive index n > 0 (a length d takes time n·d).
    #[serde(with = "serde_exact", default = "one")]
    pub index: Exact,
    /// The absorption coefficient μ ≥ 0 per unit length: a path of length d keeps exp(−μd).
    #[serde(with = "serde_exact", default = "zero")]
    pub absorption: Exact,
}

impl Default for MediumProperties {
    fn default() -> Self {
        Self::vacuum()
    }
}

impl MediumProperties {
    /// Vacuum: n = 1, μ = 0.
    pub fn vacuum() -> Self {
        Self {
            index: Exact::one(),
            absorption: Exact::zero(),
        }
    }

    /// A clear medium of index `n`.
    pub fn clear(index: Exact) -> Self {
        Self {
            index,
            absorption: Exact::zero(),
        }
    }
}

/// A medium region as written by a user: its properties and the names of the segments that
/// bound it (a closed loop, in any order).
///
/// In JSON the properties sit beside the name: `{"name": "glass", "index": 1.5,
/// "boundary": ["a", "b", "c"]}`. It is read through a flat record (not serde's `flatten`,
/// which buffers the object, loses the exact text of its numbers and lets unknown fields
/// through).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(from = "RawMediumSpec")]
pub struct MediumSpec {
    /// Its name (unique).
    pub name: String,
    /// Index and absorption.
    #[serde(flatten)]
    pub properties: MediumProperties,
    /// The segments bounding the region.
    pub boundary: Vec<String>,
}

/// A medium region as read: its fields side by side.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMediumSpec {
    name: String,
    #[serde(with = "serde_exact", default = "one")]
    index: Exact,
    #[serde(with = "serde_exact", default = "zero")]
    absorption: Exact,
    boundary: Vec<String>,
}

impl From<RawMediumSpec> for MediumSpec {
    fn from(r: RawMediumSpec) -> Self {
        MediumSpec {
            name: r.name,
            properties: MediumProperties {
                index: r.index,
                absorption: r.absorption,
            },
            boundary: r.boundary,
        }
    }
}

/// A segment as written by a user.
///
/// In JSON: `{"name": "m", "from": [0, 0], "to": [1, 0], "material": {"type": "mirror",
/// "reflectance": "9/10"}}`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentSpec {
    /// Its name (unique; `s<index>` when empty).
    #[serde(default)]
    pub name: String,
    /// One end.
    pub from: Point,
    /// The other end. The front of the segment is on the left walking from `from` to `to`.
    pub to: Point,
    /// What it does to light.
    pub material: Material,
}

impl SegmentSpec {
    /// A segment.
    pub fn new(name: &str, from: Point, to: Point, material: Material) -> Self {
        Self {
            name: name.to_string(),
            from,
            to,
            material,
        }
    }
}

/// A polyline or polygon of segments sharing one material, optionally the boundary of a
/// medium (the polygon's interior): the shorthand for boxes, V shapes, slabs and prisms.
///
/// Its segments are named `<name>.0`, `<name>.1`, … in order.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PolygonSpec {
    /// Its name; also the medium's name when it has one.
    pub name: String,
    /// The vertices, in order.
    pub vertices: Vec<Point>,
    /// Whether the last vertex joins the first (default true).
    #[serde(default = "yes")]
    pub closed: bool,
    /// The material of every segment.
    pub material: Material,
    /// The medium of the interior (closed polygons only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub medium: Option<MediumProperties>,
}

fn yes() -> bool {
    true
}

/// A 2D scene as written by a user: the JSON scene format.
///
/// # Example
/// ```
/// use tprf::plane::*;
/// let spec = SceneSpec::new("corner")
///     .segment(SegmentSpec::new("floor", Point::new_i(0, 0), Point::new_i(4, 0), Material::mirror(tprf::scalar::ratio(1, 1))))
///     .emitter(Emitter::point("e", Point::new_i(1, 1)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(3, 1))));
/// let scene = spec.build().unwrap();
/// assert_eq!(scene.segments().len(), 1);
/// // The same scene as JSON:
/// let json = serde_json::to_string(&scene.spec()).unwrap();
/// assert!(json.starts_with(r#"{"dimension":2"#));
/// assert_eq!(tprf::plane::parse_scene(&json).unwrap(), scene);
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SceneSpec {
    /// Always 2: tells 2D scene files from 1D world files.
    #[serde(default = "two")]
    pub dimension: u8,
    /// A short name.
    #[serde(default)]
    pub name: String,
    /// A sentence on what the scene is.
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
    /// The medium outside every region (default vacuum).
    #[serde(default)]
    pub ambient: MediumProperties,
    /// The segments.
    #[serde(default)]
    pub segments: Vec<SegmentSpec>,
    /// Polylines and polygons (expanded into segments, and media where given).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub polygons: Vec<PolygonSpec>,
    /// Media regions bounded by named segments.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub media: Vec<MediumSpec>,
    /// The pulse emitters.
    #[serde(default)]
    pub emitters: Vec<Emitter>,
    /// The observers and cameras.
    #[serde(default)]
    pub observers: Vec<Observer>,
}

impl SceneSpec {
    /// An empty scene in vacuum.
    pub fn new(name: &str) -> Self {
        Self {
            dimension: 2,
            name: name.to_string(),
            description: String::new(),
            ambient: MediumProperties::vacuum(),
            segments: Vec::new(),
            polygons: Vec::new(),
            media: Vec::new(),
            emitters: Vec::new(),
            observers: Vec::new(),
        }
    }

    /// Adds a segment (builder style).
    pub fn segment(mut self, s: SegmentSpec) -> Self {
        self.segments.push(s);
        self
    }

    /// Adds a polygon or polyline (builder style).
    pub fn polygon(mut self, p: PolygonSpec) -> Self {
        self.polygons.push(p);
        self
    }

    /// Adds a medium (builder style).
    pub fn medium(mut self, m: MediumSpec) -> Self {
        self.media.push(m);
        self
    }

    /// Adds an emitter (builder style).
    pub fn emitter(mut self, e: Emitter) -> Self {
        self.emitters.push(e);
        self
    }

    /// Adds an observer (builder style).
    pub fn observer(mut self, o: Observer) -> Self {
        self.observers.push(o);
        self
    }

    /// Sets the ambient medium (builder style).
    pub fn ambient(mut self, m: MediumProperties) -> Self {
        self.ambient = m;
        self
    }

    /// Sets the description (builder style).
    pub fn describe(mut self, d: &str) -> Self {
        self.description = d.to_string();
        self
    }

    /// Validates into a [`Scene`].
    pub fn build(self) -> Result<Scene, SceneError> {
        Scene::new(self)
    }
}

/// Why a scene is invalid. Every variant names the field and the value.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read or parsed.
    #[error("{path}: {message}")]
    Parse {
        /// Where (a JSON path with line and column, or a file).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// `dimension` is not 2.
    #[error("dimension: {value} is not 2; this is the 2D scene format (1D worlds have no \"dimension\" field)")]
    Dimension {
        /// The value given.
        value: u8,
    },
    /// A value is out of its range.
    #[error("{field}: {message}")]
    Invalid {
        /// The field, e.g. `segments[2].material.from_front.reflectance`.
        field: String,
        /// The value and why it is wrong.
        message: String,
    },
    /// A segment of zero length.
    #[error("{field}: both ends are {point}; a segment needs two distinct endpoints")]
    ZeroLength {
        /// The field.
        field: String,
        /// The common endpoint.
        point: String,
    },
    /// Two segments overlap along a line.
    #[error(
        "{field} and {other} are collinear and overlap; merge them or cut them where they meet"
    )]
    Overlap {
        /// The first segment.
        field: String,
        /// The second.
        other: String,
    },
    /// Two segments cross.
    #[error("{field} and {other} cross at {point}; segments may only meet at endpoints, so split both there")]
    Crossing {
        /// The first segment.
        field: String,
        /// The second.
        other: String,
        /// Where they cross.
        point: String,
    },
    /// Two items share a name.
    #[error("{field}: the name {name:?} is already used by {other}; names must be unique")]
    DuplicateName {
        /// The field.
        field: String,
        /// The name.
        name: String,
        /// Where it was used first.
        other: String,
    },
    /// A medium names a segment that does not exist.
    #[error("{field}: no segment is named {name:?}")]
    UnknownSegment {
        /// The field.
        field: String,
        /// The name.
        name: String,
    },
    /// A medium's boundary is not a closed simple loop.
    #[error("{field}: medium {name:?} is not closed: {why}")]
    UnclosedMedium {
        /// The field.
        field: String,
        /// The medium.
        name: String,
        /// What is wrong (the vertex, and how many boundary segments meet there).
        why: String,
    },
    /// Two media regions overlap without one containing the other.
    #[error(
        "{field}: media {name:?} and {other:?} overlap; media regions must be nested or disjoint"
    )]
    MediaOverlap {
        /// The field.
        field: String,
        /// One medium.
        name: String,
        /// The other.
        other: String,
    },
    /// A side of a segment faces different media along its length.
    #[error("{field}: the {side} side of segment {name:?} faces medium {first:?} near {at_first} but {second:?} near {at_second}; split the segment where a medium boundary meets it")]
    MixedSide {
        /// The field.
        field: String,
        /// The segment.
        name: String,
        /// `"front"` or `"back"`.
        side: &'static str,
        /// One medium.
        first: String,
        /// Where.
        at_first: String,
        /// The other medium.
        second: String,
        /// Where.
        at_second: String,
    },
    /// A dielectric with the same medium on both sides.
    #[error("{field}: dielectric segment {name:?} has medium {medium:?} on both sides; a dielectric must separate two media (list it in a medium's \"boundary\")")]
    DielectricWithoutMedia {
        /// The field.
        field: String,
        /// The segment.
        name: String,
        /// The medium on both sides.
        medium: String,
    },
    /// A segment that passes light unbent between different indices.
    #[error("{field}: {material} segment {name:?} separates index {front} (front) from {back} (back); light would cross an index change without refracting, so make it a dielectric")]
    IndexJump {
        /// The field.
        field: String,
        /// The segment.
        name: String,
        /// Its material's tag.
        material: &'static str,
        /// The front index.
        front: String,
        /// The back index.
        back: String,
    },
    /// An emitter or observer lies on a segment.
    #[error("{field}: {point} lies on segment {segment:?}; move it off the segment")]
    OnSegment {
        /// The field.
        field: String,
        /// The point.
        point: String,
        /// The segment.
        segment: String,
    },
    /// Two emitters/observers share a point.
    #[error("{field}: {point} coincides with {other}; move it away")]
    Coincident {
        /// The field.
        field: String,
        /// The point.
        point: String,
        /// What it coincides with.
        other: String,
    },
}

fn invalid(field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}

/// A validated segment.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Segment {
    /// Its name.
    pub name: String,
    /// One end.
    pub a: Point,
    /// The other end.
    pub b: Point,
    /// Its material.
    pub material: Material,
    /// The medium on its front side (the left walking from `a` to `b`).
    pub front_medium: usize,
    /// The medium on its back side.
    pub back_medium: usize,
    /// `b − a`.
    pub dir: Point,
    /// The front normal `perp(b − a)` (not normalised).
    pub normal: Point,
}

impl Segment {
    /// Which side `p` is on: `Greater` for the front, `Less` for the back, `Equal` on the line.
    pub fn side(&self, p: &Point) -> Ordering {
        super::geometry::orient(&self.a, &self.b, p)
    }
}

/// A validated medium.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Medium {
    /// Its name (`"ambient"` for medium 0).
    pub name: String,
    /// Index and absorption.
    pub properties: MediumProperties,
    /// The segments bounding it (empty for the ambient medium).
    pub boundary: Vec<usize>,
    /// The vertices of its boundary loop, in order (empty for the ambient medium).
    pub vertices: Vec<Point>,
    /// |twice the signed area| of the region (0 for the ambient medium).
    pub twice_area: Exact,
}

/// A validated 2D scene.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Scene {
    spec: SceneSpec,
    segments: Vec<Segment>,
    media: Vec<Medium>,
    emitter_media: Vec<usize>,
    observer_media: Vec<usize>,
    /// Each medium's refractive index as a point `(n, 0)`, whose `f64` enclosure is cached
    /// (ray tracing converts it once, not at every step).
    index_points: Vec<Point>,
}

fn seg_field(i: usize) -> String {
    format!("segments[{i}]")
}

impl Scene {
    /// Validates a spec. Polygons are expanded into segments (appended after `segments`, in
    /// order) and media (appended after `media`).
    pub fn new(spec: SceneSpec) -> Result<Self, SceneError> {
        if spec.dimension != 2 {
            return Err(SceneError::Dimension {
                value: spec.dimension,
            });
        }
        // Expand polygons.
        let mut segs: Vec<(String, SegmentSpec)> = spec
            .segments
            .iter()
            .enumerate()
            .map(|(i, s)| {
                let mut s = s.clone();
                if s.name.is_empty() {
                    s.name = format!("s{i}");
                }
                (seg_field(i), s)
            })
            .collect();
        let mut media_specs: Vec<(String, MediumSpec)> = spec
            .media
            .iter()
            .enumerate()
            .map(|(i, m)| (format!("media[{i}]"), m.clone()))
            .collect();
        for (pi, p) in spec.polygons.iter().enumerate() {
            let field = format!("polygons[{pi}]");
            let n = p.vertices.len();
            let need = if p.closed { 3 } else { 2 };
            if n < need {
                return Err(invalid(
                    format!("{field}.vertices"),
                    format!(
                        "{n} vertices given; a {} needs at least {need}",
                        if p.closed {
                            "closed polygon"
                        } else {
                            "polyline"
                        }
                    ),
                ));
            }
            let edges = if p.closed { n } else { n - 1 };
            let mut names = Vec::new();
            for k in 0..edges {
                let name = format!("{}.{k}", p.name);
                names.push(name.clone());
                segs.push((
                    format!("{field}.vertices[{k}]"),
                    SegmentSpec::new(
                        &name,
                        p.vertices[k].clone(),
                        p.vertices[(k + 1) % n].clone(),
                        p.material.clone(),
                    ),
                ));
            }
            if let Some(props) = &p.medium {
                if !p.closed {
                    return Err(invalid(
                        format!("{field}.medium"),
                        "an open polyline has no interior; set \"closed\": true or drop \"medium\"",
                    ));
                }
                media_specs.push((
                    field.clone(),
                    MediumSpec {
                        name: p.name.clone(),
                        properties: props.clone(),
                        boundary: names,
                    },
                ));
            }
        }
        check_properties("ambient", &spec.ambient)?;

        // Segments: names, lengths, materials.
        let mut by_name = std::collections::HashMap::new();
        for (i, (field, s)) in segs.iter().enumerate() {
            if let Some(&j) = by_name.get(&s.name) {
                let other: &(String, SegmentSpec) = &segs[j];
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name: s.name.clone(),
                    other: other.0.clone(),
                });
            }
            by_name.insert(s.name.clone(), i);
            if s.from == s.to {
                return Err(SceneError::ZeroLength {
                    field: field.clone(),
                    point: s.from.to_string(),
                });
            }
            s.material
                .check()
                .map_err(|(f, why)| invalid(format!("{field}.material.{f}"), why))?;
        }
        // Pairwise: no overlaps, no crossings.
        for i in 0..segs.len() {
            for j in i + 1..segs.len() {
                let (fi, si) = &segs[i];
                let (fj, sj) = &segs[j];
                match contact(&si.from, &si.to, &sj.from, &sj.to) {
                    Contact::Overlap => {
                        return Err(SceneError::Overlap {
                            field: format!("{fi} ({:?})", si.name),
                            other: format!("{fj} ({:?})", sj.name),
                        })
                    }
                    Contact::Proper(p) => {
                        return Err(SceneError::Crossing {
                            field: format!("{fi} ({:?})", si.name),
                            other: format!("{fj} ({:?})", sj.name),
                            point: p.to_string(),
                        })
                    }
                    _ => {}
                }
            }
        }

        // Media.
        let mut media = vec![Medium {
            name: "ambient".into(),
            properties: spec.ambient.clone(),
            boundary: Vec::new(),
            vertices: Vec::new(),
            twice_area: Exact::zero(),
        }];
        let mut medium_names = std::collections::HashMap::new();
        medium_names.insert("ambient".to_string(), "the ambient medium".to_string());
        for (field, m) in &media_specs {
            if let Some(other) = medium_names.get(&m.name) {
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name: m.name.clone(),
                    other: other.clone(),
                });
            }
            medium_names.insert(m.name.clone(), field.clone());
            check_properties(field, &m.properties)?;
            let mut ids = Vec::new();
            for (k, name) in m.boundary.iter().enumerate() {
                let id = *by_name
                    .get(name)
                    .ok_or_else(|| SceneError::UnknownSegment {
                        field: format!("{field}.boundary[{k}]"),
                        name: name.clone(),
                    })?;
                if ids.contains(&id) {
                    return Err(SceneError::DuplicateName {
                        field: format!("{field}.boundary[{k}]"),
                        name: name.clone(),
                        other: "an earlier entry of the same boundary".into(),
                    });
                }
                ids.push(id);
            }
            let vertices = boundary_loop(field, &m.name, &ids, &segs)?;
            let twice_area = twice_signed_area(&vertices).abs();
            media.push(Medium {
                name: m.name.clone(),
                properties: m.properties.clone(),
                boundary: ids,
                vertices,
                twice_area,
            });
        }
        check_nesting(&media, &media_specs, &segs)?;

        // Side media of every segment.
        let mut segments = Vec::with_capacity(segs.len());
        for (i, (field, s)) in segs.iter().enumerate() {
            let (front, back) = side_media(i, field, s, &segs, &media)?;
            let dir = &s.to - &s.from;
            let normal = dir.perp();
            let seg = Segment {
                name: s.name.clone(),
                a: s.from.clone(),
                b: s.to.clone(),
                material: s.material.clone(),
                front_medium: front,
                back_medium: back,
                dir,
                normal,
            };
            if matches!(seg.material, Material::Dielectric) && front == back {
                return Err(SceneError::DielectricWithoutMedia {
                    field: field.clone(),
                    name: s.name.clone(),
                    medium: media[front].name.clone(),
                });
            }
            let (nf, nb) = (
                &media[front].properties.index,
                &media[back].properties.index,
            );
            if seg.material.passes_straight() && nf != nb {
                return Err(SceneError::IndexJump {
                    field: field.clone(),
                    name: s.name.clone(),
                    material: seg.material.tag(),
                    front: format_exact(nf),
                    back: format_exact(nb),
                });
            }
            segments.push(seg);
        }

        let index_points = media
            .iter()
            .map(|m| Point::new(m.properties.index.clone(), Exact::zero()))
            .collect();
        let mut scene = Scene {
            spec,
            segments,
            media,
            emitter_media: Vec::new(),
            observer_media: Vec::new(),
            index_points,
        };
        scene.check_points()?;
        Ok(scene)
    }

    /// The spec this scene was built from.
    pub fn spec(&self) -> &SceneSpec {
        &self.spec
    }

    /// Its name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The segments: `segments` of the spec, then the polygons' segments.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The media; medium 0 is the ambient medium.
    pub fn media(&self) -> &[Medium] {
        &self.media
    }

    /// Medium `k`'s refractive index with its cached `f64` enclosure (as the x of a point).
    pub(crate) fn index_point(&self, k: usize) -> &Point {
        &self.index_points[k]
    }

    /// The emitters.
    pub fn emitters(&self) -> &[Emitter] {
        &self.spec.emitters
    }

    /// The observers.
    pub fn observers(&self) -> &[Observer] {
        &self.spec.observers
    }

    /// The medium each emitter sits in.
    pub fn emitter_media(&self) -> &[usize] {
        &self.emitter_media
    }

    /// The medium each observer sits in.
    pub fn observer_media(&self) -> &[usize] {
        &self.observer_media
    }

    /// The medium at `p`: the innermost region containing it, or 0 (ambient). `None` when `p`
    /// lies on a segment.
    pub fn medium_at(&self, p: &Point) -> Option<usize> {
        if self.segments.iter().any(|s| on_segment(p, &s.a, &s.b)) {
            return None;
        }
        let mut best: Option<usize> = None;
        for (k, m) in self.media.iter().enumerate().skip(1) {
            if locate_in_polygon(p, &m.vertices) == Location::Inside
                && best.is_none_or(|b| m.twice_area < self.media[b].twice_area)
            {
                best = Some(k);
            }
        }
        Some(best.unwrap_or(0))
    }

    /// The smallest and largest refractive index in the scene.
    pub fn index_range(&self) -> (Exact, Exact) {
        let mut lo = self.media[0].properties.index.clone();
        let mut hi = lo.clone();
        for m in &self.media {
            if m.properties.index < lo {
                lo = m.properties.index.clone();
            }
            if m.properties.index > hi {
                hi = m.properties.index.clone();
            }
        }
        (lo, hi)
    }

    fn point_checks(&self, field: &str, p: &Point) -> Result<usize, SceneError> {
        for s in &self.segments {
            if on_segment(p, &s.a, &s.b) {
                return Err(SceneError::OnSegment {
                    field: field.to_string(),
                    point: p.to_string(),
                    segment: s.name.clone(),
                });
            }
        }
        Ok(self.medium_at(p).unwrap_or(0))
    }

    fn check_points(&mut self) -> Result<(), SceneError> {
        let mut points: Vec<(String, Point)> = Vec::new();
        let mut names = std::collections::HashMap::new();
        for (i, e) in self.spec.emitters.iter().enumerate() {
            let field = format!("emitters[{i}]");
            if e.energy.is_negative() {
                return Err(invalid(
                    format!("{field}.energy"),
                    format!("{} is negative; it must be ≥ 0", format_exact(&e.energy)),
                ));
            }
            if !e.name.is_empty() {
                if let Some(other) = names.insert(e.name.clone(), field.clone()) {
                    return Err(SceneError::DuplicateName {
                        field: format!("{field}.name"),
                        name: e.name.clone(),
                        other,
                    });
                }
            }
            let medium = match &e.shape {
                EmitterShape::Point { position } => {
                    self.point_checks(&format!("{field}.position"), position)?
                }
                EmitterShape::Cone { position, from, to } => {
                    for (n, d) in [("from", from), ("to", to)] {
                        if d.is_zero() {
                            return Err(invalid(
                                format!("{field}.{n}"),
                                "(0, 0) is not a direction",
                            ));
                        }
                    }
                    if cross_sign(from, to) == Ordering::Equal
                        && super::geometry::dot_sign(from, to) == Ordering::Greater
                    {
                        return Err(invalid(
                            format!("{field}.to"),
                            format!(
                                "{to} points the same way as \"from\" {from}: the cone is empty (use a point emitter for a full turn)"
                            ),
                        ));
                    }
                    self.point_checks(&format!("{field}.position"), position)?
                }
                EmitterShape::Collimated {
                    from,
                    to,
                    direction,
                } => {
                    if from == to {
                        return Err(SceneError::ZeroLength {
                            field: format!("{field} (source segment)"),
                            point: from.to_string(),
                        });
                    }
                    if direction.is_zero() {
                        return Err(invalid(
                            format!("{field}.direction"),
                            "(0, 0) is not a direction",
                        ));
                    }
                    if cross_sign(&(to - from), direction) == Ordering::Equal {
                        return Err(invalid(
                            format!("{field}.direction"),
                            format!("{direction} is parallel to the source segment; a collimated beam must leave its source segment"),
                        ));
                    }
                    for s in &self.segments {
                        if contact(from, to, &s.a, &s.b) != Contact::Disjoint {
                            return Err(SceneError::OnSegment {
                                field: format!("{field} (source segment {from}–{to})"),
                                point: "the source segment".into(),
                                segment: s.name.clone(),
                            });
                        }
                    }
                    self.point_checks(&format!("{field}.from"), from)?
                }
            };
            self.emitter_media.push(medium);
            points.push((field, e.anchor().clone()));
        }
        for (i, o) in self.spec.observers.iter().enumerate() {
            let field = format!("observers[{i}]");
            let name = if o.name().is_empty() {
                format!("o{i}")
            } else {
                o.name().to_string()
            };
            if let Some(other) = names.insert(name.clone(), field.clone()) {
                return Err(SceneError::DuplicateName {
                    field: format!("{field}.name"),
                    name,
                    other,
                });
            }
            let p = o.position();
            let medium = self.point_checks(&format!("{field}.position"), p)?;
            for (other, q) in &points {
                if q == p {
                    return Err(SceneError::Coincident {
                        field: format!("{field}.position"),
                        point: p.to_string(),
                        other: other.clone(),
                    });
                }
            }
            for (k, e) in self.spec.emitters.iter().enumerate() {
                if let EmitterShape::Collimated { from, to, .. } = &e.shape {
                    if on_segment(p, from, to) {
                        return Err(SceneError::Coincident {
                            field: format!("{field}.position"),
                            point: p.to_string(),
                            other: format!("the source segment of emitters[{k}]"),
                        });
                    }
                }
            }
            match o {
                Observer::Point(po) => {
                    if let Some(n) = &po.normal {
                        if n.is_zero() {
                            return Err(invalid(
                                format!("{field}.normal"),
                                "(0, 0) is not a direction",
                            ));
                        }
                    } else if po.definition != super::observer::Definition::Fluence {
                        return Err(invalid(
                            format!("{field}.normal"),
                            format!(
                                "missing; a {} observer needs a normal (or use \"definition\": \"fluence\")",
                                po.definition.name()
                            ),
                        ));
                    }
                    for (k, s) in po.sectors.iter().enumerate() {
                        let f = format!("{field}.sectors[{k}]");
                        if s.from.is_zero() || s.to.is_zero() {
                            return Err(invalid(
                                f,
                                "a sector edge is (0, 0), which is not a direction",
                            ));
                        }
                        if s.value.is_negative() {
                            return Err(invalid(
                                format!("{f}.value"),
                                format!("{} is negative; it must be ≥ 0", format_exact(&s.value)),
                            ));
                        }
                    }
                }
                Observer::Camera(c) => check_camera(&field, c)?,
            }
            self.observer_media.push(medium);
            points.push((field, p.clone()));
        }
        Ok(())
    }
}

fn check_camera(field: &str, c: &Camera) -> Result<(), SceneError> {
    if c.look.is_zero() {
        return Err(invalid(
            format!("{field}.look"),
            "(0, 0) is not a direction",
        ));
    }
    if c.pixels == 0 || c.pixels > 1 << 20 {
        return Err(invalid(
            format!("{field}.pixels"),
            format!("{} is not in 1..=1048576", c.pixels),
        ));
    }
    if !c.tan_half_fov.is_positive() {
        return Err(invalid(
            format!("{field}.tan_half_fov"),
            format!("{} is not positive", format_exact(&c.tan_half_fov)),
        ));
    }
    Ok(())
}

fn check_properties(field: &str, m: &MediumProperties) -> Result<(), SceneError> {
    if !m.index.is_positive() {
        return Err(invalid(
            format!("{field}.index"),
            format!(
                "refractive index {} is not positive; it must be > 0",
                format_exact(&m.index)
            ),
        ));
    }
    if m.absorption.is_negative() {
        return Err(invalid(
            format!("{field}.absorption"),
            format!(
                "{} is negative; it must be ≥ 0",
                format_exact(&m.absorption)
            ),
        ));
    }
    Ok(())
}

/// Orders the boundary segments of a medium into a closed simple loop of vertices.
fn boundary_loop(
    field: &str,
    name: &str,
    ids: &[usize],
    segs: &[(String, SegmentSpec)],
) -> Result<Vec<Point>, SceneError> {
    let unclosed = |why: String| SceneError::UnclosedMedium {
        field: format!("{field}.boundary"),
        name: name.to_string(),
        why,
    };
    if ids.len() < 3 {
        return Err(unclosed(format!(
            "{} boundary segment(s) cannot enclose a region; a closed loop needs at least 3",
            ids.len()
        )));
    }
    // Degree of every vertex.
    let mut ends: Vec<(Point, Vec<usize>)> = Vec::new();
    for &id in ids {
        for p in [&segs[id].1.from, &segs[id].1.to] {
            match ends.iter_mut().find(|(q, _)| q == p) {
                Some((_, list)) => list.push(id),
                None => ends.push((p.clone(), vec![id])),
            }
        }
    }
    for (p, list) in &ends {
        if list.len() != 2 {
            return Err(unclosed(format!(
                "{} of its boundary segments end at {p}; in a closed loop exactly 2 meet at every vertex",
                list.len()
            )));
        }
    }
    // Walk the loop.
    let start = ids[0];
    let mut vertices = vec![segs[start].1.from.clone()];
    let mut current = segs[start].1.to.clone();
    let mut prev = start;
    let mut visited = 1;
    while current != vertices[0] {
        vertices.push(current.clone());
        let (_, list) = ends
            .iter()
            .find(|(q, _)| *q == current)
            .expect("vertex listed");
        let next = if list[0] == prev { list[1] } else { list[0] };
        let s = &segs[next].1;
        current = if s.from == current {
            s.to.clone()
        } else {
            s.from.clone()
        };
        prev = next;
        visited += 1;
        if visited > ids.len() {
            break;
        }
    }
    if visited != ids.len() {
        return Err(unclosed(format!(
            "its boundary splits into more than one loop (the loop through {} has {visited} of the {} segments)",
            vertices[0],
            ids.len()
        )));
    }
    // A simple loop: no vertex inside another boundary edge.
    for v in &vertices {
        for &id in ids {
            let s = &segs[id].1;
            if in_segment_interior(v, &s.from, &s.to) {
                return Err(unclosed(format!(
                    "the loop touches itself: vertex {v} lies inside its boundary segment {:?}",
                    s.name
                )));
            }
        }
    }
    Ok(vertices)
}

/// Midpoints of the pieces of `[a, b]` cut at the given points (those strictly inside it).
fn piece_midpoints(a: &Point, b: &Point, cuts: &[&Point]) -> Vec<Point> {
    let d = b - a;
    let len2 = d.norm2();
    let mut ts: Vec<Exact> = cuts
        .iter()
        .filter(|p| in_segment_interior(p, a, b))
        .map(|p| Point::dot(&(*p - a), &d) / &len2)
        .collect();
    ts.push(Exact::zero());
    ts.push(Exact::one());
    ts.sort();
    ts.dedup();
    ts.windows(2)
        .map(|w| Point::lerp(a, b, &((&w[0] + &w[1]) / Exact::from_integer(2.into()))))
        .collect()
}

/// Whether the interior of medium `m` lies on the front of its boundary segment `id`.
fn interior_on_front(m: &Medium, id: usize, segs: &[(String, SegmentSpec)]) -> bool {
    let s = &segs[id].1;
    let n = m.vertices.len();
    let forward = (0..n).any(|k| m.vertices[k] == s.from && m.vertices[(k + 1) % n] == s.to);
    let ccw = twice_signed_area(&m.vertices).is_positive();
    forward == ccw
}

fn check_nesting(
    media: &[Medium],
    specs: &[(String, MediumSpec)],
    segs: &[(String, SegmentSpec)],
) -> Result<(), SceneError> {
    for p in 1..media.len() {
        for q in 1..media.len() {
            if p == q {
                continue;
            }
            let (mp, mq) = (&media[p], &media[q]);
            let (mut inside, mut outside, mut shared) = (false, false, 0usize);
            for &e in &mq.boundary {
                if mp.boundary.contains(&e) {
                    shared += 1;
                    if interior_on_front(mp, e, segs) == interior_on_front(mq, e, segs) {
                        inside = true;
                    } else {
                        outside = true;
                    }
                    continue;
                }
                let s = &segs[e].1;
                let cuts: Vec<&Point> = mp.vertices.iter().collect();
                for m in piece_midpoints(&s.from, &s.to, &cuts) {
                    match locate_in_polygon(&m, &mp.vertices) {
                        Location::Inside => inside = true,
                        Location::Outside => outside = true,
                        Location::Boundary => {}
                    }
                }
            }
            if shared == mq.boundary.len() && shared == mp.boundary.len() {
                return Err(SceneError::DuplicateName {
                    field: format!("{}.boundary", specs[q - 1].0),
                    name: mq.name.clone(),
                    other: format!("medium {:?}, which has the same boundary", mp.name),
                });
            }
            if inside && outside {
                return Err(SceneError::MediaOverlap {
                    field: specs[q - 1].0.clone(),
                    name: mq.name.clone(),
                    other: mp.name.clone(),
                });
            }
        }
    }
    Ok(())
}

/// The media on the front and back of segment `i`, constant along its length.
fn side_media(
    i: usize,
    field: &str,
    s: &SegmentSpec,
    segs: &[(String, SegmentSpec)],
    media: &[Medium],
) -> Result<(usize, usize), SceneError> {
    let cuts: Vec<&Point> = media.iter().flat_map(|m| m.vertices.iter()).collect();
    let mids = piece_midpoints(&s.from, &s.to, &cuts);
    let mut result: Option<((usize, usize), Point)> = None;
    for m in mids {
        let mut best = [None::<usize>, None::<usize>];
        for (k, med) in media.iter().enumerate().skip(1) {
            let sides = if med.boundary.contains(&i) {
                let front = interior_on_front(med, i, segs);
                [front, !front]
            } else {
                let inside = locate_in_polygon(&m, &med.vertices) == Location::Inside;
                [inside, inside]
            };
            for side in 0..2 {
                if sides[side]
                    && best[side].is_none_or(|b: usize| med.twice_area < media[b].twice_area)
                {
                    best[side] = Some(k);
                }
            }
        }
        let here = (best[0].unwrap_or(0), best[1].unwrap_or(0));
        match &result {
            None => result = Some((here, m)),
            Some((prev, at)) if *prev != here => {
                let (side, a, b) = if prev.0 != here.0 {
                    ("front", prev.0, here.0)
                } else {
                    ("back", prev.1, here.1)
                };
                return Err(SceneError::MixedSide {
                    field: field.to_string(),
                    name: s.name.clone(),
                    side,
                    first: media[a].name.clone(),
                    at_first: at.to_string(),
                    second: media[b].name.clone(),
                    at_second: m.to_string(),
                });
            }
            _ => {}
        }
    }
    Ok(result.map(|(r, _)| r).unwrap_or((0, 0)))
}

/// Parses and validates a scene from JSON text.
///
/// # Example
/// ```
/// let scene = tprf::plane::parse_scene(r#"{
///   "dimension": 2,
///   "segments": [{"from": [0, 0], "to": [1, 0], "material": {"type": "mirror", "reflectance": 1}}],
///   "emitters": [{"type": "point", "position": ["1/2", 1]}]
/// }"#).unwrap();
/// assert_eq!(scene.segments()[0].name, "s0");
/// let err = tprf::plane::parse_scene(r#"{"dimension": 2, "segments": [
///   {"from": [0, 0], "to": [0, 0], "material": {"type": "black"}}]}"#).unwrap_err();
/// assert!(err.to_string().contains("segments[0]: both ends are (0, 0)"));
/// ```
pub fn parse_scene(text: &str) -> Result<Scene, SceneError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let spec: SceneSpec = crate::io::json::from_str(text).map_err(|e| SceneError::Parse {
        path: e.location(),
        message: e.message,
    })?;
    Scene::new(spec)
}

/// Reads (at most [`crate::io::json::MAX_INPUT_BYTES`]), parses and validates a scene file.
pub fn load_scene(path: &std::path::Path) -> Result<Scene, SceneError> {
    let text = crate::io::json::read_input(path).map_err(|e| SceneError::Parse {
        path: path.display().to_string(),
        message: match e {
            crate::io::json::InputError::Read { message, .. } => {
                format!("cannot read the file: {message}")
            }
            other => {
                let file = format!("{}: ", path.display());
                let text = other.to_string();
                text.strip_prefix(&file).map(str::to_string).unwrap_or(text)
            }
        },
    })?;
    parse_scene_file(path, &text)
}

/// Parses and validates the text of the scene file `path` (already read); parse errors name
/// the file.
pub fn parse_scene_file(path: &std::path::Path, text: &str) -> Result<Scene, SceneError> {
    parse_scene(text).map_err(|e| match e {
        SceneError::Parse { path: p, message } => SceneError::Parse {
            path: format!("{}: {p}", path.display()),
            message,
        },
        other => other,
    })
}

/// Whether JSON text is a 2D scene (has `"dimension": 2` at the top level) rather than a 1D
/// world. Text that is not a JSON object is neither (`false`).
///
/// # Example
/// ```
/// assert!(tprf::plane::is_scene_json(r#"{"dimension": 2, "segments": []}"#));
/// assert!(!tprf::plane::is_scene_json(r#"{"interfaces": []}"#));
/// ```
pub fn is_scene_json(text: &str) -> bool {
    #[derive(Deserialize)]
    struct Probe {
        #[serde(default)]
        dimension: Option<serde_json::Value>,
    }
    // Only the first document is probed: trailing data is the parser's error to name.
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    let mut de = serde_json::Deserializer::from_str(text);
    Probe::deserialize(&mut de)
        .ok()
        .and_then(|p| p.dimension)
        .is_some()
}
