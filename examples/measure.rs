//! Measures the seed's two-wall impulse train (weights 1, 1/2, 1/4, … at times 1/2, 5/2,
//! 9/2, …) with a Gaussian pulse, a jittery detector and box bins, adds ambient light and
//! noise, and writes JSON, CSV and NumPy outputs to `out/`.
//!
//! Run with `cargo run --example measure`.

use tprf::scalar::ratio;
use tprf::sensor::{output, Bins, Noise, OutputFormat, Sensor};
use tprf::ImpulseTrain;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The train by hand: the k-th echo arrives at (4k + 1)/2 with weight 2^−k.
    let train = ImpulseTrain::from_pairs((0..10).map(|k| (ratio(4 * k + 1, 2), ratio(1, 1 << k))));

    // A 5 cm Gaussian pulse, a detector with 3 cm Gaussian jitter, 1 cm bins from 0 to 20 m.
    let bins: Bins = "0,0.01,2000".parse()?;
    let sensor = Sensor::new(
        "gaussian:0.05".parse()?,
        "gaussian:0.03".parse()?,
        bins.into(),
    )?
    .with_ambient(ratio(1, 100))?
    .with_noise(Noise::Shot {
        photons_per_energy: 1e5,
    })?
    .with_noise("gaussian:0.0005".parse()?)?
    .with_noise("quantise:bits=12,full_scale=0.25".parse()?)?;
    let m = sensor.measure(&train, 7)?;

    println!(
        "kernel: {} ∗ {} (σ² = {}), {} bins, {} term-bin evaluations",
        sensor.pulse(),
        sensor.response(),
        tprf::format_exact(sensor.kernel().gaussian_variance()),
        m.len(),
        m.evaluations
    );
    let total: f64 = m.expected.iter().sum();
    println!(
        "expected total {total:.6} = train weight {:.6} + ambient {:.6}",
        tprf::scalar::exact_to_f64(&train.total_weight()),
        0.01 * 20.0
    );
    for (i, (e, n)) in m.expected.iter().zip(&m.noisy).enumerate() {
        if i % 50 == 50 - 1 && i < 500 {
            println!("bin {i:4}  expected {e:.6}  noisy {n:.6}");
        }
    }
    let cleaned = m.minimum_subtracted();
    println!(
        "peak after subtracting the minimum: {:.6}",
        cleaned.iter().cloned().fold(0.0, f64::max)
    );

    std::fs::create_dir_all("out")?;
    for format in [OutputFormat::Json, OutputFormat::Csv, OutputFormat::Npy] {
        let path = format!("out/measure.{}", format.extension());
        output::write(&m, format, &path)?;
        println!("wrote {path}");
    }
    Ok(())
}
