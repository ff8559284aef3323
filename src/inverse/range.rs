//! First-surface range estimators on a sampled waveform (REFERENCE §7).
//!
//! A waveform is a slice of samples `y[i]` on the sensor's [`Bins`]: bin i covers
//! [start + i·width, start + (i + 1)·width), and its sample is attributed to the bin
//! **centre** start + (i + ½)·width ([`Bins::center_f64`]); the estimators work on the
//! bins' `f64` view. Time is optical path length (c = 1).
//!
//! - [`CfdConfig`]: constant-fraction timing of the first pulse. The classic
//!   delay-and-subtract discriminator d(t) = y(t − D) − f·y(t) is armed when y first exceeds
//!   a threshold; its zero crossing (linearly interpolated) is amplitude-independent, since d
//!   scales with the pulse. d is linear in the data, so noise does not bias the crossing at
//!   first order (unlike timing against a noisy peak maximum); the interpolated ratio leaves
//!   a second-order bias σ_d²(2u − 1)/(Δ·d'²) (σ_d² = σ_n²(1 + f²), u the crossing's
//!   fractional position between samples, d' the discriminator slope), which falls as SNR⁻². For a Gaussian pulse
//!   A·exp(−(t − t0)²/(2σ²)) the crossing is at t0 + D/2 + σ² ln f / D
//!   ([`CfdConfig::gaussian_walk`]; from exp(−(s − D)²/2σ²) = f·exp(−s²/2σ²)).
//! - [`GaussianFitConfig`]: full-waveform-lidar Gaussian decomposition, peak detection then
//!   Levenberg–Marquardt ([`crate::numerics::optimise::LevenbergMarquardt`]) on
//!   y(t) ≈ B + Σₖ Aₖ exp(−((t − μₖ)/sₖ)²), the model **point-sampled at bin centres** (note
//!   sₖ = √2·σₖ). The first return is the earliest component.
//!
//! Matching against simulated candidate worlds is [`crate::inverse::matching`], used by
//! [`crate::inverse::ranging`].
//!
//! Range from a time: for a co-located emitter and sensor the light goes out and back, so
//! range = (t − t_offset)/2 with c = 1 ([`range_from_time`]), where t_offset is the time the
//! light spends outside the two-way path being measured (cables, the emitter-to-origin leg,
//! …; zero when times are counted from the emission at the sensor).

use crate::inverse::{check_finite, check_positive, check_samples, InverseError};
use crate::numerics::optimise::{Jacobian, LevenbergMarquardt, LmStop};
use crate::sensor::Bins;
use nalgebra::DMatrix;

/// Range from a round-trip time for a co-located emitter and sensor: (t − t_offset)/2.
///
/// # Example
/// ```
/// assert_eq!(tprf::inverse::range::range_from_time(10.0, 1.0), 4.5);
/// ```
pub fn range_from_time(t: f64, t_offset: f64) -> f64 {
    0.5 * (t - t_offset)
}

/// A time estimate with its range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RangeEstimate {
    /// The estimated time of the first return.
    pub time: f64,
    /// (time − t_offset)/2.
    pub range: f64,
}

fn check_waveform(waveform: &[f64], bins: &Bins) -> Result<(), InverseError> {
    check_samples(waveform, bins.count(), "waveform", "waveform")
}

/// Constant-fraction timing of the first pulse (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CfdConfig {
    /// The fraction f ∈ (0, 1).
    pub fraction: f64,
    /// The delay D, in bins (≥ 1; ≥ 2 keeps the two samples of an interpolated crossing
    /// statistically independent).
    pub delay_bins: usize,
    /// The arming threshold above the baseline (> 0): the first sample above it arms the
    /// discriminator.
    pub arm_threshold: f64,
    /// The baseline subtracted from every sample (e.g. the ambient level).
    pub baseline: f64,
}

impl CfdConfig {
    /// The walk s = D/2 + σ² ln f / D of the crossing after the centre t0 of a Gaussian pulse
    /// A·exp(−(t − t0)²/(2σ²)), with D = `delay_bins`·`width`; amplitude-independent.
    pub fn gaussian_walk(&self, sigma: f64, width: f64) -> f64 {
        let d = self.delay_bins as f64 * width;
        0.5 * d + sigma * sigma * self.fraction.ln() / d
    }

    /// The constant-fraction crossing time of the first pulse of `waveform`.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::range::CfdConfig;
    /// use tprf::sensor::Bins;
    /// let bins = Bins::from_f64(0.0, 0.1, 400).unwrap();
    /// let pulse = |a: f64| -> Vec<f64> {
    ///     (0..400).map(|i| a * (-(bins.center_f64(i) - 20.0f64).powi(2) / 2.0).exp()).collect()
    /// };
    /// let cfd = CfdConfig { fraction: 0.5, delay_bins: 20, arm_threshold: 0.05, baseline: 0.0 };
    /// let t = cfd.timing(&pulse(1.0), &bins).unwrap();
    /// // Amplitude independent, and at t0 + walk up to the interpolation error.
    /// assert!((cfd.timing(&pulse(7.0), &bins).unwrap() - t).abs() < 1e-12);
    /// assert!((t - (20.0 + cfd.gaussian_walk(1.0, 0.1))).abs() < 1e-3);
    /// ```
    pub fn timing(&self, waveform: &[f64], bins: &Bins) -> Result<f64, InverseError> {
        check_waveform(waveform, bins)?;
        if !(self.fraction > 0.0 && self.fraction < 1.0) {
            return Err(InverseError::InvalidParameter {
                name: "fraction",
                value: self.fraction.to_string(),
                why: "it must lie in (0, 1)",
            });
        }
        if self.delay_bins == 0 {
            return Err(InverseError::InvalidParameter {
                name: "delay_bins",
                value: "0".into(),
                why: "the delay must be at least one bin",
            });
        }
        check_positive("arm_threshold", self.arm_threshold)?;
        check_finite("baseline", self.baseline)?;
        let y = |i: isize| -> f64 {
            if i < 0 {
                0.0
            } else {
                waveform[i as usize] - self.baseline
            }
        };
        let d = |i: usize| y(i as isize - self.delay_bins as isize) - self.fraction * y(i as isize);
        let arm = (0..waveform.len())
            .find(|&i| y(i as isize) > self.arm_threshold)
            .ok_or_else(|| InverseError::NoPulse {
                why: format!(
                    "no sample exceeds the arming threshold {}",
                    self.arm_threshold
                ),
            })?;
        // The crossing of d from < 0 to ≥ 0 nearest after arming (d < 0 on the leading edge).
        let mut i = arm;
        if d(i) >= 0.0 {
            while i > 0 && d(i - 1) >= 0.0 {
                i -= 1;
            }
            if i == 0 {
                return Err(InverseError::NoPulse {
                    why: "the discriminator never goes negative before arming".into(),
                });
            }
        } else {
            while i < waveform.len() && d(i) < 0.0 {
                i += 1;
            }
            if i == waveform.len() {
                return Err(InverseError::NoPulse {
                    why: "the discriminator does not cross zero before the end".into(),
                });
            }
        }
        let (d0, d1) = (d(i - 1), d(i));
        Ok(bins.center_f64(i - 1) + bins.width_f64() * d0 / (d0 - d1))
    }

    /// The first-return time and range (see [`range_from_time`]).
    pub fn estimate(
        &self,
        waveform: &[f64],
        bins: &Bins,
        t_offset: f64,
    ) -> Result<RangeEstimate, InverseError> {
        let time = self.timing(waveform, bins)?;
        Ok(RangeEstimate {
            time,
            range: range_from_time(time, t_offset),
        })
    }
}

/// One Gaussian component A·exp(−((t − μ)/s)²).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianComponent {
    /// The amplitude A.
    pub amplitude: f64,
    /// The centre μ (the return time).
    pub center: f64,
    /// The width s (= √2 × the standard deviation σ).
    pub width: f64,
}

/// The result of a Gaussian decomposition.
#[derive(Debug, Clone, PartialEq)]
pub struct GaussianFit {
    /// The fitted baseline B.
    pub baseline: f64,
    /// The components, sorted by centre (earliest first).
    pub components: Vec<GaussianComponent>,
    /// √(mean squared residual).
    pub residual_rms: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// Whether the relative cost decrease fell below the tolerance.
    pub converged: bool,
}

impl GaussianFit {
    /// The earliest component: the first return.
    pub fn first(&self) -> Option<&GaussianComponent> {
        self.components.first()
    }

    /// The model B + Σ Aₖ exp(−((t − μₖ)/sₖ)²) at time t.
    pub fn model(&self, t: f64) -> f64 {
        self.baseline
            + self
                .components
                .iter()
                .map(|c| c.amplitude * (-((t - c.center) / c.width).powi(2)).exp())
                .sum::<f64>()
    }
}

/// Configuration of the Gaussian decomposition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GaussianFitConfig {
    /// A peak must rise this much above the baseline estimate (the median) to be detected;
    /// set it to several noise standard deviations, or noise spikes become components.
    pub detect_threshold: f64,
    /// A detected peak must be the maximum within ± this many bins.
    pub min_separation_bins: usize,
    /// The largest number of components (the highest peaks are kept).
    pub max_components: usize,
    /// The iteration limit of Levenberg–Marquardt.
    pub max_iterations: usize,
}

impl Default for GaussianFitConfig {
    fn default() -> Self {
        Self {
            detect_threshold: 0.1,
            min_separation_bins: 3,
            max_components: 4,
            max_iterations: 200,
        }
    }
}

/// The model B + Σ Aₖ exp(−((t − μₖ)/sₖ)²) for p = [B, A₁, μ₁, s₁, …] at times `t`; NaN
/// where a width sₖ ≤ 0 (outside the model's domain, so the fit rejects such a step).
fn gaussian_model(p: &[f64], t: &[f64]) -> Vec<f64> {
    let components = (p.len() - 1) / 3;
    if (0..components).any(|k| p[3 + 3 * k].is_nan() || p[3 + 3 * k] <= 0.0) {
        return vec![f64::NAN; t.len()];
    }
    t.iter()
        .map(|&ti| {
            let mut m = p[0];
            for k in 0..components {
                let (a, mu, s) = (p[1 + 3 * k], p[2 + 3 * k], p[3 + 3 * k]);
                let u = (ti - mu) / s;
                m += a * (-u * u).exp();
            }
            m
        })
        .collect()
}

/// The Jacobian of [`gaussian_model`] (rows: times; columns: B, A₁, μ₁, s₁, …).
fn gaussian_jacobian(p: &[f64], t: &[f64]) -> DMatrix<f64> {
    let n = t.len();
    let mut j = DMatrix::zeros(n, p.len());
    for i in 0..n {
        j[(i, 0)] = 1.0;
        for k in 0..(p.len() - 1) / 3 {
            let (a, mu, s) = (p[1 + 3 * k], p[2 + 3 * k], p[3 + 3 * k]);
            let u = (t[i] - mu) / s;
            let e = (-u * u).exp();
            j[(i, 1 + 3 * k)] = e;
            j[(i, 2 + 3 * k)] = a * e * 2.0 * u / s;
            j[(i, 3 + 3 * k)] = a * e * 2.0 * u * u / s;
        }
    }
    j
}

impl GaussianFitConfig {
    /// Detects peaks and fits B + Σ Aₖ exp(−((t − μₖ)/sₖ)²) by Levenberg–Marquardt.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::range::GaussianFitConfig;
    /// use tprf::sensor::Bins;
    /// let bins = Bins::from_f64(0.0, 0.5, 120).unwrap();
    /// let y: Vec<f64> = (0..120).map(|i| {
    ///     let t = bins.center_f64(i);
    ///     0.1 + (-((t - 20.0) / 1.5f64).powi(2)).exp() + 0.5 * (-((t - 35.0) / 2.0f64).powi(2)).exp()
    /// }).collect();
    /// let fit = GaussianFitConfig::default().fit(&y, &bins).unwrap();
    /// assert_eq!(fit.components.len(), 2);
    /// let first = fit.first().unwrap();
    /// assert!((first.center - 20.0).abs() < 1e-8 && (first.width - 1.5).abs() < 1e-8);
    /// assert!((fit.baseline - 0.1).abs() < 1e-8);
    /// ```
    pub fn fit(&self, waveform: &[f64], bins: &Bins) -> Result<GaussianFit, InverseError> {
        check_waveform(waveform, bins)?;
        check_positive("detect_threshold", self.detect_threshold)?;
        if self.max_components == 0 {
            return Err(InverseError::InvalidParameter {
                name: "max_components",
                value: "0".into(),
                why: "at least one component is needed",
            });
        }
        let n = waveform.len();
        let mut sorted = waveform.to_vec();
        sorted.sort_by(f64::total_cmp);
        let base = sorted[n / 2];
        let w = self.min_separation_bins.max(1);
        let mut peaks: Vec<usize> = (0..n)
            .filter(|&i| {
                let lo = i.saturating_sub(w);
                let hi = (i + w + 1).min(n);
                waveform[i] - base > self.detect_threshold
                    // The maximum of its neighbourhood; ties go to the earliest sample.
                    && (lo..hi).all(|j| {
                        j == i || waveform[j] < waveform[i] || (j > i && waveform[j] == waveform[i])
                    })
            })
            .collect();
        if peaks.is_empty() {
            return Err(InverseError::NoPulse {
                why: format!(
                    "no sample rises {} above the median {base}",
                    self.detect_threshold
                ),
            });
        }
        peaks.sort_by(|&a, &b| waveform[b].total_cmp(&waveform[a]));
        peaks.truncate(self.max_components);
        peaks.sort_unstable();
        let t = bins.centers_f64();
        let width = bins.width_f64();
        let mut p = vec![base];
        for &i in &peaks {
            let height = waveform[i] - base;
            // Half width at half maximum, walking down each side.
            let half = base + 0.5 * height;
            let mut l = i;
            while l > 0 && waveform[l] > half {
                l -= 1;
            }
            let mut r = i;
            while r + 1 < n && waveform[r] > half {
                r += 1;
            }
            let hwhm = 0.5 * (r - l) as f64 * width;
            // exp(−(h/s)²) = 1/2 at h = s·√ln 2.
            let s = (hwhm / std::f64::consts::LN_2.sqrt()).max(width);
            p.extend([height, t[i], s]);
        }
        let lm = LevenbergMarquardt::new()
            .with_max_iterations(self.max_iterations)
            .with_tolerance(1e-14)
            .fit(
                waveform,
                &|p: &[f64]| gaussian_model(p, &t),
                Jacobian::Analytic(&|p: &[f64]| gaussian_jacobian(p, &t)),
                &p,
            )?;
        let p = lm.parameters;
        let mut components: Vec<GaussianComponent> = (0..peaks.len())
            .map(|k| GaussianComponent {
                amplitude: p[1 + 3 * k],
                center: p[2 + 3 * k],
                width: p[3 + 3 * k],
            })
            .collect();
        components.sort_by(|a, b| a.center.total_cmp(&b.center));
        Ok(GaussianFit {
            baseline: p[0],
            components,
            residual_rms: (lm.cost / n as f64).sqrt(),
            iterations: lm.iterations,
            converged: lm.stop != LmStop::MaxIterations,
        })
    }

    /// The first-return time (earliest component centre) and range.
    pub fn estimate(
        &self,
        waveform: &[f64],
        bins: &Bins,
        t_offset: f64,
    ) -> Result<RangeEstimate, InverseError> {
        let fit = self.fit(waveform, bins)?;
        let time = fit
            .first()
            .map(|c| c.center)
            .ok_or_else(|| InverseError::NoPulse {
                why: "the fit has no component".into(),
            })?;
        Ok(RangeEstimate {
            time,
            range: range_from_time(time, t_offset),
        })
    }
}
