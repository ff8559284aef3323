//! Diffuse fronts after two and three bounces (`plane::flight::DiffuseArrivals`) and the
//! exact lit intervals of the single bounce, against hand-derived geometry.

use tprf::plane::flight::DiffuseArrivals;
use tprf::plane::*;
use tprf::scalar::ratio;

fn dist(p: (f64, f64), q: (f64, f64)) -> f64 {
    (p.0 - q.0).hypot(p.1 - q.1)
}

/// The seed's world: walls x = −2 (segment 0, from (−2, 6) to (−2, −6)) and x = 2
/// (segment 1, from (2, −6) to (2, 6)), ρ = 1/2, the light at the origin; two observers
/// far out so that the scene's box (where fronts are drawn) is [−14, 14]².
fn walls() -> Scene {
    let half = Material::lambertian(ratio(1, 2));
    SceneSpec::new("walls")
        .segment(SegmentSpec::new(
            "left",
            Point::new_i(-2, 6),
            Point::new_i(-2, -6),
            half.clone(),
        ))
        .segment(SegmentSpec::new(
            "right",
            Point::new_i(2, -6),
            Point::new_i(2, 6),
            half,
        ))
        .emitter(Emitter::point("light", Point::new_i(0, 0)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(-14, 14),
        )))
        .observer(Observer::Point(PointObserver::fluence(
            "p",
            Point::new_i(14, -14),
        )))
        .build()
        .unwrap()
}

/// Hand-derived earliest arrivals on the right wall's point x = (2, y):
/// - bounce 2: min over y′ of |(0,0) − (−2,y′)| + |(−2,y′) − x|; reflecting the light in
///   the left wall's line gives (−4, 0), so the minimum is |(−4, 0) − x| = √(36 + y²),
///   reached where the straight line from (−4, 0) to x crosses x = −2: a third of the way,
///   y′ = y/3 (inside the wall for |y| ≤ 6);
/// - bounce 3: the left wall's bounce-2 arrival is, by the same argument mirrored, the
///   distance from the right wall's image of the light, (4, 0); reflecting that in x = −2
///   gives (−8, 0), so A_3 = |(−8, 0) − x| = √(100 + y²), through y′ = 6y/10 on the left
///   wall (the line from (−8, 0) to (2, y) crosses x = −2 at 6/10 of the way).
#[test]
fn two_parallel_walls_earliest_arrivals() {
    let scene = walls();
    let arr = DiffuseArrivals::new(&scene, 200, 120, 3);
    for i in 0..=24 {
        let y = -6.0 + 0.5 * i as f64;
        let x = (2.0, y);
        let a1 = arr.earliest(&scene, 0, 1, 1, x).unwrap();
        assert!((a1.length - (4.0 + y * y).sqrt()).abs() < 1e-12);
        let a2 = arr.earliest(&scene, 0, 1, 2, x).unwrap();
        assert!(
            (a2.length - (36.0 + y * y).sqrt()).abs() < 1e-12,
            "A_2 at y = {y}: {}",
            a2.length
        );
        assert!(dist(a2.from, (-2.0, y / 3.0)) < 1e-12, "{:?}", a2.from);
        let a3 = arr.earliest(&scene, 0, 1, 3, x).unwrap();
        assert!(
            (a3.length - (100.0 + y * y).sqrt()).abs() < 1e-9,
            "A_3 at y = {y}: {} vs {}",
            a3.length,
            (100.0 + y * y).sqrt()
        );
        assert!(dist(a3.from, (-2.0, 0.6 * y)) < 1e-5, "{:?}", a3.from);
        // The direction of arrival: from the minimising point to x.
        let d = (x.0 - a3.from.0, x.1 - a3.from.1);
        let r = d.0.hypot(d.1);
        assert!((a3.direction.0 - d.0 / r).abs() < 1e-12);
    }
}

/// The fronts of k = 2 and 3 at time t: the envelope of the circles around the right
/// wall's points x of radius t − A_k(x) is the circle of radius t around the right wall's
/// image of A_k's centre ((−4, 0) → (8, 0) for k = 2, (−8, 0) → (12, 0) for k = 3), on the
/// walls' inner side, and, beyond the wall's ends (2, ±6), arcs of radius t − A_k(end)
/// around them (A_2(end) = √72, A_3(end) = √136); the left wall's by symmetry. Every drawn
/// point of a k ≥ 2 front is on one of these curves, the mirror parts' points at x = −1 on
/// the axis (k = 2, t = 9: 8 − 9 = −1) and x = 1 (k = 3, t = 11: 12 − 11) are drawn, and
/// the end arcs exist once t passes A_k(end).
#[test]
fn two_parallel_walls_fronts() {
    let scene = walls();
    let arr = DiffuseArrivals::new(&scene, 200, 120, 3);
    let ends = [(-2.0, 6.0), (-2.0, -6.0), (2.0, 6.0), (2.0, -6.0)];
    for (k, t, centre, a_end, axis) in [
        (2u32, 9.0, 8.0, 72f64.sqrt(), (-1.0, 0.0)),
        (3, 11.0, 12.0, 136f64.sqrt(), (1.0, 0.0)),
        (3, 12.5, 12.0, 136f64.sqrt(), (-0.5, 0.0)),
    ] {
        let fronts: Vec<_> = arr
            .fronts(&scene, t, 0.1)
            .into_iter()
            .filter(|f| f.bounces == k)
            .collect();
        assert!(!fronts.is_empty(), "k = {k}, t = {t}");
        let (mut near_axis, mut arcs) = (false, 0);
        for f in &fronts {
            assert!(f.diffuse && f.density.iter().all(|d| d.is_nan()));
            for &p in &f.points {
                let on_mirror = (dist(p, (centre, 0.0)) - t).abs() < 1e-9
                    || (dist(p, (-centre, 0.0)) - t).abs() < 1e-9;
                let on_arc = ends
                    .iter()
                    .any(|&e| (dist(p, e) - (t - a_end)).abs() < 1e-6 && p.1.abs() >= 6.0 - 1e-9);
                assert!(on_mirror || on_arc, "k = {k}, t = {t}: {p:?}");
                if on_arc && !on_mirror {
                    arcs += 1;
                }
                if dist(p, axis) < 0.05 {
                    near_axis = true;
                }
            }
        }
        assert!(near_axis, "k = {k}, t = {t}: no front point near {axis:?}");
        // The end arcs exist from t = A_k(end) on (and not before: √136 > 11).
        assert_eq!(
            arcs > 0,
            t > a_end,
            "k = {k}, t = {t}: {arcs} end-arc points"
        );
    }
    // Before A_2's earliest value (6, at the wall's middle) there is no bounce-2 front.
    assert!(arr.fronts(&scene, 5.9, 0.1).iter().all(|f| f.bounces == 1));
}

/// Exact lit intervals: a floor from (10, 0) to (−10, 0), the light at (0, 1) and a black
/// blocker from (−1, 1/2) to (1, 1/2). The shadow lines through the blocker's ends
/// (±1, 1/2) meet the floor at x = ±2 (similar triangles: half the height, twice the
/// offset), i.e. the parameters u = (10 − x)/20 = 0.4 and 0.6: lit [0, 0.4] and [0.6, 1].
#[test]
fn lit_intervals_are_exact_shadow_cuts() {
    let scene = SceneSpec::new("floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(10, 0),
            Point::new_i(-10, 0),
            Material::lambertian(ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "blocker",
            Point::new(ratio(-1, 1), ratio(1, 2)),
            Point::new(ratio(1, 1), ratio(1, 2)),
            Material::Black,
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(0, 5),
        )))
        .build()
        .unwrap();
    let arr = DiffuseArrivals::new(&scene, 400, 16, 1);
    let lit = arr.lit_intervals(0, 0);
    assert_eq!(lit.len(), 2, "{lit:?}");
    for ((a, b), (c, d)) in lit.iter().zip([(0.0, 0.4), (0.6, 1.0)]) {
        assert!((a - c).abs() < 1e-14 && (b - d).abs() < 1e-14, "{lit:?}");
    }
    // The blocker is black: no fronts of its own; the floor's fronts never start inside
    // the shadow: at t = 3 every mirror-like point comes from a lit x, |x| ≥ 2 − 1e−12.
    for f in tprf::plane::flight::diffuse_wavefronts(&scene, 3.0, 400, 0.1) {
        for &(px, py) in &f.points {
            // On the image circle around (0, −1): its point's foot on the floor is where
            // the line to (0, −1) crosses y = 0.
            if ((px * px + (py + 1.0) * (py + 1.0)).sqrt() - 3.0).abs() < 1e-9 {
                let foot = px / (py + 1.0);
                assert!(
                    foot.abs() >= 2.0 - 1e-9,
                    "front from the shadow: ({px}, {py})"
                );
            }
        }
    }
}
