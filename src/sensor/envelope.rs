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
#[serde(try_from = "EnvelopeFields", into = "EnvelopeFields")]
pub enum Envelope {
    /// δ(t).
    Dirac,
    /// 1/width on `[0, width)`.
    Box {
        /// The width (> 0).
        width: Exact,
    },
    /// Normal density of standard deviation `sigma` (> 0), centred at 0.
    Gaussian {
        /// The standard deviation σ (> 0).
        sigma: Exact,
    },
    /// (1/decay)·e^(−t/decay) for t ≥ 0.
    Exponential {
        /// The 1/e time constant (> 0).
        decay: Exact,
    },
}

/// The smallest envelope parameter (width, σ, decay): 10⁻³⁰. The Gaussian and
/// exponential closed forms are evaluated in `f64`, and products of up to eight box widths
/// or squares of σ must stay inside its range.
pub const MIN_ENVELOPE_PARAMETER: f64 = 1e-30;
/// The largest envelope parameter: 10³⁰.
pub const MAX_ENVELOPE_PARAMETER: f64 = 1e30;

/// The JSON kind of an envelope.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum EnvelopeKind {
    Dirac,
    Box,
    Gaussian,
    Exponential,
}

/// The JSON form of an envelope: `{"kind": "gaussian", "sigma": "1/20"}`, read strictly
/// (unknown fields, and parameters of another kind, are errors) and validated.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct EnvelopeFields {
    kind: EnvelopeKind,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "serde_exact::option"
    )]
    width: Option<Exact>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "serde_exact::option"
    )]
    sigma: Option<Exact>,
    #[serde(
        default,
        skip_serializing_if = "Option::is_none",
        with = "serde_exact::option"
    )]
    decay: Option<Exact>,
}

impl TryFrom<EnvelopeFields> for Envelope {
    type Error = String;
    fn try_from(f: EnvelopeFields) -> std::result::Result<Self, String> {
        let given: Vec<&str> = [
            ("width", &f.width),
            ("sigma", &f.sigma),
            ("decay", &f.decay),
        ]
        .iter()
        .filter(|(_, v)| v.is_some())
        .map(|(k, _)| *k)
        .collect();
        let (needed, e) = match f.kind {
            EnvelopeKind::Dirac => (None, Some(Envelope::Dirac)),
            EnvelopeKind::Box => (Some("width"), f.width.map(|width| Envelope::Box { width })),
            EnvelopeKind::Gaussian => (
                Some("sigma"),
                f.sigma.map(|sigma| Envelope::Gaussian { sigma }),
            ),
            EnvelopeKind::Exponential => (
                Some("decay"),
                f.decay.map(|decay| Envelope::Exponential { decay }),
            ),
        };
        let kind = format!("{:?}", f.kind).to_lowercase();
        if let Some(extra) = given.iter().find(|k| Some(**k) != needed) {
            return Err(match needed {
                Some(n) => {
                    format!("an envelope of kind \"{kind}\" takes \"{n}\" only, not \"{extra}\"")
                }
                None => {
                    format!("an envelope of kind \"{kind}\" takes no parameter, not \"{extra}\"")
                }
            });
        }
        let e = e.ok_or_else(|| {
            format!(
                "an envelope of kind \"{kind}\" needs \"{}\"",
                needed.unwrap_or_default()
            )
        })?;
        e.validate().map_err(|err| err.to_string())?;
        Ok(e)
    }
}

impl From<Envelope> for EnvelopeFields {
    fn from(e: Envelope) -> Self {
        let mut f = EnvelopeFields {
            kind: EnvelopeKind::Dirac,
            width: None,
            sigma: None,
            decay: None,
        };
        match e {
            Envelope::Dirac => {}
            Envelope::Box { width } => {
                f.kind = EnvelopeKind::Box;
                f.width = Some(width);
            }
            Envelope::Gaussian { sigma } => {
                f.kind = EnvelopeKind::Gaussian;
                f.sigma = Some(sigma);
            }
            Envelope::Exponential { decay } => {
                f.kind = EnvelopeKind::Exponential;
                f.decay = Some(decay);
            }
        }
        f
    }
}

impl Envelope {
    /// Checks the parameter: widths, σ and decays must be strictly positive, and within
    /// [`MIN_ENVELOPE_PARAMETER`]…[`MAX_ENVELOPE_PARAMETER`].
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Envelope;
    /// let bad = Envelope::Box { width: tprf::parse_exact("0")? };
    /// let err = bad.validate().unwrap_err().to_string();
    /// assert!(err.contains("box width = 0"), "{err}");
    /// let huge = Envelope::Gaussian { sigma: tprf::parse_exact("1e300")? };
    /// assert!(huge.validate().unwrap_err().to_string().contains("gaussian sigma"));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn validate(&self) -> Result<()> {
        let (field, x) = match self {
            Envelope::Dirac => return Ok(()),
            Envelope::Box { width } => ("box width", width),
            Envelope::Gaussian { sigma } => ("gaussian sigma", sigma),
            Envelope::Exponential { decay } => ("exp decay", decay),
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
        let v = crate::scalar::exact_to_f64(x);
        if !(MIN_ENVELOPE_PARAMETER..=MAX_ENVELOPE_PARAMETER).contains(&v) {
            return Err(invalid(
                field,
                crate::scalar::shorten(&format_exact(x)),
                "it must lie between 1e-30 and 1e30 optical path length (the closed forms are evaluated in f64)",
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
