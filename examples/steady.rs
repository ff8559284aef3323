//! The steady state of every built-in world — (Id − G) R* = R0 solved exactly — and the
//! fraction of each observer's total that a train truncated at a time horizon holds.
//!
//! Run with `cargo run --release --example steady`.

use tprf::line::{render, steady_state};
use tprf::{format_exact, parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for horizon in ["5", "20"] {
        println!("horizon {horizon}:");
        for (stem, world) in tprf::builtin::worlds() {
            let steady = match steady_state(&world) {
                Ok(s) => s,
                Err(e) => {
                    println!("  {stem}: {e}");
                    continue;
                }
            };
            let r = render::<Exact>(&world, &Budget::new().with_horizon(parse_exact(horizon)?))?;
            for (tprf, (name, total)) in r.tprfs.iter().zip(&steady.observers) {
                let held = tprf.terms.total_weight();
                let fraction = if num_traits::Zero::is_zero(total) {
                    "-".to_string()
                } else {
                    format!("{:.9}", tprf::scalar::exact_to_f64(&(held.clone() / total)))
                };
                // Long fractions (deep trains of Fresnel worlds) are shown as decimals.
                let short = |x: &Exact| match format_exact(x) {
                    s if s.len() <= 24 => s,
                    _ => format!("{:.12}", tprf::scalar::exact_to_f64(x)),
                };
                println!(
                    "  {stem}:{name}: steady total {}, train holds {} = {fraction} of it",
                    short(total),
                    short(&held)
                );
                if held > *total {
                    return Err(format!(
                        "{stem}:{name}: a truncated train exceeds the steady total"
                    )
                    .into());
                }
            }
        }
    }
    // The seed world by hand: 1 + 1/2 + 1/4 + … = 2; by t = 5 the train holds 1 + 1/2 + 1/4.
    let seed = tprf::builtin::world("seed-two-walls").ok_or("no seed world")?;
    assert_eq!(steady_state(&seed)?.observers[0].1, parse_exact("2")?);
    Ok(())
}
