//! Where the signal is integrated: uniform histogram bins or arbitrary windows.

use super::{invalid, parse_time, Result, SensorError};
use crate::scalar::{exact_to_f64, format_exact, serde_exact, Exact};
use num_traits::Signed;
use serde::{Deserialize, Serialize};
use std::str::FromStr;

/// The most samples (bins or windows) one measurement may have: 10⁸. A measurement keeps
/// three `f64` vectors (expected, noisy, window edges on output), so this caps memory at a
/// few GB; larger requests are an error, not an allocation failure.
pub const MAX_BINS: u64 = 100_000_000;

fn check_count(count: u128) -> Result<()> {
    if count == 0 {
        return Err(SensorError::ZeroBins);
    }
    if count > MAX_BINS as u128 {
        return Err(SensorError::TooManyBins {
            count,
            cap: MAX_BINS,
        });
    }
    Ok(())
}

/// A uniform histogram in optical path length, as mitransient/tal's `start_opl`,
/// `bin_width_opl`, `temporal_bins`: bin i covers `[start + i·w, start + (i+1)·w)`.
///
/// # Example
/// ```
/// use tprf::sensor::Bins;
/// use tprf::parse_exact as q;
/// let b: Bins = "0,0.01,1000".parse()?;
/// assert_eq!(b.edge(3), q("3/100")?);
/// assert_eq!(b.end(), q("10")?);
/// // Seconds are converted exactly with c = 299 792 458 m/s: 1 ns of light travel.
/// let ns: Bins = "0,1ns,10".parse()?;
/// assert_eq!(ns.width(), &q("299792458/1000000000")?);
/// assert!("0,0.01,0".parse::<Bins>().is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "BinsFields", into = "BinsFields")]
pub struct Bins {
    start: Exact,
    width: Exact,
    count: usize,
}

/// The serialised form of [`Bins`], validated on reading.
#[derive(Serialize, Deserialize)]
struct BinsFields {
    #[serde(with = "serde_exact")]
    start_opl: Exact,
    #[serde(with = "serde_exact")]
    bin_width_opl: Exact,
    temporal_bins: u64,
}

impl TryFrom<BinsFields> for Bins {
    type Error = SensorError;
    fn try_from(f: BinsFields) -> Result<Self> {
        check_count(f.temporal_bins as u128)?;
        Bins::new(f.start_opl, f.bin_width_opl, f.temporal_bins as usize)
    }
}

impl From<Bins> for BinsFields {
    fn from(b: Bins) -> Self {
        BinsFields {
            start_opl: b.start,
            bin_width_opl: b.width,
            temporal_bins: b.count as u64,
        }
    }
}

impl Bins {
    /// `count` bins of width `width` from `start`, in optical path length (metres).
    ///
    /// Errors: `width ≤ 0`, `count = 0`, or `count >` [`MAX_BINS`].
    pub fn new(start: Exact, width: Exact, count: usize) -> Result<Self> {
        if !width.is_positive() {
            return Err(invalid(
                "bins.width",
                format_exact(&width),
                "the bin width must be strictly positive",
            ));
        }
        check_count(count as u128)?;
        Ok(Bins {
            start,
            width,
            count,
        })
    }

    /// The same with `start` and `width` in seconds (converted exactly, c = 299 792 458 m/s).
    pub fn from_seconds(start_seconds: Exact, width_seconds: Exact, count: usize) -> Result<Self> {
        let c = Exact::from_integer(299_792_458.into());
        Self::new(start_seconds * c.clone(), width_seconds * c, count)
    }

    /// The start of bin 0 (optical path length).
    pub fn start(&self) -> &Exact {
        &self.start
    }

    /// The bin width (optical path length).
    pub fn width(&self) -> &Exact {
        &self.width
    }

    /// The number of bins.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Edge i: `start + i·width` (edge `count` is the end).
    pub fn edge(&self, i: usize) -> Exact {
        self.start.clone() + self.width.clone() * Exact::from_integer(i.into())
    }

    /// The end of the last bin.
    pub fn end(&self) -> Exact {
        self.edge(self.count)
    }

    /// Bin i as a window.
    pub fn window(&self, i: usize) -> Window {
        Window {
            start: self.edge(i),
            end: self.edge(i + 1),
        }
    }

    /// `count` bins from `start` with width `width` given as `f64` (their exact binary
    /// values), for fits and estimators that work on sampled waveforms.
    ///
    /// Errors: a non-finite start or width, and those of [`Bins::new`].
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Bins;
    /// let b = Bins::from_f64(0.0, 0.1, 5)?;
    /// assert_eq!((b.start_f64(), b.width_f64()), (0.0, 0.1)); // the same f64s back
    /// assert_eq!(b.center_f64(2), 0.0 + 2.5 * 0.1);
    /// assert!(Bins::from_f64(f64::NAN, 0.1, 5).is_err() && Bins::from_f64(0.0, 0.0, 5).is_err());
    /// # Ok::<(), tprf::sensor::SensorError>(())
    /// ```
    pub fn from_f64(start: f64, width: f64, count: usize) -> Result<Self> {
        let exact = |field: &'static str, x: f64| {
            Exact::from_float(x).ok_or_else(|| invalid(field, x, "it must be a finite number"))
        };
        Self::new(
            exact("bins.start", start)?,
            exact("bins.width", width)?,
            count,
        )
    }

    /// The start of bin 0 as the nearest `f64`.
    pub fn start_f64(&self) -> f64 {
        exact_to_f64(&self.start)
    }

    /// The bin width as the nearest `f64`.
    pub fn width_f64(&self) -> f64 {
        exact_to_f64(&self.width)
    }

    /// The centre of bin i in `f64`, `start + (i + ½)·width`: the time a sampled waveform's
    /// sample i is attributed to.
    pub fn center_f64(&self, i: usize) -> f64 {
        self.start_f64() + (i as f64 + 0.5) * self.width_f64()
    }

    /// Every bin's centre in `f64` (one conversion of start and width).
    pub fn centers_f64(&self) -> Vec<f64> {
        let (s, w) = (self.start_f64(), self.width_f64());
        (0..self.count).map(|i| s + (i as f64 + 0.5) * w).collect()
    }

    /// Every bin's `(start, end)` in `f64`: `(s + i·w, s + (i + 1)·w)` with s and w the
    /// `f64` start and width.
    pub fn windows_f64(&self) -> Vec<(f64, f64)> {
        let (s, w) = (self.start_f64(), self.width_f64());
        (0..self.count)
            .map(|i| (s + i as f64 * w, s + (i + 1) as f64 * w))
            .collect()
    }
}

impl FromStr for Bins {
    type Err = SensorError;

    /// Parses `START,WIDTH,COUNT`. START and WIDTH are exact rationals in optical path length
    /// (metres), or carry a time unit: `s`, `ms`, `us`, `ns`, `ps`, `fs` (or `m`).
    fn from_str(s: &str) -> Result<Self> {
        let parts: Vec<&str> = s.split(',').map(str::trim).collect();
        if parts.len() != 3 {
            return Err(SensorError::Parse {
                what: "bins",
                text: s.to_string(),
                why: "expected START,WIDTH,COUNT, e.g. `0,0.01,1000` or `0,33ps,1000`".into(),
            });
        }
        let start = parse_time("bins start", parts[0])?;
        let width = parse_time("bins width", parts[1])?;
        let count: u128 = parts[2].parse().map_err(|_| SensorError::Parse {
            what: "bins count",
            text: parts[2].to_string(),
            why: "the bin count must be a non-negative integer".into(),
        })?;
        check_count(count)?;
        Bins::new(start, width, count as usize)
    }
}

/// A half-open integration window `[start, end)` in optical path length.
///
/// # Example
/// ```
/// use tprf::sensor::Window;
/// use tprf::parse_exact as q;
/// let w = Window::new(q("1/2")?, q("3/2")?)?;
/// assert_eq!(w.length(), q("1")?);
/// assert!(Window::new(q("1")?, q("1")?).is_err());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(try_from = "WindowFields", into = "WindowFields")]
pub struct Window {
    start: Exact,
    end: Exact,
}

#[derive(Serialize, Deserialize)]
struct WindowFields {
    #[serde(with = "serde_exact")]
    start: Exact,
    #[serde(with = "serde_exact")]
    end: Exact,
}

impl TryFrom<WindowFields> for Window {
    type Error = SensorError;
    fn try_from(f: WindowFields) -> Result<Self> {
        Window::new(f.start, f.end)
    }
}

impl From<Window> for WindowFields {
    fn from(w: Window) -> Self {
        WindowFields {
            start: w.start,
            end: w.end,
        }
    }
}

impl Window {
    /// The window `[start, end)`; errors unless `end > start`.
    pub fn new(start: Exact, end: Exact) -> Result<Self> {
        if end <= start {
            return Err(invalid(
                "window.end",
                format!("{} (start {})", format_exact(&end), format_exact(&start)),
                "a window must end strictly after it starts",
            ));
        }
        Ok(Window { start, end })
    }

    /// The start (inclusive).
    pub fn start(&self) -> &Exact {
        &self.start
    }

    /// The end (exclusive).
    pub fn end(&self) -> &Exact {
        &self.end
    }

    /// `end − start`.
    pub fn length(&self) -> Exact {
        self.end.clone() - self.start.clone()
    }

    /// `(start, end)` as `f64`.
    pub fn to_f64(&self) -> (f64, f64) {
        (exact_to_f64(&self.start), exact_to_f64(&self.end))
    }
}

/// The integration windows of a measurement.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Sampling {
    /// A uniform histogram (each term costs only the bins its kernel reaches).
    Bins(Bins),
    /// Arbitrary windows, in any order, possibly overlapping.
    Windows(Vec<Window>),
}

impl From<Bins> for Sampling {
    fn from(b: Bins) -> Self {
        Sampling::Bins(b)
    }
}

impl Sampling {
    /// Checks the number of samples (≥ 1 and ≤ [`MAX_BINS`]).
    pub fn validate(&self) -> Result<()> {
        check_count(self.len() as u128)
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        match self {
            Sampling::Bins(b) => b.count(),
            Sampling::Windows(w) => w.len(),
        }
    }

    /// Whether there are no samples (never true for a validated sampling).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Sample i's window.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn window(&self, i: usize) -> Window {
        match self {
            Sampling::Bins(b) => {
                assert!(i < b.count(), "bin {i} out of range");
                b.window(i)
            }
            Sampling::Windows(w) => w[i].clone(),
        }
    }

    /// Every window's `(start, end)` in `f64`.
    pub fn windows_f64(&self) -> Vec<(f64, f64)> {
        match self {
            Sampling::Bins(b) => b.windows_f64(),
            Sampling::Windows(ws) => ws.iter().map(Window::to_f64).collect(),
        }
    }

    /// Sample i's exact length.
    ///
    /// # Panics
    /// If `i >= self.len()`.
    pub fn length(&self, i: usize) -> Exact {
        match self {
            Sampling::Bins(b) => {
                assert!(i < b.count(), "bin {i} out of range");
                b.width.clone()
            }
            Sampling::Windows(w) => w[i].length(),
        }
    }

    /// Every window's length in `f64` (without an exact rational per bin).
    pub fn lengths_f64(&self) -> Vec<f64> {
        match self {
            Sampling::Bins(b) => vec![exact_to_f64(&b.width); b.count],
            Sampling::Windows(ws) => ws.iter().map(|w| exact_to_f64(&w.length())).collect(),
        }
    }
}
