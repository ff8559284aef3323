//! What the 1D applications share below them: the probe scene in front of a stack, and exact
//! world values from the `f64` parameters of a fit.
//!
//! [`probe_world`] is the scene of the stack applications ([`crate::inverse::layers`], the rod
//! microgeometry of [`crate::inverse::sss`]): a boundary at x = −1, an emitter at −1/2
//! sending a unit pulse to the right, an observer at −1/4 reading left-travelling light, and
//! behind them the stack. The first return of an interface at x = p arrives at
//! 2p + [`PROBE_DELAY`] (1/2 out to 0 and 1/4 back to the observer, plus 2p).
//!
//! A fit moves real parameters; a world needs exact ones. [`quantize`] rounds a position to
//! the grid of [`DEPTH_QUANTUM`] = 2⁻²⁰ (short exact rationals, a fine time quantum), and
//! [`exact_fraction`] takes a coefficient in [0, 1] as the exact binary value of its `f64`.
//!
//! # Example
//! ```
//! use tprf::inverse::probe::{exact_fraction, probe_world, quantize, PROBE_DELAY};
//! use tprf::line::Interface;
//! use num_traits::One;
//! let r = exact_fraction("reflectance", 0.25)?;
//! let spec = probe_world("one interface", "front", vec![Interface::partial(quantize(1.0), r.clone(), tprf::Exact::one() - r)], vec![])?;
//! let world = spec.build().unwrap();
//! let train = tprf::line::render::<f64>(&world, &tprf::Budget::new()).unwrap().tprfs[0].terms.train();
//! // The first return of the interface at x = 1: weight 1/4 at 2·1 + 3/4 (exact time).
//! assert_eq!(train.terms()[0].time, tprf::scalar::ratio(11, 4));
//! assert_eq!(tprf::scalar::exact_to_f64(&train.terms()[0].time), 2.0 + PROBE_DELAY);
//! assert_eq!(train.terms()[0].weight, 0.25);
//! # Ok::<(), tprf::inverse::InverseError>(())
//! ```

use crate::inverse::InverseError;
use crate::line::world::{Emitter, Interface, Medium, Observer, WorldSpec};
use crate::scalar::{format_exact, ratio, Exact};
use num_bigint::BigInt;
use num_traits::{One, Zero};

/// The arrival time of the first return of an interface at x = 0 in [`probe_world`]: 3/4.
pub const PROBE_DELAY: f64 = 0.75;

/// The resolution of [`quantize`]: 2⁻²⁰ (about 1e−6).
pub const DEPTH_QUANTUM: f64 = 1.0 / 1_048_576.0;

/// The exact rational nearest to `x` on the grid of [`DEPTH_QUANTUM`].
///
/// # Example
/// ```
/// use tprf::inverse::probe::quantize;
/// assert_eq!(quantize(0.5 + 1e-9), tprf::scalar::ratio(1, 2));
/// ```
pub fn quantize(x: f64) -> Exact {
    let k = (x / DEPTH_QUANTUM).round() as i64;
    Exact::new(BigInt::from(k), BigInt::from(1_048_576))
}

/// The exact binary value of `x`, a coefficient (reflectance, transmittance) in [0, 1];
/// errors name `name`.
///
/// # Example
/// ```
/// use tprf::inverse::{probe::exact_fraction, InverseError};
/// assert_eq!(exact_fraction("reflectance", 0.375)?, tprf::scalar::ratio(3, 8));
/// assert!(matches!(exact_fraction("reflectance", 1.5), Err(InverseError::InvalidParameter { name: "reflectance", .. })));
/// # Ok::<(), InverseError>(())
/// ```
pub fn exact_fraction(name: &'static str, x: f64) -> Result<Exact, InverseError> {
    if !(0.0..=1.0).contains(&x) {
        return Err(InverseError::InvalidParameter {
            name,
            value: x.to_string(),
            why: "a reflectance must lie in [0, 1]",
        });
    }
    Exact::from_float(x).ok_or(InverseError::InvalidParameter {
        name,
        value: x.to_string(),
        why: "it must be finite",
    })
}

/// The probe scene (module docs) named `name`, its observer named `observer`, in front of the
/// stack `interfaces` (increasing positions, the first behind the observer: > −1/4) with
/// `media` between them (one fewer than the interfaces, or none for vacuum).
///
/// Errors: no interfaces, the first not behind the observer, or a wrong number of media. The
/// world's own checks (increasing positions, coefficients) run at [`WorldSpec::build`].
pub fn probe_world(
    name: &str,
    observer: &str,
    interfaces: Vec<Interface>,
    media: Vec<Medium>,
) -> Result<WorldSpec, InverseError> {
    let Some(first) = interfaces.first() else {
        return Err(InverseError::EmptyMeasurement { what: "positions" });
    };
    if first.position <= ratio(-1, 4) {
        return Err(InverseError::InvalidParameter {
            name: "positions[0]",
            value: format_exact(&first.position),
            why: "the first interface must lie behind the observer at -1/4",
        });
    }
    if !media.is_empty() && media.len() + 1 != interfaces.len() {
        return Err(InverseError::LengthMismatch {
            what: "media",
            got: media.len(),
            expected: interfaces.len() - 1,
        });
    }
    let mut spec = WorldSpec::new(name)
        .interface(Interface::boundary(-Exact::one()))
        .emitter(Emitter::new(ratio(-1, 2), Exact::zero(), Exact::one()))
        .observer(Observer::new(
            observer,
            ratio(-1, 4),
            Exact::zero(),
            Exact::one(),
        ));
    for i in interfaces {
        spec = spec.interface(i);
    }
    if !media.is_empty() {
        spec = spec.medium(Medium::vacuum());
        for m in media {
            spec = spec.medium(m);
        }
    }
    Ok(spec)
}
