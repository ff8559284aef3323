//! Golden outputs: the reports of the example worlds must stay byte for byte what the engine
//! wrote before the crate was restructured for 2D (`tests/golden/`, written by the binary of
//! commit 249421b, the last 1D-only version). The render reports are compared in the legacy
//! `tprf-render/1` format, which is still written on request.
//!
//! A deliberate change of a result (a fix of the ledger or of a stop field) regenerates the
//! affected files with the commands below, and the commit says why.

use std::path::Path;
use std::process::Command;

/// The commands, as (file suffix, arguments after the world file).
const RUNS: &[(&str, &[&str])] = &[
    ("render", &["render", "--report-format", "1"]),
    ("render-f64", &["render", "--f64", "--report-format", "1"]),
    (
        "render-h7",
        &[
            "render",
            "--horizon",
            "7",
            "--bounces",
            "5",
            "--report-format",
            "1",
        ],
    ),
    ("steady", &["steady"]),
    ("tree", &["tree"]),
    (
        "measure-box",
        &["measure", "--bins", "0,1/4,80", "--pulse", "box:1/2"],
    ),
    (
        "measure-noisy",
        &[
            "measure",
            "--bins",
            "0,0.05,400",
            "--pulse",
            "gaussian:0.1",
            "--ambient",
            "1/100",
            "--noise",
            "shot:scale=1e4",
            "--noise",
            "gaussian:0.001",
            "--seed",
            "3",
        ],
    ),
];

#[test]
fn example_world_reports_are_unchanged() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut compared = 0;
    for entry in std::fs::read_dir(root.join("examples/worlds")).unwrap() {
        let world = entry.unwrap().path();
        let stem = world.file_stem().unwrap().to_string_lossy().to_string();
        for (suffix, args) in RUNS {
            let golden = root.join(format!("tests/golden/{stem}.{suffix}.json"));
            let Ok(expected) = std::fs::read(&golden) else {
                continue; // not every world has every file (the large ones are left out)
            };
            let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
                .arg(args[0])
                .arg(&world)
                .args(&args[1..])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{stem} {suffix}: {}",
                String::from_utf8_lossy(&out.stderr)
            );
            assert!(
                out.stdout == expected,
                "{stem} {suffix}: the output differs from {}",
                golden.display()
            );
            compared += 1;
        }
    }
    // 6 worlds × 7 runs, less the two full renders of the absorbing stack.
    assert_eq!(compared, 40);
}
