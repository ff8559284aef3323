//! How far a response must be rendered for a sensor to see all of it.

use super::{Sampling, Sensor};
use crate::scalar::Exact;

impl Sampling {
    /// The end of the latest window (the end of the last bin, or the largest window end).
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::{Bins, Sampling, Window};
    /// use tprf::parse_exact as q;
    /// let bins: Sampling = "0,1/4,8".parse::<Bins>()?.into();
    /// assert_eq!(bins.end(), q("2")?);
    /// let windows = Sampling::Windows(vec![Window::new(q("3")?, q("5")?)?, Window::new(q("0")?, q("1")?)?]);
    /// assert_eq!(windows.end(), q("5")?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn end(&self) -> Exact {
        match self {
            Sampling::Bins(b) => b.end(),
            Sampling::Windows(ws) => ws
                .iter()
                .map(|w| w.end().clone())
                .max()
                .unwrap_or_else(|| Exact::from_integer(0.into())),
        }
    }
}

impl Sensor {
    /// The render horizon this sensor needs: the end of the latest window plus the kernel's
    /// reach before an impulse (−lo of its support [lo, hi] when lo < 0, e.g. a Gaussian's
    /// cut-off at −8σ), that reach rounded up to a whole unit so the horizon stays a short
    /// exact rational. An impulse after it reaches no window (its kernel starts after the
    /// last window ends), so a train rendered to this horizon is measured exactly as the
    /// infinite train is.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::{Bins, Envelope, Sensor};
    /// use tprf::parse_exact as q;
    /// let bins = "0,1/100,250".parse::<Bins>()?; // ends at 5/2
    /// // A box kernel starts at the impulse: nothing before it.
    /// let boxed = Sensor::new("box:1/2".parse()?, Envelope::Dirac, bins.clone().into())?;
    /// assert_eq!(boxed.horizon(), q("5/2")?);
    /// // A Gaussian of σ = 0.2 reaches 8σ = 1.6 before its centre: rounded up to 2.
    /// let gaussian = Sensor::new("gaussian:0.2".parse()?, Envelope::Dirac, bins.into())?;
    /// assert_eq!(gaussian.horizon(), q("9/2")?);
    /// // A huge σ is not truncated to an integer type: 8·10²⁹ + 5/2.
    /// let wide = Sensor::new("gaussian:1e29".parse()?, Envelope::Dirac, "0,1/100,250".parse::<Bins>()?.into())?;
    /// assert!(wide.horizon() > q("7e29")?);
    /// // Windows entirely before t = 0: the horizon is 0, never negative.
    /// let early = Sensor::new(Envelope::Dirac, Envelope::Dirac, "-5,1,3".parse::<Bins>()?.into())?;
    /// assert_eq!(early.horizon(), q("0")?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn horizon(&self) -> Exact {
        let (lo, _) = self.kernel().support();
        let reach = if lo.is_finite() && lo < 0.0 {
            (-lo).ceil()
        } else {
            0.0
        };
        // The reach exactly (an integer-valued f64, never cast to a narrower integer type,
        // so σ = 10³⁰ still gives 8·10³⁰), and never a negative horizon when every window
        // ends before t = 0 (nothing can be seen then, and no horizon was given).
        let reach = Exact::from_float(reach).unwrap_or_else(|| Exact::from_integer(0.into()));
        let zero = Exact::from_integer(0.into());
        let horizon = self.sampling().end() + reach;
        if horizon < zero {
            zero
        } else {
            horizon
        }
    }
}

/// The relative energy tolerance of a window render ([`Sensor::window_budget`]): the run
/// stops once the energy still in flight is at most this fraction of the emitted energy.
pub const WINDOW_TOLERANCE: f64 = 1e-12;

impl Sensor {
    /// The budget that renders a train complete for this sensor's windows: the horizon of
    /// [`Sensor::horizon`], no bounce limit, and an energy threshold of
    /// [`WINDOW_TOLERANCE`] × `emitted` (so at most that much energy can be missing from
    /// the windows), with the default event and memory budgets. A run under it that stops
    /// for another reason says how much may be missing ([`Completeness`]).
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::{Bins, Envelope, Sensor};
    /// use tprf::parse_exact as q;
    /// let s = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,1/4,8".parse::<Bins>()?.into())?;
    /// let b = s.window_budget(&q("2")?);
    /// assert_eq!((b.horizon, b.max_bounces), (Some(q("2")?), None));
    /// assert_eq!(b.energy_threshold, Some(q("2")? * q("1e-12")?));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn window_budget(&self, emitted: &Exact) -> crate::Budget {
        let tolerance = Exact::new(1.into(), 1_000_000_000_000i64.into());
        crate::Budget::new()
            .with_horizon(self.horizon())
            .with_energy_threshold(emitted.clone() * tolerance)
    }
}

/// How complete the train behind a measurement was in the measurement's windows.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Completeness {
    /// Why the render stopped.
    pub stop: crate::transport::StopReason,
    /// An upper bound of the energy that could still reach the windows but is not in the
    /// train: 0 when the render was complete to the sensor's horizon (nothing left in
    /// flight, or it stopped at a horizon at or after [`Sensor::horizon`]); otherwise the
    /// energy in flight when it stopped (including what a bounce limit held back).
    #[serde(with = "crate::scalar::serde_exact")]
    pub missing_energy: Exact,
    /// The same as an `f64`.
    pub missing_energy_f64: f64,
}

impl Completeness {
    /// The completeness of a render (its stop and the ledger's energy in flight) for
    /// `sensor`.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::{Bins, Completeness, Envelope, Sensor};
    /// use tprf::transport::{Stop, StopReason};
    /// use tprf::parse_exact as q;
    /// let s = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,1/4,8".parse::<Bins>()?.into())?;
    /// let stop = |reason, until| Stop { reason, events: 9, peak_live_wavefronts: 1, complete_until: until, omitted: Vec::new() };
    /// // Stopped at the sensor's horizon (2): nothing that reaches a window is missing.
    /// let c = Completeness::of(&s, &stop(StopReason::Horizon, Some(q("2")?)), &q("1/8")?);
    /// assert_eq!(c.missing_energy, q("0")?);
    /// // Stopped by the bounce limit: what it held back may still arrive.
    /// let c = Completeness::of(&s, &stop(StopReason::BounceLimit, None), &q("1/8")?);
    /// assert_eq!(c.missing_energy, q("1/8")?);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn of(sensor: &Sensor, stop: &crate::transport::Stop, in_flight: &Exact) -> Self {
        use crate::transport::StopReason;
        let complete = match stop.reason {
            StopReason::Exhausted => true,
            StopReason::Horizon => stop
                .complete_until
                .as_ref()
                .is_some_and(|t| *t >= sensor.horizon()),
            _ => false,
        };
        let missing = if complete {
            Exact::from_integer(0.into())
        } else {
            in_flight.clone()
        };
        Completeness {
            stop: stop.reason,
            missing_energy_f64: crate::scalar::exact_to_f64(&missing),
            missing_energy: missing,
        }
    }
}
