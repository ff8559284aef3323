//! The 2D model: scenes of line segments in the plane (the seed's 2D world), with mirrors,
//! thin transmitters, dielectrics, absorbers, virtual and boundary segments; media regions;
//! point, cone and collimated emitters; point observers and pinhole cameras.
//!
//! - [`scene`]: the scene format ([`SceneSpec`], JSON tagged `"dimension": 2`) and its
//!   validation into a [`Scene`];
//! - [`geometry`]: exact predicates on rational points;
//! - [`material`], [`emitter`], [`observer`]: what segments, emitters and observers are;
//! - [`shapes`]: boxes, V shapes, slabs, prisms;
//! - [`diffuse`]: Lambertian segments' exact single-bounce response (continuous terms);
//! - [`montecarlo`]: an independent Monte Carlo transient path tracer (cross-checks);
//! - [`render`]: the transport (beam tracing) and its result; [`chain_time`]: arrival times;
//!   [`fresnel`]: oblique Fresnel, Snell, total internal reflection;
//! - [`report`]: the render as a `tprf-render/2` report;
//! - [`streak`]: streak images through the sensor; [`flight`]: wavefronts at a time;
//!   [`plot`]: scene diagrams, streak images, light-in-flight frames and GIFs.
//!
//! # Units and conventions
//!
//! Time is optical path length (c = 1): a length d in a medium of index n takes time n·d.
//! Radiometry is flatland's (REFERENCE §5): an isotropic point source of energy Φ has
//! intensity I = Φ/(2π) per radian, and a point at distance r reads I·cos θ / r (1/r, not
//! 1/r²). What each observer's reading means is named by its [`Definition`] (see
//! [`observer`]).

mod arith;
mod arrival;
mod beam;
mod chain;
pub mod chain_time;
pub mod diffuse;
pub mod emitter;
mod energy;
mod fan;
pub mod flight;
pub mod fresnel;
pub mod geometry;
pub mod material;
pub mod montecarlo;
pub mod observer;
pub mod plot;
mod refract;
pub mod render;
pub mod report;
// A scene error names the field, the value and the segments or media involved, so it is a few
// strings wide; it is returned once per validation, never in a hot loop.
#[allow(clippy::result_large_err)]
pub mod scene;
pub mod shapes;
pub mod streak;

pub use chain_time::{ChainTime, TracedTime};
pub use emitter::{Emitter, EmitterShape};
pub use geometry::Point;
pub use material::{Coefficients, Material};
pub use observer::{Camera, Definition, Observer, PointObserver, Sector};
pub use render::{
    render, BeamLeg, BeamTree, ChainInfo, LedgerError, PlaneRender, PlaneStats, RenderOptions,
    TermView, PLANE_ARRIVAL_BYTES, PLANE_BEAM_BYTES, PLANE_EVENT_BYTES, PLANE_LEG_BYTES,
};
pub use scene::{
    is_scene_json, load_scene, parse_scene, parse_scene_file, Medium, MediumProperties, MediumSpec,
    PolygonSpec, Scene, SceneError, SceneSpec, Segment, SegmentSpec,
};
