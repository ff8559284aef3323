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
//!   bins, Gaussian read noise) over a window that holds the first k returns, each return's
//!   pulse stretched by 1/D^k (the Doppler duration scaling; [`crate::line::motion::MotionRender::measure`]);
//!   β is found by [`Matcher`] (grid, then Nelder–Mead) on μ(β), the expected measurement of
//!   `render_motion(world(β))`, with the Cramér–Rao bound of that window.
//! - *Spectral*: the wavelengths λ_j = λ₀/D^j of the first k returns, each measured with
//!   Gaussian error σ_λ, matched the same way (the model is the exact Doppler factor).
//!
//! [`precision_table`] gives both CRBs for k = 1, …, K: the seed's claim, quantified.

use crate::inverse::fisher::{crb_std, fisher_gaussian};
use crate::inverse::matching::{FnModel, Likelihood, MatchReport, Matcher, ParameterRange};
use crate::inverse::InverseError;
use crate::line::motion::{render_motion, MotionWorld, MotionWorldSpec, Velocity};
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
    /// The sensor whose bins hold the first `k` returns at β = `beta_nominal` and nothing of
    /// the later ones: from 0 to the first bin edge at or after the end of return k's kernel
    /// support ([`window_bins`]); an error when return k + 1's kernel starts before that edge
    /// (the returns overlap and the first k cannot be measured alone).
    pub fn sensor(&self, beta_nominal: f64, k: usize) -> Result<Sensor, InverseError> {
        if k == 0 {
            return Err(InverseError::InvalidParameter {
                name: "returns",
                value: "0".into(),
                why: "must be at least 1",
            });
        }
        let t = return_times(beta_nominal, k + 1);
        let d = Exact::from_float((1.0 - beta_nominal) / (1.0 + beta_nominal)).ok_or(
            InverseError::InvalidParameter {
                name: "beta",
                value: format!("{beta_nominal}"),
                why: "must be finite with |β| < 1",
            },
        )?;
        let mut factor = Exact::one();
        let returns: Vec<(f64, Exact)> = t
            .iter()
            .map(|&time| {
                factor = factor.clone() * d.clone();
                (time, factor.clone())
            })
            .collect();
        let width = exact_to_f64(&self.bin_width);
        let pulse = Envelope::Gaussian {
            sigma: self.pulse_sigma.clone(),
        };
        let count = window_bins(&returns, k, &pulse, &Envelope::Dirac, 0.0, width, None)?;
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
        // Each return's pulse is stretched by 1/D (MotionRender::measure).
        Ok(r.measure(0, sensor, 0)
            .map_err(|e| forward("sensor", e))?
            .expected)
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

/// The number of bins (of `width` from `start`) of the window that holds the first `k` of
/// `returns` (β-dependent returns as (arrival time, Doppler factor D), sorted by time) and
/// nothing of the later ones, for a sensor with `pulse` and `response`.
///
/// **Derivation.** Return j reaches the bins only within t_j + [lo_j, hi_j], the support of
/// its kernel (the pulse stretched by 1/D_j, convolved with the response; Gaussians are cut
/// at ±8σ as everywhere in the sensor, leaving out a mass below 1.3·10⁻¹⁵). The window ends
/// at the first bin edge e_k ≥ t_k + hi_k. When return k + 1's kernel starts at or after e_k
/// (t_{k+1} + lo_{k+1} ≥ e_k, or after the last bin), the window's bins see exactly returns
/// 1, …, k, and since bins outside every support carry no signal (∂μ/∂β = 0 there) its
/// Fisher information is that of the first k returns, Σ_{j ≤ k} I_j for disjoint supports.
/// Otherwise the returns overlap and no window separates them: the error
/// [`InverseError::OverlappingReturns`] says where. `limit` (the bins available), when
/// given, caps the count; with fewer than k returns the window is all of them.
pub fn window_bins(
    returns: &[(f64, Exact)],
    k: usize,
    pulse: &Envelope,
    response: &Envelope,
    start: f64,
    width: f64,
    limit: Option<usize>,
) -> Result<usize, InverseError> {
    let support = |d: &Exact| -> Result<(f64, f64), InverseError> {
        let stretched = pulse
            .stretched(&(Exact::one() / d.clone()))
            .map_err(|e| forward("sensor", e))?;
        let one = Bins::new(Exact::zero(), Exact::one(), 1).map_err(|e| forward("sensor", e))?;
        let s = Sensor::new(stretched, response.clone(), Sampling::from(one))
            .map_err(|e| forward("sensor", e))?;
        Ok(s.kernel().support())
    };
    if !(width > 0.0 && width.is_finite()) {
        return Err(InverseError::InvalidParameter {
            name: "bin_width",
            value: format!("{width}"),
            why: "must be positive and finite",
        });
    }
    let bins_end = limit.map(|n| start + width * n as f64);
    let Some((t_k, d_k)) = k.checked_sub(1).and_then(|i| returns.get(i)) else {
        return Ok(limit.unwrap_or(0));
    };
    let (_, hi) = support(d_k)?;
    let steps = ((t_k + hi - start) / width).ceil().max(1.0);
    let edge = start + steps * width;
    if let Some((t_next, d_next)) = returns.get(k) {
        let (lo, _) = support(d_next)?;
        let next_start = t_next + lo;
        let seen_until = bins_end.map_or(edge, |b| b.min(edge));
        if next_start < seen_until {
            return Err(InverseError::OverlappingReturns {
                first: k,
                next: k + 1,
                time_first: *t_k,
                end: edge,
                time_next: *t_next,
                start: next_start,
            });
        }
    }
    let count = if steps > 1e9 {
        usize::MAX
    } else {
        steps as usize
    };
    Ok(match limit {
        Some(n) => count.min(n),
        None => count,
    })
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

/// A world whose interface `moving` moves at the unknown velocity β (every other interface
/// keeps the velocity its spec gives): the forward model of the estimators for any world
/// with moving interfaces, not only [`cavity_world`].
///
/// The time-train model is `render_motion(world(β))` measured through the sensor with each
/// term's pulse stretched by 1/D ([`crate::line::motion::MotionRender::measure`]); the
/// spectral model is the wavelengths λ₀/D of the observer's first k Doppler-shifted terms
/// (D ≠ 1) in time order.
#[derive(Debug, Clone)]
pub struct VelocityModel {
    spec: MotionWorldSpec,
    moving: usize,
    observer: usize,
}

impl VelocityModel {
    /// The model of `spec` with unknown velocity on interface `moving` (default: the one
    /// interface the spec gives a non-zero velocity), read by observer `observer`.
    ///
    /// Errors: an invalid world, no or several moving interfaces without `moving`, an index
    /// out of range.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::velocity::{cavity_world, VelocityModel};
    /// use tprf::line::motion::{MotionWorldSpec, Velocity};
    /// use tprf::parse_exact as q;
    /// let cavity = cavity_world(&q("9/10")?, &q("1/10")?).unwrap();
    /// let spec = MotionWorldSpec {
    ///     world: cavity.world().spec().clone(),
    ///     velocities: cavity.velocities().iter().cloned().map(Velocity).collect(),
    ///     emitted_wavelength: Some(q("500")?),
    /// };
    /// let model = VelocityModel::new(spec, None, 0).unwrap();
    /// assert_eq!((model.moving(), model.truth()), (2, 0.1));
    /// // The first two returns' wavelengths: 500/D and 500/D² with D = 0.9/1.1.
    /// let w = model.wavelengths(0.1, 2, 500.0, 20.0).unwrap();
    /// assert!((w[0] - 500.0 * 1.1 / 0.9).abs() < 1e-9 && (w[1] - 500.0 * (1.1f64 / 0.9).powi(2)).abs() < 1e-9);
    /// # Ok::<(), tprf::scalar::ParseRationalError>(())
    /// ```
    pub fn new(
        spec: MotionWorldSpec,
        moving: Option<usize>,
        observer: usize,
    ) -> Result<Self, InverseError> {
        let world = MotionWorld::from_spec(spec.clone()).map_err(|e| forward("world", e))?;
        let n = world.velocities().len();
        let moving = match moving {
            Some(i) if i < n => i,
            Some(i) => {
                return Err(InverseError::InvalidParameter {
                    name: "moving",
                    value: i.to_string(),
                    why: "is not an interface index of the world",
                })
            }
            None => {
                let m: Vec<usize> = (0..n)
                    .filter(|&i| !world.velocities()[i].is_zero())
                    .collect();
                match m.as_slice() {
                    [i] => *i,
                    _ => {
                        return Err(InverseError::InvalidParameter {
                            name: "moving",
                            value: format!("{} moving interfaces", m.len()),
                            why: "name the interface whose velocity is estimated (exactly one moves by default)",
                        })
                    }
                }
            }
        };
        if observer >= world.world().observers().len() {
            return Err(InverseError::InvalidParameter {
                name: "observer",
                value: observer.to_string(),
                why: "is not an observer index of the world",
            });
        }
        Ok(Self {
            spec,
            moving,
            observer,
        })
    }

    /// The interface whose velocity is estimated.
    pub fn moving(&self) -> usize {
        self.moving
    }

    /// The observer read.
    pub fn observer(&self) -> usize {
        self.observer
    }

    /// The velocity the spec itself gives the moving interface (a simulation's truth).
    pub fn truth(&self) -> f64 {
        let n = self.spec.world.interfaces.len();
        self.spec
            .velocities
            .get(self.moving)
            .filter(|_| self.spec.velocities.len() == n)
            .map_or(0.0, |v| exact_to_f64(&v.0))
    }

    /// The world with the moving interface at β.
    pub fn world(&self, beta: f64) -> Result<MotionWorld, InverseError> {
        let b = Exact::from_float(beta).ok_or(InverseError::InvalidParameter {
            name: "beta",
            value: format!("{beta}"),
            why: "must be finite",
        })?;
        let mut spec = self.spec.clone();
        let n = spec.world.interfaces.len();
        if spec.velocities.len() != n {
            spec.velocities = vec![Velocity(Exact::zero()); n];
        }
        spec.velocities[self.moving] = Velocity(b);
        MotionWorld::from_spec(spec).map_err(|e| forward("world", e))
    }

    /// The expected measurement at β through `sensor` (noise-free; pulses stretched by 1/D).
    pub fn expected(&self, sensor: &Sensor, beta: f64) -> Result<Vec<f64>, InverseError> {
        let world = self.world(beta)?;
        let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon()))
            .map_err(|e| forward("render", e))?;
        Ok(r.measure(self.observer, sensor, 0)
            .map_err(|e| forward("sensor", e))?
            .expected)
    }

    /// The wavelengths λ₀/D (nm, λ₀ = `emitted`) of the observer's first `k` terms with
    /// D ≠ 1, in time order, up to the time `horizon`. Errors when fewer arrive.
    pub fn wavelengths(
        &self,
        beta: f64,
        k: usize,
        emitted: f64,
        horizon: f64,
    ) -> Result<Vec<f64>, InverseError> {
        let h = Exact::from_float(horizon).ok_or(InverseError::InvalidParameter {
            name: "horizon",
            value: format!("{horizon}"),
            why: "must be finite",
        })?;
        let r = render_motion::<f64>(&self.world(beta)?, &Budget::new().with_horizon(h))
            .map_err(|e| forward("render", e))?;
        let w: Vec<f64> = r.doppler[self.observer]
            .iter()
            .filter(|t| !t.doppler.is_one() && t.weight != 0.0)
            .take(k)
            .map(|t| emitted / exact_to_f64(&t.doppler))
            .collect();
        if w.len() < k {
            return Err(InverseError::InvalidParameter {
                name: "returns",
                value: k.to_string(),
                why: "more Doppler-shifted returns than reach the observer before the horizon",
            });
        }
        Ok(w)
    }
}

impl VelocitySetup {
    /// β from a time-train measurement (binned by `sensor`) of the world of `model`.
    pub fn estimate_time_in(
        &self,
        model: &VelocityModel,
        sensor: &Sensor,
        measured: &[f64],
    ) -> Result<MatchReport, InverseError> {
        let fm = FnModel::new(vec!["beta"], sensor.sampling().len(), |th: &[f64]| {
            model.expected(sensor, th[0])
        });
        let mut m = Matcher::new(
            fm,
            Likelihood::Gaussian {
                sigma: self.noise_sigma,
            },
            vec![self.range()?],
        )?;
        m.profile_points = 0;
        m.solve(measured)
    }

    /// β from the measured wavelengths of the first returns of the world of `model` (the
    /// model renders up to `horizon`).
    pub fn estimate_spectral_in(
        &self,
        model: &VelocityModel,
        measured: &[f64],
        horizon: f64,
    ) -> Result<MatchReport, InverseError> {
        let k = measured.len();
        let fm = FnModel::new(vec!["beta"], k, |th: &[f64]| {
            model.wavelengths(th[0], k, self.wavelength, horizon)
        });
        let mut m = Matcher::new(
            fm,
            Likelihood::Gaussian {
                sigma: self.wavelength_sigma,
            },
            vec![self.range()?],
        )?;
        m.profile_points = 0;
        m.solve(measured)
    }
}

impl VelocitySetup {
    /// The CRBs of β at `beta` in the world of `model` for the first 1, …, `max_returns`
    /// returns: the time-train CRB of `bins` cut off after return k's kernel
    /// ([`window_bins`]; at most the whole of `bins`), measured with
    /// `pulse` and `response`, and the spectral CRB of the first k returns' wavelengths.
    /// Returns whose kernels overlap in the bins are an error
    /// ([`InverseError::OverlappingReturns`]).
    pub fn precision_in(
        &self,
        model: &VelocityModel,
        pulse: &Envelope,
        response: &Envelope,
        bins: &Bins,
        beta: f64,
        max_returns: usize,
    ) -> Result<Vec<PrecisionRow>, InverseError> {
        let full = Sensor::new(
            pulse.clone(),
            response.clone(),
            Sampling::from(bins.clone()),
        )
        .map_err(|e| forward("sensor", e))?;
        let horizon = exact_to_f64(&full.horizon());
        let r = render_motion::<f64>(
            &model.world(beta)?,
            &Budget::new().with_horizon(full.horizon()),
        )
        .map_err(|e| forward("render", e))?;
        let returns: Vec<(f64, Exact)> = r.doppler[model.observer]
            .iter()
            .filter(|t| !t.doppler.is_one() && t.weight != 0.0)
            .map(|t| (exact_to_f64(&t.time), t.doppler.clone()))
            .collect();
        let (start, width) = (bins.start_f64(), bins.width_f64());
        (1..=max_returns)
            .map(|k| {
                let count = window_bins(
                    &returns,
                    k,
                    pulse,
                    response,
                    start,
                    width,
                    Some(bins.count()),
                )?;
                let sensor = Sensor::new(
                    pulse.clone(),
                    response.clone(),
                    Sampling::from(
                        Bins::new(bins.start().clone(), bins.width().clone(), count)
                            .map_err(|e| forward("sensor", e))?,
                    ),
                )
                .map_err(|e| forward("sensor", e))?;
                let time_model = |th: &[f64]| model.expected(&sensor, th[0]).unwrap_or_default();
                let f = fisher_gaussian(&time_model, &[beta], self.noise_sigma, Some(&[1e-5]))?;
                let crb_time = crb_std(&f)?[0];
                let spectral_model = |th: &[f64]| {
                    model
                        .wavelengths(th[0], k, self.wavelength, horizon)
                        .unwrap_or_default()
                };
                let f = fisher_gaussian(
                    &spectral_model,
                    &[beta],
                    self.wavelength_sigma,
                    Some(&[1e-6]),
                )?;
                Ok(PrecisionRow {
                    returns: k,
                    crb_time,
                    crb_spectral: crb_std(&f)?[0],
                })
            })
            .collect()
    }
}
