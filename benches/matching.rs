//! Candidate-sweep benchmark: 10⁴ candidate worlds (a 10-interface stack), each rendered by
//! the engine in f64 and measured by a Gaussian-pulse sensor with 2048 bins, scored against
//! one measurement, on a 2-thread rayon pool.
//!
//! Run with `cargo bench --bench matching`.

use std::time::Instant;
use tprf::inverse::layers::layered_world;
use tprf::inverse::matching::{FnModel, Likelihood, Matcher, ModelFn, ParameterRange};
use tprf::inverse::probe::exact_fraction;
use tprf::inverse::ranging::range_sensor;

use tprf::inverse::InverseError;
use tprf::line::World;
use tprf::{Budget, Exact};

/// Layer thicknesses of the stack (multiples of 1/10, so round trips share the quantum 1/5).
const GAPS: [f64; 9] = [0.3, 0.2, 0.4, 0.2, 0.4, 0.3, 0.3, 0.2, 0.4];
const R: [f64; 10] = [0.2, 0.1, 0.15, 0.3, 0.1, 0.25, 0.2, 0.1, 0.3, 0.5];

/// θ = (depth of the first interface, a common factor on the reflectances); the depth is
/// rounded to 2⁻¹⁰ (see `main` for the sub-quantum shift).
fn stack(th: &[f64]) -> Result<World, InverseError> {
    // Exact positions: d0 on 2⁻¹⁰ plus gaps of k/10, so the time quantum stays coarse.
    let mut p = Exact::new(((th[0] * 1024.0).round() as i64).into(), 1024.into());
    let mut ps = vec![p.clone()];
    for g in GAPS {
        p += Exact::new(((g * 10.0).round() as i64).into(), 10.into());
        ps.push(p.clone());
    }
    let rs = R
        .iter()
        .map(|r| exact_fraction("reflectance", (r * th[1]).min(1.0)))
        .collect::<Result<Vec<_>, _>>()?;
    layered_world(&ps, &rs)?
        .build()
        .map_err(|e| InverseError::Forward {
            what: "world",
            why: e.to_string(),
        })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let bins: tprf::sensor::Bins = "0,0.004,2048".parse()?;
    let sensor = range_sensor(0.02, bins.clone(), 0.0)?;
    // The bins end at 8.192; the Gaussian kernel (σ = 0.02, cut at 8σ) reaches 0.16 further.
    let horizon = Exact::from_float(8.192 + 0.2).ok_or("horizon")?;
    // Every scattering counts as a bounce, transmissions included: a return from interface 9
    // alone takes 19, its first multiples 21 and 23. 24 bounces drop only higher multiples,
    // 3e−4 of the 0.68 returned before the horizon (printed below against 256 bounces), spread
    // over hundreds of late terms, each far below the noise (σ = 1e−3 per bin). Measured on
    // one candidate: the render is ~80 % of its cost, the sensor ~15 %, building the world 2 %.
    let budget = Budget::new().with_horizon(horizon).with_max_bounces(24);
    // Each candidate is built and rendered at its depth rounded to 2⁻¹⁰ (gaps exact k/10), and the train is
    // shifted by the remainder 2(d − d0) (moving the whole stack by δ adds 2δ to every path).
    // The engine's cost grows with the resolution of the world's time quantum: rendering at
    // 2⁻²⁰ directly costs ~50× more (measured: 48 ms against 0.7 ms per render).
    let n = sensor.sampling().len();
    let b = budget.clone();
    let model: ModelFn = Box::new(move |th: &[f64]| {
        let world = stack(th)?;
        let r = tprf::line::render::<f64>(&world, &b).map_err(|e| InverseError::Forward {
            what: "render",
            why: e.to_string(),
        })?;
        let d0 = (th[0] * 1024.0).round() / 1024.0;
        let train = r.tprfs[0]
            .terms
            .train()
            .to_f64()
            .shift(&(2.0 * (th[0] - d0)));
        Ok(sensor
            .expected(&train)
            .map_err(|e| InverseError::Forward {
                what: "sensor",
                why: e.to_string(),
            })?
            .values)
    });
    let family = FnModel::new(vec!["depth", "scale"], n, model);
    let mut matcher = Matcher::new(
        family,
        Likelihood::Gaussian { sigma: 1e-3 },
        vec![
            ParameterRange::new("depth", 0.2, 0.8, 100)?,
            ParameterRange::new("scale", 0.5, 1.5, 100)?,
        ],
    )?;
    matcher.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    let truth = stack(&[0.5, 1.0])?;
    let r = tprf::line::render::<f64>(&truth, &budget)?;
    let train = r.tprfs[0].terms.train();
    let full = tprf::line::render::<f64>(&truth, &budget.clone().with_max_bounces(256))?;
    println!(
        "one candidate: {} impulses, {} events; energy {:.9} (256 bounces: {:.9})",
        train.len(),
        r.stop.events,
        train.total_weight(),
        full.tprfs[0].terms.train().total_weight()
    );
    let measured = range_sensor(0.02, bins, 1e-3)?.measure(&train, 1)?.noisy;
    let grid = matcher.grid()?;
    assert_eq!(grid.len(), 10_000);
    for threads in [1usize, 2] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let t = Instant::now();
        let nll = pool.install(|| matcher.sweep(&measured, &grid))?;
        let s = t.elapsed().as_secs_f64();
        let best = nll
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .ok_or("empty")?;
        println!(
            "{threads} thread(s): 10^4 candidates (10 interfaces, 2048 bins) in {s:.2} s = {:.0} worlds/s; best grid point {:?}",
            grid.len() as f64 / s,
            grid[best]
        );
    }
    Ok(())
}
