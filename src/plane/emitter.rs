//! Pulse emitters of 2D scenes: an isotropic point, a cone (an angular window of a point), a
//! collimated beam (a line source with one direction). Every emitter fires at t = 0.
//!
//! Units (flatland, REFERENCE §5): an isotropic point of energy Φ has intensity
//! I = Φ/(2π) per radian; a cone of energy Φ over an angle Δθ has I = Φ/Δθ inside its window;
//! a collimated beam of energy Φ from a source segment whose width across the beam is W
//! carries Φ/W per unit length across the beam.

use super::geometry::Point;
use crate::scalar::{serde_exact, Exact};
use num_traits::One;
use serde::{Deserialize, Serialize};

fn one() -> Exact {
    Exact::one()
}

/// The shape of an emitter.
///
/// In JSON: `{"type": "point", "position": [0, 0]}`,
/// `{"type": "cone", "position": [0, 0], "from": [1, 0], "to": [0, 1]}` (the directions
/// counter-clockwise from `from` to `to`), or
/// `{"type": "collimated", "from": [0, 1], "to": [2, 1], "direction": [0, -1]}`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum EmitterShape {
    /// An isotropic point source.
    Point {
        /// Where it is.
        position: Point,
    },
    /// A point source emitting only into the directions counter-clockwise from `from` to
    /// `to` (an angular window; `from = to` is not allowed, a full turn is a point source).
    Cone {
        /// Where it is.
        position: Point,
        /// The first direction of the window.
        from: Point,
        /// The last direction of the window (counter-clockwise from `from`).
        to: Point,
    },
    /// A collimated beam: every point of the source segment `from`–`to` emits in
    /// `direction` at t = 0.
    Collimated {
        /// One end of the source segment.
        from: Point,
        /// The other end.
        to: Point,
        /// The direction of every ray (not parallel to the source segment).
        direction: Point,
    },
}

/// A pulse emitter.
///
/// # Example
/// ```
/// use tprf::plane::{Emitter, Point};
/// let e: Emitter = serde_json::from_str(
///     r#"{"type": "point", "name": "flash", "position": [0, "1/2"], "energy": 2}"#).unwrap();
/// assert_eq!(e.name, "flash");
/// assert_eq!(e, Emitter::point("flash", Point::new(tprf::scalar::ratio(0, 1), tprf::scalar::ratio(1, 2)))
///     .with_energy(tprf::scalar::ratio(2, 1)));
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "RawEmitter", into = "RawEmitter")]
pub struct Emitter {
    /// A name for reports.
    pub name: String,
    /// The total energy of the pulse (default 1).
    pub energy: Exact,
    /// Its shape.
    pub shape: EmitterShape,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum ShapeTag {
    Point,
    Cone,
    Collimated,
}

/// The flat JSON form of an emitter.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEmitter {
    #[serde(rename = "type")]
    tag: ShapeTag,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    name: String,
    #[serde(with = "serde_exact", default = "one")]
    energy: Exact,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    position: Option<Point>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    from: Option<Point>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    to: Option<Point>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    direction: Option<Point>,
}

impl TryFrom<RawEmitter> for Emitter {
    type Error = String;
    fn try_from(r: RawEmitter) -> Result<Self, String> {
        let need = |v: Option<Point>, field: &str, kind: &str| {
            v.ok_or_else(|| format!("a {kind} emitter needs \"{field}\""))
        };
        let refuse = |present: bool, field: &str, kind: &str| {
            if present {
                Err(format!("a {kind} emitter takes no \"{field}\""))
            } else {
                Ok(())
            }
        };
        let shape = match r.tag {
            ShapeTag::Point => {
                refuse(r.from.is_some(), "from", "point")?;
                refuse(r.to.is_some(), "to", "point")?;
                refuse(r.direction.is_some(), "direction", "point")?;
                EmitterShape::Point {
                    position: need(r.position, "position", "point")?,
                }
            }
            ShapeTag::Cone => {
                refuse(r.direction.is_some(), "direction", "cone")?;
                EmitterShape::Cone {
                    position: need(r.position, "position", "cone")?,
                    from: need(r.from, "from", "cone")?,
                    to: need(r.to, "to", "cone")?,
                }
            }
            ShapeTag::Collimated => {
                refuse(r.position.is_some(), "position", "collimated")?;
                EmitterShape::Collimated {
                    from: need(r.from, "from", "collimated")?,
                    to: need(r.to, "to", "collimated")?,
                    direction: need(r.direction, "direction", "collimated")?,
                }
            }
        };
        Ok(Emitter {
            name: r.name,
            energy: r.energy,
            shape,
        })
    }
}

impl From<Emitter> for RawEmitter {
    fn from(e: Emitter) -> Self {
        let mut raw = RawEmitter {
            tag: ShapeTag::Point,
            name: e.name,
            energy: e.energy,
            position: None,
            from: None,
            to: None,
            direction: None,
        };
        match e.shape {
            EmitterShape::Point { position } => raw.position = Some(position),
            EmitterShape::Cone { position, from, to } => {
                raw.tag = ShapeTag::Cone;
                raw.position = Some(position);
                raw.from = Some(from);
                raw.to = Some(to);
            }
            EmitterShape::Collimated {
                from,
                to,
                direction,
            } => {
                raw.tag = ShapeTag::Collimated;
                raw.from = Some(from);
                raw.to = Some(to);
                raw.direction = Some(direction);
            }
        }
        raw
    }
}

impl Emitter {
    /// An isotropic point source of unit energy.
    pub fn point(name: &str, position: Point) -> Self {
        Self {
            name: name.to_string(),
            energy: Exact::one(),
            shape: EmitterShape::Point { position },
        }
    }

    /// A cone of unit energy, counter-clockwise from `from` to `to`.
    pub fn cone(name: &str, position: Point, from: Point, to: Point) -> Self {
        Self {
            name: name.to_string(),
            energy: Exact::one(),
            shape: EmitterShape::Cone { position, from, to },
        }
    }

    /// A collimated beam of unit energy from the segment `from`–`to` along `direction`.
    pub fn collimated(name: &str, from: Point, to: Point, direction: Point) -> Self {
        Self {
            name: name.to_string(),
            energy: Exact::one(),
            shape: EmitterShape::Collimated {
                from,
                to,
                direction,
            },
        }
    }

    /// Sets the energy (builder style).
    pub fn with_energy(mut self, energy: Exact) -> Self {
        self.energy = energy;
        self
    }

    /// The point the emitter sits at (the start of the source segment for a collimated beam).
    pub fn anchor(&self) -> &Point {
        match &self.shape {
            EmitterShape::Point { position } | EmitterShape::Cone { position, .. } => position,
            EmitterShape::Collimated { from, .. } => from,
        }
    }
}
