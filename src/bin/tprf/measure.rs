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
use tprf::io::output::Outputs;
use tprf::io::parse_world_file;
use tprf::line::closed_form::{ClosedForm, ClosedFormOptions, CompleteMeasurement};
use tprf::line::render;
use tprf::plot::{plot_tprf, Image, ImageFormat, ImageTarget, Overlay, Stems};
use tprf::sensor::{
    output, Bins, Completeness, Envelope, Measurement, Noise, OutputFormat, Sensor,
};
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
    #[arg(
        long,
        default_value = "dirac",
        value_name = "SPEC",
        allow_hyphen_values = true
    )]
    pub(crate) pulse: Envelope,
    /// The detector response (impulse response / timing jitter), same syntax as --pulse.
    #[arg(
        long,
        default_value = "dirac",
        value_name = "SPEC",
        allow_hyphen_values = true
    )]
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
    #[arg(long, value_name = "SPEC", allow_hyphen_values = true)]
    pub(crate) noise: Vec<Noise>,
    /// The seed of the noise.
    #[arg(long, default_value_t = 0, allow_hyphen_values = true)]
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
    /// Spectral worlds and worlds with moving interfaces: the emitted wavelengths in nm (a
    /// list 450,550,F, a band START:END:COUNT, or `visible`), measured together as by a
    /// detector with a flat spectral response. Default: the world's own (a spectral world's
    /// `wavelengths`, else `visible`; a moving world's `emitted_wavelength`).
    #[arg(long)]
    pub(crate) wavelengths: Option<String>,
    /// 2D scenes: also compute the multi-bounce diffuse layers 2..=K of the Lambertian
    /// segments (transient panel radiosity, resolved in --bins; capped by --bounces).
    #[arg(long, value_name = "K")]
    pub(crate) diffuse_layers: Option<u32>,
    /// With --diffuse-layers: the relative L1 change per layer at which refinement stops.
    #[arg(long, value_name = "TOL", default_value_t = 0.01)]
    pub(crate) diffuse_tolerance: f64,
    /// With --diffuse-layers: the most panels a refinement level may have.
    #[arg(long, value_name = "N", default_value_t = 20_000)]
    pub(crate) diffuse_panels: usize,
}

fn parse_flux(s: &str) -> Result<Exact, String> {
    parse_exact(s).map_err(|e| e.to_string())
}

/// The JSON report: where the train came from, then the measurement itself (flattened, so
/// the document also reads back as a [`Measurement`]).
#[derive(Serialize)]
pub(crate) struct MeasureReport<'a> {
    pub(crate) world: &'a str,
    pub(crate) observer: &'a str,
    pub(crate) mode: &'static str,
    pub(crate) stop: &'a Stop,
    pub(crate) train_terms: usize,
    #[serde(flatten)]
    pub(crate) measurement: &'a Measurement,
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
        return Err(
            "--format npy writes a binary file: give -o FILE.npy (or -o - for standard output)"
                .into(),
        );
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
pub(crate) fn plot_measurement(
    target: impl ImageTarget,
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
    plot_tprf(target, title, train, Some(&overlay)).map_err(|e| e.to_string())
}

/// The index of `--observer` among `names` (the first observer when it is not given), or an
/// error naming the file and the observers it has; `what` is "world" or "scene".
pub(crate) fn observer_index<N: AsRef<str>>(
    args: &MeasureArgs,
    what: &str,
    names: &[N],
) -> Result<usize, String> {
    match &args.observer {
        None if names.is_empty() => Err(format!(
            "{}: the {what} has no observer to measure",
            args.world.display()
        )),
        None => Ok(0),
        Some(name) => names
            .iter()
            .position(|n| n.as_ref() == name)
            .ok_or_else(|| {
                let all: Vec<&str> = names.iter().map(|n| n.as_ref()).collect();
                format!(
                    "--observer {name}: no such observer in {}; it has {}",
                    args.world.display(),
                    all.join(", ")
                )
            }),
    }
}

fn measure<S: Scalar>(
    args: &MeasureArgs,
    text: &str,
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
    let world = parse_world_file(&args.world, text).map_err(|e| e.to_string())?;
    let names: Vec<&str> = world.observers().iter().map(|o| o.name.as_str()).collect();
    let index = observer_index(args, "world", &names)?;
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
    if args.complete {
        return complete(args, &world, index, &sensor, format, outputs, data, figure);
    }
    let (train, observer, stop, missing) = if args.closed_form {
        let cf = ClosedForm::new(
            &world,
            &ClosedFormOptions::default().with_max_degree(args.max_degree),
        )
        .map_err(|e| format!("{}: {e}", world.name()))?;
        let horizon = budget.horizon.clone().unwrap_or_else(|| sensor.horizon());
        let mut b = tprf::Budget::new()
            .with_horizon(horizon)
            .with_max_events(budget.max_events);
        b.max_terms = budget.max_terms;
        let r = cf.render::<S>(&b).map_err(|e| e.to_string())?;
        let s = r
            .tprfs
            .into_iter()
            .nth(index)
            .ok_or_else(|| "the closed form has no train for the observer".to_string())?;
        let stop = Stop {
            reason: r.reason,
            events: r.steps,
            peak_live_wavefronts: 0,
            complete_until: r.complete_until,
            omitted: Vec::new(),
        };
        // What this observer has still to receive after the train (exact mode); in f64
        // mode, or for a lossless loop, the whole emitted energy bounds it.
        let missing = s.missing.clone().unwrap_or_else(|| world.emitted_energy());
        (s.train, s.observer, stop, missing)
    } else {
        let r = render::<S>(&world, &budget).map_err(|e| e.to_string())?;
        let in_flight = r
            .ledger
            .in_flight
            .to_exact()
            .unwrap_or_else(|| Exact::from_integer(0.into()));
        let tprf = r
            .tprfs
            .into_iter()
            .nth(index)
            .ok_or_else(|| "the render has no train for the observer".to_string())?;
        (tprf.terms.train(), tprf.observer, r.stop, in_flight)
    };
    let completeness = Completeness::of(&sensor, &stop, &missing);
    if !completeness.missing_energy.is_zero() {
        ui::note(&format!(
            "note: the render stopped ({}) before the end of the bins: up to {:e} of energy may be missing from them (recorded as completeness.missing_energy)",
            serde_json::to_string(&stop.reason).unwrap_or_default(),
            completeness.missing_energy_f64
        ));
    }
    let mut m = sensor
        .measure(&train, args.seed)
        .map_err(|e| format!("measuring observer {observer}: {e}"))?;
    m.completeness = Some(completeness);
    if let Some((id, format)) = figure {
        let title = format!(
            "{}: observer {}, pulse {}, response {}",
            world.name(),
            observer,
            sensor.pulse(),
            sensor.response()
        );
        let mut image = Image::new(format);
        plot_measurement(&mut image, &title, &train, &m, &args.bins)
            .map_err(|e| format!("--plot: {e}"))?;
        outputs.set(id, image.bytes);
    }
    let bytes = match format {
        OutputFormat::Json => {
            let report = MeasureReport {
                world: world.name(),
                observer: &observer,
                mode: S::MODE,
                stop: &stop,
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
    ));
    Ok(())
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
#[allow(clippy::too_many_arguments)]
fn complete(
    args: &MeasureArgs,
    world: &tprf::line::World,
    index: usize,
    sensor: &Sensor,
    format: OutputFormat,
    mut outputs: Outputs,
    data: tprf::io::output::OutputId,
    figure: Option<(tprf::io::output::OutputId, ImageFormat)>,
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
    if let Some((id, image_format)) = figure {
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
        let mut image = Image::new(image_format);
        plot_measurement(
            &mut image,
            &title,
            &r.tprfs[index].train,
            &m.measurement,
            &args.bins,
        )
        .map_err(|e| format!("--plot: {e}"))?;
        outputs.set(id, image.bytes);
    }
    let report = CompleteReport {
        world: world.name(),
        observer: t.observer(),
        mode: "exact",
        engine: "the recurrence of the closed form, with the exact tail",
        complete: &m,
    };
    outputs.set(data, json_text(&report)?);
    outputs.commit().map_err(|e| e.to_string())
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
    let text = tprf::io::json::read_input(&args.world).map_err(|e| e.to_string())?;
    if tprf::plane::is_scene_json(&text) {
        if args.wavelengths.is_some() {
            return Err("--wavelengths: a 2D scene is not spectral".into());
        }
        return crate::plane::measure(&args, &text, format, outputs);
    }
    if let Some(k) = args.diffuse_layers {
        return Err(format!(
            "--diffuse-layers {k}: {} is not a 2D scene; diffuse layers are 2D only",
            args.world.display()
        ));
    }
    if let Some(kind) = crate::worlds::detect(&args.world, &text)? {
        return crate::worlds::measure(&args, &kind, format, outputs);
    }
    if args.wavelengths.is_some() {
        return Err(format!(
            "--wavelengths: {} is a plain 1D world (no index models or velocities); it is the same at every wavelength",
            args.world.display()
        ));
    }
    if args.f64 {
        measure::<f64>(&args, &text, format, outputs)
    } else {
        measure::<Exact>(&args, &text, format, outputs)
    }
}
