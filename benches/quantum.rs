//! Cost against the resolution of the time quantum (run with `cargo bench --bench quantum`).
//!
//! The engine merges on exact integer ticks of the world's time quantum (the rational gcd of
//! every optical length). Positions written as arbitrary decimals give a very fine quantum;
//! this benchmark shows what that costs.
//!
//! 1. The same random 100-interface stack (dyadic reflectances k/256) with dyadic gaps
//!    (multiples of 2⁻¹⁰ in [1/2, 3/2]) and with random 16-digit decimal gaps in the same
//!    range, rendered in f64 and exact mode for a fixed number of propagation events:
//!    events per second on one core.
//! 2. The range matcher's kind of world, a 10-interface stack (gaps k/10) whose first
//!    interface sits on 2⁻¹⁰ or on 2⁻²⁰, rendered in f64 to 24 bounces and a horizon of 8.4:
//!    time per render.
//!
//! Each figure is the best of several runs, timed with `std::time::Instant`.

mod common;
use common::best_of;

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use tprf::line::{render, Emitter, Interface, Observer, World, WorldSpec};
use tprf::scalar::ratio;
use tprf::{format_exact, parse_exact, Budget, Exact, Scalar};

/// A stack of `n` side-symmetric lossless interfaces with dyadic reflectances k/256, the first
/// at 4 and then gaps drawn by `gap`, with an emitter at 1 and an observer at `observer` in
/// front of it.
fn stack(n: usize, seed: u64, gap: impl Fn(&mut StdRng) -> Exact, observer: &Exact) -> World {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut spec = WorldSpec::new("random stack").interface(Interface::virtual_at(ratio(0, 1)));
    let mut x = ratio(4, 1);
    for _ in 0..n {
        let r = rng.random_range(8..=128);
        spec = spec.interface(Interface::partial(
            x.clone(),
            ratio(r, 256),
            ratio(256 - r, 256),
        ));
        x += gap(&mut rng);
    }
    spec.emitter(Emitter::new(ratio(1, 1), ratio(0, 1), ratio(1, 1)))
        .observer(Observer::new(
            "front",
            observer.clone(),
            ratio(0, 1),
            ratio(1, 1),
        ))
        .build()
        .expect("valid stack")
}

/// A gap k/1024 in [1/2, 3/2].
fn dyadic_gap(rng: &mut StdRng) -> Exact {
    ratio(rng.random_range(512..=1536), 1024)
}

/// A gap with 16 random decimal digits in [1/2, 3/2] (e.g. 0.7727916100381887).
fn decimal_gap(rng: &mut StdRng) -> Exact {
    let scale = 10_000_000_000_000_000i64; // 10^16
    ratio(rng.random_range(scale / 2..=3 * scale / 2), scale)
}

fn throughput<S: Scalar>(name: &str, world: &World, events: u64, runs: usize) {
    let budget = Budget::new().with_max_events(events);
    let (t, r) = best_of(runs, || render::<S>(world, &budget).expect("renders"));
    let quantum = r
        .time_quantum
        .as_ref()
        .map(format_exact)
        .unwrap_or_default();
    let quantum = if quantum.len() > 24 {
        format!("1/{}…({} chars)", &quantum[2..8], quantum.len())
    } else {
        quantum
    };
    println!(
        "| {:<10} | {:<5} | {:<22} | {:>9} | {:>9} | {:>9} | {:>8.3} | {:>12.0} |",
        name,
        S::MODE,
        quantum,
        r.stop.events,
        r.tprfs[0].terms.len(),
        r.stop.peak_live_wavefronts,
        t.as_secs_f64(),
        r.stop.events as f64 / t.as_secs_f64(),
    );
}

/// The matcher benchmark's stack: the first interface at `d0`, then gaps k/10.
fn matcher_stack(d0: Exact) -> World {
    const GAPS: [i64; 9] = [3, 2, 4, 2, 4, 3, 3, 2, 4];
    const R: [i64; 10] = [51, 26, 38, 77, 26, 64, 51, 26, 77, 128];
    let mut spec = WorldSpec::new("matcher stack")
        .interface(Interface::boundary(ratio(-1, 1)))
        .emitter(Emitter::new(ratio(0, 1), ratio(0, 1), ratio(1, 1)))
        .observer(Observer::new(
            "sensor",
            ratio(-1, 1024),
            ratio(0, 1),
            ratio(1, 1),
        ));
    let mut p = d0;
    for (i, r) in R.iter().enumerate() {
        spec = spec.interface(Interface::partial(
            p.clone(),
            ratio(*r, 256),
            ratio(256 - r, 256),
        ));
        if i < GAPS.len() {
            p += ratio(GAPS[i], 10);
        }
    }
    spec.build().expect("valid stack")
}

fn main() {
    // cargo bench passes --bench; ignore arguments.
    println!("## The same 100-interface stack on a coarse and on a fine quantum (one core)\n");
    println!("| positions  | mode  | quantum                | events    | terms     | peak live | seconds  | events/s     |");
    println!("|------------|-------|------------------------|-----------|-----------|-----------|----------|--------------|");
    let two = ratio(2, 1);
    let dyadic = stack(100, 1, dyadic_gap, &two);
    let decimal = stack(100, 1, decimal_gap, &two);
    // The dyadic stack with its observer moved by 10⁻¹⁶ or 10⁻⁴⁰: the same merges, events
    // and terms as the dyadic stack (every reading moves by the same amount), on a quantum of
    // 10⁻¹⁶ (ticks in i128) or 10⁻⁴⁰ (arbitrary-precision ticks).
    let o16 = parse_exact("2.0000000000000001").expect("decimal");
    let o40 = parse_exact("2.0000000000000000000000000000000000000001").expect("decimal");
    let fine16 = stack(100, 1, dyadic_gap, &o16);
    let fine40 = stack(100, 1, dyadic_gap, &o40);
    let worlds = [
        ("dyadic", &dyadic),
        ("decimal", &decimal),
        ("dyadic+16", &fine16),
        ("dyadic+40", &fine40),
    ];
    for (name, world) in worlds {
        throughput::<f64>(name, world, 2_000_000, 2);
    }
    for (name, world) in worlds {
        throughput::<Exact>(name, world, 200_000, 2);
    }

    println!("\n## The matcher's 10-interface stack, first interface on 2^-10 or 2^-20 (f64)\n");
    println!("| first interface | quantum        | events | terms | ms per render |");
    println!("|-----------------|----------------|--------|-------|---------------|");
    let budget = Budget::new()
        .with_horizon(ratio(42, 5))
        .with_max_bounces(24);
    for (label, d0) in [
        ("1229/1024", ratio(1229, 1024)),
        ("1258291/2^20", ratio(1_258_291, 1 << 20)),
    ] {
        let world = matcher_stack(d0);
        let (t, r) = best_of(20, || render::<f64>(&world, &budget).expect("renders"));
        println!(
            "| {:<15} | {:<14} | {:>6} | {:>5} | {:>13.3} |",
            label,
            r.time_quantum
                .as_ref()
                .map(format_exact)
                .unwrap_or_default(),
            r.stop.events,
            r.tprfs[0].terms.len(),
            t.as_secs_f64() * 1e3
        );
    }
}
