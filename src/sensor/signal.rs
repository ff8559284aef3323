//! A signal: an impulse train convolved with a kernel, kept symbolic.

use super::{Bins, Kernel, Result, Sampling, SensorError, Window};
use crate::response::ImpulseTrain;
use crate::scalar::{exact_to_f64, Exact, Scalar};
use crate::time::Time;
use num_traits::{Signed, ToPrimitive, Zero};
use std::cmp::Ordering;
use std::sync::Arc;

/// `train ∗ kernel` = Σᵢ wᵢ·kernel(t − τᵢ), a symbolic sum of shifted, scaled kernels.
///
/// It can be evaluated at any t, integrated over any window (exactly, for an exact train
/// and a box/Dirac kernel), binned and sampled for plotting. Every term costs only the
/// windows its kernel reaches.
///
/// # Example
/// ```
/// use tprf::sensor::{Kernel, Signal};
/// use tprf::{parse_exact as q, ImpulseTrain};
/// let train = ImpulseTrain::from_pairs([(q("1")?, q("2")?)]);
/// let s = Signal::new(&train, Kernel::from_envelope(&"box:4".parse()?)?)?;
/// assert_eq!(s.value(2.0), Some(0.5)); // 2 · 1/4 on [1, 5)
/// assert_eq!(s.integral_exact(&q("0")?, &q("2")?), Some(q("1/2")?));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone)]
pub struct Signal {
    kernel: Kernel,
    /// Each term's time (the midpoint of its enclosure for certified times).
    times: Vec<f64>,
    weights: Vec<f64>,
    /// The exact terms, kept when the train's times and weights are exact.
    exact: Option<Vec<(Exact, Exact)>>,
    /// Terms whose time is known only through an enclosure: (index, lo, hi, edge decision).
    uncertain: Vec<Uncertain>,
}

/// Decides on which side of a rational edge a certified time lies (`None`: undecided).
type EdgeOracle = Arc<dyn Fn(&Exact) -> Option<Ordering> + Send + Sync>;

/// A term whose time is known only through an enclosure [lo, hi].
#[derive(Clone)]
struct Uncertain {
    index: usize,
    lo: f64,
    hi: f64,
    side_of: EdgeOracle,
}

impl std::fmt::Debug for Signal {
    fn fmt(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
        f.debug_struct("Signal")
            .field("kernel", &self.kernel)
            .field("terms", &self.times.len())
            .field("exact", &self.exact.is_some())
            .field("uncertain", &self.uncertain.len())
            .finish()
    }
}

impl PartialEq for Signal {
    fn eq(&self, other: &Self) -> bool {
        self.kernel == other.kernel
            && self.times == other.times
            && self.weights == other.weights
            && self.exact == other.exact
            && self.uncertain.len() == other.uncertain.len()
    }
}

/// The noise-free integrals of a signal over a [`Sampling`].
#[derive(Debug, Clone, PartialEq)]
pub struct Expectation {
    /// Per sample, in `f64` (the rounded exact values when those exist).
    pub values: Vec<f64>,
    /// Per sample, exact, when the train is exact and the kernel is box/Dirac.
    pub exact: Option<Vec<Exact>>,
    /// How many (term, sample) integrals were evaluated: the cost of the measurement.
    pub evaluations: u64,
    /// Per sample, a bound on |true − value|, when some part of the signal is not known
    /// exactly: certified times whose enclosure reaches across a window edge, and the
    /// quadrature error of continuous terms. `None` when every value is exact or rounded only.
    pub error: Option<Vec<f64>>,
}

impl Signal {
    /// The signal `train ∗ kernel`. Trains with exact times and weights keep their exact
    /// terms for the exact path; terms whose time is only enclosed (certified times) are binned
    /// soundly: a term whose enclosure reaches across a window edge is decided by its time type,
    /// and when that cannot decide, its possible contribution goes into the sample's error
    /// bound ([`Expectation::error`]) — never dropped, never guessed.
    ///
    /// Errors: a time or weight that is not finite (or too large for `f64`).
    pub fn new<T: Time, W: Scalar>(train: &ImpulseTrain<T, W>, kernel: Kernel) -> Result<Self> {
        let n = train.len();
        let mut times = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        let mut uncertain = Vec::new();
        for (index, term) in train.terms().iter().enumerate() {
            let (t, w) = (term.time.nearest_f64(), term.weight.to_f64());
            let (lo, hi) = term.time.bounds();
            for (field, value) in [("time", t), ("weight", w), ("time", lo), ("time", hi)] {
                if !value.is_finite() {
                    return Err(SensorError::NonFiniteTrain {
                        index,
                        field,
                        value,
                    });
                }
            }
            if lo < hi {
                let time = term.time.clone();
                uncertain.push(Uncertain {
                    index,
                    lo,
                    hi,
                    side_of: Arc::new(move |edge: &Exact| time.compare_rational(edge)),
                });
            }
            times.push(t);
            weights.push(w);
        }
        let exact = if T::EXACT && W::EXACT {
            train
                .terms()
                .iter()
                .map(|t| Some((t.time.as_rational()?, t.weight.to_exact()?)))
                .collect()
        } else {
            None
        };
        Ok(Signal {
            kernel,
            times,
            weights,
            exact,
            uncertain,
        })
    }

    /// The kernel.
    pub fn kernel(&self) -> &Kernel {
        &self.kernel
    }

    /// The number of impulse terms.
    pub fn len(&self) -> usize {
        self.times.len()
    }

    /// Whether the signal has no terms.
    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// Indices of the terms with `from ≤ τ ≤ to` (times are sorted).
    fn term_range(&self, from: f64, to: f64) -> std::ops::Range<usize> {
        let a = self.times.partition_point(|&t| t < from);
        let b = self.times.partition_point(|&t| t <= to);
        a..b.max(a)
    }

    /// The value (train ∗ kernel)(t), or `None` for a pure Dirac kernel.
    pub fn value(&self, t: f64) -> Option<f64> {
        if self.kernel.is_dirac() {
            return None;
        }
        let (lo, hi) = self.kernel.support();
        let mut sum = 0.0;
        for i in self.term_range(t - hi, t - lo) {
            sum += self.weights[i] * self.kernel.density(t - self.times[i]).unwrap_or(0.0);
        }
        Some(sum)
    }

    /// `n` samples `(t, value)` evenly spaced over `[start, end]` for plotting, or `None` for
    /// a pure Dirac kernel.
    pub fn sample(&self, start: f64, end: f64, n: usize) -> Option<Vec<(f64, f64)>> {
        let step = if n > 1 {
            (end - start) / (n - 1) as f64
        } else {
            0.0
        };
        (0..n)
            .map(|i| {
                let t = start + i as f64 * step;
                self.value(t).map(|v| (t, v))
            })
            .collect()
    }

    /// ∫_a^b (train ∗ kernel)(t) dt over `[a, b)`, in `f64`.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        self.window_f64(a, b).0
    }

    fn window_f64(&self, a: f64, b: f64) -> (f64, u64) {
        let (lo, hi) = self.kernel.support();
        let range = self.term_range(a - hi, b - lo);
        let count = range.len() as u64;
        let mut sum = 0.0;
        for i in range {
            let t = self.times[i];
            sum += self.weights[i] * (self.kernel.cdf(b - t) - self.kernel.cdf(a - t));
        }
        (sum, count)
    }

    /// The exact ∫_a^b over `[a, b)`, when the train is exact and the kernel box/Dirac.
    pub fn integral_exact(&self, a: &Exact, b: &Exact) -> Option<Exact> {
        self.window_exact(a, b).map(|(v, _)| v)
    }

    fn window_exact(&self, a: &Exact, b: &Exact) -> Option<(Exact, u64)> {
        let terms = self.exact.as_ref()?;
        let (lo, hi) = self.kernel.support_exact()?;
        let from = a.clone() - hi;
        let to = b.clone() - lo;
        let first = terms.partition_point(|(t, _)| *t < from);
        let last = terms.partition_point(|(t, _)| *t <= to).max(first);
        let mut sum = Exact::zero();
        for (t, w) in &terms[first..last] {
            let mass = self.kernel.cdf_exact(&(b.clone() - t))?
                - self.kernel.cdf_exact(&(a.clone() - t))?;
            sum += &(mass * w.clone());
        }
        Some((sum, (last - first) as u64))
    }

    /// The integrals over every sample of `sampling`, exact where possible.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::{Bins, Kernel, Signal};
    /// use tprf::{parse_exact as q, ImpulseTrain};
    /// let train = ImpulseTrain::from_pairs([(q("0")?, q("1")?)]);
    /// let kernel = Kernel::new(&["box:1".parse()?, "box:1".parse()?])?; // triangle on [0, 2]
    /// let e = Signal::new(&train, kernel)?.expectation(&"0,1/2,4".parse::<Bins>()?.into());
    /// let exact: Vec<String> = e.exact.unwrap().iter().map(tprf::format_exact).collect();
    /// assert_eq!(exact, ["1/8", "3/8", "3/8", "1/8"]);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn expectation(&self, sampling: &Sampling) -> Expectation {
        let exact = match sampling {
            Sampling::Bins(b) => self.bins_exact(b),
            Sampling::Windows(ws) => self.windows_exact(ws),
        };
        if let Some((exact, evaluations)) = exact {
            return Expectation {
                values: exact.iter().map(exact_to_f64).collect(),
                exact: Some(exact),
                evaluations,
                error: None,
            };
        }
        let (values, evaluations) = match sampling {
            Sampling::Bins(b) => self.bins_f64(b),
            Sampling::Windows(ws) => {
                let mut evaluations = 0;
                let values = ws
                    .iter()
                    .map(|w| {
                        let (a, b) = w.to_f64();
                        let (v, n) = self.window_f64(a, b);
                        evaluations += n;
                        v
                    })
                    .collect();
                (values, evaluations)
            }
        };
        let mut e = Expectation {
            values,
            exact: None,
            evaluations,
            error: None,
        };
        if !self.uncertain.is_empty() {
            self.settle_uncertain(sampling, &mut e);
        }
        e
    }

    /// Corrects the samples for terms whose time is only enclosed. The f64 pass above put each
    /// at the midpoint of its enclosure; here every sample the enclosure can influence gets
    /// the bound on how far the term's true contribution can be from that: the kernel's
    /// cumulative F is monotone, so for t ∈ [lo, hi] the window mass F(b − t) − F(a − t) is
    /// within (F(b − lo) − F(b − hi)) + (F(a − lo) − F(a − hi)) of its midpoint value. For a
    /// Dirac kernel a window edge inside the enclosure is first decided exactly by the time type;
    /// only an undecided edge leaves an error.
    fn settle_uncertain(&self, sampling: &Sampling, e: &mut Expectation) {
        let windows = sampling.windows_f64();
        let mut error = vec![0.0; windows.len()];
        let dirac = self.kernel.is_dirac();
        let (klo, khi) = self.kernel.support();
        for u in &self.uncertain {
            let w = self.weights[u.index];
            let mid = self.times[u.index];
            for (i, &(a, b)) in windows.iter().enumerate() {
                if u.hi + khi < a || u.lo + klo >= b {
                    continue;
                }
                if dirac {
                    // The sides of this window's edges, exactly where the enclosure reaches them.
                    let window = sampling.window(i);
                    let side = |edge: &Exact, f: f64| -> Option<bool> {
                        if f < u.lo.next_down() {
                            Some(true) // the time is after the edge
                        } else if f > u.hi.next_up() {
                            Some(false)
                        } else {
                            (u.side_of)(edge).map(|o| o != Ordering::Less)
                        }
                    };
                    let inside = match (side(window.start(), a), side(window.end(), b)) {
                        (Some(after_start), Some(after_end)) => Some(after_start && !after_end),
                        _ => None,
                    };
                    let counted = mid >= a && mid < b;
                    match inside {
                        Some(true) if !counted => e.values[i] += w,
                        Some(false) if counted => e.values[i] -= w,
                        Some(_) => {}
                        None => error[i] += w.abs(),
                    }
                } else {
                    let k = &self.kernel;
                    let spread =
                        (k.cdf(b - u.lo) - k.cdf(b - u.hi)) + (k.cdf(a - u.lo) - k.cdf(a - u.hi));
                    error[i] += w.abs() * spread.abs();
                }
            }
        }
        if error.iter().any(|&x| x > 0.0) {
            e.error = Some(error);
        }
    }

    fn windows_exact(&self, windows: &[Window]) -> Option<(Vec<Exact>, u64)> {
        let mut evaluations = 0;
        let mut out = Vec::with_capacity(windows.len());
        for w in windows {
            let (v, n) = self.window_exact(w.start(), w.end())?;
            evaluations += n;
            out.push(v);
        }
        Some((out, evaluations))
    }

    /// The `f64` bin integrals: per term, locate the first reached bin by arithmetic, then
    /// walk the edges until the kernel's support ends, one CDF evaluation per edge.
    fn bins_f64(&self, bins: &Bins) -> (Vec<f64>, u64) {
        let n = bins.count();
        let start = exact_to_f64(bins.start());
        let width = exact_to_f64(bins.width());
        let inverse = 1.0 / width;
        let end = start + n as f64 * width;
        let last = n as i64 - 1;
        let (lo, hi) = self.kernel.support();
        let mut out = vec![0.0; n];
        let mut evaluations = 0u64;
        for (&t, &w) in self.times.iter().zip(&self.weights) {
            if t + hi < start || t + lo >= end {
                continue;
            }
            // One bin of margin on each side absorbs rounding in the index arithmetic.
            let i0 = (((t + lo - start) * inverse).floor() as i64 - 1).clamp(0, last) as usize;
            let i1 = (((t + hi - start) * inverse).floor() as i64 + 1).clamp(0, last) as usize;
            let mut previous = self.kernel.cdf(start + i0 as f64 * width - t);
            for (i, slot) in out.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                let next = self.kernel.cdf(start + (i + 1) as f64 * width - t);
                *slot += w * (next - previous);
                previous = next;
            }
            evaluations += (i1 - i0 + 1) as u64;
        }
        (out, evaluations)
    }

    /// The exact bin integrals (same walk, in rationals).
    fn bins_exact(&self, bins: &Bins) -> Option<(Vec<Exact>, u64)> {
        let terms = self.exact.as_ref()?;
        let (lo, hi) = self.kernel.support_exact()?;
        let n = bins.count();
        let last = n as i64 - 1;
        let end = bins.end();
        let mut out = vec![Exact::zero(); n];
        let mut evaluations = 0u64;
        let index = |x: Exact| -> usize {
            let q = (x / bins.width().clone()).floor().to_integer();
            let q: i64 = q
                .to_i64()
                .unwrap_or(if q.is_positive() { i64::MAX } else { i64::MIN });
            q.clamp(0, last) as usize
        };
        for (t, w) in terms {
            let (lo_t, hi_t) = (t.clone() + lo.clone(), t.clone() + hi.clone());
            if hi_t < *bins.start() || lo_t >= end {
                continue;
            }
            let i0 = index(lo_t - bins.start().clone());
            let i1 = index(hi_t - bins.start().clone());
            let mut previous = self.kernel.cdf_exact(&(bins.edge(i0) - t))?;
            for (i, slot) in out.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                let next = self.kernel.cdf_exact(&(bins.edge(i + 1) - t))?;
                *slot += &((next.clone() - previous) * w.clone());
                previous = next;
            }
            evaluations += (i1 - i0 + 1) as u64;
        }
        Some((out, evaluations))
    }
}
