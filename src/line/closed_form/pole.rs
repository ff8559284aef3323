//! The dominant pole of an observer's transfer function, certified.
//!
//! Every weight wₙ is ≥ 0, so by Pringsheim's theorem the radius of convergence ρ of
//! T(z) = Σ wₙ zⁿ is itself a singularity: the smallest positive root of the reduced Q, and
//! no pole lies closer to 0. Two exact certificates bracket it:
//!
//! - **ρ > a.** On the relevant part of the (interface, direction) graph (the nodes that
//!   some emission reaches and from which the observer is reached), M(x) has entries
//!   gain·x^delay ≥ 0. If a positive vector v has M(a)·v < v componentwise, then the
//!   spectral radius of M(a) is < 1 (Collatz–Wielandt), hence so is that of M(z) for every
//!   |z| ≤ a (|M(z)| ≤ M(|z|) entrywise), and T has no pole in |z| ≤ a. v comes from an
//!   `f64` solve of (I − M(a))v = 1; the inequality is then checked in exact rationals.
//! - **ρ < b.** Q(0) = 1 > 0 and Q has no root in [0, a]; if Q(b) < 0 (or the square-free
//!   part of Q changes sign), Q has a root in (a, b), and every root of the reduced Q is a
//!   pole.
//!
//! The estimate between them comes from bisection on "I − M(x) is a non-singular M-matrix"
//! (all pivots of its banded LU factorisation positive) in `f64`. When the column sums of
//! M(1) are ≤ 1 (always: R + T ≤ 1 and transmittances ≤ 1) ρ ≥ 1; ρ = 1 exactly when
//! Q(1) = 0, a lossless loop the observer sees.

use super::chain::{Chain, Tap};
use super::poly::ZPoly;
use crate::scalar::{exact_to_f64, Exact};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use rustc_hash::FxHashMap;
use serde::Serialize;

/// What the dominant pole is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum PoleKind {
    /// No pole: the train is finite (the observer sees no loop).
    None,
    /// A pole on the unit circle, at z = 1: a lossless loop, Q(1) = 0, no steady state.
    UnitCircle,
    /// A pole outside the unit disc, bracketed by the certificates.
    Outside,
}

/// The dominant pole's modulus ρ (per quantum, weights decay like ρ⁻ⁿ) and the energy decay
/// it implies, with its certificates.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DominantPole {
    /// What kind of pole.
    pub kind: PoleKind,
    /// A certified lower bound: no pole lies in |z| ≤ lower (exact; `None` without a pole).
    #[serde(with = "crate::scalar::serde_exact::option")]
    pub lower: Option<Exact>,
    /// A certified upper bound: Q has a root in (lower, upper] (exact; `None` without a pole
    /// or when the sign-change certificate failed).
    #[serde(with = "crate::scalar::serde_exact::option")]
    pub upper: Option<Exact>,
    /// The `f64` estimate of ρ.
    pub estimate: f64,
    /// (upper − lower) / lower, the certified relative precision (∞ without an upper bound).
    pub relative_precision: f64,
    /// The energy decay rate per unit time (optical path length): weights fall like
    /// e^(−κ t) with κ = ln ρ / q; [κ(lower), κ(upper)], rounded outward by one ulp.
    pub decay_exponent: [f64; 2],
    /// The energy kept per unit time, e^(−κ), as [from upper, from lower].
    pub decay_per_unit_time: [f64; 2],
}

/// The (interface, direction) graph: nodes 2k (arriving at port k travelling right) and
/// 2k + 1 (travelling left); edges (to, from, gain, delay).
struct Graph {
    nodes: usize,
    edges: Vec<(usize, usize, Exact, usize)>,
}

fn graph(chain: &Chain) -> Graph {
    let m = chain.ports.len();
    let mut edges = Vec::new();
    let mut push = |to: usize, from: usize, gain: Exact, delay: usize| {
        if !gain.is_zero() {
            edges.push((to, from, gain, delay));
        }
    };
    for (k, p) in chain.ports.iter().enumerate() {
        if k + 1 < m {
            let g = &chain.gaps[k + 1];
            push(2 * (k + 1), 2 * k, p.t.clone() * g.a.clone(), g.d);
            push(2 * (k + 1), 2 * k + 1, p.rb.clone() * g.a.clone(), g.d);
        }
        if k >= 1 {
            let g = &chain.gaps[k];
            push(2 * (k - 1) + 1, 2 * k, p.r.clone() * g.a.clone(), g.d);
            push(2 * (k - 1) + 1, 2 * k + 1, p.tb.clone() * g.a.clone(), g.d);
        }
    }
    Graph {
        nodes: 2 * m,
        edges,
    }
}

/// The nodes on some path from an emission to the observer.
fn relevant(chain: &Chain, graph: &Graph, tap: &Tap) -> Vec<bool> {
    let m = chain.ports.len();
    let mut sources = Vec::new();
    for (g, gap) in chain.gaps.iter().enumerate() {
        if !gap.fwd.is_empty() && g < m {
            sources.push(2 * g);
        }
        if !gap.bwd.is_empty() && g >= 1 {
            sources.push(2 * (g - 1) + 1);
        }
    }
    let mut sinks = Vec::new();
    let g = tap.gap;
    if !tap.fwd.is_empty() && g >= 1 {
        let p = &chain.ports[g - 1];
        if !p.t.is_zero() {
            sinks.push(2 * (g - 1));
        }
        if !p.rb.is_zero() {
            sinks.push(2 * (g - 1) + 1);
        }
    }
    if !tap.bwd.is_empty() && g < m {
        let p = &chain.ports[g];
        if !p.r.is_zero() {
            sinks.push(2 * g);
        }
        if !p.tb.is_zero() {
            sinks.push(2 * g + 1);
        }
    }
    let reach = |starts: &[usize], forward: bool| -> Vec<bool> {
        let mut seen = vec![false; graph.nodes];
        let mut stack: Vec<usize> = starts.to_vec();
        while let Some(n) = stack.pop() {
            if seen[n] {
                continue;
            }
            seen[n] = true;
            for (to, from, _, _) in &graph.edges {
                let (a, b) = if forward { (*from, *to) } else { (*to, *from) };
                if a == n && !seen[b] {
                    stack.push(b);
                }
            }
        }
        seen
    };
    let f = reach(&sources, true);
    let b = reach(&sinks, false);
    f.iter().zip(&b).map(|(x, y)| *x && *y).collect()
}

/// The relevant sub-graph, with compact node indices.
struct Sub {
    n: usize,
    /// (to, from, gain, delay) with compact indices.
    edges: Vec<(usize, usize, Exact, usize)>,
    gains_f64: Vec<f64>,
}

fn sub(graph: &Graph, keep: &[bool]) -> Sub {
    let mut index = vec![usize::MAX; graph.nodes];
    let mut n = 0;
    for (i, k) in keep.iter().enumerate() {
        if *k {
            index[i] = n;
            n += 1;
        }
    }
    let edges: Vec<(usize, usize, Exact, usize)> = graph
        .edges
        .iter()
        .filter(|(t, f, _, _)| keep[*t] && keep[*f])
        .map(|(t, f, g, d)| (index[*t], index[*f], g.clone(), *d))
        .collect();
    let gains_f64 = edges.iter().map(|e| exact_to_f64(&e.2)).collect();
    Sub {
        n,
        edges,
        gains_f64,
    }
}

impl Sub {
    /// The edges inside strongly connected components only. The spectral radius of M(x) is
    /// the largest over its irreducible diagonal blocks, so this sub-graph has the same pole;
    /// dropping the edges between components keeps the `f64` Collatz–Wielandt vector of
    /// [`Sub::solve`] well scaled (long acyclic delays would otherwise swamp its margin).
    fn cyclic_part(self) -> Sub {
        let n = self.n;
        let mut out: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut inn: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (t, f, _, _) in &self.edges {
            out[*f].push(*t);
            inn[*t].push(*f);
        }
        // Kosaraju, iteratively: finishing order on the graph, then components on the reverse.
        let mut order = Vec::with_capacity(n);
        let mut seen = vec![false; n];
        for root in 0..n {
            if seen[root] {
                continue;
            }
            seen[root] = true;
            let mut stack = vec![(root, 0usize)];
            while let Some((v, i)) = stack.pop() {
                if i < out[v].len() {
                    stack.push((v, i + 1));
                    let w = out[v][i];
                    if !seen[w] {
                        seen[w] = true;
                        stack.push((w, 0));
                    }
                } else {
                    order.push(v);
                }
            }
        }
        let mut comp = vec![usize::MAX; n];
        let mut c = 0;
        for &root in order.iter().rev() {
            if comp[root] != usize::MAX {
                continue;
            }
            comp[root] = c;
            let mut stack = vec![root];
            while let Some(v) = stack.pop() {
                for &w in &inn[v] {
                    if comp[w] == usize::MAX {
                        comp[w] = c;
                        stack.push(w);
                    }
                }
            }
            c += 1;
        }
        let (edges, gains_f64) = self
            .edges
            .into_iter()
            .zip(self.gains_f64)
            .filter(|((t, f, _, _), _)| comp[*t] == comp[*f])
            .unzip();
        Sub {
            n,
            edges,
            gains_f64,
        }
    }

    fn has_cycle(&self) -> bool {
        // Kahn's algorithm.
        let mut indeg = vec![0usize; self.n];
        for (t, _, _, _) in &self.edges {
            indeg[*t] += 1;
        }
        let mut stack: Vec<usize> = (0..self.n).filter(|i| indeg[*i] == 0).collect();
        let mut done = 0;
        while let Some(v) = stack.pop() {
            done += 1;
            for (t, f, _, _) in &self.edges {
                if *f == v {
                    indeg[*t] -= 1;
                    if indeg[*t] == 0 {
                        stack.push(*t);
                    }
                }
            }
        }
        done < self.n
    }

    /// Solves (I − M(x)) v = 1 by banded LU without pivoting; `Some(v)` when every pivot is
    /// positive and v is positive and finite (I − M(x) is then a non-singular M-matrix).
    fn solve(&self, x: f64) -> Option<Vec<f64>> {
        let n = self.n;
        let w = self
            .edges
            .iter()
            .map(|(t, f, _, _)| t.abs_diff(*f))
            .max()
            .unwrap_or(0);
        let width = 2 * w + 1;
        // a[i][j − i + w]
        let mut a = vec![0.0f64; n * width];
        let at = |i: usize, j: usize| i * width + (j + w - i);
        for i in 0..n {
            a[at(i, i)] = 1.0;
        }
        for (e, (t, f, _, d)) in self.edges.iter().enumerate() {
            let m = self.gains_f64[e] * x.powf(*d as f64);
            if !m.is_finite() {
                return None;
            }
            a[at(*t, *f)] -= m;
        }
        let mut b = vec![1.0f64; n];
        for k in 0..n {
            let p = a[at(k, k)];
            if !(p > 0.0 && p.is_finite()) {
                return None;
            }
            for i in (k + 1)..(k + w + 1).min(n) {
                let f = a[at(i, k)] / p;
                if f == 0.0 {
                    continue;
                }
                for j in k..(k + w + 1).min(n) {
                    a[at(i, j)] -= f * a[at(k, j)];
                }
                b[i] -= f * b[k];
            }
        }
        let mut v = vec![0.0f64; n];
        for i in (0..n).rev() {
            let mut s = b[i];
            for j in (i + 1)..(i + w + 1).min(n) {
                s -= a[at(i, j)] * v[j];
            }
            v[i] = s / a[at(i, i)];
            if !(v[i] > 0.0 && v[i].is_finite()) {
                return None;
            }
        }
        Some(v)
    }

    /// The exact Collatz–Wielandt check M(a)·v < v for the `f64` solution v at a.
    fn certify_lower(&self, a: &Exact) -> bool {
        let Some(v) = self.solve(exact_to_f64(a)) else {
            return false;
        };
        let v: Vec<Exact> = v
            .iter()
            .map(|x| Exact::from_float(*x).expect("finite"))
            .collect();
        let mut powers: FxHashMap<usize, Exact> = FxHashMap::default();
        let mut lhs = vec![Exact::zero(); self.n];
        for (t, f, g, d) in &self.edges {
            let p = powers
                .entry(*d)
                .or_insert_with(|| num_traits::pow::Pow::pow(a, *d as u64))
                .clone();
            lhs[*t] += g.clone() * p * v[*f].clone();
        }
        lhs.iter().zip(&v).all(|(l, r)| l < r)
    }
}

/// The dyadic rational nearest below (`up` = false) or above `x`, with a 48-bit mantissa.
fn dyadic(x: f64, up: bool) -> Exact {
    let e = x.abs().log2().floor() as i32 - 47;
    let m = x / 2f64.powi(e);
    let m = if up { m.ceil() } else { m.floor() };
    let m = Exact::from_integer(BigInt::from(m as i64));
    if e >= 0 {
        m * Exact::from_integer(BigInt::one() << e as u32)
    } else {
        m / Exact::from_integer(BigInt::one() << (-e) as u32)
    }
}

/// Certifies the dominant pole of one observer's reduced Q (`q_int`, any integer multiple).
pub(crate) fn dominant_pole(
    chain: &Chain,
    tap: &Tap,
    q_int: &ZPoly,
    quantum: &Exact,
) -> DominantPole {
    let none = |kind, lower: Option<Exact>, upper: Option<Exact>, estimate: f64| {
        let q = exact_to_f64(quantum);
        let kappa = |x: &Option<Exact>| x.as_ref().map(|v| exact_to_f64(v).ln() / q);
        let (klo, khi) = match kind {
            PoleKind::None => (f64::INFINITY, f64::INFINITY),
            PoleKind::UnitCircle => (0.0, 0.0),
            _ => (
                kappa(&lower).unwrap_or(0.0).next_down().max(0.0),
                kappa(&upper).unwrap_or(f64::INFINITY).next_up(),
            ),
        };
        let rel = match (&lower, &upper) {
            (Some(l), Some(u)) if !l.is_zero() => {
                exact_to_f64(&((u.clone() - l.clone()) / l.clone()))
            }
            _ => f64::INFINITY,
        };
        DominantPole {
            kind,
            lower,
            upper,
            estimate,
            relative_precision: rel,
            decay_exponent: [klo, khi],
            decay_per_unit_time: [(-khi).exp(), (-klo).exp()],
        }
    };
    if q_int.degree().unwrap_or(0) == 0 {
        return none(PoleKind::None, None, None, f64::INFINITY);
    }
    let one = Exact::one();
    if q_int.eval(&one).is_zero() {
        // ρ ≥ 1 always (column sums of M(1) ≤ 1), and Q(1) = 0.
        return none(PoleKind::UnitCircle, Some(one.clone()), Some(one), 1.0);
    }
    let g = graph(chain);
    let keep = relevant(chain, &g, tap);
    let s = sub(&g, &keep).cyclic_part();
    if !s.has_cycle() {
        // Cannot happen for a non-constant reduced Q; report what is certain.
        return none(PoleKind::Outside, Some(one), None, f64::NAN);
    }
    // Bisection in f64 on "I − M(x) is a non-singular M-matrix".
    let ok = |x: f64| s.solve(x).is_some();
    let (mut lo, mut hi) = (1.0f64, 2.0f64);
    if ok(1.0) {
        let mut doublings = 0;
        while ok(hi) {
            lo = hi;
            hi *= 2.0;
            doublings += 1;
            if doublings > 1000 {
                return none(PoleKind::Outside, Some(one), None, f64::NAN);
            }
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi || (hi - lo) <= lo * 2f64.powi(-46) {
                break;
            }
            if ok(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    } else {
        // Numerically at 1 but Q(1) ≠ 0: a very slow decay.
        hi = 1.0 + 2f64.powi(-40);
    }
    let estimate = 0.5 * (lo + hi);
    // The certified lower bound, backing off until the exact check passes; 1 always holds.
    let mut lower = one.clone();
    for shift in [44, 36, 28, 20, 12, 6] {
        let a = dyadic(lo * (1.0 - 2f64.powi(-shift)), false);
        if a > one && s.certify_lower(&a) {
            lower = a;
            break;
        }
    }
    // The certified upper bound: a sign change of Q (or of its square-free part).
    let positive_at = |p: &ZPoly, x: &Exact| p.eval(x).is_positive();
    let q_sign = if q_int.coeff(0).is_negative() {
        q_int.scale(&-BigInt::one())
    } else {
        q_int.clone()
    };
    debug_assert!(positive_at(&q_sign, &lower) || lower == one);
    let mut square_free: Option<ZPoly> = None;
    let mut upper = None;
    for shift in [44, 36, 28, 20, 12, 6] {
        let b = dyadic(hi * (1.0 + 2f64.powi(-shift)), true);
        if b <= lower {
            continue;
        }
        let v = q_sign.eval(&b);
        if v.is_negative() {
            upper = Some(b);
            break;
        }
        let sf = square_free.get_or_insert_with(|| {
            let g = q_sign.gcd(&q_sign.derivative());
            let mut sf = q_sign.div_exact(&g).unwrap_or_else(|| q_sign.clone());
            if sf.coeff(0).is_negative() {
                sf = sf.scale(&-BigInt::one());
            }
            sf
        });
        if sf.eval(&b).is_negative() {
            upper = Some(b);
            break;
        }
    }
    none(PoleKind::Outside, Some(lower), upper, estimate)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    #[test]
    fn dyadic_rounding_brackets() {
        for x in [1.0, 1.189_207_115_002_721, 3.0e7, 1.0 + 1e-12] {
            let lo = dyadic(x, false);
            let hi = dyadic(x, true);
            let e = Exact::from_float(x).unwrap();
            assert!(lo <= e && e <= hi, "{x}");
            assert!(exact_to_f64(&(hi - lo)) <= x * 2f64.powi(-46));
        }
        assert_eq!(dyadic(2.0, false), ratio(2, 1));
    }
}
