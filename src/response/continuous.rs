//! Continuous terms: parts of a response that are densities over time, not impulses.
//!
//! The 1D rod model of subsurface scattering and the 2D diffuse single bounce are such
//! terms. They share one abstraction, [`ContinuousTerm`]: a total mass, a support, the
//! breakpoints where the density is not smooth (onsets, kinks, jumps, integrable
//! singularities), a density for plots, and — what the sensor uses — the mass in a window
//! under a sensor kernel, each with an error bound. A sensor never samples the density: it
//! integrates it.

use crate::sensor::Kernel;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::sync::Arc;

/// A value with an error bound: the true value lies in [value − error, value + error].
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Estimate {
    /// The value.
    pub value: f64,
    /// The bound on |true − value| (an estimate where the method says so, e.g. Gauss–Kronrod).
    pub error: f64,
}

impl Estimate {
    /// An exact value (error 0).
    pub fn exact(value: f64) -> Self {
        Estimate { value, error: 0.0 }
    }
}

/// What happens to a continuous term's density at a breakpoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BreakpointKind {
    /// The density starts (it is zero before).
    Onset,
    /// The density is continuous but its slope jumps.
    Kink,
    /// The density jumps (visibility, a segment's end, an aperture edge).
    Jump,
    /// An integrable singularity, such as the 1/√(t − t₀) onset at a specular point.
    Singularity,
    /// The density ends (it is zero after).
    End,
}

/// A time at which a continuous term's density is not smooth.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Breakpoint {
    /// The time, in optical path length.
    pub time: f64,
    /// What happens there.
    pub kind: BreakpointKind,
}

/// Why a continuous term could not be integrated to its tolerance.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{kind}: {message}")]
pub struct ContinuousError {
    /// The term's kind.
    pub kind: &'static str,
    /// What went wrong.
    pub message: String,
}

/// A density over time that is part of a response.
///
/// Implementors must integrate, not sample: [`ContinuousTerm::mass_in`] is
/// ∫_a^b (h ∗ K)(t) dt = ∫ h(s) [F(b − s) − F(a − s)] ds for a kernel K with cumulative F.
pub trait ContinuousTerm: Debug + Send + Sync {
    /// A short name of the model, as written in reports (`"rod"`, …).
    fn kind(&self) -> &'static str;

    /// The total mass ∫ h(t) dt.
    fn mass(&self) -> Result<Estimate, ContinuousError>;

    /// The support [start, end] of the density (`end` may be `f64::INFINITY`).
    fn support(&self) -> (f64, f64);

    /// The breakpoints, in increasing time.
    fn breakpoints(&self) -> Vec<Breakpoint>;

    /// The density h(t), for plots (it may be infinite at an integrable singularity).
    fn density(&self, t: f64) -> f64;

    /// The mass the sensor kernel spreads into the window [a, b): ∫ h(s)[F(b − s) − F(a − s)] ds.
    fn mass_in(&self, kernel: &Kernel, window: (f64, f64)) -> Result<Estimate, ContinuousError>;

    /// The masses in many windows (override when sharing work across windows pays).
    fn binned(
        &self,
        kernel: &Kernel,
        windows: &[(f64, f64)],
    ) -> Result<Vec<Estimate>, ContinuousError> {
        windows.iter().map(|&w| self.mass_in(kernel, w)).collect()
    }

    /// The model's parameters, for reports.
    fn parameters(&self) -> serde_json::Value;
}

/// A continuous term of a response, with its bounce count.
#[derive(Debug, Clone)]
pub struct Continuous {
    /// The Neumann order k of the term, or `None` when the term sums many orders (the rod
    /// model aggregates every number of backscatterings).
    pub bounces: Option<u32>,
    /// The density.
    pub term: Arc<dyn ContinuousTerm>,
}

impl Continuous {
    /// A term of bounce count `bounces`.
    pub fn new(bounces: Option<u32>, term: impl ContinuousTerm + 'static) -> Self {
        Continuous {
            bounces,
            term: Arc::new(term),
        }
    }
}

impl PartialEq for Continuous {
    /// Two continuous parts are equal when they are the same model with the same parameters.
    fn eq(&self, other: &Self) -> bool {
        self.bounces == other.bounces
            && self.term.kind() == other.term.kind()
            && self.term.parameters() == other.term.parameters()
    }
}

/// The report form of a continuous term: a typed entry with its summary numbers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContinuousReport {
    /// The model's kind.
    pub kind: String,
    /// The Neumann order, or `null` for a sum over orders.
    pub bounces: Option<u32>,
    /// The total mass.
    pub mass: Estimate,
    /// The support [start, end]; `end` is `null` when unbounded.
    pub support: (f64, Option<f64>),
    /// The breakpoints.
    pub breakpoints: Vec<Breakpoint>,
    /// The model's parameters.
    pub parameters: serde_json::Value,
}

impl ContinuousReport {
    /// The report form of a term.
    pub fn of(c: &Continuous) -> Result<Self, ContinuousError> {
        let (lo, hi) = c.term.support();
        Ok(ContinuousReport {
            kind: c.term.kind().to_string(),
            bounces: c.bounces,
            mass: c.term.mass()?,
            support: (lo, hi.is_finite().then_some(hi)),
            breakpoints: c.term.breakpoints(),
            parameters: c.term.parameters(),
        })
    }
}
