//! `tprf demo`, the seed's 2D example world ("two half-reflectance, Lambertian, opaque
//! interfaces", `examples/scenes/seed-2d-world.json`): the figures the 2D scene loop does
//! not draw.
//!
//! - `seed-2d-world.layers.{png,svg}`: the eye's response by bounce count on a log scale:
//!   the direct Dirac (a dashed line at its time), the exact single bounce (its density
//!   h(t), a continuous term), and the bounce layers k = 1..=6 of the independent Monte
//!   Carlo tracer with their standard errors (labelled "Monte Carlo"), and the deterministic
//!   layers k = 2..=6 of the transient panel radiosity ([`multi_bounce_layers`], lines
//!   labelled "deterministic"; the figure draws k ≤ 4).
//! - `seed-2d-world.layers.csv`: the same per bin (exact k = 1, then each Monte Carlo layer's
//!   mean and standard error, then each deterministic layer k ≥ 2 and its estimated error),
//!   and `seed-2d-world.montecarlo.{json,npy}` (`tprf-montecarlo/1`).
//! - `seed-2d-world.measure-eye.{json,csv,png,svg}`: the eye measured through the shared
//!   sensor path (Gaussian pulse, box bins, ambient light, shot and Gaussian noise, seeded),
//!   in a window after the direct pulse, from the scene loop's render with the deterministic
//!   layers ([`layer_options`], `RenderOptions::with_diffuse_layers`): the direct light, the
//!   exact single bounce and the layers k = 2..=6 are all in the eye's response, so all in
//!   the measurement. The JSON carries the layers' refinement (`diffuse_layers`: stop,
//!   levels, each layer's estimated L1 error, the tail bound), as `tprf measure` writes it;
//!   the figure also draws the expected values without the layers.
//!
//! The scene diagram, the camera's streak image (with the layers k ≥ 2 too: the camera's
//! pixels are channels of the same render) and the light-in-flight frames (with the walls'
//! diffuse fronts) come from the 2D scene loop of [`crate::plane::demo`].

use crate::demo::Stage;
use crate::montecarlo::{npy_bytes, McReport};
use crate::{json_text, ui};
use std::fmt::Write as _;
use tprf::plane::diffuse::{DiffuseLayers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions, McResult};
use tprf::plane::{PlaneRender, Scene};
use tprf::plot::{plot_lines, Series};
use tprf::response::WithContinuous;
use tprf::sensor::{output, Bins, Envelope, OutputFormat, Sensor};
use tprf::time::Time as _;

/// The built-in scene's stem.
pub(crate) const STEM: &str = "seed-2d-world";
/// Monte Carlo paths: about 2 s of the demo on the 2-core machine.
pub(crate) const MC_PATHS: u64 = 200_000;
/// The Monte Carlo seed.
pub(crate) const MC_SEED: u64 = 11;
/// The Monte Carlo bounce limit (the layers drawn).
pub(crate) const MC_BOUNCES: u32 = 6;
/// The layers' bins (`start,width,count`).
pub(crate) const LAYER_BINS: &str = "0,1/4,96";
/// The measurement's bins: after the direct pulse (t = 1), to t = 24.5, past the render's
/// horizon (24), where the layers stop.
pub(crate) const MEASURE_BINS: &str = "2,1/20,450";
/// The seed of the measurement's noise.
const NOISE_SEED: u64 = 7;

/// The tolerance of the deterministic layers: the relative L1 change per layer between the
/// last two refinement levels at which refinement stops.
pub(crate) const LAYER_TOLERANCE: f64 = 0.005;
/// The most refinement levels of the deterministic layers (each costs about 8× the last).
pub(crate) const LAYER_LEVELS: usize = 4;

/// Layers as (energy per bin, estimated error per bin), k = 2 first.
type Layers = Vec<(Vec<f64>, Vec<f64>)>;

/// The options of the deterministic multi-bounce layers of the seed's 2D world, in the
/// layer bins [`LAYER_BINS`] (they end at the render's horizon, 24): layers up to
/// [`MC_BOUNCES`], refined to [`LAYER_TOLERANCE`] or [`LAYER_LEVELS`] levels.
pub(crate) fn layer_options() -> Result<LayerOptions, String> {
    let bins: Bins = LAYER_BINS.parse().map_err(|e| format!("{STEM}: {e}"))?;
    Ok(LayerOptions::new(bins)
        .with_max_bounces(MC_BOUNCES)
        .with_tolerance(LAYER_TOLERANCE)
        .with_max_levels(LAYER_LEVELS))
}

/// The deterministic multi-bounce layers k = 2..=[`MC_BOUNCES`] of channel `channel`, per
/// bin, from the render's transient panel radiosity, with the solver's summary line (stop,
/// levels, each layer's total and estimated L1 error over every channel, tail).
fn multi_bounce_layers(d: &DiffuseLayers, channel: usize) -> (Layers, String) {
    let layers: Layers = (2..=MC_BOUNCES)
        .filter_map(|k| {
            let l = d.layer(k)?;
            Some((
                l.binned.get(channel)?.clone(),
                l.bin_error.get(channel)?.clone(),
            ))
        })
        .collect();
    let secs: f64 = d.levels.iter().map(|l| l.seconds).sum();
    let line = format!(
        "{STEM}: deterministic layers k = 2..={MC_BOUNCES} (panel radiosity, {} channels, tolerance {LAYER_TOLERANCE}, {} levels, finest {} panels, stop {}, {secs:.1} s): eye {}; tail bound {:.3e} (energy diffused after bounce {MC_BOUNCES})",
        d.channels.len(),
        d.levels.len(),
        d.levels.last().map_or(0, |l| l.panels),
        d.stop.name(),
        layers
            .iter()
            .zip(2..)
            .map(|((b, e), k)| format!(
                "k={k} {:.3e} ± {:.1e}",
                b.iter().sum::<f64>(),
                e.iter().sum::<f64>()
            ))
            .collect::<Vec<_>>()
            .join(", "),
        d.tail.bound,
    );
    (layers, line)
}

/// The scene without its cameras (the Monte Carlo tracer scores every channel; the demo's
/// layers need only the eye).
fn eye_only(text: &str) -> Result<Scene, String> {
    let mut v: serde_json::Value = serde_json::from_str(text).map_err(|e| e.to_string())?;
    if let Some(list) = v.get_mut("observers").and_then(|o| o.as_array_mut()) {
        list.retain(|o| o["type"] != "camera");
    }
    tprf::plane::parse_scene(&v.to_string()).map_err(|e| e.to_string())
}

/// The figures of the seed's 2D world (module docs), from the scene loop's render `r` of
/// `full` (the scene with its camera, rendered with [`layer_options`]).
pub(crate) fn demo(stage: &mut Stage, full: &Scene, r: &PlaneRender) -> Result<(), String> {
    ui::note(&format!(
        "demo: {STEM} (bounce layers, Monte Carlo, measurement)"
    ));
    let err = |e: &dyn std::fmt::Display| format!("{STEM}: {e}");
    let text = tprf::builtin::SCENE_FILES
        .iter()
        .find(|(s, _)| *s == STEM)
        .map(|(_, t)| *t)
        .ok_or_else(|| format!("{STEM}: no such built-in scene"))?;
    let scene = eye_only(text).map_err(|e| err(&e))?;
    let eye_index = full
        .observers()
        .iter()
        .position(|o| o.name() == "eye")
        .ok_or_else(|| format!("{STEM}: the scene has no eye"))?;
    let (channel, eye) = r
        .of(eye_index)
        .next()
        .ok_or_else(|| format!("{STEM}: the render has no eye"))?;
    let d = r
        .diffuse
        .as_ref()
        .ok_or_else(|| format!("{STEM}: the render has no multi-bounce layers"))?;
    // The eye's single bounce only (its continuous terms of one bounce), for the layers
    // figure and the comparison line of the measurement.
    let single = tprf::Tprf {
        continuous: eye
            .continuous
            .iter()
            .filter(|c| c.bounces.is_none_or(|k| k < 2))
            .cloned()
            .collect(),
        ..eye.clone()
    };

    // Exact single bounce in the layer bins.
    let bins: Bins = LAYER_BINS.parse().map_err(|e| err(&e))?;
    let ideal =
        Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).map_err(|e| err(&e))?;
    let exact1 = ideal
        .expected(&WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &single.continuous,
        ))
        .map_err(|e| err(&e))?
        .values;

    // Monte Carlo layers.
    let opts = McOptions {
        paths: MC_PATHS,
        seed: MC_SEED,
        max_bounces: MC_BOUNCES,
        detector: 0.0,
        bins: bins.clone(),
    };
    let started = std::time::Instant::now();
    let mc = trace(&scene, &opts).map_err(|e| err(&e))?;
    let secs = started.elapsed().as_secs_f64();
    stage.data(
        &format!("{STEM}.montecarlo.json"),
        json_text(&McReport::new(&scene, &opts, &mc))?,
    )?;
    stage.data(&format!("{STEM}.montecarlo.npy"), npy_bytes(&mc, &opts)?)?;
    let (deterministic, layer_line) = multi_bounce_layers(d, channel);
    layers_figures(stage, &scene, &single, &exact1, &mc, &deterministic, &bins)?;
    let c = &mc.channels[0];
    let (mut chi, mut scored) = (0.0, 0);
    for ((&d, &m), &s) in exact1.iter().zip(&c.layers[1]).zip(&c.layer_std_error[1]) {
        if s > 0.0 {
            chi += ((m - d) / s).powi(2);
            scored += 1;
        }
    }
    let _ = writeln!(
        stage.summary,
        "{STEM}: eye, exact k = 1 total {:.6} in [0, {}); Monte Carlo ({MC_PATHS} paths, seed {MC_SEED}, {secs:.1} s) k = 1 χ²/bin {:.2} over {scored} bins; layer totals {}",
        exact1.iter().sum::<f64>(),
        tprf::scalar::exact_to_f64(&bins.end()),
        chi / scored.max(1) as f64,
        (1..=MC_BOUNCES as usize)
            .map(|k| format!("k={k} {:.3e}", c.layers[k].iter().sum::<f64>()))
            .collect::<Vec<_>>()
            .join(", ")
    );

    let _ = writeln!(stage.summary, "{layer_line}");

    // The measurement.
    let mbins: Bins = MEASURE_BINS.parse().map_err(|e| err(&e))?;
    let sensor = Sensor::new(
        "gaussian:0.1".parse().map_err(|e| err(&e))?,
        Envelope::Dirac,
        mbins.clone().into(),
    )
    .map_err(|e| err(&e))?
    .with_ambient(tprf::parse_exact("1/1000").map_err(|e| err(&e))?)
    .map_err(|e| err(&e))?
    .with_noise("shot:scale=1e6".parse().map_err(|e| err(&e))?)
    .map_err(|e| err(&e))?
    .with_noise("gaussian:0.00002".parse().map_err(|e| err(&e))?)
    .map_err(|e| err(&e))?;
    let m = sensor.measure(eye, NOISE_SEED).map_err(|e| err(&e))?;
    let without = sensor.expected(&single).map_err(|e| err(&e))?.values;
    // The JSON as `tprf measure` writes it: the header (with the layers' refinement), then
    // the measurement.
    let observer = &full.observers()[eye_index];
    let terms = eye.terms.terms().len();
    stage.data(
        &format!("{STEM}.measure-eye.json"),
        json_text(&crate::plane::header(full, observer, r, terms, &m))?,
    )?;
    let mut bytes = Vec::new();
    output::write_to(&m, OutputFormat::Csv, &mut bytes).map_err(|e| err(&e))?;
    stage.data(&format!("{STEM}.measure-eye.csv"), bytes)?;
    // The eye's own share of the layers' stated error (each layer's error is summed over
    // every channel, the camera's pixels too).
    let layer_error: f64 = d
        .layers
        .iter()
        .skip(1)
        .filter_map(|l| l.bin_error.get(channel))
        .map(|e| e.iter().sum::<f64>())
        .sum();
    let centres: Vec<f64> = m
        .sampling
        .windows_f64()
        .iter()
        .map(|(a, b)| 0.5 * (a + b))
        .collect();
    let series = [
        Series::points(
            "measured bin values (shot noise ×1e6, Gaussian σ = 2e-5, ambient 1/1000)",
            centres
                .iter()
                .copied()
                .zip(m.noisy.iter().copied())
                .collect(),
        ),
        Series::line(
            &format!(
                "expected: direct + exact single bounce + layers k = 2..={MC_BOUNCES} (the eye's stated L1 error of the layers {layer_error:.1e}, tail ≤ {:.1e})",
                d.tail.bound
            ),
            centres
                .iter()
                .copied()
                .zip(m.expected.iter().copied())
                .collect(),
        ),
        Series::line(
            "expected without the layers k ≥ 2 (direct + exact single bounce)",
            centres.iter().copied().zip(without.iter().copied()).collect(),
        ),
    ];
    let title = format!(
        "{}: eye measured, Gaussian pulse σ = 0.1, {} bins of 1/20 from t = 2 (seed {NOISE_SEED}; horizon 24)",
        scene.name(),
        mbins.count()
    );
    for ext in ["png", "svg"] {
        stage.figure(&format!("{STEM}.measure-eye.{ext}"), |t| {
            plot_lines(
                t,
                &title,
                "t (optical path length)",
                "energy per bin",
                &series,
                false,
                false,
            )
        })?;
    }
    Ok(())
}

/// The layers figure and CSV (module docs).
fn layers_figures(
    stage: &mut Stage,
    scene: &Scene,
    eye: &tprf::Tprf<tprf::plane::ChainTime, f64>,
    exact1: &[f64],
    mc: &McResult,
    deterministic: &[(Vec<f64>, Vec<f64>)],
    bins: &Bins,
) -> Result<(), String> {
    let width = bins.width_f64();
    let start = bins.start_f64();
    let centre = |b: usize| start + (b as f64 + 0.5) * width;
    let c = &mc.channels[0];
    let per_time = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(b, x)| (centre(b), x / width))
            .collect()
    };
    let mut series = Vec::new();
    for term in eye.terms.terms() {
        series.push(Series::vertical(
            &format!(
                "k = 0: direct Dirac at t = {:.3} (weight {:.4})",
                term.time.nearest_f64(),
                term.weight
            ),
            term.time.nearest_f64(),
        ));
    }
    // The exact density, sampled finely between the bins' ends (it is a continuous term).
    let end = tprf::scalar::exact_to_f64(&bins.end());
    let samples = 1200;
    let density: Vec<(f64, f64)> = (0..=samples)
        .map(|i| {
            let t = start + (end - start) * (i as f64 + 0.5) / (samples as f64 + 1.0);
            (t, eye.continuous.iter().map(|c| c.term.density(t)).sum())
        })
        .collect();
    series.push(Series::line("k = 1 exact: density h(t)", density));
    // Layers 1..=4 (the palette's six colours stay distinct); k = 5, 6 are in layers.csv.
    for k in 1..c.layers.len().min(5) {
        let pts = per_time(&c.layers[k]);
        let errs: Vec<f64> = c.layer_std_error[k].iter().map(|e| e / width).collect();
        series.push(
            Series::points(&format!("k = {k} Monte Carlo (± 1 standard error)"), pts)
                .with_errors(errs),
        );
    }
    for (i, (l, _)) in deterministic.iter().take(3).enumerate() {
        series.push(Series::line(
            &format!("k = {} deterministic", i + 2),
            per_time(l),
        ));
    }
    let title = format!(
        "{}: eye's response by bounce count ({} Monte Carlo paths; k = 5, 6 in layers.csv)",
        scene.name(),
        mc.paths
    );
    for ext in ["png", "svg"] {
        stage.figure(&format!("{STEM}.layers.{ext}"), |t| {
            plot_lines(
                t,
                &title,
                "t (optical path length)",
                "energy per unit time",
                &series,
                false,
                true,
            )
        })?;
    }
    let mut csv = String::from("start,end,exact_k1");
    for k in 0..c.layers.len() {
        let _ = write!(csv, ",mc_k{k},mc_k{k}_std_error");
    }
    for k in 2..2 + deterministic.len() {
        let _ = write!(csv, ",det_k{k},det_k{k}_error");
    }
    csv.push('\n');
    for (b, e1) in exact1.iter().enumerate() {
        let _ = write!(
            csv,
            "{},{},{e1}",
            start + b as f64 * width,
            start + (b + 1) as f64 * width
        );
        for k in 0..c.layers.len() {
            let _ = write!(csv, ",{},{}", c.layers[k][b], c.layer_std_error[k][b]);
        }
        for (l, e) in deterministic {
            let _ = write!(csv, ",{},{}", l[b], e[b]);
        }
        csv.push('\n');
    }
    stage.data(&format!("{STEM}.layers.csv"), csv)?;
    Ok(())
}
