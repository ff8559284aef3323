//! Hidden interfaces: recovering every interface of a stack from one reflection response
//! (the seed's 3D range finding, in 1D).
//!
//! The scene ([`layered_world`]): the shared [`probe_world`] (a boundary at x = −1, an
//! emitter at −1/2 sending a unit pulse right, an observer at −1/4 reading left-travelling
//! light) in front of lossless side-symmetric interfaces (R_j, T_j = 1 − R_j) at positions
//! p_0 < p_1 < … in vacuum. The first return of interface j arrives at 2p_j + 3/4
//! ([`LAYER_DELAY`] = [`PROBE_DELAY`] = 3/4).
//!
//! - **Exact** ([`recover_exact`]): the exact train of [`render`](crate::line::render) in rationals
//!   is peeled by [`crate::inverse::peel::peel`] (lossless model), which returns the origin,
//!   every R_j and every round-trip delay exactly; positions follow as p_0 = (origin − 3/4)/2,
//!   p_{j+1} = p_j + τ_j/2. [`layered_world`] of the result equals the original world.
//! - **Noisy, band-limited** ([`recover_noisy`]): the measurement through a Gaussian pulse and
//!   read noise is deconvolved by Gaussian decomposition (each fitted component of area
//!   A·s·√π/w, w the bin width, is an impulse); the impulses are **peeled approximately**
//!   in time order: an impulse that the interfaces found so far already predict (their
//!   multiples, from the engine, carry over half its weight within ±2σ) is skipped as a
//!   multiple, otherwise it is the next primary with R_j = (w − predicted)/Π_{k<j}(1 − R_k)²;
//!   the result is refined by candidate matching
//!   ([`crate::inverse::matching::Matcher::refine`]) over θ = (p_0..p_{m−1}, R_0..R_{m−1})
//!   with the real engine. Approximate: two returns closer than the pulse width merge in the
//!   decomposition, and a multiple coinciding with a primary distorts R_j; the matcher then
//!   only finds a local optimum (reported by its stop reason, not detected otherwise).

use crate::inverse::matching::{Likelihood, MatchReport, Matcher, ParameterRange, WorldFamily};
use crate::inverse::peel::{peel, PeelOptions};
use crate::inverse::probe::{exact_fraction, probe_world, quantize, PROBE_DELAY};
use crate::inverse::range::GaussianFitConfig;
use crate::inverse::{check_nonnegative, check_samples, InverseError};
use crate::line::world::{Interface, World, WorldSpec};
use crate::scalar::{exact_to_f64, ratio, Exact};
use crate::sensor::{Sampling, Sensor};
use crate::transport::Budget;
use num_traits::{One, Zero};
use serde::Serialize;

/// The delay of the first return at x = 0: emitter at −1/2, observer at −1/4 → 3/4.
pub const LAYER_DELAY: f64 = PROBE_DELAY;

/// The layered world (module docs). Positions must increase and exceed −1/4; reflectances lie
/// in [0, 1].
///
/// # Example
/// ```
/// use tprf::inverse::layers::layered_world;
/// use tprf::scalar::ratio;
/// let w = layered_world(&[ratio(0, 1), ratio(1, 2)], &[ratio(1, 4), ratio(1, 2)]).unwrap();
/// let r = tprf::line::render::<tprf::Exact>(&w.build().unwrap(), &tprf::Budget::new().with_horizon(ratio(2, 1))).unwrap();
/// let t = r.tprfs[0].terms.train();
/// // 1/4 at 3/4; then (3/4)²·1/2 = 9/32 at 3/4 + 1.
/// assert_eq!((t.terms()[0].time.clone(), t.terms()[0].weight.clone()), (ratio(3, 4), ratio(1, 4)));
/// assert_eq!((t.terms()[1].time.clone(), t.terms()[1].weight.clone()), (ratio(7, 4), ratio(9, 32)));
/// ```
pub fn layered_world(
    positions: &[Exact],
    reflectances: &[Exact],
) -> Result<WorldSpec, InverseError> {
    if positions.is_empty() {
        return Err(InverseError::EmptyMeasurement { what: "positions" });
    }
    if positions.len() != reflectances.len() {
        return Err(InverseError::LengthMismatch {
            what: "reflectances",
            got: reflectances.len(),
            expected: positions.len(),
        });
    }
    let mut interfaces = Vec::with_capacity(positions.len());
    for (p, r) in positions.iter().zip(reflectances) {
        if *r < Exact::zero() || *r > Exact::one() {
            return Err(InverseError::InvalidParameter {
                name: "reflectance",
                value: crate::format_exact(r),
                why: "a reflectance must lie in [0, 1]",
            });
        }
        interfaces.push(Interface::partial(
            p.clone(),
            r.clone(),
            Exact::one() - r.clone(),
        ));
    }
    probe_world("layered stack", "front", interfaces, Vec::new())
}

/// Exact recovery (module docs): renders nothing itself; peels `train` (complete up to
/// `horizon`) and returns (positions, reflectances).
///
/// Errors: those of [`peel`] (empty train, too short a horizon, inconsistent data).
pub fn recover_exact(
    train: &crate::ImpulseTrain<Exact>,
    horizon: &Exact,
    interfaces: Option<usize>,
) -> Result<(Vec<Exact>, Vec<Exact>), InverseError> {
    let stack = peel(
        train,
        &PeelOptions {
            horizon: Some(horizon.clone()),
            interfaces,
        },
    )?;
    for (j, l) in stack.layers.iter().enumerate() {
        if !l.transmittance.is_one() {
            return Err(InverseError::Inconsistent {
                index: j,
                why: "peeling returned an absorbing layer".into(),
            });
        }
    }
    let mut p = (stack.origin.clone() - ratio(3, 4)) / ratio(2, 1);
    let mut positions = vec![p.clone()];
    for l in &stack.layers {
        p += l.delay.clone() / ratio(2, 1);
        positions.push(p.clone());
    }
    let reflectances = stack
        .interfaces
        .iter()
        .map(|i| i.reflectance.clone())
        .collect();
    Ok((positions, reflectances))
}

/// The noisy recovery's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LayersEstimate {
    /// The deconvolved impulses (time, weight) from the Gaussian decomposition.
    pub impulses: Vec<(f64, f64)>,
    /// Approximate peeling of the impulses: positions.
    pub initial_positions: Vec<f64>,
    /// Approximate peeling: reflectances.
    pub initial_reflectances: Vec<f64>,
    /// After refinement by matching: positions.
    pub positions: Vec<f64>,
    /// After refinement: reflectances.
    pub reflectances: Vec<f64>,
    /// The matching report.
    pub report: MatchReport,
}

/// The world family of the noisy recovery: θ = (p_0..p_{m−1}, R_0..R_{m−1}), rendered up to
/// `horizon` with at most 16 scatterings per path.
///
/// Errors: `interfaces` outside 1 to [`MAX_INTERFACES`], a horizon that is negative or not
/// finite.
#[allow(clippy::type_complexity)] // an `impl Fn` return type cannot be named by an alias
pub fn layers_family(
    interfaces: usize,
    sensor: Sensor,
    horizon: f64,
) -> Result<WorldFamily<impl Fn(&[f64]) -> Result<World, InverseError> + Sync>, InverseError> {
    const NAMES: [&str; 2 * MAX_INTERFACES] = [
        "p0", "p1", "p2", "p3", "p4", "p5", "p6", "p7", "R0", "R1", "R2", "R3", "R4", "R5", "R6",
        "R7",
    ];
    check_interfaces(interfaces)?;
    let horizon = exact_horizon(horizon)?;
    let m = interfaces;
    let names: Vec<&'static str> = NAMES[..m].iter().chain(&NAMES[8..8 + m]).cloned().collect();
    let build = move |th: &[f64]| -> Result<World, InverseError> {
        let ps: Vec<Exact> = th[..m].iter().map(|&p| quantize(p)).collect();
        let rs = th[m..]
            .iter()
            .map(|&r| exact_fraction("reflectance", r))
            .collect::<Result<Vec<_>, _>>()?;
        layered_world(&ps, &rs)?
            .build()
            .map_err(|e| InverseError::Forward {
                what: "world",
                why: e.to_string(),
            })
    };
    Ok(WorldFamily::new(
        names,
        build,
        sensor,
        Budget::new().with_horizon(horizon).with_max_bounces(16),
    ))
}

/// The most interfaces the noisy recovery handles.
pub const MAX_INTERFACES: usize = 8;

fn check_interfaces(interfaces: usize) -> Result<(), InverseError> {
    if !(1..=MAX_INTERFACES).contains(&interfaces) {
        return Err(InverseError::InvalidParameter {
            name: "interfaces",
            value: interfaces.to_string(),
            why: "between 1 and 8 interfaces are supported",
        });
    }
    Ok(())
}

/// A render horizon from an `f64`: its exact value; an error if it is negative or not
/// finite.
fn exact_horizon(horizon: f64) -> Result<Exact, InverseError> {
    let h = check_nonnegative("horizon", horizon)?;
    Exact::from_float(h).ok_or(InverseError::InvalidParameter {
        name: "horizon",
        value: horizon.to_string(),
        why: "it must be a finite number",
    })
}

/// Noisy recovery (module docs) of `interfaces` (1 to 8) interfaces from `measured`, taken by
/// `sensor` (Gaussian pulse of standard deviation `pulse_sigma`) with read noise `noise_sigma`.
pub fn recover_noisy(
    measured: &[f64],
    sensor: &Sensor,
    pulse_sigma: f64,
    noise_sigma: f64,
    interfaces: usize,
) -> Result<LayersEstimate, InverseError> {
    check_interfaces(interfaces)?;
    let Sampling::Bins(bins) = sensor.sampling() else {
        return Err(InverseError::InvalidParameter {
            name: "sensor.sampling",
            value: "windows".into(),
            why: "the noisy recovery needs uniform bins",
        });
    };
    check_samples(measured, bins.count(), "measurement", "measurement bins")?;
    let width = bins.width_f64();
    let end = bins.start_f64() + bins.count() as f64 * width;
    let fit = GaussianFitConfig {
        detect_threshold: 4.0 * noise_sigma,
        min_separation_bins: ((pulse_sigma / width).round() as usize).max(2),
        max_components: 2 * interfaces + 2,
        max_iterations: 300,
    }
    .fit(measured, bins)?;
    let impulses: Vec<(f64, f64)> = fit
        .components
        .iter()
        .map(|c| {
            (
                c.center,
                c.amplitude * c.width * std::f64::consts::PI.sqrt() / width,
            )
        })
        .collect();
    if impulses.len() < interfaces {
        return Err(InverseError::TooShort {
            resolved: impulses.len(),
            expected: interfaces,
            horizon: end.to_string(),
        });
    }
    // Approximate peeling: walk the impulses in time order; an impulse that the interfaces
    // found so far already predict (multiples within ±2σ carrying over half its weight) is
    // a multiple; otherwise it is the next primary, with R from its unexplained weight.
    let mut pos: Vec<f64> = Vec::new();
    let mut refl: Vec<f64> = Vec::new();
    let mut through = 1.0;
    for &(t, w) in &impulses {
        if pos.len() == interfaces {
            break;
        }
        let predicted = if pos.is_empty() {
            0.0
        } else {
            predicted_weight(&pos, &refl, t, 2.0 * pulse_sigma)?
        };
        if predicted > 0.5 * w {
            continue;
        }
        let r = ((w - predicted) / through).clamp(0.01, 0.95);
        pos.push(0.5 * (t - LAYER_DELAY));
        refl.push(r);
        through *= (1.0 - r) * (1.0 - r);
    }
    if pos.len() < interfaces {
        return Err(InverseError::TooShort {
            resolved: pos.len(),
            expected: interfaces,
            horizon: end.to_string(),
        });
    }
    // Render to the sensor's horizon (the last bin's end plus the kernel's reach), so that no
    // term that touches a bin is cut by it (a cut would make the NLL jump as a term crosses
    // it).
    let reach = exact_to_f64(&sensor.horizon());
    let family = layers_family(interfaces, sensor.clone(), reach)?;
    let mut ranges = Vec::new();
    let names = crate::inverse::matching::ForwardModel::parameter_names(&family);
    for (j, &p) in pos.iter().enumerate() {
        ranges.push(ParameterRange::new(
            names[j],
            p - 2.0 * pulse_sigma,
            p + 2.0 * pulse_sigma,
            5,
        )?);
    }
    for j in 0..interfaces {
        ranges.push(ParameterRange::new(names[interfaces + j], 0.0, 1.0, 11)?);
    }
    let mut matcher = Matcher::new(family, Likelihood::Gaussian { sigma: noise_sigma }, ranges)?;
    matcher.max_iterations = 2000;
    matcher.profile_points = 21;
    let start: Vec<f64> = pos.iter().chain(&refl).cloned().collect();
    let report = matcher.refine(measured, &start)?;
    Ok(LayersEstimate {
        impulses,
        initial_positions: pos,
        initial_reflectances: refl,
        positions: report.estimate[..interfaces].to_vec(),
        reflectances: report.estimate[interfaces..].to_vec(),
        report,
    })
}

/// The weight the stack (positions, reflectances) returns within ±`window` of time `t`, from
/// the engine in `f64`.
fn predicted_weight(
    positions: &[f64],
    reflectances: &[f64],
    t: f64,
    window: f64,
) -> Result<f64, InverseError> {
    let ps: Vec<Exact> = positions.iter().map(|&p| quantize(p)).collect();
    let rs = reflectances
        .iter()
        .map(|&r| exact_fraction("reflectance", r))
        .collect::<Result<Vec<_>, _>>()?;
    let world = layered_world(&ps, &rs)?
        .build()
        .map_err(|e| InverseError::Forward {
            what: "world",
            why: e.to_string(),
        })?;
    let budget = Budget::new()
        .with_horizon(exact_horizon(t + window)?)
        .with_max_bounces(16);
    let r = crate::line::render::<f64>(&world, &budget).map_err(|e| InverseError::Forward {
        what: "render",
        why: e.to_string(),
    })?;
    Ok(r.tprfs[0]
        .terms
        .train()
        .to_f64()
        .terms()
        .iter()
        .filter(|i| (i.time - t).abs() <= window)
        .map(|i| i.weight)
        .sum())
}

/// Positions as `f64` of exact values (for reports).
pub fn to_f64s(v: &[Exact]) -> Vec<f64> {
    v.iter().map(exact_to_f64).collect()
}
