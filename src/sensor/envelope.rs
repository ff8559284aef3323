//! Light pulse and detector response envelopes: a closed set of unit-area shapes.

use super::{invalid, parse_time, Result, SensorError};
use crate::scalar::{format_exact, serde_exact, Exact};
use num_traits::{Signed, Zero};
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// A unit-area envelope in time (optical path length): the shape of a light pulse or of a
/// detector's impulse response.
///
/// Conventions (all of unit area):
/// * `Dirac`: δ(t), the ideal instantaneous pulse / detector.
/// * `Box { width }`: 1/width on `[0, width)`. It **starts at 0** (causal), like a shutter
///   opening at the impulse; it is *not* centred.
/// * `Gaussian { sigma }`: the normal density of standard deviation σ, **centred at 0**.
/// * `Exponential { decay }`: (1/decay)·e^(−t/decay) for t ≥ 0 (one-sided, starting at 0);
///   `decay` is the 1/e time constant.
///
/// Parameters are exact rationals; the Gaussian and the exponential are evaluated in `f64`.
///
/// # Example
/// ```
/// use tprf::sensor::Envelope;
/// let e: Envelope = "gaussian:0.05".parse()?;
/// assert_eq!(e, Envelope::Gaussian { sigma: tprf::parse_exact("1/20")? });
/// assert_eq!(e.to_string(), "gaussian:1/20");
/// assert!("box:-1".parse::<Envelope>().is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Envelope {
    /// δ(t).
    Dirac,
    /// 1/width on `[0, width)`.
    Box {
        /// The width (> 0).
        #[serde(with = "serde_exact")]
        width: Exact,
    },
    /// Normal density of standard deviation `sigma` (> 0), centred at 0.
    Gaussian {
        /// The standard deviation σ (> 0).
        #[serde(with = "serde_exact")]
        sigma: Exact,
    },
    /// (1/decay)·e^(−t/decay) for t ≥ 0.
    Exponential {
        /// The 1/e time constant (> 0).
        #[serde(with = "serde_exact")]
        decay: Exact,
    },
}

impl Envelope {
    /// Checks the parameter: widths, σ and decays must be strictly positive.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Envelope;
    /// let bad = Envelope::Box { width: tprf::parse_exact("0")? };
    /// let err = bad.validate().unwrap_err().to_string();
    /// assert!(err.contains("Envelope::Box.width = 0"), "{err}");
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn validate(&self) -> Result<()> {
        let (field, x) = match self {
            Envelope::Dirac => return Ok(()),
            Envelope::Box { width } => ("Envelope::Box.width", width),
            Envelope::Gaussian { sigma } => ("Envelope::Gaussian.sigma", sigma),
            Envelope::Exponential { decay } => ("Envelope::Exponential.decay", decay),
        };
        if x.is_negative() {
            return Err(invalid(field, format_exact(x), "it must not be negative"));
        }
        if x.is_zero() {
            return Err(invalid(
                field,
                format_exact(x),
                "it must be strictly positive (use `dirac` for an instantaneous envelope)",
            ));
        }
        Ok(())
    }
}

impl Envelope {
    /// The same shape stretched in time by `factor` > 0 (still of unit area): a box of width
    /// w becomes w·factor, σ becomes σ·factor, a decay d becomes d·factor; a Dirac stays a
    /// Dirac. A pulse reflected by a moving mirror of Doppler factor D has its duration
    /// scaled by 1/D: its envelope is `stretched(1/D)`.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Envelope;
    /// use tprf::parse_exact as q;
    /// let e: Envelope = "box:1".parse()?;
    /// assert_eq!(e.stretched(&q("2")?)?, "box:2".parse()?);
    /// assert!(e.stretched(&q("0")?).is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn stretched(&self, factor: &Exact) -> Result<Envelope> {
        if !factor.is_positive() {
            return Err(invalid(
                "Envelope::stretched.factor",
                format_exact(factor),
                "a time stretch must be strictly positive",
            ));
        }
        let f = factor.clone();
        Ok(match self {
            Envelope::Dirac => Envelope::Dirac,
            Envelope::Box { width } => Envelope::Box {
                width: width.clone() * f,
            },
            Envelope::Gaussian { sigma } => Envelope::Gaussian {
                sigma: sigma.clone() * f,
            },
            Envelope::Exponential { decay } => Envelope::Exponential {
                decay: decay.clone() * f,
            },
        })
    }
}

impl fmt::Display for Envelope {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Envelope::Dirac => write!(f, "dirac"),
            Envelope::Box { width } => write!(f, "box:{}", format_exact(width)),
            Envelope::Gaussian { sigma } => write!(f, "gaussian:{}", format_exact(sigma)),
            Envelope::Exponential { decay } => write!(f, "exp:{}", format_exact(decay)),
        }
    }
}

impl FromStr for Envelope {
    type Err = SensorError;

    /// Parses `dirac`, `box:WIDTH`, `gaussian:SIGMA` (or `gauss:`), `exp:DECAY` (or
    /// `exponential:`). Numbers are exact rationals in optical path length, or carry a time
    /// unit (`gaussian:50ps`).
    fn from_str(s: &str) -> Result<Self> {
        let err = |why: &str| SensorError::Parse {
            what: "envelope",
            text: s.to_string(),
            why: why.to_string(),
        };
        let t = s.trim();
        let (kind, arg) = match t.split_once(':') {
            Some((k, a)) => (k.trim().to_ascii_lowercase(), Some(a)),
            None => (t.to_ascii_lowercase(), None),
        };
        let need = |arg: Option<&str>| -> Result<Exact> {
            let a = arg.ok_or_else(|| err("this envelope needs a parameter, e.g. `box:0.1`"))?;
            parse_time("envelope", a)
        };
        let e =
            match kind.as_str() {
                "dirac" | "delta" => {
                    if arg.is_some() {
                        return Err(err("`dirac` takes no parameter"));
                    }
                    Envelope::Dirac
                }
                "box" => Envelope::Box { width: need(arg)? },
                "gaussian" | "gauss" => Envelope::Gaussian { sigma: need(arg)? },
                "exp" | "exponential" => Envelope::Exponential { decay: need(arg)? },
                _ => return Err(err(
                    "unknown envelope; expected `dirac`, `box:W`, `gaussian:SIGMA` or `exp:DECAY`",
                )),
            };
        e.validate()?;
        Ok(e)
    }
}
