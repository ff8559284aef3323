//! `tprf solve range|layers|sss`: JSON reports with estimate, uncertainty and truth, and
//! clear errors (exit code 2) for bad inputs.

use std::path::PathBuf;
use std::process::Command;

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn temp(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tprf-inverse-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn range_world() -> PathBuf {
    let w = tprf::inverse::ranging::first_surface_world(0.75, 0.3, None).unwrap();
    temp(
        "range-world.json",
        &serde_json::to_string(w.spec()).unwrap(),
    )
}

#[test]
fn solve_range_reports_estimate_uncertainty_and_truth() {
    let w = range_world();
    let (code, out, err) = tprf(&[
        "solve",
        "range",
        "--simulate",
        w.to_str().unwrap(),
        "--pulse",
        "gaussian:0.05",
        "--bins",
        "0,0.01,300",
        "--noise",
        "gaussian:0.002",
        "--seed",
        "3",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    // The report is the library's typed struct, with its format tag.
    assert_eq!(v["format"], tprf::io::solve::SOLVE_FORMAT);
    assert_eq!(v["application"], "range");
    let typed = tprf::io::solve::SolveReport::from_json(&out).unwrap();
    let tprf::io::solve::SolveReport::Range(r) = &typed else {
        panic!("not a range report: {typed:?}")
    };
    assert_eq!(
        r.estimate.as_ref().map(|e| e["depth"]),
        v["estimate"]["depth"].as_f64()
    );
    // Truth: the surface at 3/4 (exact on the 2⁻²⁰ grid).
    assert_eq!(v["truth"]["depth"], 0.75);
    let d = v["estimate"]["depth"].as_f64().unwrap();
    let crb = v["uncertainty"]["crb_std"]["depth"].as_f64().unwrap();
    // Peak ≈ 0.3·0.01/(√(2π)·0.05) = 0.024, SNR 12: the CRB is ~1e−3; allow 5 of them.
    assert!(crb > 0.0 && crb < 3e-3, "{crb}");
    assert!((d - 0.75).abs() < 5.0 * crb, "{d} ± {crb}");
    assert_eq!(v["stop"], "converged");
    for k in ["cfd", "gaussian_fit", "matching"] {
        assert!(
            v["estimators"][k]["depth"].is_f64(),
            "{k}: {}",
            v["estimators"]
        );
    }
}

#[test]
fn solve_layers_exact_returns_the_world() {
    let q = |n: i64, d: i64| tprf::Exact::new(n.into(), d.into());
    let spec =
        tprf::inverse::layers::layered_world(&[q(1, 4), q(5, 8)], &[q(1, 3), q(1, 2)]).unwrap();
    let p = temp("layers-world.json", &serde_json::to_string(&spec).unwrap());
    let (code, out, err) = tprf(&[
        "solve",
        "layers",
        "--simulate",
        p.to_str().unwrap(),
        "--interfaces",
        "2",
        "--exact",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        v["estimate"]["positions"],
        serde_json::json!(["1/4", "5/8"])
    );
    assert_eq!(
        v["estimate"]["reflectances"],
        serde_json::json!(["1/3", "1/2"])
    );
    assert_eq!(v["recovered_world_equals_original"], true);
    let typed = tprf::io::solve::SolveReport::from_json(&out).unwrap();
    assert!(
        matches!(&typed, tprf::io::solve::SolveReport::ExactLayers(r) if r.stop == tprf::io::solve::ExactStop::Exact),
        "{typed:?}"
    );
}

#[test]
fn solve_sss_from_the_rod_model() {
    let (code, out, err) = tprf(&[
        "solve",
        "sss",
        "--rod",
        "0.3,2",
        "--pulse",
        "gaussian:0.05",
        "--bins",
        "0,0.05,100",
        "--noise",
        "gaussian:0.0004",
        "--delay",
        "0.5",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for (k, truth) in [("mu_a", 0.3), ("mu_b", 2.0)] {
        let e = v["estimate"][k].as_f64().unwrap();
        let s = v["uncertainty"]["crb_std"][k].as_f64().unwrap();
        assert!((e - truth).abs() < 4.0 * s, "{k}: {e} ± {s}");
    }
    // The typed report: the mean free path is 1/(μa + μb) of its own estimate.
    let typed = tprf::io::solve::SolveReport::from_json(&out).unwrap();
    let tprf::io::solve::SolveReport::Sss(r) = &typed else {
        panic!("not an sss report: {typed:?}")
    };
    let (a, b) = (r.estimate["mu_a"], r.estimate["mu_b"]);
    assert_eq!(r.mean_free_path, 1.0 / (a + b));
    assert!(r.truth.as_ref().unwrap().binning_error_bound.is_some());
}

#[test]
fn bad_inputs_are_clear_errors_with_exit_code_2() {
    let w = range_world();
    let w = w.to_str().unwrap();
    let (code, _, err) = tprf(&["solve", "range"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("give a measurement file or --simulate"),
        "{err}"
    );
    let (code, _, err) = tprf(&[
        "solve",
        "range",
        "--simulate",
        w,
        "--noise",
        "gaussian:0.01",
        "--depth-range",
        "1,0.5",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("`depth` = [1, 0.5)"), "{err}");
    let (code, _, err) = tprf(&[
        "solve",
        "range",
        "--simulate",
        w,
        "--noise",
        "gaussian:0.01",
        "--reflectance-range",
        "0.3,0.3",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("`reflectance` = [0.3, 0.3)"), "{err}");
    // A measurement whose samples disagree with its bins, and an empty one.
    let sensor =
        tprf::inverse::ranging::range_sensor(0.05, "0,0.01,300".parse().unwrap(), 0.01).unwrap();
    let mut m = sensor
        .measure(&tprf::ImpulseTrain::<f64>::empty(), 1)
        .unwrap();
    m.noisy.truncate(200);
    let bad = temp("short.json", &serde_json::to_string(&m).unwrap());
    let (code, _, err) = tprf(&["solve", "range", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("200 samples but its sampling has 300 bins"),
        "{err}"
    );
    m.noisy.clear();
    let empty = temp("empty.json", &serde_json::to_string(&m).unwrap());
    let (code, _, err) = tprf(&["solve", "sss", empty.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(err.contains("the measurement is empty"), "{err}");
    let (code, _, err) = tprf(&["solve", "sss", "--rod", "0.3,-2"]);
    assert_eq!(code, 2);
    assert!(err.contains("mu_b"), "{err}");
}

#[test]
fn solve_range_from_a_measurement_file() {
    // The sensor's JSON measurement of a surface at depth 0.6 (no truth in the file).
    let w = tprf::inverse::ranging::first_surface_world(0.6, 0.5, None).unwrap();
    let train = tprf::line::render::<f64>(&w, &tprf::Budget::new())
        .unwrap()
        .tprfs[0]
        .terms
        .train();
    let sensor =
        tprf::inverse::ranging::range_sensor(0.05, "0,0.01,200".parse().unwrap(), 0.002).unwrap();
    let m = sensor.measure(&train, 4).unwrap();
    let mut text = Vec::new();
    tprf::sensor::output::write_json_to(&m, &mut text).unwrap();
    let p = temp(
        "range-measurement.json",
        std::str::from_utf8(&text).unwrap(),
    );
    let (code, out, err) = tprf(&[
        "solve",
        "range",
        p.to_str().unwrap(),
        "--depth-range",
        "0.3,0.9",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert!(v["truth"].is_null());
    let d = v["estimate"]["depth"].as_f64().unwrap();
    let s = v["uncertainty"]["crb_std"]["depth"].as_f64().unwrap();
    assert!((d - 0.6).abs() < 5.0 * s, "{d} ± {s}");
}

#[test]
fn solve_sss_rod_shot_noise_applies_to_the_rod_signal() {
    // `--rod` simulates the rod's continuous term. Shot noise must act on the rod signal
    // itself: two seeds give two different measurements and so two different estimates.
    // (Before the response types carried continuous terms, the noise was drawn for an empty
    // train and the clean rod added afterwards, so shot noise never touched the rod and every
    // seed gave the same estimate.)
    let estimate = |seed: &str| {
        let (code, out, err) = tprf(&[
            "solve",
            "sss",
            "--rod",
            "0.3,2",
            "--noise",
            "shot:scale=1e4",
            "--sigma",
            "0.001",
            "--seed",
            seed,
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        (
            v["estimate"]["mu_a"].as_f64().unwrap(),
            v["estimate"]["mu_b"].as_f64().unwrap(),
        )
    };
    let (a, b) = (estimate("1"), estimate("2"));
    assert_ne!(a, b, "shot noise did not reach the rod signal");
}
