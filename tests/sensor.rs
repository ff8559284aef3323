//! Tests of the sensor model. Every expected value is derived by hand (the derivation is in
//! a comment) or computed independently (composite Simpson quadrature written here, exact
//! rational identities such as linearity), never copied from the code's output.

use num_traits::Zero;
use proptest::prelude::*;
use tprf::scalar::ratio;
use tprf::sensor::{
    noise, output, Bins, Envelope, Kernel, Noise, OutputFormat, Sampling, Sensor, SensorError,
    Signal, Window, MAX_BINS,
};
use tprf::{parse_exact as q, Exact, ImpulseTrain};

fn env(s: &str) -> Envelope {
    s.parse().unwrap()
}

fn bins(s: &str) -> Bins {
    s.parse().unwrap()
}

/// Composite Simpson's rule with `n` (even) intervals: an independent quadrature.
fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for i in 1..n {
        s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The normal density, written independently of the crate.
fn normal(x: f64, sigma: f64) -> f64 {
    (-(x * x) / (2.0 * sigma * sigma)).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt())
}

/// The seed's two-wall train: weights 1, 1/2, 1/4, … at times 1/2, 5/2, 9/2, ….
fn two_wall(n: i64) -> ImpulseTrain<Exact> {
    ImpulseTrain::from_pairs((0..n).map(|k| (ratio(4 * k + 1, 2), ratio(1, 1 << k))))
}

fn exact_bins(train: &ImpulseTrain<Exact>, kernel: &Kernel, b: &Bins) -> Vec<Exact> {
    Signal::new(train, kernel.clone())
        .unwrap()
        .expectation(&b.clone().into())
        .exact
        .expect("box kernels and exact trains give exact bins")
}

// ---------------------------------------------------------------------------------------
// Conservation, linearity, shift equivariance
// ---------------------------------------------------------------------------------------

#[test]
fn box_bins_covering_the_support_sum_to_weight_times_area() {
    // Σ_bins ∫_bin (train ∗ k) = (Σ w)·area whenever the bins cover the whole support.
    let train = two_wall(6); // total weight 1 + 1/2 + … + 1/32 = 63/32
    let kernel = Kernel::new(&[env("box:1/3"), env("box:2/7")])
        .unwrap()
        .with_area(ratio(3, 2))
        .unwrap();
    // Support: times in [1/2, 41/2] plus [0, 1/3 + 2/7] ⊂ [0, 22); bins of 1/10 from −1.
    let out = exact_bins(&train, &kernel, &bins("-1,1/10,230"));
    let total: Exact = out.iter().fold(Exact::zero(), |a, b| a + b);
    assert_eq!(total, ratio(63, 32) * ratio(3, 2));
    // Through the Sensor (unit-area kernel) the same holds with area 1.
    let sensor = Sensor::new(env("box:1/3"), env("box:2/7"), bins("-1,1/10,230").into()).unwrap();
    let m = sensor.measure(&train, 0).unwrap();
    let total: Exact = m
        .expected_exact
        .unwrap()
        .iter()
        .fold(Exact::zero(), |a, b| a + b);
    assert_eq!(total, ratio(63, 32));
}

#[test]
fn windows_and_bins_agree_exactly() {
    // The same windows given as Bins (per-term walk) and as a list (per-window search).
    let train = two_wall(5);
    let kernel = Kernel::new(&[env("box:3/4")]).unwrap();
    let b = bins("0,1/3,60");
    let windows: Vec<Window> = (0..b.count()).map(|i| b.window(i)).collect();
    let s = Signal::new(&train, kernel).unwrap();
    let via_list = s.expectation(&Sampling::Windows(windows)).exact.unwrap();
    let via_bins = s.expectation(&b.into()).exact.unwrap();
    assert_eq!(via_list, via_bins);
}

fn exact_train() -> impl Strategy<Value = ImpulseTrain<Exact>> {
    prop::collection::vec((-40i64..200, 1i64..50, 1i64..10), 0..12).prop_map(|v| {
        ImpulseTrain::from_pairs(v.into_iter().map(|(t, w, d)| (ratio(t, 8), ratio(w, d))))
    })
}

fn box_kernel() -> impl Strategy<Value = Kernel> {
    prop::collection::vec(1i64..24, 0..3).prop_map(|ws| {
        let envs: Vec<Envelope> = ws
            .into_iter()
            .map(|w| Envelope::Box { width: ratio(w, 8) })
            .collect();
        Kernel::new(&envs).unwrap()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// Linearity: bins(a + b) = bins(a) + bins(b), bins(c·a) = c·bins(a), exactly.
    #[test]
    fn measurement_is_linear(a in exact_train(), b in exact_train(), k in box_kernel(),
                             c in 1i64..9, start in -8i64..8, w in 1i64..8, n in 1usize..40) {
        let bs = Bins::new(ratio(start, 4), ratio(w, 8), n).unwrap();
        let ma = exact_bins(&a, &k, &bs);
        let mb = exact_bins(&b, &k, &bs);
        let mab = exact_bins(&a.sum(&b), &k, &bs);
        for i in 0..n {
            prop_assert_eq!(&mab[i], &(ma[i].clone() + mb[i].clone()));
        }
        let mc = exact_bins(&a.scale(&ratio(c, 3)), &k, &bs);
        for i in 0..n {
            prop_assert_eq!(&mc[i], &(ma[i].clone() * ratio(c, 3)));
        }
    }

    /// Shift equivariance: delaying the train by s whole bins shifts bin i to bin i + s.
    #[test]
    fn shifting_by_whole_bins_shifts_the_bins(a in exact_train(), k in box_kernel(),
                                              s in 0usize..10, start in -8i64..8,
                                              w in 1i64..8, n in 1usize..40) {
        let bs = Bins::new(ratio(start, 4), ratio(w, 8), n).unwrap();
        let delay = ratio(w, 8) * Exact::from_integer(s.into());
        let m = exact_bins(&a, &k, &bs);
        let shifted = exact_bins(&a.shift(&delay), &k, &bs);
        for i in 0..n.saturating_sub(s) {
            prop_assert_eq!(&shifted[i + s], &m[i]);
        }
    }

    /// The same for a Gaussian kernel in f64, to rounding.
    #[test]
    fn gaussian_measurement_is_linear_and_shift_equivariant(a in exact_train(), b in exact_train(),
                                                            sigma in 1i64..20, s in 0usize..10) {
        let k = Kernel::new(&[Envelope::Gaussian { sigma: ratio(sigma, 16) }]).unwrap();
        let bs: Sampling = bins("-2,1/4,120").into();
        let f = |t: &ImpulseTrain<Exact>| Signal::new(&t.to_f64(), k.clone()).unwrap().expectation(&bs).values;
        let (ma, mb, mab) = (f(&a), f(&b), f(&a.sum(&b)));
        let shifted = f(&a.shift(&(ratio(1, 4) * Exact::from_integer(s.into()))));
        for i in 0..120 {
            prop_assert!((mab[i] - ma[i] - mb[i]).abs() < 1e-12);
            if i + s < 120 {
                prop_assert!((shifted[i + s] - ma[i]).abs() < 1e-12);
            }
        }
    }
}

// ---------------------------------------------------------------------------------------
// Kernels
// ---------------------------------------------------------------------------------------

#[test]
fn box_box_is_the_hand_derived_trapezoid() {
    // box(1) ∗ box(2): (1 on [0,1)) ∗ (1/2 on [0,2)); for t ∈ [0,1] the overlap is t, so t/2;
    // for t ∈ [1,2] the whole unit box overlaps: 1/2; for t ∈ [2,3] the overlap is 3 − t.
    let k = Kernel::new(&[env("box:1"), env("box:2")]).unwrap();
    let cases = [
        ("-1", "0"),
        ("0", "0"),
        ("1/4", "1/8"),
        ("1", "1/2"),
        ("3/2", "1/2"),
        ("2", "1/2"),
        ("11/4", "1/8"),
        ("3", "0"),
        ("4", "0"),
    ];
    for (t, want) in cases {
        assert_eq!(
            k.density_exact(&q(t).unwrap()),
            Some(q(want).unwrap()),
            "t = {t}"
        );
    }
    // Its CDF: t²/4 on [0,1], 1/4 + (t − 1)/2 on [1,2], 1 − (3 − t)²/4 on [2,3].
    assert_eq!(k.cdf_exact(&q("1/2").unwrap()), Some(q("1/16").unwrap()));
    assert_eq!(k.cdf_exact(&q("3/2").unwrap()), Some(q("1/2").unwrap()));
    assert_eq!(k.cdf_exact(&q("5/2").unwrap()), Some(q("15/16").unwrap()));
    assert_eq!(k.support_exact(), Some((q("0").unwrap(), q("3").unwrap())));
    // Equal widths give the triangle: box(1/2)² peaks at t = 1/2 with 2.
    let tri = Kernel::new(&[env("box:1/2"), env("box:1/2")]).unwrap();
    assert_eq!(tri.density_exact(&q("1/2").unwrap()), Some(q("2").unwrap()));
    assert_eq!(tri.density_exact(&q("1/4").unwrap()), Some(q("1").unwrap()));
}

#[test]
fn float_density_is_never_negative_at_the_support_end() {
    // Fuzz find (fuzz/ specs target, input `\x01box:1|box:3`): the f64 density of
    // box(1) ∗ box(3) at the right end t = 4 came out as −5.6·10⁻¹⁷, a cancellation in the
    // alternating sum over shifts. The trapezoid is 1/3 on [1,3] and falls as (4 − t)/3 on
    // [3,4] (hand-derived like the case above); boxes are open on the right, so it is 0 at 4.
    let k = Kernel::new(&[env("box:1"), env("box:3")]).unwrap();
    assert_eq!(k.density_exact(&q("4").unwrap()), Some(q("0").unwrap()));
    let d = k.density(4.0).unwrap();
    assert!((0.0..1e-15).contains(&d), "density(4) = {d}");
    // Just inside the end it stays non-negative and within rounding of the exact value.
    for i in 1..=64 {
        let t = 4.0 - f64::EPSILON * 4.0 * i as f64;
        let want = (4.0 - t) / 3.0;
        let d = k.density(t).unwrap();
        assert!(
            d >= 0.0 && (d - want).abs() < 1e-14,
            "density({t}) = {d}, want {want}"
        );
    }
}

#[test]
fn gaussians_add_variances() {
    // σ² = (3/10)² + (2/5)² = 9/100 + 16/100 = 1/4, so the pair is the Gaussian of σ = 1/2.
    let pair = Kernel::new(&[env("gaussian:3/10"), env("gaussian:2/5")]).unwrap();
    let single = Kernel::from_envelope(&env("gaussian:1/2")).unwrap();
    assert_eq!(pair.gaussian_variance(), &ratio(1, 4));
    assert_eq!(pair.support(), (-4.0, 4.0)); // ±8σ
    for t in [-1.0, -0.25, 0.0, 0.3, 2.0] {
        assert_eq!(pair.cdf(t), single.cdf(t));
        // Independently: Φ(t/σ) by Simpson of the normal density from −8σ.
        let reference = simpson(|x| normal(x, 0.5), -4.0, t, 4000);
        assert!((pair.cdf(t) - reference).abs() < 1e-13, "t = {t}");
    }
}

#[test]
fn kernels_integrate_to_their_areas() {
    // Exact: a trapezoid of area 5/3 integrates to 5/3 over its support.
    let trap = Kernel::new(&[env("box:1/3"), env("box:1")])
        .unwrap()
        .with_area(ratio(5, 3))
        .unwrap();
    let (lo, hi) = trap.support_exact().unwrap();
    assert_eq!(trap.integral_exact(&lo, &hi), Some(ratio(5, 3)));
    // Independently: Simpson of its f64 density (piecewise linear, kinks at 0, 1/3, 1, 4/3;
    // integrate piece by piece so Simpson is exact up to rounding).
    let pieces = [0.0, 1.0 / 3.0, 1.0, 4.0 / 3.0];
    let area: f64 = pieces
        .windows(2)
        .map(|p| simpson(|t| trap.density(t).unwrap(), p[0], p[1], 10))
        .sum();
    assert!((area - 5.0 / 3.0).abs() < 1e-12, "{area}");
    // Gaussians: Simpson of the density over the cut-off support is 1 to 1e-12, and the
    // CDF over it is exactly the area (clamped at the cut-off).
    for spec in ["gaussian:0.05", "gaussian:3"] {
        let g = Kernel::from_envelope(&env(spec)).unwrap();
        let (lo, hi) = g.support();
        let quad = simpson(|t| g.density(t).unwrap(), lo, hi, 4000);
        assert!((quad - 1.0).abs() < 1e-12, "{spec}: {quad}");
        assert_eq!(g.integral(lo - 1.0, hi + 1.0), 1.0);
    }
    // Box ∗ Gaussian and Gaussian ∗ exponential too.
    for specs in [["box:0.3", "gaussian:0.1"], ["gaussian:0.1", "exp:0.2"]] {
        let k = Kernel::new(&[env(specs[0]), env(specs[1])]).unwrap();
        let (lo, hi) = k.support();
        let quad = simpson(|t| k.density(t).unwrap(), lo, hi, 20_000);
        assert!((quad - 1.0).abs() < 1e-9, "{specs:?}: {quad}");
    }
}

#[test]
fn gaussian_bins_match_simpson_quadrature() {
    // Pulse σ₁ = 0.03 and detector jitter σ₂ = 0.04 combine into σ = 0.05. Each bin is
    // compared with Simpson (400 intervals per bin) of Σ w·φ_σ(t − τ) over the bin.
    let train = two_wall(4);
    let b = bins("0,0.02,800");
    let sensor = Sensor::new(env("gaussian:0.03"), env("gaussian:0.04"), b.clone().into()).unwrap();
    let m = sensor.measure(&train, 0).unwrap();
    assert!(m.expected_exact.is_none());
    let terms: Vec<(f64, f64)> = train
        .to_f64()
        .terms()
        .iter()
        .map(|t| (t.time, t.weight))
        .collect();
    let signal = |t: f64| {
        terms
            .iter()
            .map(|&(tau, w)| w * normal(t - tau, 0.05))
            .sum::<f64>()
    };
    let mut worst = 0.0f64;
    for i in 0..b.count() {
        let (a, e) = (i as f64 * 0.02, (i + 1) as f64 * 0.02);
        let reference = simpson(signal, a, e, 400);
        worst = worst.max((m.expected[i] - reference).abs());
    }
    assert!(worst < 1e-12, "worst bin error {worst}");
    // Box pulse ∗ Gaussian jitter: the erf differences against Simpson of the box ∗ normal
    // convolution (itself by Simpson over the box, 200 intervals).
    let k = Kernel::new(&[env("box:0.1"), env("gaussian:0.05")]).unwrap();
    let s = Signal::new(&train, k).unwrap();
    let density = |t: f64| {
        terms
            .iter()
            .map(|&(tau, w)| w * simpson(|u| 10.0 * normal(t - tau - u, 0.05), 0.0, 0.1, 200))
            .sum::<f64>()
    };
    for (a, e) in [(0.4, 0.45), (0.5, 0.6), (2.55, 2.6), (0.3, 0.9)] {
        let reference = simpson(density, a, e, 200);
        assert!((s.integral(a, e) - reference).abs() < 1e-10, "[{a}, {e})");
    }
}

#[test]
fn exponential_bins_match_the_closed_form() {
    // One impulse at 0 and exp(τ = 1/2): ∫_a^b 2e^(−2t) dt = e^(−2a) − e^(−2b) for a ≥ 0.
    let train = ImpulseTrain::impulse(q("0").unwrap(), q("1").unwrap());
    let m = Sensor::new(env("exp:1/2"), Envelope::Dirac, bins("0,1/4,40").into())
        .unwrap()
        .measure(&train, 0)
        .unwrap();
    for (i, v) in m.expected.iter().enumerate() {
        let (a, b) = (i as f64 / 4.0, (i + 1) as f64 / 4.0);
        assert!(
            (v - ((-2.0 * a).exp() - (-2.0 * b).exp())).abs() < 1e-15,
            "bin {i}"
        );
    }
}

#[test]
fn dirac_impulses_at_bin_edges_belong_to_the_bin_that_starts_there() {
    // [start + i·w, start + (i+1)·w): an impulse at 1 with bins of 1/2 from 0 is in bin 2.
    let train = ImpulseTrain::from_pairs([(q("1").unwrap(), q("3").unwrap())]);
    let s = Signal::new(&train, Kernel::new(&[]).unwrap()).unwrap();
    let e = s.expectation(&bins("0,1/2,4").into());
    assert_eq!(
        e.exact.unwrap(),
        vec![
            q("0").unwrap(),
            q("0").unwrap(),
            q("3").unwrap(),
            q("0").unwrap()
        ]
    );
    // The f64 path agrees, and the Dirac kernel has no density.
    let f = Signal::new(&train.to_f64(), Kernel::new(&[]).unwrap()).unwrap();
    assert_eq!(
        f.expectation(&bins("0,1/2,4").into()).values,
        vec![0.0, 0.0, 3.0, 0.0]
    );
    assert_eq!(f.value(1.0), None);
}

#[test]
fn each_term_costs_only_the_bins_it_reaches() {
    // 100 impulses, a box of width 1/20 (5 bins of 1/100), 10⁵ bins: the exact walk
    // visits at most 6 bins per term (the support may straddle one more edge).
    let train = ImpulseTrain::from_pairs((0..100).map(|k| (ratio(k, 3), ratio(1, 1))));
    let s = Signal::new(&train, Kernel::from_envelope(&env("box:1/20")).unwrap()).unwrap();
    let e = s.expectation(&bins("0,1/100,100000").into());
    assert!(e.evaluations <= 100 * 6, "{}", e.evaluations);
    // Gaussian σ = 0.01 (support ±8σ = 16 bins) in f64: at most 17 + 2 margin bins per term.
    let s = Signal::new(
        &train.to_f64(),
        Kernel::from_envelope(&env("gaussian:0.01")).unwrap(),
    )
    .unwrap();
    let e = s.expectation(&bins("0,1/100,100000").into());
    assert!(e.evaluations <= 100 * 20, "{}", e.evaluations);
}

#[test]
fn f64_path_agrees_with_exact_path() {
    let train = two_wall(8);
    let k = Kernel::new(&[env("box:0.3"), env("box:0.7")]).unwrap();
    let b: Sampling = bins("0,0.05,700").into();
    let exact = Signal::new(&train, k.clone())
        .unwrap()
        .expectation(&b)
        .exact
        .unwrap();
    let float = Signal::new(&train.to_f64(), k)
        .unwrap()
        .expectation(&b)
        .values;
    for (x, f) in exact.iter().zip(&float) {
        assert!((tprf::scalar::exact_to_f64(x) - f).abs() < 1e-14);
    }
}

#[test]
fn signal_values_and_samples() {
    // 2·box(1/2) at τ = 1 plus 1·box(1/2) at τ = 5/4: on [5/4, 3/2) both overlap: 2·2 + 2 = 6.
    let train = ImpulseTrain::from_pairs([(1.0, 2.0), (1.25, 1.0)]);
    let s = Signal::new(&train, Kernel::from_envelope(&env("box:1/2")).unwrap()).unwrap();
    assert_eq!(s.value(1.3), Some(6.0));
    assert_eq!(s.value(1.1), Some(4.0));
    assert_eq!(s.value(1.6), Some(2.0));
    assert_eq!(s.value(0.9), Some(0.0));
    let samples = s.sample(1.1, 1.6, 3).unwrap();
    assert_eq!(samples, vec![(1.1, 4.0), (1.35, 6.0), (1.6, 2.0)]);
}

// ---------------------------------------------------------------------------------------
// Ambient light, units
// ---------------------------------------------------------------------------------------

#[test]
fn ambient_adds_flux_times_window_length_and_can_be_subtracted() {
    // Ambient 1/10 per unit OPL over bins of 1/4: + 1/40 per bin, exactly.
    let train = two_wall(3);
    let b: Sampling = bins("0,1/4,40").into();
    let plain = Sensor::new(env("box:1/2"), Envelope::Dirac, b.clone()).unwrap();
    let lit = plain.clone().with_ambient(ratio(1, 10)).unwrap();
    let (m0, m1) = (
        plain.measure(&train, 0).unwrap(),
        lit.measure(&train, 0).unwrap(),
    );
    for (a, b) in m0
        .expected_exact
        .unwrap()
        .iter()
        .zip(m1.expected_exact.as_ref().unwrap())
    {
        assert_eq!(b.clone() - a.clone(), ratio(1, 40));
    }
    // Noise-free: subtracting the known dark level recovers the signal; the minimum of the
    // lit measurement is the ambient level (the last bins see no signal).
    for (x, y) in m1.dark_subtracted(0.1).iter().zip(&m0.expected) {
        assert!((x - y).abs() < 1e-15);
    }
    for (x, y) in m1.minimum_subtracted().iter().zip(&m0.expected) {
        assert!((x - y).abs() < 1e-15);
    }
    assert!(lit.clone().with_ambient(ratio(-1, 10)).is_err());
}

#[test]
fn seconds_convert_exactly() {
    // 1 ns of light travel is 299792458/10⁹ m; 3.3 ps bins by suffix and by from_seconds.
    let a = bins("1ns,3.3ps,10");
    let b = Bins::from_seconds(q("1e-9").unwrap(), q("3.3e-12").unwrap(), 10).unwrap();
    assert_eq!(a, b);
    assert_eq!(a.start(), &q("299792458/1000000000").unwrap());
    assert_eq!(a.width(), &(q("3.3e-12").unwrap() * ratio(299_792_458, 1)));
}

// ---------------------------------------------------------------------------------------
// Noise
// ---------------------------------------------------------------------------------------

/// Runs a one-bin measurement of expected value `energy` for `n` seeds.
fn samples(energy: Exact, width: &str, noise: Noise, n: u64) -> Vec<f64> {
    let train = ImpulseTrain::impulse(q("0").unwrap(), energy);
    let sensor = Sensor::new(
        Envelope::Dirac,
        Envelope::Dirac,
        bins(&format!("0,{width},1")).into(),
    )
    .unwrap()
    .with_noise(noise)
    .unwrap();
    (0..n)
        .map(|seed| sensor.measure(&train, seed).unwrap().noisy[0])
        .collect()
}

fn mean_var(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (
        mean,
        x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0),
    )
}

// Tolerances: 5 standard errors (a false failure has probability ≈ 6·10⁻⁷ per check).
// SE(mean) = σ/√N; SE(sample variance) = √((μ₄ − σ⁴)/N), with μ₄ = 3σ⁴ for a Gaussian and
// μ₄ − σ⁴ = λ + 2λ² for a Poisson count of mean λ.
const N: u64 = 4000;

#[test]
fn gaussian_noise_has_the_stated_mean_and_variance() {
    let sigma = 0.5;
    let x = samples(ratio(3, 1), "1", Noise::Gaussian { sigma }, N);
    let (mean, var) = mean_var(&x);
    let n = N as f64;
    assert!((mean - 3.0).abs() < 5.0 * sigma / n.sqrt(), "mean {mean}");
    let se_var = (2.0 * sigma.powi(4) / n).sqrt();
    assert!((var - sigma * sigma).abs() < 5.0 * se_var, "var {var}");
}

#[test]
fn shot_noise_is_poisson_in_photon_counts() {
    // 532 nm: one photon is h·c/λ J; an expected energy of 7 photons' worth gives counts
    // N ~ Poisson(7): the noisy energy has mean 7·E₁ and variance 7·E₁².
    let lambda = 7.0;
    let k = noise::photons_per_joule(532e-9).unwrap();
    let photon_energy = 6.626_070_15e-34 * 299_792_458.0 / 532e-9;
    assert!((1.0 / k - photon_energy).abs() < 1e-30);
    let energy = Exact::from_float(lambda / k).unwrap();
    let x = samples(energy, "1", Noise::shot_at_wavelength(532e-9).unwrap(), N);
    let counts: Vec<f64> = x.iter().map(|v| v * k).collect();
    // Counts are integers (up to the rounding of v·k).
    assert!(counts.iter().all(|c| (c - c.round()).abs() < 1e-6));
    let (mean, var) = mean_var(&counts);
    let n = N as f64;
    assert!(
        (mean - lambda).abs() < 5.0 * (lambda / n).sqrt(),
        "mean {mean}"
    );
    let se_var = ((lambda + 2.0 * lambda * lambda) / n).sqrt();
    assert!((var - lambda).abs() < 5.0 * se_var, "var {var}");
}

#[test]
fn dark_counts_are_poisson_in_rate_times_window() {
    // Rate 1/2 per unit OPL, a window of 6: Poisson(3) counts, 2 counts per unit energy, so
    // the added energy has mean 3/2 and variance 3/4 on top of the expected 1.
    let x = samples(
        ratio(1, 1),
        "6",
        Noise::DarkCounts {
            rate: 0.5,
            photons_per_energy: 2.0,
        },
        N,
    );
    let counts: Vec<f64> = x.iter().map(|v| (v - 1.0) * 2.0).collect();
    let (mean, var) = mean_var(&counts);
    let n = N as f64;
    assert!((mean - 3.0).abs() < 5.0 * (3.0 / n).sqrt(), "mean {mean}");
    assert!(
        (var - 3.0).abs() < 5.0 * ((3.0 + 18.0) / n).sqrt(),
        "var {var}"
    );
}

#[test]
fn same_seed_same_noise_and_expectation_kept() {
    let train = two_wall(5);
    let sensor = Sensor::new(
        env("gaussian:0.05"),
        Envelope::Dirac,
        bins("0,0.01,2000").into(),
    )
    .unwrap()
    .with_ambient(ratio(1, 10))
    .unwrap()
    .with_noise("shot:scale=1e4".parse().unwrap())
    .unwrap()
    .with_noise("dark:rate=10,scale=1e4".parse().unwrap())
    .unwrap()
    .with_noise("gaussian:0.001".parse().unwrap())
    .unwrap()
    .with_noise("quantise:bits=12,full_scale=0.2".parse().unwrap())
    .unwrap();
    let a = sensor.measure(&train, 7).unwrap();
    let b = sensor.measure(&train, 7).unwrap();
    let c = sensor.measure(&train, 8).unwrap();
    assert_eq!(a, b);
    assert_ne!(a.noisy, c.noisy);
    assert_eq!(a.expected, c.expected);
    // The noise-free expectation equals the noise-free sensor's.
    let clean = Sensor::new(
        env("gaussian:0.05"),
        Envelope::Dirac,
        bins("0,0.01,2000").into(),
    )
    .unwrap()
    .with_ambient(ratio(1, 10))
    .unwrap();
    assert_eq!(clean.measure(&train, 7).unwrap().expected, a.expected);
    // Quantised to the 12-bit grid of step 0.2/4095.
    assert!(a.noisy.iter().all(|v| {
        let code = v / 0.2 * 4095.0;
        (code - code.round()).abs() < 1e-6 && (0.0..=4095.5).contains(&code)
    }));
}

// ---------------------------------------------------------------------------------------
// Bad input
// ---------------------------------------------------------------------------------------

fn message<T: std::fmt::Debug>(r: Result<T, SensorError>) -> String {
    r.unwrap_err().to_string()
}

#[test]
fn bad_input_gets_a_clear_error() {
    // Negative width, σ, decay: the field and the value are named.
    let e = message("box:-0.1".parse::<Envelope>());
    assert!(
        e.contains("box width = -1/10") && e.contains("negative"),
        "{e}"
    );
    let e = message("gaussian:-2".parse::<Envelope>());
    assert!(e.contains("gaussian sigma = -2"), "{e}");
    let e = message(Sensor::new(
        Envelope::Exponential { decay: ratio(0, 1) },
        Envelope::Dirac,
        bins("0,1,1").into(),
    ));
    assert!(e.contains("exp decay = 0") && e.contains("positive"), "{e}");
    let e = message(Bins::new(ratio(0, 1), ratio(-1, 2), 10));
    assert!(e.contains("bins width = -1/2"), "{e}");
    // Zero bins.
    assert!(matches!(
        "0,1,0".parse::<Bins>(),
        Err(SensorError::ZeroBins)
    ));
    assert!(matches!(
        Sensor::new(Envelope::Dirac, Envelope::Dirac, Sampling::Windows(vec![])),
        Err(SensorError::ZeroBins)
    ));
    // Too many bins (memory cap), including counts beyond u64.
    let e = "0,1,10000001".parse::<Bins>().unwrap_err();
    assert!(
        matches!(
            e,
            SensorError::TooManyBins {
                count: 10_000_001,
                cap: MAX_BINS
            }
        ),
        "{e}"
    );
    assert!(e.to_string().contains("bins count = 10000001"));
    assert!(matches!(
        "0,1,1000000000000000000000000".parse::<Bins>(),
        Err(SensorError::TooManyBins { .. })
    ));
    assert!(Bins::new(ratio(0, 1), ratio(1, 1), usize::MAX).is_err());
    // NaN: in a noise parameter, a spec string, a float train.
    let e = message(
        Sensor::new(Envelope::Dirac, Envelope::Dirac, bins("0,1,1").into())
            .unwrap()
            .with_noise(Noise::Gaussian { sigma: f64::NAN }),
    );
    assert!(e.contains("gaussian noise sigma = NaN"), "{e}");
    assert!(matches!(
        "gaussian:nan".parse::<Envelope>(),
        Err(SensorError::Parse { .. })
    ));
    let nan_train = ImpulseTrain::from_pairs([(f64::NAN, 1.0)]);
    let e = message(Signal::new(&nan_train, Kernel::new(&[]).unwrap()));
    assert!(e.contains("time = NaN"), "{e}");
    let e = message(Signal::new(
        &ImpulseTrain::from_pairs([(1.0, f64::INFINITY)]),
        Kernel::new(&[]).unwrap(),
    ));
    assert!(e.contains("weight = inf"), "{e}");
    // Malformed specs.
    for bad in ["0,1", "a,1,3", "0,1,-3", "0,1,2.5"] {
        assert!(bad.parse::<Bins>().is_err(), "{bad}");
    }
    for bad in ["", "box", "box:", "dirac:1", "laser:1", "gaussian:1/0"] {
        assert!(bad.parse::<Envelope>().is_err(), "{bad}");
    }
    assert!("xml".parse::<OutputFormat>().is_err());
    assert!(Window::new(ratio(1, 1), ratio(1, 2)).is_err());
}

// ---------------------------------------------------------------------------------------
// Outputs
// ---------------------------------------------------------------------------------------

fn small_measurement() -> tprf::sensor::Measurement {
    Sensor::new(env("box:1"), Envelope::Dirac, bins("0,1,3").into())
        .unwrap()
        .with_noise(Noise::Gaussian { sigma: 0.01 })
        .unwrap()
        .measure(&two_wall(2), 3)
        .unwrap()
}

#[test]
fn json_round_trips() {
    let m = small_measurement();
    let mut buf = Vec::new();
    output::write_json_to(&m, &mut buf).unwrap();
    let back: tprf::sensor::Measurement = serde_json::from_slice(&buf).unwrap();
    assert_eq!(back, m);
    let text = String::from_utf8(buf).unwrap();
    assert!(
        text.contains("\"start_opl\": \"0\"") && text.contains("\"expected_exact\""),
        "{text}"
    );
}

#[test]
fn inconsistent_measurements_are_refused_not_indexed() {
    // A hand-edited measurement with a noisy value missing: an error, not a panic.
    let mut m = small_measurement();
    m.noisy.pop();
    for f in [OutputFormat::Csv, OutputFormat::Npy] {
        let e = output::write_to(&m, f, Vec::new()).unwrap_err().to_string();
        assert!(e.contains("3 windows, 3 expected, 2 noisy"), "{e}");
    }
}

#[test]
fn files_are_written_atomically() {
    let dir = std::env::temp_dir().join(format!("tprf-sensor-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let m = small_measurement();
    for f in [OutputFormat::Json, OutputFormat::Csv, OutputFormat::Npy] {
        output::write(&m, f, dir.join(format!("m.{}", f.extension()))).unwrap();
    }
    // CSV: header + 3 rows; the exact column holds the hand-derived bins: box(1) at 1/2
    // puts 1/2 in bins 0 and 1; weight 1/2 at 5/2 puts 1/4 in bin 2 (and 1/4 beyond).
    let csv = std::fs::read_to_string(dir.join("m.csv")).unwrap();
    let last: Vec<&str> = csv.lines().map(|l| l.rsplit(',').next().unwrap()).collect();
    assert_eq!(last, ["expected_exact", "1/2", "1/2", "1/4"]);
    // NPY: magic, f64 little-endian, shape (3, 4).
    let npy = std::fs::read(dir.join("m.npy")).unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&npy[10..80]);
    assert!(
        header.contains("'<f8'") && header.contains("(3, 4)"),
        "{header}"
    );
    // The data: 12 f64s after the header; row 0 is (start 0, end 1, expected 1/2, noisy).
    let data = 10 + u16::from_le_bytes([npy[8], npy[9]]) as usize;
    assert_eq!(npy.len() - data, 12 * 8);
    let f = |i: usize| f64::from_le_bytes(npy[data + 8 * i..data + 8 * i + 8].try_into().unwrap());
    assert_eq!([f(0), f(1), f(2), f(3)], [0.0, 1.0, 0.5, m.noisy[0]]);
    // No temporary files left; a failing write leaves nothing.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.len(), 3, "{names:?}");
    // A path under a regular file cannot be written (the output policy creates missing
    // folders, but never replaces a file with one): an error, nothing left behind.
    let blocked = dir.join("m.json").join("m.json");
    assert!(matches!(
        output::write_json(&m, &blocked),
        Err(SensorError::Output(_))
    ));
    let names_after: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names_after.len(), 3, "{names_after:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// f64 → exact rational, its binary value exactly.
fn exact_of(t: f64) -> Exact {
    Exact::from_float(t).unwrap()
}

/// Checks the f64 CDF and density of a box-only kernel against its exact rational forms at
/// `t`: the CDF to 1e-12 absolute (area 1), the density to 1e-12/W₁ plus what an f64
/// rounding of the knots (≤ 8·ε·ΣW) can move it: |f′| ≤ 2/(W₁W₂) for the two widest boxes
/// W₁ ≥ W₂ (f′ = (f₋(t) − f₋(t − W₁))/W₁ with f₋ the kernel without box 1, and
/// f₋ ≤ 1/W₂).
fn check_boxes_against_exact(k: &Kernel, widths: &[f64], t: f64) -> Result<(), String> {
    let mut w = widths.to_vec();
    w.sort_by(|a, b| b.total_cmp(a));
    let sum: f64 = w.iter().sum();
    let exact_cdf = tprf::scalar::exact_to_f64(&k.cdf_exact(&exact_of(t)).unwrap());
    let c = k.cdf(t);
    if !((c - exact_cdf).abs() <= 1e-12 && (0.0..=1.0).contains(&c)) {
        return Err(format!("{widths:?}: cdf({t}) = {c}, exact {exact_cdf}"));
    }
    let exact_density = tprf::scalar::exact_to_f64(&k.density_exact(&exact_of(t)).unwrap());
    let d = k.density(t).unwrap();
    let slope = if w.len() >= 2 {
        2.0 / (w[0] * w[1])
    } else {
        0.0
    };
    let tolerance = 1e-12 / w[0] + slope * 8.0 * f64::EPSILON * sum;
    if !((d - exact_density).abs() <= tolerance && d >= 0.0) {
        return Err(format!(
            "{widths:?}: density({t}) = {d}, exact {exact_density}, tolerance {tolerance}"
        ));
    }
    Ok(())
}

#[test]
fn box_kernels_of_very_unequal_widths_are_stable_in_f64() {
    // Fuzz find (specs target, `\x01box:1|box:.0000000000014305E1`): the closed form summed
    // terms of size 1/(2·W₁W₂) ≈ 3.5·10¹⁰ that cancel, so cdf(1) came out as 1 + 6·10⁻⁸.
    // Exact: on [W₂, 1] the CDF is (t − W₂/2)/W₁ (the trapezoid's left ramp has mass W₂/2),
    // so cdf(1) = 1 − W₂/2 < 1, and the density there is 1.
    let k = Kernel::new(&[env("box:1"), env("box:.0000000000014305E1")]).unwrap();
    let w2 = 1.4305e-11;
    assert!(k.cdf(1.0) <= 1.0, "cdf(1) = {}", k.cdf(1.0));
    assert!((k.cdf(1.0) - (1.0 - w2 / 2.0)).abs() < 1e-15);
    assert!((k.cdf(0.5) - (0.5 - w2 / 2.0)).abs() < 1e-15);
    assert!((k.density(0.5).unwrap() - 1.0).abs() < 1e-15);
    for t in [
        1e-13,
        5e-12,
        1e-11,
        0.25,
        0.5,
        1.0,
        1.0 + 5e-12,
        1.0 + 1.4e-11,
    ] {
        check_boxes_against_exact(&k, &[1.0, w2], t).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Box kernels with widths spanning up to 15 decades: the f64 path against the exact one
    /// at random points of the support and at every knot's neighbourhood.
    #[test]
    fn box_kernels_over_many_decades_match_the_exact_form(
        widths in prop::collection::vec((1u32..1000, -12i32..3), 2..=5),
        fractions in prop::collection::vec(0.0f64..1.0, 8),
    ) {
        let text: Vec<String> = widths.iter().map(|(m, e)| format!("box:{m}e{e}")).collect();
        let envelopes: Vec<Envelope> = text.iter().map(|s| env(s)).collect();
        let k = Kernel::new(&envelopes).unwrap();
        let w: Vec<f64> = widths.iter().map(|(m, e)| *m as f64 * 10f64.powi(*e)).collect();
        let sum: f64 = w.iter().sum();
        let mut points: Vec<f64> = fractions.iter().map(|f| f * sum).collect();
        // Near the knots (subset sums) on both sides, where the pieces meet.
        for mask in 1u32..(1 << w.len()) {
            let s: f64 = (0..w.len()).filter(|j| mask & (1 << j) != 0).map(|j| w[j]).sum();
            points.push(s * (1.0 + 1e-9));
            points.push(s * (1.0 - 1e-9));
        }
        for t in points {
            if let Err(e) = check_boxes_against_exact(&k, &w, t) {
                prop_assert!(false, "{}", e);
            }
        }
    }

    /// A box much narrower than a Gaussian or exponential core: the kernel is the core
    /// shifted by W/2 up to the box's variance W²/12 (second order, below 10⁻²⁰ here), so
    /// the narrow kernel's CDF equals the core's at t − W/2.
    #[test]
    fn a_box_much_narrower_than_the_core_is_stable(
        (m, e) in (1u32..1000, -14i32..-9),
        core in prop::sample::select(vec!["gaussian:1", "exp:1", "gaussian:1/2|exp:1"]),
        u in -0.9f64..0.99,
    ) {
        let w = m as f64 * 10f64.powi(e);
        let core: Vec<Envelope> = core.split('|').map(env).collect();
        let plain = Kernel::new(&core).unwrap();
        let mut with_box = core.clone();
        with_box.push(env(&format!("box:{m}e{e}")));
        let k = Kernel::new(&with_box).unwrap();
        let (lo, hi) = plain.support();
        let t = lo + (u + 0.9) / 1.89 * (hi - lo) * 0.5;
        let want = plain.cdf(t - w / 2.0);
        prop_assert!((k.cdf(t) - want).abs() < 1e-12, "cdf({}) = {} want {}", t, k.cdf(t), want);
        let dw = plain.density(t - w / 2.0).unwrap();
        let d = k.density(t).unwrap();
        prop_assert!((d - dw).abs() < 1e-9 * dw.max(1e-3), "density({}) = {} want {}", t, d, dw);
    }
}

#[test]
fn boxes_of_unequal_widths_with_a_narrow_gaussian_match_the_exact_boxes() {
    // σ = 10⁻¹⁴ ≪ both boxes: F(t) = E[F_B(t − Z)] differs from the box CDF F_B by at most
    // σ²·max|f_B′|/2 = 10⁻²⁸ · 1/(W₁W₂) ≈ 10⁻¹⁷, so the exact box CDF is the reference.
    // The closed form cancelled terms of 1/(2W₁W₂) = 5·10¹⁰ here.
    let boxes = [env("box:1"), env("box:1e-11")];
    let exact = Kernel::new(&boxes).unwrap();
    let mut with_gaussian = boxes.to_vec();
    with_gaussian.push(env("gaussian:1e-14"));
    let k = Kernel::new(&with_gaussian).unwrap();
    for t in [0.3, 0.999, 1.0 + 5e-12] {
        let want = tprf::scalar::exact_to_f64(&exact.cdf_exact(&exact_of(t)).unwrap());
        assert!(
            (k.cdf(t) - want).abs() < 1e-12,
            "cdf({t}) = {} want {want}",
            k.cdf(t)
        );
        // The density: to what an f64 rounding of the knots can move it, as in
        // `check_boxes_against_exact` (2/(W₁W₂) · 8ε·ΣW ≈ 3.6·10⁻⁴), plus σ²/2 · max|f″|,
        // far below that.
        let d = k.density(t).unwrap();
        let dw = tprf::scalar::exact_to_f64(&exact.density_exact(&exact_of(t)).unwrap());
        let tolerance = 1e-12 + 2.0 / 1e-11 * 8.0 * f64::EPSILON * (1.0 + 1e-11);
        assert!((d - dw).abs() < tolerance, "density({t}) = {d} want {dw}");
    }
    let (lo, hi) = k.support();
    assert_eq!(k.cdf(hi), 1.0);
    assert_eq!(k.cdf(lo), 0.0);
}
