//! Reduction to 1D: a 2D scene of long parallel segments, hit at normal incidence by a
//! collimated beam, reproduces the 1D engine's times, bounce counts and Fresnel weights
//! exactly on the same stack.

use num_traits::Zero;
use tprf::line::{
    self, Emitter as Emitter1, Interface, Medium as Medium1, Observer as Observer1, WorldSpec,
};
use tprf::plane::*;
use tprf::time::Time;
use tprf::{parse_exact as q, Budget, Exact};

fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}

/// The stack, along x in 1D and along −y in 2D:
/// - 0: ambient (n = 1) | glass n = 3/2 (Fresnel, R = 1/25);
/// - 1: 3/2 | 2 (Fresnel, R = 1/49);
/// - 2: a partial sheet inside n = 2 (R = 1/4, T = 1/2);
/// - 5/2: 2 | ambient (Fresnel, R = 1/9).
///
/// The pulse starts at x = −1 going right; observers at x = −1/2 (both directions) and at
/// x = 3/2 (right-going light).
fn world_1d() -> line::World {
    WorldSpec::new("stack")
        .interface(Interface::boundary(q("-2").unwrap()))
        .interface(Interface::fresnel(q("0").unwrap()))
        .interface(Interface::fresnel(q("1").unwrap()))
        .interface(Interface::partial(
            q("2").unwrap(),
            q("1/4").unwrap(),
            q("1/2").unwrap(),
        ))
        .interface(Interface::fresnel(q("5/2").unwrap()))
        .medium(Medium1::vacuum())
        .medium(Medium1::with_index(q("3/2").unwrap()))
        .medium(Medium1::with_index(q("2").unwrap()))
        .medium(Medium1::with_index(q("2").unwrap()))
        .emitter(Emitter1::new(
            q("-1").unwrap(),
            Exact::zero(),
            q("1").unwrap(),
        ))
        .observer(Observer1::new(
            "up",
            q("-1/2").unwrap(),
            Exact::zero(),
            q("1").unwrap(),
        ))
        .observer(Observer1::new(
            "down",
            q("-1/2").unwrap(),
            q("1").unwrap(),
            Exact::zero(),
        ))
        .observer(Observer1::new(
            "inside",
            q("3/2").unwrap(),
            q("1").unwrap(),
            Exact::zero(),
        ))
        .build()
        .unwrap()
}

fn scene_2d() -> Scene {
    let l = "1000";
    let nl = "-1000";
    let seg = |name: &str, a: Point, b: Point, m: Material| SegmentSpec::new(name, a, b, m);
    SceneSpec::new("stack in 2D")
        .segment(seg("top", p(nl, "0"), p(l, "0"), Material::Dielectric))
        .segment(seg("mid", p(nl, "-1"), p(l, "-1"), Material::Dielectric))
        .segment(seg(
            "sheet",
            p(nl, "-2"),
            p(l, "-2"),
            Material::thin(q("1/4").unwrap(), q("1/2").unwrap()),
        ))
        .segment(seg(
            "bottom",
            p(nl, "-5/2"),
            p(l, "-5/2"),
            Material::Dielectric,
        ))
        .segment(seg("l1", p(nl, "-1"), p(nl, "0"), Material::Black))
        .segment(seg("r1", p(l, "0"), p(l, "-1"), Material::Black))
        .segment(seg("l2", p(nl, "-5/2"), p(nl, "-1"), Material::Black))
        .segment(seg("r2", p(l, "-1"), p(l, "-5/2"), Material::Black))
        .medium(MediumSpec {
            name: "glass".into(),
            properties: MediumProperties::clear(q("3/2").unwrap()),
            boundary: vec!["top".into(), "r1".into(), "mid".into(), "l1".into()],
        })
        .medium(MediumSpec {
            name: "dense".into(),
            properties: MediumProperties::clear(q("2").unwrap()),
            boundary: vec!["mid".into(), "r2".into(), "bottom".into(), "l2".into()],
        })
        // Energy 2 over a source 2 wide: 1 per unit length across the beam.
        .emitter(
            Emitter::collimated("beam", p("-1", "1"), p("1", "1"), p("0", "-1"))
                .with_energy(q("2").unwrap()),
        )
        .observer(Observer::Point(PointObserver::cosine(
            "up",
            p("0", "1/2"),
            p("0", "-1"),
        )))
        .observer(Observer::Point(PointObserver::cosine(
            "down",
            p("1/2", "1/2"),
            p("0", "1"),
        )))
        .observer(Observer::Point(PointObserver::cosine(
            "inside",
            p("0", "-3/2"),
            p("0", "1"),
        )))
        .build()
        .unwrap()
}

#[test]
fn parallel_segments_at_normal_incidence_reproduce_the_1d_engine() {
    let h = q("20").unwrap();
    let budget = Budget::new().with_horizon(h.clone()).with_max_bounces(9);
    let r1 = line::render::<Exact>(&world_1d(), &budget).unwrap();
    let r2 = render(&scene_2d(), &RenderOptions::new(budget)).unwrap();
    let mut compared = 0;
    for k in 0..3 {
        let one: Vec<(Exact, u32, Exact)> = r1.tprfs[k]
            .terms
            .terms()
            .iter()
            .map(|t| (t.time.clone(), t.bounces, t.weight.clone()))
            .collect();
        let mut two: Vec<(Exact, u32, Exact)> = r2
            .terms(k)
            .iter()
            .map(|t| {
                (
                    t.time
                        .as_rational()
                        .expect("normal incidence: rational times"),
                    t.bounces,
                    t.weight_exact
                        .clone()
                        .expect("normal incidence: rational weights"),
                )
            })
            .collect();
        two.sort();
        let mut one = one;
        one.sort();
        assert!(!one.is_empty());
        assert_eq!(one, two, "observer {k}");
        // The f64 weights are the correctly rounded exact ones (up to a few ulps).
        for t in r2.terms(k) {
            let e = tprf::scalar::exact_to_f64(t.weight_exact.as_ref().unwrap());
            assert!((t.weight - e).abs() <= 1e-15 * e.abs());
        }
        compared += one.len();
    }
    assert!(compared >= 20, "{compared} terms compared");
    // The same energy went the same ways (the 2D beam carries Φ = 2, the 1D pulse 1).
    let l1 = r1.ledger.to_f64();
    let l2 = r2.ledger();
    assert!(
        (l1.absorbed() - l2.absorbed() / 2.0).abs() < 1e-12,
        "{} {}",
        l1.absorbed(),
        l2.absorbed()
    );
    assert!(
        (l1.in_flight - l2.in_flight / 2.0).abs() < 1e-12,
        "{} {}",
        l1.in_flight,
        l2.in_flight
    );
    assert!(r2.balanced());
}
