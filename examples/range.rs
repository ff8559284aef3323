//! Range finding to the first surface: the three estimators against SNR and pulse width,
//! beside the Cramér–Rao bound; plots of one measurement with its fit and its likelihood
//! slice.
//!
//! Run with `cargo run --release --example range` (about half a minute on 2 cores).

use tprf::inverse::ranging::{
    estimate_range, first_surface_world, markdown_table, range_sensor, range_table, RangeSetup,
    RangeSweep,
};
use tprf::plot::{plot_lines, Series};
use tprf::Budget;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all("out")?;
    let bins: tprf::sensor::Bins = "0,0.01,300".parse()?;
    let sweep = RangeSweep {
        pulse_sigmas: vec![0.02, 0.05],
        snrs: vec![5.0, 20.0, 100.0],
        trials: 100,
        bins: bins.clone(),
        reflectance: 0.3,
        depth: (0.6, 0.9),
        seed: 11,
    };
    let t0 = std::time::Instant::now();
    let rows = range_table(&sweep)?;
    println!("{}", markdown_table(&rows));
    println!(
        "(depth errors; {} trials per row; {:.1} s)",
        sweep.trials,
        t0.elapsed().as_secs_f64()
    );

    // One measurement, its fit and the likelihood slice of the depth.
    let sigma = 0.05;
    let truth = 0.7713;
    let world = first_surface_world(truth, 0.3, None)?;
    let r = tprf::line::render::<f64>(&world, &Budget::new())?;
    let clean = range_sensor(sigma, bins.clone(), 0.0)?.expected(&r.tprfs[0].terms.train())?;
    let peak = clean.values.iter().cloned().fold(0.0, f64::max);
    let noise = peak / 10.0;
    let m = range_sensor(sigma, bins.clone(), noise)?.measure(&r.tprfs[0].terms.train(), 3)?;
    let setup = RangeSetup {
        pulse_sigma: sigma,
        bins: bins.clone(),
        noise_sigma: noise,
        depth_range: (0.4, 1.1),
        reflectance_range: (0.05, 0.8),
        hidden: None,
    };
    let est = estimate_range(&m.noisy, &setup)?;
    println!(
        "truth {truth}: CFD {:?}, Gaussian fit {:?}, matching {:?}",
        est.cfd, est.gaussian, est.matching
    );
    let report = est.report.ok_or("matching failed")?;
    let t = |i: usize| 0.005 + 0.01 * i as f64;
    plot_lines(
        "out/range-fit.png",
        "range finding: noisy measurement (SNR 10) and the matched fit",
        "time (optical path length)",
        "bin value",
        &[
            Series::points(
                "measurement",
                (0..m.noisy.len()).map(|i| (t(i), m.noisy[i])).collect(),
            ),
            Series::line(
                "noise-free",
                (0..clean.values.len())
                    .map(|i| (t(i), clean.values[i]))
                    .collect(),
            ),
            Series::line(
                "matched fit",
                (0..report.fitted.len())
                    .map(|i| (t(i), report.fitted[i]))
                    .collect(),
            ),
        ],
        false,
        false,
    )?;
    let p = &report.profiles[0];
    let min = p.points.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    plot_lines(
        "out/range-profile.png",
        &format!(
            "likelihood slice of the depth (estimate {:.5}, CRB std {:.2e}, truth {truth})",
            report.estimate[0],
            report.crb_std.as_ref().map(|c| c[0]).unwrap_or(f64::NAN)
        ),
        "depth",
        "NLL − min",
        &[
            Series::line(
                "NLL(depth), R at its estimate",
                p.points.iter().map(|(x, v)| (*x, v - min)).collect(),
            ),
            Series::vertical("truth", truth),
        ],
        false,
        false,
    )?;
    println!("wrote out/range-fit.png, out/range-profile.png");
    Ok(())
}
