//! The sensor model: turning an exact TPRF into plausible, binned, noisy measurements.
//!
//! This is the seed's model (Smith, Skorupski, Davis, "Sensor Modeling", "Composition",
//! "Noise"):
//!
//! ```text
//! Measurement_i = ∫_{window_i} (TPRF ∗ LightEnvelope ∗ DetectorResponse)(t) dt
//!                 + ambient · |window_i| + noise_i
//! ```
//!
//! * The seed's *sensitivity envelope* of sample i is split into two factors: the
//!   **detector response** (impulse response / timing jitter, the same for every sample) and
//!   the **window** of sample i (a box over the bin, an ideal integrating shutter). By
//!   associativity, the light [`Envelope`] and the detector response combine into one
//!   symbolic [`Kernel`], and sample i is `∫_{window_i} (train ∗ kernel)(t) dt`.
//! * An [`ImpulseTrain`](crate::ImpulseTrain) convolved with a kernel is a [`Signal`]: a
//!   symbolic sum of shifted, scaled kernels. Nothing is sampled until you ask.
//! * Windows are a uniform histogram [`Bins`] (`start_opl`, `bin_width_opl`,
//!   `temporal_bins` of mitransient/tal: bin i covers `[start + i·w, start + (i+1)·w)`) or
//!   arbitrary [`Window`]s. With box and Dirac envelopes, exact trains and exact windows the
//!   expectation is an exact rational; Gaussians and exponentials go through `f64` closed
//!   forms (erf, exponentials).
//! * [`Noise`] sources (shot, dark counts, Gaussian read noise, quantisation) are seeded and
//!   reproducible; the noise-free expectation is kept beside every noisy sample in a
//!   [`Measurement`].
//! * [`output`] writes measurements as JSON, CSV or NumPy `.npy`, atomically.
//!
//! Time is optical path length (c = 1, metres of light travel); weights are energies
//! (joules when photon counts are involved).
//!
//! # Example
//! ```
//! use tprf::sensor::{Bins, Envelope, Sensor};
//! use tprf::{parse_exact as q, ImpulseTrain};
//! // Two impulses, 1 at t = 1/2 and 1/2 at t = 5/2, a box pulse of width 1, bins of width 1.
//! let train = ImpulseTrain::from_pairs([(q("1/2")?, q("1")?), (q("5/2")?, q("1/2")?)]);
//! let bins: Bins = "0,1,4".parse()?;
//! let sensor = Sensor::new("box:1".parse()?, Envelope::Dirac, bins.into())?;
//! let m = sensor.measure(&train, 7)?;
//! // The box [1/2, 3/2) splits the first impulse evenly over bins 0 and 1.
//! let exact = m.expected_exact.unwrap();
//! assert_eq!(exact, vec![q("1/2")?, q("1/2")?, q("1/4")?, q("1/4")?]);
//! assert_eq!(m.noisy, m.expected); // no noise sources: the noisy sample is the expectation
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

//! # Wiring a command line
//! Every option of a `tprf measure WORLD.json --pulse gaussian:0.05 --bins 0,0.01,1000
//! --ambient 0.1 --noise gaussian:0.01 --seed 7 --format csv` has a parser here:
//!
//! ```
//! use tprf::sensor::{output, Bins, Envelope, Noise, OutputFormat, Sensor};
//! # let train = tprf::ImpulseTrain::from_pairs([(0.5, 1.0), (2.5, 0.5)]);
//! let (pulse, bins, ambient, noise, seed, format) =
//!     ("gaussian:0.05", "0,0.01,1000", "0.1", ["gaussian:0.01"], 7, "csv");
//! let mut sensor = Sensor::new(pulse.parse()?, Envelope::Dirac, bins.parse::<Bins>()?.into())?
//!     .with_ambient(tprf::parse_exact(ambient)?)?;
//! for n in noise {
//!     sensor = sensor.with_noise(n.parse::<Noise>()?)?;
//! }
//! let m = sensor.measure(&train, seed)?;
//! let mut out = Vec::new(); // or output::write(&m, format, "out/m.csv")
//! output::write_to(&m, format.parse::<OutputFormat>()?, &mut out)?;
//! assert_eq!(String::from_utf8(out)?.lines().count(), 1001);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

mod envelope;
mod horizon;
mod kernel;
mod measure;
pub mod noise;
pub mod output;
mod piecewise;
mod sampling;
mod signal;

pub use envelope::{Envelope, MAX_ENVELOPE_PARAMETER, MIN_ENVELOPE_PARAMETER};
pub use horizon::{Completeness, WINDOW_TOLERANCE};
pub use kernel::{Kernel, EXPONENTIAL_CUTOFF_DECAYS, GAUSSIAN_CUTOFF_SIGMAS, MAX_BOXES};
pub use measure::{Measurement, Sensor};
pub use noise::{Noise, PLANCK, SPEED_OF_LIGHT};
pub use output::OutputFormat;
pub use sampling::{Bins, Sampling, Window, MAX_BINS};
pub use signal::{Expectation, Signal};

use crate::scalar::{parse_exact, Exact};

/// Everything that can go wrong in the sensor model. Each variant names the offending field
/// and value and says why it is rejected.
#[derive(Debug, thiserror::Error)]
pub enum SensorError {
    /// A numeric parameter is out of its domain (negative width, NaN σ, …).
    #[error("{field} = {} is invalid: {why}", crate::scalar::shorten(value))]
    InvalidParameter {
        /// The parameter, e.g. `"gaussian sigma"`.
        field: &'static str,
        /// The value that was given, as text.
        value: String,
        /// Why it is rejected.
        why: &'static str,
    },
    /// A histogram with zero bins.
    #[error("bins count = 0 is invalid: a measurement needs at least one bin")]
    ZeroBins,
    /// A histogram or window list larger than [`MAX_BINS`].
    #[error("bins count = {count} is invalid: it exceeds the cap of {cap} samples (each sample costs several f64s of memory and its output text)")]
    TooManyBins {
        /// The requested number of samples.
        count: u128,
        /// The cap, [`MAX_BINS`].
        cap: u64,
    },
    /// A term of the impulse train is not finite.
    #[error("train term {index}: {field} = {value} is invalid: it is not finite")]
    NonFiniteTrain {
        /// The index of the term in the train.
        index: usize,
        /// `"time"` or `"weight"`.
        field: &'static str,
        /// The value.
        value: f64,
    },
    /// A combination of envelopes with no closed form implemented here.
    #[error("unsupported kernel: {0}")]
    UnsupportedKernel(String),
    /// A specification string (`"gaussian:0.05"`, `"0,0.01,1000"`, …) could not be parsed.
    #[error("cannot parse {what} \"{}\": {why}", crate::scalar::shorten(text))]
    Parse {
        /// What was being parsed, e.g. `"envelope"`.
        what: &'static str,
        /// The text given.
        text: String,
        /// What is wrong, and what is expected instead.
        why: String,
    },
    /// Writing an output failed; nothing was left at `path`.
    #[error("writing {path}: {source}")]
    Io {
        /// The destination.
        path: String,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// An output path cannot be written (see [`crate::io::output`]).
    #[error(transparent)]
    Output(#[from] crate::io::output::OutputError),
    /// Serialising to JSON failed.
    #[error("serialising the measurement to JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// Writing a `.npy` array failed.
    #[error("writing the .npy array: {0}")]
    Npy(String),
    /// A continuous term of the response could not be integrated to its tolerance.
    #[error("continuous term {0}")]
    Continuous(#[from] crate::response::ContinuousError),
}

/// Shorthand for results in this module.
pub type Result<T, E = SensorError> = std::result::Result<T, E>;

/// An `f64` for a message: plainly when moderate, in exponent form when huge or tiny
/// (`1e308`, not 309 digits).
pub(crate) fn float_text(x: f64) -> String {
    if x != 0.0 && x.is_finite() && !(1e-6..1e16).contains(&x.abs()) {
        format!("{x:e}")
    } else {
        x.to_string()
    }
}

pub(crate) fn invalid(field: &'static str, value: impl ToString, why: &'static str) -> SensorError {
    SensorError::InvalidParameter {
        field,
        value: value.to_string(),
        why,
    }
}

/// Rejects a non-finite or negative `f64` parameter.
pub(crate) fn check_nonnegative(field: &'static str, x: f64) -> Result<()> {
    if !x.is_finite() {
        return Err(invalid(field, float_text(x), "it must be a finite number"));
    }
    if x < 0.0 {
        return Err(invalid(field, float_text(x), "it must not be negative"));
    }
    Ok(())
}

/// Rejects a non-finite or non-positive `f64` parameter.
pub(crate) fn check_positive(field: &'static str, x: f64) -> Result<()> {
    check_nonnegative(field, x)?;
    if x == 0.0 {
        return Err(invalid(
            field,
            float_text(x),
            "it must be strictly positive",
        ));
    }
    Ok(())
}

/// Time units accepted by the spec parsers, as (suffix, metres of optical path per unit).
/// Longest suffixes first so that `"ns"` is not read as `"s"`.
const TIME_UNITS: [(&str, &str); 7] = [
    ("fs", "299792458/1000000000000000"),
    ("ps", "299792458/1000000000000"),
    ("ns", "299792458/1000000000"),
    ("us", "299792458/1000000"),
    ("ms", "299792458/1000"),
    ("s", "299792458"),
    ("m", "1"),
];

/// Parses an exact time: a rational in optical path length (metres), or with a unit suffix
/// `m`, `s`, `ms`, `us`, `ns`, `ps`, `fs` (seconds are converted exactly with
/// c = 299 792 458 m/s).
pub(crate) fn parse_time(what: &'static str, text: &str) -> Result<Exact> {
    let t = text.trim();
    let (number, factor) = TIME_UNITS
        .iter()
        .find_map(|(suffix, factor)| t.strip_suffix(suffix).map(|n| (n, *factor)))
        .unwrap_or((t, "1"));
    let value = match parse_exact(number) {
        Ok(v) => v,
        // A unit typo such as `10xs`: name the whole token and the units, not `10x`.
        Err(_) if number != t || t.ends_with(|c: char| c.is_ascii_alphabetic()) => {
            return Err(SensorError::Parse {
                what,
                text: crate::scalar::shorten(text),
                why: format!(
                    "\"{}\" is not a time: write a rational number (optical path length), \
                     optionally followed by a unit m, s, ms, us, ns, ps or fs, e.g. `0.01` or `33ps`",
                    crate::scalar::shorten(t)
                ),
            })
        }
        Err(e) => {
            return Err(SensorError::Parse {
                what,
                text: crate::scalar::shorten(text),
                why: e.to_string(),
            })
        }
    };
    let unit = parse_exact(factor).map_err(|e| SensorError::Parse {
        what,
        text: factor.to_string(),
        why: e.to_string(),
    })?;
    Ok(value * unit)
}
