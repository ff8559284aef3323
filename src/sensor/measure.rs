//! The sensor: pulse, detector response, sampling, ambient light and noise, and the
//! measurements it produces.

use super::{invalid, noise, Envelope, Kernel, Noise, Result, Sampling, Signal};
use crate::response::{AsResponse, ImpulseTrain};
use crate::scalar::{exact_to_f64, format_exact, serde_exact, Exact, Scalar};
use crate::time::Time;
use num_traits::{Signed, Zero};
use serde::{Deserialize, Serialize};

use super::signal::Expectation;

/// A simulated time-resolved sensor.
///
/// `measurement_i = ∫_{window_i} (train ∗ pulse ∗ response)(t) dt + ambient·|window_i| + noise_i`.
///
/// * `pulse`: the light envelope (the seed's `LightEnvelope`).
/// * `response`: the detector's impulse response / timing jitter, the same for every sample.
///   Together with the window of sample i it is the seed's `SensitivityEnvelope_i`
///   (= response ∗ box over window i).
/// * `ambient`: a constant background flux (energy per unit optical path length), adding
///   flux × window length to every sample.
/// * `noise`: see [`noise`](super::noise) for the order of application.
///
/// # Example
/// ```
/// use tprf::sensor::{Envelope, Sensor};
/// use tprf::{parse_exact as q, ImpulseTrain};
/// let train = ImpulseTrain::from_pairs([(q("1/2")?, q("1")?)]);
/// let sensor = Sensor::new("gaussian:0.05".parse()?, Envelope::Dirac, "0,0.01,100".parse::<tprf::sensor::Bins>()?.into())?
///     .with_ambient(q("1/10")?)?
///     .with_noise("gaussian:0.001".parse()?)?;
/// let m = sensor.measure(&train, 7)?;
/// // Energy is conserved: total = weight 1 + ambient 0.1 × window [0, 1).
/// let total: f64 = m.expected.iter().sum();
/// assert!((total - 1.1).abs() < 1e-12);
/// assert_eq!(m.noisy, sensor.measure(&train, 7)?.noisy); // same seed, same noise
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Sensor {
    pulse: Envelope,
    response: Envelope,
    sampling: Sampling,
    ambient: Exact,
    noise: Vec<Noise>,
    kernel: Kernel,
}

impl Sensor {
    /// A noise-free sensor without ambient light.
    ///
    /// Errors: an invalid envelope, an unsupported kernel, or an empty or too large sampling.
    pub fn new(pulse: Envelope, response: Envelope, sampling: Sampling) -> Result<Self> {
        sampling.validate()?;
        let kernel = Kernel::new(&[pulse.clone(), response.clone()])?;
        Ok(Sensor {
            pulse,
            response,
            sampling,
            ambient: Exact::zero(),
            noise: Vec::new(),
            kernel,
        })
    }

    /// Sets the ambient flux (≥ 0 and at most 10¹⁰⁰, energy per unit optical path length).
    pub fn with_ambient(mut self, flux: Exact) -> Result<Self> {
        if flux.is_negative() {
            return Err(invalid(
                "ambient",
                crate::scalar::shorten(&format_exact(&flux)),
                "the ambient flux must not be negative",
            ));
        }
        if exact_to_f64(&flux) > 1e100 {
            return Err(invalid(
                "ambient",
                crate::scalar::shorten(&format_exact(&flux)),
                "the ambient flux must be at most 1e100, so that bin values stay finite",
            ));
        }
        self.ambient = flux;
        Ok(self)
    }

    /// Adds a noise source (validated).
    pub fn with_noise(mut self, noise: Noise) -> Result<Self> {
        noise.validate()?;
        self.noise.push(noise);
        Ok(self)
    }

    /// The light envelope.
    pub fn pulse(&self) -> &Envelope {
        &self.pulse
    }

    /// The detector response.
    pub fn response(&self) -> &Envelope {
        &self.response
    }

    /// The combined kernel `pulse ∗ response`.
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// The sampling windows.
    pub fn sampling(&self) -> &Sampling {
        &self.sampling
    }

    /// The ambient flux.
    pub fn ambient(&self) -> &Exact {
        &self.ambient
    }

    /// The noise sources, as added.
    pub fn noise(&self) -> &[Noise] {
        &self.noise
    }

    /// The signal `train ∗ kernel` of a response's Dirac terms (before windowing).
    pub fn signal<T: Time, W: Scalar>(&self, train: &ImpulseTrain<T, W>) -> Result<Signal> {
        Signal::new(train, self.kernel.clone())
    }

    /// The noise-free expected samples of a response (its Dirac terms, its continuous terms
    /// and the ambient light), exact where every part is exact.
    ///
    /// A continuous term is integrated over each window under the kernel
    /// ([`crate::response::ContinuousTerm::binned`]), never sampled; its error bounds add to
    /// [`Expectation::error`].
    pub fn expected<R: AsResponse + ?Sized>(&self, response: &R) -> Result<Expectation> {
        let mut e = self
            .signal(response.impulses().as_ref())?
            .expectation(&self.sampling);
        let continuous = response.continuous();
        if !continuous.is_empty() {
            let windows = self.sampling.windows_f64();
            let mut error = e.error.take().unwrap_or_else(|| vec![0.0; windows.len()]);
            for c in continuous {
                let binned = c.term.binned(&self.kernel, &windows)?;
                for ((v, err), b) in e.values.iter_mut().zip(&mut error).zip(&binned) {
                    *v += b.value;
                    *err += b.error;
                }
                e.evaluations = e.evaluations.saturating_add(windows.len() as u64);
            }
            e.exact = None;
            e.error = Some(error);
        }
        if !self.ambient.is_zero() {
            match e.exact.as_mut() {
                Some(exact) => {
                    for (i, (x, v)) in exact.iter_mut().zip(&mut e.values).enumerate() {
                        *x += &(self.ambient.clone() * self.sampling.length(i));
                        *v = exact_to_f64(x);
                    }
                }
                None => {
                    let flux = exact_to_f64(&self.ambient);
                    for (v, len) in e.values.iter_mut().zip(self.sampling.lengths_f64()) {
                        *v += flux * len;
                    }
                }
            }
        }
        Ok(e)
    }

    /// A noisy measurement of a response, with the noise-free expectation beside it.
    ///
    /// The expectation sums every part of the response and the ambient light first; the noise
    /// is applied once, to that total (so shot noise follows the whole mean).
    pub fn measure<R: AsResponse + ?Sized>(&self, response: &R, seed: u64) -> Result<Measurement> {
        let e = self.expected(response)?;
        if let Some(i) = e.values.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "expected",
                format!("{} in sample {i}", e.values[i]),
                "the expected bin value is beyond the f64 range; the train's weights, the ambient flux or the bins are too large",
            ));
        }
        let lengths = self.sampling.lengths_f64();
        let noisy = noise::apply(&self.noise, &e.values, &lengths, seed)?;
        if let Some(i) = noisy.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                "noise",
                format!("{} in sample {i}", noisy[i]),
                "a noisy sample is beyond the f64 range; the noise parameters are too large for these bin values",
            ));
        }
        Ok(Measurement {
            pulse: self.pulse.clone(),
            response: self.response.clone(),
            sampling: self.sampling.clone(),
            ambient: self.ambient.clone(),
            noise: self.noise.clone(),
            seed,
            expected: e.values,
            expected_exact: e.exact,
            expected_error: e.error,
            noisy,
            evaluations: e.evaluations,
            completeness: None,
        })
    }
}

impl Sensor {
    /// A noisy measurement of groups of terms whose light pulses are stretched in time: group
    /// (f, train) is measured with the pulse envelope [`Envelope::stretched`] by f (the
    /// detector response is not stretched), the expectations are summed with the ambient
    /// light, and the noise is applied once to the total. A term reflected by moving mirrors
    /// with Doppler factor D has the stretch 1/D (its duration scales by 1/D).
    ///
    /// # Example
    /// A box pulse of width 1 stretched by 2 (D = 1/2) under an impulse of 1/2 at t = 5/2
    /// covers [5/2, 9/2) with density 1/4: bins of width 1 read 1/8, 1/4, 1/8.
    /// ```
    /// use tprf::sensor::{Bins, Envelope, Sensor};
    /// use tprf::{parse_exact as q, ImpulseTrain};
    /// let sensor = Sensor::new("box:1".parse()?, Envelope::Dirac, "2,1,3".parse::<Bins>()?.into())?;
    /// let train = ImpulseTrain::from_pairs([(q("5/2")?, q("1/2")?)]);
    /// let m = sensor.measure_stretched(&[(q("2")?, train)], 0)?;
    /// assert_eq!(m.expected_exact.unwrap(), vec![q("1/8")?, q("1/4")?, q("1/8")?]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn measure_stretched<T: Time, W: Scalar>(
        &self,
        groups: &[(Exact, ImpulseTrain<T, W>)],
        seed: u64,
    ) -> Result<Measurement> {
        // The ambient light once, from an empty train through this sensor.
        let mut total = self.expected(&ImpulseTrain::<T, W>::default())?;
        for (factor, train) in groups {
            let pulse = self.pulse.stretched(factor)?;
            let kernel = Kernel::new(&[pulse.clone(), self.response.clone()])?;
            let part = Signal::new(train, kernel)?.expectation(&self.sampling);
            for (v, p) in total.values.iter_mut().zip(&part.values) {
                *v += p;
            }
            total.exact = match (total.exact.take(), part.exact) {
                (Some(mut a), Some(b)) => {
                    for (x, y) in a.iter_mut().zip(&b) {
                        *x += y;
                    }
                    Some(a)
                }
                _ => None,
            };
            if let Some(e) = part.error {
                let mine = total
                    .error
                    .get_or_insert_with(|| vec![0.0; total.values.len()]);
                for (x, y) in mine.iter_mut().zip(&e) {
                    *x += y;
                }
            }
            total.evaluations = total.evaluations.saturating_add(part.evaluations);
        }
        if let Some(exact) = &total.exact {
            for (v, x) in total.values.iter_mut().zip(exact) {
                *v = exact_to_f64(x);
            }
        }
        let lengths = self.sampling.lengths_f64();
        let noisy = noise::apply(&self.noise, &total.values, &lengths, seed)?;
        Ok(Measurement {
            pulse: self.pulse.clone(),
            response: self.response.clone(),
            sampling: self.sampling.clone(),
            ambient: self.ambient.clone(),
            noise: self.noise.clone(),
            seed,
            expected: total.values,
            expected_exact: total.exact,
            expected_error: total.error,
            noisy,
            evaluations: total.evaluations,
            completeness: None,
        })
    }
}

/// One simulated measurement: the setup, the noise-free expectation and the noisy samples.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// The light envelope.
    pub pulse: Envelope,
    /// The detector response.
    pub response: Envelope,
    /// The windows.
    pub sampling: Sampling,
    /// The ambient flux.
    #[serde(with = "serde_exact")]
    pub ambient: Exact,
    /// The noise sources.
    pub noise: Vec<Noise>,
    /// The seed of the noise.
    pub seed: u64,
    /// The noise-free expectation per sample (ambient included).
    pub expected: Vec<f64>,
    /// The same, exact, when the train is exact and the kernel box/Dirac.
    #[serde(with = "exact_vec_option", default)]
    pub expected_exact: Option<Vec<Exact>>,
    /// A bound per sample on |true expectation − `expected`|, when part of the response is
    /// not exact (continuous terms, certified times across a window edge).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub expected_error: Option<Vec<f64>>,
    /// The noisy samples.
    pub noisy: Vec<f64>,
    /// How many (term, sample) integrals were evaluated.
    pub evaluations: u64,
    /// How complete the rendered train was in the windows (set by whoever rendered it, as
    /// `tprf measure` does; `None` when unknown).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub completeness: Option<super::Completeness>,
}

impl Measurement {
    /// The number of samples.
    pub fn len(&self) -> usize {
        self.expected.len()
    }

    /// Whether there are no samples.
    pub fn is_empty(&self) -> bool {
        self.expected.is_empty()
    }

    /// The noisy samples minus a measured dark level `flux` × window length (the seed's
    /// "subtracted off after direct measurement of the constant value").
    pub fn dark_subtracted(&self, flux: f64) -> Vec<f64> {
        self.noisy
            .iter()
            .zip(self.sampling.lengths_f64())
            .map(|(v, len)| v - flux * len)
            .collect()
    }

    /// The noisy samples minus their minimum (an estimate of the ambient level when some
    /// sample sees no signal; appropriate for uniform bins).
    pub fn minimum_subtracted(&self) -> Vec<f64> {
        let min = self.noisy.iter().cloned().fold(f64::INFINITY, f64::min);
        self.noisy.iter().map(|v| v - min).collect()
    }
}

/// Serde for `Option<Vec<Exact>>` as a list of `"p/q"` strings or `null`.
mod exact_vec_option {
    use crate::scalar::{serde_exact, Exact};
    use serde::{Deserialize, Deserializer, Serialize, Serializer};

    #[derive(Serialize, Deserialize)]
    #[serde(transparent)]
    struct Q(#[serde(with = "serde_exact")] Exact);

    pub fn serialize<S: Serializer>(x: &Option<Vec<Exact>>, s: S) -> Result<S::Ok, S::Error> {
        x.as_ref()
            .map(|v| v.iter().cloned().map(Q).collect::<Vec<_>>())
            .serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Vec<Exact>>, D::Error> {
        Ok(Option::<Vec<Q>>::deserialize(d)?.map(|v| v.into_iter().map(|q| q.0).collect()))
    }
}
