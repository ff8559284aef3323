//! The render report of a world with moving interfaces (`tprf-render/2`, as `tprf render`
//! writes it): every term carries its Doppler factor D^k and its wavelength λ₀/D^k, and the
//! ledger the mirror's work. Reads `examples/worlds/receding-cavity.json` (β = 1/10, 500 nm).
//!
//! Run with `cargo run --release --example motion_report`.

use std::error::Error;
use tprf::io::RenderReport;
use tprf::line::motion::{render_motion, MotionWorld, MotionWorldSpec};
use tprf::{parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn Error>> {
    let q = |s: &str| parse_exact(s);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/worlds/receding-cavity.json"
    ))?;
    let spec: MotionWorldSpec = serde_json::from_str(&text)?;
    let world = MotionWorld::from_spec(spec)?;
    let budget = Budget::new().with_horizon(q("12")?);
    let r = render_motion::<Exact>(&world, &budget)?;
    let report = RenderReport::motion(world.world().name(), &budget, &[r], false)?;
    // D = (1 − 1/10)/(1 + 1/10) = 9/11 per round trip; the front reflection has D = 1.
    let d = q("9/11")?;
    let mut factor = Exact::from_integer(1.into());
    println!("| time | D | wavelength (nm) | weight |");
    println!("|---|---|---|---|");
    for t in &report.observers[0].terms {
        let got = q(t
            .doppler
            .as_ref()
            .ok_or("no doppler")?
            .exact
            .as_deref()
            .unwrap_or(""))?;
        assert_eq!(got, factor, "the k-th return has D^k");
        let l = q(t
            .wavelength
            .as_ref()
            .ok_or("no wavelength")?
            .exact
            .as_deref()
            .unwrap_or(""))?;
        assert_eq!(l, q("500")? / factor.clone());
        println!(
            "| {} | {} | {:.4} | {} |",
            t.time.exact.as_deref().unwrap_or("?"),
            t.doppler
                .as_ref()
                .and_then(|x| x.exact.clone())
                .unwrap_or_default(),
            t.wavelength.as_ref().map(|x| x.f64).unwrap_or(f64::NAN),
            t.weight.exact.as_deref().unwrap_or("?")
        );
        factor *= d.clone();
    }
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    println!(
        "work on the light: {} (exact), imbalance {}",
        report.ledger.work_by[2]
            .energy
            .exact
            .as_deref()
            .unwrap_or("?"),
        report.ledger.imbalance.exact.as_deref().unwrap_or("?")
    );
    Ok(())
}
