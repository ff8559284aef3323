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
//! The modules follow the seed's pipeline, world → transport → response → sensor → inverse:
//!
//! | stage | module |
//! |---|---|
//! | numbers: exact rationals and `f64` | [`scalar`] |
//! | times: rational, float, and (for 2D) certified | [`time`] |
//! | the response: impulse trains Σ wᵢ δ(t − τᵢ) and bounce layers | [`response`] |
//! | budgets, stop reasons, the energy ledger, the render result | [`transport`] |
//! | two-sided elements: which side's coefficients light reads | [`sided`] |
//! | the 1D model: line worlds, `Propagate`/`Scatter`, the Neumann series, wavefront trees, the steady state, line figures | [`line`] |
//! | the 2D model: scenes of segments, media, emitters, observers and cameras, beam tracing, streak images, light in flight | [`plane`] |
//! | sensors: envelopes, kernels, bins, ambient light, noise | [`sensor`] |
//! | inverse applications: matching, ranging, peeling, subsurface scattering | [`inverse`] |
//! | files: world JSON, reports | [`io`] |
//! | numerics: quadrature, optimisation, special functions, interval arithmetic | [`numerics`] |
//! | figures shared by every dimension | [`plot`] |
//! | the built-in worlds | [`builtin`] |
//! | exact references for other renderers (mitransient scenes with their exact histograms) | [`export`] |
#![deny(missing_docs)]
#![forbid(unsafe_code)]

pub mod builtin;
pub mod export;
pub mod inverse;
pub mod io;
pub mod line;
pub mod numerics;
pub mod plane;
pub mod plot;
pub mod response;
pub mod scalar;
pub mod sensor;
pub mod sided;
pub mod time;
pub mod transport;

pub use response::{Impulse, ImpulseTrain, LayeredImpulse, LayeredTrain};
pub use scalar::{format_exact, parse_exact, Exact, Scalar};
pub use transport::{Budget, EnergyLedger, Render, Stop, StopReason, Tprf};

/// The README's Rust examples, run as doctests so they cannot go stale.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
