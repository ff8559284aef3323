//! A spectral world with a moving mirror: the back mirror of a cavity recedes at β = 9/41 and
//! its reflectance depends on the wavelength, so each return's weight uses R at the wavelength
//! seen in the mirror's rest frame, shifted again on every round trip. The example checks the
//! engine against the recurrence written out here and against the static spectral engine at
//! β = 0.
//!
//! Run with `cargo run --release --example spectral_motion`.

use std::error::Error;
use tprf::line::motion::{render_motion_spectral, MotionWorld};
use tprf::line::spectral::{render_spectral, SpectralWorld, SpectralWorldSpec};
use tprf::scalar::exact_to_f64;
use tprf::{format_exact, parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn Error>> {
    let q = |s: &str| parse_exact(s);
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/worlds/spectral-receding-cavity.json"
    ))?;
    let spec: SpectralWorldSpec = serde_json::from_str(&text)?;
    let world = SpectralWorld::new(spec.clone())?;
    let beta = q("9/41")?;
    let one = Exact::from_integer(1.into());
    // d = (1 − β)/(1 + β) = 16/25 = (4/5)²: rest-frame wavelengths λ/√d = 5λ/4, exact.
    let d = (one.clone() - beta.clone()) / (one.clone() + beta.clone());
    let root = q("4/5")?;
    assert_eq!(root.clone() * root.clone(), d);
    let half = q("1/2")?;
    let reflectance = |l: &Exact| (l.clone() - q("400").unwrap()) / q("1200").unwrap();
    let budget = Budget::new().with_horizon(q("20")?);
    let moving = MotionWorld::spectral(world.clone(), &q("400")?)?;
    let renders = render_motion_spectral::<Exact>(&moving, &world.wavelengths(), &budget)?;
    println!("| λ₀ (nm) | time | D | lab λ (nm) | rest-frame λ at the last reflection (nm) | R there | weight |");
    println!("|---|---|---|---|---|---|---|");
    for (l0, r) in world.wavelengths().iter().zip(&renders) {
        let terms: Vec<_> = r.doppler[0].iter().filter(|t| t.doppler != one).collect();
        // The recurrence: the front (0) is first met at t = 1/2; the mirror (1 + βt) at
        // m = (1 + f)/(1 − β) after leaving the front at f; back at the front at
        // f' = m + (1 + βm); the observer (−3/4) reads each return at f' + 3/4. Each round
        // trip: T or R of the front (1/2), R(rest-frame λ)·d at the mirror.
        let (mut f, mut weight, mut lab) = (half.clone(), half.clone(), l0.clone());
        assert_eq!(
            terms.len(),
            3,
            "three returns before the horizon at {l0} nm"
        );
        for t in terms {
            let m = (one.clone() + f.clone()) / (one.clone() - beta.clone());
            f = m.clone() + one.clone() + beta.clone() * m;
            let rest = lab.clone() / root.clone();
            let r_rest = reflectance(&rest);
            weight = weight * r_rest.clone() * d.clone();
            lab /= d.clone();
            let seen = weight.clone() * half.clone(); // through the front
            assert_eq!(t.time, f.clone() + q("3/4")?);
            assert_eq!(t.wavelength(l0), lab);
            assert_eq!(t.weight, seen);
            println!(
                "| {} | {} | {} | {:.3} | {:.3} | {} | {} |",
                format_exact(l0),
                format_exact(&t.time),
                format_exact(&t.doppler),
                exact_to_f64(&lab),
                exact_to_f64(&rest),
                format_exact(&r_rest),
                format_exact(&t.weight)
            );
            weight *= half.clone(); // the front reflects the rest back in
        }
        assert_eq!(r.approximate_rest_wavelengths, 0);
        assert_eq!(r.render.ledger.imbalance(), Exact::from_integer(0.into()));
        println!(
            "λ₀ = {} nm: work {} (exact), imbalance 0",
            format_exact(l0),
            format_exact(&r.render.ledger.work())
        );
    }
    // β = 0: the static spectral engine, exactly.
    let n = spec.interfaces.len();
    let still = SpectralWorld::new(spec.with_velocities(vec![Exact::from_integer(0.into()); n]))?;
    let a = render_spectral::<Exact>(&still, &still.wavelengths(), &budget)?;
    let b = render_motion_spectral::<Exact>(
        &MotionWorld::spectral(still.clone(), &q("400")?)?,
        &still.wavelengths(),
        &budget,
    )?;
    for (x, y) in a.renders.iter().zip(&b) {
        assert_eq!(x.tprfs, y.render.tprfs);
        assert_eq!(x.ledger, y.render.ledger);
    }
    println!("β = 0: equal to render_spectral at every wavelength");
    Ok(())
}
