//! # tprf: exact transient light transport
//!
//! If a scene is hit by an infinitely short pulse of light, what does an observer see over
//! time? tprf answers with the Transient Photometric Response Function (TPRF) of Smith,
//! Skorupski and Davis, computed as an exact sum of weighted, time-shifted Dirac terms
//! Σ wᵢ δ(t − τᵢ), by propagating wavefronts through an interface graph: the Neumann series
//! R* = R0 + G R0 + G² R0 + … of the transient rendering equation R* = R0 + G R*.
//!
//! Time is optical path length (c = 1). Weights are energies.
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod plot;
pub mod scalar;
pub mod train;
pub mod world;

pub use scalar::{format_exact, parse_exact, Exact, Scalar};
pub use train::{Impulse, ImpulseTrain, LayeredImpulse, LayeredTrain};
pub use world::{
    Coefficients, Emitter, Interface, InterfaceKind, Medium, Observer, ScatteringKernel, World,
    WorldError, WorldSpec,
};
pub mod transport;
pub use transport::{render, Budget, Direction, EnergyLedger, Render, Stop, StopReason, Tprf};
pub mod wavefront;
pub use wavefront::{
    unmerged_render, wavefront_tree, WavefrontEvent, WavefrontNode, WavefrontTree,
};
