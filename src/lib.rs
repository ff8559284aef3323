//! # tprf: exact transient light transport
//!
//! If a scene is hit by an infinitely short pulse of light, what does an observer see over
//! time? tprf answers with the Transient Photometric Response Function (TPRF) of Smith,
//! Skorupski and Davis, computed as an exact sum of weighted, time-shifted Dirac terms
//! Σ wᵢ δ(t − τᵢ), by propagating wavefronts through an interface graph: the Neumann series
//! R* = R0 + G R0 + G² R0 + … of the transient rendering equation R* = R0 + G R*.
//!
//! Time is optical path length (c = 1). Weights are energies.
//!
//! The modules follow the seed's pipeline:
//!
//! | stage | module |
//! |---|---|
//! | numbers: exact rationals and `f64` | [`scalar`] |
//! | impulse trains Σ wᵢ δ(t − τᵢ) and bounce layers | [`train`] |
//! | worlds: interfaces, cells (media), emitters, observers | [`world`] |
//! | `Propagate`, `Scatter`, the Neumann series, budgets, the energy ledger | [`transport`] |
//! | the explicit wavefront tree and unmerged paths | [`wavefront`] |
//! | the steady state (Id − G) R* = R0 | [`steady`] |
//! | sensors: envelopes, kernels, bins, ambient light, noise | [`sensor`] |
//! | inverse applications: matching, ranging, peeling, subsurface scattering | [`inverse`] |
//! | files: world JSON, reports | [`io`] |
//! | figures | [`plot`] |
//! | the built-in worlds | [`builtin`] |
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod builtin;
pub mod inverse;
pub mod io;
pub mod plot;
pub mod scalar;
pub mod sensor;
pub mod steady;
pub mod train;
pub mod transport;
pub mod wavefront;
pub mod world;

pub use io::{load_world, parse_world, RenderReport};
pub use scalar::{format_exact, parse_exact, Exact, Scalar};
pub use sensor::{Bins, Envelope, Kernel, Measurement, Noise, Sensor, SensorError, Signal};
pub use steady::{steady_state, SteadyError, SteadyState};
pub use train::{Impulse, ImpulseTrain, LayeredImpulse, LayeredTrain};
pub use transport::{render, Budget, Direction, EnergyLedger, Render, Stop, StopReason, Tprf};
pub use wavefront::{
    unmerged_render, wavefront_tree, WavefrontEvent, WavefrontNode, WavefrontTree,
};
pub use world::{
    Coefficients, Emitter, Interface, InterfaceKind, Medium, Observer, ScatteringKernel, World,
    WorldError, WorldSpec,
};

/// The README's Rust examples, run as doctests so they cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
