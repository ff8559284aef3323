//! The 1D rod model: its response, the R∞ check, and the microgeometry convergence table.
//!
//! Run with `cargo run --release --example rod`.

use tprf::inverse::rod::RodModel;
use tprf::inverse::InverseError;

/// max over the edges t_e = e·2·dx0 ≤ horizon of |C_stack(t_e) − C_rod(t_e)|, where C is the
/// cumulative energy returned before t_e. Stack impulse i (at 2i·dx) counts for t_e > 2i·dx.
fn cumulative_error(rod: &RodModel, dx: f64, dx0: f64, horizon: f64) -> Result<f64, InverseError> {
    let w = rod.microgeometry_response(dx, horizon)?;
    let per = ((dx0 / dx).round()) as usize;
    let edges = (horizon / (2.0 * dx0)).floor() as usize;
    let (mut c_stack, mut c_rod, mut worst) = (0.0, 0.0, 0.0f64);
    for e in 0..edges {
        c_stack += w[e * per..(e + 1) * per].iter().sum::<f64>();
        c_rod += rod
            .integral(2.0 * dx0 * e as f64, 2.0 * dx0 * (e + 1) as f64)?
            .value;
        worst = worst.max((c_stack - c_rod).abs());
    }
    Ok(worst)
}

fn main() -> Result<(), InverseError> {
    for (mu_a, mu_b) in [(0.0, 1.0), (0.5, 1.0), (0.1, 3.0)] {
        let rod = RodModel::new(mu_a, mu_b)?;
        println!(
            "rod μa = {mu_a}, μb = {mu_b}, mean free path ℓ = {:.4}",
            rod.mean_free_path()
        );
        for t in [0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 50.0] {
            println!("  R({t:>5}) = {:.12e}", rod.value(t));
        }
        let total = rod.integral(0.0, f64::INFINITY)?;
        println!(
            "  ∫R = {:.15} ± {:.1e}, R∞ = {:.15}, difference {:.1e}",
            total.value,
            total.abs_error,
            rod.r_infinity(),
            total.value - rod.r_infinity()
        );
        println!("  microgeometry: max cumulative error on [0, 8] (edges every 0.2)");
        let mut prev: Option<f64> = None;
        for k in 0..6 {
            let dx = 0.1 / 2f64.powi(k);
            let err = cumulative_error(&rod, dx, 0.1, 8.0)?;
            match prev {
                Some(p) => println!(
                    "    dx = {dx:.6}: {err:.4e}   observed order {:.3}",
                    (p / err).log2()
                ),
                None => println!("    dx = {dx:.6}: {err:.4e}"),
            }
            prev = Some(err);
        }
        println!("  microgeometry steady state against R∞");
        for k in 0..4 {
            let dx = 0.1 / 2f64.powi(k);
            let y = rod.microgeometry_steady_state(dx)?;
            println!(
                "    dx = {dx:.6}: Y = {y:.12}, (Y − R∞)/dx = {:.6}",
                (y - rod.r_infinity()) / dx
            );
        }
    }
    Ok(())
}
