//! 1D subsurface scattering: the rod model (REFERENCE §4).
//!
//! A semi-infinite rod x ≥ 0 scatters light backwards with coefficient μb and absorbs it
//! with coefficient μa (forward scattering has no effect in 1D). A unit pulse enters at
//! x = 0, t = 0 (c = 1). The energy flux leaving the rod at x = 0 is the continuous transient
//! "volume term"
//!
//! R(t) = e^{−(μa+μb)t} · I1(μb t) / t,   t > 0,   with R(0⁺) = μb/2,
//!
//! where I1 is the modified Bessel function of the first kind (here [`bessel_i1`], written
//! from scratch). Its Laplace transform ∫ e^{−pt} I1(bt)/t dt = (p − √(p² − b²))/b at
//! p = μa + μb, b = μb gives the total, the Kubelka–Munk
//! R∞ = [(μa + μb) − √(μa² + 2μaμb)]/μb ([`RodModel::r_infinity`]), which is 1 for μa = 0.
//! For μa = 0 the tail decays like t^{−3/2}/√(2πμb), so [`RodModel::integral`] maps
//! [T, ∞) to a finite interval (t = 1/v²) instead of truncating it.
//!
//! # Microgeometry
//!
//! [`RodModel::microgeometry`] builds the equivalent stack of [`crate::inverse::peel`](mod@crate::inverse::peel):
//! interfaces at depths 0, dx, 2dx, … with R = 1 − e^{−μb dx} (the probability of at least
//! one backscatter in a slab dx), T = 1 − R, and layers of one-way transmittance
//! a = e^{−μa dx} and **round-trip delay 2·dx** (thickness dx, c = 1). Its impulse i arrives
//! at t = 2i·dx. Scattering anywhere in the slab [i·dx, (i+1)·dx) is lumped at its front
//! interface, so on average impulse i stands for the time bin [2i·dx, 2(i+1)·dx): the weight
//! w_i approximates ∫ R over that bin (not R(2i·dx)·dx, which would be off by the factor 2 of
//! the round-trip convention and by a half-bin shift).
//!
//! Convergence (checked in the tests and `examples/rod.rs`): the binned microgeometry
//! response converges to the rod at **first order** in dx (observed orders 1.00–1.06 for
//! dx = 0.1 … 0.003, with the cumulative error ≈ 0.11·dx for μa = 0, μb = 1), and so does its
//! steady state [`RodModel::microgeometry_steady_state`] to R∞, with a leading coefficient
//! derived in closed form (≈ 0.276·dx for μa = 0.5, μb = 1). The leading error is visible in
//! closed form in the single-scattering term: for μa = 0 the stack gives
//! e^{−2iμb dx}(1 − e^{−μb dx}) where the rod gives ∫ over the bin of the single-scatter
//! density μb e^{−μb t}/2, i.e. ½e^{−2iμb dx}(1 − e^{−2μb dx}); the ratio 2/(1 + e^{−μb dx}) =
//! 1 + μb dx/2 + O(dx²). (A slab of the continuous rod has R = μb dx/(1 + μb dx) in steady
//! state, which differs from 1 − e^{−μb dx} at second order per slab, hence first order over
//! the ~1/dx slabs a path crosses.)
//!
//! # Example
//! ```
//! use tprf::inverse::rod::RodModel;
//! let rod = RodModel::new(0.5, 1.0).unwrap();
//! assert!((rod.value(0.0) - 0.5).abs() < 1e-15); // R(0⁺) = μb/2
//! let total = rod.integral(0.0, f64::INFINITY).unwrap();
//! assert!((total.value - rod.r_infinity()).abs() < 1e-10);
//! assert!(total.abs_error < 1e-9);
//! ```

use crate::inverse::fisher::jacobian;
use crate::inverse::peel::{forward_f64, Stack, StackInterface, StackLayer};
use crate::inverse::range::BinGrid;
use crate::inverse::{check_finite, check_nonnegative, check_positive, InverseError};
use nalgebra::DVector;

/// Below this argument I1 is summed from its power series, above it from the asymptotic
/// expansion (whose smallest term there is ~e^{−2x} ≈ 4e−18 relative).
const SERIES_LIMIT: f64 = 20.0;

/// I1(x)/x from the power series ½ Σ_k (x/2)^{2k}/(k!(k+1)!), for |x| < [`SERIES_LIMIT`].
/// All terms are positive, so the relative rounding error is a few ulps.
fn i1_over_x_series(x: f64) -> f64 {
    let q = 0.25 * x * x;
    let mut term = 0.5;
    let mut sum = 0.5;
    let mut k = 0.0;
    loop {
        k += 1.0;
        term *= q / (k * (k + 1.0));
        sum += term;
        if term < 1e-17 * sum {
            return sum;
        }
    }
}

/// e^{−x} I1(x) for x ≥ [`SERIES_LIMIT`] from the asymptotic expansion
/// e^{−x} I1(x) ≈ (2πx)^{−1/2} Σ_k (−1)^k Π_{j=1..k} (4 − (2j − 1)²) / (k! (8x)^k),
/// summed until the terms stop decreasing.
fn i1_scaled_asymptotic(x: f64) -> f64 {
    let mut term = 1.0f64;
    let mut sum = 1.0f64;
    let mut k = 0.0f64;
    loop {
        k += 1.0;
        let next = -term * (4.0 - (2.0 * k - 1.0).powi(2)) / (k * 8.0 * x);
        // (−1)^k is folded into the sign of (4 − (2k−1)²) for k ≥ 2 and the leading minus.
        if next.abs() >= term.abs() || next.abs() < 1e-18 * sum.abs() {
            if next.abs() < term.abs() {
                sum += next;
            }
            break;
        }
        sum += next;
        term = next;
    }
    sum / (2.0 * std::f64::consts::PI * x).sqrt()
}

/// The modified Bessel function of the first kind of order one, I1(x) (odd in x).
///
/// Power series for |x| < 20, asymptotic expansion above; relative accuracy ~1e−15.
/// Overflows to infinity for |x| ≳ 713; use [`bessel_i1_scaled`] there.
///
/// # Example
/// ```
/// // I1(1) = Σ (1/2)^{2k+1}/(k!(k+1)!) = 0.565159103992485…
/// assert!((tprf::inverse::rod::bessel_i1(1.0) - 0.565159103992485).abs() < 1e-15);
/// ```
pub fn bessel_i1(x: f64) -> f64 {
    let ax = x.abs();
    if ax < SERIES_LIMIT {
        x * i1_over_x_series(x)
    } else {
        let v = i1_scaled_asymptotic(ax) * ax.exp();
        if x < 0.0 {
            -v
        } else {
            v
        }
    }
}

/// The exponentially scaled Bessel function e^{−|x|} I1(x), finite for every finite x.
///
/// # Example
/// ```
/// use tprf::inverse::rod::bessel_i1_scaled;
/// // For large x, e^{−x} I1(x) ≈ (2πx)^{−1/2} (1 − 3/(8x)).
/// let x = 1.0e6;
/// let approx = (1.0 - 3.0 / (8.0 * x)) / (2.0 * std::f64::consts::PI * x).sqrt();
/// assert!((bessel_i1_scaled(x) / approx - 1.0).abs() < 1e-12);
/// ```
pub fn bessel_i1_scaled(x: f64) -> f64 {
    let ax = x.abs();
    if ax < SERIES_LIMIT {
        x * i1_over_x_series(x) * (-ax).exp()
    } else {
        let v = i1_scaled_asymptotic(ax);
        if x < 0.0 {
            -v
        } else {
            v
        }
    }
}

/// A numerical integral with its error estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integral {
    /// The value (sum of 15-point Kronrod estimates).
    pub value: f64,
    /// The estimated absolute error: Σ |K15 − G7| over the final subintervals plus a
    /// rounding allowance. This is the error of the embedded 7-point Gauss rule, so for the
    /// smooth integrands here it bounds the error of the returned Kronrod value with a wide
    /// margin (it is an estimate, not a proof).
    pub abs_error: f64,
}

const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// One Gauss–Kronrod 7/15 panel on [a, b]: (K15, |K15 − G7|, Σ|f|·w).
fn gk15(f: &dyn Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = f(c);
    let mut k = WGK[7] * fc;
    let mut g = WG[3] * fc;
    let mut abs = WGK[7] * fc.abs();
    for i in 0..7 {
        let (f1, f2) = (f(c - h * XGK[i]), f(c + h * XGK[i]));
        k += WGK[i] * (f1 + f2);
        abs += WGK[i] * (f1.abs() + f2.abs());
        if i % 2 == 1 {
            g += WG[i / 2] * (f1 + f2);
        }
    }
    (k * h, ((k - g) * h).abs(), abs * h.abs())
}

/// Globally adaptive Gauss–Kronrod quadrature of `f` over [a, b] (finite), bisecting the
/// panel with the largest error estimate until the total estimate is ≤ max(abs_tol,
/// rel_tol·|value|) or 4000 panels are used.
pub fn integrate(f: &dyn Fn(f64) -> f64, a: f64, b: f64, abs_tol: f64, rel_tol: f64) -> Integral {
    let mut panels = vec![(a, b, gk15(f, a, b))];
    loop {
        let value: f64 = panels.iter().map(|p| p.2 .0).sum();
        let err: f64 = panels.iter().map(|p| p.2 .1).sum();
        let absum: f64 = panels.iter().map(|p| p.2 .2).sum();
        let rounding = 50.0 * f64::EPSILON * absum;
        if err <= abs_tol.max(rel_tol * value.abs()) || panels.len() >= 4000 {
            return Integral {
                value,
                abs_error: err + rounding,
            };
        }
        let worst = panels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1 .2 .1.total_cmp(&y.1 .2 .1))
            .map(|(i, _)| i)
            .unwrap_or(0);
        let (lo, hi, _) = panels.swap_remove(worst);
        let mid = 0.5 * (lo + hi);
        if !(mid > lo && mid < hi) {
            // Cannot split further: accept what we have.
            let value: f64 = panels.iter().map(|p| p.2 .0).sum::<f64>() + gk15(f, lo, hi).0;
            return Integral {
                value,
                abs_error: err + rounding,
            };
        }
        panels.push((lo, mid, gk15(f, lo, mid)));
        panels.push((mid, hi, gk15(f, mid, hi)));
    }
}

/// The semi-infinite 1D rod with backscatter μb and absorption μa (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodModel {
    /// Absorption coefficient μa ≥ 0 (per unit optical path length).
    pub mu_a: f64,
    /// Backscatter coefficient μb > 0.
    pub mu_b: f64,
}

impl RodModel {
    /// A rod; μa must be finite and ≥ 0, μb finite and > 0.
    pub fn new(mu_a: f64, mu_b: f64) -> Result<Self, InverseError> {
        check_nonnegative("mu_a", mu_a)?;
        check_positive("mu_b", mu_b)?;
        Ok(Self { mu_a, mu_b })
    }

    /// The mean free path ℓ = 1/(μa + μb).
    pub fn mean_free_path(&self) -> f64 {
        1.0 / (self.mu_a + self.mu_b)
    }

    /// The Kubelka–Munk total reflectance R∞ = [(μa + μb) − √(μa² + 2μaμb)]/μb, the time
    /// integral of [`RodModel::value`]. Written as μb/[(μa + μb) + √(μa² + 2μaμb)] to avoid
    /// cancellation.
    pub fn r_infinity(&self) -> f64 {
        let (a, b) = (self.mu_a, self.mu_b);
        // [(a+b) − s]/b = [(a+b)² − s²]/(b[(a+b) + s]) = b/((a+b) + s), s² = a² + 2ab.
        b / ((a + b) + (a * a + 2.0 * a * b).sqrt())
    }

    /// The reflected flux R(t) at time t (0 for t < 0, μb/2 at t = 0).
    pub fn value(&self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t < 0.0 {
            return 0.0;
        }
        let x = self.mu_b * t;
        if x < SERIES_LIMIT {
            self.mu_b * (-(self.mu_a + self.mu_b) * t).exp() * i1_over_x_series(x)
        } else if t.is_infinite() {
            0.0
        } else {
            (-self.mu_a * t).exp() * i1_scaled_asymptotic(x) / t
        }
    }

    /// ∫ R(t) dt over [a, b) (`b` may be +∞), to a relative 1e−13 (absolute 1e−15), with an
    /// error estimate. Errors on NaN, a negative start, or an empty or inverted range.
    pub fn integral(&self, a: f64, b: f64) -> Result<Integral, InverseError> {
        if a.is_nan() || b.is_nan() || a < 0.0 || !a.is_finite() || a >= b {
            return Err(InverseError::InvalidRange {
                name: "integral bounds",
                start: a.to_string(),
                end: b.to_string(),
            });
        }
        let f = |t: f64| self.value(t);
        let (abs_tol, rel_tol) = (1e-15, 1e-13);
        if b.is_finite() {
            return Ok(integrate(&f, a, b, abs_tol, rel_tol));
        }
        // Split at T; map [T, ∞) by t = 1/v²: ∫_T^∞ R dt = ∫_0^{1/√T} 2 R(1/v²)/v³ dv, whose
        // integrand tends to 2/√(2πμb)·e^{−μa/v²} as v → 0: smooth and bounded.
        let split = a.max(1.0 / self.mu_b).max(1e-300);
        let head = if split > a {
            integrate(&f, a, split, abs_tol, rel_tol)
        } else {
            Integral {
                value: 0.0,
                abs_error: 0.0,
            }
        };
        let g = |v: f64| {
            if v <= 0.0 {
                return 0.0;
            }
            let t = 1.0 / (v * v);
            2.0 * self.value(t) / (v * v * v)
        };
        let tail = integrate(&g, 0.0, 1.0 / split.sqrt(), abs_tol, rel_tol);
        Ok(Integral {
            value: head.value + tail.value,
            abs_error: head.abs_error + tail.abs_error,
        })
    }

    /// The equivalent microgeometry stack with spacing `dx` and `interfaces` interfaces
    /// (module docs): R = 1 − e^{−μb dx}, T = 1 − R, a = e^{−μa dx}, delay 2·dx, origin 0.
    pub fn microgeometry(&self, dx: f64, interfaces: usize) -> Result<Stack<f64>, InverseError> {
        check_positive("dx", dx)?;
        if interfaces == 0 {
            return Err(InverseError::InvalidParameter {
                name: "interfaces",
                value: "0".into(),
                why: "a stack needs at least one interface",
            });
        }
        let r = -(-self.mu_b * dx).exp_m1();
        let a = (-self.mu_a * dx).exp();
        Ok(Stack {
            origin: 0.0,
            interfaces: vec![StackInterface::lossless(r); interfaces],
            layers: vec![
                StackLayer {
                    delay: 2.0 * dx,
                    transmittance: a,
                };
                interfaces - 1
            ],
        })
    }

    /// The steady-state reflectance of the semi-infinite microgeometry stack of spacing `dx`:
    /// the root in [0, 1] of the fixed point Y = R + T²a²Y/(1 − Ra²Y), i.e. of
    /// Ra²Y² − (1 − a² + 2Ra²)Y + R = 0 (using R + T = 1). It tends to
    /// [`RodModel::r_infinity`] at first order in dx for μa > 0 (the coefficient is derived
    /// and tested in `tests/inverse_rod.rs`), and is exactly 1 for μa = 0.
    pub fn microgeometry_steady_state(&self, dx: f64) -> Result<f64, InverseError> {
        check_positive("dx", dx)?;
        let r = -(-self.mu_b * dx).exp_m1();
        let a2 = (-2.0 * self.mu_a * dx).exp();
        // 1 − a² + 2Ra², with 1 − a² = −expm1(−2μa dx) computed without cancellation.
        let b = -(-2.0 * self.mu_a * dx).exp_m1() + 2.0 * r * a2;
        let disc = (b * b - 4.0 * r * r * a2).max(0.0);
        // The smaller root, in the cancellation-free form 2R/(b + √disc).
        Ok(2.0 * r / (b + disc.sqrt()))
    }

    /// The microgeometry response up to time `horizon`: entry i is the weight arriving at
    /// t = 2i·dx, which approximates ∫ R over [2i·dx, 2(i+1)·dx). Uses enough interfaces
    /// that the truncated stack is indistinguishable from a semi-infinite one before the
    /// horizon.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::rod::RodModel;
    /// let rod = RodModel::new(0.2, 1.0).unwrap();
    /// let w = rod.microgeometry_response(0.01, 4.0).unwrap();
    /// assert_eq!(w.len(), 201);
    /// // First bin: R = 1 − e^{−0.01} against ∫_0^{0.02} R ≈ 0.02·μb/2 = 0.01; they differ
    /// // at first order, by the factor ≈ 1 + μb·dx/2 (module docs).
    /// let bin = rod.integral(0.0, 0.02).unwrap().value;
    /// assert!((w[0] / bin - 1.0).abs() < 0.01);
    /// ```
    pub fn microgeometry_response(&self, dx: f64, horizon: f64) -> Result<Vec<f64>, InverseError> {
        check_positive("dx", dx)?;
        check_positive("horizon", horizon)?;
        let n = (horizon / (2.0 * dx)).floor() + 1.0;
        if n > crate::inverse::peel::MAX_TERMS as f64 {
            return Err(InverseError::TooLarge {
                what: "the microgeometry response",
                needed: n.to_string(),
                limit: crate::inverse::peel::MAX_TERMS,
            });
        }
        let n = n as usize;
        let stack = self.microgeometry(dx, n)?;
        forward_f64(&stack, 2.0 * dx, n)
    }
}

impl RodModel {
    /// The binned response: entry i is ∫ R over bin i of `grid` (the part at t ≥ 0), the
    /// noise-free measurement of a unit pulse with an ideal box sensor.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{range::BinGrid, rod::RodModel};
    /// let rod = RodModel::new(0.5, 1.0).unwrap();
    /// let bins = rod.binned(&BinGrid::new(-1.0, 0.5).unwrap(), 400).unwrap();
    /// assert_eq!(bins[0], 0.0); // [−1, −0.5) is before the pulse
    /// let total: f64 = bins.iter().sum();
    /// assert!((total - rod.r_infinity()).abs() < 1e-9); // the bins cover [−1, 199)
    /// ```
    pub fn binned(&self, grid: &BinGrid, bins: usize) -> Result<Vec<f64>, InverseError> {
        (0..bins)
            .map(|i| {
                let lo = grid.start + i as f64 * grid.width;
                let hi = lo + grid.width;
                if hi <= 0.0 {
                    Ok(0.0)
                } else {
                    Ok(self.integral(lo.max(0.0), hi)?.value)
                }
            })
            .collect()
    }
}

/// The result of [`fit_rod`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodFit {
    /// The fitted rod (μa, μb).
    pub model: RodModel,
    /// The fitted pulse energy E (the measurement is E × [`RodModel::binned`]).
    pub energy: f64,
    /// Levenberg–Marquardt iterations taken.
    pub iterations: usize,
    /// √(mean squared residual).
    pub residual_rms: f64,
}

/// The binned model E × ∫_bin R for θ = (μa, μb, E), without validation (the fit keeps θ
/// in range; the formula is defined for any μb > 0 and real μa).
fn rod_model_bins(theta: &[f64], grid: &BinGrid, bins: usize) -> Vec<f64> {
    let rod = RodModel {
        mu_a: theta[0],
        mu_b: theta[1].max(1e-300),
    };
    match rod.binned(grid, bins) {
        Ok(v) => v.into_iter().map(|x| x * theta[2]).collect(),
        Err(_) => vec![f64::NAN; bins],
    }
}

/// Estimates subsurface scattering: fits (μa, μb, E) of E·∫_bin R(t) dt to a binned
/// measurement by Levenberg–Marquardt (least squares, i.e. maximum likelihood in white
/// Gaussian noise; the Jacobian by central differences). Keeps μa ≥ 0 and μb > 0. The
/// Cramér–Rao bound of the estimate follows from [`crate::inverse::fisher::fisher_gaussian`]
/// on the same model.
///
/// # Example
/// ```
/// use tprf::inverse::{range::BinGrid, rod::{fit_rod, RodModel}};
/// let grid = BinGrid::new(0.0, 0.2).unwrap();
/// let truth = RodModel::new(0.3, 2.0).unwrap();
/// let y: Vec<f64> = truth.binned(&grid, 60).unwrap().iter().map(|v| 5.0 * v).collect();
/// let fit = fit_rod(&y, &grid, RodModel::new(0.1, 1.0).unwrap(), 1.0).unwrap();
/// assert!((fit.model.mu_a - 0.3).abs() < 1e-6 && (fit.model.mu_b - 2.0).abs() < 1e-6);
/// assert!((fit.energy - 5.0).abs() < 1e-6);
/// ```
pub fn fit_rod(
    measured: &[f64],
    grid: &BinGrid,
    initial: RodModel,
    initial_energy: f64,
) -> Result<RodFit, InverseError> {
    if measured.is_empty() {
        return Err(InverseError::EmptyMeasurement { what: "measured" });
    }
    for &v in measured {
        check_finite("measured", v)?;
    }
    check_nonnegative("initial.mu_a", initial.mu_a)?;
    check_positive("initial.mu_b", initial.mu_b)?;
    check_positive("initial_energy", initial_energy)?;
    let n = measured.len();
    let y = DVector::from_column_slice(measured);
    let model = |th: &[f64]| rod_model_bins(th, grid, n);
    let cost = |th: &[f64]| -> f64 {
        let m = model(th);
        measured
            .iter()
            .zip(&m)
            .map(|(a, b)| (a - b) * (a - b))
            .sum()
    };
    let project = |th: &mut [f64]| {
        th[0] = th[0].max(0.0);
        th[1] = th[1].max(1e-9);
    };
    let mut th = vec![initial.mu_a, initial.mu_b, initial_energy];
    let mut c = cost(&th);
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < 200 {
        iterations += 1;
        // Steps small against the parameters, and kept inside μa ≥ 0 by one-sided room.
        let steps = [
            1e-6 * th[0].max(1e-3 * th[1]),
            1e-6 * th[1],
            1e-6 * th[2].abs().max(1e-12),
        ];
        let mut probe = th.clone();
        probe[0] = probe[0].max(steps[0]);
        let j = jacobian(&model, &probe, Some(&steps))?;
        let r = &y - DVector::from_vec(model(&th));
        let jtj = j.transpose() * &j;
        let g = j.transpose() * r;
        let mut improved = false;
        let mut rel = 1.0;
        for _ in 0..30 {
            let mut a = jtj.clone();
            for d in 0..3 {
                a[(d, d)] += lambda * jtj[(d, d)].max(1e-300);
            }
            let Some(ch) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = ch.solve(&g);
            let mut trial: Vec<f64> = th.iter().zip(step.iter()).map(|(a, b)| a + b).collect();
            project(&mut trial);
            let ct = cost(&trial);
            if ct.is_finite() && ct <= c {
                rel = (c - ct) / c.max(f64::MIN_POSITIVE);
                th = trial;
                c = ct;
                lambda = (lambda / 10.0).max(1e-12);
                improved = true;
                break;
            }
            lambda *= 10.0;
        }
        if !improved || rel < 1e-15 {
            break;
        }
    }
    Ok(RodFit {
        model: RodModel {
            mu_a: th[0],
            mu_b: th[1],
        },
        energy: th[2],
        iterations,
        residual_rms: (c / n as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_kronrod_integrates_known_integrals() {
        // ∫_0^1 e^x dx = e − 1; ∫_0^π sin = 2; ∫_0^1 √x = 2/3 (endpoint singularity in the
        // derivative, needs adaptivity).
        let e = integrate(&|x: f64| x.exp(), 0.0, 1.0, 1e-15, 1e-14);
        assert!((e.value - (std::f64::consts::E - 1.0)).abs() < 1e-15);
        let s = integrate(&|x: f64| x.sin(), 0.0, std::f64::consts::PI, 1e-15, 1e-14);
        assert!((s.value - 2.0).abs() < 1e-14);
        let r = integrate(&|x: f64| x.sqrt(), 0.0, 1.0, 1e-13, 1e-13);
        assert!((r.value - 2.0 / 3.0).abs() <= r.abs_error.max(1e-13));
        assert!(r.abs_error < 1e-12);
    }
}
