//! `tprf closed-form`, `tprf render --closed-form` and `tprf measure --complete` on the
//! shipped worlds, with values derived by hand (REFERENCE.md §2, §10), and clear errors.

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

fn json(out: &str) -> serde_json::Value {
    serde_json::from_str(out).expect("JSON")
}

#[test]
fn closed_form_of_the_seed_world() {
    let (code, out, err) = tprf(&[
        "closed-form",
        "examples/worlds/seed-two-walls.json",
        "--term",
        "9",
        "--term-at",
        "17/2",
        "--term-at",
        "1/3",
        "--term-bounds",
        "4000000001",
        "--tail",
        "9",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["format"], "tprf-closed-form/1");
    assert_eq!(v["time_quantum"], "1/2");
    let o = &v["observers"][0];
    // REFERENCE.md §10: T(z) = z / (1 − z⁴/2), T(1) = 2.
    assert_eq!(o["transfer_function"], "z/(1 − (1/2)z^4)");
    assert_eq!(o["numerator"], serde_json::json!(["1"]));
    assert_eq!(
        o["denominator"],
        serde_json::json!(["1", "0", "0", "0", "-1/2"])
    );
    assert_eq!(o["shift"], "1");
    assert_eq!(o["steady"]["exact"], "2");
    assert_eq!(o["expression"], "Σ_{k≥0} (1/2)^k δ(t − 1/2 − 2k)");
    // n = 9 is t = 9/2 = 1/2 + 2·2: weight 1/4; t = 17/2 = 1/2 + 2·4: 1/16; t = 1/3 is off
    // the grid.
    assert_eq!(o["terms"][0]["weight"]["exact"], "1/4");
    assert_eq!(o["terms"][1]["weight"]["exact"], "1/16");
    assert_eq!(o["terms"][2]["weight"]["exact"], "0");
    // n = 1 + 4·10⁹: 2^-(10⁹) = 0.5 · 2^-(10⁹ − 1).
    let b = &o["term_bounds"][0];
    assert_eq!(b["exp2"], -999_999_999);
    assert!(b["lo"].as_f64().unwrap() <= 0.5 && 0.5 <= b["hi"].as_f64().unwrap());
    // After t = 9: 1/32 + 1/64 + … = 1/16.
    assert_eq!(o["tails"][0]["tail"]["exact"], "1/16");
    assert_eq!(o["tails"][0]["partial_sum"]["exact"], "31/16");
    // ρ = 2^(1/4) per quantum: weights halve every 2 time units, e^(−κ) = 2^(−1/2).
    let p = &o["dominant_pole"];
    assert_eq!(p["kind"], "outside");
    let rate = p["decay_per_unit_time"][0].as_f64().unwrap();
    assert!((rate - 0.5f64.sqrt()).abs() < 1e-9, "{rate}");
    assert_eq!(o["decay_bound"]["consistent"], true);
}

#[test]
fn closed_form_errors_are_clear() {
    let (code, _, err) = tprf(&[
        "closed-form",
        "examples/worlds/seed-two-walls.json",
        "--max-degree",
        "4",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("max_degree = 4"), "{err}");
    let (code, _, err) = tprf(&[
        "closed-form",
        "examples/worlds/seed-two-walls.json",
        "--term",
        "40000000001",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--term-bounds 40000000001"), "{err}");
    let (code, _, err) = tprf(&[
        "closed-form",
        "examples/worlds/seed-two-walls.json",
        "--observer",
        "nobody",
    ]);
    assert_eq!(code, 2);
    assert!(
        err.contains("no such observer") && err.contains(" o"),
        "{err}"
    );
    let (code, _, err) = tprf(&[
        "closed-form",
        "examples/worlds/seed-two-walls.json",
        "--term",
        "x",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--term x"), "{err}");
}

#[test]
fn render_by_the_recurrence_matches_the_event_engine() {
    let (code, series, err) = tprf(&[
        "render",
        "examples/worlds/reference-stack.json",
        "--closed-form",
        "--horizon",
        "12",
    ]);
    assert_eq!(code, 0, "{err}");
    let (code, engine, err) = tprf(&[
        "render",
        "examples/worlds/reference-stack.json",
        "--horizon",
        "12",
        "--bounces",
        "1000",
    ]);
    assert_eq!(code, 0, "{err}");
    let s = json(&series);
    let e = json(&engine);
    assert_eq!(s["format"], "tprf-series/1");
    assert_eq!(s["stop"]["reason"], "horizon");
    // The engine keeps bounce counts apart; summed per time they are the recurrence's terms.
    let mut by_time = std::collections::BTreeMap::<String, tprf::Exact>::new();
    assert_eq!(e["format"], "tprf-render/2");
    for t in e["observers"][0]["terms"].as_array().unwrap() {
        let w = tprf::parse_exact(t["weight"]["exact"].as_str().unwrap()).unwrap();
        *by_time
            .entry(t["time"]["exact"].as_str().unwrap().to_string())
            .or_insert_with(|| tprf::parse_exact("0").unwrap()) += w;
    }
    let terms = s["observers"][0]["terms"].as_array().unwrap();
    assert_eq!(terms.len(), by_time.len());
    for t in terms {
        let w = tprf::parse_exact(t["weight"]["exact"].as_str().unwrap()).unwrap();
        assert_eq!(by_time[t["time"]["exact"].as_str().unwrap()], w);
    }
    // missing = steady − total, exactly.
    let o = &s["observers"][0];
    let total = tprf::parse_exact(o["total"]["exact"].as_str().unwrap()).unwrap();
    let steady = tprf::parse_exact(o["steady_total"]["exact"].as_str().unwrap()).unwrap();
    let missing = tprf::parse_exact(o["missing"]["exact"].as_str().unwrap()).unwrap();
    assert_eq!(steady - total, missing);
    // The event engine's tprf-render/2 report states the same exact energy after the
    // horizon, from the closed form's tail (its 1000-bounce limit does not bind by t = 12).
    let eo = &e["observers"][0];
    let after = tprf::parse_exact(eo["after_horizon"]["exact"].as_str().unwrap()).unwrap();
    assert_eq!(after, missing);
    // Without a horizon: a clear error.
    let (code, _, err) = tprf(&[
        "render",
        "examples/worlds/reference-stack.json",
        "--closed-form",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--horizon"), "{err}");
}

#[test]
fn measure_the_complete_train() {
    // Box pulse of width 1, unit bins on [0, 4): the impulse 1 at 1/2 spreads over
    // [1/2, 3/2), half in bin 0 and half in bin 1; 1/2 at 5/2 gives 1/4 to bins 2 and 3.
    // Everything after t = 4 is T(1) − 3/2 = 1/2, exactly.
    let (code, out, err) = tprf(&[
        "measure",
        "examples/worlds/seed-two-walls.json",
        "--bins",
        "0,1,4",
        "--pulse",
        "box:1",
        "--complete",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(
        v["expected_exact"],
        serde_json::json!(["1/2", "1/2", "1/4", "1/4"])
    );
    assert_eq!(v["after"], "1/2");
    assert_eq!(v["truncation_bound"], "0");
    // A Gaussian has no end: the bound is the exact tail after the horizon (5 by default:
    // the end of the bins plus the kernel's reach, rounded up): terms at 13/2, 17/2, … carry
    // 1/8 + 1/16 + … = 1/4.
    let (code, out, err) = tprf(&[
        "measure",
        "examples/worlds/seed-two-walls.json",
        "--bins",
        "0,1,4",
        "--pulse",
        "gaussian:0.1",
        "--complete",
    ]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["horizon"], "5");
    assert_eq!(v["train_tail"], "1/4");
    assert_eq!(v["truncation_bound"], "1/4");
    assert_eq!(v["after"], serde_json::Value::Null);
    // --complete needs JSON.
    let (code, _, err) = tprf(&[
        "measure",
        "examples/worlds/seed-two-walls.json",
        "--bins",
        "0,1,4",
        "--complete",
        "--format",
        "csv",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--format json"), "{err}");
}
