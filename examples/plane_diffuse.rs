//! The 2D diffuse single bounce: a Lambertian floor partly shaded by a black blocker, lit by
//! a point pulse and read by a fluence observer. Renders it (the direct Dirac term plus the
//! exact single-bounce continuous term), bins it through the shared sensor, runs the
//! independent Monte Carlo tracer on the same bins, prints both with the Monte Carlo
//! standard errors, and plots them with the density h(t) (its 1/√ onset at the Fermat point
//! and the jumps at the shadow's edges).
//!
//! Run with `cargo run --release --example plane_diffuse [OUT_DIR] [PATHS]` (default
//! `out/plane-diffuse`, 1 000 000 paths).

use std::path::PathBuf;
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::sensor::{Bins, Envelope, Sensor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(args.next().unwrap_or_else(|| "out/plane-diffuse".into()));
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 1_000_000,
    };
    std::fs::create_dir_all(&out)?;
    let scene = SceneSpec::new("shaded Lambertian floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "blocker",
            Point::new(tprf::scalar::ratio(-1, 2), tprf::scalar::ratio(1, 1)),
            Point::new(tprf::scalar::ratio(1, 2), tprf::scalar::ratio(1, 1)),
            Material::Black,
        ))
        .emitter(Emitter::point("pulse", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new_i(2, 2),
        )))
        .build()?;
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new()))?;
    let tprf = &r.render.tprfs[0];
    let term = &tprf.continuous[0].term;
    let m = term.mass()?;
    let ledger = r.ledger();
    let bins = Bins::from_f64(0.0, 0.25, 48)?;
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into())?;
    let det = sensor.expected(tprf)?;
    let t0 = std::time::Instant::now();
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 7,
            max_bounces: 1,
            detector: 0.0,
            bins: bins.clone(),
        },
    )?;
    let mc_time = t0.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    let mut text = String::new();
    use std::fmt::Write;
    writeln!(
        text,
        "single-bounce mass {:.12e} ± {:.1e}; breakpoints {:?}",
        m.value,
        m.error,
        term.breakpoints()
    )?;
    writeln!(
        text,
        "ledger: emitted {:.6}, absorbed {:.6}, escaped {:.6}, handed to diffuse {:.6}, imbalance {:.1e}",
        ledger.emitted,
        ledger.absorbed(),
        ledger.escaped(),
        ledger.diffused(),
        ledger.imbalance()
    )?;
    writeln!(text, "Monte Carlo: {paths} paths in {mc_time:.2} s")?;
    writeln!(
        text,
        "bin  start   deterministic    monte carlo ± σ       (mc − det)/σ"
    )?;
    let mut worst: f64 = 0.0;
    for (k, (d, (mv, s))) in det
        .values
        .iter()
        .zip(c.mean.iter().zip(&c.std_error))
        .enumerate()
    {
        if *d == 0.0 && *mv == 0.0 {
            continue;
        }
        let z = if *s > 0.0 { (mv - d) / s } else { 0.0 };
        worst = worst.max(z.abs());
        writeln!(
            text,
            "{k:3}  {:5.2}  {d:.6e}  {mv:.6e} ± {s:.1e}  {z:+.2}",
            k as f64 * 0.25
        )?;
    }
    writeln!(text, "largest |z| = {worst:.2}")?;
    std::fs::write(out.join("table.txt"), &text)?;
    print!("{text}");
    // The figure: bin masses per unit time, and the density h(t).
    let w = 0.25;
    let single = sensor.expected(&tprf::response::WithContinuous(
        &tprf::ImpulseTrain::<f64>::empty(),
        &tprf.continuous,
    ))?;
    let det_pts: Vec<(f64, f64)> = single
        .values
        .iter()
        .enumerate()
        .map(|(k, v)| ((k as f64 + 0.5) * w, v / w))
        .filter(|p| p.1 > 0.0)
        .collect();
    let mc_pts: Vec<(f64, f64)> = c.layers[1]
        .iter()
        .enumerate()
        .map(|(k, v)| ((k as f64 + 0.5) * w, v / w))
        .filter(|p| p.1 > 0.0)
        .collect();
    let (lo, hi) = term.support();
    let dens: Vec<(f64, f64)> = (1..2000)
        .map(|i| lo + (hi - lo) * i as f64 / 2000.0)
        .map(|t| (t, term.density(t)))
        .filter(|p| p.1 > 0.0)
        .collect();
    plot_lines(
        out.join("diffuse-single.png"),
        "Single bounce off a shaded Lambertian floor",
        "t (optical path length)",
        "energy per unit time",
        &[
            Series::line("h(t), exact", dens),
            Series::markers("bins / width (deterministic)", det_pts),
            Series::points("Monte Carlo, 1 bounce", mc_pts),
        ],
        false,
        true,
    )?;
    Ok(())
}
