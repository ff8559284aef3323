//! Tests of the mitransient export, with hand-derived histograms.

use super::*;
use crate::io::parse_world;
use crate::parse_exact as q;

const STACK: &str = include_str!("../../../examples/worlds/mitsuba-stack.json");

fn stack_bins() -> Bins {
    "1.5625,0.25,40".parse().unwrap()
}

fn export(world: &str, bins: &str) -> Result<MitsubaScene, ExportError> {
    let w = parse_world(world).unwrap();
    MitsubaScene::new(&w, bins.parse().unwrap(), &MitsubaOptions::default())
}

fn field_of(e: ExportError) -> String {
    match e {
        ExportError::Unsupported { field, .. } => field,
        other => panic!("expected an unsupported field, got {other}"),
    }
}

#[test]
fn stack_histogram_is_hand_derived() {
    let w = parse_world(STACK).unwrap();
    let s = MitsubaScene::new(&w, stack_bins(), &MitsubaOptions::default()).unwrap();
    // Bin i covers [25/16 + i/4, 25/16 + (i+1)/4).
    // t = 7/4 (0 → 1 → 1/4): the partial reflector's R = 3/10, in bin 0.
    assert_eq!(s.expected[0], q("3/10").unwrap());
    for b in 1..4 {
        assert_eq!(s.expected[b], Exact::zero(), "bin {b}");
    }
    // t = 11/4 (0 → 3/2 → 1/4): T·R_glass·T = (3/5)(1/25)(3/5) = 9/625, in bin 4.
    assert_eq!(s.expected[4], q("9/625").unwrap());
    // t = 5 (through the glass, n = 3/2, and back): (3/5)(24/25)(1/25)(24/25)(3/5)
    // = 5184/390625, alone in bin 13 = [77/16, 81/16).
    assert_eq!(s.expected[13], q("5184/390625").unwrap());
    // The camera reads radiance E·s = 1·1.
    assert_eq!(s.sample_weight, Exact::one());
    // Optical gaps between the planes at 0, 1, 3/2, 9/4, 3: 1, 1/2, 9/8, 3/4; the bins
    // end at 25/16 + 10 = 185/16, so ⌊(185/16)/(1/2)⌋ + 2 = 23 + 2 vertices.
    assert_eq!(s.max_depth, 25);
    assert_eq!(s.stop.reason, StopReason::Horizon);
}

#[test]
fn scene_has_the_mitransient_plugins() {
    let w = parse_world(STACK).unwrap();
    let s = MitsubaScene::new(&w, stack_bins(), &MitsubaOptions::default()).unwrap();
    let xml = s.to_xml();
    for needle in [
        r#"<integrator type="transient_path" id="integrator">"#,
        r#"<integer name="rr_depth" value="25"/>"#,
        r#"<film type="transient_hdr_film" name="film">"#,
        r#"<float name="start_opl" value="1.5625"/>"#,
        r#"<float name="bin_width_opl" value="0.25"/>"#,
        r#"<integer name="temporal_bins" value="40"/>"#,
        r#"<sensor type="orthographic" id="sensor">"#,
        r#"<bsdf type="dielectric" name="bsdf">"#,
        r#"<float name="opacity" value="0.4"/>"#,
        r#"<emitter type="area" name="emitter">"#,
    ] {
        assert!(xml.contains(needle), "{needle} missing from\n{xml}");
    }
    // The emitter is black: nothing real lies behind it, the observer is in front.
    assert!(!xml.contains(r#"type="null""#));
    let tree = s.to_json();
    assert_eq!(tree["integrator"]["max_depth"], 25);
    assert_eq!(tree["sensor"]["film"]["temporal_bins"], 40);
    assert!(tree["interface_2"]["to_world"]["__transform__"].is_array());
    // The virtual interface has no plane.
    assert!(tree.get("interface_0").is_none());
}

#[test]
fn light_crossing_the_emitter_makes_it_null() {
    let s = export(
        r#"{"interfaces": [{"position": 0, "type": "boundary"},
                           {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}}],
            "emitters": [{"position": "1/2", "to_right": 2}],
            "observers": [{"name": "o", "position": "1/4", "from_right": "1/2"}]}"#,
        "0.0625,0.125,20",
    )
    .unwrap();
    assert!(s.to_xml().contains(r#"<bsdf type="null" name="bsdf"/>"#));
    // Energy 2 seen with sensitivity 1/2: radiance 1. First return at 1/2 + 3/4 = 5/4,
    // weight 2 · 1/2 · 1/2 = 1/2, in bin (5/4 − 1/16)·8 = 9.5 → 9.
    assert_eq!(s.sample_weight, Exact::one());
    assert_eq!(s.expected[9], q("1/2").unwrap());
}

#[test]
fn impulses_on_bin_edges_are_refused() {
    let w = parse_world(STACK).unwrap();
    let e = MitsubaScene::new(
        &w,
        "1.75,0.25,40".parse().unwrap(),
        &MitsubaOptions::default(),
    )
    .unwrap_err();
    assert!(
        matches!(&e, ExportError::EdgeImpulse { time, .. } if time == "7/4"),
        "{e}"
    );
}

#[test]
fn a_truncating_max_depth_is_refused() {
    let w = parse_world(STACK).unwrap();
    let options = MitsubaOptions {
        max_depth: Some(10),
        ..MitsubaOptions::default()
    };
    let e = MitsubaScene::new(&w, stack_bins(), &options).unwrap_err();
    assert_eq!(field_of(e), "max_depth");
    let options = MitsubaOptions {
        max_depth: Some(30),
        ..MitsubaOptions::default()
    };
    assert_eq!(
        MitsubaScene::new(&w, stack_bins(), &options)
            .unwrap()
            .max_depth,
        30
    );
}

#[test]
fn unsupported_worlds_name_the_field() {
    let glass = crate::builtin::world("glass-slab").unwrap();
    let e = MitsubaScene::new(&glass, stack_bins(), &MitsubaOptions::default()).unwrap_err();
    assert_eq!(field_of(e), "media[1].transmittance");

    let seed = crate::builtin::world("seed-two-walls").unwrap();
    let e = MitsubaScene::new(&seed, stack_bins(), &MitsubaOptions::default()).unwrap_err();
    assert_eq!(field_of(e), "emitters[0].to_left, emitters[0].to_right");

    let base = r#""emitters": [{"position": "1/2", "to_right": 1}]"#;
    let cases = [
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "boundary"}],
                EMIT, "observers": [{"name": "o", "position": "1/4", "from_left": 1, "from_right": 1}]}"#,
            "observers[0].from_left, observers[0].from_right",
        ),
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": "1/4"}, "from_right": {"reflectance": "1/2", "transmittance": "1/5"}}, {"position": 2, "type": "boundary"}],
                EMIT, "observers": [{"name": "o", "position": "1/4", "from_right": 1}]}"#,
            "interfaces[1].from_right.transmittance",
        ),
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": "1/4"}}, {"position": 2, "type": "fresnel"}, {"position": 3, "type": "boundary"}],
                "media": [{"index": 1}, {"index": 2}, {"index": 1}],
                EMIT, "observers": [{"name": "o", "position": "1/4", "from_right": 1}]}"#,
            "interfaces[1]",
        ),
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "boundary"}],
                "media": [{"index": 2}],
                EMIT, "observers": [{"name": "o", "position": "1/4", "from_right": 1}]}"#,
            "observers[0].position",
        ),
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "boundary"}],
                "emitters": [{"position": "1/2", "to_right": 1}, {"position": "3/4", "to_right": 1}],
                "observers": [{"name": "o", "position": "1/4", "from_right": 1}]}"#,
            "emitters",
        ),
        (
            r#"{"interfaces": [{"position": 0, "type": "boundary"}, {"position": 1, "type": "boundary"}],
                "emitters": [{"position": "1/2", "to_right": 1, "start_time": 1}],
                "observers": [{"name": "o", "position": "1/4", "from_right": 1}]}"#,
            "emitters[0].start_time",
        ),
    ];
    for (world, field) in cases {
        let world = world.replace("EMIT", base);
        let e = export(&world, "0.0625,0.125,8").unwrap_err();
        assert_eq!(field_of(e), field, "{world}");
    }
}
