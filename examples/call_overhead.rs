//! Times `tprf::line::render` on a world file, the baseline of the Python package's call
//! overhead benchmark (`examples/python/bench_overhead.py`, which runs this example, the
//! Python binding and the CLI on the same worlds and budgets).
//!
//! Run with `cargo run --release --example call_overhead -- WORLD.json HORIZON BOUNCES
//! exact|f64 REPEATS`; prints one JSON line: the best and median seconds per call, and the
//! number of terms rendered.

use std::time::Instant;
use tprf::line::render;
use tprf::{parse_exact, Budget, Exact, Scalar};

fn time<S: Scalar>(
    world: &tprf::line::World,
    budget: &Budget,
    repeats: usize,
) -> Result<(Vec<f64>, usize), Box<dyn std::error::Error>> {
    let mut secs = Vec::with_capacity(repeats);
    let mut terms = 0;
    for _ in 0..repeats {
        let t0 = Instant::now();
        let r = render::<S>(world, budget)?;
        secs.push(t0.elapsed().as_secs_f64());
        terms = r.tprfs.iter().map(|t| t.terms.terms().len()).sum();
    }
    secs.sort_by(f64::total_cmp);
    Ok((secs, terms))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [path, horizon, bounces, mode, repeats] = args.as_slice() else {
        return Err("usage: call_overhead WORLD.json HORIZON BOUNCES exact|f64 REPEATS".into());
    };
    let world = tprf::io::load_world(std::path::Path::new(path))?;
    let budget = Budget::new()
        .with_horizon(parse_exact(horizon)?)
        .with_max_bounces(bounces.parse()?);
    let repeats: usize = repeats.parse()?;
    if repeats == 0 {
        return Err("REPEATS must be at least 1".into());
    }
    let (secs, terms) = match mode.as_str() {
        "exact" => time::<Exact>(&world, &budget, repeats)?,
        "f64" => time::<f64>(&world, &budget, repeats)?,
        other => return Err(format!("mode {other:?}: expected exact or f64").into()),
    };
    let line = serde_json::json!({
        "best": secs[0],
        "median": secs[secs.len() / 2],
        "repeats": repeats,
        "terms": terms,
    });
    use std::io::Write;
    writeln!(std::io::stdout(), "{line}")?;
    Ok(())
}
