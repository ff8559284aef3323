//! `tprf demo`: the built-in worlds, run end to end, with their results under one folder.

use std::path::Path;
use tprf::io::{steady_json, write_atomic, RenderReport};
use tprf::{parse_exact, render, steady_state, Budget, Exact};

/// Runs every built-in world and writes renders, steady states and wavefront trees.
pub fn demo(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("{}: {e}", out.display()))?;
    let write = |name: String, text: &str| -> Result<(), String> {
        let path = out.join(name);
        write_atomic(&path, text.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))
    };
    println!(
        "{:<30} {:>8} {:>8} {:>14} {:>12} {:>12}",
        "world", "terms", "events", "stop", "total", "of steady"
    );
    for (stem, world) in tprf::builtin::worlds() {
        let budget = Budget::new()
            .with_horizon(parse_exact("40").expect("literal"))
            .with_max_bounces(64);
        let r = render::<Exact>(&world, &budget).map_err(|e| e.to_string())?;
        let steady = steady_state(&world).ok();
        let report = RenderReport::new(&world, &budget, &r, steady.as_ref());
        write(format!("{stem}.render.json"), &report.to_json())?;
        if let Some(s) = &steady {
            write(format!("{stem}.steady.json"), &steady_json(&world, s))?;
        }
        let tree = tprf::wavefront_tree(&world, 3, 10_000).map_err(|e| e.to_string())?;
        write(
            format!("{stem}.tree.json"),
            &serde_json::to_string_pretty(&tree).map_err(|e| e.to_string())?,
        )?;
        for o in &report.observers {
            println!(
                "{:<30} {:>8} {:>8} {:>14} {:>12.6} {:>12}",
                format!("{stem}:{}", o.name),
                o.terms.len(),
                r.stop.events,
                format!("{:?}", r.stop.reason),
                o.total.f64,
                o.fraction_of_steady
                    .map(|f| format!("{:.9}", f))
                    .unwrap_or_else(|| "-".into())
            );
        }
        if !num_traits::Zero::is_zero(&r.ledger.imbalance()) {
            return Err(format!("{stem}: the exact ledger does not balance"));
        }
    }
    crate::solve_cli::demo(out)?;
    println!("wrote results under {}", out.display());
    Ok(())
}
