//! `tprf solve range|layers|sss`: the 1D inverse applications on the command line, and their
//! part of `tprf demo`.
//!
//! Every subcommand takes either a measurement file (the sensor's JSON `Measurement`, as
//! written by `tprf measure`/`sensor::output::write_json`) or `--simulate WORLD.json` with
//! sensor options, and writes a JSON report: estimate, uncertainty (Cramér–Rao standard
//! deviations and likelihood curvature), truth when known, and the stop reason.

use crate::demo::Stage;
use crate::{json_text, output_path, ui};
use clap::{Args, Subcommand};
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use tprf::inverse::layers::{layered_world, recover_exact, recover_noisy};
use tprf::inverse::matching::MatchReport;
use tprf::inverse::ranging::{
    detection_snr, estimate_range, first_surface_world, RangeSetup, DETECTION_SNR, OBSERVER_OFFSET,
};
use tprf::inverse::rod::RodModel;
use tprf::inverse::sss::{microgeometry_world, RodTerm, SssSetup, MICRO_DELAY};
use tprf::io::load_world;
use tprf::io::output::Outputs;
use tprf::io::solve::{
    DepthOutcome, ExactLayersReport, LayersReport, RangeEstimators, RangeReport, RangeTruth,
    SolveReport, SssReport, SssTruth, Stack,
};
use tprf::line::{render, World};
use tprf::plot::{plot_lines, ImageFormat, ImageTarget, Series};
use tprf::response::WithContinuous;
use tprf::scalar::exact_to_f64;
use tprf::sensor::Measurement;
use tprf::sensor::{Bins, Completeness, Envelope, Noise, Sampling, Sensor};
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
        #[arg(long, default_value = "0.1,1.9", allow_hyphen_values = true)]
        depth_range: String,
        /// The matcher's reflectance search range "lo,hi".
        #[arg(long, default_value = "0.02,1", allow_hyphen_values = true)]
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
        #[arg(long, allow_hyphen_values = true)]
        rod: Option<String>,
        /// The μa search range "lo,hi".
        #[arg(long, default_value = "0,1.5", allow_hyphen_values = true)]
        mu_a: String,
        /// The μb search range "lo,hi".
        #[arg(long, default_value = "0.2,5", allow_hyphen_values = true)]
        mu_b: String,
        /// The known pulse energy.
        #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
        energy: f64,
        /// The known delay of the pulse's entry (3/4 for the microgeometry worlds).
        #[arg(long, default_value_t = MICRO_DELAY, allow_hyphen_values = true)]
        delay: f64,
    },
    /// Velocity of a receding mirror behind a partial front interface (the cavity of
    /// `tprf::inverse::velocity`), from a simulated measurement of its first returns: matching
    /// on the time train and on the returns' wavelengths, with CRBs against the number of
    /// returns used.
    Velocity(velocity::VelocityArgs),
}

#[derive(Args)]
struct Input {
    /// A measurement JSON file.
    measurement: Option<PathBuf>,
    /// Simulate the measurement of this world (observer 0) instead.
    #[arg(long)]
    simulate: Option<PathBuf>,
    /// The light pulse of a simulation (a Gaussian: `gaussian:SIGMA`).
    #[arg(long, default_value = "gaussian:0.02", allow_hyphen_values = true)]
    pulse: String,
    /// The bins of a simulation, "start,width,count".
    #[arg(long, default_value = "0,0.01,400", allow_hyphen_values = true)]
    bins: String,
    /// Noise sources of a simulation (e.g. gaussian:0.001); repeatable.
    #[arg(long, allow_hyphen_values = true)]
    noise: Vec<String>,
    /// The noise seed of a simulation.
    #[arg(long, default_value_t = 7)]
    seed: u64,
    /// The read-noise σ of the likelihood (default: the measurement's Gaussian noise).
    #[arg(long, allow_hyphen_values = true)]
    sigma: Option<f64>,
    /// Write the report here instead of standard output (`-` is standard output).
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// The work budget of the `layers` and `sss` fits: the largest number of bins they accept
    /// (every model evaluation integrates every bin). Default: 4000 for `sss`, 40000 for
    /// `layers`.
    #[arg(long)]
    max_bins: Option<usize>,
    /// A world given directly (by `tprf demo`) instead of a `--simulate` file.
    #[arg(skip)]
    preloaded: Option<World>,
}

/// The default `--max-bins` of `solve sss`: each of its ≈ 150 model evaluations integrates
/// every bin by adaptive quadrature (400 bins took 5.6 s, 10⁴ bins over 120 s on the shared
/// 2-core machine).
const SSS_MAX_BINS: usize = 4000;
/// The default `--max-bins` of `solve layers` (10⁵ bins took 17 s and 4·10⁵ 27 s).
const LAYERS_MAX_BINS: usize = 40_000;

impl Input {
    /// Refuses `bins` bins beyond the solver's work budget, naming it.
    fn check_bin_budget(&self, bins: usize, solver: &str, default: usize) -> Result<(), String> {
        let max = self.max_bins.unwrap_or(default);
        if bins > max {
            return Err(format!(
                "{bins} bins exceed the work budget of `solve {solver}` ({max} bins, --max-bins): \
                 every model evaluation of the fit integrates every bin; rebin the measurement \
                 (fewer, wider bins) or raise --max-bins"
            ));
        }
        Ok(())
    }

    /// The bin count of a simulation (`--bins`), if it parses.
    fn simulated_bins(&self) -> Option<usize> {
        self.bins.parse::<Bins>().ok().map(|b| b.count())
    }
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
        let simulate = self.simulate.is_some() || self.preloaded.is_some();
        match (&self.measurement, simulate) {
            (Some(_), true) => {
                Err("give a measurement file or --simulate WORLD.json, not both".into())
            }
            (None, false) => Err("give a measurement file or --simulate WORLD.json".into()),
            (Some(path), false) => {
                let m = tprf::io::load_measurement(path).map_err(|e| e.to_string())?;
                check_completeness(&m)?;
                Ok(Data {
                    measurement: m,
                    world: None,
                    train: None,
                })
            }
            (None, true) => {
                let world = self.world()?;
                let sensor = self.sensor()?;
                let (train, completeness) = simulate_train(&world, &sensor)?;
                let mut measurement = sensor
                    .measure(&train, self.seed)
                    .map_err(|e| e.to_string())?;
                measurement.completeness = Some(completeness);
                check_completeness(&measurement)?;
                Ok(Data {
                    measurement,
                    world: Some(world),
                    train: Some(train),
                })
            }
        }
    }

    /// The `--simulate` world (or the one given directly by the demo).
    fn world(&self) -> Result<World, String> {
        match (&self.preloaded, &self.simulate) {
            (Some(w), _) => Ok(w.clone()),
            (None, Some(path)) => load_world(path).map_err(|e| e.to_string()),
            (None, None) => Err("give --simulate WORLD.json".into()),
        }
    }

    fn noise_sigma(&self, m: &Measurement) -> Result<f64, String> {
        let s = self.sigma.or_else(|| {
            m.noise.iter().find_map(|n| match n {
                Noise::Gaussian { sigma } => Some(*sigma),
                _ => None,
            })
        });
        match (s, self.sigma.is_some()) {
            (Some(s), _) if s.is_finite() && s > 0.0 => Ok(s),
            (Some(s), true) => Err(format!(
                "--sigma = {s} is invalid: it must be finite and > 0"
            )),
            (Some(s), false) => Err(format!(
                "the measurement's Gaussian read noise has sigma = {s}, which cannot be the \
                 likelihood's σ (it must be finite and > 0): give --sigma"
            )),
            (None, _) => Err(
                "the measurement has no Gaussian read noise to take the likelihood's σ from: \
                 give --sigma"
                    .into(),
            ),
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

/// The train of observer 0, rendered complete for the sensor's bins
/// ([`Sensor::window_budget`]), and how complete it is.
fn simulate_train(
    world: &World,
    sensor: &Sensor,
) -> Result<(tprf::ImpulseTrain<f64>, Completeness), String> {
    let r = render::<f64>(world, &sensor.window_budget(&world.emitted_energy()))
        .map_err(|e| e.to_string())?;
    let in_flight = Exact::from_float(r.ledger.in_flight).unwrap_or_default();
    let train = r
        .tprfs
        .first()
        .map(|t| t.terms.train().to_f64())
        .ok_or_else(|| "the world has no observer".to_string())?;
    Ok((train, Completeness::of(sensor, &r.stop, &in_flight)))
}

/// The fraction of a measurement's signal above which energy missing from its train makes
/// `solve` refuse it (below, but above zero, it only notes it).
const MISSING_ENERGY_REFUSE: f64 = 1e-3;

/// Refuses a measurement whose train may miss a significant part of the energy inside its
/// bins (`completeness.missing_energy` of `tprf measure`), and notes a smaller loss.
fn check_completeness(m: &Measurement) -> Result<(), String> {
    let Some(c) = &m.completeness else {
        return Ok(());
    };
    if c.missing_energy_f64 <= 0.0 {
        return Ok(());
    }
    let ambient = exact_to_f64(&m.ambient);
    let signal: f64 = m
        .expected
        .iter()
        .zip(m.sampling.lengths_f64())
        .map(|(e, len)| (e - ambient * len).abs())
        .sum();
    let what = format!(
        "the measurement's train stopped early ({}): up to {:e} of energy may be missing from its bins (completeness.missing_energy), against {:e} of signal in them",
        serde_json::to_string(&c.stop).unwrap_or_default(),
        c.missing_energy_f64,
        signal
    );
    if c.missing_energy_f64 > MISSING_ENERGY_REFUSE * signal {
        Err(format!(
            "{what}; that is more than {MISSING_ENERGY_REFUSE:e} of the signal, so a fit to it would be biased: measure again with a larger budget (no --bounces, a larger --max-events or --max-memory)"
        ))
    } else {
        ui::note(&format!("note: {what}"));
        Ok(())
    }
}

/// (position, reflectance) pairs of a stack, for figures.
fn pairs(t: &Stack<f64>) -> Vec<(f64, f64)> {
    t.positions
        .iter()
        .copied()
        .zip(t.reflectances.iter().copied())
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
    // The search ranges, checked up front, named by their options.
    setup.matcher().map_err(|e| {
        e.to_string()
            .replace("`depth_range`", "--depth-range")
            .replace("`reflectance_range`", "--reflectance-range")
    })?;
    let snr = detection_snr(&m.noisy, &setup.bins, setup.pulse_sigma, setup.noise_sigma);
    if snr < DETECTION_SNR {
        return Err(format!(
            "no signal: the measurement holds no pulse (its largest matched-filter signal-to-noise ratio is {snr:.2}, below {DETECTION_SNR} for a pulse of σ = {} and read noise σ = {}), so there is no surface to range",
            setup.pulse_sigma, setup.noise_sigma
        ));
    }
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
        if input.simulate.is_none() && input.preloaded.is_none() {
            return Err(
                "--exact needs --simulate WORLD.json (the exact train of the world)".into(),
            );
        }
        let world = input.world()?;
        let truth = Stack::partials(&world);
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
        let (p, rs) = recover_exact(&train, &horizon, Some(n)).map_err(|e| match e {
            tprf::inverse::InverseError::TooShort {
                resolved, expected, ..
            } => format!(
                "--interfaces {expected}: the world's exact train resolves only {resolved} \
                 interfaces up to t = {} (past its last interface); the world has fewer \
                 interfaces of this kind than asked for",
                tprf::format_exact(&horizon)
            ),
            other => other.to_string(),
        })?;
        let recovered = layered_world(&p, &rs).map_err(|e| e.to_string())?;
        let equal = recovered.interfaces == world.spec().interfaces;
        let v = SolveReport::ExactLayers(ExactLayersReport::new(
            Stack {
                positions: p.iter().map(tprf::format_exact).collect(),
                reflectances: rs.iter().map(tprf::format_exact).collect(),
            },
            truth,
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
    if input.measurement.is_none() {
        if let Some(bins) = input.simulated_bins() {
            input.check_bin_budget(bins, "layers", LAYERS_MAX_BINS)?;
        }
    }
    let data = input.load()?;
    let m = &data.measurement;
    check_samples(m)?;
    input.check_bin_budget(m.noisy.len(), "layers", LAYERS_MAX_BINS)?;
    let sigma_pulse = gaussian_sigma(m)?;
    let sigma = input.noise_sigma(m)?;
    let sensor = sensor_of(m)?;
    let est = recover_noisy(&m.noisy, &sensor, sigma_pulse, sigma, n).map_err(|e| e.to_string())?;
    let v = SolveReport::Layers(LayersReport::new(
        &est,
        data.world.as_ref().map(Stack::partials),
    ));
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
    if input.measurement.is_none() {
        if let Some(bins) = input.simulated_bins() {
            input.check_bin_budget(bins, "sss", SSS_MAX_BINS)?;
        }
    }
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
    input.check_bin_budget(m.noisy.len(), "sss", SSS_MAX_BINS)?;
    let (a, b) = (pair("mu-a", mu_a)?, pair("mu-b", mu_b)?);
    let setup = SssSetup {
        sensor: sensor_of(m)?,
        energy,
        delay,
        noise_sigma: input.noise_sigma(m)?,
        mu_a: (a.0, a.1, 11),
        mu_b: (b.0, b.1, 11),
    };
    let mut matcher = setup.matcher().map_err(|e| {
        e.to_string()
            .replace("`mu_a`", "--mu-a")
            .replace("`mu_b`", "--mu-b")
            .replace("`delay`", "--delay")
    })?;
    matcher.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let r = matcher.solve(&m.noisy).map_err(|e| e.to_string())?;
    let v = SolveReport::Sss(SssReport::new(truth, &r));
    Ok((v, Some(r), data))
}

/// Runs `tprf solve …`.
pub fn run(args: &SolveArgs) -> Result<(), String> {
    // Every output path is checked before the work starts.
    let mut outputs = Outputs::new();
    let mut velocity_figure = None;
    let id = match &args.app {
        App::Range { input, .. } | App::Layers { input, .. } | App::Sss { input, .. } => {
            for path in [&input.measurement, &input.simulate].into_iter().flatten() {
                outputs.input(path);
            }
            outputs
                .add(output_path(&input.output))
                .map_err(|e| format!("-o {e}"))?
        }
        App::Velocity(a) => {
            let id = outputs
                .add(output_path(&a.output))
                .map_err(|e| format!("-o {e}"))?;
            if let Some(path) = &a.plot {
                let format = ImageFormat::from_path(path).map_err(|e| format!("--plot {e}"))?;
                let fid = outputs.add(path).map_err(|e| format!("--plot {e}"))?;
                velocity_figure = Some((fid, format));
            }
            id
        }
    };
    let v = match &args.app {
        App::Range {
            input,
            depth_range,
            reflectance_range,
        } => solve_range(input, depth_range, reflectance_range)?.0,
        App::Layers {
            input,
            interfaces,
            exact,
        } => solve_layers(input, *interfaces, *exact)?.0,
        App::Sss {
            input,
            rod,
            mu_a,
            mu_b,
            energy,
            delay,
        } => solve_sss(input, rod, mu_a, mu_b, *energy, *delay)?.0,
        App::Velocity(a) => {
            let (v, image) = velocity::solve_velocity(a, velocity_figure.map(|(_, f)| f))?;
            if let (Some((fid, _)), Some(bytes)) = (velocity_figure, image) {
                outputs.set(fid, bytes);
            }
            v
        }
    };
    outputs.set(id, json_text(&v)?);
    outputs.commit().map_err(|e| e.to_string())
}

fn input(world: &World, pulse: &str, bins: &str, noise: &str) -> Input {
    Input {
        measurement: None,
        simulate: None,
        preloaded: Some(world.clone()),
        pulse: pulse.into(),
        bins: bins.into(),
        noise: vec![noise.into()],
        seed: 7,
        sigma: None,
        output: None,
        max_bins: None,
    }
}

fn plot_fit(
    target: impl ImageTarget,
    title: &str,
    m: &Measurement,
    fit: &[f64],
) -> Result<(), tprf::plot::PlotError> {
    let w = m.sampling.windows_f64();
    let c = |i: usize| 0.5 * (w[i].0 + w[i].1);
    plot_lines(
        target,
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
}

fn plot_profiles(
    stage: &mut Stage,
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
        let title = format!(
            "{stem}: likelihood slice of {} (estimate {:.5})",
            p.parameter, r.estimate[k]
        );
        stage.figure(&format!("solve/{stem}-profile-{}.png", p.parameter), |t| {
            plot_lines(t, &title, p.parameter, "NLL − min", &s, false, false)
        })?;
    }
    Ok(())
}

/// A report as a JSON value, for the demo's one-line summaries.
fn view(v: &SolveReport) -> serde_json::Value {
    serde_json::to_value(v).unwrap_or_default()
}

/// The solve part of `tprf demo`: a small run of each application, with JSON reports and
/// plots under `out/solve/`, staged in the demo's outputs.
pub fn demo(stage: &mut Stage) -> Result<(), String> {
    let save_world = |stage: &mut Stage, name: &str, w: &World| -> Result<(), String> {
        stage.data(&format!("solve/{name}"), json_text(w.spec())?)
    };
    let write = |stage: &mut Stage, name: &str, v: &SolveReport| -> Result<(), String> {
        stage.data(&format!("solve/{name}"), json_text(v)?)
    };

    // Range.
    let w = first_surface_world(0.7713, 0.3, None).map_err(|e| e.to_string())?;
    save_world(stage, "range-world.json", &w)?;
    let (v, r, data) = solve_range(
        &input(&w, "gaussian:0.05", "0,0.01,300", "gaussian:0.002"),
        "0.4,1.1",
        "0.05,0.8",
    )?;
    write(stage, "range.json", &v)?;
    if let Some(r) = r {
        stage.figure("solve/range-fit.png", |t| {
            plot_fit(
                t,
                "range: measurement and matched fit",
                &data.measurement,
                &r.fitted,
            )
        })?;
        plot_profiles(stage, "range", &r, &BTreeMap::from([("depth", 0.7713)]))?;
    }
    let _ = writeln!(stage.summary, "solve range: {}", view(&v)["estimators"]);

    // Layers, exact and noisy.
    let q = |n: i64, d: i64| Exact::new(n.into(), d.into());
    let spec = layered_world(&[q(1, 4), q(1, 2), q(7, 8)], &[q(3, 10), q(1, 5), q(2, 5)])
        .map_err(|e| e.to_string())?;
    let w = spec.build().map_err(|e| e.to_string())?;
    save_world(stage, "layers-world.json", &w)?;
    let (v, _, _) = solve_layers(
        &input(&w, "gaussian:0.02", "0,0.01,400", "gaussian:0.001"),
        3,
        true,
    )?;
    write(stage, "layers-exact.json", &v)?;
    let j = view(&v);
    let _ = writeln!(
        stage.summary,
        "solve layers --exact: {} (equal: {})",
        j["estimate"], j["recovered_world_equals_original"]
    );
    let (v, r, data) = solve_layers(
        &input(&w, "gaussian:0.02", "0,0.01,400", "gaussian:0.001"),
        3,
        false,
    )?;
    write(stage, "layers-noisy.json", &v)?;
    if let Some(r) = &r {
        stage.figure("solve/layers-fit.png", |t| {
            plot_fit(
                t,
                "layers: measurement and matched stack",
                &data.measurement,
                &r.fitted,
            )
        })?;
        let truth = pairs(&Stack::partials(&w));
        let recovered: Vec<(f64, f64)> = match &v {
            SolveReport::Layers(l) => pairs(&l.estimate),
            _ => Vec::new(),
        };
        let series = [
            Series::stems("truth", truth.clone()),
            Series::marks("recovered", recovered),
        ];
        stage.figure("solve/layers-world.png", |t| {
            plot_lines(
                t,
                "layers: recovered interfaces against the truth",
                "position x",
                "reflectance R",
                &series,
                false,
                false,
            )
        })?;
    }
    let j = view(&v);
    let _ = writeln!(
        stage.summary,
        "solve layers: {} (errors {})",
        j["estimate"], j["errors"]
    );

    // SSS from the engine's microgeometry world (dx = 1/80).
    let rod = RodModel::new(0.3, 2.0).map_err(|e| e.to_string())?;
    let w = microgeometry_world(&rod, 80, 161).map_err(|e| e.to_string())?;
    save_world(stage, "sss-microgeometry-world.json", &w)?;
    let (mut v, r, data) = solve_sss(
        &input(&w, "gaussian:0.05", "0,0.05,80", "gaussian:0.0002"),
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
    write(stage, "sss.json", &v)?;
    if let Some(r) = r {
        stage.figure("solve/sss-fit.png", |t| {
            plot_fit(
                t,
                "sss: microgeometry measurement and matched rod",
                &data.measurement,
                &r.fitted,
            )
        })?;
        plot_profiles(
            stage,
            "sss",
            &r,
            &BTreeMap::from([("mu_a", 0.3), ("mu_b", 2.0)]),
        )?;
    }
    let _ = writeln!(stage.summary, "solve sss: {}", view(&v)["estimate"]);
    Ok(())
}
