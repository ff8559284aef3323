//! Numerics shared by every stage: one implementation of each method.
//!
//! The submodules are added as the methods move here from the stages that first needed them
//! (quadrature, optimisation, special functions, interval arithmetic).

pub mod interval;
