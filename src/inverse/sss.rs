//! Subsurface scattering in 1D: the rod model as a continuous term of the sensor model, its
//! microgeometry through the real engine, and the estimation of (μa, μb) by matching.
//!
//! # The continuous term
//!
//! [`RodTerm`] is E·R(t − t0), the rod's reflected flux ([`RodModel::value`]) of a pulse of
//! energy E entering at t0. A [`Sensor`] with kernel K (pulse ∗ detector response, cumulative
//! F) and windows [a, b) sees
//!
//! m = E ∫_0^∞ R(s) [F(b − t0 − s) − F(a − t0 − s)] ds   (+ ambient·(b − a)),
//!
//! [`RodTerm::expected`]. For a Dirac kernel this is E ∫_{a−t0}^{b−t0} R ([`RodModel::integral`]);
//! otherwise the integrand is supported on s ∈ [a − t0 − hi, b − t0 − lo] (K's support
//! [lo, hi], with the sensor's own Gaussian/exponential cut-offs, so the result is the same
//! truncated kernel the sensor applies to impulses), is split at the kinks a − t0 − {lo, hi},
//! b − t0 − {lo, hi} and s = 0 (breakpoints of one adaptive Gauss–Kronrod integration,
//! [`crate::numerics::quadrature::Quadrature`]) to a relative 1e−10 (absolute 1e−14·E). The
//! stated error bound [`Binned::abs_error`] is the sum of the quadrature error estimates
//! (GK15 vs G7, an estimate, not a proof); a window whose quadrature does not meet the
//! tolerance within its panel budget is an error.
//!
//! # Microgeometry through the engine
//!
//! [`microgeometry_world`] is the rod's equivalent stack (see [`crate::inverse::rod`];
//! coefficients from [`RodModel::slab`]) as a real [`World`]: N partial reflectors at
//! x = k·dx with R = 1 − e^{−μb dx}, T = 1 − R, and cells of transmittance a = e^{−μa dx};
//! dx = 1/m is an exact rational, and R and a are the exact rationals equal to the binary
//! values of the `f64`s ([`exact_fraction`]). The shared [`probe_world`] (emitter at −1/2,
//! observer at −1/4) gives the delay t0 = 3/4. The engine's train,
//! binned by a Dirac sensor, converges to the binned rod at first order in dx
//! ([`microgeometry_error`]).
//!
//! # Estimation
//!
//! [`SssSetup::matcher`] matches θ = (μa, μb) of a single-pixel measurement (known energy E,
//! Gaussian read noise σ_n) against [`RodTerm::expected`] on a grid, then Nelder–Mead, with the
//! CRB from the Fisher information.

use crate::inverse::matching::{FnModel, Likelihood, Matcher, ModelFn, ParameterRange};
use crate::inverse::probe::{exact_fraction, probe_world, PROBE_DELAY};
use crate::inverse::rod::RodModel;
use crate::inverse::{check_finite, check_nonnegative, check_positive, InverseError};
use crate::line::world::{Interface, Medium, World};
use crate::numerics::quadrature::Quadrature;
use crate::response::{
    Breakpoint, BreakpointKind, Continuous, ContinuousError, ContinuousTerm, Estimate,
};
use crate::scalar::{exact_to_f64, Exact};
use crate::sensor::{Kernel, Sensor};
use crate::transport::Budget;
use num_bigint::BigInt;
use num_traits::One;

/// The delay t0 = 3/4 of the microgeometry world (emitter at −1/2, observer at −1/4, rod
/// surface at 0).
pub const MICRO_DELAY: f64 = PROBE_DELAY;

/// Binned values with an error bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Binned {
    /// The value per window.
    pub values: Vec<f64>,
    /// The summed error estimate over all windows.
    pub abs_error: f64,
}

/// The continuous transient term E·R(t − t0) of a rod (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RodTerm {
    /// The rod.
    pub rod: RodModel,
    /// The pulse energy E (≥ 0).
    pub energy: f64,
    /// The delay t0 at which the pulse enters the rod as seen by the sensor.
    pub delay: f64,
}

impl RodTerm {
    /// The sensor's noise-free expectation of this term (module docs), ambient included.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{rod::RodModel, sss::RodTerm};
    /// use tprf::sensor::{Envelope, Sensor};
    /// let term = RodTerm { rod: RodModel::new(0.5, 1.0)?, energy: 2.0, delay: 0.0 };
    /// let sensor = Sensor::new("gaussian:0.1".parse()?, Envelope::Dirac, "-1,0.5,400".parse::<tprf::sensor::Bins>()?.into())?;
    /// let b = term.expected(&sensor)?;
    /// // The bins cover [−1, 199): the total is E·R∞ up to the tail beyond 199.
    /// let total: f64 = b.values.iter().sum();
    /// assert!((total - 2.0 * term.rod.r_infinity()).abs() < 1e-9);
    /// assert!(b.abs_error < 1e-9);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn expected(&self, sensor: &Sensor) -> Result<Binned, InverseError> {
        self.check()?;
        let kernel = sensor.kernel();
        let windows = sensor.sampling().windows_f64();
        let ambient = exact_to_f64(sensor.ambient());
        let mut values = Vec::with_capacity(windows.len());
        let mut abs_error = 0.0;
        for &(a, b) in &windows {
            let (v, e) = self.window_mass(kernel, a, b)?;
            values.push(v + ambient * (b - a));
            abs_error += e;
        }
        Ok(Binned { values, abs_error })
    }

    /// E ∫_0^∞ R(s) [F(b − t0 − s) − F(a − t0 − s)] ds and its error estimate (module docs).
    fn window_mass(&self, kernel: &Kernel, a: f64, b: f64) -> Result<(f64, f64), InverseError> {
        let (lo, hi) = kernel.support();
        let abs_tol = 1e-14 * self.energy.max(f64::MIN_POSITIVE);
        let (a0, b0) = (a - self.delay, b - self.delay);
        let (v, e) = if kernel.is_dirac() {
            if b0 <= 0.0 {
                (0.0, 0.0)
            } else {
                let i = self.rod.integral(a0.max(0.0), b0)?;
                (i.value, i.abs_error)
            }
        } else {
            let (s_lo, s_hi) = ((a0 - hi).max(0.0), b0 - lo);
            if s_hi <= s_lo {
                (0.0, 0.0)
            } else {
                let f = |s: f64| self.rod.value(s) * (kernel.cdf(b0 - s) - kernel.cdf(a0 - s));
                let i = Quadrature::new(abs_tol, 1e-10)?
                    .with_breakpoints([a0 - lo, a0 - hi, b0 - hi])
                    .integrate(f, s_lo, s_hi)?
                    .require_converged()?;
                (i.value, i.abs_error)
            }
        };
        Ok((self.energy * v, self.energy * e))
    }

    /// This term as a continuous part of a response (all backscattering orders summed, so
    /// its bounce count is `None`), to be measured together with Dirac terms and ambient
    /// light by one [`Sensor::measure`], whose noise then follows the whole mean.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{rod::RodModel, sss::RodTerm};
    /// use tprf::response::WithContinuous;
    /// use tprf::sensor::{Envelope, Sensor};
    /// let term = RodTerm { rod: RodModel::new(0.5, 1.0)?, energy: 2.0, delay: 0.0 };
    /// let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,0.5,400".parse::<tprf::sensor::Bins>()?.into())?;
    /// let parts = [term.continuous()?];
    /// let m = sensor.measure(&WithContinuous(&tprf::ImpulseTrain::<f64>::empty(), &parts), 1)?;
    /// assert_eq!(m.expected, term.expected(&sensor)?.values);
    /// assert!(m.expected_error.is_some());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn continuous(self) -> Result<Continuous, InverseError> {
        self.check()?;
        Ok(Continuous::new(None, self))
    }

    fn check(&self) -> Result<(), InverseError> {
        check_finite("delay", self.delay)?;
        if !(self.energy.is_finite() && self.energy >= 0.0) {
            return Err(InverseError::InvalidParameter {
                name: "energy",
                value: self.energy.to_string(),
                why: "it must be finite and ≥ 0",
            });
        }
        Ok(())
    }
}

impl ContinuousTerm for RodTerm {
    fn kind(&self) -> &'static str {
        "rod"
    }

    /// E·R∞, the Kubelka–Munk reflectance (closed form).
    fn mass(&self) -> Result<Estimate, ContinuousError> {
        Ok(Estimate::exact(self.energy * self.rod.r_infinity()))
    }

    fn support(&self) -> (f64, f64) {
        (self.delay, f64::INFINITY)
    }

    /// The density jumps from 0 to E·μb/2 when the pulse enters the rod.
    fn breakpoints(&self) -> Vec<Breakpoint> {
        vec![Breakpoint {
            time: self.delay,
            kind: BreakpointKind::Onset,
        }]
    }

    fn density(&self, t: f64) -> f64 {
        self.energy * self.rod.value(t - self.delay)
    }

    fn mass_in(&self, kernel: &Kernel, window: (f64, f64)) -> Result<Estimate, ContinuousError> {
        let (value, error) =
            self.window_mass(kernel, window.0, window.1)
                .map_err(|e| ContinuousError {
                    kind: "rod",
                    message: e.to_string(),
                })?;
        Ok(Estimate { value, error })
    }

    fn parameters(&self) -> serde_json::Value {
        serde_json::json!({
            "mu_a": self.rod.mu_a,
            "mu_b": self.rod.mu_b,
            "energy": self.energy,
            "delay": self.delay,
        })
    }
}

/// The rod's microgeometry as a real world (module docs): `interfaces` partial reflectors at
/// x = k/m, a boundary at −1, emitter at −1/2, observer at −1/4.
pub fn microgeometry_world(
    rod: &RodModel,
    m: u32,
    interfaces: usize,
) -> Result<World, InverseError> {
    if m == 0 || interfaces == 0 {
        return Err(InverseError::InvalidParameter {
            name: if m == 0 { "m" } else { "interfaces" },
            value: "0".into(),
            why: "dx = 1/m needs m ≥ 1, and a stack at least one interface",
        });
    }
    let (r, a) = rod.slab(1.0 / m as f64)?;
    let r = exact_fraction("reflectance", r)?;
    let a = exact_fraction("transmittance", a)?;
    let stack = (0..interfaces)
        .map(|k| {
            let x = Exact::new(BigInt::from(k), BigInt::from(m));
            Interface::partial(x, r.clone(), Exact::one() - r.clone())
        })
        .collect();
    let media = vec![
        Medium {
            index: Exact::one(),
            transmittance: a,
        };
        interfaces - 1
    ];
    probe_world("rod microgeometry", "surface", stack, media)?
        .build()
        .map_err(|e| InverseError::Forward {
            what: "world",
            why: e.to_string(),
        })
}

/// The engine's microgeometry response of spacing dx = 1/m up to time `horizon` after the
/// delay t0: the weights arriving at t0 + 2i·dx, i = 0, 1, … (index i), from
/// [`render::<f64>`](crate::line::render) with enough interfaces that the stack is semi-infinite
/// before the horizon.
pub fn microgeometry_render(
    rod: &RodModel,
    m: u32,
    horizon: f64,
) -> Result<Vec<f64>, InverseError> {
    check_positive("horizon", horizon)?;
    let dx = 1.0 / m.max(1) as f64;
    let n = (horizon / (2.0 * dx)).floor() as usize + 1;
    let world = microgeometry_world(rod, m, n)?;
    let h = Exact::from_float(MICRO_DELAY + horizon).ok_or(InverseError::InvalidParameter {
        name: "horizon",
        value: horizon.to_string(),
        why: "the delay plus the horizon must be a finite number",
    })?;
    let r = crate::line::render::<f64>(
        &world,
        &Budget::new().with_horizon(h).with_max_events(u64::MAX),
    )
    .map_err(|e| InverseError::Forward {
        what: "render",
        why: e.to_string(),
    })?;
    let mut out = vec![0.0; n];
    for t in r.tprfs[0].terms.train().to_f64().terms() {
        let i = ((t.time - MICRO_DELAY) / (2.0 * dx)).round();
        if i >= 0.0 && (i as usize) < n {
            out[i as usize] += t.weight;
        }
    }
    Ok(out)
}

/// The L1 distance Σ_k |M_k − ∫_{bin k} R| between the engine's microgeometry response of
/// spacing 1/m, accumulated in bins of width `bin` (a multiple of 2/m), and the rod binned the
/// same way, over [0, `horizon`). First order: it halves when dx halves.
pub fn microgeometry_error(
    rod: &RodModel,
    m: u32,
    bin: f64,
    horizon: f64,
) -> Result<f64, InverseError> {
    let w = microgeometry_render(rod, m, horizon)?;
    let dx = 1.0 / m as f64;
    let per = (bin / (2.0 * dx)).round() as usize;
    if per == 0 || ((per as f64) * 2.0 * dx - bin).abs() > 1e-9 * bin {
        return Err(InverseError::InvalidParameter {
            name: "bin",
            value: bin.to_string(),
            why: "the bin width must be a whole multiple of the round-trip spacing 2/m",
        });
    }
    let bins = (horizon / bin).floor() as usize;
    let mut err = 0.0;
    for k in 0..bins {
        let mk: f64 = w[k * per..(k + 1) * per].iter().sum();
        let rk = rod.integral(k as f64 * bin, (k + 1) as f64 * bin)?.value;
        err += (mk - rk).abs();
    }
    Ok(err)
}

/// A single-pixel subsurface-scattering measurement setup.
#[derive(Debug, Clone)]
pub struct SssSetup {
    /// The sensor (pulse, response, bins; noise is ignored by the model).
    pub sensor: Sensor,
    /// The known pulse energy E.
    pub energy: f64,
    /// The known delay t0.
    pub delay: f64,
    /// The read-noise standard deviation σ_n (> 0).
    pub noise_sigma: f64,
    /// The μa search range and grid steps.
    pub mu_a: (f64, f64, usize),
    /// The μb search range and grid steps.
    pub mu_b: (f64, f64, usize),
}

/// The largest coefficient (μa or μb, per unit optical path length) a search range may
/// reach: a rod whose light decays within 10⁻⁶ of a unit is outside any sensor's reach.
pub const MAX_MU: f64 = 1e6;

impl SssSetup {
    /// Checks the setup against physics: a delay finite and ≥ 0, σ_n finite and > 0, and
    /// μ ranges with 0 ≤ lo < hi ≤ [`MAX_MU`] and at least 2 grid steps.
    ///
    /// ```
    /// use tprf::inverse::sss::SssSetup;
    /// use tprf::sensor::{Envelope, Sensor};
    /// let sensor = Sensor::new("gaussian:0.05".parse()?, Envelope::Dirac, "0,0.1,60".parse::<tprf::sensor::Bins>()?.into())?;
    /// let mut s = SssSetup { sensor, energy: 1.0, delay: 0.5, noise_sigma: 1e-4,
    ///                        mu_a: (0.0, 1.0, 6), mu_b: (0.5, 4.0, 8) };
    /// assert!(s.check().is_ok());
    /// s.mu_a = (-1.0, 1.0, 6);
    /// assert!(s.check().unwrap_err().to_string().contains("mu_a"));
    /// s.mu_a = (0.0, 1e300, 6);
    /// assert!(s.check().is_err());
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn check(&self) -> Result<(), InverseError> {
        check_nonnegative("delay", self.delay)?;
        check_positive("noise_sigma", self.noise_sigma)?;
        for (name, (lo, hi, _)) in [("mu_a", self.mu_a), ("mu_b", self.mu_b)] {
            if !(lo >= 0.0 && lo < hi && hi <= MAX_MU) {
                return Err(InverseError::InvalidParameter {
                    name,
                    value: crate::scalar::shorten(&format!("{lo},{hi}")),
                    why: "a search range of an attenuation coefficient must have 0 ≤ lo < hi ≤ 10⁶",
                });
            }
        }
        Ok(())
    }
}

/// The forward model of [`SssSetup::matcher`].
pub type SssModel = FnModel<ModelFn>;

impl SssSetup {
    /// The matcher over θ = (mu_a, mu_b) (module docs).
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{rod::RodModel, sss::{RodTerm, SssSetup}};
    /// use tprf::sensor::{Envelope, Sensor};
    /// let sensor = Sensor::new("gaussian:0.05".parse()?, Envelope::Dirac, "0,0.1,60".parse::<tprf::sensor::Bins>()?.into())?;
    /// let truth = RodTerm { rod: RodModel::new(0.3, 2.0)?, energy: 1.0, delay: 0.5 };
    /// let y = truth.expected(&sensor)?.values;
    /// let setup = SssSetup { sensor, energy: 1.0, delay: 0.5, noise_sigma: 1e-4,
    ///                        mu_a: (0.0, 1.0, 6), mu_b: (0.5, 4.0, 8) };
    /// let r = setup.matcher()?.solve(&y)?;
    /// assert!((r.estimate[0] - 0.3).abs() < 1e-4 && (r.estimate[1] - 2.0).abs() < 1e-4);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn matcher(&self) -> Result<Matcher<SssModel>, InverseError> {
        self.check()?;
        check_positive("energy", self.energy)?;
        let (sensor, energy, delay) = (self.sensor.clone(), self.energy, self.delay);
        let n = sensor.sampling().len();
        let f: ModelFn = Box::new(move |th: &[f64]| {
            let rod = RodModel::new(th[0], th[1])?;
            Ok(RodTerm { rod, energy, delay }.expected(&sensor)?.values)
        });
        Matcher::new(
            FnModel::new(vec!["mu_a", "mu_b"], n, f),
            Likelihood::Gaussian {
                sigma: self.noise_sigma,
            },
            vec![
                ParameterRange::new("mu_a", self.mu_a.0, self.mu_a.1, self.mu_a.2)?,
                ParameterRange::new("mu_b", self.mu_b.0, self.mu_b.1, self.mu_b.2)?,
            ],
        )
    }

    /// The matcher over θ = (mu_a, mu_b, energy) when the pulse energy is not known: the
    /// model is E·[`RodTerm::expected`] (ambient excluded from the factor E), with E searched
    /// over `energy` = (lo, hi, steps); [`SssSetup::energy`] is not used.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::{rod::RodModel, sss::{RodTerm, SssSetup}};
    /// use tprf::sensor::{Envelope, Sensor};
    /// let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,0.2,60".parse::<tprf::sensor::Bins>()?.into())?;
    /// let truth = RodTerm { rod: RodModel::new(0.3, 2.0)?, energy: 5.0, delay: 0.0 };
    /// let y = truth.expected(&sensor)?.values;
    /// let setup = SssSetup { sensor, energy: 1.0, delay: 0.0, noise_sigma: 1e-3,
    ///                        mu_a: (0.0, 1.0, 5), mu_b: (0.5, 4.0, 5) };
    /// let r = setup.matcher_with_energy((1.0, 10.0, 5))?.solve(&y)?;
    /// assert!((r.estimate[0] - 0.3).abs() < 1e-4 && (r.estimate[1] - 2.0).abs() < 1e-4);
    /// assert!((r.estimate[2] - 5.0).abs() < 1e-3);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn matcher_with_energy(
        &self,
        energy: (f64, f64, usize),
    ) -> Result<Matcher<SssModel>, InverseError> {
        self.check()?;
        let (sensor, delay) = (self.sensor.clone(), self.delay);
        let n = sensor.sampling().len();
        let f: ModelFn = Box::new(move |th: &[f64]| {
            let rod = RodModel::new(th[0], th[1])?;
            Ok(RodTerm {
                rod,
                energy: th[2],
                delay,
            }
            .expected(&sensor)?
            .values)
        });
        Matcher::new(
            FnModel::new(vec!["mu_a", "mu_b", "energy"], n, f),
            Likelihood::Gaussian {
                sigma: self.noise_sigma,
            },
            vec![
                ParameterRange::new("mu_a", self.mu_a.0, self.mu_a.1, self.mu_a.2)?,
                ParameterRange::new("mu_b", self.mu_b.0, self.mu_b.1, self.mu_b.2)?,
                ParameterRange::new("energy", energy.0, energy.1, energy.2)?,
            ],
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sensor::Envelope;

    #[test]
    fn engine_microgeometry_equals_the_stack_recursion() {
        // Two independent computations of the same stack: the transport engine and the
        // power-series recursion of peel.rs (the same f64 coefficients).
        let rod = RodModel::new(0.4, 1.5).unwrap();
        let m = 20;
        let engine = microgeometry_render(&rod, m, 2.0).unwrap();
        let series = rod.microgeometry_response(1.0 / m as f64, 2.0).unwrap();
        assert_eq!(engine.len(), series.len());
        for (i, (a, b)) in engine.iter().zip(&series).enumerate() {
            assert!((a - b).abs() < 1e-14, "impulse {i}: {a} vs {b}");
        }
    }

    #[test]
    fn dirac_and_box_binning_agree_with_direct_integrals() {
        let term = RodTerm {
            rod: RodModel::new(0.2, 1.0).unwrap(),
            energy: 3.0,
            delay: 0.25,
        };
        let bins: crate::sensor::Bins = "0,0.5,10".parse().unwrap();
        let dirac = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
        let d = term.expected(&dirac).unwrap();
        // Bin 0 = 3·∫_0^{0.25} R; bin 1 = 3·∫_{0.25}^{0.75} R.
        let i0 = term.rod.integral(0.0, 0.25).unwrap().value;
        let i1 = term.rod.integral(0.25, 0.75).unwrap().value;
        assert!((d.values[0] - 3.0 * i0).abs() < 1e-14);
        assert!((d.values[1] - 3.0 * i1).abs() < 1e-14);
        // A box pulse of width 1/2 preserves energy: the bins' total equals the Dirac total
        // up to what the box moves past the last edge: 3∫_{4.25}^{4.75} R(s)(1 − F(4.75 − s)) ds
        // ≤ 3·0.5·R(4.25), R being decreasing.
        let boxed = Sensor::new("box:1/2".parse().unwrap(), Envelope::Dirac, bins.into()).unwrap();
        let b = term.expected(&boxed).unwrap();
        let (tb, td): (f64, f64) = (b.values.iter().sum(), d.values.iter().sum());
        assert!(tb < td && td - tb < 1.5 * term.rod.value(4.25), "{tb} {td}");
        assert!(b.abs_error < 1e-9);
    }
}
