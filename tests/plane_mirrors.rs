//! Hand-derived mirror worlds: exact times and weights by the image method (REFERENCE §5, §8),
//! the corner-reflector pitfall (REFERENCE §12), the ledger, budgets and stop reasons.

use std::f64::consts::PI;
use tprf::plane::*;
use tprf::time::{CertifiedTime, Time};
use tprf::transport::Element;
use tprf::{parse_exact as q, Budget, StopReason};

fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}

fn exact_length(a: &Point, b: &Point) -> CertifiedTime {
    CertifiedTime::optical_length(&q("1").unwrap(), [a.x(), a.y()], [b.x(), b.y()]).unwrap()
}

fn run(scene: &Scene, budget: Budget) -> PlaneRender {
    render(scene, &RenderOptions::new(budget)).unwrap()
}

/// Two mirrors y = ±1 (R = 1/2, long), a point source at the origin, a fluence observer at
/// (3, 1/2). The images of the source are (0, 2k) with reflectance R^|k|; each chain arrives
/// at |(0, 2k) − Q| with weight I·R^|k|/|(0, 2k) − Q| (flatland: I = Φ/2π, 1/r falloff).
#[test]
fn two_parallel_mirrors_follow_the_image_method() {
    let r = q("1/2").unwrap();
    let scene = SceneSpec::new("two mirrors")
        .segment(SegmentSpec::new(
            "top",
            p("-1000", "1"),
            p("1000", "1"),
            Material::mirror(r.clone()),
        ))
        .segment(SegmentSpec::new(
            "bottom",
            p("1000", "-1"),
            p("-1000", "-1"),
            Material::mirror(r),
        ))
        .emitter(Emitter::point("e", p("0", "0")))
        .observer(Observer::Point(PointObserver::fluence("o", p("3", "1/2"))))
        .build()
        .unwrap();
    let out = run(&scene, Budget::new().with_max_bounces(4));
    let terms = out.terms(0);
    assert_eq!(terms.len(), 9, "images k = −4..4");
    let qo = p("3", "1/2");
    let i = 1.0 / (2.0 * PI);
    let mut expected: Vec<(CertifiedTime, f64, u32)> = (-4i64..=4)
        .map(|k| {
            let img = Point::new_i(0, 2 * k);
            let t = exact_length(&img, &qo);
            let w = i * 0.5f64.powi(k.unsigned_abs() as i32) / t.nearest_f64();
            (t, w, k.unsigned_abs() as u32)
        })
        .collect();
    expected.sort_by(|a, b| a.0.nearest_f64().total_cmp(&b.0.nearest_f64()));
    for (term, (t, w, b)) in terms.iter().zip(&expected) {
        assert_eq!(term.time.certified(), Some(t), "times are exact radicals");
        assert!(
            (term.weight - w).abs() <= 1e-14 * w,
            "{} vs {w}",
            term.weight
        );
        assert_eq!(term.bounces, *b);
        assert_eq!(term.chains, 1);
    }
    // The first term is the direct light: (1/2)·√37.
    assert_eq!(terms[0].time.exact_text().as_deref(), Some("1/2*sqrt(37)"));
    // The ledger balances to its stated error; the bounce limit holds energy in flight.
    let l = out.ledger();
    assert!(out.balanced(), "{l:?}");
    assert_eq!(out.render.stop.reason, StopReason::BounceLimit);
    assert!(l.in_flight > 0.0);
    // Each mirror absorbs (1 − R) of what reaches it: equal by symmetry.
    assert!(
        (l.absorbed_by(Element::Segment(0)) - l.absorbed_by(Element::Segment(1))).abs() < 1e-12
    );
}

/// A symmetric observer: the two images (0, ±2k) are at equal distances and their chains merge
/// into one term (proven equal times).
#[test]
fn symmetric_chains_merge() {
    let r = q("1/2").unwrap();
    let scene = SceneSpec::new("two mirrors, symmetric")
        .segment(SegmentSpec::new(
            "top",
            p("-1000", "1"),
            p("1000", "1"),
            Material::mirror(r.clone()),
        ))
        .segment(SegmentSpec::new(
            "bottom",
            p("1000", "-1"),
            p("-1000", "-1"),
            Material::mirror(r),
        ))
        .emitter(Emitter::point("e", p("0", "0")))
        .observer(Observer::Point(PointObserver::fluence("o", p("3", "0"))))
        .build()
        .unwrap();
    let out = run(&scene, Budget::new().with_max_bounces(3));
    let terms = out.terms(0);
    // Direct at 3, then pairs (0, ±2k) merged: 4 terms, the last three with 2 chains each.
    assert_eq!(terms.len(), 4);
    assert_eq!(terms[0].time.exact_text().as_deref(), Some("3"));
    assert_eq!(terms[2].time.exact_text().as_deref(), Some("5"));
    for t in &terms[1..] {
        assert_eq!(t.chains, 2);
    }
    let i = 1.0 / (2.0 * PI);
    assert!((terms[2].weight - 2.0 * i * 0.25 / 5.0).abs() < 1e-15);
}

/// A corner reflector: mirrors along the positive x and y axes (R = 1/2), source (1, 2),
/// observer (3, 1). Images: (−1, 2) (√17), (1, −2) (√13), and the double image (−1, −2) at
/// distance 5, which both reflection orders share but only one realises. A naive image
/// method counts it twice; the beam tracer must find exactly one chain, weight I·R²/5.
#[test]
fn corner_reflector_counts_the_double_image_once() {
    let r = q("1/2").unwrap();
    let scene = SceneSpec::new("corner")
        .segment(SegmentSpec::new(
            "wall",
            p("0", "10"),
            p("0", "0"),
            Material::mirror(r.clone()),
        ))
        .segment(SegmentSpec::new(
            "floor",
            p("0", "0"),
            p("10", "0"),
            Material::mirror(r),
        ))
        .emitter(Emitter::point("e", p("1", "2")))
        .observer(Observer::Point(PointObserver::fluence("o", p("3", "1"))))
        .build()
        .unwrap();
    let out = run(&scene, Budget::new().with_max_bounces(4));
    let terms = out.terms(0);
    let texts: Vec<String> = terms.iter().map(|t| t.time.exact_text().unwrap()).collect();
    assert_eq!(texts, ["sqrt(5)", "sqrt(13)", "sqrt(17)", "5"]);
    let i = 1.0 / (2.0 * PI);
    let last = &terms[3];
    assert_eq!(last.chains, 1, "only one reflection order is a real path");
    assert_eq!(last.bounces, 2);
    assert!(
        (last.weight - i * 0.25 / 5.0).abs() < 1e-15,
        "{}",
        last.weight
    );
    // Which order: the unfolded line from (−1, −2) to (3, 1) crosses y = 0 at x = 5/3 > 0
    // (on the floor) and x = 0 at y = −5/4 (off the wall): the light meets the wall first,
    // then the floor, reaching the observer from below.
    assert_eq!(last.segments, [0, 1]);
    assert!(out.balanced());
}

/// A closed mirror box of R = 1: nothing is absorbed, nothing escapes; at the bounce limit
/// all the energy is in flight; with R < 1 it decays.
#[test]
fn closed_box_ledger() {
    for (r, bounces) in [("1", 6u32), ("3/4", 16)] {
        let scene = SceneSpec::new("box")
            .polygon(shapes::rectangle(
                "box",
                p("0", "0"),
                p("4", "3"),
                Material::mirror(q(r).unwrap()),
                None,
            ))
            .emitter(Emitter::point("e", p("1", "1")))
            .observer(Observer::Point(PointObserver::fluence("o", p("3", "2"))))
            .build()
            .unwrap();
        let out = run(&scene, Budget::new().with_max_bounces(bounces));
        let l = out.ledger();
        assert!(out.balanced(), "{l:?}");
        assert_eq!(l.escaped(), 0.0);
        if r == "1" {
            assert!((l.in_flight - 1.0).abs() < 1e-12);
            assert!(l.absorbed().abs() < 1e-12);
        } else {
            // After 16 bounces at R = 3/4, (3/4)^17 ≈ 0.0075 is still in flight.
            assert!(
                (l.in_flight - 0.75f64.powi(17)).abs() < 1e-12,
                "{}",
                l.in_flight
            );
        }
        assert_eq!(out.render.stop.reason, StopReason::BounceLimit);
    }
}

/// Budgets: the horizon keeps every term up to it and says so; the energy threshold and term
/// limit stop between levels; an open world with nothing left is exhausted.
#[test]
fn budgets_and_stop_reasons() {
    let scene = SceneSpec::new("box")
        .polygon(shapes::rectangle(
            "box",
            p("0", "0"),
            p("4", "3"),
            Material::mirror(q("1/2").unwrap()),
            None,
        ))
        .emitter(Emitter::point("e", p("1", "1")))
        .observer(Observer::Point(PointObserver::fluence("o", p("3", "2"))))
        .build()
        .unwrap();
    let h = q("12").unwrap();
    let out = run(
        &scene,
        Budget::new().with_horizon(h.clone()).with_max_bounces(100),
    );
    assert_eq!(out.render.stop.reason, StopReason::Horizon);
    assert_eq!(out.render.stop.complete_until, Some(h.clone()));
    let terms = out.terms(0);
    assert!(terms
        .iter()
        .all(|t| t.time.compare_rational(&h) != Some(std::cmp::Ordering::Greater)));
    let l = out.ledger();
    assert!(out.balanced(), "{l:?}");
    assert!(l.in_flight > 0.0);
    // Every term of the horizon-12 train is in the horizon-24 train.
    let longer = run(
        &scene,
        Budget::new()
            .with_horizon(q("24").unwrap())
            .with_max_bounces(100),
    );
    let lt = longer.terms(0);
    for t in terms {
        assert!(lt.iter().any(|u| u.time == t.time
            && (u.weight - t.weight).abs() < 1e-15
            && u.bounces == t.bounces));
    }
    let out = run(
        &scene,
        Budget::new().with_energy_threshold(q("1/100").unwrap()),
    );
    assert_eq!(out.render.stop.reason, StopReason::EnergyThreshold);
    assert!(out.ledger().in_flight <= 0.01 + 1e-12);
    let out = run(&scene, Budget::new().with_max_terms(5));
    assert_eq!(out.render.stop.reason, StopReason::TermLimit);
    let out = run(&scene, Budget::new().with_max_events(10));
    assert_eq!(out.render.stop.reason, StopReason::EventLimit);
    assert!(out.render.stop.events <= 10);
    // An open world: a single black wall; everything else escapes.
    let open = SceneSpec::new("open")
        .segment(SegmentSpec::new(
            "wall",
            p("-1", "2"),
            p("1", "2"),
            Material::Black,
        ))
        .emitter(Emitter::point("e", p("0", "0")))
        .build()
        .unwrap();
    let out = run(&open, Budget::new());
    assert_eq!(out.render.stop.reason, StopReason::Exhausted);
    // The wall subtends 2·atan(1/2) from the source: it absorbs that fraction.
    let frac = 2.0 * 0.5f64.atan() / (2.0 * PI);
    assert!((out.ledger().absorbed_by(Element::Segment(0)) - frac).abs() < 1e-14);
    assert!((out.ledger().escaped_by(Element::Outside) - (1.0 - frac)).abs() < 1e-14);
}

/// The 2D engine polls the budget's interrupt every `Interrupt::EVERY` traced beams (Ctrl-C,
/// the CLI's progress bar) and stops at the first poll that asks, with a valid partial
/// result. On the mirror box (horizon 40, 8 bounces) the full run traces more than
/// `EVERY` beams, so a polling interrupt is asked ⌊beams / EVERY⌋ times (the count of the
/// run without one), and one that always asks stops after exactly `EVERY` beams.
#[test]
fn the_2d_engine_polls_the_interrupt_and_stops_at_it() {
    use std::sync::atomic::{AtomicU64, Ordering};
    use std::sync::Arc;
    use tprf::transport::Interrupt;
    let scene = tprf::builtin::scene("mirror-box").unwrap();
    let budget = Budget::new()
        .with_horizon(q("40").unwrap())
        .with_max_bounces(8);
    let full = run(&scene, budget.clone());
    assert_eq!(full.render.stop.reason, StopReason::BounceLimit);
    let beams = full.render.stop.events;
    assert!(beams > Interrupt::EVERY, "{beams} beams: too few to poll");

    let polls = Arc::new(AtomicU64::new(0));
    let counter = polls.clone();
    let counted = run(
        &scene,
        budget.clone().with_interrupt(Interrupt::new(move || {
            counter.fetch_add(1, Ordering::Relaxed);
            false
        })),
    );
    assert_eq!(polls.load(Ordering::Relaxed), beams / Interrupt::EVERY);
    assert_eq!(counted.render.stop, full.render.stop);

    let stopped = run(&scene, budget.with_interrupt(Interrupt::new(|| true)));
    assert_eq!(stopped.render.stop.reason, StopReason::Interrupted);
    assert_eq!(stopped.render.stop.events, Interrupt::EVERY);
    assert!(stopped.render.ledger.in_flight > 0.0);
    assert!(stopped.balanced(), "the partial ledger balances");
}

/// After a beam budget stops a render, `complete_until` is a time before which the train is
/// final: every term of a run with more budget that comes earlier is in it, and nothing in it
/// that comes earlier is missing from the larger run. Each unexpanded beam carries a lower
/// bound of when its light can still reach the observer: the time it left its window (the
/// sum of the least distances between the segments of its chain) plus the distance from the
/// window to the observer. Two mirrors y = ±1 and a source at the origin: every unexpanded
/// beam has left a mirror, at least 1 from the source, and the observer (3, 1/2) is at least
/// 1/2 from either mirror line, so the bound is at least 3/2; a beam of generation g has
/// crossed the gap of 2 another g − 1 times.
#[test]
fn a_beam_budget_stop_states_up_to_when_the_train_is_final() {
    let r = q("1/2").unwrap();
    let scene = SceneSpec::new("two mirrors")
        .segment(SegmentSpec::new(
            "top",
            p("-1000", "1"),
            p("1000", "1"),
            Material::mirror(r.clone()),
        ))
        .segment(SegmentSpec::new(
            "bottom",
            p("1000", "-1"),
            p("-1000", "-1"),
            Material::mirror(r),
        ))
        .emitter(Emitter::point("e", p("0", "0")))
        .observer(Observer::Point(PointObserver::fluence("o", p("3", "1/2"))))
        .build()
        .unwrap();
    let full = run(&scene, Budget::new().with_max_bounces(12));
    let mut last = 0.0;
    for events in [4u64, 10, 30] {
        let cut = run(
            &scene,
            Budget::new().with_max_bounces(12).with_max_events(events),
        );
        assert_eq!(cut.render.stop.reason, StopReason::EventLimit);
        let c = cut.render.stop.complete_until.clone().expect("a bound");
        let cf = tprf::scalar::exact_to_f64(&c);
        // Each distance is lowered by 1e-9 of the coordinates' scale (1000 here) against
        // rounding (and by 1e-9 of itself): two distances, about 2e-6 in all.
        assert!(cf >= 1.5 - 3e-6, "events {events}: complete until {cf}");
        assert!(cf >= last, "more budget, no earlier bound");
        last = cf;
        let before =
            |t: &&TermView<'_>| t.time.compare_rational(&c) == Some(std::cmp::Ordering::Less);
        let (cut_terms, full_terms) = (cut.terms(0), full.terms(0));
        let mine: Vec<_> = cut_terms.iter().filter(before).collect();
        let theirs: Vec<_> = full_terms.iter().filter(before).collect();
        if cf > 37f64.sqrt() / 2.0 {
            // The direct term arrives at |(3, 1/2)| = √37/2.
            assert!(
                !theirs.is_empty(),
                "events {events}: the direct term is before {cf}"
            );
        }
        assert_eq!(mine.len(), theirs.len(), "events {events}, until {cf}");
        for (a, b) in mine.iter().zip(&theirs) {
            assert_eq!(a.time, b.time);
            assert!((a.weight - b.weight).abs() <= 1e-15 * b.weight.abs().max(1e-300));
        }
        eprintln!(
            "events {events}: complete until {cf}, {} terms final",
            mine.len()
        );
    }
}
