//! Helpers shared by the adversarial test files (tests/adversarial.rs, tests/adversarial_budgets.rs): run the binary, check it never panicked or
//! aborted, fresh folders.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const SEED: &str = "examples/worlds/seed-two-walls.json";

pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_tprf"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs the binary; returns (exit code, stdout, stderr) and checks it did not panic/abort.
pub fn run(args: &[&str]) -> (i32, String, String) {
    let out = bin().args(args).output().expect("the binary runs");
    summarise(&out)
}

pub fn summarise(out: &Output) -> (i32, String, String) {
    let code = out.status.code().unwrap_or(-1);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        code != 101 && code != 134 && !stderr.contains("panicked"),
        "a panic or abort (exit {code}): {stderr}"
    );
    (
        code,
        String::from_utf8_lossy(&out.stdout).to_string(),
        stderr,
    )
}

/// Asserts a failure: exit code 2 and every one of `needles` in the message.
pub fn fails(args: &[&str], needles: &[&str]) -> String {
    let (code, out, err) = run(args);
    assert_eq!(code, 2, "{args:?} should fail: {err}");
    assert!(out.is_empty(), "{args:?} wrote to stdout on failure: {out}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: {n:?} not in {err:?}");
    }
    err
}

/// A fresh folder for one test.
pub fn dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tprf-adversarial-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The names in a folder, sorted.
pub fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().to_string())
        .collect();
    v.sort();
    v
}

pub fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

pub fn write(d: &Path, name: &str, text: &str) -> PathBuf {
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

pub fn is_char_device(p: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::symlink_metadata(p)
        .unwrap()
        .file_type()
        .is_char_device()
}
