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
use std::path::Path;
use tprf::io::{steady_json, write_atomic, RenderReport};
use tprf::line::plot::{
    plot_streak, plot_wavefront_tree, plot_wavefront_tree_abstract, plot_world,
};
use tprf::line::{render, steady_state, World};
use tprf::plot::{plot_bounce_layers, plot_tprf, YScale};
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

fn exact(s: &str) -> Exact {
    parse_exact(s).expect("a valid literal")
}

/// Runs every built-in world and writes renders, steady states, wavefront trees and figures.
pub fn demo(out: &Path) -> Result<(), String> {
    let started = std::time::Instant::now();
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let mut written: Vec<String> = Vec::new();
    let mut write = |name: String, text: &str| -> Result<(), String> {
        let path = out.join(&name);
        write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
        written.push(name);
        Ok(())
    };
    println!(
        "{:<30} {:>8} {:>8} {:>14} {:>12} {:>12}",
        "world", "terms", "events", "stop", "total", "of steady"
    );
    for (stem, world) in tprf::builtin::worlds() {
        let budget = Budget::new().with_horizon(exact("40")).with_max_bounces(64);
        let r = render::<Exact>(&world, &budget).map_err(|e| e.to_string())?;
        let steady = steady_state(&world).ok();
        let report = RenderReport::new(world.name(), &budget, &r, steady.as_ref())
            .map_err(|e| format!("{stem}: {e}"))?;
        write(format!("{stem}.render.json"), &report.to_json())?;
        if let Some(s) = &steady {
            write(format!("{stem}.steady.json"), &steady_json(&world, s))?;
        }
        let tree = tprf::line::wavefront_tree(&world, 3, 10_000).map_err(|e| e.to_string())?;
        write(
            format!("{stem}.tree.json"),
            &serde_json::to_string_pretty(&tree).map_err(|e| e.to_string())?,
        )?;
        for o in &report.observers {
            println!(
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
        let world = tprf::builtin::world(f.stem)
            .ok_or_else(|| format!("{}: no such built-in world", f.stem))?;
        figures(out, f, &world, &mut written)?;
    }
    crate::plane::demo(out, &mut written)?;
    crate::solve::demo(out)?;
    println!("wrote {} files under {}:", written.len(), out.display());
    // Grouped by world: "seed-two-walls: render.json steady.json …".
    let mut groups: Vec<(&str, Vec<&str>)> = Vec::new();
    for name in &written {
        let (world, rest) = name.split_once('.').unwrap_or((name, ""));
        match groups.iter_mut().find(|(w, _)| *w == world) {
            Some((_, files)) => files.push(rest),
            None => groups.push((world, vec![rest])),
        }
    }
    for (world, files) in groups {
        println!("  {world}.{{{}}}", files.join(", "));
    }
    println!("in {:.1} s", started.elapsed().as_secs_f64());
    Ok(())
}

/// Draws one world's figures (PNG and SVG) and writes its measurement.
fn figures(
    out: &Path,
    f: &Figures,
    world: &World,
    written: &mut Vec<String>,
) -> Result<(), String> {
    let stem = f.stem;
    let err = |e: &dyn std::fmt::Display| format!("{stem}: {e}");
    let r = render::<Exact>(world, &Budget::new().with_horizon(exact(f.horizon)))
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
    .with_ambient(exact(f.ambient))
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
        let file = format!("{name}.{}", format.extension());
        output::write(&m, format, out.join(&file)).map_err(|e| err(&e))?;
        written.push(file);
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
        let mut file = |suffix: &str| {
            let name = format!("{stem}.{suffix}.{ext}");
            written.push(name.clone());
            out.join(name)
        };
        plot_world(file("world"), world).map_err(|e| err(&e))?;
        plot_wavefront_tree(file("spacetime"), &tree, world).map_err(|e| err(&e))?;
        plot_wavefront_tree_abstract(file("tree"), &tree, world, 4).map_err(|e| err(&e))?;
        plot_streak(file("streak"), &deep, world, (300, 300)).map_err(|e| err(&e))?;
        for t in &r.tprfs {
            let o = &t.observer;
            plot_tprf(
                file(&format!("tprf-{o}")),
                &format!("{}: TPRF of observer {o}", world.name()),
                &t.terms,
                None,
            )
            .map_err(|e| err(&e))?;
            for (scale, suffix) in [(YScale::Linear, ""), (YScale::Log, "-log")] {
                plot_bounce_layers(
                    file(&format!("layers-{o}{suffix}")),
                    &format!("{}: TPRF of observer {o} by bounce count", world.name()),
                    &t.terms,
                    6,
                    scale,
                )
                .map_err(|e| err(&e))?;
            }
        }
        plot_measurement(
            &file(&format!("measure-{}", first.observer)),
            &measure_title,
            &first.terms,
            &m,
            &bins,
        )
        .map_err(|e| err(&e))?;
    }
    Ok(())
}
