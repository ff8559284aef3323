//! Inverse applications: recovering scene properties from transient responses.
//!
//! The seed report ("Transient Rendering", Smith, Skorupski, Davis) lists as applications
//! range finding, estimating subsurface scattering and decomposing a TPRF into layers. This
//! module holds the self-contained mathematical pieces:
//!
//! - [`peel`](mod@peel): an exact forward model of 1D interface stacks (power series in the delay
//!   variable, exact rationals) and exact **layer peeling**, which recovers every interface
//!   reflectance and position from one reflection response.
//! - [`rod`]: the 1D subsurface-scattering **rod model** R(t) = e^{−(μa+μb)t} I1(μb t)/t
//!   (I1 and the adaptive quadrature from [`crate::numerics`]), its integrals with an error
//!   estimate, the Kubelka–Munk total R∞ and the equivalent microgeometry stack.
//! - [`range`]: first-surface **range estimators** on sampled waveforms (constant-fraction
//!   timing, Gaussian decomposition by Levenberg–Marquardt).
//! - [`fisher`]: **Fisher information** and the **Cramér–Rao bound** for a parametric mean
//!   waveform in white Gaussian or Poisson noise.
//! - [`probe`]: the scene the stack applications share (a boundary, an emitter and an
//!   observer in front of a stack) and exact world values from `f64` parameters.
//!
//! and the applications built on them and on the real engine ([`crate::line::render`] and the
//! [`crate::sensor`] model):
//!
//! - [`matching`]: the general **candidate-matching** engine: a family θ ↦ world ↦ expected
//!   measurement, a Gaussian or Poisson likelihood, a parallel coarse grid then Nelder–Mead,
//!   the estimate with its Cramér–Rao and curvature uncertainties, likelihood slices and a
//!   stop reason.
//! - [`ranging`]: **range finding** to the first surface by CFD, Gaussian decomposition and
//!   matching, and the table of error against SNR and pulse width beside the CRB.
//! - [`layers`]: **hidden interfaces**: exact peeling of the engine's exact train back to the
//!   world, and a noisy band-limited recovery (deconvolution, approximate peeling, matching).
//! - [`sss`]: **subsurface scattering**: the rod as a continuous term binned by the sensor
//!   with an error bound, its microgeometry through the engine, and (μa, μb) (and optionally
//!   the pulse energy) by matching.
//!
//! The applications depend on the pieces, the matching engine and the engine below them,
//! never on each other. Their figures are drawn with [`crate::plot::plot_lines`].
//!
//! # Conventions
//!
//! - Time is optical path length (c = 1); a layer of thickness d and index n has round-trip
//!   delay 2·n·d. Weights are energies (incoherent light).
//! - Stacks ([`peel::Stack`]): side-symmetric interfaces (R, T), layers with a round-trip
//!   delay and a one-way transmittance a; `origin` is the arrival time of the first return.
//!   Exact series live on the common quantum q = gcd of the delays.
//! - Waveforms are sampled on the sensor's [`crate::sensor::Bins`]: bin i covers
//!   [start + i·w, start + (i + 1)·w) and its sample is attributed to the bin centre.
//! - Range for a co-located emitter and sensor: (t − t_offset)/2.
//!
//! Units follow the crate: time is optical path length (c = 1). Bad inputs are reported as
//! [`InverseError`] values naming the offending field and value; nothing here panics on bad
//! data.

pub mod fisher;
pub mod layers;
pub mod matching;
pub mod peel;
pub mod probe;
pub mod range;
pub mod ranging;
pub mod rod;
pub mod sss;
pub mod velocity;

pub use fisher::{cramer_rao, crb_std, fisher_gaussian, fisher_poisson};
pub use peel::{forward_exact, forward_f64, peel, PeelOptions, Stack, StackInterface, StackLayer};
pub use range::{
    range_from_time, CfdConfig, GaussianComponent, GaussianFit, GaussianFitConfig, RangeEstimate,
};
pub use rod::RodModel;

/// Why an inverse computation could not be done.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InverseError {
    /// A measurement (train, waveform, parameter vector) has no entries.
    #[error("the measurement `{what}` is empty")]
    EmptyMeasurement {
        /// Which input was empty.
        what: &'static str,
    },
    /// A parameter has a value outside its domain (NaN, negative, zero where positive is
    /// required, …).
    #[error("invalid `{name}` = {value}: {why}")]
    InvalidParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value, as text.
        value: String,
        /// What is required of it.
        why: &'static str,
    },
    /// An interval [start, end) that is empty, inverted or not finite.
    #[error("invalid range `{name}` = [{start}, {end}): it must be finite with start < end")]
    InvalidRange {
        /// The range's name.
        name: &'static str,
        /// Its start, as text.
        start: String,
        /// Its end, as text.
        end: String,
    },
    /// A term that should be the local reflectance of an interface is not in (0, 1].
    #[error("the return at t = {time} has weight {value}, which is not a reflectance in (0, 1] (interface {index})")]
    InvalidReflectance {
        /// The index of the interface being peeled.
        index: usize,
        /// The arrival time of the offending term, as text.
        time: String,
        /// Its weight, as text.
        value: String,
    },
    /// The train ends before every expected interface was resolved.
    #[error("the response up to the horizon t = {horizon} resolves only {resolved} of the {expected} expected interfaces; extend the horizon")]
    TooShort {
        /// How many interfaces were resolved.
        resolved: usize,
        /// How many were expected.
        expected: usize,
        /// The horizon, as text.
        horizon: String,
    },
    /// The data cannot come from the assumed forward model.
    #[error("the response is inconsistent with the model at interface {index}: {why}")]
    Inconsistent {
        /// The interface (or component) index where the contradiction showed.
        index: usize,
        /// What contradicts the model.
        why: String,
    },
    /// A matrix that must be inverted is singular (the parameters are not identifiable).
    #[error(
        "the {what} matrix is singular: the parameters are not all identifiable from the data"
    )]
    Singular {
        /// Which matrix.
        what: &'static str,
    },
    /// No pulse was found in a waveform.
    #[error("no pulse found: {why}")]
    NoPulse {
        /// What was looked for.
        why: String,
    },
    /// An input has the wrong number of entries (e.g. measurement bins that disagree with
    /// the model's bins).
    #[error("{what} has {got} entries, but the model has {expected}")]
    LengthMismatch {
        /// What has the wrong length.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length the model needs.
        expected: usize,
    },
    /// Two returns whose kernels overlap in the bins: no window holds the first k alone.
    #[error("returns {first} and {next} overlap: return {first} (t = {time_first}) reaches the bins until {end} (the end of its kernel's support, rounded up to a bin edge), return {next} (t = {time_next}) from {start}; the precision of the first {first} returns alone is not defined (use a shorter pulse or response, or fewer returns)")]
    OverlappingReturns {
        /// The k of the first k returns (1-based).
        first: usize,
        /// The next return (k + 1).
        next: usize,
        /// Return k's arrival time.
        time_first: f64,
        /// The window end after return k's kernel.
        end: f64,
        /// Return k + 1's arrival time.
        time_next: f64,
        /// Where return k + 1's kernel starts.
        start: f64,
    },
    /// The forward model (the transport engine or the sensor) failed.
    #[error("the forward model failed in the {what}: {why}")]
    Forward {
        /// Which stage failed (`"render"`, `"sensor"`, `"world"`).
        what: &'static str,
        /// The underlying error.
        why: String,
    },
    /// A computation would need more work than allowed.
    #[error("{what} needs {needed} terms, more than the limit {limit}")]
    TooLarge {
        /// What was being computed.
        what: &'static str,
        /// How many terms it needs.
        needed: String,
        /// The limit.
        limit: usize,
    },
    /// A numerical method ([`crate::numerics`]) failed in a way that has no variant above: a
    /// non-finite integrand or model, or a tolerance not met.
    #[error(transparent)]
    Numerics(crate::numerics::NumericsError),
}

impl From<crate::numerics::NumericsError> for InverseError {
    /// Keeps the shape of the error: an empty input, a bad parameter and a length mismatch
    /// become the same variants here; the rest are wrapped.
    fn from(e: crate::numerics::NumericsError) -> Self {
        use crate::numerics::NumericsError as N;
        match e {
            N::Empty { what } => InverseError::EmptyMeasurement { what },
            N::InvalidParameter { name, value, why } => {
                InverseError::InvalidParameter { name, value, why }
            }
            N::LengthMismatch {
                what,
                got,
                expected,
            } => InverseError::LengthMismatch {
                what,
                got,
                expected,
            },
            other => InverseError::Numerics(other),
        }
    }
}

/// Checks that `value` is finite, naming it in the error otherwise (the numerics layer's
/// check, as an [`InverseError::InvalidParameter`]).
pub(crate) fn check_finite(name: &'static str, value: f64) -> Result<f64, InverseError> {
    Ok(crate::numerics::check_finite(name, value)?)
}

/// Checks that `value` is finite and > 0.
pub(crate) fn check_positive(name: &'static str, value: f64) -> Result<f64, InverseError> {
    Ok(crate::numerics::check_positive(name, value)?)
}

/// Checks that `value` is finite and ≥ 0.
pub(crate) fn check_nonnegative(name: &'static str, value: f64) -> Result<f64, InverseError> {
    Ok(crate::numerics::check_nonnegative(name, value)?)
}

/// Checks a sampled measurement: non-empty ([`InverseError::EmptyMeasurement`] naming
/// `what`), `expected` samples long ([`InverseError::LengthMismatch`] naming `bins_what`), and
/// every sample finite ([`InverseError::InvalidParameter`] naming `what` and the sample).
pub(crate) fn check_samples(
    samples: &[f64],
    expected: usize,
    what: &'static str,
    bins_what: &'static str,
) -> Result<(), InverseError> {
    if samples.is_empty() {
        return Err(InverseError::EmptyMeasurement { what });
    }
    if samples.len() != expected {
        return Err(InverseError::LengthMismatch {
            what: bins_what,
            got: samples.len(),
            expected,
        });
    }
    if let Some((i, v)) = samples.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(InverseError::InvalidParameter {
            name: what,
            value: format!("sample {i} = {v}"),
            why: "every sample must be finite",
        });
    }
    Ok(())
}
