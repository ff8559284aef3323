//! The seed's velocity finding, quantified: the Cramér–Rao bound of a receding mirror's β
//! from the first return only, then from the first k returns of a cavity, by the time train
//! and by the wavelength shift.
//!
//! Run with `cargo run --release --example velocity`.

use std::error::Error;
use tprf::inverse::velocity::{precision_table, VelocitySetup};
use tprf::scalar::ratio;

fn main() -> Result<(), Box<dyn Error>> {
    let setup = VelocitySetup {
        front: ratio(9, 10),
        pulse_sigma: ratio(1, 50),
        bin_width: ratio(1, 100),
        noise_sigma: 2e-4,
        wavelength: 500.0,
        wavelength_sigma: 0.05,
        beta_range: (0.0, 0.3, 31),
    };
    let table = precision_table(&setup, 0.1, 8)?;
    println!("| returns used | CRB σ(β), time train | gain | CRB σ(β), wavelength | gain |");
    println!("|---|---|---|---|---|");
    for row in &table {
        println!(
            "| {} | {:.3e} | {:.2} | {:.3e} | {:.2} |",
            row.returns,
            row.crb_time,
            table[0].crb_time / row.crb_time,
            row.crb_spectral,
            table[0].crb_spectral / row.crb_spectral
        );
    }
    Ok(())
}
