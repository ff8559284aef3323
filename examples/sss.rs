//! Subsurface scattering: the engine's microgeometry converging to the rod model, and
//! (μa, μb) estimated from one noisy single-pixel measurement, with error against noise.
//!
//! Run with `cargo run --release --example sss`.

use tprf::inverse::rod::RodModel;
use tprf::inverse::sss::{microgeometry_error, microgeometry_render, RodTerm, SssSetup};
use tprf::plot::{plot_lines, Series};
use tprf::sensor::{Envelope, Noise, Sensor};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    std::fs::create_dir_all("out")?;
    // 1. Convergence of the engine's microgeometry to the rod (bins of 0.2 over [0, 4)).
    let rod = RodModel::new(0.3, 2.0)?;
    println!("| dx | L1 error (engine vs rod) | observed order | seconds |\n|---|---|---|---|");
    let mut pts = Vec::new();
    let mut previous: Option<f64> = None;
    for m in [10u32, 20, 40, 80, 160, 320, 640, 1280] {
        let t = std::time::Instant::now();
        let e = microgeometry_error(&rod, m, 0.2, 4.0)?;
        let order = previous.map(|p| (p / e).log2());
        println!(
            "| 1/{m} | {e:.4e} | {} | {:.2} |",
            order.map(|o| format!("{o:.3}")).unwrap_or("-".into()),
            t.elapsed().as_secs_f64()
        );
        previous = Some(e);
        pts.push((1.0 / m as f64, e));
    }
    let c = pts.last().map(|p| p.1 / p.0).unwrap_or(1.0);
    plot_lines(
        "out/sss-convergence.png",
        "microgeometry (tprf::line::render) → rod model, μa = 0.3, μb = 2",
        "spacing dx",
        "L1 error of the binned response",
        &[
            Series::markers("engine microgeometry vs rod", pts.clone()),
            Series::line(
                "first order: c·dx",
                pts.iter().map(|p| (p.0, c * p.0)).collect(),
            ),
        ],
        true,
        true,
    )?;
    // The responses themselves, binned at 0.05.
    let bin = 0.1;
    let rod_bins: Vec<(f64, f64)> = (0..30)
        .map(|k| {
            let a = k as f64 * bin;
            Ok::<_, tprf::inverse::InverseError>((
                a + 0.5 * bin,
                rod.integral(a, a + bin)?.value / bin,
            ))
        })
        .collect::<Result<_, _>>()?;
    let mut series = vec![Series::line("rod model R(t), binned", rod_bins)];
    for m in [20u32, 80] {
        let w = microgeometry_render(&rod, m, 3.0)?;
        let per = (bin * m as f64 / 2.0).round() as usize;
        let pts: Vec<(f64, f64)> = w
            .chunks(per)
            .take(30)
            .enumerate()
            .map(|(k, c)| (k as f64 * bin + 0.5 * bin, c.iter().sum::<f64>() / bin))
            .collect();
        series.push(Series::markers(
            &format!("engine microgeometry dx = 1/{m}"),
            pts,
        ));
    }
    plot_lines(
        "out/sss-responses.png",
        "reflected flux of the rod: microgeometry through the engine vs the rod model",
        "time after entry",
        "flux (bin integral / bin width)",
        &series,
        false,
        false,
    )?;

    // 2. Estimation of (μa, μb) from a single pixel, error against noise.
    let sensor = Sensor::new(
        "gaussian:0.05".parse()?,
        Envelope::Dirac,
        "0,0.05,100".parse::<tprf::sensor::Bins>()?.into(),
    )?;
    let truth = RodTerm {
        rod,
        energy: 1.0,
        delay: 0.5,
    };
    let clean = truth.expected(&sensor)?;
    let peak = clean.values.iter().cloned().fold(0.0, f64::max);
    println!(
        "\nbinning error bound of the noise-free measurement: {:.2e}",
        clean.abs_error
    );
    println!("\n| SNR | trials | μa bias | μa RMSE | μa CRB | μb bias | μb RMSE | μb CRB |\n|---|---|---|---|---|---|---|---|");
    let mut last = None;
    for snr in [10.0, 30.0, 100.0, 300.0] {
        let sigma = peak / snr;
        let setup = SssSetup {
            sensor: sensor.clone(),
            energy: 1.0,
            delay: 0.5,
            noise_sigma: sigma,
            mu_a: (0.0, 1.5, 11),
            mu_b: (0.5, 5.0, 11),
        };
        let matcher = setup.matcher()?;
        let noisy = sensor.clone().with_noise(Noise::Gaussian { sigma })?;
        let (mut ea, mut eb, mut crb) = (Vec::new(), Vec::new(), vec![0.0, 0.0]);
        let trials = 12;
        for seed in 0..trials {
            let y = noisy.measure(
                &tprf::ImpulseTrain::<f64>::empty(),
                1000 * snr as u64 + seed,
            )?;
            // The rod is a continuous term: add its expectation to the (empty-train) noise.
            let y: Vec<f64> = y
                .noisy
                .iter()
                .zip(&clean.values)
                .map(|(n, c)| n + c)
                .collect();
            let r = matcher.solve(&y)?;
            ea.push(r.estimate[0] - 0.3);
            eb.push(r.estimate[1] - 2.0);
            if let Some(c) = &r.crb_std {
                crb[0] += c[0] / trials as f64;
                crb[1] += c[1] / trials as f64;
            }
            last = Some((y, r));
        }
        let stats = |e: &[f64]| {
            let n = e.len() as f64;
            (
                e.iter().sum::<f64>() / n,
                (e.iter().map(|x| x * x).sum::<f64>() / n).sqrt(),
            )
        };
        let (ba, ra) = stats(&ea);
        let (bb, rb) = stats(&eb);
        println!(
            "| {snr} | {trials} | {ba:.2e} | {ra:.2e} | {:.2e} | {bb:.2e} | {rb:.2e} | {:.2e} |",
            crb[0], crb[1]
        );
    }
    if let Some((y, r)) = last {
        let t = |i: usize| 0.025 + 0.05 * i as f64;
        plot_lines(
            "out/sss-fit.png",
            &format!(
                "single-pixel SSS (SNR 300): fit μa = {:.4}, μb = {:.4} (truth 0.3, 2)",
                r.estimate[0], r.estimate[1]
            ),
            "time",
            "bin value",
            &[
                Series::points(
                    "measurement",
                    y.iter().enumerate().map(|(i, v)| (t(i), *v)).collect(),
                ),
                Series::line(
                    "matched rod",
                    r.fitted
                        .iter()
                        .enumerate()
                        .map(|(i, v)| (t(i), *v))
                        .collect(),
                ),
            ],
            false,
            false,
        )?;
        for (k, p) in r.profiles.iter().enumerate() {
            let min = p.points.iter().map(|x| x.1).fold(f64::INFINITY, f64::min);
            plot_lines(
                format!("out/sss-profile-{}.png", p.parameter),
                &format!(
                    "likelihood slice of {} (estimate {:.4})",
                    p.parameter, r.estimate[k]
                ),
                p.parameter,
                "NLL − min",
                &[
                    Series::line(
                        "NLL slice",
                        p.points.iter().map(|(x, v)| (*x, v - min)).collect(),
                    ),
                    Series::vertical("truth", [0.3, 2.0][k]),
                ],
                false,
                false,
            )?;
        }
    }
    println!("wrote out/sss-convergence.png, out/sss-responses.png, out/sss-fit.png, out/sss-profile-*.png");
    Ok(())
}
