//! Helpers that build common polygons from segments: boxes, V shapes, slabs, prisms.
//!
//! Each returns a [`PolygonSpec`] to add to a [`SceneSpec`](super::SceneSpec) with
//! [`SceneSpec::polygon`](super::SceneSpec::polygon); give a medium to make its interior a
//! region (a glass slab, a prism), or none for walls (a mirror box).

use super::geometry::Point;
use super::material::Material;
use super::scene::{MediumProperties, PolygonSpec};
use crate::scalar::Exact;

/// An axis-aligned box with corners `min` and `max`, counter-clockwise from `min`.
///
/// # Example
/// ```
/// use tprf::plane::{shapes, Material, Point};
/// let b = shapes::rectangle("box", Point::new_i(0, 0), Point::new_i(2, 1), Material::mirror(tprf::scalar::ratio(1, 1)), None);
/// assert_eq!(b.vertices.len(), 4);
/// assert_eq!(b.vertices[2], Point::new_i(2, 1));
/// ```
pub fn rectangle(
    name: &str,
    min: Point,
    max: Point,
    material: Material,
    medium: Option<MediumProperties>,
) -> PolygonSpec {
    let v = vec![
        min.clone(),
        Point::new(max.x().clone(), min.y().clone()),
        max.clone(),
        Point::new(min.x().clone(), max.y().clone()),
    ];
    PolygonSpec {
        name: name.to_string(),
        vertices: v,
        closed: true,
        material,
        medium,
    }
}

/// A V shape: two segments from `left` to `apex` to `right` (an open polyline).
pub fn v_shape(
    name: &str,
    left: Point,
    apex: Point,
    right: Point,
    material: Material,
) -> PolygonSpec {
    PolygonSpec {
        name: name.to_string(),
        vertices: vec![left, apex, right],
        closed: false,
        material,
        medium: None,
    }
}

/// A slab: the parallelogram with one face from `a` to `b` and the other face offset by
/// `thickness` (a vector), with dielectric faces and the given medium inside.
///
/// # Example
/// ```
/// use tprf::plane::{shapes, Point, MediumProperties};
/// let glass = MediumProperties::clear(tprf::parse_exact("3/2").unwrap());
/// let s = shapes::slab("glass", Point::new_i(-5, 0), Point::new_i(5, 0), Point::new_i(0, -1), glass);
/// assert_eq!(s.vertices[2], Point::new_i(5, -1));
/// ```
pub fn slab(
    name: &str,
    a: Point,
    b: Point,
    thickness: Point,
    medium: MediumProperties,
) -> PolygonSpec {
    let c = &b + &thickness;
    let d = &a + &thickness;
    PolygonSpec {
        name: name.to_string(),
        vertices: vec![a, b, c, d],
        closed: true,
        material: Material::Dielectric,
        medium: Some(medium),
    }
}

/// A prism: a closed polygon of dielectric faces with the given medium inside (any vertices:
/// a triangle for the usual prism).
pub fn prism(name: &str, vertices: Vec<Point>, medium: MediumProperties) -> PolygonSpec {
    PolygonSpec {
        name: name.to_string(),
        vertices,
        closed: true,
        material: Material::Dielectric,
        medium: Some(medium),
    }
}

/// A right-angle isosceles prism with the right angle at `corner` and legs of length `leg`
/// along +x and +y.
pub fn right_prism(name: &str, corner: Point, leg: Exact, medium: MediumProperties) -> PolygonSpec {
    let a = Point::new(corner.x() + &leg, corner.y().clone());
    let b = Point::new(corner.x().clone(), corner.y() + &leg);
    prism(name, vec![corner, a, b], medium)
}
