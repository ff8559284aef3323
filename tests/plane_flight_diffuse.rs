//! Diffuse wavefronts in light-in-flight frames (`plane::flight::diffuse_wavefronts`): the
//! drawn points lie at the right path length, end arcs and shadow edges are where geometry
//! puts them, and the front's strength matches the onset of the exact single bounce.

use std::f64::consts::PI;
use tprf::plane::diffuse::{Meter, Piece, SingleBounce};
use tprf::plane::flight::{diffuse_wavefronts, onset_coefficient};
use tprf::plane::*;
use tprf::response::ContinuousTerm;
use tprf::scalar::ratio;

/// A Lambertian floor (ρ = 1/2) from (x1, 0) to (−x1, 0), the source at (0, 1), a fluence
/// observers out of the way, and an optional black blocker from (−1/2, 1/2) to (1/2, 1/2).
fn floor(x1: i64, blocker: bool) -> Scene {
    let mut spec = SceneSpec::new("floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(x1, 0),
            Point::new_i(-x1, 0),
            Material::lambertian(ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 1)))
        // Two observers far out, so that the scene's box (where fronts are drawn) holds
        // every front of the tests.
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(-12, 12),
        )))
        .observer(Observer::Point(PointObserver::fluence(
            "p",
            Point::new_i(12, -2),
        )));
    if blocker {
        spec = spec.segment(SegmentSpec::new(
            "blocker",
            Point::new(ratio(-1, 2), ratio(1, 2)),
            Point::new(ratio(1, 2), ratio(1, 2)),
            Material::Black,
        ));
    }
    spec.build().unwrap()
}

fn dist(p: (f64, f64), q: (f64, f64)) -> f64 {
    (p.0 - q.0).hypot(p.1 - q.1)
}

/// Hand-derived: with 400 samples on the floor x ∈ [−10, 10], sample 200 is the foot (0, 0)
/// of the source (0, 1). At t = 3 its front point is (0, 0) + (3 − 1)·(0, 1) = (0, 2) (the
/// specular direction of normal incidence is straight up): path 1 + 2 = 3. Every front point
/// is on the circle of radius 3 around the image source (0, −1), above the floor (the
/// floor's ends are √101 > 3 from the source, so there are no end arcs yet). The density at
/// (0, 2) is 2·C·√shell with C = ρ·I·cos θ/√(2·r_a·r_b·(r_a + r_b)) = (1/2)(1/2π)/√12, and C
/// is, independently, the coefficient of the exact single bounce's 1/√(t − 3) onset at an
/// observer placed at (0, 2): h(3 + ε)·√ε → C.
#[test]
fn mirror_part_path_length_and_onset_strength() {
    let scene = floor(10, false);
    let shell = 0.01;
    let fronts = diffuse_wavefronts(&scene, 3.0, 400, shell);
    assert!(!fronts.is_empty());
    let mut found = None;
    for f in &fronts {
        assert!(f.diffuse && f.bounces == 1);
        for (&p, &d) in f.points.iter().zip(&f.density) {
            assert!(p.1 >= 0.0, "{p:?} is below the floor");
            assert!((dist(p, (0.0, -1.0)) - 3.0).abs() < 1e-12, "{p:?}");
            if dist(p, (0.0, 2.0)) < 1e-12 {
                found = Some(d);
            }
        }
    }
    let c = 0.5 * (1.0 / (2.0 * PI)) / 12f64.sqrt();
    assert!((onset_coefficient(0.5, 1.0 / (2.0 * PI), 1.0, 1.0, 2.0, 1.0) - c).abs() < 1e-15);
    let d = found.expect("the front point of the source's foot");
    assert!((d - 2.0 * c * shell.sqrt()).abs() < 1e-14, "{d}");
    // The exact single bounce at (0, 2): its onset coefficient.
    let term = SingleBounce::new(
        [0.0, 1.0],
        [0.0, 2.0],
        [10.0, 0.0],
        [-10.0, 0.0],
        1.0 / (2.0 * PI),
        0.5,
        Meter::Fluence,
        vec![Piece {
            s0: 0.0,
            s1: 1.0,
            factor: 1.0,
        }],
    );
    assert!((term.support().0 - 3.0).abs() < 1e-12);
    let eps = 1e-8;
    let onset = term.density(3.0 + eps) * eps.sqrt();
    assert!((onset / c - 1.0).abs() < 1e-4, "{onset} vs {c}");
}

/// Hand-derived: the short floor x ∈ [−1, 1] at t = 4. Its ends (±1, 0) are √2 from the
/// source, so beyond the mirror part (on the circle of radius 4 around the image (0, −1),
/// Fermat point x_f = x/(y + 1) inside [−1, 1]) the front continues as arcs of radius
/// 4 − √2 around the ends, down to the grazing points (±(5 − √2), 0) on the floor's line.
/// Every point is on one of the three circles.
#[test]
fn end_arcs() {
    let scene = floor(1, false);
    let fronts = diffuse_wavefronts(&scene, 4.0, 400, 0.01);
    let r_end = 4.0 - 2f64.sqrt();
    let (mut mirror, mut arcs, mut grazing) = (0, [0, 0], [false, false]);
    for f in &fronts {
        for &p in &f.points {
            assert!(p.1 >= -1e-12, "{p:?}");
            if (dist(p, (0.0, -1.0)) - 4.0).abs() < 1e-9 && (p.0 / (p.1 + 1.0)).abs() <= 1.0 + 1e-9
            {
                mirror += 1;
                continue;
            }
            let k = if p.0 > 0.0 { 0 } else { 1 };
            let end = (if k == 0 { 1.0 } else { -1.0 }, 0.0);
            assert!((dist(p, end) - r_end).abs() < 1e-9, "{p:?} is on no circle");
            // Beyond the end: its Fermat point is outside the floor.
            assert!((p.0 / (p.1 + 1.0)).abs() >= 1.0 - 1e-9, "{p:?}");
            arcs[k] += 1;
            if dist(p, (end.0 * (1.0 + r_end), 0.0)) < 1e-9 {
                grazing[k] = true;
            }
        }
    }
    assert!(mirror > 300, "{mirror}");
    assert!(arcs[0] > 10 && arcs[1] > 10, "{arcs:?}");
    assert_eq!(grazing, [true, true]);
}

/// Hand-derived: a black blocker at y = 1/2, |x| ≤ 1/2, below the source (0, 1) shades the
/// floor for |x| < 1 (the projection of ±1/2 from the source to y = 0). At t = 6 no
/// mirror-part point has its Fermat point in the shadow (to the sample spacing 20/400 =
/// 0.05), no drawn point's leg from the floor crosses the blocker, and the shadow's edges
/// give arcs of radius 6 − √2 around (±1, 0).
#[test]
fn shadow_cuts_the_front() {
    let scene = floor(10, true);
    let fronts = diffuse_wavefronts(&scene, 6.0, 400, 0.01);
    let (mut mirror, mut edge_arcs) = (0, 0);
    for f in &fronts {
        for &p in &f.points {
            if (dist(p, (0.0, -1.0)) - 6.0).abs() < 1e-9 {
                let xf = p.0 / (p.1 + 1.0);
                assert!(
                    xf.abs() >= 1.0 - 0.05 - 1e-9,
                    "{p:?}: Fermat point {xf} is shaded"
                );
                // The leg (x_f, 0) → p at the blocker's height.
                if p.1 > 0.5 {
                    let xb = xf + (p.0 - xf) * 0.5 / p.1;
                    assert!(xb.abs() >= 0.5 - 1e-9, "{p:?} is seen through the blocker");
                }
                mirror += 1;
            } else {
                // An arc around a shadow edge, about (±1, 0) (to the sample spacing).
                let r = 6.0 - 2f64.sqrt();
                let off = (dist(p, (1.0, 0.0)) - r)
                    .abs()
                    .min((dist(p, (-1.0, 0.0)) - r).abs());
                assert!(off < 0.2, "{p:?} is {off} off both edge arcs");
                edge_arcs += 1;
            }
        }
    }
    assert!(mirror > 100 && edge_arcs > 10, "{mirror} {edge_arcs}");
}
