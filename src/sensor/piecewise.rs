//! Numerically stable f64 evaluation of box kernels (see [`super::Kernel`]).
//!
//! The closed form of a box kernel, `(1/ΠW) Σ_S (−1)^|S| Cₙ(t − Σ_S W)`, sums terms as large
//! as `(ΣW)ⁿ/(n!·ΠW)` that cancel to at most the area. In f64 its rounding error therefore
//! scales with `(ΣW)ⁿ/ΠW`: for `box:1 ∗ box:1.43·10⁻¹¹` the CDF came out as 1 + 6·10⁻⁸.
//!
//! * [`Pieces`] is the local power form of the box-only kernel: on each piece between two
//!   neighbouring subset sums sᵢ, F(t) = Σₖ cᵢₖ (t − sᵢ)ᵏ. The coefficients are computed
//!   **exactly** (rational Taylor shifts from piece to piece, where the large terms cancel
//!   without error) and rounded to f64 once. Evaluating a low-degree polynomial near its
//!   own left knot has no large cancelling terms.
//! * A box kernel with a Gaussian or exponential core whose closed form is ill-conditioned
//!   (condition estimate above [`MAX_CONDITION`]) is evaluated as the convolution integral
//!   `F(t) = ∫ B(u) K(t − u) du` of the stable box density B and the core's CDF K, by
//!   Gauss–Legendre quadrature piece by piece of B (a polynomial there, times an analytic
//!   function). A piece no longer than the core's smallest scale is integrated in u, so its
//!   ends are the exact f64 knots; a longer one in the core's variable x = t − u, so a narrow
//!   core is resolved next to its kink at 0. Panels are graded geometrically away from the
//!   kink (at most half their distance to it, at least a quarter of the core's scale).

use crate::scalar::{exact_to_f64, Exact};
use num_traits::{One, Zero};
use std::sync::OnceLock;

/// Closed forms whose estimated amplification of rounding errors exceeds this use the
/// stable quadrature instead (≈ 2·10⁻¹² absolute error at most, for unit area).
pub(super) const MAX_CONDITION: f64 = 1e4;

/// The local power form of a box-only kernel's CDF.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Pieces {
    /// Degree n (the number of boxes).
    order: usize,
    /// Left knot of each piece (the distinct subset sums but the last), ascending.
    knots: Vec<f64>,
    /// `order + 1` coefficients per piece, lowest power first, of F in u = t − knot.
    coefficients: Vec<f64>,
    /// The right end of the support, ΣW.
    hi: f64,
    /// The area.
    area: f64,
}

impl Pieces {
    /// The local power form of `coefficient · Σ sign · (t − s)₊ⁿ` (the exact CDF), from the
    /// ascending exact subset sums `shifts` (the last is ΣW); `area` (f64) bounds F.
    pub(super) fn new(
        order: usize,
        coefficient: &Exact,
        shifts: &[(Exact, i64)],
        area: f64,
    ) -> Self {
        let n = order;
        let binomial: Vec<Vec<Exact>> = (0..=n)
            .map(|m| {
                (0..=m)
                    .map(|k| Exact::from_integer(binom(m, k).into()))
                    .collect()
            })
            .collect();
        let mut c: Vec<Exact> = vec![Exact::zero(); n + 1];
        let mut knots = Vec::with_capacity(shifts.len());
        let mut coefficients = Vec::with_capacity(shifts.len() * (n + 1));
        let last = shifts.len().saturating_sub(1);
        let mut previous = Exact::zero();
        for (i, (s, sign)) in shifts.iter().enumerate().take(last) {
            if i > 0 {
                // Taylor shift by h: c'ₖ = Σ_{m≥k} c_m C(m, k) h^(m−k).
                let h = s.clone() - previous.clone();
                let mut powers = vec![Exact::one(); n + 1];
                for p in 1..=n {
                    powers[p] = powers[p - 1].clone() * h.clone();
                }
                let mut next = vec![Exact::zero(); n + 1];
                for (k, slot) in next.iter_mut().enumerate() {
                    let mut sum = Exact::zero();
                    for m in k..=n {
                        if !c[m].is_zero() {
                            sum += &(c[m].clone() * binomial[m][k].clone() * powers[m - k].clone());
                        }
                    }
                    *slot = sum;
                }
                c = next;
            }
            c[n] += &(coefficient.clone() * Exact::from_integer((*sign).into()));
            knots.push(exact_to_f64(s));
            coefficients.extend(c.iter().map(exact_to_f64));
            previous = s.clone();
        }
        let hi = shifts.last().map(|(s, _)| exact_to_f64(s)).unwrap_or(0.0);
        Pieces {
            order,
            knots,
            coefficients,
            hi,
            area,
        }
    }

    /// The piece holding t (0 ≤ t < hi) and u = t − its knot.
    fn locate(&self, t: f64) -> (usize, f64) {
        let i = self.knots.partition_point(|&k| k <= t).saturating_sub(1);
        (i, t - self.knots[i])
    }

    /// F(t), clamped to [0, area] (it is monotone between them).
    pub(super) fn cdf(&self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t <= 0.0 || self.knots.is_empty() {
            return 0.0;
        }
        if t >= self.hi {
            return self.area;
        }
        let (i, u) = self.locate(t);
        let c = &self.coefficients[i * (self.order + 1)..(i + 1) * (self.order + 1)];
        let v = c.iter().rev().fold(0.0, |acc, &ck| acc * u + ck);
        v.clamp(0.0, self.area)
    }

    /// The density F'(t), closed on the left of each box, clamped at 0.
    pub(super) fn density(&self, t: f64) -> f64 {
        if t.is_nan() {
            return f64::NAN;
        }
        if t < 0.0 || t >= self.hi || self.knots.is_empty() {
            return 0.0;
        }
        let (i, u) = self.locate(t);
        self.density_on(i, u)
    }

    /// The pieces as (left knot, right knot), ascending.
    pub(super) fn windows(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        let ends = self
            .knots
            .iter()
            .skip(1)
            .copied()
            .chain(std::iter::once(self.hi));
        self.knots.iter().copied().zip(ends)
    }

    /// The density on piece `i` at v = t − its knot (the piece's polynomial, unclamped in v).
    pub(super) fn density_on(&self, i: usize, v: f64) -> f64 {
        let c = &self.coefficients[i * (self.order + 1)..(i + 1) * (self.order + 1)];
        let mut d = 0.0;
        for k in (1..=self.order).rev() {
            d = d * v + k as f64 * c[k];
        }
        d.max(0.0)
    }

    /// ΣW.
    pub(super) fn hi(&self) -> f64 {
        self.hi
    }
}

fn binom(m: usize, k: usize) -> u64 {
    let mut r: u64 = 1;
    for j in 0..k {
        r = r * (m - j) as u64 / (j + 1) as u64;
    }
    r
}

/// ln of the estimated rounding amplification of the closed form: the largest term,
/// `(ΣW + core width)ⁿ / (n!·ΠW)`, over a unit area.
pub(super) fn ln_condition(widths: &[f64], core_width: f64) -> f64 {
    let n = widths.len();
    let sum: f64 = widths.iter().sum::<f64>() + core_width;
    let ln_factorial: f64 = (1..=n).map(|j| (j as f64).ln()).sum();
    n as f64 * sum.ln() - ln_factorial - widths.iter().map(|w| w.ln()).sum::<f64>()
}

/// Gauss–Legendre nodes on [−1, 1] and weights (10 points, exact for degree ≤ 19), by
/// Newton's method on the Legendre polynomial.
fn gauss_legendre() -> &'static [(f64, f64); 10] {
    static NODES: OnceLock<[(f64, f64); 10]> = OnceLock::new();
    NODES.get_or_init(|| {
        const N: usize = 10;
        let mut out = [(0.0, 0.0); N];
        for (i, slot) in out.iter_mut().enumerate() {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (N as f64 + 0.5)).cos();
            let mut derivative = 1.0;
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=N {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                derivative = N as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / derivative;
                x -= dx;
                if dx.abs() < 1e-16 {
                    break;
                }
            }
            *slot = (x, 2.0 / ((1.0 - x * x) * derivative * derivative));
        }
        out
    })
}

/// ∫_a^b f by Gauss–Legendre on panels split at `cuts` (may lie outside [a, b]) and at
/// `kink`, graded geometrically away from the kink: a panel at distance d from it is at most
/// max(d/2, `scale`/4) long. Panel ends are the given f64 cuts themselves, so a window
/// between two knots keeps its exact length.
pub(super) fn integrate(
    a: f64,
    b: f64,
    cuts: &mut Vec<f64>,
    kink: f64,
    scale: f64,
    f: impl Fn(f64) -> f64,
) -> f64 {
    // NaN bounds or scale integrate to nothing.
    if a.partial_cmp(&b) != Some(std::cmp::Ordering::Less) || scale.is_nan() || scale <= 0.0 {
        return 0.0;
    }
    cuts.push(kink);
    cuts.retain(|&c| c > a && c < b);
    cuts.push(a);
    cuts.push(b);
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let nodes = gauss_legendre();
    let mut total = 0.0;
    for w in cuts.windows(2) {
        let (mut lo, hi) = (w[0], w[1]);
        while lo < hi {
            // Panels grow by 3/2 away from the kink (no window straddles it).
            let len = if lo >= kink {
                f64::max(0.5 * (lo - kink), 0.25 * scale)
            } else {
                f64::max((kink - lo) / 3.0, 0.25 * scale)
            };
            let end = if lo + len >= hi { hi } else { lo + len };
            if end <= lo {
                break;
            }
            let (mid, half) = (0.5 * (lo + end), 0.5 * (end - lo));
            let mut s = 0.0;
            for &(x, weight) in nodes {
                s += weight * f(mid + half * x);
            }
            total += half * s;
            lo = end;
        }
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_legendre_integrates_degree_19_exactly() {
        // ∫_{−1}^{1} x^18 = 2/19 and ∫ x^19 = 0 (hand-derived); the weights sum to 2.
        let nodes = gauss_legendre();
        let w: f64 = nodes.iter().map(|n| n.1).sum();
        assert!((w - 2.0).abs() < 1e-14);
        let m18: f64 = nodes.iter().map(|(x, w)| w * x.powi(18)).sum();
        assert!((m18 - 2.0 / 19.0).abs() < 1e-14, "{m18}");
        let m19: f64 = nodes.iter().map(|(x, w)| w * x.powi(19)).sum();
        assert!(m19.abs() < 1e-14);
    }

    #[test]
    fn graded_panels_integrate_an_exponential_and_a_kink() {
        // ∫_{−3}^{40} e^(−|x|) dx = (1 − e^(−3)) + (1 − e^(−40)) (hand-derived).
        let q = integrate(-3.0, 40.0, &mut vec![], 0.0, 1.0, |x: f64| (-x.abs()).exp());
        let exact = (1.0 - (-3.0f64).exp()) + (1.0 - (-40.0f64).exp());
        assert!((q - exact).abs() < 1e-14, "{q} {exact}");
    }
}
