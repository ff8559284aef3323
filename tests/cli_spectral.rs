//! `tprf spectral` on the command line: the spectral render report (one train per
//! wavelength and observer) read back by `RenderReport::from_json`, the streak image and its
//! `.npy`, and clear errors for bad input.

use std::process::Command;
use tprf::io::RenderReport;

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
    "/examples/worlds/spectral-slab.json"
);

#[test]
fn spectral_writes_the_report_the_streak_and_its_array() {
    let dir = std::env::temp_dir().join(format!("tprf-cli-spectral-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let png = dir.join("streak.png");
    let npy = dir.join("streak.npy");
    let (code, out, err) = tprf(&[
        "spectral",
        WORLD,
        "--wavelengths",
        "400:700:7",
        "--bounces",
        "4",
        "--streak",
        png.to_str().unwrap(),
        "--npy",
        npy.to_str().unwrap(),
        "--bins",
        "0,1/2,100",
    ]);
    assert_eq!(code, 0, "{err}");
    let report = RenderReport::from_json(&out).unwrap();
    assert_eq!(report.observers.len(), 14); // 7 wavelengths × 2 observers
    assert_eq!(report.spectral.len(), 7);
    assert_eq!(
        report.observers[13]
            .wavelength
            .as_ref()
            .unwrap()
            .exact
            .as_deref(),
        Some("700")
    );
    assert_eq!(report.ledger.emitted.exact.as_deref(), Some("7"));
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n");
    let array = std::fs::read(&npy).unwrap();
    assert_eq!(&array[..6], b"\x93NUMPY");
    let header = String::from_utf8_lossy(&array[..128]);
    assert!(header.contains("(7, 100)"), "{header}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn spectral_rejects_bad_input_clearly() {
    let (code, _, err) = tprf(&["spectral", WORLD, "--wavelengths=-5"]);
    assert_eq!(code, 2);
    assert!(err.contains("--wavelengths") && err.contains("-5"), "{err}");
    let (code, _, err) = tprf(&["spectral", WORLD, "--streak", "/tmp/x.png"]);
    assert_eq!(code, 2);
    assert!(err.contains("--bins"), "{err}");
    let (code, _, err) = tprf(&[
        "spectral",
        WORLD,
        "--streak",
        "/tmp/x.png",
        "--bins",
        "0,1,10",
        "--observer",
        "nobody",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("nobody") && err.contains("front"), "{err}");
    // A table that does not cover the wavelength asked for.
    let (code, _, err) = tprf(&["spectral", WORLD, "--wavelengths", "800"]);
    assert_eq!(code, 2);
    assert!(err.contains("800") && err.contains("outside"), "{err}");
}
