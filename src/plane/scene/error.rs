//! Why a scene is invalid: [`SceneError`], naming the field and the value.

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

pub(super) fn invalid(field: impl Into<String>, message: impl Into<String>) -> SceneError {
    SceneError::Invalid {
        field: field.into(),
        message: message.into(),
    }
}
