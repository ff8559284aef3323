//! 2D scenes on the command line: `tprf render`, `tprf measure` and `tprf tree` take a scene
//! file (JSON with `"dimension": 2`) wherever they take a 1D world.
//!
//! - `render` writes the shared `tprf-render/2` report: one TPRF per point observer and per
//!   camera pixel, exact or certified times, `f64` weights, each observer's definition and
//!   the ledger's certified error bound.
//! - `measure` puts one observer through the shared sensor path; for a camera that is a
//!   streak image (pixels × bins), written as JSON, CSV or a `pixels × bins` `.npy`.
//! - `tree` writes the beam tree (the seed's wavefront tree in 2D) as JSON.

use crate::demo::Stage;
use crate::measure::{observer_index, plot_measurement, sensor, MeasureArgs};
use crate::{finish, json_text, output_path, BudgetArgs};
use serde::Serialize;
use std::path::Path;
use tprf::io::output::{OutputId, Outputs};
use tprf::plane::plot::plot_streak_image;
use tprf::plane::report::render_report;
use tprf::plane::streak::StreakImage;
use tprf::plane::{
    parse_scene_file, render, Observer, PlaneRender, RenderOptions, Scene, PLANE_EVENT_BYTES,
    PLANE_LEG_BYTES,
};
use tprf::plot::{Image, ImageFormat};
use tprf::sensor::{output, Bins, Measurement, OutputFormat, Sampling};
use tprf::{Budget, Stop};

/// The scene in the file `path`, whose text is `text`.
fn load(path: &Path, text: &str) -> Result<Scene, String> {
    parse_scene_file(path, text).map_err(|e| e.to_string())
}

fn run(scene: &Scene, budget: &Budget, tree: Option<usize>) -> Result<PlaneRender, String> {
    let mut opts = RenderOptions::new(budget.clone());
    if let Some(limit) = tree {
        opts = opts.with_tree(limit);
    }
    render(scene, &opts).map_err(|e| e.to_string())
}

/// `tprf render SCENE.json --diffuse-layers K`: the multi-bounce diffuse layers in the
/// render report.
#[derive(clap::Args)]
pub struct LayerArgs {
    /// 2D scenes: also compute the multi-bounce diffuse layers 2..=K of the Lambertian
    /// segments (transient panel radiosity; capped by --bounces; needs --horizon) and write
    /// them as `diffuse_layer` continuous terms of every observer and pixel, each with its
    /// masses and estimated errors per step of its grid.
    #[arg(long, value_name = "K")]
    pub diffuse_layers: Option<u32>,
    /// With --diffuse-layers: the width of the resolution bins from 0 to the horizon (the
    /// horizon must be a whole number of them; the finest grid subdivides them), e.g. 1/4.
    #[arg(long, value_name = "W", allow_hyphen_values = true)]
    pub diffuse_step: Option<String>,
    /// With --diffuse-layers: the relative L1 change per layer at which refinement stops.
    #[arg(long, value_name = "TOL", default_value_t = 0.01)]
    pub diffuse_tolerance: f64,
    /// With --diffuse-layers: the most panels a refinement level may have.
    #[arg(long, value_name = "N", default_value_t = 20_000)]
    pub diffuse_panels: usize,
}

impl LayerArgs {
    /// The layer options, or `None` without --diffuse-layers; errors name the option.
    fn options(
        &self,
        budget: &Budget,
    ) -> Result<Option<tprf::plane::diffuse::LayerOptions>, String> {
        let Some(k) = self.diffuse_layers else {
            if let Some(w) = &self.diffuse_step {
                return Err(format!("--diffuse-step {w}: only with --diffuse-layers K"));
            }
            return Ok(None);
        };
        let Some(step) = &self.diffuse_step else {
            return Err(format!(
                "--diffuse-layers {k}: give the layers' resolution with --diffuse-step W"
            ));
        };
        let Some(h) = &budget.horizon else {
            return Err(format!(
                "--diffuse-layers {k}: needs --horizon (the layers' grid ends there)"
            ));
        };
        let w = tprf::parse_exact(step).map_err(|e| format!("--diffuse-step {step}: {e}"))?;
        if w <= tprf::scalar::ratio(0, 1) {
            return Err(format!("--diffuse-step {step}: must be positive"));
        }
        let n = h.clone() / w.clone();
        if !n.is_integer() || n <= tprf::scalar::ratio(0, 1) {
            return Err(format!(
                "--diffuse-step {step}: the horizon {} is not a whole positive number of steps",
                tprf::scalar::exact_to_f64(h)
            ));
        }
        let count = n
            .to_integer()
            .to_string()
            .parse::<usize>()
            .ok()
            .filter(|&c| c <= 1 << 20)
            .ok_or_else(|| {
                format!("--diffuse-step {step}: more than 2^20 resolution bins to the horizon")
            })?;
        let bins = Bins::new(tprf::scalar::ratio(0, 1), w, count)
            .map_err(|e| format!("--diffuse-step {step}: {e}"))?;
        Ok(Some(
            tprf::plane::diffuse::LayerOptions::new(bins)
                .with_max_bounces(k)
                .with_tolerance(self.diffuse_tolerance)
                .with_max_panels(self.diffuse_panels),
        ))
    }
}

/// `tprf render SCENE.json`: the `tprf-render/2` report of a 2D scene; with
/// --diffuse-layers, the layers k ≥ 2 are continuous terms of each observer and pixel, their
/// parameters also holding `masses` and `errors` per step of their grid.
pub fn render_cmd(
    path: &Path,
    text: &str,
    (budget, layers): (&BudgetArgs, &LayerArgs),
    report_format: u8,
    outputs: Outputs,
    id: OutputId,
) -> Result<(), String> {
    if report_format != 2 {
        return Err(format!(
            "--report-format {report_format}: {} is a 2D scene; only tprf-render/2 holds 2D renders",
            path.display()
        ));
    }
    let scene = load(path, text)?;
    let budget = budget.budget()?;
    let r = match layers.options(&budget)? {
        None => run(&scene, &budget, None)?,
        Some(opts) => render(
            &scene,
            &RenderOptions::new(budget.clone()).with_diffuse_layers(opts),
        )
        .map_err(|e| format!("--diffuse-layers: {e}"))?,
    };
    let mut report = render_report(&scene, &budget, &r).map_err(|e| e.to_string())?;
    if let Some(d) = &r.diffuse {
        // The report's observers are the render's channels, in order.
        for (entry, ch) in report.observers.iter_mut().zip(0..) {
            for c in entry.continuous.iter_mut() {
                let Some(layer) = c
                    .bounces
                    .filter(|_| c.kind == "diffuse_layer")
                    .and_then(|k| d.layer(k))
                else {
                    continue;
                };
                if let (Some(term), Some(map)) = (layer.terms.get(ch), c.parameters.as_object_mut())
                {
                    map.insert("masses".into(), serde_json::json!(term.masses));
                    map.insert("errors".into(), serde_json::json!(term.errors));
                }
            }
        }
    }
    finish(outputs, id, report.to_json() + "\n")
}

/// `tprf tree SCENE.json`: the beam tree as JSON, up to `max_nodes` legs.
///
/// The tree's legs are checked against the memory budget (`max_memory`) before the render:
/// [`tprf::plane::PLANE_LEG_BYTES`] each, for the leg and its JSON text, plus
/// [`tprf::plane::PLANE_EVENT_BYTES`] for each of the up to `bounces` events of its chain.
pub fn tree_cmd(
    path: &Path,
    text: &str,
    (bounces, max_nodes, max_memory): (u32, usize, Option<u64>),
    plot: Option<((OutputId, ImageFormat), usize)>,
    mut outputs: Outputs,
    id: OutputId,
) -> Result<(), String> {
    if let Some(limit) = max_memory {
        // A leg carries its chain: at most `bounces` events.
        let per_leg =
            PLANE_LEG_BYTES.saturating_add(u64::from(bounces).saturating_mul(PLANE_EVENT_BYTES));
        let need = (max_nodes as u64).saturating_mul(per_leg);
        if need > limit {
            return Err(format!(
                "--max-nodes {max_nodes}: a beam tree of that many legs may need {need} bytes ({per_leg} per leg of up to {bounces} bounces), more than the memory budget of {limit} bytes (--max-memory); lower --max-nodes or --bounces, or raise --max-memory"
            ));
        }
    }
    let scene = load(path, text)?;
    let budget = Budget::new()
        .with_max_bounces(bounces)
        .with_max_memory(max_memory);
    let r = run(&scene, &budget, Some(max_nodes))?;
    let tree = r
        .tree
        .as_ref()
        .ok_or_else(|| "the render recorded no beam tree".to_string())?;
    if let Some(((fid, format), generations)) = plot {
        let mut image = Image::new(format);
        tprf::plane::plot::plot_beam_tree(&mut image, &scene, &r, generations)
            .map_err(|e| format!("--plot: {e}"))?;
        outputs.set(fid, image.bytes);
    }
    finish(outputs, id, json_text(tree)?)
}

/// The JSON of a 2D measurement: where it came from, then the measurement (a point observer)
/// or the streak image (a camera).
#[derive(Serialize)]
pub(crate) struct Report<'a, M: Serialize> {
    scene: &'a str,
    observer: &'a str,
    definition: &'a str,
    mode: &'static str,
    stop: &'a Stop,
    train_terms: usize,
    /// The multi-bounce diffuse layers' refinement, when asked for (--diffuse-layers).
    #[serde(skip_serializing_if = "Option::is_none")]
    diffuse_layers: Option<LayersSummary>,
    #[serde(flatten)]
    measurement: M,
}

/// How the multi-bounce diffuse layers were computed: why refinement stopped, the levels,
/// each layer's estimated L1 error (over every channel) and the tail.
#[derive(Serialize)]
struct LayersSummary {
    stop: &'static str,
    levels: Vec<(usize, f64, f64)>,
    layer_error: Vec<(u32, f64)>,
    tail: tprf::plane::diffuse::Tail,
    omitted: Vec<String>,
}

impl LayersSummary {
    fn of(d: &tprf::plane::diffuse::DiffuseLayers) -> Self {
        LayersSummary {
            stop: d.stop.name(),
            levels: d
                .levels
                .iter()
                .map(|l| (l.panels, l.panel_length, l.time_step))
                .collect(),
            layer_error: d
                .layers
                .iter()
                .skip(1)
                .map(|l| (l.bounces, l.error))
                .collect(),
            tail: d.tail,
            omitted: d.omitted.clone(),
        }
    }
}

/// A camera's measured streak image in JSON: the bins (`start_opl`, `bin_width_opl`,
/// `temporal_bins`), then `pixels × bins` arrays.
#[derive(Serialize)]
struct StreakReport<'a> {
    pixels: usize,
    bins: &'a Bins,
    pulse: String,
    response: String,
    /// Pixel p's noise uses the seed `seed + p`.
    seed: u64,
    expected: Vec<&'a [f64]>,
    expected_error: Vec<&'a [f64]>,
    noisy: Vec<&'a [f64]>,
}

/// The report header of a measurement of `observer`.
pub(crate) fn header<'a, M: Serialize>(
    scene: &'a Scene,
    observer: &'a Observer,
    r: &'a PlaneRender,
    train_terms: usize,
    measurement: M,
) -> Report<'a, M> {
    Report {
        scene: scene.name(),
        observer: observer.name(),
        definition: observer.definition().name(),
        mode: r.render.mode,
        stop: r.stop(),
        train_terms,
        diffuse_layers: r.diffuse.as_ref().map(LayersSummary::of),
        measurement,
    }
}

/// `tprf measure SCENE.json`: one observer (or a camera's every pixel) through the sensor.
pub fn measure(
    args: &MeasureArgs,
    text: &str,
    format: OutputFormat,
    mut outputs: Outputs,
) -> Result<(), String> {
    // Every output is checked (and its temporary made) before the work starts.
    if format == OutputFormat::Npy && args.output.is_none() {
        return Err("--format npy: give -o FILE.npy".to_string());
    }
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
    let scene = load(&args.world, text)?;
    let names: Vec<&str> = scene.observers().iter().map(|o| o.name()).collect();
    let k = observer_index(args, "scene", &names)?;
    let sensor = sensor(args)?;
    let mut budget = args.budget.budget()?;
    if budget.horizon.is_none() {
        budget.horizon = Some(sensor.horizon());
    }
    let r = match args.diffuse_layers {
        None => run(&scene, &budget, None)?,
        Some(k) => {
            let layers = tprf::plane::diffuse::LayerOptions::new(args.bins.clone())
                .with_max_bounces(k)
                .with_tolerance(args.diffuse_tolerance)
                .with_max_panels(args.diffuse_panels);
            render(
                &scene,
                &RenderOptions::new(budget.clone()).with_diffuse_layers(layers),
            )
            .map_err(|e| format!("--diffuse-layers {k}: {e}"))?
        }
    };
    let observer = &scene.observers()[k];
    let tprfs: Vec<_> = r.of(k).map(|(_, t)| t).collect();
    let train_terms = tprfs.iter().map(|t| t.terms.terms().len()).sum();
    let mut ms: Vec<Measurement> = Vec::with_capacity(tprfs.len());
    for (p, t) in tprfs.iter().enumerate() {
        ms.push(
            sensor
                .measure(*t, args.seed.wrapping_add(p as u64))
                .map_err(|e| format!("measuring observer {}: {e}", observer.name()))?,
        );
    }
    match observer {
        Observer::Point(_) => {
            let m = &ms[0];
            if let Some((id, image_format)) = figure {
                let title = format!("{}: observer {}", scene.name(), observer.name());
                let mut image = Image::new(image_format);
                plot_measurement(&mut image, &title, &tprfs[0].terms, m, &args.bins)
                    .map_err(|e| format!("--plot: {e}"))?;
                outputs.set(id, image.bytes);
            }
            let bytes = match format {
                OutputFormat::Json => {
                    json_text(&header(&scene, observer, &r, train_terms, m))?.into_bytes()
                }
                format => {
                    let mut bytes = Vec::new();
                    output::write_to(m, format, &mut bytes).map_err(|e| e.to_string())?;
                    bytes
                }
            };
            outputs.set(data, bytes);
        }
        Observer::Camera(_) => {
            let Sampling::Bins(bins) = sensor.sampling() else {
                return Err("--bins: a streak image needs uniform bins".into());
            };
            let zeros = vec![0.0; bins.count()];
            let image = |noisy: bool| StreakImage {
                camera: observer.name().to_string(),
                bins: bins.clone(),
                pixels: ms.len(),
                values: ms
                    .iter()
                    .flat_map(|m| if noisy { &m.noisy } else { &m.expected })
                    .copied()
                    .collect(),
                error: ms
                    .iter()
                    .flat_map(|m| m.expected_error.as_deref().unwrap_or(&zeros))
                    .copied()
                    .collect(),
            };
            if let Some((id, image_format)) = figure {
                let mut drawn = Image::new(image_format);
                plot_streak_image(&mut drawn, &image(true)).map_err(|e| format!("--plot: {e}"))?;
                outputs.set(id, drawn.bytes);
            }
            let bytes = match format {
                OutputFormat::Json => {
                    let streak = StreakReport {
                        pixels: ms.len(),
                        bins,
                        pulse: sensor.pulse().to_string(),
                        response: sensor.response().to_string(),
                        seed: args.seed,
                        expected: ms.iter().map(|m| m.expected.as_slice()).collect(),
                        expected_error: ms
                            .iter()
                            .map(|m| m.expected_error.as_deref().unwrap_or(&zeros))
                            .collect(),
                        noisy: ms.iter().map(|m| m.noisy.as_slice()).collect(),
                    };
                    json_text(&header(&scene, observer, &r, train_terms, streak))?.into_bytes()
                }
                OutputFormat::Csv => {
                    let mut text = String::from("pixel,bin,start,end,expected,noisy\n");
                    for (p, m) in ms.iter().enumerate() {
                        for (i, (a, b)) in m.sampling.windows_f64().into_iter().enumerate() {
                            text.push_str(&format!(
                                "{p},{i},{a},{b},{},{}\n",
                                m.expected[i], m.noisy[i]
                            ));
                        }
                    }
                    text.into_bytes()
                }
                OutputFormat::Npy => image(true).npy_bytes().map_err(|e| e.to_string())?,
            };
            outputs.set(data, bytes);
        }
    }
    outputs.commit().map_err(|e| e.to_string())
}

/// The figures of one built-in 2D scene.
struct SceneDemo {
    /// The built-in scene's file stem.
    stem: &'static str,
    /// The render's horizon (optical path length).
    horizon: &'static str,
    /// The bounce limit.
    bounces: u32,
    /// The streak image's bins, `start,width,count`.
    bins: &'static str,
    /// The light-in-flight frames: first time, last time, count.
    flight: (f64, f64, usize),
    /// Whether the render adds the multi-bounce diffuse layers
    /// ([`crate::seed_world::layer_options`]), so the streak images hold them too.
    layers: bool,
}

/// How many built-in scenes `tprf demo` renders (its stages).
pub(crate) const SCENE_COUNT: usize = SCENES.len();

const SCENES: &[SceneDemo] = &[
    SceneDemo {
        stem: "mirror-corner",
        horizon: "16",
        bounces: 8,
        bins: "0,1/32,512",
        flight: (0.5, 12.0, 24),
        layers: false,
    },
    SceneDemo {
        stem: "glass-slab-oblique",
        horizon: "16",
        bounces: 8,
        bins: "0,1/32,512",
        flight: (0.5, 9.0, 24),
        layers: false,
    },
    SceneDemo {
        stem: "prism",
        horizon: "20",
        bounces: 8,
        bins: "0,1/32,640",
        flight: (0.5, 12.0, 24),
        layers: false,
    },
    SceneDemo {
        stem: "mirror-box",
        horizon: "40",
        bounces: 8,
        bins: "0,1/16,640",
        flight: (0.5, 24.0, 48),
        layers: false,
    },
    SceneDemo {
        stem: "seed-2d-world",
        horizon: "24",
        bounces: 8,
        bins: "0,1/16,384",
        flight: (0.5, 15.0, 30),
        layers: true,
    },
    SceneDemo {
        stem: "v-shape",
        horizon: "16",
        bounces: 8,
        bins: "0,1/32,512",
        flight: (0.5, 10.0, 12),
        layers: false,
    },
    SceneDemo {
        stem: "two-boxes",
        horizon: "24",
        bounces: 8,
        bins: "0,1/16,384",
        flight: (0.5, 16.0, 16),
        layers: false,
    },
];

/// `tprf demo`, 2D part: every built-in scene rendered (the `tprf-render/2` report), its
/// diagram with the traced chains, each camera's streak image (PNG and `.npy`), and the
/// light-in-flight frames with their animated GIF.
pub(crate) fn demo(stage: &mut Stage) -> Result<(), String> {
    use tprf::plane::plot::{light_in_flight, plot_scene};
    use tprf::plane::streak::{ideal_sensor, streak_image};
    // The seed's 2D world's render (with its multi-bounce layers), for its own figures.
    let mut seed_world = None;
    for d in SCENES {
        let stem = d.stem;
        crate::ui::stage(&format!("demo: {stem}"));
        let err = |e: &dyn std::fmt::Display| format!("{stem}: {e}");
        let scene =
            tprf::builtin::scene(stem).ok_or_else(|| format!("{stem}: no such built-in scene"))?;
        let budget = Budget::new()
            .with_horizon(tprf::parse_exact(d.horizon).map_err(|e| err(&e))?)
            .with_max_bounces(d.bounces);
        let mut opts = RenderOptions::new(budget.clone()).with_tree(200_000);
        if d.layers {
            opts = opts.with_diffuse_layers(crate::seed_world::layer_options()?);
        }
        let r = render(&scene, &opts).map_err(|e| err(&e))?;
        let report = render_report(&scene, &budget, &r).map_err(|e| err(&e))?;
        stage.data(&format!("{stem}.render.json"), report.to_json() + "\n")?;
        let bins: Bins = d.bins.parse().map_err(|e| err(&e))?;
        let sensor = ideal_sensor(bins).map_err(|e| err(&e))?;
        for (k, o) in scene.observers().iter().enumerate() {
            if matches!(o, Observer::Camera(_)) {
                let img = streak_image(&r, k, &sensor)
                    .map_err(|e| err(&e))?
                    .ok_or_else(|| format!("{stem}: {} is not a camera", o.name()))?;
                stage.data(
                    &format!("{stem}.streak-{}.npy", o.name()),
                    img.npy_bytes().map_err(|e| err(&e))?,
                )?;
                stage.figure(&format!("{stem}.streak-{}.png", o.name()), |t| {
                    plot_streak_image(t, &img)
                })?;
            }
        }
        if !scene.observers().is_empty() {
            for ext in ["png", "svg"] {
                stage.figure(&format!("{stem}.scene.{ext}"), |t| {
                    plot_scene(t, &scene, Some((&r, 0)))
                })?;
            }
        }
        let (t0, t1, n) = d.flight;
        let times: Vec<f64> = (0..n)
            .map(|i| t0 + (t1 - t0) * i as f64 / (n - 1).max(1) as f64)
            .collect();
        let files = light_in_flight(&format!("{stem}.flight"), &scene, &r, &times, true)
            .map_err(|e| err(&e))?;
        for (name, bytes) in files {
            stage.data(&name, bytes)?;
        }
        if !r.balanced() {
            return Err(format!(
                "{stem}: the ledger does not balance to its stated error ({} > {})",
                r.ledger().imbalance().abs(),
                r.error_bound()
            ));
        }
        if stem == crate::seed_world::STEM {
            seed_world = Some((scene, r));
        }
    }
    let (scene, r) = seed_world
        .ok_or_else(|| format!("{}: not among the demo's scenes", crate::seed_world::STEM))?;
    crate::seed_world::demo(stage, &scene, &r)
}
