//! The two-bounce diffuse layer by nested adaptive integration
//! (`tprf::plane::diffuse::two_bounce_layer`): against the panel radiosity's layer 2 on the
//! seed's 2D world (the nested-integration check of k = 2), against the independent
//! Monte Carlo on a partially occluded scene, a hand-derived onset (time and density), and
//! reciprocity.
//!
//! Monte Carlo agreement is asked within k = 4 standard errors per bin plus the layer's
//! stated error: the run is seeded (seed 11, not tuned), so the test is deterministic; for a
//! correct pair of solvers one bin exceeds 4σ with probability 6·10⁻⁵ (normal approximation:
//! thousands of scoring paths per scored bin here), so across the ~60 bins a false failure
//! has odds of about 1 in 250 for a fresh seed.

use tprf::plane::diffuse::{
    diffuse_layers, two_bounce_layer, LayerOptions, NestedOptions, NestedStop,
};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::sensor::Bins;

fn pt(x: (i64, i64), y: (i64, i64)) -> Point {
    Point::new(ratio(x.0, x.1), ratio(y.0, y.1))
}

/// Two facing Lambertian walls x = ∓d (half length `half`, albedo 1/2, fronts facing in),
/// a point source of energy 1 at `e` and a fluence observer at `o`, plus `extra` segments.
fn walls(d: i64, half: i64, e: Point, o: Point, extra: Vec<SegmentSpec>) -> Scene {
    let h = ratio(1, 2);
    let mut spec = SceneSpec::new("walls")
        .segment(SegmentSpec::new(
            "left",
            Point::new_i(-d, half),
            Point::new_i(-d, -half),
            Material::lambertian(h.clone()),
        ))
        .segment(SegmentSpec::new(
            "right",
            Point::new_i(d, -half),
            Point::new_i(d, half),
            Material::lambertian(h),
        ));
    for s in extra {
        spec = spec.segment(s);
    }
    spec.emitter(Emitter::point("light", e))
        .observer(Observer::Point(PointObserver::fluence("eye", o)))
        .build()
        .unwrap()
}

#[test]
fn seed_world_agrees_with_the_panel_layer_2() {
    // The seed's 2D world as in tests/plane_multibounce.rs: walls x = ±2, y ∈ [−20, 20],
    // light at the centre, eye at (1, 0). The panel model run fine (4 levels, finest 640
    // panels of 1/8 and step 1/32) against the nested layer at tolerance 10⁻⁵: per bin
    // within the two stated errors plus the panels' relative L1 error of the bin (below),
    // in L1 and in total within the stated L1 errors.
    let scene = walls(2, 20, Point::new_i(0, 0), Point::new_i(1, 0), vec![]);
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let n = two_bounce_layer(
        &scene,
        &NestedOptions::new(bins.clone()).with_tolerance(1e-5),
    )
    .unwrap();
    assert_eq!(n.stop, NestedStop::Converged);
    assert!(n.error <= 1e-5 * n.norm());
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins)
            .with_max_bounces(2)
            .with_tolerance(1e-9)
            .with_initial_panel(1.0)
            .with_substeps(2)
            .with_max_levels(4),
    )
    .unwrap();
    let p = d.layer(2).unwrap();
    // Per bin, within the two stated per-bin errors plus the panel layer's stated relative
    // L1 error times the bin's value. (The panel's per-bin estimate |Δ| between its last two
    // levels passes through zero where its aliasing error changes sign from bin to bin, so
    // alone it does not bound every bin: measured here, 18 of the 66 non-empty bins exceed n_err + p_err,
    // by up to 4.7× in the tail, where |Δ| ~ 10⁻⁴ of the bin; see note10c.)
    let rel = p.error / p.norm();
    assert!(rel < 0.01, "panel relative L1 error {rel}");
    for (b, ((&x, &ex), (&y, &ey))) in n.binned[0]
        .iter()
        .zip(&n.bin_error[0])
        .zip(p.binned[0].iter().zip(&p.bin_error[0]))
        .enumerate()
    {
        assert!(
            (x - y).abs() <= ex + ey + rel * y.abs() + 1e-15,
            "bin {b}: nested {x} ± {ex}, panels {y} ± {ey} (relative {rel})"
        );
    }
    // In L1 the two agree within the panels' stated L1 error, which the nested layer
    // resolves (its own is 10⁻⁵ of the norm, the panels' ~4·10⁻³).
    let dist: f64 = n.binned[0]
        .iter()
        .zip(&p.binned[0])
        .map(|(a, b)| (a - b).abs())
        .sum();
    assert!(
        dist <= p.error + n.error,
        "L1 {dist} vs {} + {}",
        p.error,
        n.error
    );
    assert!(n.error < 0.01 * p.error);
    // Totals to the panels' stated L1 error.
    let pt: f64 = p.binned[0].iter().sum();
    assert!((n.norm() - pt).abs() <= p.error + n.error);
}

#[test]
fn partially_occluded_scene_agrees_with_monte_carlo() {
    // Walls x = ±2 (y ∈ [−10, 10]); a black occluder x = −1, y ∈ [1, 4] shadows part of
    // the left wall from the light, part of the left wall from the eye, and some paths
    // between the walls; a second one, tilted, at the right: visibility on both levels.
    let occ = vec![
        SegmentSpec::new(
            "blind",
            Point::new_i(-1, 1),
            Point::new_i(-1, 4),
            Material::Black,
        ),
        SegmentSpec::new(
            "tilted",
            pt((3, 2), (-3, 1)),
            pt((1, 1), (-1, 2)),
            Material::Black,
        ),
    ];
    let scene = walls(2, 10, Point::new_i(0, 0), Point::new_i(1, 0), occ);
    let bins = Bins::from_f64(0.0, 0.5, 60).unwrap();
    let n = two_bounce_layer(
        &scene,
        &NestedOptions::new(bins.clone()).with_tolerance(1e-4),
    )
    .unwrap();
    assert_eq!(n.stop, NestedStop::Converged);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 400_000,
            seed: 11,
            max_bounces: 2,
            detector: 0.0,
            bins: bins.clone(),
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let mut scored = 0;
    for (b, ((&m, &s), (&v, &e))) in c.layers[2]
        .iter()
        .zip(&c.layer_std_error[2])
        .zip(n.binned[0].iter().zip(&n.bin_error[0]))
        .enumerate()
    {
        assert!(
            (m - v).abs() <= 4.0 * s + e + 1e-15,
            "bin {b}: Monte Carlo {m} ± {s}, nested {v} ± {e}"
        );
        if s > 0.0 {
            scored += 1;
        }
    }
    assert!(scored > 40, "{scored} bins scored");
    // The occluders matter: the unoccluded layer differs from the MC by far more than 4σ
    // in total (so the agreement above checks the visibility, not only the kernel).
    let open = walls(2, 10, Point::new_i(0, 0), Point::new_i(1, 0), vec![]);
    let o = two_bounce_layer(&open, &NestedOptions::new(bins).with_tolerance(1e-3)).unwrap();
    let mc_total: f64 = c.layers[2].iter().sum();
    let mc_se = c.layer_std_error[2]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    assert!((o.norm() - mc_total).abs() > 20.0 * mc_se);
    assert!((n.norm() - mc_total).abs() <= 4.0 * mc_se + n.error);
}

#[test]
fn onset_time_and_density_derived_by_hand() {
    // Walls x = ∓d (d = 1, half length 10, ρ = 1/2), light e = (0, −h), fluence eye
    // o = (0, h), h = 1, I = 1/2π.
    //
    // Onset: the shortest path e → left wall → right wall → o unfolds (mirror the eye in the
    // right wall, then in the left) into the straight line from (0, −h) to (−4d, h): length
    // t₀ = 2√(4d² + h²). It hits the walls at a = (−d, −h/2), b = (d, h/2), with legs
    // ℓ₁ = √(d² + h²/4), ℓ₂ = 2ℓ₁, ℓ₃ = ℓ₁, all at the angle θ to the walls' normal with
    // c = cos θ = d/ℓ₁. The other order (right wall first) is the mirror image x → −x: the
    // same t₀ and density.
    //
    // Density just after t₀: h(t₀⁺) = g* · dA/dτ, where g* is the integrand at the optimum
    // (per unit y_a, y_b) and A(τ) the area of {L − t₀ < τ} ≈ {½ yᵀHy < τ}, so
    // dA/dτ = 2π/√det H. A distance r to a point sliding along a wall has d²r/dy² = c²/r, so
    // H = c²·[[1/ℓ₁ + 1/ℓ₂, −1/ℓ₂], [−1/ℓ₂, 1/ℓ₂ + 1/ℓ₃]] = (c²/ℓ₁)[[3/2, −1/2], [−1/2, 3/2]],
    // det H = 2c⁴/ℓ₁², dA/dτ = √2·π·ℓ₁/c². The integrand: E(a) = I c/ℓ₁, then (ρ/2)·c·c/ℓ₂,
    // then (ρ/2)·c/ℓ₃ (fluence): g* = Iρ²c⁴/(8ℓ₁³). Per order h = √2πIρ²c²/(8ℓ₁²); both
    // orders, I = 1/2π: h(t₀⁺) = √2·ρ²·c²/(8ℓ₁²) = √2ρ²d²/(8ℓ₁⁴).
    // d = h = 1: ℓ₁ = √5/2, ℓ₁⁴ = 25/16, t₀ = 2√5, h(t₀⁺) = 2√2ρ²/25 = √2/50.
    //
    // The density is smooth in t after t₀ (the level sets of a smooth function near a
    // non-degenerate 2D minimum), so the mean over [t₀, t₀ + w) is h(t₀⁺) + O(w), and the
    // Richardson combination 2·m(w)/w − m(2w)/(2w) is h(t₀⁺) + O(w²).
    let scene = walls(1, 10, Point::new_i(0, -1), Point::new_i(0, 1), vec![]);
    let t0 = 2.0 * 5f64.sqrt();
    let h0 = 2f64.sqrt() / 50.0;
    let w = 1e-3;
    let bins = Bins::from_f64(t0 - w, w, 3).unwrap();
    let n = two_bounce_layer(&scene, &NestedOptions::new(bins).with_tolerance(1e-8)).unwrap();
    let m = &n.binned[0];
    // Nothing before t₀ (to rounding: t₀ is rounded to f64).
    assert!(m[0] <= 1e-12 * h0 * w, "before the onset: {}", m[0]);
    assert!(m[1] > 0.0);
    let m1 = m[1] / w;
    let m2 = (m[1] + m[2]) / (2.0 * w);
    let rich = 2.0 * m1 - m2;
    assert!(
        (rich - h0).abs() <= 1e-4 * h0,
        "Richardson {rich} vs h(t0+) {h0} (means {m1}, {m2})"
    );
    // And the plain mean is within O(w) of it.
    assert!((m1 - h0).abs() <= 1e-2 * h0, "mean {m1} vs {h0}");
}

#[test]
fn reciprocity_swapping_emitter_and_meter() {
    // Swap a point emitter and a fluence observer (both isotropic, energy 1): the flatland
    // kernel cos θa cos θb / r is symmetric and each end's factor (I cos θ/r with I = 1/2π
    // against the meter's cos θ/r, times 1/2π of the reverse emitter) matches, so the
    // two-bounce response is the same function of time both ways.
    let (a, b) = (pt((-1, 1), (1, 2)), pt((1, 2), (-1, 1)));
    let fwd = walls(2, 5, a.clone(), b.clone(), vec![]);
    let bwd = walls(2, 5, b, a, vec![]);
    let opts = NestedOptions::new(Bins::from_f64(0.0, 0.5, 60).unwrap()).with_tolerance(1e-6);
    let f = two_bounce_layer(&fwd, &opts).unwrap();
    let g = two_bounce_layer(&bwd, &opts).unwrap();
    for (i, ((x, ex), (y, ey))) in f.binned[0]
        .iter()
        .zip(&f.bin_error[0])
        .zip(g.binned[0].iter().zip(&g.bin_error[0]))
        .enumerate()
    {
        assert!(
            (x - y).abs() <= ex + ey + 1e-15,
            "bin {i}: {x} ± {ex} vs {y} ± {ey}"
        );
    }
    let (tf, tg) = (f.norm(), g.norm());
    assert!(tf > 0.0 && (tf - tg).abs() <= 1e-6 * tf, "{tf} vs {tg}");
}

#[test]
fn bad_options_and_scenes_are_errors() {
    let scene = walls(2, 20, Point::new_i(0, 0), Point::new_i(1, 0), vec![]);
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let e = two_bounce_layer(
        &scene,
        &NestedOptions::new(bins.clone()).with_tolerance(0.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("tolerance = 0"), "{e}");
    let e = two_bounce_layer(
        &scene,
        &NestedOptions::new(bins.clone()).with_inner_tolerance(f64::NAN),
    )
    .unwrap_err();
    assert!(e.to_string().contains("inner_tolerance = NaN"), "{e}");
    // A budget of no subdivisions stops at once and says so.
    let l = two_bounce_layer(
        &scene,
        &NestedOptions::new(bins.clone())
            .with_tolerance(1e-12)
            .with_max_subdivisions(0),
    )
    .unwrap();
    assert_eq!((l.stop, l.subdivisions), (NestedStop::SubdivisionLimit, 0));
    let mirror = walls(
        2,
        20,
        Point::new_i(0, 0),
        Point::new_i(1, 0),
        vec![SegmentSpec::new(
            "m",
            Point::new_i(-1, 1),
            Point::new_i(1, 1),
            Material::mirror(ratio(1, 2)),
        )],
    );
    let e = two_bounce_layer(&mirror, &NestedOptions::new(bins)).unwrap_err();
    assert!(e.to_string().contains("material mirror"), "{e}");
}
