//! The multi-bounce diffuse layers with mirrors (`tprf::plane::diffuse::diffuse_layers`,
//! mirrors by the image method):
//!
//! 1. a diffuse box (albedo 1/2) whose right wall is a perfect mirror, against its unfolding
//!    (the all-diffuse box twice as large with the image source), per layer: totals, the
//!    stated errors, the L1 distance between the two, the time;
//! 2. a floor under a mirror against the Monte Carlo: the layer of two diffuse bounces
//!    (floor → mirror → floor) against the Monte Carlo's layer of three events, χ² per bin
//!    and the largest |z|, and the time of both.
//!
//! Run with `cargo run --release --example plane_multibounce_mirrors [PATHS]` (default
//! 1 000 000).

use std::time::Instant;
use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::sensor::Bins;

fn lam(name: &str, a: (i64, i64), b: (i64, i64)) -> SegmentSpec {
    SegmentSpec::new(
        name,
        Point::new_i(a.0, a.1),
        Point::new_i(b.0, b.1),
        Material::lambertian(ratio(1, 2)),
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let paths: u64 = match std::env::args().nth(1) {
        Some(p) => p.parse()?,
        None => 1_000_000,
    };
    let e = Point::new(ratio(-1, 4), ratio(-1, 2));
    let o = Point::new(ratio(-1, 2), ratio(1, 4));
    let mirrored = SceneSpec::new("mirror box")
        .segment(lam("bottom", (-1, -1), (1, -1)))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(1, -1),
            Point::new_i(1, 1),
            Material::mirror(ratio(1, 1)),
        ))
        .segment(lam("top", (1, 1), (-1, 1)))
        .segment(lam("left", (-1, 1), (-1, -1)))
        .emitter(Emitter::point("e", e.clone()))
        .observer(Observer::Point(PointObserver::fluence("o", o.clone())))
        .build()?;
    let unfolded = SceneSpec::new("doubled box")
        .segment(lam("bottom", (-1, -1), (3, -1)))
        .segment(lam("right", (3, -1), (3, 1)))
        .segment(lam("top", (3, 1), (-1, 1)))
        .segment(lam("left", (-1, 1), (-1, -1)))
        .emitter(Emitter::point("e", e))
        .emitter(Emitter::point(
            "image",
            Point::new(ratio(9, 4), ratio(-1, 2)),
        ))
        .observer(Observer::Point(PointObserver::fluence("o", o)))
        .build()?;
    let opts = LayerOptions::new(Bins::from_f64(0.0, 0.25, 48)?)
        .with_max_bounces(6)
        .with_tolerance(1e-9)
        .with_max_levels(3);
    let t0 = Instant::now();
    let m = diffuse_layers(&mirrored, &opts)?;
    let tm = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let u = diffuse_layers(&unfolded, &opts)?;
    let tu = t0.elapsed().as_secs_f64();
    println!("1. mirror box ({tm:.2} s) against its unfolding ({tu:.2} s), 3 levels");
    println!("| k | mirrored | stated | unfolded | stated | L1 distance |");
    println!("|---|---|---|---|---|---|");
    for k in 1..=6 {
        let (a, b) = (m.layer(k).unwrap(), u.layer(k).unwrap());
        let (sa, sb): (f64, f64) = (a.binned[0].iter().sum(), b.binned[0].iter().sum());
        let dist: f64 = a.binned[0]
            .iter()
            .zip(&b.binned[0])
            .map(|(x, y)| (x - y).abs())
            .sum();
        println!(
            "| {k} | {sa:.6e} | {:.2e} | {sb:.6e} | {:.2e} | {dist:.2e} |",
            a.error, b.error
        );
    }
    println!(
        "ledger imbalance {:.1e}, truncated {:.1e}, omitted {:?}",
        m.ledger.imbalance(),
        m.ledger.truncated,
        m.omitted
    );

    let floor = SceneSpec::new("floor under a mirror")
        .segment(lam("floor", (-3, 0), (3, 0)))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(2, 2),
            Point::new_i(-2, 2),
            Material::mirror(ratio(1, 1)),
        ))
        .emitter(Emitter::cone(
            "e",
            Point::new_i(-1, 1),
            Point::new_i(-1, -1),
            Point::new_i(1, -1),
        ))
        .observer(Observer::Point(PointObserver {
            sectors: vec![Sector {
                from: Point::new_i(-1, -1),
                to: Point::new_i(1, -1),
                value: ratio(1, 1),
            }],
            ..PointObserver::fluence("o", Point::new_i(1, 1))
        }))
        .build()?;
    let bins = Bins::from_f64(5.5, 0.0625, 48)?;
    let t0 = Instant::now();
    let d = diffuse_layers(
        &floor,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(2)
            .with_tolerance(1e-9)
            .with_initial_panel(0.5)
            .with_max_levels(4),
    )?;
    let td = t0.elapsed().as_secs_f64();
    let t0 = Instant::now();
    let mc = trace(
        &floor,
        &McOptions {
            paths,
            seed: 11,
            max_bounces: 3,
            detector: 0.0,
            bins,
        },
    )?;
    let tmc = t0.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let l2 = d.layer(2).unwrap();
    let (mut chi2, mut n, mut zmax) = (0.0, 0, 0.0f64);
    for ((&mv, &s), &v) in c.layers[3]
        .iter()
        .zip(&c.layer_std_error[3])
        .zip(&l2.binned[0])
    {
        if s > 0.0 {
            let z = (mv - v) / s;
            chi2 += z * z;
            n += 1;
            zmax = zmax.max(z.abs());
        }
    }
    let tot: f64 = l2.binned[0].iter().sum();
    let mct: f64 = c.layers[3].iter().sum();
    println!(
        "2. floor under a mirror: panels ({td:.2} s, {} levels) layer 2 = {tot:.6e} ± {:.2e}; Monte Carlo ({paths} paths, {tmc:.2} s) layer 3 = {mct:.6e}; χ²/bins = {:.3} over {n} bins, largest |z| = {zmax:.2}",
        d.levels.len(),
        l2.error,
        chi2 / n.max(1) as f64
    );
    Ok(())
}
