#[path = "../tests/plane_support/mod.rs"]
mod plane_support;
use tprf::plane::*;
use tprf::scalar::ratio;
fn pt(x: i64, y: i64, d: i64) -> Point {
    Point::new(ratio(x, d), ratio(y, d))
}
fn main() {
    for swap in [false, true] {
        let (s, o) = if swap {
            ((-12, 0), (20, -4))
        } else {
            ((20, -4), (-12, 0))
        };
        let sc = SceneSpec::new("r")
            .polygon(shapes::prism(
                "glass",
                vec![pt(-4, 0, 5), pt(5, 3, 5), pt(-5, -4, 5)],
                MediumProperties::clear(ratio(3, 2)),
            ))
            .emitter(Emitter::point("e", pt(s.0, s.1, 7)))
            .observer(Observer::Point(PointObserver::fluence(
                "o",
                pt(o.0, o.1, 7),
            )))
            .build()
            .unwrap();
        let src = (s.0 as f64 / 7.0, s.1 as f64 / 7.0);
        let q = (o.0 as f64 / 7.0, o.1 as f64 / 7.0);
        for n in [(1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)] {
            let det = plane_support::Detector { c: q, n, eps: 5e-3 };
            let c = plane_support::brute_force(&sc, src, 1.0, 1_000_000, det, 3);
            println!("swap {swap} n {n:?}: {:?}", c.reading);
        }
    }
}
