//! Optimisation: Levenberg–Marquardt least squares, the bounded Nelder–Mead simplex, and the
//! central-difference Jacobian they and the Fisher information share.
//!
//! # Levenberg–Marquardt
//!
//! [`LevenbergMarquardt::fit`] minimises the cost ‖y − m(p)‖² of a model m against data y.
//! Each iteration takes the Jacobian J of m at p (analytic, or by [`central_jacobian`]) and
//! tries damped Gauss–Newton steps δ = (JᵀJ + λ·diag(JᵀJ))⁻¹ Jᵀ(y − m(p)), starting from the
//! last accepted damping: a step whose cost is finite and not larger is accepted and λ
//! shrinks ×10 (to ≥ 10⁻¹²); otherwise λ grows ×10, up to 30 times per iteration. A model
//! that returns non-finite values at p (outside its domain) simply has its step rejected.
//! It stops ([`LmStop`]) when an accepted step lowers the cost by less than `tolerance`
//! relative ([`LmStop::Converged`]), when no damped step lowers it ([`LmStop::Stalled`]: a
//! minimum to rounding), or at the iteration limit.
//!
//! **Bounds** ([`LevenbergMarquardt::with_bounds`]): a closed box lo ≤ p ≤ hi (either side
//! may be infinite). A parameter on a bound whose gradient pushes outwards is held there
//! (removed from that iteration's system, the active set); the other parameters take the
//! step, and the trial point is projected into the box. Projection alone would stall on the
//! boundary short of the constrained minimum when parameters are correlated.
//!
//! # Nelder–Mead
//!
//! [`NelderMead::minimize`]: reflection 1, expansion 2, contraction ½, shrink ½, with every
//! vertex clamped into a box; the initial simplex steps each coordinate by its own step (up,
//! or down when up would leave the box); it has converged when every vertex is within its
//! coordinate's tolerance of the best one in every coordinate.
//!
//! # Example
//! ```
//! use tprf::numerics::optimise::{Jacobian, LevenbergMarquardt, LmStop, NelderMead};
//! // Least squares: the line a + b·x through (0, 1), (1, 3), (2, 4), (3, 8) is 0.7 + 2.2x.
//! let (xs, y) = ([0.0, 1.0, 2.0, 3.0], [1.0, 3.0, 4.0, 8.0]);
//! let model = |p: &[f64]| xs.iter().map(|x| p[0] + p[1] * x).collect::<Vec<f64>>();
//! let fit = LevenbergMarquardt::new().fit(&y, &model, Jacobian::CentralDifferences(None), &[0.0, 0.0])?;
//! assert!((fit.parameters[0] - 0.7).abs() < 1e-9 && (fit.parameters[1] - 2.2).abs() < 1e-9);
//! assert_ne!(fit.stop, LmStop::MaxIterations);
//! // The same cost by Nelder–Mead inside a box.
//! let cost = |p: &[f64]| y.iter().zip(model(p)).map(|(a, b)| (a - b) * (a - b)).sum::<f64>();
//! let nm = NelderMead::new(vec![(-10.0, 10.0); 2], vec![1.0; 2], vec![1e-9; 2])?;
//! let m = nm.minimize(cost, &[0.0, 0.0], None)?;
//! assert!((m.x[0] - 0.7).abs() < 1e-7 && (m.x[1] - 2.2).abs() < 1e-7);
//! # Ok::<(), tprf::numerics::NumericsError>(())
//! ```

use super::{check_finite, check_nonnegative, check_positive, NumericsError};
use nalgebra::{DMatrix, DVector};

/// The Jacobian ∂mᵢ/∂pⱼ (n × p) of `model` at `theta` by central differences, with step
/// hⱼ = `steps[j]` or ε^{1/3}·max(|θⱼ|, 1) (truncation error O(h²), rounding O(ε/h)). The
/// divisor is the step actually taken ((θ + h) − (θ − h) in `f64`).
///
/// Errors: empty θ or model output, non-finite θ or step, a non-positive step, a model
/// whose output length changes, or a derivative that is not finite (all naming the field).
///
/// # Example
/// ```
/// use tprf::numerics::optimise::central_jacobian;
/// let j = central_jacobian(&|p: &[f64]| vec![p[0] * p[0], 3.0 * p[1]], &[2.0, 5.0], None)?;
/// assert!((j[(0, 0)] - 4.0).abs() < 1e-9 && j[(0, 1)] == 0.0 && (j[(1, 1)] - 3.0).abs() < 1e-9);
/// # Ok::<(), tprf::numerics::NumericsError>(())
/// ```
pub fn central_jacobian(
    model: &dyn Fn(&[f64]) -> Vec<f64>,
    theta: &[f64],
    steps: Option<&[f64]>,
) -> Result<DMatrix<f64>, NumericsError> {
    if theta.is_empty() {
        return Err(NumericsError::Empty { what: "theta" });
    }
    for &t in theta {
        check_finite("theta", t)?;
    }
    if let Some(s) = steps {
        if s.len() != theta.len() {
            return Err(NumericsError::InvalidParameter {
                name: "steps",
                value: format!("{} steps", s.len()),
                why: "give one step per parameter",
            });
        }
        for &h in s {
            check_positive("steps", h)?;
        }
    }
    let base = model(theta);
    if base.is_empty() {
        return Err(NumericsError::Empty {
            what: "model output",
        });
    }
    let n = base.len();
    let mut j = DMatrix::zeros(n, theta.len());
    let mut th = theta.to_vec();
    for k in 0..theta.len() {
        let h = match steps {
            Some(s) => s[k],
            None => f64::EPSILON.cbrt() * theta[k].abs().max(1.0),
        };
        th[k] = theta[k] + h;
        let up = model(&th);
        th[k] = theta[k] - h;
        let down = model(&th);
        th[k] = theta[k];
        if up.len() != n || down.len() != n {
            return Err(NumericsError::InvalidParameter {
                name: "model output",
                value: format!("{} / {} / {} samples", n, up.len(), down.len()),
                why: "the model must return the same number of samples for every θ",
            });
        }
        // The actual step taken (θ ± h rounds).
        let span = (theta[k] + h) - (theta[k] - h);
        for i in 0..n {
            let d = (up[i] - down[i]) / span;
            check_finite("model output", d)?;
            j[(i, k)] = d;
        }
    }
    Ok(j)
}

/// Checks a box: one (lo, hi) per parameter, lo ≤ hi, neither NaN.
fn check_bounds(bounds: &[(f64, f64)], dimension: usize) -> Result<(), NumericsError> {
    if bounds.len() != dimension {
        return Err(NumericsError::LengthMismatch {
            what: "bounds",
            got: bounds.len(),
            expected: dimension,
        });
    }
    for &(lo, hi) in bounds {
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return Err(NumericsError::InvalidParameter {
                name: "bounds",
                value: format!("[{lo}, {hi}]"),
                why: "each bound must be an interval lo ≤ hi (infinite ends allowed)",
            });
        }
    }
    Ok(())
}

/// How [`LevenbergMarquardt::fit`] gets the Jacobian of the model.
pub enum Jacobian<'a> {
    /// A function returning ∂mᵢ/∂pⱼ (n × p).
    Analytic(&'a dyn Fn(&[f64]) -> DMatrix<f64>),
    /// [`central_jacobian`] with these steps (None: its default steps). With bounds, the
    /// point is moved inwards by the step where it lies closer than that to a bound, so the
    /// model is evaluated only inside the box.
    CentralDifferences(Option<&'a [f64]>),
}

/// Why [`LevenbergMarquardt::fit`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LmStop {
    /// An accepted step lowered the cost by less than the relative tolerance.
    Converged,
    /// No damped step lowered the cost: a minimum to rounding.
    Stalled,
    /// The iteration limit came first.
    MaxIterations,
}

/// The result of [`LevenbergMarquardt::fit`].
#[derive(Debug, Clone, PartialEq)]
pub struct LeastSquaresFit {
    /// The fitted parameters.
    pub parameters: Vec<f64>,
    /// The cost ‖y − m(p)‖² there.
    pub cost: f64,
    /// The model m(p) there.
    pub fitted: Vec<f64>,
    /// Iterations taken (each one Jacobian).
    pub iterations: usize,
    /// Why it stopped.
    pub stop: LmStop,
}

impl LeastSquaresFit {
    /// √(cost / n), the root-mean-square residual.
    pub fn residual_rms(&self) -> f64 {
        (self.cost / self.fitted.len().max(1) as f64).sqrt()
    }
}

/// Levenberg–Marquardt least squares (module docs), configured builder-style.
#[derive(Debug, Clone, PartialEq)]
pub struct LevenbergMarquardt {
    max_iterations: usize,
    tolerance: f64,
    bounds: Option<Vec<(f64, f64)>>,
}

impl Default for LevenbergMarquardt {
    fn default() -> Self {
        Self::new()
    }
}

impl LevenbergMarquardt {
    /// 200 iterations, relative cost tolerance 10⁻¹⁴, no bounds.
    pub fn new() -> Self {
        Self {
            max_iterations: 200,
            tolerance: 1e-14,
            bounds: None,
        }
    }

    /// The iteration limit.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }

    /// The relative cost decrease below which an accepted step ends the fit (≥ 0; checked by
    /// [`LevenbergMarquardt::fit`]).
    pub fn with_tolerance(mut self, tolerance: f64) -> Self {
        self.tolerance = tolerance;
        self
    }

    /// A closed box, one (lo, hi) per parameter (module docs; checked by
    /// [`LevenbergMarquardt::fit`]).
    pub fn with_bounds(mut self, bounds: Vec<(f64, f64)>) -> Self {
        self.bounds = Some(bounds);
        self
    }

    /// Fits `model` to `data` from `start` (module docs).
    ///
    /// Errors: empty data or start, non-finite data or start, a start outside the bounds, bad
    /// bounds or tolerance, a model whose length differs from the data or that is not
    /// finite at the start, and the errors of [`central_jacobian`].
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::optimise::{Jacobian, LevenbergMarquardt};
    /// // Rosenbrock as least squares: residuals 10(p1 − p0²), 1 − p0; minimum at (1, 1).
    /// let model = |p: &[f64]| vec![10.0 * (p[1] - p[0] * p[0]), -p[0]];
    /// let fit = LevenbergMarquardt::new().fit(&[0.0, -1.0], &model, Jacobian::CentralDifferences(None), &[-1.2, 1.0])?;
    /// assert!((fit.parameters[0] - 1.0).abs() < 1e-6 && (fit.parameters[1] - 1.0).abs() < 1e-6);
    /// # Ok::<(), tprf::numerics::NumericsError>(())
    /// ```
    pub fn fit(
        &self,
        data: &[f64],
        model: &dyn Fn(&[f64]) -> Vec<f64>,
        jacobian: Jacobian<'_>,
        start: &[f64],
    ) -> Result<LeastSquaresFit, NumericsError> {
        if data.is_empty() {
            return Err(NumericsError::Empty { what: "data" });
        }
        if start.is_empty() {
            return Err(NumericsError::Empty { what: "start" });
        }
        for &v in data {
            check_finite("data", v)?;
        }
        for &v in start {
            check_finite("start", v)?;
        }
        check_nonnegative("tolerance", self.tolerance)?;
        let p = start.len();
        if let Some(b) = &self.bounds {
            check_bounds(b, p)?;
            if let Some((x, (lo, hi))) =
                start.iter().zip(b).find(|(x, (lo, hi))| x < &lo || x > &hi)
            {
                return Err(NumericsError::InvalidParameter {
                    name: "start",
                    value: format!("{x} outside [{lo}, {hi}]"),
                    why: "the start must lie inside the bounds",
                });
            }
        }
        let y = DVector::from_column_slice(data);
        let cost_of = |m: &[f64]| -> f64 {
            if m.len() != data.len() {
                return f64::INFINITY;
            }
            data.iter().zip(m).map(|(a, b)| (a - b) * (a - b)).sum()
        };
        let mut th = start.to_vec();
        let mut fitted = model(&th);
        if fitted.len() != data.len() {
            return Err(NumericsError::LengthMismatch {
                what: "model output",
                got: fitted.len(),
                expected: data.len(),
            });
        }
        let mut c = cost_of(&fitted);
        if !c.is_finite() {
            return Err(NumericsError::NonFinite {
                what: "model",
                at: format!("the start {start:?}"),
                value: c,
            });
        }
        let project = |x: &mut [f64]| {
            if let Some(b) = &self.bounds {
                for (v, (lo, hi)) in x.iter_mut().zip(b) {
                    *v = v.clamp(*lo, *hi);
                }
            }
        };
        let mut lambda = 1e-3;
        let mut iterations = 0;
        let mut stop = LmStop::MaxIterations;
        while iterations < self.max_iterations {
            iterations += 1;
            let j = match &jacobian {
                Jacobian::Analytic(f) => f(&th),
                Jacobian::CentralDifferences(steps) => {
                    let mut probe = th.clone();
                    if let Some(b) = &self.bounds {
                        for (k, (v, (lo, hi))) in probe.iter_mut().zip(b).enumerate() {
                            let h = match steps {
                                Some(s) if k < s.len() => s[k],
                                _ => f64::EPSILON.cbrt() * v.abs().max(1.0),
                            };
                            if hi - lo > 2.0 * h {
                                *v = v.clamp(lo + h, hi - h);
                            }
                        }
                    }
                    central_jacobian(model, &probe, *steps)?
                }
            };
            if j.nrows() != data.len() || j.ncols() != p {
                return Err(NumericsError::InvalidParameter {
                    name: "jacobian",
                    value: format!("{}×{}", j.nrows(), j.ncols()),
                    why: "the Jacobian must have one row per datum and one column per parameter",
                });
            }
            let r = &y - DVector::from_column_slice(&fitted);
            let jtj = j.transpose() * &j;
            let g = j.transpose() * r;
            // The active set: parameters on a bound that the gradient pushes outwards.
            let free: Vec<usize> = (0..p)
                .filter(|&k| match &self.bounds {
                    None => true,
                    Some(b) => {
                        let (lo, hi) = b[k];
                        !((th[k] <= lo && g[k] < 0.0) || (th[k] >= hi && g[k] > 0.0))
                    }
                })
                .collect();
            let mut improved = false;
            let mut rel = 1.0;
            if !free.is_empty() {
                let jtj_free =
                    DMatrix::from_fn(free.len(), free.len(), |a, b| jtj[(free[a], free[b])]);
                let g_free = DVector::from_fn(free.len(), |a, _| g[free[a]]);
                for _ in 0..30 {
                    let mut a = jtj_free.clone();
                    for d in 0..free.len() {
                        a[(d, d)] += lambda * jtj_free[(d, d)].max(1e-300);
                    }
                    let Some(ch) = a.cholesky() else {
                        lambda *= 10.0;
                        continue;
                    };
                    let step = ch.solve(&g_free);
                    let mut trial = th.clone();
                    for (a, &k) in free.iter().enumerate() {
                        trial[k] += step[a];
                    }
                    project(&mut trial);
                    let m = model(&trial);
                    let ct = cost_of(&m);
                    if ct.is_finite() && ct <= c {
                        rel = (c - ct) / c.max(f64::MIN_POSITIVE);
                        th = trial;
                        fitted = m;
                        c = ct;
                        lambda = (lambda / 10.0).max(1e-12);
                        improved = true;
                        break;
                    }
                    lambda *= 10.0;
                }
            }
            if !improved {
                stop = LmStop::Stalled;
                break;
            }
            if rel < self.tolerance {
                stop = LmStop::Converged;
                break;
            }
        }
        Ok(LeastSquaresFit {
            parameters: th,
            cost: c,
            fitted,
            iterations,
            stop,
        })
    }
}

/// Why [`NelderMead::minimize`] stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SimplexStop {
    /// Every vertex is within the tolerances of the best one.
    Converged,
    /// The iteration limit came first.
    MaxIterations,
}

/// The result of [`NelderMead::minimize`].
#[derive(Debug, Clone, PartialEq)]
pub struct Minimum {
    /// The best vertex.
    pub x: Vec<f64>,
    /// The objective there.
    pub value: f64,
    /// Objective evaluations made (not counting a given start value).
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: SimplexStop,
}

/// The bounded Nelder–Mead simplex (module docs), configured builder-style.
#[derive(Debug, Clone, PartialEq)]
pub struct NelderMead {
    bounds: Vec<(f64, f64)>,
    steps: Vec<f64>,
    tolerances: Vec<f64>,
    max_iterations: usize,
}

impl NelderMead {
    /// A simplex search in the box `bounds`, with initial steps `steps` (> 0) and convergence
    /// tolerances `tolerances` (≥ 0), one of each per coordinate; 400 iterations.
    ///
    /// Errors: lengths that differ, an empty box, a bad bound, step or tolerance.
    pub fn new(
        bounds: Vec<(f64, f64)>,
        steps: Vec<f64>,
        tolerances: Vec<f64>,
    ) -> Result<Self, NumericsError> {
        if bounds.is_empty() {
            return Err(NumericsError::Empty { what: "bounds" });
        }
        check_bounds(&bounds, bounds.len())?;
        for (what, v) in [("steps", &steps), ("tolerances", &tolerances)] {
            if v.len() != bounds.len() {
                return Err(NumericsError::LengthMismatch {
                    what,
                    got: v.len(),
                    expected: bounds.len(),
                });
            }
        }
        for &h in &steps {
            check_positive("steps", h)?;
        }
        for &t in &tolerances {
            check_nonnegative("tolerances", t)?;
        }
        Ok(Self {
            bounds,
            steps,
            tolerances,
            max_iterations: 400,
        })
    }

    /// The iteration limit.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations;
        self
    }

    /// Minimises `f` from `start` (clamped into the box); `start_value` is f(start) when the
    /// caller already has it. `f` may return +∞ where it is undefined.
    ///
    /// Errors: a start of the wrong length or not finite.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::optimise::{NelderMead, SimplexStop};
    /// // Rosenbrock (1 − x)² + 100(y − x²)², minimum 0 at (1, 1).
    /// let f = |p: &[f64]| (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2);
    /// let nm = NelderMead::new(vec![(-5.0, 5.0); 2], vec![0.5; 2], vec![1e-10; 2])?.with_max_iterations(5000);
    /// let m = nm.minimize(f, &[-1.2, 1.0], None)?;
    /// assert_eq!(m.stop, SimplexStop::Converged);
    /// assert!((m.x[0] - 1.0).abs() < 1e-8 && (m.x[1] - 1.0).abs() < 1e-8);
    /// # Ok::<(), tprf::numerics::NumericsError>(())
    /// ```
    pub fn minimize(
        &self,
        mut f: impl FnMut(&[f64]) -> f64,
        start: &[f64],
        start_value: Option<f64>,
    ) -> Result<Minimum, NumericsError> {
        let n = self.bounds.len();
        if start.len() != n {
            return Err(NumericsError::LengthMismatch {
                what: "start",
                got: start.len(),
                expected: n,
            });
        }
        for &s in start {
            check_finite("start", s)?;
        }
        let clamp = |x: Vec<f64>| -> Vec<f64> {
            x.into_iter()
                .zip(&self.bounds)
                .map(|(v, (lo, hi))| v.clamp(*lo, *hi))
                .collect()
        };
        let mut evaluations = 0usize;
        let mut eval = |x: &[f64]| {
            evaluations += 1;
            f(x)
        };
        let start = clamp(start.to_vec());
        let start_value = match start_value {
            Some(v) => v,
            None => eval(&start),
        };
        let mut simplex: Vec<(Vec<f64>, f64)> = vec![(start.clone(), start_value)];
        for i in 0..n {
            let mut x = start.clone();
            let h = self.steps[i];
            x[i] = if x[i] + h <= self.bounds[i].1 {
                x[i] + h
            } else {
                x[i] - h
            };
            let x = clamp(x);
            let v = eval(&x);
            simplex.push((x, v));
        }
        let combine = |a: &[f64], b: &[f64], t: f64| -> Vec<f64> {
            a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect()
        };
        let mut stop = SimplexStop::MaxIterations;
        for _ in 0..self.max_iterations {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
            let best = simplex[0].0.clone();
            let small = simplex.iter().all(|(x, _)| {
                x.iter()
                    .zip(&best)
                    .zip(&self.tolerances)
                    .all(|((a, b), tol)| (a - b).abs() <= *tol)
            });
            if small {
                stop = SimplexStop::Converged;
                break;
            }
            let mut centroid = vec![0.0; n];
            for (x, _) in &simplex[..n] {
                for (c, v) in centroid.iter_mut().zip(x) {
                    *c += v / n as f64;
                }
            }
            let worst = simplex[n].clone();
            let reflected = clamp(combine(&centroid, &worst.0, -1.0));
            let fr = eval(&reflected);
            if fr < simplex[0].1 {
                let expanded = clamp(combine(&centroid, &worst.0, -2.0));
                let fe = eval(&expanded);
                simplex[n] = if fe < fr {
                    (expanded, fe)
                } else {
                    (reflected, fr)
                };
            } else if fr < simplex[n - 1].1 {
                simplex[n] = (reflected, fr);
            } else {
                let contracted = if fr < worst.1 {
                    clamp(combine(&centroid, &reflected, 0.5))
                } else {
                    clamp(combine(&centroid, &worst.0, 0.5))
                };
                let fc = eval(&contracted);
                if fc < worst.1.min(fr) {
                    simplex[n] = (contracted, fc);
                } else {
                    let b = simplex[0].0.clone();
                    for vertex in simplex.iter_mut().skip(1) {
                        let x = clamp(combine(&b, &vertex.0, 0.5));
                        let v = eval(&x);
                        *vertex = (x, v);
                    }
                }
            }
        }
        if stop == SimplexStop::MaxIterations {
            simplex.sort_by(|a, b| a.1.total_cmp(&b.1));
        }
        let (x, value) = simplex.swap_remove(0);
        Ok(Minimum {
            x,
            value,
            evaluations,
            stop,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock's residuals r = (10(p1 − p0²), 1 − p0), as model m = (10(p1 − p0²), −p0)
    /// against data (0, −1); the cost ‖r‖² is (1 − x)² + 100(y − x²)², minimum 0 at (1, 1).
    fn rosenbrock(p: &[f64]) -> Vec<f64> {
        vec![10.0 * (p[1] - p[0] * p[0]), -p[0]]
    }

    fn rosenbrock_jacobian(p: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(2, 2, &[-20.0 * p[0], 10.0, -1.0, 0.0])
    }

    #[test]
    fn lm_solves_rosenbrock_from_the_classic_start() {
        for jacobian in [
            Jacobian::Analytic(&rosenbrock_jacobian),
            Jacobian::CentralDifferences(None),
        ] {
            let fit = LevenbergMarquardt::new()
                .fit(&[0.0, -1.0], &rosenbrock, jacobian, &[-1.2, 1.0])
                .unwrap();
            assert!(
                (fit.parameters[0] - 1.0).abs() < 1e-7 && (fit.parameters[1] - 1.0).abs() < 1e-7,
                "{fit:?}"
            );
            assert!(fit.cost < 1e-14, "{fit:?}");
            assert_ne!(fit.stop, LmStop::MaxIterations);
        }
    }

    /// The line a + b·x through (0, 1), (1, 3), (2, 4), (3, 8). By hand: x̄ = 3/2, ȳ = 4,
    /// Sxx = 5, Sxy = 11, so b = 11/5 = 2.2, a = ȳ − b·x̄ = 0.7; residuals 0.3, 0.1, −1.1,
    /// 0.7, cost 1.8.
    const XS: [f64; 4] = [0.0, 1.0, 2.0, 3.0];
    const YS: [f64; 4] = [1.0, 3.0, 4.0, 8.0];

    fn line(p: &[f64]) -> Vec<f64> {
        XS.iter().map(|x| p[0] + p[1] * x).collect()
    }

    fn line_jacobian(_: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(4, 2, |i, j| if j == 0 { 1.0 } else { XS[i] })
    }

    #[test]
    fn lm_linear_least_squares_closed_form() {
        for jacobian in [
            Jacobian::Analytic(&line_jacobian),
            Jacobian::CentralDifferences(Some(&[1e-3, 1e-3])),
        ] {
            let fit = LevenbergMarquardt::new()
                .fit(&YS, &line, jacobian, &[10.0, -3.0])
                .unwrap();
            assert!((fit.parameters[0] - 0.7).abs() < 1e-10, "{fit:?}");
            assert!((fit.parameters[1] - 2.2).abs() < 1e-10, "{fit:?}");
            assert!((fit.cost - 1.8).abs() < 1e-12, "{fit:?}");
            assert!((fit.residual_rms() - (1.8f64 / 4.0).sqrt()).abs() < 1e-12);
        }
    }

    #[test]
    fn lm_bounds_reach_the_constrained_minimum() {
        // With b ≤ 2 the constrained minimum lies on b = 2 with the best a for it:
        // a = ȳ − 2·x̄ = 1 (convex cost, KKT on the face b = 2); cost 0 + 0 + 1 + 1 = 2.
        // Plain projection of the Gauss–Newton step would stop at (0.7, 2), cost 2.36.
        let fit = LevenbergMarquardt::new()
            .with_bounds(vec![(f64::NEG_INFINITY, f64::INFINITY), (0.0, 2.0)])
            .fit(&YS, &line, Jacobian::Analytic(&line_jacobian), &[0.0, 0.0])
            .unwrap();
        assert!((fit.parameters[0] - 1.0).abs() < 1e-9, "{fit:?}");
        assert_eq!(fit.parameters[1], 2.0);
        assert!((fit.cost - 2.0).abs() < 1e-12);
        // Central differences near the bound evaluate only inside the box.
        let checked = |p: &[f64]| {
            assert!(p[1] <= 2.0, "model evaluated outside the box at {p:?}");
            line(p)
        };
        let fd = LevenbergMarquardt::new()
            .with_bounds(vec![(-10.0, 10.0), (0.0, 2.0)])
            .fit(
                &YS,
                &checked,
                Jacobian::CentralDifferences(Some(&[1e-4, 1e-4])),
                &[0.0, 0.0],
            )
            .unwrap();
        assert!((fd.parameters[0] - 1.0).abs() < 1e-8, "{fd:?}");
    }

    #[test]
    fn lm_rejects_steps_where_the_model_is_undefined() {
        // m(p) = √p fitted to 2 from p = 25: the first Gauss–Newton step, r/J = −3/(1/10) =
        // −30, lands at p = −5 where √p is NaN; it is rejected, the damping grows, and the
        // fit still reaches p = 4.
        let model = |p: &[f64]| vec![p[0].sqrt()];
        let fit = LevenbergMarquardt::new()
            .fit(
                &[2.0],
                &model,
                Jacobian::CentralDifferences(Some(&[1e-6])),
                &[25.0],
            )
            .unwrap();
        assert!((fit.parameters[0] - 4.0).abs() < 1e-8, "{fit:?}");
    }

    #[test]
    fn lm_bad_input_is_an_error() {
        let lm = LevenbergMarquardt::new();
        let j = || Jacobian::CentralDifferences(None);
        assert_eq!(
            lm.fit(&[], &line, j(), &[0.0, 0.0]),
            Err(NumericsError::Empty { what: "data" })
        );
        assert!(matches!(
            lm.fit(&YS, &line, j(), &[f64::NAN, 0.0]),
            Err(NumericsError::InvalidParameter { name: "start", .. })
        ));
        assert!(matches!(
            lm.fit(&YS[..3], &line, j(), &[0.0, 0.0]),
            Err(NumericsError::LengthMismatch {
                what: "model output",
                got: 4,
                expected: 3
            })
        ));
        assert!(matches!(
            lm.clone()
                .with_bounds(vec![(0.0, 1.0)])
                .fit(&YS, &line, j(), &[0.0, 0.0]),
            Err(NumericsError::LengthMismatch { what: "bounds", .. })
        ));
        assert!(matches!(
            lm.clone()
                .with_bounds(vec![(0.0, 1.0), (0.0, 1.0)])
                .fit(&YS, &line, j(), &[0.0, 5.0]),
            Err(NumericsError::InvalidParameter { name: "start", .. })
        ));
        assert!(matches!(
            lm.clone()
                .with_bounds(vec![(1.0, 0.0), (0.0, 1.0)])
                .fit(&YS, &line, j(), &[0.5, 0.5]),
            Err(NumericsError::InvalidParameter { name: "bounds", .. })
        ));
        assert!(matches!(
            lm.fit(&YS, &|_: &[f64]| vec![f64::NAN; 4], j(), &[0.0, 0.0]),
            Err(NumericsError::NonFinite { what: "model", .. })
        ));
    }

    #[test]
    fn nelder_mead_rosenbrock_and_the_box() {
        let f = |p: &[f64]| (1.0 - p[0]).powi(2) + 100.0 * (p[1] - p[0] * p[0]).powi(2);
        let nm = NelderMead::new(vec![(-5.0, 5.0); 2], vec![0.5; 2], vec![1e-10; 2])
            .unwrap()
            .with_max_iterations(5000);
        let m = nm.minimize(f, &[-1.2, 1.0], None).unwrap();
        assert_eq!(m.stop, SimplexStop::Converged);
        assert!(
            (m.x[0] - 1.0).abs() < 1e-8 && (m.x[1] - 1.0).abs() < 1e-8,
            "{m:?}"
        );
        assert!(m.value < 1e-15);
        // The minimum of (x − 3)² on [−1, 1] is on the edge x = 1, value 4; every vertex is
        // evaluated inside the box.
        let boxed = NelderMead::new(vec![(-1.0, 1.0)], vec![0.25], vec![1e-12]).unwrap();
        let m = boxed
            .minimize(
                |p: &[f64]| {
                    assert!((-1.0..=1.0).contains(&p[0]));
                    (p[0] - 3.0).powi(2)
                },
                &[0.0],
                None,
            )
            .unwrap();
        assert_eq!((m.x[0], m.value), (1.0, 4.0));
        // An iteration limit is a stated stop.
        let short = nm.clone().with_max_iterations(3);
        assert_eq!(
            short.minimize(f, &[-1.2, 1.0], None).unwrap().stop,
            SimplexStop::MaxIterations
        );
    }

    #[test]
    fn nelder_mead_linear_least_squares_closed_form() {
        let cost =
            |p: &[f64]| -> f64 { YS.iter().zip(line(p)).map(|(a, b)| (a - b) * (a - b)).sum() };
        let nm = NelderMead::new(vec![(-10.0, 10.0); 2], vec![1.0; 2], vec![1e-10; 2])
            .unwrap()
            .with_max_iterations(2000);
        let m = nm.minimize(cost, &[0.0, 0.0], None).unwrap();
        assert!(
            (m.x[0] - 0.7).abs() < 1e-8 && (m.x[1] - 2.2).abs() < 1e-8,
            "{m:?}"
        );
        assert!((m.value - 1.8).abs() < 1e-12);
    }

    #[test]
    fn nelder_mead_bad_input_is_an_error() {
        assert!(matches!(
            NelderMead::new(vec![], vec![], vec![]),
            Err(NumericsError::Empty { what: "bounds" })
        ));
        assert!(matches!(
            NelderMead::new(vec![(0.0, 1.0)], vec![0.0], vec![0.0]),
            Err(NumericsError::InvalidParameter { name: "steps", .. })
        ));
        assert!(matches!(
            NelderMead::new(vec![(0.0, 1.0)], vec![0.1, 0.1], vec![0.0]),
            Err(NumericsError::LengthMismatch { what: "steps", .. })
        ));
        let nm = NelderMead::new(vec![(0.0, 1.0)], vec![0.1], vec![0.0]).unwrap();
        assert!(matches!(
            nm.minimize(|p: &[f64]| p[0], &[0.0, 1.0], None),
            Err(NumericsError::LengthMismatch { what: "start", .. })
        ));
    }

    #[test]
    fn central_jacobian_of_a_known_function() {
        // m(p) = (p0², p0·p1, e^{p1}) at (2, 1): J = [[4, 0], [1, 2], [0, e]] by hand.
        let m = |p: &[f64]| vec![p[0] * p[0], p[0] * p[1], p[1].exp()];
        let j = central_jacobian(&m, &[2.0, 1.0], None).unwrap();
        let want = [[4.0, 0.0], [1.0, 2.0], [0.0, std::f64::consts::E]];
        for (i, row) in want.iter().enumerate() {
            for (k, w) in row.iter().enumerate() {
                assert!((j[(i, k)] - w).abs() < 1e-9, "J[{i},{k}] = {}", j[(i, k)]);
            }
        }
        assert_eq!(
            central_jacobian(&m, &[], None),
            Err(NumericsError::Empty { what: "theta" })
        );
        assert!(matches!(
            central_jacobian(&m, &[1.0, 1.0], Some(&[1e-3])),
            Err(NumericsError::InvalidParameter { name: "steps", .. })
        ));
        assert!(matches!(
            // ln(0 − h) is NaN: the derivative is not finite.
            central_jacobian(&|p: &[f64]| vec![p[0].ln()], &[0.0], None),
            Err(NumericsError::InvalidParameter {
                name: "model output",
                ..
            })
        ));
    }
}
