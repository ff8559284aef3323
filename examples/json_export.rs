//! Writes a render report of the glass-slab world as JSON (what `tprf render` writes), reads
//! it back and checks that the render it describes is the one computed, exactly.
//!
//! Run with `cargo run --release --example json_export`.

use tprf::io::write_atomic;
use tprf::io::RenderReport;
use tprf::line::{render, steady_state};
use tprf::{parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let world = tprf::builtin::world("glass-slab").ok_or("no built-in glass-slab world")?;
    let budget = Budget::new().with_horizon(parse_exact("20")?);
    let r = render::<Exact>(&world, &budget)?;
    let report = RenderReport::new(
        world.name(),
        &budget,
        &r,
        steady_state(&world).ok().as_ref(),
    )?;

    std::fs::create_dir_all("out")?;
    let path = std::path::Path::new("out/glass-slab.example.render.json");
    write_atomic(path, report.to_json().as_bytes())?;
    println!("wrote {}", path.display());

    let back = RenderReport::from_json(&std::fs::read_to_string(path)?)?;
    assert_eq!(back, report, "the report reads back unchanged");
    let again = back.to_render::<Exact>()?;
    assert_eq!(again.tprfs, r.tprfs, "the exact trains read back unchanged");
    assert_eq!(
        again.ledger, r.ledger,
        "the exact ledger reads back unchanged"
    );
    for o in &back.observers {
        println!(
            "  {}: {} terms, total {}",
            o.observer,
            o.terms.len(),
            o.total.f64
        );
    }
    println!("read back: identical");
    Ok(())
}
