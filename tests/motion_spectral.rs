//! Spectral worlds with moving interfaces: wavelength-dependent coefficients of a moving
//! mirror evaluated in its rest frame at the Doppler-shifted wavelength, against a hand
//! derivation; with β = 0 the static spectral engine exactly.

use tprf::line::motion::{render_motion, render_motion_spectral, MotionError, MotionWorld};
use tprf::line::spectral::{render_spectral, SpectralWorld, SpectralWorldSpec};
use tprf::scalar::ratio;
use tprf::{Budget, Exact};

fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// A virtual end at −1, a static half-silvered front at 0 (R = T = 1/2), a back mirror at 1
/// with R(λ) rising linearly from 0 at 400 nm to 1 at 800 nm (T = 0), moving at `beta`; a
/// pulse at −1/2 sent right, an observer at −3/4 reading left-travelling light.
fn cavity(beta: &str) -> SpectralWorld {
    let text = format!(
        r#"{{
        "name": "spectral receding cavity",
        "interfaces": [
            {{ "position": -1, "type": "virtual" }},
            {{ "position": 0, "type": "partial",
               "from_left": {{ "reflectance": "1/2", "transmittance": "1/2" }} }},
            {{ "position": 1, "type": "partial",
               "from_left": {{ "reflectance": {{ "table": [
                   {{ "wavelength": 400, "value": 0 }}, {{ "wavelength": 800, "value": 1 }} ] }},
                 "transmittance": 0 }} }}
        ],
        "emitters": [ {{ "position": "-1/2", "to_right": 1 }} ],
        "observers": [ {{ "name": "o", "position": "-3/4", "from_right": 1 }} ],
        "velocities": [0, 0, "{beta}"]
    }}"#
    );
    let spec: SpectralWorldSpec = serde_json::from_str(&text).unwrap();
    spec.build().unwrap()
}

#[test]
fn the_second_return_uses_the_rest_frame_reflectance_at_the_twice_shifted_wavelength() {
    // β = 9/41, so the back mirror's Doppler factor is d = (1 − β)/(1 + β) = (32/41)/(50/41)
    // = 16/25 = (4/5)²: the rest-frame wavelength λ/√d = 5λ/4 is exact. λ₀ = 400 nm.
    //
    // Return 0 (front reflection): the pulse meets the front at t = 1/2, R = 1/2, and reaches
    // −3/4 at t = 5/4 with weight 1/2 and D = 1.
    // Return 1: transmitted (1/2) at t = 1/2 from x = 0, it meets the mirror at
    // t = (1 − 0 + 1/2)/(1 − β) = (3/2)(41/32) = 123/64, at x = 1 + β·123/64 = 91/64. In the
    // mirror's rest frame the light has 400·5/4 = 500 nm, where R = (500 − 400)/400 = 1/4;
    // the reflection scales the energy by d: 1/2 · 1/4 · 16/25 = 2/25, lab wavelength
    // 400/d = 625 nm. Back at the front at t = 123/64 + 91/64 = 107/32, T = 1/2: 1/25,
    // at −3/4 at t = 107/32 + 3/4 = 131/32.
    // Return 2: the front reflects 2/25 · 1/2 = 1/25 back at t = 107/32; it meets the mirror at
    // t = (1 + 107/32)(41/32) = 5699/1024, at x = 1 + (9/41)(5699/1024) = 2275/1024. The lab
    // wavelength is 625 nm, 625·5/4 = 3125/4 nm in the rest frame: R = (3125/4 − 400)/400 =
    // 61/64. Weight 1/25 · 61/64 · 16/25 = 61/2500, D = (16/25)² = 256/625 (976.5625 nm).
    // At the front at t = 5699/1024 + 2275/1024 = 3987/512, T = 1/2: 61/5000, at −3/4 at
    // t = 3987/512 + 3/4 = 4371/512. The next meeting with the mirror is at
    // (1 + 3987/512)(41/32) = 184459/16384 > 9, past the horizon: the table (400–800 nm)
    // is never asked for its rest-frame wavelength there (1220.7 nm).
    let world = MotionWorld::spectral(cavity("9/41"), &q(400, 1)).unwrap();
    let r = render_motion::<Exact>(&world, &Budget::new().with_horizon(q(9, 1))).unwrap();
    let got: Vec<(Exact, Exact, Exact)> = r.doppler[0]
        .iter()
        .map(|t| (t.time.clone(), t.doppler.clone(), t.weight.clone()))
        .collect();
    assert_eq!(
        got,
        vec![
            (q(5, 4), q(1, 1), q(1, 2)),
            (q(131, 32), q(16, 25), q(1, 25)),
            (q(4371, 512), q(256, 625), q(61, 5000)),
        ]
    );
    let lambda0 = q(400, 1);
    assert_eq!(r.doppler[0][1].wavelength(&lambda0), q(625, 1));
    assert_eq!(r.doppler[0][2].wavelength(&lambda0), q(15625, 16));
    assert_eq!(r.approximate_rest_wavelengths, 0);
    // The ledger balances exactly with the work: reflections of 1/2·1/4 and 1/25·61/64 at
    // the mirror did work (d − 1) times each: (1/8 + 61/1600)(16/25 − 1) = −(261/1600)(9/25).
    assert_eq!(r.render.ledger.imbalance(), q(0, 1));
    assert_eq!(r.render.ledger.work(), q(-261 * 9, 1600 * 25));
    // A horizon past the third meeting asks the table at 1220.7 nm: a clear error naming the
    // interface and the rest-frame wavelength.
    let err = render_motion::<Exact>(&world, &Budget::new().with_horizon(q(12, 1))).unwrap_err();
    let text = err.to_string();
    assert!(matches!(err, MotionError::Spectral { .. }), "{text}");
    assert!(
        text.contains("interfaces[2]") && text.contains("rest frame"),
        "{text}"
    );
    assert!(text.contains("outside the table"), "{text}");
}

#[test]
fn an_irrational_rest_frame_wavelength_is_rounded_and_counted() {
    // β = 1/3: d = 1/2 is not a rational square, so λ/√2 is rounded to f64 (and counted).
    // Return 1 then has R(400·√2) = (400√2 − 400)/400 = √2 − 1 (to f64 rounding), weight
    // 1/2 · (√2 − 1) · 1/2 · 1/2 (the front's T).
    let world = MotionWorld::spectral(cavity("1/3"), &q(400, 1)).unwrap();
    let r = render_motion::<f64>(&world, &Budget::new().with_horizon(q(5, 1))).unwrap();
    assert!(r.approximate_rest_wavelengths >= 1);
    let w = r.doppler[0][1].weight;
    let expected = 0.125 * (2f64.sqrt() - 1.0);
    assert!((w - expected).abs() < 1e-15, "{w} vs {expected}");
}

#[test]
fn with_beta_zero_it_is_the_static_spectral_engine() {
    // The spectral slab example (dispersive glass, tables of absorption and a coated back
    // interface) with every velocity 0: per wavelength the same trains and ledgers.
    let text = std::fs::read_to_string("examples/worlds/spectral-slab.json").unwrap();
    let spec: SpectralWorldSpec = serde_json::from_str(&text).unwrap();
    let n = spec.interfaces.len();
    let world = spec.with_velocities(vec![q(0, 1); n]).build().unwrap();
    let budget = Budget::new().with_max_bounces(5);
    let wavelengths = vec![q(450, 1), q(550, 1), q(1300, 2)];
    let statics = render_spectral::<Exact>(&world, &wavelengths, &budget).unwrap();
    let moving = MotionWorld::spectral(world, &q(500, 1)).unwrap();
    let renders = render_motion_spectral::<Exact>(&moving, &wavelengths, &budget).unwrap();
    for (s, m) in statics.renders.iter().zip(&renders) {
        assert_eq!(s.tprfs, m.render.tprfs);
        assert_eq!(s.ledger, m.render.ledger);
        assert_eq!(s.stop.reason, m.render.stop.reason);
        assert!(m.doppler.iter().flatten().all(|t| t.doppler == q(1, 1)));
    }
}

#[test]
fn moving_interfaces_next_to_a_dispersive_medium_are_refused() {
    // The slab's back coating (interface 2) next to the glass may not move.
    let text = std::fs::read_to_string("examples/worlds/spectral-slab.json").unwrap();
    let spec: SpectralWorldSpec = serde_json::from_str(&text).unwrap();
    let world = spec
        .with_velocities(vec![q(0, 1), q(0, 1), q(1, 10), q(0, 1)])
        .build()
        .unwrap();
    let err = MotionWorld::spectral(world.clone(), &q(500, 1)).unwrap_err();
    assert!(
        err.to_string().contains("media[1]") && err.to_string().contains("vacuum"),
        "{err}"
    );
    // And the static spectral engine refuses a moving world.
    let err = render_spectral::<Exact>(&world, &[q(500, 1)], &Budget::new()).unwrap_err();
    assert!(err.to_string().contains("velocities"), "{err}");
    // |β| ≥ 1 and a wrong count are errors of the spec.
    let bad: SpectralWorldSpec = serde_json::from_str(&text).unwrap();
    let e = bad
        .clone()
        .with_velocities(vec![q(0, 1), q(1, 1), q(0, 1), q(0, 1)])
        .build()
        .unwrap_err();
    assert!(e.to_string().contains("velocities[1]"), "{e}");
    let e = bad.with_velocities(vec![q(0, 1)]).build().unwrap_err();
    assert!(e.to_string().contains("1 given for 4"), "{e}");
}
