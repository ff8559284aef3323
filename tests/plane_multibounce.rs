//! The multi-bounce diffuse layers (`tprf::plane::diffuse::diffuse_layers`): a closed diffuse
//! box (ledger, the decay by ρ per bounce, the steady state against an independent radiosity
//! solve), the seed's 2D world against the independent Monte Carlo (layer 2 per bin, and the
//! reported error bound), convergence under panel doubling, reciprocity, and the panel
//! model's own single bounce against the exact single-bounce term.
//!
//! Monte Carlo agreement is asked within k = 4 standard errors per bin plus the layer's
//! stated error: the run is seeded (seed 7, not tuned), so the test is deterministic; for a
//! correct pair of solvers one bin exceeds 4σ with probability 6·10⁻⁵ (normal
//! approximation: thousands of scoring paths per bin here), so across the 80 bins a false
//! failure has odds of about 1 in 200 for a fresh seed.

use nalgebra::{DMatrix, DVector};
use std::f64::consts::PI;
use tprf::plane::diffuse::{diffuse_layers, DiffuseLayers, LayerOptions};
use tprf::plane::montecarlo::{trace, McOptions};
use tprf::plane::*;
use tprf::scalar::ratio;
use tprf::sensor::Bins;

fn pt(x: (i64, i64), y: (i64, i64)) -> Point {
    Point::new(ratio(x.0, x.1), ratio(y.0, y.1))
}

/// The square [−1, 1]² with Lambertian walls of albedo `rho` (counter-clockwise, so every
/// front faces in), a point source of energy 1 at `e` and a fluence observer at `o`.
fn closed_box(rho: (i64, i64), e: Point, o: Point) -> Scene {
    let r = ratio(rho.0, rho.1);
    let c = [(-1, -1), (1, -1), (1, 1), (-1, 1)];
    let mut spec = SceneSpec::new("closed box");
    for i in 0..4 {
        let (a, b) = (c[i], c[(i + 1) % 4]);
        spec = spec.segment(SegmentSpec::new(
            &format!("wall{i}"),
            Point::new_i(a.0, a.1),
            Point::new_i(b.0, b.1),
            Material::lambertian(r.clone()),
        ));
    }
    spec.emitter(Emitter::point("e", e))
        .observer(Observer::Point(PointObserver::fluence("o", o)))
        .build()
        .unwrap()
}

/// The seed's 2D world: walls x = ±2 (half length `half`) of albedo 1/2 facing each other.
fn seed_world(half: i64, e: Point, o: Point) -> Scene {
    let h = ratio(1, 2);
    SceneSpec::new("seed 2D world")
        .segment(SegmentSpec::new(
            "left",
            Point::new_i(-2, half),
            Point::new_i(-2, -half),
            Material::lambertian(h.clone()),
        ))
        .segment(SegmentSpec::new(
            "right",
            Point::new_i(2, -half),
            Point::new_i(2, half),
            Material::lambertian(h),
        ))
        .emitter(Emitter::point("light", e))
        .observer(Observer::Point(PointObserver::fluence("eye", o)))
        .build()
        .unwrap()
}

fn total(d: &DiffuseLayers, k: u32) -> f64 {
    d.layer(k).unwrap().binned[0].iter().sum()
}

/// The steady-state fluence at `o` of a square box of albedo `rho`, point source (I = 1/2π)
/// at `e`, split into `n` panels per wall: the radiosity (I − ρFᵀ)P = ρE₀ with Hottel's
/// crossed-strings form factors (exact for flat panels of a convex enclosure), the direct
/// irradiance E₀ of each panel as I·(angle it subtends at e), and the reading
/// Σ (P_i/L_i)/2 · (angle panel i subtends at o) (radiance b/2 for a flatland Lambertian
/// emitter of exitance b; cos θx dx / r = dθ). Returns (single bounce, all bounces).
/// Independent of the transient code: no time, no shared functions.
fn steady_box(rho: f64, e: (f64, f64), o: (f64, f64), n: usize) -> (f64, f64) {
    let c = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
    let mut panels = Vec::new();
    for w in 0..4 {
        let (a, b) = (c[w], c[(w + 1) % 4]);
        for i in 0..n {
            let t0 = i as f64 / n as f64;
            let t1 = (i + 1) as f64 / n as f64;
            let p = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
            panels.push((w, p(t0), p(t1)));
        }
    }
    let d = |p: (f64, f64), q: (f64, f64)| (p.0 - q.0).hypot(p.1 - q.1);
    let angle = |x: (f64, f64), p: (f64, f64), q: (f64, f64)| {
        let (u, v) = ((p.0 - x.0, p.1 - x.1), (q.0 - x.0, q.1 - x.1));
        (u.0 * v.1 - u.1 * v.0).atan2(u.0 * v.0 + u.1 * v.1).abs()
    };
    let m = panels.len();
    let mut a = DMatrix::<f64>::identity(m, m);
    for (i, pi) in panels.iter().enumerate() {
        for (j, pj) in panels.iter().enumerate() {
            if pi.0 == pj.0 {
                continue;
            }
            let li = d(pi.1, pi.2);
            // F_{i→j} = |crossed − uncrossed| / (2 L_i).
            let f = ((d(pi.1, pj.2) + d(pi.2, pj.1)) - (d(pi.1, pj.1) + d(pi.2, pj.2))).abs()
                / (2.0 * li);
            // Power arriving at j from i: F_{i→j} P_i.
            a[(j, i)] -= rho * f;
        }
    }
    let intensity = 1.0 / (2.0 * PI);
    let e0 = DVector::from_iterator(
        m,
        panels.iter().map(|p| rho * intensity * angle(e, p.1, p.2)),
    );
    let p = a.lu().solve(&e0).unwrap();
    let read = |pw: &DVector<f64>| -> f64 {
        panels
            .iter()
            .enumerate()
            .map(|(i, q)| pw[i] / d(q.1, q.2) / 2.0 * angle(o, q.1, q.2))
            .sum()
    };
    (read(&e0), read(&p))
}

#[test]
fn closed_box_ledger_decay_and_steady_state() {
    let (rho, kmax) = (0.5, 14u32);
    let scene = closed_box((1, 2), pt((1, 4), (-1, 2)), pt((-1, 2), (1, 4)));
    // Every path leg is shorter than the diagonal 2√2, so layer 14 (15 legs) arrives before
    // 15·2√2 ≈ 42.4 < 45: nothing is in flight at the horizon.
    let bins = Bins::from_f64(0.0, 0.5, 90).unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins)
            .with_max_bounces(kmax)
            .with_tolerance(2e-2)
            .with_initial_panel(0.5),
    )
    .unwrap();
    // The ledger: the model received ρ·(everything emitted): the four walls subtend the
    // full 2π around the source, so the first bounce diffuses ρ·1; nothing escapes (closed)
    // or is late; what was received is absorbed or still pending (S_K).
    let l = &d.ledger;
    let received: f64 = l.received.iter().sum();
    assert!((received - rho).abs() < 1e-12, "received {received}");
    assert!(l.imbalance().abs() < 1e-12, "imbalance {}", l.imbalance());
    assert!(
        l.escaped_outside.abs() < 1e-12,
        "escaped {}",
        l.escaped_outside
    );
    assert!(l.in_flight.abs() < 1e-15, "in flight {}", l.in_flight);
    // Decay: in a closed box every diffused unit arrives at the walls again (the walls
    // subtend the whole half-plane in front of each point), so what the k-th bounce
    // diffuses is ρ times what the (k−1)-th diffused: S_k = ρᵏ (emitted 1). The model keeps
    // this to rounding (each node's transfer fractions sum to one).
    for k in 1..=kmax {
        let s = d.layer(k).unwrap().diffused;
        assert!((s - rho.powi(k as i32)).abs() < 1e-12, "S_{k} = {s}");
    }
    let pending: f64 = l.pending.iter().sum();
    assert!((pending - rho.powi(kmax as i32)).abs() < 1e-12);
    // Absorbed = received − pending: 1/2 − 2⁻¹⁴.
    let absorbed: f64 = l.absorbed.iter().sum();
    assert!((absorbed - (rho - rho.powi(kmax as i32))).abs() < 1e-12);
    // The tail bound: S_K·ρ/(1 − ρ) = S_K for ρ = 1/2.
    assert!((d.tail.bound - pending).abs() < 1e-15);
    // The readings decay by ρ per bounce once the radiosity is uniform over the walls
    // (the closed box's form factors are stochastic, so (ρF)ᵏ tends to ρᵏ times the
    // projection on the constant): the ratio of successive layer totals tends to ρ.
    let ratio_late = total(&d, 12) / total(&d, 11);
    assert!((ratio_late - rho).abs() < 1e-3, "ratio {ratio_late}");
    // The steady state: Σ_{k ≥ 2} of the layers (their time integrals: everything is
    // before the horizon) plus the tail Σ_{k > K} ≈ R_K·ρ/(1 − ρ) (the decay just checked)
    // equals the steady multi-bounce reading of the independent radiosity solve (converged:
    // 256 and 512 panels per wall agree to 1e-6 relative, checked below).
    let (s1, all) = steady_box(rho, (0.25, -0.5), (-0.5, 0.25), 256);
    let (_, all2) = steady_box(rho, (0.25, -0.5), (-0.5, 0.25), 512);
    assert!((all - all2).abs() < 1e-6 * all);
    let multi_steady = all - s1;
    let mut multi = 0.0;
    let mut err = 0.0;
    for k in 2..=kmax {
        multi += total(&d, k);
        err += d.layer(k).unwrap().error;
    }
    let tail = total(&d, kmax) * rho / (1.0 - rho);
    multi += tail;
    assert!(
        (multi - multi_steady).abs() <= err + 1e-4 * multi_steady,
        "layers {multi} (stated error {err}) vs steady {multi_steady}"
    );
    // And the stated error is meaningful (a few per cent, not a blanket).
    assert!(err < 0.05 * multi_steady, "error {err} of {multi_steady}");
}

#[test]
fn seed_world_layer2_against_monte_carlo_and_convergence() {
    let scene = seed_world(20, Point::new_i(0, 0), Point::new_i(1, 0));
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(2)
            .with_tolerance(1e-9)
            .with_initial_panel(1.0)
            .with_substeps(2)
            .with_max_levels(4),
    )
    .unwrap();
    assert_eq!(d.levels.len(), 4);
    let mc = trace(
        &scene,
        &McOptions {
            paths: 400_000,
            seed: 7,
            max_bounces: 2,
            detector: 0.0,
            bins,
        },
    )
    .unwrap();
    let c = &mc.channels[0];
    let l2 = d.layer(2).unwrap();
    let mut scored = 0;
    for (b, ((&m, &s), (&v, &e))) in c.layers[2]
        .iter()
        .zip(&c.layer_std_error[2])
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
    assert!(scored > 60, "{scored} bins scored");
    // Convergence: the L1 error of levels 0, 1, 2 against the finest level falls by at least
    // the first-order factor 1/2 per panel doubling (the stated order: ≥ 1; the layer starts
    // with a jump, where panels of length h smear the onset over ~h).
    let reference = &d.levels[3].binned[1][0];
    let norm: f64 = reference.iter().sum();
    let err: Vec<f64> = d.levels[..3]
        .iter()
        .map(|lv| {
            lv.binned[1][0]
                .iter()
                .zip(reference)
                .map(|(a, b)| (a - b).abs())
                .sum::<f64>()
                / norm
        })
        .collect();
    for w in err.windows(2) {
        assert!(w[1] <= 0.5 * w[0], "errors {err:?}");
    }
    // The reported error bound holds against the Monte Carlo: the L1 distance to the MC is
    // at most the stated L1 error plus 3× the MC's expected L1 noise Σσ·√(2/π).
    let dist: f64 = l2.binned[0]
        .iter()
        .zip(&c.layers[2])
        .map(|(a, b)| (a - b).abs())
        .sum();
    let noise: f64 = c.layer_std_error[2].iter().sum::<f64>() * (2.0 / PI).sqrt();
    assert!(
        dist <= l2.error + 3.0 * noise,
        "L1 distance {dist} vs stated {} + 3·noise {noise}",
        l2.error
    );
    // Totals: the layer's energy agrees with the MC's to its standard error (4σ).
    let mc_total: f64 = c.layers[2].iter().sum();
    let mc_se: f64 = c.layer_std_error[2]
        .iter()
        .map(|s| s * s)
        .sum::<f64>()
        .sqrt();
    let tot: f64 = l2.binned[0].iter().sum();
    assert!(
        (tot - mc_total).abs() <= 4.0 * mc_se + l2.error,
        "{tot} vs {mc_total} ± {mc_se}"
    );
}

#[test]
fn reciprocity_of_the_two_bounce_layer() {
    // Swap a point emitter and a fluence observer (both isotropic): the flatland kernel
    // G = cos θx cos θy / r is symmetric, so the two-bounce response is the same function
    // of time both ways (emitter energy 1 on both sides).
    let (a, b) = (pt((-1, 1), (1, 2)), pt((1, 2), (-1, 1)));
    let fwd = seed_world(5, a.clone(), b.clone());
    let bwd = seed_world(5, b, a);
    let opts = LayerOptions::new(Bins::from_f64(0.0, 0.5, 60).unwrap())
        .with_max_bounces(2)
        .with_tolerance(1e-9)
        .with_initial_panel(0.5)
        .with_max_levels(3);
    let f = diffuse_layers(&fwd, &opts).unwrap();
    let g = diffuse_layers(&bwd, &opts).unwrap();
    let (lf, lg) = (f.layer(2).unwrap(), g.layer(2).unwrap());
    // Per bin within both stated errors, plus a floor of 10⁻⁶ of the layer's total: at the
    // end of the support (the longest paths, masses ~10⁻⁸ of the total) the model's layer
    // ends within a grid step of the true end, which the levels' difference does not see.
    let floor = 1e-6 * lf.binned[0].iter().sum::<f64>();
    for (i, ((x, ex), (y, ey))) in lf.binned[0]
        .iter()
        .zip(&lf.bin_error[0])
        .zip(lg.binned[0].iter().zip(&lg.bin_error[0]))
        .enumerate()
    {
        assert!(
            (x - y).abs() <= ex + ey + floor,
            "bin {i}: {x} ± {ex} vs {y} ± {ey}"
        );
    }
    let (tf, tg) = (
        lf.binned[0].iter().sum::<f64>(),
        lg.binned[0].iter().sum::<f64>(),
    );
    assert!(tf > 0.0 && (tf - tg).abs() <= 1e-3 * tf, "{tf} vs {tg}");
    assert!(lf.error < 0.05 * tf);
}

#[test]
fn model_single_bounce_matches_the_exact_term() {
    // The panel model's layer 1 (exact first leg, Gauss–Legendre last leg) against the exact
    // single-bounce continuous term of the render. Per bin, the panel rule's error oscillates
    // in sign from bin to bin (panels of constant radiosity alias against the bins: within a
    // panel, where light arrives and when are not correlated in the model); so the check is
    // on the L1 distance over the bins, against the stated L1 error, and on the total.
    let scene = seed_world(20, Point::new_i(0, 0), Point::new_i(1, 0));
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone())
            .with_max_bounces(1)
            .with_tolerance(1e-9)
            .with_max_levels(4),
    )
    .unwrap();
    let r = render(&scene, &RenderOptions::new(tprf::Budget::new())).unwrap();
    let kernel = tprf::sensor::Kernel::from_envelope(&tprf::sensor::Envelope::Dirac).unwrap();
    let l1 = d.layer(1).unwrap();
    let (mut exact_total, mut dist) = (0.0, 0.0);
    for (i, w) in bins.windows_f64().iter().enumerate() {
        let mut exact = 0.0;
        for c in &r.render.tprfs[0].continuous {
            exact += c.term.mass_in(&kernel, *w).unwrap().value;
        }
        exact_total += exact;
        dist += (l1.binned[0][i] - exact).abs();
    }
    assert!(
        dist <= l1.error,
        "L1 distance {dist} vs stated {}",
        l1.error
    );
    assert!(
        l1.error < 0.02 * exact_total,
        "stated {} of {exact_total}",
        l1.error
    );
    let model_total: f64 = l1.binned[0].iter().sum();
    assert!((model_total - exact_total).abs() <= 1e-4 * exact_total);
}

#[test]
fn bad_options_and_scenes_are_errors() {
    let scene = seed_world(20, Point::new_i(0, 0), Point::new_i(1, 0));
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let e = diffuse_layers(
        &scene,
        &LayerOptions::new(bins.clone()).with_tolerance(-1.0),
    )
    .unwrap_err();
    assert!(e.to_string().contains("tolerance = -1"), "{e}");
    let e =
        diffuse_layers(&scene, &LayerOptions::new(bins.clone()).with_max_panels(10)).unwrap_err();
    assert!(e.to_string().contains("max_panels = 10"), "{e}");
    let mirror = SceneSpec::new("m")
        .segment(SegmentSpec::new(
            "m",
            Point::new_i(-1, 1),
            Point::new_i(1, 1),
            Material::thin(ratio(1, 2), ratio(1, 4)),
        ))
        .emitter(Emitter::point("e", Point::new_i(0, 0)))
        .observer(Observer::Point(PointObserver::fluence(
            "o",
            Point::new_i(0, -1),
        )))
        .build()
        .unwrap();
    let e = diffuse_layers(&mirror, &LayerOptions::new(bins)).unwrap_err();
    assert!(e.to_string().contains("material thin"), "{e}");
}

#[test]
fn render_route_ledger_and_sensor() {
    // The layers through the shared render path: continuous terms of bounce counts 2..=4 in
    // the eye's TPRF, the ledger still balanced with the layers' accounts booked, and the
    // shared sensor reading the layers' masses.
    let scene = seed_world(20, Point::new_i(0, 0), Point::new_i(1, 0));
    let bins = Bins::from_f64(0.0, 0.5, 80).unwrap();
    let layers = LayerOptions::new(bins.clone())
        .with_max_bounces(6)
        .with_tolerance(0.05)
        .with_max_levels(3);
    let budget = tprf::Budget::new()
        .with_max_bounces(4)
        .with_horizon(tprf::scalar::ratio(40, 1));
    let r = render(
        &scene,
        &RenderOptions::new(budget).with_diffuse_layers(layers.clone()),
    )
    .unwrap();
    let d = r.diffuse.as_ref().unwrap();
    // The budget's bounce limit (4) caps the layers (6).
    assert_eq!(d.layers.len(), 4);
    let counts: Vec<Option<u32>> = r.render.tprfs[0]
        .continuous
        .iter()
        .filter(|c| c.term.kind() == "diffuse_layer")
        .map(|c| c.bounces)
        .collect();
    assert_eq!(counts, vec![Some(2), Some(3), Some(4)]);
    assert!(r.balanced(), "imbalance {}", r.ledger().imbalance());
    // The diffused account: what the tracer handed over (a render without the layers),
    // minus what the layers' model received (S_1), plus S_4 (not yet propagated).
    let r0 = render(
        &scene,
        &RenderOptions::new(
            tprf::Budget::new()
                .with_max_bounces(4)
                .with_horizon(tprf::scalar::ratio(40, 1)),
        ),
    )
    .unwrap();
    let received: f64 = d.ledger.received.iter().sum();
    let want = r0.ledger().diffused() - received + d.tail.pending;
    assert!(
        (r.ledger().diffused() - want).abs() < 1e-12,
        "{} vs {want}",
        r.ledger().diffused()
    );
    assert!((received - r0.ledger().diffused()).abs() < 1e-12 * received);
    // The sensor: Dirac bins read each layer's binned masses.
    let sensor = tprf::sensor::Sensor::new(
        tprf::sensor::Envelope::Dirac,
        tprf::sensor::Envelope::Dirac,
        bins.clone().into(),
    )
    .unwrap();
    let only: Vec<_> = r.render.tprfs[0]
        .continuous
        .iter()
        .filter(|c| c.term.kind() == "diffuse_layer")
        .cloned()
        .collect();
    let m = sensor
        .expected(&tprf::response::WithContinuous(
            &tprf::ImpulseTrain::<f64>::empty(),
            &only,
        ))
        .unwrap();
    for (i, v) in m.values.iter().enumerate() {
        let want: f64 = (2..=4).map(|k| d.layer(k).unwrap().binned[0][i]).sum();
        assert!(
            (v - want).abs() <= 1e-12 * want.abs().max(1e-300),
            "bin {i}: {v} vs {want}"
        );
    }
    // Bins past the horizon are an error, naming both.
    let late = LayerOptions::new(Bins::from_f64(0.0, 0.5, 100).unwrap());
    let e = render(
        &scene,
        &RenderOptions::new(tprf::Budget::new().with_horizon(tprf::scalar::ratio(40, 1)))
            .with_diffuse_layers(late),
    )
    .unwrap_err();
    assert!(e.to_string().contains("after the horizon 40"), "{e}");
}

#[test]
fn cli_measure_with_diffuse_layers() {
    // `tprf measure --diffuse-layers 3`: the measurement gains layers 2 and 3 (the library's
    // binned masses, the same options), and the report says how refinement stopped.
    let dir = std::env::temp_dir().join(format!("tprf-multibounce-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("seed.json");
    std::fs::write(
        &path,
        r#"{"dimension": 2, "name": "seed 2D world",
 "segments": [
  {"name": "left", "from": [-2, 20], "to": [-2, -20], "material": {"type": "lambertian", "albedo": "1/2"}},
  {"name": "right", "from": [2, -20], "to": [2, 20], "material": {"type": "lambertian", "albedo": "1/2"}}],
 "emitters": [{"name": "light", "type": "point", "position": [0, 0]}],
 "observers": [{"type": "point", "name": "eye", "position": [1, 0], "definition": "fluence"}]}"#,
    )
    .unwrap();
    let run = |extra: &[&str]| -> serde_json::Value {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_tprf"))
            .arg("measure")
            .arg(&path)
            .args(["--bins", "0,0.5,80"])
            .args(extra)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let base = run(&[]);
    let with = run(&["--diffuse-layers", "3", "--diffuse-tolerance", "0.05"]);
    assert_eq!(with["diffuse_layers"]["stop"], "converged");
    assert!(base.get("diffuse_layers").is_none());
    let scene = seed_world(20, Point::new_i(0, 0), Point::new_i(1, 0));
    let d = diffuse_layers(
        &scene,
        &LayerOptions::new(Bins::from_f64(0.0, 0.5, 80).unwrap())
            .with_max_bounces(3)
            .with_tolerance(0.05),
    )
    .unwrap();
    let (b, w) = (
        base["expected"].as_array().unwrap(),
        with["expected"].as_array().unwrap(),
    );
    for i in 0..80 {
        let want = d.layer(2).unwrap().binned[0][i] + d.layer(3).unwrap().binned[0][i];
        let got = w[i].as_f64().unwrap() - b[i].as_f64().unwrap();
        assert!(
            (got - want).abs() <= 1e-12 + 1e-9 * want,
            "bin {i}: {got} vs {want}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// The first leg is cut exactly at cone edges and at shadow lines, so what the model receives
/// is exact for any panel size (here panels of length 1, two levels). A floor y = 0 from
/// x = −4 to 4 (front up) of albedo 1/2:
/// - a cone of energy 1 at (0, 1) from direction (−1, −3) to (1, −3) lands wholly on the
///   floor, on x ∈ [−1/3, 1/3], so the floor receives ρ·1 = 1/2;
/// - a point source of energy 1 at (0, 1) (I = 1/2π) with a black occluder from (1, 5/8) to
///   (2, 5/8): the rays through its ends meet the floor at x = 8/3 and x = 16/3 (beyond the
///   end), so the floor is lit on [−4, 8/3], which subtends atan 4 + atan(8/3) from the
///   source: it receives ρ·(atan 4 + atan 8/3)/2π.
///
/// The edges ±1/3 and 8/3 are never panel edges (those are dyadic) nor delay-step roots (the
/// delays there, √10/3 and √73/3, are irrational; the steps are dyadic).
///
/// A missing cut leaves a piece that straddles the edge, classified whole by its midpoint:
/// an error of the order of a piece's angle (about 0.1 rad here), far above 1e-12.
#[test]
fn first_leg_is_cut_at_cone_edges_and_shadows() {
    let floor = || {
        SegmentSpec::new(
            "floor",
            Point::new_i(-4, 0),
            Point::new_i(4, 0),
            Material::lambertian(ratio(1, 2)),
        )
    };
    let opts = || {
        LayerOptions::new(Bins::from_f64(0.0, 0.25, 40).unwrap())
            .with_max_bounces(2)
            .with_initial_panel(1.0)
            .with_max_levels(2)
    };
    let cone = SceneSpec::new("cone over a floor")
        .segment(floor())
        .emitter(Emitter::cone(
            "cone",
            Point::new_i(0, 1),
            Point::new_i(-1, -3),
            Point::new_i(1, -3),
        ))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new_i(3, 1),
        )))
        .build()
        .unwrap();
    let d = diffuse_layers(&cone, &opts()).unwrap();
    let received: f64 = d.ledger.received.iter().sum();
    assert!((received - 0.5).abs() < 1e-12, "cone: received {received}");

    let shadow = SceneSpec::new("shadow on a floor")
        .segment(floor())
        .segment(SegmentSpec::new(
            "occluder",
            pt((1, 1), (5, 8)),
            pt((2, 1), (5, 8)),
            Material::Black,
        ))
        .emitter(Emitter::point("light", Point::new_i(0, 1)))
        .observer(Observer::Point(PointObserver::fluence(
            "eye",
            Point::new_i(-3, 1),
        )))
        .build()
        .unwrap();
    let d = diffuse_layers(&shadow, &opts()).unwrap();
    let received: f64 = d.ledger.received.iter().sum();
    let expected = 0.5 * (4f64.atan() + (8.0f64 / 3.0).atan()) / (2.0 * PI);
    assert!(
        (received - expected).abs() < 1e-12,
        "shadow: received {received}, expected {expected}"
    );
}
