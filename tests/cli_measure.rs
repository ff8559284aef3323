//! `tprf measure`: its outputs against hand-derived values and against the library computed
//! here (`render` + `Sensor`), and its errors.
//!
//! The seed world (examples/worlds/seed-two-walls.json) has walls at ∓1 with R = 1/2, a
//! unit pulse each way from 0 and the observer at 1/2 seeing light from the left: the k-th
//! impulse arrives at (4k + 1)/2 with weight 2^−k (REFERENCE.md §2, tests/cli.rs).

use std::path::PathBuf;
use std::process::Command;
use tprf::io::load_world;
use tprf::line::render;
use tprf::sensor::Envelope;
use tprf::sensor::{Bins, Measurement, Noise, Sensor};
use tprf::{parse_exact as q, Budget, Exact, ImpulseTrain};

const SEED: &str = "examples/worlds/seed-two-walls.json";

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .arg("measure")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    let (code, stdout, stderr) = (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    (code, stdout, stderr)
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tprf-cli-measure-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The seed observer's train, rendered through the library to a generous horizon.
fn seed_train(horizon: &str) -> ImpulseTrain<Exact> {
    let world = load_world(&PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(SEED)).unwrap();
    let r = render::<Exact>(&world, &Budget::new().with_horizon(q(horizon).unwrap())).unwrap();
    r.tprfs[0].terms.train()
}

fn exact_strings(v: &serde_json::Value) -> Vec<String> {
    v["expected_exact"]
        .as_array()
        .expect("expected_exact is a list")
        .iter()
        .map(|x| x.as_str().unwrap().to_string())
        .collect()
}

#[test]
fn box_pulse_gives_exact_expectations_on_stdout() {
    let (code, out, err) = tprf(&[SEED, "--pulse", "box:1", "--bins", "0,1,6"]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(
        (v["world"].as_str(), v["observer"].as_str()),
        (Some("seed two walls"), Some("o"))
    );
    // By hand: the box [τ, τ + 1) of the impulse at 1/2 (weight 1) covers half of bins 0 and
    // 1; the one at 5/2 (1/2) halves over bins 2 and 3; the one at 9/2 (1/4) over 4 and 5.
    assert_eq!(
        exact_strings(&v),
        ["1/2", "1/2", "1/4", "1/4", "1/8", "1/8"]
    );
    // The document also reads back as a Measurement, equal to the library's.
    let m: Measurement = serde_json::from_str(&out).unwrap();
    let sensor = Sensor::new(
        "box:1".parse().unwrap(),
        Envelope::Dirac,
        "0,1,6".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    let e = sensor.expected(&seed_train("40")).unwrap();
    assert_eq!(m.expected_exact, e.exact);
    assert_eq!(m.expected, e.values);
    assert_eq!(m.noisy, m.expected, "no noise sources");
}

#[test]
fn gaussian_pulse_with_ambient_and_noise_matches_the_library() {
    let args = [
        SEED,
        "--pulse",
        "gaussian:0.05",
        "--bins",
        "0,0.01,1000",
        "--ambient",
        "1/100",
        "--noise",
        "gaussian:0.001",
        "--noise",
        "shot:scale=1e5",
        "--seed",
        "11",
    ];
    let (code, out, err) = tprf(&args);
    assert_eq!(code, 0, "{err}");
    let m: Measurement = serde_json::from_str(&out).unwrap();
    assert_eq!(m.len(), 1000);
    assert!(
        m.expected_exact.is_none(),
        "a Gaussian kernel has no exact expectation"
    );
    let sensor = Sensor::new(
        "gaussian:0.05".parse().unwrap(),
        Envelope::Dirac,
        "0,0.01,1000".parse::<Bins>().unwrap().into(),
    )
    .unwrap()
    .with_ambient(q("1/100").unwrap())
    .unwrap()
    .with_noise(Noise::Gaussian { sigma: 0.001 })
    .unwrap()
    .with_noise(Noise::Shot {
        photons_per_energy: 1e5,
    })
    .unwrap();
    let lib = sensor.measure(&seed_train("40"), 11).unwrap();
    for (a, b) in m.expected.iter().zip(&lib.expected) {
        assert!((a - b).abs() <= 1e-15, "{a} vs {b}");
    }
    assert_eq!(m.noisy, lib.noisy, "same seed, same noise");
    assert_ne!(m.noisy, m.expected, "the noise sources are applied");
    // Energy by hand: the impulses at 1/2, 5/2, 9/2, 13/2, 17/2 lie ≥ 1.5 = 30σ inside
    // [0, 10), so the bins hold 1 + 1/2 + 1/4 + 1/8 + 1/16 = 31/16, plus ambient 1/100 × 10.
    let total: f64 = m.expected.iter().sum();
    assert!((total - (31.0 / 16.0 + 0.1)).abs() < 1e-9, "{total}");
}

#[test]
fn the_default_horizon_reaches_impulses_just_after_the_last_bin() {
    // Bins [0, 1), [1, 2); the impulse at 5/2 (weight 1/2) lies after the last bin but its
    // Gaussian (σ = 1/2) reaches back into [1, 2): it must be rendered.
    let (code, out, err) = tprf(&[SEED, "--pulse", "gaussian:1/2", "--bins", "0,1,2"]);
    assert_eq!(code, 0, "{err}");
    let m: Measurement = serde_json::from_str(&out).unwrap();
    let sensor = Sensor::new(
        "gaussian:1/2".parse().unwrap(),
        Envelope::Dirac,
        "0,1,2".parse::<Bins>().unwrap().into(),
    )
    .unwrap();
    let full = sensor.expected(&seed_train("40")).unwrap().values;
    let first_only = sensor
        .expected(&ImpulseTrain::from_pairs([(
            q("1/2").unwrap(),
            q("1").unwrap(),
        )]))
        .unwrap()
        .values;
    for i in 0..2 {
        assert!(
            (m.expected[i] - full[i]).abs() < 1e-15,
            "{:?} vs {full:?}",
            m.expected
        );
    }
    // The later impulse's share of bin 1 is (1/2)(Φ(−1) − Φ(−3)) ≈ 0.0786: clearly there.
    assert!(m.expected[1] - first_only[1] > 0.07, "{:?}", m.expected);
}

#[test]
fn observer_selection_and_csv_on_stdout() {
    // single-interface.json: the pulse from −1 meets the interface at 0 at t = 1 and 1/2 of it
    // goes on to the observer "transmitted" at 1, at t = 2. A box of 1 puts it all in [2, 3).
    let (code, out, err) = tprf(&[
        "examples/worlds/single-interface.json",
        "--observer",
        "transmitted",
        "--pulse",
        "box:1",
        "--bins",
        "0,1,4",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(
        lines,
        [
            "index,start,end,expected,noisy,expected_exact",
            "0,0,1,0,0,0",
            "1,1,2,0,0,0",
            "2,2,3,0.5,0.5,1/2",
            "3,3,4,0,0,0",
        ]
    );
}

#[test]
fn npy_file_and_plot_are_written() {
    let dir = temp_dir("npy");
    let npy = dir.join("m.npy");
    let svg = dir.join("m.svg");
    let (code, out, err) = tprf(&[
        SEED,
        "--pulse",
        "box:1",
        "--bins",
        "0,1,6",
        "-o",
        npy.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.is_empty(), "the measurement went to the file: {out}");
    use ndarray_npy::ReadNpyExt;
    let a = ndarray::Array2::<f64>::read_npy(std::fs::File::open(&npy).unwrap()).unwrap();
    assert_eq!(a.shape(), [6, 4]);
    // Columns start, end, expected, noisy; the values of the first test, by hand.
    let want = [0.5, 0.5, 0.25, 0.25, 0.125, 0.125];
    for i in 0..6 {
        assert_eq!([a[[i, 0]], a[[i, 1]]], [i as f64, i as f64 + 1.0]);
        assert_eq!([a[[i, 2]], a[[i, 3]]], [want[i], want[i]]);
    }
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains("measured bin values, noisy (right axis)"));
    assert!(text.contains("expected bin values (right axis)"));
    assert!(text.contains("1/4"), "the stems carry exact labels");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_format_follows_the_output_extension() {
    let dir = temp_dir("ext");
    let csv = dir.join("m.csv");
    let (code, _, err) = tprf(&[SEED, "--bins", "0,1,3", "-o", csv.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    // A Dirac pulse: the impulse at 1/2 (weight 1) falls in bin 0, the one at 5/2 in bin 2.
    let text = std::fs::read_to_string(&csv).unwrap();
    assert_eq!(text.lines().nth(1), Some("0,0,1,1,1,1"));
    assert_eq!(text.lines().nth(3), Some("2,2,3,0.5,0.5,1/2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_options_exit_2_naming_the_option_and_value() {
    let cases: &[(&[&str], &[&str])] = &[
        (
            &["--bins", "0,1,4", "--pulse", "gaussian:0"],
            &["--pulse", "gaussian:0"],
        ),
        (
            &["--bins", "0,1,4", "--pulse", "laser"],
            &["--pulse", "laser"],
        ),
        (&["--bins", "0,1,0"], &["--bins", "0,1,0"]),
        (&["--bins", "0,-1,4"], &["--bins", "0,-1,4"]),
        (
            &["--bins", "0,1,4", "--noise", "pink:1"],
            &["--noise", "pink:1"],
        ),
        (
            &["--bins", "0,1,4", "--ambient", "-1"],
            &["--ambient", "-1"],
        ),
        (
            &["--bins", "0,1,4", "--observer", "nobody"],
            &["--observer", "nobody", "o"],
        ),
        (&["--bins", "0,1,4", "--format", "npy"], &["npy", "-o"]),
        (
            &["--bins", "0,1,4", "--format", "xml"],
            &["--format", "xml"],
        ),
        (&["--bins", "0,1,4", "-o", "m.txt"], &["-o", "m.txt"]),
        (
            &["--bins", "0,1,4", "--plot", "m.jpg"],
            &["--plot", "m.jpg"],
        ),
        (
            &["--bins", "0,1,4", "--horizon", "soon"],
            &["--horizon", "soon"],
        ),
        (&[], &["--bins"]),
    ];
    for (args, words) in cases {
        let mut all = vec![SEED];
        all.extend_from_slice(args);
        let (code, out, err) = tprf(&all);
        assert_eq!(code, 2, "{args:?}: {out}{err}");
        for w in *words {
            assert!(
                err.contains(w),
                "{args:?}: the message should name {w:?}: {err}"
            );
        }
    }
    let (code, _, err) = tprf(&["no/such/world.json", "--bins", "0,1,4"]);
    assert_eq!(code, 2);
    assert!(err.contains("no/such/world.json"), "{err}");
}

#[test]
fn demo_writes_figures_and_measurements() {
    let dir = temp_dir("demo");
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(["demo", "--out", dir.to_str().unwrap()])
        .output()
        .expect("the binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    for world in ["seed-two-walls", "glass-slab", "absorbing-stack"] {
        for fig in [
            "world",
            "spacetime",
            "tree",
            "streak",
            "tprf-",
            "layers-",
            "measure-",
        ] {
            for ext in ["png", "svg"] {
                let found = std::fs::read_dir(&dir).unwrap().any(|e| {
                    let name = e.unwrap().file_name().to_string_lossy().to_string();
                    name.starts_with(&format!("{world}.{fig}")) && name.ends_with(ext)
                });
                assert!(found, "no {world}.{fig}*.{ext}");
            }
        }
    }
    let png = std::fs::read(dir.join("seed-two-walls.measure-o.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
    assert!(
        stdout.contains("seed-two-walls.{") && stdout.contains(" measure-o.png"),
        "the demo lists what it wrote: {stdout}"
    );
    // The seed measurement: impulses 2^−k at (4k + 1)/2 up to the plot horizon 16 (k ≤ 7),
    // all ≥ 10σ inside the bins [0, 16): 255/128 in all, plus ambient 1/100 × 16.
    let m: Measurement = serde_json::from_str(
        &std::fs::read_to_string(dir.join("seed-two-walls.measure-o.json")).unwrap(),
    )
    .unwrap();
    let total: f64 = m.expected.iter().sum();
    assert!((total - (255.0 / 128.0 + 0.16)).abs() < 1e-9, "{total}");
    check_plane_demo(&dir);
    check_seed_2d_world(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The 2D part of `tprf demo`: for each built-in scene (stem, the demo's bins end T, its
/// light-in-flight frame count), the report is a balanced `tprf-render/2` report, the diagram
/// and every frame decode, the GIF has one frame per time, and each camera's `.npy` streak
/// image has the camera's pixel count (read from the scene file, not from the binary) by the
/// bin count, and holds exactly the camera terms of the report that fall in [0, T): the ideal
/// sensor bins Dirac terms without loss.
fn check_plane_demo(dir: &std::path::Path) {
    // (stem, bins as the demo sets them: start 0, width, count; light-in-flight frames).
    let scenes = [
        ("mirror-corner", 1.0 / 32.0, 512, 24),
        ("glass-slab-oblique", 1.0 / 32.0, 512, 24),
        ("prism", 1.0 / 32.0, 640, 24),
        ("mirror-box", 1.0 / 16.0, 640, 48),
        ("seed-2d-world", 1.0 / 16.0, 384, 30),
        ("v-shape", 1.0 / 32.0, 512, 12),
        ("two-boxes", 1.0 / 16.0, 384, 16),
    ];
    for (stem, width, bins, frames) in scenes {
        let read =
            |name: &str| std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let report: serde_json::Value =
            serde_json::from_slice(&read(&format!("{stem}.render.json"))).unwrap();
        assert_eq!(report["format"], "tprf-render/2", "{stem}");
        assert_eq!(report["dimension"], 2, "{stem}");
        let ledger = &report["ledger"];
        let imbalance = ledger["imbalance"]["f64"].as_f64().unwrap();
        let bound = ledger["error_bound"].as_f64().unwrap();
        assert!(imbalance.abs() <= bound, "{stem}: {imbalance} > {bound}");
        let png = read(&format!("{stem}.scene.png"));
        image::load_from_memory(&png).unwrap_or_else(|e| panic!("{stem}.scene.png: {e}"));
        assert!(read(&format!("{stem}.scene.svg")).starts_with(b"<svg"));
        let gif = read(&format!("{stem}.flight.gif"));
        let mut decoder = gif::DecodeOptions::new().read_info(gif.as_slice()).unwrap();
        let mut n = 0;
        while decoder.read_next_frame().unwrap().is_some() {
            n += 1;
        }
        assert_eq!(n, frames, "{stem}.flight.gif frames");
        for i in 0..frames {
            let name = format!("{stem}.flight-{i:03}.png");
            image::load_from_memory(&read(&name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        }
        // Cameras from the scene file itself.
        let spec: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(format!("examples/scenes/{stem}.json")).unwrap(),
        )
        .unwrap();
        for cam in spec["observers"].as_array().unwrap() {
            if cam["type"] != "camera" {
                continue;
            }
            let name = cam["name"].as_str().unwrap();
            let pixels = cam["pixels"].as_u64().unwrap() as usize;
            let npy = read(&format!("{stem}.streak-{name}.npy"));
            let (shape, data) = npy_f64(&npy);
            assert_eq!(shape, (pixels, bins), "{stem}.streak-{name}.npy");
            let t_end = width * bins as f64;
            let in_bins: f64 = report["observers"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|o| o["observer"] == name)
                .flat_map(|o| o["terms"].as_array().unwrap().iter())
                .filter(|t| t["time"]["f64"].as_f64().unwrap() < t_end)
                .map(|t| t["weight"]["f64"].as_f64().unwrap())
                .sum();
            // The diffuse single bounce: continuous terms, cut at the render's horizon,
            // which the demo sets to the bins' end T; the sensor integrates them to the
            // quadrature's relative tolerance (1e−11).
            let continuous: f64 = report["observers"]
                .as_array()
                .unwrap()
                .iter()
                .filter(|o| o["observer"] == name)
                .filter_map(|o| o["continuous_total"].as_f64())
                .sum();
            let in_bins = in_bins + continuous;
            let streak: f64 = data.iter().sum();
            assert!(in_bins > 0.0, "{stem}: the camera sees something");
            let tol = if continuous > 0.0 { 1e-9 } else { 1e-12 };
            assert!(
                (streak - in_bins).abs() <= tol * in_bins,
                "{stem}.streak-{name}.npy holds {streak}, the report's camera terms {in_bins}"
            );
        }
    }
}

/// The seed's 2D world in the demo: the layers figure decodes; the Monte Carlo report has
/// the eye, 200 000 paths and layers k = 0..=6 in the layer bins (0, 1/4, 96); its bounce-1
/// layer agrees with the exact single bounce of `layers.csv` within 4 standard errors in
/// every scored bin (≈ 60 bins: a correct tracer fails that with probability ≈ 4·10⁻³, and the
/// demo's seed is fixed); the deterministic layer k = 2 agrees with the Monte Carlo's in every
/// scored bin and layers k = 2..=4 in total, within 4 standard errors plus the stated error;
/// `layers.csv` agrees with the JSON; the measurement has 450 bins from t = 2 and its
/// expected values sum to the exact single bounce plus the deterministic layers k = 2..=6 of
/// `layers.csv` plus the ambient 1/1000 × 22.5 (derivation at the check), its JSON header
/// records the layers' refinement and tail; the render report holds the layers as
/// continuous terms of the eye and of every camera pixel.
fn check_seed_2d_world(dir: &std::path::Path) {
    let read = |name: &str| std::fs::read(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    for name in ["seed-2d-world.layers.png", "seed-2d-world.measure-eye.png"] {
        image::load_from_memory(&read(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
    let mc: serde_json::Value =
        serde_json::from_slice(&read("seed-2d-world.montecarlo.json")).unwrap();
    assert_eq!(mc["format"], "tprf-montecarlo/1");
    assert_eq!(mc["paths"], 200000);
    assert_eq!(mc["bins"]["temporal_bins"], 96);
    let ch = &mc["channels"][0];
    assert_eq!(ch["observer"], "eye");
    assert_eq!(mc["channels"].as_array().unwrap().len(), 1, "the eye only");
    let layers = ch["layers"].as_array().unwrap();
    assert_eq!(layers.len(), 7);
    let col = |v: &serde_json::Value| -> Vec<f64> {
        v.as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let (m1, s1) = (col(&layers[1]["mean"]), col(&layers[1]["std_error"]));
    let csv = String::from_utf8(read("seed-2d-world.layers.csv")).unwrap();
    let mut lines = csv.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("start,end,exact_k1,mc_k0,mc_k0_std_error"));
    let mut scored = 0;
    let mut exact_in = 0.0;
    // Per deterministic layer k = 2..=6: (its total, its stated error, the Monte Carlo total,
    // the Monte Carlo variance of that total).
    let mut det = [(0.0f64, 0.0f64, 0.0f64, 0.0f64); 5];
    let mut det_scored = 0;
    for (b, line) in lines.enumerate() {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        assert_eq!(v.len(), 3 + 2 * 7 + 2 * 5);
        for (i, d) in det.iter_mut().enumerate() {
            let k = i + 2;
            let (mk, sk) = (v[3 + 2 * k], v[4 + 2 * k]);
            let (dk, ek) = (v[17 + 2 * i], v[18 + 2 * i]);
            *d = (d.0 + dk, d.1 + ek, d.2 + mk, d.3 + sk * sk);
            // Layer 2 per bin: within 4 Monte Carlo standard errors plus the stated error
            // (≈ 60 scored bins; a correct pair fails with probability ≈ 4·10⁻³; seeds fixed).
            if k == 2 && sk > 0.0 {
                assert!(
                    (mk - dk).abs() <= 4.0 * sk + ek,
                    "layer 2 bin {b}: Monte Carlo {mk} ± {sk} vs deterministic {dk} ± {ek}"
                );
                det_scored += 1;
            }
        }
        assert_eq!((v[5], v[6]), (m1[b], s1[b]), "csv bin {b}");
        let e = v[2];
        if v[0] >= 2.0 - 1e-12 {
            exact_in += e;
        }
        if s1[b] > 0.0 {
            assert!(
                (m1[b] - e).abs() <= 4.0 * s1[b],
                "bin {b}: {} ± {} vs {e}",
                m1[b],
                s1[b]
            );
            scored += 1;
        }
    }
    assert!(scored >= 40, "{scored}");
    assert!(det_scored >= 40, "{det_scored}");
    // Layer totals k = 2..=4 (the Monte Carlo's later layers are too noisy to test): within 4
    // standard errors of the Monte Carlo total plus the stated error. A path scores at most
    // one bin of a layer, so the bins' covariances are ≤ 0 and Σ s² bounds the variance of
    // the total.
    for (i, &(d, e, m, var)) in det.iter().take(3).enumerate() {
        assert!(
            (m - d).abs() <= 4.0 * var.sqrt() + e,
            "layer {} total: Monte Carlo {m} ± {} vs deterministic {d} ± {e}",
            i + 2,
            var.sqrt()
        );
    }
    // The measurement comes from the render with the deterministic layers: its JSON header
    // records their refinement (stop, levels, each layer's stated L1 error, the tail).
    let head: serde_json::Value =
        serde_json::from_slice(&read("seed-2d-world.measure-eye.json")).unwrap();
    let dl = &head["diffuse_layers"];
    assert!(
        ["converged", "level_limit", "panel_limit"].contains(&dl["stop"].as_str().unwrap()),
        "{dl}"
    );
    assert!(dl["levels"].as_array().unwrap().len() >= 2, "{dl}");
    let ks: Vec<u64> = dl["layer_error"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e[0].as_u64().unwrap())
        .collect();
    assert_eq!(ks, [2, 3, 4, 5, 6]);
    let tail = dl["tail"]["bound"].as_f64().unwrap();
    // The tail bound is S_6·ρ/(1 − ρ) = S_6 with ρ = 1/2, and S_6 ≤ ρ⁶ (each bounce keeps at
    // most half of what arrives, and the first receives at most the emitted 1).
    assert!(tail > 0.0 && tail <= 0.5f64.powi(6), "tail {tail}");
    let m: Measurement = serde_json::from_slice(&read("seed-2d-world.measure-eye.json")).unwrap();
    assert_eq!(m.expected.len(), 450);
    let total: f64 = m.expected.iter().sum();
    // The window is [2, 24.5); the render's horizon is 24. The single bounce lies in
    // [3, √40 + √45 ≈ 13.03] (first echo: the right wall's image (4, 0) is 3 from the eye;
    // last: the left wall's end) and the layers k ≥ 2 in [7, 24] (two legs between the
    // walls, 4 apart, plus ≥ 2 to the first wall and ≥ 1 back to the eye; the layers' grid
    // ends at the horizon), so the expected values hold all of them, less what the pulse
    // (σ = 0.1) moves past 24.5: at most Φ(−5) < 2.9·10⁻⁷ of the layers' mass; nothing
    // crosses t = 2 (> 9σ away), the direct Dirac at t = 1 adds < 10⁻²⁰. Ambient: 22.5/1000.
    let det_total: f64 = det.iter().map(|d| d.0).sum();
    let want = exact_in + det_total + 0.0225;
    assert!(det_total > 0.02, "the layers are in: {det_total}");
    assert!(
        (total - want).abs() <= 2.9e-7 * det_total + 1e-9 * want,
        "{total} vs {want} (exact k = 1 {exact_in}, layers {det_total})"
    );
    // The render report holds the layers as continuous terms of every channel: the eye and
    // each of the camera's 64 pixels have one `diffuse_layer` term per k = 2..=6.
    let report: serde_json::Value =
        serde_json::from_slice(&read("seed-2d-world.render.json")).unwrap();
    let obs = report["observers"].as_array().unwrap();
    assert_eq!(obs.len(), 65);
    for o in obs {
        let ks: Vec<u64> = o["continuous"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == "diffuse_layer")
            .map(|c| c["bounces"].as_u64().unwrap())
            .collect();
        assert_eq!(ks, [2, 3, 4, 5, 6], "{}", o["observer"]);
    }
}

/// A version-1 `.npy` file of little-endian f64 in C order: its 2D shape and values.
fn npy_f64(bytes: &[u8]) -> ((usize, usize), Vec<f64>) {
    assert_eq!(&bytes[..6], b"\x93NUMPY", "npy magic");
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'fortran_order': False"), "{header}");
    let shape = header.split("'shape': (").nth(1).unwrap();
    let dims: Vec<usize> = shape
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .filter(|d| !d.trim().is_empty())
        .map(|d| d.trim().parse().unwrap())
        .collect();
    assert_eq!(dims.len(), 2, "{header}");
    let data: Vec<f64> = bytes[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), dims[0] * dims[1]);
    ((dims[0], dims[1]), data)
}

#[test]
fn f64_mode_has_no_exact_expectations_but_the_same_values() {
    let (code, out, err) = tprf(&[SEED, "--f64", "--pulse", "box:1", "--bins", "0,1,6"]);
    assert_eq!(code, 0, "{err}");
    let m: Measurement = serde_json::from_str(&out).unwrap();
    assert!(m.expected_exact.is_none());
    // The same hand values as in exact mode; halves, quarters and eighths are exact in f64.
    assert_eq!(m.expected, [0.5, 0.5, 0.25, 0.25, 0.125, 0.125]);
}

#[test]
fn a_short_horizon_is_noted() {
    let (code, out, err) = tprf(&[SEED, "--horizon", "3", "--bins", "0,1,6", "--format", "csv"]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains("--horizon 3 ends before the last bin (6)"),
        "{err}"
    );
    // Only the impulses at 1/2 and 5/2 are rendered: 9/2 (weight 1/4) is missing from bin 4.
    assert_eq!(out.lines().nth(5), Some("4,4,5,0,0,0"));
}
