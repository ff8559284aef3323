//! The coefficients of a rational function P/Q with Q(0) = 1: by the recurrence, one after
//! the other (exact and `f64`), and one at a time in O(log k) polynomial products
//! (Fiduccia/Kitamasa: x^k mod the characteristic polynomial), exact or as a certified
//! `f64` enclosure for indices whose exact value is too large to write down.
//!
//! **The scale.** Let c be the smallest integer (over a coprime base of Q's denominators)
//! with cⁱ Qᵢ an integer mᵢ for every i: for dyadic reflectances k/256 and round trips of
//! at least 2 quanta, c is about 2⁸, where the common denominator λ of Q would be 2^(8·deg).
//!
//! **Exact recurrence without gcds.** With P = P̂/μ, the numbers Uₖ = cᵏ μ wₖ are integers
//! with Uₖ = cᵏ P̂ₖ − Σᵢ mᵢ Uₖ₋ᵢ, so each term costs nnz(Q) integer products, and one
//! reduction when its rational value is wanted.
//!
//! **Exact single term.** With χ(x) = x^d Q(1/x) monic, wₖ = Σⱼ rⱼ wⱼ where
//! r = x^k mod χ. The substitution x = y/c makes χ_c(y) = c^d χ(y/c) = y^d + Σ mᵢ y^(d−i)
//! monic with integer coefficients, so y^k mod χ_c is computed in integers only; then
//! wₖ = Σⱼ rⱼ Uⱼ / (μ cᵏ).

use super::ball::Ball;
use super::poly::{QPoly, ZPoly};
use crate::scalar::{exact_to_f64, Exact};
use num_bigint::{BigInt, BigUint};
use num_traits::{One, ToPrimitive, Zero};
use serde::Serialize;

/// The coefficients of P/Q (Q(0) = 1).
#[derive(Debug, Clone)]
pub(crate) struct Series {
    p: QPoly,
    q: QPoly,
    /// The scale c (module notes): cⁱ Qᵢ is an integer for every i.
    lam: BigInt,
    /// μ = the common denominator of P; P̂ = μ P.
    mu: BigInt,
    phat: ZPoly,
    /// The non-zero (i ≥ 1, mᵢ = cⁱ Qᵢ).
    mult: Vec<(usize, BigInt)>,
    /// The non-zero (i ≥ 1, Qᵢ) in f64.
    qf: Vec<(usize, f64)>,
    pf: Vec<f64>,
}

impl Series {
    pub(crate) fn new(p: QPoly, q: QPoly) -> Series {
        debug_assert_eq!(q.coeff(0), Exact::one());
        let lam = scale(&q);
        let mu = p.denominator().clone();
        let phat = p.numerator().clone();
        let mut mult = Vec::new();
        let mut lam_pow = BigInt::one();
        let mut qf = Vec::new();
        for (i, c) in q.coeffs().iter().enumerate().skip(1) {
            lam_pow *= &lam;
            if !c.is_zero() {
                let m = c.clone() * Exact::from_integer(lam_pow.clone());
                debug_assert!(m.is_integer());
                mult.push((i, m.to_integer()));
                qf.push((i, exact_to_f64(c)));
            }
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
    #[cfg(test)]
    pub(crate) fn first(&self, n: usize) -> Vec<Exact> {
        self.exact_terms().take(n).collect()
    }

    /// The size in bits of the integers the exact coefficient of z^k is computed with
    /// (k · bits(c)), an estimate of its cost.
    pub(crate) fn exact_bits(&self, k: &BigUint) -> BigUint {
        k * BigUint::from(self.lam.bits().max(1))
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
        // The first d coefficients of B/Q as integer numerators Uⱼ (bⱼ = Uⱼ / (μ_B cʲ)).
        let bq = Series::new(QPoly::from_exact(&b), self.q.clone());
        let mut it = bq.exact_terms();
        let u: Vec<BigInt> = (0..d).map(|_| it.advance()).collect();
        let r = pow_mod(k, d, &self.mult);
        // b_k = Σ rⱼ c^(j−k) bⱼ = Σ rⱼ Uⱼ / (μ_B cᵏ): one integer sum, one reduction.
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
        // bⱼ = Uⱼ / (μ_B cʲ), unreduced (only rounded).
        let mut it = bq.exact_terms();
        let mut c_pow = bq.mu.clone();
        let init: Vec<Ball> = (0..d)
            .map(|_| {
                let v = Ball::of_exact(&Exact::new_raw(it.advance(), c_pow.clone()));
                c_pow *= &self.lam;
                v
            })
            .collect();
        // χ(x) = x^d + Σ Qᵢ x^(d−i), in balls.
        let chi: Vec<(usize, Ball)> = self
            .q
            .coeffs()
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, c)| !c.is_zero())
            .map(|(i, c)| (i, Ball::of_exact(c)))
            .collect();
        let r = bpow_mod(k, d, &chi)?;
        let mut sum = Ball::zero();
        for (rj, bj) in r.iter().zip(&init) {
            sum = sum.add(&rj.mul(bj));
        }
        if !sum.is_finite() {
            return None;
        }
        let (lo, hi, exp2) = sum.bounds();
        Some(Enclosure { lo, hi, exp2 })
    }
}

/// x^k mod χ(x) = x^d + Σ χᵢ x^(d−i) in ball arithmetic; `None` if a radius overflows.
fn bpow_mod(k: &BigUint, d: usize, chi: &[(usize, Ball)]) -> Option<Vec<Ball>> {
    let reduce = |mut c: Vec<Ball>| -> Option<Vec<Ball>> {
        for j in (d..c.len()).rev() {
            let t = std::mem::replace(&mut c[j], Ball::zero());
            if t == Ball::zero() {
                continue;
            }
            for (i, q) in chi {
                c[j - i] = c[j - i].add(&t.mul(q).neg());
            }
        }
        c.truncate(d);
        c.iter().all(Ball::is_finite).then_some(c)
    };
    let mut r = vec![Ball::zero(); d];
    r[0] = Ball::of_exact(&Exact::one());
    for bit in (0..k.bits()).rev() {
        let mut sq = vec![Ball::zero(); 2 * d];
        for (i, a) in r.iter().enumerate() {
            if *a == Ball::zero() {
                continue;
            }
            // Symmetric terms once, doubled.
            sq[2 * i] = sq[2 * i].add(&a.mul(a));
            let twice = a.add(a);
            for (j, b) in r.iter().enumerate().skip(i + 1) {
                if *b != Ball::zero() {
                    sq[i + j] = sq[i + j].add(&twice.mul(b));
                }
            }
        }
        r = reduce(sq)?;
        if k.bit(bit) {
            let mut sh = vec![Ball::zero(); d + 1];
            sh[1..=d].clone_from_slice(&r[..d]);
            r = reduce(sh)?;
        }
    }
    Some(r)
}

/// The smallest c (over a coprime base of the denominators of Q) with cⁱ Qᵢ ∈ ℤ for all i.
fn scale(q: &QPoly) -> BigInt {
    let dens: Vec<(usize, BigInt)> = q
        .coeffs()
        .iter()
        .enumerate()
        .skip(1)
        .filter(|(_, c)| !c.is_zero() && !c.denom().is_one())
        .map(|(i, c)| (i, c.denom().clone()))
        .collect();
    let mut c = BigInt::one();
    for b in coprime_base(dens.iter().map(|d| d.1.clone())) {
        let mut t = 0usize;
        for (i, d) in &dens {
            let mut v = 0usize;
            let mut x = d.clone();
            while (&x % &b).is_zero() {
                x /= &b;
                v += 1;
            }
            t = t.max(v.div_ceil(*i));
        }
        c *= num_traits::pow::Pow::pow(&b, t as u64);
    }
    c
}

/// Pairwise coprime integers > 1 of which every value is a product of powers (gcd
/// refinement, no factoring).
fn coprime_base(values: impl Iterator<Item = BigInt>) -> Vec<BigInt> {
    use num_integer::Integer;
    let mut base: Vec<BigInt> = Vec::new();
    let mut pending: Vec<BigInt> = values.collect();
    while let Some(x) = pending.pop() {
        if x.is_one() {
            continue;
        }
        match base.iter().position(|b| !x.gcd(b).is_one()) {
            None => base.push(x),
            Some(i) => {
                let b = base.swap_remove(i);
                let g = x.gcd(&b);
                if g == x && g == b {
                    base.push(g);
                    continue;
                }
                pending.push(&x / &g);
                pending.push(&b / &g);
                pending.push(g);
            }
        }
    }
    base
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

/// y^k mod χ_c(y) = y^d + Σ mᵢ y^(d−i), in integers. Each reduction of a square is two
/// polynomial products (the quotient from the power-series inverse of the reversed χ_c,
/// which is monic, so the inverse has integer coefficients), not d·nnz(χ) coefficient
/// products.
fn pow_mod(k: &BigUint, d: usize, mult: &[(usize, BigInt)]) -> ZPoly {
    // χ_c, lowest first: coefficient of y^(d−i) is mᵢ, y^d has 1.
    let mut chi = vec![BigInt::zero(); d + 1];
    chi[d] = BigInt::one();
    for (i, m) in mult {
        chi[d - i] = m.clone();
    }
    let chi = ZPoly::from_coeffs(chi);
    // rev(χ_c) = 1 + Σ mᵢ yⁱ; its inverse to d − 1 terms: inv₀ = 1, invⱼ = −Σ mᵢ invⱼ₋ᵢ.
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
    /// The next term's integer numerator Uₖ (value Uₖ / (μ cᵏ)), advancing.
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

    /// The next term's integer numerator Uₖ (its value is Uₖ / (μ cᵏ)), advancing.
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
    /// The enclosure of an exact value, as tight as `f64` mantissas allow (always `Some`).
    pub fn of_exact(x: &Exact) -> Option<Enclosure> {
        let (lo, hi, exp2) = Ball::of_exact(x).bounds();
        Some(Enclosure { lo, hi, exp2 })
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
        format!("{}{:.6}e{}", if mid < 0.0 { "-" } else { "" }, m, e as i64)
    }

    /// The value as an `f64` when it fits (0 on underflow, ±∞ on overflow).
    pub fn to_f64(&self) -> f64 {
        let mid = 0.5 * (self.lo + self.hi);
        let e = self.exp2.clamp(-2000, 2000) as i32;
        mid * 2f64.powi(e / 2) * 2f64.powi(e - e / 2)
    }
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
            &[
                ratio(1, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(-1, 2),
            ],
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
        // 32 squarings in 256-bit balls: the width is the f64 rounding of the bounds.
        assert!(e.relative_width() < 1e-14, "{e:?}");
    }

    /// A numerator of higher degree than Q: 1 + z⁵ over 1 − z/3 gives 3⁻ᵏ + 3⁻⁽ᵏ⁻⁵⁾ (k ≥ 5).
    #[test]
    fn polynomial_part() {
        let s = series(
            &[
                ratio(1, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(0, 1),
                ratio(1, 1),
            ],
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
