//! `tprf render` and `tprf measure` of worlds with moving interfaces and of spectral worlds:
//! the shared `tprf-render/2` report (each term of a moving world with its Doppler factor and
//! wavelength, the work in the ledger; one train per wavelength of a spectral world) and the
//! one sensor path, against hand-derived values.

use serde_json::Value;
use std::path::PathBuf;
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

fn write(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("tprf-cli-render-worlds-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// A boundary at −1, a perfect mirror at 1 moving at `beta`, a pulse at 0 sent right, an
/// observer at 1/2 reading left-travelling light, 500 nm light.
fn mirror(beta: &str) -> PathBuf {
    write(
        &format!("mirror-{}.json", beta.replace('/', "_")),
        &format!(
            r#"{{
  "world": {{
    "name": "moving mirror",
    "interfaces": [
      {{ "position": -1, "type": "boundary" }},
      {{ "position": 1, "type": "partial", "from_left": {{ "reflectance": 1, "transmittance": 0 }} }}
    ],
    "emitters": [ {{ "position": 0, "to_right": 1 }} ],
    "observers": [ {{ "name": "o", "position": "1/2", "from_right": 1 }} ]
  }},
  "velocities": [0, "{beta}"],
  "emitted_wavelength": 500
}}"#
        ),
    )
}

fn exact(v: &Value) -> &str {
    v["exact"]
        .as_str()
        .unwrap_or_else(|| panic!("no exact value in {v}"))
}

#[test]
fn a_single_receding_mirror_renders_with_its_doppler_factor_and_work() {
    // β = 1/3. The pulse (+x from 0 at t = 0) meets the mirror at m0 + βt when
    // t = (m0 − x0 + t0)/(1 − β) = 1/(2/3) = 3/2, at x = 3/2; the echo reaches 1/2 at
    // t = 3/2 + 1 = 5/2. Reflection from a receding mirror: D = (1 − β)/(1 + β) =
    // (2/3)/(4/3) = 1/2, so energy 1/2 and wavelength 500/D = 1000 nm. The mirror took
    // work 1·(D − 1) = −1/2; the echo escapes at the boundary (1/2): 1 − 1/2 = 1/2, balanced.
    let path = mirror("1/3");
    let (code, out, err) = tprf(&["render", path.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let report = RenderReport::from_json(&out).unwrap();
    assert!(report.spectral.is_empty());
    let terms = &report.observers[0].terms;
    assert_eq!(terms.len(), 1);
    let t = &terms[0];
    assert_eq!(t.time.exact.as_deref(), Some("5/2"));
    assert_eq!(t.weight.exact.as_deref(), Some("1/2"));
    assert_eq!(t.doppler.as_ref().unwrap().exact.as_deref(), Some("1/2"));
    assert_eq!(
        t.wavelength.as_ref().unwrap().exact.as_deref(),
        Some("1000")
    );
    assert_eq!(report.ledger.work_by.len(), 2);
    assert_eq!(
        report.ledger.work_by[1].energy.exact.as_deref(),
        Some("-1/2")
    );
    assert_eq!(report.ledger.escaped.exact.as_deref(), Some("1/2"));
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    // f64 mode: the same values rounded.
    let (code, out, err) = tprf(&["render", path.to_str().unwrap(), "--f64"]);
    assert_eq!(code, 0, "{err}");
    let report = RenderReport::from_json(&out).unwrap();
    assert_eq!(
        report.observers[0].terms[0].doppler.as_ref().unwrap().f64,
        0.5
    );
    assert_eq!(report.observers[0].terms[0].weight.f64, 0.5);
}

#[test]
fn an_approaching_mirror_needs_a_horizon_before_it_crosses_the_observer() {
    // β = −1/3: the pulse meets the mirror at t = (1 − 0 + 0)/(1 + 1/3) = 3/4, at x = 3/4;
    // the echo reaches 1/2 at t = 1 with D = (1 + 1/3)/(1 − 1/3) = 2: energy 2, 250 nm. The
    // mirror (1 − t/3) reaches the observer at 1/2 at t = 3/2, so the render needs a horizon
    // before then.
    let path = mirror("-1/3");
    let (code, _, err) = tprf(&["render", path.to_str().unwrap()]);
    assert_eq!(code, 2);
    assert!(
        err.contains("interfaces[1]") && err.contains("observers[0]") && err.contains("3/2"),
        "{err}"
    );
    let (code, out, err) = tprf(&["render", path.to_str().unwrap(), "--horizon", "5/4"]);
    assert_eq!(code, 0, "{err}");
    let report = RenderReport::from_json(&out).unwrap();
    let t = &report.observers[0].terms[0];
    assert_eq!(t.time.exact.as_deref(), Some("1"));
    assert_eq!(t.weight.exact.as_deref(), Some("2"));
    assert_eq!(t.doppler.as_ref().unwrap().exact.as_deref(), Some("2"));
    assert_eq!(t.wavelength.as_ref().unwrap().exact.as_deref(), Some("250"));
    // The light gained 2 − 1 = 1 from the mirror; in flight at the horizon: the echo, 2.
    assert_eq!(report.ledger.work_by[1].energy.exact.as_deref(), Some("1"));
    assert_eq!(report.ledger.in_flight.exact.as_deref(), Some("2"));
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
}

#[test]
fn measure_stretches_each_terms_pulse_through_the_one_sensor_path() {
    // The receding echo (t = 5/2, energy 1/2, D = 1/2): a box pulse of width 1 comes back of
    // width 1/D = 2, covering [5/2, 9/2) with density 1/4: unit bins from 2 read 1/8, 1/4, 1/8.
    let path = mirror("1/3");
    let (code, out, err) = tprf(&[
        "measure",
        path.to_str().unwrap(),
        "--pulse",
        "box:1",
        "--bins",
        "2,1,3",
    ]);
    assert_eq!(code, 0, "{err}");
    let m: Value = serde_json::from_str(&out).unwrap();
    let expected: Vec<&str> = m["expected_exact"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(expected, vec!["1/8", "1/4", "1/8"]);
    assert_eq!(m["train_terms"], 1);
    // Options of plain worlds only are refused clearly.
    let (code, _, err) = tprf(&[
        "measure",
        path.to_str().unwrap(),
        "--bins",
        "2,1,3",
        "--complete",
    ]);
    assert_eq!(code, 2);
    assert!(err.contains("--complete"), "{err}");
}

const SLAB: &str = r#"{
  "name": "cauchy slab",
  "interfaces": [
    { "position": -1, "type": "virtual" },
    { "position": 0, "type": "fresnel" },
    { "position": 1, "type": "fresnel" },
    { "position": 2, "type": "virtual" }
  ],
  "media": [
    { "index": { "model": "constant", "n": 1 } },
    { "index": { "model": "cauchy", "a": "3/2", "b": 4500 } },
    { "index": { "model": "constant", "n": 1 } }
  ],
  "emitters": [ { "position": "-1/2", "to_right": 1 } ],
  "observers": [ { "name": "behind", "position": "3/2", "from_left": 1 } ]
}"#;

#[test]
fn a_spectral_world_renders_through_render_as_through_spectral() {
    // Cauchy A = 3/2, B = 4500 nm² at 500 nm: n = 3/2 + 4500/250000 = 759/500 and
    // n_g = 3/2 + 3·4500/250000 = 777/500. The direct light crosses 1/2 + 1 (glass) + 1/2:
    // t = 1/2 + 777/500 + 1/2 = 1277/500, with weight T² where R = ((1 − n)/(1 + n))² =
    // (259/1259)² = 67081/1585081, T = 1518000/1585081.
    let path = write("slab.json", SLAB);
    let (code, out, err) = tprf(&[
        "render",
        path.to_str().unwrap(),
        "--wavelengths",
        "500,600",
        "--bounces",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let report = RenderReport::from_json(&out).unwrap();
    assert_eq!(report.observers.len(), 2);
    assert_eq!(
        report.observers[0]
            .wavelength
            .as_ref()
            .unwrap()
            .exact
            .as_deref(),
        Some("500")
    );
    let t = &report.observers[0].terms[0];
    assert_eq!(t.time.exact.as_deref(), Some("1277/500"));
    let w: tprf::Exact = tprf::parse_exact(t.weight.exact.as_deref().unwrap()).unwrap();
    let tr = tprf::scalar::ratio(1518000, 1585081);
    assert_eq!(w, tr.clone() * tr);
    assert!(t.doppler.is_none(), "static terms carry no Doppler factor");
    let media = &report.spectral[0].media;
    assert_eq!(media[1].n.exact.as_deref(), Some("759/500"));
    assert_eq!(media[1].n_g.exact.as_deref(), Some("777/500"));
    assert_eq!(report.ledger.emitted.exact.as_deref(), Some("2"));
    assert_eq!(report.ledger.imbalance.exact.as_deref(), Some("0"));
    // `tprf spectral` writes the same report.
    let (code, same, err) = tprf(&[
        "spectral",
        path.to_str().unwrap(),
        "--wavelengths",
        "500,600",
        "--bounces",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(same, out);
    // `tprf measure` of the spectral world through the sensor: a Dirac pulse, one bin around
    // the direct arrival at 500 nm holds T² exactly (two transmissions: 2 scatterings; the
    // echoes inside the glass need 4).
    let (code, out, err) = tprf(&[
        "measure",
        path.to_str().unwrap(),
        "--wavelengths",
        "500",
        "--bins",
        "2.5,0.1,1",
        "--bounces",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    let m: Value = serde_json::from_str(&out).unwrap();
    let bin = tprf::parse_exact(m["expected_exact"][0].as_str().unwrap()).unwrap();
    assert_eq!(bin, tprf::scalar::ratio(1518000, 1585081).pow(2));
    // A plain world with --wavelengths is refused clearly.
    let plain = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/worlds/seed-two-walls.json"
    );
    let (code, _, err) = tprf(&["render", plain, "--wavelengths", "500"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("--wavelengths") && err.contains("plain"),
        "{err}"
    );
}

#[test]
fn a_spectral_world_with_a_moving_mirror_renders_with_rest_frame_coefficients() {
    // The cavity of tests/motion_spectral.rs (derived there): a static half-silvered front,
    // a back mirror receding at β = 9/41 (d = 16/25 = (4/5)²) whose R(λ) rises linearly
    // from 0 at 400 nm to 1 at 800 nm. At 400 nm: returns 1/2 at 5/4 (D = 1), 1/25 at
    // 131/32 (D = 16/25, 625 nm; R(500 nm in the rest frame) = 1/4) and 61/5000 at 4371/512
    // (D = 256/625, 15625/16 nm; R(3125/4 nm) = 61/64).
    let path = write(
        "spectral-cavity.json",
        r#"{
  "name": "spectral receding cavity",
  "interfaces": [
    { "position": -1, "type": "virtual" },
    { "position": 0, "type": "partial", "from_left": { "reflectance": "1/2", "transmittance": "1/2" } },
    { "position": 1, "type": "partial",
      "from_left": { "reflectance": { "table": [
          { "wavelength": 400, "value": 0 }, { "wavelength": 800, "value": 1 } ] },
        "transmittance": 0 } }
  ],
  "emitters": [ { "position": "-1/2", "to_right": 1 } ],
  "observers": [ { "name": "o", "position": "-3/4", "from_right": 1 } ],
  "velocities": [0, 0, "9/41"]
}"#,
    );
    let (code, out, err) = tprf(&[
        "render",
        path.to_str().unwrap(),
        "--wavelengths",
        "400",
        "--horizon",
        "9",
    ]);
    assert_eq!(code, 0, "{err}");
    let report: Value = serde_json::from_str(&out).unwrap();
    let terms = report["observers"][0]["terms"].as_array().unwrap();
    let got: Vec<(&str, &str, &str, &str)> = terms
        .iter()
        .map(|t| {
            (
                exact(&t["time"]),
                exact(&t["weight"]),
                exact(&t["doppler"]),
                exact(&t["wavelength"]),
            )
        })
        .collect();
    assert_eq!(
        got,
        vec![
            ("5/4", "1/2", "1", "400"),
            ("131/32", "1/25", "16/25", "625"),
            ("4371/512", "61/5000", "256/625", "15625/16"),
        ]
    );
    assert_eq!(exact(&report["ledger"]["imbalance"]), "0");
    assert!(report["spectral"][0]
        .get("approximate_rest_wavelengths")
        .is_none());
    // Without the horizon the third meeting asks the table at 1220.7 nm: a clear error.
    let (code, _, err) = tprf(&["render", path.to_str().unwrap(), "--wavelengths", "400"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("outside the table") && err.contains("rest frame"),
        "{err}"
    );
    // tprf spectral points to tprf render for moving worlds.
    let (code, _, err) = tprf(&["spectral", path.to_str().unwrap(), "--wavelengths", "400"]);
    assert_eq!(code, 2);
    assert!(err.contains("velocities"), "{err}");
}
