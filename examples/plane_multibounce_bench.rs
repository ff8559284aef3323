//! Benchmark of the multi-bounce diffuse layers (`tprf::plane::diffuse::diffuse_layers`)
//! against the Monte Carlo tracer on the seed's 2D world (walls x = ±2, y ∈ [−20, 20],
//! ρ = 1/2, light at the centre, fluence eye at (1, 0)), 160 bins of 1/4 up to t = 40. The
//! quantity is the multi-bounce response: layers 2..=5 summed.
//!
//! - Cost against refinement level (each level alone: panels and grid step halved) and
//!   against the tolerance (the adaptive refinement, all its levels), with the L1 error
//!   against the reference: the finest level (its own estimated error is printed).
//! - The cost to reach 1 % relative L1 error (the cheapest level within it).
//! - The Monte Carlo: a run of `PATHS` paths is timed and its expected L1 noise Σσ·√(2/π)
//!   measured; since the noise falls as 1/√N, the time for 1 % is time·(noise/1 %)².
//! - The ratio of the two.
//!
//! Run with `cargo run --release --example plane_multibounce_bench [PATHS]` (default 400 000).

use std::time::Instant;
use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::sensor::Bins;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: u64 = match std::env::args().nth(1) {
        Some(p) => p.parse()?,
        None => 400_000,
    };
    let half = tprf::scalar::ratio(1, 2);
    let scene = SceneSpec::new("seed 2D world")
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
        .build()?;
    let bins = Bins::from_f64(0.0, 0.25, 160)?;
    let kmax = 5u32;
    let base = LayerOptions::new(bins.clone())
        .with_max_bounces(kmax)
        .with_initial_panel(1.0)
        .with_substeps(1);
    let multi = |levels: &[Vec<Vec<f64>>]| -> Vec<f64> {
        (0..bins.count())
            .map(|b| (2..=kmax as usize).map(|k| levels[k - 1][0][b]).sum())
            .collect()
    };
    let l1 = |a: &[f64], b: &[f64]| -> f64 { a.iter().zip(b).map(|(x, y)| (x - y).abs()).sum() };
    // The levels, each timed on its own.
    let t = Instant::now();
    let d = diffuse_layers(
        &scene,
        &base.clone().with_tolerance(1e-12).with_max_levels(4),
    )?;
    let all_secs = t.elapsed().as_secs_f64();
    let finest = d.levels.last().expect("levels");
    let reference = multi(&finest.binned);
    let norm: f64 = reference.iter().sum();
    let ref_est: f64 = (2..=kmax as usize)
        .filter_map(|k| finest.change[k - 1])
        .sum();
    println!("seed 2D world, multi-bounce response (layers 2..={kmax}), L1 norm {norm:.5e}");
    println!(
        "reference: level {} ({} panels), its own estimated L1 error |Δ| {:.2} %; all levels {all_secs:.2} s",
        d.levels.len() - 1,
        finest.panels,
        100.0 * ref_est / norm
    );
    println!("| level | panels | step | time (s) | L1 error vs reference | stated |Δ| |");
    println!("|---|---|---|---|---|---|");
    let mut cost_1pct = None;
    for (i, lv) in d.levels.iter().enumerate().take(d.levels.len() - 1) {
        let e = l1(&multi(&lv.binned), &reference) / norm;
        let est: Option<f64> = (2..=kmax as usize).map(|k| lv.change[k - 1]).sum();
        println!(
            "| {i} | {} | {} | {:.3} | {:.2} % | {} |",
            lv.panels,
            lv.time_step,
            lv.seconds,
            100.0 * e,
            est.map_or("-".into(), |x| format!("{:.2} %", 100.0 * x / norm))
        );
        if e <= 0.01 && cost_1pct.is_none() {
            cost_1pct = Some((lv.panel_length, lv.seconds));
        }
    }
    // Single levels between the doubling levels: panel length h and step W/m.
    println!();
    println!("| panel length | step | panels | time (s) | L1 error vs reference |");
    println!("|---|---|---|---|---|");
    for (h, m) in [(0.75, 2), (0.5, 2), (0.375, 3), (0.3, 4)] {
        let r = diffuse_layers(
            &scene,
            &base
                .clone()
                .with_initial_panel(h)
                .with_substeps(m)
                .with_tolerance(1e9)
                .with_max_levels(2),
        )?;
        let lv = &r.levels[0];
        let e = l1(&multi(&lv.binned), &reference) / norm;
        println!(
            "| {h} | {:.4} | {} | {:.3} | {:.2} % |",
            lv.time_step,
            lv.panels,
            lv.seconds,
            100.0 * e
        );
        if e <= 0.01 && cost_1pct.is_none_or(|(_, s)| lv.seconds < s) {
            cost_1pct = Some((h, lv.seconds));
        }
    }
    println!();
    println!("| tolerance | levels | stop | time (s) | L1 error vs reference | stated error |");
    println!("|---|---|---|---|---|---|");
    for tol in [0.2, 0.1, 0.05, 0.03] {
        let t = Instant::now();
        let r = diffuse_layers(&scene, &base.clone().with_tolerance(tol).with_max_levels(4))?;
        let secs = t.elapsed().as_secs_f64();
        let got: Vec<f64> = (0..bins.count())
            .map(|b| (2..=kmax).map(|k| r.layer(k).unwrap().binned[0][b]).sum())
            .collect();
        let stated: f64 = (2..=kmax).map(|k| r.layer(k).unwrap().error).sum();
        println!(
            "| {tol} | {} | {} | {secs:.3} | {:.2} % | {:.2} % |",
            r.levels.len(),
            r.stop.name(),
            100.0 * l1(&got, &reference) / norm,
            100.0 * stated / norm
        );
    }
    // The Monte Carlo.
    let t = Instant::now();
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 99,
            max_bounces: kmax,
            detector: 0.0,
            bins: bins.clone(),
        },
    )?;
    let mc_secs = t.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let mc_multi: Vec<f64> = (0..bins.count())
        .map(|b| (2..=kmax as usize).map(|k| c.layers[k][b]).sum())
        .collect();
    // The standard error of the summed layers per bin (the layers of one path are
    // correlated; the sum's σ is bounded by the sum of σ's, used here: conservative for MC).
    let sigma: Vec<f64> = (0..bins.count())
        .map(|b| (2..=kmax as usize).map(|k| c.layer_std_error[k][b]).sum())
        .collect();
    let noise = sigma.iter().sum::<f64>() * (2.0 / std::f64::consts::PI).sqrt() / norm;
    let measured = l1(&mc_multi, &reference) / norm;
    let mc_1pct = mc_secs * (noise / 0.01).powi(2);
    println!();
    println!(
        "Monte Carlo: {paths} paths in {mc_secs:.2} s: expected L1 noise {:.2} % (bound from Σσ), measured L1 vs reference {:.2} %",
        100.0 * noise,
        100.0 * measured
    );
    println!("Monte Carlo time for 1 % L1: {mc_1pct:.2} s (scaled by (noise/1 %)²)");
    match cost_1pct {
        Some((i, s)) => println!(
            "deterministic time for 1 % L1: {s:.3} s (one level, panel length {i}); ratio Monte Carlo / deterministic = {:.1}",
            mc_1pct / s
        ),
        None => println!("no level below the reference reached 1 % L1"),
    }
    Ok(())
}
