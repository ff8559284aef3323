//! Closed-form TPRFs (issue 11): the seed's two-wall world against its hand-derived series
//! and rational function, Goupillaud stacks against the layer recursion computed here,
//! properties over generated worlds against the event engine and the steady state, and bad
//! input (lossless cavities, too fine a quantum).

mod common;

use common::{build, q, world};
use num_bigint::BigInt;
use num_traits::{One, Signed, ToPrimitive, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use tprf::line::closed_form::{ClosedForm, ClosedFormError, ClosedFormOptions, PoleKind, Transfer};
use tprf::line::{render, steady_state, Emitter, Interface, Observer, World, WorldSpec};
use tprf::{Budget, Exact, ImpulseTrain};

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/closed_form.txt",
        ))),
        ..ProptestConfig::default()
    }
}

fn closed(world: &World) -> ClosedForm {
    ClosedForm::new(world, &ClosedFormOptions::default()).expect("within the degree limit")
}

/// The seed's world (REFERENCE.md §2) with walls at ±w (R = 1/2, T = 0), a pulse of energy e
/// each way from 0, and one observer at o reading right-travelling light and one reading
/// left-travelling light.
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

/// The gcd of two positive rationals.
fn rgcd(a: &Exact, b: &Exact) -> Exact {
    tprf::scalar::rational_gcd([a, b])
}

/// REFERENCE.md §2 by hand: right-travelling light at o is Σ_{k≥k0} e 2⁻ᵏ δ(t − o − 2kw),
/// k0 = 0 if o > 0 else 1. Left-travelling light is the mirror image (o → −o). Returns
/// (first time, first weight): the train is then a geometric family of ratio 1/2 and
/// period 2w.
fn hand_first(w: &Exact, o: &Exact, e: &Exact, right_going: bool) -> (Exact, Exact) {
    let o = if right_going { o.clone() } else { -o.clone() };
    if o.is_positive() {
        (o, e.clone())
    } else {
        (o + q(2, 1) * w.clone(), e.clone() * q(1, 2))
    }
}

/// The seed's notation, written out by hand for a family starting at `first` with weight
/// `first_weight`, ratio 1/2 and period 2w.
fn hand_text(first: &Exact, first_weight: &Exact, w: &Exact) -> String {
    let fmt = tprf::format_exact;
    let period = q(2, 1) * w.clone();
    let k = if period.is_one() {
        "k".to_string()
    } else if period.is_integer() {
        format!("{}k", period.numer())
    } else if period.numer().is_one() {
        format!("k/{}", period.denom())
    } else {
        format!("{}k/{}", period.numer(), period.denom())
    };
    let weight = if first_weight.is_one() {
        "(1/2)^k".to_string()
    } else {
        format!("{}·(1/2)^k", fmt(first_weight))
    };
    format!("Σ_{{k≥0}} {weight} δ(t − {} − {k})", fmt(first))
}

#[test]
fn seed_two_walls_against_the_hand_derived_series() {
    let cases = [
        (q(1, 1), q(1, 2), q(1, 1)),
        (q(1, 1), q(-1, 2), q(1, 1)),
        (q(1, 1), q(1, 3), q(3, 1)),
        (q(3, 2), q(-1, 1), q(1, 5)),
        (q(5, 1), q(2, 1), q(2, 1)),
        (q(1, 2), q(-1, 4), q(7, 3)),
    ];
    for (w, o, e) in cases {
        let world = two_walls(&w, &o, &e);
        let cf = closed(&world);
        // The quantum: gcd of w (emitter to walls), 2w, |o| and w ± o.
        let quantum = rgcd(&w, &o.abs());
        assert_eq!(cf.time_quantum(), &quantum, "w = {w}, o = {o}");
        let period = (q(2, 1) * w.clone() / quantum.clone()).to_integer();
        let period = period.to_usize().unwrap();
        for (t, right_going) in cf.transfers().iter().zip([true, false]) {
            let (first, first_weight) = hand_first(&w, &o, &e, right_going);
            // The printed closed form equals the hand-derived series.
            assert_eq!(
                t.expression().text,
                hand_text(&first, &first_weight, &w),
                "w = {w}, o = {o}, e = {e}, {}",
                t.observer()
            );
            // P/Q equals the hand-derived rational function:
            // T(z) = first_weight · z^(first/q) / (1 − z^(2w/q)/2).
            assert_eq!(
                t.shift(),
                &(first.clone() / quantum.clone()).to_integer(),
                "shift"
            );
            assert_eq!(t.numerator(), vec![first_weight.clone()]);
            let mut expected_q = vec![Exact::zero(); period + 1];
            expected_q[0] = q(1, 1);
            expected_q[period] = q(-1, 2);
            assert_eq!(t.denominator(), expected_q);
            // T(1) = 2·first_weight, the steady state.
            assert_eq!(t.steady(), Some(q(2, 1) * first_weight.clone()));
        }
    }
}

#[test]
fn seed_rational_function_of_reference_section_10() {
    // w = 1, o = 1/2, q = 1/2: T(z) = z / (1 − z⁴/2), T(1) = 2.
    let cf = closed(&two_walls(&q(1, 1), &q(1, 2), &q(1, 1)));
    let t = &cf.transfers()[0];
    assert_eq!(t.to_string(), "z/(1 − (1/2)z^4)");
    assert_eq!(t.steady(), Some(q(2, 1)));
    assert_eq!(t.recurrence().coefficients, vec![(4, "1/2".to_string())]);
    // The world's determinant: both wall-to-wall round trips, (1 − z⁸/4) (the left-going
    // observer's T shares only one factor with it).
    let mut det = vec![Exact::zero(); 9];
    det[0] = q(1, 1);
    det[8] = q(-1, 4);
    assert_eq!(cf.determinant(), det);
}

/// Every term, time and weight, of the trains up to `horizon`, by the event engine.
fn engine_trains(world: &World, horizon: &Exact) -> Vec<ImpulseTrain<Exact>> {
    let r = render::<Exact>(
        world,
        &Budget::new()
            .with_horizon(horizon.clone())
            .with_max_events(u64::MAX),
    )
    .unwrap();
    r.tprfs.iter().map(|t| t.terms.train()).collect()
}

fn sum(train: &ImpulseTrain<Exact>) -> Exact {
    train.total_weight()
}

proptest! {
    #![proptest_config(config(64))]

    /// The recurrence's terms equal the event engine's, exactly, up to the horizon; the f64
    /// recurrence agrees to 1e-12 relative.
    #[test]
    fn recurrence_equals_the_event_engine(g in world(false), h in prop_oneof![Just(q(5, 1)), Just(q(25, 2)), Just(q(20, 1))]) {
        let w = build(&g);
        let cf = closed(&w);
        let expected = engine_trains(&w, &h);
        let budget = Budget::new().with_horizon(h.clone()).with_max_events(u64::MAX);
        let r = cf.render::<Exact>(&budget).unwrap();
        for (x, y) in r.tprfs.iter().zip(&expected) {
            prop_assert_eq!(&x.train, y, "observer {}", x.observer);
        }
        // The f64 recurrence gives the same exact times; it subtracts (Q has coefficients of
        // both signs), so its weights' error is relative to the largest weight so far, not
        // to each weight.
        let f = cf.render::<f64>(&budget).unwrap();
        for (x, y) in f.tprfs.iter().zip(&r.tprfs) {
            prop_assert_eq!(x.train.len(), y.train.len());
            let mut largest = 0.0f64;
            for (a, b) in x.train.terms().iter().zip(y.train.terms()) {
                let wt = tprf::scalar::exact_to_f64(&b.weight);
                largest = largest.max(wt.abs());
                prop_assert_eq!(&a.time, &b.time);
                prop_assert!((a.weight - wt).abs() <= 1e-12 * largest, "t = {} f64 {} exact {}", b.time, a.weight, wt);
            }
        }
    }

    /// T(1) equals the exact steady state, and tail(H) = steady − Σ_{t ≤ H} (event engine)
    /// for several H. When the steady solve is singular, the world's determinant vanishes
    /// at 1 (a lossless loop).
    #[test]
    fn totals_and_tails_equal_the_steady_state(g in world(false)) {
        let w = build(&g);
        let cf = closed(&w);
        match steady_state(&w) {
            Ok(s) => {
                for (t, (name, total)) in cf.transfers().iter().zip(&s.observers) {
                    prop_assert_eq!(t.observer(), name.as_str());
                    prop_assert_eq!(t.steady(), Some(total.clone()));
                }
                for h in [q(0, 1), q(3, 1), q(15, 2), q(20, 1)] {
                    let partial = engine_trains(&w, &h);
                    for (t, (train, (_, total))) in cf.transfers().iter().zip(partial.iter().zip(&s.observers)) {
                        prop_assert_eq!(t.tail(&h), Some(total.clone() - sum(train)), "H = {}", h);
                        prop_assert_eq!(t.partial_sum(&h), sum(train));
                    }
                }
            }
            Err(_) => {
                let det = cf.determinant();
                let at_one = det.iter().fold(Exact::zero(), |a, b| a + b);
                prop_assert!(at_one.is_zero());
            }
        }
    }

    /// wₙ by the O(log n) method equals wₙ by the recurrence, for random n; the certified
    /// enclosure contains it.
    #[test]
    fn fast_terms_equal_the_recurrence(g in world(false), picks in prop::collection::vec(0usize..400, 4)) {
        let w = build(&g);
        let cf = closed(&w);
        for t in cf.transfers() {
            let h = (Exact::from_integer(t.shift().clone()) + q(420, 1)) * t.time_quantum().clone();
            let budget = Budget::new().with_horizon(h).with_max_events(u64::MAX);
            let train = single(&cf, t, &budget);
            for k in &picks {
                let n = t.shift() + BigInt::from(*k);
                let time = Exact::from_integer(n.clone()) * t.time_quantum().clone();
                let by_recurrence = train
                    .terms()
                    .iter()
                    .find(|x| x.time == time)
                    .map(|x| x.weight.clone())
                    .unwrap_or_else(Exact::zero);
                prop_assert_eq!(t.weight(&n), by_recurrence.clone(), "n = {}", n);
                let e = t.weight_enclosure(&n).unwrap();
                prop_assert!(e.contains(&by_recurrence), "{:?} ∌ {}", e, by_recurrence);
            }
        }
    }

    /// The dominant pole lies outside the unit disc (on it only for a lossless loop, with
    /// Q(1) = 0), Q > 0 up to its certified lower bound and changes sign before its upper
    /// bound, and the decay is consistent with the ledger's geometric-decay bound.
    #[test]
    fn dominant_pole_is_certified(g in world(false)) {
        let w = build(&g);
        let cf = closed(&w);
        for t in cf.transfers() {
            let p = t.dominant_pole();
            let qd = t.denominator();
            let eval = |x: &Exact| sign_at(&qd, x);
            match p.kind {
                PoleKind::None => prop_assert_eq!(t.order(), 0),
                PoleKind::UnitCircle => {
                    prop_assert!(eval(&q(1, 1)).is_zero());
                    prop_assert_eq!(t.steady(), None);
                }
                PoleKind::Outside => {
                    let lower = p.lower.clone().unwrap();
                    prop_assert!(lower >= q(1, 1));
                    prop_assert!(!eval(&q(1, 1)).is_zero());
                    // Q(0) = 1 and no root up to `lower`: Q stays positive on a grid of [0, lower].
                    for i in 0..=16 {
                        let x = lower.clone() * q(i, 16);
                        prop_assert!(eval(&x).is_positive(), "Q({}) ≤ 0", x);
                    }
                    let upper = p.upper.clone().expect("an upper certificate");
                    prop_assert!(upper > lower);
                    // A root in (lower, upper): Q changes sign there, or (a root of even
                    // multiplicity) its square-free part Q/gcd(Q, Q′) does, computed here by
                    // Euclid over ℚ.
                    if !eval(&upper).is_negative() {
                        let sf = square_free(&qd);
                        prop_assert!(sign_at(&sf, &q(0, 1)).signum() != sign_at(&sf, &upper).signum() || sign_at(&sf, &upper).is_zero(), "no root of Q below {}", upper);
                    }
                    prop_assert!(p.relative_precision < 1e-6, "{:?}", p);
                    prop_assert!(p.estimate >= tprf::scalar::exact_to_f64(&lower) * (1.0 - 1e-12));
                    prop_assert!(p.estimate <= tprf::scalar::exact_to_f64(&upper) * (1.0 + 1e-12));
                }
            }
            prop_assert!(t.decay_bound(&p).consistent, "{:?} {:?}", p, t.decay_bound(&p));
        }
    }
}

/// The remainder of a by b over ℚ (coefficients lowest first, b's leading one non-zero).
fn poly_rem(a: &[Exact], b: &[Exact]) -> Vec<Exact> {
    let mut r = a.to_vec();
    let lead = b.last().unwrap().clone();
    while r.len() >= b.len() {
        let c = r.last().unwrap().clone() / lead.clone();
        let off = r.len() - b.len();
        for (i, bi) in b.iter().enumerate() {
            r[off + i] -= c.clone() * bi.clone();
        }
        r.pop();
        while r.last().is_some_and(|x| x.is_zero()) {
            r.pop();
        }
    }
    r
}

/// `x` modulo the prime `p` (None when p divides its denominator).
fn mod_prime(x: &Exact, p: u64) -> Option<u64> {
    let m = BigInt::from(p);
    let r = |v: &BigInt| ((v % &m + &m) % &m).to_u64().expect("below p");
    let (n, d) = (r(x.numer()), r(x.denom()));
    if d == 0 {
        return None;
    }
    // d⁻¹ = d^(p−2) mod p (Fermat).
    let mul = |a: u64, b: u64| ((a as u128 * b as u128) % p as u128) as u64;
    let (mut inv, mut base, mut e) = (1u64, d, p - 2);
    while e > 0 {
        if e & 1 == 1 {
            inv = mul(inv, base);
        }
        base = mul(base, base);
        e >>= 1;
    }
    Some(mul(n, inv))
}

/// The degree of gcd(a, b) over GF(p), or None when p is unlucky for them (it divides a
/// denominator or a leading coefficient).
fn gcd_degree_mod(a: &[Exact], b: &[Exact], p: u64) -> Option<usize> {
    let reduce = |v: &[Exact]| -> Option<Vec<u64>> {
        let mut out: Vec<u64> = v.iter().map(|x| mod_prime(x, p)).collect::<Option<_>>()?;
        let lead_kept = out.last().is_some_and(|&c| c != 0);
        while out.last() == Some(&0) {
            out.pop();
        }
        lead_kept.then_some(out)
    };
    let mul = |x: u64, y: u64| ((x as u128 * y as u128) % p as u128) as u64;
    let inv = |x: u64| {
        let (mut r, mut base, mut e) = (1u64, x, p - 2);
        while e > 0 {
            if e & 1 == 1 {
                r = mul(r, base);
            }
            base = mul(base, base);
            e >>= 1;
        }
        r
    };
    let (mut a, mut b) = (reduce(a)?, reduce(b)?);
    while !b.is_empty() {
        // a mod b over GF(p).
        let li = inv(*b.last().expect("non-empty"));
        while a.len() >= b.len() {
            let c = mul(*a.last().expect("non-empty"), li);
            let off = a.len() - b.len();
            for (i, &bi) in b.iter().enumerate() {
                a[off + i] = (a[off + i] + p - mul(c, bi)) % p;
            }
            while a.last() == Some(&0) {
                a.pop();
            }
        }
        std::mem::swap(&mut a, &mut b);
    }
    Some(a.len().saturating_sub(1))
}

/// The degree of gcd(a, b) over ℚ (b non-zero). Euclid over ℚ swells the coefficients (a
/// random world once took minutes), so the gcd is taken modulo large primes: for a prime that
/// divides no denominator and neither leading coefficient, the reduction of the ℚ-gcd (made
/// primitive) divides both reductions with its degree kept, so deg gcd_p ≥ deg gcd_ℚ. The
/// least degree over a few such primes is therefore an upper bound, and 0 proves that a and
/// b are coprime over ℚ; a larger value is a real common factor unless every prime was
/// unlucky, which Euclid over ℚ then settles.
fn gcd_degree(a: &[Exact], b: &[Exact]) -> usize {
    const PRIMES: [u64; 3] = [2_305_843_009_213_693_951, 1_000_000_007, 998_244_353];
    let best = PRIMES.iter().filter_map(|&p| gcd_degree_mod(a, b, p)).min();
    if best == Some(0) {
        return 0;
    }
    let trim = |mut v: Vec<Exact>| {
        while v.last().is_some_and(|x| x.is_zero()) {
            v.pop();
        }
        v
    };
    let (mut a, mut b) = (trim(a.to_vec()), trim(b.to_vec()));
    while !b.is_empty() {
        let r = poly_rem(&a, &b);
        a = b;
        b = r;
    }
    a.len().saturating_sub(1)
}

/// The modular gcd against products worked by hand (coefficients lowest degree first):
/// (x − 1)(x − 2) = 2 − 3x + x² and (x − 1)(x + 3) = −3 + 2x + x² share x − 1 (degree 1);
/// x − 1/2 and x − 2 share nothing; (x − 1/2)²·(1/3) = 1/12 − x/3 + x²/3 and x − 1/2 share
/// x − 1/2.
#[test]
fn the_modular_gcd_degree_is_right_on_hand_products() {
    let p = |c: &[(i64, i64)]| c.iter().map(|&(a, b)| q(a, b)).collect::<Vec<_>>();
    let a = p(&[(2, 1), (-3, 1), (1, 1)]);
    let b = p(&[(-3, 1), (2, 1), (1, 1)]);
    assert_eq!(gcd_degree(&a, &b), 1);
    assert_eq!(
        gcd_degree(&p(&[(-1, 2), (1, 1)]), &p(&[(-2, 1), (1, 1)])),
        0
    );
    let sq = p(&[(1, 12), (-1, 3), (1, 3)]);
    assert_eq!(gcd_degree(&sq, &p(&[(-1, 2), (1, 1)])), 1);
    for prime in [1_000_000_007u64, 998_244_353] {
        assert_eq!(gcd_degree_mod(&a, &b, prime), Some(1));
        assert_eq!(gcd_degree_mod(&sq, &sq, prime), Some(2));
    }
}

proptest! {
    #![proptest_config(config(64))]

    /// Every transfer function is normalised and in lowest terms: Q(0) = 1, P(0) ≠ 0 (the
    /// shift carries the leading zeros) and gcd(P, Q) = 1 over ℚ, checked by Euclid here;
    /// and Q divides the world's determinant det(I − S·D(z)).
    #[test]
    fn transfers_are_in_lowest_terms(g in world(false)) {
        let w = build(&g);
        let cf = closed(&w);
        let det = cf.determinant();
        for t in cf.transfers() {
            let p = t.numerator();
            let qd = t.denominator();
            prop_assert_eq!(&qd[0], &q(1, 1));
            if p.is_empty() {
                continue;
            }
            prop_assert!(!p[0].is_zero());
            prop_assert_eq!(gcd_degree(&p, &qd), 0, "{}", t);
            prop_assert!(poly_rem(&det, &qd).is_empty(), "Q ∤ det: {}", t);
        }
    }
}

/// a / b over ℚ, for b dividing a.
fn poly_div(a: &[Exact], b: &[Exact]) -> Vec<Exact> {
    let mut r = a.to_vec();
    let lead = b.last().unwrap().clone();
    let mut out = vec![Exact::zero(); a.len() + 1 - b.len()];
    while r.len() >= b.len() {
        let c = r.last().unwrap().clone() / lead.clone();
        let off = r.len() - b.len();
        for (i, bi) in b.iter().enumerate() {
            r[off + i] -= c.clone() * bi.clone();
        }
        out[off] = c;
        r.pop();
    }
    out
}

/// Q / gcd(Q, Q′): the square-free part, with the same roots, each simple.
fn square_free(q: &[Exact]) -> Vec<Exact> {
    let dq: Vec<Exact> = q
        .iter()
        .enumerate()
        .skip(1)
        .map(|(i, c)| c.clone() * Exact::from_integer(BigInt::from(i)))
        .collect();
    let (mut a, mut b) = (q.to_vec(), dq);
    while !b.is_empty() {
        let r = poly_rem(&a, &b);
        a = b;
        b = r;
    }
    poly_div(q, &a)
}

/// Q(x) scaled by a positive integer (the same sign as Q(x)): Σ cᵢ aⁱ b^(n−i) · L for
/// x = a/b and L the lcm of the coefficients' denominators, by Horner in integers (no gcds).
fn sign_at(q: &[Exact], x: &Exact) -> BigInt {
    let l = q.iter().fold(BigInt::one(), |l, c| {
        num_integer::Integer::lcm(&l, c.denom())
    });
    let (a, b) = (x.numer(), x.denom());
    let mut acc = BigInt::zero();
    let mut bpow = BigInt::one();
    for c in q.iter().rev() {
        let ci = c.numer() * (&l / c.denom());
        acc = acc * a + ci * &bpow;
        bpow *= b;
    }
    acc
}

proptest! {
    #![proptest_config(config(32))]

    /// Box bins over the complete train equal the bins of the event engine's train up to the
    /// end of the last bin (no later term can reach them), and the bins plus the energy after
    /// them add up to the steady state (nothing arrives before t = 0).
    #[test]
    fn complete_measurement_is_exact(g in world(false), width in prop_oneof![Just(q(0, 1)), Just(q(1, 2)), Just(q(3, 1))]) {
        use tprf::sensor::{Bins, Envelope, Sensor};
        let w = build(&g);
        let cf = closed(&w);
        let pulse = if width.is_zero() { Envelope::Dirac } else { format!("box:{width}").parse().unwrap() };
        let bins = Bins::new(q(0, 1), q(1, 2), 24).unwrap();
        let sensor = Sensor::new(pulse, Envelope::Dirac, bins.into()).unwrap();
        let engine = engine_trains(&w, &q(12, 1));
        let steady = steady_state(&w).ok();
        for (i, t) in cf.transfers().iter().enumerate() {
            let m = t.measure(&sensor, 0, None, u64::MAX).unwrap();
            let reference = sensor.measure(&engine[i], 0).unwrap();
            prop_assert_eq!(&m.measurement.expected_exact, &reference.expected_exact);
            prop_assert_eq!(m.truncation_bound.clone(), Some(Exact::zero()));
            if let Some(s) = &steady {
                let bins_total = m.measurement.expected_exact.clone().unwrap().into_iter().fold(Exact::zero(), |a, b| a + b);
                prop_assert_eq!(bins_total + m.after.clone().unwrap(), s.observers[i].1.clone());
            }
        }
    }
}

proptest! {
    #![proptest_config(config(32))]

    /// Several emitters with their own start times: a second emitter between the first one
    /// and the near observer, starting at `start`. The recurrence's terms equal
    /// the event engine's exactly, and T(1) equals the exact steady state.
    #[test]
    fn several_emitters_with_start_times(
        g in world(false),
        (el, er) in (prop_oneof![Just(q(0, 1)), Just(q(2, 1))], prop_oneof![Just(q(1, 1)), Just(q(1, 4))]),
        start in prop_oneof![Just(q(0, 1)), Just(q(1, 3)), Just(q(5, 2))],
    ) {
        let mut spec = g.spec.clone();
        // The generator puts the first emitter at g0/3, the near observer at 2·g0/3 and the
        // far one (with two interfaces) at g0/2: the second emitter goes to 5·g0/12.
        let g0 = spec.interfaces[1].position.clone() - spec.interfaces[0].position.clone();
        let mut second = Emitter::new(spec.interfaces[0].position.clone() + g0 * q(5, 12), el, er);
        second.start_time = start;
        spec = spec.emitter(second);
        let w = spec.build().unwrap();
        prop_assert_eq!(w.emitters().len(), 2);
        let cf = closed(&w);
        let h = q(15, 1);
        let expected = engine_trains(&w, &h);
        let budget = Budget::new().with_horizon(h).with_max_events(u64::MAX);
        let r = cf.render::<Exact>(&budget).unwrap();
        for (x, y) in r.tprfs.iter().zip(&expected) {
            prop_assert_eq!(&x.train, y, "observer {}", x.observer);
        }
        if let Ok(s) = steady_state(&w) {
            for (t, (name, total)) in cf.transfers().iter().zip(&s.observers) {
                prop_assert_eq!(t.observer(), name.as_str());
                prop_assert_eq!(t.steady(), Some(total.clone()));
            }
        }
    }
}

/// Two cavities in cascade: light passes from the right cavity into the left one (the
/// middle wall transmits from the right only) and never back, so Q is a product of two
/// binomials, one per cavity round trip: 1 − a·z^(2·x1/q) with a = r₀r₁/64 (left) and
/// 1 − b·z^(2·x2/q) with b = r₂r₃/64 (right). The observer is inside the left cavity at
/// o/7 of its width. The emitter sits at a third of the right cavity: at its middle the two
/// pulses leave it half a round trip apart with equal weights, P gains the factor
/// 1 + √b·z^(x2/q) and the reduced Q keeps only 1 − √b·z^(x2/q), whose period can then
/// equal the left one (x2 = 2·x1).
fn cascade(r: [i64; 4], x1: i64, x2: i64, o: i64) -> World {
    use tprf::line::Coefficients;
    let c = |r: i64, t: i64| Coefficients::new(q(r, 8), q(t, 8));
    WorldSpec::new("cascade")
        .interface(Interface::partial(q(0, 1), q(r[0], 8), q(0, 1)))
        .interface(Interface::asymmetric(
            q(x1, 1),
            c(r[1], 0),
            c(r[2], 8 - r[2]),
        ))
        .interface(Interface::partial(q(x1 + x2, 1), q(r[3], 8), q(0, 1)))
        .emitter(Emitter::new(q(3 * x1 + x2, 3), q(1, 1), q(1, 1)))
        .observer(Observer::new("left", q(o * x1, 7), q(1, 1), q(1, 2)))
        .build()
        .unwrap()
}

proptest! {
    #![proptest_config(config(32))]

    /// The printed families, expanded term by term, are the train (by the recurrence).
    /// The greedy factoring recognises the two binomials when their periods differ
    /// (x1 ≠ x2) and they share no root; a common root needs |a|^x2 = |b|^x1 (equal moduli
    /// of the roots a^(−1/2x1), b^(−1/2x2)), which is excluded.
    #[test]
    fn families_expand_to_the_train(
        r in [1i64..=7, 1i64..=7, 1i64..=7, 1i64..=7],
        (x1, x2) in (1i64..=3, 1i64..=4).prop_filter("distinct periods", |(a, b)| a != b),
        o in 1i64..=6,
    ) {
        let a = q(r[0] * r[1], 64);
        let b = q(r[2] * r[3], 64);
        prop_assume!(num_traits::pow(a, x2 as usize) != num_traits::pow(b, x1 as usize));
        let w = cascade(r, x1, x2, o);
        let cf = closed(&w);
        let t = &cf.transfers()[0];
        let e = t.expression();
        let f = e.families.clone().ok_or_else(|| TestCaseError::fail(format!("not recognised: {} (Q = {:?})", e.text, t.denominator())))?;
        let horizon = q(40, 1);
        let mut pairs = Vec::new();
        for h in &f.head {
            if h.time <= horizon {
                pairs.push((h.time.clone(), h.weight.clone()));
            }
        }
        for fam in &f.families {
            let (mut time, mut weight) = (fam.first.clone(), fam.coefficient.clone());
            while time <= horizon {
                pairs.push((time.clone(), weight.clone()));
                time += fam.period.clone();
                weight *= fam.ratio.clone();
            }
        }
        let expanded = ImpulseTrain::from_pairs(pairs);
        let budget = Budget::new().with_horizon(horizon).with_max_events(u64::MAX);
        prop_assert_eq!(&expanded, &single(&cf, t, &budget), "{}", e.text);
        prop_assert!(f.families.len() >= 2, "{}", e.text);
    }
}

/// One transfer's train by the recurrence.
fn single(cf: &ClosedForm, t: &Transfer, budget: &Budget) -> ImpulseTrain<Exact> {
    let r = cf.render::<Exact>(budget).unwrap();
    r.tprfs
        .into_iter()
        .find(|x| x.observer == t.observer())
        .unwrap()
        .train
}

// ---------------------------------------------------------------------------------------
// Goupillaud stacks.

/// Power series in exact rationals, truncated at `n` terms.
fn series_mul(a: &[Exact], b: &[Exact], n: usize) -> Vec<Exact> {
    let mut out = vec![Exact::zero(); n];
    for (i, x) in a.iter().enumerate().take(n) {
        for (j, y) in b.iter().enumerate().take(n - i) {
            out[i + j] += x.clone() * y.clone();
        }
    }
    out
}

/// 1 / (1 − a) for a with a₀ = 0, truncated.
fn series_geometric(a: &[Exact], n: usize) -> Vec<Exact> {
    let mut out = vec![Exact::zero(); n];
    out[0] = Exact::one();
    for k in 1..n {
        let mut s = Exact::zero();
        for i in 1..=k.min(a.len() - 1) {
            s += a[i].clone() * out[k - i].clone();
        }
        out[k] = s;
    }
    out
}

/// The Goupillaud/Claerbout layer recursion for intensities (REFERENCE.md §3), from the
/// bottom up, in powers of the round-trip delay z:
/// R_j(z) = R_j + T_j² z R_{j+1}(z) / (1 − R_j z R_{j+1}(z)) for side-symmetric interfaces
/// (R' = R, T = T' = 1 − R) in clear layers.
fn layer_recursion(r: &[Exact], n: usize) -> Vec<Exact> {
    let mut below = vec![Exact::zero(); n];
    below[0] = r[r.len() - 1].clone();
    for rj in r.iter().rev().skip(1) {
        let tj = Exact::one() - rj.clone();
        // z·R_{j+1}
        let mut zr = vec![Exact::zero(); n];
        zr[1..n].clone_from_slice(&below[..n - 1]);
        let loop_gain: Vec<Exact> = zr.iter().map(|x| x.clone() * rj.clone()).collect();
        let geo = series_geometric(&loop_gain, n);
        let mut next: Vec<Exact> = series_mul(&zr, &geo, n)
            .into_iter()
            .map(|x| x * tj.clone() * tj.clone())
            .collect();
        next[0] += rj.clone();
        below = next;
    }
    below
}

/// A stack of side-symmetric interfaces at 0, 1/2, 1, … (round trip 1 in each layer), a
/// boundary at −1, a unit pulse at −1/2 going right and an observer at −1/4 reading
/// left-travelling light (as examples/worlds/reference-stack.json).
fn goupillaud(r: &[Exact]) -> World {
    let mut spec = WorldSpec::new("goupillaud").interface(Interface::boundary(q(-1, 1)));
    for (i, rj) in r.iter().enumerate() {
        spec = spec.interface(Interface::partial(
            q(i as i64, 2),
            rj.clone(),
            Exact::one() - rj.clone(),
        ));
    }
    spec.emitter(Emitter::new(q(-1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("reflection", q(-1, 4), q(0, 1), q(1, 1)))
        .build()
        .unwrap()
}

/// The reflection response at the observer: on q = 1/4 the pulse reaches the stack after
/// 2 quanta and the observer 1 quantum later, so term k of R(z) is w at n = 3 + 4k.
fn check_goupillaud(r: &[Exact], n: usize) -> Result<(), TestCaseError> {
    let cf = closed(&goupillaud(r));
    prop_assert_eq!(cf.time_quantum(), &q(1, 4));
    let t = &cf.transfers()[0];
    let expected = layer_recursion(r, n);
    for (k, rk) in expected.iter().enumerate() {
        prop_assert_eq!(&t.weight(&BigInt::from(3 + 4 * k)), rk, "k = {}", k);
        // Nothing between the round trips.
        prop_assert!(t.weight(&BigInt::from(4 + 4 * k)).is_zero());
    }
    Ok(())
}

#[test]
fn reference_stack_of_section_3() {
    // R = 0.3, 0.1, 0.5, 0.2: 0.3, 0.049, 0.19992, 0.041719…, summing to 0.641536.
    let r = [q(3, 10), q(1, 10), q(1, 2), q(1, 5)];
    check_goupillaud(&r, 24).unwrap();
    let cf = closed(&goupillaud(&r));
    let t = &cf.transfers()[0];
    assert_eq!(t.weight(&BigInt::from(3)), q(3, 10));
    assert_eq!(t.weight(&BigInt::from(7)), q(49, 1000));
    assert_eq!(t.weight(&BigInt::from(11)), q(19992, 100000));
    let w3 = tprf::scalar::exact_to_f64(&t.weight(&BigInt::from(15)));
    assert!((w3 - 0.041719).abs() < 5e-7, "{w3}");
    let steady = tprf::scalar::exact_to_f64(&t.steady().unwrap());
    assert!((steady - 0.641536).abs() < 5e-7, "{steady}");
    // Three layers of round trips of 4 quanta would give degree 12, but the top
    // coefficient of the determinant carries a factor T T′ − R R′ per inner interface (the
    // recursion N′ = R′ D′ + T T′ a² z^2d N with D′ = D − R a² z^2d N), which is
    // 1/4 − 1/4 = 0 for the interface with R = 1/2: the degree is lower.
    let degree = cf.determinant().len() - 1;
    assert!(degree < 12, "{degree}");
    assert!(t.order() <= degree);
}

proptest! {
    #![proptest_config(config(24))]

    /// Random equal-travel-time stacks of 1–6 interfaces: the reflection response equals
    /// the layer recursion for intensities, term by term.
    #[test]
    fn goupillaud_stacks_match_the_layer_recursion(r in prop::collection::vec((1i64..=15).prop_map(|k| q(k, 16)), 1..=6)) {
        check_goupillaud(&r, 20)?;
    }
}

// ---------------------------------------------------------------------------------------
// Bad input.

#[test]
fn lossless_cavity_has_a_pole_on_the_unit_circle() {
    // Two perfect mirrors at ±1: nothing is ever lost.
    let world = WorldSpec::new("lossless")
        .interface(Interface::partial(q(-1, 1), q(1, 1), q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 1), q(0, 1)))
        .emitter(Emitter::new(q(0, 1), q(1, 1), q(1, 1)))
        .observer(Observer::new("o", q(1, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap();
    assert!(steady_state(&world).is_err());
    let cf = closed(&world);
    let t = &cf.transfers()[0];
    // By hand: right-going light at 1/2 arrives at 1/2 + 2k with weight 1 (the left-going
    // pulse reflects at −1 and arrives at 5/2, the right-going one twice… every 2 units,
    // one unit of energy): T(z) = z/(1 − z⁴) on q = 1/2.
    assert_eq!(t.to_string(), "z/(1 − z^4)");
    assert_eq!(t.expression().text, "Σ_{k≥0} δ(t − 1/2 − 2k)");
    assert_eq!(t.steady(), None);
    assert_eq!(t.tail(&q(10, 1)), None);
    let p = t.dominant_pole();
    assert_eq!(p.kind, PoleKind::UnitCircle);
    assert_eq!(p.lower, Some(q(1, 1)));
    assert_eq!(p.upper, Some(q(1, 1)));
    assert_eq!(p.decay_exponent, [0.0, 0.0]);
    // The terms are still there, exactly: w at n = 1 + 4·10⁶ is 1.
    assert_eq!(t.weight(&BigInt::from(4_000_001)), q(1, 1));
    let err = ClosedFormError::NoSteadyState {
        observer: "o".into(),
    };
    assert!(err.to_string().contains("Q(1) = 0"));
}

#[test]
fn too_fine_a_quantum_is_a_clear_error() {
    // Interfaces at 0, 1 and 1 + 10⁻⁹: q = 10⁻⁹, deg Q ≈ 2·10⁹.
    let world = WorldSpec::new("fine")
        .interface(Interface::partial(q(0, 1), q(1, 2), q(1, 2)))
        .interface(Interface::partial(q(1, 1), q(1, 2), q(1, 2)))
        .interface(Interface::partial(
            q(1_000_000_001, 1_000_000_000),
            q(1, 2),
            q(1, 2),
        ))
        .emitter(Emitter::new(q(1, 2), q(1, 1), q(0, 1)))
        .observer(Observer::new("o", q(1, 4), q(0, 1), q(1, 1)))
        .build()
        .unwrap();
    let err = ClosedForm::new(&world, &ClosedFormOptions::default()).unwrap_err();
    let text = err.to_string();
    assert!(
        matches!(err, ClosedFormError::DegreeLimit { limit: 20_000, .. }),
        "{text}"
    );
    assert!(text.contains("max_degree = 20000"), "{text}");
    assert!(text.contains("q = 1/1000000000"), "{text}");
    // A raised limit is honoured up to where it binds.
    let err =
        ClosedForm::new(&world, &ClosedFormOptions::default().with_max_degree(10)).unwrap_err();
    assert!(err.to_string().contains("max_degree = 10"));
}

#[test]
fn recurrence_budget_is_explicit() {
    let cf = closed(&two_walls(&q(1, 1), &q(1, 2), &q(1, 1)));
    assert!(matches!(
        cf.render::<Exact>(&Budget::new()),
        Err(ClosedFormError::NoHorizon)
    ));
    let b = Budget::new().with_horizon(q(10, 1)).with_max_bounces(3);
    assert!(matches!(
        cf.render::<Exact>(&b),
        Err(ClosedFormError::Budget {
            field: "max_bounces",
            ..
        })
    ));
    // 7 recurrence steps in all: the first observer's steps 0..=6 cover t = 1/2 … 7/2 (its
    // terms at 1/2 and 5/2), the second gets none.
    let b = Budget::new().with_horizon(q(100, 1)).with_max_events(7);
    let r = cf.render::<Exact>(&b).unwrap();
    assert_eq!(r.reason, tprf::StopReason::EventLimit);
    assert_eq!(r.tprfs[0].train.len(), 2);
    assert_eq!(r.tprfs[0].missing, Some(q(1, 2)));
}
