//! Moving interfaces: exact meeting times, Doppler factors and the work term of the ledger,
//! against hand derivations and (with β = 0) the static engine.

use num_traits::{One, Signed, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use tprf::line::motion::{render_motion, MotionError, MotionWorld, MotionWorldSpec};
use tprf::line::{render, Coefficients, Emitter, Interface, Medium, Observer, WorldSpec};
use tprf::scalar::ratio;
use tprf::transport::Element;
use tprf::{Budget, Exact, StopReason};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// A boundary at −1, a perfect mirror at 1 moving at β, a pulse at 0 sent right, an observer
/// at 1/2 reading left-travelling light.
fn single_mirror(beta: Exact) -> MotionWorld {
    let spec = WorldSpec::new("single mirror")
        .interface(Interface::boundary(q(-1, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)));
    MotionWorld::new(spec, vec![q(0, 1), beta])
        .unwrap()
        .with_emitted_wavelength(q(500, 1))
}

#[test]
fn a_single_receding_mirror() {
    // β = 1/3. Meeting: (m0 − x0 + t0)/(1 − β) = 1/(2/3) = 3/2 at x = 1 + 1/3·3/2 = 3/2.
    // The echo reaches 1/2 after another unit: t = 5/2. D = (1 − 1/3)/(1 + 1/3) = 1/2:
    // energy 1/2, wavelength 500/D = 1000 nm. The light did work 1/2 on the mirror.
    // The echo leaves at the boundary at −1 at t = 3/2 + 5/2 = 4.
    let r = render_motion::<Exact>(&single_mirror(q(1, 3)), &Budget::new()).unwrap();
    assert_eq!(r.doppler[0].len(), 1);
    let term = &r.doppler[0][0];
    assert_eq!(term.time, q(5, 2));
    assert_eq!(term.doppler, q(1, 2));
    assert_eq!(term.weight, q(1, 2));
    assert_eq!(term.bounces, 1);
    assert_eq!(
        term.wavelength(r.emitted_wavelength.as_ref().unwrap()),
        q(1000, 1)
    );
    let l = &r.render.ledger;
    assert_eq!(l.work(), q(-1, 2));
    assert_eq!(l.escaped_by(Element::Interface(0)), q(1, 2));
    assert!(l.imbalance().is_zero());
    assert_eq!(r.render.stop.reason, StopReason::Exhausted);
}

#[test]
fn a_single_approaching_mirror_and_its_crossing() {
    // β = −1/3: meeting at 1/(1 + 1/3) = 3/4 at x = 1 − 1/4 = 3/4; echo at 1/2 at t = 1;
    // D = (1 + 1/3)/(1 − 1/3) = 2: energy 2, wavelength 250 nm, work +1.
    // The mirror itself reaches the observer at 1/2 at t = (1 − 1/2)/(1/3) = 3/2, so the
    // horizon must come before; with H = 5/4 the echo (at −1 at t = 3/4 + 7/4 = 5/2) is
    // still in flight: 1 + 1 = 0 + 0 + 2.
    let world = single_mirror(q(-1, 3));
    let r = render_motion::<Exact>(&world, &Budget::new().with_horizon(q(5, 4))).unwrap();
    let term = &r.doppler[0][0];
    assert_eq!(
        (term.time.clone(), term.doppler.clone(), term.weight.clone()),
        (q(1, 1), q(2, 1), q(2, 1))
    );
    assert_eq!(term.wavelength(&q(500, 1)), q(250, 1));
    assert_eq!(r.render.ledger.work(), q(1, 1));
    assert_eq!(r.render.ledger.in_flight, q(2, 1));
    assert!(r.render.ledger.imbalance().is_zero());
    for budget in [Budget::new(), Budget::new().with_horizon(q(2, 1))] {
        let err = render_motion::<Exact>(&world, &budget).unwrap_err();
        assert!(matches!(err, MotionError::Crossing { .. }), "{err}");
        let text = err.to_string();
        assert!(
            text.starts_with("observers[0] and interfaces[1] would meet at t = 3/2"),
            "{text}"
        );
    }
}

/// Vacuum from −1 (light leaves there) to a front interface at 0 (R = T = 1/2) and a
/// perfect back mirror at 1 receding at 1/10; a pulse at −1/2 sent right, an observer at
/// −1/4 reading left-travelling light.
fn cavity() -> MotionWorld {
    let spec = WorldSpec::new("cavity")
        .interface(Interface::virtual_at(q(-1, 1)))
        .interface(Interface::partial(q(0, 1), q(1, 2), q(1, 2)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(-1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(-1, 4), q(0, 1), q(1, 1)));
    MotionWorld::new(spec, vec![q(0, 1), q(0, 1), q(1, 10)]).unwrap()
}

#[test]
fn a_cavity_with_one_moving_wall_follows_the_round_trip_recurrence() {
    // Hand derivation. Light leaving the front (x = 0) at s meets the mirror (1 + βt) at
    // m = (1 + s)/(1 − β), at x = 1 + βm, and is back at the front at r = m + 1 + βm =
    // 1 + (1 + β)m. The first entry is at s₁ = 1/2 and each return starts the next trip:
    // s_{k+1} = r_k. With β = 1/10: m₁ = (3/2)(10/9) = 5/3, r₁ = 1 + (11/10)(5/3) = 17/6;
    // m₂ = (23/6)(10/9) = 115/27, r₂ = 1 + (11/10)(115/27) = 307/54.
    // The observer sees the front reflection (1/2 at 3/4) and then the k-th return at
    // r_k + 1/4 with weight T·(R·D)^(k−1)·D·T = D^k/2^(k+1), Doppler D^k, D = 9/11, after
    // 2k + 1 scatterings. Each mirror hit of energy e does work e·(D − 1).
    let beta = q(1, 10);
    let d = (Exact::one() - beta.clone()) / (Exact::one() + beta.clone());
    assert_eq!(d, q(9, 11));
    let horizon = q(40, 1);
    let r =
        render_motion::<Exact>(&cavity(), &Budget::new().with_horizon(horizon.clone())).unwrap();
    let terms = &r.doppler[0];
    assert_eq!(
        (
            terms[0].time.clone(),
            terms[0].weight.clone(),
            terms[0].doppler.clone()
        ),
        (q(3, 4), q(1, 2), q(1, 1))
    );
    assert_eq!(terms[1].time, q(17, 6) + q(1, 4));
    assert_eq!(terms[2].time, q(307, 54) + q(1, 4));
    let mut s = q(1, 2);
    let mut k = 0u32;
    let mut work = Exact::zero();
    let mut escaped = q(1, 2); // the front reflection
    let mut hit = q(1, 2); // energy arriving at the mirror on this trip
    loop {
        let m = (Exact::one() + s.clone()) / (Exact::one() - beta.clone());
        if m > horizon {
            break;
        }
        work += hit.clone() * (d.clone() - Exact::one());
        let back = Exact::one() + (Exact::one() + beta.clone()) * m;
        if back > horizon {
            break;
        }
        k += 1;
        let term = &terms[k as usize];
        let dk = (0..k).fold(Exact::one(), |acc, _| acc * d.clone());
        let two = Exact::from_integer(2.into());
        let weight = dk.clone() / (0..=k).fold(Exact::one(), |acc, _| acc * two.clone());
        assert_eq!(term.time, back.clone() + q(1, 4), "return {k}");
        assert_eq!(term.weight, weight, "return {k}");
        assert_eq!(term.doppler, dk, "return {k}");
        assert_eq!(term.bounces, 2 * k + 1, "return {k}");
        escaped += hit.clone() * d.clone() * q(1, 2);
        hit = hit * d.clone() * q(1, 2);
        s = back;
    }
    assert!(k >= 5, "{k} returns before the horizon");
    assert_eq!(terms.len(), k as usize + 1);
    let l = &r.render.ledger;
    assert_eq!(l.work(), work);
    assert_eq!(l.escaped(), escaped);
    assert!(
        l.imbalance().is_zero(),
        "emitted + work = absorbed + escaped + in flight"
    );
    // The merged train of the shared render holds the same terms.
    let train = r.render.tprfs[0].terms.train();
    assert_eq!(train.len(), terms.len());
    assert_eq!(train.terms()[3].weight, terms[3].weight);
}

#[test]
fn bad_motion_input_gets_clear_errors() {
    let spec = WorldSpec::new("two walls")
        .interface(Interface::partial(q(0, 1), q(1, 2), q(0, 1)))
        .interface(Interface::partial(q(2, 1), q(1, 2), q(0, 1)))
        .emitter(Emitter::new(q(1, 1), q(1, 1), q(1, 1)));
    for beta in [q(1, 1), q(-3, 2)] {
        let err = MotionWorld::new(spec.clone(), vec![q(0, 1), beta]).unwrap_err();
        assert!(matches!(err, MotionError::FasterThanLight { .. }), "{err}");
        assert!(
            err.to_string().starts_with("velocities[1]: velocity"),
            "{err}"
        );
    }
    let err = MotionWorld::new(spec.clone(), vec![q(0, 1)]).unwrap_err();
    assert!(matches!(err, MotionError::VelocityCount { .. }), "{err}");
    // Two interfaces closing at 1/2 + 1/4 on a gap of 3 meet at t = 4.
    let three = WorldSpec::new("closing")
        .interface(Interface::boundary(q(-1, 1)))
        .interface(Interface::partial(q(10, 1), q(1, 2), q(1, 2)))
        .interface(Interface::partial(q(13, 1), q(1, 2), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), q(0, 1), q(1, 1)));
    let w = MotionWorld::new(three, vec![q(0, 1), q(1, 2), q(-1, 4)]).unwrap();
    let err = render_motion::<Exact>(&w, &Budget::new().with_horizon(q(5, 1))).unwrap_err();
    assert_eq!(
        err.to_string(),
        "interfaces[1] and interfaces[2] would meet at t = 4, before the horizon 5; moving interfaces must not cross each other, an emitter or an observer"
    );
    assert!(render_motion::<Exact>(&w, &Budget::new().with_horizon(q(7, 2))).is_ok());
    // A moving interface next to glass.
    let glass = WorldSpec::new("glass")
        .interface(Interface::partial(q(0, 1), q(1, 2), q(1, 2)))
        .interface(Interface::fresnel(q(1, 1)))
        .interface(Interface::boundary(q(2, 1)))
        .medium(Medium::vacuum())
        .medium(Medium::with_index(q(3, 2)))
        .emitter(Emitter::new(q(1, 2), q(1, 1), q(1, 1)));
    let err = MotionWorld::new(glass, vec![q(0, 1), q(1, 10), q(0, 1)]).unwrap_err();
    assert!(
        matches!(err, MotionError::MovingNextToMedium { .. }),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("interfaces[1] moves (β = 1/10) but media[1] is not vacuum"),
        "{err}"
    );
    // JSON.
    let json = r#"{"world": {"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}}],
        "emitters": [{"position": "1/2", "to_right": 1}]}, "velocities": [0, "1"]}"#;
    let spec: MotionWorldSpec = serde_json::from_str(json).unwrap();
    let err = MotionWorld::from_spec(spec).unwrap_err();
    assert!(err.to_string().contains("|β| ≥ 1"), "{err}");
    assert!(
        serde_json::from_str::<MotionWorldSpec>(&json.replace("velocities", "speeds")).is_err()
    );
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/motion.txt",
        ))),
        ..ProptestConfig::default()
    }
}

fn coefficients() -> impl Strategy<Value = Coefficients> {
    (0i64..=8)
        .prop_flat_map(|r| (Just(r), 0i64..=(8 - r)))
        .prop_map(|(r, t)| Coefficients::new(q(r, 8), q(t, 8)))
}

fn interface(x: Exact) -> impl Strategy<Value = Interface> {
    let (a, b, c, d) = (x.clone(), x.clone(), x.clone(), x);
    prop_oneof![
        3 => coefficients().prop_map(move |c| Interface::partial(a.clone(), c.reflectance, c.transmittance)),
        1 => (coefficients(), coefficients()).prop_map(move |(l, r)| Interface::asymmetric(b.clone(), l, r)),
        1 => Just(Interface::fresnel(c)),
        1 => Just(Interface::virtual_at(d.clone())),
        1 => Just(Interface::boundary(d)),
    ]
}

/// A static world: interfaces at 0, 1, 2, … (2–5 of them), media with indices and
/// absorption inside, clear end media holding the emitter and the observers.
fn static_world() -> impl Strategy<Value = WorldSpec> {
    (2usize..=5).prop_flat_map(|n| {
        let interfaces: Vec<_> = (0..n).map(|i| interface(q(i as i64, 1))).collect();
        (
            interfaces,
            prop::collection::vec(
                (
                    prop_oneof![Just(q(1, 1)), Just(q(3, 2)), Just(q(2, 1))],
                    prop_oneof![Just(q(1, 1)), Just(q(1, 2)), Just(q(9, 10))],
                ),
                n - 1,
            ),
            prop_oneof![Just(q(0, 1)), Just(q(1, 3))],
        )
            .prop_map(move |(interfaces, media, start)| {
                let mut spec = WorldSpec::new("generated");
                spec.interfaces = interfaces;
                spec.media = media
                    .into_iter()
                    .enumerate()
                    .map(|(j, (index, a))| Medium {
                        index,
                        transmittance: if j == 0 || j == n - 2 { q(1, 1) } else { a },
                    })
                    .collect();
                let mut e = Emitter::new(q(1, 4), q(1, 2), q(1, 1));
                e.start_time = start;
                spec.emitters = vec![e];
                spec.observers = vec![
                    Observer::new("near", q(3, 4), q(1, 1), q(1, 2)),
                    Observer::new("far", q(n as i64 - 1, 1) - q(1, 2), q(1, 1), q(1, 1)),
                ];
                spec
            })
    })
}

fn velocity() -> impl Strategy<Value = Exact> {
    prop_oneof![2 => Just(q(0, 1)), 1 => Just(q(1, 10)), 1 => Just(q(-1, 10)), 1 => Just(q(1, 8)), 1 => Just(q(-1, 8)), 1 => Just(q(1, 7))]
}

/// A vacuum world with interfaces at 0, 2, 4, (6) moving at |β| ≤ 1/7, a pulse at 1 and
/// observers at 3 (and 5): no crossing before t = 6 (the nearest fixed point is 1 away,
/// so a crossing takes at least 7; two interfaces 2 apart closing at most at 1/8 + 1/7 take
/// more than 7).
fn moving_world() -> impl Strategy<Value = (WorldSpec, Vec<Exact>)> {
    (3usize..=4).prop_flat_map(|n| {
        let interfaces: Vec<_> = (0..n).map(|i| interface(q(2 * i as i64, 1))).collect();
        (interfaces, prop::collection::vec(velocity(), n)).prop_map(move |(interfaces, v)| {
            let mut spec = WorldSpec::new("moving");
            spec.interfaces = interfaces;
            spec.emitters = vec![Emitter::new(q(1, 1), q(1, 2), q(1, 1))];
            spec.observers = vec![Observer::new("a", q(3, 1), q(1, 1), q(1, 1))];
            if n == 4 {
                spec.observers
                    .push(Observer::new("b", q(5, 1), q(1, 1), q(1, 2)));
            }
            (spec, v)
        })
    })
}

fn budget() -> impl Strategy<Value = Budget> {
    prop_oneof![
        Just(Budget::new().with_horizon(q(6, 1))),
        Just(Budget::new().with_horizon(q(6, 1)).with_max_bounces(3)),
        Just(Budget::new().with_max_bounces(5)),
        Just(Budget::new().with_horizon(q(17, 2)).with_max_bounces(7)),
    ]
}

proptest! {
    #![proptest_config(config(48))]

    /// With every β = 0 the event engine gives the static engine's trains, ledger and stop.
    #[test]
    fn zero_velocity_equals_the_static_engine(spec in static_world(), budget in budget()) {
        let world = spec.clone().build().unwrap();
        let n = spec.interfaces.len();
        let moving = MotionWorld::new(spec, vec![q(0, 1); n]).unwrap();
        let a = render::<Exact>(&world, &budget).unwrap();
        let b = render_motion::<Exact>(&moving, &budget).unwrap();
        prop_assert_eq!(&a.tprfs, &b.render.tprfs);
        prop_assert_eq!(&a.ledger, &b.render.ledger);
        prop_assert_eq!(a.stop.reason, b.render.stop.reason);
        prop_assert_eq!(&a.stop.complete_until, &b.render.stop.complete_until);
        prop_assert_eq!(a.stop.events, b.render.stop.events);
        for terms in &b.doppler {
            prop_assert!(terms.iter().all(|t| t.doppler.is_one()));
        }
    }

    /// Causality (nothing reaches an observer before light could: |o − e| after the pulse)
    /// and the exact ledger with work, over moving worlds.
    #[test]
    fn moving_worlds_are_causal_and_balance_with_work((spec, v) in moving_world()) {
        let e = spec.emitters[0].clone();
        let world = MotionWorld::new(spec.clone(), v.clone()).unwrap();
        let budget = Budget::new().with_horizon(q(6, 1)).with_max_bounces(12);
        let r = render_motion::<Exact>(&world, &budget).unwrap();
        for (o, terms) in spec.observers.iter().zip(&r.doppler) {
            let earliest = e.start_time.clone() + (o.position.clone() - e.position.clone()).abs();
            for t in terms {
                prop_assert!(t.time >= earliest, "{} < {}", t.time, earliest);
                prop_assert!(t.time <= q(6, 1));
                prop_assert!(t.doppler > Exact::zero());
            }
        }
        let l = &r.render.ledger;
        prop_assert!(l.imbalance().is_zero(), "imbalance {}", l.imbalance());
        prop_assert!(l.in_flight >= Exact::zero());
        prop_assert!(l.absorbed_by_elements_nonnegative());
    }
}

trait NonNegative {
    fn absorbed_by_elements_nonnegative(&self) -> bool;
}

impl NonNegative for tprf::EnergyLedger<Exact> {
    fn absorbed_by_elements_nonnegative(&self) -> bool {
        self.absorbed
            .iter()
            .chain(&self.escaped)
            .all(|a| a.energy >= Exact::zero())
    }
}

/// The motion engine polls the budget's interrupt every `Interrupt::EVERY` events (the CLI's
/// progress bar, Ctrl-C), as the static engine does. A lossless cavity (mirrors R = 1 at 0
/// and 1, both at rest) never ends by itself: with 10,000 events the polls fall at 0, 4096
/// and 8192 events (the event limit is checked first, so 10,000 is not polled): 3 polls. An
/// interrupt that always asks stops before the first event, with the pulse still in flight.
#[test]
fn the_motion_engine_polls_the_interrupt() {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;
    use tprf::transport::Interrupt;
    let spec = WorldSpec::new("lossless cavity")
        .interface(Interface::partial(q(0, 1), q(1, 1), q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 4), q(0, 1), q(1, 1)));
    let world = MotionWorld::new(spec, vec![q(0, 1), q(0, 1)]).unwrap();
    let polls = Arc::new(AtomicU64::new(0));
    let counter = polls.clone();
    let budget = Budget::new()
        .with_max_events(10_000)
        .with_interrupt(Interrupt::new(move || {
            counter.fetch_add(1, Ordering::Relaxed);
            false
        }));
    let r = render_motion::<Exact>(&world, &budget).unwrap();
    assert_eq!(r.render.stop.reason, StopReason::EventLimit);
    assert_eq!(r.render.stop.events, 10_000);
    assert_eq!(polls.load(Ordering::Relaxed), 3);
    let stopped = render_motion::<Exact>(
        &world,
        &Budget::new().with_interrupt(Interrupt::new(|| true)),
    )
    .unwrap();
    assert_eq!(stopped.render.stop.reason, StopReason::Interrupted);
    assert_eq!(stopped.render.stop.events, 0);
    assert_eq!(stopped.render.ledger.in_flight, q(1, 1));
    assert!(stopped.render.ledger.imbalance().is_zero());
}
