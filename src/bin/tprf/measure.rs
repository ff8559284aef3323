//! `tprf measure`: render one observer's TPRF and measure it with a simulated sensor
//! (pulse ∗ detector response, box bins, ambient light, noise), as JSON, CSV or `.npy`,
//! optionally with a figure of the TPRF stems under the measurement.
//!
//! ```text
//! tprf measure WORLD.json --bins START,WIDTH,COUNT [--observer NAME] [--pulse SPEC]
//!     [--response SPEC] [--ambient FLUX] [--noise SPEC]... [--seed N]
//!     [--format json|csv|npy] [-o FILE] [--plot FILE.svg|FILE.png] [budget options]
//! ```
//!
//! The train is computed exactly (unless `--f64`), so a box or Dirac pulse and response with
//! box bins give exact rational expectations (`expected_exact` in the JSON, the
//! `expected_exact` column of the CSV).

use crate::{emit, BudgetArgs};
use clap::Args;
use serde::Serialize;
use std::path::{Path, PathBuf};
use tprf::io::load_world;
use tprf::line::render;
use tprf::plot::{plot_tprf, Overlay};
use tprf::sensor::{output, Bins, Envelope, Measurement, Noise, OutputFormat, Sensor};
use tprf::{parse_exact, Exact, LayeredTrain, Scalar, Stop};

/// The options of `tprf measure`.
#[derive(Args)]
#[command(after_help = "\
Without --horizon the train is rendered to the end of the last bin plus the kernel's reach \
before an impulse. Dirac and box pulses and responses give exact expectations \
(expected_exact); Gaussian and exponential ones are evaluated in f64 closed forms.

Example:
  tprf measure examples/worlds/seed-two-walls.json --pulse gaussian:0.05 \\
      --bins 0,0.01,1600 --ambient 1/100 --noise shot:scale=1e5 --noise gaussian:0.0005 \\
      --seed 7 -o m.csv --plot m.png")]
pub struct MeasureArgs {
    /// The world file (JSON).
    world: PathBuf,
    /// The observer to measure (default: the world's first observer).
    #[arg(long)]
    observer: Option<String>,
    #[command(flatten)]
    budget: BudgetArgs,
    /// Compute the train in f64 instead of exact rationals (no exact expectations then).
    #[arg(long)]
    f64: bool,
    /// The light pulse envelope: dirac, box:WIDTH, gaussian:SIGMA or exp:DECAY (optical path
    /// length, or with a time unit such as gaussian:50ps).
    #[arg(long, default_value = "dirac", value_name = "SPEC")]
    pulse: Envelope,
    /// The detector response (impulse response / timing jitter), same syntax as --pulse.
    #[arg(long, default_value = "dirac", value_name = "SPEC")]
    response: Envelope,
    /// The bins: START,WIDTH,COUNT in optical path length, or with a time unit
    /// (e.g. 0,0.01,1000 or 0,10ps,2000).
    #[arg(long, value_name = "START,WIDTH,COUNT", allow_hyphen_values = true)]
    bins: Bins,
    /// Ambient flux: energy per unit optical path length added to every bin (e.g. 1/100).
    #[arg(long, value_name = "FLUX", value_parser = parse_flux, allow_hyphen_values = true)]
    ambient: Option<Exact>,
    /// A noise source, applied in order shot/dark, Gaussian, quantisation (repeatable):
    /// gaussian:SIGMA, shot:scale=K or shot:wavelength=M, dark:rate=R,scale=K,
    /// quantise:bits=B,full_scale=F.
    #[arg(long, value_name = "SPEC")]
    noise: Vec<Noise>,
    /// The seed of the noise.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The output format (default: from the extension of -o, else json).
    #[arg(long, value_name = "json|csv|npy")]
    format: Option<OutputFormat>,
    /// Write to this file instead of standard output (required for npy).
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Also draw the TPRF stems with the measurement over them (.svg or .png).
    #[arg(long, value_name = "FILE")]
    plot: Option<PathBuf>,
}

fn parse_flux(s: &str) -> Result<Exact, String> {
    parse_exact(s).map_err(|e| e.to_string())
}

/// The JSON report: where the train came from, then the measurement itself (flattened, so
/// the document also reads back as a [`Measurement`]).
#[derive(Serialize)]
struct MeasureReport<'a> {
    world: &'a str,
    observer: &'a str,
    mode: &'static str,
    stop: &'a Stop,
    train_terms: usize,
    #[serde(flatten)]
    measurement: &'a Measurement,
}

/// The format to write: `--format`, else the extension of `-o`, else JSON.
fn output_format(args: &MeasureArgs) -> Result<OutputFormat, String> {
    let format = match (args.format, &args.output) {
        (Some(f), _) => f,
        (None, Some(path)) => match path.extension().and_then(|e| e.to_str()) {
            Some(ext) => ext.parse().map_err(|_| {
                format!(
                    "-o {}: cannot tell the format from the extension {ext:?}; \
                     give --format json|csv|npy",
                    path.display()
                )
            })?,
            None => OutputFormat::Json,
        },
        (None, None) => OutputFormat::Json,
    };
    if format == OutputFormat::Npy && args.output.is_none() {
        return Err("--format npy writes a binary file: give -o FILE.npy".into());
    }
    Ok(format)
}

/// The sensor described by the options.
fn sensor(args: &MeasureArgs) -> Result<Sensor, String> {
    let mut s = Sensor::new(
        args.pulse.clone(),
        args.response.clone(),
        args.bins.clone().into(),
    )
    .map_err(|e| format!("--pulse {} --response {}: {e}", args.pulse, args.response))?;
    if let Some(flux) = &args.ambient {
        s = s
            .with_ambient(flux.clone())
            .map_err(|e| format!("--ambient {}: {e}", tprf::format_exact(flux)))?;
    }
    for n in &args.noise {
        s = s
            .with_noise(n.clone())
            .map_err(|e| format!("--noise: {e}"))?;
    }
    Ok(s)
}

/// The figure: the stems of the train, the noisy bins and the expected bin values.
pub(crate) fn plot_measurement<S: Scalar>(
    path: &Path,
    title: &str,
    train: &LayeredTrain<Exact, S>,
    m: &Measurement,
    bins: &Bins,
) -> Result<(), String> {
    let expected = m
        .sampling
        .windows_f64()
        .iter()
        .zip(&m.expected)
        .map(|((a, b), e)| (0.5 * (a + b), *e))
        .collect();
    let overlay = Overlay::curve("expected", expected)
        .with_bins(bins.clone(), m.noisy.clone())
        .with_legend("expected bin values", "measured bin values, noisy");
    plot_tprf(path, title, train, Some(&overlay)).map_err(|e| e.to_string())
}

fn measure<S: Scalar>(args: &MeasureArgs, format: OutputFormat) -> Result<(), String> {
    let world = load_world(&args.world).map_err(|e| e.to_string())?;
    let names: Vec<&str> = world.observers().iter().map(|o| o.name.as_str()).collect();
    let index = match &args.observer {
        None if names.is_empty() => {
            return Err(format!(
                "{}: the world has no observer to measure",
                args.world.display()
            ))
        }
        None => 0,
        Some(name) => names.iter().position(|n| n == name).ok_or_else(|| {
            format!(
                "--observer {name}: no such observer in {}; it has {}",
                args.world.display(),
                names.join(", ")
            )
        })?,
    };
    let sensor = sensor(args)?;
    let mut budget = args.budget.budget()?;
    let needed = sensor.horizon();
    match &budget.horizon {
        None => budget.horizon = Some(needed),
        Some(h) if *h < args.bins.end() => eprintln!(
            "note: --horizon {} ends before the last bin ({}): later impulses are left out",
            tprf::format_exact(h),
            tprf::format_exact(&args.bins.end())
        ),
        Some(_) => {}
    }
    let r = render::<S>(&world, &budget).map_err(|e| e.to_string())?;
    let tprf = &r.tprfs[index];
    let train = tprf.terms.train();
    let m = sensor
        .measure(&train, args.seed)
        .map_err(|e| format!("measuring observer {}: {e}", tprf.observer))?;
    eprintln!(
        "{}: observer {}: {} impulses (stop: {:?}), {} bins, kernel {} ∗ {}{}",
        world.name(),
        tprf.observer,
        train.terms().len(),
        r.stop.reason,
        m.len(),
        sensor.pulse(),
        sensor.response(),
        if m.expected_exact.is_some() {
            ", exact expectations"
        } else {
            ""
        }
    );
    if let Some(path) = &args.plot {
        let title = format!(
            "{}: observer {}, pulse {}, response {}",
            world.name(),
            tprf.observer,
            sensor.pulse(),
            sensor.response()
        );
        plot_measurement(path, &title, &tprf.terms, &m, &args.bins)
            .map_err(|e| format!("--plot: {e}"))?;
    }
    match (format, &args.output) {
        (OutputFormat::Json, output) => {
            let report = MeasureReport {
                world: world.name(),
                observer: &tprf.observer,
                mode: r.mode,
                stop: &r.stop,
                train_terms: train.terms().len(),
                measurement: &m,
            };
            let text = serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?;
            emit(output, &text)
        }
        (format, Some(path)) => output::write(&m, format, path).map_err(|e| e.to_string()),
        (format, None) => {
            let mut bytes = Vec::new();
            output::write_to(&m, format, &mut bytes).map_err(|e| e.to_string())?;
            let text = String::from_utf8(bytes).map_err(|e| e.to_string())?;
            emit(&None, text.trim_end())
        }
    }
}

/// Runs `tprf measure`.
pub fn run(args: MeasureArgs) -> Result<(), String> {
    let format = output_format(&args)?;
    if let Some(path) = &args.plot {
        match path.extension().and_then(|e| e.to_str()) {
            Some("svg" | "png") => {}
            _ => {
                return Err(format!(
                    "--plot {}: the figure's file name must end in .svg or .png",
                    path.display()
                ))
            }
        }
    }
    if args.f64 {
        measure::<f64>(&args, format)
    } else {
        measure::<Exact>(&args, format)
    }
}
