//! Mixed chains of the 2D diffuse single bounce: a Lambertian floor under a short mirror,
//! lit by a point pulse and read by a fluence observer. The exact solver lights the floor
//! directly and through the emitter's image in the mirror (a virtual source), and reads it
//! directly and through the observer's image (a virtual observer), so the two-bounce layer
//! holds mirror → floor and floor → mirror, and the three-bounce layer mirror → floor →
//! mirror. Prints each chain (images, bounce count, onset, mass), the two-bounce layer
//! against the independent Monte Carlo tracer per bin, and plots both.
//!
//! Run with `cargo run --release --example plane_diffuse_chains [OUT_DIR] [PATHS]` (default
//! `out/plane-diffuse-chains`, 2 000 000 paths).

use std::fmt::Write;
use std::path::PathBuf;
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::sensor::{Bins, Envelope, Sensor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "out/plane-diffuse-chains".into()),
    );
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 2_000_000,
    };
    std::fs::create_dir_all(&out)?;
    let scene = SceneSpec::new("floor under a mirror")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(0, 2),
            Point::new_i(2, 2),
            Material::mirror(tprf::scalar::ratio(3, 4)),
        ))
        .emitter(Emitter::point("pulse", Point::new_i(-1, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new_i(1, 1),
        )))
        .build()?;
    let t0 = std::time::Instant::now();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new()))?;
    let render_time = t0.elapsed().as_secs_f64();
    let tprf = &r.render.tprfs[0];
    let mut text = String::new();
    writeln!(
        text,
        "render (specular + diffuse chains) in {render_time:.3} s; omitted: {:?}",
        r.render.stop.omitted
    )?;
    writeln!(text, "bounces  source        observer      onset      mass")?;
    for c in &tprf.continuous {
        let p = c.term.parameters();
        let m = c.term.mass()?;
        writeln!(
            text,
            "{:7}  ({:4}, {:4})  ({:4}, {:4})  {:9.6}  {:.9e} ± {:.1e}",
            c.bounces.unwrap_or(0),
            p["source"][0],
            p["source"][1],
            p["observer"][0],
            p["observer"][1],
            c.term.support().0,
            m.value,
            m.error
        )?;
    }
    let (start, w, n) = (4.0, 0.1, 40);
    let bins = Bins::from_f64(start, w, n)?;
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into())?;
    let two: Vec<_> = tprf
        .continuous
        .iter()
        .filter(|c| c.bounces == Some(2))
        .cloned()
        .collect();
    let det = sensor
        .expected(&tprf::response::WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &two,
        ))?
        .values;
    let t1 = std::time::Instant::now();
    // A small detector (diameter 0.05): the mirror's end blurs to first order in its width (see
    // tests/plane_diffuse_chains.rs).
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 11,
            max_bounces: 2,
            detector: 0.05,
            bins: bins.clone(),
        },
    )?;
    let mc_time = t1.elapsed().as_secs_f64();
    let c = &mc.channels[0];
    writeln!(text, "Monte Carlo: {paths} paths in {mc_time:.2} s")?;
    writeln!(
        text,
        "bin  start   two bounces, exact  monte carlo ± σ       (mc − det)/σ"
    )?;
    let (mut chi2, mut scored, mut worst) = (0.0, 0, 0.0f64);
    for (k, (d, (mv, s))) in det
        .iter()
        .zip(c.layers[2].iter().zip(&c.layer_std_error[2]))
        .enumerate()
    {
        if *d == 0.0 && *mv == 0.0 {
            continue;
        }
        let z = if *s > 0.0 { (mv - d) / s } else { 0.0 };
        if *s > 0.0 {
            chi2 += z * z;
            scored += 1;
        }
        worst = worst.max(z.abs());
        writeln!(
            text,
            "{k:3}  {:5.2}  {d:.6e}        {mv:.6e} ± {s:.1e}  {z:+.2}",
            start + k as f64 * w
        )?;
    }
    writeln!(
        text,
        "largest |z| = {worst:.2}; chi2/bins = {:.3} over {scored} bins",
        chi2 / scored.max(1) as f64
    )?;
    std::fs::write(out.join("table.txt"), &text)?;
    print!("{text}");
    let centre = |k: usize| start + (k as f64 + 0.5) * w;
    let det_pts: Vec<(f64, f64)> = det
        .iter()
        .enumerate()
        .map(|(k, v)| (centre(k), v / w))
        .filter(|p| p.1 > 0.0)
        .collect();
    let mc_pts: Vec<(f64, f64)> = c.layers[2]
        .iter()
        .enumerate()
        .map(|(k, v)| (centre(k), v / w))
        .filter(|p| p.1 > 0.0)
        .collect();
    let mut series = vec![
        Series::markers("two bounces: bins / width (exact)", det_pts),
        Series::points("Monte Carlo, 2 bounces", mc_pts),
    ];
    for t in &two {
        // The chain whose observer is the real one has its mirror before the floor.
        let before = t.term.parameters()["observer"][1].as_f64() == Some(1.0);
        let name = if before {
            "h(t), mirror then floor"
        } else {
            "h(t), floor then mirror"
        };
        let (lo, hi) = t.term.support();
        let dens: Vec<(f64, f64)> = (1..2000)
            .map(|i| lo + (hi - lo) * i as f64 / 2000.0)
            .map(|x| (x, t.term.density(x)))
            .filter(|p| p.1 > 0.0)
            .collect();
        series.push(Series::line(name, dens));
    }
    plot_lines(
        out.join("diffuse-chains.png"),
        "Diffuse bounce with a mirror before or after it",
        "t (optical path length)",
        "energy per unit time",
        &series,
        false,
        true,
    )?;
    Ok(())
}
