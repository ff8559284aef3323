//! The two-bounce diffuse layer of the seed's 2D world by three independent methods: nested
//! adaptive integration (`tprf::plane::diffuse::two_bounce_layer`), the transient panel
//! radiosity (`diffuse_layers`) and the 2D Monte Carlo (`montecarlo::trace`, 2 bounces).
//!
//! The world: two ρ = 1/2 Lambertian walls at x = ±2 (y ∈ [−20, 20]), the light at the
//! centre, a fluence eye at (1, 0), 160 bins of 1/4 up to t = 40.
//!
//! It prints, and writes to `OUT/nested.txt`:
//! - the nested layer with its time breakpoints (tolerance 10⁻³, and 10⁻⁶: the reference),
//!   and without them (adaptive bisection alone) at a sequence of tolerances: wall time, the
//!   stated (estimated) relative L1 error, and the actual L1 error against the reference;
//! - the panel model's levels: wall time, its stated error, and its L1 error against the
//!   nested reference;
//! - the Monte Carlo: wall time, its L1 distance to the reference and its expected L1 noise
//!   Σσ·√(2/π), and the time it would need for a given noise (noise ∝ 1/√paths);
//! - a benchmark table: the time each method needs to reach 1 %, 0.1 % and 0.01 % relative L1
//!   error.
//!
//! Plots: `OUT/layer2.png` (the three layers), `OUT/cost.png` (error against wall time,
//! log–log).
//!
//! Run with `cargo run --release --example plane_nested [OUT] [PATHS]` (default
//! `out/plane-nested`, 1 000 000 paths).

use std::fmt::Write;
use std::path::PathBuf;
use std::time::Instant;
use tprf::plane::diffuse::{diffuse_layers, two_bounce_layer, LayerOptions, NestedOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::sensor::Bins;

/// The seed's 2D world.
fn seed_world() -> Result<Scene, Box<dyn std::error::Error>> {
    let half = tprf::scalar::ratio(1, 2);
    Ok(SceneSpec::new("seed 2D world")
        .segment(SegmentSpec::new(
            "left wall",
            Point::new_i(-2, 20),
            Point::new_i(-2, -20),
            Material::lambertian(half.clone()),
        ))
        .segment(SegmentSpec::new(
            "right wall",
            Point::new_i(2, -20),
            Point::new_i(2, 20),
            Material::lambertian(half),
        ))
        .emitter(Emitter::point("light", Point::new_i(0, 0)))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new_i(1, 0),
        )))
        .build()?)
}

fn l1(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum()
}

/// The time to reach relative error `target` on a log–log interpolation of (time, error)
/// points (`None` outside their range).
fn time_for(points: &[(f64, f64)], target: f64) -> Option<f64> {
    let mut best: Option<f64> = None;
    for w in points.windows(2) {
        let ((t0, e0), (t1, e1)) = (w[0], w[1]);
        if e0 >= target && e1 <= target && e0 > 0.0 && e1 > 0.0 {
            let f = (target.ln() - e0.ln()) / (e1.ln() - e0.ln());
            let t = (t0.ln() + f * (t1.ln() - t0.ln())).exp();
            best = Some(best.map_or(t, |b: f64| b.min(t)));
        }
    }
    if best.is_none() {
        // Already below target at the first point.
        if let Some(&(t, e)) = points.first() {
            if e <= target {
                return Some(t);
            }
        }
    }
    best
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "out/plane-nested".into()));
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 1_000_000,
    };
    std::fs::create_dir_all(&out)?;
    let scene = seed_world()?;
    let width = 0.25;
    let bins = Bins::from_f64(0.0, width, 160)?;
    let mut text = String::new();

    // The nested layer: with its time breakpoints (the default) at tolerance 10⁻³ and at
    // 10⁻⁶ (the reference), and without them (adaptive bisection alone) at a sequence of
    // tolerances, for the cost curve.
    let mut runs = Vec::new();
    let mut configs = vec![(true, 1e-3), (true, 1e-6)];
    for tol in [1e-1, 3e-2, 1e-2, 3e-3, 1e-3, 3e-4, 1e-4] {
        configs.push((false, tol));
    }
    for &(bp, tol) in &configs {
        let t = Instant::now();
        let l = two_bounce_layer(
            &scene,
            &NestedOptions::new(bins.clone())
                .with_tolerance(tol)
                .with_time_breakpoints(bp)
                .with_max_subdivisions(400_000),
        )?;
        runs.push((bp, tol, t.elapsed().as_secs_f64(), l));
    }
    let reference = runs[1].3.clone();
    let r = &reference.binned[0];
    let norm: f64 = r.iter().map(|x| x.abs()).sum();
    writeln!(
        text,
        "seed 2D world, layer 2: reference = nested with time breakpoints at tolerance 1e-6 (L1 norm {norm:.6e}, stated relative error {:.2e}, stop {})",
        reference.error / norm,
        reference.stop.name()
    )?;
    writeln!(text, "\nnested adaptive integration")?;
    writeln!(
        text,
        "  time bps  tolerance  pieces  subdiv  inner evals  secs     stated rel L1  actual rel L1 (vs reference)  stop"
    )?;
    let (mut nested_pts, mut adaptive_pts) = (Vec::new(), Vec::new());
    for (i, (bp, tol, secs, l)) in runs.iter().enumerate() {
        let actual = l1(&l.binned[0], r) / norm;
        writeln!(
            text,
            "  {:8}  {tol:9.0e}  {:6}  {:6}  {:11}  {secs:7.3}  {:13.3e}  {:>28}  {}",
            if *bp { "yes" } else { "no" },
            l.pieces,
            l.subdivisions,
            l.evaluations,
            l.error / l.norm(),
            if i == 1 {
                "(reference)".to_string()
            } else {
                format!("{actual:.3e}")
            },
            l.stop.name()
        )?;
        if i == 0 {
            // Its actual error against a reference of the same pieces says little: use the
            // stated estimate.
            nested_pts.push((*secs, l.error / l.norm()));
        } else if !bp && actual > 0.0 {
            adaptive_pts.push((*secs, actual));
        }
    }

    // The panel model's levels.
    let t = Instant::now();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(2)
            .with_tolerance(1e-12)
            .with_initial_panel(1.0)
            .with_substeps(1)
            .with_max_levels(5),
    )?;
    let panel_secs = t.elapsed().as_secs_f64();
    writeln!(
        text,
        "\npanel radiosity (diffuse_layers, K = 2; {} levels in {panel_secs:.2} s)",
        d.levels.len()
    )?;
    writeln!(
        text,
        "  panels  h       dt       secs     stated rel L1 (|Δ|)  actual rel L1 (vs nested)"
    )?;
    let mut panel_pts = Vec::new();
    let mut cum = 0.0;
    for lv in &d.levels {
        cum += lv.seconds;
        let actual = l1(&lv.binned[1][0], r) / norm;
        writeln!(
            text,
            "  {:6}  {:6.4}  {:7.5}  {:7.3}  {:>19}  {actual:.3e}",
            lv.panels,
            lv.panel_length,
            lv.time_step,
            lv.seconds,
            lv.change[1].map_or("-".to_string(), |e| format!("{:.3e}", e / norm)),
        )?;
        // A single level at this resolution costs its own time (no coarser levels needed
        // for the value; the estimate needs the previous level: cumulative time).
        panel_pts.push((cum, actual));
    }
    let panel = &d.layer(2).expect("layer 2").binned[0];

    // The Monte Carlo.
    let t = Instant::now();
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 2026,
            max_bounces: 2,
            detector: 0.0,
            bins: bins.clone(),
        },
    )?;
    let mc_secs = t.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let mc_noise = c.layer_std_error[2].iter().sum::<f64>() * (2.0 / std::f64::consts::PI).sqrt();
    let mc_dist = l1(&c.layers[2], r);
    let mc_rel = mc_noise / norm;
    writeln!(
        text,
        "\nMonte Carlo ({paths} paths, 2 bounces): {mc_secs:.2} s; L1 distance to the nested reference {:.3e}, expected L1 noise {:.3e} (relative)",
        mc_dist / norm,
        mc_rel
    )?;
    // Noise ∝ 1/√paths: time for relative noise e is mc_secs·(mc_rel/e)².
    let mc_time = |e: f64| mc_secs * (mc_rel / e).powi(2);
    let mc_pts: Vec<(f64, f64)> = [3e-2, 1e-2, 3e-3, 1e-3]
        .iter()
        .map(|&e| (mc_time(e), e))
        .collect();

    writeln!(
        text,
        "\ntime to reach a relative L1 error (interpolated log-log; MC scaled from its noise)"
    )?;
    writeln!(
        text,
        "  target   nested (s, stated)  nested, no time bps (s)  panels (s)  Monte Carlo (s)  MC / nested  panels / nested"
    )?;
    let f = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    for target in [1e-2, 1e-3, 1e-4] {
        // With its breakpoints the first pass is already below every target here (by its
        // stated error).
        let tn = nested_pts
            .first()
            .and_then(|&(t, e)| (e <= target).then_some(t));
        let ta = time_for(&adaptive_pts, target);
        let tp = time_for(&panel_pts, target);
        let tm = mc_time(target);
        writeln!(
            text,
            "  {target:6.0e}  {:>18}  {:>23}  {:>10}  {tm:15.1}  {:>11}  {:>15}",
            f(tn),
            f(ta),
            f(tp),
            tn.map_or("n/a".to_string(), |v| format!("{:.0}", tm / v)),
            match (tn, tp) {
                (Some(a), Some(b)) => format!("{:.2}", b / a),
                _ => "n/a".into(),
            }
        )?;
    }
    std::fs::write(out.join("nested.txt"), &text)?;
    print!("{text}");

    let centres = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(k, x)| ((k as f64 + 0.5) * width, x / width))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    plot_lines(
        out.join("layer2.png"),
        "Seed 2D world: layer 2 by nested integration, panels and Monte Carlo",
        "t (optical path length)",
        "energy per unit time",
        &[
            Series::line(
                &format!(
                    "panels ({} panels)",
                    d.levels.last().map_or(0, |l| l.panels)
                ),
                centres(panel),
            ),
            Series::points(
                &format!("Monte Carlo ({paths} paths)"),
                centres(&c.layers[2]),
            ),
            Series::line("nested integration", centres(r)),
        ],
        false,
        true,
    )?;
    plot_lines(
        out.join("cost.png"),
        "Seed 2D world, layer 2: relative L1 error against wall time",
        "wall time (s)",
        "relative L1 error",
        &[
            Series::points("nested, time breakpoints (stated error)", nested_pts),
            Series::line("nested, adaptive bisection only", adaptive_pts),
            Series::line("panel radiosity (cumulative levels)", panel_pts),
            Series::line("Monte Carlo (expected noise)", mc_pts),
        ],
        true,
        true,
    )?;
    Ok(())
}
