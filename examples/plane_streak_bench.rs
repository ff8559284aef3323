//! Benchmark of the 2D workload: a streak image of a 50-segment scene (mirrors and
//! dielectrics) from a 256-pixel camera into 1024 bins, with chains up to 8 bounces.
//!
//! Run with `cargo run --release --example plane_streak_bench` (add `-- --sequential` for
//! one thread, `-- --once` for one run instead of the best of 3, `-- --no-glass` to make the glass blocks mirrors: exact fans only, which
//! separates the cost of traced refraction). It prints the wall time (best of 3), beams and terms per second, and the time
//! per pixel, for the render and for the streak image (binning through the sensor).
//!
//! The scene: a 16 × 10 mirror box (R = 9/10, 4 segments) with 8 glass blocks (n = 3/2,
//! 4 faces each: 32 segments) and 7 inner mirror baffles, 7 thin transmitters (T = 1/2,
//! R = 1/4): 50 segments. A point pulse in one corner, the camera in the opposite one.

use std::time::Instant;
use tprf::plane::streak::{ideal_sensor, streak_image};
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::sensor::Bins;
use tprf::Budget;

fn pt(x: i64, y: i64) -> Point {
    Point::new_i(x, y)
}

fn scene(glass_blocks: bool) -> Scene {
    let mirror = Material::mirror(ratio(9, 10));
    let mut spec = SceneSpec::new("bench: 50 segments").polygon(shapes::rectangle(
        "box",
        pt(0, 0),
        pt(16, 10),
        mirror.clone(),
        None,
    ));
    let glass = MediumProperties::clear(ratio(3, 2));
    for (i, (x, y)) in [
        (3, 2),
        (7, 2),
        (11, 2),
        (3, 7),
        (11, 7),
        (5, 4),
        (9, 5),
        (13, 4),
    ]
    .into_iter()
    .enumerate()
    {
        spec = spec.polygon(shapes::rectangle(
            &format!("glass{i}"),
            pt(x, y),
            pt(x + 1, y + 1),
            if glass_blocks {
                Material::Dielectric
            } else {
                mirror.clone()
            },
            glass_blocks.then(|| glass.clone()),
        ));
    }
    for i in 0..7 {
        let x = 2 * i + 2;
        spec = spec.segment(SegmentSpec::new(
            &format!("baffle{i}"),
            Point::new(ratio(2 * x + 1, 2), ratio(17, 2)),
            Point::new(ratio(2 * x + 1, 2), ratio(19, 2)),
            mirror.clone(),
        ));
    }
    for i in 0..7 {
        let x = 2 * i + 2;
        spec = spec.segment(SegmentSpec::new(
            &format!("sheet{i}"),
            Point::new(ratio(4 * x + 1, 4), ratio(1, 2)),
            Point::new(ratio(4 * x + 3, 4), ratio(3, 2)),
            Material::thin(ratio(1, 4), ratio(1, 2)),
        ));
    }
    spec.emitter(Emitter::point(
        "pulse",
        Point::new(ratio(1, 2), ratio(1, 2)),
    ))
    .observer(Observer::Camera(Camera::new(
        "cam",
        Point::new(ratio(31, 2), ratio(19, 2)),
        pt(-16, -9),
        256,
        ratio(1, 1),
    )))
    .build()
    .expect("the benchmark scene is valid")
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let sequential = std::env::args().any(|a| a == "--sequential");
    let scene = scene(!std::env::args().any(|a| a == "--no-glass"));
    assert_eq!(scene.segments().len(), 50);
    let budget = Budget::new().with_max_bounces(8);
    let mut opts = RenderOptions::new(budget);
    if sequential {
        opts = opts.sequential();
    }
    let bins = Bins::new(ratio(0, 1), ratio(1, 16), 1024)?;
    let sensor = ideal_sensor(bins)?;
    let mut best: Option<(f64, f64)> = None;
    let mut last = None;
    let runs = if std::env::args().any(|a| a == "--once") {
        1
    } else {
        3
    };
    for _ in 0..runs {
        let t0 = Instant::now();
        let r = render(&scene, &opts)?;
        let t1 = Instant::now();
        let img = streak_image(&r, 0, &sensor)?.ok_or("no camera")?;
        let t2 = Instant::now();
        let (a, b) = ((t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64());
        if best.is_none_or(|(x, y)| a + b < x + y) {
            best = Some((a, b));
        }
        last = Some((r, img));
    }
    let ((render_s, streak_s), (r, img)) = (best.ok_or("no run")?, last.ok_or("no run")?);
    let terms: usize = r.render.tprfs.iter().map(|t| t.terms.terms().len()).sum();
    let total = render_s + streak_s;
    let lit = (0..img.pixels)
        .filter(|&p| (0..img.bins.count()).any(|b| img.at(p, b) > 0.0))
        .count();
    let threads = if sequential {
        1
    } else {
        rayon::current_num_threads()
    };
    let out = format!(
        "scene: {} segments, camera 256 pixels, 1024 bins of 1/16, max 8 bounces, {threads} thread(s)\n\
         stop: {:?}; beams {}, sub-beams {}, arrivals {}, terms {terms}, peak live beams {}, \
         lit pixels {lit}; ledger imbalance {:.3e} (bound {:.3e})\n\
         wall time (best of {runs}): {:.3} s = render {:.3} s + streak image {:.3} s\n\
         beams/s {:.0}, terms/s {:.0}, time per pixel {:.3} ms",
        scene.segments().len(),
        r.stop().reason,
        r.stats.beams,
        r.stats.sub_beams,
        r.stats.arrivals,
        r.stats.peak_live_beams,
        r.ledger().imbalance(),
        r.error_bound(),
        total,
        render_s,
        streak_s,
        r.stats.beams as f64 / render_s,
        terms as f64 / total,
        1e3 * total / 256.0,
    );
    use std::io::Write;
    writeln!(std::io::stdout(), "{out}")?;
    Ok(())
}
