//! The seed's two toy-application scenes (`examples/scenes/v-shape.json`,
//! `examples/scenes/two-boxes.json`) load and render, with hand-derived checks of what the
//! exact single bounce must show.

use tprf::plane::{render, RenderOptions};

/// The V above eye and light: two single-bounce terms for the eye, one per arm, both starting
/// at the apex and the light arm's carrying 9 times the dark arm's.
///
/// Derivation. Light a = (−1, 0), eye b = (1, 0), apex (0, 2), arms rising from the apex
/// with slopes ±2/3 to (∓3, 4). The ellipse |x − a| + |x − b| = 2√5 through the apex has a
/// horizontal tangent there and both arms rise above it, so L(s) is smallest at the apex on
/// both arms: each term's onset is L = |a − apex| + |apex − b| = 2√5 (a jump, not a
/// Fermat singularity). The mirror x → −x swaps a and b and the two arms; the fluence
/// integrand g = (k/2)·I·cos θin·cos θout/(r_a·r_b) is symmetric in a and b, so the arms'
/// masses per unit albedo are equal and their ratio is the albedo ratio (9/10)/(1/10) = 9.
#[test]
fn v_shape_two_albedos() {
    let scene = tprf::builtin::scene("v-shape").expect("built-in v-shape");
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let (_, eye) = r.of(0).next().unwrap();
    assert_eq!(eye.observer, "eye");
    assert_eq!(eye.continuous.len(), 2, "one term per arm");
    let onset = 2.0 * 5f64.sqrt();
    let mut masses = Vec::new();
    for c in &eye.continuous {
        assert_eq!(c.bounces, Some(1));
        assert!(
            (c.term.support().0 - onset).abs() < 1e-9,
            "{:?}",
            c.term.support()
        );
        let m = c.term.mass().unwrap();
        assert!(m.error < 1e-12 * m.value.max(1e-300) + 1e-15);
        masses.push(m.value);
    }
    masses.sort_by(f64::total_cmp);
    assert!(masses[0] > 0.0);
    assert!((masses[1] / masses[0] - 9.0).abs() < 1e-9, "{masses:?}");
    // No direct view is blocked: the eye sees the light directly, 2 away: Φ/(2π·2).
    let direct: f64 = eye.terms.terms().iter().map(|t| t.weight).sum();
    assert!((direct - 1.0 / (4.0 * std::f64::consts::PI)).abs() < 1e-12);
}

/// Two boxes: the hidden box gives the camera no single bounce; everything the camera sees
/// at k = 1 comes off the seen box's left face.
///
/// Derivation. Light (0, 3), camera pinhole (0, 0) looking along +x with a 60° fan
/// (|angle| ≤ 30°). The hidden box [2, 4] × [4, 6] lies at angles atan(4/4) = 45° to
/// atan(6/2) ≈ 72° from the pinhole, outside the fan, so no single-bounce path ends on it.
/// The seen box's face x = 6 spans |y| ≤ 3 (angles ≤ atan(1/2) ≈ 26.6°), all of it lit by
/// the light (nothing lies between them; the hidden box is above the line of sight); its
/// other faces are behind that face. The shortest path light → (6, y) → pinhole is the
/// straight line from the light to the pinhole's mirror image (12, 0): √(12² + 3²) = √153.
/// So every pixel's terms start at √153 or later, the pixels within 26.6° of the axis
/// (about 56 of the 64; at least 48 allowing for pixels the face only partly fills) see
/// it, and there are no direct terms (the light, straight above the pinhole, is outside
/// the fan).
#[test]
fn two_boxes_hidden_box_only_by_reflection() {
    let scene = tprf::builtin::scene("two-boxes").expect("built-in two-boxes");
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let pixels: Vec<_> = r.of(0).collect();
    assert_eq!(pixels.len(), 64);
    let onset = 153f64.sqrt();
    let mut seen = 0;
    for (_, p) in &pixels {
        assert!(
            p.terms.terms().is_empty(),
            "pixel {:?}: a direct term",
            p.pixel
        );
        for c in &p.continuous {
            assert!(
                c.term.support().0 >= onset - 1e-9,
                "pixel {:?}: a term starts at {} < √153",
                p.pixel,
                c.term.support().0
            );
            seen += 1;
        }
    }
    assert!(
        (48..=64).contains(&seen),
        "most pixels see the seen box ({seen} terms)"
    );
    assert!(r.balanced());
}
