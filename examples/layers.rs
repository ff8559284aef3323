//! Hidden interfaces: exact peeling of the engine's exact train, and recovery from a noisy,
//! band-limited measurement (deconvolution, first-order peeling, matching), with plots.
//!
//! Run with `cargo run --release --example layers`.

use tprf::inverse::layers::{layered_world, recover_exact, recover_noisy, to_f64s};
use tprf::inverse::ranging::range_sensor;
use tprf::line::render;
use tprf::plot::{plot_lines, Series};
use tprf::scalar::ratio;
use tprf::{format_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all("out")?;
    let positions = vec![ratio(1, 4), ratio(1, 2), ratio(7, 8), ratio(5, 4)];
    let reflectances = vec![ratio(3, 10), ratio(1, 5), ratio(2, 5), ratio(1, 2)];
    let spec = layered_world(&positions, &reflectances)?;
    let world = spec.clone().build()?;

    // 1. Exact.
    let horizon = ratio(9, 2);
    let r = render::<Exact>(&world, &Budget::new().with_horizon(horizon.clone()))?;
    let train = r.tprfs[0].terms.train();
    let (p, rs) = recover_exact(&train, &horizon, Some(4))?;
    println!(
        "exact train: {} impulses up to t = {}",
        train.len(),
        format_exact(&horizon)
    );
    for j in 0..4 {
        println!(
            "  interface {j}: truth p = {}, R = {}; peeled p = {}, R = {}",
            format_exact(&positions[j]),
            format_exact(&reflectances[j]),
            format_exact(&p[j]),
            format_exact(&rs[j])
        );
    }
    println!(
        "recovered world == original world: {}",
        layered_world(&p, &rs)? == spec
    );

    // 2. Noisy and band-limited.
    let sigma_pulse = 0.02;
    let bins: tprf::sensor::Bins = "0,0.01,400".parse()?;
    let clean = range_sensor(sigma_pulse, bins.clone(), 0.0)?;
    let ftrain = render::<f64>(&world, &Budget::new().with_horizon(ratio(21, 5)))?.tprfs[0]
        .terms
        .train();
    let expected = clean.expected(&ftrain)?.values;
    let peak = expected.iter().cloned().fold(0.0, f64::max);
    let truth_p = to_f64s(&positions);
    let truth_r = to_f64s(&reflectances);
    println!("\n| SNR | seed | max |Δp| | max |ΔR| | max |Δp|/CRB | max |ΔR|/CRB | stop |\n|---|---|---|---|---|---|---|");
    let mut shown = None;
    for snr in [20.0, 50.0, 200.0] {
        for seed in 0..3u64 {
            let sigma = peak / snr;
            let m = range_sensor(sigma_pulse, bins.clone(), sigma)?.measure(&ftrain, seed)?;
            match recover_noisy(&m.noisy, &clean, sigma_pulse, sigma, 4) {
                Ok(est) => {
                    let crb = est.report.crb_std.clone().unwrap_or(vec![f64::NAN; 8]);
                    let dp: Vec<f64> = (0..4)
                        .map(|j| (est.positions[j] - truth_p[j]).abs())
                        .collect();
                    let dr: Vec<f64> = (0..4)
                        .map(|j| (est.reflectances[j] - truth_r[j]).abs())
                        .collect();
                    let mx = |v: &[f64]| v.iter().cloned().fold(0.0, f64::max);
                    let zp: Vec<f64> = (0..4).map(|j| dp[j] / crb[j]).collect();
                    let zr: Vec<f64> = (0..4).map(|j| dr[j] / crb[4 + j]).collect();
                    println!(
                        "| {snr} | {seed} | {:.2e} | {:.2e} | {:.2} | {:.2} | {:?} |",
                        mx(&dp),
                        mx(&dr),
                        mx(&zp),
                        mx(&zr),
                        est.report.stop
                    );
                    if snr == 50.0 && seed == 0 {
                        shown = Some((m.noisy.clone(), est));
                    }
                }
                Err(e) => println!("| {snr} | {seed} | failed: {e} | | | | |"),
            }
        }
    }
    let (y, est) = shown.ok_or("the SNR-50 recovery failed")?;
    println!("\nSNR 50, seed 0: deconvolved impulses {:?}", est.impulses);
    println!(
        "approximate peeling: p = {:?}, R = {:?}",
        est.initial_positions, est.initial_reflectances
    );
    println!(
        "after matching:      p = {:?}, R = {:?}",
        est.positions, est.reflectances
    );
    println!("CRB std: {:?}", est.report.crb_std);
    let t = |i: usize| 0.005 + 0.01 * i as f64;
    plot_lines(
        "out/layers-fit.png",
        "hidden interfaces: noisy band-limited measurement (SNR 50) and the matched stack",
        "time",
        "bin value",
        &[
            Series::points(
                "measurement",
                y.iter().enumerate().map(|(i, v)| (t(i), *v)).collect(),
            ),
            Series::line(
                "matched stack (engine)",
                est.report
                    .fitted
                    .iter()
                    .enumerate()
                    .map(|(i, v)| (t(i), *v))
                    .collect(),
            ),
            Series::stems(
                "deconvolved impulses (weight / 20)",
                est.impulses.iter().map(|(a, w)| (*a, w / 20.0)).collect(),
            ),
        ],
        false,
        false,
    )?;
    plot_lines(
        "out/layers-world.png",
        "recovered interfaces against the truth (position, reflectance)",
        "position x",
        "reflectance R",
        &[
            Series::stems(
                "truth",
                truth_p
                    .iter()
                    .cloned()
                    .zip(truth_r.iter().cloned())
                    .collect(),
            ),
            Series::points(
                "approximate peeling of the deconvolution",
                est.initial_positions
                    .iter()
                    .cloned()
                    .zip(est.initial_reflectances.iter().cloned())
                    .collect(),
            ),
            Series::marks(
                "after matching",
                est.positions
                    .iter()
                    .cloned()
                    .zip(est.reflectances.iter().cloned())
                    .collect(),
            ),
        ],
        false,
        false,
    )?;
    let p = &est.report.profiles[2];
    let min = p.points.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
    plot_lines(
        "out/layers-profile.png",
        "likelihood slice of p2 (the third interface)",
        "p2",
        "NLL − min",
        &[
            Series::line(
                "NLL slice",
                p.points.iter().map(|(x, v)| (*x, v - min)).collect(),
            ),
            Series::vertical("truth 7/8", 0.875),
        ],
        false,
        false,
    )?;
    println!("wrote out/layers-fit.png, out/layers-world.png, out/layers-profile.png");
    Ok(())
}
