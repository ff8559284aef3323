//! `tprf montecarlo SCENE.json`: the independent 2D Monte Carlo path tracer
//! ([`tprf::plane::montecarlo`]) on the command line.
//!
//! It writes, per observer channel (each point observer, each camera pixel) and per bounce
//! count, the estimated energy per bin and its standard error, in the shared bins
//! (`start_opl`, `bin_width_opl`, `temporal_bins`), as JSON (`tprf-montecarlo/1`) and
//! optionally as a `.npy` array of shape `channels × (max_bounces + 2) × 2 × bins`: along
//! the second axis index 0 is every bounce count together and index 1 + k is bounce count
//! k; along the third, 0 is the mean and 1 the standard error.

use crate::{json_text, output_path};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;
use tprf::io::output::Outputs;
use tprf::plane::montecarlo::{trace, McError, McOptions, McResult};
use tprf::plane::Scene;
use tprf::sensor::Bins;

/// The most histogram cells (channels × bins × bounce counts) a run may hold: each chunk of
/// paths keeps two `f64` per cell, and a few chunks are alive at once per thread.
pub(crate) const MAX_CELLS: u64 = 1 << 22;

#[derive(Args)]
#[command(
    after_help = "Example:\n  tprf montecarlo examples/scenes/seed-2d-world.json --paths 1000000 --seed 1 \\
      --bins 0,1/4,96 --bounces 6 -o mc.json --npy mc.npy"
)]
pub struct MonteCarloArgs {
    /// The 2D scene file (JSON with `"dimension": 2`).
    scene: PathBuf,
    /// The number of paths to trace.
    #[arg(long, default_value_t = 1_000_000, allow_hyphen_values = true)]
    paths: u64,
    /// The seed (the result does not depend on the thread count).
    #[arg(long, default_value_t = 1, allow_hyphen_values = true)]
    seed: u64,
    /// The bins: START,WIDTH,COUNT in optical path length, or with a time unit.
    #[arg(long, value_name = "START,WIDTH,COUNT", allow_hyphen_values = true)]
    bins: Bins,
    /// The most scattering events per path.
    #[arg(long, default_value_t = 8, allow_hyphen_values = true)]
    bounces: u32,
    /// The detector width for light whose last event was specular (0: left out; see the
    /// tracer's docs: a bias of order width²).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    detector: f64,
    /// Write the JSON to this file instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Also write the histograms as a `.npy` array (layout in `npy_layout` of the JSON).
    #[arg(long)]
    npy: Option<PathBuf>,
}

/// One bounce count's histogram of a channel.
#[derive(Serialize)]
struct Layer<'a> {
    bounces: usize,
    mean: &'a [f64],
    std_error: &'a [f64],
}

/// One channel in the JSON.
#[derive(Serialize)]
struct Channel<'a> {
    observer: &'a str,
    #[serde(skip_serializing_if = "Option::is_none")]
    pixel: Option<usize>,
    mean: &'a [f64],
    std_error: &'a [f64],
    layers: Vec<Layer<'a>>,
}

/// The `tprf-montecarlo/1` report.
#[derive(Serialize)]
pub(crate) struct McReport<'a> {
    format: &'static str,
    scene: &'a str,
    estimator: &'static str,
    paths: u64,
    seed: u64,
    max_bounces: u32,
    detector: f64,
    bins: &'a Bins,
    npy_layout: &'static str,
    channels: Vec<Channel<'a>>,
}

/// The layout of the `.npy` array, as the JSON states it.
const NPY_LAYOUT: &str = "channels × (max_bounces + 2) × 2 × bins; axis 1: 0 = every bounce count, 1 + k = bounce count k; axis 2: 0 = mean, 1 = standard error";

impl<'a> McReport<'a> {
    /// The report of the run `r` of `scene` with `opts`.
    pub(crate) fn new(scene: &'a Scene, opts: &'a McOptions, r: &'a McResult) -> Self {
        McReport {
            format: "tprf-montecarlo/1",
            scene: scene.name(),
            estimator: "independent flatland path tracer: energy per bin (mean over paths) and its standard error",
            paths: r.paths,
            seed: opts.seed,
            max_bounces: opts.max_bounces,
            detector: opts.detector,
            bins: &opts.bins,
            npy_layout: NPY_LAYOUT,
            channels: r
                .channels
                .iter()
                .map(|c| Channel {
                    observer: &c.observer,
                    pixel: c.pixel,
                    mean: &c.mean,
                    std_error: &c.std_error,
                    layers: c
                        .layers
                        .iter()
                        .zip(&c.layer_std_error)
                        .enumerate()
                        .map(|(k, (m, e))| Layer {
                            bounces: k,
                            mean: m,
                            std_error: e,
                        })
                        .collect(),
                })
                .collect(),
        }
    }
}

/// The `.npy` bytes of a run (layout in [`NPY_LAYOUT`]).
pub(crate) fn npy_bytes(r: &McResult, opts: &McOptions) -> Result<Vec<u8>, String> {
    use ndarray_npy::WriteNpyExt;
    let bins = opts.bins.count();
    let layers = opts.max_bounces as usize + 2;
    let mut data = Vec::with_capacity(r.channels.len() * layers * 2 * bins);
    for c in &r.channels {
        data.extend_from_slice(&c.mean);
        data.extend_from_slice(&c.std_error);
        for (m, e) in c.layers.iter().zip(&c.layer_std_error) {
            data.extend_from_slice(m);
            data.extend_from_slice(e);
        }
    }
    let a = ndarray::Array4::from_shape_vec((r.channels.len(), layers, 2, bins), data)
        .map_err(|e| format!("--npy: {e}"))?;
    let mut out = Vec::new();
    a.write_npy(&mut out).map_err(|e| format!("--npy: {e}"))?;
    Ok(out)
}

/// The tracer's error, named by its command-line option.
fn option_error(e: McError) -> String {
    let option = match e.field {
        "paths" => "--paths",
        "detector" => "--detector",
        "bins" => "--bins",
        other => other,
    };
    format!("{option} {}: {}", e.value, e.why)
}

/// The number of observer channels of `scene` (each point observer, each camera pixel).
pub(crate) fn channel_count(scene: &Scene) -> u64 {
    scene
        .observers()
        .iter()
        .map(|o| match o {
            tprf::plane::Observer::Point(_) => 1,
            tprf::plane::Observer::Camera(c) => c.pixels as u64,
        })
        .sum()
}

/// Checks the run's size against [`MAX_CELLS`].
pub(crate) fn check_cells(scene: &Scene, opts: &McOptions) -> Result<(), String> {
    let cells = channel_count(scene)
        .saturating_mul(opts.bins.count() as u64)
        .saturating_mul(opts.max_bounces as u64 + 1);
    if cells > MAX_CELLS {
        return Err(format!(
            "--bounces {} with --bins of {} bins: {} channels × {} bins × {} bounce counts = {cells} histogram cells, more than {MAX_CELLS}; use fewer bins, bounces or pixels",
            opts.max_bounces,
            opts.bins.count(),
            channel_count(scene),
            opts.bins.count(),
            opts.max_bounces as u64 + 1
        ));
    }
    if channel_count(scene) == 0 {
        return Err(format!(
            "{}: the scene has no observer to score",
            scene.name()
        ));
    }
    Ok(())
}

/// `tprf montecarlo`.
pub fn run(args: &MonteCarloArgs) -> Result<(), String> {
    let mut outputs = Outputs::new();
    outputs.input(&args.scene);
    let json = outputs
        .add(output_path(&args.output))
        .map_err(|e| format!("-o {e}"))?;
    let npy = match &args.npy {
        Some(p) => Some(outputs.add(p).map_err(|e| format!("--npy {e}"))?),
        None => None,
    };
    let text = tprf::io::json::read_input(&args.scene).map_err(|e| e.to_string())?;
    if !tprf::plane::is_scene_json(&text) {
        return Err(format!(
            "{}: not a 2D scene (`\"dimension\": 2`); the Monte Carlo tracer is for 2D scenes",
            args.scene.display()
        ));
    }
    let scene = tprf::plane::parse_scene_file(&args.scene, &text).map_err(|e| e.to_string())?;
    let opts = McOptions {
        paths: args.paths,
        seed: args.seed,
        max_bounces: args.bounces,
        detector: args.detector,
        bins: args.bins.clone(),
    };
    check_cells(&scene, &opts)?;
    let r = trace(&scene, &opts).map_err(option_error)?;
    let report = McReport::new(&scene, &opts, &r);
    outputs.set(json, json_text(&report)?);
    if let Some(id) = npy {
        outputs.set(id, npy_bytes(&r, &opts)?);
    }
    outputs.commit().map_err(|e| e.to_string())
}
