//! How the exact steady state scales with the number of interfaces: the banded solve of
//! `tprf::line::steady_state` on stacks of 10³, 10⁴ and 10⁵ interfaces, timed, with the
//! size of the exact answer.
//!
//! ```text
//! cargo run --release --example steady_scaling            # 10³, 10⁴, 10⁵
//! cargo run --release --example steady_scaling -- 1000000 # any sizes
//! ```
//!
//! Two stacks: the lossless pile of plates (R = T = 1/2: the exact answer n/(n+1) stays
//! small) and an absorbing stack (R = 1/4, T = 1/2: the exact values' denominators grow by
//! a few digits per interface, so each exact operation costs more as n grows).

use std::time::Instant;
use tprf::line::{steady_state, Emitter, Interface, Observer, WorldSpec};
use tprf::scalar::ratio;

fn stack(n: i64, r: (i64, i64), t: (i64, i64)) -> WorldSpec {
    let mut spec = WorldSpec::new("stack").interface(Interface::virtual_at(ratio(0, 1)));
    for k in 1..=n {
        spec = spec.interface(Interface::partial(
            ratio(k, 1),
            ratio(r.0, r.1),
            ratio(t.0, t.1),
        ));
    }
    spec.emitter(Emitter::new(ratio(1, 2), ratio(0, 1), ratio(1, 1)))
        .observer(Observer::new("back", ratio(1, 4), ratio(0, 1), ratio(1, 1)))
}

fn main() {
    let sizes: Vec<i64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let sizes = if sizes.is_empty() {
        vec![1_000, 10_000, 100_000]
    } else {
        sizes
    };
    println!(
        "{:<22} {:>9} {:>10} {:>10} {:>14}",
        "stack", "interfaces", "build (s)", "steady (s)", "answer digits"
    );
    for (name, r, t, max) in [
        ("lossless R = T = 1/2", (1, 2), (1, 2), i64::MAX),
        ("absorbing R=1/4 T=1/2", (1, 4), (1, 2), 3_000),
    ] {
        for &n in &sizes {
            if n > max {
                println!(
                    "{name:<22} {n:>9} {:>10} {:>10} {:>14}",
                    "-", "skipped", "-"
                );
                continue;
            }
            let t0 = Instant::now();
            let world = stack(n, r, t).build().expect("a valid stack");
            let built = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let s = steady_state(&world).expect("a steady state");
            let solved = t1.elapsed().as_secs_f64();
            let answer = &s.observers[0].1;
            let digits = answer.denom().to_string().len();
            assert_eq!(s.ledger.emitted, s.ledger.absorbed() + s.ledger.escaped());
            println!("{name:<22} {n:>9} {built:>10.3} {solved:>10.3} {digits:>14}");
        }
    }
}
