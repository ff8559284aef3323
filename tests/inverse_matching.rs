//! Candidate matching through the real engine: range finding by matching is unbiased, and bad
//! inputs are clear errors.

use rand::{Rng, SeedableRng};
use tprf::inverse::probe::quantize;
use tprf::inverse::ranging::{estimate_range, first_surface_world, range_sensor, RangeSetup};
use tprf::inverse::InverseError;
use tprf::scalar::exact_to_f64;
use tprf::Budget;

fn setup(noise_sigma: f64) -> RangeSetup {
    RangeSetup {
        pulse_sigma: 0.05,
        bins: "0,0.01,200".parse().unwrap(),
        noise_sigma,
        depth_range: (0.4, 1.0),
        reflectance_range: (0.1, 0.6),
        hidden: None,
    }
}

/// Over 30 seeds and random depths, the matching estimate of the depth has a mean error
/// within 3 standard errors (3·CRB/√30) of zero and an RMSE within 1.5× the CRB: an
/// efficient unbiased estimator has RMSE ≈ CRB, and the RMSE of 30 draws fluctuates by about
/// 1/√60 ≈ 13 %, so 1.5 is ~4 standard deviations of that fluctuation.
#[test]
fn matching_range_is_unbiased_at_the_crb() {
    let s = setup(0.0024); // peak ≈ 0.3·0.01/(√(2π)·0.05) ≈ 0.024: SNR ≈ 10
    let clean = range_sensor(s.pulse_sigma, s.bins.clone(), 0.0).unwrap();
    let noisy = range_sensor(s.pulse_sigma, s.bins.clone(), s.noise_sigma).unwrap();
    let mut rng = rand::rngs::StdRng::seed_from_u64(5);
    let mut errors = Vec::new();
    let mut crbs = Vec::new();
    for _ in 0..30 {
        let depth = rng.random_range(0.6..0.8);
        let truth = exact_to_f64(&quantize(depth));
        let w = first_surface_world(depth, 0.3, None).unwrap();
        let train = tprf::line::render::<f64>(&w, &Budget::new()).unwrap().tprfs[0]
            .terms
            .train();
        let m = noisy.measure(&train, rng.random()).unwrap();
        assert_eq!(m.expected, clean.expected(&train).unwrap().values);
        let est = estimate_range(&m.noisy, &s).unwrap();
        let report = est.report.unwrap();
        errors.push(est.matching.unwrap() - truth);
        crbs.push(report.crb_std.unwrap()[0]);
    }
    let n = errors.len() as f64;
    let crb = crbs.iter().sum::<f64>() / n;
    let bias = errors.iter().sum::<f64>() / n;
    let rmse = (errors.iter().map(|e| e * e).sum::<f64>() / n).sqrt();
    assert!(
        bias.abs() < 3.0 * crb / n.sqrt(),
        "bias {bias} vs CRB {crb}"
    );
    assert!(
        rmse < 1.5 * crb && rmse > crb / 1.5,
        "RMSE {rmse} vs CRB {crb}"
    );
}

#[test]
fn bad_measurements_are_clear_errors() {
    let s = setup(0.01);
    assert_eq!(
        estimate_range(&[], &s).unwrap_err(),
        InverseError::EmptyMeasurement {
            what: "measurement"
        }
    );
    let e = estimate_range(&[0.0; 150], &s).unwrap_err();
    assert_eq!(
        e.to_string(),
        "measurement bins has 150 entries, but the model has 200"
    );
    let mut inverted = setup(0.01);
    inverted.depth_range = (1.0, 0.4);
    let e = inverted.matcher().err().unwrap();
    assert!(e.to_string().contains("`depth` = [1, 0.4)"), "{e}");
    let mut empty = setup(0.01);
    empty.reflectance_range = (0.3, 0.3);
    assert!(matches!(
        empty.matcher().err().unwrap(),
        InverseError::InvalidRange {
            name: "reflectance",
            ..
        }
    ));
}

/// A second, hidden interface 0.3 behind the first surface (R = 0.4) does not pull the three
/// first-surface estimators: each lands within 5 CRB standard deviations of the first
/// surface (the CRB from the matcher, whose family knows the hidden interface), at SNR ≈ 20.
#[test]
fn a_hidden_second_interface_does_not_pull_the_first_return() {
    let mut s = setup(0.0012);
    s.hidden = Some((0.3, 0.4));
    let depth = 0.6543;
    let truth = exact_to_f64(&quantize(depth));
    let w = first_surface_world(depth, 0.3, s.hidden).unwrap();
    let train = tprf::line::render::<f64>(&w, &Budget::new()).unwrap().tprfs[0]
        .terms
        .train();
    assert!(train.len() >= 2); // both returns are in the train
    let m = range_sensor(s.pulse_sigma, s.bins.clone(), s.noise_sigma)
        .unwrap()
        .measure(&train, 21)
        .unwrap();
    let est = estimate_range(&m.noisy, &s).unwrap();
    let crb = est.report.as_ref().unwrap().crb_std.clone().unwrap()[0];
    // The CFD walk correction assumes an isolated Gaussian; the second return starts 0.6
    // (12σ) later, so it does not reach the crossing.
    for (name, e) in [
        ("cfd", &est.cfd),
        ("gaussian", &est.gaussian),
        ("matching", &est.matching),
    ] {
        let d = *e.as_ref().unwrap();
        assert!(
            (d - truth).abs() < 5.0 * crb,
            "{name}: {d} vs {truth} (CRB {crb})"
        );
    }
}

#[test]
fn world_family_reads_out_one_observer_or_an_image() {
    use tprf::inverse::matching::{ForwardModel, Readout, WorldFamily};
    use tprf::line::{Emitter, Interface, Observer, WorldSpec};
    use tprf::sensor::{Bins, Envelope, Sensor};
    use tprf::{parse_exact as q, Budget};
    // A wall at x = θ with R = 1/2, T = 0, and two observers reading left-travelling light,
    // "near" at −1/4 and "far" at −1/2. By hand: the emitter at 0 sends 1 to the right, the
    // wall sends 1/2 back at t = θ, which passes x = 0 at 2θ, "near" at 2θ + 1/4 and "far" at
    // 2θ + 1/2, then leaves through the virtual interface at −1.
    let build = |th: &[f64]| {
        let wall = tprf::Exact::from_float(th[0]).unwrap();
        WorldSpec::new("wall")
            .interface(Interface::virtual_at(q("-1").unwrap()))
            .interface(Interface::partial(wall, q("1/2").unwrap(), q("0").unwrap()))
            .emitter(Emitter::new(
                q("0").unwrap(),
                q("0").unwrap(),
                q("1").unwrap(),
            ))
            .observer(Observer::new(
                "near",
                q("-1/4").unwrap(),
                q("0").unwrap(),
                q("1").unwrap(),
            ))
            .observer(Observer::new(
                "far",
                q("-1/2").unwrap(),
                q("0").unwrap(),
                q("1").unwrap(),
            ))
            .build()
            .map_err(|e| tprf::inverse::InverseError::Forward {
                what: "world",
                why: e.to_string(),
            })
    };
    let bins: Bins = "0,1/4,16".parse().unwrap();
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.into()).unwrap();
    let one = WorldFamily::new(vec!["wall"], build, sensor.clone(), Budget::new());
    let theta = [1.0];
    let near = one.expected(&theta).unwrap();
    // 2θ + 1/4 = 9/4: bin 9 holds the 1/2.
    assert_eq!(near.iter().position(|&v| v > 0.0), Some(9));
    assert_eq!(near[9], 0.5);
    let image = WorldFamily::new(vec!["wall"], build, sensor, Budget::new())
        .with_readout(Readout::Image(2));
    assert_eq!(image.samples(), 32);
    let both = image.expected(&theta).unwrap();
    assert_eq!(&both[..16], &near[..]);
    // "far" at 2θ + 1/2 = 5/2: bin 10 of the second row.
    assert_eq!(both[16 + 10], 0.5);
    assert_eq!(both[16..].iter().sum::<f64>(), 0.5);
    // An image of the wrong size is an error, not a silent reshape.
    let wrong = WorldFamily::new(vec!["wall"], build, one.sensor.clone(), Budget::new())
        .with_readout(Readout::Image(3));
    assert!(wrong.expected(&theta).is_err());
}
