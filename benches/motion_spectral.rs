//! Moving interfaces and spectral worlds.
//!
//! - `motion/cavity_exact_h{20,60}`: the velocity cavity (front R = 9/10, mirror receding at
//!   β = 1/10) rendered exactly to horizons 20 and 60 (6 and 10 terms at the observer); the
//!   terms and events are printed.
//! - `motion/measure_stretched`: its observer's terms (horizon 60) measured with a Gaussian
//!   pulse stretched by 1/D per term, 6000 bins.
//! - `spectral/slab_visible_exact`: the dispersive slab of examples/worlds/spectral-slab.json
//!   rendered exactly at the 31 wavelengths of `visible`, 6 bounces.
//! - `spectral/streak_and_colour`: that render's spectral streak (31 × 240 bins, Gaussian
//!   pulse) and the CIE colour of every bin.

use criterion::{criterion_group, criterion_main, Criterion};
use tprf::inverse::velocity::cavity_world;
use tprf::line::motion::render_motion;
use tprf::line::spectral::colour::Illuminant;
use tprf::line::spectral::{
    parse_wavelengths, render_spectral, spectral_streak, SpectralWorld, SpectralWorldSpec,
};
use tprf::sensor::{Bins, Envelope, Sensor};
use tprf::{parse_exact, Budget, Exact};

fn bench(c: &mut Criterion) {
    let q = |s: &str| parse_exact(s).unwrap();
    let world = cavity_world(&q("9/10"), &q("1/10")).unwrap();
    let mut group = c.benchmark_group("motion");
    group.sample_size(10);
    for h in ["20", "60"] {
        let budget = Budget::new().with_horizon(q(h));
        let r = render_motion::<Exact>(&world, &budget).unwrap();
        println!(
            "cavity to horizon {h}: {} terms, {} events",
            r.doppler[0].len(),
            r.render.stop.events
        );
        group.bench_function(format!("cavity_exact_h{h}"), |b| {
            b.iter(|| render_motion::<Exact>(&world, &budget).unwrap())
        });
    }
    let r = render_motion::<Exact>(&world, &Budget::new().with_horizon(q("60"))).unwrap();
    let sensor = Sensor::new(
        "gaussian:0.02".parse().unwrap(),
        Envelope::Dirac,
        "0,0.01,6000".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    group.bench_function("measure_stretched", |b| {
        b.iter(|| r.measure(0, &sensor, 0).unwrap())
    });
    group.finish();

    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/worlds/spectral-slab.json"
    ))
    .unwrap();
    let spec: SpectralWorldSpec = serde_json::from_str(&text).unwrap();
    let world = SpectralWorld::new(spec).unwrap();
    let nm = parse_wavelengths("visible").unwrap();
    let budget = Budget::new().with_max_bounces(6);
    let mut group = c.benchmark_group("spectral");
    group.sample_size(10);
    group.bench_function("slab_visible_exact", |b| {
        b.iter(|| render_spectral::<Exact>(&world, &nm, &budget).unwrap())
    });
    let r = render_spectral::<Exact>(&world, &nm, &budget).unwrap();
    let sensor = Sensor::new(
        "gaussian:0.1".parse().unwrap(),
        Envelope::Dirac,
        "0,0.25,240".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    group.bench_function("streak_and_colour", |b| {
        b.iter(|| {
            let s = spectral_streak(&r, "front", &sensor, 0).unwrap();
            s.srgb(Illuminant::D65, None).unwrap()
        })
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
