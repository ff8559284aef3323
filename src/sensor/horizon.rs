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
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn horizon(&self) -> Exact {
        let (lo, _) = self.kernel().support();
        let reach = if lo.is_finite() && lo < 0.0 {
            (-lo).ceil()
        } else {
            0.0
        };
        self.sampling().end() + Exact::from_integer((reach as i64).into())
    }
}
