//! Bounce layers of the closed form (issue 11): the seed's two walls against the
//! hand-derived layers of REFERENCE.md §2, and generated worlds against the event engine's
//! bounce-layered trains; the exact missing energy a 1D render report states.

mod common;

use common::{build, q, world};
use num_traits::{Signed, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use tprf::io::RenderReport;
use tprf::line::closed_form::{ClosedForm, ClosedFormError, ClosedFormOptions};
use tprf::line::{render, steady_state, Emitter, Interface, Observer, World, WorldSpec};
use tprf::{Budget, Exact, ImpulseTrain, StopReason};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/closed_form_layers.txt",
        ))),
        ..ProptestConfig::default()
    }
}

fn closed(world: &World) -> ClosedForm {
    ClosedForm::new(world, &ClosedFormOptions::default()).expect("within the degree limit")
}

/// The seed's two walls at ±w (R = 1/2, T = 0), a pulse of energy e each way from 0, one
/// observer at o reading right-going light and one reading left-going light.
fn two_walls(w: &Exact, o: &Exact, e: &Exact) -> World {
    WorldSpec::new("two walls")
        .interface(Interface::partial(-w.clone(), q(1, 2), q(0, 1)))
        .interface(Interface::partial(w.clone(), q(1, 2), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), e.clone(), e.clone()))
        .observer(Observer::new("right-going", o.clone(), q(1, 1), q(0, 1)))
        .observer(Observer::new("left-going", o.clone(), q(0, 1), q(1, 1)))
        .build()
        .unwrap()
}

#[test]
fn seed_two_walls_layers_by_hand() {
    // By hand (REFERENCE.md §2), right-going light at o: the pulse sent right passes o at
    // t = o (k = 0, if o > 0); the pulse sent left meets the left wall at t = w and passes o
    // at w + (w + o) = o + 2w (k = 1); the pulse sent right meets the right wall at w, the
    // left wall at 3w and passes o at o + 4w (k = 2); each further wall adds 2w. So layer k
    // is e·2⁻ᵏ δ(t − o − 2kw) for k ≥ k0 (k0 = 0 if o > 0, else 1: no direct right-going
    // light left of the emitter) and empty below; left-going light is the mirror image
    // (o → −o). Everything beyond K walls: Σ_{k>K} e 2⁻ᵏ = e 2⁻ᴷ.
    let cases = [
        (q(1, 1), q(1, 2), q(1, 1)),
        (q(1, 1), q(-1, 2), q(1, 1)),
        (q(3, 2), q(-1, 1), q(1, 5)),
        (q(5, 1), q(2, 1), q(2, 1)),
    ];
    for (w, o, e) in cases {
        let cf = closed(&two_walls(&w, &o, &e));
        let layers = cf.bounce_layers(5).unwrap();
        for (obs, sign) in layers.iter().zip([1i64, -1]) {
            let o = o.clone() * q(sign, 1);
            let k0 = if o.is_positive() { 0 } else { 1 };
            assert_eq!(obs.layers().len(), 6);
            for (k, layer) in obs.layers().iter().enumerate() {
                assert_eq!(layer.bounces as usize, k);
                let expected = if k < k0 {
                    ImpulseTrain::empty()
                } else {
                    let weight = e.clone() * q(1, 1 << k);
                    ImpulseTrain::from_pairs(vec![(
                        o.clone() + q(2 * k as i64, 1) * w.clone(),
                        weight,
                    )])
                };
                assert_eq!(layer.train(), expected, "{} k = {k}", obs.observer());
                assert_eq!(layer.energy(), expected.total_weight());
            }
            let beyond = obs.beyond();
            assert_eq!(beyond.steady(), Some(e.clone() * q(1, 32)));
            // Its first term is layer 6: e/64 at o + 12w, then ratio 1/2 per 2w.
            let (train, complete) = beyond.train(&(o.clone() + q(14, 1) * w.clone()), 1000);
            assert!(complete);
            let expected = ImpulseTrain::from_pairs(vec![
                (o.clone() + q(12, 1) * w.clone(), e.clone() * q(1, 64)),
                (o.clone() + q(14, 1) * w.clone(), e.clone() * q(1, 128)),
            ]);
            assert_eq!(train, expected);
            assert_eq!(beyond.denominator(), cf.transfers()[0].denominator());
        }
    }
}

#[test]
fn layers_have_a_degree_limit() {
    let cf = ClosedForm::new(
        &two_walls(&q(1, 1), &q(1, 2), &q(1, 1)),
        &ClosedFormOptions::default().with_max_degree(100),
    )
    .unwrap();
    // The longest crossing is 4 quanta (2 units at q = 1/2): 26 layers need 104 > 100.
    assert!(cf.bounce_layers(25).is_ok());
    let err = cf.bounce_layers(26).unwrap_err();
    assert!(matches!(
        err,
        ClosedFormError::DegreeLimit { limit: 100, .. }
    ));
    assert!(err.to_string().contains("bounce layer 26"), "{err}");
}

/// Terms with more than `k` bounces of a layered train, merged by time.
fn above(train: &tprf::LayeredTrain<Exact, Exact>, k: u32) -> ImpulseTrain<Exact> {
    ImpulseTrain::from_pairs(
        train
            .terms()
            .iter()
            .filter(|t| t.bounces > k)
            .map(|t| (t.time.clone(), t.weight.clone()))
            .collect::<Vec<_>>(),
    )
}

proptest! {
    #![proptest_config(config(48))]

    /// Layers 0..=K equal the event engine's bounce layers (rendered with max_bounces = K,
    /// no horizon, so complete), exactly; the remainder's recurrence equals the engine's
    /// terms with more than K bounces up to a horizon; and the layer energies plus the
    /// remainder's total are the steady state.
    #[test]
    fn layers_equal_the_engine(g in world(false), k in 0u32..=4) {
        let w = build(&g);
        let cf = closed(&w);
        let layers = cf.bounce_layers(k).unwrap();
        let limited = render::<Exact>(&w, &Budget::new().with_max_bounces(k).with_max_events(u64::MAX)).unwrap();
        prop_assert!(matches!(limited.stop.reason, StopReason::BounceLimit | StopReason::Exhausted), "{:?}", limited.stop);
        let h = q(15, 1);
        let full = render::<Exact>(&w, &Budget::new().with_horizon(h.clone()).with_max_events(u64::MAX)).unwrap();
        let steady = steady_state(&w).ok();
        for (i, obs) in layers.iter().enumerate() {
            prop_assert_eq!(obs.observer(), limited.tprfs[i].observer.as_str());
            for layer in obs.layers() {
                prop_assert_eq!(layer.train(), limited.tprfs[i].terms.layer(layer.bounces), "k = {}", layer.bounces);
            }
            let (train, complete) = obs.beyond().train(&h, u64::MAX);
            prop_assert!(complete);
            prop_assert_eq!(train, above(&full.tprfs[i].terms, k));
            if let Some(s) = &steady {
                let energies = obs.layers().iter().fold(Exact::zero(), |a, l| a + l.energy());
                prop_assert_eq!(Some(s.observers[i].1.clone() - energies), obs.beyond().steady());
            }
        }
    }
}

/// The report of an exact render with the closed form's missing energies.
fn report(w: &World, budget: &Budget) -> RenderReport {
    let r = render::<Exact>(w, budget).unwrap();
    let s = steady_state(w).ok();
    let report = RenderReport::new(w.name(), budget, &r, s.as_ref()).unwrap();
    report.with_closed_form(w, budget)
}

#[test]
fn seed_report_states_the_exact_missing_energy() {
    // w = 1, o = 1/2, e = 1, horizon 9: right-going terms at 1/2 + 2k, k ≤ 4, are in; the
    // rest, Σ_{k≥5} 2⁻ᵏ = 1/16, arrives later. Left-going at 1/2 (mirror o = −1/2): terms
    // 2⁻ᵏ at −1/2 + 2k for k ≥ 1: k ≤ 4 are in, 1/16 again after 9.
    let w = two_walls(&q(1, 1), &q(1, 2), &q(1, 1));
    let budget = Budget::new().with_horizon(q(9, 1));
    let rep = report(&w, &budget);
    for o in &rep.observers {
        let after = o.after_horizon.as_ref().expect("stated");
        assert_eq!(after.value::<Exact>("after").unwrap(), q(1, 16));
        assert!(o.beyond_bounce_limit.is_none());
    }
    // With a bounce limit of 2 as well: right-going, layers 3 and 4 (1/8 + 1/16 = 3/16)
    // arrive by t = 9 but are beyond the limit; left-going, layers 3, 4 (3/16) likewise.
    let budget = Budget::new().with_horizon(q(9, 1)).with_max_bounces(2);
    let rep = report(&w, &budget);
    for o in &rep.observers {
        let beyond = o.beyond_bounce_limit.as_ref().expect("stated");
        assert_eq!(beyond.value::<Exact>("beyond").unwrap(), q(3, 16));
    }
    // The reader round-trips the report with the new fields.
    let text = rep.to_json();
    let back = RenderReport::from_json(&text).unwrap();
    assert_eq!(back, rep);
    assert!(text.contains("\"after_horizon\""), "{text}");
}

proptest! {
    #![proptest_config(config(32))]

    /// In an exact render stopped by its horizon or bounce limit (complete up to the
    /// horizon), the train, the energy after the horizon and the energy beyond the bounce
    /// limit by the horizon add up to the steady state exactly; the report round-trips.
    #[test]
    fn missing_energy_adds_up(g in world(false), k in prop_oneof![Just(None), Just(Some(1u32)), Just(Some(3))], h in prop_oneof![Just(q(5, 1)), Just(q(25, 2))]) {
        let w = build(&g);
        let Ok(s) = steady_state(&w) else { return Ok(()) };
        let mut budget = Budget::new().with_horizon(h).with_max_events(u64::MAX);
        if let Some(k) = k {
            budget = budget.with_max_bounces(k);
        }
        let rep = report(&w, &budget);
        for (o, (_, total)) in rep.observers.iter().zip(&s.observers) {
            let mut sum = o.total.value::<Exact>("total").unwrap();
            sum += o.after_horizon.as_ref().unwrap().value::<Exact>("after").unwrap();
            match (&o.beyond_bounce_limit, k) {
                (Some(b), Some(_)) => sum += b.value::<Exact>("beyond").unwrap(),
                (None, None) => {}
                (b, k) => prop_assert!(false, "beyond {:?} with bounce limit {:?}", b, k),
            }
            prop_assert_eq!(&sum, total, "{}", o.observer);
            prop_assert!(o.steady_total.is_some());
        }
        let back = RenderReport::from_json(&rep.to_json()).unwrap();
        prop_assert_eq!(back, rep);
    }
}
