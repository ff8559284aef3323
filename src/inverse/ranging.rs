//! Range finding to the first surface (the seed's 2.5D range finding, in 1D).
//!
//! The scene ([`first_surface_world`]): a boundary at x = −1, an emitter at x = 0 sending a
//! unit pulse to the right, an observer at x = −[`OBSERVER_OFFSET`] reading left-travelling
//! light, and a partial reflector (R, T = 1 − R) at depth d, optionally followed by a second,
//! hidden interface. The first return arrives at t = 2d + [`OBSERVER_OFFSET`], so
//! d = (t − OBSERVER_OFFSET)/2. Depths are rounded to the nearest multiple of 2⁻²⁰ (about
//! 1e−6; [`crate::inverse::probe::quantize`]) and the gap to a hidden interface to 2⁻¹⁰, so
//! that the world's positions are short exact rationals; reflectances are taken as the exact
//! binary value of the `f64` ([`crate::inverse::probe::exact_fraction`]). The
//! matcher's family renders at depths on 2⁻¹⁰ and shifts the train (see
//! [`RangeSetup::matcher`]).
//!
//! The measurement is the real engine's train ([`render`](crate::line::render) in `f64`) through a
//! [`Sensor`] with a Gaussian pulse of standard deviation σ and white Gaussian read noise σ_n.
//! SNR is the peak of the noise-free waveform divided by σ_n.
//!
//! Three estimators ([`estimate_range`]):
//! - **CFD**: constant-fraction timing (f = ½, delay ≈ 1.5σ) with the Gaussian walk
//!   D/2 + σ_eff² ln f/D subtracted, σ_eff² = σ² + w²/12 (the bin box adds w²/12 of variance);
//! - **Gaussian decomposition** (full-waveform lidar): the earliest fitted component's centre;
//! - **matching**: [`crate::inverse::matching`] over θ = (depth, R) with the same world
//!   family, grid then Nelder–Mead.
//!
//! [`range_table`] measures bias and RMSE of each against SNR and pulse width over many
//! seeds, beside the Cramér–Rao bound on the depth from the Fisher information of the
//! (depth, R) family.

use crate::inverse::matching::{
    FnModel, Likelihood, MatchReport, Matcher, ModelFn, ParameterRange,
};
use crate::inverse::probe::{exact_fraction, quantize};
use crate::inverse::range::{CfdConfig, GaussianFitConfig};
use crate::inverse::{check_positive, check_samples, InverseError};
use crate::line::world::{Emitter, Interface, Observer, World, WorldSpec};
use crate::scalar::{exact_to_f64, Exact};
use crate::sensor::{Bins, Envelope, Noise, Sensor};
use crate::transport::Budget;
use num_bigint::BigInt;
use num_traits::{One, Zero};
use rand::{Rng, SeedableRng};
use serde::Serialize;

/// The observer sits this far (2⁻¹⁰) in front of the emitter.
pub const OBSERVER_OFFSET: f64 = 1.0 / 1024.0;

fn sensor_err(e: crate::sensor::SensorError) -> InverseError {
    InverseError::Forward {
        what: "sensor",
        why: e.to_string(),
    }
}

fn world_err(e: crate::line::WorldError) -> InverseError {
    InverseError::Forward {
        what: "world",
        why: e.to_string(),
    }
}

/// The range-finding world (module docs): a surface of reflectance `reflectance` at depth
/// `depth` (> 0), and optionally a hidden interface `(gap, reflectance)` behind it.
///
/// # Example
/// ```
/// use tprf::inverse::ranging::{first_surface_world, OBSERVER_OFFSET};
/// let w = first_surface_world(1.5, 0.25, None).unwrap();
/// let r = tprf::line::render::<f64>(&w, &tprf::Budget::new()).unwrap();
/// let train = r.tprfs[0].terms.train().to_f64();
/// let first = &train.terms()[0];
/// assert_eq!(first.time, 3.0 + OBSERVER_OFFSET);
/// assert_eq!(first.weight, 0.25);
/// ```
pub fn first_surface_world(
    depth: f64,
    reflectance: f64,
    hidden: Option<(f64, f64)>,
) -> Result<World, InverseError> {
    check_positive("depth", depth)?;
    let r = exact_fraction("reflectance", reflectance)?;
    let d = quantize(depth);
    if d <= Exact::zero() {
        return Err(InverseError::InvalidParameter {
            name: "depth",
            value: depth.to_string(),
            why: "it must be at least 2^-20",
        });
    }
    let mut spec = WorldSpec::new("first surface")
        .interface(Interface::boundary(-Exact::one()))
        .interface(Interface::partial(d.clone(), r.clone(), Exact::one() - r))
        .emitter(Emitter::new(Exact::zero(), Exact::zero(), Exact::one()))
        .observer(Observer::new(
            "sensor",
            -quantize(OBSERVER_OFFSET),
            Exact::zero(),
            Exact::one(),
        ));
    if let Some((gap, r2)) = hidden {
        check_positive("hidden.gap", gap)?;
        let r2 = exact_fraction("hidden.reflectance", r2)?;
        let g = Exact::new(
            BigInt::from((gap * 1024.0).round() as i64),
            BigInt::from(1024),
        );
        if g <= Exact::zero() {
            return Err(InverseError::InvalidParameter {
                name: "hidden.gap",
                value: gap.to_string(),
                why: "it must be at least 2^-10",
            });
        }
        spec = spec.interface(Interface::partial(d + g, r2.clone(), Exact::one() - r2));
    }
    spec.build().map_err(world_err)
}

/// A range-finding sensor: Gaussian pulse of standard deviation `pulse_sigma`, ideal detector,
/// the given bins, and white Gaussian read noise `noise_sigma` (none when 0).
pub fn range_sensor(
    pulse_sigma: f64,
    bins: Bins,
    noise_sigma: f64,
) -> Result<Sensor, InverseError> {
    check_positive("pulse_sigma", pulse_sigma)?;
    let mut s = Sensor::new(
        Envelope::Gaussian {
            sigma: Exact::from_float(pulse_sigma).unwrap_or_else(Exact::one),
        },
        Envelope::Dirac,
        bins.into(),
    )
    .map_err(sensor_err)?;
    if noise_sigma > 0.0 {
        s = s
            .with_noise(Noise::Gaussian { sigma: noise_sigma })
            .map_err(sensor_err)?;
    }
    Ok(s)
}

/// The depth estimates of the three estimators (None when one failed, with its error).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeEstimates {
    /// Constant-fraction timing.
    pub cfd: Result<f64, String>,
    /// Gaussian decomposition.
    pub gaussian: Result<f64, String>,
    /// Candidate matching over (depth, R).
    pub matching: Result<f64, String>,
    /// The matching report.
    #[serde(skip)]
    pub report: Option<MatchReport>,
}

/// What the estimators know of the setup.
#[derive(Debug, Clone, PartialEq)]
pub struct RangeSetup {
    /// The pulse standard deviation σ.
    pub pulse_sigma: f64,
    /// The bins.
    pub bins: Bins,
    /// The read-noise standard deviation σ_n (> 0).
    pub noise_sigma: f64,
    /// The depth search range of the matcher.
    pub depth_range: (f64, f64),
    /// The reflectance search range of the matcher.
    pub reflectance_range: (f64, f64),
    /// A hidden interface (gap, R) the matcher's family includes (None: a single surface).
    pub hidden: Option<(f64, f64)>,
}

impl RangeSetup {
    /// The matcher over θ = (depth, reflectance): depth grid spacing σ/4 in depth (σ/2 in
    /// round-trip time), 5 reflectance steps.
    pub fn matcher(&self) -> Result<Matcher<FnModel<ModelFn>>, InverseError> {
        let hidden = self.hidden;
        let sensor = range_sensor(self.pulse_sigma, self.bins.clone(), 0.0)?;
        let n = sensor.sampling().len();
        // The world at depth d is rendered at d0 = d rounded to 2⁻¹⁰ and its train shifted by
        // 2(d − d0): moving the whole scene behind the sensor by δ adds exactly 2δ to every
        // path. (The engine's cost grows with the resolution of the world's time quantum, so
        // rendering at 2⁻²⁰ directly is ~50× slower.)
        let f: ModelFn = Box::new(move |th: &[f64]| {
            let d0 = (th[0] * 1024.0).round() / 1024.0;
            let world = first_surface_world(d0, th[1], hidden)?;
            let r = crate::line::render::<f64>(&world, &Budget::new().with_max_bounces(8))
                .map_err(|e| InverseError::Forward {
                    what: "render",
                    why: e.to_string(),
                })?;
            let train = r.tprfs[0]
                .terms
                .train()
                .to_f64()
                .shift(&(2.0 * (th[0] - d0)));
            Ok(sensor.expected(&train).map_err(sensor_err)?.values)
        });
        let family = FnModel::new(vec!["depth", "reflectance"], n, f);
        let (lo, hi) = self.depth_range;
        let steps = (((hi - lo) / (0.25 * self.pulse_sigma)).ceil() as usize + 1).max(2);
        Matcher::new(
            family,
            Likelihood::Gaussian {
                sigma: self.noise_sigma,
            },
            vec![
                ParameterRange::new("depth", lo, hi, steps)?,
                ParameterRange::new(
                    "reflectance",
                    self.reflectance_range.0,
                    self.reflectance_range.1,
                    5,
                )?,
            ],
        )
    }
}

/// Runs the three estimators on a measured waveform (module docs).
pub fn estimate_range(
    measured: &[f64],
    setup: &RangeSetup,
) -> Result<RangeEstimates, InverseError> {
    check_samples(
        measured,
        setup.bins.count(),
        "measurement",
        "measurement bins",
    )?;
    let bins = &setup.bins;
    let w = bins.width_f64();
    let sigma = setup.pulse_sigma;
    let peak = measured.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let cfd = CfdConfig {
        fraction: 0.5,
        delay_bins: ((1.5 * sigma / w).round() as usize).max(2),
        arm_threshold: (5.0 * setup.noise_sigma).max(0.3 * peak),
        baseline: 0.0,
    };
    let walk = cfd.gaussian_walk((sigma * sigma + w * w / 12.0).sqrt(), w);
    let to_depth = |t: f64| 0.5 * (t - OBSERVER_OFFSET);
    let cfd = cfd
        .timing(measured, bins)
        .map(|t| to_depth(t - walk))
        .map_err(|e| e.to_string());
    let gfit = GaussianFitConfig {
        detect_threshold: 5.0 * setup.noise_sigma,
        min_separation_bins: ((sigma / w).round() as usize).max(2),
        max_components: if setup.hidden.is_some() { 3 } else { 1 },
        max_iterations: 200,
    };
    let gaussian = gfit
        .estimate(measured, bins, OBSERVER_OFFSET)
        .map(|r| r.range)
        .map_err(|e| e.to_string());
    let (matching, report) = match setup.matcher().and_then(|m| m.solve(measured)) {
        Ok(r) => (Ok(r.estimate[0]), Some(r)),
        Err(e) => (Err(e.to_string()), None),
    };
    Ok(RangeEstimates {
        cfd,
        gaussian,
        matching,
        report,
    })
}

/// One row of the range table.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RangeRow {
    /// The estimator.
    pub estimator: &'static str,
    /// The pulse standard deviation σ (time units).
    pub pulse_sigma: f64,
    /// Peak signal / σ_n.
    pub snr: f64,
    /// Trials that gave an estimate.
    pub trials: usize,
    /// Trials where the estimator failed (no pulse found, …).
    pub failures: usize,
    /// Mean error of the depth.
    pub bias: f64,
    /// √(mean squared error) of the depth.
    pub rmse: f64,
    /// The Cramér–Rao standard deviation of the depth at the mean truth.
    pub crb: f64,
}

/// The sweep of [`range_table`].
#[derive(Debug, Clone, PartialEq)]
pub struct RangeSweep {
    /// Pulse standard deviations σ.
    pub pulse_sigmas: Vec<f64>,
    /// SNRs (peak / σ_n).
    pub snrs: Vec<f64>,
    /// Trials per (σ, SNR).
    pub trials: usize,
    /// The bins.
    pub bins: Bins,
    /// The true reflectance.
    pub reflectance: f64,
    /// True depths are drawn uniformly in this interval per trial.
    pub depth: (f64, f64),
    /// The seed of the depths and the noise.
    pub seed: u64,
}

/// Error against SNR and pulse width for each estimator, beside the CRB (module docs).
pub fn range_table(sweep: &RangeSweep) -> Result<Vec<RangeRow>, InverseError> {
    if sweep.trials == 0 {
        return Err(InverseError::InvalidParameter {
            name: "trials",
            value: "0".into(),
            why: "at least one trial is needed",
        });
    }
    let mut rows = Vec::new();
    let mut rng = rand::rngs::StdRng::seed_from_u64(sweep.seed);
    for &sigma in &sweep.pulse_sigmas {
        for &snr in &sweep.snrs {
            check_positive("snr", snr)?;
            let mid = 0.5 * (sweep.depth.0 + sweep.depth.1);
            let clean = range_sensor(sigma, sweep.bins.clone(), 0.0)?;
            let w0 = first_surface_world(mid, sweep.reflectance, None)?;
            let r0 = crate::line::render::<f64>(&w0, &Budget::new()).map_err(|e| {
                InverseError::Forward {
                    what: "render",
                    why: e.to_string(),
                }
            })?;
            let e0 = clean
                .expected(&r0.tprfs[0].terms.train())
                .map_err(sensor_err)?;
            let peak = e0.values.iter().cloned().fold(0.0, f64::max);
            let noise_sigma = peak / snr;
            let setup = RangeSetup {
                pulse_sigma: sigma,
                bins: sweep.bins.clone(),
                noise_sigma,
                depth_range: (sweep.depth.0 - 4.0 * sigma, sweep.depth.1 + 4.0 * sigma),
                reflectance_range: (0.25 * sweep.reflectance, (2.0 * sweep.reflectance).min(1.0)),
                hidden: None,
            };
            let crb = {
                let m = setup.matcher()?;
                let model = |th: &[f64]| {
                    use crate::inverse::matching::ForwardModel;
                    m.model.expected(th).unwrap_or_default()
                };
                let f = crate::inverse::fisher::fisher_gaussian(
                    &model,
                    &[mid, sweep.reflectance],
                    noise_sigma,
                    Some(&[1e-4 * sigma, 1e-4]),
                )?;
                crate::inverse::fisher::crb_std(&f)?[0]
            };
            let noisy = range_sensor(sigma, sweep.bins.clone(), noise_sigma)?;
            let mut errs: [Vec<f64>; 3] = Default::default();
            let mut fails = [0usize; 3];
            for _ in 0..sweep.trials {
                let depth = rng.random_range(sweep.depth.0..sweep.depth.1);
                let world = first_surface_world(depth, sweep.reflectance, None)?;
                let truth = exact_to_f64(&quantize(depth));
                let r = crate::line::render::<f64>(&world, &Budget::new()).map_err(|e| {
                    InverseError::Forward {
                        what: "render",
                        why: e.to_string(),
                    }
                })?;
                let m = noisy
                    .measure(&r.tprfs[0].terms.train(), rng.random())
                    .map_err(sensor_err)?;
                let est = estimate_range(&m.noisy, &setup)?;
                for (k, e) in [&est.cfd, &est.gaussian, &est.matching].iter().enumerate() {
                    match e {
                        Ok(d) => errs[k].push(d - truth),
                        Err(_) => fails[k] += 1,
                    }
                }
            }
            for (k, name) in ["CFD", "Gaussian fit", "matching"].iter().enumerate() {
                let n = errs[k].len();
                let (bias, rmse) = if n == 0 {
                    (f64::NAN, f64::NAN)
                } else {
                    let b = errs[k].iter().sum::<f64>() / n as f64;
                    let m2 = errs[k].iter().map(|e| e * e).sum::<f64>() / n as f64;
                    (b, m2.sqrt())
                };
                rows.push(RangeRow {
                    estimator: name,
                    pulse_sigma: sigma,
                    snr,
                    trials: n,
                    failures: fails[k],
                    bias,
                    rmse,
                    crb,
                });
            }
        }
    }
    Ok(rows)
}

/// The rows as a markdown table.
pub fn markdown_table(rows: &[RangeRow]) -> String {
    let mut s = String::from(
        "| estimator | pulse σ | SNR | trials | failures | bias | RMSE | CRB std | RMSE/CRB |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in rows {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {:.2e} | {:.2e} | {:.2e} | {:.2} |\n",
            r.estimator,
            r.pulse_sigma,
            r.snr,
            r.trials,
            r.failures,
            r.bias,
            r.rmse,
            r.crb,
            r.rmse / r.crb
        ));
    }
    s
}
