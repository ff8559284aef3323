//! Properties of the transport over generated worlds: conservation, geometric decay,
//! causality, reciprocity, linearity, time-shift invariance, exact-vs-f64 agreement,
//! convergence to the steady state, and agreement with the unmerged path-by-path walk.

use num_traits::{One, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
mod common;

use common::{build, q, rho, world};
use tprf::line::steady::steady_state_dense;
use tprf::line::{render, steady_state, unmerged_render, Emitter, Observer};
use tprf::{Budget, Exact, Scalar, StopReason};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/properties.txt",
        ))),
        ..ProptestConfig::default()
    }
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

    /// The banded steady-state solve equals the dense elimination of the whole system
    /// (an independent reference), and its ledger balances exactly.
    #[test]
    fn banded_steady_state_equals_the_dense_reference(g in world(false)) {
        let w = build(&g);
        match (steady_state(&w), steady_state_dense(&w)) {
            (Ok(a), Ok(b)) => {
                prop_assert_eq!(&a, &b);
                prop_assert_eq!(a.ledger.emitted.clone(), a.ledger.absorbed() + a.ledger.escaped());
            }
            (Err(_), Err(_)) => prop_assert!(rho(&w).is_one()),
            (a, b) => prop_assert!(false, "banded {:?} but dense {:?}", a.is_ok(), b.is_ok()),
        }
    }

    /// Terms before `complete_until` are final: a run with a larger horizon and no energy
    /// threshold (the same bounce limit) has exactly the same terms before that time. When
    /// the run says `exhausted` (or `bounce_limit`, `complete_until` = None) its train is the
    /// whole train: the horizon-2H run adds nothing.
    #[test]
    fn terms_before_complete_until_are_final(g in world(false), budget in budget_strategy()) {
        let w = build(&g);
        let r = render::<Exact>(&w, &budget).unwrap();
        let mut reference = Budget::new();
        reference.max_bounces = budget.max_bounces;
        reference.horizon = budget.horizon.as_ref().map(|h| h.clone() * q(2, 1));
        let z = render::<Exact>(&w, &reference).unwrap();
        for (a, b) in r.tprfs.iter().zip(&z.tprfs) {
            match &r.stop.complete_until {
                None => prop_assert_eq!(&a.terms, &b.terms, "stop {:?}", r.stop.reason),
                Some(c) => {
                    let before = |t: &&tprf::LayeredImpulse<Exact>| t.time < *c;
                    let x: Vec<_> = a.terms.terms().iter().filter(before).collect();
                    let y: Vec<_> = b.terms.terms().iter().filter(before).collect();
                    prop_assert_eq!(x, y, "stop {:?} at {}", r.stop.reason, c);
                }
            }
        }
        if r.stop.reason == StopReason::Exhausted {
            prop_assert!(r.ledger.in_flight.is_zero());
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
