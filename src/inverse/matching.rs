//! Candidate-world matching: the general maximum-likelihood engine (REFERENCE §7).
//!
//! A parametric family θ ↦ expected measurement μ(θ) ([`ForwardModel`]; for worlds,
//! [`WorldFamily`]: θ ↦ [`World`] ↦ [`render`] ↦ [`Sensor::expected`]) is scored against a
//! measurement y by the noise model's negative log-likelihood ([`Likelihood`]):
//!
//! - white Gaussian noise of standard deviation σ: NLL = Σ (yᵢ − μᵢ)²/(2σ²);
//! - Poisson counts: the deviance half Σ [μᵢ − yᵢ + yᵢ ln(yᵢ/μᵢ)] (the NLL up to a constant
//!   independent of θ, and 0 for a perfect fit).
//!
//! [`Matcher::solve`] searches a coarse grid over the [`ParameterRange`]s in parallel (rayon;
//! an indicatif progress bar when [`Matcher::progress`] is set), then refines the best grid
//! point by Nelder–Mead inside the box ([`crate::numerics::optimise::NelderMead`]), and reports ([`MatchReport`]) the estimate, the
//! Cramér–Rao standard deviations at the estimate (from [`crate::inverse::fisher`]), the
//! curvature standard deviations 1/√(∂²NLL/∂θᵢ²) (conditional on the other parameters), a
//! likelihood slice per parameter (the NLL along θᵢ through the estimate, the others held at
//! the estimate) and a stop reason ([`MatchStop`]).
//!
//! # Example
//! ```
//! use tprf::inverse::matching::{FnModel, Likelihood, Matcher, MatchStop, ParameterRange};
//! // A Gaussian bump of unknown centre on 100 samples.
//! let model = FnModel::new(vec!["centre"], 100, |th: &[f64]| {
//!     Ok((0..100).map(|i| (-(i as f64 - th[0]).powi(2) / 18.0).exp()).collect())
//! });
//! let truth = model.eval(&[41.3]).unwrap();
//! let m = Matcher::new(model, Likelihood::Gaussian { sigma: 0.01 },
//!                      vec![ParameterRange::new("centre", 0.0, 99.0, 34).unwrap()]).unwrap();
//! let report = m.solve(&truth).unwrap();
//! assert!((report.estimate[0] - 41.3).abs() < 1e-4);
//! assert_eq!(report.stop, MatchStop::Converged);
//! // The CRB of the centre (fisher.rs's hand derivation, pulse σ = 3, unit spacing):
//! // σ_n/√(√π/(2·3)) = 0.01/√0.29541 = 0.018399.
//! let crb = report.crb_std.unwrap()[0];
//! assert!((crb - 0.018399).abs() < 1e-5);
//! ```

use crate::inverse::fisher::{crb_std, fisher_gaussian, fisher_poisson};
use crate::inverse::{check_finite, check_positive, check_samples, InverseError};
use crate::line::world::World;
use crate::numerics::optimise::{NelderMead, SimplexStop};
use crate::sensor::Sensor;
use crate::transport::{Budget, Render, Renderer};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The largest number of grid points [`Matcher::solve`] accepts.
pub const MAX_GRID_POINTS: usize = 10_000_000;

/// A boxed world builder θ ↦ world, for [`WorldFamily`].
pub type WorldBuilder = Box<dyn Fn(&[f64]) -> Result<World, InverseError> + Send + Sync>;

/// A boxed expected measurement θ ↦ μ(θ), for [`FnModel`].
pub type ModelFn = Box<dyn Fn(&[f64]) -> Result<Vec<f64>, InverseError> + Send + Sync>;

/// A parametric expected measurement θ ↦ μ(θ).
pub trait ForwardModel: Sync {
    /// The parameter names, one per dimension.
    fn parameter_names(&self) -> Vec<&'static str>;
    /// The number of samples μ(θ) has.
    fn samples(&self) -> usize;
    /// The expected (noise-free) measurement at θ.
    fn expected(&self, theta: &[f64]) -> Result<Vec<f64>, InverseError>;
    /// The number of parameters.
    fn dimension(&self) -> usize {
        self.parameter_names().len()
    }
}

/// A [`ForwardModel`] from a closure.
pub struct FnModel<F> {
    names: Vec<&'static str>,
    samples: usize,
    f: F,
}

impl<F: Fn(&[f64]) -> Result<Vec<f64>, InverseError> + Sync> FnModel<F> {
    /// A model with these parameter names and sample count.
    pub fn new(names: Vec<&'static str>, samples: usize, f: F) -> Self {
        Self { names, samples, f }
    }

    /// Evaluates the closure.
    pub fn eval(&self, theta: &[f64]) -> Result<Vec<f64>, InverseError> {
        (self.f)(theta)
    }
}

impl<F: Fn(&[f64]) -> Result<Vec<f64>, InverseError> + Sync> ForwardModel for FnModel<F> {
    fn parameter_names(&self) -> Vec<&'static str> {
        self.names.clone()
    }
    fn samples(&self) -> usize {
        self.samples
    }
    fn expected(&self, theta: &[f64]) -> Result<Vec<f64>, InverseError> {
        (self.f)(theta)
    }
}

/// What a [`WorldFamily`] reads out of each candidate's render.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Readout {
    /// One histogram: the TPRF of the observer (or pixel) with this index.
    Observer(usize),
    /// An image: every TPRF of the render (every observer, or every pixel of a camera), each
    /// binned by the sensor, concatenated pixel-major (pixels × bins). The render must have
    /// exactly this many TPRFs.
    Image(usize),
}

/// A family of scenes θ ↦ scene (any [`Renderer`]: a 1D [`World`], a 2D scene), measured
/// through the real engine and a [`Sensor`]: μ(θ) = `sensor.expected(render_f64(scene(θ),
/// budget).tprfs[observer])`, Dirac and continuous terms alike; or, with
/// [`Readout::Image`], the histograms of every TPRF side by side.
pub struct WorldFamily<F, R = World> {
    names: Vec<&'static str>,
    build: F,
    /// The sensor that measures every candidate.
    pub sensor: Sensor,
    /// The transport budget of every candidate render.
    pub budget: Budget,
    /// What is read out: one observer's histogram (default: observer 0) or an image.
    pub readout: Readout,
    scene: std::marker::PhantomData<fn() -> R>,
}

impl<R: Renderer, F: Fn(&[f64]) -> Result<R, InverseError> + Sync> WorldFamily<F, R> {
    /// A family with these parameter names, built by `build`, measured by `sensor` at
    /// observer 0 under `budget`.
    pub fn new(names: Vec<&'static str>, build: F, sensor: Sensor, budget: Budget) -> Self {
        Self {
            names,
            build,
            sensor,
            budget,
            readout: Readout::Observer(0),
            scene: std::marker::PhantomData,
        }
    }

    /// Reads out `readout` instead of observer 0 (builder style).
    pub fn with_readout(mut self, readout: Readout) -> Self {
        self.readout = readout;
        self
    }

    /// The scene at θ.
    pub fn world(&self, theta: &[f64]) -> Result<R, InverseError> {
        (self.build)(theta)
    }

    /// The render (f64 weights) of the scene at θ.
    pub fn render(&self, theta: &[f64]) -> Result<Render<R::Time, f64>, InverseError> {
        let scene = self.world(theta)?;
        scene
            .render_f64(&self.budget)
            .map_err(|e| InverseError::Forward {
                what: "render",
                why: e.to_string(),
            })
    }

    /// The f64 impulse train the read-out observer sees in the scene at θ (the first pixel
    /// of an image).
    pub fn train(&self, theta: &[f64]) -> Result<crate::ImpulseTrain<f64>, InverseError> {
        let r = self.render(theta)?;
        let index = match self.readout {
            Readout::Observer(i) => i,
            Readout::Image(_) => 0,
        };
        Ok(observer(&r, index)?.terms.train().to_f64())
    }
}

fn observer<T: crate::time::Time>(
    r: &Render<T, f64>,
    index: usize,
) -> Result<&crate::Tprf<T, f64>, InverseError> {
    r.tprfs
        .get(index)
        .ok_or_else(|| InverseError::InvalidParameter {
            name: "observer",
            value: index.to_string(),
            why: "the scene has no observer with this index",
        })
}

impl<R: Renderer, F: Fn(&[f64]) -> Result<R, InverseError> + Sync> ForwardModel
    for WorldFamily<F, R>
{
    fn parameter_names(&self) -> Vec<&'static str> {
        self.names.clone()
    }
    fn samples(&self) -> usize {
        let bins = self.sensor.sampling().len();
        match self.readout {
            Readout::Observer(_) => bins,
            Readout::Image(pixels) => pixels * bins,
        }
    }
    fn expected(&self, theta: &[f64]) -> Result<Vec<f64>, InverseError> {
        let r = self.render(theta)?;
        let measure = |t: &crate::Tprf<R::Time, f64>| {
            self.sensor
                .expected(t)
                .map(|e| e.values)
                .map_err(|e| InverseError::Forward {
                    what: "sensor",
                    why: e.to_string(),
                })
        };
        match self.readout {
            Readout::Observer(i) => measure(observer(&r, i)?),
            Readout::Image(pixels) => {
                if r.tprfs.len() != pixels {
                    return Err(InverseError::InvalidParameter {
                        name: "readout",
                        value: format!("image of {pixels} pixels"),
                        why: "the render has a different number of TPRFs (observers or pixels)",
                    });
                }
                let mut out = Vec::with_capacity(self.samples());
                for t in &r.tprfs {
                    out.extend(measure(t)?);
                }
                Ok(out)
            }
        }
    }
}

/// The noise model of the measurement.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "lowercase")]
pub enum Likelihood {
    /// White Gaussian noise of standard deviation `sigma` (> 0).
    Gaussian {
        /// The noise standard deviation.
        sigma: f64,
    },
    /// Poisson counts: the measurement is a count with mean μᵢ.
    Poisson,
}

impl Likelihood {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), InverseError> {
        if let Likelihood::Gaussian { sigma } = self {
            check_positive("likelihood.sigma", *sigma)?;
        }
        Ok(())
    }

    /// The negative log-likelihood of `measured` given the mean `expected` (module docs);
    /// +∞ when a Poisson mean is ≤ 0 where a count is > 0, or when a mean is not finite.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::matching::Likelihood;
    /// // (1² + 2²)/(2·2²) = 5/8.
    /// assert_eq!(Likelihood::Gaussian { sigma: 2.0 }.nll(&[1.0, 2.0], &[0.0, 0.0]), 0.625);
    /// // A perfect Poisson fit has deviance 0; μ = 1 for y = 0 costs 1.
    /// assert_eq!(Likelihood::Poisson.nll(&[3.0, 0.0], &[3.0, 1.0]), 1.0);
    /// ```
    pub fn nll(&self, measured: &[f64], expected: &[f64]) -> f64 {
        let mut total = 0.0;
        match *self {
            Likelihood::Gaussian { sigma } => {
                let k = 0.5 / (sigma * sigma);
                for (y, m) in measured.iter().zip(expected) {
                    if !m.is_finite() {
                        return f64::INFINITY;
                    }
                    total += k * (y - m) * (y - m);
                }
            }
            Likelihood::Poisson => {
                for (&y, &m) in measured.iter().zip(expected) {
                    if !m.is_finite() || m < 0.0 {
                        return f64::INFINITY;
                    }
                    if y > 0.0 {
                        if m == 0.0 {
                            return f64::INFINITY;
                        }
                        total += m - y + y * (y / m).ln();
                    } else {
                        total += m;
                    }
                }
            }
        }
        total
    }
}

/// The search range of one parameter: `steps` grid points evenly over [lo, hi] (both ends
/// included; one step is the midpoint).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterRange {
    /// The parameter's name.
    pub name: &'static str,
    /// The lower bound.
    pub lo: f64,
    /// The upper bound (> lo).
    pub hi: f64,
    /// The number of coarse grid points (≥ 1).
    pub steps: usize,
}

impl ParameterRange {
    /// A validated range: lo and hi finite with lo < hi, steps ≥ 1.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{matching::ParameterRange, InverseError};
    /// assert!(matches!(ParameterRange::new("depth", 2.0, 1.0, 10),
    ///                  Err(InverseError::InvalidRange { name: "depth", .. })));
    /// ```
    pub fn new(name: &'static str, lo: f64, hi: f64, steps: usize) -> Result<Self, InverseError> {
        let r = Self {
            name,
            lo,
            hi,
            steps,
        };
        r.validate()?;
        Ok(r)
    }

    /// Checks the range (see [`ParameterRange::new`]).
    pub fn validate(&self) -> Result<(), InverseError> {
        if !(self.lo.is_finite() && self.hi.is_finite() && self.lo < self.hi) {
            return Err(InverseError::InvalidRange {
                name: self.name,
                start: self.lo.to_string(),
                end: self.hi.to_string(),
            });
        }
        if self.steps == 0 {
            return Err(InverseError::InvalidParameter {
                name: self.name,
                value: "steps = 0".into(),
                why: "a search range needs at least one grid point",
            });
        }
        Ok(())
    }

    /// Grid point k.
    pub fn point(&self, k: usize) -> f64 {
        if self.steps == 1 {
            0.5 * (self.lo + self.hi)
        } else {
            self.lo + (self.hi - self.lo) * k as f64 / (self.steps - 1) as f64
        }
    }

    /// The grid spacing (the whole width for one step).
    pub fn spacing(&self) -> f64 {
        if self.steps <= 1 {
            self.hi - self.lo
        } else {
            (self.hi - self.lo) / (self.steps - 1) as f64
        }
    }

    fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.lo, self.hi)
    }
}

/// Why the search stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchStop {
    /// The simplex shrank below the tolerance: a local minimum inside the range.
    Converged,
    /// The refinement hit its iteration limit before converging.
    MaxIterations,
    /// Converged, but on the edge of the search range: the truth may lie outside it.
    AtBoundary,
    /// Only the grid was searched (no refinement asked for).
    GridOnly,
}

/// A likelihood slice: the NLL along one parameter through the estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Profile {
    /// The parameter.
    pub parameter: &'static str,
    /// (θᵢ, NLL) pairs, increasing θᵢ.
    pub points: Vec<(f64, f64)>,
}

/// The result of [`Matcher::solve`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MatchReport {
    /// The parameter names.
    pub parameters: Vec<&'static str>,
    /// The maximum-likelihood estimate.
    pub estimate: Vec<f64>,
    /// The NLL at the estimate.
    pub nll: f64,
    /// The Cramér–Rao standard deviations at the estimate (None when the Fisher information
    /// is singular or cannot be computed).
    pub crb_std: Option<Vec<f64>>,
    /// 1/√(∂²NLL/∂θᵢ²) at the estimate, by central second differences (the conditional
    /// standard deviation of θᵢ with the others fixed; None when the curvature is ≤ 0).
    pub curvature_std: Option<Vec<f64>>,
    /// A likelihood slice per parameter.
    pub profiles: Vec<Profile>,
    /// The best grid point before refinement.
    pub grid_best: Vec<f64>,
    /// Forward-model evaluations on the grid.
    pub grid_evaluations: usize,
    /// Forward-model evaluations in all (grid, refinement, uncertainty, slices).
    pub evaluations: usize,
    /// Why the search stopped.
    pub stop: MatchStop,
    /// The expected measurement at the estimate.
    #[serde(skip)]
    pub fitted: Vec<f64>,
}

/// The candidate-matching engine (module docs).
pub struct Matcher<M> {
    /// The forward model.
    pub model: M,
    /// The noise model.
    pub likelihood: Likelihood,
    /// The search ranges, one per parameter, in the model's order.
    pub ranges: Vec<ParameterRange>,
    /// Show an indicatif progress bar on standard error during the grid sweep.
    pub progress: bool,
    /// Nelder–Mead iteration limit (0: grid only).
    pub max_iterations: usize,
    /// Convergence tolerance on the simplex size, relative to the grid spacing.
    pub x_tolerance: f64,
    /// Points per likelihood slice (0: none).
    pub profile_points: usize,
}

impl<M: ForwardModel> Matcher<M> {
    /// A matcher with 400 refinement iterations, x tolerance 1e−6 of the grid spacing and
    /// 41-point slices. Errors: a range count that differs from the model's dimension, a
    /// range whose name differs from the model's, an invalid range or likelihood.
    pub fn new(
        model: M,
        likelihood: Likelihood,
        ranges: Vec<ParameterRange>,
    ) -> Result<Self, InverseError> {
        likelihood.validate()?;
        let names = model.parameter_names();
        if ranges.len() != names.len() {
            return Err(InverseError::LengthMismatch {
                what: "parameter ranges",
                got: ranges.len(),
                expected: names.len(),
            });
        }
        for (r, n) in ranges.iter().zip(&names) {
            r.validate()?;
            if r.name != *n {
                return Err(InverseError::InvalidParameter {
                    name: r.name,
                    value: format!("range named {:?}", r.name),
                    why: "ranges must follow the model's parameter order and names",
                });
            }
        }
        Ok(Self {
            model,
            likelihood,
            ranges,
            progress: false,
            max_iterations: 400,
            x_tolerance: 1e-6,
            profile_points: 41,
        })
    }

    /// Checks a measurement against the model: non-empty, finite, the model's length.
    pub fn check_measurement(&self, measured: &[f64]) -> Result<(), InverseError> {
        check_samples(
            measured,
            self.model.samples(),
            "measurement",
            "measurement bins",
        )
    }

    /// The NLL at θ (+∞ where the model fails or returns the wrong length).
    pub fn nll(&self, measured: &[f64], theta: &[f64]) -> f64 {
        match self.model.expected(theta) {
            Ok(mu) if mu.len() == measured.len() => self.likelihood.nll(measured, &mu),
            _ => f64::INFINITY,
        }
    }

    /// The NLL of every candidate θ in `candidates`, in parallel (rayon), with a progress bar
    /// when [`Matcher::progress`] is set.
    pub fn sweep(
        &self,
        measured: &[f64],
        candidates: &[Vec<f64>],
    ) -> Result<Vec<f64>, InverseError> {
        self.check_measurement(measured)?;
        let bar = self.bar(candidates.len() as u64);
        let out = candidates
            .par_iter()
            .map(|th| {
                let v = self.nll(measured, th);
                bar.inc(1);
                v
            })
            .collect();
        bar.finish_and_clear();
        Ok(out)
    }

    fn bar(&self, n: u64) -> indicatif::ProgressBar {
        if !self.progress {
            return indicatif::ProgressBar::hidden();
        }
        let bar = indicatif::ProgressBar::new(n);
        if let Ok(style) = indicatif::ProgressStyle::with_template(
            "matching {bar:40} {pos}/{len} candidates ({per_sec}, eta {eta})",
        ) {
            bar.set_style(style);
        }
        bar
    }

    /// The coarse grid's points, in row-major order (the last parameter fastest).
    pub fn grid(&self) -> Result<Vec<Vec<f64>>, InverseError> {
        let total = self
            .ranges
            .iter()
            .try_fold(1usize, |acc, r| acc.checked_mul(r.steps))
            .filter(|&t| t <= MAX_GRID_POINTS)
            .ok_or_else(|| InverseError::TooLarge {
                what: "the candidate grid",
                needed: self
                    .ranges
                    .iter()
                    .map(|r| r.steps.to_string())
                    .collect::<Vec<_>>()
                    .join("×"),
                limit: MAX_GRID_POINTS,
            })?;
        Ok((0..total)
            .map(|mut k| {
                let mut th = vec![0.0; self.ranges.len()];
                for (j, r) in self.ranges.iter().enumerate().rev() {
                    th[j] = r.point(k % r.steps);
                    k /= r.steps;
                }
                th
            })
            .collect())
    }

    /// Grid search, then Nelder–Mead refinement, then the uncertainty (module docs).
    ///
    /// Errors: an empty measurement, a measurement whose length differs from the model's
    /// bins, a non-finite sample, a grid too large, or no grid point with a finite NLL.
    pub fn solve(&self, measured: &[f64]) -> Result<MatchReport, InverseError> {
        self.check_measurement(measured)?;
        let grid = self.grid()?;
        let values = self.sweep(measured, &grid)?;
        let (best, best_nll) = values
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, v)| (i, *v))
            .ok_or_else(|| InverseError::Inconsistent {
                index: 0,
                why: "no candidate on the grid has a finite likelihood".into(),
            })?;
        let start = grid[best].clone();
        let mut report = self.refine_from(measured, &start, best_nll)?;
        report.grid_evaluations = grid.len();
        report.evaluations += grid.len();
        Ok(report)
    }

    /// Refinement (Nelder–Mead inside the ranges) and uncertainty from a given start, without
    /// the grid. The initial simplex steps are the grid spacings.
    pub fn refine(&self, measured: &[f64], start: &[f64]) -> Result<MatchReport, InverseError> {
        self.check_measurement(measured)?;
        if start.len() != self.ranges.len() {
            return Err(InverseError::LengthMismatch {
                what: "start",
                got: start.len(),
                expected: self.ranges.len(),
            });
        }
        for &s in start {
            check_finite("start", s)?;
        }
        let start: Vec<f64> = start
            .iter()
            .zip(&self.ranges)
            .map(|(x, r)| r.clamp(*x))
            .collect();
        let nll = self.nll(measured, &start);
        self.refine_from(measured, &start, nll)
    }

    fn refine_from(
        &self,
        measured: &[f64],
        start: &[f64],
        start_nll: f64,
    ) -> Result<MatchReport, InverseError> {
        let mut evaluations = 0usize;
        let (estimate, nll, stop) = if self.max_iterations == 0 {
            (start.to_vec(), start_nll, MatchStop::GridOnly)
        } else {
            // Nelder–Mead can stall on a non-stationary point in several dimensions; restart
            // from the result (fresh simplex) until a restart no longer improves the NLL.
            let mut best = self.nelder_mead(measured, start, start_nll, &mut evaluations)?;
            for _ in 0..4 {
                if best.2 != MatchStop::Converged {
                    break;
                }
                let again = self.nelder_mead(measured, &best.0, best.1, &mut evaluations)?;
                let improved = again.1 < best.1 - 1e-9 * best.1.abs().max(1.0);
                best = if again.1 <= best.1 { again } else { best };
                if !improved {
                    break;
                }
            }
            best
        };
        let stop = if stop == MatchStop::Converged
            && estimate.iter().zip(&self.ranges).any(|(x, r)| {
                let tol = 1e-3 * r.spacing();
                *x <= r.lo + tol || *x >= r.hi - tol
            }) {
            MatchStop::AtBoundary
        } else {
            stop
        };
        // Uncertainty: Fisher information with steps of 1e−3 grid spacings (clamped inside).
        let steps: Vec<f64> = self
            .ranges
            .iter()
            .map(|r| 1e-3 * r.spacing().min(r.hi - r.lo))
            .collect();
        let model = |th: &[f64]| -> Vec<f64> {
            self.model
                .expected(th)
                .unwrap_or_else(|_| vec![f64::NAN; measured.len()])
        };
        let fisher = match self.likelihood {
            Likelihood::Gaussian { sigma } => {
                fisher_gaussian(&model, &estimate, sigma, Some(&steps))
            }
            Likelihood::Poisson => fisher_poisson(&model, &estimate, Some(&steps)),
        };
        evaluations += 2 * estimate.len() + 1;
        let crb = fisher.and_then(|f| crb_std(&f)).ok();
        let mut curv = Vec::with_capacity(estimate.len());
        for (i, h) in steps.iter().enumerate() {
            let mut a = estimate.clone();
            let mut b = estimate.clone();
            a[i] -= h;
            b[i] += h;
            let d2 = (self.nll(measured, &a) - 2.0 * nll + self.nll(measured, &b)) / (h * h);
            evaluations += 2;
            curv.push(if d2 > 0.0 && d2.is_finite() {
                1.0 / d2.sqrt()
            } else {
                f64::NAN
            });
        }
        let curvature_std = if curv.iter().all(|c| c.is_finite()) {
            Some(curv)
        } else {
            None
        };
        let mut profiles = Vec::new();
        if self.profile_points > 1 {
            for (i, r) in self.ranges.iter().enumerate() {
                // ±5 standard deviations (CRB, else curvature, else two grid spacings).
                let s = crb
                    .as_ref()
                    .map(|c| c[i])
                    .or(curvature_std.as_ref().map(|c| c[i]))
                    .filter(|s| s.is_finite() && *s > 0.0)
                    .unwrap_or(0.4 * r.spacing());
                let (lo, hi) = (
                    r.clamp(estimate[i] - 5.0 * s),
                    r.clamp(estimate[i] + 5.0 * s),
                );
                let pts: Vec<Vec<f64>> = (0..self.profile_points)
                    .map(|k| {
                        let mut th = estimate.clone();
                        th[i] = lo + (hi - lo) * k as f64 / (self.profile_points - 1) as f64;
                        th
                    })
                    .collect();
                let v: Vec<f64> = pts.par_iter().map(|th| self.nll(measured, th)).collect();
                evaluations += pts.len();
                profiles.push(Profile {
                    parameter: r.name,
                    points: pts.iter().map(|th| th[i]).zip(v).collect(),
                });
            }
        }
        let fitted = self.model.expected(&estimate).unwrap_or_default();
        evaluations += 1;
        Ok(MatchReport {
            parameters: self.ranges.iter().map(|r| r.name).collect(),
            estimate,
            nll,
            crb_std: crb,
            curvature_std,
            profiles,
            grid_best: start.to_vec(),
            grid_evaluations: 0,
            evaluations,
            stop,
            fitted,
        })
    }

    /// Nelder–Mead ([`crate::numerics::optimise::NelderMead`]) on the NLL inside the ranges:
    /// initial steps of half a grid spacing, converged when every vertex is within
    /// `x_tolerance` × spacing of the best one in every coordinate.
    fn nelder_mead(
        &self,
        measured: &[f64],
        start: &[f64],
        start_nll: f64,
        evaluations: &mut usize,
    ) -> Result<(Vec<f64>, f64, MatchStop), InverseError> {
        let nm = NelderMead::new(
            self.ranges.iter().map(|r| (r.lo, r.hi)).collect(),
            self.ranges.iter().map(|r| 0.5 * r.spacing()).collect(),
            self.ranges
                .iter()
                .map(|r| self.x_tolerance * r.spacing())
                .collect(),
        )?
        .with_max_iterations(self.max_iterations);
        let m = nm.minimize(|x| self.nll(measured, x), start, Some(start_nll))?;
        *evaluations += m.evaluations;
        let stop = match m.stop {
            SimplexStop::Converged => MatchStop::Converged,
            SimplexStop::MaxIterations => MatchStop::MaxIterations,
        };
        Ok((m.x, m.value, stop))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn line() -> FnModel<impl Fn(&[f64]) -> Result<Vec<f64>, InverseError> + Sync> {
        // μᵢ = a + b·i on 20 samples.
        FnModel::new(vec!["a", "b"], 20, |th: &[f64]| {
            Ok((0..20).map(|i| th[0] + th[1] * i as f64).collect())
        })
    }

    #[test]
    fn linear_model_crb_matches_least_squares_covariance() {
        // For a linear model the CRB is σ²(XᵀX)⁻¹ exactly. X = [1, i], i = 0..19:
        // XᵀX = [[20, 190], [190, 2470]], det = 49400 − 36100 = 13300,
        // var(a) = σ²·2470/13300, var(b) = σ²·20/13300.
        let sigma = 0.1;
        let m = Matcher::new(
            line(),
            Likelihood::Gaussian { sigma },
            vec![
                ParameterRange::new("a", -1.0, 1.0, 11).unwrap(),
                ParameterRange::new("b", -1.0, 1.0, 11).unwrap(),
            ],
        )
        .unwrap();
        let y: Vec<f64> = (0..20).map(|i| 0.3 - 0.05 * i as f64).collect();
        let r = m.solve(&y).unwrap();
        assert!((r.estimate[0] - 0.3).abs() < 1e-5, "{:?}", r.estimate);
        assert!((r.estimate[1] + 0.05).abs() < 1e-6);
        assert_eq!(r.stop, MatchStop::Converged);
        let crb = r.crb_std.unwrap();
        assert!((crb[0] - sigma * (2470.0f64 / 13300.0).sqrt()).abs() < 1e-6);
        assert!((crb[1] - sigma * (20.0f64 / 13300.0).sqrt()).abs() < 1e-8);
        // Conditional (curvature) std of a: σ/√20.
        let c = r.curvature_std.unwrap();
        assert!((c[0] - sigma / 20f64.sqrt()).abs() < 1e-4);
        // The slice is a parabola with its minimum at the estimate.
        let p = &r.profiles[0].points;
        let min = p.iter().min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
        assert!((min.0 - r.estimate[0]).abs() <= (p[1].0 - p[0].0));
    }

    #[test]
    fn bad_inputs_are_clear_errors() {
        let ranges = || {
            vec![
                ParameterRange::new("a", -1.0, 1.0, 3).unwrap(),
                ParameterRange::new("b", -1.0, 1.0, 3).unwrap(),
            ]
        };
        let m = Matcher::new(line(), Likelihood::Gaussian { sigma: 1.0 }, ranges()).unwrap();
        assert_eq!(
            m.solve(&[]),
            Err(InverseError::EmptyMeasurement {
                what: "measurement"
            })
        );
        assert_eq!(
            m.solve(&[0.0; 7]),
            Err(InverseError::LengthMismatch {
                what: "measurement bins",
                got: 7,
                expected: 20
            })
        );
        let e = ParameterRange::new("a", 1.0, 1.0, 3).unwrap_err();
        assert!(e.to_string().contains("`a` = [1, 1)"), "{e}");
        assert!(ParameterRange::new("a", 0.0, f64::NAN, 3).is_err());
        assert!(ParameterRange::new("a", 0.0, 1.0, 0).is_err());
        let inverted = ParameterRange {
            name: "b",
            lo: 1.0,
            hi: -1.0,
            steps: 3,
        };
        let mut r = ranges();
        r[1] = inverted;
        assert!(matches!(
            Matcher::new(line(), Likelihood::Gaussian { sigma: 1.0 }, r),
            Err(InverseError::InvalidRange { name: "b", .. })
        ));
        assert!(Matcher::new(line(), Likelihood::Gaussian { sigma: 0.0 }, ranges()).is_err());
        assert!(Matcher::new(line(), Likelihood::Poisson, ranges()[..1].to_vec()).is_err());
    }

    #[test]
    fn boundary_estimates_are_flagged() {
        // The truth a = 2 lies outside [−1, 1]: the estimate sticks to the edge.
        let m = Matcher::new(
            line(),
            Likelihood::Gaussian { sigma: 1.0 },
            vec![
                ParameterRange::new("a", -1.0, 1.0, 5).unwrap(),
                ParameterRange::new("b", -1.0, 1.0, 5).unwrap(),
            ],
        )
        .unwrap();
        let y: Vec<f64> = (0..20).map(|_| 2.0).collect();
        let r = m.solve(&y).unwrap();
        assert_eq!(r.stop, MatchStop::AtBoundary);
        assert!((r.estimate[0] - 1.0).abs() < 1e-9);
    }

    #[test]
    fn poisson_deviance_minimum_is_the_mean() {
        // Counts y with a constant-mean model: the Poisson MLE is the sample mean (here 4).
        let model = FnModel::new(vec!["lambda"], 5, |th: &[f64]| Ok(vec![th[0]; 5]));
        let m = Matcher::new(
            model,
            Likelihood::Poisson,
            vec![ParameterRange::new("lambda", 0.5, 10.0, 20).unwrap()],
        )
        .unwrap();
        let r = m.solve(&[3.0, 5.0, 4.0, 6.0, 2.0]).unwrap();
        assert!((r.estimate[0] - 4.0).abs() < 1e-5);
        // CRB λ/n = 4/5.
        assert!((r.crb_std.unwrap()[0] - 0.8f64.sqrt()).abs() < 1e-4);
    }
}
