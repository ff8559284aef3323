//! The 2D beam tree's JSON (what `tprf tree SCENE.json` writes) on a mirror corner, against
//! node counts and energies derived by hand, and its figure.

use std::collections::BTreeMap;
use std::f64::consts::PI;
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::Budget;

/// A corner of two half-silvered mirrors, wall x = 0 (0 ≤ y ≤ 4, segment 0) and floor y = 0
/// (0 ≤ x ≤ 4, segment 1), with a unit point pulse at (1, 1) on the diagonal.
fn corner() -> Scene {
    let m = Material::mirror(ratio(1, 2));
    SceneSpec::new("corner")
        .segment(SegmentSpec::new(
            "wall",
            Point::new_i(0, 4),
            Point::new_i(0, 0),
            m.clone(),
        ))
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(0, 0),
            Point::new_i(4, 0),
            m,
        ))
        .emitter(Emitter::point("e", Point::new_i(1, 1)))
        .build()
        .expect("valid scene")
}

#[test]
fn mirror_corner_beam_tree_json_matches_hand_derivation() {
    let scene = corner();
    let opts = RenderOptions::new(Budget::new().with_max_bounces(1)).with_tree(10_000);
    let r = render(&scene, &opts).expect("renders");
    let tree = r.tree.as_ref().expect("recorded");
    let json: serde_json::Value =
        serde_json::from_str(&serde_json::to_string(tree).expect("serialises")).expect("JSON");
    assert_eq!(json["truncated"], false);
    let legs = json["legs"].as_array().expect("legs");
    // Hand derivation. The pulse (I = 1/2π per radian) is launched as four wedges between the
    // axis directions. Seen from (1, 1) the wall spans the directions 180° − atan 3 (to
    // (0, 4)) … 225° (to the corner) and the floor 225° … 270° + atan 3 (to (4, 0)), so:
    //   wedge 0–90°: one leg out of the world, 1/4;
    //   wedge 90–180°: out over atan(1/3), the wall over atan 3;
    //   wedge 180–270°: the wall over 45° (1/8), the floor over 45° (1/8), cut at the corner;
    //   wedge 270–360°: the floor over atan 3, out over atan(1/3).
    // The four legs that meet a mirror (R = 1/2) start four beams with one bounce, from the
    // image source (−1, 1) (wall) or (1, −1) (floor), carrying I/2 per radian:
    //   off the wall's upper part (0, 1)…(0, 4): every ray rises and leaves, atan 3 /(4π);
    //   off the wall's lower part (0, 0)…(0, 1): from (−1, 1) the rays through (0, y) meet
    //   the floor at x = 1/(1 − y) − 1, inside [0, 4] for y ≤ 4/5, so the floor over
    //   45° − atan(1/5) and out over atan(1/5);
    //   the floor's two beams are the mirror images (the scene is symmetric in x = y).
    // Their children have two bounces, beyond the limit: held, not traced, so no legs.
    let (a3, a13, a15) = (3f64.atan(), (1.0f64 / 3.0).atan(), (1.0f64 / 5.0).atan());
    let two_pi = 2.0 * PI;
    let mut expected: BTreeMap<(Vec<u64>, Option<u64>), Vec<f64>> = BTreeMap::new();
    let mut put = |chain: &[u64], hit: Option<u64>, e: f64| {
        expected.entry((chain.to_vec(), hit)).or_default().push(e)
    };
    put(&[], None, 0.25);
    put(&[], None, a13 / two_pi);
    put(&[], None, a13 / two_pi);
    put(&[], Some(0), a3 / two_pi);
    put(&[], Some(0), 0.125);
    put(&[], Some(1), 0.125);
    put(&[], Some(1), a3 / two_pi);
    for (w, other) in [(0, 1), (1, 0)] {
        put(&[w], None, a3 / (2.0 * two_pi));
        put(&[w], None, a15 / (2.0 * two_pi));
        put(&[w], Some(other), (PI / 4.0 - a15) / (2.0 * two_pi));
    }
    let mut got: BTreeMap<(Vec<u64>, Option<u64>), Vec<f64>> = BTreeMap::new();
    for leg in legs {
        let chain: Vec<u64> = leg["chain"]
            .as_array()
            .expect("chain")
            .iter()
            .map(|v| v.as_u64().expect("segment index"))
            .collect();
        let hit = leg["hit"].as_u64();
        got.entry((chain, hit))
            .or_default()
            .push(leg["energy"].as_f64().expect("energy"));
    }
    assert_eq!(
        legs.len(),
        13,
        "7 legs of the 4 emitter beams + 1 + 2 + 2 + 1"
    );
    assert_eq!(
        got.keys().collect::<Vec<_>>(),
        expected.keys().collect::<Vec<_>>()
    );
    for (key, want) in &mut expected {
        let have = got.get_mut(key).expect("same keys");
        want.sort_by(f64::total_cmp);
        have.sort_by(f64::total_cmp);
        assert_eq!(have.len(), want.len(), "{key:?}");
        for (h, w) in have.iter().zip(want.iter()) {
            // Closed forms (I·Δφ with Δφ from atan2) in f64: a few ulps of values ≤ 1/4.
            assert!((h - w).abs() < 1e-15, "{key:?}: {h} vs {w}");
        }
    }
    // Beams: 4 from the emitter (no parent), 4 with one bounce, each the child of the
    // emitter beam whose leg met its mirror.
    let mut beams: BTreeMap<u64, (Option<u64>, u64, Vec<u64>)> = BTreeMap::new();
    for leg in legs {
        let chain: Vec<u64> = leg["chain"]
            .as_array()
            .expect("chain")
            .iter()
            .map(|v| v.as_u64().expect("index"))
            .collect();
        beams.insert(
            leg["beam"].as_u64().expect("beam id"),
            (
                leg["parent"].as_u64(),
                leg["bounces"].as_u64().expect("bounces"),
                chain,
            ),
        );
    }
    assert_eq!(beams.len(), 8);
    let roots: Vec<_> = beams.iter().filter(|(_, b)| b.0.is_none()).collect();
    assert_eq!(roots.len(), 4);
    assert!(roots.iter().all(|(_, b)| b.1 == 0 && b.2.is_empty()));
    for (id, (parent, bounces, chain)) in &beams {
        let Some(p) = parent else { continue };
        assert_eq!((*bounces, chain.len()), (1, 1), "beam {id}");
        // Its parent's legs include one that met the mirror it leaves.
        assert!(legs
            .iter()
            .any(|l| l["beam"].as_u64() == Some(*p) && l["hit"].as_u64() == Some(chain[0])));
    }
    // The energy leaving each bounce-1 beam's window is R = 1/2 of its parent leg's.
    let total: f64 = legs
        .iter()
        .filter(|l| l["bounces"] == 1)
        .map(|l| l["energy"].as_f64().expect("energy"))
        .sum();
    assert!((total - 0.5 * 2.0 * (a3 / two_pi + 0.125)).abs() < 1e-15);
}

#[test]
fn beam_tree_figure_draws_every_beam_and_needs_a_tree() {
    let scene = corner();
    let budget = Budget::new().with_max_bounces(1);
    let r = render(
        &scene,
        &RenderOptions::new(budget.clone()).with_tree(10_000),
    )
    .expect("r");
    let mut image = tprf::plot::Image::new(tprf::plot::ImageFormat::Svg);
    plot::plot_beam_tree(&mut image, &scene, &r, 3).expect("draws");
    let svg = String::from_utf8(image.bytes).expect("utf-8");
    // One box per beam, each labelled "#id": 8 beams (see the test above).
    for id in 0..8 {
        assert!(svg.contains(&format!("#{id} ")), "beam {id} drawn");
    }
    assert!(svg.contains("corner: beam tree"));
    // Without a recorded tree: a clear error naming the field.
    let bare = render(&scene, &RenderOptions::new(budget)).expect("r");
    let mut image = tprf::plot::Image::new(tprf::plot::ImageFormat::Svg);
    let e = plot::plot_beam_tree(&mut image, &scene, &bare, 3).expect_err("no tree");
    assert!(e.to_string().contains("render.tree"), "{e}");
}
