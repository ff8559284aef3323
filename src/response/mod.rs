//! The response every solver produces and every consumer (sensor, io, plot, inverse) reads:
//! Dirac terms w·δ(t − τ), each with its bounce count, plus continuous terms (densities over
//! time) each with its bounce count.
//!
//! - [`ImpulseTrain`]: Σ wᵢ δ(t − τᵢ) in canonical form, with its algebra, generic over the
//!   time type ([`crate::time::Time`]) and the weight type ([`crate::Scalar`]).
//! - [`LayeredTrain`]: the same with each term's bounce count (its Neumann order k).
//! - [`ContinuousTerm`] / [`Continuous`]: a density with its mass, support, breakpoints and
//!   its mass in a window under a sensor kernel, with error bounds.
//! - [`AsResponse`]: what a sensor measures — anything that has Dirac terms and continuous
//!   terms (a train, a layered train, an observer's [`crate::Tprf`], or [`WithContinuous`]).

mod continuous;
mod train;

pub use continuous::{
    Breakpoint, BreakpointKind, Continuous, ContinuousError, ContinuousReport, ContinuousTerm,
    Estimate,
};
pub use train::{Impulse, ImpulseTrain, LayeredImpulse, LayeredTrain};

use crate::scalar::Scalar;
use crate::time::Time;
use std::borrow::Cow;

/// A response as a sensor reads it: its Dirac part and its continuous part.
///
/// # Example
/// ```
/// use tprf::response::{AsResponse, WithContinuous};
/// use tprf::ImpulseTrain;
/// let train = ImpulseTrain::from_pairs([(1.0, 0.5)]);
/// assert_eq!(train.impulses().len(), 1);
/// assert!(train.continuous().is_empty());
/// assert_eq!(WithContinuous(&train, &[]).impulses().total_weight(), 0.5);
/// ```
pub trait AsResponse {
    /// The time type of the Dirac terms.
    type Time: Time;
    /// The weight type of the Dirac terms.
    type Weight: Scalar;
    /// The Dirac terms, all bounce layers merged.
    fn impulses(&self) -> Cow<'_, ImpulseTrain<Self::Time, Self::Weight>>;
    /// The continuous terms.
    fn continuous(&self) -> &[Continuous];
}

impl<T: Time, W: Scalar> AsResponse for ImpulseTrain<T, W> {
    type Time = T;
    type Weight = W;
    fn impulses(&self) -> Cow<'_, ImpulseTrain<T, W>> {
        Cow::Borrowed(self)
    }
    fn continuous(&self) -> &[Continuous] {
        &[]
    }
}

impl<T: Time, W: Scalar> AsResponse for LayeredTrain<T, W> {
    type Time = T;
    type Weight = W;
    fn impulses(&self) -> Cow<'_, ImpulseTrain<T, W>> {
        Cow::Owned(self.train())
    }
    fn continuous(&self) -> &[Continuous] {
        &[]
    }
}

/// A Dirac train together with continuous terms, as one response.
#[derive(Debug, Clone, Copy)]
pub struct WithContinuous<'a, T, W = T>(pub &'a ImpulseTrain<T, W>, pub &'a [Continuous]);

impl<T: Time, W: Scalar> AsResponse for WithContinuous<'_, T, W> {
    type Time = T;
    type Weight = W;
    fn impulses(&self) -> Cow<'_, ImpulseTrain<T, W>> {
        Cow::Borrowed(self.0)
    }
    fn continuous(&self) -> &[Continuous] {
        self.1
    }
}
