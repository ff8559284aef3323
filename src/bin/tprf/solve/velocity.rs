//! `tprf solve velocity MEASUREMENT.json` and `tprf solve velocity --simulate WORLD.json`:
//! β of a moving interface of any world with moving interfaces (the model
//! `tprf::inverse::velocity::VelocityModel`), from a measurement file or a simulation, with
//! the same typed report as the built-in cavity.

use super::{exact_arg, VelocityArgs};
use std::path::Path;
use tprf::inverse::velocity::{cavity_world, VelocityModel};
use tprf::io::solve::{
    MatchSummary, SolveReport, SpectralEstimate, VelocityPrecision, VelocityReport,
};
use tprf::line::motion::{render_motion, MotionWorldSpec, Velocity};
use tprf::plot::ImageFormat;
use tprf::scalar::exact_to_f64;
use tprf::sensor::{Bins, Envelope, Measurement, Noise, Sampling, Sensor};
use tprf::{Budget, Exact};

/// Rejects the world-mode options when neither a measurement nor --simulate is given.
pub(super) fn check_cavity_args(a: &VelocityArgs) -> Result<(), String> {
    let given = [
        ("--world", a.world.is_some()),
        ("--moving", a.moving.is_some()),
        ("--bins", a.bins.is_some()),
        ("--measured-wavelengths", !a.measured_wavelengths.is_empty()),
    ];
    match given.iter().find(|g| g.1) {
        Some((name, _)) => Err(format!(
            "{name}: only used with a measurement file or --simulate WORLD.json"
        )),
        None => Ok(()),
    }
}

fn load_spec(path: &Path) -> Result<MotionWorldSpec, String> {
    let text = tprf::io::json::read_input(path).map_err(|e| e.to_string())?;
    tprf::io::json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// The built-in cavity as a model template (its mirror, interface 2, moves).
fn cavity_spec(front: &Exact) -> Result<MotionWorldSpec, String> {
    let w = cavity_world(front, &Exact::new(1.into(), 10.into())).map_err(|e| e.to_string())?;
    Ok(MotionWorldSpec {
        world: w.world().spec().clone(),
        velocities: w.velocities().iter().cloned().map(Velocity).collect(),
        emitted_wavelength: None,
    })
}

pub(super) fn solve(
    a: &VelocityArgs,
    figure: Option<ImageFormat>,
) -> Result<(SolveReport, Option<Vec<u8>>), String> {
    if a.measurement.is_some() && a.simulate.is_some() {
        return Err("give a measurement file or --simulate WORLD.json, not both".into());
    }
    let front = exact_arg("front-reflectance", &a.front_reflectance)?;
    let setup = super::velocity_setup(a, front.clone())?;
    let (spec, origin) = match (&a.simulate, &a.world) {
        (Some(path), None) => (load_spec(path)?, path.display().to_string()),
        (None, Some(path)) => (load_spec(path)?, path.display().to_string()),
        (Some(_), Some(_)) => {
            return Err("--world: a simulation's model is the --simulate world itself".into())
        }
        (None, None) => (cavity_spec(&front)?, "the built-in cavity".to_string()),
    };
    let model =
        VelocityModel::new(spec, a.moving, a.observer).map_err(|e| format!("{origin}: {e}"))?;
    // The data: a time train through a sensor, and the returns' wavelengths.
    let (sensor, bins, data, wavelengths, truth) = if let Some(path) = &a.measurement {
        let m: Measurement = tprf::io::load_measurement(path).map_err(|e| e.to_string())?;
        let Sampling::Bins(bins) = &m.sampling else {
            return Err(format!(
                "{}: the velocity estimate needs a histogram sampling (bins), not windows",
                path.display()
            ));
        };
        if a.measured_wavelengths.is_empty() {
            return Err("--measured-wavelengths: give the measured wavelengths (nm) of the first returns, e.g. 611.1,746.9".into());
        }
        if let Some(w) = a
            .measured_wavelengths
            .iter()
            .find(|w| !(w.is_finite() && **w > 0.0))
        {
            return Err(format!(
                "--measured-wavelengths: {w} is not a positive wavelength"
            ));
        }
        let sensor = Sensor::new(m.pulse.clone(), m.response.clone(), m.sampling.clone())
            .and_then(|s| s.with_ambient(m.ambient.clone()))
            .map_err(|e| format!("{}: {e}", path.display()))?;
        (
            sensor,
            bins.clone(),
            m.noisy.clone(),
            a.measured_wavelengths.clone(),
            None,
        )
    } else {
        let bins: Bins = a
            .bins
            .as_ref()
            .ok_or(
                "--simulate: give the bins of the simulated sensor with --bins START,WIDTH,COUNT",
            )?
            .parse()
            .map_err(|e| format!("--bins: {e}"))?;
        let sensor = Sensor::new(
            Envelope::Gaussian {
                sigma: setup.pulse_sigma.clone(),
            },
            Envelope::Dirac,
            Sampling::from(bins.clone()),
        )
        .map_err(|e| e.to_string())?;
        let noisy = sensor
            .clone()
            .with_noise(Noise::Gaussian { sigma: a.sigma })
            .map_err(|e| e.to_string())?;
        let truth = model.truth();
        let world = model.world(truth).map_err(|e| e.to_string())?;
        let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon()))
            .map_err(|e| e.to_string())?;
        let m = r
            .measure(model.observer(), &noisy, a.seed)
            .map_err(|e| e.to_string())?;
        let exact = model
            .wavelengths(
                truth,
                a.returns,
                a.wavelength,
                exact_to_f64(&sensor.horizon()),
            )
            .map_err(|e| format!("--returns: {e}"))?;
        // Seeded Gaussian wavelength error (seed + 1, independent of the time train's).
        let measured = tprf::sensor::noise::apply(
            &[Noise::Gaussian {
                sigma: a.wavelength_sigma,
            }],
            &exact,
            &vec![1.0; exact.len()],
            a.seed.wrapping_add(1),
        )
        .map_err(|e| e.to_string())?;
        (sensor, bins, m.noisy, measured, Some(truth))
    };
    let horizon = exact_to_f64(&sensor.horizon());
    let time = setup
        .estimate_time_in(&model, &sensor, &data)
        .map_err(|e| e.to_string())?;
    let spectral = setup
        .estimate_spectral_in(&model, &wavelengths, horizon)
        .map_err(|e| e.to_string())?;
    let returns = wavelengths.len();
    let beta_at = truth.unwrap_or(time.estimate[0]);
    let table = setup
        .precision_in(
            &model,
            sensor.pulse(),
            sensor.response(),
            &bins,
            beta_at,
            returns,
        )
        .map_err(|e| e.to_string())?;
    let precision: Vec<VelocityPrecision> = table
        .iter()
        .map(|row| VelocityPrecision {
            returns: row.returns,
            crb_time: row.crb_time,
            crb_spectral: row.crb_spectral,
        })
        .collect();
    let image = figure
        .map(|format| super::precision_figure(&precision, format))
        .transpose()?;
    let report = SolveReport::Velocity(VelocityReport::new(
        truth,
        returns,
        &time,
        SpectralEstimate {
            wavelengths,
            matching: MatchSummary::from(&spectral),
        },
        precision,
    ));
    Ok((report, image))
}
