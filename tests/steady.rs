//! The exact steady state at scale and on the worlds where only part of the system matters:
//! the banded solve against hand-derived totals and against the dense reference.

use num_traits::Zero;
use tprf::line::steady::steady_state_dense;
use tprf::line::{steady_state, Emitter, Interface, Observer, SteadyError, WorldSpec};
use tprf::scalar::ratio;
use tprf::transport::Element;
use tprf::Exact;

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// A virtual interface at 0, a unit pulse at 1/2 sent right, an observer at 1/4 reading
/// left-travelling light, and `n` lossless interfaces with R = T = 1/2 at 1, 2, …, n.
fn pile_of_plates(n: i64) -> WorldSpec {
    let mut spec = WorldSpec::new("pile of plates").interface(Interface::virtual_at(q(0, 1)));
    for k in 1..=n {
        spec = spec.interface(Interface::partial(q(k, 1), q(1, 2), q(1, 2)));
    }
    spec.emitter(Emitter::new(q(1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("back", q(1, 4), q(0, 1), q(1, 1)))
}

#[test]
fn a_hundred_thousand_interfaces_in_the_default_run() {
    // The incoherent pile of plates: stacking two lossless symmetric stacks of reflectance
    // R₁ and R₂ gives R = R₁ + T₁²R₂/(1 − R₁R₂) with T = 1 − R; by induction on n, n plates
    // of R = 1/2 reflect n/(n + 1) and transmit 1/(n + 1) (n = 1: 1/2; n → n + 1:
    // n/(n+1) + (1/(n+1))²·(1/2)/(1 − n/(2(n+1))) = (n+1)/(n+2)).
    let n = 100_000;
    let world = pile_of_plates(n).build().unwrap();
    let s = steady_state(&world).unwrap();
    assert_eq!(s.observers[0].1, q(n, n + 1));
    let l = &s.ledger;
    assert_eq!(l.escaped_by(Element::Interface(0)), q(n, n + 1));
    assert_eq!(l.escaped_by(Element::Interface(n as usize)), q(1, n + 1));
    assert!(l.absorbed().is_zero());
    // The exact ledger: everything emitted is accounted for, nothing is in flight.
    assert_eq!(l.emitted, l.absorbed() + l.escaped());
    assert!(l.in_flight.is_zero() && l.imbalance().is_zero());
}

#[test]
fn the_banded_solve_equals_the_dense_reference_on_a_lossy_stack() {
    // 40 interfaces with assorted coefficients, absorbing and asymmetric, two emitters.
    let mut spec = WorldSpec::new("assorted").interface(Interface::virtual_at(q(0, 1)));
    for k in 1..=40i64 {
        let c = tprf::line::Coefficients::new(q(k % 5, 10), q(1 + k % 3, 6));
        let d = tprf::line::Coefficients::new(q(k % 3, 8), q(2 + k % 4, 9));
        spec = spec.interface(Interface::asymmetric(q(k, 1), c, d));
    }
    let spec = spec
        .emitter(Emitter::new(q(1, 2), q(1, 3), q(2, 1)))
        .emitter(Emitter::new(q(41, 2), q(1, 1), q(1, 5)))
        .observer(Observer::new("a", q(1, 4), q(1, 1), q(1, 1)))
        .observer(Observer::new("b", q(81, 4), q(1, 2), q(1, 1)));
    let world = spec.build().unwrap();
    let banded = steady_state(&world).unwrap();
    assert_eq!(Ok(banded.clone()), steady_state_dense(&world));
    let l = &banded.ledger;
    assert_eq!(l.emitted, l.absorbed() + l.escaped());
}

#[test]
fn an_unreachable_lossless_cavity_has_a_steady_state() {
    // A pulse of 1 to the right meets an opaque wall (R = 1/2, T = 0) at 1; behind it, the
    // mirrors at 2 and 3 (R = 1) form a lossless cavity no light can enter. The wall
    // absorbs 1/2 and reflects 1/2, which leaves through the virtual interface at 0.
    let world = WorldSpec::new("hidden cavity")
        .interface(Interface::virtual_at(q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 2), q(0, 1)))
        .interface(Interface::partial(q(2, 1), q(1, 1), q(0, 1)))
        .interface(Interface::partial(q(3, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("back", q(1, 4), q(0, 1), q(1, 1)))
        .observer(Observer::new("inside", q(5, 2), q(1, 1), q(1, 1)))
        .build()
        .unwrap();
    let s = steady_state(&world).unwrap();
    assert_eq!(s.observers[0].1, q(1, 2));
    assert_eq!(s.observers[1].1, q(0, 1));
    assert_eq!(s.ledger.absorbed_by(Element::Interface(1)), q(1, 2));
    assert_eq!(s.ledger.escaped_by(Element::Interface(0)), q(1, 2));
    assert_eq!(Ok(s), steady_state_dense(&world));
}

#[test]
fn no_emitters_means_all_zero_not_singular() {
    // Two perfect mirrors and no light: the steady state exists and is zero everywhere.
    let world = WorldSpec::new("dark cavity")
        .interface(Interface::partial(q(0, 1), q(1, 1), q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .observer(Observer::new("o", q(1, 2), q(1, 1), q(1, 1)))
        .build()
        .unwrap();
    let s = steady_state(&world).unwrap();
    assert!(s.observers[0].1.is_zero());
    assert!(s.ledger.emitted.is_zero() && s.ledger.absorbed().is_zero());
    assert_eq!(Ok(s), steady_state_dense(&world));
}

#[test]
fn a_reachable_lossless_cavity_is_named() {
    // The pulse starts between two perfect mirrors at 0 and 1: it never leaves.
    let world = WorldSpec::new("trap")
        .interface(Interface::partial(q(0, 1), q(1, 1), q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(1, 2), q(1, 1), q(1, 1)))
        .build()
        .unwrap();
    let e = steady_state(&world).unwrap_err();
    assert!(
        matches!(&e, SteadyError::Trapped { interface: 0, position } if position == "0"),
        "{e:?}"
    );
    assert!(e.to_string().contains("interfaces[0] (x = 0)"), "{e}");
    assert_eq!(steady_state_dense(&world), Err(SteadyError::Singular));
}
