//! Exact layer peeling: round trips through the exact forward model, error values, and the
//! identifiability gauge of lossy stacks.

use proptest::prelude::*;
use std::collections::BTreeMap;
use tprf::inverse::peel::{forward_exact, peel, PeelOptions, Stack, StackInterface, StackLayer};
use tprf::inverse::InverseError;
use tprf::scalar::ratio;
use tprf::{Exact, ImpulseTrain};

/// An independent forward model: event-driven propagation of energy packets through the
/// stack (no power series). A packet is (arrival time, interface, travelling right?);
/// packets are processed in time order and merged when they coincide. One-way layer time is
/// half the round-trip delay; the one-way transmittance a applies per traversal.
fn path_sum(stack: &Stack<Exact>, horizon: &Exact) -> ImpulseTrain<Exact> {
    let m = stack.interfaces.len();
    let half = ratio(1, 2);
    let mut queue: BTreeMap<(Exact, usize, bool), Exact> = BTreeMap::new();
    queue.insert((ratio(0, 1), 0, true), ratio(1, 1));
    let mut out = Vec::new();
    let limit = horizon.clone() - stack.origin.clone();
    while let Some(((t, j, rightward), e)) = queue.pop_first() {
        let iface = &stack.interfaces[j];
        let r = e.clone() * iface.reflectance.clone();
        let tr = e * iface.transmittance.clone();
        // Reflected goes back where it came from; transmitted continues.
        let (left_energy, right_energy) = if rightward { (r, tr) } else { (tr, r) };
        let mut send = |energy: Exact, to_right: bool, queue: &mut BTreeMap<_, _>| {
            if energy == ratio(0, 1) {
                return;
            }
            if to_right {
                if j + 1 < m {
                    let l = &stack.layers[j];
                    let at = t.clone() + l.delay.clone() * half.clone();
                    if at <= limit {
                        *queue
                            .entry((at, j + 1, true))
                            .or_insert_with(|| ratio(0, 1)) += energy * l.transmittance.clone();
                    }
                }
            } else if j == 0 {
                out.push((t.clone() + stack.origin.clone(), energy));
            } else {
                let l = &stack.layers[j - 1];
                let at = t.clone() + l.delay.clone() * half.clone();
                if at <= limit {
                    *queue
                        .entry((at, j - 1, false))
                        .or_insert_with(|| ratio(0, 1)) += energy * l.transmittance.clone();
                }
            }
        };
        send(left_energy, false, &mut queue);
        send(right_energy, true, &mut queue);
    }
    ImpulseTrain::from_pairs(out)
}

/// A random lossy stack: R = p/q, T = (q − p − l)/q with l ≥ 0 absorbed, a = u/4, u ∈ 1..=4.
fn lossy_stacks() -> impl Strategy<Value = Stack<Exact>> {
    (1usize..=4).prop_flat_map(|m| {
        (
            prop::collection::vec((1i64..=5, 0i64..=2), m),
            prop::collection::vec((1i64..=3, 1i64..=2, 1i64..=4), m - 1),
        )
            .prop_map(|(rs, ls)| Stack {
                origin: ratio(1, 3),
                interfaces: rs
                    .into_iter()
                    .map(|(p, l)| StackInterface {
                        reflectance: ratio(p, 8),
                        transmittance: ratio(8 - p - l, 8),
                    })
                    .collect(),
                layers: ls
                    .into_iter()
                    .map(|(d, e, u)| StackLayer {
                        delay: ratio(d, e),
                        transmittance: ratio(u, 4),
                    })
                    .collect(),
            })
    })
}

fn sum(xs: &[Exact]) -> Exact {
    xs.iter().fold(ratio(0, 1), |a, b| a + b.clone())
}

/// A random lossless stack: m ≤ 6 interfaces with R = p/q ∈ (0, 1) (q ≤ 12), delays
/// d/e with d ≤ 4, e ≤ 3, origin o/2.
fn stacks() -> impl Strategy<Value = Stack<Exact>> {
    (1usize..=6).prop_flat_map(|m| {
        (
            prop::collection::vec((2i64..=12, 1i64..=11), m),
            prop::collection::vec((1i64..=4, 1i64..=3), m - 1),
            0i64..=6,
        )
            .prop_map(|(rs, ds, o)| {
                let refl = rs
                    .into_iter()
                    .map(|(q, p)| ratio(1 + (p - 1) % (q - 1), q))
                    .collect();
                let delays = ds.into_iter().map(|(d, e)| ratio(d, e)).collect();
                Stack::lossless(ratio(o, 2), refl, delays).unwrap()
            })
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]

    /// The power-series forward model equals the independent event-driven path sum, for
    /// lossy interfaces and absorbing layers alike.
    #[test]
    fn forward_equals_the_path_sum(stack in lossy_stacks()) {
        let horizon = ratio(6, 1);
        prop_assert_eq!(forward_exact(&stack, &horizon).unwrap(), path_sum(&stack, &horizon));
    }

    /// Peeling the exact response recovers the exact stack, with the horizon just reaching
    /// the first return of the last interface (the shortest train that resolves it).
    #[test]
    fn peeling_recovers_random_stacks_exactly(stack in stacks()) {
        let delays: Vec<Exact> = stack.layers.iter().map(|l| l.delay.clone()).collect();
        let horizon = stack.origin.clone() + sum(&delays);
        let train = forward_exact(&stack, &horizon).unwrap();
        let m = stack.interfaces.len();
        let known = peel(&train, &PeelOptions { horizon: Some(horizon.clone()), interfaces: Some(m) }).unwrap();
        prop_assert_eq!(&known, &stack);
        // Without the count, the same stack comes out (nothing else is visible).
        let blind = peel(&train, &PeelOptions { horizon: Some(horizon.clone()), interfaces: None }).unwrap();
        prop_assert_eq!(&blind, &stack);
        // A longer horizon over-determines the stack (reverberations must match); exact
        // data passes the consistency check.
        let longer = horizon + ratio(2, 1);
        let train = forward_exact(&stack, &longer).unwrap();
        let over = peel(&train, &PeelOptions { horizon: Some(longer), interfaces: Some(m) }).unwrap();
        prop_assert_eq!(&over, &stack);
    }

    /// Cutting the horizon one quantum before the last interface's first return makes the
    /// train too short, and peeling says so instead of returning a wrong stack.
    #[test]
    fn a_short_train_is_reported(stack in stacks()) {
        let m = stack.interfaces.len();
        prop_assume!(m >= 2);
        let delays: Vec<Exact> = stack.layers.iter().map(|l| l.delay.clone()).collect();
        let full = stack.origin.clone() + sum(&delays);
        let horizon = full - ratio(1, 12);
        let train = forward_exact(&stack, &horizon).unwrap();
        let r = peel(&train, &PeelOptions { horizon: Some(horizon), interfaces: Some(m) });
        prop_assert!(
            matches!(r, Err(InverseError::TooShort { resolved, expected, .. }) if resolved == m - 1 && expected == m),
            "{:?}", r
        );
    }
}

#[test]
fn errors_are_values_not_panics() {
    let opts = PeelOptions::default();
    assert_eq!(
        peel(&ImpulseTrain::empty(), &opts),
        Err(InverseError::EmptyMeasurement { what: "train" })
    );
    // First return 3/2 > 1 and −1/2 < 0: not reflectances.
    for w in [ratio(3, 2), ratio(-1, 2)] {
        let t = ImpulseTrain::from_pairs([(ratio(1, 1), w.clone()), (ratio(2, 1), ratio(1, 10))]);
        match peel(&t, &opts) {
            Err(InverseError::InvalidReflectance {
                index: 0,
                time,
                value,
            }) => {
                assert_eq!(time, "1");
                assert_eq!(value, tprf::format_exact(&w));
            }
            other => panic!("{other:?}"),
        }
    }
    let one = ImpulseTrain::from_pairs([(ratio(0, 1), ratio(1, 2))]);
    let r = peel(
        &one,
        &PeelOptions {
            horizon: None,
            interfaces: Some(0),
        },
    );
    assert!(
        matches!(
            r,
            Err(InverseError::InvalidParameter {
                name: "interfaces",
                ..
            })
        ),
        "{r:?}"
    );
    // A horizon before the last impulse.
    let t = ImpulseTrain::from_pairs([(ratio(0, 1), ratio(1, 2)), (ratio(2, 1), ratio(1, 10))]);
    let r = peel(
        &t,
        &PeelOptions {
            horizon: Some(ratio(1, 1)),
            interfaces: None,
        },
    );
    assert!(
        matches!(
            r,
            Err(InverseError::InvalidParameter {
                name: "horizon",
                ..
            })
        ),
        "{r:?}"
    );
    // R = 1 followed by a return: nothing could have got through.
    let t = ImpulseTrain::from_pairs([(ratio(0, 1), ratio(1, 1)), (ratio(2, 1), ratio(1, 10))]);
    assert!(matches!(
        peel(&t, &opts),
        Err(InverseError::Inconsistent { index: 0, .. })
    ));
    // 1/2 at t = 0 and 1/8 at t = 1, complete up to t = 3: stripping gives R1 = (1/8)/(1/4)
    // = 1/2, but a two-interface lossless stack would then also reverberate at t = 2
    // (weight (1/4)(1/2)(1/4) = 1/32). With the count 2 the leftover series is reported.
    let t = ImpulseTrain::from_pairs([(ratio(0, 1), ratio(1, 2)), (ratio(1, 1), ratio(1, 8))]);
    let r = peel(
        &t,
        &PeelOptions {
            horizon: Some(ratio(3, 1)),
            interfaces: Some(2),
        },
    );
    assert!(
        matches!(r, Err(InverseError::Inconsistent { index: 1, .. })),
        "{r:?}"
    );
}

#[test]
fn absorbing_layers_are_seen_only_as_far_as_identifiable() {
    // Two interfaces, absorbing layer a0 = 1/2: only a0²·R1 = (1/4)(1/2) = 1/8 is
    // identifiable, so peeling returns the equivalent lossless stack with R1 = 1/8.
    let mut s = Stack::lossless(
        ratio(0, 1),
        vec![ratio(1, 3), ratio(1, 2)],
        vec![ratio(1, 1)],
    )
    .unwrap();
    s.layers[0].transmittance = ratio(1, 2);
    let y = forward_exact(&s, &ratio(6, 1)).unwrap();
    let p = peel(
        &y,
        &PeelOptions {
            horizon: Some(ratio(6, 1)),
            interfaces: Some(2),
        },
    )
    .unwrap();
    assert_eq!(p.interfaces[1].reflectance, ratio(1, 8));
    assert_eq!(p.layers[0].transmittance, ratio(1, 1));
    // Three interfaces with the same absorbing first layer: no lossless stack explains the
    // response, and with the count given peeling reports the contradiction.
    let mut s = Stack::lossless(
        ratio(0, 1),
        vec![ratio(1, 3), ratio(1, 2), ratio(1, 4)],
        vec![ratio(1, 1); 2],
    )
    .unwrap();
    s.layers[0].transmittance = ratio(1, 2);
    let y = forward_exact(&s, &ratio(8, 1)).unwrap();
    let r = peel(
        &y,
        &PeelOptions {
            horizon: Some(ratio(8, 1)),
            interfaces: Some(3),
        },
    );
    assert!(matches!(r, Err(InverseError::Inconsistent { .. })), "{r:?}");
}

#[test]
fn gauge_scaling_leaves_the_response_unchanged() {
    // The identifiability claim of the module docs: for interface g ≥ 1 and λ > 0,
    // (a_{g−1}², R_g, T_g, a_g²) → (a_{g−1}²/λ, λR_g, λT_g, a_g²/λ) gives the same response.
    // λ = 4, so the one-way a's halve.
    let iface = |r: Exact, t: Exact| StackInterface {
        reflectance: r,
        transmittance: t,
    };
    let layer = |d: Exact, a: Exact| StackLayer {
        delay: d,
        transmittance: a,
    };
    let base = Stack {
        origin: ratio(1, 1),
        interfaces: vec![
            iface(ratio(1, 3), ratio(1, 2)),
            iface(ratio(1, 10), ratio(1, 8)),
            iface(ratio(1, 5), ratio(3, 5)),
        ],
        layers: vec![
            layer(ratio(1, 1), ratio(1, 2)),
            layer(ratio(3, 2), ratio(4, 5)),
        ],
    };
    let mut gauged = base.clone();
    gauged.layers[0].transmittance = ratio(1, 4);
    gauged.interfaces[1] = iface(ratio(2, 5), ratio(1, 2));
    gauged.layers[1].transmittance = ratio(2, 5);
    let h = ratio(12, 1);
    let a = forward_exact(&base, &h).unwrap();
    let b = forward_exact(&gauged, &h).unwrap();
    assert!(a.len() > 10);
    assert_eq!(a, b);
    // And at the last interface (no a_g behind it), with T_last free as well.
    let mut last = base.clone();
    last.layers[1].transmittance = ratio(2, 5);
    last.interfaces[2] = iface(ratio(4, 5), ratio(1, 10));
    assert_eq!(forward_exact(&last, &h).unwrap(), a);
    // A perturbation that is not a gauge changes it (the check can fail).
    let mut off = base.clone();
    off.interfaces[1].transmittance = ratio(1, 7);
    assert_ne!(forward_exact(&off, &h).unwrap(), a);
}
