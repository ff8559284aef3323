//! `tprf montecarlo`: the independent 2D Monte Carlo tracer on the command line, checked
//! against the exact single bounce computed here through the library (`render` + the ideal
//! sensor), its `.npy` against its JSON, its reproducibility and its errors.
//!
//! Acceptance: every scored bin of the bounce-1 layer within k = 4 standard errors of the
//! exact bin mass. With ~30 scored bins and (by the central limit theorem at 2·10⁵ paths)
//! Gaussian errors, the chance that some bin of a correct tracer lies beyond 4σ is about
//! 30·6.3·10⁻⁵ ≈ 2·10⁻³; the seed is fixed (3, not tuned), so the test is deterministic.
//! The total over the bins is checked the same way with its own standard error.

use std::path::{Path, PathBuf};
use std::process::Command;
use tprf::plane::{parse_scene, render, RenderOptions};
use tprf::response::WithContinuous;
use tprf::sensor::{Bins, Envelope, Sensor};

/// The shaded floor: a Lambertian floor (ρ = 1/2) x ∈ [−4, 4], a black blocker at y = 1,
/// |x| ≤ 1/2, below the pulse at (0, 2), and a fluence eye at (2, 2).
const SCENE: &str = r#"{
  "dimension": 2,
  "name": "shaded floor",
  "segments": [
    {"name": "floor", "from": [-4, 0], "to": [4, 0], "material": {"type": "lambertian", "albedo": "1/2"}},
    {"name": "blocker", "from": ["-1/2", 1], "to": ["1/2", 1], "material": {"type": "black"}}
  ],
  "emitters": [{"type": "point", "name": "pulse", "position": [0, 2]}],
  "observers": [{"type": "point", "name": "eye", "position": [2, 2], "definition": "fluence"}]
}"#;

const BINS: &str = "0,1/4,48";

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .arg("montecarlo")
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
    let d = std::env::temp_dir().join(format!("tprf-cli-mc-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `.npy` array's shape and data (little-endian f64, C order).
fn npy(bytes: &[u8]) -> (Vec<usize>, Vec<f64>) {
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
    let data: Vec<f64> = bytes[10 + len..]
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    assert_eq!(data.len(), dims.iter().product::<usize>());
    (dims, data)
}

fn write_scene(dir: &Path) -> PathBuf {
    let p = dir.join("shaded-floor.json");
    std::fs::write(&p, SCENE).unwrap();
    p
}

fn f64s(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn single_bounce_layer_agrees_with_the_exact_response() {
    let dir = temp_dir("agree");
    let scene_path = write_scene(&dir);
    let json = dir.join("mc.json");
    let npy_path = dir.join("mc.npy");
    let (code, _, err) = tprf(&[
        scene_path.to_str().unwrap(),
        "--paths",
        "200000",
        "--seed",
        "3",
        "--bins",
        BINS,
        "--bounces",
        "1",
        "-o",
        json.to_str().unwrap(),
        "--npy",
        npy_path.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(report["format"], "tprf-montecarlo/1");
    assert_eq!(report["paths"], 200000);
    assert_eq!(report["seed"], 3);
    assert_eq!(report["bins"]["temporal_bins"], 48);
    let ch = &report["channels"][0];
    assert_eq!(ch["observer"], "eye");
    let layers = ch["layers"].as_array().unwrap();
    assert_eq!(layers.len(), 2);
    let (mean1, se1) = (f64s(&layers[1]["mean"]), f64s(&layers[1]["std_error"]));

    // The exact single bounce in the same bins, through the library.
    let scene = parse_scene(SCENE).unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let (_, eye) = r.of(0).next().unwrap();
    let bins: Bins = BINS.parse().unwrap();
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.into()).unwrap();
    let exact = sensor
        .expected(&WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &eye.continuous,
        ))
        .unwrap()
        .values;
    let mut scored = 0;
    for (b, ((&e, &m), &s)) in exact.iter().zip(&mean1).zip(&se1).enumerate() {
        if e > 1e-9 {
            assert!(s > 0.0, "bin {b}: exact {e} but the tracer scored nothing");
        }
        if s > 0.0 {
            assert!((m - e).abs() <= 4.0 * s, "bin {b}: {m} ± {s} vs exact {e}");
            scored += 1;
        }
    }
    assert!(scored >= 20, "{scored} scored bins");
    let total: f64 = mean1.iter().sum();
    let total_exact: f64 = exact.iter().sum();
    let se_total = se1.iter().map(|s| s * s).sum::<f64>().sqrt();
    assert!(
        (total - total_exact).abs() <= 4.0 * se_total,
        "{total} vs {total_exact}"
    );

    // Bounce 0: the direct light, by deterministic next-event estimation: Φ/(2π·2) at t = 2,
    // the first edge of bin 8, with no variance.
    let mean0 = f64s(&layers[0]["mean"]);
    assert!((mean0[8] - 1.0 / (4.0 * std::f64::consts::PI)).abs() < 1e-12);
    assert_eq!(f64s(&layers[0]["std_error"])[8], 0.0);

    // The .npy holds the same numbers: channels × (bounces + 2) × 2 × bins.
    let (shape, data) = npy(&std::fs::read(&npy_path).unwrap());
    assert_eq!(shape, vec![1, 3, 2, 48]);
    let at = |l: usize, q: usize, b: usize| data[(l * 2 + q) * 48 + b];
    for b in 0..48 {
        assert_eq!(at(0, 0, b), f64s(&ch["mean"])[b]);
        assert_eq!(at(0, 1, b), f64s(&ch["std_error"])[b]);
        assert_eq!(at(2, 0, b), mean1[b]);
        assert_eq!(at(2, 1, b), se1[b]);
        assert_eq!(at(1, 0, b), mean0[b]);
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn reproducible_by_seed() {
    let dir = temp_dir("seed");
    let scene_path = write_scene(&dir);
    let run = |seed: &str| {
        let (code, out, err) = tprf(&[
            scene_path.to_str().unwrap(),
            "--paths",
            "5000",
            "--seed",
            seed,
            "--bins",
            BINS,
            "--bounces",
            "3",
        ]);
        assert_eq!(code, 0, "{err}");
        out
    };
    assert_eq!(run("5"), run("5"));
    assert_ne!(run("5"), run("6"));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_is_named() {
    let dir = temp_dir("bad");
    let scene_path = write_scene(&dir);
    let s = scene_path.to_str().unwrap();
    for (args, needle) in [
        (vec![s, "--paths", "0", "--bins", BINS], "--paths 0"),
        (vec![s, "--detector", "-1", "--bins", BINS], "--detector -1"),
        (vec![s, "--bins", "0,1,0"], "--bins"),
        (vec![s, "--bins", "0,-1,4"], "--bins"),
        (
            vec!["examples/worlds/seed-two-walls.json", "--bins", BINS],
            "not a 2D scene",
        ),
        (
            vec![s, "--bins", "0,1/4,100000", "--bounces", "100"],
            "histogram cells",
        ),
    ] {
        let out = dir.join("never.json");
        let mut a = args.clone();
        a.extend(["-o", out.to_str().unwrap()]);
        let (code, _, err) = tprf(&a);
        assert_ne!(code, 0, "{args:?}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?}: nothing is written on failure");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
