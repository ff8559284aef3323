//! Exact plane geometry on rational points: orientation, segment intersection, point on
//! segment, point in polygon, reflection, line intersection.
//!
//! Every predicate is exact. Each [`Point`] carries `f64` enclosures of its coordinates, and a
//! predicate first evaluates in outward-rounded interval arithmetic ([`F64Interval`]); only when
//! the enclosure of the determinant contains zero does it fall back to arbitrary-precision
//! rationals. The answer is the same either way: the filter only saves time.

use crate::numerics::interval::F64Interval;
use crate::scalar::{format_exact, Exact};
use num_traits::{Signed, Zero};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::fmt;

/// A point (or a vector) of the plane with exact rational coordinates.
///
/// In JSON a point is a pair `[x, y]` of numbers or `"p/q"` strings.
///
/// # Example
/// ```
/// use tprf::plane::Point;
/// let p = Point::new_i(1, 2);
/// let q: Point = serde_json::from_str(r#"["1/2", 0.25]"#).unwrap();
/// assert_eq!((&p - &q).to_string(), "(1/2, 7/4)");
/// assert_eq!(Point::dot(&p, &p), tprf::parse_exact("5").unwrap());
/// ```
#[derive(Clone)]
pub struct Point {
    x: Exact,
    y: Exact,
    /// Enclosures of the coordinates, computed on first use.
    iv: std::sync::OnceLock<(F64Interval, F64Interval)>,
}

impl Point {
    /// The point `(x, y)`.
    pub fn new(x: Exact, y: Exact) -> Self {
        Self {
            x,
            y,
            iv: std::sync::OnceLock::new(),
        }
    }

    fn ivs(&self) -> &(F64Interval, F64Interval) {
        self.iv.get_or_init(|| {
            (
                F64Interval::from_exact(&self.x),
                F64Interval::from_exact(&self.y),
            )
        })
    }

    fn ix(&self) -> F64Interval {
        self.ivs().0
    }

    fn iy(&self) -> F64Interval {
        self.ivs().1
    }

    /// The point `(x, y)` from integers.
    pub fn new_i(x: i64, y: i64) -> Self {
        Self::new(Exact::from_integer(x.into()), Exact::from_integer(y.into()))
    }

    /// The point with the exact binary values of two finite `f64`s, or `None` if either is
    /// NaN or infinite.
    pub fn from_f64(x: f64, y: f64) -> Option<Self> {
        Some(Self::new(Exact::from_float(x)?, Exact::from_float(y)?))
    }

    /// The origin.
    pub fn origin() -> Self {
        Self::new(Exact::zero(), Exact::zero())
    }

    /// The x coordinate.
    pub fn x(&self) -> &Exact {
        &self.x
    }

    /// The y coordinate.
    pub fn y(&self) -> &Exact {
        &self.y
    }

    /// Enclosures of the coordinates.
    pub fn intervals(&self) -> (F64Interval, F64Interval) {
        *self.ivs()
    }

    /// The nearest `f64` coordinates.
    pub fn to_f64(&self) -> (f64, f64) {
        let (x, y) = self.ivs();
        (x.midpoint(), y.midpoint())
    }

    /// Whether this is the zero vector.
    pub fn is_zero(&self) -> bool {
        self.x.is_zero() && self.y.is_zero()
    }

    /// The dot product `a·b`.
    pub fn dot(a: &Point, b: &Point) -> Exact {
        &a.x * &b.x + &a.y * &b.y
    }

    /// The cross product `a × b = ax·by − ay·bx`.
    pub fn cross(a: &Point, b: &Point) -> Exact {
        &a.x * &b.y - &a.y * &b.x
    }

    /// `|a|²`.
    pub fn norm2(&self) -> Exact {
        Point::dot(self, self)
    }

    /// This vector scaled by `k`.
    pub fn scaled(&self, k: &Exact) -> Point {
        Point::new(&self.x * k, &self.y * k)
    }

    /// The vector turned a quarter turn counter-clockwise: `(−y, x)`.
    pub fn perp(&self) -> Point {
        Point::new(-self.y.clone(), self.x.clone())
    }

    /// The point `a + t·(b − a)`.
    pub fn lerp(a: &Point, b: &Point, t: &Exact) -> Point {
        Point::new(&a.x + (&b.x - &a.x) * t, &a.y + (&b.y - &a.y) * t)
    }

    /// The midpoint of `a` and `b`.
    pub fn midpoint(a: &Point, b: &Point) -> Point {
        let half = Exact::new(1.into(), 2.into());
        Point::new((&a.x + &b.x) * &half, (&a.y + &b.y) * &half)
    }

    /// The enclosure of `a·b`.
    pub fn dot_iv(a: &Point, b: &Point) -> F64Interval {
        a.ix() * b.ix() + a.iy() * b.iy()
    }

    /// The enclosure of `a × b`.
    pub fn cross_iv(a: &Point, b: &Point) -> F64Interval {
        a.ix() * b.iy() - a.iy() * b.ix()
    }
}

impl PartialEq for Point {
    fn eq(&self, other: &Self) -> bool {
        self.x == other.x && self.y == other.y
    }
}

impl Eq for Point {}

impl std::hash::Hash for Point {
    fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
        self.x.hash(state);
        self.y.hash(state);
    }
}

impl fmt::Debug for Point {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {})", format_exact(&self.x), format_exact(&self.y))
    }
}

impl fmt::Display for Point {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {})", format_exact(&self.x), format_exact(&self.y))
    }
}

impl std::ops::Sub for &Point {
    type Output = Point;
    fn sub(self, o: &Point) -> Point {
        Point::new(&self.x - &o.x, &self.y - &o.y)
    }
}

impl std::ops::Add for &Point {
    type Output = Point;
    fn add(self, o: &Point) -> Point {
        Point::new(&self.x + &o.x, &self.y + &o.y)
    }
}

impl std::ops::Neg for &Point {
    type Output = Point;
    fn neg(self) -> Point {
        Point::new(-self.x.clone(), -self.y.clone())
    }
}

impl Serialize for Point {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let mut t = s.serialize_tuple(2)?;
        t.serialize_element(&format_exact(&self.x))?;
        t.serialize_element(&format_exact(&self.y))?;
        t.end()
    }
}

#[derive(Deserialize)]
struct RawPoint(
    #[serde(with = "crate::scalar::serde_exact")] Exact,
    #[serde(with = "crate::scalar::serde_exact")] Exact,
);

impl<'de> Deserialize<'de> for Point {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let RawPoint(x, y) = RawPoint::deserialize(d)?;
        // Exact coordinates of any size parse, but the 2D engine filters in f64: a
        // coordinate beyond its range is refused here, where the error names the field.
        for v in [&x, &y] {
            let f = crate::scalar::exact_to_f64(v).abs();
            if f.is_nan() || f >= 1e300 {
                return Err(serde::de::Error::custom(format!(
                    "the coordinate {} is too large: 2D coordinates must have a magnitude below 1e300",
                    crate::scalar::shorten(&format_exact(v))
                )));
            }
        }
        Ok(Point::new(x, y))
    }
}

fn sign_of(x: &Exact) -> Ordering {
    if x.is_positive() {
        Ordering::Greater
    } else if x.is_negative() {
        Ordering::Less
    } else {
        Ordering::Equal
    }
}

/// The sign of `a × b` (positive when `b` is counter-clockwise from `a`).
pub fn cross_sign(a: &Point, b: &Point) -> Ordering {
    match Point::cross_iv(a, b).sign() {
        Some(s) if s != Ordering::Equal => s,
        _ => sign_of(&Point::cross(a, b)),
    }
}

/// The sign of `a · b`.
pub fn dot_sign(a: &Point, b: &Point) -> Ordering {
    match Point::dot_iv(a, b).sign() {
        Some(s) if s != Ordering::Equal => s,
        _ => sign_of(&Point::dot(a, b)),
    }
}

/// The orientation of the triangle `(a, b, c)`: `Greater` when counter-clockwise, `Less`
/// when clockwise, `Equal` when the three points are collinear.
///
/// # Example
/// ```
/// use std::cmp::Ordering;
/// use tprf::plane::{Point, geometry::orient};
/// let (a, b) = (Point::new_i(0, 0), Point::new_i(2, 0));
/// assert_eq!(orient(&a, &b, &Point::new_i(1, 1)), Ordering::Greater);
/// assert_eq!(orient(&a, &b, &Point::new_i(5, 0)), Ordering::Equal);
/// ```
pub fn orient(a: &Point, b: &Point, c: &Point) -> Ordering {
    let d = (b.ix() - a.ix()) * (c.iy() - a.iy()) - (b.iy() - a.iy()) * (c.ix() - a.ix());
    match d.sign() {
        Some(s) if s != Ordering::Equal => s,
        _ => sign_of(&((&b.x - &a.x) * (&c.y - &a.y) - (&b.y - &a.y) * (&c.x - &a.x))),
    }
}

/// The side of the point `p` relative to the line through `o` with direction `d`: the sign
/// of `d × (p − o)` (`Greater` on the left).
pub fn side_of_line(o: &Point, d: &Point, p: &Point) -> Ordering {
    let v = d.ix() * (p.iy() - o.iy()) - d.iy() * (p.ix() - o.ix());
    match v.sign() {
        Some(s) if s != Ordering::Equal => s,
        _ => sign_of(&(&d.x * (&p.y - &o.y) - &d.y * (&p.x - &o.x))),
    }
}

/// Whether `p` lies on the closed segment `[a, b]`.
pub fn on_segment(p: &Point, a: &Point, b: &Point) -> bool {
    if orient(a, b, p) != Ordering::Equal {
        return false;
    }
    within_box(p, a, b)
}

/// Whether `p` lies strictly inside the segment `[a, b]` (on it, and not an endpoint).
pub fn in_segment_interior(p: &Point, a: &Point, b: &Point) -> bool {
    on_segment(p, a, b) && p != a && p != b
}

fn within_box(p: &Point, a: &Point, b: &Point) -> bool {
    let (xl, xh) = if a.x <= b.x {
        (&a.x, &b.x)
    } else {
        (&b.x, &a.x)
    };
    let (yl, yh) = if a.y <= b.y {
        (&a.y, &b.y)
    } else {
        (&b.y, &a.y)
    };
    xl <= &p.x && &p.x <= xh && yl <= &p.y && &p.y <= yh
}

/// How two closed segments meet.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Contact {
    /// They share no point.
    Disjoint,
    /// They cross at one point interior to both.
    Proper(Point),
    /// They share exactly one point, which is an endpoint of at least one of them.
    Touch(Point),
    /// They are collinear and share more than one point.
    Overlap,
}

/// How the closed segments `[a, b]` and `[c, d]` meet (exact).
///
/// # Example
/// ```
/// use tprf::plane::{Point, geometry::{contact, Contact}};
/// let p = |x, y| Point::new_i(x, y);
/// assert_eq!(contact(&p(0, 0), &p(2, 2), &p(0, 2), &p(2, 0)), Contact::Proper(p(1, 1)));
/// assert_eq!(contact(&p(0, 0), &p(2, 0), &p(2, 0), &p(3, 1)), Contact::Touch(p(2, 0)));
/// assert_eq!(contact(&p(0, 0), &p(2, 0), &p(1, 0), &p(3, 0)), Contact::Overlap);
/// assert_eq!(contact(&p(0, 0), &p(1, 0), &p(2, 0), &p(3, 0)), Contact::Disjoint);
/// ```
pub fn contact(a: &Point, b: &Point, c: &Point, d: &Point) -> Contact {
    let o1 = orient(a, b, c);
    let o2 = orient(a, b, d);
    let o3 = orient(c, d, a);
    let o4 = orient(c, d, b);
    if o1 == Ordering::Equal && o2 == Ordering::Equal {
        // Collinear: compare the projections on the common line.
        let dir = b - a;
        let t = |p: &Point| Point::dot(&(p - a), &dir);
        let (ta, tb) = (Exact::zero(), dir.norm2());
        let (mut tc, mut td) = (t(c), t(d));
        if tc > td {
            std::mem::swap(&mut tc, &mut td);
        }
        let lo = if ta > tc { ta } else { tc };
        let hi = if tb < td { tb } else { td };
        return match lo.cmp(&hi) {
            Ordering::Greater => Contact::Disjoint,
            Ordering::Equal => {
                // One shared point: find which.
                for p in [a, b] {
                    if on_segment(p, c, d) {
                        return Contact::Touch(p.clone());
                    }
                }
                for p in [c, d] {
                    if on_segment(p, a, b) {
                        return Contact::Touch(p.clone());
                    }
                }
                Contact::Disjoint
            }
            Ordering::Less => Contact::Overlap,
        };
    }
    let straddle = |x: Ordering, y: Ordering| x != y || x == Ordering::Equal;
    if !(straddle(o1, o2) && straddle(o3, o4)) {
        return Contact::Disjoint;
    }
    if o1 != Ordering::Equal
        && o2 != Ordering::Equal
        && o3 != Ordering::Equal
        && o4 != Ordering::Equal
    {
        if o1 == o2 || o3 == o4 {
            return Contact::Disjoint;
        }
        let p = line_intersection(a, &(b - a), c, &(d - c))
            .map(|t| Point::lerp(a, b, &t))
            .unwrap_or_else(|| a.clone());
        return Contact::Proper(p);
    }
    // Exactly one endpoint lies on the other segment's line.
    for (p, s, t) in [(c, a, b), (d, a, b), (a, c, d), (b, c, d)] {
        if on_segment(p, s, t) {
            return Contact::Touch(p.clone());
        }
    }
    Contact::Disjoint
}

/// The parameter `t` at which the line `p + t·d` meets the line `q + s·e`, or `None` when
/// they are parallel.
pub fn line_intersection(p: &Point, d: &Point, q: &Point, e: &Point) -> Option<Exact> {
    let den = Point::cross(d, e);
    if den.is_zero() {
        return None;
    }
    Some(Point::cross(&(q - p), e) / den)
}

/// The mirror image of `p` in the line through `a` with direction `d`.
///
/// # Example
/// ```
/// use tprf::plane::{Point, geometry::reflect_point};
/// let img = reflect_point(&Point::new_i(1, 2), &Point::new_i(0, 0), &Point::new_i(1, 1));
/// assert_eq!(img, Point::new_i(2, 1));
/// ```
pub fn reflect_point(p: &Point, a: &Point, d: &Point) -> Point {
    let v = p - a;
    let r = reflect_vector(&v, d);
    a + &r
}

/// The vector `v` reflected in a line of direction `d`: `2 (v·d)/(d·d) d − v`.
pub fn reflect_vector(v: &Point, d: &Point) -> Point {
    let k = Point::dot(v, d) * Exact::from_integer(2.into()) / d.norm2();
    &d.scaled(&k) - v
}

/// Where a point lies relative to a closed polygon.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Location {
    /// Strictly inside.
    Inside,
    /// Strictly outside.
    Outside,
    /// On the boundary.
    Boundary,
}

/// Where `p` lies relative to the simple polygon with these vertices (in order, closed
/// implicitly), by exact crossing count.
///
/// # Example
/// ```
/// use tprf::plane::{Point, geometry::{locate_in_polygon, Location}};
/// let sq = [Point::new_i(0, 0), Point::new_i(2, 0), Point::new_i(2, 2), Point::new_i(0, 2)];
/// assert_eq!(locate_in_polygon(&Point::new_i(1, 1), &sq), Location::Inside);
/// assert_eq!(locate_in_polygon(&Point::new_i(2, 1), &sq), Location::Boundary);
/// assert_eq!(locate_in_polygon(&Point::new_i(3, 1), &sq), Location::Outside);
/// ```
pub fn locate_in_polygon(p: &Point, vertices: &[Point]) -> Location {
    let n = vertices.len();
    let mut inside = false;
    for i in 0..n {
        let a = &vertices[i];
        let b = &vertices[(i + 1) % n];
        if on_segment(p, a, b) {
            return Location::Boundary;
        }
        // Half-open rule on y: count edges with a.y ≤ p.y < b.y or b.y ≤ p.y < a.y.
        let up = a.y <= p.y && p.y < b.y;
        let down = b.y <= p.y && p.y < a.y;
        let o = orient(a, b, p);
        if (up && o == Ordering::Greater) || (down && o == Ordering::Less) {
            inside = !inside;
        }
    }
    if inside {
        Location::Inside
    } else {
        Location::Outside
    }
}

/// Twice the signed area of a polygon (positive when counter-clockwise).
pub fn twice_signed_area(vertices: &[Point]) -> Exact {
    let n = vertices.len();
    let mut s = Exact::zero();
    for i in 0..n {
        s += Point::cross(&vertices[i], &vertices[(i + 1) % n]);
    }
    s
}

/// `√x` when `x ≥ 0` is the square of a rational, else `None`.
///
/// # Example
/// ```
/// use tprf::{parse_exact as q, plane::geometry::exact_sqrt};
/// assert_eq!(exact_sqrt(&q("9/4").unwrap()), Some(q("3/2").unwrap()));
/// assert_eq!(exact_sqrt(&q("2").unwrap()), None);
/// ```
pub fn exact_sqrt(x: &Exact) -> Option<Exact> {
    if x.is_negative() {
        return None;
    }
    let n = x.numer().sqrt();
    let d = x.denom().sqrt();
    if &(&n * &n) == x.numer() && &(&d * &d) == x.denom() {
        Some(Exact::new(n, d))
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;
    use num_traits::One;

    fn p(x: i64, y: i64) -> Point {
        Point::new_i(x, y)
    }

    #[test]
    fn orientation_is_exact_where_floats_fail() {
        // Three points on the line y = x + 1/3 scaled by huge offsets: f64 coordinates round,
        // the exact predicate still sees collinearity.
        let big = Exact::from_integer(10i64.pow(17).into());
        let third = ratio(1, 3);
        let a = Point::new(big.clone(), &big + &third);
        let b = Point::new(&big + Exact::one(), &big + &third + Exact::one());
        let c = Point::new(&big + ratio(2, 1), &big + &third + ratio(2, 1));
        assert_eq!(orient(&a, &b, &c), Ordering::Equal);
        let c2 = Point::new(c.x().clone(), c.y() + ratio(1, 10i64.pow(18)));
        assert_eq!(orient(&a, &b, &c2), Ordering::Greater);
    }

    #[test]
    fn contacts() {
        assert_eq!(
            contact(&p(0, 0), &p(4, 0), &p(2, 0), &p(2, 3)),
            Contact::Touch(p(2, 0))
        );
        assert_eq!(
            contact(&p(0, 0), &p(4, 0), &p(4, 0), &p(8, 0)),
            Contact::Touch(p(4, 0))
        );
        assert_eq!(
            contact(&p(0, 0), &p(4, 0), &p(5, 0), &p(8, 0)),
            Contact::Disjoint
        );
        assert_eq!(
            contact(&p(0, 0), &p(4, 0), &p(1, 1), &p(3, 1)),
            Contact::Disjoint
        );
        assert_eq!(
            contact(&p(0, 0), &p(1, 3), &p(1, 0), &p(0, 3)),
            Contact::Proper(Point::new(ratio(1, 2), ratio(3, 2)))
        );
    }

    #[test]
    fn reflections_and_roots() {
        // Reflecting twice in the same line is the identity.
        let a = p(1, 1);
        let d = p(3, 1);
        let q = Point::new(ratio(7, 3), ratio(-2, 5));
        assert_eq!(reflect_point(&reflect_point(&q, &a, &d), &a, &d), q);
        assert_eq!(exact_sqrt(&ratio(0, 1)), Some(ratio(0, 1)));
        assert_eq!(exact_sqrt(&ratio(-4, 1)), None);
        assert_eq!(twice_signed_area(&[p(0, 0), p(1, 0), p(0, 1)]), ratio(1, 1));
    }
}
