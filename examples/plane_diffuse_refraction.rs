//! Dielectric boundaries on the legs of the 2D diffuse single bounce: a point pulse inside a
//! glass block (n = 3/2) lights a Lambertian ceiling in the air above through the block's
//! top face, and a fluence observer in the air reads it. The exact solver bends the source's
//! leg at the interface by Snell's law for each point of the ceiling (no point image exists
//! through a refraction), with the Fresnel transmittance and the ray-tube spreading; the
//! glass faces also reflect (Fresnel, total past the critical angle) as image chains. Prints
//! each term, compares the two-bounce layer (refraction, then the ceiling) with the
//! independent Monte Carlo tracer per bin, and plots both.
//!
//! Run with `cargo run --release --example plane_diffuse_refraction [OUT_DIR] [PATHS]`
//! (default `out/plane-diffuse-refraction`, 2 000 000 paths).

use std::fmt::Write;
use std::path::PathBuf;
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::plot::{plot_lines, Series};
use tprf::scalar::ratio;
use tprf::sensor::{Bins, Envelope, Sensor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let out = PathBuf::from(
        args.next()
            .unwrap_or_else(|| "out/plane-diffuse-refraction".into()),
    );
    let paths: u64 = match args.next() {
        Some(p) => p.parse()?,
        None => 2_000_000,
    };
    std::fs::create_dir_all(&out)?;
    let scene = SceneSpec::new("a pulse in glass under a ceiling")
        .polygon(PolygonSpec {
            name: "glass".into(),
            vertices: vec![
                Point::new_i(-6, -3),
                Point::new_i(6, -3),
                Point::new_i(6, 0),
                Point::new_i(-6, 0),
            ],
            closed: true,
            material: Material::Dielectric,
            medium: Some(MediumProperties::clear(ratio(3, 2))),
        })
        .segment(SegmentSpec::new(
            "ceiling",
            Point::new_i(-2, 1),
            Point::new_i(2, 1),
            Material::lambertian(ratio(1, 2)),
        ))
        .emitter(Emitter::point("pulse", Point::new_i(0, -1)))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new(ratio(0, 1), ratio(1, 2)),
        )))
        .build()?;
    let t0 = std::time::Instant::now();
    // Two events at most: light trapped in the block by total internal reflection would keep
    // the beam tracer busy, and the layer compared has two.
    let r = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new().with_max_bounces(2)),
    )?;
    let render_time = t0.elapsed().as_secs_f64();
    let tprf = &r.render.tprfs[0];
    let mut text = String::new();
    writeln!(
        text,
        "render (specular + diffuse) in {render_time:.3} s; omitted: {:?}",
        r.render.stop.omitted
    )?;
    writeln!(text, "bounces  refracted leg  onset      mass")?;
    for c in &tprf.continuous {
        let p = c.term.parameters();
        let m = c.term.mass()?;
        let leg = match &p["refraction"] {
            serde_json::Value::Array(a) if !a[0].is_null() => "source",
            serde_json::Value::Array(_) => "observer",
            _ => "-",
        };
        writeln!(
            text,
            "{:7}  {leg:13}  {:9.6}  {:.9e} ± {:.1e}",
            c.bounces.unwrap_or(0),
            c.term.support().0,
            m.value,
            m.error
        )?;
    }
    let (start, w, n) = (2.9, 0.05, 52);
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
    // No detector: the layer is scored by next-event estimation from the ceiling (unbiased).
    let mc = trace(
        &scene,
        &McOptions {
            paths,
            seed: 5,
            max_bounces: 2,
            detector: 0.0,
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
    let pts = |v: &[f64]| -> Vec<(f64, f64)> {
        v.iter()
            .enumerate()
            .map(|(k, v)| (centre(k), v / w))
            .filter(|p| p.1 > 0.0)
            .collect()
    };
    let mut series = vec![
        Series::markers("two bounces: bins / width (exact)", pts(&det)),
        Series::points("Monte Carlo, 2 bounces", pts(&c.layers[2])),
    ];
    for t in &two {
        let (lo, hi) = t.term.support();
        let dens: Vec<(f64, f64)> = (1..2000)
            .map(|i| lo + (hi - lo) * i as f64 / 2000.0)
            .map(|x| (x, t.term.density(x)))
            .filter(|p| p.1 > 0.0)
            .collect();
        series.push(Series::line("h(t), refraction then ceiling", dens));
    }
    plot_lines(
        out.join("diffuse-refraction.png"),
        "Diffuse bounce lit through a glass interface",
        "t (optical path length)",
        "energy per unit time",
        &series,
        false,
        true,
    )?;
    Ok(())
}
