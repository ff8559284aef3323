//! Benchmark of the exact single-bounce diffuse streak image: a 10 × 6 room whose walls are
//! 50 Lambertian segments (ρ = 1/2), a point pulse inside and a 256-pixel camera, measured
//! into 1024 bins (an ideal sensor). Times the render (beam tracing plus building the
//! continuous terms with their exact cuts) and the streak image (binning every pixel's terms
//! by integration over the segment parameter), best of `RUNS` runs.
//!
//! Run with `cargo run --release --example plane_diffuse_bench [RUNS]` (default 3).

use tprf::plane::streak::{ideal_sensor, streak_image};
use tprf::plane::*;
use tprf::sensor::Bins;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let runs: usize = match std::env::args().nth(1) {
        Some(r) => r.parse()?,
        None => 3,
    };
    let rho = tprf::scalar::ratio(1, 2);
    // The room's corners counter-clockwise, each wall cut into equal pieces so that the
    // walls' fronts face inside: 15 + 10 + 15 + 10 = 50 segments.
    let corners = [(0, 0), (30, 0), (30, 18), (0, 18)];
    let pieces = [15, 10, 15, 10];
    let mut spec = SceneSpec::new("Lambertian room, 50 segments");
    for (k, &n) in pieces.iter().enumerate() {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        for i in 0..n {
            let p = |j: i64| {
                Point::new(
                    tprf::scalar::ratio(a.0 * (n - j) + b.0 * j, 3 * n),
                    tprf::scalar::ratio(a.1 * (n - j) + b.1 * j, 3 * n),
                )
            };
            spec = spec.segment(SegmentSpec::new(
                &format!("wall {k}.{i}"),
                p(i),
                p(i + 1),
                Material::lambertian(rho.clone()),
            ));
        }
    }
    let scene = spec
        .emitter(Emitter::point("pulse", Point::new_i(3, 2)))
        .observer(Observer::Camera(Camera::new(
            "cam",
            Point::new_i(8, 1),
            Point::new_i(-1, 1),
            256,
            tprf::scalar::ratio(1, 1),
        )))
        .build()?;
    let sensor = ideal_sensor(Bins::from_f64(0.0, 0.025, 1024)?)?;
    let (mut best_render, mut best_streak) = (f64::INFINITY, f64::INFINITY);
    let mut terms = 0;
    let mut total = 0.0;
    for _ in 0..runs.max(1) {
        let t = std::time::Instant::now();
        let r = render(&scene, &RenderOptions::new(tprf::Budget::new()))?;
        let tr = t.elapsed().as_secs_f64();
        let t = std::time::Instant::now();
        let img = streak_image(&r, 0, &sensor)?.ok_or("no camera")?;
        let ts = t.elapsed().as_secs_f64();
        best_render = best_render.min(tr);
        best_streak = best_streak.min(ts);
        terms = r.render.tprfs.iter().map(|t| t.continuous.len()).sum();
        total = (0..256)
            .map(|p| (0..1024).map(|b| img.at(p, b)).sum::<f64>())
            .sum();
    }
    println!(
        "{} segments, 256 pixels x 1024 bins, {terms} continuous terms; best of {runs}: render {best_render:.3} s, streak {best_streak:.3} s, total {:.3} s ({:.2} ms per pixel); image total {total:.6e}",
        scene.segments().len(),
        best_render + best_streak,
        1e3 * (best_render + best_streak) / 256.0
    );
    Ok(())
}
