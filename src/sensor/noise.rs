//! Noise sources, seeded and reproducible.
//!
//! All samples stay in the units of the expectation (energy). The sources are applied in a
//! fixed, physical order, whatever order they are listed in (ties keep their listed order):
//!
//! 1. [`Noise::Shot`]: photon shot noise. The expected energy x is turned into a photon
//!    count N ~ Poisson(x·k) (k photons per unit energy) and back to energy N/k.
//! 2. [`Noise::DarkCounts`]: spurious counts, Poisson(rate·|window|) per sample, added as
//!    N/k.
//! 3. [`Noise::Gaussian`]: additive white read/electronic noise N(0, σ²) per sample.
//! 4. [`Noise::Quantisation`]: an ADC of `bits` bits over `[0, full_scale]`: rounding to
//!    the nearest of 2^bits levels (step full_scale/(2^bits − 1)), clipping below 0 and
//!    above full scale.
//!
//! One `StdRng::seed_from_u64(seed)` drives everything, stage by stage, sample by sample,
//! so the same seed gives the same output.
//!
//! Poisson means above `rand_distr`'s limit (1.8·10¹⁹) use the normal approximation
//! N(μ, μ), whose relative error there is far below `f64` resolution of the count.

use super::{check_nonnegative, check_positive, float_text, invalid, Result, SensorError};
use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Poisson, StandardNormal};
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// Planck's constant h in J·s (exact in the SI since 2019).
pub const PLANCK: f64 = 6.626_070_15e-34;
/// The speed of light c in m/s (exact).
pub const SPEED_OF_LIGHT: f64 = 299_792_458.0;

/// A noise source. See the [module notes](self) for the order they are applied in.
///
/// # Example
/// ```
/// use tprf::sensor::Noise;
/// let n: Noise = "shot:wavelength=532e-9".parse()?;
/// // One photon at 532 nm carries h·c/λ ≈ 3.73e-19 J.
/// let Noise::Shot { photons_per_energy } = n else { unreachable!() };
/// assert!((1.0 / photons_per_energy - 3.734e-19).abs() < 1e-22);
/// assert!("gaussian:-1".parse::<Noise>().is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "NoiseFields", into = "NoiseFields")]
pub enum Noise {
    /// Poisson shot noise on photon counts.
    Shot {
        /// Photons per unit energy k (> 0); λ/(h·c) per joule, see [`Noise::shot_at_wavelength`].
        photons_per_energy: f64,
    },
    /// Poisson dark counts at a constant rate.
    DarkCounts {
        /// Expected dark counts per unit optical path length (≥ 0).
        rate: f64,
        /// Photons per unit energy k (> 0), to express counts as energy.
        photons_per_energy: f64,
    },
    /// Additive Gaussian white noise.
    Gaussian {
        /// The standard deviation σ (≥ 0), in energy units.
        sigma: f64,
    },
    /// ADC quantisation with clipping.
    Quantisation {
        /// Bit depth, 1 to 52.
        bits: u32,
        /// The value of the top code (> 0).
        full_scale: f64,
    },
}

/// The largest noise parameter (σ, rate, scale, full scale): 10¹⁰⁰, so that samples stay
/// finite `f64`s; photons per energy must also be at least 10⁻¹⁰⁰.
pub const MAX_NOISE_PARAMETER: f64 = 1e100;

/// The JSON kind of a noise source.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
enum NoiseKind {
    Shot,
    DarkCounts,
    Gaussian,
    Quantisation,
}

/// The JSON form of a noise source, `{"kind": "shot", "photons_per_energy": 1e5}`, read
/// strictly (unknown fields and parameters of another kind are errors) and validated.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseFields {
    kind: NoiseKind,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    rate: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    photons_per_energy: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    sigma: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    bits: Option<u32>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    full_scale: Option<f64>,
}

impl TryFrom<NoiseFields> for Noise {
    type Error = String;
    fn try_from(f: NoiseFields) -> std::result::Result<Self, String> {
        let kind = format!("{:?}", f.kind);
        let need = |name: &str, v: Option<f64>| -> std::result::Result<f64, String> {
            v.ok_or_else(|| format!("a noise source of kind {kind:?} needs {name:?}"))
        };
        let (noise, allowed): (Noise, &[&str]) = match f.kind {
            NoiseKind::Shot => (
                Noise::Shot {
                    photons_per_energy: need("photons_per_energy", f.photons_per_energy)?,
                },
                &["photons_per_energy"],
            ),
            NoiseKind::DarkCounts => (
                Noise::DarkCounts {
                    rate: need("rate", f.rate)?,
                    photons_per_energy: need("photons_per_energy", f.photons_per_energy)?,
                },
                &["rate", "photons_per_energy"],
            ),
            NoiseKind::Gaussian => (
                Noise::Gaussian {
                    sigma: need("sigma", f.sigma)?,
                },
                &["sigma"],
            ),
            NoiseKind::Quantisation => (
                Noise::Quantisation {
                    bits: f.bits.ok_or_else(|| {
                        "a noise source of kind \"quantisation\" needs \"bits\"".to_string()
                    })?,
                    full_scale: need("full_scale", f.full_scale)?,
                },
                &["bits", "full_scale"],
            ),
        };
        let given = [
            ("rate", f.rate.is_some()),
            ("photons_per_energy", f.photons_per_energy.is_some()),
            ("sigma", f.sigma.is_some()),
            ("bits", f.bits.is_some()),
            ("full_scale", f.full_scale.is_some()),
        ];
        if let Some((extra, _)) = given.iter().find(|(k, g)| *g && !allowed.contains(k)) {
            return Err(format!(
                "a noise source of kind {:?} does not take {extra:?}",
                format!("{:?}", f.kind).to_lowercase()
            ));
        }
        noise.validate().map_err(|e| e.to_string())?;
        Ok(noise)
    }
}

impl From<Noise> for NoiseFields {
    fn from(n: Noise) -> Self {
        let mut f = NoiseFields {
            kind: NoiseKind::Gaussian,
            rate: None,
            photons_per_energy: None,
            sigma: None,
            bits: None,
            full_scale: None,
        };
        match n {
            Noise::Shot { photons_per_energy } => {
                f.kind = NoiseKind::Shot;
                f.photons_per_energy = Some(photons_per_energy);
            }
            Noise::DarkCounts {
                rate,
                photons_per_energy,
            } => {
                f.kind = NoiseKind::DarkCounts;
                f.rate = Some(rate);
                f.photons_per_energy = Some(photons_per_energy);
            }
            Noise::Gaussian { sigma } => f.sigma = Some(sigma),
            Noise::Quantisation { bits, full_scale } => {
                f.kind = NoiseKind::Quantisation;
                f.bits = Some(bits);
                f.full_scale = Some(full_scale);
            }
        }
        f
    }
}

/// Photons per joule at wavelength λ (metres): λ/(h·c).
///
/// # Example
/// ```
/// let k = tprf::sensor::noise::photons_per_joule(1e-6)?;
/// assert!((k - 1e-6 / (6.62607015e-34 * 299792458.0)).abs() < 1.0);
/// # Ok::<(), tprf::sensor::SensorError>(())
/// ```
pub fn photons_per_joule(wavelength: f64) -> Result<f64> {
    check_positive("wavelength", wavelength)?;
    Ok(wavelength / (PLANCK * SPEED_OF_LIGHT))
}

impl Noise {
    /// Shot noise for light of wavelength λ (metres), weights in joules.
    pub fn shot_at_wavelength(wavelength: f64) -> Result<Noise> {
        Ok(Noise::Shot {
            photons_per_energy: photons_per_joule(wavelength)?,
        })
    }

    /// Checks the parameters: finite, in range (at most [`MAX_NOISE_PARAMETER`]), and
    /// positive where a zero makes no sense.
    pub fn validate(&self) -> Result<()> {
        match *self {
            Noise::Shot { photons_per_energy } => {
                check_scale("shot scale (photons per energy)", photons_per_energy)
            }
            Noise::DarkCounts {
                rate,
                photons_per_energy,
            } => {
                check_nonnegative("dark rate", rate)?;
                check_at_most("dark rate", rate)?;
                check_scale("dark scale (photons per energy)", photons_per_energy)
            }
            Noise::Gaussian { sigma } => {
                check_nonnegative("gaussian noise sigma", sigma)?;
                check_at_most("gaussian noise sigma", sigma)
            }
            Noise::Quantisation { bits, full_scale } => {
                if !(1..=52).contains(&bits) {
                    return Err(invalid(
                        "quantise bits",
                        bits,
                        "the bit depth must be between 1 and 52",
                    ));
                }
                check_positive("quantise full_scale", full_scale)?;
                check_at_most("quantise full_scale", full_scale)
            }
        }
    }

    /// The position of this source in the application order (0 first).
    pub fn stage(&self) -> u8 {
        match self {
            Noise::Shot { .. } => 0,
            Noise::DarkCounts { .. } => 1,
            Noise::Gaussian { .. } => 2,
            Noise::Quantisation { .. } => 3,
        }
    }
}

fn check_at_most(field: &'static str, x: f64) -> Result<()> {
    if x > MAX_NOISE_PARAMETER {
        return Err(invalid(
            field,
            float_text(x),
            "it must be at most 1e100, so that noisy samples stay finite",
        ));
    }
    Ok(())
}

fn check_scale(field: &'static str, k: f64) -> Result<()> {
    check_positive(field, k)?;
    if !(1.0 / MAX_NOISE_PARAMETER..=MAX_NOISE_PARAMETER).contains(&k) {
        return Err(invalid(
            field,
            float_text(k),
            "it must lie between 1e-100 and 1e100, so that counts and energies stay finite",
        ));
    }
    Ok(())
}

/// A Poisson sample of mean `mean` (≥ 0).
fn poisson(mean: f64, rng: &mut StdRng) -> f64 {
    if mean <= 0.0 {
        return 0.0;
    }
    match Poisson::new(mean) {
        Ok(p) => p.sample(rng),
        Err(_) => {
            let z: f64 = StandardNormal.sample(rng);
            (mean + mean.sqrt() * z).round().max(0.0)
        }
    }
}

/// Applies `noise` (in the documented order) to the expectations `expected` of samples
/// whose windows have lengths `lengths`, with the seed `seed`.
///
/// Errors: an invalid source, mismatched lengths, or shot noise on a negative expectation.
///
/// # Example
/// ```
/// use tprf::sensor::{noise, Noise};
/// let sources = [Noise::Gaussian { sigma: 0.1 }];
/// let a = noise::apply(&sources, &[1.0, 2.0], &[1.0, 1.0], 7)?;
/// let b = noise::apply(&sources, &[1.0, 2.0], &[1.0, 1.0], 7)?;
/// assert_eq!(a, b); // reproducible
/// assert_ne!(a, vec![1.0, 2.0]);
/// # Ok::<(), tprf::sensor::SensorError>(())
/// ```
pub fn apply(noise: &[Noise], expected: &[f64], lengths: &[f64], seed: u64) -> Result<Vec<f64>> {
    if expected.len() != lengths.len() {
        return Err(invalid(
            "lengths",
            lengths.len(),
            "there must be one window length per expected value",
        ));
    }
    let mut ordered: Vec<&Noise> = noise.iter().collect();
    ordered.sort_by_key(|n| n.stage());
    let mut rng = StdRng::seed_from_u64(seed);
    let mut x = expected.to_vec();
    for source in ordered {
        source.validate()?;
        match *source {
            Noise::Shot { photons_per_energy } => {
                for (i, v) in x.iter_mut().enumerate() {
                    if *v < 0.0 {
                        return Err(SensorError::InvalidParameter {
                            field: "expected (before shot noise)",
                            value: format!("{v} in sample {i}"),
                            why: "shot noise needs non-negative expected energies",
                        });
                    }
                    *v = poisson(*v * photons_per_energy, &mut rng) / photons_per_energy;
                }
            }
            Noise::DarkCounts {
                rate,
                photons_per_energy,
            } => {
                for (v, len) in x.iter_mut().zip(lengths) {
                    *v += poisson(rate * len, &mut rng) / photons_per_energy;
                }
            }
            Noise::Gaussian { sigma } => {
                for v in x.iter_mut() {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    *v += sigma * z;
                }
            }
            Noise::Quantisation { bits, full_scale } => {
                let levels = ((1u64 << bits) - 1) as f64;
                for v in x.iter_mut() {
                    let code = (*v / full_scale * levels).round().clamp(0.0, levels);
                    *v = code * full_scale / levels;
                }
            }
        }
    }
    Ok(x)
}

/// Parses `key=value` pairs after the colon; a repeated key is an error.
fn pairs(text: &str, args: &str) -> Result<Vec<(String, f64)>> {
    let mut out: Vec<(String, f64)> = Vec::new();
    for kv in args.split(',') {
        let (k, v) = kv
            .split_once('=')
            .ok_or_else(|| parse_error(text, &format!("`{}` is not key=value", kv.trim())))?;
        let key = k.trim().to_ascii_lowercase();
        let v: f64 = v.trim().parse().map_err(|_| {
            parse_error(
                text,
                &format!(
                    "the value of `{key}`, `{}`, is not a number",
                    crate::scalar::shorten(v.trim())
                ),
            )
        })?;
        if out.iter().any(|(k, _)| *k == key) {
            return Err(parse_error(
                text,
                &format!("the key `{key}` is given twice; give each key once"),
            ));
        }
        out.push((key, v));
    }
    Ok(out)
}

fn parse_error(text: &str, why: &str) -> SensorError {
    SensorError::Parse {
        what: "noise",
        text: text.to_string(),
        why: format!(
            "{why}; expected `gaussian:SIGMA`, `shot:wavelength=M` or `shot:scale=K`, \
             `dark:rate=R,wavelength=M` (or `scale=K`), `quantise:bits=B,full_scale=F`"
        ),
    }
}

impl FromStr for Noise {
    type Err = SensorError;

    /// Parses `gaussian:SIGMA`, `shot:wavelength=METRES` or `shot:scale=PHOTONS_PER_ENERGY`,
    /// `dark:rate=R,wavelength=M` (or `rate=R,scale=K`), `quantise:bits=B,full_scale=F`
    /// (also `quantize:`, `adc:`).
    fn from_str(s: &str) -> Result<Self> {
        let t = s.trim();
        let (kind, args) = t
            .split_once(':')
            .ok_or_else(|| parse_error(s, "missing `:` and parameters"))?;
        let kind = kind.trim().to_ascii_lowercase();
        let noise = if kind == "gaussian" || kind == "gauss" {
            let sigma: f64 = args
                .trim()
                .parse()
                .map_err(|_| parse_error(s, "σ is not a number"))?;
            Noise::Gaussian { sigma }
        } else {
            let kv = pairs(s, args)?;
            let get = |key: &str| kv.iter().find(|(k, _)| k == key).map(|(_, v)| *v);
            for (k, _) in &kv {
                if !["wavelength", "scale", "rate", "bits", "full_scale"].contains(&k.as_str()) {
                    return Err(parse_error(s, &format!("unknown key `{k}`")));
                }
            }
            let scale = || -> Result<f64> {
                match (get("wavelength"), get("scale")) {
                    (Some(w), None) => photons_per_joule(w),
                    (None, Some(k)) => Ok(k),
                    _ => Err(parse_error(s, "give exactly one of wavelength= or scale=")),
                }
            };
            match kind.as_str() {
                "shot" => Noise::Shot {
                    photons_per_energy: scale()?,
                },
                "dark" | "dark_counts" => Noise::DarkCounts {
                    rate: get("rate").ok_or_else(|| parse_error(s, "missing rate="))?,
                    photons_per_energy: scale()?,
                },
                "quantise" | "quantize" | "adc" => {
                    let bits = get("bits").ok_or_else(|| parse_error(s, "missing bits="))?;
                    if bits.fract() != 0.0 || !(1.0..=52.0).contains(&bits) {
                        return Err(invalid(
                            "quantise bits",
                            bits,
                            "the bit depth must be an integer between 1 and 52",
                        ));
                    }
                    Noise::Quantisation {
                        bits: bits as u32,
                        full_scale: get("full_scale")
                            .ok_or_else(|| parse_error(s, "missing full_scale="))?,
                    }
                }
                _ => return Err(parse_error(s, "unknown noise kind")),
            }
        };
        noise.validate()?;
        Ok(noise)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantisation_rounds_and_clips() {
        // 2 bits over [0, 3]: levels 0, 1, 2, 3 (step 1). Hand-derived codes.
        let q = [Noise::Quantisation {
            bits: 2,
            full_scale: 3.0,
        }];
        let out = apply(&q, &[-0.7, 0.4, 1.6, 2.5, 9.0], &[1.0; 5], 0).unwrap();
        assert_eq!(out, vec![0.0, 0.0, 2.0, 3.0, 3.0]);
    }

    #[test]
    fn order_is_physical_not_listed() {
        // Quantisation listed first still runs last: the output is on the ADC grid.
        let listed = [
            Noise::Quantisation {
                bits: 4,
                full_scale: 15.0,
            },
            Noise::Gaussian { sigma: 0.3 },
        ];
        let out = apply(&listed, &[5.0; 50], &[1.0; 50], 3).unwrap();
        assert!(out.iter().all(|v| v.fract() == 0.0), "{out:?}");
        assert!(out.iter().any(|&v| v != 5.0));
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = Noise::Gaussian { sigma: f64::NAN }.validate().unwrap_err();
        assert!(e.to_string().contains("gaussian noise sigma = NaN"), "{e}");
        let e = "shot:scale=1e5,scale=2".parse::<Noise>().unwrap_err();
        assert!(e.to_string().contains("`scale` is given twice"), "{e}");
        let e = "gaussian:1e308".parse::<Noise>().unwrap_err();
        assert!(e.to_string().contains("at most 1e100"), "{e}");
        let e = "quantise:bits=0,full_scale=1".parse::<Noise>().unwrap_err();
        assert!(e.to_string().contains("bits"), "{e}");
        let e = "shot:wavelength=-5e-7".parse::<Noise>().unwrap_err();
        assert!(e.to_string().contains("wavelength = -5e-7"), "{e}");
        assert!("shot:wavelength=5e-7,scale=3".parse::<Noise>().is_err());
        assert!("laser:1".parse::<Noise>().is_err());
        let e = apply(
            &[Noise::Shot {
                photons_per_energy: 1.0,
            }],
            &[-1.0],
            &[1.0],
            0,
        );
        assert!(e.is_err());
    }
}
