//! Spreading: every chain's weight matches a brute-force count of rays from the source
//! through a small detector (a test-only estimator, tests/plane_support), converging at the
//! expected rate: with m rays stratified in angle, a detector crossed by N rays is off by at
//! most about one ray, so the relative error is O(1/N) = O(1/m).

mod plane_support;

use plane_support::{brute_force, Detector};
use tprf::plane::*;
use tprf::{parse_exact as q, Budget};

fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}

/// A point source above a glass slab (n = 3/2) over a mirror: chains off the slab's top
/// face, through the slab and back from the mirror (refraction in and out twice), and
/// internal reflections, all read by a cosine meter facing down.
fn scene() -> Scene {
    SceneSpec::new("slab over mirror")
        .polygon(shapes::slab(
            "glass",
            p("-50", "0"),
            p("50", "0"),
            p("0", "-1"),
            MediumProperties::clear(q("3/2").unwrap()),
        ))
        .segment(SegmentSpec::new(
            "mirror",
            p("50", "-3"),
            p("-50", "-3"),
            Material::mirror(q("9/10").unwrap()),
        ))
        .emitter(Emitter::point("e", p("0", "2")))
        .observer(Observer::Point(PointObserver::cosine(
            "o",
            p("3/2", "1/2"),
            p("0", "-1"),
        )))
        .build()
        .unwrap()
}

#[test]
fn chain_weights_match_a_brute_force_ray_count() {
    let s = scene();
    let out = render(&s, &RenderOptions::new(Budget::new().with_max_bounces(5))).unwrap();
    let terms = out.terms(0);
    assert!(terms.len() >= 4);
    let det = Detector {
        c: (1.5, 0.5),
        n: (0.0, -1.0),
        eps: 5e-3,
    };
    let mut rays_per_chain: Vec<Vec<f64>> = Vec::new();
    for m in [600_000usize, 2_400_000] {
        let counts = brute_force(&s, (0.0, 2.0), 1.0, m, det, 5);
        let mut ns = Vec::new();
        for t in terms.iter().filter(|t| t.weight > 1e-4) {
            let est = counts.reading.get(&t.segments).copied().unwrap_or(0.0);
            let n = *counts.rays.get(&t.segments).unwrap_or(&0) as f64;
            assert!(n >= 30.0, "chain {:?}: only {n} rays", t.segments);
            let rel = (est - t.weight).abs() / t.weight;
            // About one ray of discretisation, plus the detector's finite size (its ends see
            // the spreading differ by O(eps/L) ≈ 10⁻³).
            assert!(
                rel < 2.0 / n + 2e-3,
                "chain {:?}: brute force {est} vs {} ({n} rays, rel {rel})",
                t.segments,
                t.weight
            );
            ns.push(n);
        }
        rays_per_chain.push(ns);
    }
    // The rays through the detector grow linearly with m, so the discretisation bound 2/N
    // shrinks as 1/m: four times the rays, four times the count.
    for (a, b) in rays_per_chain[0].iter().zip(&rays_per_chain[1]) {
        assert!((b / a - 4.0).abs() < 0.2, "{a} → {b}");
    }
    assert!(rays_per_chain[0].len() >= 3);
}

#[test]
fn corner_reflector_brute_force_sees_one_double_chain() {
    let s = SceneSpec::new("corner")
        .segment(SegmentSpec::new(
            "wall",
            p("0", "10"),
            p("0", "0"),
            Material::mirror(q("1/2").unwrap()),
        ))
        .segment(SegmentSpec::new(
            "floor",
            p("0", "0"),
            p("10", "0"),
            Material::mirror(q("1/2").unwrap()),
        ))
        .emitter(Emitter::point("e", p("1", "2")))
        .observer(Observer::Point(PointObserver::cosine(
            "o",
            p("3", "1"),
            p("-1", "-1"),
        )))
        .build()
        .unwrap();
    let out = render(&s, &RenderOptions::new(Budget::new().with_max_bounces(3))).unwrap();
    let det = Detector {
        c: (3.0, 1.0),
        n: (-1.0, -1.0),
        eps: 2e-3,
    };
    let counts = brute_force(&s, (1.0, 2.0), 1.0, 2_000_000, det, 3);
    // The brute force finds exactly the chains the engine finds (those the meter can see).
    let mut seen: Vec<Vec<usize>> = counts.reading.keys().cloned().collect();
    seen.sort();
    let mut found: Vec<Vec<usize>> = out.terms(0).iter().map(|t| t.segments.clone()).collect();
    found.sort();
    assert_eq!(seen, found);
    for t in out.terms(0) {
        let est = counts.reading[&t.segments];
        let n = counts.rays[&t.segments] as f64;
        assert!(
            (est - t.weight).abs() / t.weight < 2.0 / n + 1e-3,
            "{:?}: {est} vs {}",
            t.segments,
            t.weight
        );
    }
}
