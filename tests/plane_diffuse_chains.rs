//! Mixed chains of the 2D diffuse single bounce: specular reflections after the diffuse
//! bounce (the observer's image, a virtual observer), two reflections before it (an image of
//! an image, including the corner-reflector pitfall), thin-sheet transmission on a leg,
//! agreement with the independent Monte Carlo tracer, the steady state through the mirror by
//! an independent angular quadrature, and the `omitted` list in the render report.
//!
//! Every expected value is derived by hand in a comment or computed independently here.

use std::f64::consts::PI;
use tprf::plane::diffuse::{single_bounce_chains, single_bounce_terms, ChainOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::response::{BreakpointKind, Continuous};
use tprf::scalar::ratio;
use tprf::sensor::{Bins, Envelope, Kernel, Sensor};

fn dirac() -> Kernel {
    Kernel::new(&[Envelope::Dirac]).unwrap()
}

fn xy(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// The terms of a channel whose (virtual) source and observer are `a` and `b`.
fn with_ends(terms: &[Continuous], a: [f64; 2], b: [f64; 2]) -> Vec<&Continuous> {
    terms
        .iter()
        .filter(|t| {
            let p = t.term.parameters();
            xy(&p["source"]) == a && xy(&p["observer"]) == b
        })
        .collect()
}

fn pieces(t: &Continuous) -> Vec<(f64, f64, f64)> {
    t.term.parameters()["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| {
            (
                q["s0"].as_f64().unwrap(),
                q["s1"].as_f64().unwrap(),
                q["factor"].as_f64().unwrap(),
            )
        })
        .collect()
}

/// A Lambertian floor y = 0, x ∈ [−4, 4] (ρ = 1/2), a mirror (R = 3/4) y = 2, x ∈ [0, 2],
/// the emitter at (−1, 1) (a point, or a cone pointing down), a fluence observer
/// at (1, 1).
///
/// Diffuse then mirror: the observer's image in the mirror is b' = (1, 3). The ray from a
/// floor point x towards b' meets y = 2 at x/3 + 2/3, inside the mirror for x ∈ (−2, 4):
/// the window cuts the floor at x = −2, s = 1/4. With the source's image in the floor
/// (−1, −1), the Fermat point is where the line to (1, 3) meets y = 0: x* = −1/2, inside,
/// and L(x*) = |(1, 3) − (−1, −1)| = √20 = 2√5.
fn mirror_after_scene(cone: bool) -> Scene {
    let e = if cone {
        // Directions counter-clockwise from (−1, −2) to (1, −1), downwards: they light the
        // floor x ∈ (−3/2, 0) and never meet the mirror.
        Emitter::cone(
            "e",
            Point::new_i(-1, 1),
            Point::new_i(-1, -2),
            Point::new_i(1, -1),
        )
    } else {
        Emitter::point("e", Point::new_i(-1, 1))
    };
    SceneSpec::new("diffuse then mirror")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(0, 2),
            Point::new_i(2, 2),
            Material::mirror(ratio(3, 4)),
        ))
        .emitter(e)
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(1, 1),
        )))
        .build()
        .unwrap()
}

/// g(x) per unit x of the diffuse-then-mirror chain of [`mirror_after_scene`] (REFERENCE §5
/// with the image observer (1, 3)): (ρ/2)·I·R·(cos θin/r_a)·(cos θout/r_b), cos θin/r_a =
/// 1/((x + 1)² + 1) (height 1), cos θout/r_b = 3/((x − 1)² + 9) (height 3).
fn g_after(x: f64) -> f64 {
    let i = 1.0 / (2.0 * PI);
    0.5 * 0.5 * i * 0.75 / ((x + 1.0).powi(2) + 1.0) * 3.0 / ((x - 1.0).powi(2) + 9.0)
}

fn l_after(x: f64) -> f64 {
    ((x + 1.0).powi(2) + 1.0).sqrt() + ((x - 1.0).powi(2) + 9.0).sqrt()
}

#[test]
fn a_mirror_after_the_diffuse_bounce_is_the_observers_image() {
    let scene = mirror_after_scene(false);
    let set = single_bounce_terms(&scene, None).unwrap();
    let terms = &set.channels[0];
    let via = with_ends(terms, [-1.0, 1.0], [1.0, 3.0]);
    assert_eq!(via.len(), 1);
    let t = via[0];
    assert_eq!(t.bounces, Some(2));
    // The mirror window: s ∈ (1/4, 1], one piece.
    assert_eq!(pieces(t), vec![(0.25, 1.0, 1.0)]);
    // Coefficient ρ·R = 1/2 · 3/4.
    assert_eq!(t.term.parameters()["coefficient"].as_f64(), Some(0.375));
    // Onset at the Fermat point, a singularity, at 2√5.
    let b = t.term.breakpoints();
    assert_eq!(b[0].kind, BreakpointKind::Singularity);
    let t0 = 2.0 * 5f64.sqrt();
    assert!((b[0].time - t0).abs() < 1e-12, "{}", b[0].time);
    // The onset coefficient: near x*, L ≈ t0 + L''(x − x*)²/2 with L'' = Σ h²/r³ =
    // 1/(√5/2)³ + 9/((3/2)√5)³ = 32/(15√5); two roots, each with |dL/dx| = √(2L''(t − t0)),
    // so h(t)·√(t − t0) → 2·g(x*)/√(2L'') = g(x*)·√(2/L''), g(x*) = (ρ/2)·I·R·(4/5)·(4/15).
    let i = 1.0 / (2.0 * PI);
    let g = 0.25 * i * 0.75 * (4.0 / 5.0) * (4.0 / 15.0);
    assert!((g - g_after(-0.5)).abs() < 1e-15);
    let lpp = 32.0 / (15.0 * 5f64.sqrt());
    let c = g * (2.0 / lpp).sqrt();
    let eps = 1e-8;
    let got = t.term.density(t0 + eps) * eps.sqrt();
    assert!((got / c - 1.0).abs() < 1e-5, "{got} vs {c}");
    // The window cut is a jump at L(−2) = √2 + √18, and the end at L(4) = √26 + √18.
    let jump = 2f64.sqrt() + 18f64.sqrt();
    assert!(b
        .iter()
        .any(|p| p.kind == BreakpointKind::Jump && (p.time - jump).abs() < 1e-12));
    let end = b.last().unwrap();
    assert_eq!(end.kind, BreakpointKind::End);
    assert!((end.time - (26f64.sqrt() + 18f64.sqrt())).abs() < 1e-12);

    // Its mass, in all and per time bin, against brute-force integration over the floor:
    // the midpoint rule on x ∈ (−2, 4) with 3·10⁶ points, each point's g·dx put in the bin
    // of its L(x) (the discretisation error per bin is about g·dx at each bin edge).
    let n = 3_000_000usize;
    let dx = 6.0 / n as f64;
    let (start, width, nb) = (4.0, 0.125, 24usize);
    let mut brute = vec![0.0; nb];
    let mut total = 0.0;
    for k in 0..n {
        let x = -2.0 + (k as f64 + 0.5) * dx;
        let m = g_after(x) * dx;
        total += m;
        let bin = ((l_after(x) - start) / width).floor();
        if bin >= 0.0 && (bin as usize) < nb {
            brute[bin as usize] += m;
        }
    }
    let m = t.term.mass().unwrap();
    assert!(m.error < 1e-10 * m.value);
    assert!((m.value - total).abs() < 1e-9 * total, "{m:?} vs {total}");
    let gmax = g_after(-0.5);
    let mut scored = 0;
    for (k, want) in brute.iter().enumerate() {
        let a = start + k as f64 * width;
        let got = t.term.mass_in(&dirac(), (a, a + width)).unwrap();
        assert!(
            (got.value - want).abs() <= got.error + 4.0 * gmax * dx,
            "bin {k}: {got:?} vs {want}"
        );
        if *want > 0.0 {
            scored += 1;
        }
    }
    assert!(scored >= 10, "{scored}");
}

#[test]
fn mirror_chains_integrate_to_the_steady_state_seen_through_the_mirror() {
    // The steady-state reading of the fluence observer (1, 1) by way of the mirror, by an
    // independent quadrature over the directions θ it looks in (not over the floor): the
    // ray (cos θ, sin θ) from (1, 1) meets the mirror y = 2 at m = 1 + cot θ ∈ (0, 2), i.e.
    // θ ∈ (π/4, 3π/4), and after the reflection the floor at x(θ) = 3m − 2 = 1 + 3 cot θ.
    // The radiance it sees is R·(ρ/2)·E(x), with E(x) the irradiance of the floor:
    // - lit directly: E = I·1/((x + 1)² + 1) (chain diffuse → mirror, bounce count 2);
    // - lit by way of the mirror (image source (−1, 3); its ray to x meets y = 2 at
    //   −1 + (x + 1)/3, inside for x ∈ (2, 8)): E = R·I·3/((x + 1)² + 9) for x > 2
    //   (chain mirror → diffuse → mirror, bounce count 3).
    let scene = mirror_after_scene(false);
    let set = single_bounce_terms(&scene, None).unwrap();
    let terms = &set.channels[0];
    let (rho, r, i) = (0.5, 0.75, 1.0 / (2.0 * PI));
    let x_of = |th: f64| 1.0 + 3.0 / th.tan();
    let simpson = |f: &dyn Fn(f64) -> f64, a: f64, b: f64| {
        let n = 20_000;
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for k in 1..n {
            s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    };
    let direct = |th: f64| {
        let x = x_of(th);
        r * 0.5 * rho * i / ((x + 1.0).powi(2) + 1.0)
    };
    let want2 = simpson(&direct, PI / 4.0, 3.0 * PI / 4.0);
    let after = with_ends(terms, [-1.0, 1.0], [1.0, 3.0]);
    let got2 = after[0].term.mass().unwrap();
    assert!(
        (got2.value - want2).abs() < 1e-10 * want2,
        "{got2:?} vs {want2}"
    );
    // x(θ) ∈ (2, 4) (the floor's end) for cot θ ∈ (1/3, 1): θ ∈ (π/4, atan 3).
    let both = |th: f64| {
        let x = x_of(th);
        r * 0.5 * rho * r * i * 3.0 / ((x + 1.0).powi(2) + 9.0)
    };
    let want3 = simpson(&both, PI / 4.0, 3f64.atan());
    let b3 = with_ends(terms, [-1.0, 3.0], [1.0, 3.0]);
    assert_eq!(b3.len(), 1);
    assert_eq!(b3[0].bounces, Some(3));
    let got3 = b3[0].term.mass().unwrap();
    assert!(
        (got3.value - want3).abs() < 1e-10 * want3,
        "{got3:?} vs {want3}"
    );
    // Exactly four chains light the observer: direct, mirror before, mirror after, both.
    assert_eq!(terms.len(), 4);
    let mut counts: Vec<u32> = terms.iter().map(|t| t.bounces.unwrap()).collect();
    counts.sort();
    assert_eq!(counts, vec![1, 2, 2, 3]);
    // A bounce budget of 2 leaves the three-bounce chain out (and says nothing is
    // omitted: the budget is the user's).
    let set2 = single_bounce_chains(&scene, &ChainOptions::new(None, Some(2))).unwrap();
    assert_eq!(set2.channels[0].len(), 3);
    assert!(set2.omitted.is_empty(), "{:?}", set2.omitted);
}

/// A corner of two mirrors above a floor: the ceiling y = 2, x ∈ [−2, 2] (R = 3/4), the wall
/// x = 2, y ∈ [0, 2] (R = 1/2), the floor y = 0, x ∈ [−2, 2] (ρ = 1/2), the emitter (0, 1),
/// a fluence observer (1, 1).
///
/// Ceiling then wall: the emitter's image in the ceiling is (0, 3), and its image in the
/// wall (4, 3). The wall then the ceiling gives the same point ((0, 1) → (4, 1) → (4, 3)):
/// the corner-reflector pitfall. With the observer's image in the floor (1, −1), the Fermat
/// point is where the line from (4, 3) to (1, −1) meets y = 0: x* = 7/4, L = 5. There the
/// real path is x* → (2, 1/3) on the wall → (3/4, 2) on the ceiling → (0, 1): the ceiling
/// first. The other order's last leg, towards (4, 3), meets y = 2 at x = x/3 + 8/3 > 2 for
/// every floor point: never real.
fn corner_scene() -> Scene {
    SceneSpec::new("corner")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-2, 0),
            Point::new_i(2, 0),
            Material::lambertian(ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "ceiling",
            Point::new_i(-2, 2),
            Point::new_i(2, 2),
            Material::mirror(ratio(3, 4)),
        ))
        .segment(SegmentSpec::new(
            "wall",
            Point::new_i(2, 0),
            Point::new_i(2, 2),
            Material::mirror(ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(1, 1),
        )))
        .build()
        .unwrap()
}

#[test]
fn two_mirrors_before_the_diffuse_bounce_are_an_image_of_an_image() {
    let scene = corner_scene();
    let set = single_bounce_terms(&scene, None).unwrap();
    let via = with_ends(&set.channels[0], [4.0, 3.0], [1.0, 1.0]);
    // One term, not two: only one order is a real path.
    assert_eq!(
        via.len(),
        1,
        "{:?}",
        via.iter().map(|t| pieces(t)).collect::<Vec<_>>()
    );
    let t = via[0];
    assert_eq!(t.bounces, Some(3));
    // Coefficient ρ·R_ceiling·R_wall = 1/2 · 3/4 · 1/2.
    assert_eq!(t.term.parameters()["coefficient"].as_f64(), Some(0.1875));
    // Valid over the whole floor: from x the line to (4, 3) meets the wall at height
    // 3(2 − x)/(4 − x) ∈ (0, 2), then the line to (0, 3) meets the ceiling at
    // x = 2/(3 − y) ∈ (2/3, 2).
    assert_eq!(pieces(t), vec![(0.0, 1.0, 1.0)]);
    let b = t.term.breakpoints();
    assert_eq!(b[0].kind, BreakpointKind::Singularity);
    assert!((b[0].time - 5.0).abs() < 1e-12, "{}", b[0].time);
    assert!((t.term.support().0 - 5.0).abs() < 1e-12);
    // The onset coefficient (as in the mirror-after test): r_a = 15/4, r_b = 5/4,
    // cos θ = 4/5 on both legs, L'' = 3²/r_a³ + 1²/r_b³ = 2304/3375,
    // g(x*) = (ρ/2)·I·R_c·R_w·(4/5)/(15/4)·(4/5)/(5/4), C = g·√(2/L'').
    let i = 1.0 / (2.0 * PI);
    let g = 0.25 * i * 0.375 * (16.0 / 75.0) * (16.0 / 25.0);
    let c = g * (2.0 * 3375.0 / 2304.0f64).sqrt();
    let eps = 1e-8;
    let got = t.term.density(5.0 + eps) * eps.sqrt();
    assert!((got / c - 1.0).abs() < 1e-5, "{got} vs {c}");
}

#[test]
fn a_thin_sheet_on_a_leg_passes_its_transmittance() {
    // The floor y = 0, x ∈ [−4, 4] (ρ = 1/2), a sheet y = 1, x ∈ [−1/2, 1/2] (its front,
    // the left of (−1/2, 1) → (1/2, 1), faces up: R = 1/4, T = 1/2 from the front, T = 1/4
    // from the back), the emitter (0, 2), a fluence observer (2, 2) (the blocker scene of
    // tests/plane_diffuse.rs with a sheet instead). From the emitter the sheet covers
    // s ∈ (3/8, 5/8), crossed downwards from the front (T = 1/2), and from the observer
    // s ∈ (1/8, 3/8) (derived there), crossed upwards from the back (T = 1/4). Those parts
    // are seen through one crossing (bounce count 2), the rest directly.
    let scene = SceneSpec::new("sheet")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "sheet",
            Point::new(ratio(-1, 2), ratio(1, 1)),
            Point::new(ratio(1, 2), ratio(1, 1)),
            Material::Thin {
                from_front: Coefficients::new(ratio(1, 4), ratio(1, 2)),
                from_back: Coefficients::new(ratio(1, 4), ratio(1, 4)),
            },
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(2, 2),
        )))
        .build()
        .unwrap();
    let set = single_bounce_terms(&scene, None).unwrap();
    let direct = with_ends(&set.channels[0], [0.0, 2.0], [2.0, 2.0]);
    assert_eq!(direct.len(), 2);
    let one = direct.iter().find(|t| t.bounces == Some(1)).unwrap();
    let two = direct.iter().find(|t| t.bounces == Some(2)).unwrap();
    assert_eq!(pieces(one), vec![(0.0, 0.125, 1.0), (0.625, 1.0, 1.0)]);
    assert_eq!(pieces(two), vec![(0.125, 0.375, 0.25), (0.375, 0.625, 0.5)]);
    // The sheet's reflections are chains too: the emitter's image (0, 0) lies on the
    // floor's line and lights nothing; the observer's image (2, 0) too.
    assert!(set.channels[0].iter().all(|t| {
        let p = t.term.parameters();
        xy(&p["source"]) == [0.0, 2.0] && xy(&p["observer"]) == [2.0, 2.0]
    }));
}

fn check(mc: &[f64], se: &[f64], det: &[f64], what: &str) -> usize {
    let mut scored = 0;
    for (k, ((m, s), d)) in mc.iter().zip(se).zip(det).enumerate() {
        assert!(
            (m - d).abs() <= 4.0 * s + 1e-12 * d.abs().max(1e-300),
            "{what}: bin {k}: Monte Carlo {m} ± {s} vs deterministic {d}"
        );
        if *s > 0.0 {
            scored += 1;
        }
    }
    scored
}

fn layer(r: &PlaneRender, k: u32, bins: &Bins) -> Vec<f64> {
    let sensor = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.clone().into()).unwrap();
    let parts: Vec<_> = r.render.tprfs[0]
        .continuous
        .iter()
        .filter(|c| c.bounces == Some(k))
        .cloned()
        .collect();
    sensor
        .expected(&tprf::response::WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &parts,
        ))
        .unwrap()
        .values
}

/// Agreement is asked within k = 4 standard errors per bin (plus a rounding allowance), as in
/// tests/plane_montecarlo.rs: the runs are seeded, so each test is deterministic; for a
/// correct tracer one bin deviates by more than 4σ with probability 6·10⁻⁵ (normal
/// approximation: hundreds of scoring paths per bin), so over the 14 bins here a false
/// failure has odds of about 1 in 1000 for a fresh seed. The seed (7) is not tuned.
/// The Monte Carlo scores light that leaves a mirror with its detector estimator (a disc of
/// diameter 0.1 for a fluence meter); its bias, O((0.05/r)²) with r ≥ 2.5 the unfolded
/// distance, is below 4·10⁻⁴ relative, far below the standard errors — as long as no window
/// edge seen through the mirror falls on the lit part: a disc point sees the mirror's end at
/// another floor point, which blurs that edge to first order in the width. So the lit part
/// (the cone's, whose edges are on the floor itself) lies inside the mirror's window.
#[test]
fn diffuse_then_mirror_agrees_with_monte_carlo() {
    // The cone emitter never meets the mirror directly, so Monte Carlo's two-bounce layer is
    // the diffuse-then-mirror chain alone (the floor x ∈ (−3/2, 0), inside the mirror's
    // window x ∈ (−2, 4); its Fermat point x = −1/2 inside: the onset singularity at
    // 2√5 ≈ 4.47, the end at L(−3/2) = √(5/4) + √(61/4) ≈ 5.02).
    let scene = mirror_after_scene(true);
    let bins = Bins::from_f64(4.4, 0.05, 14).unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let det2 = layer(&r, 2, &bins);
    assert!(r.render.tprfs[0]
        .continuous
        .iter()
        .all(|c| c.bounces != Some(3)));
    let mc = trace(
        &scene,
        &McOptions {
            paths: 1_000_000,
            seed: 7,
            max_bounces: 2,
            detector: 0.1,
            bins: bins.clone(),
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let scored = check(
        &c.layers[2],
        &c.layer_std_error[2],
        &det2,
        "diffuse then mirror",
    );
    assert!(scored >= 10, "{scored}");
    // The totals agree within 4σ of the sum (bins are independent sums over paths, so the
    // variances add up to a small overestimate, the bins being positively correlated only
    // through paths that score twice, which a flat floor and one mirror do not allow).
    let (m, d): (f64, f64) = (c.layers[2].iter().sum(), det2.iter().sum());
    let s: f64 = c.layer_std_error[2]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    assert!((m - d).abs() <= 4.0 * s, "{m} ± {s} vs {d}");
    assert!(s < 0.1 * d, "{s} vs {d}");
}

#[test]
fn omitted_chains_are_listed_in_the_render_report() {
    let floor = || {
        SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(ratio(1, 2)),
        )
    };
    let observer = || Observer::Point(PointObserver::fluence("o", Point::new_i(2, 2)));
    let report = |scene: &Scene, budget: tprf::Budget| {
        let r = render(scene, &RenderOptions::new(budget.clone())).unwrap();
        let rep = report::render_report(scene, &budget, &r).unwrap();
        let json: serde_json::Value = serde_json::from_str(&rep.to_json()).unwrap();
        // The report reads back as written, with or without the list.
        assert_eq!(
            tprf::io::RenderReport::from_json(&rep.to_json()).unwrap(),
            rep
        );
        json["stop"]["omitted"].clone()
    };
    // A plain diffuse scene: nothing omitted, and no `omitted` field at all.
    let plain = SceneSpec::new("plain")
        .segment(floor())
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(observer())
        .build()
        .unwrap();
    assert!(report(&plain, tprf::Budget::new()).is_null());
    // A dielectric block: its refraction on the legs is not computed.
    let glass = SceneSpec::new("glass")
        .segment(floor())
        .polygon(PolygonSpec {
            name: "glass".into(),
            vertices: vec![
                Point::new_i(3, 1),
                Point::new_i(4, 1),
                Point::new_i(4, 2),
                Point::new_i(3, 2),
            ],
            closed: true,
            material: Material::Dielectric,
            medium: Some(MediumProperties::clear(ratio(3, 2))),
        })
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(observer())
        .build()
        .unwrap();
    let o = report(&glass, tprf::Budget::new().with_max_bounces(6));
    let list = o.as_array().expect("an omitted list");
    assert!(list
        .iter()
        .any(|s| s.as_str().unwrap().contains("dielectric")));
    // Two parallel mirrors facing each other: chains of every length, beyond the default
    // reflection limit unless the bounce budget is smaller.
    let corridor = SceneSpec::new("corridor")
        .segment(floor())
        .segment(SegmentSpec::new(
            "left",
            Point::new_i(-4, 0),
            Point::new_i(-4, 4),
            Material::mirror(ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "right",
            Point::new_i(4, 4),
            Point::new_i(4, 0),
            Material::mirror(ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(observer())
        .build()
        .unwrap();
    // (The beam tracer needs a bounce limit here: the corridor's specular chains never end.)
    let o = report(&corridor, tprf::Budget::new().with_max_bounces(8));
    assert!(o.as_array().unwrap().iter().any(|s| s
        .as_str()
        .unwrap()
        .contains("more than 3 specular reflections")));
    assert!(report(&corridor, tprf::Budget::new().with_max_bounces(3)).is_null());
    // A collimated emitter's diffuse bounces.
    let beam = SceneSpec::new("beam")
        .segment(floor())
        .emitter(Emitter::collimated(
            "e",
            Point::new_i(-1, 3),
            Point::new_i(1, 3),
            Point::new_i(0, -1),
        ))
        .observer(observer())
        .build()
        .unwrap();
    let o = report(&beam, tprf::Budget::new());
    assert!(o.as_array().unwrap()[0]
        .as_str()
        .unwrap()
        .contains("collimated"));
}
