//! Dielectrics: a glass slab at normal and oblique incidence against textbook Snell and
//! unpolarised Fresnel, total internal reflection, a right-angle prism (exact), and certified
//! times refined to high precision against an independent high-precision computation.

use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use std::f64::consts::PI;
use tprf::plane::*;
use tprf::time::Time;
use tprf::{parse_exact as q, Budget, Exact};

fn p(x: &str, y: &str) -> Point {
    Point::new(q(x).unwrap(), q(y).unwrap())
}

fn glass() -> MediumProperties {
    MediumProperties::clear(q("3/2").unwrap())
}

/// Textbook unpolarised Fresnel (written out here, independently of the crate).
fn fresnel_r(n1: f64, n2: f64, ci: f64) -> f64 {
    let st = n1 / n2 * (1.0 - ci * ci).sqrt();
    if st >= 1.0 {
        return 1.0;
    }
    let ct = (1.0 - st * st).sqrt();
    let rs = (n1 * ci - n2 * ct) / (n1 * ci + n2 * ct);
    let rp = (n1 * ct - n2 * ci) / (n1 * ct + n2 * ci);
    (rs * rs + rp * rp) / 2.0
}

/// A slab n = 3/2 between y = 0 and y = −1, 200 wide, source (0, 1).
fn slab_scene(observer: Point) -> Scene {
    SceneSpec::new("slab")
        .polygon(shapes::slab(
            "glass",
            p("-100", "0"),
            p("100", "0"),
            p("0", "-1"),
            glass(),
        ))
        .emitter(Emitter::point("e", p("0", "1")))
        .observer(Observer::Point(PointObserver::fluence("o", observer)))
        .build()
        .unwrap()
}

fn run(scene: &Scene, bounces: u32) -> PlaneRender {
    render(
        scene,
        &RenderOptions::new(Budget::new().with_max_bounces(bounces)),
    )
    .unwrap()
}

#[test]
fn slab_at_normal_incidence() {
    let out = run(&slab_scene(p("0", "-2")), 2);
    let terms = out.terms(0);
    // Straight down: 1 in air, 1 in glass (time 3/2), 1 in air: t = 7/2, through two faces
    // with T = 1 − 1/25 each. Spreading: w = 1 + 1 + d/n = 8/3 (REFERENCE §12, slab).
    let t = &terms[0];
    assert_eq!(t.bounces, 2);
    let (lo, hi) = t.time.enclosure(200).unwrap();
    let seven_halves = q("7/2").unwrap();
    assert!(lo <= seven_halves && seven_halves <= hi);
    assert!(&hi - &lo < q("1e-45").unwrap(), "refinable to 200 bits");
    let i = 1.0 / (2.0 * PI);
    let expected = i * (24.0f64 / 25.0).powi(2) / (8.0 / 3.0);
    assert!(
        (t.weight - expected).abs() < 1e-12 * expected,
        "{} vs {expected}",
        t.weight
    );
    assert!(out.balanced(), "{:?}", out.ledger());
    // The naive optical length (7/2) as a spreading distance would be 31% off.
    assert!((i * (24.0f64 / 25.0).powi(2) / 3.5 - expected).abs() > 0.2 * expected);
}

#[test]
fn slab_reflection_is_exact() {
    // Observer above at (0, 3): the top-face reflection comes from the image (0, −1), at
    // distance 4, with R = ((1 − 3/2)/(1 + 3/2))² = 1/25: exact time 4.
    let out = run(&slab_scene(p("0", "3")), 1);
    let terms = out.terms(0);
    assert_eq!(terms[0].time.exact_text().as_deref(), Some("2"));
    assert_eq!(terms[1].time.exact_text().as_deref(), Some("4"));
    let i = 1.0 / (2.0 * PI);
    assert!((terms[1].weight - i / 25.0 / 4.0).abs() < 1e-15);
    // Oblique: observer at (4, 1): image (0, −1), distance √20 = 2√5, cos θi = 1/√5.
    let out = run(&slab_scene(p("4", "1")), 1);
    let r = out.terms(0)[1];
    assert_eq!(r.time.exact_text().as_deref(), Some("2*sqrt(5)"));
    let expected = i * fresnel_r(1.0, 1.5, 1.0 / 5f64.sqrt()) / 20f64.sqrt();
    assert!(
        (r.weight - expected).abs() < 1e-14,
        "{} vs {expected}",
        r.weight
    );
}

/// The oblique transmitted chain, solved independently: with the source h1 = 1 above and the
/// observer h2 = 1 below the slab (d = 1) at horizontal offset X = 2, the incidence angle θ
/// solves (h1 + h2)·tan θ + d·tan θt = X with sin θt = sin θ / n.
#[test]
fn slab_at_oblique_incidence_matches_snell_and_fresnel() {
    let (n, d, h, x) = (1.5f64, 1.0, 2.0, 2.0);
    let f = |th: f64| {
        let st = th.sin() / n;
        h * th.tan() + d * st / (1.0 - st * st).sqrt() - x
    };
    let (mut a, mut b) = (0.0f64, 1.5f64);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if f(m) < 0.0 {
            a = m
        } else {
            b = m
        }
    }
    let th = 0.5 * (a + b);
    let (ci, st) = (th.cos(), th.sin() / n);
    let ct = (1.0 - st * st).sqrt();
    let time = h / ci + n * d / ct;
    let w = h / ci + d * ci * ci / (n * ct * ct * ct);
    let t_in = 1.0 - fresnel_r(1.0, n, ci);
    let t_out = 1.0 - fresnel_r(n, 1.0, ct);
    let i = 1.0 / (2.0 * PI);
    let expected = i * t_in * t_out / w;
    let out = run(&slab_scene(p("2", "-2")), 2);
    let t = out.terms(0)[0];
    let (lo, hi) = t.time.bounds();
    assert!(lo <= time + 1e-13 && time - 1e-13 <= hi, "{lo} {hi} {time}");
    assert!(hi - lo < 1e-12);
    assert!(
        (t.weight - expected).abs() < 1e-11 * expected,
        "{} vs {expected}",
        t.weight
    );
    // Both faces transmit the same fraction (Stokes reciprocity).
    assert!((t_in - t_out).abs() < 1e-15);
    // Snell at both vertices of the reported path.
    let path = t.path(&slab_scene(p("2", "-2")), &p("2", "-2"));
    assert_eq!(path.len(), 4);
    let sin_of = |a: (f64, f64), b: (f64, f64)| {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        dx / (dx * dx + dy * dy).sqrt()
    };
    let (s0, s1, s2) = (
        sin_of(path[0], path[1]),
        sin_of(path[1], path[2]),
        sin_of(path[2], path[3]),
    );
    assert!((s0 - n * s1).abs() < 1e-12 && (n * s1 - s2).abs() < 1e-12);
    assert!(out.balanced(), "{:?}", out.ledger());
}

/// Inside glass, the top face reflects totally beyond the critical angle asin(2/3) ≈ 41.8°.
#[test]
fn total_internal_reflection() {
    let scene = |o: Point| {
        SceneSpec::new("tir")
            .polygon(shapes::slab(
                "glass",
                p("-100", "0"),
                p("100", "0"),
                p("0", "-10"),
                glass(),
            ))
            .emitter(Emitter::point("e", p("0", "-1/2")))
            .observer(Observer::Point(PointObserver::fluence("o", o)))
            .build()
            .unwrap()
    };
    let i = 1.0 / (2.0 * PI);
    // Observer at (2, −1/2): image (0, 1/2), distance √5, tan θ = 2: θ = 63.4°, total.
    let out = run(&scene(p("2", "-1/2")), 1);
    let r = out.terms(0)[1];
    assert_eq!(r.time.exact_text().as_deref(), Some("3/2*sqrt(5)"));
    assert!((r.weight - i / 5f64.sqrt()).abs() < 1e-15, "R = 1 exactly");
    // Observer at (1/2, −1/2): tan θ = 1/2, θ = 26.6°: partial, R = Fresnel(3/2 → 1).
    let out = run(&scene(p("1/2", "-1/2")), 1);
    let r = out.terms(0)[1];
    let l = 1.25f64.sqrt();
    assert!((r.weight - i * fresnel_r(1.5, 1.0, 1.0 / l / 1.0 * 1.0) / l).abs() < 1e-14);
    // The light leaving through the top: only the cone within the critical angle leaves;
    // the rest stays in the glass. Energy out of the top face's transmitted beam ≈ the
    // integral of T over |θ| < θc; check the ledger balances and nothing is lost.
    assert!(out.balanced(), "{:?}", out.ledger());
}

/// A right-angle prism (hypotenuse on y = 0 from (−1, 0) to (1, 0), right angle at (0, −1)),
/// under a collimated beam from y = 1 going down. Rays enter normally (T = 24/25), reflect
/// totally off both legs (45° > 41.8°) and leave normally upwards at −x: a retroreflector.
/// Inside, every round trip is 2 long (3 in time). At Q = (−1/4, 1/2): direct 1/2, the
/// hypotenuse's outer reflection 3/2 (R = 1/25), the retroreflection 9/2 ((24/25)²), then
/// one internal reflection and another round trip 15/2 ((24/25)²/25), 21/2, …: all exact.
#[test]
fn right_angle_prism_retroreflects_exactly() {
    let scene = SceneSpec::new("prism")
        .polygon(shapes::prism(
            "prism",
            vec![p("-1", "0"), p("0", "-1"), p("1", "0")],
            glass(),
        ))
        .emitter(Emitter::collimated(
            "beam",
            p("-1/2", "1"),
            p("1/2", "1"),
            p("0", "-1"),
        ))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            p("-1/4", "1/2"),
        )))
        .build()
        .unwrap();
    let out = run(&scene, 10);
    let terms = out.terms(0);
    let times: Vec<Exact> = terms
        .iter()
        .map(|t| t.time.as_rational().unwrap())
        .collect();
    let want: Vec<Exact> = ["1/2", "3/2", "9/2", "15/2", "21/2"]
        .iter()
        .map(|s| q(s).unwrap())
        .collect();
    assert_eq!(times, want);
    let t = q("24/25").unwrap();
    let r = q("1/25").unwrap();
    let weights: Vec<Exact> = terms
        .iter()
        .map(|t| t.weight_exact.clone().unwrap())
        .collect();
    let expected = vec![
        Exact::one(),
        r.clone(),
        &t * &t,
        &t * &t * &r,
        &t * &t * &r * &r,
    ];
    assert_eq!(weights, expected);
    let bounces: Vec<u32> = terms.iter().map(|t| t.bounces).collect();
    assert_eq!(bounces, [0, 1, 4, 7, 10]);
    assert!(out.balanced(), "{:?}", out.ledger());
}

/// A point source on a prism's symmetry axis: its middle refracted ray aims exactly at the
/// right-angle vertex, where the two legs meet. The beam inside must split there and lose
/// nothing. Checked against an independent integral: the energy entering the hypotenuse is
/// ∫ I·(1 − R(θ)) dφ over the directions from the source to the hypotenuse, with I = 1/2π
/// and the textbook Fresnel R above (composite Simpson along the face, 2000 panels); after
/// one bounce all of it is in flight inside the glass, and the ledger balances strictly.
#[test]
fn refraction_aimed_at_a_vertex_loses_nothing() {
    let scene = SceneSpec::new("prism on axis")
        .polygon(shapes::prism(
            "prism",
            vec![p("0", "0"), p("4", "0"), p("0", "4")],
            glass(),
        ))
        .emitter(Emitter::point("e", p("5", "5")))
        .build()
        .unwrap();
    let out = run(&scene, 1);
    // The hypotenuse P(s) = (4 − 4s, 4s), s ∈ [0, 1]; dφ = |d × P'| / |d|² ds with d = P − S.
    let f = |s: f64| {
        let (dx, dy) = (4.0 - 4.0 * s - 5.0, 4.0 * s - 5.0);
        let d2 = dx * dx + dy * dy;
        let dphi = (dx * 4.0 - dy * (-4.0)).abs() / d2;
        let ci = (dx + dy).abs() / (2.0 * d2).sqrt();
        (1.0 - fresnel_r(1.0, 1.5, ci)) * dphi / (2.0 * PI)
    };
    let n = 2000;
    let h = 1.0 / n as f64;
    let mut entering = f(0.0) + f(1.0);
    for i in 1..n {
        entering += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    entering *= h / 3.0;
    let l = out.ledger();
    assert!(
        (l.in_flight - entering).abs() < 1e-9,
        "in flight {} vs entering {entering}",
        l.in_flight
    );
    assert!(out.balanced(), "{:?} {:?}", l, out.ledger_error);
    assert!(
        out.ledger_error.residual.abs() < 1e-9,
        "{:?}",
        out.ledger_error
    );
}

// ---------------------------------------------------------------------------------------
// An independent high-precision evaluation: exact rationals with integer square roots.

fn sqrt_q(x: &Exact, bits: u32) -> Exact {
    // ⌊√(x·4^bits)⌋ / 2^bits, from the integer square root of numerator·denominator.
    let scale = BigInt::one() << (2 * bits) as usize;
    let n = x.numer() * &scale * x.denom();
    let r = n.sqrt();
    Exact::new(r, x.denom() * (BigInt::one() << bits as usize))
}

/// The slab's transmitted time at high precision: bisect s = sin θ in rationals.
fn slab_time_hp(n: &Exact, d: &Exact, h: &Exact, x: &Exact, bits: u32) -> Exact {
    let one = Exact::one();
    let xof = |s: &Exact| {
        let c = sqrt_q(&(&one - s * s), bits);
        let st = s / n;
        let ct = sqrt_q(&(&one - &st * &st), bits);
        h * s / c + d * st / ct
    };
    let (mut a, mut b) = (Exact::zero(), q("999/1000").unwrap());
    for _ in 0..bits + 20 {
        let m = (&a + &b) / Exact::from_integer(2.into());
        if xof(&m) < *x {
            a = m
        } else {
            b = m
        }
    }
    let s = a;
    let c = sqrt_q(&(&one - &s * &s), bits);
    let st = &s / n;
    let ct = sqrt_q(&(&one - &st * &st), bits);
    h / c + n * d / ct
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig { cases: 6, failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct("proptest-regressions/plane_dielectric.txt"))), ..proptest::prelude::ProptestConfig::default() })]

    /// Certified enclosures contain a high-precision re-evaluation of the chain's length.
    #[test]
    fn traced_enclosures_contain_high_precision_lengths(xn in 1i64..40, nn in 11i64..30) {
        let x = Exact::new(xn.into(), 10.into());
        let n = Exact::new(nn.into(), 10.into());
        let scene = SceneSpec::new("slab")
            .polygon(shapes::slab("glass", p("-1000", "0"), p("1000", "0"), p("0", "-1"), MediumProperties::clear(n.clone())))
            .emitter(Emitter::point("e", p("0", "1")))
            .observer(Observer::Point(PointObserver::fluence("o", Point::new(x.clone(), q("-2").unwrap()))))
            .build()
            .unwrap();
        let out = run(&scene, 2);
        let t = out.terms(0)[0];
        let hp = slab_time_hp(&n, &q("1").unwrap(), &q("2").unwrap(), &x, 300);
        let (lo, hi) = t.time.enclosure(160).unwrap();
        proptest::prop_assert!(lo <= hp && hp <= hi, "{} not in [{}, {}]", tprf::format_exact(&hp), tprf::format_exact(&lo), tprf::format_exact(&hi));
        proptest::prop_assert!((&hi - &lo).abs() < q("1e-30").unwrap());
        let (flo, fhi) = t.time.bounds();
        let hf = tprf::scalar::exact_to_f64(&hp);
        proptest::prop_assert!(flo <= hf && hf <= fhi);
        proptest::prop_assert!(!hp.is_negative());
    }
}
