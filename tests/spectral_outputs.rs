//! Spectral and Doppler outputs: the spectral render report, sensor binning per wavelength,
//! the colour of the time-resolved spectrum, and per-term pulse durations of moving mirrors,
//! against hand derivations.

use num_traits::Zero;
use tprf::io::RenderReport;
use tprf::line::motion::{render_motion, MotionWorld};
use tprf::line::spectral::colour::{xyz_to_linear_srgb, Illuminant};
use tprf::line::spectral::{
    parse_wavelengths, render_spectral, spectral_streak, IndexModel, SpectralInterface,
    SpectralMedium, SpectralValue, SpectralWorld, SpectralWorldSpec, TablePoint,
};
use tprf::line::{Emitter, Interface, Observer, WorldSpec};
use tprf::scalar::ratio;
use tprf::sensor::{Bins, Envelope, Sensor};
use tprf::{Budget, Exact};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// Virtual interfaces at 0, 1, 2, 3; the middle cell has transmittance `t`; a pulse at 1/2
/// sent right, read at 5/2: one impulse of t(λ) at t = 2.
fn filter(t: SpectralValue) -> SpectralWorld {
    SpectralWorldSpec::new("filter")
        .interface(SpectralInterface::virtual_at(q(0, 1)))
        .interface(SpectralInterface::virtual_at(q(1, 1)))
        .interface(SpectralInterface::virtual_at(q(2, 1)))
        .interface(SpectralInterface::virtual_at(q(3, 1)))
        .medium(SpectralMedium::vacuum())
        .medium(SpectralMedium::vacuum().with_transmittance(t))
        .medium(SpectralMedium::vacuum())
        .emitter(Emitter::new(q(1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(5, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap()
}

fn ideal(bins: &str) -> Sensor {
    Sensor::new(
        Envelope::Dirac,
        Envelope::Dirac,
        bins.parse::<Bins>().unwrap().into(),
    )
    .unwrap()
}

#[test]
fn spectral_binning_goes_through_the_sensor_per_wavelength() {
    // T(λ) linear from 1/2 at 400 nm to 1 at 600 nm: T(450) = 5/8, T(500) = 3/4,
    // T(600) = 1. Each train is one impulse of T at t = 2, so bin 2 of [0, 1), [1, 2), [2, 3)
    // holds it exactly.
    let world = filter(SpectralValue::Table {
        table: vec![
            TablePoint::new(q(400, 1), q(1, 2)),
            TablePoint::new(q(600, 1), q(1, 1)),
        ],
    });
    let r = render_spectral::<Exact>(
        &world,
        &parse_wavelengths("450,500,600").unwrap(),
        &Budget::new(),
    )
    .unwrap();
    let s = spectral_streak(&r, "o", &ideal("0,1,3"), 3).unwrap();
    let expect = [q(5, 8), q(3, 4), q(1, 1)];
    for (k, e) in expect.iter().enumerate() {
        let exact = s.measurements[k].expected_exact.as_ref().unwrap();
        assert_eq!(exact, &vec![Exact::zero(), Exact::zero(), e.clone()]);
        // The same as the shared sensor path applied to that wavelength's train.
        let direct = ideal("0,1,3")
            .measure(&r.renders[k].tprfs[0], 3 + k as u64)
            .unwrap();
        assert_eq!(s.measurements[k], direct);
    }
    // A Gaussian pulse: the row is the sensor's Gaussian binning of that train.
    let g = Sensor::new(
        "gaussian:0.25".parse().unwrap(),
        Envelope::Dirac,
        "0,1/2,8".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    let s = spectral_streak(&r, "o", &g, 0).unwrap();
    let total: f64 = s.measurements[1].expected.iter().sum();
    assert!((total - 0.75).abs() < 1e-9, "{total}"); // all of 3/4 falls inside [0, 4)
    assert!(spectral_streak(&r, "nobody", &g, 0).is_err());
    let windows = Sensor::new(
        Envelope::Dirac,
        Envelope::Dirac,
        tprf::sensor::Sampling::Windows(vec![tprf::sensor::Window::new(q(0, 1), q(1, 1)).unwrap()]),
    )
    .unwrap();
    assert!(spectral_streak(&r, "o", &windows, 0).is_err());
}

#[test]
fn a_clear_path_under_d65_is_white_and_a_red_filter_is_red() {
    // Unit transmission at 380, 390, …, 780 nm: each time bin's spectrum is D65 itself, so
    // its colour is sRGB (1, 1, 1) within the 10 nm sampling (< 1 %), Y = 1 exactly.
    let nm = parse_wavelengths("380:780:41").unwrap();
    let clear = filter(SpectralValue::Constant(q(1, 1)));
    let r = render_spectral::<f64>(&clear, &nm, &Budget::new()).unwrap();
    let s = spectral_streak(&r, "o", &ideal("0,1,3"), 0).unwrap();
    let xyz = s.xyz(Illuminant::D65).unwrap();
    assert_eq!(xyz[0], [0.0; 3]);
    assert!((xyz[2][1] - 1.0).abs() < 1e-12);
    let rgb = xyz_to_linear_srgb(xyz[2]);
    assert!(rgb.iter().all(|c| (c - 1.0).abs() < 0.01), "{rgb:?}");
    assert_eq!(s.srgb(Illuminant::D65, None).unwrap()[2], [255, 255, 255]);
    // A filter passing only 650 nm and above (T = 0 up to 640 nm, then 1): red-dominant,
    // green and blue clipped to 0 (the 650–780 nm CMF sums give R > 0 > G, B).
    let red = filter(SpectralValue::Table {
        table: vec![
            TablePoint::new(q(380, 1), q(0, 1)),
            TablePoint::new(q(640, 1), q(0, 1)),
            TablePoint::new(q(650, 1), q(1, 1)),
            TablePoint::new(q(780, 1), q(1, 1)),
        ],
    });
    let r = render_spectral::<f64>(&red, &nm, &Budget::new()).unwrap();
    let s = spectral_streak(&r, "o", &ideal("0,1,3"), 0).unwrap();
    let rgb = xyz_to_linear_srgb(s.xyz(Illuminant::D65).unwrap()[2]);
    assert!(rgb[0] > 0.0 && rgb[1] < 0.0 && rgb[2] < 0.0, "{rgb:?}");
    assert_eq!(s.srgb(Illuminant::D65, None).unwrap()[2], [255, 0, 0]);
}

#[test]
fn the_spectral_report_has_one_train_per_wavelength_and_observer() {
    // The Cauchy slab of tests/spectral.rs (A = 3/2, B = 4500 nm²): two observers, three
    // wavelengths. Each (λ, observer) entry is the plain report of that wavelength's render,
    // tagged with λ; the top ledger sums the three (emitted 3), and balances exactly.
    let world = SpectralWorldSpec::new("slab")
        .interface(SpectralInterface::virtual_at(q(-1, 1)))
        .interface(SpectralInterface::fresnel(q(0, 1)))
        .interface(SpectralInterface::fresnel(q(1, 1)))
        .interface(SpectralInterface::virtual_at(q(2, 1)))
        .medium(SpectralMedium::vacuum())
        .medium(SpectralMedium::new(IndexModel::cauchy(
            q(3, 2),
            q(4500, 1),
            q(0, 1),
        )))
        .medium(SpectralMedium::vacuum())
        .emitter(Emitter::new(q(-1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("front", q(-3, 4), q(0, 1), q(1, 1)))
        .observer(Observer::new("behind", q(3, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap();
    let budget = Budget::new().with_max_bounces(5);
    let nm = parse_wavelengths("450,500,600").unwrap();
    let r = render_spectral::<Exact>(&world, &nm, &budget).unwrap();
    let report = RenderReport::spectral("slab", &budget, &r).unwrap();
    assert_eq!(report.observers.len(), 6);
    assert_eq!(report.spectral.len(), 3);
    for (k, lambda) in ["450", "500", "600"].iter().enumerate() {
        let plain = RenderReport::new("slab", &budget, &r.renders[k], None).unwrap();
        for o in 0..2 {
            let mut tagged = report.observers[2 * k + o].clone();
            assert_eq!(
                tagged.wavelength.as_ref().unwrap().exact.as_deref(),
                Some(*lambda)
            );
            tagged.wavelength = None;
            assert_eq!(tagged, plain.observers[o]);
        }
        assert_eq!(report.spectral[k].ledger, plain.ledger);
        assert!(report.spectral[k].exact_indices);
    }
    // At 500 nm: n = 3/2 + 4500/250000 = 759/500, n_g = 3/2 + 3·4500/250000 = 777/500.
    assert_eq!(
        report.spectral[1].media[1].n.exact.as_deref(),
        Some("759/500")
    );
    assert_eq!(
        report.spectral[1].media[1].n_g.exact.as_deref(),
        Some("777/500")
    );
    assert_eq!(report.ledger.emitted.exact.as_deref(), Some("3"));
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    let events: u64 = r.renders.iter().map(|x| x.stop.events).sum();
    assert_eq!(report.stop.events, events);
    // The JSON reads back as the same report.
    let back = RenderReport::from_json(&report.to_json()).unwrap();
    assert_eq!(back, report);
}

/// A boundary at −1, a perfect mirror at 1 moving at β, a pulse at 0 sent right, an observer
/// at 1/2 reading left-travelling light, emitted wavelength 500 nm.
fn mirror(beta: Exact) -> MotionWorld {
    let spec = WorldSpec::new("mirror")
        .interface(Interface::boundary(q(-1, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)));
    MotionWorld::new(spec, vec![q(0, 1), beta])
        .unwrap()
        .with_emitted_wavelength(q(500, 1))
}

#[test]
fn a_moving_mirror_scales_the_pulse_duration_by_the_inverse_doppler_factor() {
    // Receding, β = 1/3: the echo arrives at t = 5/2 with D = 1/2, energy 1/2 (tests/motion.rs
    // derives these). A box pulse of width 1 comes back of width 1/D = 2: it covers
    // [5/2, 9/2) with density (1/2)/2 = 1/4, so unit bins from 2 read 1/8, 1/4, 1/8, and
    // the total is still 1/2.
    let box1 = |bins: &str| {
        Sensor::new(
            "box:1".parse().unwrap(),
            Envelope::Dirac,
            bins.parse::<Bins>().unwrap().into(),
        )
        .unwrap()
    };
    let r = render_motion::<Exact>(&mirror(q(1, 3)), &Budget::new()).unwrap();
    let m = r.measure(0, &box1("2,1,3"), 0).unwrap();
    assert_eq!(m.expected_exact.unwrap(), vec![q(1, 8), q(1, 4), q(1, 8)]);
    // Without the stretch the box would stay of width 1: [5/2, 7/2) at density 1/2.
    let unstretched = box1("2,1,3").measure(&r.render.tprfs[0], 0).unwrap();
    assert_eq!(
        unstretched.expected_exact.unwrap(),
        vec![q(1, 4), q(1, 4), Exact::zero()]
    );
    // Approaching, β = −1/3: the echo arrives at t = 1 with D = 2, energy 2; the pulse is
    // compressed to width 1/2: density 4 on [1, 3/2), quarter bins from 1 read 1, 1, 0.
    let r =
        render_motion::<Exact>(&mirror(q(-1, 3)), &Budget::new().with_horizon(q(5, 4))).unwrap();
    let m = r.measure(0, &box1("1,1/4,3"), 0).unwrap();
    assert_eq!(
        m.expected_exact.unwrap(),
        vec![q(1, 1), q(1, 1), Exact::zero()]
    );
    // A Gaussian pulse σ = 1/10 comes back with σ = 1/20: the echo's mass inside ±σ_back
    // is erf(1/√2) ≈ 0.682689 of its energy 2 (bins [1 − 1/20, 1 + 1/20)).
    let g = Sensor::new(
        "gaussian:1/10".parse().unwrap(),
        Envelope::Dirac,
        "19/20,1/10,1".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    let m = r.measure(0, &g, 0).unwrap();
    assert!(
        (m.expected[0] - 2.0 * 0.682_689_492_137_086).abs() < 1e-9,
        "{:?}",
        m.expected
    );
    // With β = 0 the measurement is the plain sensor's.
    let r = render_motion::<Exact>(&mirror(q(0, 1)), &Budget::new()).unwrap();
    let m = r.measure(0, &box1("0,1/2,12"), 5).unwrap();
    assert_eq!(m, box1("0,1/2,12").measure(&r.render.tprfs[0], 5).unwrap());
    assert!(r.measure(3, &box1("0,1,2"), 0).is_err());
}

#[test]
fn doppler_terms_bin_by_wavelength() {
    // Receding β = 1/3: the single echo has λ = 500/D = 1000 nm, so with bands
    // [400, 800), [800, 1200) it is all in band 1 (energy 1/2), none in band 0.
    let r = render_motion::<Exact>(&mirror(q(1, 3)), &Budget::new()).unwrap();
    let sensor = Sensor::new(
        Envelope::Dirac,
        Envelope::Dirac,
        "0,1,6".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    let bands = r
        .measure_by_wavelength(0, &sensor, &[q(400, 1), q(800, 1), q(1200, 1)], 0)
        .unwrap();
    assert_eq!(bands.len(), 2);
    assert!(bands[0]
        .expected_exact
        .as_ref()
        .unwrap()
        .iter()
        .all(Zero::is_zero));
    let e = bands[1].expected_exact.as_ref().unwrap();
    assert_eq!(e[2], q(1, 2)); // t = 5/2 in [2, 3)
    let total: Exact = e.iter().cloned().sum();
    assert_eq!(total, q(1, 2));
    // Bad band edges and a world without an emitted wavelength are clear errors.
    let err = r
        .measure_by_wavelength(0, &sensor, &[q(800, 1), q(400, 1)], 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("edges[1]"), "{err}");
    let spec = WorldSpec::new("mirror")
        .interface(Interface::boundary(q(-1, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)));
    let plain = MotionWorld::new(spec, vec![q(0, 1), q(1, 3)]).unwrap();
    let r = render_motion::<Exact>(&plain, &Budget::new()).unwrap();
    let err = r
        .measure_by_wavelength(0, &sensor, &[q(400, 1), q(800, 1)], 0)
        .unwrap_err()
        .to_string();
    assert!(err.contains("emitted_wavelength"), "{err}");
}
