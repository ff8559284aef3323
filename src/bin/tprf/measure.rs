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

use crate::{json_text, output_path, ui, BudgetArgs};
use clap::Args;
use num_traits::Zero;
use serde::Serialize;
use std::path::PathBuf;
use tprf::io::load_world;
use tprf::io::output::Outputs;
use tprf::line::render;
use tprf::plot::{plot_tprf, Image, ImageFormat, ImageTarget, Overlay};
use tprf::sensor::{
    output, Bins, Completeness, Envelope, Measurement, Noise, OutputFormat, Sensor,
};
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
    #[arg(
        long,
        default_value = "dirac",
        value_name = "SPEC",
        allow_hyphen_values = true
    )]
    pulse: Envelope,
    /// The detector response (impulse response / timing jitter), same syntax as --pulse.
    #[arg(
        long,
        default_value = "dirac",
        value_name = "SPEC",
        allow_hyphen_values = true
    )]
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
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    noise: Vec<Noise>,
    /// The seed of the noise.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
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
        return Err(
            "--format npy writes a binary file: give -o FILE.npy (or -o - for standard output)"
                .into(),
        );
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
        s = s.with_ambient(flux.clone()).map_err(|e| {
            let flux = tprf::scalar::shorten(&tprf::format_exact(flux));
            format!("--ambient {flux}: {e}")
        })?;
    }
    for n in &args.noise {
        s = s
            .with_noise(n.clone())
            .map_err(|e| format!("--noise: {e}"))?;
    }
    Ok(s)
}

/// The estimated memory of one bin of a measurement: its f64 values, its exact value and its
/// output text.
const BYTES_PER_SAMPLE: u64 = 256;

/// The figure: the stems of the train, the noisy bins and the expected bin values.
pub(crate) fn plot_measurement<S: Scalar>(
    target: impl ImageTarget,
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
    plot_tprf(target, title, train, Some(&overlay)).map_err(|e| e.to_string())
}

fn measure<S: Scalar>(
    args: &MeasureArgs,
    format: OutputFormat,
    mut outputs: Outputs,
) -> Result<(), String> {
    let data = outputs
        .add(output_path(&args.output))
        .map_err(|e| format!("-o {e}"))?;
    let figure = match &args.plot {
        Some(path) => Some((
            outputs.add(path).map_err(|e| format!("--plot {e}"))?,
            ImageFormat::from_path(path).map_err(|e| format!("--plot {e}"))?,
        )),
        None => None,
    };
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
    // By default the train is rendered complete for the bins: to the sensor's horizon, with
    // no bounce limit, up to a relative energy tolerance; the options given override that.
    let budget = args
        .budget
        .over(sensor.window_budget(&world.emitted_energy()))?;
    // Every bin holds an expected and a noisy f64 (an exact value too, for box and Dirac
    // kernels) and a line of output text: checked against the memory budget before any of it
    // is allocated.
    let samples = sensor.sampling().len() as u64;
    if let Some(limit) = budget.max_memory {
        if samples.saturating_mul(BYTES_PER_SAMPLE) > limit {
            return Err(format!(
                "--bins: {samples} bins need about {} bytes ({BYTES_PER_SAMPLE} per bin), more than the memory budget of {limit} bytes (--max-memory)",
                samples.saturating_mul(BYTES_PER_SAMPLE)
            ));
        }
    }
    if let Some(h) = &budget.horizon {
        if *h < args.bins.end() {
            ui::note(&format!(
                "note: --horizon {} ends before the last bin ({}): later impulses are left out",
                tprf::format_exact(h),
                tprf::format_exact(&args.bins.end())
            ));
        }
    }
    let r = render::<S>(&world, &budget).map_err(|e| e.to_string())?;
    let in_flight = r
        .ledger
        .in_flight
        .to_exact()
        .unwrap_or_else(|| Exact::from_integer(0.into()));
    let completeness = Completeness::of(&sensor, &r.stop, &in_flight);
    if !completeness.missing_energy.is_zero() {
        ui::note(&format!(
            "note: the render stopped ({}) before the end of the bins: up to {:e} of energy may be missing from them (recorded as completeness.missing_energy)",
            serde_json::to_string(&r.stop.reason).unwrap_or_default(),
            completeness.missing_energy_f64
        ));
    }
    let tprf = &r.tprfs[index];
    let train = tprf.terms.train();
    let mut m = sensor
        .measure(&train, args.seed)
        .map_err(|e| format!("measuring observer {}: {e}", tprf.observer))?;
    m.completeness = Some(completeness);
    if let Some((id, format)) = figure {
        let title = format!(
            "{}: observer {}, pulse {}, response {}",
            world.name(),
            tprf.observer,
            sensor.pulse(),
            sensor.response()
        );
        let mut image = Image::new(format);
        plot_measurement(&mut image, &title, &tprf.terms, &m, &args.bins)
            .map_err(|e| format!("--plot: {e}"))?;
        outputs.set(id, image.bytes);
    }
    let bytes = match format {
        OutputFormat::Json => {
            let report = MeasureReport {
                world: world.name(),
                observer: &tprf.observer,
                mode: r.mode,
                stop: &r.stop,
                train_terms: train.terms().len(),
                measurement: &m,
            };
            json_text(&report)?.into_bytes()
        }
        format => {
            let mut bytes = Vec::new();
            output::write_to(&m, format, &mut bytes).map_err(|e| e.to_string())?;
            bytes
        }
    };
    outputs.set(data, bytes);
    outputs.commit().map_err(|e| e.to_string())?;
    ui::note(&format!(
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
    ));
    Ok(())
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
    let mut outputs = Outputs::new();
    outputs.input(&args.world);
    if args.f64 {
        measure::<f64>(&args, format, outputs)
    } else {
        measure::<Exact>(&args, format, outputs)
    }
}
