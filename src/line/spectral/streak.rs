//! Spectral measurements: one observer's trains, one per wavelength, binned through the one
//! sensor path ([`Sensor::measure`]) into a wavelength × time streak image, and its colour.

use super::colour::{colour_weights, xyz_to_srgb8, Illuminant};
use super::{SpectralError, SpectralRender};
use crate::scalar::{exact_to_f64, Exact, Scalar};
use crate::sensor::{Bins, Measurement, Sampling, Sensor};

/// One observer of a spectral render measured at every wavelength: a wavelength × time
/// streak image.
///
/// Row k is the measurement (pulse, detector response, ambient, noise: the whole sensor) of
/// the train at `wavelengths[k]`; its noise uses the seed `seed + k` (wrapping), so rows are
/// independent and reproducible.
#[derive(Debug, Clone, PartialEq)]
pub struct SpectralStreak {
    /// The observer.
    pub observer: String,
    /// The wavelengths (nm), one per row, in the render's order.
    pub wavelengths: Vec<Exact>,
    /// The time bins (the sensor's histogram).
    pub bins: Bins,
    /// One measurement per wavelength.
    pub measurements: Vec<Measurement>,
}

impl SpectralStreak {
    /// The expected reading of wavelength row `k`, time bin `b`.
    pub fn at(&self, k: usize, b: usize) -> f64 {
        self.measurements[k].expected[b]
    }

    /// The largest expected reading.
    pub fn max(&self) -> f64 {
        self.measurements
            .iter()
            .flat_map(|m| m.expected.iter().copied())
            .fold(0.0, f64::max)
    }

    /// The wavelengths in `f64` (nm).
    pub fn wavelengths_f64(&self) -> Vec<f64> {
        self.wavelengths.iter().map(exact_to_f64).collect()
    }

    /// The CIE XYZ of every time bin: Σₖ reading(k, b)·weightₖ with the weights of
    /// [`colour_weights`] (each row is the response to a unit of energy emitted at its
    /// wavelength; the emitters' spectrum is `illuminant`, normalised to Y = 1 when fully
    /// received).
    ///
    /// Errors: repeated wavelengths, or none in the visible range.
    pub fn xyz(&self, illuminant: Illuminant) -> Result<Vec<[f64; 3]>, SpectralError> {
        let w = colour_weights(&self.wavelengths_f64(), illuminant)?;
        Ok((0..self.bins.count())
            .map(|b| {
                let mut xyz = [0.0; 3];
                for (k, wk) in w.iter().enumerate() {
                    let v = self.at(k, b);
                    for i in 0..3 {
                        xyz[i] += v * wk[i];
                    }
                }
                xyz
            })
            .collect())
    }

    /// The display colour (8-bit sRGB) of every time bin, exposed so that the brightest bin
    /// has Y = 1 (`exposure = None`) or at a given Y; out-of-gamut channels are clipped.
    pub fn srgb(
        &self,
        illuminant: Illuminant,
        exposure: Option<f64>,
    ) -> Result<Vec<[u8; 3]>, SpectralError> {
        let xyz = self.xyz(illuminant)?;
        let top = exposure.unwrap_or_else(|| xyz.iter().map(|c| c[1]).fold(0.0, f64::max));
        Ok(xyz.iter().map(|c| xyz_to_srgb8(*c, top)).collect())
    }

    /// The image as `.npy` bytes: a `wavelengths × bins` array of `f64` (expected readings).
    pub fn npy_bytes(&self) -> Result<Vec<u8>, SpectralError> {
        use ndarray_npy::WriteNpyExt;
        let rows = self.measurements.len();
        let cols = self.bins.count();
        let data: Vec<f64> = self
            .measurements
            .iter()
            .flat_map(|m| m.expected.iter().copied())
            .collect();
        let array = ndarray::Array2::from_shape_vec((rows, cols), data)
            .map_err(|e| SpectralError::Sensor(e.to_string()))?;
        let mut out = Vec::new();
        array
            .write_npy(&mut out)
            .map_err(|e| SpectralError::Sensor(e.to_string()))?;
        Ok(out)
    }
}

/// Measures the observer named `observer` of a spectral render at every wavelength with
/// `sensor` (whose sampling must be a histogram, [`Bins`]): the spectral streak image.
///
/// # Example
/// Two wavelengths through a vacuum gap: both trains are one impulse of 1 at t = 1, so each
/// row holds it in bin 1.
/// ```
/// use tprf::line::spectral::{render_spectral, spectral_streak, SpectralInterface, SpectralWorldSpec};
/// use tprf::line::{Emitter, Observer};
/// use tprf::sensor::{Envelope, Sensor, Bins};
/// use tprf::{Budget, Exact, parse_exact as q};
/// let world = SpectralWorldSpec::new("gap")
///     .interface(SpectralInterface::virtual_at(q("0")?))
///     .interface(SpectralInterface::virtual_at(q("2")?))
///     .emitter(Emitter::new(q("1/2")?, q("0")?, q("1")?))
///     .observer(Observer::new("o", q("3/2")?, q("1")?, q("0")?))
///     .build()?;
/// let r = render_spectral::<Exact>(&world, &[q("450")?, q("650")?], &Budget::new())?;
/// let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,1,3".parse::<Bins>()?.into())?;
/// let s = spectral_streak(&r, "o", &sensor, 1)?;
/// assert_eq!((s.at(0, 1), s.at(1, 1), s.at(0, 0)), (1.0, 1.0, 0.0));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn spectral_streak<S: Scalar>(
    render: &SpectralRender<S>,
    observer: &str,
    sensor: &Sensor,
    seed: u64,
) -> Result<SpectralStreak, SpectralError> {
    let Sampling::Bins(bins) = sensor.sampling() else {
        return Err(SpectralError::Sensor(
            "a spectral streak image needs a histogram sampling (start,width,count), not windows"
                .into(),
        ));
    };
    let names: Vec<&str> = render
        .renders
        .first()
        .map(|r| r.tprfs.iter().map(|t| t.observer.as_str()).collect())
        .unwrap_or_default();
    let o = names.iter().position(|n| *n == observer).ok_or_else(|| {
        SpectralError::UnknownObserver {
            name: observer.to_string(),
            available: names.join(", "),
        }
    })?;
    let mut measurements = Vec::with_capacity(render.renders.len());
    for (k, r) in render.renders.iter().enumerate() {
        let m = sensor
            .measure(&r.tprfs[o], seed.wrapping_add(k as u64))
            .map_err(|e| SpectralError::Sensor(e.to_string()))?;
        measurements.push(m);
    }
    Ok(SpectralStreak {
        observer: observer.to_string(),
        wavelengths: render.wavelengths.clone(),
        bins: bins.clone(),
        measurements,
    })
}
