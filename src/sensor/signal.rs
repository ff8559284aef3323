//! A signal: an impulse train convolved with a kernel, kept symbolic.

use super::{Bins, Kernel, Result, Sampling, SensorError, Window};
use crate::response::ImpulseTrain;
use crate::scalar::{exact_to_f64, Exact, Scalar};
use num_traits::{Signed, ToPrimitive, Zero};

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
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    kernel: Kernel,
    times: Vec<f64>,
    weights: Vec<f64>,
    /// The exact terms, kept when the train's scalar is exact.
    exact: Option<Vec<(Exact, Exact)>>,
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
}

impl Signal {
    /// The signal `train ∗ kernel`. Exact trains keep their exact terms for the exact path.
    ///
    /// Errors: a time or weight that is not finite (or too large for `f64`).
    pub fn new<S: Scalar>(train: &ImpulseTrain<S>, kernel: Kernel) -> Result<Self> {
        let n = train.len();
        let mut times = Vec::with_capacity(n);
        let mut weights = Vec::with_capacity(n);
        for (index, term) in train.terms().iter().enumerate() {
            let (t, w) = (term.time.to_f64(), term.weight.to_f64());
            for (field, value) in [("time", t), ("weight", w)] {
                if !value.is_finite() {
                    return Err(SensorError::NonFiniteTrain {
                        index,
                        field,
                        value,
                    });
                }
            }
            times.push(t);
            weights.push(w);
        }
        let exact = if S::EXACT {
            train
                .terms()
                .iter()
                .map(|t| Some((t.time.to_exact()?, t.weight.to_exact()?)))
                .collect()
        } else {
            None
        };
        Ok(Signal {
            kernel,
            times,
            weights,
            exact,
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
                        evaluations = u64::saturating_add(evaluations, n);
                        v
                    })
                    .collect();
                (values, evaluations)
            }
        };
        Expectation {
            values,
            exact: None,
            evaluations,
        }
    }

    fn windows_exact(&self, windows: &[Window]) -> Option<(Vec<Exact>, u64)> {
        let mut evaluations = 0;
        let mut out = Vec::with_capacity(windows.len());
        for w in windows {
            let (v, n) = self.window_exact(w.start(), w.end())?;
            evaluations = u64::saturating_add(evaluations, n);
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
            // In f64 first, clamped, then cast: no wrap for supports far wider than the bins.
            let bin = |x: f64, margin: f64| -> usize {
                let i = (x * inverse).floor() + margin;
                if i.is_nan() {
                    0
                } else {
                    i.clamp(0.0, last as f64) as usize
                }
            };
            let i0 = bin(t + lo - start, -1.0);
            let i1 = bin(t + hi - start, 1.0);
            if i1 < i0 {
                continue;
            }
            let mut previous = self.kernel.cdf(start + i0 as f64 * width - t);
            for (i, slot) in out.iter_mut().enumerate().take(i1 + 1).skip(i0) {
                let next = self.kernel.cdf(start + (i + 1) as f64 * width - t);
                *slot += w * (next - previous);
                previous = next;
            }
            evaluations = evaluations.saturating_add((i1 - i0 + 1) as u64);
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
            evaluations = evaluations.saturating_add(i1.saturating_sub(i0) as u64 + 1);
        }
        Some((out, evaluations))
    }
}
