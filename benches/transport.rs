//! Transport benchmarks (run with `cargo bench --bench transport`).
//!
//! 1. A random 100-interface stack rendered until 10⁶ output terms in f64 mode, and 10⁵ in
//!    exact mode (dyadic coefficients): propagation events per second on one core.
//! 2. Memory: the peak number of live wavefronts against the number of paths explored.
//! 3. Naive (unmerged, path by path) against merged propagation: 16 interfaces to 24
//!    bounces, equally and randomly spaced.
//!
//! Each figure is the best of several runs, timed with `std::time::Instant`.

mod common;
use common::{best_of, stack};

use rand::Rng;
use tprf::line::{render, unmerged_render, World};
use tprf::{Budget, Exact, Scalar};

fn throughput<S: Scalar>(world: &World, terms: usize, runs: usize) {
    let budget = Budget::new()
        .with_max_terms(terms)
        .with_max_events(u64::MAX);
    let (t, r) = best_of(runs, || render::<S>(world, &budget).expect("renders"));
    let events = r.stop.events;
    println!(
        "| {:<5} | {:>9} | {:>11} | {:>8.3} | {:>12.0} | {:>12} | {:?} |",
        S::MODE,
        r.tprfs[0].terms.len(),
        events,
        t.as_secs_f64(),
        events as f64 / t.as_secs_f64(),
        r.stop.peak_live_wavefronts,
        r.stop.reason
    );
}

fn main() {
    // cargo bench passes --bench; ignore arguments.
    let world = stack(100, 1, |rng| rng.random_range(1..=1000));
    println!("## Random 100-interface stack until 10^6 output terms (one core)\n");
    println!("| mode  | terms     | events      | seconds  | events/s     | peak live    | stop |");
    println!("|-------|-----------|-------------|----------|--------------|--------------|------|");
    throughput::<f64>(&world, 1_000_000, 1);
    // Exact mode to 10^5 terms: at 10^6 the ~19 million live wavefronts with numerators of
    // hundreds of bits need more memory than a shared 24 GiB machine has to spare.
    throughput::<Exact>(&world, 100_000, 1);

    println!("\n## Naive (unmerged) against merged propagation, 16 interfaces\n");
    println!("| spacing | bounces | naive events | naive s | merged events | merged s | peak live | output terms |");
    println!("|---------|---------|--------------|---------|---------------|----------|-----------|--------------|");
    for (name, world) in [
        ("equal", stack(16, 2, |_| 10)),
        ("random", stack(16, 3, |rng| rng.random_range(1..=1000))),
    ] {
        for bounces in [8u32, 12, 16, 20, 24] {
            let (tn, naive) = best_of(1, || unmerged_render::<f64>(&world, bounces, 2_000_000_000));
            let budget = Budget::new()
                .with_max_bounces(bounces)
                .with_max_events(u64::MAX);
            let (tm, merged) = best_of(3, || render::<f64>(&world, &budget).expect("renders"));
            // Both sum the same series: the same terms.
            assert_eq!(naive.trains[0].len(), merged.tprfs[0].terms.len());
            println!(
                "| {:<7} | {:>7} | {:>12} | {:>7.3} | {:>13} | {:>8.4} | {:>9} | {:>12} |",
                name,
                bounces,
                naive.events,
                tn.as_secs_f64(),
                merged.stop.events,
                tm.as_secs_f64(),
                merged.stop.peak_live_wavefronts,
                merged.tprfs[0].terms.len()
            );
        }
    }
}
