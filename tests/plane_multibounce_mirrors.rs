//! The multi-bounce diffuse layers (`tprf::plane::diffuse::diffuse_layers`) in scenes with
//! mirrors, collimated beams and an absorbing medium.
//!
//! - **Unfolding.** A diffuse box with one wall replaced by a perfect mirror is, by the image
//!   method, the left half of a box twice as large, all diffuse, with the source's image as a
//!   second source: the mirrored scene's layers (k diffuse bounces, any reflections between)
//!   equal the doubled scene's, which the diffuse-only path computes (no mirror code runs
//!   there), within the two stated errors.
//! - **Monte Carlo.** A floor under a mirror: a cone emitter and an observer sector that see
//!   the floor only, so the Monte Carlo's layer of 3 scattering events is exactly
//!   floor → mirror → floor (the deterministic layer of 2 diffuse bounces), within k = 4
//!   standard errors per bin plus the stated bin error (seed 7, not tuned; a normal bin
//!   passes 4σ with probability 1 − 6·10⁻⁵, so ~50 scored bins fail by chance with odds of
//!   about 1 in 300 for a fresh seed).
//! - **Ledger** (emitted = absorbed + escaped + in flight + pending + truncated).
//! - **Collimated beams** and **an absorbing medium**: first-leg totals and readings derived
//!   by hand (or by an independent one-dimensional quadrature).

use std::f64::consts::PI;
use tprf::plane::diffuse::{diffuse_layers, DiffuseLayers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::sensor::Bins;

fn pt(x: (i64, i64), y: (i64, i64)) -> Point {
    Point::new(ratio(x.0, x.1), ratio(y.0, y.1))
}

fn lam(name: &str, a: (i64, i64), b: (i64, i64)) -> SegmentSpec {
    SegmentSpec::new(
        name,
        Point::new_i(a.0, a.1),
        Point::new_i(b.0, b.1),
        Material::lambertian(ratio(1, 2)),
    )
}

fn total(d: &DiffuseLayers, k: u32) -> f64 {
    d.layer(k).unwrap().binned[0].iter().sum()
}

/// The box [−1, 1]² of albedo 1/2 whose right wall x = 1 is a perfect mirror, a point source
/// at (−1/4, −1/2), a fluence eye at (−1/2, 1/4).
fn mirror_box(r: (i64, i64)) -> Scene {
    SceneSpec::new("mirror box")
        .segment(lam("bottom", (-1, -1), (1, -1)))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(1, -1),
            Point::new_i(1, 1),
            Material::mirror(ratio(r.0, r.1)),
        ))
        .segment(lam("top", (1, 1), (-1, 1)))
        .segment(lam("left", (-1, 1), (-1, -1)))
        .emitter(Emitter::point("e", pt((-1, 4), (-1, 2))))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            pt((-1, 2), (1, 4)),
        )))
        .build()
        .unwrap()
}

/// Its unfolding: the all-diffuse box [−1, 3] × [−1, 1] with the source and its image in
/// x = 1, (9/4, −1/2), the same eye.
fn doubled_box() -> Scene {
    SceneSpec::new("doubled box")
        .segment(lam("bottom", (-1, -1), (3, -1)))
        .segment(lam("right", (3, -1), (3, 1)))
        .segment(lam("top", (3, 1), (-1, 1)))
        .segment(lam("left", (-1, 1), (-1, -1)))
        .emitter(Emitter::point("e", pt((-1, 4), (-1, 2))))
        .emitter(Emitter::point("image", pt((9, 4), (-1, 2))))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            pt((-1, 2), (1, 4)),
        )))
        .build()
        .unwrap()
}

fn box_opts(bins: usize) -> LayerOptions {
    // Panels of 1/4 and 1/8 align in both scenes (walls of length 2 and 4).
    LayerOptions::new(Bins::from_f64(0.0, 0.25, bins).unwrap())
        .with_max_bounces(4)
        .with_tolerance(1e-9)
        .with_max_levels(2)
}

#[test]
fn mirror_box_equals_its_unfolding() {
    let m = diffuse_layers(&mirror_box((1, 1)), &box_opts(48)).unwrap();
    let u = diffuse_layers(&doubled_box(), &box_opts(48)).unwrap();
    assert!(m.omitted.is_empty(), "{:?}", m.omitted);
    for k in 1..=4 {
        let (lm, lu) = (m.layer(k).unwrap(), u.layer(k).unwrap());
        let (tm, tu) = (total(&m, k), total(&u, k));
        assert!(tm > 0.0);
        // Totals and bins within the two stated errors (+ 10⁻¹² for rounding).
        assert!(
            (tm - tu).abs() <= lm.error + lu.error + 1e-12,
            "layer {k}: mirrored {tm} ± {}, unfolded {tu} ± {}",
            lm.error,
            lu.error
        );
        let mut dist = 0.0;
        for (b, ((x, ex), (y, ey))) in lm.binned[0]
            .iter()
            .zip(&lm.bin_error[0])
            .zip(lu.binned[0].iter().zip(&lu.bin_error[0]))
            .enumerate()
        {
            dist += (x - y).abs();
            assert!(
                (x - y).abs() <= ex + ey + 1e-12,
                "layer {k} bin {b}: mirrored {x} ± {ex}, unfolded {y} ± {ey}"
            );
        }
        // And the stated errors are not a blanket: a few per cent of the layer.
        assert!(lm.error + lu.error < 0.1 * tm, "layer {k}: {dist} of {tm}");
        // The energy diffused: the unfolded box holds two sources' worth, symmetric.
        let (sm, su) = (lm.diffused, lu.diffused);
        assert!((2.0 * sm - su).abs() < 1e-9 * su, "S_{k}: {sm} vs {su}/2");
    }
}

#[test]
fn mirror_box_ledger() {
    // R = 1: the mirror absorbs nothing and every ray it reflects meets a diffuse wall next
    // (a flat mirror is never met twice in a row), so with depth ≥ 1 the box is closed: every
    // diffused unit comes back, S_k = (1/2)ᵏ exactly as for the all-diffuse box (the first
    // leg: the walls and the mirror subtend 2π at the source). Every unfolded leg is
    // shorter than the doubled box's diagonal √20 < 4.48, so four legs arrive before the
    // horizon 20 (80 bins of 1/4).
    let d = diffuse_layers(&mirror_box((1, 1)), &box_opts(80)).unwrap();
    for k in 1..=4 {
        let s = d.layer(k).unwrap().diffused;
        assert!((s - 0.5f64.powi(k as i32)).abs() < 1e-12, "S_{k} = {s}");
    }
    assert!(d.ledger.imbalance().abs() < 1e-12);
    assert_eq!(d.ledger.truncated, 0.0);
    // R = 1/2: the mirror absorbs; still balanced, and what it absorbs is booked on it.
    let d = diffuse_layers(&mirror_box((1, 2)), &box_opts(80)).unwrap();
    assert!(d.ledger.imbalance().abs() < 1e-12);
    assert!(d.ledger.absorbed[1] > 0.0);
    // Depth 0: what meets the mirror is not followed but booked as truncated (half of it:
    // the other half is absorbed), named in `omitted`, and the ledger still balances.
    let d0 = diffuse_layers(&mirror_box((1, 2)), &box_opts(80).with_specular_depth(0)).unwrap();
    assert!(d0.ledger.imbalance().abs() < 1e-12);
    assert!(d0.ledger.truncated > 0.0);
    assert!(
        (d0.ledger.truncated - d0.ledger.absorbed[1]).abs() < 1e-12,
        "{} vs {}",
        d0.ledger.truncated,
        d0.ledger.absorbed[1]
    );
    assert!(
        d0.omitted.iter().any(|m| m.contains("not followed")),
        "{:?}",
        d0.omitted
    );
    // And the layers beyond the first are smaller without the reflections.
    assert!(total(&d0, 2) < total(&d, 2));
}

/// A floor y = 0 (x ∈ [−3, 3], albedo 1/2, front up) under a two-sided perfect mirror
/// y = 2, x ∈ [−2, 2]; a cone emitter at (−1, 1) into the lower quadrant (it sees the floor
/// only) and a fluence eye at (1, 1) that reads light from the lower quadrant only.
fn floor_under_mirror() -> Scene {
    SceneSpec::new("floor under a mirror")
        .segment(lam("floor", (-3, 0), (3, 0)))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(2, 2),
            Point::new_i(-2, 2),
            Material::mirror(ratio(1, 1)),
        ))
        .emitter(Emitter::cone(
            "e",
            Point::new_i(-1, 1),
            Point::new_i(-1, -1),
            Point::new_i(1, -1),
        ))
        .observer(Observer::Point(PointObserver {
            sectors: vec![Sector {
                from: Point::new_i(-1, -1),
                to: Point::new_i(1, -1),
                value: ratio(1, 1),
            }],
            ..PointObserver::fluence("o", Point::new_i(1, 1))
        }))
        .build()
        .unwrap()
}

#[test]
fn floor_mirror_floor_against_monte_carlo() {
    let scene = floor_under_mirror();
    // floor → mirror → floor → eye: at least 1 + 4 + 1 = 6, at most √2 + √32 + √2 < 8.5.
    let bins = Bins::from_f64(5.5, 0.0625, 48).unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(2)
            .with_tolerance(1e-9)
            .with_initial_panel(0.5)
            .with_max_levels(3),
    )
    .unwrap();
    let mc = trace(
        &scene,
        &McOptions {
            paths: 400_000,
            seed: 7,
            max_bounces: 3,
            detector: 0.0,
            bins,
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let l2 = d.layer(2).unwrap();
    // The floor cannot see itself: layer 2 is floor → mirror → floor alone, which the
    // Monte Carlo counts as 3 events (its layer 2, floor → mirror → eye, is outside the
    // eye's sector: zero).
    assert!(c.layers[2].iter().all(|&v| v == 0.0));
    let mut scored = 0;
    for (b, ((&m, &s), (&v, &e))) in c.layers[3]
        .iter()
        .zip(&c.layer_std_error[3])
        .zip(l2.binned[0].iter().zip(&l2.bin_error[0]))
        .enumerate()
    {
        assert!(
            (m - v).abs() <= 4.0 * s + e + 1e-15,
            "bin {b}: Monte Carlo {m} ± {s}, panels {v} ± {e}"
        );
        if s > 0.0 {
            scored += 1;
        }
    }
    assert!(scored > 30, "{scored} bins scored");
    let mc_total: f64 = c.layers[3].iter().sum();
    let mc_se = c.layer_std_error[3]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    let tot: f64 = l2.binned[0].iter().sum();
    assert!(tot > 0.0 && mc_se < 0.05 * mc_total, "{tot}, {mc_se}");
    assert!(
        (tot - mc_total).abs() <= 4.0 * mc_se + l2.error,
        "{tot} vs {mc_total} ± {mc_se}"
    );
    // Layer 1 (the model's own single bounce) against the Monte Carlo's layer 1.
    let l1 = total(&d, 1);
    let mc1: f64 = c.layers[1].iter().sum();
    let se1 = c.layer_std_error[1]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    assert!(
        (l1 - mc1).abs() <= 4.0 * se1 + d.layer(1).unwrap().error,
        "{l1} vs {mc1} ± {se1}"
    );
}

/// A floor y = 0 (x ∈ [−2, 2], albedo 1/2) under a collimated beam of energy 1 from the
/// segment y = 2, x ∈ [−1, 1], pointing down, in a medium of absorption `mu`; a fluence eye
/// at (0, 1).
fn beam_on_floor(mu: (i64, i64)) -> Scene {
    SceneSpec::new("beam on a floor")
        .ambient(MediumProperties {
            index: ratio(1, 1),
            absorption: ratio(mu.0, mu.1),
        })
        .segment(lam("floor", (-2, 0), (2, 0)))
        .emitter(Emitter::collimated(
            "beam",
            Point::new_i(-1, 2),
            Point::new_i(1, 2),
            Point::new_i(0, -1),
        ))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(0, 1),
        )))
        .build()
        .unwrap()
}

#[test]
fn collimated_beam_first_leg() {
    // By hand: the beam carries 1/2 per unit width onto [−1, 1] of the floor, all at t = 2
    // (every ray travels 2), so S_1 = ρ·1 = 1/2 and the floor's radiosity is ρ/2 = 1/4 per
    // unit length on [−1, 1]. The eye at (0, 1) reads (b/2)·(angle [−1, 1] subtends) =
    // (1/8)·(π/2) = π/16, between t = 2 + 1 (below the eye) and 2 + √2 (the ends).
    let d = diffuse_layers(
        &beam_on_floor((0, 1)),
        &LayerOptions::new(Bins::from_f64(0.0, 0.125, 40).unwrap())
            .with_max_bounces(2)
            .with_max_levels(2),
    )
    .unwrap();
    assert!(d.omitted.is_empty(), "{:?}", d.omitted);
    let s1 = d.layer(1).unwrap().diffused;
    assert!((s1 - 0.5).abs() < 1e-12, "S_1 = {s1}");
    assert!((d.ledger.received[0] - 0.5).abs() < 1e-12);
    let l1 = d.layer(1).unwrap();
    let t1 = total(&d, 1);
    assert!(
        (t1 - PI / 16.0).abs() <= l1.error + 1e-6,
        "{t1} vs π/16 = {} ± {}",
        PI / 16.0,
        l1.error
    );
    // Nothing before t = 3 (bin 24 starts at 3) and nothing after 2 + √2 (in bin 27).
    for (b, &v) in l1.binned[0].iter().enumerate() {
        if !(24..=27).contains(&b) {
            assert_eq!(v, 0.0, "bin {b}: {v}");
        }
    }
    // A flat floor does not see itself: layer 2 is empty, and everything escapes.
    assert_eq!(d.layer(2).unwrap().diffused, 0.0);
    assert!((d.ledger.escaped_outside - 0.5).abs() < 1e-12);
    assert!(d.ledger.imbalance().abs() < 1e-12);
}

#[test]
fn collimated_beam_through_a_mirror() {
    // By hand: a beam of energy 1 from y = 1/2, x ∈ [−1, 1], pointing up, meets the mirror
    // y = 2 (x ∈ [−3, 3], R = 1/2) after 3/2 and comes down onto the floor after 2 more: the
    // floor's strip [−1, 1] receives R·(1/2) = 1/4 per unit length at t = 7/2 (it never
    // sees the beam directly: the beam leaves upwards), so S_1 = ρ·R = 1/4 and its radiosity
    // is b = 1/8 per unit length. The eye at (0, 1) reads (b/2)·(π/2) = π/32 directly (from
    // t = 7/2 + 1), and through the mirror (image eye (0, 3), every floor point's mirror hit
    // x/3 inside it) R·(b/2)·2·atan(1/3).
    let scene = SceneSpec::new("beam via a mirror")
        .segment(lam("floor", (-2, 0), (2, 0)))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(3, 2),
            Point::new_i(-3, 2),
            Material::mirror(ratio(1, 2)),
        ))
        .emitter(Emitter::collimated(
            "beam",
            pt((-1, 1), (1, 2)),
            pt((1, 1), (1, 2)),
            Point::new_i(0, 1),
        ))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(0, 1),
        )))
        .build()
        .unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(Bins::from_f64(0.0, 0.125, 64).unwrap())
            .with_max_bounces(2)
            .with_max_levels(2),
    )
    .unwrap();
    let s1 = d.layer(1).unwrap().diffused;
    assert!((s1 - 0.25).abs() < 1e-12, "S_1 = {s1}");
    // Nothing reaches the eye before 7/2 + 1 = 4.5 (bin 36).
    let l1 = d.layer(1).unwrap();
    assert!(l1.binned[0][..36].iter().all(|&v| v == 0.0));
    let want = PI / 32.0 + (1.0 / 16.0) * 0.5 * 2.0 * (1.0f64 / 3.0).atan();
    let t1 = total(&d, 1);
    assert!(
        (t1 - want).abs() <= l1.error + 1e-6,
        "{t1} vs {want} ± {}",
        l1.error
    );
}

#[test]
fn absorbing_medium_on_every_leg() {
    // μ = 1/2: the beam keeps e^{−2μ} = e^{−1} on its way down, S_1 = e^{−1}/2; the eye
    // reads ∫ (b/2) e^{−μ r(θ)} dθ over θ ∈ (−π/4, π/4), r = 1/cos θ, b = ρ·e^{−1}/2: an
    // independent Simpson quadrature in θ (no shared code).
    let mu = 0.5;
    let d = diffuse_layers(
        &beam_on_floor((1, 2)),
        &LayerOptions::new(Bins::from_f64(0.0, 0.125, 40).unwrap())
            .with_max_bounces(2)
            .with_max_levels(3)
            .with_tolerance(1e-9),
    )
    .unwrap();
    let s1 = d.layer(1).unwrap().diffused;
    assert!((s1 - 0.5 * (-1.0f64).exp()).abs() < 1e-12, "S_1 = {s1}");
    let b = 0.5 * 0.5 * (-1.0f64).exp();
    let n = 20_000;
    let (a0, a1) = (-PI / 4.0, PI / 4.0);
    let hh = (a1 - a0) / n as f64;
    let g = |t: f64| 0.5 * b * (-mu / t.cos()).exp();
    let mut simpson = g(a0) + g(a1);
    for i in 1..n {
        simpson += g(a0 + i as f64 * hh) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    simpson *= hh / 3.0;
    let l1 = d.layer(1).unwrap();
    let t1 = total(&d, 1);
    // The model attenuates each piece at its midpoint's distance (pieces lie within one
    // grid step): within the stated error plus 10⁻⁴ relative.
    assert!(
        (t1 - simpson).abs() <= l1.error + 1e-4 * simpson,
        "{t1} vs {simpson} ± {}",
        l1.error
    );
    assert!(t1 < PI / 16.0 * (-1.0f64).exp());
}

#[test]
fn absorbing_box_ledger() {
    // A closed box in an absorbing medium (μ = 1/4) with a mirror wall: the medium's
    // absorption is booked, the ledger balances, and S_2 < ρ·S_1 (the legs lose energy).
    let spec = mirror_box((1, 1)).spec().clone().ambient(MediumProperties {
        index: ratio(1, 1),
        absorption: ratio(1, 4),
    });
    let scene = spec.build().unwrap();
    let d = diffuse_layers(&scene, &box_opts(80)).unwrap();
    assert!(
        d.ledger.imbalance().abs() < 1e-12,
        "{} {:?}",
        d.ledger.imbalance(),
        d.ledger
    );
    assert!(d.ledger.absorbed_medium > 0.0);
    let (s1, s2) = (d.layer(1).unwrap().diffused, d.layer(2).unwrap().diffused);
    assert!(s2 < 0.5 * s1 && s2 > 0.5 * s1 * (-0.25f64 * 8f64.sqrt() * 2.0).exp());
}

#[test]
fn refused_materials() {
    // A thin sheet that transmits: specular transmission between diffuse bounces is not
    // computed, the error names the segment and the material.
    let scene = SceneSpec::new("sheet")
        .segment(lam("floor", (-2, 0), (2, 0)))
        .segment(SegmentSpec::new(
            "sheet",
            Point::new_i(-2, 2),
            Point::new_i(2, 2),
            Material::thin(ratio(1, 4), ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(1, 1),
        )))
        .build()
        .unwrap();
    let bins = Bins::from_f64(0.0, 0.25, 40).unwrap();
    let e = diffuse_layers(&scene, &LayerOptions::new(bins.clone())).unwrap_err();
    assert!(
        e.to_string().contains("segments[1] (sheet): material thin"),
        "{e}"
    );
    // A bad specular depth is named.
    let e = diffuse_layers(&scene, &LayerOptions::new(bins).with_specular_depth(9)).unwrap_err();
    assert!(e.to_string().contains("specular_depth = 9"), "{e}");
}

#[test]
fn render_route_with_a_mirror() {
    // The layers of the mirror box through the shared render path: the tracer hands the
    // first diffuse arrivals (directly and through the mirror) to the layers, whose model
    // receives the same energy through the emitter's image, and the ledger still balances
    // with the layers' accounts booked.
    let scene = mirror_box((1, 2));
    let budget = tprf::Budget::new()
        .with_max_bounces(4)
        .with_horizon(ratio(20, 1));
    let r = render(
        &scene,
        &RenderOptions::new(budget.clone()).with_diffuse_layers(box_opts(80)),
    )
    .unwrap();
    let d = r.diffuse.as_ref().unwrap();
    assert_eq!(d.layers.len(), 4);
    assert!(r.balanced(), "imbalance {}", r.ledger().imbalance());
    let r0 = render(&scene, &RenderOptions::new(budget)).unwrap();
    let received: f64 = d.ledger.received.iter().sum();
    assert!(
        (received - r0.ledger().diffused()).abs() < 1e-12 * received,
        "{received} vs {}",
        r0.ledger().diffused()
    );
}
