//! 2D scenes: the JSON format, the shape helpers, and every validation error (each names
//! the field and the value), plus "no input panics".

use proptest::prelude::*;
use tprf::plane::*;

fn err(json: &str) -> String {
    match parse_scene(json) {
        Ok(_) => panic!("accepted: {json}"),
        Err(e) => e.to_string(),
    }
}

fn scene(body: &str) -> String {
    format!(r#"{{"dimension": 2, {body}}}"#)
}

const MIRROR: &str = r#"{"type": "mirror", "reflectance": 1}"#;

#[test]
fn a_full_scene_parses_and_round_trips() {
    let json = scene(
        r#""name": "glass and mirrors",
        "ambient": {"index": 1},
        "segments": [
            {"name": "floor", "from": [-10, -5], "to": [10, -5], "material": {"type": "mirror", "from_front": {"reflectance": "9/10"}, "from_back": {"reflectance": 0}}},
            {"name": "sheet", "from": [-10, 5], "to": [10, 5], "material": {"type": "thin", "transmittance": "1/2", "reflectance": "1/4"}}
        ],
        "polygons": [
            {"name": "glass", "vertices": [[-1, 0], [1, 0], [1, 1], [-1, 1]], "material": {"type": "dielectric"}, "medium": {"index": "3/2", "absorption": "1/10"}},
            {"name": "v", "vertices": [[-3, 3], [-2, 2], [-1, 3]], "closed": false, "material": {"type": "black"}}
        ],
        "emitters": [
            {"type": "point", "name": "flash", "position": [0, -2], "energy": 2},
            {"type": "cone", "position": [0, -3], "from": [1, 1], "to": [-1, 1]},
            {"type": "collimated", "from": [-4, 4], "to": [-3, 4], "direction": [0, -1]}
        ],
        "observers": [
            {"type": "point", "name": "o", "position": [0, 2], "normal": [0, -1]},
            {"type": "point", "name": "inside", "position": ["1/2", "1/2"], "definition": "fluence",
             "sectors": [{"from": [1, 0], "to": [-1, 0], "value": "1/2"}]},
            {"type": "camera", "name": "cam", "position": [5, 0], "look": [-1, 0], "pixels": 64, "fov_deg": 90}
        ]"#,
    );
    let s = parse_scene(&json).unwrap();
    assert_eq!(s.segments().len(), 2 + 4 + 2);
    assert_eq!(s.segments()[2].name, "glass.0");
    assert_eq!(s.media().len(), 2);
    assert_eq!(s.media()[1].name, "glass");
    // The glass's bottom face glass.0 runs from (−1, 0) to (1, 0): its front (left) is the
    // glass, counter-clockwise polygon.
    assert_eq!(s.segments()[2].front_medium, 1);
    assert_eq!(s.segments()[2].back_medium, 0);
    assert_eq!(s.observer_media(), &[0, 1, 0]);
    assert_eq!(s.emitter_media(), &[0, 0, 0]);
    match &s.observers()[2] {
        Observer::Camera(c) => assert_eq!(c.tan_half_fov, tprf::parse_exact("1").unwrap()),
        _ => unreachable!(),
    }
    let again = serde_json::to_string_pretty(s.spec()).unwrap();
    assert_eq!(parse_scene(&again).unwrap(), s);
    assert!(is_scene_json(&json));
}

#[test]
fn shape_helpers_build_valid_media() {
    let n = tprf::parse_exact("3/2").unwrap();
    let spec = SceneSpec::new("shapes")
        .polygon(shapes::slab(
            "slab",
            Point::new_i(-5, 0),
            Point::new_i(5, 0),
            Point::new_i(0, -1),
            MediumProperties::clear(n.clone()),
        ))
        .polygon(shapes::right_prism(
            "prism",
            Point::new_i(0, 2),
            tprf::scalar::ratio(2, 1),
            MediumProperties::clear(n),
        ))
        .polygon(shapes::rectangle(
            "box",
            Point::new_i(-10, -10),
            Point::new_i(10, 10),
            Material::mirror(tprf::scalar::ratio(1, 1)),
            None,
        ))
        .polygon(shapes::v_shape(
            "v",
            Point::new_i(-4, 6),
            Point::new_i(-3, 5),
            Point::new_i(-2, 6),
            Material::Black,
        ));
    let s = spec.build().unwrap();
    assert_eq!(s.media().len(), 3);
    assert_eq!(
        s.medium_at(&Point::new(
            tprf::scalar::ratio(1, 1),
            tprf::parse_exact("-1/2").unwrap()
        )),
        Some(1)
    );
    assert_eq!(
        s.medium_at(&Point::new(
            tprf::parse_exact("1/2").unwrap(),
            tprf::scalar::ratio(3, 1)
        )),
        Some(2)
    );
    assert_eq!(s.medium_at(&Point::new_i(5, 5)), Some(0));
    assert_eq!(s.medium_at(&Point::new_i(0, 0)), None);
}

#[test]
fn nested_media_take_the_innermost() {
    // A water square with a glass square inside it.
    let json = scene(
        r#""polygons": [
            {"name": "water", "vertices": [[0, 0], [10, 0], [10, 10], [0, 10]], "material": {"type": "dielectric"}, "medium": {"index": "4/3"}},
            {"name": "glass", "vertices": [[2, 2], [4, 2], [4, 4], [2, 4]], "material": {"type": "dielectric"}, "medium": {"index": "3/2"}}
        ]"#,
    );
    let s = parse_scene(&json).unwrap();
    assert_eq!(s.medium_at(&Point::new_i(3, 3)), Some(2));
    assert_eq!(s.medium_at(&Point::new_i(6, 6)), Some(1));
    assert_eq!(s.medium_at(&Point::new_i(20, 6)), Some(0));
    let g0 = &s.segments()[4];
    assert_eq!((g0.front_medium, g0.back_medium), (2, 1));
}

#[test]
fn zero_length_segments() {
    let e = err(&scene(&format!(
        r#""segments": [{{"from": [1, 2], "to": [1, 2], "material": {MIRROR}}}]"#
    )));
    assert!(e.contains("segments[0]: both ends are (1, 2)"), "{e}");
}

#[test]
fn non_finite_coordinates() {
    // A JSON number too large for f64, and the texts "nan" and "inf", are all rejected with the
    // path of the coordinate.
    for bad in ["1e999", r#""nan""#, r#""inf""#] {
        let e = err(&scene(&format!(
            r#""segments": [{{"from": [0, {bad}], "to": [1, 2], "material": {MIRROR}}}]"#
        )));
        assert!(e.contains("segments[0].from"), "{bad}: {e}");
    }
    assert!(Point::from_f64(f64::NAN, 0.0).is_none());
    assert!(Point::from_f64(0.0, f64::INFINITY).is_none());
    assert_eq!(
        Point::from_f64(0.5, -2.0),
        Some(Point::new(
            tprf::parse_exact("1/2").unwrap(),
            tprf::scalar::ratio(-2, 1)
        ))
    );
}

#[test]
fn overlapping_collinear_segments() {
    let e = err(&scene(&format!(
        r#""segments": [{{"from": [0, 0], "to": [2, 0], "material": {MIRROR}}}, {{"name": "b", "from": [1, 0], "to": [3, 0], "material": {MIRROR}}}]"#
    )));
    assert!(
        e.contains("segments[0] (\"s0\") and segments[1] (\"b\") are collinear and overlap"),
        "{e}"
    );
    // Collinear segments that only touch are fine.
    parse_scene(&scene(&format!(
        r#""segments": [{{"from": [0, 0], "to": [2, 0], "material": {MIRROR}}}, {{"from": [2, 0], "to": [3, 0], "material": {MIRROR}}}]"#
    )))
    .unwrap();
}

#[test]
fn crossing_segments() {
    let e = err(&scene(&format!(
        r#""segments": [{{"from": [0, 0], "to": [2, 2], "material": {MIRROR}}}, {{"from": [0, 2], "to": [2, 0], "material": {MIRROR}}}]"#
    )));
    assert!(e.contains("cross at (1, 1)"), "{e}");
    // A T-junction (an endpoint inside another segment) is allowed.
    parse_scene(&scene(&format!(
        r#""segments": [{{"from": [0, 0], "to": [2, 0], "material": {MIRROR}}}, {{"from": [1, 0], "to": [1, 2], "material": {MIRROR}}}]"#
    )))
    .unwrap();
}

#[test]
fn coefficients_out_of_range() {
    let e = err(&scene(
        r#""segments": [{"from": [0, 0], "to": [1, 0], "material": {"type": "thin", "reflectance": "3/4", "transmittance": "1/2"}}]"#,
    ));
    assert!(
        e.contains("segments[0].material.from_front: reflectance + transmittance = 5/4 > 1"),
        "{e}"
    );
    let e = err(&scene(
        r#""segments": [{"from": [0, 0], "to": [1, 0], "material": {"type": "mirror", "from_front": {"reflectance": 1}, "from_back": {"reflectance": "-1/2"}}}]"#,
    ));
    assert!(
        e.contains("segments[0].material.from_back.reflectance: -1/2 is negative"),
        "{e}"
    );
    let e = err(&scene(r#""ambient": {"index": 0}"#));
    assert!(
        e.contains("ambient.index: refractive index 0 is not positive"),
        "{e}"
    );
    let e = err(&scene(
        r#""polygons": [{"name": "g", "vertices": [[0,0],[1,0],[0,1]], "material": {"type": "dielectric"}, "medium": {"index": 2, "absorption": -1}}]"#,
    ));
    assert!(e.contains("polygons[0].absorption: -1 is negative"), "{e}");
}

#[test]
fn dielectric_without_media_on_both_sides() {
    let e = err(&scene(
        r#""segments": [{"name": "lonely", "from": [0, 0], "to": [1, 0], "material": {"type": "dielectric"}}]"#,
    ));
    assert!(
        e.contains("dielectric segment \"lonely\" has medium \"ambient\" on both sides"),
        "{e}"
    );
}

#[test]
fn unbent_light_across_an_index_change() {
    let e = err(&scene(
        r#""polygons": [{"name": "g", "vertices": [[0,0],[1,0],[0,1]], "material": {"type": "virtual"}, "medium": {"index": 2}}]"#,
    ));
    assert!(
        e.contains("virtual segment \"g.0\" separates index 2 (front) from 1 (back)"),
        "{e}"
    );
    // The same with equal indices (different absorption) is fine.
    parse_scene(&scene(r#""polygons": [{"name": "g", "vertices": [[0,0],[1,0],[0,1]], "material": {"type": "virtual"}, "medium": {"index": 1, "absorption": 1}}]"#)).unwrap();
}

#[test]
fn emitters_and_observers_on_segments() {
    let seg = format!(
        r#""segments": [{{"name": "wall", "from": [0, 0], "to": [2, 0], "material": {MIRROR}}}]"#
    );
    let e = err(&scene(&format!(
        r#"{seg}, "emitters": [{{"type": "point", "position": [1, 0]}}]"#
    )));
    assert!(
        e.contains("emitters[0].position: (1, 0) lies on segment \"wall\""),
        "{e}"
    );
    let e = err(&scene(&format!(
        r#"{seg}, "observers": [{{"type": "point", "position": [2, 0], "definition": "fluence"}}]"#
    )));
    assert!(
        e.contains("observers[0].position: (2, 0) lies on segment \"wall\""),
        "{e}"
    );
    let e = err(&scene(&format!(
        r#"{seg}, "emitters": [{{"type": "collimated", "from": [1, -1], "to": [1, 1], "direction": [1, 0]}}]"#
    )));
    assert!(
        e.contains("emitters[0] (source segment (1, -1)–(1, 1))") && e.contains("\"wall\""),
        "{e}"
    );
    let e = err(&scene(
        r#""emitters": [{"type": "point", "position": [1, 1]}], "observers": [{"type": "point", "position": [1, 1], "definition": "fluence"}]"#,
    ));
    assert!(
        e.contains("observers[0].position: (1, 1) coincides with emitters[0]"),
        "{e}"
    );
}

#[test]
fn unclosed_media() {
    let body = |boundary: &str| {
        scene(&format!(
            r#""segments": [
                {{"name": "a", "from": [0, 0], "to": [1, 0], "material": {{"type": "dielectric"}}}},
                {{"name": "b", "from": [1, 0], "to": [0, 1], "material": {{"type": "dielectric"}}}},
                {{"name": "c", "from": [0, 1], "to": [0, 0], "material": {{"type": "dielectric"}}}},
                {{"name": "d", "from": [1, 0], "to": [2, 0], "material": {{"type": "black"}}}},
                {{"name": "e", "from": [5, 5], "to": [6, 5], "material": {{"type": "dielectric"}}}},
                {{"name": "f", "from": [6, 5], "to": [5, 6], "material": {{"type": "dielectric"}}}},
                {{"name": "g", "from": [5, 6], "to": [5, 5], "material": {{"type": "dielectric"}}}}
            ],
            "media": [{{"name": "glass", "index": 2, "boundary": {boundary}}}]"#
        ))
    };
    let e = err(&body(r#"["a", "b"]"#));
    assert!(
        e.contains("media[0].boundary: medium \"glass\" is not closed: 2 boundary segment(s)"),
        "{e}"
    );
    let e = err(&body(r#"["a", "b", "d"]"#));
    assert!(e.contains("1 of its boundary segments end at"), "{e}");
    let e = err(&body(r#"["a", "b", "c", "e", "f", "g"]"#));
    assert!(e.contains("more than one loop"), "{e}");
    let e = err(&body(r#"["a", "b", "x"]"#));
    assert!(
        e.contains("media[0].boundary[2]: no segment is named \"x\""),
        "{e}"
    );
    // Glass with e, f, g left as lone dielectrics is caught as "without media".
    let e = err(&body(r#"["a", "b", "c"]"#));
    assert!(e.contains("dielectric segment \"e\""), "{e}");
}

#[test]
fn overlapping_media() {
    // Two triangles sharing the vertex (1, 1) where one boundary passes from outside the
    // other to inside it: no segments cross, but the regions overlap.
    let e = err(&scene(
        r#""polygons": [
            {"name": "A", "vertices": [[0, 0], [2, 0], [2, 2], [0, 2]], "material": {"type": "dielectric"}, "medium": {"index": 2}},
            {"name": "B", "vertices": [[1, 1], [3, 1], [3, 3]], "material": {"type": "dielectric"}, "medium": {"index": 3}}
        ]"#,
    ));
    // B's edge from (1, 1) to (3, 1) crosses A's right edge: caught as a crossing.
    assert!(e.contains("polygons[0].vertices[1] (\"A.1\") and polygons[1].vertices[0] (\"B.0\") cross at (2, 1)"), "{e}");
    // A kite sharing part of the square's right edge.
    let e = err(&scene(
        r#""polygons": [
            {"name": "square", "vertices": [[0, 0], [2, 0], [2, 2], [0, 2]], "material": {"type": "dielectric"}, "medium": {"index": 2}},
            {"name": "kite", "vertices": [[2, 1], [1, 1], [2, 0]], "material": {"type": "dielectric"}, "medium": {"index": 3}}
        ]"#,
    ));
    // The kite's edge (2, 0)–(2, 1) lies along the square's right edge.
    assert!(e.contains("polygons[0].vertices[1] (\"square.1\") and polygons[1].vertices[2] (\"kite.2\") are collinear and overlap"), "{e}");
}

#[test]
fn media_overlap_detected_without_crossings() {
    // Square A, and triangle B with vertices (2,1) on A's right edge, (1,1) inside A and
    // (3,2) outside: B's edges (2,1)–(1,1) and (1,1)–(3,2)... the latter crosses A's edge, so
    // build B from two pieces meeting exactly at A's edge instead: B = (1,1), (2,1), (3,1),
    // (3,3) with the vertex (2,1) on A's edge; B's boundary passes from inside A to outside
    // through that vertex, and A's right edge is cut by B there (a T-junction).
    let e = err(&scene(
        r#""segments": [
            {"name": "a0", "from": [0, 0], "to": [2, 0], "material": {"type": "dielectric"}},
            {"name": "a1", "from": [2, 0], "to": [2, 1], "material": {"type": "dielectric"}},
            {"name": "a2", "from": [2, 1], "to": [2, 2], "material": {"type": "dielectric"}},
            {"name": "a3", "from": [2, 2], "to": [0, 2], "material": {"type": "dielectric"}},
            {"name": "a4", "from": [0, 2], "to": [0, 0], "material": {"type": "dielectric"}},
            {"name": "b0", "from": [1, 1], "to": [2, 1], "material": {"type": "dielectric"}},
            {"name": "b1", "from": [2, 1], "to": [3, 1], "material": {"type": "dielectric"}},
            {"name": "b2", "from": [3, 1], "to": [3, 3], "material": {"type": "dielectric"}},
            {"name": "b3", "from": [3, 3], "to": [1, 1], "material": {"type": "dielectric"}}
        ],
        "media": [
            {"name": "A", "index": 2, "boundary": ["a0", "a1", "a2", "a3", "a4"]},
            {"name": "B", "index": 3, "boundary": ["b0", "b1", "b2", "b3"]}
        ]"#,
    ));
    assert!(
        e.contains(
            "media[1]: media \"B\" and \"A\" overlap; media regions must be nested or disjoint"
        ),
        "{e}"
    );
}

#[test]
fn mixed_media_along_a_side() {
    // A mirror from inside the glass to outside it, cut by the glass boundary only at a
    // vertex of the glass: its sides face glass on one part, ambient on the other.
    let e = err(&scene(
        r#""segments": [
            {"name": "g0", "from": [0, 0], "to": [2, 0], "material": {"type": "dielectric"}},
            {"name": "g1", "from": [2, 0], "to": [2, 2], "material": {"type": "dielectric"}},
            {"name": "g2", "from": [2, 2], "to": [0, 0], "material": {"type": "dielectric"}},
            {"name": "rod", "from": [1, 0], "to": [3, 4], "material": {"type": "mirror", "reflectance": 1}}
        ],
        "media": [{"name": "glass", "index": 2, "boundary": ["g0", "g1", "g2"]}]"#,
    ));
    // The rod starts inside g0 (a T-junction) and leaves the glass through the vertex (2, 2)
    // without crossing any segment: inside the glass up to (2, 2), outside after.
    assert!(e.contains("segments[3]: the front side of segment \"rod\" faces medium \"glass\" near (3/2, 1) but \"ambient\" near (5/2, 3)"), "{e}");
    let e = err(&scene(
        r#""segments": [
            {"name": "g0", "from": [0, 0], "to": [2, 0], "material": {"type": "dielectric"}},
            {"name": "g1", "from": [2, 0], "to": [2, 2], "material": {"type": "dielectric"}},
            {"name": "g2", "from": [2, 2], "to": [0, 2], "material": {"type": "dielectric"}},
            {"name": "g3", "from": [0, 2], "to": [0, 0], "material": {"type": "dielectric"}},
            {"name": "rod", "from": [1, 1], "to": [3, 3], "material": {"type": "mirror", "reflectance": 1}}
        ],
        "media": [{"name": "glass", "index": 2, "boundary": ["g0", "g1", "g2", "g3"]}]"#,
    ));
    assert!(
        e.contains("segments[4]: the front side of segment \"rod\" faces medium \"glass\""),
        "{e}"
    );
}

#[test]
fn names_dimension_and_cameras() {
    let e = err(&scene(&format!(
        r#""segments": [{{"name": "m", "from": [0, 0], "to": [1, 0], "material": {MIRROR}}}, {{"name": "m", "from": [0, 1], "to": [1, 1], "material": {MIRROR}}}]"#
    )));
    assert!(
        e.contains("segments[1].name: the name \"m\" is already used by segments[0]"),
        "{e}"
    );
    let e = err(r#"{"dimension": 3}"#);
    assert!(e.contains("dimension: 3 is not 2"), "{e}");
    let e = err(&scene(
        r#""observers": [{"type": "camera", "position": [0, 0], "look": [1, 0], "pixels": 0, "tan_half_fov": 1}]"#,
    ));
    assert!(
        e.contains("observers[0].pixels: 0 is not in 1..=1048576"),
        "{e}"
    );
    let e = err(&scene(
        r#""observers": [{"type": "camera", "position": [0, 0], "look": [1, 0], "pixels": 8, "fov_deg": 200}]"#,
    ));
    assert!(e.contains("fov_deg: 200 is not in (0, 180)"), "{e}");
    let e = err(&scene(
        r#""observers": [{"type": "camera", "position": [0, 0], "look": [0, 0], "pixels": 8, "tan_half_fov": 1}]"#,
    ));
    assert!(
        e.contains("observers[0].look: (0, 0) is not a direction"),
        "{e}"
    );
    let e = err(&scene(
        r#""observers": [{"type": "point", "position": [0, 0]}]"#,
    ));
    assert!(
        e.contains("observers[0].normal: missing; a cosine observer needs a normal"),
        "{e}"
    );
    let e = err(&scene(
        r#""emitters": [{"type": "cone", "position": [0, 0], "from": [1, 0], "to": [2, 0]}]"#,
    ));
    assert!(
        e.contains("emitters[0].to: (2, 0) points the same way as \"from\""),
        "{e}"
    );
    let e = err(&scene(
        r#""emitters": [{"type": "collimated", "from": [0, 0], "to": [2, 0], "direction": [-1, 0]}]"#,
    ));
    assert!(
        e.contains("emitters[0].direction: (-1, 0) is parallel to the source segment"),
        "{e}"
    );
    let e = err(&scene(
        r#""emitters": [{"type": "point", "position": [0, 0], "energy": -1}]"#,
    ));
    assert!(e.contains("emitters[0].energy: -1 is negative"), "{e}");
    let e = err(&scene(r#""colour": "red""#));
    assert!(e.contains("unknown field `colour`"), "{e}");
}

fn coord() -> impl Strategy<Value = i64> {
    -4i64..=4
}

fn material() -> impl Strategy<Value = Material> {
    prop_oneof![
        (0i64..=4).prop_map(|r| Material::mirror(tprf::scalar::ratio(r, 4))),
        Just(Material::Dielectric),
        Just(Material::Black),
        Just(Material::Virtual),
        Just(Material::Boundary),
        (0i64..=2, 0i64..=2).prop_map(|(r, t)| Material::thin(
            tprf::scalar::ratio(r, 4),
            tprf::scalar::ratio(t, 4)
        )),
    ]
}

proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 256, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct("proptest-regressions/plane_scene.txt"))), ..proptest::prelude::ProptestConfig::default() })]

    /// Random small scenes (degenerate, crossing, overlapping, with media on random loops)
    /// never panic: they validate or give an error that names a field.
    #[test]
    fn no_input_panics(
        segs in prop::collection::vec((coord(), coord(), coord(), coord(), material()), 0..6),
        media in prop::collection::vec((prop::collection::vec(0usize..6, 0..5), 1i64..4), 0..3),
        points in prop::collection::vec((coord(), coord()), 0..3),
    ) {
        let mut spec = SceneSpec::new("random");
        for (i, (x0, y0, x1, y1, m)) in segs.iter().enumerate() {
            spec = spec.segment(SegmentSpec::new(&format!("s{i}"), Point::new_i(*x0, *y0), Point::new_i(*x1, *y1), m.clone()));
        }
        for (k, (ids, n)) in media.iter().enumerate() {
            spec = spec.medium(MediumSpec {
                name: format!("m{k}"),
                properties: MediumProperties::clear(tprf::scalar::ratio(*n, 1)),
                boundary: ids.iter().map(|i| format!("s{i}")).collect(),
            });
        }
        for (k, (x, y)) in points.iter().enumerate() {
            let p = Point::new(tprf::scalar::ratio(2 * x + 1, 2), tprf::scalar::ratio(2 * y + 1, 2));
            spec = if k % 2 == 0 {
                spec.emitter(Emitter::point("", p))
            } else {
                spec.observer(Observer::Point(PointObserver::fluence(&format!("o{k}"), p)))
            };
        }
        match spec.build() {
            Ok(s) => prop_assert!(s.segments().len() == segs.len()),
            Err(e) => prop_assert!(!e.to_string().is_empty()),
        }
    }

    /// Arbitrary text never panics the parser.
    #[test]
    fn arbitrary_text_never_panics(text in ".{0,200}") {
        let _ = parse_scene(&text);
        let _ = parse_scene(&format!(r#"{{"dimension": 2, "segments": [{text}]}}"#));
    }
}
