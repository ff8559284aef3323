//! Regression tests for the correctness fixes of issue 7 (part 5). Every expected value is
//! derived by hand in the comment above it.

use num_traits::Zero;
use tprf::line::{render, Emitter, Interface, Medium, Observer, World, WorldSpec};
use tprf::scalar::ratio;
use tprf::{Budget, Exact, StopReason};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// The reproducer: a virtual interface at 0 and a partial one (R = T = 1/2) at 2; an
/// emitter at 1 sends 1 to the right; an observer at 1/2 reads left-travelling light.
///
/// By hand (vacuum, so time = distance): the pulse reaches 2 at t = 1, where 1/2 is
/// transmitted out of the world at once and 1/2 reflected. The reflected half passes the
/// observer at t = 1 + 3/2 = 5/2 and leaves through the virtual interface at 0 at t = 3.
fn reproducer() -> World {
    WorldSpec::new("escape behind a virtual interface")
        .interface(Interface::virtual_at(q(0, 1)))
        .interface(Interface::partial(q(2, 1), q(1, 2), q(1, 2)))
        .emitter(Emitter::new(q(1, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)))
        .build()
        .unwrap()
}

#[test]
fn escape_through_a_virtual_end_is_booked_when_it_arrives() {
    let w = reproducer();
    // Horizon 2: only the transmitted half has left (at t = 1); the reflected half is still
    // travelling and its reading at 5/2 is beyond the horizon, so the run stopped at the
    // horizon, not because nothing is left.
    let r = render::<Exact>(&w, &Budget::new().with_horizon(q(2, 1))).unwrap();
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(r.stop.complete_until, Some(q(2, 1)));
    assert_eq!(r.stop.events, 1);
    assert_eq!(r.ledger.escaped(), q(1, 2));
    assert_eq!(r.ledger.escaped_by_interface, vec![q(0, 1), q(1, 2)]);
    assert_eq!(r.ledger.in_flight, q(1, 2));
    assert!(r.tprfs[0].terms.is_empty());
    assert!(r.ledger.imbalance().is_zero());

    // Horizon 5/2: the reading (1/2 at 5/2, one bounce) is in, the half is still in flight.
    let r = render::<Exact>(&w, &Budget::new().with_horizon(q(5, 2))).unwrap();
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(r.ledger.in_flight, q(1, 2));
    let terms = r.tprfs[0].terms.terms();
    assert_eq!(terms.len(), 1);
    assert_eq!((&terms[0].time, terms[0].bounces), (&q(5, 2), 1));
    assert_eq!(terms[0].weight, q(1, 2));

    // Horizon 3: the reflected half leaves at t = 3 ≤ 3, so everything is accounted for and
    // the train is the whole (infinite-horizon) train: exhausted.
    let r = render::<Exact>(&w, &Budget::new().with_horizon(q(3, 1))).unwrap();
    assert_eq!(r.stop.reason, StopReason::Exhausted);
    assert_eq!(r.stop.complete_until, None);
    assert_eq!(r.ledger.escaped_by_interface, vec![q(1, 2), q(1, 2)]);
    assert!(r.ledger.in_flight.is_zero());

    // f64 mode books the same way.
    let r = render::<f64>(&w, &Budget::new().with_horizon(q(2, 1))).unwrap();
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(r.ledger.in_flight, 0.5);
    assert_eq!(r.ledger.escaped(), 0.5);
}

/// The reproducer with an absorbing medium behind the virtual interface: interfaces virtual
/// at −1 and 0 and partial (R = T = 1/2) at 2; medium 0 = (−1, 0) has transmittance 1/2.
///
/// By hand: the reflected half (leaving 2 at t = 1) passes the observer at 5/2, enters
/// medium 0 at x = 0 at t = 3, where half of it (1/4) is absorbed, and the remaining 1/4
/// leaves the world at x = −1 at t = 4.
#[test]
fn medium_absorption_is_booked_when_the_wavefront_enters_the_medium() {
    let w = WorldSpec::new("absorbing medium behind a virtual interface")
        .interface(Interface::virtual_at(q(-1, 1)))
        .interface(Interface::virtual_at(q(0, 1)))
        .interface(Interface::partial(q(2, 1), q(1, 2), q(1, 2)))
        .medium(Medium {
            index: q(1, 1),
            transmittance: q(1, 2),
        })
        .medium(Medium::vacuum())
        .emitter(Emitter::new(q(1, 1), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)))
        .build()
        .unwrap();
    let run = |h: Exact| render::<Exact>(&w, &Budget::new().with_horizon(h)).unwrap();

    // t ≤ 2: nothing has reached the medium yet.
    let r = run(q(2, 1));
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(r.ledger.absorbed_by_medium, vec![q(0, 1), q(0, 1)]);
    assert_eq!(r.ledger.escaped(), q(1, 2));
    assert_eq!(r.ledger.in_flight, q(1, 2));

    // t ≤ 3: the medium has taken its quarter on entry; a quarter is still on its way out.
    let r = run(q(3, 1));
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(r.ledger.absorbed_by_medium, vec![q(1, 4), q(0, 1)]);
    assert_eq!(r.ledger.escaped(), q(1, 2));
    assert_eq!(r.ledger.in_flight, q(1, 4));

    // t ≤ 4: all settled.
    let r = run(q(4, 1));
    assert_eq!(r.stop.reason, StopReason::Exhausted);
    assert_eq!(r.ledger.absorbed_by_medium, vec![q(1, 4), q(0, 1)]);
    assert_eq!(
        r.ledger.escaped_by_interface,
        vec![q(1, 4), q(0, 1), q(1, 2)]
    );
    assert!(r.ledger.in_flight.is_zero());
    assert!(r.ledger.imbalance().is_zero());
}
