//! `tprf solve velocity` on the command line: a typed tprf-solve/1 report read back by
//! `SolveReport::from_json`, a plot, and clear errors for bad input.

use std::process::Command;
use tprf::io::solve::{SolveReport, SOLVE_FORMAT};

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

#[test]
fn solve_velocity_writes_a_typed_report_and_a_plot() {
    let dir = std::env::temp_dir().join(format!("tprf-cli-velocity-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let plot = dir.join("velocity.svg");
    let (code, out, err) = tprf(&[
        "solve",
        "velocity",
        "--returns",
        "3",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let report = SolveReport::from_json(&out).unwrap();
    let SolveReport::Velocity(r) = &report else {
        panic!("not a velocity report: {out}")
    };
    assert_eq!(r.format, SOLVE_FORMAT);
    assert_eq!(r.returns_used, 3);
    assert_eq!(r.precision.len(), 3);
    let beta = r.estimate["beta"];
    let crb = r.uncertainty.crb_std.as_ref().unwrap()["beta"];
    // Seed 7: a single draw, so only a loose check: within 5 CRBs of the truth 1/10.
    assert!((beta - 0.1).abs() < 5.0 * crb, "β̂ = {beta}, CRB {crb}");
    assert!(r.precision[2].crb_time < r.precision[0].crb_time);
    assert!(std::fs::metadata(&plot).unwrap().len() > 1000);
    // Written and read back, the report is the same.
    assert_eq!(
        SolveReport::from_json(&report.to_json_pretty()).unwrap(),
        report
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn solve_velocity_rejects_bad_input() {
    for (args, needle) in [
        (vec!["--beta", "1"], "|β| ≥ 1"),
        (vec!["--beta=-3/2"], "|β| ≥ 1"),
        (vec!["--front-reflectance", "1"], "--front-reflectance"),
        (vec!["--returns", "0"], "--returns"),
        (vec!["--sigma=-1"], "--sigma"),
        (vec!["--beta", "x"], "--beta"),
    ] {
        let mut all = vec!["solve", "velocity"];
        all.extend(args.iter().copied());
        let (code, _, err) = tprf(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}
