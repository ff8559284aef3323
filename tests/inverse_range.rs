//! Range estimators on synthetic noisy pulses: bias and spread against the hand-derived
//! linearised spread (CFD) and against the Cramér–Rao bound of the exact model (Gaussian
//! decomposition).

use rand::rngs::StdRng;
use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use tprf::inverse::fisher::{cramer_rao, fisher_gaussian};
use tprf::inverse::range::{CfdConfig, GaussianFitConfig};
use tprf::inverse::InverseError;
use tprf::sensor::{Bins, SensorError};

fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let m = xs.iter().sum::<f64>() / n;
    let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0);
    (m, v.sqrt())
}

fn noisy(clean: &[f64], sigma_n: f64, seed: u64) -> Vec<f64> {
    let mut rng = StdRng::seed_from_u64(seed);
    let noise = Normal::new(0.0, sigma_n).unwrap();
    clean.iter().map(|y| y + noise.sample(&mut rng)).collect()
}

#[test]
fn constant_fraction_timing_is_unbiased() {
    // Pulse A·exp(−(t − t0)²/(2σ²)), A = 1, σ = 2, t0 = 40.3, on bins of width Δ = 0.5.
    let (a, sigma, t0, dt, sigma_n) = (1.0f64, 2.0f64, 40.3f64, 0.5f64, 0.005f64);
    let grid = Bins::from_f64(0.0, dt, 200).unwrap();
    let y = |t: f64| a * (-(t - t0).powi(2) / (2.0 * sigma * sigma)).exp();
    let dy = |t: f64| {
        -a * (t - t0) / (sigma * sigma) * (-(t - t0).powi(2) / (2.0 * sigma * sigma)).exp()
    };
    let clean: Vec<f64> = (0..200).map(|i| y(grid.center_f64(i))).collect();
    let cfd = CfdConfig {
        fraction: 0.5,
        delay_bins: 4,
        arm_threshold: 0.2,
        baseline: 0.0,
    };
    let (f, d) = (cfd.fraction, 4.0 * dt);
    // Crossing t_c = t0 + D/2 + σ² ln f / D (module docs).
    let tc = t0 + cfd.gaussian_walk(sigma, dt);
    // Slope of the discriminator d(t) = y(t − D) − f·y(t) at the crossing.
    let slope = (dy(tc - d) - f * dy(tc)).abs();
    // Linearised spread: interpolated noise has variance σ_n²(1 + f²)((1−u)² + u²) ≤
    // σ_n²(1 + f²), and ≥ half that, divided by the slope².
    let s1 = sigma_n * (1.0 + f * f).sqrt() / slope;
    // Linear interpolation of the clean discriminator errs by ≤ (Δ²/8)·max|d''|/|d'|, with
    // |y''| ≤ A/σ² so |d''| ≤ A(1 + f)/σ².
    let interp = dt * dt / 8.0 * a * (1.0 + f) / (sigma * sigma) / slope;
    // The clean crossing is within the interpolation bound of the analytic one, and
    // amplitude-independent (d scales with A, its zero does not move).
    let t1 = cfd.timing(&clean, &grid).unwrap();
    assert!((t1 - tc).abs() < interp, "{t1} vs {tc}");
    let big: Vec<f64> = clean.iter().map(|v| 5.0 * v).collect();
    assert!((cfd.timing(&big, &grid).unwrap() - t1).abs() < 1e-12);
    // Noise does not bias it at first order. At second order the ratio d0/(d0 − d1) of the
    // interpolation is biased by σ_d²(2u − 1)/(Δ d'²), u the crossing's fractional position
    // between the two samples (Taylor expansion of Δ·d0/(d0 − d1) in independent d0, d1):
    // ~2e−4 here, against a 4-standard-error tolerance of ~4e−3.
    let u = ((t1 - grid.start_f64()) / dt - 0.5).fract();
    let sigma_d2 = sigma_n * sigma_n * (1.0 + f * f);
    let bias2 = sigma_d2 * (2.0 * u - 1.0) / (dt * slope * slope);
    let k = 400;
    let est: Vec<f64> = (0..k)
        .map(|s| cfd.timing(&noisy(&clean, sigma_n, s), &grid).unwrap())
        .collect();
    let (m, sd) = mean_std(&est);
    let tol = 4.0 * s1 / (k as f64).sqrt() + bias2.abs();
    assert!(
        (m - t1).abs() < tol,
        "mean {m}, clean {t1}, tolerance {tol}"
    );
    assert!(
        sd < 1.2 * s1 && sd > 0.6 * s1,
        "sd {sd}, linearised bound {s1}"
    );
    // No unbiased estimator beats the Cramér–Rao bound for t0 (t0 the only unknown).
    let model = |th: &[f64]| -> Vec<f64> {
        (0..200)
            .map(|i| a * (-(grid.center_f64(i) - th[0]).powi(2) / (2.0 * sigma * sigma)).exp())
            .collect()
    };
    let crb = cramer_rao(&fisher_gaussian(&model, &[t0], sigma_n, None).unwrap()).unwrap()[(0, 0)];
    assert!(sd * sd > 0.8 * crb, "var {} below the CRB {crb}", sd * sd);
}

#[test]
fn gaussian_decomposition_is_unbiased_and_efficient() {
    // y = B + A exp(−((t − μ)/s)²) + white noise, B = 0.05, A = 1, μ = 30.3, s = 2.
    let (b, a, mu, s, dt, sigma_n) = (0.05, 1.0, 30.3, 2.0, 0.5, 0.05);
    let grid = Bins::from_f64(0.0, dt, 120).unwrap();
    let model = |th: &[f64]| -> Vec<f64> {
        (0..120)
            .map(|i| th[0] + th[1] * (-((grid.center_f64(i) - th[2]) / th[3]).powi(2)).exp())
            .collect()
    };
    let truth = [b, a, mu, s];
    let clean = model(&truth);
    let crb = cramer_rao(&fisher_gaussian(&model, &truth, sigma_n, None).unwrap()).unwrap();
    let (var_mu, var_a) = (crb[(2, 2)], crb[(1, 1)]);
    // Detection threshold 6σ_n: noise alone (120 samples) exceeds it with probability ~1e−7.
    let cfg = GaussianFitConfig {
        detect_threshold: 0.3,
        ..GaussianFitConfig::default()
    };
    let k = 300;
    let fits: Vec<_> = (0..k)
        .map(|seed| {
            cfg.fit(&noisy(&clean, sigma_n, 1000 + seed), &grid)
                .unwrap()
        })
        .collect();
    assert!(fits.iter().all(|f| f.components.len() == 1 && f.converged));
    let mus: Vec<f64> = fits.iter().map(|f| f.first().unwrap().center).collect();
    let amps: Vec<f64> = fits.iter().map(|f| f.first().unwrap().amplitude).collect();
    let (m, sd) = mean_std(&mus);
    // Least squares is the ML estimator here; at this SNR it is unbiased and efficient to
    // well within the sampling error of K = 300 fits: the mean to 4 standard errors, the
    // variance ratio to ±4·√(2/K) ≈ ±0.33.
    assert!(
        (m - mu).abs() < 4.0 * (var_mu / k as f64).sqrt(),
        "mean {m} vs {mu}"
    );
    let ratio = sd * sd / var_mu;
    assert!((0.67..1.4).contains(&ratio), "var/CRB = {ratio}");
    let (ma, sda) = mean_std(&amps);
    assert!(
        (ma - a).abs() < 4.0 * (var_a / k as f64).sqrt(),
        "amplitude mean {ma}"
    );
    assert!((0.67..1.4).contains(&(sda * sda / var_a)));
    // Range for a co-located sensor: t/2.
    let r = cfg.estimate(&clean, &grid, 0.0).unwrap();
    assert!((r.range - mu / 2.0).abs() < 1e-8);
}

#[test]
fn earliest_of_two_returns_is_reported() {
    // A weak first surface before a strong second one: the first return is the earliest,
    // not the largest.
    let grid = Bins::from_f64(0.0, 0.5, 160).unwrap();
    let clean: Vec<f64> = (0..160)
        .map(|i| {
            let t = grid.center_f64(i);
            0.4 * (-((t - 25.0) / 1.5f64).powi(2)).exp() + (-((t - 40.0) / 1.5f64).powi(2)).exp()
        })
        .collect();
    let fit = GaussianFitConfig::default()
        .fit(&noisy(&clean, 0.01, 7), &grid)
        .unwrap();
    assert_eq!(fit.components.len(), 2);
    assert!((fit.first().unwrap().center - 25.0).abs() < 0.05);
    let cfd = CfdConfig {
        fraction: 0.5,
        delay_bins: 3,
        arm_threshold: 0.1,
        baseline: 0.0,
    };
    let t = cfd.timing(&clean, &grid).unwrap();
    // The walk for σ = 1.5/√2, D = 1.5 puts the crossing near 25, far from 40.
    assert!(
        (t - (25.0 + cfd.gaussian_walk(1.5 / 2f64.sqrt(), 0.5))).abs() < 0.01,
        "{t}"
    );
}

#[test]
fn bad_waveforms_are_reported() {
    // The bins of a waveform of n samples (the waveform must match its bins).
    let grid = |n: usize| Bins::from_f64(0.0, 1.0, n).unwrap();
    let cfd = CfdConfig {
        fraction: 0.5,
        delay_bins: 2,
        arm_threshold: 0.1,
        baseline: 0.0,
    };
    assert_eq!(
        cfd.timing(&[], &grid(1)),
        Err(InverseError::EmptyMeasurement { what: "waveform" })
    );
    assert!(matches!(
        cfd.timing(&[0.0, f64::NAN], &grid(2)),
        Err(InverseError::InvalidParameter {
            name: "waveform",
            ..
        })
    ));
    assert!(matches!(
        cfd.timing(&[0.0; 10], &grid(10)),
        Err(InverseError::NoPulse { .. })
    ));
    assert_eq!(
        cfd.timing(&[0.0; 10], &grid(12)),
        Err(InverseError::LengthMismatch {
            what: "waveform",
            got: 10,
            expected: 12
        })
    );
    let bad = CfdConfig {
        fraction: 1.5,
        ..cfd
    };
    assert!(matches!(
        bad.timing(&[1.0; 4], &grid(4)),
        Err(InverseError::InvalidParameter {
            name: "fraction",
            ..
        })
    ));
    assert!(matches!(
        Bins::from_f64(0.0, 0.0, 4),
        Err(SensorError::InvalidParameter {
            field: "bins.width",
            ..
        })
    ));
    assert!(matches!(
        Bins::from_f64(f64::NAN, 1.0, 4),
        Err(SensorError::InvalidParameter {
            field: "bins.start",
            ..
        })
    ));
    assert!(matches!(
        GaussianFitConfig::default().fit(&[0.0; 20], &grid(20)),
        Err(InverseError::NoPulse { .. })
    ));
}
