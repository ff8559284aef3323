//! Spectral worlds: delays from the group index, Fresnel from the phase index, exact where
//! the model is rational; reciprocity at each wavelength; bad input.

use num_traits::{One, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use tprf::line::spectral::{
    parse_wavelengths, render_spectral, IndexModel, SellmeierTerm, SpectralError,
    SpectralInterface, SpectralMedium, SpectralValue, SpectralWorld, SpectralWorldSpec, TablePoint,
};
use tprf::line::{Emitter, Observer};
use tprf::scalar::ratio;
use tprf::{Budget, Exact};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// Vacuum | slab [0, 1] of `glass` | vacuum, virtual ends at −1 and 2 (light leaves there),
/// a pulse at −1/2 sent right and an observer at 3/2 reading right-travelling light.
fn slab(glass: IndexModel) -> SpectralWorld {
    SpectralWorldSpec::new("slab")
        .interface(SpectralInterface::virtual_at(q(-1, 1)))
        .interface(SpectralInterface::fresnel(q(0, 1)))
        .interface(SpectralInterface::fresnel(q(1, 1)))
        .interface(SpectralInterface::virtual_at(q(2, 1)))
        .medium(SpectralMedium::vacuum())
        .medium(SpectralMedium::new(glass))
        .medium(SpectralMedium::vacuum())
        .emitter(Emitter::new(q(-1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(3, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap()
}

#[test]
fn dispersive_slab_delay_is_group_index_times_thickness_and_fresnel_uses_phase_index() {
    // Cauchy A = 3/2, B = 4500 nm², C = 10⁹ nm⁴ at λ = 500 nm (by hand):
    //   B/λ² = 4500/250000 = 9/500, C/λ⁴ = 10⁹/6.25·10¹⁰ = 8/500,
    //   n   = 3/2 + 9/500 + 8/500 = 767/500,
    //   n_g = 3/2 + 3·9/500 + 5·8/500 = 817/500.
    //   Fresnel at n: r = (n − 1)/(n + 1) = 267/1267, R = r², T = 1 − R (both faces).
    // The k-th term crosses the slab 2k + 1 times: t_k = 1/2 + (2k + 1)·n_g + 1/2, weight
    // T²·R^(2k).
    let glass = IndexModel::cauchy(q(3, 2), q(4500, 1), q(1_000_000_000, 1));
    let world = slab(glass);
    let budget = Budget::new().with_max_bounces(7);
    let r = render_spectral::<Exact>(&world, &[q(500, 1)], &budget).unwrap();
    assert!(r.exact_indices());
    assert_eq!(r.dispersion[0][1].n, q(767, 500));
    assert_eq!(r.dispersion[0][1].n_g, q(817, 500));
    let n_g = q(817, 500);
    let big_r = q(267, 1267) * q(267, 1267);
    let t = Exact::one() - big_r.clone();
    let train = r.renders[0].tprfs[0].terms.train();
    // Term k has 2k + 2 scatterings: with at most 7, the terms k = 0, 1, 2.
    assert_eq!(train.len(), 3);
    let mut weight = t.clone() * t.clone();
    for (k, term) in train.terms().iter().enumerate() {
        let crossings = Exact::from_integer((2 * k as i64 + 1).into());
        assert_eq!(
            term.time,
            Exact::one() + crossings * n_g.clone(),
            "term {k}"
        );
        assert_eq!(term.weight, weight, "term {k}");
        weight = weight * big_r.clone() * big_r.clone();
    }
    // A delay from the phase index would be 1 + 767/500: not what the engine gives.
    assert_ne!(train.terms()[0].time, Exact::one() + q(767, 500));
    assert!(r.renders[0].ledger.imbalance().is_zero());
}

#[test]
fn chromatic_delay_differs_per_wavelength_by_the_cauchy_group_index() {
    // A = 3/2, B = 4500, C = 0: n_g(λ) = 3/2 + 13500/λ². At 450 nm: 3/2 + 13500/202500 =
    // 3/2 + 1/15 = 47/30; at 600 nm: 3/2 + 13500/360000 = 3/2 + 3/80 = 123/80.
    let world = slab(IndexModel::cauchy(q(3, 2), q(4500, 1), q(0, 1)));
    let budget = Budget::new().with_max_bounces(2);
    let r = render_spectral::<Exact>(&world, &[q(450, 1), q(600, 1)], &budget).unwrap();
    let first = |k: usize| r.renders[k].tprfs[0].terms.train().terms()[0].time.clone();
    assert_eq!(first(0), Exact::one() + q(47, 30));
    assert_eq!(first(1), Exact::one() + q(123, 80));
}

#[test]
fn a_linear_index_table_has_a_constant_group_index() {
    // n(λ) = 2 − λ/1000 through (400, 8/5), (500, 3/2), (700, 13/10): the Hermite curve
    // reproduces a straight line, dn/dλ = −1/1000, so n_g = n + λ/1000 = 2 everywhere.
    let table = IndexModel::table(vec![
        TablePoint::new(q(400, 1), q(8, 5)),
        TablePoint::new(q(500, 1), q(3, 2)),
        TablePoint::new(q(700, 1), q(13, 10)),
    ]);
    for (lambda, n) in [(450, q(31, 20)), (500, q(3, 2)), (600, q(7, 5))] {
        let d = table.at("t", &q(lambda, 1)).unwrap();
        assert_eq!(d.n, n, "n at {lambda}");
        assert_eq!(d.n_g, q(2, 1), "n_g at {lambda}");
    }
    // A quadratic n = 1 + λ²/10⁶ through 400, 500, 600: at the interior node 500 the
    // three-point slope is exact, dn/dλ = 2·500/10⁶ = 1/1000, so n_g = 5/4 − 1/2 = 3/4 …
    // which is below 1, an error (energy faster than light).
    let quad = IndexModel::table(vec![
        TablePoint::new(q(400, 1), q(116, 100)),
        TablePoint::new(q(500, 1), q(125, 100)),
        TablePoint::new(q(600, 1), q(136, 100)),
    ]);
    let err = quad.at("media[1].index", &q(500, 1)).unwrap_err();
    assert!(
        matches!(err, SpectralError::GroupIndexBelowOne { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("3/4"), "{err}");
}

#[test]
fn sellmeier_bk7_matches_the_catalogue_and_a_numerical_derivative() {
    // Schott N-BK7: B = (1.03961212, 0.231792344, 1.01046945), C = (0.00600069867,
    // 0.0200179144, 103.560653) µm²; the catalogue gives n_d = 1.51680 at 587.56 nm.
    let bk7 = IndexModel::Sellmeier {
        terms: vec![
            SellmeierTerm {
                b: 1.039_612_12,
                c: 0.006_000_698_67,
            },
            SellmeierTerm {
                b: 0.231_792_344,
                c: 0.020_017_914_4,
            },
            SellmeierTerm {
                b: 1.010_469_45,
                c: 103.560_653,
            },
        ],
    };
    let lambda = tprf::parse_exact("587.56").unwrap();
    let d = bk7.at("bk7", &lambda).unwrap();
    assert!(!d.exact);
    let n = tprf::scalar::exact_to_f64(&d.n);
    assert!((n - 1.5168).abs() < 5e-5, "n_d = {n}");
    // Independent check of n_g: a central difference of the model's n with h = 0.01 nm.
    let h = tprf::parse_exact("0.01").unwrap();
    let at = |x: Exact| tprf::scalar::exact_to_f64(&bk7.at("bk7", &x).unwrap().n);
    let slope = (at(lambda.clone() + h.clone()) - at(lambda.clone() - h.clone())) / 0.02;
    let n_g = n - 587.56 * slope;
    let got = tprf::scalar::exact_to_f64(&d.n_g);
    assert!(
        (got - n_g).abs() < 1e-7,
        "n_g {got} vs finite difference {n_g}"
    );
    assert!(got > n + 0.01, "normal dispersion: n_g = {got} > n = {n}");
}

#[test]
fn bad_spectral_input_gets_clear_errors() {
    let world = slab(IndexModel::cauchy(q(3, 2), q(4500, 1), q(0, 1)));
    let budget = Budget::new().with_max_bounces(1);
    for bad in [q(0, 1), q(-500, 1)] {
        let err = render_spectral::<Exact>(&world, &[bad], &budget).unwrap_err();
        assert!(
            matches!(err, SpectralError::NonPositiveWavelength { .. }),
            "{err}"
        );
        assert!(err.to_string().contains("not positive"), "{err}");
    }
    assert!(matches!(
        render_spectral::<Exact>(&world, &[], &budget).unwrap_err(),
        SpectralError::NoWavelengths
    ));
    // A table that is not increasing in wavelength.
    let spec = SpectralWorldSpec::new("bad table")
        .interface(SpectralInterface::fresnel(q(0, 1)))
        .interface(SpectralInterface::fresnel(q(1, 1)))
        .medium(SpectralMedium::new(IndexModel::table(vec![
            TablePoint::new(q(500, 1), q(3, 2)),
            TablePoint::new(q(450, 1), q(8, 5)),
        ])));
    let err = spec.build().unwrap_err();
    assert!(
        matches!(err, SpectralError::TableNotIncreasing { .. }),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("media[0].index.points[1].wavelength: wavelength 450"),
        "{err}"
    );
    // Cauchy giving n ≤ 0: A = 1, B = −250000 nm² at 500 nm gives n = 0.
    let neg = slab(IndexModel::cauchy(q(1, 1), q(-250_000, 1), q(0, 1)));
    let err = render_spectral::<Exact>(&neg, &[q(500, 1)], &budget).unwrap_err();
    assert!(
        matches!(err, SpectralError::NonPositiveIndex { .. }),
        "{err}"
    );
    assert!(err.to_string().starts_with("media[1].index"), "{err}");
    // Cauchy giving n_g < 1: A = 1, B = −2500 at 500 nm: n = 99/100 > 0, n_g = 97/100.
    let fast = slab(IndexModel::cauchy(q(1, 1), q(-2500, 1), q(0, 1)));
    let err = render_spectral::<Exact>(&fast, &[q(500, 1)], &budget).unwrap_err();
    assert!(
        matches!(err, SpectralError::GroupIndexBelowOne { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("97/100 < 1"), "{err}");
    // A wavelength outside a table.
    let table = slab(IndexModel::table(vec![
        TablePoint::new(q(400, 1), q(3, 2)),
        TablePoint::new(q(700, 1), q(3, 2)),
    ]));
    let err = render_spectral::<Exact>(&table, &[q(800, 1)], &budget).unwrap_err();
    assert!(matches!(err, SpectralError::OutsideTable { .. }), "{err}");
    // Coefficients that are valid at one wavelength and create energy at another.
    let spec = SpectralWorldSpec::new("R + T > 1 at 700 nm")
        .interface(SpectralInterface::partial(
            q(0, 1),
            SpectralValue::Table {
                table: vec![
                    TablePoint::new(q(400, 1), q(1, 2)),
                    TablePoint::new(q(700, 1), q(9, 10)),
                ],
            },
            SpectralValue::Constant(q(1, 2)),
        ))
        .interface(SpectralInterface::boundary(q(1, 1)))
        .emitter(Emitter::new(q(1, 2), q(1, 1), q(0, 1)));
    let w = spec.build().unwrap();
    assert!(render_spectral::<Exact>(&w, &[q(400, 1)], &budget).is_ok());
    let err = render_spectral::<Exact>(&w, &[q(700, 1)], &budget).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("at 700 nm: interfaces[0].from_left"),
        "{err}"
    );
    // Wavelength lists.
    assert!(parse_wavelengths("500,0").is_err());
    assert!(parse_wavelengths("500,blue").is_err());
    assert!(parse_wavelengths("700:400:3").is_err());
}

#[test]
fn spectral_worlds_read_from_json() {
    let text = r#"{
      "name": "json slab",
      "interfaces": [
        {"position": 0, "type": "fresnel"},
        {"position": 1, "type": "fresnel"},
        {"position": 2, "type": "partial", "from_left": {"reflectance": {"table": [{"wavelength": 400, "value": "1/2"}, {"wavelength": 600, "value": "1/4"}]}, "transmittance": 0}}
      ],
      "media": [
        {"index": {"model": "cauchy", "a": "1.5", "b": 4500}},
        {"index": {"model": "constant", "n": 1}, "transmittance": "9/10"}
      ],
      "emitters": [{"position": "1/2", "to_right": 1}],
      "observers": [{"name": "o", "position": "1/4", "from_right": 1}],
      "wavelengths": [500]
    }"#;
    let spec: SpectralWorldSpec = serde_json::from_str(text).unwrap();
    let world = spec.build().unwrap();
    assert_eq!(world.wavelengths(), vec![q(500, 1)]);
    let r = render_spectral::<Exact>(
        &world,
        &world.wavelengths(),
        &Budget::new().with_max_bounces(3),
    )
    .unwrap();
    // Glass: n = 3/2 + 4500/500² = 759/500, n_g = 3/2 + 3·4500/500² = 777/500.
    // First: the Fresnel reflection at x = 1 (R = r², r = (n − 1)/(n + 1)) back to 1/4,
    // after 1/2 + 3/4 of glass. Second: transmitted (T = 1 − R), across the unit gap
    // (a = 9/10), reflected by the table value at 500 nm (halfway between 1/2 and 1/4: 3/8),
    // back across the gap and the glass to 1/4.
    let n = q(759, 500);
    let n_g = q(777, 500);
    let r01 = (n.clone() - Exact::one()) / (n + Exact::one());
    let big_r = r01.clone() * r01;
    let t = Exact::one() - big_r.clone();
    let train = r.renders[0].tprfs[0].terms.train();
    let first = &train.terms()[0];
    assert_eq!(first.weight, big_r);
    assert_eq!(first.time, n_g.clone() * q(5, 4));
    let second = &train.terms()[1];
    assert_eq!(second.weight, t.clone() * t * q(9, 10) * q(3, 8) * q(9, 10));
    assert_eq!(second.time, n_g * q(5, 4) + q(2, 1));
    let bad = text.replace("\"cauchy\"", "\"cauchi\"");
    assert!(serde_json::from_str::<SpectralWorldSpec>(&bad).is_err());
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/spectral.txt",
        ))),
        ..ProptestConfig::default()
    }
}

#[derive(Debug, Clone)]
enum Kind {
    Fresnel,
    Virtual,
    Partial(i64, i64, i64),
}

fn kind() -> impl Strategy<Value = Kind> {
    prop_oneof![
        2 => Just(Kind::Fresnel),
        1 => Just(Kind::Virtual),
        // R(λ) from a two-point table (a/8 at 400 nm, b/8 at 700 nm), T = t/8, R + T ≤ 1.
        2 => (0i64..=4, 0i64..=4, 0i64..=4).prop_map(|(a, b, t)| Kind::Partial(a, b, t)),
    ]
}

fn glass() -> impl Strategy<Value = IndexModel> {
    prop_oneof![
        Just(IndexModel::constant(q(1, 1))),
        (
            prop_oneof![Just(q(3, 2)), Just(q(2, 1)), Just(q(4, 3))],
            prop_oneof![Just(q(0, 1)), Just(q(2500, 1)), Just(q(4500, 1))]
        )
            .prop_map(|(a, b)| IndexModel::cauchy(a, b, q(0, 1))),
    ]
}

/// 3–5 interfaces with generated kinds; vacuum in the first and last media (which hold the
/// emitter and observer), Cauchy glass in between.
fn spectral_world() -> impl Strategy<Value = SpectralWorldSpec> {
    (3usize..=5)
        .prop_flat_map(|n| {
            (
                prop::collection::vec(kind(), n),
                prop::collection::vec(glass(), n - 1),
                prop::collection::vec(
                    prop_oneof![Just(q(1, 2)), Just(q(1, 1)), Just(q(3, 2))],
                    n - 1,
                ),
            )
        })
        .prop_map(|(kinds, glasses, gaps)| {
            let n = kinds.len();
            let mut spec = SpectralWorldSpec::new("generated");
            let mut x = q(0, 1);
            for (i, k) in kinds.into_iter().enumerate() {
                spec = spec.interface(match k {
                    Kind::Fresnel => SpectralInterface::fresnel(x.clone()),
                    Kind::Virtual => SpectralInterface::virtual_at(x.clone()),
                    Kind::Partial(a, b, t) => SpectralInterface::partial(
                        x.clone(),
                        SpectralValue::Table {
                            table: vec![
                                TablePoint::new(q(400, 1), q(a, 8)),
                                TablePoint::new(q(700, 1), q(b, 8)),
                            ],
                        },
                        SpectralValue::Constant(q(t, 8)),
                    ),
                });
                if i + 1 < n {
                    x += gaps[i].clone();
                }
            }
            for (j, g) in glasses.into_iter().enumerate() {
                let clear_end = j == 0 || j == n - 2;
                spec = spec.medium(SpectralMedium::new(if clear_end {
                    IndexModel::constant(q(1, 1))
                } else {
                    g
                }));
            }
            let first = spec.interfaces[0].position.clone() + gaps[0].clone() * q(1, 2);
            let last = spec.interfaces[n - 1].position.clone() - gaps[n - 2].clone() * q(1, 2);
            spec.emitters = vec![Emitter::new(first, q(1, 2), q(1, 1))];
            spec.observers = vec![Observer::new("far", last, q(1, 1), q(1, 3))];
            spec
        })
}

proptest! {
    #![proptest_config(config(24))]

    /// Time reversal of a static spectral world (swapping emitter and observer, energies for
    /// sensitivities) gives the same train at every wavelength.
    #[test]
    fn reciprocity_per_wavelength(spec in spectral_world(), lambda in prop_oneof![Just(q(400, 1)), Just(q(500, 1)), Just(q(650, 1))]) {
        let e = spec.emitters[0].clone();
        let o = spec.observers[0].clone();
        let forward = spec.clone().build().unwrap();
        let mut swapped = spec.clone();
        swapped.emitters = vec![Emitter::new(o.position.clone(), o.from_left.clone(), o.from_right.clone())];
        swapped.observers = vec![Observer::new("near", e.position.clone(), e.to_left.clone(), e.to_right.clone())];
        let backward = swapped.build().unwrap();
        let budget = Budget::new().with_max_bounces(6).with_horizon(q(14, 1));
        let a = render_spectral::<Exact>(&forward, std::slice::from_ref(&lambda), &budget).unwrap();
        let b = render_spectral::<Exact>(&backward, &[lambda], &budget).unwrap();
        prop_assert_eq!(&a.renders[0].tprfs[0].terms, &b.renders[0].tprfs[0].terms);
        prop_assert!(a.renders[0].ledger.imbalance().is_zero());
    }

    /// Causality at every wavelength: nothing arrives before the group-index optical path.
    #[test]
    fn causal_at_the_group_velocity(spec in spectral_world(), lambda in prop_oneof![Just(q(400, 1)), Just(q(650, 1))]) {
        let world = spec.clone().build().unwrap();
        let resolved = world.world_at(&lambda).unwrap();
        let (media, _) = world.dispersion(&lambda).unwrap();
        let e = &spec.emitters[0].position;
        let o = &spec.observers[0].position;
        // Σ n_g·d over the path, by hand from the dispersion of each medium.
        let mut earliest = Exact::zero();
        for (j, d) in media.iter().enumerate() {
            let a = spec.interfaces[j].position.clone().max(e.clone());
            let b = spec.interfaces[j + 1].position.clone().min(o.clone());
            if a < b {
                earliest += d.n_g.clone() * (b - a);
            }
        }
        prop_assert_eq!(resolved.optical_distance(e, o), earliest.clone());
        let r = render_spectral::<Exact>(&world, &[lambda], &Budget::new().with_max_bounces(5)).unwrap();
        for t in r.renders[0].tprfs[0].terms.terms() {
            prop_assert!(t.time >= earliest);
        }
    }
}
