//! Bounce layers of the closed form: the transfer function of the paths with exactly k
//! scatterings, and the rational transfer function of all paths with more than K.
//!
//! Count the scatterings with a second variable u: every reflection or transmission at a
//! real interface multiplies a path's weight by u, so each observer's reading becomes a
//! bivariate generating function T(z, u) = Σₖ uᵏ Tₖ(z) whose coefficient of uᵏ is the
//! k-bounce layer (the seed's Gᵏ R0 term, the engine's `bounces = k`). Two facts fix what
//! "its transfer function" can mean:
//!
//! - **Tₖ is a polynomial** in z (Q = 1): a path with exactly k scatterings makes k + 1
//!   hops between neighbouring interfaces, so there are finitely many, each of bounded
//!   delay. It is computed exactly by pushing the one-way arrivals at every interface from
//!   level k to level k + 1 (`R`, `T` from each side, one gap crossing a·z^d), the same
//!   two-port chain the closed form uses; cost O(K · M · D_K) rational operations for
//!   layers 0..=K, with D_K ≤ K · (the longest crossing) + the offsets.
//! - **The rest is rational with the same Q.** T_{>K} = T − Σ_{k≤K} Tₖ = (z^s P − L·Q)/Q,
//!   and since gcd(P, Q) = 1 and Q(0) = 1 it is again in lowest terms with the observer's
//!   own Q: a full [`Transfer`] (recurrence, any term in O(log n), exact total and tail,
//!   pole), whose total T_{>K}(1) is the exact energy a render with `max_bounces = K`
//!   leaves out.

use super::chain::{Chain, Tap};
use super::poly::QPoly;
use super::{ClosedFormError, Transfer};
use crate::response::ImpulseTrain;
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_traits::{ToPrimitive, Zero};
use std::sync::Arc;

/// A dense polynomial over ℚ, lowest degree first (exponents relative to the chain's origin).
type Dense = Vec<Exact>;

/// `dst += k · z^d · src`.
fn add_shifted(dst: &mut Dense, src: &Dense, k: &Exact, d: usize) {
    if k.is_zero() || src.iter().all(Zero::is_zero) {
        return;
    }
    if dst.len() < src.len() + d {
        dst.resize(src.len() + d, Exact::zero());
    }
    for (i, c) in src.iter().enumerate() {
        if !c.is_zero() {
            dst[i + d] += k.clone() * c.clone();
        }
    }
}

/// `dst += Σ (e, k) ∈ sparse: k · z^e · src`.
fn add_sparse(dst: &mut Dense, src: &Dense, sparse: &[(usize, Exact)]) {
    for (e, k) in sparse {
        add_shifted(dst, src, k, *e);
    }
}

/// Drops trailing zeros.
fn trim(mut p: Dense) -> Dense {
    while p.last().is_some_and(Zero::is_zero) {
        p.pop();
    }
    p
}

/// What one tap reads from the fluxes leaving the ports at one level.
fn read(tap: &Tap, m: usize, right_out: &[Dense], left_out: &[Dense]) -> Dense {
    let mut out = Dense::new();
    let g = tap.gap;
    if g >= 1 {
        add_sparse(&mut out, &right_out[g - 1], &tap.fwd);
    }
    if g < m {
        add_sparse(&mut out, &left_out[g], &tap.bwd);
    }
    trim(out)
}

/// Layers 0..=`up_to` of every tap: `out[observer][k]`, exponents relative to the origin.
pub(crate) fn layers(chain: &Chain, up_to: u32) -> Vec<Vec<Dense>> {
    let m = chain.ports.len();
    let mut out: Vec<Vec<Dense>> = chain
        .taps
        .iter()
        .map(|tap| {
            let mut direct = Dense::new();
            add_sparse(
                &mut direct,
                &vec![Exact::from_integer(1.into())],
                &tap.direct,
            );
            vec![trim(direct)]
        })
        .collect();
    // Arrivals at port j travelling right (from its left) and travelling left, at level k.
    let mut from_left: Vec<Dense> = vec![Dense::new(); m];
    let mut from_right: Vec<Dense> = vec![Dense::new(); m];
    let one = vec![Exact::from_integer(1.into())];
    for (g, gap) in chain.gaps.iter().enumerate() {
        // Gap g lies between port g − 1 and port g.
        if g < m {
            add_sparse(&mut from_left[g], &one, &gap.fwd);
        }
        if g >= 1 {
            add_sparse(&mut from_right[g - 1], &one, &gap.bwd);
        }
    }
    for _level in 1..=up_to {
        // Leaving port j to the right (into gap j + 1) and to the left (into gap j).
        let mut right_out: Vec<Dense> = vec![Dense::new(); m];
        let mut left_out: Vec<Dense> = vec![Dense::new(); m];
        for (j, p) in chain.ports.iter().enumerate() {
            add_shifted(&mut right_out[j], &from_left[j], &p.t, 0);
            add_shifted(&mut right_out[j], &from_right[j], &p.rb, 0);
            add_shifted(&mut left_out[j], &from_left[j], &p.r, 0);
            add_shifted(&mut left_out[j], &from_right[j], &p.tb, 0);
        }
        for (tap, layers) in chain.taps.iter().zip(out.iter_mut()) {
            layers.push(read(tap, m, &right_out, &left_out));
        }
        let mut next_left: Vec<Dense> = vec![Dense::new(); m];
        let mut next_right: Vec<Dense> = vec![Dense::new(); m];
        for j in 0..m {
            if j + 1 < m {
                let gap = &chain.gaps[j + 1];
                add_shifted(&mut next_left[j + 1], &right_out[j], &gap.a, gap.d);
            }
            if j >= 1 {
                let gap = &chain.gaps[j];
                add_shifted(&mut next_right[j - 1], &left_out[j], &gap.a, gap.d);
            }
        }
        from_left = next_left.into_iter().map(trim).collect();
        from_right = next_right.into_iter().map(trim).collect();
    }
    out
}

/// One bounce layer of one observer: the paths with exactly `bounces` scatterings. Its
/// transfer function is the polynomial z^shift · P(z) (Q = 1).
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// The number of scatterings (the engine's bounce count).
    pub bounces: u32,
    /// The power of z of P's first coefficient: the first term is at t = shift·q.
    pub shift: BigInt,
    /// P's coefficients, lowest first (P(0) ≠ 0, or P empty for an empty layer).
    pub coefficients: Vec<Exact>,
    quantum: Exact,
}

impl Layer {
    /// The layer's Dirac terms.
    pub fn train(&self) -> ImpulseTrain<Exact> {
        let s = Exact::from_integer(self.shift.clone());
        ImpulseTrain::from_pairs(
            self.coefficients
                .iter()
                .enumerate()
                .filter(|(_, w)| !w.is_zero())
                .map(|(i, w)| {
                    (
                        (s.clone() + Exact::from_integer(BigInt::from(i))) * self.quantum.clone(),
                        w.clone(),
                    )
                })
                .collect::<Vec<_>>(),
        )
    }

    /// The layer's total energy, P(1).
    pub fn energy(&self) -> Exact {
        self.coefficients
            .iter()
            .fold(Exact::zero(), |a, b| a + b.clone())
    }

    /// The transfer function printed, e.g. `(1/2)z^5`, or `0`.
    pub fn transfer_function(&self) -> String {
        let mut parts = Vec::new();
        for (i, c) in self.coefficients.iter().enumerate() {
            if c.is_zero() {
                continue;
            }
            let e = &self.shift + BigInt::from(i);
            let z = if e.is_zero() {
                String::new()
            } else if e == BigInt::from(1) {
                "z".to_string()
            } else {
                format!("z^{e}")
            };
            let c = if c == &Exact::from_integer(1.into()) && !z.is_empty() {
                String::new()
            } else if c.is_integer() {
                format_exact(c)
            } else {
                format!("({})", format_exact(c))
            };
            parts.push(format!("{c}{z}"));
        }
        if parts.is_empty() {
            "0".to_string()
        } else {
            parts.join(" + ")
        }
    }
}

/// One observer's bounce layers 0..=K and the rational remainder beyond K.
#[derive(Debug, Clone)]
pub struct BounceLayers {
    observer: String,
    layers: Vec<Layer>,
    beyond: Transfer,
}

impl BounceLayers {
    /// The observer's name.
    pub fn observer(&self) -> &str {
        &self.observer
    }

    /// Layers 0..=K, in order (`layers()[k].bounces == k`).
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// The paths with more than K scatterings: T − Σ_{k≤K} Tₖ, rational with the
    /// observer's own Q. Its [`Transfer::steady`] is the exact energy a render with
    /// `max_bounces = K` leaves out; [`Transfer::partial_sum`] the part of it arriving by a
    /// horizon.
    pub fn beyond(&self) -> &Transfer {
        &self.beyond
    }
}

/// Builds every observer's layers and remainder.
pub(crate) fn bounce_layers(
    chain: &Arc<Chain>,
    transfers: &[Transfer],
    up_to: u32,
    max_degree: usize,
) -> Result<Vec<BounceLayers>, ClosedFormError> {
    // Layer k's degree is at most k × the longest crossing plus the offsets: refuse before
    // computing when that passes the degree limit.
    let bound = BigInt::from(up_to) * BigInt::from(chain.longest_gap().max(1));
    if bound > BigInt::from(max_degree) {
        return Err(ClosedFormError::DegreeLimit {
            bound: bound.to_string(),
            limit: max_degree,
            quantum: format_exact(&chain.quantum),
            what: format!("the span of bounce layer {up_to} (layers × the longest crossing)"),
        });
    }
    let all = layers(chain, up_to);
    let mut out = Vec::with_capacity(transfers.len());
    for (t, raw) in transfers.iter().zip(all) {
        // L = Σ layers (relative to the origin); T = z^(shift − origin) P / Q.
        let mut sum = Dense::new();
        let mut layers = Vec::with_capacity(raw.len());
        for (k, p) in raw.into_iter().enumerate() {
            add_shifted(&mut sum, &p, &Exact::from_integer(1.into()), 0);
            let v = p.iter().position(|c| !c.is_zero()).unwrap_or(p.len());
            layers.push(Layer {
                bounces: k as u32,
                shift: if v == p.len() {
                    BigInt::zero()
                } else {
                    &chain.origin + BigInt::from(v)
                },
                coefficients: p[v..].to_vec(),
                quantum: chain.quantum.clone(),
            });
        }
        let beyond = remainder(t, &sum, &chain.origin);
        out.push(BounceLayers {
            observer: t.observer.clone(),
            layers,
            beyond,
        });
    }
    Ok(out)
}

/// T − z^origin · L as a transfer function with T's own Q.
fn remainder(t: &Transfer, sum: &Dense, origin: &BigInt) -> Transfer {
    let p = t.series.numerator().coeffs();
    let q = t.series.denominator().coeffs();
    // A zero T has shift 0 whatever the origin.
    let rel = if p.iter().all(Zero::is_zero) {
        0
    } else {
        (&t.shift - origin)
            .to_usize()
            .expect("T starts no earlier than the first emission, within the degree limit")
    };
    let len = (p.len() + rel).max(sum.len() + q.len());
    let mut n = vec![Exact::zero(); len];
    for (i, c) in p.iter().enumerate() {
        n[i + rel] += c.clone();
    }
    for (i, a) in sum.iter().enumerate() {
        if a.is_zero() {
            continue;
        }
        for (j, b) in q.iter().enumerate() {
            n[i + j] -= a.clone() * b.clone();
        }
    }
    let n = trim(n);
    let v = n.iter().position(|c| !c.is_zero());
    let (shift, p, q) = match v {
        None => (
            BigInt::zero(),
            QPoly::from_exact(&[]),
            QPoly::from_exact(&[Exact::from_integer(1.into())]),
        ),
        Some(v) => (
            origin + BigInt::from(v),
            QPoly::from_exact(&n[v..]),
            t.series.denominator().clone(),
        ),
    };
    t.with_parts(shift, p, q)
}
