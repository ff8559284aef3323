//! Benchmark of the multi-bounce diffuse layers (`tprf::plane::diffuse::diffuse_layers`)
//! against the Monte Carlo tracer on the seed's 2D world (walls x = ±2, y ∈ [−20, 20],
//! ρ = 1/2, light at the centre, fluence eye at (1, 0)), 160 bins of 1/4 up to t = 40. The
//! quantity is the multi-bounce response: layers 2..=5 summed.
//!
//! - The reference: the finest of `LEVELS` refinement levels (panel length 1/2ˡ, step
//!   1/2ˡ⁺²; its own estimated error, the change from the level before, is printed).
//! - Cost against refinement level (each level of that run: panels and grid step halved),
//!   against single levels of other panel lengths and steps, and against the tolerance (the
//!   adaptive refinement, all its levels), with the L1 error against the reference.
//! - The cost to reach 1 % relative L1 error (the cheapest configuration within it).
//! - The Monte Carlo: `PATHS` paths in 16 batches of different seeds, timed; the standard
//!   error of each bin of the summed layers comes from the spread of the batch means, and
//!   the expected L1 noise is Σσ·√(2/π) (Gaussian bins); since the noise falls as 1/√N, the
//!   time for 1 % is time·(noise/1 %)².
//! - The ratio of the two. Both use every rayon thread (printed); run with
//!   `RAYON_NUM_THREADS=1` for the single-thread figures.
//!
//! Run with `cargo run --release --example plane_multibounce_bench [PATHS] [LEVELS]`
//! (default 400 000 paths, 5 levels).

use std::time::Instant;
use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::sensor::Bins;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let arg = |i: usize, default: u64| -> Result<u64, Box<dyn std::error::Error>> {
        Ok(match std::env::args().nth(i) {
            Some(p) => p.parse()?,
            None => default,
        })
    };
    let paths = arg(1, 400_000)?;
    let ref_levels = arg(2, 5)?.clamp(2, 8) as usize;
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
    println!(
        "rayon threads: {} (Monte Carlo and deterministic alike)",
        rayon::current_num_threads()
    );
    // The levels, each timed on its own.
    let t = Instant::now();
    let d = diffuse_layers(
        &scene,
        &base
            .clone()
            .with_tolerance(1e-12)
            .with_max_levels(ref_levels),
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
        "reference: level {} ({} panels, h {}, step {}, {:.2} s), its own estimated L1 error |Δ| {:.2} %; all levels {all_secs:.2} s",
        d.levels.len() - 1,
        finest.panels,
        finest.panel_length,
        finest.time_step,
        finest.seconds,
        100.0 * ref_est / norm
    );
    println!();
    println!("| level | panels | h | step | time (s) | L1 error vs reference | stated |Δ| |");
    println!("|---|---|---|---|---|---|---|");
    let mut cost_1pct: Option<(String, f64, f64)> = None;
    let mut consider = |what: String, e: f64, s: f64| {
        if e <= 0.01 && cost_1pct.as_ref().is_none_or(|c| s < c.1) {
            cost_1pct = Some((what, s, e));
        }
    };
    for (i, lv) in d.levels.iter().enumerate().take(d.levels.len() - 1) {
        let e = l1(&multi(&lv.binned), &reference) / norm;
        let est: Option<f64> = (2..=kmax as usize).map(|k| lv.change[k - 1]).sum();
        println!(
            "| {i} | {} | {} | {} | {:.3} | {:.2} % | {} |",
            lv.panels,
            lv.panel_length,
            lv.time_step,
            lv.seconds,
            100.0 * e,
            est.map_or("-".into(), |x| format!("{:.2} %", 100.0 * x / norm))
        );
        consider(
            format!("level {i}: h {}, step {}", lv.panel_length, lv.time_step),
            e,
            lv.seconds,
        );
    }
    // Single levels between the doubling levels: panel length h and step 1/(4m).
    println!();
    println!("| panel length | step | panels | time (s) | L1 error vs reference |");
    println!("|---|---|---|---|---|");
    for (h, m) in [
        (0.5, 3),
        (0.375, 2),
        (0.375, 3),
        (0.3, 3),
        (0.3, 4),
        (0.25, 3),
    ] {
        let r = diffuse_layers(
            &scene,
            &base
                .clone()
                .with_initial_panel(h)
                .with_substeps(m)
                .with_refine_time(false)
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
        consider(format!("one level: h {h}, step 1/{}", 4 * m), e, lv.seconds);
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
        let e = l1(&got, &reference) / norm;
        println!(
            "| {tol} | {} | {} | {secs:.3} | {:.2} % | {:.2} % |",
            r.levels.len(),
            r.stop.name(),
            100.0 * e,
            100.0 * stated / norm
        );
        consider(format!("tolerance {tol} (adaptive)"), e, secs);
    }
    // The Monte Carlo, in batches of different seeds.
    const BATCHES: u64 = 16;
    let per = (paths / BATCHES).max(1);
    let t = Instant::now();
    let mut batch_means: Vec<Vec<f64>> = Vec::new();
    for b in 0..BATCHES {
        let mc = trace(
            &scene,
            &McOptions {
                paths: per,
                seed: 1000 + b,
                max_bounces: kmax,
                detector: 0.0,
                bins: bins.clone(),
            },
        )?;
        let c = &mc.channels[0];
        batch_means.push(
            (0..bins.count())
                .map(|i| (2..=kmax as usize).map(|k| c.layers[k][i]).sum())
                .collect(),
        );
    }
    let mc_secs = t.elapsed().as_secs_f64();
    let nb = BATCHES as f64;
    let mut mc_mean = vec![0.0; bins.count()];
    let mut sigma = vec![0.0; bins.count()];
    for i in 0..bins.count() {
        let mean = batch_means.iter().map(|m| m[i]).sum::<f64>() / nb;
        let var = batch_means
            .iter()
            .map(|m| (m[i] - mean).powi(2))
            .sum::<f64>()
            / (nb - 1.0);
        mc_mean[i] = mean;
        sigma[i] = (var / nb).sqrt();
    }
    let noise = sigma.iter().sum::<f64>() * (2.0 / std::f64::consts::PI).sqrt() / norm;
    let measured = l1(&mc_mean, &reference) / norm;
    let mc_1pct = mc_secs * (noise / 0.01).powi(2);
    println!();
    println!(
        "Monte Carlo: {} paths ({BATCHES} batches) in {mc_secs:.2} s: expected L1 noise {:.2} % (σ per bin from the batch means), measured L1 vs reference {:.2} %",
        per * BATCHES,
        100.0 * noise,
        100.0 * measured
    );
    println!("Monte Carlo time for 1 % L1: {mc_1pct:.2} s (scaled by (noise/1 %)²)");
    match cost_1pct {
        Some((what, s, e)) => println!(
            "deterministic time for 1 % L1: {s:.3} s ({what}: {:.2} % vs reference); ratio Monte Carlo / deterministic = {:.1}",
            100.0 * e,
            mc_1pct / s
        ),
        None => println!("no configuration below the reference reached 1 % L1"),
    }
    Ok(())
}
