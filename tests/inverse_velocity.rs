//! Velocity finding from a cavity with a receding mirror: the time-train estimator is
//! unbiased within its standard error over seeds and its spread follows the CRB; the CRBs
//! shrink as more returns are used; the spectral CRB equals its closed form.

use tprf::inverse::velocity::{cavity_world, precision_table, return_times, VelocitySetup};
use tprf::line::motion::render_motion;
use tprf::scalar::ratio;
use tprf::sensor::Noise;
use tprf::{Budget, Exact};

fn setup() -> VelocitySetup {
    VelocitySetup {
        front: ratio(9, 10),
        pulse_sigma: ratio(1, 50),
        bin_width: ratio(1, 100),
        noise_sigma: 2e-4,
        wavelength: 500.0,
        wavelength_sigma: 0.05,
        beta_range: (0.05, 0.15, 21),
    }
}

#[test]
fn the_recurrence_matches_the_engine() {
    let world = cavity_world(&ratio(9, 10), &ratio(1, 10)).unwrap();
    let r = render_motion::<Exact>(&world, &Budget::new().with_horizon(ratio(20, 1))).unwrap();
    let t = return_times(0.1, 4);
    // Term 0 is the front reflection at 3/4; terms 1.. are the returns.
    for (k, expected) in t.iter().enumerate() {
        let got = tprf::scalar::exact_to_f64(&r.doppler[0][k + 1].time);
        assert!(
            (got - expected).abs() < 1e-12,
            "return {k}: {got} vs {expected}"
        );
    }
}

#[test]
fn the_time_estimator_is_unbiased_and_follows_the_crb() {
    let s = setup();
    let beta = 0.1;
    let k = 3;
    let sensor = s.sensor(beta, k).unwrap();
    let noisy = sensor
        .clone()
        .with_noise(Noise::Gaussian {
            sigma: s.noise_sigma,
        })
        .unwrap();
    let world = cavity_world(&s.front, &ratio(1, 10)).unwrap();
    let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon())).unwrap();
    let crb = s.crb_time(beta, k).unwrap();
    let n = 24;
    let estimates: Vec<f64> = (0..n)
        .map(|seed| {
            // The measurement stretches each return's pulse by 1/D, as the model does.
            let m = r.measure(0, &noisy, seed).unwrap();
            s.estimate_time(&sensor, &m.noisy).unwrap().estimate[0]
        })
        .collect();
    let mean = estimates.iter().sum::<f64>() / n as f64;
    let sd = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n as f64 - 1.0)).sqrt();
    // Unbiased: the mean lies within 3 standard errors (sd/√n) of the truth.
    assert!(
        (mean - beta).abs() < 3.0 * sd / (n as f64).sqrt(),
        "mean {mean}, sd {sd}"
    );
    // Efficient: the sample sd's relative standard error is about 1/√(2(n − 1)) ≈ 0.15, so
    // sd/CRB lies in [0.55, 1.5] (3 standard errors, with room for the small-sample bias).
    let ratio = sd / crb;
    assert!(
        (0.55..1.5).contains(&ratio),
        "sd {sd} vs CRB {crb}: ratio {ratio}"
    );
}

#[test]
fn more_returns_give_a_tighter_bound_and_the_spectral_bound_has_its_closed_form() {
    let s = setup();
    let beta = 0.1;
    let table = precision_table(&s, beta, 5).unwrap();
    for pair in table.windows(2) {
        assert!(pair[1].crb_time < pair[0].crb_time, "{pair:?}");
        assert!(pair[1].crb_spectral < pair[0].crb_spectral, "{pair:?}");
    }
    // Spectral closed form: λ_j = λ₀ D^(−j), D = (1 − β)/(1 + β), dD/dβ = −2/(1 + β)², so
    // dλ_j/dβ = 2jλ₀ D^(−j−1)/(1 + β)²; I = Σ (dλ_j/dβ)²/σ_λ², CRB = 1/√I.
    let d = (1.0 - beta) / (1.0 + beta);
    for row in &table {
        let info: f64 = (1..=row.returns)
            .map(|j| {
                let g = 2.0 * j as f64 * 500.0 * d.powi(-(j as i32) - 1) / (1.0 + beta).powi(2);
                g * g / (0.05 * 0.05)
            })
            .sum();
        let closed = 1.0 / info.sqrt();
        assert!(
            (row.crb_spectral / closed - 1.0).abs() < 1e-6,
            "{row:?} vs {closed}"
        );
    }
}
