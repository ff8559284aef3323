//! Streak images: a camera's responses, one per pixel, measured into time bins (pixels ×
//! bins), in the `start_opl` / `bin_width_opl` / `temporal_bins` convention.
//!
//! Every pixel goes through the one sensor path ([`Sensor::expected`]): with Dirac pulse and
//! response envelopes that is plain binning; a certified time whose enclosure reaches across
//! a bin edge is decided by refinement, and when it cannot be decided its weight goes into
//! that bin's error bound, never dropped or guessed.

use super::render::PlaneRender;
use crate::sensor::{Bins, Envelope, Sampling, Sensor, SensorError};

/// A camera's streak image.
#[derive(Debug, Clone, PartialEq)]
pub struct StreakImage {
    /// The camera's name.
    pub camera: String,
    /// The time bins.
    pub bins: Bins,
    /// The number of pixels.
    pub pixels: usize,
    /// The expected reading of bin b of pixel p at `values[p * bins + b]`.
    pub values: Vec<f64>,
    /// The stated error of each entry: the undecided Dirac weights and the continuous terms'
    /// quadrature errors are bounds; the multi-bounce diffuse layers' part (when the render
    /// has them) is their estimate, the difference of the last two refinement levels.
    pub error: Vec<f64>,
}

impl StreakImage {
    /// The value of pixel `p`, bin `b`.
    pub fn at(&self, p: usize, b: usize) -> f64 {
        self.values[p * self.bins.count() + b]
    }

    /// The largest value.
    pub fn max(&self) -> f64 {
        self.values.iter().copied().fold(0.0, f64::max)
    }

    /// The image as `.npy` bytes: a `pixels × bins` array of `f64`.
    pub fn npy_bytes(&self) -> Result<Vec<u8>, SensorError> {
        use ndarray_npy::WriteNpyExt;
        let a =
            ndarray::Array2::from_shape_vec((self.pixels, self.bins.count()), self.values.clone())
                .map_err(|e| SensorError::Npy(e.to_string()))?;
        let mut out = Vec::new();
        a.write_npy(&mut out)
            .map_err(|e| SensorError::Npy(e.to_string()))?;
        Ok(out)
    }
}

/// The streak image of camera `camera` (a scene observer index) measured by `sensor` (its
/// sampling must be [`Sampling::Bins`]); `None` if that observer is not a camera.
///
/// # Example
/// ```
/// use tprf::plane::*;
/// use tprf::sensor::{Bins, Envelope, Sensor};
/// let scene = SceneSpec::new("wall")
///     .segment(SegmentSpec::new("wall", Point::new_i(-5, 3), Point::new_i(5, 3), Material::mirror(tprf::scalar::ratio(1, 2))))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Camera(Camera::new("cam", Point::new_i(1, 0), Point::new_i(0, 1), 8, tprf::scalar::ratio(1, 1))))
///     .build().unwrap();
/// let r = render(&scene, &RenderOptions::new(tprf::Budget::new().with_max_bounces(1))).unwrap();
/// let bins = Bins::new(tprf::scalar::ratio(0, 1), tprf::scalar::ratio(1, 4), 32).unwrap();
/// let img = streak::streak_image(&r, 0, &streak::ideal_sensor(bins).unwrap()).unwrap().unwrap();
/// assert_eq!((img.pixels, img.bins.count()), (8, 32));
/// // The mirror image of the source, (0, 6), is seen at distance √37 ≈ 6.08: bin 24.
/// let row: f64 = (0..8).map(|p| img.at(p, 24)).sum();
/// assert!(row > 0.0);
/// ```
pub fn streak_image(
    render: &PlaneRender,
    camera: usize,
    sensor: &Sensor,
) -> Result<Option<StreakImage>, SensorError> {
    let Sampling::Bins(bins) = sensor.sampling() else {
        return Err(SensorError::InvalidParameter {
            field: "sampling",
            value: "windows".into(),
            why: "a streak image needs uniform bins",
        });
    };
    let tprfs: Vec<_> = render.of(camera).collect();
    if tprfs.is_empty() || tprfs[0].1.pixel.is_none() {
        return Ok(None);
    }
    let n = bins.count();
    let mut values = Vec::with_capacity(tprfs.len() * n);
    let mut error = Vec::with_capacity(tprfs.len() * n);
    for (_, t) in &tprfs {
        let e = sensor.expected(*t)?;
        values.extend_from_slice(&e.values);
        match e.error {
            Some(err) => error.extend_from_slice(&err),
            None => error.extend(std::iter::repeat_n(0.0, n)),
        }
    }
    Ok(Some(StreakImage {
        camera: tprfs[0].1.observer.clone(),
        bins: bins.clone(),
        pixels: tprfs.len(),
        values,
        error,
    }))
}

/// An ideal sensor (Dirac pulse and response) over the given bins.
pub fn ideal_sensor(bins: Bins) -> Result<Sensor, SensorError> {
    Sensor::new(Envelope::Dirac, Envelope::Dirac, Sampling::Bins(bins))
}
