//! Convergence study of the multi-bounce diffuse layers (`tprf::plane::diffuse::diffuse_layers`)
//! on the seed's 2D world: two ρ = 1/2 Lambertian walls at x = ±2 (y ∈ [−20, 20]), the
//! light at the centre, a fluence eye at (1, 0), 160 bins of 1/4 up to t = 40.
//!
//! For each refinement level (panels and grid step halved together) it prints, per layer
//! k = 2..=K, the L1 error against the finest level (the reference), the level's own
//! difference estimate, and the L1 distance to an independent Monte Carlo reference
//! (`tprf::plane::montecarlo`, seeded) beside the Monte Carlo's own expected L1 noise
//! (Σ σ·√(2/π)); it plots the errors against the panel count (log–log) in
//! `OUT/convergence.png`, and the layers against the Monte Carlo in `OUT/layers.png`.
//!
//! Run with `cargo run --release --example plane_multibounce_convergence [OUT] [PATHS] [LEVELS]`
//! (default `out/plane-multibounce`, 4 000 000 paths, 5 levels).

use std::fmt::Write;
use std::path::PathBuf;
use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::sensor::Bins;

/// The seed's 2D world.
pub fn seed_world() -> Result<Scene, Box<dyn std::error::Error>> {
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

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "out/plane-multibounce".into()),
    );
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 4_000_000,
    };
    let nlevels: usize = match args.next() {
        Some(p) => p.parse()?,
        None => 5,
    };
    std::fs::create_dir_all(&out)?;
    let scene = seed_world()?;
    let width = 0.25;
    let bins = Bins::from_f64(0.0, width, 160)?;
    let kmax = 5u32;
    let t0 = std::time::Instant::now();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(kmax)
            .with_tolerance(1e-12)
            .with_max_levels(nlevels)
            .with_initial_panel(1.0)
            // `SUB=m` sets the steps per bin of level 0, `FIXDT=1` keeps the step fixed
            // while the panels are refined (to separate the two error sources).
            .with_substeps(
                std::env::var("SUB")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(1),
            )
            .with_refine_time(std::env::var("FIXDT").is_err()),
    )?;
    let det_secs = t0.elapsed().as_secs_f64();
    let t1 = std::time::Instant::now();
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 2026,
            max_bounces: kmax,
            detector: 0.0,
            bins: bins.clone(),
        },
    )?;
    let mc_secs = t1.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let mut text = String::new();
    writeln!(
        text,
        "seed 2D world, {} levels in {det_secs:.2} s (stop: {}); Monte Carlo {paths} paths in {mc_secs:.2} s",
        d.levels.len(),
        d.stop.name()
    )?;
    let finest = d.levels.last().expect("levels");
    let mut err_series = Vec::new();
    for k in 2..=kmax as usize {
        let reference = &finest.binned[k - 1][0];
        let norm: f64 = reference.iter().map(|x| x.abs()).sum();
        let mc_noise: f64 =
            c.layer_std_error[k].iter().sum::<f64>() * (2.0 / std::f64::consts::PI).sqrt();
        writeln!(
            text,
            "layer {k}: reference L1 norm {norm:.4e}; MC total {:.4e}, MC expected L1 noise {mc_noise:.2e} ({:.2} %)",
            c.layers[k].iter().sum::<f64>(),
            100.0 * mc_noise / norm
        )?;
        writeln!(
            text,
            "  panels   h        dt       err vs finest   estimate(|Δ|)   L1 vs MC    secs"
        )?;
        let (mut pts_ref, mut pts_est, mut pts_mc) = (Vec::new(), Vec::new(), Vec::new());
        for (i, lv) in d.levels.iter().enumerate() {
            let v = &lv.binned[k - 1][0];
            let e_ref = l1(v, reference);
            let e_mc = l1(v, &c.layers[k]);
            let est = lv.change[k - 1];
            writeln!(
                text,
                "  {:6}  {:7.4}  {:7.4}  {:12.3e}  {:>14}  {:10.3e}  {:6.3}",
                lv.panels,
                lv.panel_length,
                lv.time_step,
                e_ref / norm,
                est.map_or("-".to_string(), |e| format!("{:.3e}", e / norm)),
                e_mc / norm,
                lv.seconds
            )?;
            if i + 1 < d.levels.len() {
                pts_ref.push((lv.panels as f64, e_ref / norm));
            }
            if let Some(e) = est {
                pts_est.push((lv.panels as f64, e / norm));
            }
            pts_mc.push((lv.panels as f64, e_mc / norm));
        }
        if k <= 3 {
            err_series.push(Series::line(&format!("k = {k}: vs finest level"), pts_ref));
            err_series.push(Series::points(&format!("k = {k}: estimate |Δ|"), pts_est));
            err_series.push(Series::line(&format!("k = {k}: vs Monte Carlo"), pts_mc));
            let n = d.levels[0].panels as f64;
            err_series.push(Series::line(
                &format!("k = {k}: MC noise level"),
                vec![
                    (n, mc_noise / norm),
                    (finest.panels as f64, mc_noise / norm),
                ],
            ));
        }
    }
    std::fs::write(out.join("convergence.txt"), &text)?;
    print!("{text}");
    plot_lines(
        out.join("convergence.png"),
        "Seed 2D world: multi-bounce layers, relative L1 error",
        "panels",
        "relative L1 error",
        &err_series,
        true,
        true,
    )?;
    let centres = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(k, x)| ((k as f64 + 0.5) * width, x / width))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    let mut series = Vec::new();
    for k in 2..=4usize {
        series.push(Series::line(
            &format!("k = {k}, panels ({} panels)", finest.panels),
            centres(&finest.binned[k - 1][0]),
        ));
        series.push(Series::points(
            &format!("k = {k}, Monte Carlo"),
            centres(&c.layers[k]),
        ));
    }
    plot_lines(
        out.join("layers.png"),
        "Seed 2D world: bounce layers 2-4, panels vs Monte Carlo",
        "t (optical path length)",
        "energy per unit time",
        &series,
        false,
        true,
    )?;
    Ok(())
}
