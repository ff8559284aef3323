//! The 2D diffuse single bounce: hand-derived closed forms, the steady state by an
//! independent quadrature, binning against brute force, exact occlusion cuts, the render
//! route, and agreement with the independent Monte Carlo tracer.

use std::f64::consts::PI;
use tprf::plane::diffuse::{single_bounce_terms, Meter, Piece, SingleBounce};
use tprf::plane::*;
use tprf::response::{BreakpointKind, ContinuousTerm};
use tprf::sensor::{Bins, Envelope, Kernel};

fn dirac() -> Kernel {
    Kernel::new(&[Envelope::Dirac]).unwrap()
}

/// Source and observer together at (0, h) above the segment x ∈ (−w, w), y = 0, albedo ρ,
/// intensity I, fluence observer. With r² = x² + h²: g(x) = (ρ/2)·I·h²/r⁴ per unit length
/// (cos θin = cos θout = h/r), L = 2r, so the mass arriving before t (|x| < X(t) =
/// √(t²/4 − h²)) is M(t) = ρ I h²·G(X), G(X) = X/(2h²(X² + h²)) + atan(X/h)/(2h³) (the
/// antiderivative of 1/(x² + h²)², doubled for ±x, times ρIh²/2). The density is
/// h(t) = 2·g(x)/|dL/dx| = (ρ/2) I h²/(r³ |x|) with r = t/2, so near t0 = 2h,
/// |x| ≈ √(h (t − t0)) and h(t)·√(t − t0) → (ρ/2)·I·h^{−3/2}.
struct CoLocated {
    h: f64,
    w: f64,
    rho: f64,
    i: f64,
}

impl CoLocated {
    fn term(&self) -> SingleBounce {
        SingleBounce::new(
            [0.0, self.h],
            [0.0, self.h],
            [-self.w, 0.0],
            [self.w, 0.0],
            self.i,
            self.rho,
            Meter::Fluence,
            vec![Piece {
                s0: 0.0,
                s1: 1.0,
                factor: 1.0,
            }],
        )
    }
    fn g_anti(&self, x: f64) -> f64 {
        let h = self.h;
        x / (2.0 * h * h * (x * x + h * h)) + (x / h).atan() / (2.0 * h * h * h)
    }
    fn cumulative(&self, t: f64) -> f64 {
        let r2 = t * t / 4.0 - self.h * self.h;
        if r2 <= 0.0 {
            return 0.0;
        }
        let x = r2.sqrt().min(self.w);
        self.rho * self.i * self.h * self.h * self.g_anti(x)
    }
    fn density(&self, t: f64) -> f64 {
        let r = t / 2.0;
        let x = (r * r - self.h * self.h).sqrt();
        0.5 * self.rho * self.i * self.h * self.h / (r * r * r * x)
    }
}

#[test]
fn co_located_closed_form_onset_shape_tail_and_bins() {
    let c = CoLocated {
        h: 1.5,
        w: 40.0,
        rho: 0.5,
        i: 1.0 / (2.0 * PI),
    };
    let term = c.term();
    // Onset at t0 = 2h, a Fermat point inside the segment: a singularity.
    let t0 = 2.0 * c.h;
    let (lo, hi) = term.support();
    assert!((lo - t0).abs() < 1e-12, "{lo}");
    let end = 2.0 * (c.w * c.w + c.h * c.h).sqrt();
    assert!((hi - end).abs() < 1e-9 * end);
    let bps = term.breakpoints();
    assert_eq!(bps[0].kind, BreakpointKind::Singularity);
    assert!((bps[0].time - t0).abs() < 1e-12);
    assert_eq!(bps.last().unwrap().kind, BreakpointKind::End);
    // The onset coefficient of 1/√(t − t0).
    let eps = 1e-8;
    let coef = term.density(t0 + eps) * eps.sqrt();
    let want = 0.5 * c.rho * c.i * c.h.powf(-1.5);
    assert!((coef / want - 1.0).abs() < 1e-5, "{coef} vs {want}");
    // The density and the tail against the closed form.
    for t in [3.1, 4.0, 10.0, 50.0] {
        let (d, want) = (term.density(t), c.density(t));
        assert!((d / want - 1.0).abs() < 1e-10, "t = {t}: {d} vs {want}");
    }
    // Total mass and bins (Dirac kernel): M(b) − M(a), within the stated error.
    let m = term.mass().unwrap();
    let total = c.cumulative(end + 1.0);
    assert!(
        (m.value - total).abs() <= m.error + 1e-15,
        "{m:?} vs {total}"
    );
    let bins = Bins::from_f64(2.0, 0.125, 200).unwrap();
    let got = term.binned(&dirac(), &bins.windows_f64()).unwrap();
    let mut sum = 0.0;
    for ((a, b), e) in bins.windows_f64().into_iter().zip(&got) {
        let want = c.cumulative(b) - c.cumulative(a);
        assert!(
            (e.value - want).abs() <= e.error + 1e-15 * total,
            "[{a}, {b}): {} vs {want} (error {})",
            e.value,
            e.error
        );
        sum += e.value;
    }
    // The first bin with mass holds the singular onset: sampling h at the bin centre would
    // be far off (REFERENCE §12); integrating over s is exact.
    let first = bins
        .windows_f64()
        .iter()
        .position(|&(a, b)| a <= t0 && t0 < b)
        .unwrap();
    let (a, b) = bins.windows_f64()[first];
    let sampled = term.density(0.5 * (a + b)) * (b - a);
    let exact = c.cumulative(b) - c.cumulative(a);
    assert!((sampled / exact - 1.0).abs() > 1e-3);
    assert!((sum - (c.cumulative(27.0) - c.cumulative(2.0))).abs() < 1e-12);
}

/// An independent composite Simpson rule over arc length of the flatland single-bounce
/// formula (REFERENCE §5), written here without the library's code.
fn simpson_flatland(
    a: [f64; 2],
    b: [f64; 2],
    x0: f64,
    x1: f64,
    rho: f64,
    i: f64,
    meter_normal: Option<[f64; 2]>,
) -> f64 {
    let g = |x: f64| {
        let (ra, rb) = ((x - a[0]).hypot(a[1]), (x - b[0]).hypot(b[1]));
        let cin = a[1].abs() / ra;
        let cout = b[1].abs() / rb;
        let w = match meter_normal {
            None => 1.0,
            Some(n) => {
                let om = [(x - b[0]) / rb, -b[1] / rb];
                ((n[0] * om[0] + n[1] * om[1]) / n[0].hypot(n[1])).max(0.0)
            }
        };
        0.5 * rho * i * cin / ra * cout * w / rb
    };
    let n = 200_000;
    let hstep = (x1 - x0) / n as f64;
    let mut s = g(x0) + g(x1);
    for k in 1..n {
        s += g(x0 + k as f64 * hstep) * if k % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * hstep / 3.0
}

fn oblique() -> SingleBounce {
    // Source (−1, 2), cosine meter at (3, 1) facing down-left, segment (0, 0)–(4, 0).
    SingleBounce::new(
        [-1.0, 2.0],
        [3.0, 1.0],
        [0.0, 0.0],
        [4.0, 0.0],
        0.3,
        0.7,
        Meter::Cosine {
            normal: [-1.0, -2.0],
        },
        vec![Piece {
            s0: 0.0,
            s1: 1.0,
            factor: 1.0,
        }],
    )
}

#[test]
fn time_integral_is_the_steady_state_irradiance() {
    let term = oblique();
    let m = term.mass().unwrap();
    // The meter's horizon: n·ω > 0 for ω = x − b = (x − 3, −1), n = (−1, −2): 3 − x + 2 > 0,
    // i.e. x < 5, so the whole segment is in view and g is smooth.
    let steady = simpson_flatland(
        [-1.0, 2.0],
        [3.0, 1.0],
        0.0,
        4.0,
        0.7,
        0.3,
        Some([-1.0, -2.0]),
    );
    assert!(
        (m.value - steady).abs() < 1e-11 * steady,
        "{m:?} vs {steady}"
    );
    assert!(m.error < 1e-9 * steady);
    // Binned over bins covering the support, the masses add to the same.
    let bins = Bins::from_f64(0.0, 0.25, 60).unwrap();
    let sum: f64 = term
        .binned(&dirac(), &bins.windows_f64())
        .unwrap()
        .iter()
        .map(|e| e.value)
        .sum();
    assert!((sum - steady).abs() < 1e-10 * steady);
}

/// Brute force: deposit g(s)·Δs of n midpoints s into the bin of L(s) (or spread it with
/// the kernel's cumulative F).
fn brute(term: &SingleBounce, windows: &[(f64, f64)], f: Option<&dyn Fn(f64) -> f64>) -> Vec<f64> {
    let n = 2_000_000;
    let ds = 1.0 / n as f64;
    let mut out = vec![0.0; windows.len()];
    for k in 0..n {
        let s = (k as f64 + 0.5) * ds;
        let (g, l) = (term.integrand(s) * ds, term.path(s));
        for (o, &(a, b)) in out.iter_mut().zip(windows) {
            match f {
                None => {
                    if a <= l && l < b {
                        *o += g;
                    }
                }
                Some(f) => *o += g * (f(b - l) - f(a - l)),
            }
        }
    }
    out
}

#[test]
fn binning_matches_brute_force_integration() {
    let term = oblique();
    let bins = Bins::from_f64(5.0, 0.5, 8).unwrap();
    let w = bins.windows_f64();
    let total = term.mass().unwrap().value;
    // Dirac kernel: the midpoint rule misplaces at most one Δs of mass per bin edge and has
    // O(Δs²) error elsewhere, so 1e−5 of the total is a loose bound at Δs = 5·10⁻⁷.
    let got = term.binned(&dirac(), &w).unwrap();
    let want = brute(&term, &w, None);
    for (g, b) in got.iter().zip(&want) {
        assert!((g.value - b).abs() < 1e-5 * total, "{} vs {b}", g.value);
    }
    // Gaussian kernel σ = 0.2: F(x) = erfc(−x/(σ√2))/2, written here independently.
    let sigma = 0.2;
    let kernel = Kernel::new(&[Envelope::Gaussian {
        sigma: tprf::scalar::ratio(1, 5),
    }])
    .unwrap();
    let f = |x: f64| 0.5 * libm::erfc(-x / (sigma * 2f64.sqrt()));
    let got = term.binned(&kernel, &w).unwrap();
    let want = brute(&term, &w, Some(&f));
    for (g, b) in got.iter().zip(&want) {
        assert!((g.value - b).abs() < 1e-7 * total, "{} vs {b}", g.value);
        assert!(g.error < 1e-8 * total);
    }
}

fn floor_scene(blocker: bool) -> Scene {
    let mut spec = SceneSpec::new("floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 2)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(2, 2),
        )));
    if blocker {
        spec = spec.segment(SegmentSpec::new(
            "blocker",
            Point::new(tprf::scalar::ratio(-1, 2), tprf::scalar::ratio(1, 1)),
            Point::new(tprf::scalar::ratio(1, 2), tprf::scalar::ratio(1, 1)),
            Material::Black,
        ));
    }
    spec.build().unwrap()
}

#[test]
fn occlusion_cuts_are_exact() {
    // The blocker y = 1, x ∈ (−1/2, 1/2) shades x ∈ (−1, 1) of the floor from the source
    // (0, 2) (s ∈ (3/8, 5/8)) and x ∈ (−3, −1) from the observer (2, 2) (lines through its
    // ends meet y = 0 at 2 − 2·(5/2) = −3 and 2 − 2·(3/2) = −1: s ∈ (1/8, 3/8)). Visible:
    // s ∈ [0, 1/8] ∪ [5/8, 1].
    let scene = floor_scene(true);
    let set = single_bounce_terms(&scene, None).unwrap();
    assert_eq!(set.channels.len(), 1);
    assert_eq!(set.channels[0].len(), 1);
    let term = &set.channels[0][0];
    assert_eq!(term.bounces, Some(1));
    let p = term.term.parameters();
    let pieces: Vec<(f64, f64)> = p["pieces"]
        .as_array()
        .unwrap()
        .iter()
        .map(|q| (q["s0"].as_f64().unwrap(), q["s1"].as_f64().unwrap()))
        .collect();
    assert_eq!(pieces, vec![(0.0, 0.125), (0.625, 1.0)]);
    // The mass is the independent steady state over the visible parts x ∈ [−4, −3] ∪ [1, 4].
    let i = 1.0 / (2.0 * PI);
    let want = simpson_flatland([0.0, 2.0], [2.0, 2.0], -4.0, -3.0, 0.5, i, None)
        + simpson_flatland([0.0, 2.0], [2.0, 2.0], 1.0, 4.0, 0.5, i, None);
    let m = term.term.mass().unwrap();
    assert!((m.value - want).abs() < 1e-11 * want, "{m:?} vs {want}");
    // The visibility cuts are jumps of the density.
    let jumps = term
        .term
        .breakpoints()
        .iter()
        .filter(|b| b.kind == BreakpointKind::Jump)
        .count();
    assert!(jumps >= 2);
}

#[test]
fn render_routes_the_term_and_books_the_diffuse_hand_off() {
    let scene = floor_scene(false);
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let tprf = &r.render.tprfs[0];
    assert_eq!(tprf.continuous.len(), 1);
    assert_eq!(tprf.continuous[0].term.kind(), "diffuse_single");
    // The ledger: the floor subtends 2·atan(4/2) of the source's full turn; half of what
    // arrives is handed to diffuse transport, half absorbed.
    let arriving = 2.0 * 2f64.atan() / (2.0 * PI);
    let l = r.ledger();
    let diffused = l.diffused();
    assert!((diffused - 0.5 * arriving).abs() < 1e-12, "{diffused}");
    assert!((l.absorbed_by(tprf::transport::Element::Segment(0)) - 0.5 * arriving).abs() < 1e-12);
    assert!(r.balanced(), "imbalance {}", l.imbalance());
    // Measured through the shared sensor path: the bins add the direct Dirac term (I/r at
    // t = 2) and the continuous term's mass.
    let sensor = tprf::sensor::Sensor::new(
        Envelope::Dirac,
        Envelope::Dirac,
        Bins::from_f64(0.0, 0.25, 64).unwrap().into(),
    )
    .unwrap();
    let e = sensor.expected(tprf).unwrap();
    let total: f64 = e.values.iter().sum();
    let direct = 1.0 / (2.0 * PI) / 2.0;
    let mass = tprf.continuous[0].term.mass().unwrap().value;
    assert!(
        (total - direct - mass).abs() < 1e-12,
        "{total} vs {}",
        direct + mass
    );
    // With max_bounces = 0 the single bounce is left out.
    let r0 = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new().with_max_bounces(0)),
    )
    .unwrap();
    assert!(r0.render.tprfs[0].continuous.is_empty());
}

#[test]
fn camera_pixels_cut_the_segment_at_their_edges() {
    // A camera at (0, 4) looking straight down with 4 pixels and tan(fov/2) = 1 sees the
    // floor x ∈ [−4, 4] (y = 0) through pixel edges at offsets 1, 1/2, 0, −1/2, −1, i.e. at
    // x = ∓4, ∓2, 0: each pixel sees a quarter, s ∈ [k/4, (k+1)/4].
    let scene = SceneSpec::new("cam")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .emitter(Emitter::point("e", Point::new_i(1, 3)))
        .observer(Observer::Camera(Camera::new(
            "cam",
            Point::new_i(0, 4),
            Point::new_i(0, -1),
            4,
            tprf::scalar::ratio(1, 1),
        )))
        .build()
        .unwrap();
    let set = single_bounce_terms(&scene, None).unwrap();
    assert_eq!(set.channels.len(), 4);
    let mut seen = Vec::new();
    for ch in &set.channels {
        assert_eq!(ch.len(), 1);
        let p = ch[0].term.parameters();
        let q = &p["pieces"][0];
        seen.push((q["s0"].as_f64().unwrap(), q["s1"].as_f64().unwrap()));
    }
    seen.sort_by(|a, b| a.0.total_cmp(&b.0));
    assert_eq!(
        seen,
        vec![(0.0, 0.25), (0.25, 0.5), (0.5, 0.75), (0.75, 1.0)]
    );
}

/// A mirror then a Lambertian floor: the floor y = 0, x ∈ [0, 8] (ρ = 1/2), a (R = 3/4)
/// vertical mirror x = −1, y ∈ [0, 6], the source (1, 2), and a cosine meter at (3, 1)
/// facing (1, −1): it sees light from ω with n·ω > 0, i.e. the floor at x > 2 and neither
/// the source, the mirror nor the source's image. The image source is (−3, 2); its rays
/// meet the mirror at y = 2 − 4/(x + 3) ∈ (0, 6) for every floor point, so the whole floor
/// is lit by way of the mirror too.
fn mirror_floor_scene() -> Scene {
    SceneSpec::new("mirror then floor")
        .segment(SegmentSpec::new(
            "floor",
            Point::new_i(0, 0),
            Point::new_i(8, 0),
            Material::lambertian(tprf::scalar::ratio(1, 2)),
        ))
        .segment(SegmentSpec::new(
            "mirror",
            Point::new_i(-1, 6),
            Point::new_i(-1, 0),
            Material::mirror(tprf::scalar::ratio(3, 4)),
        ))
        .emitter(Emitter::point("e", Point::new_i(1, 2)))
        .observer(Observer::Point(PointObserver::cosine(
            "o",
            Point::new_i(3, 1),
            Point::new_i(1, -1),
        )))
        .build()
        .unwrap()
}

#[test]
fn a_mirror_before_the_diffuse_bounce_is_its_image_source() {
    let scene = mirror_floor_scene();
    let set = single_bounce_terms(&scene, None).unwrap();
    let terms = &set.channels[0];
    assert_eq!(terms.len(), 2);
    let direct = terms.iter().find(|t| t.bounces == Some(1)).unwrap();
    let via = terms.iter().find(|t| t.bounces == Some(2)).unwrap();
    // Both see the floor at x > 2 only (the meter's horizon): s ∈ (1/4, 1].
    for t in [direct, via] {
        let p = t.term.parameters();
        assert_eq!(p["pieces"].as_array().unwrap().len(), 1);
        assert_eq!(p["pieces"][0]["s0"].as_f64(), Some(0.25));
        assert_eq!(p["pieces"][0]["s1"].as_f64(), Some(1.0));
    }
    let p = via.term.parameters();
    assert_eq!(p["source"][0].as_f64(), Some(-3.0));
    assert_eq!(p["source"][1].as_f64(), Some(2.0));
    // Its coefficient is ρ·R = 1/2 · 3/4.
    assert_eq!(p["coefficient"].as_f64(), Some(0.375));
    // The image's Fermat point with the observer's image (3, −1) is at x = 1, outside the
    // seen part, so the onset is a jump at x = 2: L = √29 + √2.
    let (lo, _) = via.term.support();
    assert!((lo - (29f64.sqrt() + 2f64.sqrt())).abs() < 1e-12, "{lo}");
    assert_eq!(via.term.breakpoints()[0].kind, BreakpointKind::Onset);
    // The direct term's Fermat point: the line from (1, 2) to (3, −1) meets y = 0 at
    // x = 1 + 2·(2/3) = 7/3 > 2, inside: a singular onset at √13.
    let b = direct.term.breakpoints();
    assert_eq!(b[0].kind, BreakpointKind::Singularity);
    assert!((b[0].time - 13f64.sqrt()).abs() < 1e-12);
}
