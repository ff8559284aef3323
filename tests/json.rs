//! JSON: world files, their validation errors (one test each), and render reports that read
//! back to identical renders.

use tprf::io::{parse_world, RenderReport, RenderReportV1};
use tprf::line::{render, steady_state, WorldError};
use tprf::{Budget, Exact};

const TWO_WALLS: &str = include_str!("../examples/worlds/seed-two-walls.json");

/// A valid world with one placeholder to break: `{X}` is replaced by each test.
fn with(interfaces: &str, rest: &str) -> String {
    format!(r#"{{ "name": "t", "interfaces": [{interfaces}] {rest} }}"#)
}

const TWO: &str = r#"{"position": -1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}},
                     {"position": 1, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}}"#;

fn err(text: &str) -> WorldError {
    parse_world(text).expect_err("this world must be rejected")
}

#[test]
fn render_report_round_trips_exactly() {
    for (_, world) in tprf::builtin::worlds() {
        let budget = Budget::new().with_horizon(tprf::parse_exact("15").unwrap());
        let r = render::<Exact>(&world, &budget).unwrap();
        let s = steady_state(&world).ok();
        // The versioned report (tprf-render/2) and the legacy 1D one (tprf-render/1).
        let text = RenderReport::new(world.name(), &budget, &r, s.as_ref())
            .unwrap()
            .to_json();
        let back = RenderReport::from_json(&text)
            .unwrap()
            .to_render::<Exact>()
            .unwrap();
        assert_eq!(back, r, "{}", world.name());
        let text = RenderReportV1::new(&world, &budget, &r, s.as_ref())
            .unwrap()
            .to_json();
        let back = RenderReportV1::from_json(&text)
            .unwrap()
            .to_render::<Exact>()
            .unwrap();
        assert_eq!(back, r, "{}", world.name());
        // And in f64 mode, where the f64 weights are written in round-trip form (the times
        // stay exact in tprf-render/2).
        let f = render::<f64>(&world, &budget).unwrap();
        let text = RenderReport::new(world.name(), &budget, &f, None)
            .unwrap()
            .to_json();
        let back = RenderReport::from_json(&text)
            .unwrap()
            .to_render::<f64>()
            .unwrap();
        assert_eq!(back, f, "{}", world.name());
        // An f64 report has no exact weights to read as exact.
        assert!(RenderReport::from_json(&text)
            .unwrap()
            .to_render::<Exact>()
            .is_err_and(|e| e.to_string().contains("f64 mode")));
        // Each reader refuses the other version.
        assert!(RenderReportV1::from_json(&text).is_err());
    }
}

#[test]
fn report_holds_exact_strings_beside_floats() {
    let world = parse_world(TWO_WALLS).unwrap();
    let budget = Budget::new().with_horizon(tprf::parse_exact("3").unwrap());
    let r = render::<Exact>(&world, &budget).unwrap();
    let v: serde_json::Value = serde_json::from_str(
        &RenderReport::new(world.name(), &budget, &r, None)
            .unwrap()
            .to_json(),
    )
    .unwrap();
    // REFERENCE.md §2: the second term is 1/2 at 5/2 after one bounce.
    assert_eq!(v["format"], "tprf-render/2");
    assert_eq!(v["dimension"], 1);
    assert_eq!(v["time_kind"], "rational");
    let t = &v["observers"][0]["terms"][1];
    assert_eq!(t["time"]["exact"], "5/2");
    assert_eq!(t["time"]["f64"], 2.5);
    assert_eq!(
        (t["time"]["lo"].clone(), t["time"]["hi"].clone()),
        (2.5.into(), 2.5.into())
    );
    assert_eq!(t["weight"]["exact"], "1/2");
    assert_eq!(t["bounces"], 1);
    assert_eq!(v["stop"]["reason"], "horizon");
    assert_eq!(v["ledger"]["imbalance"]["exact"], "0");
    assert_eq!(
        v["ledger"]["absorbed_by"][1]["element"],
        serde_json::json!({"kind": "interface", "index": 1})
    );
    // The legacy report keeps its flat fields.
    let v1: serde_json::Value = serde_json::from_str(
        &RenderReportV1::new(&world, &budget, &r, None)
            .unwrap()
            .to_json(),
    )
    .unwrap();
    let t = &v1["observers"][0]["terms"][1];
    assert_eq!(t["time"], "5/2");
    assert_eq!(t["time_f64"], 2.5);
    assert_eq!(t["weight"], "1/2");
}

#[test]
fn a_steady_state_of_another_world_is_refused() {
    let world = parse_world(TWO_WALLS).unwrap();
    let other = tprf::builtin::world("reference-stack").unwrap();
    let budget = Budget::new().with_horizon(tprf::parse_exact("3").unwrap());
    let r = render::<Exact>(&world, &budget).unwrap();
    let s = steady_state(&other).unwrap();
    let e = RenderReport::new(world.name(), &budget, &r, Some(&s)).unwrap_err();
    assert!(e.to_string().contains("another world"), "{e}");
    assert!(RenderReportV1::new(&world, &budget, &r, Some(&s)).is_err());
}

#[test]
fn world_spec_round_trips() {
    for (_, world) in tprf::builtin::worlds() {
        let text = serde_json::to_string(world.spec()).unwrap();
        assert_eq!(parse_world(&text).unwrap(), world);
    }
}

#[test]
fn numbers_are_read_exactly_in_every_form() {
    // 0.1 as a JSON number, "1/10" and "0.1" are all exactly one tenth.
    for r in ["0.1", r#""1/10""#, r#""0.1""#, r#""1e-1""#] {
        let text = with(
            &format!(
                r#"{{"position": 0, "type": "partial", "from_left": {{"reflectance": {r}, "transmittance": 0}}}}, {{"position": 1, "type": "virtual"}}"#
            ),
            "",
        );
        let w = parse_world(&text).unwrap();
        match &w.kernels()[0] {
            tprf::line::ScatteringKernel::Scatter(sides) => {
                assert_eq!(sides.minus.reflectance, tprf::scalar::ratio(1, 10))
            }
            other => panic!("unexpected kernel {other:?}"),
        }
    }
}

#[test]
fn error_reflectance_plus_transmittance_above_one() {
    let e = err(&with(
        r#"{"position": 0, "type": "partial", "from_left": {"reflectance": "3/4", "transmittance": "1/2"}}"#,
        "",
    ));
    assert!(
        matches!(&e, WorldError::CoefficientSum { field, sum } if field == "interfaces[0].from_left" && sum == "5/4"),
        "{e}"
    );
    assert!(e.to_string().contains("5/4 > 1"));
}

#[test]
fn error_negative_coefficient() {
    let e = err(&with(
        r#"{"position": 0, "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0}, "from_right": {"reflectance": "-1/4", "transmittance": 0}}"#,
        "",
    ));
    assert!(
        matches!(&e, WorldError::Negative { field, value } if field == "interfaces[0].from_right.reflectance" && value == "-1/4"),
        "{e}"
    );
}

#[test]
fn error_positions_not_increasing() {
    let e = err(&with(
        r#"{"position": 1, "type": "virtual"}, {"position": "1.0", "type": "virtual"}"#,
        "",
    ));
    assert!(
        matches!(&e, WorldError::NotIncreasing { field, value, previous } if field == "interfaces[1].position" && value == "1" && previous == "1"),
        "{e}"
    );
}

#[test]
fn error_emitter_outside_the_world() {
    let e = err(&with(
        TWO,
        r#", "emitters": [{"position": "3/2", "to_right": 1}]"#,
    ));
    assert!(
        matches!(&e, WorldError::OutsideWorld { field, value, .. } if field == "emitters[0].position" && value == "3/2"),
        "{e}"
    );
}

#[test]
fn error_observer_outside_the_world() {
    let e = err(&with(
        TWO,
        r#", "observers": [{"position": -5, "from_left": 1}]"#,
    ));
    assert!(
        matches!(&e, WorldError::OutsideWorld { field, value, .. } if field == "observers[0].position" && value == "-5"),
        "{e}"
    );
}

#[test]
fn error_observer_on_an_interface() {
    let e = err(&with(
        TWO,
        r#", "observers": [{"position": 1, "from_left": 1}]"#,
    ));
    assert!(
        matches!(&e, WorldError::Coincident { field, other, .. } if field == "observers[0].position" && other == "interfaces[1]"),
        "{e}"
    );
}

#[test]
fn error_zero_index() {
    let e = err(&with(TWO, r#", "media": [{"index": 0}]"#));
    assert!(
        matches!(&e, WorldError::NonPositiveIndex { field, value } if field == "media[0].index" && value == "0"),
        "{e}"
    );
}

#[test]
fn error_negative_index() {
    let e = err(&with(TWO, r#", "exterior_index": "-3/2""#));
    assert!(
        matches!(&e, WorldError::NonPositiveIndex { field, value } if field == "exterior_index" && value == "-3/2"),
        "{e}"
    );
}

#[test]
fn error_unparseable_number() {
    let e = err(&with(
        r#"{"position": "one", "type": "virtual"}, {"position": 1, "type": "virtual"}"#,
        "",
    ));
    let WorldError::Parse { path, message } = &e else {
        panic!("expected a parse error, got {e}")
    };
    assert!(path.starts_with("interfaces[0].position"), "{path}");
    assert!(
        message.contains("\"one\" is not a rational number"),
        "{message}"
    );
}

#[test]
fn error_unknown_field() {
    let e = err(&with(TWO, r#", "emiters": []"#));
    assert!(e.to_string().contains("unknown field `emiters`"), "{e}");
    // Also inside a nested object, with its path.
    let e = err(&with(
        r#"{"position": 0, "type": "virtual", "colour": "red"}, {"position": 1, "type": "virtual"}"#,
        "",
    ));
    let WorldError::Parse { path, message } = &e else {
        panic!("expected a parse error, got {e}")
    };
    assert!(path.starts_with("interfaces[0]"), "{path}");
    assert!(message.contains("unknown field `colour`"), "{message}");
}

#[test]
fn error_media_count() {
    let e = err(&with(TWO, r#", "media": [{"index": 1}, {"index": 1}]"#));
    assert!(
        matches!(
            e,
            WorldError::MediaCount {
                actual: 2,
                interfaces: 2,
                expected: 1
            }
        ),
        "{e}"
    );
}

#[test]
fn error_observer_in_an_absorbing_medium() {
    let e = err(&with(
        TWO,
        r#", "media": [{"transmittance": "1/2"}], "observers": [{"position": 0, "from_left": 1}]"#,
    ));
    assert!(
        matches!(&e, WorldError::InsideAbsorbingMedium { field, medium: 0, .. } if field == "observers[0].position"),
        "{e}"
    );
}

#[test]
fn error_transmittance_above_one() {
    let e = err(&with(TWO, r#", "media": [{"transmittance": "3/2"}]"#));
    assert!(
        matches!(&e, WorldError::AboveOne { field, value } if field == "media[0].transmittance" && value == "3/2"),
        "{e}"
    );
}

#[test]
fn error_no_interfaces_and_bad_syntax() {
    assert_eq!(err(&with("", "")), WorldError::NoInterfaces);
    let e = err("{ \"interfaces\": [ ");
    assert!(matches!(e, WorldError::Parse { .. }), "{e}");
    assert!(e.to_string().contains("line 1"), "{e}");
}

#[test]
fn error_partial_without_coefficients() {
    let e = err(&with(
        r#"{"position": 0, "type": "partial"}, {"position": 1, "type": "virtual"}"#,
        "",
    ));
    assert!(e.to_string().contains("needs \"from_left\""), "{e}");
}

#[test]
fn negative_horizon_is_an_error() {
    let world = parse_world(TWO_WALLS).unwrap();
    let budget = Budget::new().with_horizon(tprf::parse_exact("-1").unwrap());
    let e = render::<Exact>(&world, &budget).unwrap_err();
    assert!(e.to_string().contains("horizon: -1 is negative"), "{e}");
}
