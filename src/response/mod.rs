//! The response every solver produces and every consumer reads: the TPRF as a sum of Dirac
//! terms w·δ(t − τ), each with its bounce count.
//!
//! - [`ImpulseTrain`]: Σ wᵢ δ(t − τᵢ) in canonical form, with its algebra.
//! - [`LayeredTrain`]: the same with each term's bounce count (its Neumann order k).

mod train;

pub use train::{Impulse, ImpulseTrain, LayeredImpulse, LayeredTrain};
