//! `tprf render SCENE --diffuse-layers K --diffuse-step W`: the multi-bounce diffuse layers
//! as continuous terms of the 2D render report, with their masses per grid step.

use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
use tprf::sensor::Bins;

const SCENE: &str = "examples/scenes/seed-2d-world.json";

fn tprf(args: &[&str]) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_tprf"))
        .args(args)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The layers k = 2, 3 in the report, for the eye and each of the camera's 64 pixels: one
/// `diffuse_layer` entry per k whose masses sum to its total and, summed over the four
/// steps of each resolution bin (the grid subdivides the bins), equal the library's
/// `diffuse_layers` with the same options (0, 1/4, 96 bins; tolerance 0.2; K = 3) per
/// channel and bin; the Dirac terms are those of the plain render.
#[test]
fn render_report_holds_the_layers() {
    let (code, plain, err) = tprf(&["render", SCENE, "--horizon", "24"]);
    assert_eq!(code, 0, "{err}");
    let (code, with, err) = tprf(&[
        "render",
        SCENE,
        "--horizon",
        "24",
        "--diffuse-layers",
        "3",
        "--diffuse-step",
        "1/4",
        "--diffuse-tolerance",
        "0.2",
    ]);
    assert_eq!(code, 0, "{err}");
    let plain: serde_json::Value = serde_json::from_str(&plain).unwrap();
    let with: serde_json::Value = serde_json::from_str(&with).unwrap();
    let scene = tprf::builtin::scene("seed-2d-world").unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new("0,1/4,96".parse::<Bins>().unwrap())
            .with_max_bounces(3)
            .with_tolerance(0.2),
    )
    .unwrap();
    let (po, wo) = (
        plain["observers"].as_array().unwrap(),
        with["observers"].as_array().unwrap(),
    );
    assert_eq!((po.len(), wo.len()), (65, 65));
    for (ch, (p, w)) in po.iter().zip(wo).enumerate() {
        assert_eq!(p["terms"], w["terms"], "channel {ch}");
        let layers: Vec<&serde_json::Value> = w["continuous"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|c| c["kind"] == "diffuse_layer")
            .collect();
        assert_eq!(layers.len(), 2, "channel {ch}");
        for c in layers {
            let k = c["bounces"].as_u64().unwrap() as u32;
            let par = &c["parameters"];
            let masses: Vec<f64> = par["masses"]
                .as_array()
                .unwrap()
                .iter()
                .map(|m| m.as_f64().unwrap())
                .collect();
            assert_eq!(masses.len(), par["steps"].as_u64().unwrap() as usize);
            assert_eq!(par["errors"].as_array().unwrap().len(), masses.len());
            let total: f64 = masses.iter().sum();
            let want_total = par["total"].as_f64().unwrap();
            assert!((total - want_total).abs() <= 1e-12 * want_total.max(1e-300));
            let (start, step) = (
                par["start_opl"].as_f64().unwrap(),
                par["step_opl"].as_f64().unwrap(),
            );
            let lib = &d.layer(k).unwrap().binned[ch];
            for (b, &want) in lib.iter().enumerate() {
                let got: f64 = masses
                    .iter()
                    .enumerate()
                    .filter(|(m, _)| {
                        let mid = start + (*m as f64 + 0.5) * step;
                        mid >= 0.25 * b as f64 && mid < 0.25 * (b + 1) as f64
                    })
                    .map(|(_, v)| v)
                    .sum();
                assert!(
                    (got - want).abs() <= 1e-12 + 1e-9 * want.abs(),
                    "channel {ch}, k = {k}, bin {b}: {got} vs {want}"
                );
            }
        }
    }
}

#[test]
fn bad_layer_options_are_named() {
    for (args, want) in [
        (
            vec!["--horizon", "24", "--diffuse-layers", "3"],
            "--diffuse-step",
        ),
        (
            vec!["--diffuse-layers", "3", "--diffuse-step", "1/4"],
            "--horizon",
        ),
        (
            vec![
                "--horizon",
                "24",
                "--diffuse-layers",
                "3",
                "--diffuse-step",
                "7/10",
            ],
            "--diffuse-step 7/10",
        ),
        (
            vec![
                "--horizon",
                "24",
                "--diffuse-layers",
                "3",
                "--diffuse-step",
                "-1",
            ],
            "--diffuse-step -1",
        ),
        (
            vec!["--horizon", "24", "--diffuse-step", "1/4"],
            "--diffuse-step",
        ),
    ] {
        let mut all = vec!["render", SCENE];
        all.extend(args.iter().copied());
        let (code, out, err) = tprf(&all);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    // A 1D world: the layers are 2D only.
    let (code, _, err) = tprf(&[
        "render",
        "examples/worlds/seed-two-walls.json",
        "--diffuse-layers",
        "3",
        "--diffuse-step",
        "1",
    ]);
    assert_ne!(code, 0);
    assert!(err.contains("2D only"), "{err}");
}
