//! 2D outputs against hand derivations: the streak image and its `.npy`, light-in-flight
//! wavefronts (the image method), the `tprf-render/2` report, and the command line on 2D
//! scenes.

use std::f64::consts::PI;
use std::process::Command;
use tprf::plane::streak::{ideal_sensor, streak_image};
use tprf::plane::*;
use tprf::sensor::Bins;
use tprf::{parse_exact as q, Budget};

/// The mirror corner (examples/scenes/mirror-corner.json): mirrors x = 0 and y = 0 with
/// R = 9/10, source S = (1, 2), camera at C = (5, 5) looking along (−1, −1), 90° view,
/// 64 pixels. The camera sees S and its images (−1, 2), (1, −2) (one reflection each) and
/// (−1, −2) (two), at distances 5, √41, √65, √85, each in one pixel. A pixel reads what a
/// cosine meter at the pinhole facing the axis reads: Rᵏ·cos θ / (2π r), cos θ the angle
/// between the axis and the direction to the (image) source.
#[test]
fn streak_image_of_the_mirror_corner() {
    let scene = tprf::builtin::scene("mirror-corner").unwrap();
    let r = render(
        &scene,
        &RenderOptions::new(Budget::new().with_max_bounces(4)),
    )
    .unwrap();
    let bins = Bins::new(q("0").unwrap(), q("1/32").unwrap(), 512).unwrap();
    let img = streak_image(&r, 1, &ideal_sensor(bins).unwrap())
        .unwrap()
        .unwrap();
    assert_eq!((img.pixels, img.bins.count()), (64, 512));
    assert!(
        streak_image(&r, 0, &ideal_sensor(img.bins.clone()).unwrap())
            .unwrap()
            .is_none()
    );
    let Observer::Camera(cam) = &scene.observers()[1] else {
        panic!("observer 1 is the camera")
    };
    let mut want = Vec::new();
    for (sx, sy, k) in [(1i64, 2i64, 0i32), (-1, 2, 1), (1, -2, 1), (-1, -2, 2)] {
        let (dx, dy) = ((sx - 5) as f64, (sy - 5) as f64);
        let d = (dx * dx + dy * dy).sqrt();
        let cos = (-dx - dy) / (d * 2f64.sqrt());
        let w = 0.9f64.powi(k) * cos / (2.0 * PI * d);
        let bin = (d * 32.0).floor() as usize;
        let pixel = cam.pixel_of(&Point::new_i(sx - 5, sy - 5)).unwrap();
        want.push((pixel, bin, w));
    }
    let mut got = Vec::new();
    for p in 0..img.pixels {
        for b in 0..img.bins.count() {
            if img.at(p, b) != 0.0 {
                got.push((p, b, img.at(p, b)));
            }
        }
    }
    got.sort_by_key(|g| g.1);
    want.sort_by_key(|w| w.1);
    assert_eq!(got.len(), 4, "{got:?}");
    for (g, w) in got.iter().zip(&want) {
        assert_eq!((g.0, g.1), (w.0, w.1));
        assert!((g.2 - w.2).abs() < 1e-15 * w.2, "{g:?} vs {w:?}");
    }
    assert!(img.error.iter().all(|&e| e == 0.0));
    // The .npy: a little-endian f64 (64, 512) C-order array holding the same values.
    let npy = img.npy_bytes().unwrap();
    assert_eq!(&npy[..6], b"\x93NUMPY");
    let header_len = u16::from_le_bytes([npy[8], npy[9]]) as usize;
    let header = std::str::from_utf8(&npy[10..10 + header_len]).unwrap();
    assert!(header.contains("'descr': '<f8'") && header.contains("'shape': (64, 512)"));
    let data = &npy[10 + header_len..];
    assert_eq!(data.len(), 64 * 512 * 8);
    for (i, chunk) in data.chunks_exact(8).enumerate() {
        let v = f64::from_le_bytes(chunk.try_into().unwrap());
        assert_eq!(v, img.values[i]);
    }
}

/// Light in flight in the mirror corner at t = 9/2: every wavefront point is at distance t
/// from the source or one of its images (−1, 2), (1, −2), (−1, −2), inside the quadrant
/// x, y ≥ 0; the direct front's density (energy per unit length of front, fluence) is
/// 1/(2π t), the image fronts' Rᵏ/(2π t).
#[test]
fn wavefronts_follow_the_image_method() {
    let scene = tprf::builtin::scene("mirror-corner").unwrap();
    let r = render(
        &scene,
        &RenderOptions::new(Budget::new().with_max_bounces(4)).with_tree(10_000),
    )
    .unwrap();
    let t = 4.5;
    let fronts = flight::wavefronts(&scene, r.tree.as_ref().unwrap(), t, 32);
    assert!(!fronts.is_empty());
    let sources = [(1.0, 2.0), (-1.0, 2.0), (1.0, -2.0), (-1.0, -2.0)];
    let mut seen = [false; 4];
    for f in &fronts {
        for (p, d) in f.points.iter().zip(&f.density) {
            assert!(p.0 >= -1e-9 && p.1 >= -1e-9, "{p:?} is behind a mirror");
            let k = sources
                .iter()
                .position(|s| (((p.0 - s.0).powi(2) + (p.1 - s.1).powi(2)).sqrt() - t).abs() < 1e-9)
                .unwrap_or_else(|| panic!("{p:?} is at distance {t} from no (image) source"));
            let bounces = [0, 1, 1, 2][k];
            assert_eq!(f.bounces, bounces);
            let want = 0.9f64.powi(bounces as i32) / (2.0 * PI * t);
            assert!((d - want).abs() < 1e-12, "density {d} vs {want}");
            seen[k] = true;
        }
    }
    assert_eq!(seen, [true; 4]);
}

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// `tprf render` on a 2D scene writes tprf-render/2 with the hand-derived times of the
/// mirror corner's point observer O = (3, 1): √5 (direct), √13 (image (1, −2)), √17 (image
/// (−1, 2)), 5 (image (−1, −2)); `tprf measure` on the camera writes a pixels × bins
/// streak image; bad input is a named error.
#[test]
fn command_line_on_2d_scenes() {
    let (code, out, err) = tprf(&[
        "render",
        "examples/scenes/mirror-corner.json",
        "--bounces",
        "4",
    ]);
    assert_eq!(code, 0, "{err}");
    let report = tprf::io::RenderReport::from_json(&out).unwrap();
    assert_eq!(report.dimension, 2);
    assert_eq!(report.time_kind, "certified");
    let o = &report.observers[0];
    assert_eq!(o.observer, "o");
    assert!(o.definition.as_deref().unwrap().starts_with("fluence"));
    let times: Vec<&str> = o
        .terms
        .iter()
        .filter_map(|t| t.time.exact.as_deref())
        .collect();
    assert_eq!(times, ["sqrt(5)", "sqrt(13)", "sqrt(17)", "5"]);
    // The camera: one entry per pixel.
    assert_eq!(
        report
            .observers
            .iter()
            .filter(|o| o.observer == "cam")
            .count(),
        64
    );
    assert!(report.ledger.error_bound.is_some());

    let dir = std::env::temp_dir().join(format!("tprf-plane-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let npy = dir.join("streak.npy");
    let (code, _, err) = tprf(&[
        "measure",
        "examples/scenes/mirror-corner.json",
        "--observer",
        "cam",
        "--bins",
        "0,1/32,512",
        "-o",
        npy.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let bytes = std::fs::read(&npy).unwrap();
    let header_len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    assert!(std::str::from_utf8(&bytes[10..10 + header_len])
        .unwrap()
        .contains("'shape': (64, 512)"));
    // Four images, four non-zero entries.
    let nonzero = bytes[10 + header_len..]
        .chunks_exact(8)
        .filter(|c| f64::from_le_bytes((*c).try_into().unwrap()) != 0.0)
        .count();
    assert_eq!(nonzero, 4);
    std::fs::remove_dir_all(&dir).unwrap();

    let bad = std::env::temp_dir().join(format!("tprf-plane-bad-{}.json", std::process::id()));
    std::fs::write(
        &bad,
        r#"{"dimension": 2, "segments": [{"from": [0, 0], "to": [0, 0], "material": {"type": "black"}}]}"#,
    )
    .unwrap();
    let (code, _, err) = tprf(&["render", bad.to_str().unwrap()]);
    std::fs::remove_file(&bad).unwrap();
    assert_eq!(code, 2);
    assert!(
        err.contains("segments[0]") && err.contains("(0, 0)"),
        "{err}"
    );
    let (code, _, err) = tprf(&[
        "render",
        "examples/scenes/prism.json",
        "--report-format",
        "1",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--report-format 1"), "{err}");
}
