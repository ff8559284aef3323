//! Closed-form benchmarks (run with `cargo bench --bench closed_form`; one core).
//!
//! 1. P/Q for stacks of 4, 10, 30 and 100 interfaces (equal layers, and random integer
//!    layers), with deg Q and the coefficient sizes.
//! 2. The recurrence (terms per second) against the event engine (events and terms per
//!    second) on the 10-interface stack up to the same horizons, f64 and exact; the
//!    crossover is the horizon beyond which the recurrence, including the P/Q solve, wins.
//! 3. Single terms wₙ on the 10-interface stack: exact for n up to 10⁵, and the certified
//!    enclosure of w_(10⁹).
//!
//! Each figure is the best of several runs, timed with `std::time::Instant`.

mod common;
use common::{best_of, stack};

use num_bigint::BigInt;
use rand::Rng;
use tprf::line::closed_form::{ClosedForm, ClosedFormOptions};
use tprf::line::{render, World};
use tprf::scalar::ratio;
use tprf::{Budget, Exact, Scalar};

fn solve_table() {
    println!("## P/Q for stacks (q = 1)\n");
    println!("| layers | interfaces | deg det | deg Q | deg P | coefficient bits | seconds |");
    println!("|--------|------------|---------|-------|-------|------------------|---------|");
    for (name, gaps) in [("equal", false), ("random 1–8", true)] {
        for n in [4usize, 10, 30, 100] {
            let world = if gaps {
                stack(n, 7, |rng| rng.random_range(1..=8))
            } else {
                stack(n, 7, |_| 1)
            };
            let runs = if n >= 100 { 1 } else { 3 };
            let (t, cf) = best_of(runs, || {
                ClosedForm::new(&world, &ClosedFormOptions::default()).expect("within the limit")
            });
            let tr = &cf.transfers()[0];
            println!(
                "| {:<10} | {:>10} | {:>7} | {:>5} | {:>5} | {:>16} | {:>7.3} |",
                name,
                n,
                cf.determinant().len() - 1,
                tr.order(),
                tr.numerator().len().saturating_sub(1),
                tr.coefficient_bits(),
                t.as_secs_f64()
            );
        }
    }
}

fn race<S: Scalar>(world: &World, horizons: &[i64]) {
    for h in horizons {
        let horizon = ratio(*h, 1);
        let budget = Budget::new()
            .with_horizon(horizon.clone())
            .with_max_events(u64::MAX);
        let runs = if *h >= 1000 { 1 } else { 3 };
        let (te, engine) = best_of(runs, || render::<S>(world, &budget).expect("renders"));
        let (ts, cf) = best_of(runs, || {
            ClosedForm::new(world, &ClosedFormOptions::default()).expect("within the limit")
        });
        let (tr, series) = best_of(runs, || cf.render::<S>(&budget).expect("renders"));
        let engine_terms = engine.tprfs[0].terms.train().len();
        let series_terms = series.tprfs[0].train.len();
        assert_eq!(engine_terms, series_terms, "the same train");
        let total = ts + tr;
        println!(
            "| {:<5} | {:>7} | {:>7} | {:>10} | {:>8.4} | {:>12.0} | {:>10.0} | {:>8.4} | {:>8.4} | {:>10.0} | {} |",
            S::MODE,
            h,
            series_terms,
            engine.stop.events,
            te.as_secs_f64(),
            engine.stop.events as f64 / te.as_secs_f64(),
            engine_terms as f64 / te.as_secs_f64(),
            ts.as_secs_f64(),
            tr.as_secs_f64(),
            series.steps as f64 / tr.as_secs_f64(),
            if total < te { "recurrence" } else { "engine" }
        );
    }
}

fn race_table() {
    let world = stack(10, 7, |rng| rng.random_range(1..=8));
    println!("\n## Recurrence against the event engine, 10-interface random stack\n");
    println!("| mode  | horizon | terms   | events     | engine s | events/s     | terms/s    | P/Q s    | recur. s | steps/s    | faster |");
    println!("|-------|---------|---------|------------|----------|--------------|------------|----------|----------|------------|--------|");
    race::<f64>(&world, &[30, 100, 300, 1000, 3000, 10_000]);
    race::<Exact>(&world, &[30, 100, 300, 1000]);
}

fn single_terms() {
    let world = stack(10, 7, |rng| rng.random_range(1..=8));
    let cf = ClosedForm::new(&world, &ClosedFormOptions::default()).expect("within the limit");
    let t = &cf.transfers()[0];
    println!(
        "\n## Single terms on the 10-interface random stack (deg Q = {})\n",
        t.order()
    );
    println!("| n | method | seconds | value |");
    println!("|---|--------|---------|-------|");
    // Terms arrive at odd times only (odd start, even round trips): n odd.
    for n in [1_001u64, 3_001, 10_001] {
        let nn = BigInt::from(n);
        let (te, w) = best_of(1, || t.weight(&nn));
        let bits = w.numer().bits() + w.denom().bits();
        println!(
            "| {n} | exact | {:.4} | {} bits, ≈ {:.6e} |",
            te.as_secs_f64(),
            bits,
            tprf::scalar::exact_to_f64(&w)
        );
        let (ti, e) = best_of(3, || t.weight_enclosure(&nn).expect("finite"));
        assert!(e.contains(&w), "the enclosure contains the exact value");
        println!(
            "| {n} | enclosure | {:.6} | {} (relative width {:.1e}) |",
            ti.as_secs_f64(),
            e.to_decimal(),
            e.relative_width()
        );
    }
    for n in [100_001u64, 1_000_001, 1_000_000_001] {
        let nn = BigInt::from(n);
        let (ti, e) = best_of(3, || t.weight_enclosure(&nn).expect("finite"));
        println!(
            "| {n} | enclosure | {:.6} | {} (relative width {:.1e}) |",
            ti.as_secs_f64(),
            e.to_decimal(),
            e.relative_width()
        );
    }
    let p = t.dominant_pole();
    println!(
        "\ndominant pole: ρ ∈ [{}, {}] (≈ {:.12}), relative precision {:.1e}",
        tprf::format_exact(p.lower.as_ref().expect("a pole")),
        p.upper.as_ref().map_or("?".to_string(), tprf::format_exact),
        p.estimate,
        p.relative_precision
    );
}

fn main() {
    solve_table();
    race_table();
    single_terms();
}
