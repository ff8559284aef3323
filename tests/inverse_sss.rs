//! Subsurface scattering through the real engine: microgeometry → rod at first order, and the
//! single-pixel (μa, μb) estimate within its Cramér–Rao error.

use tprf::inverse::rod::RodModel;
use tprf::inverse::sss::{microgeometry_error, RodTerm, SssSetup};
use tprf::inverse::InverseError;
use tprf::sensor::{Envelope, Noise, Sensor};

/// The binned microgeometry response of `tprf::line::render` converges to the rod at first order:
/// the leading error is linear in dx (module docs of `inverse::rod`: the single-scatter ratio
/// 2/(1 + e^{−μb dx}) = 1 + μb dx/2 + O(dx²)), so halving dx halves the L1 error and the
/// observed order log2(e(dx)/e(dx/2)) tends to 1.
#[test]
fn engine_microgeometry_converges_to_the_rod_at_first_order() {
    let rod = RodModel::new(0.3, 2.0).unwrap();
    let e: Vec<f64> = [20u32, 40, 80]
        .iter()
        .map(|&m| microgeometry_error(&rod, m, 0.2, 4.0).unwrap())
        .collect();
    for w in e.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!((order - 1.0).abs() < 0.1, "order {order}, errors {e:?}");
    }
    // And the error is small in absolute terms: c·dx with c of order one.
    assert!(e[2] < 0.5 / 80.0, "{e:?}");
}

fn sensor() -> Sensor {
    Sensor::new(
        "gaussian:0.05".parse().unwrap(),
        Envelope::Dirac,
        "0,0.05,100".parse::<tprf::sensor::Bins>().unwrap().into(),
    )
    .unwrap()
}

/// At SNR 100 (peak / σ_n) the matched (μa, μb) lies within 4 CRB standard deviations of the
/// truth (a Gaussian tail probability of 6e−5 per parameter for an efficient estimator),
/// and the CRB itself is below 5 % of each true value, so the check has teeth.
#[test]
fn sss_estimate_recovers_mu_a_and_mu_b_within_the_crb() {
    let truth = RodTerm {
        rod: RodModel::new(0.3, 2.0).unwrap(),
        energy: 1.0,
        delay: 0.5,
    };
    let s = sensor();
    let clean = truth.expected(&s).unwrap();
    assert!(clean.abs_error < 1e-8);
    let peak = clean.values.iter().cloned().fold(0.0, f64::max);
    let sigma = peak / 100.0;
    let setup = SssSetup {
        sensor: s.clone(),
        energy: 1.0,
        delay: 0.5,
        noise_sigma: sigma,
        mu_a: (0.0, 1.5, 6),
        mu_b: (0.5, 5.0, 6),
    };
    let mut matcher = setup.matcher().unwrap();
    matcher.profile_points = 0;
    let noise = s.with_noise(Noise::Gaussian { sigma }).unwrap();
    for seed in [1u64, 2] {
        let n = noise
            .measure(&tprf::ImpulseTrain::<f64>::empty(), seed)
            .unwrap();
        let y: Vec<f64> = n
            .noisy
            .iter()
            .zip(&clean.values)
            .map(|(a, b)| a + b)
            .collect();
        let r = matcher.solve(&y).unwrap();
        let crb = r.crb_std.clone().unwrap();
        assert!(crb[0] < 0.05 * 0.3 && crb[1] < 0.05 * 2.0, "{crb:?}");
        assert!((r.estimate[0] - 0.3).abs() < 4.0 * crb[0], "{r:?}");
        assert!((r.estimate[1] - 2.0).abs() < 4.0 * crb[1], "{r:?}");
    }
    assert!(matches!(
        matcher.solve(&[0.0; 99]),
        Err(InverseError::LengthMismatch {
            got: 99,
            expected: 100,
            ..
        })
    ));
    assert!(matches!(
        matcher.solve(&[]),
        Err(InverseError::EmptyMeasurement { .. })
    ));
}
