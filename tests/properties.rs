//! Properties of the transport over generated worlds: conservation, geometric decay,
//! causality, reciprocity, linearity, time-shift invariance, exact-vs-f64 agreement,
//! convergence to the steady state, and agreement with the unmerged path-by-path walk.

use num_traits::{One, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use tprf::line::{
    render, steady_state, unmerged_render, Coefficients, Emitter, Interface, InterfaceKind, Medium,
    Observer, ScatteringKernel, World, WorldSpec,
};
use tprf::scalar::ratio;
use tprf::{Budget, Exact, Scalar};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/properties.txt",
        ))),
        ..ProptestConfig::default()
    }
}

/// Reflectance and transmittance on a grid of eighths with R + T ≤ 1.
fn coefficients() -> impl Strategy<Value = Coefficients> {
    (0i64..=8)
        .prop_flat_map(|r| (Just(r), 0i64..=(8 - r)))
        .prop_map(|(r, t)| Coefficients::new(q(r, 8), q(t, 8)))
}

#[derive(Debug, Clone)]
enum KindChoice {
    Symmetric(Coefficients),
    Asymmetric(Coefficients, Coefficients),
    Fresnel,
    Virtual,
}

fn kind(symmetric_only: bool) -> impl Strategy<Value = KindChoice> {
    let asym = if symmetric_only { 0 } else { 2 };
    prop_oneof![
        3 => coefficients().prop_map(KindChoice::Symmetric),
        asym => (coefficients(), coefficients()).prop_map(|(a, b)| KindChoice::Asymmetric(a, b)),
        1 => Just(KindChoice::Fresnel),
        1 => Just(KindChoice::Virtual),
    ]
}

fn gap() -> impl Strategy<Value = Exact> {
    prop_oneof![
        Just(q(1, 2)),
        Just(q(1, 1)),
        Just(q(3, 2)),
        Just(q(2, 1)),
        Just(q(1, 3))
    ]
}

fn index() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(1, 1)), Just(q(3, 2)), Just(q(2, 1)), Just(q(4, 3))]
}

fn transmittance() -> impl Strategy<Value = Exact> {
    prop_oneof![2 => Just(q(1, 1)), 1 => Just(q(9, 10)), 1 => Just(q(1, 2))]
}

fn energy() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(0, 1)), Just(q(1, 1)), Just(q(1, 2)), Just(q(3, 1))]
}

fn sensitivity() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(0, 1)), Just(q(1, 1)), Just(q(1, 2))]
}

/// A generated world: 2–5 interfaces, random kernels, media, a boundary possibly at either
/// end, one emitter in the first (clear) medium and observers in the first and, when it is
/// clear, the last medium.
#[derive(Debug, Clone)]
struct Generated {
    spec: WorldSpec,
}

fn world(symmetric_only: bool) -> impl Strategy<Value = Generated> {
    (2usize..=5)
        .prop_flat_map(move |n| {
            (
                prop::collection::vec(gap(), n - 1),
                prop::collection::vec(kind(symmetric_only), n),
                prop::collection::vec((index(), transmittance()), n - 1),
                (any::<bool>(), any::<bool>()),
                (
                    energy(),
                    energy(),
                    prop_oneof![Just(q(0, 1)), Just(q(1, 2)), Just(q(2, 1))],
                ),
                (sensitivity(), sensitivity(), sensitivity(), sensitivity()),
            )
        })
        .prop_map(
            |(gaps, kinds, media, (bl, br), (el, er, start), (s1, s2, s3, s4))| {
                let n = kinds.len();
                let mut positions = vec![q(0, 1)];
                for g in &gaps {
                    let last = positions.last().unwrap().clone();
                    positions.push(last + g.clone());
                }
                let mut spec = WorldSpec::new("generated");
                for (i, k) in kinds.into_iter().enumerate() {
                    let p = positions[i].clone();
                    let mut interface = match k {
                        KindChoice::Symmetric(c) => {
                            Interface::partial(p, c.reflectance, c.transmittance)
                        }
                        KindChoice::Asymmetric(a, b) => Interface::asymmetric(p, a, b),
                        KindChoice::Fresnel => Interface::fresnel(p),
                        KindChoice::Virtual => Interface::virtual_at(p),
                    };
                    if (i == 0 && bl) || (i == n - 1 && br) {
                        interface.kind = InterfaceKind::Boundary;
                    }
                    spec = spec.interface(interface);
                }
                for (j, (n_index, a)) in media.into_iter().enumerate() {
                    let a = if j == 0 { q(1, 1) } else { a };
                    spec = spec.medium(Medium {
                        index: n_index,
                        transmittance: a,
                    });
                }
                // Ensure something is emitted.
                let er = if el.is_zero() && er.is_zero() {
                    q(1, 1)
                } else {
                    er
                };
                let g0 = gaps[0].clone();
                let mut emitter = Emitter::new(q(0, 1) + g0.clone() * q(1, 3), el, er);
                emitter.start_time = start;
                spec = spec
                    .emitter(emitter)
                    .observer(Observer::new("near", g0 * q(2, 3), s1, s2));
                if spec.media.last().unwrap().transmittance.is_one() {
                    let lo = positions[n - 2].clone();
                    let hi = positions[n - 1].clone();
                    spec = spec.observer(Observer::new("far", (lo + hi) * q(1, 2), s3, s4));
                }
                Generated { spec }
            },
        )
}

fn build(g: &Generated) -> World {
    g.spec.clone().build().expect("generated worlds are valid")
}

/// The largest R + T of any real scattering interface (ρ in the decay bound).
fn rho(world: &World) -> Exact {
    world
        .kernels()
        .iter()
        .filter_map(|k| match k {
            ScatteringKernel::Scatter {
                from_left,
                from_right,
            } => Some(
                (from_left.reflectance.clone() + from_left.transmittance.clone())
                    .max(from_right.reflectance.clone() + from_right.transmittance.clone()),
            ),
            _ => None,
        })
        .max()
        .unwrap_or_else(Exact::zero)
}

fn budget_strategy() -> impl Strategy<Value = Budget> {
    (
        1u32..=14,
        prop_oneof![
            Just(None),
            Just(Some(q(3, 1))),
            Just(Some(q(15, 2))),
            Just(Some(q(20, 1)))
        ],
        prop_oneof![Just(None), Just(Some(q(1, 100)))],
    )
        .prop_map(|(b, h, e)| {
            let mut budget = Budget::new().with_max_bounces(b);
            budget.horizon = h;
            budget.energy_threshold = e;
            budget
        })
}

proptest! {
    #![proptest_config(config(96))]

    /// emitted = absorbed + escaped + in flight, as an equality of rationals, whatever
    /// budget stopped the run.
    #[test]
    fn exact_ledger_balances(g in world(false), budget in budget_strategy()) {
        let w = build(&g);
        let r = render::<Exact>(&w, &budget).unwrap();
        prop_assert!(r.ledger.imbalance().is_zero(), "{:?}", r.ledger);
        prop_assert_eq!(r.ledger.emitted.clone(), w.emitted_energy());
        // In-flight energy is never negative, and so is nothing else in the ledger.
        prop_assert!(r.ledger.in_flight >= Exact::zero());
    }

    /// After k bounces the energy still in flight is at most ρᵏ × emitted, ρ = max(R + T).
    #[test]
    fn geometric_decay(g in world(false), k in 0u32..=10) {
        let w = build(&g);
        let r = render::<Exact>(&w, &Budget::new().with_max_bounces(k)).unwrap();
        let bound = (0..k).fold(w.emitted_energy(), |acc, _| acc * rho(&w));
        prop_assert!(r.ledger.in_flight <= bound, "in flight {} > bound {}", r.ledger.in_flight, bound);
    }

    /// No term arrives before the emission time plus the direct optical distance.
    #[test]
    fn causality(g in world(false)) {
        let w = build(&g);
        let r = render::<Exact>(&w, &Budget::new().with_max_bounces(8)).unwrap();
        let e = &w.emitters()[0];
        for (tprf, o) in r.tprfs.iter().zip(w.observers()) {
            let earliest = e.start_time.clone() + w.optical_distance(&e.position, &o.position);
            for t in tprf.terms.terms() {
                prop_assert!(t.time >= earliest, "{} < {}", t.time, earliest);
            }
        }
    }

    /// Swapping emitter and observer in a world of side-symmetric interfaces gives the same
    /// train (with the emitter's energy to each side exchanged for the observer's
    /// sensitivity from that side).
    #[test]
    fn reciprocity(g in world(true)) {
        let mut spec = g.spec.clone();
        spec.emitters[0].start_time = q(0, 1);
        // The far observer when there is one (a longer path through the stack).
        spec.observers = vec![spec.observers.last().unwrap().clone()];
        let e = spec.emitters[0].clone();
        let o = spec.observers[0].clone();
        let forward = spec.clone().build().unwrap();
        let mut swapped = spec.clone();
        swapped.emitters = vec![Emitter::new(o.position.clone(), o.from_left.clone(), o.from_right.clone())];
        swapped.observers = vec![Observer::new("near", e.position.clone(), e.to_left.clone(), e.to_right.clone())];
        let backward = swapped.build().unwrap();
        let budget = Budget::new().with_max_bounces(9).with_horizon(q(12, 1));
        let a = render::<Exact>(&forward, &budget).unwrap();
        let b = render::<Exact>(&backward, &budget).unwrap();
        prop_assert_eq!(&a.tprfs[0].terms, &b.tprfs[0].terms);
    }

    /// Scaling every emitted energy by c scales every term by c.
    #[test]
    fn linearity_in_emitted_energy(g in world(false), c in prop_oneof![Just(q(7, 3)), Just(q(1, 5)), Just(q(4, 1))]) {
        let w = build(&g);
        let mut spec = g.spec.clone();
        for e in &mut spec.emitters {
            e.to_left *= c.clone();
            e.to_right *= c.clone();
        }
        let scaled = spec.build().unwrap();
        let budget = Budget::new().with_max_bounces(8).with_horizon(q(10, 1));
        let a = render::<Exact>(&w, &budget).unwrap();
        let b = render::<Exact>(&scaled, &budget).unwrap();
        for (x, y) in a.tprfs.iter().zip(&b.tprfs) {
            prop_assert_eq!(x.terms.scale(&c), y.terms.clone());
        }
        prop_assert_eq!(a.ledger.in_flight * c, b.ledger.in_flight);
    }

    /// Delaying the pulse by s delays every term by s.
    #[test]
    fn time_shift_invariance(g in world(false), s in prop_oneof![Just(q(1, 3)), Just(q(5, 1)), Just(q(-3, 2))]) {
        let w = build(&g);
        let mut spec = g.spec.clone();
        spec.emitters[0].start_time += s.clone();
        let shifted = spec.build().unwrap();
        let budget = Budget::new().with_max_bounces(8);
        let a = render::<Exact>(&w, &budget).unwrap();
        let b = render::<Exact>(&shifted, &budget).unwrap();
        for (x, y) in a.tprfs.iter().zip(&b.tprfs) {
            prop_assert_eq!(x.terms.shift(&s), y.terms.clone());
        }
    }

    /// The f64 path agrees with the exact one to 1e-12 relative, term by term, and merges
    /// the same times (the same number of terms).
    #[test]
    fn f64_agrees_with_exact(g in world(false), budget in budget_strategy()) {
        let w = build(&g);
        let exact = render::<Exact>(&w, &budget).unwrap();
        let fast = render::<f64>(&w, &budget).unwrap();
        prop_assert_eq!(exact.stop.reason, fast.stop.reason);
        for (x, y) in exact.tprfs.iter().zip(&fast.tprfs) {
            prop_assert_eq!(x.terms.len(), y.terms.len());
            for (a, b) in x.terms.terms().iter().zip(y.terms.terms()) {
                prop_assert_eq!(a.bounces, b.bounces);
                // Times are exact in both modes, so they agree exactly.
                prop_assert_eq!(&a.time, &b.time);
                let wa = a.weight.to_f64();
                prop_assert!((wa - b.weight).abs() <= 1e-12 * wa.abs());
            }
        }
        let imbalance = fast.ledger.imbalance().abs();
        prop_assert!(imbalance <= 1e-12 * fast.ledger.emitted);
    }

    /// The truncated train's total grows with the bounce limit, never exceeds the steady
    /// state, and the gap is at most s_max · in_flight · ρ / (1 − ρ): every future reading
    /// comes from the energy in flight, which loses a factor ρ per scattering.
    #[test]
    fn truncated_totals_approach_the_steady_state(g in world(false)) {
        let w = build(&g);
        let Ok(steady) = steady_state(&w) else {
            // A lossless cavity: (Id − G) is singular; nothing to compare.
            prop_assert!(rho(&w).is_one());
            return Ok(());
        };
        let rho = rho(&w);
        let mut previous: Vec<Exact> = vec![Exact::zero(); w.observers().len()];
        for k in [0u32, 1, 2, 4, 8, 16] {
            let r = render::<Exact>(&w, &Budget::new().with_max_bounces(k)).unwrap();
            for (i, tprf) in r.tprfs.iter().enumerate() {
                let total = tprf.terms.total_weight();
                let whole = &steady.observers[i].1;
                prop_assert!(total >= previous[i]);
                prop_assert!(total <= *whole, "{} > steady {}", total, whole);
                if rho < Exact::one() {
                    let o = &w.observers()[i];
                    let s_max = o.from_left.clone().max(o.from_right.clone());
                    let bound = s_max * r.ledger.in_flight.clone() * rho.clone() / (Exact::one() - rho.clone());
                    prop_assert!(whole.clone() - total.clone() <= bound);
                }
                previous[i] = total;
            }
        }
    }

    /// Merged propagation equals the unmerged path-by-path sum exactly.
    #[test]
    fn merged_equals_unmerged(g in world(false), k in 0u32..=7) {
        let w = build(&g);
        let merged = render::<Exact>(&w, &Budget::new().with_max_bounces(k)).unwrap();
        let naive = unmerged_render::<Exact>(&w, k, 1_000_000);
        prop_assert!(!naive.truncated);
        for (x, y) in merged.tprfs.iter().zip(&naive.trains) {
            prop_assert_eq!(&x.terms, y);
        }
        prop_assert!(merged.stop.events <= naive.events);
    }
}
