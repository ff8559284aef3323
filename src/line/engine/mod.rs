//! The run: the Neumann series summed in time order with merging.
//!
//! - **Plans.** Every `Propagate`/`Scatter` step is precomputed per (real interface, side of
//!   arrival): the multipliers of the reflected and transmitted children, what each child's
//!   hop gives to observers, media and the outside, and what the interface absorbs.
//! - **Arithmetic.** In f64 mode a weight is an `f64`. In exact mode a weight is a
//!   non-negative integer numerator N over the implicit denominator D0·Dᵏ, where k is the
//!   wavefront's bounce count, D0 the common denominator of the emissions and D that of every
//!   scattering multiplier. Scattering multiplies N by an integer and merging adds integers:
//!   no gcd, and `u128` with checked arithmetic that promotes to arbitrary precision. The
//!   result is converted to reduced rationals once, at the end.
//! - **Frontier.** Times are integer ticks. With fixed-width ticks (`i64`, `i128`) the live
//!   wavefronts sit in a calendar ring: O(1) insertion into the slot of their time, and
//!   wavefronts that meet are merged when their time comes (sorted by time, interface, side
//!   and bounce count). A slot holds 2^shift ticks, the shift chosen so that the longest hop
//!   spans at most 2^[`frontier::RING_SLOTS`] slots: on a coarse quantum a slot is one tick, on
//!   a fine one (positions written as long decimals) it holds many, so the ring's size and
//!   the slots a run scans follow the world's times, not the quantum's resolution. With
//!   arbitrary-precision ticks a binary heap with a hash map does the same.
//!
//! The sections: [`ticks`] (times on the quantum), [`arith`] (weights), [`plan`]
//! (`Propagate`/`Scatter` precomputed), [`frontier`] (live wavefronts) and [`run`] (the series
//! in time order, and the conversion of its result).

mod arith;
mod frontier;
mod plan;
mod run;
mod ticks;

pub(crate) use ticks::time_quantum;

pub(super) use run::render;
