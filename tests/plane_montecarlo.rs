//! The independent 2D Monte Carlo tracer against the deterministic solvers: the diffuse single
//! bounce with partial occlusion, a mirror (specular) case, and reproducibility.
//!
//! Agreement is asked within k = 4 standard errors per bin (plus a rounding allowance): the
//! runs are seeded, so each test is deterministic; for a correct tracer a single bin's
//! deviation exceeds 4σ with probability 6·10⁻⁵ (normal approximation, which holds at these
//! sample counts: hundreds to thousands of scoring paths per bin), so across the ~100 bins
//! checked here a false failure has odds of about 1 in 150 for a fresh seed. The seeds are
//! not tuned: they are 1, 2, 3.

use std::f64::consts::PI;
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::sensor::{Bins, Envelope, Sensor};

fn expected(r: &PlaneRender, channel: usize, bins: &Bins) -> Vec<f64> {
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
    sensor.expected(&r.render.tprfs[channel]).unwrap().values
}

fn check(mc: &[f64], se: &[f64], det: &[f64], what: &str) -> usize {
    let mut scored = 0;
    for (k, ((m, s), d)) in mc.iter().zip(se).zip(det).enumerate() {
        assert!(
            (m - d).abs() <= 4.0 * s + 1e-12 * d.abs().max(1e-300),
            "{what}: bin {k}: Monte Carlo {m} ± {s} vs deterministic {d}"
        );
        if *s > 0.0 {
            scored += 1;
        }
    }
    scored
}

#[test]
fn single_bounce_with_partial_occlusion_agrees_with_monte_carlo() {
    // A Lambertian floor (ρ = 1/2) partly shaded by a black blocker, source (0, 2), fluence
    // observer (2, 2).
    let scene = SceneSpec::new("floor")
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
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(2, 2),
        )))
        .build()
        .unwrap();
    let bins = Bins::from_f64(0.0, 0.25, 48).unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let det = expected(&r, 0, &bins);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 200_000,
            seed: 1,
            max_bounces: 1,
            detector: 0.0,
            bins: bins.clone(),
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let scored = check(&c.mean, &c.std_error, &det, "total");
    assert!(scored >= 20, "{scored} bins scored");
    // The one-bounce layer alone is the continuous term.
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
    let only = tprf::response::WithContinuous(
        &tprf::ImpulseTrain::<f64>::empty(),
        &r.render.tprfs[0].continuous,
    );
    let det1 = sensor.expected(&only).unwrap().values;
    check(&c.layers[1], &c.layer_std_error[1], &det1, "layer 1");
    // The totals agree to a fraction of a percent (σ of the sum is small).
    let (m, d): (f64, f64) = (c.layers[1].iter().sum(), det1.iter().sum());
    assert!((m / d - 1.0).abs() < 0.01, "{m} vs {d}");
}

#[test]
fn a_mirror_reflection_agrees_with_the_beam_tracer() {
    // A half-silvered mirror floor: direct light I/2 at t = 2 and the image-method reflection
    // R·I/√20 at t = √20 (image (0, −2)), which only the detector estimator can score.
    let scene = SceneSpec::new("mirror")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::mirror(tprf::scalar::ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(2, 2),
        )))
        .build()
        .unwrap();
    let bins = Bins::from_f64(0.0, 0.25, 24).unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let det = expected(&r, 0, &bins);
    let i = 1.0 / (2.0 * PI);
    assert!((det[17] - 0.5 * i / 20f64.sqrt()).abs() < 1e-14);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 400_000,
            seed: 2,
            max_bounces: 2,
            detector: 0.02,
            bins,
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    // The detector's bias (the disc-averaged fluence) is O((0.01/√20)²) ≈ 5·10⁻⁶ relative,
    // far below the standard error.
    check(&c.mean, &c.std_error, &det, "mirror");
    assert!(c.std_error[17] > 0.0 && c.std_error[17] < 0.2 * det[17]);
}

#[test]
fn runs_are_reproducible_and_seeds_matter() {
    let scene = SceneSpec::new("floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(2, 2),
        )))
        .build()
        .unwrap();
    let opts = |seed| McOptions {
        paths: 10_000,
        seed,
        max_bounces: 1,
        detector: 0.0,
        bins: Bins::from_f64(0.0, 0.5, 24).unwrap(),
    };
    let a = trace(&scene, &opts(3)).unwrap();
    let b = trace(&scene, &opts(3)).unwrap();
    assert_eq!(a, b);
    let c = trace(&scene, &opts(4)).unwrap();
    assert_ne!(a.channels[0].mean, c.channels[0].mean);
    assert!(trace(
        &scene,
        &McOptions {
            paths: 0,
            ..opts(1)
        }
    )
    .is_err());
    assert!(trace(
        &scene,
        &McOptions {
            detector: -1.0,
            ..opts(1)
        }
    )
    .is_err());
}

#[test]
fn a_mirror_then_diffuse_chain_agrees_with_monte_carlo() {
    // The scene of tests/plane_diffuse.rs's mirror test: the meter sees only the floor, so
    // Monte Carlo layer 1 is the direct diffuse bounce and layer 2 the mirror-then-diffuse
    // chain (no detector needed: every scored path ends at a Lambertian vertex).
    let scene = SceneSpec::new("mirror then floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(0, 0),
            Point::new_i(8, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(-1, 6),
            Point::new_i(-1, 0),
            Material::mirror(tprf::scalar::ratio(3, 4)),
        ))
        .emitter(Emitter::point("e", Point::new_i(1, 2)))
        .observer(Observer::Point(PointObserver::cosine(
            "o",
            Point::new_i(3, 1),
            Point::new_i(1, -1),
        )))
        .build()
        .unwrap();
    let bins = Bins::from_f64(3.0, 0.25, 40).unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
    let layer = |k: u32| {
        let parts: Vec<_> = r.render.tprfs[0]
            .continuous
            .iter()
            .filter(|c| c.bounces == Some(k))
            .cloned()
            .collect();
        sensor
            .expected(&tprf::response::WithContinuous(
                &tprf::ImpulseTrain::<f64>::empty(),
                &parts,
            ))
            .unwrap()
            .values
    };
    let mc = trace(
        &scene,
        &McOptions {
            paths: 300_000,
            seed: 5,
            max_bounces: 2,
            detector: 0.0,
            bins,
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let scored1 = check(&c.layers[1], &c.layer_std_error[1], &layer(1), "direct");
    let scored2 = check(
        &c.layers[2],
        &c.layer_std_error[2],
        &layer(2),
        "mirror then diffuse",
    );
    assert!(scored1 >= 15 && scored2 >= 15, "{scored1}, {scored2}");
    let (m, d): (f64, f64) = (c.layers[2].iter().sum(), layer(2).iter().sum());
    assert!((m / d - 1.0).abs() < 0.02, "{m} vs {d}");
}
