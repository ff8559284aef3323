//! The `tprf` binary: its subcommands on the shipped world files, and clear errors.

use std::process::Command;

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).to_string(),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

#[test]
fn render_writes_the_seed_train() {
    let (code, out, err) = tprf(&[
        "render",
        "examples/worlds/seed-two-walls.json",
        "--horizon",
        "5",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let terms = v["observers"][0]["terms"].as_array().unwrap();
    // REFERENCE.md §2 with w = 1, o = 1/2: 1, 1/2, 1/4 at 1/2, 5/2, 9/2 (the next is at 13/2).
    let got: Vec<(String, String)> = terms
        .iter()
        .map(|t| {
            (
                t["time"]["exact"].as_str().unwrap().into(),
                t["weight"]["exact"].as_str().unwrap().into(),
            )
        })
        .collect();
    let want = [("1/2", "1"), ("5/2", "1/2"), ("9/2", "1/4")];
    assert_eq!(got.len(), want.len());
    for ((t, w), (et, ew)) in got.iter().zip(want) {
        assert_eq!((t.as_str(), w.as_str()), (et, ew));
    }
    // The steady total is 2, so the truncated train holds 7/4 of it: 0.875.
    assert_eq!(v["observers"][0]["fraction_of_steady"], 0.875);
    // The legacy format on request: the same terms, flat fields.
    let (code, out, err) = tprf(&[
        "render",
        "examples/worlds/seed-two-walls.json",
        "--horizon",
        "5",
        "--report-format",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["format"], "tprf-render/1");
    assert_eq!(v["observers"][0]["terms"][1]["time"], "5/2");
    assert_eq!(v["observers"][0]["terms"][1]["weight"], "1/2");
}

#[test]
fn render_in_f64_mode_and_steady() {
    let (code, out, err) = tprf(&[
        "render",
        "examples/worlds/glass-slab.json",
        "--f64",
        "--bounces",
        "6",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["mode"], "f64");
    assert_eq!(v["stop"]["reason"], "bounce_limit");
    // Times stay exact in f64 mode; weights are f64 only.
    let t = &v["observers"][0]["terms"][0];
    assert!(t["time"]["exact"].is_string());
    assert!(t["weight"].get("exact").is_none() && t["weight"]["f64"].is_f64());
    let (code, out, _) = tprf(&["steady", "examples/worlds/seed-two-walls.json"]);
    assert_eq!(code, 0);
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["observers"][0][1]["exact"], "2");
}

#[test]
fn bad_input_gives_a_clear_error_and_no_panic() {
    let dir = std::env::temp_dir().join(format!("tprf-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"interfaces": [{"position": 0, "type": "partial", "from_left": {"reflectance": "0.7", "transmittance": "0.5"}}]}"#,
    )
    .unwrap();
    let (code, out, err) = tprf(&["render", bad.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(out.is_empty());
    assert!(err.contains("interfaces[0].from_left"), "{err}");
    assert!(err.contains("6/5 > 1"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    let (code, _, err) = tprf(&["render", "no/such/file.json"]);
    assert_eq!(code, 2);
    assert!(err.contains("cannot read the file"), "{err}");
    let (code, _, err) = tprf(&[
        "render",
        "examples/worlds/seed-two-walls.json",
        "--horizon",
        "soon",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--horizon"), "{err}");
    // Writing to a path that cannot be created fails cleanly, leaving nothing behind.
    let blocked = dir.join("file-not-dir");
    std::fs::write(&blocked, "x").unwrap();
    let target = blocked.join("out.json");
    let (code, _, err) = tprf(&[
        "steady",
        "examples/worlds/seed-two-walls.json",
        "-o",
        target.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(!target.exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn tree_exports_the_wavefront_tree() {
    let (code, out, err) = tprf(&[
        "tree",
        "examples/worlds/seed-two-walls.json",
        "--bounces",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    let nodes = v["nodes"].as_array().unwrap();
    // Two emissions; each reflects at most twice (T = 0): 2 + 2·2 wavefronts, plus observer
    // reads and the two held leaves at the bounce limit.
    let wavefronts = nodes
        .iter()
        .filter(|n| ["emitted", "reflected"].contains(&n["event"]["kind"].as_str().unwrap()))
        .count();
    assert_eq!(wavefronts, 6);
    let held = nodes
        .iter()
        .filter(|n| n["event"]["kind"] == "held")
        .count();
    assert_eq!(held, 2);
}
