use tprf::plane::*;
use tprf::{parse_exact as q, Budget};
fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}
fn main() {
    for b in [20u32] {
        let scene = SceneSpec::new("box")
            .polygon(shapes::rectangle(
                "box",
                p("0", "0"),
                p("4", "3"),
                Material::mirror(q("3/4").unwrap()),
                None,
            ))
            .emitter(Emitter::point("e", p("1", "1")))
            .observer(Observer::Point(PointObserver::fluence("o", p("3", "2"))))
            .build()
            .unwrap();
        let t = std::time::Instant::now();
        let out = render(
            &scene,
            &RenderOptions::new(Budget::new().with_max_bounces(b)),
        )
        .unwrap();
        println!(
            "b={b} {:?} stats {:?} in_flight {} expected {} abs {:?} resid {} t={:?} terms {}",
            out.stop.reason,
            out.stats,
            out.ledger.in_flight,
            0.75f64.powi(b as i32 + 1),
            out.ledger.absorbed_by_segment,
            out.ledger.residual,
            t.elapsed(),
            out.responses[0].terms.len()
        );
    }
}
