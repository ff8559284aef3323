//! `tprf export mitsuba`: the files it writes, and what it refuses to overwrite.

use std::path::PathBuf;
use std::process::Command;

fn tprf(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).to_string(),
    )
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tprf-cli-export-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

const STACK: &str = "examples/worlds/mitsuba-stack.json";

#[test]
fn export_writes_scene_histogram_and_notes() {
    let dir = temp_dir("ok");
    let d = dir.to_str().unwrap();
    let (code, err) = tprf(&[
        "export",
        "mitsuba",
        STACK,
        "--bins",
        "1.5625,0.25,40",
        "-o",
        d,
    ]);
    assert_eq!(code, 0, "{err}");
    let xml = std::fs::read_to_string(dir.join("scene.xml")).unwrap();
    assert!(xml.contains(r#"<film type="transient_hdr_film" name="film">"#));
    assert!(xml.contains(r#"<float name="start_opl" value="1.5625"/>"#));
    let exact: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("expected_exact.json")).unwrap())
            .unwrap();
    // The reflector's R = 3/10 at t = 7/4, in bin 0 = [25/16, 29/16) (see the world's notes).
    assert_eq!(exact["expected"][0], "3/10");
    assert_eq!(exact["bins"]["start_opl"], "25/16");
    // The .npy: a version-1 header, float64 ('<f8'), shape (8, 8, 40, 1), then the data.
    let npy = std::fs::read(dir.join("expected.npy")).unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    let header_len = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let header = String::from_utf8_lossy(&npy[10..10 + header_len]).to_string();
    assert!(header.contains("'descr': '<f8'"), "{header}");
    assert!(header.contains("'shape': (8, 8, 40, 1)"), "{header}");
    let data = &npy[10 + header_len..];
    assert_eq!(data.len(), 8 * 8 * 40 * 8);
    let first = f64::from_le_bytes(data[..8].try_into().unwrap());
    assert_eq!(first, 0.3);
    let notes = std::fs::read_to_string(dir.join("README.md")).unwrap();
    assert!(notes.contains("bin i covers [start + i·w, start + (i + 1)·w)"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn export_refuses_bad_worlds_and_outputs() {
    let dir = temp_dir("bad");
    let d = dir.to_str().unwrap();
    // Absorbing media cannot be exported: the error names the field.
    let (code, err) = tprf(&[
        "export",
        "mitsuba",
        "examples/worlds/absorbing-stack.json",
        "--bins",
        "0.0625,0.125,8",
        "-o",
        d,
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("media["), "{err}");
    assert!(!dir.exists(), "nothing is written on failure");
    // An output that is a file, not a directory.
    std::fs::create_dir_all(dir.parent().unwrap()).unwrap();
    std::fs::write(&dir, b"keep").unwrap();
    let (code, err) = tprf(&[
        "export",
        "mitsuba",
        STACK,
        "--bins",
        "1.5625,0.25,40",
        "-o",
        d,
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("not a directory"), "{err}");
    assert_eq!(std::fs::read(&dir).unwrap(), b"keep");
    std::fs::remove_file(&dir).unwrap();
    // A symlink where a file would go is followed.
    std::fs::create_dir_all(&dir).unwrap();
    let target = dir.join("target.txt");
    std::fs::write(&target, b"keep").unwrap();
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(&target, dir.join("scene.xml")).unwrap();
        let (code, err) = tprf(&[
            "export",
            "mitsuba",
            STACK,
            "--bins",
            "1.5625,0.25,40",
            "-o",
            d,
        ]);
        // The output policy (README, "Output files"): a link is followed, its target
        // replaced atomically, and the link stays a link.
        assert_eq!(code, 0, "{err}");
        assert!(std::fs::read_to_string(&target).unwrap().contains("<scene"));
        assert!(std::fs::symlink_metadata(dir.join("scene.xml"))
            .unwrap()
            .file_type()
            .is_symlink());
        assert!(dir.join("expected.npy").exists());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
