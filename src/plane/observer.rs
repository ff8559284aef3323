//! Observers of 2D scenes: points with an angular sensitivity, and pinhole cameras.
//!
//! **What a reading means** (REFERENCE §12). Write the reading as R = ∫ L_in(ω) W(ω) dω, with
//! ω the direction the light comes *from*. A point observer names its definition:
//!
//! | definition | W(ω) | reads | under uniform radiance L |
//! |---|---|---|---|
//! | [`Definition::Cosine`] (default) | max(0, n·ω)·O(ω) | the energy crossing a tiny segment from its front, per unit length | 2L |
//! | [`Definition::TwoSided`] | \|n·ω\|·O(ω) | the same from both sides | 4L |
//! | [`Definition::Fluence`] | O(ω) | the energy per unit length across each ray, summed | 2πL |
//!
//! For a point-source arrival of intensity I after factors ΠR·ΠT and a ray-tube width
//! w = |dw/dφ| (the unfolded length L for mirror chains), a cosine meter reads
//! I·ΠR·ΠT·max(0, cos θ)/w, where θ is the angle between ω and the normal n.
//!
//! **A camera pixel** integrates what a one-sided cosine meter at the pinhole, facing along
//! the optical axis, reads from the directions of its angular window: the energy per unit
//! aperture length that enters the pinhole through that window.
//!
//! O(ω) is piecewise constant ([`Sector`]s); directions outside every sector have O = 0,
//! and an observer without sectors has O ≡ 1.

use super::geometry::{cross_sign, dot_sign, Point};
use crate::scalar::{serde_exact, Exact};
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// What a point observer's reading is (REFERENCE §12).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Definition {
    /// A one-sided cosine meter: W = max(0, n·ω)·O(ω).
    #[default]
    Cosine,
    /// A two-sided cosine meter: W = |n·ω|·O(ω).
    TwoSided,
    /// Fluence: W = O(ω).
    Fluence,
}

impl Definition {
    /// The name used in reports, e.g. `"cosine"`.
    pub fn name(self) -> &'static str {
        match self {
            Definition::Cosine => "cosine",
            Definition::TwoSided => "two_sided",
            Definition::Fluence => "fluence",
        }
    }

    /// A sentence for reports.
    pub fn describe(self) -> &'static str {
        match self {
            Definition::Cosine => "one-sided cosine meter: W = max(0, n·ω)·O(ω), the energy crossing a tiny segment from its front per unit length",
            Definition::TwoSided => "two-sided cosine meter: W = |n·ω|·O(ω)",
            Definition::Fluence => "fluence: W = O(ω), the energy per unit length across each arriving ray",
        }
    }
}

/// One piece of a piecewise-constant sensitivity: O = `value` for light coming from the
/// directions counter-clockwise from `from` (included) to `to` (excluded).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sector {
    /// The first direction (light coming from there).
    pub from: Point,
    /// The end direction, counter-clockwise from `from`.
    pub to: Point,
    /// The sensitivity inside.
    #[serde(with = "serde_exact")]
    pub value: Exact,
}

/// The half-turn of `v` relative to `base`: 0 for angles in [0, π), 1 for [π, 2π).
fn half(base: &Point, v: &Point) -> u8 {
    match cross_sign(base, v) {
        Ordering::Greater => 0,
        Ordering::Less => 1,
        Ordering::Equal => {
            if dot_sign(base, v) == Ordering::Greater {
                0
            } else {
                1
            }
        }
    }
}

/// Compares the counter-clockwise angles from `base` to `a` and to `b`, in [0, 2π), exactly.
pub fn ccw_angle_cmp(base: &Point, a: &Point, b: &Point) -> Ordering {
    let (ha, hb) = (half(base, a), half(base, b));
    if ha != hb {
        return ha.cmp(&hb);
    }
    // Same half-turn: a comes first when b is counter-clockwise from a.
    match cross_sign(a, b) {
        Ordering::Greater => Ordering::Less,
        Ordering::Less => Ordering::Greater,
        Ordering::Equal => Ordering::Equal,
    }
}

impl Sector {
    /// Whether light coming from `omega` is in this sector (exact).
    pub fn contains(&self, omega: &Point) -> bool {
        if omega.is_zero() {
            return false;
        }
        if self.from == self.to
            || cross_sign(&self.from, &self.to) == Ordering::Equal
                && dot_sign(&self.from, &self.to) == Ordering::Greater
        {
            return false;
        }
        ccw_angle_cmp(&self.from, omega, &self.to) == Ordering::Less
    }
}

/// A point observer: reads the light passing a point without disturbing it.
///
/// # Example
/// ```
/// use tprf::plane::{Definition, PointObserver, Point};
/// let o: PointObserver = serde_json::from_str(
///     r#"{"name": "o", "position": [1, 0], "normal": [-1, 0], "definition": "two_sided"}"#).unwrap();
/// assert_eq!(o.definition, Definition::TwoSided);
/// assert_eq!(o.sensitivity(&Point::new_i(-1, 1)), tprf::parse_exact("1").unwrap());
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointObserver {
    /// A name for reports.
    #[serde(default)]
    pub name: String,
    /// Where it is (not on a segment, not on an emitter).
    pub position: Point,
    /// The normal of the meter (required for the cosine definitions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub normal: Option<Point>,
    /// What the reading means.
    #[serde(default)]
    pub definition: Definition,
    /// The piecewise-constant O(ω); empty means O ≡ 1.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sectors: Vec<Sector>,
}

impl PointObserver {
    /// A cosine meter at `position` facing `normal`, with O ≡ 1.
    pub fn cosine(name: &str, position: Point, normal: Point) -> Self {
        Self {
            name: name.to_string(),
            position,
            normal: Some(normal),
            definition: Definition::Cosine,
            sectors: Vec::new(),
        }
    }

    /// A fluence observer at `position`, with O ≡ 1.
    pub fn fluence(name: &str, position: Point) -> Self {
        Self {
            name: name.to_string(),
            position,
            normal: None,
            definition: Definition::Fluence,
            sectors: Vec::new(),
        }
    }

    /// O(ω) for light coming from `omega` (the first sector that contains it, else 0; 1
    /// without sectors).
    pub fn sensitivity(&self, omega: &Point) -> Exact {
        if self.sectors.is_empty() {
            return Exact::one();
        }
        self.sectors
            .iter()
            .find(|s| s.contains(omega))
            .map(|s| s.value.clone())
            .unwrap_or_else(Exact::zero)
    }
}

/// A pinhole camera: N pixels across a field of view, each an angular window.
///
/// The sensor is flat: pixel k covers image-plane offsets s ∈ (h − (k+1)·2h/N, h − k·2h/N]
/// (h = tan of half the field of view), i.e. light arriving from the directions
/// `look + s·perp(look)`. Pixel 0 is at the counter-clockwise (left) edge of the view, so
/// pixels run left to right for a viewer looking along `look`. Pixel edges are exact
/// rational directions.
///
/// In JSON: `{"name": "cam", "position": [0, 0], "look": [1, 0], "pixels": 256,
/// "tan_half_fov": 1}` or `"fov_deg": 90` (converted to the rational nearest tan(fov/2)
/// with a denominator below 10⁶; the report gives the exact value used).
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawCamera", into = "RawCamera")]
pub struct Camera {
    /// A name for reports.
    pub name: String,
    /// The pinhole.
    pub position: Point,
    /// The optical axis.
    pub look: Point,
    /// The number of pixels.
    pub pixels: usize,
    /// tan(fov/2), > 0.
    pub tan_half_fov: Exact,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    #[serde(default)]
    name: String,
    position: Point,
    look: Point,
    pixels: usize,
    #[serde(
        default,
        with = "serde_exact::option",
        skip_serializing_if = "Option::is_none"
    )]
    tan_half_fov: Option<Exact>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    fov_deg: Option<f64>,
}

/// The rational with denominator below 10⁶ nearest to `x` (continued fractions).
pub(crate) fn rationalize(x: f64) -> Option<Exact> {
    if !x.is_finite() {
        return None;
    }
    let (mut h0, mut h1) = (num_bigint::BigInt::from(0), num_bigint::BigInt::from(1));
    let (mut k0, mut k1) = (num_bigint::BigInt::from(1), num_bigint::BigInt::from(0));
    let mut r = x;
    let mut best = None;
    for _ in 0..40 {
        let a = r.floor();
        let ai = num_bigint::BigInt::from(a as i64);
        let h2 = &ai * &h1 + &h0;
        let k2 = &ai * &k1 + &k0;
        if k2 > num_bigint::BigInt::from(1_000_000) {
            break;
        }
        best = Some(Exact::new(h2.clone(), k2.clone()));
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        let frac = r - a;
        if frac.abs() < 1e-15 {
            break;
        }
        r = 1.0 / frac;
    }
    best
}

/// The kind of an observer record.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ObserverKind {
    Point,
    Camera,
}

/// An observer as written: every field of both kinds, checked against its `"type"`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObserver {
    #[serde(rename = "type")]
    kind: ObserverKind,
    #[serde(default)]
    name: String,
    position: Point,
    #[serde(default)]
    normal: Option<Point>,
    #[serde(default)]
    definition: Option<Definition>,
    #[serde(default)]
    sectors: Option<Vec<Sector>>,
    #[serde(default)]
    look: Option<Point>,
    #[serde(default)]
    pixels: Option<usize>,
    #[serde(default, with = "serde_exact::option")]
    tan_half_fov: Option<Exact>,
    #[serde(default)]
    fov_deg: Option<f64>,
}

impl TryFrom<RawObserver> for Observer {
    type Error = String;
    fn try_from(r: RawObserver) -> Result<Self, String> {
        let foreign = |kind: &str, fields: &[(&str, bool)]| -> Result<(), String> {
            match fields.iter().find(|(_, given)| *given) {
                Some((name, _)) => Err(format!(
                    "unknown field `{name}` for an observer of type \"{kind}\""
                )),
                None => Ok(()),
            }
        };
        match r.kind {
            ObserverKind::Point => {
                foreign(
                    "point",
                    &[
                        ("look", r.look.is_some()),
                        ("pixels", r.pixels.is_some()),
                        ("tan_half_fov", r.tan_half_fov.is_some()),
                        ("fov_deg", r.fov_deg.is_some()),
                    ],
                )?;
                Ok(Observer::Point(PointObserver {
                    name: r.name,
                    position: r.position,
                    normal: r.normal,
                    definition: r.definition.unwrap_or_default(),
                    sectors: r.sectors.unwrap_or_default(),
                }))
            }
            ObserverKind::Camera => {
                foreign(
                    "camera",
                    &[
                        ("normal", r.normal.is_some()),
                        ("definition", r.definition.is_some()),
                        ("sectors", r.sectors.is_some()),
                    ],
                )?;
                let look = r.look.ok_or("missing field `look`")?;
                let pixels = r.pixels.ok_or("missing field `pixels`")?;
                Camera::try_from(RawCamera {
                    name: r.name,
                    position: r.position,
                    look,
                    pixels,
                    tan_half_fov: r.tan_half_fov,
                    fov_deg: r.fov_deg,
                })
                .map(Observer::Camera)
            }
        }
    }
}

impl TryFrom<RawCamera> for Camera {
    type Error = String;
    fn try_from(r: RawCamera) -> Result<Self, String> {
        let tan = match (r.tan_half_fov, r.fov_deg) {
            (Some(_), Some(_)) => {
                return Err("give either \"tan_half_fov\" or \"fov_deg\", not both".into())
            }
            (Some(t), None) => t,
            (None, Some(deg)) => {
                if !(deg.is_finite() && deg > 0.0 && deg < 180.0) {
                    return Err(format!(
                        "fov_deg: {deg} is not in (0, 180); a pinhole camera's field of view is below a half turn"
                    ));
                }
                rationalize((deg.to_radians() / 2.0).tan())
                    .filter(|t| t.is_positive())
                    .ok_or_else(|| format!("fov_deg: {deg} is too small to represent"))?
            }
            (None, None) => {
                return Err("a camera needs \"tan_half_fov\" (exact) or \"fov_deg\"".into())
            }
        };
        Ok(Camera {
            name: r.name,
            position: r.position,
            look: r.look,
            pixels: r.pixels,
            tan_half_fov: tan,
        })
    }
}

impl From<Camera> for RawCamera {
    fn from(c: Camera) -> Self {
        RawCamera {
            name: c.name,
            position: c.position,
            look: c.look,
            pixels: c.pixels,
            tan_half_fov: Some(c.tan_half_fov),
            fov_deg: None,
        }
    }
}

impl Camera {
    /// A camera with `pixels` pixels and tan(fov/2) = `tan_half_fov`.
    pub fn new(
        name: &str,
        position: Point,
        look: Point,
        pixels: usize,
        tan_half_fov: Exact,
    ) -> Self {
        Self {
            name: name.to_string(),
            position,
            look,
            pixels,
            tan_half_fov,
        }
    }

    /// The image-plane offset s of light coming from `omega` (`None` when it comes from
    /// behind or beside the camera).
    pub fn offset(&self, omega: &Point) -> Option<Exact> {
        let along = Point::dot(omega, &self.look);
        if !along.is_positive() {
            return None;
        }
        Some(Point::dot(omega, &self.look.perp()) / along)
    }

    /// The pixel that light coming from `omega` falls on, if any (exact).
    ///
    /// # Example
    /// ```
    /// use tprf::plane::{Camera, Point};
    /// let cam = Camera::new("c", Point::new_i(0, 0), Point::new_i(1, 0), 4, tprf::scalar::ratio(1, 1));
    /// // Offset 1/2 is the edge between pixels 0 and 1; each pixel includes its right edge.
    /// assert_eq!(cam.pixel_of(&Point::new_i(2, 1)), Some(1));
    /// assert_eq!(cam.pixel_of(&Point::new_i(1, 0)), Some(2));
    /// assert_eq!(cam.pixel_of(&Point::new_i(-1, 0)), None);
    /// ```
    pub fn pixel_of(&self, omega: &Point) -> Option<usize> {
        let s = self.offset(omega)?;
        let h = &self.tan_half_fov;
        if s > *h || s <= -h.clone() {
            return None;
        }
        // k = floor((h − s)·N/(2h)).
        let k = ((h - &s) * Exact::from_integer(self.pixels.into())
            / (h * Exact::from_integer(2.into())))
        .floor();
        let k = k.to_integer();
        let k: usize = k.try_into().ok()?;
        (k < self.pixels).then_some(k)
    }

    /// The direction light comes from at the edge between pixels k − 1 and k (edge 0 is the
    /// left edge of the view, edge N the right).
    pub fn edge_direction(&self, k: usize) -> Point {
        let h = &self.tan_half_fov;
        let s = h - h * Exact::from_integer(2.into()) * Exact::new(k.into(), self.pixels.into());
        &self.look + &self.look.perp().scaled(&s)
    }
}

/// An observer: a point with angular sensitivity, or a camera.
///
/// In JSON, tagged by `"type"`: `"point"` ([`PointObserver`]) or `"camera"` ([`Camera`]).
/// It is read through one flat record of every field (not serde's internally tagged form,
/// which buffers the object and would lose the exact text of its numbers), so that numbers
/// keep their exact forms and a field of the other kind is an error that names it.
///
/// # Example
/// ```
/// use tprf::plane::Observer;
/// let o: Observer = tprf::io::json::from_str(
///     r#"{"type": "camera", "name": "c", "position": [0, 0], "look": [1, 0], "pixels": 3, "tan_half_fov": 0.5}"#,
/// ).unwrap();
/// let Observer::Camera(c) = &o else { panic!("a camera") };
/// assert_eq!((c.pixels, c.tan_half_fov.clone()), (3, tprf::parse_exact("1/2").unwrap()));
/// let e = tprf::io::json::from_str::<Observer>(
///     r#"{"type": "point", "position": [0, 0], "pixels": 3}"#).unwrap_err();
/// assert!(e.message.contains("pixels"), "{e}");
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", try_from = "RawObserver")]
pub enum Observer {
    /// A point observer.
    Point(PointObserver),
    /// A pinhole camera.
    Camera(Camera),
}

impl Observer {
    /// Its name.
    pub fn name(&self) -> &str {
        match self {
            Observer::Point(p) => &p.name,
            Observer::Camera(c) => &c.name,
        }
    }

    /// Where it reads the light (the pinhole for a camera).
    pub fn position(&self) -> &Point {
        match self {
            Observer::Point(p) => &p.position,
            Observer::Camera(c) => &c.position,
        }
    }

    /// The number of responses it has (1, or the pixel count).
    pub fn channels(&self) -> usize {
        match self {
            Observer::Point(_) => 1,
            Observer::Camera(c) => c.pixels,
        }
    }

    /// The definition its readings follow.
    pub fn definition(&self) -> Definition {
        match self {
            Observer::Point(p) => p.definition,
            Observer::Camera(_) => Definition::Cosine,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    #[test]
    fn sectors_are_half_open_and_exact() {
        let s = Sector {
            from: Point::new_i(1, 0),
            to: Point::new_i(0, 1),
            value: ratio(1, 2),
        };
        assert!(s.contains(&Point::new_i(1, 0)));
        assert!(s.contains(&Point::new_i(1, 1)));
        assert!(!s.contains(&Point::new_i(0, 1)));
        assert!(!s.contains(&Point::new_i(-1, -1)));
        // A sector wider than a half turn.
        let wide = Sector {
            from: Point::new_i(1, 0),
            to: Point::new_i(0, -1),
            value: Exact::one(),
        };
        assert!(wide.contains(&Point::new_i(-1, 0)));
        assert!(!wide.contains(&Point::new_i(1, -1)));
    }

    #[test]
    fn camera_pixels_follow_the_flat_sensor() {
        let cam = Camera::new("c", Point::new_i(0, 0), Point::new_i(1, 0), 4, Exact::one());
        // Offsets (1, 1/2] → pixel 0, (1/2, 0] → 1, (0, −1/2] → 2, (−1/2, −1] → 3.
        assert_eq!(cam.pixel_of(&Point::new_i(1, 1)), Some(0));
        assert_eq!(cam.pixel_of(&Point::new_i(4, 3)), Some(0));
        assert_eq!(cam.pixel_of(&Point::new_i(2, 1)), Some(1));
        assert_eq!(cam.pixel_of(&Point::new_i(4, -1)), Some(2));
        assert_eq!(cam.pixel_of(&Point::new_i(3, -2)), Some(3));
        assert_eq!(cam.pixel_of(&Point::new_i(1, -1)), None);
        assert_eq!(cam.pixel_of(&Point::new_i(1, 2)), None);
        assert_eq!(cam.edge_direction(0), Point::new_i(1, 1));
        assert_eq!(cam.edge_direction(4), Point::new_i(1, -1));
        assert_eq!(rationalize((45f64).to_radians().tan()), Some(Exact::one()));
        assert_eq!(rationalize(0.75), Some(ratio(3, 4)));
    }
}
