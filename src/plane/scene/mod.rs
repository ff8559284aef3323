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

use crate::plane::emitter::Emitter;
use crate::plane::geometry::{locate_in_polygon, on_segment, Location, Point};
use crate::plane::material::Material;
use crate::plane::observer::Observer;
use crate::scalar::{serde_exact, Exact};
use num_traits::{One, Zero};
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

mod error;
mod validate;

pub use error::SceneError;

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
        crate::plane::geometry::orient(&self.a, &self.b, p)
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
    /// Per-segment data derived for ray tracing.
    trace_cache: TraceCache,
}

/// Per-segment quantities the ray tracer needs at every step, computed once from the segments
/// exactly as [`crate::plane::chain::step`] computes them (so cached and uncached tracing agree
/// bit for bit). Derived data: it takes no part in comparing scenes.
#[derive(Debug, Clone, Default)]
pub(crate) struct TraceCache {
    /// Each segment's unit front normal `(−s_y, s_x)/|s|` in `f64` intervals (`None` when an
    /// enclosure could not be divided).
    pub(crate) normals_iv: Vec<
        Option<(
            crate::numerics::interval::F64Interval,
            crate::numerics::interval::F64Interval,
        )>,
    >,
    /// The same in plain `f64`.
    pub(crate) normals_f64: Vec<Option<(f64, f64)>>,
    /// Each medium's refractive index and absorption coefficient, nearest `f64`.
    pub(crate) index_f64: Vec<f64>,
    pub(crate) absorption_f64: Vec<f64>,
    /// Each segment's (R, T) as nearest `f64`, arriving from the back (`[0]`) or the front
    /// (`[1]`): [`Material::coefficients`], `None` where it has none.
    pub(crate) coef_f64: Vec<[Option<(f64, f64)>; 2]>,
    /// Each segment's reflection `p ↦ M·p + t` in its line, exactly: `M = [[c, s], [s, −c]]`
    /// with `c = (d_x² − d_y²)/|d|²`, `s = 2 d_x d_y/|d|²` for its direction `d`, and
    /// `t = a − M·a`. Rationals are kept reduced, so `M·v` is the very rational
    /// [`crate::plane::geometry::reflect_vector`] gives, at a third of the work.
    pub(crate) reflections: Vec<Reflection>,
    /// For every segment k, the sides of every segment's two endpoints relative to k's line,
    /// built on first use (`sides[k · n + j]`).
    sides: std::sync::OnceLock<Vec<[Ordering; 2]>>,
}

/// A segment's reflection, as [`TraceCache::reflections`] describes it.
#[derive(Debug, Clone)]
pub(crate) struct Reflection {
    c: Exact,
    s: Exact,
    tx: Exact,
    ty: Exact,
}

impl Reflection {
    fn of(seg: &Segment) -> Self {
        let (dx, dy) = (seg.dir.x(), seg.dir.y());
        let n2 = dx * dx + dy * dy;
        let c = (dx * dx - dy * dy) / &n2;
        let s = (dx * dy) * Exact::from_integer(2.into()) / &n2;
        let (ax, ay) = (seg.a.x(), seg.a.y());
        let tx = ax - (&c * ax + &s * ay);
        let ty = ay - (&s * ax - &c * ay);
        Reflection { c, s, tx, ty }
    }

    /// The vector `v` reflected in the line: [`crate::plane::geometry::reflect_vector`].
    pub(crate) fn vector(&self, v: &Point) -> Point {
        let (x, y) = (v.x(), v.y());
        Point::new(&self.c * x + &self.s * y, &self.s * x - &self.c * y)
    }

    /// The point `p` reflected in the line: [`crate::plane::geometry::reflect_point`].
    pub(crate) fn point(&self, p: &Point) -> Point {
        let (x, y) = (p.x(), p.y());
        Point::new(
            &self.c * x + &self.s * y + &self.tx,
            &self.s * x - &self.c * y + &self.ty,
        )
    }
}

impl PartialEq for TraceCache {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl Eq for TraceCache {}

impl TraceCache {
    /// The cache of `segments`.
    pub(crate) fn of(segments: &[Segment], media: &[Medium]) -> Self {
        use crate::numerics::interval::F64Interval;
        use crate::plane::arith::Num;
        use crate::scalar::exact_to_f64;
        fn normal<N: Num<Ctx = ()>>(s: &Segment) -> Option<(N, N)> {
            let (ix, iy) = s.dir.intervals();
            let sx = N::cached((), ix, s.dir.x());
            let sy = N::cached((), iy, s.dir.y());
            crate::plane::arith::unit_normal(&sx, &sy)
        }
        TraceCache {
            normals_iv: segments.iter().map(normal::<F64Interval>).collect(),
            normals_f64: segments.iter().map(normal::<f64>).collect(),
            reflections: segments.iter().map(Reflection::of).collect(),
            index_f64: media
                .iter()
                .map(|m| exact_to_f64(&m.properties.index))
                .collect(),
            absorption_f64: media
                .iter()
                .map(|m| exact_to_f64(&m.properties.absorption))
                .collect(),
            coef_f64: segments
                .iter()
                .map(|s| {
                    [false, true].map(|front| {
                        s.material
                            .coefficients(front)
                            .map(|c| (exact_to_f64(&c.reflectance), exact_to_f64(&c.transmittance)))
                    })
                })
                .collect(),
            sides: std::sync::OnceLock::new(),
        }
    }
}

impl Scene {
    /// The derived per-segment data of the ray tracer.
    pub(crate) fn trace_cache(&self) -> &TraceCache {
        &self.trace_cache
    }

    /// The side of segment `j`'s endpoint `end` (0: `a`, 1: `b`) relative to segment `k`'s
    /// line, as [`crate::plane::geometry::side_of_line`]`(k.a, k.dir, ·)` gives it (a table
    /// built on first use for scenes of up to 4096 segments; computed otherwise).
    pub(crate) fn endpoint_side(&self, k: usize, j: usize, end: usize) -> Ordering {
        use crate::plane::geometry::side_of_line;
        let segs = &self.segments;
        let n = segs.len();
        let point = |j: usize, end: usize| if end == 0 { &segs[j].a } else { &segs[j].b };
        if n > 4096 {
            return side_of_line(&segs[k].a, &segs[k].dir, point(j, end));
        }
        let table = self.trace_cache.sides.get_or_init(|| {
            let mut t = Vec::with_capacity(n * n);
            for s in segs {
                for j in 0..n {
                    t.push([0, 1].map(|e| side_of_line(&s.a, &s.dir, point(j, e))));
                }
            }
            t
        });
        table[k * n + j][end]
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
