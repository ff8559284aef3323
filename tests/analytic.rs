//! Analytic worlds: a table of {world, description, hand-derived exact train}, run through
//! every solver that applies (merged propagation in exact mode, unmerged path-by-path
//! propagation, and the steady state), asserted with exact equality.

use num_traits::{One, Zero};
use tprf::line::{
    render, steady_state, unmerged_render, Emitter, Interface, Medium, Observer, World, WorldSpec,
};
use tprf::scalar::ratio;
use tprf::{Budget, Exact, LayeredTrain, StopReason};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

fn pow(x: &Exact, k: u32) -> Exact {
    (0..k).fold(Exact::one(), |acc, _| acc * x.clone())
}

/// One row of the table.
struct Case {
    name: &'static str,
    description: &'static str,
    world: World,
    budget: Budget,
    /// The hand-derived layered train of each observer: (time, bounces, weight).
    expected: Vec<Vec<(Exact, u32, Exact)>>,
    /// The hand-derived steady-state total of each observer (the infinite series).
    steady: Vec<Exact>,
}

/// The seed's two-wall world, generalised: walls at ±w with R = 1/2, T = 0, a pulse of
/// energy e to each side at 0, an observer at o reading right-travelling light.
fn two_walls(w: Exact, o: Exact, e: Exact) -> World {
    WorldSpec::new("two walls")
        .interface(Interface::partial(-w.clone(), q(1, 2), q(0, 1)))
        .interface(Interface::partial(w, q(1, 2), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), e.clone(), e))
        .observer(Observer::new("o", o, q(1, 1), q(0, 1)))
        .build()
        .unwrap()
}

/// REFERENCE.md §2: TPRF(t) = Σ_{k ≥ k0} e·2^(−k)·δ(t − o − 2kw), k0 = 0 if o > 0 else 1.
/// Each term has been reflected k times, so its bounce count is k. Every wall hit absorbs
/// half of what arrives, and nothing escapes.
fn two_walls_case(w: Exact, o: Exact, e: Exact, terms: u32) -> Case {
    let k0 = if o > Exact::zero() { 0 } else { 1 };
    let last = k0 + terms - 1;
    let expected = (k0..=last)
        .map(|k| {
            (
                o.clone() + q(2 * k as i64, 1) * w.clone(),
                k,
                e.clone() * pow(&q(1, 2), k),
            )
        })
        .collect();
    // Horizon: just after the last expected term, before the next one (2w later).
    let horizon = o.clone() + q(2 * last as i64, 1) * w.clone() + w.clone();
    // Σ_{k ≥ k0} e 2^(−k) = 2e (k0 = 0) or e (k0 = 1).
    let steady = if k0 == 0 {
        q(2, 1) * e.clone()
    } else {
        e.clone()
    };
    Case {
        name: "two walls",
        description: "the seed's world (REFERENCE.md §2)",
        world: two_walls(w, o, e),
        budget: Budget::new().with_horizon(horizon),
        expected: vec![expected],
        steady: vec![steady],
    }
}

/// One interface at 0 with R = 1/3, T = 1/2 between virtual ends at ±2; a unit pulse at −1
/// sent right reaches it at t = 1. The reflection (1/3, one bounce) passes −3/2 at
/// 1 + 3/2 = 5/2; the transmission (1/2, one bounce) passes 1 at 1 + 1 = 2.
fn single_interface_case() -> Case {
    let world = WorldSpec::new("single interface")
        .interface(Interface::virtual_at(q(-2, 1)))
        .interface(Interface::partial(q(0, 1), q(1, 3), q(1, 2)))
        .interface(Interface::virtual_at(q(2, 1)))
        .emitter(Emitter::new(q(-1, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("reflected", q(-3, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("transmitted", q(1, 1), q(1, 1), q(0, 1)))
        .build()
        .unwrap();
    Case {
        name: "single interface",
        description: "one partial reflector: one reflected and one transmitted impulse",
        world,
        budget: Budget::new(),
        expected: vec![vec![(q(5, 2), 1, q(1, 3))], vec![(q(2, 1), 1, q(1, 2))]],
        steady: vec![q(1, 3), q(1, 2)],
    }
}

/// Two interfaces (R0 = 1/3, T0 = 1/2 and R1 = 1/4, T1 = 3/4, both side-symmetric) with a
/// layer of index 2 and thickness 1 between them (optical round trip 4), in vacuum between
/// virtual ends at −1 and 2. A unit pulse at −1/2 goes right.
///
/// Reflection, read at −3/4: R0 at 1/2 + 3/4 = 5/4 (one bounce), then for k ≥ 1 the paths
/// T0 · R1 · (R0 R1)^(k−1) · T0, delayed by k round trips: weight T0² R1 (R0 R1)^(k−1) at
/// 5/4 + 4k, with 2k + 1 scatterings. A geometric series.
///
/// Transmission, read at 3/2: T0 (R1 R0)^k T1 at 1/2 + 2 + 1/2 + 4k = 3 + 4k, with 2k + 2
/// scatterings.
///
/// Steady state (REFERENCE.md §3): R = R0 + T0² R1 / (1 − R0 R1), and the transmission
/// T0 T1 / (1 − R0 R1).
fn two_interface_case(terms: u32) -> Case {
    let (r0, t0, r1, t1) = (q(1, 3), q(1, 2), q(1, 4), q(3, 4));
    let world = WorldSpec::new("two-interface stack")
        .interface(Interface::virtual_at(q(-1, 1)))
        .interface(Interface::partial(q(0, 1), r0.clone(), t0.clone()))
        .interface(Interface::partial(q(1, 1), r1.clone(), t1.clone()))
        .interface(Interface::virtual_at(q(2, 1)))
        .medium(Medium::vacuum())
        .medium(Medium::with_index(q(2, 1)))
        .medium(Medium::vacuum())
        .emitter(Emitter::new(q(-1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("reflection", q(-3, 4), q(0, 1), q(1, 1)))
        .observer(Observer::new("transmission", q(3, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap();
    let rr = r0.clone() * r1.clone();
    let mut reflection = vec![(q(5, 4), 1, r0.clone())];
    let mut transmission = Vec::new();
    for k in 1..=terms {
        reflection.push((
            q(5, 4) + q(4 * k as i64, 1),
            2 * k + 1,
            t0.clone() * t0.clone() * r1.clone() * pow(&rr, k - 1),
        ));
    }
    for k in 0..=terms {
        transmission.push((
            q(3, 1) + q(4 * k as i64, 1),
            2 * k + 2,
            t0.clone() * t1.clone() * pow(&rr, k),
        ));
    }
    // Horizon between the last terms kept and the next ones.
    let horizon = q(3, 1) + q(4 * terms as i64, 1) + q(1, 1);
    let one = Exact::one();
    Case {
        name: "two-interface stack",
        description: "a geometric series through a layer of index 2",
        world,
        budget: Budget::new().with_horizon(horizon),
        expected: vec![reflection, transmission],
        steady: vec![
            r0.clone() + t0.clone() * t0.clone() * r1.clone() / (one.clone() - rr.clone()),
            t0 * t1 / (one - rr),
        ],
    }
}

fn cases() -> Vec<Case> {
    vec![
        two_walls_case(q(1, 1), q(1, 2), q(1, 1), 12),
        two_walls_case(q(1, 1), q(-1, 2), q(1, 1), 12),
        two_walls_case(q(3, 1), q(-2, 1), q(5, 7), 9),
        two_walls_case(q(5, 2), q(9, 4), q(2, 1), 9),
        single_interface_case(),
        two_interface_case(8),
    ]
}

#[test]
fn analytic_worlds_match_hand_derived_trains() {
    for case in cases() {
        let r = render::<Exact>(&case.world, &case.budget).unwrap();
        assert_eq!(r.tprfs.len(), case.expected.len(), "{}", case.name);
        for (tprf, expected) in r.tprfs.iter().zip(&case.expected) {
            let expected = LayeredTrain::from_triples(expected.clone());
            assert_eq!(
                tprf.terms, expected,
                "{} ({}): observer {}",
                case.name, case.description, tprf.observer
            );
        }
        assert!(r.ledger.imbalance().is_zero(), "{}: ledger", case.name);
    }
}

#[test]
fn unmerged_paths_give_the_same_trains() {
    for case in cases() {
        // The unmerged walk has no horizon; compare within the bounce count that the
        // hand-derived trains reach, restricted to the same time window.
        let merged = render::<Exact>(&case.world, &case.budget).unwrap();
        let max_b = merged
            .tprfs
            .iter()
            .filter_map(|t| t.terms.max_bounces())
            .max()
            .unwrap();
        let naive = unmerged_render::<Exact>(&case.world, max_b, 10_000_000);
        assert!(!naive.truncated);
        for (tprf, train) in merged.tprfs.iter().zip(&naive.trains) {
            let horizon = case.budget.horizon.clone();
            let kept: Vec<_> = train
                .terms()
                .iter()
                .filter(|t| horizon.as_ref().is_none_or(|h| t.time <= *h))
                .map(|t| (t.time.clone(), t.bounces, t.weight.clone()))
                .collect();
            assert_eq!(
                LayeredTrain::from_triples(kept),
                tprf.terms,
                "{}",
                case.name
            );
        }
    }
}

#[test]
fn steady_states_match_closed_forms() {
    for case in cases() {
        let s = steady_state(&case.world).unwrap();
        let totals: Vec<Exact> = s.observers.iter().map(|(_, x)| x.clone()).collect();
        assert_eq!(totals, case.steady, "{}", case.name);
        // Nothing is in flight in the steady state, and everything emitted is accounted for.
        assert!(s.ledger.imbalance().is_zero(), "{}", case.name);
    }
}

#[test]
fn two_wall_ledger_absorbs_everything() {
    // REFERENCE.md §2: absorbed(t) + in_flight(t) = 2e at every t, nothing escapes, and
    // the steady state absorbs all 2e.
    let e = q(3, 5);
    let world = two_walls(q(1, 1), q(1, 2), e.clone());
    for horizon in [q(0, 1), q(1, 1), q(7, 2), q(20, 1)] {
        let r = render::<Exact>(&world, &Budget::new().with_horizon(horizon)).unwrap();
        assert!(r.ledger.escaped().is_zero());
        assert_eq!(
            r.ledger.absorbed() + r.ledger.in_flight.clone(),
            q(2, 1) * e.clone()
        );
        assert_eq!(r.stop.reason, StopReason::Horizon);
    }
    let s = steady_state(&world).unwrap();
    assert_eq!(s.ledger.absorbed(), q(2, 1) * e);
}

#[test]
fn reference_stack_response_and_steady_state() {
    // REFERENCE.md §3: R = [0.3, 0.1, 0.5, 0.2], T = 1 − R, unit round-trip layer delays.
    let world = tprf::builtin::world("reference-stack").unwrap();
    let r = render::<Exact>(&world, &Budget::new().with_max_bounces(60)).unwrap();
    let train = r.tprfs[0].terms.train();
    // First returns, derived by hand from the paths:
    //   t0:     R0 = 0.3
    //   t0 + 1: T0 R1 T0 = 0.7·0.1·0.7 = 0.049
    //   t0 + 2: T0 R1 R0 R1 T0 + T0 T1 R2 T1 T0 = 0.00147 + 0.19845 = 0.19992
    //   t0 + 3: the five paths of three round trips:
    //     three in layer 1:           T0 R1 R0 R1 R0 R1 T0 = 0.49·0.1³·0.3²   = 0.0000441
    //     down to interface 3:        T0 T1 T2 R3 T2 T1 T0 = 0.49·0.81·0.25·0.2 = 0.019845
    //     layer 2, then layer 1:      T0 T1 R2 T1 R0 R1 T0 = 0.49·0.81·0.5·0.03 = 0.0059535
    //     layer 1, then layer 2:      T0 R1 R0 T1 R2 T1 T0 = the same           = 0.0059535
    //     twice in layer 2:           T0 T1 R2 R1 R2 T1 T0 = 0.49·0.81·0.25·0.1 = 0.0099225
    //   in all 0.0417186, which REFERENCE.md prints rounded to six places as 0.041719.
    let first: Vec<Exact> = train.terms()[..4]
        .iter()
        .map(|t| t.weight.clone())
        .collect();
    let rounded = tprf::parse_exact("0.041719").unwrap() - first[3].clone();
    assert!(rounded.clone() * rounded < q(1, 4_000_000_000_000)); // |Δ| < 5e-7
    let expected: Vec<Exact> = ["0.3", "0.049", "0.19992", "0.0417186"]
        .iter()
        .map(|s| tprf::parse_exact(s).unwrap())
        .collect();
    assert_eq!(first, expected);
    // Unit spacing of the returns.
    for pair in train.terms()[..4].windows(2) {
        assert_eq!(pair[1].time.clone() - pair[0].time.clone(), q(1, 1));
    }
    // The steady state by the bottom-up recursion of REFERENCE.md §3 (with z = 1), an
    // algorithm independent of the linear solve:
    //   R_j = R_j + T_j² R_{j+1} / (1 − R_j R_{j+1}).
    let rs: Vec<Exact> = ["0.3", "0.1", "0.5", "0.2"]
        .iter()
        .map(|s| tprf::parse_exact(s).unwrap())
        .collect();
    let mut below = Exact::zero();
    for rj in rs.iter().rev() {
        let tj = Exact::one() - rj.clone();
        below = rj.clone() + tj.clone() * tj * below.clone() / (Exact::one() - rj.clone() * below);
    }
    let s = steady_state(&world).unwrap();
    assert_eq!(s.observers[0].1, below);
    // REFERENCE.md prints 0.641536, the exact value rounded to six places.
    let d = tprf::parse_exact("0.641536").unwrap() - below.clone();
    assert!(d.clone() * d < q(1, 4_000_000_000_000)); // |Δ| < 5e-7
                                                      // The truncated train holds less than the whole, and nearly all of it.
    let total = train.total_weight();
    assert!(total < below);
    assert!((below.clone() - total) / below < q(1, 1_000_000_000));
}

#[test]
fn fresnel_slab_matches_closed_form() {
    // The glass slab: Fresnel faces with R = ((1 − 3/2)/(1 + 3/2))² = 1/25, T = 24/25, and a
    // one-way transmittance a = 9/10 inside. Front reflection, in steady state:
    //   R + T² a² R / (1 − R² a²)  (REFERENCE.md §3, middle layer of transmittance P = a).
    let world = tprf::builtin::world("glass-slab").unwrap();
    let (r, t, a) = (q(1, 25), q(24, 25), q(9, 10));
    let one = Exact::one();
    let front = r.clone()
        + t.clone() * t.clone() * a.clone() * a.clone() * r.clone()
            / (one.clone() - r.clone() * r.clone() * a.clone() * a.clone());
    let behind = t.clone() * t * a.clone() / (one - r.clone() * r * a.clone() * a);
    let s = steady_state(&world).unwrap();
    assert_eq!(s.observers[0].1, front);
    assert_eq!(s.observers[1].1, behind);
}
