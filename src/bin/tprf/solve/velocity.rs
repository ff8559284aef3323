//! `tprf solve velocity`: its options, the built-in cavity (simulated, with its precision
//! table and figure), and the world mode, `tprf solve velocity MEASUREMENT.json` and
//! `tprf solve velocity --simulate WORLD.json`: β of a moving interface of any world with
//! moving interfaces (the model `tprf::inverse::velocity::VelocityModel`), from a measurement
//! file or a simulation, with the same typed report as the built-in cavity.

use super::pair;
use clap::Args;
use std::path::{Path, PathBuf};
use tprf::inverse::velocity::{cavity_world, VelocityModel};
use tprf::io::solve::{
    MatchSummary, SolveReport, SpectralEstimate, VelocityPrecision, VelocityReport,
};
use tprf::line::motion::{render_motion, MotionWorldSpec, Velocity};
use tprf::plot::{plot_lines, Image, ImageFormat, Series};
use tprf::scalar::exact_to_f64;
use tprf::sensor::{Bins, Envelope, Measurement, Noise, Sampling, Sensor};
use tprf::{Budget, Exact};

#[derive(Args)]
pub(super) struct VelocityArgs {
    /// A measurement JSON (`tprf measure` output) of the observer's time train, to estimate
    /// β from (the model world is --world, default the cavity); needs --measured-wavelengths.
    measurement: Option<PathBuf>,
    /// Simulate the measurement of this world with moving interfaces instead of the built-in
    /// cavity (JSON: {"world": WORLD, "velocities": [...], "emitted_wavelength": NM}); the
    /// truth is its moving interface's velocity. Needs --bins.
    #[arg(long)]
    simulate: Option<PathBuf>,
    /// The model world of a measurement file (same JSON as --simulate).
    #[arg(long)]
    world: Option<PathBuf>,
    /// The interface whose velocity is estimated (default: the one that moves).
    #[arg(long)]
    moving: Option<usize>,
    /// The observer (index) read.
    #[arg(long, default_value_t = 0)]
    observer: usize,
    /// The bins of a --simulate run, "start,width,count".
    #[arg(long)]
    bins: Option<String>,
    /// The measured wavelengths (nm) of the first returns, comma-separated (measurement
    /// files).
    #[arg(long, value_delimiter = ',')]
    measured_wavelengths: Vec<f64>,
    /// The mirror's true velocity β (units of c, exact) of the simulation.
    #[arg(long, default_value = "1/10", allow_hyphen_values = true)]
    beta: String,
    /// The front interface's reflectance (exact; transmittance 1 − R).
    #[arg(long, default_value = "9/10", allow_hyphen_values = true)]
    front_reflectance: String,
    /// Returns used by the estimates (and the largest k of the precision table).
    #[arg(long, default_value_t = 5, allow_hyphen_values = true)]
    returns: usize,
    /// The Gaussian pulse σ (optical path length, exact).
    #[arg(long, default_value = "0.02", allow_hyphen_values = true)]
    pulse_sigma: String,
    /// The bin width (exact).
    #[arg(long, default_value = "0.01", allow_hyphen_values = true)]
    bin_width: String,
    /// The read-noise σ per bin (the simulation's noise and the likelihood's).
    #[arg(long, default_value_t = 2e-4, allow_hyphen_values = true)]
    sigma: f64,
    /// The emitted wavelength in nm.
    #[arg(long, default_value_t = 500.0, allow_hyphen_values = true)]
    wavelength: f64,
    /// The error σ (nm) of each return's wavelength measurement.
    #[arg(long, default_value_t = 0.05, allow_hyphen_values = true)]
    wavelength_sigma: f64,
    /// The β search range "lo,hi".
    #[arg(long, default_value = "0,0.3", allow_hyphen_values = true)]
    beta_range: String,
    /// The noise seed.
    #[arg(long, default_value_t = 7, allow_hyphen_values = true)]
    seed: u64,
    /// Write the report here instead of standard output.
    #[arg(long, short)]
    pub(super) output: Option<PathBuf>,
    /// Plot the CRBs against the returns used (.png or .svg).
    #[arg(long)]
    pub(super) plot: Option<PathBuf>,
}

fn exact_arg(name: &str, text: &str) -> Result<Exact, String> {
    tprf::parse_exact(text).map_err(|e| format!("--{name}: {text:?}: {e}"))
}

/// The checked options common to every `solve velocity` mode, as the estimator's setup.
fn velocity_setup(
    a: &VelocityArgs,
    front: Exact,
) -> Result<tprf::inverse::velocity::VelocitySetup, String> {
    if !(1..=40).contains(&a.returns) {
        return Err(format!("--returns: {} must be between 1 and 40", a.returns));
    }
    for (name, v) in [
        ("sigma", a.sigma),
        ("wavelength", a.wavelength),
        ("wavelength-sigma", a.wavelength_sigma),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(format!("--{name}: {v} must be a positive number"));
        }
    }
    let range = pair("beta-range", &a.beta_range)?;
    Ok(tprf::inverse::velocity::VelocitySetup {
        front,
        pulse_sigma: exact_arg("pulse-sigma", &a.pulse_sigma)?,
        bin_width: exact_arg("bin-width", &a.bin_width)?,
        noise_sigma: a.sigma,
        wavelength: a.wavelength,
        wavelength_sigma: a.wavelength_sigma,
        beta_range: (range.0, range.1, 31),
    })
}

/// `tprf solve velocity`: the report, and the figure's file when `figure` (its format) is
/// given.
pub(super) fn solve_velocity(
    a: &VelocityArgs,
    figure: Option<ImageFormat>,
) -> Result<(SolveReport, Option<Vec<u8>>), String> {
    if a.measurement.is_some() || a.simulate.is_some() {
        return solve(a, figure);
    }
    check_cavity_args(a)?;
    use tprf::inverse::velocity::{cavity_world, precision_table};
    use tprf::line::motion::render_motion;
    let beta = exact_arg("beta", &a.beta)?;
    let front = exact_arg("front-reflectance", &a.front_reflectance)?;
    if !(front > Exact::from_integer(0.into()) && front < Exact::from_integer(1.into())) {
        return Err(format!(
            "--front-reflectance: {} must lie strictly between 0 and 1",
            a.front_reflectance
        ));
    }
    let setup = velocity_setup(a, front.clone())?;
    let world = cavity_world(&front, &beta).map_err(|e| e.to_string())?;
    let beta_f = exact_to_f64(&beta);
    let sensor = setup.sensor(beta_f, a.returns).map_err(|e| e.to_string())?;
    let noisy = sensor
        .clone()
        .with_noise(Noise::Gaussian { sigma: a.sigma })
        .map_err(|e| e.to_string())?;
    let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon()))
        .map_err(|e| e.to_string())?;
    let m = r.measure(0, &noisy, a.seed).map_err(|e| e.to_string())?;
    let time = setup
        .estimate_time(&sensor, &m.noisy)
        .map_err(|e| e.to_string())?;
    // The spectral measurement: each return's wavelength λ₀/D^j (from the engine's exact
    // Doppler factors) plus seeded Gaussian error.
    let exact_wavelengths: Vec<f64> = r.doppler[0]
        .iter()
        .filter(|t| t.bounces > 1)
        .take(a.returns)
        .map(|t| a.wavelength / exact_to_f64(&t.doppler))
        .collect();
    // The sensor's own seeded Gaussian noise (seed + 1, independent of the time train's).
    let wavelengths = tprf::sensor::noise::apply(
        &[Noise::Gaussian {
            sigma: a.wavelength_sigma,
        }],
        &exact_wavelengths,
        &vec![1.0; exact_wavelengths.len()],
        a.seed.wrapping_add(1),
    )
    .map_err(|e| e.to_string())?;
    let spectral = setup
        .estimate_spectral(&wavelengths)
        .map_err(|e| e.to_string())?;
    let table = precision_table(&setup, beta_f, a.returns).map_err(|e| e.to_string())?;
    let precision: Vec<VelocityPrecision> = table
        .iter()
        .map(|row| VelocityPrecision {
            returns: row.returns,
            crb_time: row.crb_time,
            crb_spectral: row.crb_spectral,
        })
        .collect();
    let image = figure
        .map(|format| precision_figure(&precision, format))
        .transpose()?;
    let report = SolveReport::Velocity(VelocityReport::new(
        Some(beta_f),
        a.returns,
        &time,
        SpectralEstimate {
            wavelengths,
            matching: MatchSummary::from(&spectral),
        },
        precision,
    ));
    Ok((report, image))
}

/// The velocity precision figure (CRB of β against returns used), drawn in memory.
fn precision_figure(
    precision: &[VelocityPrecision],
    format: ImageFormat,
) -> Result<Vec<u8>, String> {
    let line = |f: fn(&VelocityPrecision) -> f64| -> Vec<(f64, f64)> {
        precision.iter().map(|p| (p.returns as f64, f(p))).collect()
    };
    let mut drawn = Image::new(format);
    plot_lines(
        &mut drawn,
        "velocity: Cramér–Rao bound of β against returns used",
        "returns used (1 = first return only)",
        "CRB standard deviation of β",
        &[
            Series::markers("time train", line(|p| p.crb_time)),
            Series::markers("wavelength shift", line(|p| p.crb_spectral)),
        ],
        false,
        true,
    )
    .map_err(|e| format!("--plot: {e}"))?;
    Ok(drawn.bytes)
}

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
    let setup = velocity_setup(a, front.clone())?;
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
        .map(|format| precision_figure(&precision, format))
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
