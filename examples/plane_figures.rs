//! 2D outputs end to end: render the mirror corner (a built-in example scene, also at
//! `examples/scenes/mirror-corner.json`), write its `tprf-render/2` report, its camera's
//! streak image (PNG and a `pixels × bins` `.npy`), the scene diagram with the traced
//! chains, and light-in-flight frames with an animated GIF.
//!
//! Run with `cargo run --release --example plane_figures [OUT_DIR]` (default
//! `out/plane-figures`).

use std::path::PathBuf;
use tprf::plane::plot::{plot_scene, plot_streak_image, write_light_in_flight};
use tprf::plane::report::render_report;
use tprf::plane::streak::{ideal_sensor, streak_image};
use tprf::plane::{render, RenderOptions};
use tprf::sensor::Bins;
use tprf::{parse_exact, Budget};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = PathBuf::from(
        std::env::args()
            .nth(1)
            .unwrap_or_else(|| "out/plane-figures".into()),
    );
    std::fs::create_dir_all(&out)?;
    let scene = tprf::builtin::scene("mirror-corner").ok_or("no built-in mirror corner")?;
    let budget = Budget::new()
        .with_horizon(parse_exact("16")?)
        .with_max_bounces(4);
    let r = render(
        &scene,
        &RenderOptions::new(budget.clone()).with_tree(10_000),
    )?;

    // The report: the observer sees the source and its three images (hand-derived: the
    // source (1, 2), the observer (3, 1); the images (−1, 2), (1, −2), (−1, −2) are at
    // distances √17, √13 and 5).
    let report = render_report(&scene, &budget, &r)?;
    let times: Vec<&str> = report.observers[0]
        .terms
        .iter()
        .filter_map(|t| t.time.exact.as_deref())
        .collect();
    assert_eq!(times, ["sqrt(5)", "sqrt(13)", "sqrt(17)", "5"]);
    tprf::io::write_atomic(
        &out.join("mirror-corner.render.json"),
        report.to_json().as_bytes(),
    )?;

    // The camera (observer 1): a streak image through the ideal sensor, 512 bins of 1/32.
    let bins = Bins::new(parse_exact("0")?, parse_exact("1/32")?, 512)?;
    let img = streak_image(&r, 1, &ideal_sensor(bins)?)?.ok_or("observer 1 is a camera")?;
    tprf::io::write_atomic(&out.join("mirror-corner.streak.npy"), &img.npy_bytes()?)?;
    plot_streak_image(out.join("mirror-corner.streak.png"), &img)?;

    // The diagram with the chains to the point observer, and light in flight.
    plot_scene(out.join("mirror-corner.scene.png"), &scene, Some((&r, 0)))?;
    let times: Vec<f64> = (0..20).map(|i| 0.5 + 0.5 * i as f64).collect();
    let frames = write_light_in_flight(&out, "mirror-corner.flight", &scene, &r, &times, true)?;
    use std::io::Write;
    writeln!(
        std::io::stdout(),
        "wrote the report, the streak image ({} pixels × {} bins), the diagram and {} light-in-flight files under {}",
        img.pixels,
        img.bins.count(),
        frames.len(),
        out.display()
    )?;
    Ok(())
}
