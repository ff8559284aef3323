//! The rod model: Bessel I1 against exact rational series, the R∞ total, the t^{−3/2} tail,
//! and first-order convergence of the microgeometry stack.

use num_traits::{One, Zero};
use tprf::inverse::rod::RodModel;
use tprf::inverse::InverseError;
use tprf::numerics::special::{bessel_i1, bessel_i1_scaled};
use tprf::scalar::exact_to_f64;
use tprf::Exact;

/// Σ_k c_k with c_{k+1} = c_k·ratio(k), summed exactly until the terms are decreasing by at
/// least half and below 1e−40 of the sum (so the remainder is below one such term).
fn exact_series(first: Exact, ratio: impl Fn(u64) -> Exact) -> Exact {
    let mut term = first;
    let mut sum = term.clone();
    let tiny = Exact::new(1.into(), num_bigint::BigInt::from(10).pow(40));
    let half = Exact::new(1.into(), 2.into());
    for k in 0.. {
        let r = ratio(k);
        term *= &r;
        sum += &term;
        if r < half && term < sum.clone() * tiny.clone() {
            break;
        }
    }
    sum
}

/// I1(x) = Σ (x/2)^{2k+1}/(k!(k+1)!) in exact rationals: term ratio (x/2)²/((k+1)(k+2)).
fn i1_exact(x: &Exact) -> Exact {
    let h = x.clone() / Exact::from_integer(2.into());
    let q = h.clone() * h.clone();
    exact_series(h, |k| {
        q.clone() / Exact::from_integer(((k + 1) * (k + 2)).into())
    })
}

/// e^x = Σ x^k/k! in exact rationals.
fn exp_exact(x: &Exact) -> Exact {
    exact_series(Exact::one(), |k| {
        x.clone() / Exact::from_integer((k + 1).into())
    })
}

const POINTS: [f64; 13] = [
    1e-3, 0.5, 1.0, 2.5, 7.0, 15.0, 19.75, 20.0, 20.25, 25.0, 40.0, 70.0, 100.0,
];

#[test]
fn bessel_i1_matches_the_exact_series() {
    for x in POINTS {
        let xe = Exact::from_float(x).unwrap();
        let i1 = i1_exact(&xe);
        let want = exact_to_f64(&i1);
        let got = bessel_i1(x);
        assert!(
            (got / want - 1.0).abs() < 1e-14,
            "I1({x}) = {got}, exact {want}"
        );
        assert_eq!(bessel_i1(-x), -got, "I1 is odd");
        let scaled = exact_to_f64(&(i1 / exp_exact(&xe)));
        let got_s = bessel_i1_scaled(x);
        assert!(
            (got_s / scaled - 1.0).abs() < 1e-14,
            "e^-x I1({x}) = {got_s}, exact {scaled}"
        );
    }
    // Table value, from the series by hand to 15 digits.
    assert!((bessel_i1(1.0) - 0.565159103992485).abs() < 1e-15);
    assert!(bessel_i1(0.0).is_zero());
    // Large arguments: the scaled form stays finite where I1 overflows.
    assert!(bessel_i1(800.0).is_infinite());
    let s = bessel_i1_scaled(800.0);
    let approx = (1.0 - 3.0 / 6400.0) / (2.0 * std::f64::consts::PI * 800.0).sqrt();
    assert!((s / approx - 1.0).abs() < 1e-6);
}

#[test]
fn rod_value_matches_its_definition() {
    let rod = RodModel::new(0.3, 2.0).unwrap();
    assert_eq!(rod.value(0.0), 1.0); // μb/2
    assert_eq!(rod.value(-1.0), 0.0);
    for t in [0.25f64, 3.0, 9.5, 10.25, 30.0] {
        // e^{−(μa+μb)t} I1(μb t)/t from the exact series.
        let i1 = exact_to_f64(&i1_exact(&Exact::from_float(2.0 * t).unwrap()));
        let want = (-2.3 * t).exp() * i1 / t;
        assert!((rod.value(t) / want - 1.0).abs() < 1e-13, "R({t})");
    }
    // Continuity across the series/asymptotic switch at μb t = 20.
    // Over ±1e−14 R itself changes by |d ln R/dt|·2e−14 ≈ 1e−14 (d ln R/dt ≈ −μa − 3/(2t)).
    let (lo, hi) = (rod.value(10.0 - 1e-14), rod.value(10.0 + 1e-14));
    assert!((lo / hi - 1.0).abs() < 5e-14, "{lo} {hi}");
    assert!((rod.mean_free_path() - 1.0 / 2.3).abs() < 1e-16);
}

#[test]
fn total_integral_is_kubelka_munk_r_infinity() {
    // By hand: μa = 0.5, μb = 1: 1.5 − √1.25 = (3 − √5)/2.
    let golden = RodModel::new(0.5, 1.0).unwrap();
    assert!((golden.r_infinity() - (3.0 - 5f64.sqrt()) / 2.0).abs() < 1e-16);
    assert_eq!(RodModel::new(0.0, 2.0).unwrap().r_infinity(), 1.0);
    for (a, b) in [
        (0.0, 1.0),
        (0.0, 0.05),
        (0.5, 1.0),
        (0.1, 3.0),
        (5.0, 1.0),
        (1e-3, 10.0),
    ] {
        let rod = RodModel::new(a, b).unwrap();
        let total = rod.integral(0.0, f64::INFINITY).unwrap();
        assert!(
            (total.value - rod.r_infinity()).abs() < 1e-9,
            "μa={a} μb={b}: {total:?}"
        );
        assert!(total.abs_error < 1e-9);
        // The stated error estimate covers the actual error.
        assert!((total.value - rod.r_infinity()).abs() <= total.abs_error + 1e-15);
        // Additivity over a split point.
        let head = rod.integral(0.0, 2.0).unwrap().value;
        let tail = rod.integral(2.0, f64::INFINITY).unwrap().value;
        assert!((head + tail - total.value).abs() < 1e-12);
    }
}

#[test]
fn lossless_tail_matches_its_asymptotic_expansion() {
    // μa = 0: R(t) = e^{−x}I1(x)/t ≈ (2πμb)^{−1/2} t^{−3/2} (1 − 3/(8μb t) − 15/(128 (μb t)²)),
    // so ∫_T^∞ R ≈ (2πμb)^{−1/2} [2T^{−1/2} − T^{−3/2}/(4μb) − 3T^{−5/2}/(64μb²)] + O(T^{−7/2}).
    let rod = RodModel::new(0.0, 1.0).unwrap();
    let t: f64 = 1e4;
    let want = (2.0 / t.sqrt() - 1.0 / (4.0 * t.powf(1.5)) - 3.0 / (64.0 * t.powf(2.5)))
        / (2.0 * std::f64::consts::PI).sqrt();
    let got = rod.integral(t, f64::INFINITY).unwrap().value;
    assert!((got - want).abs() < 1e-14, "{got} vs {want}");
}

#[test]
fn bad_parameters_are_named() {
    for (a, b, name) in [
        (f64::NAN, 1.0, "mu_a"),
        (-1.0, 1.0, "mu_a"),
        (0.0, 0.0, "mu_b"),
        (0.0, f64::INFINITY, "mu_b"),
    ] {
        match RodModel::new(a, b) {
            Err(InverseError::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
            other => panic!("{other:?}"),
        }
    }
    let rod = RodModel::new(0.1, 1.0).unwrap();
    assert!(matches!(
        rod.integral(2.0, 1.0),
        Err(InverseError::InvalidRange { .. })
    ));
    assert!(matches!(
        rod.integral(1.0, 1.0),
        Err(InverseError::InvalidRange { .. })
    ));
    assert!(matches!(
        rod.integral(f64::NAN, 1.0),
        Err(InverseError::InvalidRange { .. })
    ));
    assert!(matches!(
        rod.microgeometry(-0.1, 3),
        Err(InverseError::InvalidParameter { name: "dx", .. })
    ));
}

/// max over edges t_e = 0.08·e ≤ 4 of |C_stack(t_e) − C_rod(t_e)|, C = cumulative energy;
/// stack impulse i at 2i·dx counts for the bin [2i·dx, 2(i+1)·dx).
fn cumulative_error(rod: &RodModel, dx: f64) -> f64 {
    let w = rod.microgeometry_response(dx, 4.0).unwrap();
    let per = (0.04 / dx).round() as usize;
    let (mut cs, mut cr, mut worst) = (0.0, 0.0, 0.0f64);
    for e in 0..50 {
        cs += w[e * per..(e + 1) * per].iter().sum::<f64>();
        cr += rod
            .integral(0.08 * e as f64, 0.08 * (e + 1) as f64)
            .unwrap()
            .value;
        worst = worst.max((cs - cr).abs());
    }
    worst
}

#[test]
fn microgeometry_converges_to_the_rod_at_first_order() {
    for (a, b) in [(0.0, 1.0), (0.5, 1.0)] {
        let rod = RodModel::new(a, b).unwrap();
        let (e1, e2) = (cumulative_error(&rod, 0.02), cumulative_error(&rod, 0.01));
        let order = (e1 / e2).log2();
        assert!(
            (0.8..=1.2).contains(&order),
            "μa={a}: errors {e1}, {e2}, order {order}"
        );
        // And it does converge: the error is small in absolute terms (≈ 0.11·dx·μb in the
        // table of examples/rod.rs).
        assert!(e2 < 0.05 * 0.01 * 10.0, "{e2}");
    }
}

#[test]
fn microgeometry_single_scatter_factor() {
    // Module docs: for μa = 0, only the first impulse is pure single scattering,
    // w_0 = R = 1 − e^{−μb dx}; the rod's single-scatter energy in [0, 2dx) is
    // ½(1 − e^{−2μb dx}); their ratio is 2/(1 + e^{−μb dx}) exactly.
    let rod = RodModel::new(0.0, 1.0).unwrap();
    let dx: f64 = 0.01;
    let w = rod.microgeometry_response(dx, 0.1).unwrap();
    let single = 0.5 * (1.0 - (-2.0 * dx).exp());
    assert!((w[0] / single - 2.0 / (1.0 + (-dx).exp())).abs() < 1e-14);
    // Second impulse (t = 2dx) by hand: T²·R (single, from interface 1) only; double
    // scattering needs an up-going reflection at interface 0 then another down, arriving at
    // ≥ 4dx.
    let (r, t) = (-(-dx).exp_m1(), (-dx).exp());
    assert!((w[1] - t * t * r).abs() < 1e-17);
}

#[test]
fn microgeometry_steady_state_converges_to_r_infinity_at_first_order() {
    // Second route: the steady state of the semi-infinite stack (closed form) against R∞.
    // Expanding the fixed point R a² Y² − (1 − a² + 2Ra²) Y + R = 0 in ε = dx with
    // R = μb ε − μb²ε²/2, a² = 1 − 2μa ε + 2μa²ε² (by hand; p = μa + μb, b = μb,
    // s = √(p² − b²)) gives Y = R∞ + C ε + O(ε²) with
    // C = R∞(b/2 + 2μa) − [(2p² − b²) + (b²(b + 2μa) − p(2p² − b²))/s]/(2b).
    for (mu_a, b) in [(0.5f64, 1.0f64), (0.1, 3.0), (2.0, 0.5)] {
        let rod = RodModel::new(mu_a, b).unwrap();
        let (p, r_inf) = (mu_a + b, rod.r_infinity());
        let s = (p * p - b * b).sqrt();
        let c = r_inf * (b / 2.0 + 2.0 * mu_a)
            - ((2.0 * p * p - b * b) + (b * b * (b + 2.0 * mu_a) - p * (2.0 * p * p - b * b)) / s)
                / (2.0 * b);
        let dx = 1e-4;
        let slope = (rod.microgeometry_steady_state(dx).unwrap() - r_inf) / dx;
        assert!(
            (slope - c).abs() < 1e-2 * c.abs(),
            "μa={mu_a} μb={b}: {slope} vs {c}"
        );
        // The closed form is the sum of the time-resolved response, when the horizon is long
        // enough for the tail to die out: energy still in the rod at time t has travelled a
        // path t, so it is below e^{−μa t}; for μa ≥ 1/2 and t = 80 that is < 5e−18.
        if mu_a >= 0.5 {
            let dx = 0.1;
            let w = rod.microgeometry_response(dx, 80.0).unwrap();
            let total: f64 = w.iter().sum();
            assert!(
                (total - rod.microgeometry_steady_state(dx).unwrap()).abs() < 1e-13,
                "{total}"
            );
        }
    }
    // Lossless rod: the semi-infinite stack reflects everything, at every dx.
    let lossless = RodModel::new(0.0, 1.0).unwrap();
    assert!((lossless.microgeometry_steady_state(0.1).unwrap() - 1.0).abs() < 1e-12);
}

#[test]
fn rod_fit_is_unbiased_against_the_cramer_rao_bound() {
    // The subsurface estimate by candidate matching (the one estimator of (μa, μb), here with
    // the pulse energy E unknown too), started where the former least-squares fit started.
    use rand::rngs::StdRng;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};
    use tprf::inverse::fisher::{cramer_rao, fisher_gaussian};
    use tprf::inverse::matching::MatchStop;
    use tprf::inverse::sss::SssSetup;
    use tprf::sensor::{Bins, Envelope, Sensor};
    // E·∫_bin R with μa = 0.3, μb = 2, E = 5 on 60 bins of 0.2; white noise σ_n = 0.01
    // (the largest bin is ≈ E·0.2·μb/2·… ≈ 0.8).
    let bins = Bins::from_f64(0.0, 0.2, 60).unwrap();
    let truth = [0.3, 2.0, 5.0];
    // The mean through RodModel::binned: an independent path to the matcher's model (which
    // bins RodTerm through the sensor).
    let model = |th: &[f64]| -> Vec<f64> {
        RodModel {
            mu_a: th[0],
            mu_b: th[1],
        }
        .binned(&bins)
        .unwrap()
        .iter()
        .map(|v| v * th[2])
        .collect()
    };
    let clean = model(&truth);
    let sigma_n = 0.01;
    let crb = cramer_rao(&fisher_gaussian(&model, &truth, sigma_n, None).unwrap()).unwrap();
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
    let setup = SssSetup {
        sensor,
        energy: 1.0,
        delay: 0.0,
        noise_sigma: sigma_n,
        mu_a: (0.0, 1.0, 5),
        mu_b: (0.5, 4.0, 5),
    };
    let mut matcher = setup.matcher_with_energy((1.0, 10.0, 5)).unwrap();
    matcher.max_iterations = 2000;
    matcher.profile_points = 0;
    let k = 40;
    let noise = Normal::new(0.0, sigma_n).unwrap();
    let mut est = vec![Vec::new(); 3];
    for seed in 0..k {
        let mut rng = StdRng::seed_from_u64(seed);
        let y: Vec<f64> = clean.iter().map(|v| v + noise.sample(&mut rng)).collect();
        let fit = matcher.refine(&y, &[0.1, 1.0, 1.0]).unwrap();
        assert_eq!(
            fit.stop,
            MatchStop::Converged,
            "seed {seed}: {:?}",
            fit.estimate
        );
        for (e, x) in est.iter_mut().zip(&fit.estimate) {
            e.push(*x);
        }
    }
    for p in 0..3 {
        let n = k as f64;
        let m = est[p].iter().sum::<f64>() / n;
        let var = est[p].iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
        // Mean within 4 standard errors; variance ratio within the loose band that 40
        // samples allow (sd of the ratio ≈ √(2/40) ≈ 0.22).
        assert!(
            (m - truth[p]).abs() < 4.0 * (crb[(p, p)] / n).sqrt(),
            "param {p}: mean {m}"
        );
        let ratio = var / crb[(p, p)];
        assert!((0.3..2.2).contains(&ratio), "param {p}: var/CRB {ratio}");
    }
}
