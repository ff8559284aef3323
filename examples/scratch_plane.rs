use tprf::plane::*;
use tprf::time::Time;
use tprf::{parse_exact as q, Budget};
fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}
fn main() {
    let s = SceneSpec::new("slab over mirror")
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
        .unwrap();
    let out = render(&s, &RenderOptions::new(Budget::new().with_max_bounces(5))).unwrap();
    for t in &out.responses[0].terms {
        println!(
            "{:?} {} {} {:?} {:?} und {}",
            t.time.bounds(),
            t.weight,
            t.bounces,
            t.segments,
            t.time.exact_text(),
            t.undecided
        );
    }
    println!("{:?}\n{:?}", out.stats, out.ledger);
}
