//! Streak images with the multi-bounce diffuse layers: a camera's pixels are channels of the
//! render, so `RenderOptions::with_diffuse_layers` puts the layers k ≥ 2 into every pixel's
//! response and `streak::streak_image` bins them through the one sensor path.

use tprf::plane::diffuse::LayerOptions;
use tprf::plane::streak::{ideal_sensor, streak_image};
use tprf::plane::*;
use tprf::sensor::Bins;
use tprf::time::Time as _;

/// The seed's 2D world (its camera looks at the left wall), horizon 24, layers k = 2, 3 on
/// the resolution bins 0, 1/4, 96 (a coarse tolerance: this checks the plumbing, not the
/// layers' accuracy, which tests/plane_multibounce.rs covers), streak bins 0, 1/16, 384 (four
/// per resolution bin, ending at the horizon too):
/// - each pixel's row, summed over time, equals that pixel's response mass: its Dirac
///   weights before 24 plus its continuous terms' masses (the single bounce cut at the
///   horizon, the layers' grids ending there): the ideal sensor loses nothing;
/// - the streak image with the layers minus the one without equals, pixel by pixel and
///   resolution bin by resolution bin (four streak bins), the layers' own binned values
///   `diffuse_layers` reports for that pixel's channel (the layer terms are step densities
///   on a grid that subdivides the bins, so the sums agree to rounding);
/// - the layers reach the camera: layer 2 is nonzero in most pixels.
#[test]
fn streak_rows_hold_the_layers_pixel_by_pixel() {
    let scene = tprf::builtin::scene("seed-2d-world").unwrap();
    let cam = scene
        .observers()
        .iter()
        .position(|o| matches!(o, Observer::Camera(_)))
        .unwrap();
    let budget = tprf::Budget::new()
        .with_horizon(tprf::parse_exact("24").unwrap())
        .with_max_bounces(8);
    let layer_bins: Bins = "0,1/4,96".parse().unwrap();
    let layers = LayerOptions::new(layer_bins)
        .with_max_bounces(3)
        .with_tolerance(0.2)
        .with_max_levels(2);
    let with = render(
        &scene,
        &RenderOptions::new(budget.clone()).with_diffuse_layers(layers),
    )
    .unwrap();
    let without = render(&scene, &RenderOptions::new(budget)).unwrap();
    let bins: Bins = "0,1/16,384".parse().unwrap();
    let sensor = ideal_sensor(bins.clone()).unwrap();
    let img = streak_image(&with, cam, &sensor).unwrap().unwrap();
    let img0 = streak_image(&without, cam, &sensor).unwrap().unwrap();
    let d = with.diffuse.as_ref().unwrap();
    let channels: Vec<usize> = with.of(cam).map(|(i, _)| i).collect();
    assert_eq!((img.pixels, channels.len()), (64, 64));
    let mut lit = 0;
    for (p, (&ch, (_, t))) in channels.iter().zip(with.of(cam)).enumerate() {
        let row: f64 = (0..bins.count()).map(|b| img.at(p, b)).sum();
        let dirac: f64 = t
            .terms
            .terms()
            .iter()
            .filter(|x| x.time.nearest_f64() < 24.0)
            .map(|x| x.weight)
            .sum();
        let cont: f64 = t
            .continuous
            .iter()
            .map(|c| c.term.mass().unwrap().value)
            .sum();
        let mass = dirac + cont;
        assert!(
            (row - mass).abs() <= 1e-9 * mass.max(1e-300),
            "pixel {p}: row {row} vs mass {mass}"
        );
        // The layers' part, per resolution bin.
        let scale: f64 = (2..=3)
            .map(|k| d.layer(k).unwrap().binned[ch].iter().sum::<f64>())
            .sum();
        for bb in 0..96 {
            let diff: f64 = (4 * bb..4 * bb + 4)
                .map(|b| img.at(p, b) - img0.at(p, b))
                .sum();
            let want: f64 = (2..=3).map(|k| d.layer(k).unwrap().binned[ch][bb]).sum();
            assert!(
                (diff - want).abs() <= 1e-9 * scale + 1e-15,
                "pixel {p}, bin {bb}: streak difference {diff} vs layers {want}"
            );
        }
        if d.layer(2).unwrap().binned[ch].iter().sum::<f64>() > 0.0 {
            lit += 1;
        }
    }
    assert!(lit >= 48, "layer 2 reaches {lit} of 64 pixels");
}
