//! One multi-bounce diffuse layer at one observer channel, as a continuous term: a density
//! that is constant on each step of a fine time grid, with an error estimate per step
//! (the docs of [`super::diffuse_layers`]).

use crate::numerics::quadrature::Quadrature;
use crate::response::{Breakpoint, BreakpointKind, ContinuousError, ContinuousTerm, Estimate};
use crate::scalar::exact_to_f64;
use crate::sensor::Kernel;

/// The k-bounce diffuse layer (k ≥ 2) of one channel: the mass `masses[m]` arrives in the
/// step [start + m·step, start + (m + 1)·step) of optical path length, spread evenly over
/// it, with the estimated error `errors[m]` of that mass (the difference between the two
/// finest refinement levels, spread evenly over the steps of each resolution bin).
///
/// # Example
/// ```
/// use tprf::plane::diffuse::LayerTerm;
/// use tprf::response::ContinuousTerm;
/// use tprf::sensor::{Envelope, Kernel};
/// let t = LayerTerm::new(2, 0.0, 0.5, vec![0.0, 1.0, 2.0], vec![0.0, 0.1, 0.1]);
/// assert_eq!(t.support(), (0.5, 1.5));
/// // The window [0.75, 1.25) holds half of each of the last two steps.
/// let m = t.mass_in(&Kernel::from_envelope(&Envelope::Dirac).unwrap(), (0.75, 1.25)).unwrap();
/// assert!((m.value - 1.5).abs() < 1e-15 && (m.error - 0.1).abs() < 1e-15);
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct LayerTerm {
    /// The bounce count k.
    pub bounces: u32,
    /// The grid's start (optical path length).
    pub start: f64,
    /// The grid's step.
    pub step: f64,
    /// The mass in each step.
    pub masses: Vec<f64>,
    /// The estimated error of each step's mass.
    pub errors: Vec<f64>,
}

impl LayerTerm {
    /// A layer of bounce count `bounces` on the grid `start + m·step` with the masses and
    /// errors per step (`errors` is padded with zeros or cut to the length of `masses`).
    pub fn new(
        bounces: u32,
        start: f64,
        step: f64,
        masses: Vec<f64>,
        mut errors: Vec<f64>,
    ) -> Self {
        errors.resize(masses.len(), 0.0);
        LayerTerm {
            bounces,
            start,
            step,
            masses,
            errors,
        }
    }

    /// The total mass and the sum of the steps' errors.
    pub fn total(&self) -> Estimate {
        Estimate {
            value: self.masses.iter().sum(),
            error: self.errors.iter().sum(),
        }
    }

    fn first_last(&self) -> Option<(usize, usize)> {
        let first = self.masses.iter().position(|&m| m != 0.0)?;
        let last = self.masses.iter().rposition(|&m| m != 0.0)?;
        Some((first, last))
    }

    fn edge(&self, m: usize) -> f64 {
        self.start + m as f64 * self.step
    }

    /// The steps that overlap (lo, hi), as an index range.
    fn range(&self, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let n = self.masses.len();
        let i0 = ((lo - self.start) / self.step).floor().max(0.0);
        let i1 = ((hi - self.start) / self.step).ceil().max(0.0);
        let (i0, i1) = (i0.min(n as f64) as usize, i1.min(n as f64) as usize);
        i0..i1
    }
}

fn err(e: impl std::fmt::Display) -> ContinuousError {
    ContinuousError {
        kind: "diffuse_layer",
        message: e.to_string(),
    }
}

impl ContinuousTerm for LayerTerm {
    fn kind(&self) -> &'static str {
        "diffuse_layer"
    }

    fn mass(&self) -> Result<Estimate, ContinuousError> {
        Ok(self.total())
    }

    fn support(&self) -> (f64, f64) {
        match self.first_last() {
            Some((a, b)) => (self.edge(a), self.edge(b + 1)),
            None => (self.start, self.start),
        }
    }

    /// The onset and the end of the nonzero steps (the density is a step function; its
    /// inner steps are not listed).
    fn breakpoints(&self) -> Vec<Breakpoint> {
        let Some((a, b)) = self.first_last() else {
            return Vec::new();
        };
        vec![
            Breakpoint {
                time: self.edge(a),
                kind: BreakpointKind::Onset,
            },
            Breakpoint {
                time: self.edge(b + 1),
                kind: BreakpointKind::End,
            },
        ]
    }

    fn density(&self, t: f64) -> f64 {
        let i = ((t - self.start) / self.step).floor();
        if i < 0.0 || i >= self.masses.len() as f64 {
            return 0.0;
        }
        self.masses[i as usize] / self.step
    }

    /// The step density integrated exactly against the window (Dirac kernel: the overlap of
    /// each step with [a, b)), or by adaptive Gauss–Kronrod over each step for other kernels;
    /// the error adds the steps' errors in the same proportions and the quadrature estimates.
    fn mass_in(&self, kernel: &Kernel, window: (f64, f64)) -> Result<Estimate, ContinuousError> {
        let (a, b) = window;
        if b.partial_cmp(&a) != Some(std::cmp::Ordering::Greater) {
            return Ok(Estimate::exact(0.0));
        }
        let (mut v, mut e) = (0.0, 0.0);
        if kernel.is_dirac() {
            let area = exact_to_f64(kernel.area());
            for m in self.range(a, b) {
                let (lo, hi) = (self.edge(m), self.edge(m + 1));
                let f = ((hi.min(b) - lo.max(a)) / self.step).clamp(0.0, 1.0);
                v += area * f * self.masses[m];
                e += area.abs() * f * self.errors[m];
            }
            return Ok(Estimate { value: v, error: e });
        }
        let (klo, khi) = kernel.support();
        // F(b − s) − F(a − s) vanishes unless a − khi < s < b − klo.
        for m in self.range(a - khi, b - klo) {
            if self.masses[m] == 0.0 && self.errors[m] == 0.0 {
                continue;
            }
            let (lo, hi) = (self.edge(m), self.edge(m + 1));
            let (lo, hi) = (lo.max(a - khi), hi.min(b - klo));
            if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
                continue;
            }
            let mut bps = Vec::new();
            for t in [a - klo, b - khi] {
                if t > lo && t < hi {
                    bps.push(t);
                }
            }
            let i = Quadrature::new(1e-16, 1e-12)
                .map_err(err)?
                .with_breakpoints(bps)
                .integrate(|s| kernel.cdf(b - s) - kernel.cdf(a - s), lo, hi)
                .map_err(err)?;
            let f = i.value / self.step;
            v += f * self.masses[m];
            e += f.abs() * self.errors[m] + i.abs_error / self.step * self.masses[m].abs();
        }
        Ok(Estimate { value: v, error: e })
    }

    fn parameters(&self) -> serde_json::Value {
        let t = self.total();
        serde_json::json!({
            "bounces": self.bounces,
            "start_opl": self.start,
            "step_opl": self.step,
            "steps": self.masses.len(),
            "total": t.value,
            "error": t.error,
        })
    }
}
