//! Hidden interfaces through the real engine: exact peeling of `tprf::line::render`'s exact train
//! returns the original world; the noisy recovery is close to the truth.

use proptest::prelude::*;
use tprf::inverse::layers::{layered_world, recover_exact, recover_noisy};
use tprf::inverse::ranging::range_sensor;
use tprf::line::render;
use tprf::scalar::ratio;
use tprf::{Budget, Exact};

fn exact_round_trip(positions: Vec<Exact>, reflectances: Vec<Exact>) {
    let spec = layered_world(&positions, &reflectances).unwrap();
    let world = spec.clone().build().unwrap();
    let last = positions.last().unwrap().clone();
    // Every first return arrives by 3/4 + 2·p_last; one more unit of time checks multiples.
    let horizon = ratio(3, 4) + last * ratio(2, 1) + ratio(1, 1);
    let r = render::<Exact>(&world, &Budget::new().with_horizon(horizon.clone())).unwrap();
    let train = r.tprfs[0].terms.train();
    let (p, rs) = recover_exact(&train, &horizon, Some(positions.len())).unwrap();
    assert_eq!(p, positions);
    assert_eq!(rs, reflectances);
    assert_eq!(layered_world(&p, &rs).unwrap(), spec);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]
    #[test]
    fn exact_peeling_of_the_engine_train_returns_the_original_world(
        first in 0i64..8,
        gaps in prop::collection::vec(1i64..6, 0..4),
        refl in prop::collection::vec(1i64..20, 4),
    ) {
        let mut positions = vec![ratio(first, 8)];
        for g in &gaps {
            let p = positions.last().unwrap().clone() + ratio(*g, 8);
            positions.push(p);
        }
        let reflectances: Vec<Exact> = refl[..positions.len()].iter().map(|&n| ratio(n, 20)).collect();
        exact_round_trip(positions, reflectances);
    }
}

/// A three-interface stack measured through a Gaussian pulse (σ = 0.02) at SNR ≈ 50:
/// deconvolution + first-order peeling + matching recovers every position to within 3 CRB
/// standard deviations and every reflectance to within 3 CRB standard deviations.
#[test]
fn noisy_band_limited_recovery_is_within_the_crb() {
    let positions = [0.25, 0.5, 0.875];
    let reflectances = [0.3, 0.2, 0.4];
    let spec = layered_world(
        &[ratio(1, 4), ratio(1, 2), ratio(7, 8)],
        &[ratio(3, 10), ratio(1, 5), ratio(2, 5)],
    )
    .unwrap();
    let world = spec.build().unwrap();
    let bins: tprf::sensor::Bins = "0,0.01,400".parse().unwrap();
    let clean = range_sensor(0.02, bins.clone(), 0.0).unwrap();
    let train = render::<f64>(&world, &Budget::new().with_horizon(ratio(21, 5)))
        .unwrap()
        .tprfs[0]
        .terms
        .train();
    let peak = clean
        .expected(&train)
        .unwrap()
        .values
        .iter()
        .cloned()
        .fold(0.0, f64::max);
    let sigma = peak / 50.0;
    let m = range_sensor(0.02, bins, sigma)
        .unwrap()
        .measure(&train, 9)
        .unwrap();
    let est = recover_noisy(&m.noisy, &clean, 0.02, sigma, 3).unwrap();
    let crb = est.report.crb_std.clone().unwrap();
    for j in 0..3 {
        assert!(
            (est.positions[j] - positions[j]).abs() < 3.0 * crb[j],
            "p{j}: {est:?}"
        );
        assert!(
            (est.reflectances[j] - reflectances[j]).abs() < 3.0 * crb[3 + j],
            "R{j}: {est:?}"
        );
    }
    assert!(recover_noisy(&m.noisy[..10], &clean, 0.02, sigma, 3).is_err());
    assert!(recover_noisy(&[], &clean, 0.02, sigma, 3).is_err());
}
