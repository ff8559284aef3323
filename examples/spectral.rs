//! A dispersive slab rendered over the visible band: delays follow the group index
//! n_g = A + 3B/λ², Fresnel weights the phase index n = A + B/λ², all exact. Prints a table
//! and writes the chromatic-delay plot `out/spectral-chromatic-delay.png`; then renders
//! examples/worlds/spectral-slab.json and writes its spectral streak image with the CIE colour
//! of the time-resolved spectrum, `out/spectral-streak.png`.
//!
//! Run with `cargo run --release --example spectral`.

use std::error::Error;
use tprf::line::plot::plot_spectral_streak;
use tprf::line::spectral::colour::Illuminant;
use tprf::line::spectral::{
    parse_wavelengths, render_spectral, spectral_streak, IndexModel, SpectralInterface,
    SpectralMedium, SpectralWorld, SpectralWorldSpec,
};
use tprf::line::{Emitter, Observer};
use tprf::plot::{plot_lines, Series};
use tprf::scalar::exact_to_f64;
use tprf::sensor::{Bins, Envelope, Sensor};
use tprf::{format_exact, parse_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn Error>> {
    let q = |s: &str| parse_exact(s);
    // A crown-like Cauchy glass, A = 1.5046, B = 4200 nm², 1 unit thick, in vacuum.
    let glass = IndexModel::cauchy(q("1.5046")?, q("4200")?, q("0")?);
    let world = SpectralWorldSpec::new("dispersive slab")
        .interface(SpectralInterface::virtual_at(q("-1")?))
        .interface(SpectralInterface::fresnel(q("0")?))
        .interface(SpectralInterface::fresnel(q("1")?))
        .interface(SpectralInterface::virtual_at(q("2")?))
        .medium(SpectralMedium::vacuum())
        .medium(SpectralMedium::new(glass))
        .medium(SpectralMedium::vacuum())
        .emitter(Emitter::new(q("-1/2")?, q("0")?, q("1")?))
        .observer(Observer::new("o", q("3/2")?, q("1")?, q("0")?))
        .build()?;
    let wavelengths = parse_wavelengths("visible")?;
    let r = render_spectral::<Exact>(&world, &wavelengths, &Budget::new().with_max_bounces(4))?;
    println!("| λ (nm) | n | n_g | first arrival (exact) | weight |");
    println!("|---|---|---|---|---|");
    let (mut group, mut phase) = (Vec::new(), Vec::new());
    for (k, lambda) in r.wavelengths.iter().enumerate() {
        let d = &r.dispersion[k][1];
        let first = r.renders[k].tprfs[0].terms.train().terms()[0].clone();
        if k % 5 == 0 {
            println!(
                "| {} | {:.6} | {:.6} | {} | {:.6} |",
                format_exact(lambda),
                exact_to_f64(&d.n),
                exact_to_f64(&d.n_g),
                format_exact(&first.time),
                exact_to_f64(&first.weight)
            );
        }
        // The delay through the slab: the first arrival minus the unit of vacuum.
        let x = exact_to_f64(lambda);
        group.push((x, exact_to_f64(&first.time) - 1.0));
        phase.push((x, exact_to_f64(&d.n)));
    }
    std::fs::create_dir_all("out")?;
    plot_lines(
        "out/spectral-chromatic-delay.png",
        "chromatic delay through a 1-unit Cauchy slab (A = 1.5046, B = 4200 nm²)",
        "wavelength (nm)",
        "delay (optical path length)",
        &[
            Series::markers("rendered delay = n_g·d", group),
            Series::line("phase index n·d (not the energy's delay)", phase),
        ],
        false,
        false,
    )?;
    println!("wrote out/spectral-chromatic-delay.png");

    // The spectral streak image and colour of examples/worlds/spectral-slab.json: a strongly
    // dispersive slab (B = 20000 nm²) with a red-reflecting back coating, read in front.
    let text = std::fs::read_to_string("examples/worlds/spectral-slab.json")?;
    let slab = SpectralWorld::new(serde_json::from_str::<SpectralWorldSpec>(&text)?)?;
    let r = render_spectral::<Exact>(&slab, &wavelengths, &Budget::new().with_max_bounces(6))?;
    let sensor = Sensor::new(
        "gaussian:0.1".parse()?,
        Envelope::Dirac,
        "0,0.25,240".parse::<Bins>()?.into(),
    )?;
    let streak = spectral_streak(&r, "front", &sensor, 0)?;
    plot_spectral_streak("out/spectral-streak.png", &streak, Illuminant::D65)?;
    println!("wrote out/spectral-streak.png");
    Ok(())
}
