//! 1D subsurface scattering: the rod model (REFERENCE §4).
//!
//! A semi-infinite rod x ≥ 0 scatters light backwards with coefficient μb and absorbs it
//! with coefficient μa (forward scattering has no effect in 1D). A unit pulse enters at
//! x = 0, t = 0 (c = 1). The energy flux leaving the rod at x = 0 is the continuous transient
//! "volume term"
//!
//! R(t) = e^{−(μa+μb)t} · I1(μb t) / t,   t > 0,   with R(0⁺) = μb/2,
//!
//! where I1 is the modified Bessel function of the first kind
//! ([`crate::numerics::special::bessel_i1`]). Its Laplace transform ∫ e^{−pt} I1(bt)/t dt = (p − √(p² − b²))/b at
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

use crate::inverse::peel::{forward_f64, Stack, StackInterface, StackLayer};
use crate::inverse::{check_nonnegative, check_positive, InverseError};
use crate::numerics::quadrature::{integrate, Integral};
use crate::numerics::special::{bessel_i1_over_x, bessel_i1_scaled, I1_SERIES_LIMIT};
use crate::sensor::Bins;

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
        if x < I1_SERIES_LIMIT {
            self.mu_b * (-(self.mu_a + self.mu_b) * t).exp() * bessel_i1_over_x(x)
        } else if t.is_infinite() {
            0.0
        } else {
            (-self.mu_a * t).exp() * bessel_i1_scaled(x) / t
        }
    }

    /// ∫ R(t) dt over [a, b) (`b` may be +∞), to a relative 1e−13 (absolute 1e−15), with an
    /// error estimate ([`crate::numerics::quadrature`]). Errors on NaN, a negative start, or
    /// an empty or inverted range, and when the quadrature does not meet that tolerance
    /// within its panel budget.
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
            return Ok(integrate(f, a, b, abs_tol, rel_tol)?.require_converged()?);
        }
        // Split at T; map [T, ∞) by t = 1/v²: ∫_T^∞ R dt = ∫_0^{1/√T} 2 R(1/v²)/v³ dv, whose
        // integrand tends to 2/√(2πμb)·e^{−μa/v²} as v → 0: smooth and bounded.
        let split = a.max(1.0 / self.mu_b).max(1e-300);
        let head = if split > a {
            integrate(f, a, split, abs_tol, rel_tol)?.require_converged()?
        } else {
            Integral::zero()
        };
        let g = |v: f64| {
            if v <= 0.0 {
                return 0.0;
            }
            let t = 1.0 / (v * v);
            2.0 * self.value(t) / (v * v * v)
        };
        let tail = integrate(g, 0.0, 1.0 / split.sqrt(), abs_tol, rel_tol)?.require_converged()?;
        Ok(head.plus(tail))
    }

    /// The coefficients of one slab of thickness `dx` of the microgeometry (module docs):
    /// (R, a) = (1 − e^{−μb dx}, e^{−μa dx}), the probability of at least one backscatter in
    /// the slab and its one-way transmittance. Every microgeometry (the stack here, the
    /// engine's world in [`crate::inverse::sss::microgeometry_world`]) is built from these.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::rod::RodModel;
    /// let (r, a) = RodModel::new(0.5, 2.0).unwrap().slab(0.1).unwrap();
    /// assert!((r - (1.0 - (-0.2f64).exp())).abs() < 1e-16 && (a - (-0.05f64).exp()).abs() < 1e-16);
    /// ```
    pub fn slab(&self, dx: f64) -> Result<(f64, f64), InverseError> {
        check_positive("dx", dx)?;
        Ok((-(-self.mu_b * dx).exp_m1(), (-self.mu_a * dx).exp()))
    }

    /// The equivalent microgeometry stack with spacing `dx` and `interfaces` interfaces
    /// (module docs): R = 1 − e^{−μb dx}, T = 1 − R, a = e^{−μa dx} ([`RodModel::slab`]),
    /// delay 2·dx, origin 0.
    pub fn microgeometry(&self, dx: f64, interfaces: usize) -> Result<Stack<f64>, InverseError> {
        check_positive("dx", dx)?;
        if interfaces == 0 {
            return Err(InverseError::InvalidParameter {
                name: "interfaces",
                value: "0".into(),
                why: "a stack needs at least one interface",
            });
        }
        let (r, a) = self.slab(dx)?;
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
        let (r, _) = self.slab(dx)?;
        // a² directly (not a·a) for accuracy.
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
    /// The binned response: entry i is ∫ R over bin i of `bins` (the part at t ≥ 0), the
    /// noise-free measurement of a unit pulse with an ideal box sensor.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::rod::RodModel;
    /// use tprf::sensor::Bins;
    /// let rod = RodModel::new(0.5, 1.0).unwrap();
    /// let bins = rod.binned(&"-1,0.5,400".parse::<Bins>().unwrap()).unwrap();
    /// assert_eq!(bins[0], 0.0); // [−1, −0.5) is before the pulse
    /// let total: f64 = bins.iter().sum();
    /// assert!((total - rod.r_infinity()).abs() < 1e-9); // the bins cover [−1, 199)
    /// ```
    pub fn binned(&self, bins: &Bins) -> Result<Vec<f64>, InverseError> {
        bins.windows_f64()
            .into_iter()
            .map(|(lo, hi)| {
                if hi <= 0.0 {
                    Ok(0.0)
                } else {
                    Ok(self.integral(lo.max(0.0), hi)?.value)
                }
            })
            .collect()
    }
}
