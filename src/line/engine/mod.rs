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
//! - **Frontier.** Times are integer ticks. When every hop is short (in ticks) the live
//!   wavefronts sit in a ring of per-tick buckets (a calendar queue): O(1) insertion, and
//!   wavefronts that meet are merged when their bucket is processed (sorted by interface,
//!   side and bounce count). Otherwise (hops longer than `MAX_RING` ticks, on a fine time
//!   quantum) a binary heap with a hash map does the same.
//!
//! The sections: [`ticks`] (times on the quantum), [`arith`] (weights), [`plan`]
//! (`Propagate`/`Scatter` precomputed), [`frontier`] (live wavefronts) and [`run`] (the series
//! in time order, and the conversion of its result).

mod arith;
mod frontier;
mod plan;
mod run;
mod ticks;

pub(super) use run::render;
