//! World generators shared by the property tests (tests/properties.rs, tests/closed_form.rs):
//! 2–5 interfaces with random kernels, media, boundaries, an emitter and observers.
#![allow(dead_code)] // each test crate uses a part

use num_traits::{One, Zero};
use proptest::prelude::*;
use tprf::line::{
    Coefficients, Emitter, Interface, InterfaceKind, Medium, Observer, ScatteringKernel, World,
    WorldSpec,
};
use tprf::scalar::ratio;
use tprf::Exact;

pub fn q(n: i64, d: i64) -> Exact {
    ratio(n, d)
}

/// Reflectance and transmittance on a grid of eighths with R + T ≤ 1.
pub fn coefficients() -> impl Strategy<Value = Coefficients> {
    (0i64..=8)
        .prop_flat_map(|r| (Just(r), 0i64..=(8 - r)))
        .prop_map(|(r, t)| Coefficients::new(q(r, 8), q(t, 8)))
}

#[derive(Debug, Clone)]
pub enum KindChoice {
    Symmetric(Coefficients),
    Asymmetric(Coefficients, Coefficients),
    Fresnel,
    Virtual,
}

pub fn kind(symmetric_only: bool) -> impl Strategy<Value = KindChoice> {
    let asym = if symmetric_only { 0 } else { 2 };
    prop_oneof![
        3 => coefficients().prop_map(KindChoice::Symmetric),
        asym => (coefficients(), coefficients()).prop_map(|(a, b)| KindChoice::Asymmetric(a, b)),
        1 => Just(KindChoice::Fresnel),
        1 => Just(KindChoice::Virtual),
    ]
}

pub fn gap() -> impl Strategy<Value = Exact> {
    prop_oneof![
        Just(q(1, 2)),
        Just(q(1, 1)),
        Just(q(3, 2)),
        Just(q(2, 1)),
        Just(q(1, 3))
    ]
}

pub fn index() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(1, 1)), Just(q(3, 2)), Just(q(2, 1)), Just(q(4, 3))]
}

pub fn transmittance() -> impl Strategy<Value = Exact> {
    prop_oneof![2 => Just(q(1, 1)), 1 => Just(q(9, 10)), 1 => Just(q(1, 2))]
}

pub fn energy() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(0, 1)), Just(q(1, 1)), Just(q(1, 2)), Just(q(3, 1))]
}

pub fn sensitivity() -> impl Strategy<Value = Exact> {
    prop_oneof![Just(q(0, 1)), Just(q(1, 1)), Just(q(1, 2))]
}

/// A generated world: 2–5 interfaces, random kernels, media, a boundary possibly at either
/// end, one emitter in the first (clear) medium and observers in the first and, when it is
/// clear, the last medium.
#[derive(Debug, Clone)]
pub struct Generated {
    pub spec: WorldSpec,
}

pub fn world(symmetric_only: bool) -> impl Strategy<Value = Generated> {
    (2usize..=5)
        .prop_flat_map(move |n| {
            (
                prop::collection::vec(gap(), n - 1),
                prop::collection::vec(kind(symmetric_only), n),
                prop::collection::vec((index(), transmittance()), n - 1),
                (any::<bool>(), any::<bool>()),
                (
                    energy(),
                    energy(),
                    prop_oneof![Just(q(0, 1)), Just(q(1, 2)), Just(q(2, 1))],
                ),
                (sensitivity(), sensitivity(), sensitivity(), sensitivity()),
            )
        })
        .prop_map(
            |(gaps, kinds, media, (bl, br), (el, er, start), (s1, s2, s3, s4))| {
                let n = kinds.len();
                let mut positions = vec![q(0, 1)];
                for g in &gaps {
                    let last = positions.last().unwrap().clone();
                    positions.push(last + g.clone());
                }
                let mut spec = WorldSpec::new("generated");
                for (i, k) in kinds.into_iter().enumerate() {
                    let p = positions[i].clone();
                    let mut interface = match k {
                        KindChoice::Symmetric(c) => {
                            Interface::partial(p, c.reflectance, c.transmittance)
                        }
                        KindChoice::Asymmetric(a, b) => Interface::asymmetric(p, a, b),
                        KindChoice::Fresnel => Interface::fresnel(p),
                        KindChoice::Virtual => Interface::virtual_at(p),
                    };
                    if (i == 0 && bl) || (i == n - 1 && br) {
                        interface.kind = InterfaceKind::Boundary;
                    }
                    spec = spec.interface(interface);
                }
                for (j, (n_index, a)) in media.into_iter().enumerate() {
                    let a = if j == 0 { q(1, 1) } else { a };
                    spec = spec.medium(Medium {
                        index: n_index,
                        transmittance: a,
                    });
                }
                // Ensure something is emitted.
                let er = if el.is_zero() && er.is_zero() {
                    q(1, 1)
                } else {
                    er
                };
                let g0 = gaps[0].clone();
                let mut emitter = Emitter::new(q(0, 1) + g0.clone() * q(1, 3), el, er);
                emitter.start_time = start;
                spec = spec
                    .emitter(emitter)
                    .observer(Observer::new("near", g0 * q(2, 3), s1, s2));
                if spec.media.last().unwrap().transmittance.is_one() {
                    let lo = positions[n - 2].clone();
                    let hi = positions[n - 1].clone();
                    spec = spec.observer(Observer::new("far", (lo + hi) * q(1, 2), s3, s4));
                }
                Generated { spec }
            },
        )
}

pub fn build(g: &Generated) -> World {
    g.spec.clone().build().expect("generated worlds are valid")
}

/// The largest R + T of any real scattering interface (ρ in the decay bound).
pub fn rho(world: &World) -> Exact {
    world
        .kernels()
        .iter()
        .filter_map(|k| match k {
            ScatteringKernel::Scatter(sides) => Some(
                (sides.minus.reflectance.clone() + sides.minus.transmittance.clone())
                    .max(sides.plus.reflectance.clone() + sides.plus.transmittance.clone()),
            ),
            _ => None,
        })
        .max()
        .unwrap_or_else(Exact::zero)
}
