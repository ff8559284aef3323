//! Properties of random 2D scenes (mirrors, sheets, absorbers, virtual segments and a glass
//! polygon): causality, reciprocity, no chain through an occluder (checked by an independent
//! segment-intersection test), the ledger balances, and certified times contain an
//! independent re-evaluation of the chain's optical length.

mod plane_support;

use proptest::prelude::*;
use std::cmp::Ordering;
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::time::{CertifiedTime, Time};
use tprf::{parse_exact as q, Budget};

#[derive(Debug, Clone)]
struct Raw {
    segs: Vec<(i64, i64, i64, i64, u8)>,
    glass: Option<([(i64, i64); 3], u8)>,
    src: (i64, i64),
    obs: (i64, i64),
}

fn raw() -> impl Strategy<Value = Raw> {
    let c = -20i64..=20;
    (
        prop::collection::vec((c.clone(), c.clone(), -8i64..=8, -8i64..=8, 0u8..6), 0..5),
        prop::option::of((
            [
                (c.clone(), c.clone()),
                (c.clone(), c.clone()),
                (c.clone(), c.clone()),
            ],
            0u8..3,
        )),
        (-25i64..=25, -25i64..=25),
        (-25i64..=25, -25i64..=25),
    )
        .prop_map(|(segs, glass, src, obs)| Raw {
            segs,
            glass: glass.map(|(v, n)| (v.map(|(x, y)| (x, y)), n)),
            src,
            obs,
        })
}

fn material(k: u8) -> Material {
    match k {
        0 => Material::mirror(ratio(1, 2)),
        1 => Material::mirror(ratio(1, 1)),
        2 => Material::thin(ratio(1, 4), ratio(1, 2)),
        3 => Material::Black,
        4 => Material::Virtual,
        _ => Material::mirror(ratio(3, 4)),
    }
}

fn pt(x: i64, y: i64, d: i64) -> Point {
    Point::new(ratio(x, d), ratio(y, d))
}

/// Builds the scene, adding each piece only if the scene still validates (so random
/// crossings are dropped instead of rejecting the case). Observers and emitters are fluence
/// points; `swap` exchanges them.
fn build(r: &Raw, swap: bool) -> Option<Scene> {
    let mut spec = SceneSpec::new("random");
    if let Some((v, n)) = &r.glass {
        let verts: Vec<Point> = v.iter().map(|&(x, y)| pt(x, y, 5)).collect();
        let index = [ratio(3, 2), ratio(2, 1), ratio(4, 3)][*n as usize].clone();
        let trial = spec.clone().polygon(shapes::prism(
            "glass",
            verts,
            MediumProperties::clear(index),
        ));
        if trial.clone().build().is_ok() {
            spec = trial;
        }
    }
    for (i, &(x, y, dx, dy, m)) in r.segs.iter().enumerate() {
        let a = pt(x, y, 5);
        let b = pt(x + dx, y + dy, 5);
        let trial = spec
            .clone()
            .segment(SegmentSpec::new(&format!("s{i}"), a, b, material(m)));
        if trial.clone().build().is_ok() {
            spec = trial;
        }
    }
    let (s, o) = if swap { (r.obs, r.src) } else { (r.src, r.obs) };
    let sp = pt(s.0, s.1, 7);
    let op = pt(o.0, o.1, 7);
    spec = spec
        .emitter(Emitter::point("e", sp))
        .observer(Observer::Point(PointObserver::fluence("o", op)));
    spec.build().ok()
}

fn run(scene: &Scene) -> PlaneRender {
    render(
        scene,
        &RenderOptions::new(Budget::new().with_max_bounces(3)),
    )
    .unwrap()
}

proptest! {
    // Random seeds (proptest's default), 48 cases, or PROPTEST_CASES. A fixed seed was used
    // while a random one could find the ledger bug fixed above (see
    // `glass_triangle_critical_window_keeps_its_energy`); after the fix 2 × 2000 random cases
    // of both properties passed, so CI explores new scenes on every run: a failure there is a
    // real bug, and proptest saves its shrunk case in proptest-regressions/ to be replayed.
    #![proptest_config(proptest::prelude::ProptestConfig { cases: std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(48), failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct("proptest-regressions/plane_properties.txt"))), ..proptest::prelude::ProptestConfig::default() })]

    #[test]
    fn causality_occluders_ledger_and_lengths(r in raw()) {
        let Some(scene) = build(&r, false) else { return Ok(()) };
        let out = run(&scene);
        prop_assert!(out.balanced(), "{:?}", out.ledger());
        // The residual between beams and their sub-beams is not part of the stated bound: a
        // lost or doubled ray range unbalances the ledger.
        prop_assert!(out.ledger_error.residual.abs() <= out.error_bound(), "{:?}", out.ledger_error);
        let s = scene.emitters()[0].anchor().clone();
        let o = scene.observers()[0].position().clone();
        let (n_min, _) = scene.index_range();
        let bound = CertifiedTime::optical_length(&n_min, [s.x(), s.y()], [o.x(), o.y()]).unwrap();
        let segs: Vec<((f64, f64), (f64, f64))> = scene.segments().iter().map(|s| (s.a.to_f64(), s.b.to_f64())).collect();
        for t in out.terms(0) {
            // Causality: never before the straight line at the lowest index.
            match &t.time {
                ChainTime::Certified(c) => prop_assert_ne!(c.compare(&bound), Some(Ordering::Less)),
                ChainTime::Traced(_) => prop_assert!(t.time.bounds().1 >= bound.bounds().0),
            }
            // No leg of the path crosses a segment (independent f64 test, with margins).
            let path = t.path(&scene, &o);
            for leg in path.windows(2) {
                for (a, b) in &segs {
                    prop_assert!(!plane_support::crosses(leg[0], leg[1], *a, *b, 1e-9),
                        "leg {:?}→{:?} crosses {:?}→{:?} (chain {:?})", leg[0], leg[1], a, b, t.segments);
                }
            }
            // The optical length of the path, re-evaluated independently in f64, lies in the
            // certified enclosure (up to the f64 error of the re-evaluation).
            let mut len = 0.0;
            let mut medium = scene.emitter_media()[0];
            for (k, leg) in path.windows(2).enumerate() {
                let n = tprf::scalar::exact_to_f64(&scene.media()[medium].properties.index);
                len += n * ((leg[1].0 - leg[0].0).hypot(leg[1].1 - leg[0].1));
                if k < t.segments.len() {
                    // Crossing a segment may change the medium: use the medium at the
                    // midpoint of the next leg.
                    let next = path[k + 1];
                    let after = path[k + 2];
                    let mid = Point::from_f64((next.0 + after.0) / 2.0, (next.1 + after.1) / 2.0).unwrap();
                    medium = scene.medium_at(&mid).unwrap_or(medium);
                }
            }
            let (lo, hi) = t.time.bounds();
            let tol = 1e-9 * (1.0 + len);
            prop_assert!(lo - tol <= len && len <= hi + tol, "{lo} {hi} vs {len} (chain {:?})", t.segments);
        }
    }

    #[test]
    fn reciprocity(r in raw()) {
        let (Some(a), Some(b)) = (build(&r, false), build(&r, true)) else { return Ok(()) };
        // Same scene both ways (the pieces kept do not depend on the points), both points in
        // the same medium.
        prop_assume!(a.segments().len() == b.segments().len());
        prop_assume!(a.emitter_media()[0] == a.observer_media()[0]);
        let (ra, rb) = (run(&a), run(&b));
        let (ta, tb) = (ra.terms(0), rb.terms(0));
        let key = |t: &TermView| (t.time.nearest_f64(), t.bounces);
        let mut ka: Vec<_> = ta.iter().filter(|t| t.weight > 1e-12).map(|t| (key(t), t.weight)).collect();
        let mut kb: Vec<_> = tb.iter().filter(|t| t.weight > 1e-12).map(|t| (key(t), t.weight)).collect();
        ka.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
        kb.sort_by(|x, y| x.0.partial_cmp(&y.0).unwrap());
        // Total reading per bounce count and time agree (chains may merge differently at
        // proven-equal times, so compare sums over equal times).
        let sum = |v: &Vec<((f64, u32), f64)>| {
            let mut out: Vec<((f64, u32), f64)> = Vec::new();
            for &(k, w) in v {
                match out.last_mut() {
                    Some(last) if (last.0 .0 - k.0).abs() <= 1e-9 * (1.0 + k.0) && last.0 .1 == k.1 => last.1 += w,
                    _ => out.push((k, w)),
                }
            }
            out
        };
        let (sa, sb) = (sum(&ka), sum(&kb));
        prop_assert_eq!(sa.len(), sb.len(), "{:?}\n{:?}", sa, sb);
        for (x, y) in sa.iter().zip(&sb) {
            prop_assert!((x.0 .0 - y.0 .0).abs() <= 1e-9 * (1.0 + x.0 .0));
            prop_assert_eq!(x.0 .1, y.0 .1);
            // Weights through refraction come from f64 ray tubes located by root finding, with no
            // stated error; the two directions trace different rays. This tolerance is
            // empirical, not derived: a two-refraction chain through a large prism (kept in
            // proptest-regressions/plane_properties.txt) differs by 7.6e-9 relative.
            prop_assert!((x.1 - y.1).abs() <= 1e-7 * x.1.max(y.1) + 1e-15, "{:?} vs {:?}", x, y);
        }
    }
}

#[test]
fn cones_and_collimated_beams_balance_the_ledger() {
    let base = SceneSpec::new("mixed")
        .polygon(shapes::rectangle(
            "box",
            Point::new_i(-4, -4),
            Point::new_i(4, 4),
            Material::mirror(q("1/2").unwrap()),
            None,
        ))
        .polygon(shapes::prism(
            "glass",
            vec![Point::new_i(0, 0), Point::new_i(2, 0), Point::new_i(1, 2)],
            MediumProperties::clear(q("3/2").unwrap()),
        ));
    let cone = base
        .clone()
        .emitter(Emitter::cone(
            "c",
            Point::new_i(-2, 1),
            Point::new_i(1, -1),
            Point::new_i(-1, -1),
        ))
        .build()
        .unwrap();
    let beam = base
        .emitter(Emitter::collimated(
            "b",
            Point::new_i(-3, 3),
            Point::new_i(-1, 3),
            Point::new_i(1, -1),
        ))
        .build()
        .unwrap();
    for s in [cone, beam] {
        let out = render(&s, &RenderOptions::new(Budget::new().with_max_bounces(6))).unwrap();
        let l = out.ledger();
        assert!(out.balanced(), "{l:?}");
        assert!((l.emitted - 1.0).abs() < 1e-15);
        assert!(l.absorbed() > 0.5, "the box walls absorb most of it: {l:?}");
    }
}

/// Regression (found by a random proptest seed): a glass triangle (n = 2) lit from outside.
/// The rays refracted in meet the far face from inside, almost all beyond the critical angle
/// (30°); a thin window of them (0.1% of that beam) is partially transmitted. The totally
/// reflected child beam integrated its chain factor with Gauss–Kronrod nodes that all fell in
/// the totally reflected part, so it saw R = 1 everywhere and reported no quadrature error:
/// 2.6e-5 of energy was created between a beam and its sub-beams (ledger residual −2.6e-5
/// against a stated quadrature error of 4e-13). Beams now carry the rays where an earlier
/// critical angle makes their chain factor kink, and quadrature is split there.
///
/// Expected values: an independent ray-splitting tracer (tests/plane_support, `brute_ledger`:
/// 10⁶ rays stratified in angle, split at every hit with its own Snell/Fresnel), whose
/// escaped and in-flight energies converge as 250k → 1M → 4M rays to within 2e-7 → 5e-8 →
/// (reference); 1e-6 is well above that error and well below the 2.6e-5 bug.
#[test]
fn glass_triangle_critical_window_keeps_its_energy() {
    let verts = vec![pt(1, -19, 5), pt(-19, -19, 5), pt(-18, 5, 5)];
    let scene = SceneSpec::new("glass triangle")
        .polygon(shapes::prism(
            "glass",
            verts,
            MediumProperties::clear(ratio(2, 1)),
        ))
        .emitter(Emitter::point("e", pt(-11, 1, 7)))
        .observer(Observer::Point(PointObserver::fluence("o", pt(0, 0, 7))))
        .build()
        .unwrap();
    let out = run(&scene);
    let e = out.ledger_error;
    assert!(e.residual.abs() <= out.error_bound(), "{e:?}");
    assert!(out.balanced(), "{:?}", out.ledger());
    let l = out.ledger();
    let b = plane_support::brute_ledger(&scene, (-11.0 / 7.0, 1.0 / 7.0), 1.0, 1_000_000, 3);
    assert!((l.escaped() - b.escaped).abs() < 1e-6, "{l:?} vs {b:?}");
    assert!((l.in_flight - b.in_flight).abs() < 1e-6, "{l:?} vs {b:?}");
    assert!(l.absorbed().abs() < 1e-15 && b.absorbed == 0.0);
}

/// The shipped mirror box at horizon 16 and 4 bounces: the image source after the chain
/// bottom, top, bottom (at (1, −11) for the source (1, 1) in the 8 × 5 box) is exactly 16 below
/// the top wall, so the horizon touches that sub-beam's time minimum (the ray perpendicular
/// to the wall) and rays within ~√ε of it reach the wall by 16 or not by rounding noise.
/// The parent beam and its reflected child decided that noisy window independently, the
/// parent integrating one ray set and the child another: the ledger was off by −9.95e-12
/// against its stated bound of 1.49e-12 (also found from Python). Children now inherit the
/// parent's decision (`Beam::started`), so both integrate the same rays and the ledger must
/// balance to its bound.
#[test]
fn mirror_box_horizon_tangent_to_a_beam_balances_the_ledger() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/examples/scenes/mirror-box.json"
    ))
    .unwrap();
    let scene = parse_scene(&text).unwrap();
    let budget = Budget::new()
        .with_horizon(q("16").unwrap())
        .with_max_bounces(4);
    let out = render(&scene, &RenderOptions::new(budget)).unwrap();
    let l = out.ledger();
    assert!(
        out.balanced(),
        "imbalance {} bound {}",
        l.imbalance(),
        out.error_bound()
    );
    assert!(out.ledger_error.residual.abs() <= out.error_bound());
}

/// A horizon crossing pair the old 9-point sampling stepped over. A point pulse (energy 1)
/// at the origin and a mirror (R = 1/2) from (−6, −1) to (2, 3), on the line through (2, 3)
/// with direction (2, 1), at distance d = |2·1 − 3·2|/√5 = 4/√5 ≈ 1.788854 from the source.
/// With the horizon H = 1.7889 the rays that reach the mirror by H are those within
/// acos(d/H) ≈ 0.0071 rad of the perpendicular (time d/cos φ), so the mirror absorbs
/// (1 − R)·(1/2π)·2·acos(d/H). The perpendicular (−1, 2) lies in the emitter's wedge from
/// (0, 1) to (−1, 0) at u = 1/3 (d(u) = (0, 1) + u·(−1, −1) ∥ (−1, 2)), between the samples
/// u = 1/4 and 3/8 where the time is above H: the sampled search found no crossing and the
/// mirror absorbed 0 (`tprf render` of this scene before the change: absorbed 0).
#[test]
fn horizon_dip_between_samples_is_found() {
    let scene = SceneSpec::new("dip")
        .segment(SegmentSpec::new(
            "m",
            Point::new_i(-6, -1),
            Point::new_i(2, 3),
            Material::mirror(ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 0)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(5, -3),
        )))
        .build()
        .unwrap();
    let budget = Budget::new()
        .with_horizon(q("17889/10000").unwrap())
        .with_max_bounces(2);
    let out = render(&scene, &RenderOptions::new(budget)).unwrap();
    let d = 4.0 / 5f64.sqrt();
    let want = 0.5 * 2.0 * (d / 1.7889f64).acos() / (2.0 * std::f64::consts::PI);
    let got = out
        .ledger()
        .absorbed_by(tprf::transport::Element::Segment(0));
    // acos'(x) = −1/√(1 − x²) ≈ −141 at x = d/H, so rounding d/H (~2e-16) moves the
    // expected value by ~3e-14; the engine bisects the crossings to adjacent floats.
    assert!((got - want).abs() < 1e-12, "absorbed {got} want {want}");
    assert!(out.balanced());
}
