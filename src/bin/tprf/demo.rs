//! `tprf demo`: the built-in worlds, run end to end, with their results and figures under one
//! folder.
//!
//! For every built-in world it writes the exact render, the steady state and the wavefront
//! tree as JSON. For the seed's two-wall world and two dielectric stacks it also draws the
//! seed's 1D supporting figures ("1d world, wavefront tree, plot of the function"), as PNG
//! and SVG: the world diagram, the wavefront tree (space–time and abstract), the TPRF stem
//! plot of every observer, its per-bounce decomposition (linear and log), a streak image,
//! and a simulated measurement (Gaussian pulse, box bins, ambient light, noise) of the first
//! observer, as JSON and CSV and as a figure of the stems under the measured signal.
//!
//! For every built-in 2D scene (`examples/scenes/`) it writes the `tprf-render/2` report,
//! the scene diagram with the traced chains, each camera's streak image (PNG and `.npy`)
//! and the light-in-flight frames with their animated GIF.

use crate::measure::plot_measurement;
use crate::{json_text, ui};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tprf::io::output::Outputs;
use tprf::io::steady_json;
use tprf::io::RenderReport;
use tprf::line::plot::{
    plot_streak, plot_wavefront_tree, plot_wavefront_tree_abstract, plot_world,
};
use tprf::line::{render, steady_state, World};
use tprf::plot::{plot_bounce_layers, plot_tprf, Image, ImageFormat, PlotError, YScale};
use tprf::sensor::{output, Bins, Envelope, Sensor};
use tprf::{parse_exact, Budget, Exact};

/// The figures of one world: how far to plot, and the measurement's sensor.
struct Figures {
    /// The built-in world's file stem.
    stem: &'static str,
    /// The time horizon of the stem plots (optical path length).
    horizon: &'static str,
    /// The measurement's bins, `start,width,count`.
    bins: &'static str,
    /// The Gaussian pulse's σ.
    pulse: &'static str,
    /// The ambient flux.
    ambient: &'static str,
    /// The noise sources.
    noise: &'static [&'static str],
}

/// The worlds with figures. Noise levels follow each world's signal: the seed's first echo
/// carries energy 1, the stacks' first reflections a few hundredths.
const FIGURES: &[Figures] = &[
    Figures {
        stem: "seed-two-walls",
        horizon: "16",
        bins: "0,0.01,1600",
        pulse: "gaussian:0.05",
        ambient: "1/100",
        noise: &["shot:scale=1e5", "gaussian:0.0005"],
    },
    Figures {
        stem: "glass-slab",
        horizon: "12",
        bins: "0,0.01,1200",
        pulse: "gaussian:0.05",
        ambient: "1/1000",
        noise: &["shot:scale=1e6", "gaussian:0.00002"],
    },
    Figures {
        stem: "absorbing-stack",
        horizon: "12",
        bins: "0,0.01,1200",
        pulse: "gaussian:0.05",
        ambient: "1/1000",
        noise: &["shot:scale=1e6", "gaussian:0.00002"],
    },
];

/// The seed for the demo's noise, so that `tprf demo` always writes the same files.
const NOISE_SEED: u64 = 7;

fn exact(s: &str) -> Result<Exact, String> {
    parse_exact(s).map_err(|e| e.to_string())
}

/// The demo's outputs, staged: every file is checked (and its temporary made) when it is
/// added, and all are written together at the end, with the summary on standard output.
pub(crate) struct Stage {
    outputs: Outputs,
    root: PathBuf,
    /// The files written, relative to the root, in order.
    pub(crate) written: Vec<String>,
    /// What goes to standard output.
    pub(crate) summary: String,
}

impl Stage {
    fn new(root: &Path) -> Self {
        Self {
            outputs: Outputs::new(),
            root: root.to_path_buf(),
            written: Vec::new(),
            summary: String::new(),
        }
    }

    /// Stages a file `name` (relative to the root, folders allowed) with its contents.
    pub(crate) fn data(&mut self, name: &str, bytes: impl Into<Vec<u8>>) -> Result<(), String> {
        let path = self.root.join(name);
        let id = self.outputs.add(&path).map_err(|e| e.to_string())?;
        self.outputs.set(id, bytes);
        self.written.push(name.to_string());
        Ok(())
    }

    /// Stages a figure `name` (`.svg` or `.png`), drawn in memory by `draw`.
    pub(crate) fn figure(
        &mut self,
        name: &str,
        draw: impl FnOnce(&mut Image) -> Result<(), PlotError>,
    ) -> Result<(), String> {
        let path = self.root.join(name);
        let format = ImageFormat::from_path(&path).map_err(|e| e.to_string())?;
        let mut image = Image::new(format);
        draw(&mut image).map_err(|e| format!("{}: {e}", path.display()))?;
        self.data(name, image.bytes)
    }

    /// Writes everything: the files, then the summary to standard output.
    fn commit(mut self) -> Result<(), String> {
        let out = self.outputs.stdout().map_err(|e| e.to_string())?;
        self.outputs.set(out, self.summary);
        self.outputs.commit().map_err(|e| e.to_string())
    }
}

/// Runs every built-in world and writes renders, steady states, wavefront trees and figures.
pub fn demo(out: &Path) -> Result<(), String> {
    let started = std::time::Instant::now();
    if out.exists() && !out.is_dir() {
        return Err(format!("--out {}: is not a folder", out.display()));
    }
    let mut stage = Stage::new(out);
    let _ = writeln!(
        stage.summary,
        "{:<30} {:>8} {:>8} {:>14} {:>12} {:>12}",
        "world", "terms", "events", "stop", "total", "of steady"
    );
    let worlds = tprf::builtin::worlds();
    let total = worlds.len() + FIGURES.len() + crate::plane::SCENE_COUNT + 1;
    let _bar = ui::stages(total as u64); // a bar of these stages on a terminal
    for (stem, world) in worlds {
        ui::stage(&format!("demo: {stem}"));
        let budget = Budget::new()
            .with_horizon(exact("40")?)
            .with_max_bounces(64);
        let r = render::<Exact>(&world, &budget).map_err(|e| e.to_string())?;
        let steady = steady_state(&world).ok();
        let report = RenderReport::new(world.name(), &budget, &r, steady.as_ref())
            .map_err(|e| format!("{stem}: {e}"))?;
        stage.data(&format!("{stem}.render.json"), json_text(&report)?)?;
        if let Some(s) = &steady {
            stage.data(
                &format!("{stem}.steady.json"),
                steady_json(&world, s) + "\n",
            )?;
        }
        let tree = tprf::line::wavefront_tree(&world, 3, 10_000).map_err(|e| e.to_string())?;
        stage.data(&format!("{stem}.tree.json"), json_text(&tree)?)?;
        for o in &report.observers {
            let _ = writeln!(
                stage.summary,
                "{:<30} {:>8} {:>8} {:>14} {:>12.6} {:>12}",
                format!("{stem}:{}", o.observer),
                o.terms.len(),
                r.stop.events,
                format!("{:?}", r.stop.reason),
                o.total.f64,
                o.fraction_of_steady
                    .map(|f| format!("{:.9}", f))
                    .unwrap_or_else(|| "-".into())
            );
        }
        if !num_traits::Zero::is_zero(&r.ledger.imbalance()) {
            return Err(format!("{stem}: the exact ledger does not balance"));
        }
    }
    for f in FIGURES {
        ui::stage(&format!("demo: figures of {}", f.stem));
        let world = tprf::builtin::world(f.stem)
            .ok_or_else(|| format!("{}: no such built-in world", f.stem))?;
        figures(&mut stage, f, &world)?;
    }
    crate::plane::demo(&mut stage)?;
    ui::stage("demo: solve");
    crate::solve::demo(&mut stage)?;
    let _ = writeln!(
        stage.summary,
        "wrote {} files under {}:",
        stage.written.len(),
        out.display()
    );
    // Grouped by world: "seed-two-walls: render.json steady.json …".
    let mut groups: Vec<(String, Vec<String>)> = Vec::new();
    for name in &stage.written {
        let (world, rest) = name.split_once('.').unwrap_or((name, ""));
        match groups.iter_mut().find(|(w, _)| w == world) {
            Some((_, files)) => files.push(rest.to_string()),
            None => groups.push((world.to_string(), vec![rest.to_string()])),
        }
    }
    for (world, files) in groups {
        let _ = writeln!(stage.summary, "  {world}.{{{}}}", files.join(", "));
    }
    let _ = writeln!(stage.summary, "in {:.1} s", started.elapsed().as_secs_f64());
    stage.commit()
}

/// Draws one world's figures (PNG and SVG) and stages its measurement.
fn figures(stage: &mut Stage, f: &Figures, world: &World) -> Result<(), String> {
    let stem = f.stem;
    let err = |e: &dyn std::fmt::Display| format!("{stem}: {e}");
    let r = render::<Exact>(world, &Budget::new().with_horizon(exact(f.horizon)?))
        .map_err(|e| err(&e))?;
    let tree = tprf::line::wavefront_tree(world, 3, 10_000).map_err(|e| err(&e))?;
    let deep = tprf::line::wavefront_tree(world, 8, 200_000).map_err(|e| err(&e))?;

    // The measurement of the first observer, in a window that covers the stem plot.
    let bins: Bins = f.bins.parse().map_err(|e| err(&e))?;
    let mut sensor = Sensor::new(
        f.pulse.parse().map_err(|e| err(&e))?,
        Envelope::Dirac,
        bins.clone().into(),
    )
    .map_err(|e| err(&e))?
    .with_ambient(exact(f.ambient)?)
    .map_err(|e| err(&e))?;
    for n in f.noise {
        sensor = sensor
            .with_noise(n.parse().map_err(|e| err(&e))?)
            .map_err(|e| err(&e))?;
    }
    let first = r
        .tprfs
        .first()
        .ok_or_else(|| format!("{stem}: the world has no observer"))?;
    let m = sensor
        .measure(&first.terms.train(), NOISE_SEED)
        .map_err(|e| err(&e))?;
    let name = format!("{stem}.measure-{}", first.observer);
    for format in [
        tprf::sensor::OutputFormat::Json,
        tprf::sensor::OutputFormat::Csv,
    ] {
        let mut bytes = Vec::new();
        output::write_to(&m, format, &mut bytes).map_err(|e| err(&e))?;
        stage.data(&format!("{name}.{}", format.extension()), bytes)?;
    }
    let noise: Vec<String> = f.noise.iter().map(|n| n.to_string()).collect();
    let measure_title = format!(
        "{}: observer {} measured ({} pulse, {} bins, noise {})",
        world.name(),
        first.observer,
        sensor.pulse(),
        bins.count(),
        noise.join(" + ")
    );

    for ext in ["png", "svg"] {
        let file = |suffix: &str| format!("{stem}.{suffix}.{ext}");
        stage.figure(&file("world"), |t| plot_world(t, world))?;
        stage.figure(&file("spacetime"), |t| plot_wavefront_tree(t, &tree, world))?;
        stage.figure(&file("tree"), |t| {
            plot_wavefront_tree_abstract(t, &tree, world, 4)
        })?;
        stage.figure(&file("streak"), |t| {
            plot_streak(t, &deep, world, (300, 300))
        })?;
        for t in &r.tprfs {
            let o = &t.observer;
            stage.figure(&file(&format!("tprf-{o}")), |target| {
                plot_tprf(
                    target,
                    &format!("{}: TPRF of observer {o}", world.name()),
                    &t.terms,
                    None,
                )
            })?;
            for (scale, suffix) in [(YScale::Linear, ""), (YScale::Log, "-log")] {
                stage.figure(&file(&format!("layers-{o}{suffix}")), |target| {
                    plot_bounce_layers(
                        target,
                        &format!("{}: TPRF of observer {o} by bounce count", world.name()),
                        &t.terms,
                        6,
                        scale,
                    )
                })?;
            }
        }
        let mut image =
            Image::new(ImageFormat::from_path(Path::new(&file("x"))).map_err(|e| err(&e))?);
        plot_measurement(&mut image, &measure_title, &first.terms, &m, &bins)
            .map_err(|e| err(&e))?;
        stage.data(&file(&format!("measure-{}", first.observer)), image.bytes)?;
    }
    Ok(())
}
