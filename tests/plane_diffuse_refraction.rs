//! Dielectric boundaries on the legs of the 2D diffuse single bounce: refraction (a vertex
//! that solves Snell's law for each s, the ray-tube spreading and the Fresnel
//! transmittance) and Fresnel reflection (an image whose reflectance varies along s, with
//! total internal reflection past the critical angle).
//!
//! Every expected value is derived by hand in a comment or computed independently here: the
//! steady states by quadratures over the emission (or viewing) angle, which never use the
//! solver's spreading factor r_eff; Snell's law by bisection on n₁ sin θ₁ = n₂ sin θ₂ (the
//! solver minimises the optical length instead); Fresnel by this file's own formula; and the
//! independent Monte Carlo tracer.

use std::f64::consts::PI;
use tprf::plane::diffuse::{
    single_bounce_terms, FresnelReflection, Meter, Piece, Refraction, SingleBounce,
};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::response::{BreakpointKind, Continuous};
use tprf::scalar::ratio;
use tprf::sensor::{Bins, Envelope, Sensor};

const N: f64 = 1.5;

/// Unpolarised Fresnel reflectance from n1 into n2 at incidence cos θ = `ci` (this file's
/// own: REFERENCE §8).
fn fresnel_r(n1: f64, n2: f64, ci: f64) -> f64 {
    let st2 = (n1 / n2).powi(2) * (1.0 - ci * ci);
    if st2 >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st2).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n2 * ci - n1 * ct) / (n2 * ci + n1 * ct);
    0.5 * (rs * rs + rp * rp)
}

fn simpson(f: &dyn Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
    let h = (b - a) / n as f64;
    let mut s = f(a) + f(b);
    for k in 1..n {
        s += f(a + k as f64 * h) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

/// The root of an increasing function on [lo, hi] by bisection.
fn bisect(f: &dyn Fn(f64) -> f64, mut lo: f64, mut hi: f64) -> f64 {
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if f(m) < 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// A glass block (n = 3/2) y ∈ [−3, 0], x ∈ [−6, 6], its faces dielectric.
fn glass() -> PolygonSpec {
    PolygonSpec {
        name: "glass".into(),
        vertices: vec![
            Point::new_i(-6, -3),
            Point::new_i(6, -3),
            Point::new_i(6, 0),
            Point::new_i(-6, 0),
        ],
        closed: true,
        material: Material::Dielectric,
        medium: Some(MediumProperties::clear(ratio(3, 2))),
    }
}

fn lambertian(name: &str, a: (i64, i64), b: (i64, i64)) -> SegmentSpec {
    SegmentSpec::new(
        name,
        Point::new_i(a.0, a.1),
        Point::new_i(b.0, b.1),
        Material::lambertian(ratio(1, 2)),
    )
}

/// The glass block, a Lambertian ceiling y = 1, x ∈ [−2, 2] in air (ρ = 1/2), the emitter
/// and a fluence observer at the given points (exact halves).
fn ceiling_scene(e: (i64, i64), o: (i64, i64)) -> Scene {
    let half = |p: (i64, i64)| Point::new(ratio(p.0, 2), ratio(p.1, 2));
    SceneSpec::new("glass under a ceiling")
        .polygon(glass())
        .segment(lambertian("ceiling", (-2, 1), (2, 1)))
        .emitter(Emitter::point("e", half(e)))
        .observer(Observer::Point(PointObserver::fluence("o", half(o))))
        .build()
        .unwrap()
}

fn refracted_on(t: &Continuous, leg: usize) -> bool {
    let p = t.term.parameters();
    p["refraction"].is_array() && !p["refraction"][leg].is_null()
}

#[test]
fn a_source_in_glass_lights_a_ceiling_through_the_interface() {
    // The source (0, −1) in glass, the interface y = 0, the ceiling y = 1, the fluence
    // observer (0, 1/2) in air. By symmetry the shortest path is the vertical one:
    // L(0) = n·1 + 1 + 1/2 = 3, a Fermat point inside the segment, so the onset is a
    // singularity at t0 = 3.
    let scene = ceiling_scene((0, -2), (0, 1));
    let set = single_bounce_terms(&scene, None).unwrap();
    let via: Vec<&Continuous> = set.channels[0]
        .iter()
        .filter(|t| refracted_on(t, 0))
        .collect();
    assert_eq!(via.len(), 1);
    let t = via[0];
    // A refraction and a diffuse bounce.
    assert_eq!(t.bounces, Some(2));
    let b = t.term.breakpoints();
    assert_eq!(b[0].kind, BreakpointKind::Singularity);
    assert!((b[0].time - 3.0).abs() < 1e-12, "{:?}", b[0]);
    // The onset coefficient. Near x = 0, L ≈ 3 + L''x²/2 per unit x with
    // - the refracted leg: dL/dx = n_x sin θ₂ (envelope theorem), and paraxially
    //   x = h₁ tan θ₁ + h₂ tan θ₂ ≈ (h₁/n + h₂) θ₂, so L_a'' = 1/(h₂ + h₁/n) = 3/5;
    // - the observer's leg (height 1/2): L_b'' = 1/(1/2) = 2;
    // so L'' = 13/5, and two roots each with |dL/dx| = √(2L''(t − 3)) give
    // h(t)·√(t − 3) → 2g(0)/√(2L'') = g(0)·√(2/L'').
    // g(0) per unit x = (ρ/2)·I·T(0)·(1/r_eff)·(cos θout = 1)/r_b with T(0) = 1 − (1/5)² =
    // 24/25, r_eff = r₁ + r₂·n₁/n₂ = 1 + 3/2 = 5/2 (REFERENCE §8's tube: the width grows by
    // r₁ in glass, then by r₂·n per radian of emission angle in air), r_b = 1/2.
    let i = 1.0 / (2.0 * PI);
    let g0 = 0.25 * i * (24.0 / 25.0) / 2.5 / 0.5;
    let c = g0 * (2.0 / 2.6f64).sqrt();
    let eps = 1e-9;
    let got = t.term.density(3.0 + eps) * eps.sqrt();
    assert!((got / c - 1.0).abs() < 1e-4, "{got} vs {c}");
    // The end: the segment's ends x = ±2, where L = L_a(2) + √(4 + 1/4). L_a by Snell's
    // law, n sin θ₁ = sin θ₂ with the vertex p on y = 0: p/√(p² + 1)·n = (2 − p)/√((2 − p)²
    // + 1), solved by bisection (the solver minimises the optical length instead).
    let p = bisect(
        &|p: f64| N * p / (p * p + 1.0).sqrt() - (2.0 - p) / ((2.0 - p).powi(2) + 1.0).sqrt(),
        0.0,
        2.0,
    );
    let l_end = N * (p * p + 1.0).sqrt() + ((2.0 - p).powi(2) + 1.0).sqrt() + 4.25f64.sqrt();
    let end = b.last().unwrap();
    assert_eq!(end.kind, BreakpointKind::End);
    assert!((end.time - l_end).abs() < 1e-10, "{} vs {l_end}", end.time);
}

fn xy(v: &serde_json::Value) -> [f64; 2] {
    [v[0].as_f64().unwrap(), v[1].as_f64().unwrap()]
}

/// The same term rebuilt through the public API from its parameters (fluence observers
/// only), to reach [`SingleBounce::deposited`].
fn rebuild(t: &Continuous) -> SingleBounce {
    let p = t.term.parameters();
    assert_eq!(p["meter"], "fluence");
    let pieces = p["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| Piece {
            s0: q["s0"].as_f64().unwrap(),
            s1: q["s1"].as_f64().unwrap(),
            factor: q["factor"].as_f64().unwrap(),
        })
        .collect();
    let mut sb = SingleBounce::new(
        xy(&p["source"]),
        xy(&p["observer"]),
        xy(&p["p0"]),
        xy(&p["p1"]),
        p["intensity"].as_f64().unwrap(),
        p["coefficient"].as_f64().unwrap(),
        Meter::Fluence,
        pieces,
    )
    .with_media(xy(&p["index"]), xy(&p["absorption"]), None);
    if p["refraction"].is_array() {
        for leg in 0..2 {
            let r = &p["refraction"][leg];
            if !r.is_null() {
                sb = sb.with_refraction(
                    leg,
                    Refraction {
                        p0: xy(&r["p0"]),
                        p1: xy(&r["p1"]),
                        index: r["index"].as_f64().unwrap(),
                        absorption: r["absorption"].as_f64().unwrap(),
                    },
                );
            }
        }
    }
    if let Some(f) = p["fresnel"].as_array() {
        sb = sb.with_fresnel(
            f.iter()
                .map(|f| FresnelReflection {
                    leg: f["leg"].as_u64().unwrap() as usize,
                    normal: xy(&f["normal"]),
                    n1: f["n1"].as_f64().unwrap(),
                    n2: f["n2"].as_f64().unwrap(),
                })
                .collect(),
        );
    }
    // The rebuilt term is the same term.
    let m = t.term.mass().unwrap().value;
    assert!((sb.mass().unwrap().value - m).abs() <= 1e-13 * m.abs());
    sb
}

use tprf::response::ContinuousTerm;

#[test]
fn refraction_integrates_to_the_steady_state_by_emission_angle() {
    // The scene of the onset test. The steady-state reading by an independent quadrature over
    // the emission angle ψ (from the vertical) at the source: the ray meets y = 0 at
    // p = tan ψ, leaves at sin θ₂ = n sin ψ and meets the ceiling at x = p + tan θ₂; it
    // carries I·T(ψ)·dψ, which the ceiling scatters with (ρ/2)·cos θout towards the
    // observer, read as intensity over distance (a fluence meter): the next-event estimate
    // of REFERENCE §11, integrated over ψ. No Jacobian dx/dψ (the solver's r_eff) is used.
    let scene = ceiling_scene((0, -2), (0, 1));
    let set = single_bounce_terms(&scene, None).unwrap();
    let t = set.channels[0].iter().find(|t| refracted_on(t, 0)).unwrap();
    let i = 1.0 / (2.0 * PI);
    let x_of = |psi: f64| {
        let s2 = N * psi.sin();
        psi.tan() + s2 / (1.0 - s2 * s2).sqrt()
    };
    let f = |psi: f64| {
        let x = x_of(psi);
        let rb = (x * x + 0.25).sqrt();
        i * (1.0 - fresnel_r(N, 1.0, psi.cos())) * 0.25 * (0.5 / rb) / rb
    };
    // The ceiling's end x = 2 (x(ψ) is increasing, and below the critical angle).
    let crit = (1.0 / N).asin();
    let top = bisect(&|p: f64| x_of(p) - 2.0, 0.0, crit - 1e-12);
    let want = simpson(&f, -top, top, 20_000);
    let got = t.term.mass().unwrap();
    assert!(got.error < 1e-10 * got.value);
    assert!((got.value - want).abs() < 1e-9 * want, "{got:?} vs {want}");

    // The observer's leg refracted: the observer (0, −1) in glass, the source (1, 1/2) in air.
    // Quadrature over the observer's viewing angle ψ: the ray meets the ceiling at x(ψ) as
    // above; the radiance it sees is T·(n_glass/n_air)·(ρ/2)·E(x) (basic radiance L/n is
    // conserved in flatland, REFERENCE §5), with E(x) = I·cos θin/r_a, r_a = |(x, 1) −
    // (1, 1/2)|, cos θin = (1/2)/r_a; a fluence meter integrates it over ψ.
    let scene = ceiling_scene((2, 1), (0, -2));
    let set = single_bounce_terms(&scene, None).unwrap();
    let via: Vec<&Continuous> = set.channels[0]
        .iter()
        .filter(|t| refracted_on(t, 1))
        .collect();
    assert_eq!(via.len(), 1);
    assert!(!refracted_on(via[0], 0));
    let f = |psi: f64| {
        let x = x_of(psi);
        let ra = ((x - 1.0).powi(2) + 0.25).sqrt();
        (1.0 - fresnel_r(N, 1.0, psi.cos())) * N * 0.25 * i * (0.5 / ra) / ra
    };
    let want = simpson(&f, -top, top, 20_000);
    let got = via[0].term.mass().unwrap();
    assert!((got.value - want).abs() < 1e-9 * want, "{got:?} vs {want}");
}

#[test]
fn fresnel_reflection_inside_glass_has_a_kink_at_the_critical_angle() {
    // The source (0, −1) in the glass block, a Lambertian floor y = −2, x ∈ [−4, 4] inside it,
    // a fluence observer (1, −3/2) in the glass. The top face reflects: the source's image is
    // (0, 1) with the Fresnel reflectance from glass into air, total past the critical angle
    // θc = asin(2/3): the unfolded ray from (0, 1) meets the floor at x = 3 tan θ, so the kinks
    // are at x = ±3 tan θc, at L = n·3/cos θc + n·|(x, −2) − (1, −3/2)|.
    let scene = SceneSpec::new("reflection inside glass")
        .polygon(glass())
        .segment(lambertian("floor", (-4, -2), (4, -2)))
        .emitter(Emitter::point("e", Point::new_i(0, -1)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new(ratio(1, 1), ratio(-3, 2)),
        )))
        .build()
        .unwrap();
    let set = single_bounce_terms(&scene, None).unwrap();
    let via: Vec<&Continuous> = set.channels[0]
        .iter()
        .filter(|t| {
            let p = t.term.parameters();
            xy(&p["source"]) == [0.0, 1.0] && xy(&p["observer"]) == [1.0, -1.5]
        })
        .collect();
    assert_eq!(via.len(), 1);
    let t = via[0];
    assert_eq!(t.bounces, Some(2));
    let crit = (1.0 / N).asin();
    let xc = 3.0 * crit.tan();
    let l_crit = |x: f64| N * 3.0 / crit.cos() + N * ((x - 1.0).powi(2) + 0.25).sqrt();
    let kinks: Vec<f64> = t
        .term
        .breakpoints()
        .iter()
        .filter(|b| b.kind == BreakpointKind::Kink)
        .map(|b| b.time)
        .collect();
    assert_eq!(kinks.len(), 2, "{:?}", t.term.breakpoints());
    let want = [l_crit(xc), l_crit(-xc)];
    assert!((kinks[0] - want[0]).abs() < 1e-9, "{kinks:?} vs {want:?}");
    assert!((kinks[1] - want[1]).abs() < 1e-9, "{kinks:?} vs {want:?}");
    // The steady state by quadrature over the emission angle ψ (from the upward vertical):
    // the ray meets y = 0 at tan ψ, reflects with R(ψ), and meets the floor at x = 3 tan ψ;
    // it carries I·R(ψ)·dψ, scattered with (ρ/2)·cos θout/r_b to the observer,
    // cos θout = (1/2)/r_b. Simpson on each side of the kinks ±θc; below θc, R − 1 goes like
    // √(θc − |ψ|), so there ψ = ±(θc − u²) makes the integrand smooth in u.
    let i = 1.0 / (2.0 * PI);
    let f = |psi: f64| {
        let x = 3.0 * psi.tan();
        let rb = ((x - 1.0).powi(2) + 0.25).sqrt();
        i * fresnel_r(N, 1.0, psi.cos()) * 0.25 * (0.5 / rb) / rb
    };
    let top = (4.0f64 / 3.0).atan();
    let inner = |sign: f64| {
        let g = |u: f64| f(sign * (crit - u * u)) * 2.0 * u;
        simpson(&g, 0.0, crit.sqrt(), 20_000)
    };
    let want = simpson(&f, -top, -crit, 20_000)
        + inner(-1.0)
        + inner(1.0)
        + simpson(&f, crit, top, 20_000);
    let got = t.term.mass().unwrap();
    assert!((got.value - want).abs() < 1e-9 * want, "{got:?} vs {want}");
}

#[test]
fn reflected_and_transmitted_energy_add_up_to_the_light_on_the_window() {
    // The source (0, 1) in air above a window y = 0, x ∈ (−1/2, 1/2), the only dielectric
    // part of a glass region (n = 3/2) y ∈ (−2, 0), x ∈ (−5, 5) whose other faces are black.
    // The window reflects the emission angles it subtends, 2·atan(1/2) radians around the
    // downward vertical, to the Lambertian ceiling y = 2 (where x = 3·x_window, inside
    // x ∈ [−4, 4]) and transmits them to the Lambertian floor y = −1 in the glass (where
    // x = x_window + tan θt with tan θt < tan θc < 0.9, inside too). Each observer sees its
    // whole segment, so the pieces are the source's windows and the power deposited on the
    // ceiling by the reflection plus that deposited on the floor is I·∫(R + T) dψ =
    // I·2·atan(1/2) exactly (hand-derived: R + T = 1 at each angle).
    let seg = |name: &str, a: (i64, i64), b: (i64, i64), m: Material| {
        SegmentSpec::new(
            name,
            Point::new(ratio(a.0, 2), ratio(a.1, 2)),
            Point::new(ratio(b.0, 2), ratio(b.1, 2)),
            m,
        )
    };
    let scene = SceneSpec::new("window")
        .segment(seg("window", (-1, 0), (1, 0), Material::Dielectric))
        .segment(seg("top-r", (1, 0), (10, 0), Material::Black))
        .segment(seg("right", (10, 0), (10, -4), Material::Black))
        .segment(seg("bottom", (10, -4), (-10, -4), Material::Black))
        .segment(seg("left", (-10, -4), (-10, 0), Material::Black))
        .segment(seg("top-l", (-10, 0), (-1, 0), Material::Black))
        .medium(MediumSpec {
            name: "glass".into(),
            properties: MediumProperties::clear(ratio(3, 2)),
            boundary: ["window", "top-r", "right", "bottom", "left", "top-l"]
                .iter()
                .map(|s| s.to_string())
                .collect(),
        })
        .segment(lambertian("ceiling", (-4, 2), (4, 2)))
        .segment(lambertian("floor", (-4, -1), (4, -1)))
        .emitter(Emitter::point("e", Point::new_i(0, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "above",
            Point::new(ratio(0, 1), ratio(3, 2)),
        )))
        .observer(Observer::Point(PointObserver::fluence(
            "below",
            Point::new(ratio(0, 1), ratio(-1, 2)),
        )))
        .build()
        .unwrap();
    let set = single_bounce_terms(&scene, None).unwrap();
    let reflected: Vec<&Continuous> = set.channels[0]
        .iter()
        .filter(|t| {
            let p = t.term.parameters();
            xy(&p["source"]) == [0.0, -1.0] && xy(&p["observer"]) == [0.0, 1.5]
        })
        .collect();
    assert_eq!(reflected.len(), 1);
    assert!(reflected[0].term.parameters()["fresnel"].is_array());
    let transmitted: Vec<&Continuous> = set.channels[1]
        .iter()
        .filter(|t| refracted_on(t, 0))
        .collect();
    assert_eq!(transmitted.len(), 1);
    let (r, t) = (rebuild(reflected[0]), rebuild(transmitted[0]));
    // The reflection's window on the ceiling: x ∈ (−3/2, 3/2), s = (x + 4)/8.
    assert_eq!(r.pieces.len(), 1);
    assert!(
        (r.pieces[0].s0 - 2.5 / 8.0).abs() < 1e-15 && (r.pieces[0].s1 - 5.5 / 8.0).abs() < 1e-15
    );
    // The transmission's window on the floor: the refracted rays through the window's
    // ends, x = 1/2 + tan θt with sin θt = sin ψ/n, tan ψ = 1/2 (Snell directly).
    let st = (0.5f64 / 1.25f64.sqrt()) / N;
    let xe = 0.5 + st / (1.0 - st * st).sqrt();
    assert_eq!(t.pieces.len(), 1);
    assert!(
        (t.pieces[0].s1 - (xe + 4.0) / 8.0).abs() < 1e-12,
        "{:?} vs {xe}",
        t.pieces
    );
    assert!((t.pieces[0].s0 - (4.0 - xe) / 8.0).abs() < 1e-12);
    let i = 1.0 / (2.0 * PI);
    let (dr, dt) = (r.deposited().unwrap(), t.deposited().unwrap());
    let total = i * 2.0 * 0.5f64.atan();
    assert!(
        (dr.value + dt.value - total).abs() < 1e-10 * total,
        "{dr:?} + {dt:?} vs {total}"
    );
    // Each part by quadrature over the emission angle with this file's Fresnel.
    let top = 0.5f64.atan();
    let want_r = i * simpson(&|p: f64| fresnel_r(1.0, N, p.cos()), -top, top, 2_000);
    assert!(
        (dr.value - want_r).abs() < 1e-10 * want_r,
        "{dr:?} vs {want_r}"
    );
    assert!(dr.value > 0.04 * 2.0 * top * i && dr.value < 0.05 * 2.0 * top * i);
}

/// The layer-`k` continuous terms of the render's first channel, binned.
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

/// Agreement within k = 4 standard errors per bin, as in tests/plane_diffuse_chains.rs: the
/// run is seeded (deterministic); for a correct solver a bin deviates by more than 4σ with
/// probability 6·10⁻⁵ (normal approximation, thousands of scoring paths per bin), about 1 in
/// 600 over the bins here for a fresh seed. The seed (11) is not tuned. The Monte Carlo
/// scores this layer by next-event estimation from the ceiling (no detector, no bias).
#[test]
fn refraction_then_diffuse_agrees_with_monte_carlo() {
    // The onset scene: Monte Carlo's two-bounce layer is source → refraction at the top face
    // → ceiling → observer alone (rays leaving by the other faces never reach the ceiling,
    // and an internal reflection first makes three events).
    let scene = ceiling_scene((0, -2), (0, 1));
    let bins = Bins::from_f64(2.9, 0.1, 26).unwrap();
    // Two events at most (light trapped in the block by total internal reflection would
    // keep the beam tracer busy; the layer compared has two).
    let r = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new().with_max_bounces(2)),
    )
    .unwrap();
    let det = layer(&r, 2, &bins);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 1_000_000,
            seed: 11,
            max_bounces: 2,
            detector: 0.0,
            bins: bins.clone(),
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let mut scored = 0;
    for (k, ((m, s), d)) in c.layers[2]
        .iter()
        .zip(&c.layer_std_error[2])
        .zip(&det)
        .enumerate()
    {
        assert!(
            (m - d).abs() <= 4.0 * s + 1e-12 * d.abs(),
            "bin {k}: Monte Carlo {m} ± {s} vs deterministic {d}"
        );
        if *s > 0.0 {
            scored += 1;
        }
    }
    assert!(scored >= 20, "{scored}");
    let (m, d): (f64, f64) = (c.layers[2].iter().sum(), det.iter().sum());
    let s = c.layer_std_error[2]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    assert!((m - d).abs() <= 4.0 * s, "{m} ± {s} vs {d}");
    assert!(s < 0.02 * d, "{s} vs {d}");
}

/// The observer's leg refracted, against the Monte Carlo tracer's detector (its light
/// arrives after a refraction, a specular event, so no next-event estimate reaches the
/// point): a fluence disc of diameter 0.1, whose bias is O((0.05/r)²) < 10⁻³ relative with
/// r > 1.5 the distance to the ceiling. The bins stop before the ceiling's first end is
/// seen (a disc point sees that edge at a shifted time, which blurs it to first order in
/// the width). k = 4 as above; the seed (3) is not tuned.
#[test]
fn diffuse_then_refraction_agrees_with_monte_carlo() {
    let scene = ceiling_scene((2, 1), (0, -2));
    let r = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new().with_max_bounces(2)),
    )
    .unwrap();
    let two: Vec<&Continuous> = r.render.tprfs[0]
        .continuous
        .iter()
        .filter(|c| c.bounces == Some(2))
        .collect();
    assert_eq!(two.len(), 1);
    assert!(refracted_on(two[0], 1));
    let b = two[0].term.breakpoints();
    let first_end = b
        .iter()
        .filter(|p| p.kind != BreakpointKind::Singularity)
        .map(|p| p.time)
        .fold(f64::INFINITY, f64::min);
    let start = (b[0].time * 10.0).floor() / 10.0;
    let n = ((first_end - 0.1 - start) / 0.1).floor() as usize;
    assert!(n >= 8, "{n}");
    let bins = Bins::from_f64(start, 0.1, n).unwrap();
    let det = layer(&r, 2, &bins);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 2_000_000,
            seed: 3,
            max_bounces: 2,
            detector: 0.1,
            bins: bins.clone(),
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    for (k, ((m, s), d)) in c.layers[2]
        .iter()
        .zip(&c.layer_std_error[2])
        .zip(&det)
        .enumerate()
    {
        assert!(
            (m - d).abs() <= 4.0 * s + 1e-3 * d,
            "bin {k}: Monte Carlo {m} ± {s} vs deterministic {d}"
        );
        assert!(*s > 0.0 && *s < 0.2 * d, "bin {k}: {s} vs {d}");
    }
    let (m, d): (f64, f64) = (c.layers[2].iter().sum(), det.iter().sum());
    let s = c.layer_std_error[2]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    assert!((m - d).abs() <= 4.0 * s + 1e-3 * d, "{m} ± {s} vs {d}");
}
