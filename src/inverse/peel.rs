//! Exact forward model and exact layer peeling of 1D interface stacks (REFERENCE §3).
//!
//! # The forward convention
//!
//! A *stack* is a row of interfaces j = 0..m−1, seen from the left, where the emitter and the
//! observer sit. Light is incoherent: weights are energies.
//!
//! - Interface j is side-symmetric: reflectance `R_j` and transmittance `T_j` from either
//!   side (R'_j = R_j, T'_j = T_j), with R_j + T_j ≤ 1 (the rest is absorbed). A *lossless*
//!   interface has T_j = 1 − R_j.
//! - Layer j lies between interfaces j and j + 1 (so there are m − 1 layers). Its
//!   **round-trip** delay is τ_j > 0 (for thickness d and index n, τ_j = 2·n·d with c = 1)
//!   and its one-way transmittance is a_j ∈ [0, 1] (1 for a clear layer).
//! - Nothing lies behind the last interface: R_m(z) = 0.
//! - `origin` is the arrival time of the first return, the one from interface 0 (for an
//!   emitter and observer at distance D in front of it, origin = 2D).
//!
//! With z^τ the delay operator, the response seen just in front of interface j obeys
//!
//! R_j(z) = R_j + T_j² a_j² z^{τ_j} R_{j+1}(z) / (1 − R_j a_j² z^{τ_j} R_{j+1}(z)),
//!
//! and the observed train is z^{origin} R_0(z). All delays are rational; the series is
//! computed in powers of the common *time quantum* q = gcd(τ_0, …, τ_{m−2}) (the largest
//! rational of which every delay is an integer multiple), truncated at a horizon.
//! [`forward_exact`] does this in exact rationals, [`forward_f64`] in `f64` on a given step.
//!
//! # Layer peeling and identifiability
//!
//! By causality the first return at the current reference plane is the local R_j. Inverting
//! the recursion strips interface j off:
//!
//! a_j² z^{τ_j} R_{j+1}(z) = (Y − R_j) / (T_j² + R_j (Y − R_j)),   Y = R_j(z),
//!
//! and the lowest nonzero power of the result is the delay τ_j. [`peel`] does this in exact
//! arithmetic under the **lossless model** (T_j = 1 − R_j, a_j = 1), which is fully
//! identifiable: every R_j, every τ_j and the origin are recovered exactly, and the data is
//! over-determined (the multiple reflections must match), which [`peel`] checks when told the
//! number of interfaces.
//!
//! With T_j and a_j free the response is invariant under one scaling per interface g ≥ 1
//! (proved by substitution in the recursion, and tested in exact arithmetic):
//!
//! (a_{g−1}², R_g, T_g, a_g²) → (a_{g−1}²/λ, λR_g, λT_g, a_g²/λ)   for any λ > 0.
//!
//! (With X_g = a_g² z^{τ_g} R_{g+1}(z) → X_g/λ, it keeps R_g X_g and maps T_g² X_g → λT_g² X_g,
//! so R_g(z) → λR_g(z), and a_{g−1}² R_g(z), all that the layer above sees, is unchanged.)
//! The transmittance
//! T_{m−1} of the last interface never enters the response. So at most R_0, T_0, the delays
//! and, for g ≥ 1, gauge invariants such as a_{g−1}² R_g, a_{g−1}² T_g, T_g/R_g and
//! a_{g−1}²/a_g² are identifiable. Fixing T_g = 1 − R_g removes the freedom at every
//! interface but the last (λ(R_g + T_g) = 1 forces λ = 1): with lossless interfaces and
//! absorbing layers, of the last layer only the product a_{m−2}² R_{m−1} can be known (tested:
//! [`peel`] then returns the lossless stack with R_{m−1} replaced by a_{m−2}² R_{m−1}).
//! Fixing a_j = 1 instead removes every scaling (a²/λ = 1 forces λ = 1). That no further
//! freedom exists we checked by hand for m ≤ 3 only: for m = 3 the stripped series
//! p + A z^τ/(1 − r z^τ) has three numbers, which fix (R_1, a_0², a_1²R_2) when T = 1 − R
//! and (R_1, T_1, R_2) when a = 1. [`peel`] implements the lossless model only; the two
//! partially lossy models need a joint nonlinear solve and are not implemented.
//!
//! # Example
//! ```
//! use tprf::inverse::peel::{forward_exact, peel, PeelOptions, Stack};
//! use tprf::scalar::ratio;
//! // REFERENCE §3: R = [0.3, 0.1, 0.5, 0.2] with unit delays.
//! let stack = Stack::lossless(
//!     ratio(0, 1),
//!     vec![ratio(3, 10), ratio(1, 10), ratio(1, 2), ratio(1, 5)],
//!     vec![ratio(1, 1); 3],
//! ).unwrap();
//! let train = forward_exact(&stack, &ratio(40, 1)).unwrap();
//! // Hand expansion of the recursion: 0.3, 0.049, 0.19992, 0.0417186 (REFERENCE rounds the
//! // last to 0.041719).
//! let w: Vec<_> = train.terms().iter().take(4).map(|t| t.weight.clone()).collect();
//! assert_eq!(w, vec![ratio(3, 10), ratio(49, 1000), ratio(19992, 100000), ratio(417186, 10000000)]);
//! let recovered = peel(&train, &PeelOptions { horizon: Some(ratio(40, 1)), interfaces: Some(4) }).unwrap();
//! assert_eq!(recovered, stack);
//! ```

use crate::inverse::InverseError;
use crate::response::{Impulse, ImpulseTrain};
use crate::scalar::{format_exact, rational_gcd, Exact, Scalar};
use num_bigint::BigInt;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// The largest number of series coefficients a forward or peeling computation may use.
pub const MAX_TERMS: usize = 200_000;

/// A side-symmetric interface of a [`Stack`].
#[derive(Debug, Clone, PartialEq)]
pub struct StackInterface<S> {
    /// Reflectance R (the same from both sides).
    pub reflectance: S,
    /// Transmittance T (the same from both sides); R + T ≤ 1.
    pub transmittance: S,
}

impl<S: Scalar> StackInterface<S> {
    /// A lossless interface: T = 1 − R.
    pub fn lossless(reflectance: S) -> Self {
        let transmittance = S::one() - reflectance.clone();
        Self {
            reflectance,
            transmittance,
        }
    }
}

/// A layer between two interfaces of a [`Stack`].
#[derive(Debug, Clone, PartialEq)]
pub struct StackLayer<S> {
    /// The round-trip delay τ > 0 (twice the one-way optical path length).
    pub delay: S,
    /// The one-way transmittance a ∈ [0, 1].
    pub transmittance: S,
}

impl<S: Scalar> StackLayer<S> {
    /// A clear layer (a = 1) of round-trip delay `delay`.
    pub fn clear(delay: S) -> Self {
        Self {
            delay,
            transmittance: S::one(),
        }
    }
}

/// A 1D stack of interfaces, seen from the left (see the module docs for the convention).
#[derive(Debug, Clone, PartialEq)]
pub struct Stack<S> {
    /// The arrival time of the first return (from interface 0).
    pub origin: S,
    /// The interfaces, front to back (at least one).
    pub interfaces: Vec<StackInterface<S>>,
    /// The layers; `layers[j]` lies between interfaces j and j + 1.
    pub layers: Vec<StackLayer<S>>,
}

fn invalid<S: Scalar>(name: &'static str, value: &S, why: &'static str) -> InverseError {
    InverseError::InvalidParameter {
        name,
        value: format!("{:?}", value.to_f64()),
        why,
    }
}

impl<S: Scalar> Stack<S> {
    /// A stack of lossless interfaces (T = 1 − R) and clear layers (a = 1), validated.
    ///
    /// `delays[j]` is the round-trip delay of the layer behind interface j; there must be one
    /// delay fewer than reflectances.
    pub fn lossless(origin: S, reflectances: Vec<S>, delays: Vec<S>) -> Result<Self, InverseError> {
        let stack = Self {
            origin,
            interfaces: reflectances
                .into_iter()
                .map(StackInterface::lossless)
                .collect(),
            layers: delays.into_iter().map(StackLayer::clear).collect(),
        };
        stack.validate()?;
        Ok(stack)
    }

    /// The arrival time of each interface's first (single-bounce) return:
    /// origin + τ_0 + … + τ_{j−1}. For a medium of index n, interface j lies at depth
    /// (t_j − origin)/(2n) behind interface 0, t_j being entry j.
    ///
    /// # Example
    /// ```
    /// use tprf::inverse::peel::Stack;
    /// let s = Stack::lossless(1.0, vec![0.5, 0.5, 0.5], vec![2.0, 0.5]).unwrap();
    /// assert_eq!(s.first_arrivals(), vec![1.0, 3.0, 3.5]);
    /// ```
    pub fn first_arrivals(&self) -> Vec<S> {
        let mut t = self.origin.clone();
        let mut out = vec![t.clone()];
        for l in self
            .layers
            .iter()
            .take(self.interfaces.len().saturating_sub(1))
        {
            t = t + l.delay.clone();
            out.push(t.clone());
        }
        out
    }

    /// Checks the stack: at least one interface, one layer fewer than interfaces,
    /// 0 ≤ R, 0 ≤ T, R + T ≤ 1, τ > 0, 0 ≤ a ≤ 1, and every value finite.
    pub fn validate(&self) -> Result<(), InverseError> {
        if self.interfaces.is_empty() {
            return Err(InverseError::EmptyMeasurement {
                what: "stack.interfaces",
            });
        }
        if self.layers.len() + 1 != self.interfaces.len() {
            return Err(InverseError::InvalidParameter {
                name: "stack.layers",
                value: format!("{} layers", self.layers.len()),
                why: "a stack of m interfaces needs exactly m − 1 layers",
            });
        }
        let zero = S::zero();
        let one = S::one();
        if self.origin.to_f64().is_nan() {
            return Err(invalid("stack.origin", &self.origin, "it must be a number"));
        }
        for i in &self.interfaces {
            let (r, t) = (&i.reflectance, &i.transmittance);
            if !(*r >= zero && *r <= one) {
                return Err(invalid("interface.reflectance", r, "it must lie in [0, 1]"));
            }
            if !(*t >= zero && r.clone() + t.clone() <= one) {
                return Err(invalid(
                    "interface.transmittance",
                    t,
                    "it must be ≥ 0 with R + T ≤ 1",
                ));
            }
        }
        for l in &self.layers {
            if l.delay <= zero || !l.delay.to_f64().is_finite() {
                return Err(invalid(
                    "layer.delay",
                    &l.delay,
                    "it must be finite and > 0",
                ));
            }
            if !(l.transmittance >= zero && l.transmittance <= one) {
                return Err(invalid(
                    "layer.transmittance",
                    &l.transmittance,
                    "it must lie in [0, 1]",
                ));
            }
        }
        Ok(())
    }
}

/// Truncated power-series division num/den to `n` terms; `den[0]` must be nonzero. Zero
/// coefficients of `den` are skipped, which matters for sparse exact series.
fn series_div<S: Scalar>(num: &[S], den: &[S], n: usize) -> Vec<S> {
    let nz: Vec<usize> = (1..den.len().min(n))
        .filter(|&j| !den[j].is_zero())
        .collect();
    let inv0 = S::one() / den[0].clone();
    let mut out: Vec<S> = Vec::with_capacity(n);
    for i in 0..n {
        let mut acc = num.get(i).cloned().unwrap_or_else(S::zero);
        for &j in &nz {
            if j > i {
                break;
            }
            if !out[i - j].is_zero() {
                acc -= &(den[j].clone() * out[i - j].clone());
            }
        }
        out.push(if acc.is_zero() {
            acc
        } else {
            acc * inv0.clone()
        });
    }
    out
}

/// The first `n` coefficients of R_0(z) in powers of the quantum, given each layer's delay
/// as an integer number of quanta `steps[j]` ≥ 1.
fn response_series<S: Scalar>(stack: &Stack<S>, steps: &[usize], n: usize) -> Vec<S> {
    if n == 0 {
        return Vec::new();
    }
    // offset[j]: the power of z at which interface j is first seen.
    let mut offset = vec![0usize];
    for &k in steps {
        let next = offset.last().copied().unwrap_or(0).saturating_add(k);
        offset.push(next);
    }
    let deepest = (0..stack.interfaces.len())
        .rev()
        .find(|&j| offset[j] < n)
        .unwrap_or(0);
    let len = |j: usize| n - offset[j];
    // Interfaces deeper than `deepest` cannot affect the first n terms; nor can anything
    // behind `deepest` affect its own first len(deepest) ≤ steps[deepest] terms.
    let mut y = vec![S::zero(); len(deepest)];
    y[0] = stack.interfaces[deepest].reflectance.clone();
    for j in (0..deepest).rev() {
        let nj = len(j);
        let k = steps[j];
        let a = &stack.layers[j].transmittance;
        let a2 = a.clone() * a.clone();
        let iface = &stack.interfaces[j];
        let t2 = iface.transmittance.clone() * iface.transmittance.clone();
        let mut num = vec![S::zero(); nj];
        let mut den = vec![S::zero(); nj];
        den[0] = S::one();
        for (i, yi) in y.iter().enumerate() {
            if i + k >= nj {
                break;
            }
            if yi.is_zero() {
                continue;
            }
            let x = a2.clone() * yi.clone();
            num[i + k] = t2.clone() * x.clone();
            den[i + k] = -(iface.reflectance.clone() * x);
        }
        let mut yj = series_div(&num, &den, nj);
        yj[0] += &iface.reflectance;
        y = yj;
    }
    y
}

fn to_count(x: &Exact, what: &'static str) -> Result<usize, InverseError> {
    let n = x.floor().to_integer();
    match n.to_usize() {
        Some(v) if v < MAX_TERMS => Ok(v),
        _ => Err(InverseError::TooLarge {
            what,
            needed: n.to_string(),
            limit: MAX_TERMS,
        }),
    }
}

/// The exact reflection response of `stack`: every impulse arriving at t ≤ `horizon`.
///
/// Weights and times are exact; the impulses lie on the grid origin + i·q for the common
/// quantum q of the delays (see the module docs). Fails on an invalid stack, or when the
/// horizon needs more than [`MAX_TERMS`] quanta.
///
/// # Example
/// ```
/// use tprf::inverse::peel::{forward_exact, Stack};
/// use tprf::scalar::ratio;
/// // One layer of delay 1/2 between R = 1/2 and R = 1/2:
/// // 1/2 at t = 0, then (1/2)³·(1/4)ⁱ at t = (i + 1)/2.
/// let s = Stack::lossless(ratio(0, 1), vec![ratio(1, 2), ratio(1, 2)], vec![ratio(1, 2)]).unwrap();
/// let y = forward_exact(&s, &ratio(1, 1)).unwrap();
/// let pairs: Vec<_> = y.terms().iter().map(|t| (t.time.clone(), t.weight.clone())).collect();
/// assert_eq!(pairs, vec![(ratio(0, 1), ratio(1, 2)), (ratio(1, 2), ratio(1, 8)), (ratio(1, 1), ratio(1, 32))]);
/// ```
pub fn forward_exact(
    stack: &Stack<Exact>,
    horizon: &Exact,
) -> Result<ImpulseTrain<Exact>, InverseError> {
    stack.validate()?;
    if *horizon < stack.origin {
        return Ok(ImpulseTrain::empty());
    }
    // The common quantum (1 when there are no layers).
    let q = rational_gcd(stack.layers.iter().map(|l| &l.delay));
    let mut steps = Vec::with_capacity(stack.layers.len());
    for l in &stack.layers {
        // An exact integer, as q divides every delay.
        steps.push(to_count(&(l.delay.clone() / q.clone()), "a layer delay")?);
    }
    let n = to_count(
        &((horizon.clone() - stack.origin.clone()) / q.clone()),
        "the horizon",
    )? + 1;
    let y = response_series(stack, &steps, n);
    Ok(ImpulseTrain::from_impulses(
        y.into_iter()
            .enumerate()
            .filter(|(_, w)| !w.is_zero())
            .map(|(i, weight)| Impulse {
                time: stack.origin.clone() + q.clone() * Exact::from_integer(BigInt::from(i)),
                weight,
            })
            .collect(),
    ))
}

/// The reflection response of `stack` in `f64` on a time grid of spacing `step`: entry i is
/// the weight arriving at origin + i·`step`, for i < `terms`.
///
/// Every layer delay must be a whole number of steps (to a relative 1e-9); the recursion is
/// the same as in [`forward_exact`].
///
/// # Example
/// ```
/// use tprf::inverse::peel::{forward_f64, Stack};
/// let s = Stack::lossless(0.0, vec![0.3, 0.1, 0.5, 0.2], vec![1.0; 3]).unwrap();
/// let y = forward_f64(&s, 1.0, 4).unwrap();
/// assert!((y[2] - 0.19992).abs() < 1e-15);
/// ```
pub fn forward_f64(stack: &Stack<f64>, step: f64, terms: usize) -> Result<Vec<f64>, InverseError> {
    stack.validate()?;
    crate::inverse::check_positive("step", step)?;
    if terms > MAX_TERMS {
        return Err(InverseError::TooLarge {
            what: "the f64 forward response",
            needed: terms.to_string(),
            limit: MAX_TERMS,
        });
    }
    let mut steps = Vec::with_capacity(stack.layers.len());
    for l in &stack.layers {
        let k = (l.delay / step).round();
        if k < 1.0 || (l.delay - k * step).abs() > 1e-9 * l.delay || k > MAX_TERMS as f64 {
            return Err(InverseError::InvalidParameter {
                name: "layer.delay",
                value: l.delay.to_string(),
                why: "every delay must be a whole number (≥ 1) of steps",
            });
        }
        steps.push(k as usize);
    }
    Ok(response_series(stack, &steps, terms))
}

/// Options of [`peel`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PeelOptions {
    /// The time up to which the train is complete (every impulse at t ≤ horizon present).
    /// `None` takes the time of the last impulse. Interfaces whose first return arrives
    /// after the horizon cannot be seen.
    pub horizon: Option<Exact>,
    /// The number of interfaces, if known. Then peeling fails with
    /// [`InverseError::TooShort`] if fewer are resolved, and with
    /// [`InverseError::Inconsistent`] if returns remain after the last one.
    pub interfaces: Option<usize>,
}

/// Exact layer peeling under the lossless model (T_j = 1 − R_j, a_j = 1): recovers the
/// origin, every interface reflectance and every layer delay from the reflection response.
///
/// The train's times may be any rationals; the round-trip delays are inferred from the
/// arrival times (on the quantum q = gcd of all offsets from the first arrival). Peeling stops
/// when the stripped series vanishes up to the horizon.
///
/// Errors: an empty train ([`InverseError::EmptyMeasurement`]); a horizon before the last
/// impulse ([`InverseError::InvalidParameter`]); a local first return outside (0, 1]
/// ([`InverseError::InvalidReflectance`], e.g. a first term of weight 3/2); too few
/// interfaces resolved for the expected count ([`InverseError::TooShort`]); returns that the
/// model cannot explain ([`InverseError::Inconsistent`]).
///
/// # Example
/// ```
/// use tprf::inverse::peel::{peel, PeelOptions};
/// use tprf::inverse::InverseError;
/// use tprf::{ImpulseTrain, scalar::ratio};
/// // A single interface of reflectance 1/4 whose return arrives at t = 3.
/// let one = ImpulseTrain::from_pairs([(ratio(3, 1), ratio(1, 4))]);
/// let s = peel(&one, &PeelOptions::default()).unwrap();
/// assert_eq!((s.origin, s.interfaces[0].reflectance.clone()), (ratio(3, 1), ratio(1, 4)));
/// // A first return of weight 3/2 cannot be a reflectance.
/// let bad = ImpulseTrain::from_pairs([(ratio(0, 1), ratio(3, 2))]);
/// assert!(matches!(peel(&bad, &PeelOptions::default()), Err(InverseError::InvalidReflectance { index: 0, .. })));
/// ```
pub fn peel(
    train: &ImpulseTrain<Exact>,
    options: &PeelOptions,
) -> Result<Stack<Exact>, InverseError> {
    let terms = train.terms();
    let (first, last) = match (terms.first(), terms.last()) {
        (Some(f), Some(l)) => (f, l),
        _ => return Err(InverseError::EmptyMeasurement { what: "train" }),
    };
    if options.interfaces == Some(0) {
        return Err(InverseError::InvalidParameter {
            name: "interfaces",
            value: "0".into(),
            why: "a response comes from at least one interface",
        });
    }
    let t0 = first.time.clone();
    let horizon = options.horizon.clone().unwrap_or_else(|| last.time.clone());
    if horizon < last.time {
        return Err(InverseError::InvalidParameter {
            name: "horizon",
            value: format_exact(&horizon),
            why: "the horizon must not be before the last impulse of the train",
        });
    }
    let zero = Exact::zero();
    let one = Exact::one();
    let bad_reflectance =
        |index: usize, time: &Exact, value: &Exact| InverseError::InvalidReflectance {
            index,
            time: format_exact(time),
            value: format_exact(value),
        };
    if !(first.weight > zero && first.weight <= one) {
        return Err(bad_reflectance(0, &t0, &first.weight));
    }
    let offsets: Vec<Exact> = terms[1..]
        .iter()
        .map(|t| t.time.clone() - t0.clone())
        .collect();
    // The common quantum of the offsets (1 for a single term).
    let q = rational_gcd(&offsets);
    let n = to_count(&((horizon.clone() - t0.clone()) / q.clone()), "the horizon")? + 1;
    let mut y = vec![Exact::zero(); n];
    for t in terms {
        let i = to_count(
            &((t.time.clone() - t0.clone()) / q.clone()),
            "an arrival time",
        )?;
        y[i] = t.weight.clone();
    }

    let mut interfaces = Vec::new();
    let mut layers = Vec::new();
    let mut offset = 0usize; // power of the quantum at which the current interface is seen
    loop {
        let j = interfaces.len();
        let time_here = t0.clone() + q.clone() * Exact::from_integer(BigInt::from(offset));
        let r = y[0].clone();
        if !(r > zero && r <= one) {
            return Err(bad_reflectance(j, &time_here, &r));
        }
        let residual = y.iter().skip(1).any(|c| !c.is_zero());
        if let Some(m) = options.interfaces {
            if j + 1 == m && residual {
                interfaces.push(StackInterface::lossless(r));
                return Err(InverseError::Inconsistent {
                    index: j,
                    why: format!(
                        "returns remain after the expected {m} interfaces (a lossy or longer stack?)"
                    ),
                });
            }
        }
        if !residual {
            interfaces.push(StackInterface::lossless(r));
            break;
        }
        if r == one {
            return Err(InverseError::Inconsistent {
                index: j,
                why: "a reflectance of 1 lets nothing through, yet later returns follow".into(),
            });
        }
        let t = one.clone() - r.clone();
        let t2 = t.clone() * t;
        // X = (Y − R)/(T² + R (Y − R)) = a² z^τ R_{j+1}(z).
        let mut u = y.clone();
        u[0] = Exact::zero();
        let den: Vec<Exact> = u
            .iter()
            .enumerate()
            .map(|(i, c)| {
                if i == 0 {
                    t2.clone()
                } else {
                    r.clone() * c.clone()
                }
            })
            .collect();
        let mut x = series_div(&u, &den, y.len());
        // X ≠ 0 because Y − R ≠ 0; its lowest power is the layer's delay.
        let k = match x.iter().position(|c| !c.is_zero()) {
            Some(k) => k,
            None => {
                return Err(InverseError::Inconsistent {
                    index: j,
                    why: "the stripped series vanished unexpectedly".into(),
                })
            }
        };
        if x[k].is_negative() {
            return Err(InverseError::Inconsistent {
                index: j,
                why: format!(
                    "stripping interface {j} leaves a negative first return {} at t = {}",
                    format_exact(&x[k]),
                    format_exact(&(time_here + q.clone() * Exact::from_integer(BigInt::from(k))))
                ),
            });
        }
        interfaces.push(StackInterface::lossless(r));
        layers.push(StackLayer::clear(
            q.clone() * Exact::from_integer(BigInt::from(k)),
        ));
        offset += k;
        y = x.split_off(k);
    }
    if let Some(m) = options.interfaces {
        if interfaces.len() < m {
            return Err(InverseError::TooShort {
                resolved: interfaces.len(),
                expected: m,
                horizon: format_exact(&horizon),
            });
        }
    }
    Ok(Stack {
        origin: t0,
        interfaces,
        layers,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    #[test]
    fn rational_gcd_is_the_largest_common_quantum() {
        // 1/2 = 3·(1/6), 1/3 = 2·(1/6), and 3, 2 are coprime.
        // (The one gcd of the crate, crate::scalar::rational_gcd, as peeling uses it.)
        assert_eq!(rational_gcd(&[ratio(1, 2), ratio(1, 3)]), ratio(1, 6));
        // 3/4 = 3·(1/4)… and 1/2 = 2·(1/4): gcd 1/4.
        assert_eq!(rational_gcd(&[ratio(3, 4), ratio(1, 2)]), ratio(1, 4));
        assert_eq!(rational_gcd(&[ratio(6, 1), ratio(4, 1)]), ratio(2, 1));
    }

    #[test]
    fn series_division_inverts_one_minus_x() {
        // 1/(1 − z/2) = Σ (1/2)^i.
        let s = series_div(&[ratio(1, 1)], &[ratio(1, 1), ratio(-1, 2)], 4);
        assert_eq!(s, vec![ratio(1, 1), ratio(1, 2), ratio(1, 4), ratio(1, 8)]);
    }

    #[test]
    fn f64_response_sums_to_the_steady_state() {
        // Steady state of R = [0.3, 0.1, 0.5, 0.2] by the same recursion at z = 1, by hand:
        // Y2 = 5/9, Y1 = 49/85, Y0 = 451/703 = 0.641536… (REFERENCE §3).
        let s = Stack::lossless(0.0, vec![0.3, 0.1, 0.5, 0.2], vec![1.0; 3]).unwrap();
        let y = forward_f64(&s, 1.0, 400).unwrap();
        let total: f64 = y.iter().sum();
        assert!((total - 451.0 / 703.0).abs() < 1e-12, "{total}");
    }

    #[test]
    fn f64_and_exact_forward_agree() {
        let e = Stack::lossless(
            ratio(1, 1),
            vec![ratio(1, 5), ratio(2, 3), ratio(1, 7)],
            vec![ratio(1, 2), ratio(3, 2)],
        )
        .unwrap();
        let f = Stack::lossless(1.0, vec![0.2, 2.0 / 3.0, 1.0 / 7.0], vec![0.5, 1.5]).unwrap();
        let ex = forward_exact(&e, &ratio(11, 1)).unwrap();
        let fx = forward_f64(&f, 0.5, 21).unwrap();
        for t in ex.terms() {
            let i = ((Scalar::to_f64(&t.time) - 1.0) / 0.5).round() as usize;
            assert!((fx[i] - Scalar::to_f64(&t.weight)).abs() < 1e-15);
        }
        assert_eq!(fx.iter().filter(|w| **w != 0.0).count(), ex.len());
    }

    #[test]
    fn two_interface_closed_form() {
        // Y = R0 + T0² R1 z / (1 − R0 R1 z): with R0 = 1/3, R1 = 1/2, delay 2:
        // terms 1/3 at 0, (4/9)(1/2) = 2/9 at 2, (2/9)(1/6) = 1/27 at 4.
        let s = Stack::lossless(
            ratio(0, 1),
            vec![ratio(1, 3), ratio(1, 2)],
            vec![ratio(2, 1)],
        )
        .unwrap();
        let y = forward_exact(&s, &ratio(5, 1)).unwrap();
        let expect = ImpulseTrain::from_pairs([
            (ratio(0, 1), ratio(1, 3)),
            (ratio(2, 1), ratio(2, 9)),
            (ratio(4, 1), ratio(1, 27)),
        ]);
        assert_eq!(y, expect);
    }
}
