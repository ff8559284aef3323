//! The coefficients of a rational function P/Q with Q(0) = 1: by the recurrence, one after
//! the other (exact and `f64`), and one at a time in O(log k) polynomial products
//! (Fiduccia/Kitamasa: x^k mod the characteristic polynomial), exact or as a certified
//! `f64` enclosure for indices whose exact value is too large to write down.
//!
//! **Exact recurrence without gcds.** Write Q = Q̂/λ and P = P̂/μ with integer Q̂, P̂
//! (Q̂(0) = λ). Then Uₖ = λᵏ μ wₖ are integers with
//! Uₖ = λᵏ P̂ₖ − Σᵢ (Q̂ᵢ λ^(i−1)) Uₖ₋ᵢ, so each term costs nnz(Q) integer products and one
//! final reduction.
//!
//! **Exact single term.** With χ(x) = x^d Q(1/x) monic, wₖ = Σⱼ rⱼ wⱼ where
//! r = x^k mod χ. The substitution x = y/λ makes χ_λ(y) = λ^d χ(y/λ) monic with integer
//! coefficients (the same Q̂ᵢ λ^(i−1)), so y^k mod χ_λ is computed in integers only.

use super::poly::{QPoly, ZPoly};
use crate::scalar::{exact_to_f64, Exact};
use num_bigint::{BigInt, BigUint};
use num_traits::{One, Signed, ToPrimitive, Zero};
use serde::Serialize;

/// The coefficients of P/Q (Q(0) = 1).
#[derive(Debug, Clone)]
pub(crate) struct Series {
    p: QPoly,
    q: QPoly,
    /// λ = the common denominator of Q; Q̂ = λ Q.
    lam: BigInt,
    /// μ = the common denominator of P; P̂ = μ P.
    mu: BigInt,
    phat: ZPoly,
    /// The non-zero (i ≥ 1, Q̂ᵢ λ^(i−1)).
    mult: Vec<(usize, BigInt)>,
    /// The non-zero (i ≥ 1, Qᵢ) in f64.
    qf: Vec<(usize, f64)>,
    pf: Vec<f64>,
}

impl Series {
    pub(crate) fn new(p: QPoly, q: QPoly) -> Series {
        debug_assert_eq!(q.coeff(0), Exact::one());
        let lam = q.denominator().clone();
        debug_assert_eq!(q.numerator().coeff(0), lam);
        let mu = p.denominator().clone();
        let phat = p.numerator().clone();
        let mut mult = Vec::new();
        let mut lam_pow = BigInt::one();
        let mut qf = Vec::new();
        for (i, c) in q.numerator().coeffs().iter().enumerate().skip(1) {
            if !c.is_zero() {
                mult.push((i, c * &lam_pow));
                qf.push((i, exact_to_f64(&Exact::new(c.clone(), lam.clone()))));
            }
            lam_pow *= &lam;
        }
        let pf = p.coeffs().iter().map(exact_to_f64).collect();
        Series {
            p,
            q,
            lam,
            mu,
            phat,
            mult,
            qf,
            pf,
        }
    }

    pub(crate) fn numerator(&self) -> &QPoly {
        &self.p
    }

    pub(crate) fn denominator(&self) -> &QPoly {
        &self.q
    }

    /// deg Q (0 for a polynomial).
    pub(crate) fn order(&self) -> usize {
        self.q.degree().unwrap_or(0)
    }

    /// The exact recurrence, from w₀.
    pub(crate) fn exact_terms(&self) -> ExactTerms<'_> {
        ExactTerms {
            s: self,
            k: 0,
            hist: Vec::new(),
            lam_pow: BigInt::one(),
        }
    }

    /// The f64 recurrence, from w₀.
    pub(crate) fn f64_terms(&self) -> F64Terms<'_> {
        F64Terms {
            s: self,
            k: 0,
            hist: Vec::new(),
        }
    }

    /// The first `n` coefficients, exactly.
    pub(crate) fn first(&self, n: usize) -> Vec<Exact> {
        self.exact_terms().take(n).collect()
    }

    /// Whether P/Q is a polynomial (Q = 1).
    pub(crate) fn is_polynomial(&self) -> bool {
        self.mult.is_empty()
    }

    /// Splits P = A·Q + B with deg B < deg Q (exact long division over ℚ).
    fn split(&self) -> (Vec<Exact>, Vec<Exact>) {
        let d = self.order();
        let mut b = self.p.coeffs();
        let q = self.q.coeffs();
        if d == 0 {
            return (b, Vec::new());
        }
        if b.len() <= d {
            return (Vec::new(), b);
        }
        let lead = q[d].clone();
        let mut a = vec![Exact::zero(); b.len() - d];
        for top in (d..b.len()).rev() {
            let f = b[top].clone() / lead.clone();
            if f.is_zero() {
                continue;
            }
            for (i, c) in q.iter().enumerate() {
                b[top - d + i] -= f.clone() * c.clone();
            }
            a[top - d] = f;
        }
        b.truncate(d);
        (a, b)
    }

    /// The coefficient of z^k, exactly, in O(d² log k) integer polynomial operations (plus the
    /// first d terms by the recurrence).
    pub(crate) fn coefficient(&self, k: &BigUint) -> Exact {
        let d = self.order();
        if let Some(small) = k.to_usize() {
            if small < d.max(1) * 4 + self.p.degree().unwrap_or(0) + 1 || self.is_polynomial() {
                return if self.is_polynomial() {
                    self.p.coeff(small)
                } else {
                    self.exact_terms().nth(small).expect("unbounded")
                };
            }
        }
        let (a, b) = self.split();
        let mut out = match k.to_usize() {
            Some(kk) if kk < a.len() => a[kk].clone(),
            _ => Exact::zero(),
        };
        // The first d coefficients of B/Q as integer numerators Uⱼ (bⱼ = Uⱼ / (μ_B λʲ)).
        let bq = Series::new(QPoly::from_exact(&b), self.q.clone());
        let mut it = bq.exact_terms();
        let u: Vec<BigInt> = (0..d).map(|_| it.advance()).collect();
        let r = pow_mod(k, d, &self.mult);
        // b_k = Σ rⱼ λ^(j−k) bⱼ = Σ rⱼ Uⱼ / (μ_B λᵏ): one integer sum, one reduction.
        let mut acc = BigInt::zero();
        for (j, uj) in u.iter().enumerate() {
            if !uj.is_zero() {
                acc += r.coeff(j) * uj;
            }
        }
        if !acc.is_zero() {
            let den = num_traits::pow::Pow::pow(&self.lam, k) * &bq.mu;
            out += Exact::new(acc, den);
        }
        out
    }

    /// A certified enclosure of the coefficient of z^k, by the same method in interval
    /// arithmetic (outward rounding, a shared binary exponent), for indices whose exact value
    /// would be too large. `None` if a coefficient of Q is outside 2^±1000 or the enclosure
    /// is not finite.
    pub(crate) fn enclosure(&self, k: &BigUint) -> Option<Enclosure> {
        let d = self.order();
        if let Some(small) = k.to_usize() {
            if small <= 4 * d + self.p.degree().unwrap_or(0) + 64 || self.is_polynomial() {
                return Enclosure::of_exact(&self.coefficient(k));
            }
        }
        let (a, b) = self.split();
        debug_assert!(k.to_usize().is_none_or(|kk| kk >= a.len()));
        let bq = Series::new(QPoly::from_exact(&b), self.q.clone());
        // bⱼ = Uⱼ / (μ_B λʲ), unreduced (no gcds: only compared and rounded).
        let mut it = bq.exact_terms();
        let mut lam_pow = bq.mu.clone();
        let init: Vec<Exact> = (0..d)
            .map(|_| {
                let v = Exact::new_raw(it.advance(), lam_pow.clone());
                lam_pow *= &self.lam;
                v
            })
            .collect();
        // χ(x) = x^d + Σ Qᵢ x^(d−i), in intervals.
        let mut chi = Vec::new();
        for (i, c) in self.q.coeffs().iter().enumerate().skip(1) {
            if !c.is_zero() {
                chi.push((i, Iv::enclose(c)?));
            }
        }
        // The leading bits of k exactly (while the integers stay below ~2^16 bits): interval
        // error doubles with every squaring, so only the last squarings are done in f64.
        let lam_bits = self.lam.bits().max(1);
        let mut low = k.bits();
        let mut prefix = BigUint::zero();
        while low > 0 {
            let p: BigUint = k >> (low - 1);
            if &p * lam_bits > BigUint::from(1u64 << 16) {
                break;
            }
            low -= 1;
            prefix = p;
        }
        let start = if prefix.is_zero() {
            let mut c = vec![Iv::zero(); d];
            c[0] = Iv { lo: 1.0, hi: 1.0 };
            IPoly { c, exp: 0 }
        } else {
            // x^prefix ≡ Σ r_j λ^(j − prefix) x^j.
            let r = pow_mod(&prefix, d, &self.mult);
            let den: BigInt = num_traits::pow::Pow::pow(&self.lam, &prefix);
            let mut lam_pow = BigInt::one();
            let mut exact = Vec::with_capacity(d);
            for j in 0..d {
                exact.push(Exact::new_raw(r.coeff(j) * &lam_pow, den.clone()));
                lam_pow *= &self.lam;
            }
            let e = exact
                .iter()
                .filter(|x| !x.is_zero())
                .map(log2_estimate)
                .max()
                .unwrap_or(0);
            let c = exact
                .iter()
                .map(|x| {
                    let y = scale_pow2(x, -e);
                    Iv::enclose(&y).unwrap_or_else(|| Iv::tiny(y.is_negative()))
                })
                .collect();
            IPoly { c, exp: e }
        };
        let r = ipow_mod(start, k, low, d, &chi)?;
        // Scale the initial terms by a power of two so the largest is near 1.
        let top = init
            .iter()
            .filter(|x| !x.is_zero())
            .map(log2_estimate)
            .max()
            .unwrap_or(0);
        let mut sum = Iv::zero();
        for (j, bj) in init.iter().enumerate() {
            if bj.is_zero() {
                continue;
            }
            let scaled = scale_pow2(bj, -top);
            let iv = Iv::enclose(&scaled).unwrap_or_else(|| Iv::tiny(scaled.is_negative()));
            sum = sum.add(r.c[j].mul(iv));
        }
        if !sum.lo.is_finite() || !sum.hi.is_finite() {
            return None;
        }
        // w ≥ 0 is not known here (this may be a partial sum's series); keep the interval.
        Some(Enclosure {
            lo: sum.lo,
            hi: sum.hi,
            exp2: r.exp + top,
        })
    }
}

/// ⌊log₂ |x|⌋, within one.
fn log2_estimate(x: &Exact) -> i64 {
    x.numer().bits() as i64 - x.denom().bits() as i64
}

/// x · 2^e, exactly (not reduced: the result is only compared and rounded, and comparisons
/// of rationals do not need lowest terms).
fn scale_pow2(x: &Exact, e: i64) -> Exact {
    if e >= 0 {
        Exact::new_raw(x.numer() << (e as u64), x.denom().clone())
    } else {
        Exact::new_raw(x.numer().clone(), x.denom() << ((-e) as u64))
    }
}

/// y^k mod χ_λ(y) = y^d + Σ mᵢ y^(d−i), in integers. Each reduction of a square is two
/// polynomial products (the quotient from the power-series inverse of the reversed χ_λ,
/// which is monic, so the inverse has integer coefficients), not d·nnz(χ) coefficient
/// products.
fn pow_mod(k: &BigUint, d: usize, mult: &[(usize, BigInt)]) -> ZPoly {
    // χ_λ, lowest first: coefficient of y^(d−i) is mᵢ, y^d has 1.
    let mut chi = vec![BigInt::zero(); d + 1];
    chi[d] = BigInt::one();
    for (i, m) in mult {
        chi[d - i] = m.clone();
    }
    let chi = ZPoly::from_coeffs(chi);
    // rev(χ_λ) = 1 + Σ mᵢ yⁱ; its inverse to d − 1 terms: inv₀ = 1, invⱼ = −Σ mᵢ invⱼ₋ᵢ.
    let mut inv: Vec<BigInt> = vec![BigInt::one()];
    for j in 1..d.max(1) {
        let mut s = BigInt::zero();
        for (i, m) in mult {
            if *i <= j {
                s -= m * &inv[j - i];
            }
        }
        inv.push(s);
    }
    let inv = ZPoly::from_coeffs(inv);
    let reduce = |p: ZPoly| -> ZPoly {
        let Some(n) = p.degree() else {
            return p;
        };
        if n < d {
            return p;
        }
        let m = n - d;
        // The quotient's reverse: rev(p) · inv mod y^(m+1).
        let rev: Vec<BigInt> = p.coeffs().iter().rev().take(m + 1).cloned().collect();
        let qrev = ZPoly::from_coeffs(rev).mul(&inv);
        let mut q: Vec<BigInt> = (0..=m).map(|i| qrev.coeff(i)).collect();
        q.reverse();
        let r = p.sub(&ZPoly::from_coeffs(q).mul(&chi));
        debug_assert!(r.degree().is_none_or(|e| e < d));
        r
    };
    let mut r = ZPoly::one();
    for bit in (0..k.bits()).rev() {
        r = reduce(r.mul(&r));
        if k.bit(bit) {
            r = reduce(ZPoly::monomial(BigInt::one(), 1).mul(&r));
        }
    }
    reduce(r)
}

/// The exact recurrence's terms w₀, w₁, …
pub(crate) struct ExactTerms<'a> {
    s: &'a Series,
    k: usize,
    /// U₀ … Uₖ₋₁, the most recent last (only the last deg Q are kept).
    hist: Vec<BigInt>,
    lam_pow: BigInt,
}

impl ExactTerms<'_> {
    /// The next term's integer numerator Uₖ (value Uₖ / (μ λᵏ)), advancing.
    fn next_numerator(&mut self) -> BigInt {
        let s = self.s;
        let k = self.k;
        let mut u = if k < s.phat.len() {
            s.phat.coeff(k) * &self.lam_pow
        } else {
            BigInt::zero()
        };
        let n = self.hist.len();
        for (i, m) in &s.mult {
            if *i <= n && *i <= k {
                let prev = &self.hist[n - i];
                if !prev.is_zero() {
                    u -= m * prev;
                }
            }
        }
        let keep = s.order();
        if keep > 0 {
            if self.hist.len() == keep {
                self.hist.remove(0);
            }
            self.hist.push(u.clone());
        }
        self.k += 1;
        u
    }

    /// The next term's integer numerator Uₖ (its value is Uₖ / (μ λᵏ)), advancing.
    pub(crate) fn advance(&mut self) -> BigInt {
        let u = self.next_numerator();
        self.lam_pow *= &self.s.lam;
        u
    }
}

impl Iterator for ExactTerms<'_> {
    type Item = Exact;
    fn next(&mut self) -> Option<Exact> {
        let u = self.next_numerator();
        let value = if u.is_zero() {
            Exact::zero()
        } else {
            Exact::new(u, &self.s.mu * &self.lam_pow)
        };
        self.lam_pow *= &self.s.lam;
        Some(value)
    }
}

/// The f64 recurrence's terms.
pub(crate) struct F64Terms<'a> {
    s: &'a Series,
    k: usize,
    hist: Vec<f64>,
}

impl Iterator for F64Terms<'_> {
    type Item = f64;
    fn next(&mut self) -> Option<f64> {
        let s = self.s;
        let k = self.k;
        let mut w = s.pf.get(k).copied().unwrap_or(0.0);
        let mut magnitude = w.abs();
        let n = self.hist.len();
        for (i, q) in &s.qf {
            if *i <= n && *i <= k {
                let x = q * self.hist[n - i];
                w -= x;
                magnitude += x.abs();
            }
        }
        // A value within the rounding error of its own sum is zero (the exact term is
        // zero where contributions cancel, and no weight is negative).
        if w.abs() <= 4.0 * (s.qf.len() + 1) as f64 * f64::EPSILON * magnitude {
            w = 0.0;
        }
        let keep = s.order();
        if keep > 0 {
            if self.hist.len() == keep {
                self.hist.remove(0);
            }
            self.hist.push(w);
        }
        self.k += 1;
        Some(w)
    }
}

// ---------------------------------------------------------------------------------------
// Certified enclosures.

/// A certified enclosure of a real number too large or too small for `f64`:
/// `lo·2^exp2 ≤ x ≤ hi·2^exp2`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Enclosure {
    /// The lower bound's mantissa.
    pub lo: f64,
    /// The upper bound's mantissa.
    pub hi: f64,
    /// The shared binary exponent.
    pub exp2: i64,
}

impl Enclosure {
    /// The enclosure of an exact value (as tight as `f64` allows; `None` only if the value
    /// is beyond any `f64` exponent even after scaling, which cannot happen for rationals
    /// of fewer than 2⁶² bits).
    pub fn of_exact(x: &Exact) -> Option<Enclosure> {
        if x.is_zero() {
            return Some(Enclosure {
                lo: 0.0,
                hi: 0.0,
                exp2: 0,
            });
        }
        let e = log2_estimate(x);
        let iv = Iv::enclose(&scale_pow2(x, -e))?;
        Some(Enclosure {
            lo: iv.lo,
            hi: iv.hi,
            exp2: e,
        })
    }

    /// Whether the exact value `x` lies inside (an exact comparison).
    pub fn contains(&self, x: &Exact) -> bool {
        let scaled = scale_pow2(x, -self.exp2);
        match (Exact::from_float(self.lo), Exact::from_float(self.hi)) {
            (Some(lo), Some(hi)) => lo <= scaled && scaled <= hi,
            _ => false,
        }
    }

    /// The width relative to the midpoint's magnitude (0 for an exact zero).
    pub fn relative_width(&self) -> f64 {
        let mid = 0.5 * (self.lo + self.hi);
        if self.lo == self.hi {
            0.0
        } else if mid == 0.0 {
            f64::INFINITY
        } else {
            (self.hi - self.lo) / mid.abs()
        }
    }

    /// The midpoint in decimal scientific notation (approximate: the decimal exponent is
    /// computed in `f64`), e.g. `"3.2e-301029996"`.
    pub fn to_decimal(&self) -> String {
        let mid = 0.5 * (self.lo + self.hi);
        if mid == 0.0 {
            return "0".to_string();
        }
        let l = mid.abs().log10() + self.exp2 as f64 * std::f64::consts::LOG10_2;
        let e = l.floor();
        let m = 10f64.powf(l - e);
        format!(
            "{}{:.6}e{}",
            if mid < 0.0 { "-" } else { "" },
            m,
            e as i64
        )
    }

    /// The value as an `f64` when it fits (0 on underflow, ±∞ on overflow).
    pub fn to_f64(&self) -> f64 {
        let mid = 0.5 * (self.lo + self.hi);
        let e = self.exp2.clamp(-2000, 2000) as i32;
        mid * 2f64.powi(e / 2) * 2f64.powi(e - e / 2)
    }
}

/// A closed interval of f64 with outward rounding.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Iv {
    lo: f64,
    hi: f64,
}

impl Iv {
    fn zero() -> Iv {
        Iv { lo: 0.0, hi: 0.0 }
    }

    /// [0, 2^-1000] or [−2^-1000, 0].
    fn tiny(negative: bool) -> Iv {
        let t = 2f64.powi(-1000);
        if negative {
            Iv { lo: -t, hi: 0.0 }
        } else {
            Iv { lo: 0.0, hi: t }
        }
    }

    /// The tightest enclosure of an exact value with |x| in 2^±1000.
    fn enclose(x: &Exact) -> Option<Iv> {
        if x.is_zero() {
            return Some(Iv::zero());
        }
        let e = log2_estimate(x);
        if !(-1000..=1000).contains(&e) {
            return None;
        }
        let f = exact_to_f64(x);
        if !f.is_finite() {
            return None;
        }
        let (mut lo, mut hi) = (f, f);
        for _ in 0..4 {
            if Exact::from_float(lo).is_some_and(|v| v <= *x) {
                break;
            }
            lo = lo.next_down();
        }
        for _ in 0..4 {
            if Exact::from_float(hi).is_some_and(|v| v >= *x) {
                break;
            }
            hi = hi.next_up();
        }
        let ok = Exact::from_float(lo).is_some_and(|v| v <= *x)
            && Exact::from_float(hi).is_some_and(|v| v >= *x);
        ok.then_some(Iv { lo, hi })
    }

    fn add(self, o: Iv) -> Iv {
        Iv {
            lo: (self.lo + o.lo).next_down(),
            hi: (self.hi + o.hi).next_up(),
        }
    }

    fn neg(self) -> Iv {
        Iv {
            lo: -self.hi,
            hi: -self.lo,
        }
    }

    fn mul(self, o: Iv) -> Iv {
        if (self.lo == 0.0 && self.hi == 0.0) || (o.lo == 0.0 && o.hi == 0.0) {
            return Iv::zero();
        }
        let p = [
            self.lo * o.lo,
            self.lo * o.hi,
            self.hi * o.lo,
            self.hi * o.hi,
        ];
        let lo = p.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = p.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        Iv {
            lo: lo.next_down(),
            hi: hi.next_up(),
        }
    }

    /// × 2^e (exact for normal results; widened anyway).
    fn scale2(self, e: i32) -> Iv {
        let f = 2f64.powi(e);
        Iv {
            lo: (self.lo * f).next_down(),
            hi: (self.hi * f).next_up(),
        }
    }

    fn magnitude(self) -> f64 {
        self.lo.abs().max(self.hi.abs())
    }
}

/// An interval polynomial 2^exp · Σ cⱼ xʲ.
struct IPoly {
    c: Vec<Iv>,
    exp: i64,
}

/// Continues x^(k >> low) mod χ(x) = x^d + Σ χᵢ x^(d−i) (in `start`) through the `low`
/// lowest bits of k, in interval arithmetic with a shared exponent.
fn ipow_mod(start: IPoly, k: &BigUint, low: u64, d: usize, chi: &[(usize, Iv)]) -> Option<IPoly> {
    let reduce = |mut c: Vec<Iv>, exp: i64| -> Option<IPoly> {
        for j in (d..c.len()).rev() {
            let t = c[j];
            if t == Iv::zero() {
                continue;
            }
            for (i, q) in chi {
                c[j - i] = c[j - i].add(t.mul(*q).neg());
            }
        }
        c.truncate(d);
        c.resize(d, Iv::zero());
        let m = c.iter().map(|x| x.magnitude()).fold(0.0, f64::max);
        if !m.is_finite() {
            return None;
        }
        if m == 0.0 {
            return Some(IPoly { c, exp });
        }
        let e = m.log2().floor() as i32;
        Some(IPoly {
            c: c.into_iter().map(|x| x.scale2(-e)).collect(),
            exp: exp + e as i64,
        })
    };
    let mut r = start;
    for bit in (0..low).rev() {
        let mut sq = vec![Iv::zero(); 2 * d];
        for (i, a) in r.c.iter().enumerate() {
            if *a == Iv::zero() {
                continue;
            }
            for (j, b) in r.c.iter().enumerate() {
                sq[i + j] = sq[i + j].add(a.mul(*b));
            }
        }
        r = reduce(sq, 2 * r.exp)?;
        if k.bit(bit) {
            let mut sh = vec![Iv::zero(); d + 1];
            sh[1..=d].copy_from_slice(&r.c[..d]);
            r = reduce(sh, r.exp)?;
        }
    }
    Some(r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    fn series(p: &[Exact], q: &[Exact]) -> Series {
        Series::new(QPoly::from_exact(p), QPoly::from_exact(q))
    }

    /// z / (1 − z⁴/2): w₁₊₄ₖ = 2⁻ᵏ, zero elsewhere (REFERENCE.md §10).
    #[test]
    fn seed_series_terms() {
        let s = series(
            &[ratio(0, 1), ratio(1, 1)],
            &[ratio(1, 1), ratio(0, 1), ratio(0, 1), ratio(0, 1), ratio(-1, 2)],
        );
        let w = s.first(10);
        assert_eq!(
            w,
            [
                ratio(0, 1),
                ratio(1, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(1, 2),
                ratio(0, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(1, 4)
            ]
        );
        let f: Vec<f64> = s.f64_terms().take(10).collect();
        assert_eq!(f[9], 0.25);
        // w_(1 + 4·1000) = 2^-1000, by the O(log k) method.
        let k = BigUint::from(4001u32);
        assert_eq!(
            s.coefficient(&k),
            Exact::new(BigInt::one(), BigInt::one() << 1000u32)
        );
        assert_eq!(s.coefficient(&BigUint::from(4002u32)), ratio(0, 1));
        // Its enclosure contains it and is tight; w_(1 + 4·10⁹) = 2^-(10⁹).
        let e = s.enclosure(&k).unwrap();
        assert!(e.contains(&Exact::new(BigInt::one(), BigInt::one() << 1000u32)));
        let big = BigUint::from(4_000_000_001u64);
        let e = s.enclosure(&big).unwrap();
        let f = 2f64.powi((e.exp2 + 1_000_000_000) as i32);
        assert!(e.lo * f <= 1.0 && 1.0 <= e.hi * f, "{e:?}");
        // 15 exact squarings, then 17 in intervals: the width stays near 2^17 ulp.
        assert!(e.relative_width() < 1e-9, "{e:?}");
    }

    /// A numerator of higher degree than Q: 1 + z⁵ over 1 − z/3 gives 3⁻ᵏ + 3⁻⁽ᵏ⁻⁵⁾ (k ≥ 5).
    #[test]
    fn polynomial_part() {
        let s = series(
            &[ratio(1, 1), ratio(0, 1), ratio(0, 1), ratio(0, 1), ratio(0, 1), ratio(1, 1)],
            &[ratio(1, 1), ratio(-1, 3)],
        );
        for k in [0u64, 4, 5, 6, 50, 200] {
            let mut expected = Exact::new(BigInt::one(), BigInt::from(3).pow(k as u32));
            if k >= 5 {
                expected += Exact::new(BigInt::one(), BigInt::from(3).pow((k - 5) as u32));
            }
            assert_eq!(s.coefficient(&BigUint::from(k)), expected, "k = {k}");
        }
    }
}
