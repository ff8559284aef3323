//! Sensor measurements of the complete, infinite train.
//!
//! A box or Dirac kernel has support [0, W]: an impulse at t reaches the windows only if
//! t is before the end of the last window. Rendering the train (by the recurrence) to that
//! end therefore gives every bin exactly, whatever comes later, and the energy arriving after
//! the last bin is T(1)·area minus what the rendered terms put before it: exact as well.
//! A kernel with unbounded support (Gaussian, exponential) is rendered to a horizon, and the
//! terms after it can add at most area × tail(horizon) to all bins together, an exact bound
//! from the exact tail.

use super::{ClosedFormError, Transfer};
use crate::scalar::{exact_to_f64, Exact};
use crate::sensor::{Measurement, Sensor};
use num_traits::Zero;
use serde::Serialize;

/// A measurement of the complete train (see the module notes).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CompleteMeasurement {
    /// The bins, from every term up to `horizon`.
    #[serde(flatten)]
    pub measurement: Measurement,
    /// The train was rendered to this time.
    #[serde(with = "crate::scalar::serde_exact")]
    pub horizon: Exact,
    /// The number of terms rendered.
    pub terms: usize,
    /// The energy of the train after `horizon`, exactly (`None`: a lossless loop).
    #[serde(with = "crate::scalar::serde_exact::option")]
    pub train_tail: Option<Exact>,
    /// A bound on the total error of all bins from the terms after `horizon`, exactly: zero
    /// for a box/Dirac kernel rendered to the end of the last window; area × tail otherwise.
    #[serde(with = "crate::scalar::serde_exact::option")]
    pub truncation_bound: Option<Exact>,
    /// A sharper estimate of the same bound in `f64`: tail × F(end − horizon), the most of a
    /// term after the horizon that the kernel can put before the end of the last window
    /// (F its cumulative mass; as accurate as F in `f64`).
    pub truncation_estimate: Option<f64>,
    /// The signal's energy arriving after the last window (without ambient light), exactly
    /// for a box/Dirac kernel rendered to the end of the last window.
    #[serde(with = "crate::scalar::serde_exact::option")]
    pub after: Option<Exact>,
    /// The same in `f64`, for any kernel (uncertain by at most `truncation_bound`).
    pub after_f64: Option<f64>,
}

impl Transfer {
    /// Measures the complete train with `sensor` (noise seeded by `seed`).
    ///
    /// `horizon`: where to stop rendering; by default the end of the last window (for
    /// box/Dirac kernels, which makes every bin exact) or that end plus the kernel's reach
    /// before an impulse (Gaussian and exponential kernels). `max_steps` bounds the
    /// recurrence steps (quanta).
    ///
    /// # Example
    /// The seed's world, unit bins on [0, 4): the impulses 1 at 1/2 and 1/2 at 5/2 fall in
    /// bins 0 and 2; everything after t = 4 (1/4 + 1/8 + … = 1/2) is in `after`, exactly.
    /// ```
    /// use tprf::parse_exact as q;
    /// use tprf::line::{Emitter, Interface, Observer, WorldSpec};
    /// use tprf::line::closed_form::{ClosedForm, ClosedFormOptions};
    /// use tprf::sensor::{Bins, Envelope, Sensor};
    /// let world = WorldSpec::new("two walls")
    ///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
    ///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
    ///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
    ///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
    ///     .build()?;
    /// let cf = ClosedForm::new(&world, &ClosedFormOptions::default())?;
    /// let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,1,4".parse::<Bins>()?.into())?;
    /// let m = cf.transfers()[0].measure(&sensor, 0, None, 1_000_000)?;
    /// assert_eq!(m.measurement.expected_exact.unwrap(), [q("1")?, q("0")?, q("1/2")?, q("0")?]);
    /// assert_eq!(m.after, Some(q("1/2")?));
    /// assert_eq!(m.truncation_bound, Some(q("0")?));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn measure(
        &self,
        sensor: &Sensor,
        seed: u64,
        horizon: Option<&Exact>,
        max_steps: u64,
    ) -> Result<CompleteMeasurement, ClosedFormError> {
        let sampling = sensor.sampling();
        let end = (0..sampling.len())
            .map(|i| sampling.window(i).end().clone())
            .max()
            .unwrap_or_else(Exact::zero);
        let kernel = sensor.kernel();
        let compact = kernel.support_exact().is_some();
        let default = if compact {
            end.clone()
        } else {
            let (lo, _) = kernel.support();
            let reach = if lo.is_finite() && lo < 0.0 {
                (-lo).ceil()
            } else {
                0.0
            };
            end.clone() + Exact::from_integer((reach as i64).into())
        };
        let horizon = horizon.cloned().unwrap_or(default);
        let (train, stop, _) = self.run::<Exact>(&horizon, max_steps, usize::MAX);
        if stop.is_some() {
            return Err(ClosedFormError::Budget {
                field: "max_events",
                why: "the recurrence needs more steps (quanta) than allowed to reach the horizon",
            });
        }
        let measurement = sensor
            .measure(&train, seed)
            .map_err(|e| ClosedFormError::Sensor(e.to_string()))?;
        let area = kernel.area().clone();
        let train_tail = self.tail(&horizon);
        let exact_bins = compact && horizon >= end;
        let truncation_bound = if exact_bins {
            Some(Exact::zero())
        } else {
            train_tail.clone().map(|t| t * area.clone())
        };
        let truncation_estimate = if exact_bins {
            Some(0.0)
        } else {
            train_tail.as_ref().map(|t| {
                let reach = kernel.cdf(exact_to_f64(&(end.clone() - horizon.clone())));
                (exact_to_f64(t) * reach).next_up()
            })
        };
        let total = self.steady();
        let after = match (&total, exact_bins) {
            (Some(total), true) => {
                let mut before = Exact::zero();
                for term in train.terms() {
                    before += kernel
                        .cdf_exact(&(end.clone() - term.time.clone()))
                        .expect("box/Dirac kernels have exact cdfs")
                        * term.weight.clone();
                }
                Some(total.clone() * area.clone() - before)
            }
            _ => None,
        };
        let after_f64 = match (&after, &total) {
            (Some(a), _) => Some(exact_to_f64(a)),
            (None, Some(total)) => {
                let end = exact_to_f64(&end);
                let before: f64 = train
                    .terms()
                    .iter()
                    .map(|t| exact_to_f64(&t.weight) * kernel.cdf(end - exact_to_f64(&t.time)))
                    .sum();
                Some(exact_to_f64(total) * exact_to_f64(&area) - before)
            }
            _ => None,
        };
        Ok(CompleteMeasurement {
            measurement,
            horizon,
            terms: train.len(),
            train_tail,
            truncation_bound,
            truncation_estimate,
            after,
            after_f64,
        })
    }
}
