use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::time::Time;
use tprf::Budget;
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
        let out = render(
            &sc,
            &RenderOptions::new(Budget::new().with_max_bounces(3)).with_tree(1000),
        )
        .unwrap();
        println!("swap {swap}");
        for t in &out.responses[0].terms {
            println!(
                "  {:?} {:.12e} {} {:?} edge {} und {}",
                t.time.bounds(),
                t.weight,
                t.bounces,
                t.segments,
                t.edge,
                t.undecided
            );
        }
        println!("  {:?}", out.stats);
        for l in &out.tree.as_ref().unwrap().legs {
            println!(
                "    leg beam {} parent {:?} chain {:?} hit {:?} u [{:.15}, {:.15}] E {:.3e}",
                l.beam, l.parent, l.chain, l.hit, l.lo, l.hi, l.energy
            );
        }
    }
}
