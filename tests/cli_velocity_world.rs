//! `tprf solve velocity` on a measurement file and on `--simulate WORLD.json`: the model is
//! any world with a moving interface (`VelocityModel`), the data a `tprf measure`-style
//! measurement JSON and the returns' wavelengths.

use std::process::Command;
use tprf::io::solve::SolveReport;
use tprf::line::motion::{render_motion, MotionWorld, MotionWorldSpec};
use tprf::sensor::{output, Bins, Envelope, Noise, Sensor};
use tprf::Budget;

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

const WORLD: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/examples/worlds/receding-cavity.json"
);

fn velocity(out: &str) -> tprf::io::solve::VelocityReport {
    match SolveReport::from_json(out).unwrap() {
        SolveReport::Velocity(r) => r,
        _ => panic!("not a velocity report: {out}"),
    }
}

#[test]
fn a_measurement_file_and_measured_wavelengths_give_beta() {
    // Measure the cavity (β = 1/10) with the library: Gaussian pulse σ = 0.02, bins of 0.01
    // to t = 11, read noise 2e-4, seed 3 — then estimate from the file.
    let spec: MotionWorldSpec =
        serde_json::from_str(&std::fs::read_to_string(WORLD).unwrap()).unwrap();
    let world = MotionWorld::from_spec(spec).unwrap();
    let sensor = Sensor::new(
        "gaussian:0.02".parse().unwrap(),
        Envelope::Dirac,
        "0,0.01,1100".parse::<Bins>().unwrap().into(),
    )
    .unwrap()
    .with_noise(Noise::Gaussian { sigma: 2e-4 })
    .unwrap();
    let r = render_motion::<f64>(&world, &Budget::new().with_horizon(sensor.horizon())).unwrap();
    let m = r.measure(0, &sensor, 3).unwrap();
    let dir = std::env::temp_dir().join(format!("tprf-cli-velocity-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("m.json");
    output::write_json(&m, &file).unwrap();
    // The returns' wavelengths without error: 500/D^j, D = 0.9/1.1, j = 1, 2.
    let d: f64 = 0.9 / 1.1;
    let w = format!("{},{}", 500.0 / d, 500.0 / (d * d));
    let (code, out, err) = tprf(&[
        "solve",
        "velocity",
        file.to_str().unwrap(),
        "--world",
        WORLD,
        "--measured-wavelengths",
        &w,
    ]);
    assert_eq!(code, 0, "{err}");
    let rep = velocity(&out);
    assert!(rep.truth.is_none());
    assert_eq!(rep.returns_used, 2);
    let beta = rep.estimate["beta"];
    let crb = rep.uncertainty.crb_std.as_ref().unwrap()["beta"];
    assert!((beta - 0.1).abs() < 4.0 * crb, "β̂ = {beta}, CRB {crb}");
    // Exact wavelengths: the spectral match recovers β to the optimiser's tolerance.
    let spectral = rep.spectral.matching.estimate["beta"];
    assert!((spectral - 0.1).abs() < 1e-6, "{spectral}");
    assert_eq!(rep.precision.len(), 2);
    assert!(rep.precision[1].crb_spectral < rep.precision[0].crb_spectral);
    // The same file without the wavelengths, and world options without a measurement.
    let (code, _, err) = tprf(&["solve", "velocity", file.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("--measured-wavelengths"), "{err}");
    let (code, _, err) = tprf(&["solve", "velocity", "--bins", "0,1,10"]);
    assert_eq!(code, 2);
    assert!(err.contains("--bins"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn simulate_a_world_file() {
    let (code, out, err) = tprf(&[
        "solve",
        "velocity",
        "--simulate",
        WORLD,
        "--bins",
        "0,0.01,1100",
        "--returns",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    let rep = velocity(&out);
    assert_eq!(rep.truth.as_ref().unwrap()["beta"], 0.1);
    let beta = rep.estimate["beta"];
    let crb = rep.uncertainty.crb_std.as_ref().unwrap()["beta"];
    assert!((beta - 0.1).abs() < 4.0 * crb, "β̂ = {beta}, CRB {crb}");
    assert_eq!(rep.spectral.wavelengths.len(), 3);
    // Each extra return tightens both bounds.
    for p in rep.precision.windows(2) {
        assert!(p[1].crb_time < p[0].crb_time && p[1].crb_spectral < p[0].crb_spectral);
    }
    // Too few bins for the returns asked for.
    let (code, _, err) = tprf(&[
        "solve",
        "velocity",
        "--simulate",
        WORLD,
        "--bins",
        "0,0.01,300",
        "--returns",
        "3",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("returns"), "{err}");
    // No bins.
    let (code, _, err) = tprf(&["solve", "velocity", "--simulate", WORLD]);
    assert_eq!(code, 2);
    assert!(err.contains("--bins"), "{err}");
}
