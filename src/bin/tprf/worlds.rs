//! `tprf render` and `tprf measure` of the 1D worlds beyond the plain one: worlds with moving
//! interfaces (a `MotionWorldSpec`: `{"world": …, "velocities": […]}`) and spectral worlds
//! (media with index models, values as tables over wavelength, optionally `velocities`).
//! Both write the shared `tprf-render/2` report and measure through the one sensor path.

use crate::measure::{observer_index, MeasureArgs, MeasureReport};
use crate::{json_text, output_path, ui};
use num_traits::Zero;
use std::path::Path;
use tprf::io::output::Outputs;
use tprf::io::RenderReport;
use tprf::line::motion::{
    measure_renders, render_motion, render_motion_spectral, MotionRender, MotionWorld,
    MotionWorldSpec,
};
use tprf::line::spectral::{parse_wavelengths, render_spectral, SpectralWorld, SpectralWorldSpec};
use tprf::response::ImpulseTrain;
use tprf::sensor::{output, Completeness, OutputFormat};
use tprf::{Budget, Exact, Scalar, Stop};

/// A world file that is not a plain 1D world.
#[allow(clippy::large_enum_variant)] // one per command, built once
pub(crate) enum Kind {
    /// A world with moving interfaces (plain media).
    Motion(MotionWorld),
    /// A spectral world (its `velocities` may make interfaces move).
    Spectral(SpectralWorld),
}

/// Reads `text` as a world with moving interfaces or a spectral world; `None` for anything
/// else (a plain world, or a file whose errors are those of a plain world).
pub(crate) fn detect(path: &Path, text: &str) -> Result<Option<Kind>, String> {
    let value: serde_json::Value = match serde_json::from_str(text) {
        Ok(v) => v,
        Err(_) => return Ok(None), // the plain parser names the syntax error
    };
    let in_file = |e: &dyn std::fmt::Display| format!("{}: {e}", path.display());
    if value.get("world").is_some() {
        let spec: MotionWorldSpec = tprf::io::json::from_str(text).map_err(|e| in_file(&e))?;
        return MotionWorld::from_spec(spec)
            .map(|w| Some(Kind::Motion(w)))
            .map_err(|e| in_file(&e));
    }
    if tprf::io::parse_world(text).is_ok() {
        return Ok(None);
    }
    // Only a file with something spectral in it (index models, tables, velocities, a
    // wavelength list) is read as a spectral world; any other file keeps the plain world's
    // errors (a plain world with R + T > 1 is a plain world's error, named in its file).
    let spectral = [
        "\"model\"",
        "\"table\"",
        "\"velocities\"",
        "\"wavelengths\"",
    ]
    .iter()
    .any(|k| text.contains(k));
    if !spectral {
        return Ok(None);
    }
    match tprf::io::json::from_str::<SpectralWorldSpec>(text) {
        Ok(spec) => SpectralWorld::new(spec)
            .map(|w| Some(Kind::Spectral(w)))
            .map_err(|e| in_file(&e)),
        Err(e) => Err(format!(
            "{} (read as a spectral world): {e}",
            path.display()
        )),
    }
}

/// The wavelengths to render: `--wavelengths`, else the world's own list, else (static
/// spectral worlds) `visible`.
fn wavelengths(kind: &Kind, option: Option<&str>) -> Result<Option<Vec<Exact>>, String> {
    if let Some(text) = option {
        return parse_wavelengths(text)
            .map(Some)
            .map_err(|e| format!("--wavelengths: {e}"));
    }
    Ok(match kind {
        Kind::Motion(_) => None,
        Kind::Spectral(w) if !w.wavelengths().is_empty() => Some(w.wavelengths()),
        Kind::Spectral(_) => {
            Some(parse_wavelengths("visible").map_err(|e| format!("wavelengths: {e}"))?)
        }
    })
}

/// The world's name and its observers' names.
fn names(kind: &Kind) -> (String, Vec<String>) {
    match kind {
        Kind::Motion(m) => (
            m.world().name().to_string(),
            m.world()
                .observers()
                .iter()
                .map(|o| o.name.clone())
                .collect(),
        ),
        Kind::Spectral(s) => (
            s.name().to_string(),
            s.spec().observers.iter().map(|o| o.name.clone()).collect(),
        ),
    }
}

/// A rendered world of either kind.
enum Rendered<S> {
    Motion(Vec<MotionRender<S>>, bool),
    Spectral(tprf::line::spectral::SpectralRender<S>),
}

fn render_kind<S: Scalar>(
    kind: &Kind,
    wavelengths: Option<Vec<Exact>>,
    budget: &Budget,
) -> Result<Rendered<S>, String> {
    match (kind, wavelengths) {
        (Kind::Motion(m), None) => Ok(Rendered::Motion(
            vec![render_motion::<S>(m, budget).map_err(|e| e.to_string())?],
            false,
        )),
        (Kind::Motion(m), Some(list)) => Ok(Rendered::Motion(
            render_motion_spectral::<S>(m, &list, budget).map_err(|e| e.to_string())?,
            true,
        )),
        (Kind::Spectral(s), list) => {
            let list = list.unwrap_or_default();
            if s.is_moving() {
                let first = list.first().ok_or("wavelengths: none given")?;
                let m = MotionWorld::spectral(s.clone(), first).map_err(|e| e.to_string())?;
                Ok(Rendered::Motion(
                    render_motion_spectral::<S>(&m, &list, budget).map_err(|e| e.to_string())?,
                    true,
                ))
            } else {
                Ok(Rendered::Spectral(
                    render_spectral::<S>(s, &list, budget).map_err(|e| e.to_string())?,
                ))
            }
        }
    }
}

/// `tprf render` of a world with moving interfaces or a spectral world: the report text.
pub(crate) fn render_report(
    kind: &Kind,
    option: Option<&str>,
    budget: &Budget,
    f64: bool,
) -> Result<String, String> {
    let list = wavelengths(kind, option)?;
    let (name, _) = names(kind);
    let report = if f64 {
        report_of(&name, budget, render_kind::<f64>(kind, list, budget)?)?
    } else {
        report_of(&name, budget, render_kind::<Exact>(kind, list, budget)?)?
    };
    json_text(&report)
}

fn report_of<S: Scalar>(
    name: &str,
    budget: &Budget,
    r: Rendered<S>,
) -> Result<RenderReport, String> {
    match r {
        Rendered::Motion(renders, by_wavelength) => {
            let approximate: usize = renders.iter().map(|r| r.approximate_rest_wavelengths).sum();
            if approximate > 0 {
                ui::note(&format!(
                    "note: {approximate} rest-frame wavelengths of moving interfaces were rounded to f64 (a Doppler factor that is not a rational square); recorded per wavelength as approximate_rest_wavelengths"
                ));
            }
            RenderReport::motion(name, budget, &renders, by_wavelength)
        }
        Rendered::Spectral(r) => RenderReport::spectral(name, budget, &r),
    }
    .map_err(|e| e.to_string())
}

/// `tprf measure` of a world with moving interfaces or a spectral world. Several wavelengths
/// are measured together, as a panchromatic detector with a flat spectral response sees them
/// (each wavelength emits the emitters' energy, as in the report's ledger); terms of moving
/// worlds have their pulse stretched by 1/D.
pub(crate) fn measure(
    args: &MeasureArgs,
    kind: &Kind,
    format: OutputFormat,
    outputs: Outputs,
) -> Result<(), String> {
    for (given, option) in [
        (args.plot.is_some(), "--plot"),
        (args.closed_form, "--closed-form"),
        (args.complete, "--complete"),
    ] {
        if given {
            return Err(format!(
                "{option}: not available for worlds with moving interfaces or spectral worlds (the closed form and the stem figure are of plain 1D worlds)"
            ));
        }
    }
    if args.f64 {
        measure_as::<f64>(args, kind, format, outputs)
    } else {
        measure_as::<Exact>(args, kind, format, outputs)
    }
}

fn measure_as<S: Scalar>(
    args: &MeasureArgs,
    kind: &Kind,
    format: OutputFormat,
    mut outputs: Outputs,
) -> Result<(), String> {
    let data = outputs
        .add(output_path(&args.output))
        .map_err(|e| format!("-o {e}"))?;
    let (name, observers) = names(kind);
    let index = observer_index(args, "world", &observers)?;
    let list = wavelengths(kind, args.wavelengths.as_deref())?;
    let sensor = crate::measure::sensor(args)?;
    let emitted = match kind {
        Kind::Motion(m) => m.world().emitted_energy(),
        Kind::Spectral(s) => s
            .spec()
            .emitters
            .iter()
            .map(|e| e.to_left.clone() + e.to_right.clone())
            .fold(Exact::zero(), |a, b| a + b),
    };
    let budget = args.budget.over(sensor.window_budget(&emitted))?;
    let rendered = render_kind::<S>(kind, list, &budget)?;
    // The stop of the least complete wavelength, and everything still in flight.
    let mut stops: Vec<Stop> = Vec::new();
    let mut in_flight = Exact::zero();
    let mut add = |stop: &Stop, flying: &S| {
        stops.push(stop.clone());
        in_flight += flying.to_exact().unwrap_or_else(Exact::zero);
    };
    let (mut m, terms) = match &rendered {
        Rendered::Motion(renders, _) => {
            for r in renders {
                add(&r.render.stop, &r.render.ledger.in_flight);
            }
            let terms = renders.iter().map(|r| r.doppler[index].len()).sum();
            (
                measure_renders(renders, index, &sensor, args.seed).map_err(|e| e.to_string())?,
                terms,
            )
        }
        Rendered::Spectral(r) => {
            let mut pairs = Vec::new();
            for render in &r.renders {
                add(&render.stop, &render.ledger.in_flight);
                for t in render.tprfs[index].terms.train().terms() {
                    pairs.push((t.time.clone(), t.weight.clone()));
                }
            }
            let train: ImpulseTrain<Exact, S> = ImpulseTrain::from_pairs(pairs);
            let terms = train.terms().len();
            (
                sensor
                    .measure(&train, args.seed)
                    .map_err(|e| format!("measuring observer {}: {e}", observers[index]))?,
                terms,
            )
        }
    };
    let stop = stops
        .iter()
        .min_by(|a, b| match (&a.complete_until, &b.complete_until) {
            (Some(x), Some(y)) => x.cmp(y),
            (Some(_), None) => std::cmp::Ordering::Less,
            (None, Some(_)) => std::cmp::Ordering::Greater,
            (None, None) => std::cmp::Ordering::Equal,
        })
        .cloned()
        .ok_or("no render to measure")?;
    let completeness = Completeness::of(&sensor, &stop, &in_flight);
    if !completeness.missing_energy.is_zero() {
        ui::note(&format!(
            "note: the render stopped ({}) before the end of the bins: up to {:e} of energy may be missing from them (recorded as completeness.missing_energy)",
            serde_json::to_string(&stop.reason).unwrap_or_default(),
            completeness.missing_energy_f64
        ));
    }
    m.completeness = Some(completeness);
    let bytes = match format {
        OutputFormat::Json => json_text(&MeasureReport {
            world: &name,
            observer: &observers[index],
            mode: S::MODE,
            stop: &stop,
            train_terms: terms,
            measurement: &m,
        })?
        .into_bytes(),
        format => {
            let mut bytes = Vec::new();
            output::write_to(&m, format, &mut bytes).map_err(|e| e.to_string())?;
            bytes
        }
    };
    outputs.set(data, bytes);
    outputs.commit().map_err(|e| e.to_string())
}
