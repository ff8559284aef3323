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
use tprf::line::closed_form::{ClosedForm, ClosedFormOptions, CompleteMeasurement};
use tprf::line::render;
use tprf::plot::{plot_tprf, Overlay, Stems};
use tprf::sensor::{output, Bins, Envelope, Measurement, Noise, OutputFormat, Sensor};
use tprf::{parse_exact, Exact, Scalar, Stop};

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
    /// The world file (JSON): a 1D world or a 2D scene (`"dimension": 2`).
    pub(crate) world: PathBuf,
    /// The observer to measure (default: the world's first observer). In a 2D scene, a
    /// camera gives a streak image: every pixel measured into the bins (pixels × bins).
    #[arg(long)]
    pub(crate) observer: Option<String>,
    #[command(flatten)]
    pub(crate) budget: BudgetArgs,
    /// Compute the train in f64 instead of exact rationals (no exact expectations then).
    #[arg(long)]
    pub(crate) f64: bool,
    /// The light pulse envelope: dirac, box:WIDTH, gaussian:SIGMA or exp:DECAY (optical path
    /// length, or with a time unit such as gaussian:50ps).
    #[arg(long, default_value = "dirac", value_name = "SPEC")]
    pub(crate) pulse: Envelope,
    /// The detector response (impulse response / timing jitter), same syntax as --pulse.
    #[arg(long, default_value = "dirac", value_name = "SPEC")]
    pub(crate) response: Envelope,
    /// The bins: START,WIDTH,COUNT in optical path length, or with a time unit
    /// (e.g. 0,0.01,1000 or 0,10ps,2000).
    #[arg(long, value_name = "START,WIDTH,COUNT", allow_hyphen_values = true)]
    pub(crate) bins: Bins,
    /// Ambient flux: energy per unit optical path length added to every bin (e.g. 1/100).
    #[arg(long, value_name = "FLUX", value_parser = parse_flux, allow_hyphen_values = true)]
    pub(crate) ambient: Option<Exact>,
    /// A noise source, applied in order shot/dark, Gaussian, quantisation (repeatable):
    /// gaussian:SIGMA, shot:scale=K or shot:wavelength=M, dark:rate=R,scale=K,
    /// quantise:bits=B,full_scale=F.
    #[arg(long, value_name = "SPEC")]
    pub(crate) noise: Vec<Noise>,
    /// The seed of the noise.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// The output format (default: from the extension of -o, else json).
    #[arg(long, value_name = "json|csv|npy")]
    pub(crate) format: Option<OutputFormat>,
    /// Write to this file instead of standard output (required for npy).
    #[arg(long, short)]
    pub(crate) output: Option<PathBuf>,
    /// Also draw the TPRF stems with the measurement over them (.svg or .png).
    #[arg(long, value_name = "FILE")]
    pub(crate) plot: Option<PathBuf>,
    /// Render the train by the recurrence of the closed form instead of the event engine
    /// (every bounce count summed: --bounces does not apply).
    #[arg(long)]
    pub(crate) closed_form: bool,
    /// Measure the complete, infinite train by the closed form: box/Dirac kernels give
    /// every bin exactly (no truncation), the energy after the last bin (`after`), and any
    /// kernel an exact bound on the truncation error (`truncation_bound`). JSON only, exact.
    #[arg(long)]
    pub(crate) complete: bool,
    /// With --closed-form or --complete: the largest degree of Q (in quanta) to accept.
    #[arg(long, default_value_t = tprf::line::closed_form::DEFAULT_MAX_DEGREE)]
    pub(crate) max_degree: usize,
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
pub(crate) fn output_format(args: &MeasureArgs) -> Result<OutputFormat, String> {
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
pub(crate) fn sensor(args: &MeasureArgs) -> Result<Sensor, String> {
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
pub(crate) fn plot_measurement(
    path: &Path,
    title: &str,
    train: &impl Stems,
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
    if args.complete {
        return complete(args, &world, index, &sensor, format);
    }
    let (train, observer, stop) = if args.closed_form {
        let cf = ClosedForm::new(
            &world,
            &ClosedFormOptions::default().with_max_degree(args.max_degree),
        )
        .map_err(|e| format!("{}: {e}", world.name()))?;
        let mut b = tprf::Budget::new()
            .with_horizon(budget.horizon.clone().expect("set above"))
            .with_max_events(budget.max_events);
        b.max_terms = budget.max_terms;
        let r = cf.render::<S>(&b).map_err(|e| e.to_string())?;
        let s = r
            .tprfs
            .into_iter()
            .nth(index)
            .expect("one train per observer");
        let stop = Stop {
            reason: r.reason,
            events: r.steps,
            peak_live_wavefronts: 0,
            complete_until: r.complete_until,
        };
        (s.train, s.observer, stop)
    } else {
        let r = render::<S>(&world, &budget).map_err(|e| e.to_string())?;
        let tprf = r
            .tprfs
            .into_iter()
            .nth(index)
            .expect("one train per observer");
        (tprf.terms.train(), tprf.observer, r.stop)
    };
    let m = sensor
        .measure(&train, args.seed)
        .map_err(|e| format!("measuring observer {observer}: {e}"))?;
    let mode = S::MODE;
    eprintln!(
        "{}: observer {}: {} impulses (stop: {:?}), {} bins, kernel {} ∗ {}{}",
        world.name(),
        observer,
        train.terms().len(),
        stop.reason,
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
            observer,
            sensor.pulse(),
            sensor.response()
        );
        plot_measurement(path, &title, &train, &m, &args.bins)
            .map_err(|e| format!("--plot: {e}"))?;
    }
    match (format, &args.output) {
        (OutputFormat::Json, output) => {
            let report = MeasureReport {
                world: world.name(),
                observer: &observer,
                mode,
                stop: &stop,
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

/// The JSON report of `--complete`.
#[derive(Serialize)]
struct CompleteReport<'a> {
    world: &'a str,
    observer: &'a str,
    mode: &'static str,
    engine: &'static str,
    #[serde(flatten)]
    complete: &'a CompleteMeasurement,
}

/// `tprf measure --complete`: the complete train by the closed form.
fn complete(
    args: &MeasureArgs,
    world: &tprf::line::World,
    index: usize,
    sensor: &Sensor,
    format: OutputFormat,
) -> Result<(), String> {
    if format != OutputFormat::Json {
        return Err(
            "--complete writes the after bin and the truncation bound beside the bins: it needs --format json (or drop --complete)"
                .into(),
        );
    }
    if args.f64 {
        return Err("--complete is exact: drop --f64".into());
    }
    let cf = ClosedForm::new(
        world,
        &ClosedFormOptions::default().with_max_degree(args.max_degree),
    )
    .map_err(|e| format!("{}: {e}", world.name()))?;
    let t = &cf.transfers()[index];
    let horizon = args.budget.budget()?.horizon;
    let m = t
        .measure(sensor, args.seed, horizon.as_ref(), args.budget.max_events)
        .map_err(|e| format!("observer {}: {e}", t.observer()))?;
    if let Some(path) = &args.plot {
        let budget = tprf::Budget::new()
            .with_horizon(m.horizon.clone())
            .with_max_events(args.budget.max_events);
        let r = cf.render::<Exact>(&budget).map_err(|e| e.to_string())?;
        let title = format!(
            "{}: observer {} (complete train), pulse {}, response {}",
            world.name(),
            t.observer(),
            sensor.pulse(),
            sensor.response()
        );
        plot_measurement(
            path,
            &title,
            &r.tprfs[index].train,
            &m.measurement,
            &args.bins,
        )
        .map_err(|e| format!("--plot: {e}"))?;
    }
    let report = CompleteReport {
        world: world.name(),
        observer: t.observer(),
        mode: "exact",
        engine: "the recurrence of the closed form, with the exact tail",
        complete: &m,
    };
    emit(
        &args.output,
        &serde_json::to_string_pretty(&report).map_err(|e| e.to_string())?,
    )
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
    if crate::plane::is_scene(&args.world)? {
        return crate::plane::measure(&args, format);
    }
    if args.f64 {
        measure::<f64>(&args, format)
    } else {
        measure::<Exact>(&args, format)
    }
}
