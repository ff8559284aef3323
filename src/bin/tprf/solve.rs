//! `tprf solve range|layers|sss`: the 1D inverse applications on the command line, and their
//! part of `tprf demo`.
//!
//! Every subcommand takes either a measurement file (the sensor's JSON `Measurement`, as
//! written by `tprf measure`/`sensor::output::write_json`) or `--simulate WORLD.json` with
//! sensor options, and writes a JSON report: estimate, uncertainty (Cramér–Rao standard
//! deviations and likelihood curvature), truth when known, and the stop reason.

use clap::{Args, Subcommand};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use tprf::inverse::layers::{layered_world, recover_exact, recover_noisy};
use tprf::inverse::matching::MatchReport;
use tprf::inverse::ranging::{estimate_range, first_surface_world, RangeSetup, OBSERVER_OFFSET};
use tprf::inverse::rod::RodModel;
use tprf::inverse::sss::{microgeometry_world, RodTerm, SssSetup, MICRO_DELAY};
use tprf::io::solve::{
    DepthOutcome, ExactLayersReport, LayersReport, MatchSummary, RangeEstimators, RangeReport,
    RangeTruth, SolveReport, SpectralEstimate, SssReport, SssTruth, Stack, VelocityPrecision,
    VelocityReport, SOLVE_FORMAT,
};
use tprf::io::{load_world, write_atomic};
use tprf::line::{render, InterfaceKind, World};
use tprf::plot::{plot_lines, Series};
use tprf::response::WithContinuous;
use tprf::scalar::exact_to_f64;
use tprf::sensor::Measurement;
use tprf::sensor::{Bins, Envelope, Noise, Sampling, Sensor};
use tprf::{Budget, Exact};

/// `tprf solve …`.
mod velocity;

#[derive(Args)]
pub struct SolveArgs {
    #[command(subcommand)]
    app: App,
}

#[derive(Subcommand)]
enum App {
    /// Range to the first surface: CFD, Gaussian decomposition and candidate matching. The
    /// geometry is that of `tprf::inverse::ranging` (emitter at 0, observer at −1/1024), so
    /// depth = (t − 1/1024)/2.
    Range {
        #[command(flatten)]
        input: Input,
        /// The matcher's depth search range "lo,hi".
        #[arg(long, default_value = "0.1,1.9")]
        depth_range: String,
        /// The matcher's reflectance search range "lo,hi".
        #[arg(long, default_value = "0.02,1")]
        reflectance_range: String,
    },
    /// Hidden interfaces: every position and reflectance of a lossless stack (emitter at −1/2,
    /// observer at −1/4).
    Layers {
        #[command(flatten)]
        input: Input,
        /// The number of interfaces to recover.
        #[arg(long)]
        interfaces: usize,
        /// With --simulate: render the world exactly and peel the exact train (no sensor).
        #[arg(long)]
        exact: bool,
    },
    /// Subsurface scattering: (μa, μb) of a 1D rod from a single-pixel measurement.
    Sss {
        #[command(flatten)]
        input: Input,
        /// Simulate the rod model itself, "mu_a,mu_b" (instead of a measurement or world).
        #[arg(long)]
        rod: Option<String>,
        /// The μa search range "lo,hi".
        #[arg(long, default_value = "0,1.5")]
        mu_a: String,
        /// The μb search range "lo,hi".
        #[arg(long, default_value = "0.2,5")]
        mu_b: String,
        /// The known pulse energy.
        #[arg(long, default_value_t = 1.0)]
        energy: f64,
        /// The known delay of the pulse's entry (3/4 for the microgeometry worlds).
        #[arg(long, default_value_t = MICRO_DELAY)]
        delay: f64,
    },
    /// Velocity of a receding mirror behind a partial front interface (the cavity of
    /// `tprf::inverse::velocity`), from a simulated measurement of its first returns: matching
    /// on the time train and on the returns' wavelengths, with CRBs against the number of
    /// returns used.
    Velocity(VelocityArgs),
}

#[derive(Args)]
struct VelocityArgs {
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
    #[arg(long, default_value = "1/10")]
    beta: String,
    /// The front interface's reflectance (exact; transmittance 1 − R).
    #[arg(long, default_value = "9/10")]
    front_reflectance: String,
    /// Returns used by the estimates (and the largest k of the precision table).
    #[arg(long, default_value_t = 5)]
    returns: usize,
    /// The Gaussian pulse σ (optical path length, exact).
    #[arg(long, default_value = "0.02")]
    pulse_sigma: String,
    /// The bin width (exact).
    #[arg(long, default_value = "0.01")]
    bin_width: String,
    /// The read-noise σ per bin (the simulation's noise and the likelihood's).
    #[arg(long, default_value_t = 2e-4)]
    sigma: f64,
    /// The emitted wavelength in nm.
    #[arg(long, default_value_t = 500.0)]
    wavelength: f64,
    /// The error σ (nm) of each return's wavelength measurement.
    #[arg(long, default_value_t = 0.05)]
    wavelength_sigma: f64,
    /// The β search range "lo,hi".
    #[arg(long, default_value = "0,0.3")]
    beta_range: String,
    /// The noise seed.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// Write the report here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Plot the CRBs against the returns used (.png or .svg).
    #[arg(long)]
    plot: Option<PathBuf>,
}

fn exact_arg(name: &str, text: &str) -> Result<Exact, String> {
    tprf::parse_exact(text).map_err(|e| format!("--{name}: {text:?}: {e}"))
}

fn solve_velocity(a: &VelocityArgs) -> Result<SolveReport, String> {
    if a.measurement.is_some() || a.simulate.is_some() {
        return velocity::solve(a);
    }
    velocity::check_cavity_args(a)?;
    use tprf::inverse::velocity::{cavity_world, precision_table, VelocitySetup};
    use tprf::line::motion::render_motion;
    let beta = exact_arg("beta", &a.beta)?;
    let front = exact_arg("front-reflectance", &a.front_reflectance)?;
    if !(front > Exact::from_integer(0.into()) && front < Exact::from_integer(1.into())) {
        return Err(format!(
            "--front-reflectance: {} must lie strictly between 0 and 1",
            a.front_reflectance
        ));
    }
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
    let setup = VelocitySetup {
        front: front.clone(),
        pulse_sigma: exact_arg("pulse-sigma", &a.pulse_sigma)?,
        bin_width: exact_arg("bin-width", &a.bin_width)?,
        noise_sigma: a.sigma,
        wavelength: a.wavelength,
        wavelength_sigma: a.wavelength_sigma,
        beta_range: (range.0, range.1, 31),
    };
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
    if let Some(path) = &a.plot {
        let line = |f: fn(&VelocityPrecision) -> f64| -> Vec<(f64, f64)> {
            precision.iter().map(|p| (p.returns as f64, f(p))).collect()
        };
        plot_lines(
            path,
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
        .map_err(|e| format!("{}: {e}", path.display()))?;
    }
    Ok(SolveReport::Velocity(VelocityReport::new(
        Some(beta_f),
        a.returns,
        &time,
        SpectralEstimate {
            wavelengths,
            matching: MatchSummary::from(&spectral),
        },
        precision,
    )))
}

#[derive(Args)]
struct Input {
    /// A measurement JSON file.
    measurement: Option<PathBuf>,
    /// Simulate the measurement of this world (observer 0) instead.
    #[arg(long)]
    simulate: Option<PathBuf>,
    /// The light pulse of a simulation (a Gaussian: `gaussian:SIGMA`).
    #[arg(long, default_value = "gaussian:0.02")]
    pulse: String,
    /// The bins of a simulation, "start,width,count".
    #[arg(long, default_value = "0,0.01,400")]
    bins: String,
    /// Noise sources of a simulation (e.g. gaussian:0.001); repeatable.
    #[arg(long)]
    noise: Vec<String>,
    /// The noise seed of a simulation.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// The read-noise σ of the likelihood (default: the measurement's Gaussian noise).
    #[arg(long)]
    sigma: Option<f64>,
    /// Write the report here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// A loaded or simulated measurement.
struct Data {
    measurement: Measurement,
    world: Option<World>,
    train: Option<tprf::ImpulseTrain<f64>>,
}

fn pair(name: &str, text: &str) -> Result<(f64, f64), String> {
    let v: Vec<&str> = text.split(',').collect();
    let parse = |s: &str| {
        s.trim()
            .parse::<f64>()
            .map_err(|e| format!("--{name} \"{text}\": {e}; expected \"lo,hi\""))
    };
    match v.as_slice() {
        [a, b] => Ok((parse(a)?, parse(b)?)),
        _ => Err(format!(
            "--{name} \"{text}\": expected two numbers \"lo,hi\""
        )),
    }
}

impl Input {
    fn sensor(&self) -> Result<Sensor, String> {
        let pulse: Envelope = self.pulse.parse().map_err(|e| format!("--pulse: {e}"))?;
        let bins: Bins = self.bins.parse().map_err(|e| format!("--bins: {e}"))?;
        let mut s = Sensor::new(pulse, Envelope::Dirac, bins.into()).map_err(|e| e.to_string())?;
        for n in &self.noise {
            s = s
                .with_noise(n.parse::<Noise>().map_err(|e| format!("--noise: {e}"))?)
                .map_err(|e| e.to_string())?;
        }
        Ok(s)
    }

    fn load(&self) -> Result<Data, String> {
        match (&self.measurement, &self.simulate) {
            (Some(_), Some(_)) => {
                Err("give a measurement file or --simulate WORLD.json, not both".into())
            }
            (None, None) => Err("give a measurement file or --simulate WORLD.json".into()),
            (Some(path), None) => {
                let text = std::fs::read_to_string(path)
                    .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
                let m: Measurement = serde_json::from_str(&text)
                    .map_err(|e| format!("{}: not a measurement: {e}", path.display()))?;
                Ok(Data {
                    measurement: m,
                    world: None,
                    train: None,
                })
            }
            (None, Some(path)) => {
                let world = load_world(path).map_err(|e| e.to_string())?;
                let sensor = self.sensor()?;
                let train = simulate_train(&world, &sensor)?;
                let measurement = sensor
                    .measure(&train, self.seed)
                    .map_err(|e| e.to_string())?;
                Ok(Data {
                    measurement,
                    world: Some(world),
                    train: Some(train),
                })
            }
        }
    }

    fn noise_sigma(&self, m: &Measurement) -> Result<f64, String> {
        let s = self.sigma.or_else(|| {
            m.noise.iter().find_map(|n| match n {
                Noise::Gaussian { sigma } => Some(*sigma),
                _ => None,
            })
        });
        match s {
            Some(s) if s.is_finite() && s > 0.0 => Ok(s),
            Some(s) => Err(format!(
                "--sigma = {s} is invalid: it must be finite and > 0"
            )),
            None => Err("the measurement has no Gaussian read noise: give --sigma".into()),
        }
    }
}

/// The sensor a measurement was taken with.
fn sensor_of(m: &Measurement) -> Result<Sensor, String> {
    Sensor::new(m.pulse.clone(), m.response.clone(), m.sampling.clone())
        .and_then(|s| s.with_ambient(m.ambient.clone()))
        .map_err(|e| e.to_string())
}

fn gaussian_sigma(m: &Measurement) -> Result<f64, String> {
    match (&m.pulse, &m.response) {
        (Envelope::Gaussian { sigma }, Envelope::Dirac) => Ok(exact_to_f64(sigma)),
        _ => Err("this application needs a Gaussian pulse and a Dirac detector response".into()),
    }
}

fn bins_of(m: &Measurement) -> Result<Bins, String> {
    match &m.sampling {
        Sampling::Bins(b) => Ok(b.clone()),
        Sampling::Windows(_) => Err("this application needs uniform bins, not windows".into()),
    }
}

fn check_samples(m: &Measurement) -> Result<(), String> {
    if m.noisy.is_empty() {
        return Err("the measurement is empty".into());
    }
    if m.noisy.len() != m.sampling.len() {
        return Err(format!(
            "the measurement has {} samples but its sampling has {} bins",
            m.noisy.len(),
            m.sampling.len()
        ));
    }
    Ok(())
}

fn simulate_train(world: &World, sensor: &Sensor) -> Result<tprf::ImpulseTrain<f64>, String> {
    let r = render::<f64>(
        world,
        &Budget::new()
            .with_horizon(sensor.horizon())
            .with_max_bounces(256),
    )
    .map_err(|e| e.to_string())?;
    r.tprfs
        .first()
        .map(|t| t.terms.train().to_f64())
        .ok_or_else(|| "the world has no observer".to_string())
}

/// The stack of (position, reflectance) pairs.
fn stack(t: &[(f64, f64)]) -> Stack<f64> {
    Stack {
        positions: t.iter().map(|x| x.0).collect(),
        reflectances: t.iter().map(|x| x.1).collect(),
    }
}

/// The partial interfaces of a world: (position, reflectance from the left).
fn partials(world: &World) -> Vec<(f64, f64)> {
    world
        .interfaces()
        .iter()
        .filter_map(|i| match &i.kind {
            InterfaceKind::Partial { from_left, .. } => Some((
                exact_to_f64(&i.position),
                exact_to_f64(&from_left.reflectance),
            )),
            _ => None,
        })
        .collect()
}

fn solve_range(
    input: &Input,
    depth_range: &str,
    refl_range: &str,
) -> Result<(SolveReport, Option<MatchReport>, Data), String> {
    let data = input.load()?;
    let m = &data.measurement;
    check_samples(m)?;
    let setup = RangeSetup {
        pulse_sigma: gaussian_sigma(m)?,
        bins: bins_of(m)?,
        noise_sigma: input.noise_sigma(m)?,
        depth_range: pair("depth-range", depth_range)?,
        reflectance_range: pair("reflectance-range", refl_range)?,
        hidden: None,
    };
    setup.matcher().map_err(|e| e.to_string())?; // the search ranges, checked up front
    let est = estimate_range(&m.noisy, &setup).map_err(|e| e.to_string())?;
    let truth = data.train.as_ref().and_then(|t| {
        t.terms()
            .first()
            .map(|i| (0.5 * (i.time - OBSERVER_OFFSET), i.weight))
    });
    let report = est.report.clone();
    let v = RangeReport::new(
        RangeEstimators {
            cfd: DepthOutcome::from(&est.cfd),
            gaussian_fit: DepthOutcome::from(&est.gaussian),
            matching: DepthOutcome::from(&est.matching),
        },
        truth.map(|(depth, reflectance)| RangeTruth { depth, reflectance }),
        report.as_ref(),
    );
    Ok((SolveReport::Range(v), report, data))
}

fn solve_layers(
    input: &Input,
    n: usize,
    exact: bool,
) -> Result<(SolveReport, Option<MatchReport>, Data), String> {
    if exact {
        let path = input
            .simulate
            .as_ref()
            .ok_or("--exact needs --simulate WORLD.json (the exact train of the world)")?;
        let world = load_world(path).map_err(|e| e.to_string())?;
        let truth = partials(&world);
        let last = world
            .interfaces()
            .last()
            .map(|i| i.position.clone())
            .ok_or("the world has no interfaces")?;
        let two = Exact::from_integer(2.into());
        let horizon = Exact::new(3.into(), 4.into()) + last * two.clone() + two;
        let r = render::<Exact>(&world, &Budget::new().with_horizon(horizon.clone()))
            .map_err(|e| e.to_string())?;
        let train = r
            .tprfs
            .first()
            .ok_or("the world has no observer")?
            .terms
            .train();
        let (p, rs) = recover_exact(&train, &horizon, Some(n)).map_err(|e| e.to_string())?;
        let recovered = layered_world(&p, &rs).map_err(|e| e.to_string())?;
        let equal = recovered.interfaces == world.spec().interfaces;
        let v = SolveReport::ExactLayers(ExactLayersReport::new(
            Stack {
                positions: p.iter().map(tprf::format_exact).collect(),
                reflectances: rs.iter().map(tprf::format_exact).collect(),
            },
            stack(&truth),
            equal,
        ));
        let measurement = input
            .sensor()?
            .measure(&r.tprfs[0].terms.train().to_f64(), input.seed)
            .map_err(|e| e.to_string())?;
        return Ok((
            v,
            None,
            Data {
                measurement,
                world: Some(world),
                train: None,
            },
        ));
    }
    let data = input.load()?;
    let m = &data.measurement;
    check_samples(m)?;
    let sigma_pulse = gaussian_sigma(m)?;
    let sigma = input.noise_sigma(m)?;
    let sensor = sensor_of(m)?;
    let est = recover_noisy(&m.noisy, &sensor, sigma_pulse, sigma, n).map_err(|e| e.to_string())?;
    let truth = data.world.as_ref().map(partials);
    let errors = truth.as_ref().filter(|t| t.len() == n).map(|t| Stack {
        positions: (0..n).map(|j| est.positions[j] - t[j].0).collect(),
        reflectances: (0..n).map(|j| est.reflectances[j] - t[j].1).collect(),
    });
    let matching = MatchSummary::from(&est.report);
    let v = SolveReport::Layers(LayersReport {
        format: SOLVE_FORMAT.into(),
        application: tprf::io::solve::Application::Layers,
        method: LayersReport::METHOD.into(),
        deconvolved_impulses: est.impulses.clone(),
        initial: Stack {
            positions: est.initial_positions.clone(),
            reflectances: est.initial_reflectances.clone(),
        },
        estimate: Stack {
            positions: est.positions.clone(),
            reflectances: est.reflectances.clone(),
        },
        truth: truth.as_deref().map(stack),
        errors,
        uncertainty: matching.uncertainty.clone(),
        stop: matching.stop,
        matching,
    });
    Ok((v, Some(est.report), data))
}

#[allow(clippy::too_many_arguments)]
fn solve_sss(
    input: &Input,
    rod: &Option<String>,
    mu_a: &str,
    mu_b: &str,
    energy: f64,
    delay: f64,
) -> Result<(SolveReport, Option<MatchReport>, Data), String> {
    let (data, truth) = match rod {
        Some(text) => {
            if input.measurement.is_some() || input.simulate.is_some() {
                return Err("--rod simulates the rod model: give no measurement or world".into());
            }
            let (a, b) = pair("rod", text)?;
            let rod = RodModel::new(a, b).map_err(|e| e.to_string())?;
            let sensor = input.sensor()?;
            // One response (the rod's continuous term), measured once: ambient light and
            // noise apply to the total.
            let parts = [RodTerm { rod, energy, delay }
                .continuous()
                .map_err(|e| e.to_string())?];
            let m = sensor
                .measure(
                    &WithContinuous(&tprf::ImpulseTrain::<f64>::empty(), &parts),
                    input.seed,
                )
                .map_err(|e| e.to_string())?;
            let binning_error: f64 = m.expected_error.iter().flatten().sum();
            (
                Data {
                    measurement: m,
                    world: None,
                    train: None,
                },
                Some(SssTruth {
                    mu_a: a,
                    mu_b: b,
                    binning_error_bound: Some(binning_error),
                    note: None,
                }),
            )
        }
        None => (input.load()?, None),
    };
    let m = &data.measurement;
    check_samples(m)?;
    let (a, b) = (pair("mu-a", mu_a)?, pair("mu-b", mu_b)?);
    let setup = SssSetup {
        sensor: sensor_of(m)?,
        energy,
        delay,
        noise_sigma: input.noise_sigma(m)?,
        mu_a: (a.0, a.1, 11),
        mu_b: (b.0, b.1, 11),
    };
    let mut matcher = setup.matcher().map_err(|e| e.to_string())?;
    matcher.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let r = matcher.solve(&m.noisy).map_err(|e| e.to_string())?;
    let v = SolveReport::Sss(SssReport::new(truth, &r));
    Ok((v, Some(r), data))
}

fn emit(output: &Option<PathBuf>, v: &SolveReport) -> Result<(), String> {
    let text = v.to_json_pretty();
    match output {
        Some(p) => write_atomic(p, text.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", p.display())),
        None => {
            println!("{text}");
            Ok(())
        }
    }
}

/// Runs `tprf solve …`.
pub fn run(args: &SolveArgs) -> Result<(), String> {
    let (v, output) = match &args.app {
        App::Range {
            input,
            depth_range,
            reflectance_range,
        } => (
            solve_range(input, depth_range, reflectance_range)?.0,
            &input.output,
        ),
        App::Layers {
            input,
            interfaces,
            exact,
        } => (solve_layers(input, *interfaces, *exact)?.0, &input.output),
        App::Sss {
            input,
            rod,
            mu_a,
            mu_b,
            energy,
            delay,
        } => (
            solve_sss(input, rod, mu_a, mu_b, *energy, *delay)?.0,
            &input.output,
        ),
        App::Velocity(a) => (solve_velocity(a)?, &a.output),
    };
    emit(output, &v)
}

fn input(simulate: PathBuf, pulse: &str, bins: &str, noise: &str) -> Input {
    Input {
        measurement: None,
        simulate: Some(simulate),
        pulse: pulse.into(),
        bins: bins.into(),
        noise: vec![noise.into()],
        seed: 7,
        sigma: None,
        output: None,
    }
}

fn plot_fit(path: &Path, title: &str, m: &Measurement, fit: &[f64]) -> Result<(), String> {
    let w = m.sampling.windows_f64();
    let c = |i: usize| 0.5 * (w[i].0 + w[i].1);
    plot_lines(
        path,
        title,
        "time (optical path length)",
        "bin value",
        &[
            Series::points(
                "measurement",
                (0..m.noisy.len()).map(|i| (c(i), m.noisy[i])).collect(),
            ),
            Series::line(
                "matched fit",
                (0..fit.len().min(w.len()))
                    .map(|i| (c(i), fit[i]))
                    .collect(),
            ),
        ],
        false,
        false,
    )
    .map_err(|e| e.to_string())
}

fn plot_profiles(
    dir: &Path,
    stem: &str,
    r: &MatchReport,
    truth: &BTreeMap<&str, f64>,
) -> Result<(), String> {
    for (k, p) in r.profiles.iter().enumerate() {
        let min = p.points.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
        let mut s = vec![Series::line(
            "NLL slice",
            p.points.iter().map(|(x, v)| (*x, v - min)).collect(),
        )];
        if let Some(t) = truth.get(p.parameter) {
            s.push(Series::vertical("truth", *t));
        }
        plot_lines(
            dir.join(format!("{stem}-profile-{}.png", p.parameter)),
            &format!(
                "{stem}: likelihood slice of {} (estimate {:.5})",
                p.parameter, r.estimate[k]
            ),
            p.parameter,
            "NLL − min",
            &s,
            false,
            false,
        )
        .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// A report as a JSON value, for the demo's one-line summaries.
fn view(v: &SolveReport) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or_default()
}

/// The solve part of `tprf demo`: a small run of each application, with JSON reports and
/// plots under `out/solve/`.
pub fn demo(out: &Path) -> Result<(), String> {
    let dir = out.join("solve");
    std::fs::create_dir_all(&dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let save_world = |name: &str, w: &World| -> Result<PathBuf, String> {
        let p = dir.join(name);
        let text = serde_json::to_string_pretty(w.spec()).map_err(|e| e.to_string())?;
        write_atomic(&p, text.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
        Ok(p)
    };
    let write = |name: &str, v: &SolveReport| emit(&Some(dir.join(name)), v);

    // Range.
    let w = first_surface_world(0.7713, 0.3, None).map_err(|e| e.to_string())?;
    let p = save_world("range-world.json", &w)?;
    let (v, r, data) = solve_range(
        &input(p, "gaussian:0.05", "0,0.01,300", "gaussian:0.002"),
        "0.4,1.1",
        "0.05,0.8",
    )?;
    write("range.json", &v)?;
    if let Some(r) = r {
        plot_fit(
            &dir.join("range-fit.png"),
            "range: measurement and matched fit",
            &data.measurement,
            &r.fitted,
        )?;
        plot_profiles(&dir, "range", &r, &BTreeMap::from([("depth", 0.7713)]))?;
    }
    println!("solve range: {}", view(&v)["estimators"]);

    // Layers, exact and noisy.
    let q = |n: i64, d: i64| Exact::new(n.into(), d.into());
    let spec = layered_world(&[q(1, 4), q(1, 2), q(7, 8)], &[q(3, 10), q(1, 5), q(2, 5)])
        .map_err(|e| e.to_string())?;
    let w = spec.build().map_err(|e| e.to_string())?;
    let p = save_world("layers-world.json", &w)?;
    let (v, _, _) = solve_layers(
        &input(p.clone(), "gaussian:0.02", "0,0.01,400", "gaussian:0.001"),
        3,
        true,
    )?;
    write("layers-exact.json", &v)?;
    let j = view(&v);
    println!(
        "solve layers --exact: {} (equal: {})",
        j["estimate"], j["recovered_world_equals_original"]
    );
    let (v, r, data) = solve_layers(
        &input(p, "gaussian:0.02", "0,0.01,400", "gaussian:0.001"),
        3,
        false,
    )?;
    write("layers-noisy.json", &v)?;
    if let Some(r) = &r {
        plot_fit(
            &dir.join("layers-fit.png"),
            "layers: measurement and matched stack",
            &data.measurement,
            &r.fitted,
        )?;
        let truth = partials(&w);
        let recovered: Vec<(f64, f64)> = match &v {
            SolveReport::Layers(l) => l
                .estimate
                .positions
                .iter()
                .copied()
                .zip(l.estimate.reflectances.iter().copied())
                .collect(),
            _ => Vec::new(),
        };
        plot_lines(
            dir.join("layers-world.png"),
            "layers: recovered interfaces against the truth",
            "position x",
            "reflectance R",
            &[
                Series::stems("truth", truth.clone()),
                Series::marks("recovered", recovered),
            ],
            false,
            false,
        )
        .map_err(|e| e.to_string())?;
    }
    let j = view(&v);
    println!("solve layers: {} (errors {})", j["estimate"], j["errors"]);

    // SSS from the engine's microgeometry world (dx = 1/80).
    let rod = RodModel::new(0.3, 2.0).map_err(|e| e.to_string())?;
    let w = microgeometry_world(&rod, 80, 161).map_err(|e| e.to_string())?;
    let p = save_world("sss-microgeometry-world.json", &w)?;
    let (mut v, r, data) = solve_sss(
        &input(p, "gaussian:0.05", "0,0.05,80", "gaussian:0.0002"),
        &None,
        "0,1.5",
        "0.2,5",
        1.0,
        MICRO_DELAY,
    )?;
    if let SolveReport::Sss(s) = &mut v {
        s.truth = Some(SssTruth {
            mu_a: 0.3,
            mu_b: 2.0,
            binning_error_bound: None,
            note: Some(
                "the world is the rod's microgeometry at dx = 1/80, which differs from the \
                 rod at first order in dx"
                    .into(),
            ),
        });
    }
    write("sss.json", &v)?;
    if let Some(r) = r {
        plot_fit(
            &dir.join("sss-fit.png"),
            "sss: microgeometry measurement and matched rod",
            &data.measurement,
            &r.fitted,
        )?;
        plot_profiles(
            &dir,
            "sss",
            &r,
            &BTreeMap::from([("mu_a", 0.3), ("mu_b", 2.0)]),
        )?;
    }
    println!("solve sss: {}", view(&v)["estimate"]);
    Ok(())
}
