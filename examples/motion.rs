//! A cavity with a receding back mirror: every return carries its exact time, Doppler factor
//! D^k and wavelength, and the ledger balances with the mirror's work.
//!
//! Run with `cargo run --release --example motion`.

use std::error::Error;
use tprf::line::motion::render_motion;
use tprf::line::motion::MotionWorld;
use tprf::line::{Emitter, Interface, Observer, WorldSpec};
use tprf::scalar::exact_to_f64;
use tprf::{format_exact, parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn Error>> {
    let q = |s: &str| parse_exact(s);
    let spec = WorldSpec::new("cavity")
        .interface(Interface::virtual_at(q("-1")?))
        .interface(Interface::partial(q("0")?, q("1/2")?, q("1/2")?))
        .interface(Interface::partial(q("1")?, q("1")?, q("0")?))
        .emitter(Emitter::new(q("-1/2")?, q("0")?, q("1")?))
        .observer(Observer::new("o", q("-1/4")?, q("0")?, q("1")?));
    let world = MotionWorld::new(spec, vec![q("0")?, q("0")?, q("1/10")?])?
        .with_emitted_wavelength(q("500")?);
    let r = render_motion::<Exact>(&world, &Budget::new().with_horizon(q("30")?))?;
    println!("| time | bounces | Doppler factor | wavelength (nm) | energy |");
    println!("|---|---|---|---|---|");
    for t in &r.doppler[0] {
        println!(
            "| {} | {} | {} | {:.4} | {} |",
            format_exact(&t.time),
            t.bounces,
            format_exact(&t.doppler),
            exact_to_f64(&t.wavelength(&q("500")?)),
            format_exact(&t.weight)
        );
    }
    let l = &r.render.ledger;
    println!(
        "emitted {} + work {} = absorbed {} + escaped {} + in flight {} (imbalance {})",
        format_exact(&l.emitted),
        format_exact(&l.work()),
        format_exact(&l.absorbed()),
        format_exact(&l.escaped()),
        format_exact(&l.in_flight),
        format_exact(&l.imbalance())
    );
    Ok(())
}
