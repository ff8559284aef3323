//! Velocity finding from multi-bounce echoes (the seed's "velocity finding" application):
//! estimate the velocity β of a receding mirror behind a partial front interface (a cavity)
//! from the time train of its returns, and from their wavelength shifts, with Cramér–Rao
//! bounds, using the first return only or the first k returns.
//!
//! **The world** ([`cavity_world`]): vacuum from −1 (light leaves there) to a static front
//! interface at 0 (reflectance R, transmittance 1 − R), and a perfect mirror starting at 1
//! and moving at β; a pulse at −1/2 sent right and an observer at −1/4 reading the returns.
//! The k-th return leaves the cavity after k round trips (REFERENCE.md §9): its time obeys
//! the recurrence r_{k+1} = 1 + (1 + β)(1 + r_k)/(1 − β) and its Doppler factor is D^k,
//! D = (1 − β)/(1 + β), so the k-th multiple carries about k times the first return's
//! sensitivity to β, in time and in wavelength.
//!
//! **Estimators.**
//! - *Time train*: the returns measured through the shared [`Sensor`] (Gaussian pulse,
//!   bins, Gaussian read noise) over a window that holds the first k returns; β is found by
//!   [`Matcher`] (grid, then Nelder–Mead) on μ(β) = `sensor.expected(render_motion(world(β)))`,
//!   with the Cramér–Rao bound of that window.
//! - *Spectral*: the wavelengths λ_j = λ₀/D^j of the first k returns, each measured with
//!   Gaussian error σ_λ, matched the same way (the model is the exact Doppler factor).
//!
//! [`precision_table`] gives both CRBs for k = 1, …, K: the seed's claim, quantified.

use crate::inverse::fisher::{crb_std, fisher_gaussian};
use crate::inverse::matching::{FnModel, Likelihood, MatchReport, Matcher, ParameterRange};
use crate::inverse::InverseError;
use crate::line::motion::{render_motion, MotionWorld};
use crate::line::{Emitter, Interface, Observer, WorldSpec};
use crate::scalar::{exact_to_f64, Exact};
use crate::sensor::{Bins, Envelope, Sampling, Sensor};
use crate::Budget;
use num_traits::{One, Zero};

/// The front interface and mirror positions and the observer of [`cavity_world`].
pub const OBSERVER: f64 = -0.25;

/// The cavity world with front reflectance `front` and mirror velocity `beta`.
pub fn cavity_world(front: &Exact, beta: &Exact) -> Result<MotionWorld, InverseError> {
    let half = Exact::new(1.into(), 2.into());
    let spec = WorldSpec::new("velocity cavity")
        .interface(Interface::virtual_at(-Exact::one()))
        .interface(Interface::partial(
            Exact::zero(),
            front.clone(),
            Exact::one() - front.clone(),
        ))
        .interface(Interface::partial(
            Exact::one(),
            Exact::one(),
            Exact::zero(),
        ))
        .emitter(Emitter::new(-half.clone(), Exact::zero(), Exact::one()))
        .observer(Observer::new(
            "o",
            -half.clone() * half,
            Exact::zero(),
            Exact::one(),
        ));
    MotionWorld::new(spec, vec![Exact::zero(), Exact::zero(), beta.clone()]).map_err(|e| {
        InverseError::Forward {
            what: "world",
            why: e.to_string(),
        }
    })
}

/// The times at which the observer sees the first `k` returns from the mirror, from the
/// recurrence (f64).
pub fn return_times(beta: f64, k: usize) -> Vec<f64> {
    let mut s = 0.5;
    let mut out = Vec::with_capacity(k);
    for _ in 0..k {
        let m = (1.0 + s) / (1.0 - beta);
        let r = 1.0 + (1.0 + beta) * m;
        out.push(r - OBSERVER);
        s = r;
    }
    out
}

/// The setup of a velocity estimate.
#[derive(Debug, Clone)]
pub struct VelocitySetup {
    /// The front interface's reflectance (exact; transmittance 1 − R).
    pub front: Exact,
    /// The Gaussian pulse σ (optical path length).
    pub pulse_sigma: Exact,
    /// The bin width.
    pub bin_width: Exact,
    /// The read-noise σ per bin.
    pub noise_sigma: f64,
    /// The emitted wavelength (nm) of the spectral estimator.
    pub wavelength: f64,
    /// The wavelength error σ_λ (nm) of each return's spectral measurement.
    pub wavelength_sigma: f64,
    /// The search range of β: (lo, hi, grid steps).
    pub beta_range: (f64, f64, usize),
}

impl VelocitySetup {
    /// The sensor whose bins hold the first `k` returns at β = `beta_nominal`: from 0 to
    /// halfway between return k and k + 1.
    pub fn sensor(&self, beta_nominal: f64, k: usize) -> Result<Sensor, InverseError> {
        let t = return_times(beta_nominal, k + 1);
        let end = 0.5 * (t[k - 1] + t[k]);
        let width = exact_to_f64(&self.bin_width);
        let count = (end / width).ceil() as usize;
        if count == 0 || count > 1_000_000 {
            return Err(InverseError::InvalidParameter {
                name: "bin_width",
                value: format!("{width}"),
                why: "must give between 1 and 10⁶ bins over the returns used",
            });
        }
        let bins = Bins::new(Exact::zero(), self.bin_width.clone(), count)
            .map_err(|e| forward("sensor", e))?;
        Sensor::new(
            Envelope::Gaussian {
                sigma: self.pulse_sigma.clone(),
            },
            Envelope::Dirac,
            Sampling::from(bins),
        )
        .map_err(|e| forward("sensor", e))
    }

    /// The expected measurement of the first `k` returns at β through `sensor`.
    pub fn expected(&self, sensor: &Sensor, beta: f64) -> Result<Vec<f64>, InverseError> {
        let b = Exact::from_float(beta).ok_or(InverseError::InvalidParameter {
            name: "beta",
            value: format!("{beta}"),
            why: "must be finite",
        })?;
        let world = cavity_world(&self.front, &b)?;
        let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon()))
            .map_err(|e| forward("render", e))?;
        Ok(sensor
            .expected(&r.render.tprfs[0])
            .map_err(|e| forward("sensor", e))?
            .values)
    }

    /// The wavelengths of the first `k` returns at β: λ₀/D^j.
    pub fn wavelengths(&self, beta: f64, k: usize) -> Vec<f64> {
        let d = (1.0 - beta) / (1.0 + beta);
        (1..=k)
            .map(|j| self.wavelength / d.powi(j as i32))
            .collect()
    }

    fn range(&self) -> Result<ParameterRange, InverseError> {
        ParameterRange::new(
            "beta",
            self.beta_range.0,
            self.beta_range.1,
            self.beta_range.2,
        )
    }

    /// β from a time-train measurement of the first `k` returns (binned by `sensor`).
    pub fn estimate_time(
        &self,
        sensor: &Sensor,
        measured: &[f64],
    ) -> Result<MatchReport, InverseError> {
        let model = FnModel::new(vec!["beta"], sensor.sampling().len(), |th: &[f64]| {
            self.expected(sensor, th[0])
        });
        let mut m = Matcher::new(
            model,
            Likelihood::Gaussian {
                sigma: self.noise_sigma,
            },
            vec![self.range()?],
        )?;
        m.profile_points = 0;
        m.solve(measured)
    }

    /// β from the measured wavelengths of the first returns.
    pub fn estimate_spectral(&self, measured: &[f64]) -> Result<MatchReport, InverseError> {
        let k = measured.len();
        let model = FnModel::new(vec!["beta"], k, |th: &[f64]| Ok(self.wavelengths(th[0], k)));
        let mut m = Matcher::new(
            model,
            Likelihood::Gaussian {
                sigma: self.wavelength_sigma,
            },
            vec![self.range()?],
        )?;
        m.profile_points = 0;
        m.solve(measured)
    }

    /// The Cramér–Rao standard deviation of β from the time train of the first `k` returns.
    pub fn crb_time(&self, beta: f64, k: usize) -> Result<f64, InverseError> {
        let sensor = self.sensor(beta, k)?;
        let model = |th: &[f64]| self.expected(&sensor, th[0]).unwrap_or_default();
        let f = fisher_gaussian(&model, &[beta], self.noise_sigma, Some(&[1e-5]))?;
        Ok(crb_std(&f)?[0])
    }

    /// The Cramér–Rao standard deviation of β from the wavelengths of the first `k` returns.
    pub fn crb_spectral(&self, beta: f64, k: usize) -> Result<f64, InverseError> {
        let model = |th: &[f64]| self.wavelengths(th[0], k);
        let f = fisher_gaussian(&model, &[beta], self.wavelength_sigma, Some(&[1e-6]))?;
        Ok(crb_std(&f)?[0])
    }
}

fn forward(what: &'static str, e: impl std::fmt::Display) -> InverseError {
    InverseError::Forward {
        what,
        why: e.to_string(),
    }
}

/// One row of [`precision_table`].
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PrecisionRow {
    /// Returns used (1 = the first return only).
    pub returns: usize,
    /// The CRB standard deviation of β from the time train.
    pub crb_time: f64,
    /// The CRB standard deviation of β from the returns' wavelengths.
    pub crb_spectral: f64,
}

/// The CRBs of β for the first 1, 2, …, `max_returns` returns at β = `beta`.
pub fn precision_table(
    setup: &VelocitySetup,
    beta: f64,
    max_returns: usize,
) -> Result<Vec<PrecisionRow>, InverseError> {
    (1..=max_returns)
        .map(|k| {
            Ok(PrecisionRow {
                returns: k,
                crb_time: setup.crb_time(beta, k)?,
                crb_spectral: setup.crb_spectral(beta, k)?,
            })
        })
        .collect()
}
