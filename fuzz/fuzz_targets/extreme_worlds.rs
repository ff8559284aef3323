//! A structured generator of valid-but-extreme worlds: huge and tiny numbers, many
//! elements, incommensurate positions. Each world is built, validated, rendered in both
//! modes under explicit budgets (events, terms, bounces) and solved for its steady state
//! under a digit budget; runs stop by their budgets, the exact ledger balances, and every
//! report either writes or is refused with a named field, never a panic or a null.
#![no_main]

use arbitrary::Arbitrary;
use libfuzzer_sys::fuzz_target;
use num_traits::Signed;
use tprf::line::steady::steady_state_within;
use tprf::line::{Coefficients, Emitter, Interface, Medium, Observer, WorldSpec};
use tprf::scalar::ratio;
use tprf::{Budget, Exact};

/// A number from a generator choice: small rationals, powers of ten up to the 10¹⁰⁰ limit
/// (and beyond, to exercise the check), and incommensurate fractions.
#[derive(Arbitrary, Debug, Clone, Copy)]
enum Num {
    Small(i8, u8),
    Power(i8),
    Odd(u16, u16),
}

fn value(n: Num) -> Exact {
    match n {
        Num::Small(p, q) => ratio(p as i64, q.max(1) as i64),
        Num::Power(e) => {
            let e = e as i32; // −128 … 127: a few beyond ±100 on purpose
            let ten = num_traits::pow(Exact::from_integer(10.into()), e.unsigned_abs() as usize);
            if e >= 0 {
                ten
            } else {
                Exact::from_integer(1.into()) / ten
            }
        }
        Num::Odd(p, q) => ratio(p as i64 * 7919 + 1, q as i64 * 104_729 + 3),
    }
}

fn fraction(n: u8) -> Exact {
    ratio(n as i64, 255)
}

#[derive(Arbitrary, Debug)]
struct Layer {
    gap: Num,
    kind: u8,
    r: u8,
    t: u8,
    r2: u8,
    t2: u8,
    index: Num,
    absorbing: bool,
}

#[derive(Arbitrary, Debug)]
struct Generated {
    layers: Vec<Layer>,
    emitters: Vec<(u8, Num, Num, Num)>,
    observers: Vec<(u8, Num, Num)>,
    f64_mode: bool,
    bounces: u8,
}

fuzz_target!(|g: Generated| {
    if g.layers.is_empty() || g.layers.len() > 400 {
        return;
    }
    let mut spec = WorldSpec::new("extreme");
    let mut x = Exact::from_integer(0.into());
    let mut clear = Vec::new();
    for (i, l) in g.layers.iter().enumerate() {
        let gap = value(l.gap);
        if gap <= Exact::from_integer(0.into()) {
            return;
        }
        if i > 0 {
            x += &gap;
        }
        // Keep R + T ≤ 1 by construction: T ≤ 1 − R.
        let c = |r: u8, t: u8| {
            let r = fraction(r);
            let t = fraction(t) * (Exact::from_integer(1.into()) - r.clone());
            Coefficients::new(r, t)
        };
        spec = spec.interface(match l.kind % 5 {
            0 => Interface::virtual_at(x.clone()),
            1 => Interface::fresnel(x.clone()),
            2 => Interface::asymmetric(x.clone(), c(l.r, l.t), c(l.r2, l.t2)),
            3 if i + 1 == g.layers.len() => Interface::boundary(x.clone()),
            _ => Interface::asymmetric(x.clone(), c(l.r, l.t), c(l.r, l.t)),
        });
        if i > 0 {
            let index = value(l.index).abs();
            let transmittance = if l.absorbing {
                ratio(9, 10)
            } else {
                ratio(1, 1)
            };
            clear.push(!l.absorbing);
            spec = spec.medium(Medium {
                index: if index > Exact::from_integer(0.into()) {
                    index
                } else {
                    ratio(1, 1)
                },
                transmittance,
            });
        }
    }
    let positions: Vec<Exact> = spec.interfaces.iter().map(|i| i.position.clone()).collect();
    // Points at incommensurate fractions of a clear medium.
    let point = |k: u8, salt: i64| -> Option<Exact> {
        let clear_media: Vec<usize> = (0..clear.len()).filter(|&j| clear[j]).collect();
        let j = *clear_media.get(k as usize % clear_media.len().max(1))?;
        let f = ratio(salt * 2 + 1, 1009);
        Some(positions[j].clone() + (positions[j + 1].clone() - positions[j].clone()) * f)
    };
    for (n, (k, l, r, t0)) in g.emitters.iter().take(8).enumerate() {
        if let Some(p) = point(*k, n as i64) {
            let mut e = Emitter::new(p, value(*l).abs(), value(*r).abs());
            e.start_time = value(*t0).abs();
            spec = spec.emitter(e);
        }
    }
    for (n, (k, l, r)) in g.observers.iter().take(8).enumerate() {
        if let Some(p) = point(*k, 100 + n as i64) {
            spec = spec.observer(Observer::new(
                &format!("o{n}"),
                p,
                value(*l).abs(),
                value(*r).abs(),
            ));
        }
    }
    let Ok(world) = spec.build() else {
        return; // refused with a named field (out of range, coincident, …)
    };
    let budget = Budget::new()
        .with_max_bounces(g.bounces as u32 % 16)
        .with_max_events(5_000)
        .with_max_terms(5_000);
    if g.f64_mode {
        if let Ok(r) = tprf::line::render::<f64>(&world, &budget) {
            if let Ok(report) = tprf::io::RenderReport::new(world.name(), &budget, &r, None) {
                let _ = tprf::io::json::to_json(&report);
            }
        }
    } else if let Ok(r) = tprf::line::render::<Exact>(&world, &budget) {
        assert!(num_traits::Zero::is_zero(&r.ledger.imbalance()));
        let steady = steady_state_within(&world, 300).ok();
        if let Some(s) = &steady {
            assert_eq!(s.ledger.emitted, s.ledger.absorbed() + s.ledger.escaped());
        }
        let report = tprf::io::RenderReport::new(world.name(), &budget, &r, steady.as_ref())
            .expect("the steady state is this world's and a 1D render has no continuous terms");
        if let Err(e) = tprf::io::json::to_json(&report) {
            assert!(!e.path.is_empty(), "a refused report names its field: {e}");
        }
    }
});
