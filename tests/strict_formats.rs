//! The file formats that came with 2D scenes, moving interfaces and spectral worlds, read
//! through the strict JSON reader (`tprf::io::json`, serde_json's `arbitrary_precision`):
//! every number keeps its exact value, also inside tagged records (observers, index models)
//! and records whose fields sit side by side (media regions), and unknown or misplaced fields
//! are errors that name them.
//!
//! The expected values are the decimal texts written in the files, as exact rationals
//! (0.1 = 1/10, 1e-400 = 10⁻⁴⁰⁰, 2⁶⁴ + 1 = 18446744073709551617): an f64 path would turn them
//! into 0.1000000000000000055…, 0 and 18446744073709551616.

use tprf::line::motion::{MotionWorld, MotionWorldSpec};
use tprf::line::spectral::{IndexModel, SpectralValue, SpectralWorldSpec};
use tprf::plane::{parse_scene, Observer};
use tprf::{parse_exact as q, Exact};

fn exact(text: &str) -> Exact {
    q(text).unwrap()
}

/// A mirror box with a glass region and a camera; the numbers are chosen so that an `f64`
/// would change them.
const SCENE: &str = r#"{
  "dimension": 2,
  "name": "exact numbers",
  "segments": [
    {"name": "a", "from": [0, 0], "to": [4, 0], "material": {"type": "mirror", "reflectance": 0.12345678901234567}},
    {"name": "b", "from": [4, 0], "to": [4, 4], "material": {"type": "dielectric"}},
    {"name": "c", "from": [4, 4], "to": [0, 0], "material": {"type": "dielectric"}}
  ],
  "media": [{"name": "glass", "index": 1.000000000000000000001, "absorption": 1e-400, "boundary": ["a", "b", "c"]}],
  "emitters": [{"type": "point", "position": [0.1, 5]}],
  "observers": [
    {"type": "point", "name": "o", "position": [0.3, 6], "definition": "fluence"},
    {"type": "camera", "name": "cam", "position": [2, 7], "look": [0, -1], "pixels": 18446744073709551617, "tan_half_fov": 0.1}
  ]
}"#;

#[test]
fn a_2d_scene_keeps_every_number_exact() {
    // 2^64 + 1 pixels cannot be a usize on any platform: the camera's pixel count must be
    // refused by name, not rounded. With 5 pixels the scene loads and every value is exact.
    let e = parse_scene(SCENE).unwrap_err().to_string();
    assert!(e.contains("pixels"), "{e}");
    let scene = parse_scene(&SCENE.replace("18446744073709551617", "5")).unwrap();
    let spec = scene.spec();
    assert_eq!(
        spec.segments[0].material,
        tprf::plane::Material::mirror(exact("12345678901234567/100000000000000000"))
    );
    let m = &spec.media[0];
    assert_eq!(
        m.properties.index,
        exact("1000000000000000000001/1000000000000000000000")
    );
    assert_eq!(m.properties.absorption, exact("1e-400"));
    assert!(m.properties.absorption > Exact::from_integer(0.into()));
    assert_eq!(spec.emitters[0].anchor().x(), &exact("1/10"));
    match &spec.observers[0] {
        Observer::Point(p) => assert_eq!(p.position.x(), &exact("3/10")),
        o => panic!("a point observer, not {o:?}"),
    }
    match &spec.observers[1] {
        Observer::Camera(c) => {
            assert_eq!(c.pixels, 5);
            assert_eq!(c.tan_half_fov, exact("1/10"));
        }
        o => panic!("a camera, not {o:?}"),
    }
}

#[test]
fn a_2d_scene_refuses_unknown_and_misplaced_fields() {
    let good = SCENE.replace("18446744073709551617", "5");
    for (from, to, needle) in [
        // An unknown field of a media region (serde's flatten would let it through).
        (
            r#""absorption": 1e-400,"#,
            r#""absorption": 1e-400, "colour": "red","#,
            "colour",
        ),
        // A camera field on a point observer.
        (
            r#""definition": "fluence""#,
            r#""definition": "fluence", "pixels": 3"#,
            "pixels",
        ),
        // A point observer's field on a camera.
        (
            r#""look": [0, -1],"#,
            r#""look": [0, -1], "sectors": [],"#,
            "sectors",
        ),
        // Trailing data after the scene.
        ("\n}", "\n} {}", "trailing"),
    ] {
        assert!(good.contains(from), "{from}");
        let e = parse_scene(&good.replacen(from, to, 1))
            .unwrap_err()
            .to_string();
        assert!(e.contains(needle), "{needle}: {e}");
    }
}

#[test]
fn a_moving_interface_world_keeps_every_number_exact() {
    let text = r#"{
      "world": {
        "interfaces": [
          {"position": 0, "type": "partial", "from_left": {"reflectance": 0.9, "transmittance": 0.1}},
          {"position": 1.000000000000000000001, "type": "partial", "from_left": {"reflectance": 1, "transmittance": 0}}
        ],
        "emitters": [{"position": 0.5, "to_right": 1}],
        "observers": [{"name": "o", "position": 0.25, "from_right": 1}]
      },
      "velocities": [0, 0.12345678901234567],
      "emitted_wavelength": 500.00000000000000001
    }"#;
    let spec: MotionWorldSpec = tprf::io::json::from_str(text).unwrap();
    assert_eq!(
        spec.velocities[1].0,
        exact("12345678901234567/100000000000000000")
    );
    assert_eq!(
        spec.emitted_wavelength,
        Some(exact("50000000000000000001/100000000000000000"))
    );
    assert_eq!(
        spec.world.interfaces[1].position,
        exact("1000000000000000000001/1000000000000000000000")
    );
    let w = MotionWorld::from_spec(spec).unwrap();
    assert_eq!(
        w.velocities()[1],
        exact("12345678901234567/100000000000000000")
    );
    // Trailing data and unknown fields are refused.
    let e = tprf::io::json::from_str::<MotionWorldSpec>(&format!("{text} []")).unwrap_err();
    assert!(e.message.contains("trailing"), "{e}");
    let e = tprf::io::json::from_str::<MotionWorldSpec>(
        &text.replace(r#""velocities""#, r#""speed": 1, "velocities""#),
    )
    .unwrap_err();
    assert!(e.message.contains("speed"), "{e}");
}

#[test]
fn a_spectral_world_reads_tagged_and_untagged_numbers() {
    let text = r#"{
      "interfaces": [
        {"position": 0, "type": "partial", "from_left": {"reflectance": 0.1, "transmittance": {"table": [{"wavelength": 400, "value": 0.12345678901234567}, {"wavelength": 700, "value": 0.5}]}}},
        {"position": 1, "type": "fresnel"}
      ],
      "media": [{"index": {"model": "cauchy", "a": 1.5, "b": 4200.000000000000000001}},
                {"index": {"model": "sellmeier", "terms": [{"b": 1.03961212, "c": 0.00600069867}]}}],
      "emitters": [{"position": -1, "to_right": 1}],
      "observers": [{"name": "o", "position": -0.5, "from_right": 1}],
      "wavelengths": [550.1]
    }"#;
    let spec: SpectralWorldSpec = tprf::io::json::from_str(text).unwrap();
    let c = spec.interfaces[0].from_left.as_ref().unwrap();
    assert_eq!(c.reflectance, SpectralValue::Constant(exact("1/10")));
    match &c.transmittance {
        SpectralValue::Table { table } => {
            assert_eq!(
                table[0].value,
                exact("12345678901234567/100000000000000000")
            )
        }
        v => panic!("a table, not {v:?}"),
    }
    match &spec.media[0].index {
        IndexModel::Cauchy { a, b, .. } => {
            assert_eq!(a, &exact("3/2"));
            assert_eq!(b, &exact("4200000000000000000001/1000000000000000000"));
        }
        m => panic!("Cauchy, not {m:?}"),
    }
    // Sellmeier terms are f64 by definition: the nearest f64 to the text.
    match &spec.media[1].index {
        IndexModel::Sellmeier { terms } => {
            assert_eq!((terms[0].b, terms[0].c), (1.03961212, 0.00600069867))
        }
        m => panic!("Sellmeier, not {m:?}"),
    }
    assert_eq!(spec.wavelengths[0].0, exact("5501/10"));
}
