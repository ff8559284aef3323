//! Renders the seed's two-wall world exactly and prints each observer's impulse train and
//! the energy ledger (emitted = absorbed + escaped + in flight, exactly).
//!
//! Run with `cargo run --release --example render`.

use tprf::line::render;
use tprf::{format_exact, parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let world = tprf::builtin::world("seed-two-walls").ok_or("no built-in seed world")?;
    let budget = Budget::new().with_horizon(parse_exact("12")?);
    let r = render::<Exact>(&world, &budget)?;
    println!(
        "{}: stopped by {:?} after {} events",
        world.name(),
        r.stop.reason,
        r.stop.events
    );
    for tprf in &r.tprfs {
        println!("observer {}:", tprf.observer);
        for t in tprf.terms.terms() {
            println!(
                "  t = {:>5}  k = {:>2}  w = {}",
                format_exact(&t.time),
                t.bounces,
                format_exact(&t.weight)
            );
        }
        println!("  total {}", format_exact(&tprf.terms.total_weight()));
    }
    let l = &r.ledger;
    println!(
        "ledger: emitted {} = absorbed {} + escaped {} + in flight {}",
        format_exact(&l.emitted),
        format_exact(&l.absorbed()),
        format_exact(&l.escaped()),
        format_exact(&l.in_flight)
    );
    // The seed's train, by hand: the k-th echo at (4k + 1)/2 with weight 2^−k.
    let first = &r.tprfs[0].terms.train();
    for (k, t) in first.terms().iter().enumerate() {
        let k = k as i64;
        assert_eq!(t.time, tprf::scalar::ratio(4 * k + 1, 2));
        assert_eq!(t.weight, tprf::scalar::ratio(1, 1 << k));
    }
    if !num_traits::Zero::is_zero(&l.imbalance()) {
        return Err("the exact ledger does not balance".into());
    }
    Ok(())
}
