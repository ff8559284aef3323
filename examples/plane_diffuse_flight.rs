//! Light in flight with diffuse transport: the seed's 2D world (two ρ = 1/2 Lambertian walls,
//! the light between them). The beam tracer's fronts stop at the walls; the walls' diffuse
//! single-bounce fronts (the envelopes of the circles from every lit point,
//! `plane::flight::diffuse_wavefronts`) are drawn dashed beside them.
//!
//! Run with `cargo run --release --example plane_diffuse_flight [OUT_DIR]` (default
//! `out/plane-diffuse-flight`): writes 16 PNG frames and a GIF, and prints, per frame, the
//! number of diffuse front points and the largest deviation of a mirror-part point from its
//! path length t (the distance to its wall's image source must be t).

use std::path::PathBuf;
use tprf::plane::flight::diffuse_wavefronts;
use tprf::plane::plot::write_light_in_flight;
use tprf::plane::{render, RenderOptions};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/plane-diffuse-flight".into()),
    );
    std::fs::create_dir_all(&out)?;
    let scene = tprf::builtin::scene("seed-2d-world").ok_or("no built-in seed-2d-world")?;
    let r = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new()).with_tree(1000),
    )?;
    let times: Vec<f64> = (0..16).map(|i| 1.0 + 0.75 * i as f64).collect();
    for &t in &times {
        let fronts = diffuse_wavefronts(&scene, t, 400, 0.1);
        let points: usize = fronts.iter().map(|f| f.points.len()).sum();
        // The light is at the origin; the walls x = ±2 mirror it to (∓4, 0).
        let off = fronts
            .iter()
            .flat_map(|f| f.points.iter())
            .map(|&(x, y)| {
                let to = |cx: f64| ((x - cx).hypot(y) - t).abs();
                to(-4.0).min(to(4.0))
            })
            .filter(|d| *d < 0.5) // end arcs are circles around the walls' ends instead
            .fold(0.0f64, f64::max);
        println!("t = {t:5.2}: {points:4} diffuse front points, mirror part off by ≤ {off:.1e}");
    }
    let files = write_light_in_flight(&out, "flight", &scene, &r, &times, true)?;
    println!("wrote {} files under {}", files.len(), out.display());
    Ok(())
}
