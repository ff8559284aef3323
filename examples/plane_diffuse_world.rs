//! The seed's 2D example world: two half-reflectance Lambertian opaque walls with the light
//! and the eye between them. The deterministic solver gives the exact single bounce off each
//! wall (continuous terms); the independent Monte Carlo tracer gives every bounce layer, so
//! this example prints and plots the layers k = 1..=6 beside the exact k = 1 and reports
//! their agreement in standard errors.
//!
//! Run with `cargo run --release --example plane_diffuse_world [OUT_DIR] [PATHS]` (default
//! `out/plane-diffuse-world`, 2 000 000 paths).

use std::path::PathBuf;
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::response::WithContinuous;
use tprf::sensor::{Bins, Envelope, Sensor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "out/plane-diffuse-world".into()),
    );
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 2_000_000,
    };
    std::fs::create_dir_all(&out)?;
    let half = tprf::scalar::ratio(1, 2);
    // Walls x = ±2 for y ∈ [−20, 20], facing each other; the light at the centre, the eye
    // (a fluence observer) at (1, 0).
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
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new()))?;
    let tprf = &r.render.tprfs[0];
    let width = 0.25;
    let bins = Bins::from_f64(0.0, width, 160)?;
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into())?;
    let exact1 = sensor
        .expected(&WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &tprf.continuous,
        ))?
        .values;
    let max_bounces = 6;
    let t0 = std::time::Instant::now();
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 11,
            max_bounces,
            detector: 0.0,
            bins: bins.clone(),
        },
    )?;
    let secs = t0.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let mut text = String::new();
    use std::fmt::Write;
    writeln!(
        text,
        "seed 2D world: {paths} Monte Carlo paths in {secs:.2} s"
    )?;
    let l = r.ledger();
    writeln!(
        text,
        "specular tracer ledger: emitted {:.6} = absorbed {:.6} + escaped {:.6} + handed to diffuse {:.6} (imbalance {:.1e})",
        l.emitted,
        l.absorbed(),
        l.escaped(),
        l.diffused(),
        l.imbalance()
    )?;
    let (mut chi, mut n) = (0.0, 0);
    for (k, (&d, (&m, &s))) in exact1
        .iter()
        .zip(c.layers[1].iter().zip(&c.layer_std_error[1]))
        .enumerate()
    {
        if s > 0.0 {
            let z = (m - d) / s;
            chi += z * z;
            n += 1;
            if k % 8 == 0 {
                writeln!(
                    text,
                    "bin {k:3}: exact k=1 {d:.6e}, MC k=1 {m:.6e} ± {s:.1e} (z = {z:+.2})"
                )?;
            }
        }
    }
    writeln!(
        text,
        "layer 1: χ²/bins = {:.3} over {n} bins (≈ 1 when the two agree within their errors)",
        chi / n.max(1) as f64
    )?;
    for k in 1..=max_bounces as usize {
        let total: f64 = c.layers[k].iter().sum();
        let se: f64 = c.layer_std_error[k]
            .iter()
            .map(|s| s * s)
            .sum::<f64>()
            .sqrt();
        writeln!(
            text,
            "layer {k}: total {total:.6e} (± {se:.1e}, bins summed in quadrature)"
        )?;
    }
    let exact_total: f64 = exact1.iter().sum();
    writeln!(text, "exact layer 1 total in the bins: {exact_total:.6e}")?;
    std::fs::write(out.join("layers.txt"), &text)?;
    print!("{text}");
    let centres = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(k, x)| ((k as f64 + 0.5) * width, x / width))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    let mut series = vec![Series::line("k = 1, exact", centres(&exact1))];
    for k in 1..=4 {
        series.push(Series::points(
            &format!("k = {k}, Monte Carlo"),
            centres(&c.layers[k]),
        ));
    }
    plot_lines(
        out.join("layers.png"),
        "Seed 2D world: bounce layers",
        "t (optical path length)",
        "energy per unit time",
        &series,
        false,
        true,
    )?;
    Ok(())
}
