//! Regression tests for the correctness fixes of issue 7 (part 5). Every expected value is
//! derived by hand in the comment above it.

use num_traits::Zero;
use tprf::line::{render, Emitter, Interface, Medium, Observer, World, WorldSpec};
use tprf::scalar::ratio;
use tprf::transport::{Element, EnergyLedger};
use tprf::{Budget, Exact, StopReason};

/// The escapes per interface, in order.
fn escaped_by_interface<S: tprf::Scalar>(l: &EnergyLedger<S>) -> Vec<S> {
    l.by_kind_escaped(|e| matches!(e, Element::Interface(_)))
}

/// The absorption per medium, in order.
fn absorbed_by_medium<S: tprf::Scalar>(l: &EnergyLedger<S>) -> Vec<S> {
    l.by_kind_absorbed(|e| matches!(e, Element::Medium(_)))
}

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
    assert_eq!(escaped_by_interface(&r.ledger), vec![q(0, 1), q(1, 2)]);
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
    assert_eq!(escaped_by_interface(&r.ledger), vec![q(1, 2), q(1, 2)]);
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
    assert_eq!(absorbed_by_medium(&r.ledger), vec![q(0, 1), q(0, 1)]);
    assert_eq!(r.ledger.escaped(), q(1, 2));
    assert_eq!(r.ledger.in_flight, q(1, 2));

    // t ≤ 3: the medium has taken its quarter on entry; a quarter is still on its way out.
    let r = run(q(3, 1));
    assert_eq!(r.stop.reason, StopReason::Horizon);
    assert_eq!(absorbed_by_medium(&r.ledger), vec![q(1, 4), q(0, 1)]);
    assert_eq!(r.ledger.escaped(), q(1, 2));
    assert_eq!(r.ledger.in_flight, q(1, 4));

    // t ≤ 4: all settled.
    let r = run(q(4, 1));
    assert_eq!(r.stop.reason, StopReason::Exhausted);
    assert_eq!(absorbed_by_medium(&r.ledger), vec![q(1, 4), q(0, 1)]);
    assert_eq!(
        escaped_by_interface(&r.ledger),
        vec![q(1, 4), q(0, 1), q(1, 2)]
    );
    assert!(r.ledger.in_flight.is_zero());
    assert!(r.ledger.imbalance().is_zero());
}

/// A cavity whose numerators outgrow `u128` within a few bounces, behind which lies a medium
/// of transmittance 0: interfaces at 0 and 1 with R = 1 − 2⁻⁴⁰, T = 2⁻⁴⁰ (the implicit
/// denominator grows by 2⁴⁰ per bounce, so from the fourth bounce on the numerators need more
/// than 128 bits), medium (1, 2) with transmittance 0, a partial interface (R = T = 1/2) at 2,
/// clear vacuum to a virtual end at 3. An emitter at 1/2 sends 1 to the right; an observer
/// "front" at 1/4 reads left-travelling light and "behind" at 5/2 right-travelling light.
///
/// By hand: the pulse bounces in the cavity, arriving at 1 at t = 1/2 + 2m and at 0 at
/// t = 3/2 + 2m (m = 0, 1, …), with R^(2m) and R^(2m+1) respectively. Whatever enters the
/// medium is absorbed there, so nothing ever reaches 2: the only events are the cavity's
/// arrivals, and "behind" sees nothing. "front" reads R^(2m+1) at 5/4 + 2m (bounces 2m + 1).
fn zero_behind_a_deep_cavity() -> World {
    let big = Exact::from_integer(num_bigint::BigInt::from(1u64 << 40));
    let t = Exact::from_integer(1.into()) / big;
    let r = Exact::from_integer(1.into()) - t.clone();
    WorldSpec::new("a transmittance-0 medium behind a deep cavity")
        .interface(Interface::partial(q(0, 1), r.clone(), t.clone()))
        .interface(Interface::partial(q(1, 1), r, t))
        .interface(Interface::partial(q(2, 1), q(1, 2), q(1, 2)))
        .interface(Interface::virtual_at(q(3, 1)))
        .medium(Medium::vacuum())
        .medium(Medium {
            index: q(1, 1),
            transmittance: q(0, 1),
        })
        .medium(Medium::vacuum())
        .emitter(Emitter::new(q(1, 2), q(0, 1), q(1, 1)))
        .observer(Observer::new("front", q(1, 4), q(0, 1), q(1, 1)))
        .observer(Observer::new("behind", q(5, 2), q(1, 1), q(0, 1)))
        .build()
        .unwrap()
}

fn cavity_r() -> Exact {
    let t = Exact::new(1.into(), num_bigint::BigInt::from(1u64 << 40));
    Exact::from_integer(1.into()) - t
}

fn power(x: &Exact, k: u32) -> Exact {
    (0..k).fold(Exact::from_integer(1.into()), |acc, _| acc * x.clone())
}

#[test]
fn zero_weights_past_u128_do_not_propagate() {
    let w = zero_behind_a_deep_cavity();
    let r = cavity_r();
    let t = Exact::from_integer(1.into()) - r.clone();
    let run = render::<Exact>(&w, &Budget::new().with_horizon(q(20, 1))).unwrap();
    // Arrivals at 1 at 1/2, 5/2, …, 37/2 and at 0 at 3/2, 7/2, …, 39/2: ten each up to
    // t = 20 (the next, at 1, is at 41/2).
    assert_eq!(run.stop.events, 20);
    assert_eq!(run.stop.reason, StopReason::Horizon);
    assert_eq!(run.stop.complete_until, Some(q(20, 1)));
    assert!(run.tprfs[1].terms.is_empty());
    let front = run.tprfs[0].terms.terms();
    assert_eq!(front.len(), 10);
    for (m, term) in front.iter().enumerate() {
        let m = m as u32;
        assert_eq!(term.time, q(5, 4) + q(2 * m as i64, 1));
        assert_eq!(term.bounces, 2 * m + 1);
        assert_eq!(term.weight, power(&r, 2 * m + 1));
    }
    // Twenty reflections so far; the medium took T·R^(2m) at each arrival at 1 and T·R^(2m+1)
    // left through 0 at each arrival there.
    assert_eq!(run.ledger.in_flight, power(&r, 20));
    let into_medium: Exact = (0..10).map(|m| t.clone() * power(&r, 2 * m)).sum();
    let out_left: Exact = (0..10).map(|m| t.clone() * power(&r, 2 * m + 1)).sum();
    assert_eq!(run.ledger.absorbed_by(Element::Medium(1)), into_medium);
    assert_eq!(run.ledger.escaped_by(Element::Interface(0)), out_left);
    assert!(run.ledger.imbalance().is_zero());
}

#[test]
fn zero_weight_readings_do_not_count_towards_max_terms() {
    let w = zero_behind_a_deep_cavity();
    let r = cavity_r();
    // Five terms: front's readings m = 0..4, the fifth sent by the arrival at 1 at 17/2. The
    // budget binds before the next event (the arrival at 0 at 19/2), after 5 arrivals at 1
    // and 4 at 0; still in flight is the wavefront reflected nine times.
    let run =
        render::<Exact>(&w, &Budget::new().with_horizon(q(100, 1)).with_max_terms(5)).unwrap();
    assert_eq!(run.stop.reason, StopReason::TermLimit);
    assert_eq!(run.stop.events, 9);
    assert_eq!(run.stop.complete_until, Some(q(19, 2)));
    assert_eq!(run.tprfs[0].terms.len(), 5);
    assert!(run.tprfs[1].terms.is_empty());
    assert_eq!(run.ledger.in_flight, power(&r, 9));
    // The f64 path stops at the same place.
    let fast = render::<f64>(&w, &Budget::new().with_horizon(q(100, 1)).with_max_terms(5)).unwrap();
    assert_eq!(
        (fast.stop.reason, fast.stop.events),
        (StopReason::TermLimit, 9)
    );
}

/// Whether `f` is the correctly rounded (to nearest, ties to even) `f64` of `x`, decided in
/// exact rational arithmetic independently of the conversion: no neighbour of `f` is closer
/// to `x`, and on a tie `f` has an even significand. Infinity is right only beyond
/// f64::MAX + ½ ulp.
fn is_correctly_rounded(x: &Exact, f: f64) -> Result<(), String> {
    let exact = |v: f64| Exact::from_float(v).expect("finite");
    if f.is_infinite() {
        let half_ulp = exact(f64::MAX) - exact(f64::MAX.next_down());
        let limit = exact(f64::MAX) + half_ulp / Exact::from_integer(2.into());
        return if (f > 0.0 && *x >= limit) || (f < 0.0 && *x <= -limit) {
            Ok(())
        } else {
            Err(format!("{f} for {x}"))
        };
    }
    let d = (x - exact(f)).abs();
    for n in [f.next_up(), f.next_down()] {
        if n.is_infinite() {
            continue;
        }
        let dn = (x - exact(n)).abs();
        if dn < d || (dn == d && f.to_bits() & 1 == 1) {
            return Err(format!(
                "{f:e} for {x}: its neighbour {n:e} is nearer or even"
            ));
        }
    }
    Ok(())
}

use num_traits::Signed;
use proptest::prelude::*;
use tprf::scalar::exact_to_f64;

/// A rational of random numerator and denominator (up to 320 bits each) times 2^e,
/// e ∈ [−1200, 1100]: huge, tiny (subnormal and below) and ordinary values.
fn rational() -> impl Strategy<Value = Exact> {
    (
        prop::collection::vec(any::<u32>(), 1..=10),
        prop::collection::vec(any::<u32>(), 1..=10),
        -1200i32..=1100,
        any::<bool>(),
    )
        .prop_filter_map("non-zero denominator", |(n, d, e, negative)| {
            let n = num_bigint::BigInt::from(num_bigint::BigUint::new(n));
            let d = num_bigint::BigInt::from(num_bigint::BigUint::new(d));
            if d.is_zero() {
                return None;
            }
            let two = Exact::from_integer(2.into());
            let scale = if e >= 0 {
                num_traits::pow(two, e as usize)
            } else {
                Exact::from_integer(1.into()) / num_traits::pow(two, (-e) as usize)
            };
            let x = Exact::new(n, d) * scale;
            Some(if negative { -x } else { x })
        })
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 2000,
        failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct(
            "proptest-regressions/regressions.txt",
        ))),
        ..ProptestConfig::default()
    })]

    /// exact_to_f64 is correctly rounded for every magnitude, subnormals included.
    #[test]
    fn exact_to_f64_is_correctly_rounded(x in rational()) {
        let f = exact_to_f64(&x);
        prop_assert!(is_correctly_rounded(&x, f).is_ok(), "{}", is_correctly_rounded(&x, f).unwrap_err());
    }
}

#[test]
fn exact_to_f64_rounds_ties_and_the_extremes_correctly() {
    let two = Exact::from_integer(2.into());
    let p = |e: i32| -> Exact {
        if e >= 0 {
            num_traits::pow(two.clone(), e as usize)
        } else {
            Exact::from_integer(1.into()) / num_traits::pow(two.clone(), (-e) as usize)
        }
    };
    let int = |v: i64| Exact::from_integer(v.into());
    // By hand, with m = 2^-1074 the smallest subnormal (bit pattern 1; subnormal k·m has
    // bits k, and the normal 2^e has exponent bits e + 1023):
    let cases: Vec<(Exact, f64)> = vec![
        // m/2 is a tie between 0 and m: to the even one, 0.
        (p(-1075), 0.0),
        // 3m/2 is a tie between m and 2m: to the even significand, 2m.
        (int(3) * p(-1075), f64::from_bits(2)),
        // Just above m/2 rounds up to m.
        (p(-1075) + p(-1200), f64::from_bits(1)),
        // 2^-1010 and 2^-1073 are exact (normal and subnormal).
        (p(-1010), f64::from_bits(13 << 52)),
        (p(-1073), f64::from_bits(2)),
        // (1/3)·2^-1030 = (2^44/3)·m = 5864062014805.33…·m: a subnormal, to the nearest
        // integer multiple of m, the floor (the remainder 1/3 is below 1/2).
        (p(-1030) / int(3), f64::from_bits((1u64 << 44) / 3)),
        // 1 + 2^-53 is a tie between 1 and 1 + 2^-52: to the even one, 1.
        (int(1) + p(-53), 1.0),
        // 1 + 3·2^-53 is a tie between 1 + 2^-52 and 1 + 2^-51: to 1 + 2^-51.
        (int(1) + int(3) * p(-53), 1.0 + f64::EPSILON * 2.0),
        // f64::MAX exactly, and beyond MAX + ½ ulp: infinity.
        (Exact::from_float(f64::MAX).unwrap(), f64::MAX),
        (p(1024), f64::INFINITY),
        (-p(1024), f64::NEG_INFINITY),
    ];
    for (x, expected) in cases {
        let f = exact_to_f64(&x);
        assert_eq!(
            f.to_bits(),
            expected.to_bits(),
            "{x}: {f:e} != {expected:e}"
        );
        is_correctly_rounded(&x, f).unwrap();
    }
}

/// In `--f64` mode a report's `time_f64` is the exact time (ticks × quantum) correctly
/// rounded. Two walls (R = 1/2) at 0 and 1 around a medium of index 4/3, a pulse at 1/3 to
/// the right, an observer at 3/4 reading right-travelling light: times 5/9 + 8k/3, on the
/// quantum 1/9, which f64 does not hold (the product ticks × fl(1/9) was up to an ulp off).
#[test]
fn f64_report_times_are_the_exact_times_correctly_rounded() {
    let w = WorldSpec::new("two walls in glass")
        .interface(Interface::partial(q(0, 1), q(1, 2), q(0, 1)))
        .interface(Interface::partial(q(1, 1), q(1, 2), q(0, 1)))
        .medium(Medium::with_index(q(4, 3)))
        .emitter(Emitter::new(q(1, 3), q(0, 1), q(1, 1)))
        .observer(Observer::new("o", q(3, 4), q(1, 1), q(0, 1)))
        .build()
        .unwrap();
    let budget = Budget::new().with_horizon(q(300, 1));
    let exact = render::<Exact>(&w, &budget).unwrap();
    let fast = render::<f64>(&w, &budget).unwrap();
    let report = tprf::io::RenderReportV1::new(&w, &budget, &fast, None).unwrap();
    let v: serde_json::Value = serde_json::from_str(&report.to_json()).unwrap();
    let terms = v["observers"][0]["terms"].as_array().unwrap();
    let times = exact.tprfs[0].terms.terms();
    // (300 − 5/9)·3/8 = 112.29…: the terms k = 0..=112.
    assert_eq!(terms.len(), 113);
    assert_eq!(times.len(), 113);
    for (k, (term, t)) in terms.iter().zip(times).enumerate() {
        assert_eq!(t.time, q(5, 9) + q(8 * k as i64, 3));
        let f = term["time_f64"].as_f64().unwrap();
        is_correctly_rounded(&t.time, f).unwrap();
    }
}

/// The noisy layer recovery's world family has at most 8 interfaces; asking for more is an
/// error naming the value (it used to be capped at 8 silently), and so is a horizon that is
/// not a finite number (NaN used to become 1).
#[test]
fn layers_family_rejects_what_it_cannot_do() {
    use tprf::inverse::layers::layers_family;
    use tprf::inverse::ranging::range_sensor;
    let sensor = range_sensor(0.05, "0,0.01,100".parse().unwrap(), 0.0).unwrap();
    let e = layers_family(9, sensor.clone(), 2.0).err().expect("9 > 8");
    assert_eq!(
        e.to_string(),
        "invalid `interfaces` = 9: between 1 and 8 interfaces are supported"
    );
    let e = layers_family(2, sensor.clone(), f64::NAN)
        .err()
        .expect("NaN");
    assert!(e.to_string().starts_with("invalid `horizon` = NaN"), "{e}");
    let e = layers_family(2, sensor.clone(), f64::INFINITY)
        .err()
        .expect("inf");
    assert!(e.to_string().starts_with("invalid `horizon` = inf"), "{e}");
    assert!(layers_family(8, sensor, 2.0).is_ok());
}

/// A render horizon beyond the `f64` range is exact, and the render to it holds the whole
/// train; bins that far out are refused with an error that names them (their `f64` edges
/// would not be finite, and the solvers work on those edges). By hand: a horizon of
/// 3·10³⁰⁸ + 1; the first-surface world (depth 3/4, R = 3/10) gives its first return at
/// 2·3/4 + 1/1024 (emitter at 0, observer at −1/1024), and the render to the horizon equals
/// the render with no horizon at all (the same bounce limit): nothing is cut. (Before the
/// bins were bounded, the solve paths computed such a horizon in `f64`, got infinity and
/// rendered an empty train.)
#[test]
fn a_horizon_beyond_the_f64_range_is_exact_and_renders_the_whole_train() {
    use tprf::sensor::Bins;
    let horizon = tprf::parse_exact("3e308").unwrap() + ratio(1, 1);
    let w = tprf::inverse::ranging::first_surface_world(0.75, 0.3, None).unwrap();
    let bounded = Budget::new().with_max_bounces(16);
    let to_horizon = render::<f64>(&w, &bounded.clone().with_horizon(horizon)).unwrap();
    let whole = render::<f64>(&w, &bounded).unwrap();
    assert_eq!(to_horizon.tprfs[0].terms, whole.tprfs[0].terms);
    let first = &to_horizon.tprfs[0].terms.terms()[0];
    assert_eq!(first.time, ratio(3, 2) + ratio(1, 1024));
    // Bins ending at 3·10³⁰⁸ are refused by name, in the library and in `tprf solve`.
    let e = "0,1e308,3".parse::<Bins>().unwrap_err().to_string();
    assert!(e.contains("bins end") && e.contains("1e100"), "{e}");
    let dir = std::env::temp_dir().join(format!("tprf-regressions-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("range-world.json");
    std::fs::write(&path, serde_json::to_string(w.spec()).unwrap()).unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(["solve", "range", "--simulate"])
        .arg(&path)
        .args(["--bins", "0,1e308,3", "--sigma", "0.01"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("bins") && err.contains("1e100"), "{err}");
}

/// Worlds on fine quanta (positions written as long decimals) run on wider ticks (`i128`,
/// then arbitrary precision) and give the same exact trains as the path-by-path walk, which
/// does not use ticks at all.
#[test]
fn fine_quanta_give_the_same_trains_as_the_unmerged_walk() {
    use tprf::line::unmerged_render;
    for (digits, positions) in [
        // 16 digits: the quantum is 10⁻¹⁶ and the reach over 2³² hops needs i128.
        (
            16,
            [
                "0.7727916100381888",
                "1.3141592653589793",
                "2.0000000000000001",
            ],
        ),
        // 40 digits: the quantum is 10⁻⁴⁰, beyond i128 with any horizon: BigInt ticks.
        (
            40,
            [
                "0.7727916100381887123456789012345678901234",
                "1.3141592653589793238462643383279502884197",
                "2.0000000000000000000000000000000000000001",
            ],
        ),
    ] {
        let p = |s: &str| tprf::parse_exact(s).unwrap();
        let w = WorldSpec::new("fine")
            .interface(Interface::virtual_at(q(0, 1)))
            .interface(Interface::partial(p(positions[0]), q(1, 4), q(3, 4)))
            .interface(Interface::partial(p(positions[1]), q(1, 2), q(1, 2)))
            .interface(Interface::partial(p(positions[2]), q(1, 3), q(1, 3)))
            .medium(Medium::vacuum())
            .medium(Medium::with_index(q(3, 2)))
            .medium(Medium::vacuum())
            .emitter(Emitter::new(q(1, 4), q(0, 1), q(1, 1)))
            .observer(Observer::new("o", q(1, 2), q(0, 1), q(1, 1)))
            .build()
            .unwrap();
        let bounces = 7;
        let merged = render::<Exact>(&w, &Budget::new().with_max_bounces(bounces)).unwrap();
        let fast = render::<f64>(&w, &Budget::new().with_max_bounces(bounces)).unwrap();
        let naive = unmerged_render::<Exact>(&w, bounces, 1_000_000);
        assert_eq!(merged.tprfs[0].terms, naive.trains[0], "{digits} digits");
        assert_eq!(merged.stop.reason, StopReason::BounceLimit);
        // The quantum: 1/(2·10^digits), from the glass layer: its thickness has an odd last
        // digit, so 3/2 of it needs one more halving.
        let ten = num_bigint::BigInt::from(10);
        let expected = Exact::new(1.into(), num_traits::pow(ten, digits) * 2);
        assert_eq!(merged.time_quantum, Some(expected), "{digits} digits");
        let times: Vec<_> = fast.tprfs[0]
            .terms
            .terms()
            .iter()
            .map(|t| &t.time)
            .collect();
        let exact: Vec<_> = merged.tprfs[0]
            .terms
            .terms()
            .iter()
            .map(|t| &t.time)
            .collect();
        assert_eq!(times, exact);
    }
}

/// The f64 path does not depend on the resolution of the time quantum: a 12-interface stack
/// on gaps k/1024, and the same stack with its observer moved by 10⁻¹⁶ or 10⁻⁴⁰ (a quantum
/// of 10⁻¹⁶ or 10⁻⁴⁰ instead of 2⁻⁹, whose ticks need `i128` or 256 bits), run the same
/// series: the moved observer only shifts every reading by the same amount. So the three
/// renders must have the same events, peak live wavefronts and stop, bit-identical `f64`
/// weights, and times shifted by exactly the move. (They used to differ: fine quanta ran on a
/// heap that merged wavefronts as they were queued, which changed the peak count and the
/// order of the `f64` sums.) Exact mode likewise has the same events and exact weights.
#[test]
fn the_f64_path_does_not_depend_on_the_quantum_resolution() {
    const GAPS: [i64; 11] = [700, 1100, 900, 1300, 600, 1000, 800, 1200, 1500, 650, 950];
    let stack = |observer: Exact| {
        let mut spec = WorldSpec::new("stack").interface(Interface::virtual_at(q(0, 1)));
        let mut x = q(4, 1);
        for (i, r) in [20i64, 64, 33, 90, 41, 128, 17, 77, 50, 101, 60, 12]
            .iter()
            .enumerate()
        {
            spec = spec.interface(Interface::partial(x.clone(), q(*r, 256), q(256 - r, 256)));
            if let Some(g) = GAPS.get(i) {
                x += q(*g, 1024);
            }
        }
        spec.emitter(Emitter::new(q(1, 1), q(0, 1), q(1, 1)))
            .observer(Observer::new("front", observer, q(0, 1), q(1, 1)))
            .build()
            .unwrap()
    };
    let p = |s: &str| tprf::parse_exact(s).unwrap();
    let coarse = stack(q(2, 1));
    let budget = Budget::new().with_max_events(30_000);
    let reference = render::<f64>(&coarse, &budget).unwrap();
    let exact_reference = render::<Exact>(&coarse, &budget).unwrap();
    // The gaps are multiples of 50/1024 = 25/512 and the other lengths integers: 1/512.
    assert_eq!(reference.time_quantum, Some(q(1, 512)));
    assert_eq!(reference.stop.reason, StopReason::EventLimit);
    for moved in [
        "0.0000000000000001",
        "0.0000000000000000000000000000000000000001",
    ] {
        let moved = p(moved);
        let world = stack(q(2, 1) + moved.clone());
        let r = render::<f64>(&world, &budget).unwrap();
        assert!(r.time_quantum.as_ref().unwrap() <= &moved, "{moved}");
        assert_eq!(r.stop, reference.stop, "{moved}");
        let (a, b) = (reference.tprfs[0].terms.terms(), r.tprfs[0].terms.terms());
        assert_eq!(a.len(), b.len(), "{moved}");
        for (x, y) in a.iter().zip(b) {
            // Light read from the right arrives earlier when the observer moves right.
            assert_eq!(y.time.clone() + moved.clone(), x.time, "{moved}");
            assert_eq!(x.bounces, y.bounces);
            assert_eq!(x.weight.to_bits(), y.weight.to_bits(), "{moved}");
        }
        let e = render::<Exact>(&world, &budget).unwrap();
        assert_eq!(e.stop, exact_reference.stop, "{moved}");
        let weights = |r: &tprf::Render<Exact, Exact>| -> Vec<Exact> {
            r.tprfs[0]
                .terms
                .terms()
                .iter()
                .map(|t| t.weight.clone())
                .collect()
        };
        assert_eq!(weights(&e), weights(&exact_reference), "{moved}");
    }
}
