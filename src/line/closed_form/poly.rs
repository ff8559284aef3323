//! Dense univariate polynomials over ℤ and ℚ, exact and arbitrary-precision.
//!
//! - [`ZPoly`]: integer coefficients, lowest degree first, never a trailing zero. Products of
//!   long polynomials go through Kronecker substitution (pack the coefficients into one big
//!   integer, multiply with `num-bigint`'s Karatsuba/Toom-3, unpack), so a product of two
//!   degree-d polynomials costs one big-integer product instead of d² coefficient products.
//! - [`QPoly`]: a rational polynomial as an integer polynomial over one positive common
//!   denominator, kept in lowest terms.
//! - The gcd over ℚ\[z\] is the primitive polynomial remainder sequence, preceded by a
//!   modular test: when the gcd modulo a large prime has degree 0, the polynomials are
//!   coprime over ℚ and the sequence is skipped.

use crate::scalar::Exact;
use num_bigint::{BigInt, BigUint, Sign};
use num_integer::Integer;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// A polynomial with integer coefficients, `c[0] + c[1] z + …`, without trailing zeros.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub(crate) struct ZPoly {
    c: Vec<BigInt>,
}

/// Below this length (of the shorter factor) products are computed term by term.
const SCHOOLBOOK: usize = 12;

impl ZPoly {
    /// The zero polynomial.
    pub(crate) fn zero() -> Self {
        Self { c: Vec::new() }
    }

    /// The constant 1.
    pub(crate) fn one() -> Self {
        Self {
            c: vec![BigInt::one()],
        }
    }

    /// `c·z^d`.
    pub(crate) fn monomial(c: BigInt, d: usize) -> Self {
        if c.is_zero() {
            return Self::zero();
        }
        let mut v = vec![BigInt::zero(); d + 1];
        v[d] = c;
        Self { c: v }
    }

    /// From coefficients, lowest degree first (trailing zeros are dropped).
    pub(crate) fn from_coeffs(c: Vec<BigInt>) -> Self {
        let mut p = Self { c };
        p.trim();
        p
    }

    fn trim(&mut self) {
        while self.c.last().is_some_and(|x| x.is_zero()) {
            self.c.pop();
        }
    }

    /// The coefficients, lowest degree first.
    pub(crate) fn coeffs(&self) -> &[BigInt] {
        &self.c
    }

    /// The degree; `None` for the zero polynomial.
    pub(crate) fn degree(&self) -> Option<usize> {
        self.c.len().checked_sub(1)
    }

    /// The number of coefficients (degree + 1, or 0).
    pub(crate) fn len(&self) -> usize {
        self.c.len()
    }

    pub(crate) fn is_zero(&self) -> bool {
        self.c.is_empty()
    }

    /// The coefficient of `z^i` (zero beyond the degree).
    pub(crate) fn coeff(&self, i: usize) -> BigInt {
        self.c.get(i).cloned().unwrap_or_else(BigInt::zero)
    }

    /// The leading coefficient (zero for the zero polynomial).
    pub(crate) fn lead(&self) -> BigInt {
        self.c.last().cloned().unwrap_or_else(BigInt::zero)
    }

    /// The number of non-zero coefficients.
    pub(crate) fn nonzero_terms(&self) -> usize {
        self.c.iter().filter(|x| !x.is_zero()).count()
    }

    /// The largest coefficient size in bits.
    pub(crate) fn max_bits(&self) -> u64 {
        self.c.iter().map(|x| x.bits()).max().unwrap_or(0)
    }

    /// `self += k·z^d·other`, in time linear in the length of `other`.
    pub(crate) fn add_scaled_shifted(&mut self, other: &ZPoly, k: &BigInt, d: usize) {
        if k.is_zero() || other.is_zero() {
            return;
        }
        let need = other.c.len() + d;
        if self.c.len() < need {
            self.c.resize(need, BigInt::zero());
        }
        for (i, x) in other.c.iter().enumerate() {
            if !x.is_zero() {
                self.c[i + d] += k * x;
            }
        }
        self.trim();
    }

    /// `k·self`.
    pub(crate) fn scale(&self, k: &BigInt) -> ZPoly {
        if k.is_zero() {
            return Self::zero();
        }
        Self {
            c: self.c.iter().map(|x| x * k).collect(),
        }
    }

    /// `self / k`, where every coefficient is divisible by `k`.
    pub(crate) fn div_scalar_exact(&self, k: &BigInt) -> ZPoly {
        if k.is_one() {
            return self.clone();
        }
        Self {
            c: self.c.iter().map(|x| x / k).collect(),
        }
    }

    #[cfg(test)]
    pub(crate) fn add(&self, other: &ZPoly) -> ZPoly {
        let mut out = self.clone();
        out.add_scaled_shifted(other, &BigInt::one(), 0);
        out
    }

    pub(crate) fn sub(&self, other: &ZPoly) -> ZPoly {
        let mut out = self.clone();
        out.add_scaled_shifted(other, &-BigInt::one(), 0);
        out
    }

    /// The product.
    pub(crate) fn mul(&self, other: &ZPoly) -> ZPoly {
        if self.is_zero() || other.is_zero() {
            return Self::zero();
        }
        let short = self.len().min(other.len());
        let sparse = self.nonzero_terms().min(other.nonzero_terms());
        if short < SCHOOLBOOK || sparse * 4 < short {
            return self.mul_schoolbook(other);
        }
        kronecker_mul(self, other)
    }

    fn mul_schoolbook(&self, other: &ZPoly) -> ZPoly {
        let (a, b) = if self.nonzero_terms() <= other.nonzero_terms() {
            (self, other)
        } else {
            (other, self)
        };
        let mut out = ZPoly::zero();
        for (i, x) in a.c.iter().enumerate() {
            if !x.is_zero() {
                out.add_scaled_shifted(b, x, i);
            }
        }
        out
    }

    /// The gcd of the coefficients (positive; zero for the zero polynomial).
    pub(crate) fn content(&self) -> BigInt {
        let mut g = BigInt::zero();
        for x in &self.c {
            if x.is_zero() {
                continue;
            }
            g = g.gcd(x);
            if g.is_one() {
                break;
            }
        }
        g
    }

    /// The primitive part with a positive leading coefficient.
    pub(crate) fn primitive(&self) -> ZPoly {
        if self.is_zero() {
            return Self::zero();
        }
        let mut g = self.content();
        if self.lead().is_negative() {
            g = -g;
        }
        self.div_scalar_exact(&g)
    }

    /// The derivative.
    pub(crate) fn derivative(&self) -> ZPoly {
        Self::from_coeffs(
            self.c
                .iter()
                .enumerate()
                .skip(1)
                .map(|(i, x)| x * BigInt::from(i))
                .collect(),
        )
    }

    /// The pseudo-remainder of `self` by `d` (non-zero): `lead(d)^k · self mod d`, with
    /// `k = deg self − deg d + 1`, scaled step by step so it stays an integer polynomial.
    fn pseudo_rem(&self, d: &ZPoly) -> ZPoly {
        let dd = d.degree().expect("non-zero divisor");
        let lc = d.lead();
        let mut r = self.clone();
        while let Some(rd) = r.degree() {
            if rd < dd {
                break;
            }
            let top = r.lead();
            r = r.scale(&lc);
            r.add_scaled_shifted(d, &-top, rd - dd);
        }
        r
    }

    /// Exact division `self / d` when `d` divides `self` in ℚ\[z\] and the quotient is an
    /// integer polynomial (always so when `d` is primitive, by Gauss's lemma); `None`
    /// otherwise.
    pub(crate) fn div_exact(&self, d: &ZPoly) -> Option<ZPoly> {
        let dd = d.degree()?;
        let Some(nd) = self.degree() else {
            return Some(Self::zero());
        };
        if nd < dd {
            return None;
        }
        let lc = d.lead();
        let mut r = self.clone();
        let mut q = vec![BigInt::zero(); nd - dd + 1];
        while let Some(rd) = r.degree() {
            if rd < dd {
                return None;
            }
            let (quot, rem) = r.lead().div_rem(&lc);
            if !rem.is_zero() {
                return None;
            }
            r.add_scaled_shifted(d, &-&quot, rd - dd);
            q[rd - dd] = quot;
        }
        Some(Self::from_coeffs(q))
    }

    /// The greatest common divisor over ℚ\[z\], as a primitive integer polynomial with a
    /// positive leading coefficient (zero only if both are zero).
    pub(crate) fn gcd(&self, other: &ZPoly) -> ZPoly {
        if self.is_zero() {
            return other.primitive();
        }
        if other.is_zero() {
            return self.primitive();
        }
        if coprime_mod_prime(self, other) {
            return Self::one();
        }
        let (mut a, mut b) = if self.len() >= other.len() {
            (self.primitive(), other.primitive())
        } else {
            (other.primitive(), self.primitive())
        };
        while !b.is_zero() {
            let r = a.pseudo_rem(&b).primitive();
            a = b;
            b = r;
        }
        a.primitive()
    }

    /// The exact value at a rational point.
    pub(crate) fn eval(&self, x: &Exact) -> Exact {
        // Σ cᵢ pⁱ q^(n−i) / qⁿ, by Horner in integers.
        let (p, q) = (x.numer(), x.denom());
        if self.is_zero() {
            return Exact::zero();
        }
        let mut acc = BigInt::zero();
        let mut qpow = BigInt::one();
        for c in self.c.iter().rev() {
            acc = acc * p + c * &qpow;
            qpow *= q;
        }
        // acc = Σ cᵢ pⁱ q^(n−i) after the loop, and qpow = q^(n+1).
        Exact::new(acc, qpow / q)
    }

    /// The value at `z = 1`: the sum of the coefficients.
    pub(crate) fn sum(&self) -> BigInt {
        self.c.iter().sum()
    }

    /// The coefficients reduced modulo `m`.
    fn mod_u64(&self, m: u64) -> Vec<u64> {
        let mb = BigInt::from(m);
        self.c
            .iter()
            .map(|x| x.mod_floor(&mb).to_u64().expect("reduced below m"))
            .collect()
    }
}

/// Unsigned integer of the bits `[lo, lo + len)` of a little-endian limb array.
fn bit_field(limbs: &[u64], lo: u64, len: u64) -> BigUint {
    let first = (lo / 64) as usize;
    let last = ((lo + len).div_ceil(64) as usize).min(limbs.len());
    if first >= last {
        return BigUint::zero();
    }
    let mut v = BigUint::from_slice(
        &limbs[first..last]
            .iter()
            .flat_map(|l| [*l as u32, (*l >> 32) as u32])
            .collect::<Vec<u32>>(),
    );
    v >>= lo % 64;
    let mask = (BigUint::one() << len) - BigUint::one();
    v & mask
}

/// The product of two integer polynomials by Kronecker substitution: evaluate both at 2^k
/// with k large enough that no coefficient of the product overlaps its neighbours, multiply
/// the two big integers, and read the product's coefficients back as balanced digits.
fn kronecker_mul(a: &ZPoly, b: &ZPoly) -> ZPoly {
    let terms = a.len().min(b.len()) as u64;
    let k = a.max_bits() + b.max_bits() + (64 - terms.leading_zeros() as u64) + 2;
    let pack = |p: &ZPoly| -> BigInt {
        let mut acc = BigInt::zero();
        for c in p.c.iter().rev() {
            acc <<= k;
            acc += c;
        }
        acc
    };
    let product = pack(a) * pack(b);
    let n = a.len() + b.len() - 1;
    let negative = product.sign() == Sign::Minus;
    let limbs = product.magnitude().to_u64_digits();
    let half = BigUint::one() << (k - 1);
    let full = BigInt::one() << k;
    let mut out = Vec::with_capacity(n);
    let mut carry = BigUint::zero();
    for i in 0..n {
        let field = bit_field(&limbs, i as u64 * k, k) + &carry;
        let (digit, next) = if field >= half {
            (BigInt::from(field) - &full, BigUint::one())
        } else {
            (BigInt::from(field), BigUint::zero())
        };
        carry = next;
        out.push(if negative { -digit } else { digit });
    }
    ZPoly::from_coeffs(out)
}

/// A large prime for the modular coprimality test (2⁶¹ − 1).
const PRIME: u64 = (1 << 61) - 1;

fn mulmod(a: u64, b: u64) -> u64 {
    ((a as u128 * b as u128) % PRIME as u128) as u64
}

fn powmod(mut a: u64, mut e: u64) -> u64 {
    let mut r = 1u64;
    while e > 0 {
        if e & 1 == 1 {
            r = mulmod(r, a);
        }
        a = mulmod(a, a);
        e >>= 1;
    }
    r
}

fn trim_mod(v: &mut Vec<u64>) {
    while v.last() == Some(&0) {
        v.pop();
    }
}

/// Whether the gcd of `a` and `b` modulo [`PRIME`] is a constant. When the prime divides
/// neither leading coefficient, the degree of the gcd modulo the prime is at least the degree
/// of the gcd over ℚ, so `true` proves the two coprime over ℚ. (`false` proves nothing.)
fn coprime_mod_prime(a: &ZPoly, b: &ZPoly) -> bool {
    let p = BigInt::from(PRIME);
    if (a.lead() % &p).is_zero() || (b.lead() % &p).is_zero() {
        return false;
    }
    let mut x = a.mod_u64(PRIME);
    let mut y = b.mod_u64(PRIME);
    trim_mod(&mut x);
    trim_mod(&mut y);
    while !y.is_empty() {
        // x mod y
        let inv = powmod(*y.last().expect("non-empty"), PRIME - 2);
        while x.len() >= y.len() {
            let f = mulmod(*x.last().expect("non-empty"), inv);
            let shift = x.len() - y.len();
            for (i, c) in y.iter().enumerate() {
                let t = mulmod(f, *c);
                let slot = &mut x[i + shift];
                *slot = (*slot + PRIME - t) % PRIME;
            }
            trim_mod(&mut x);
        }
        std::mem::swap(&mut x, &mut y);
    }
    x.len() == 1
}

/// A polynomial with rational coefficients: an integer polynomial over a positive common
/// denominator, in lowest terms.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct QPoly {
    num: ZPoly,
    den: BigInt,
}

impl QPoly {
    /// `num / den` (`den` non-zero), reduced.
    pub(crate) fn new(num: ZPoly, den: BigInt) -> Self {
        let mut p = Self { num, den };
        p.reduce();
        p
    }

    /// From rational coefficients, lowest degree first.
    pub(crate) fn from_exact(c: &[Exact]) -> Self {
        let mut den = BigInt::one();
        for x in c {
            den = den.lcm(x.denom());
        }
        let num = c
            .iter()
            .map(|x| x.numer() * (&den / x.denom()))
            .collect::<Vec<_>>();
        Self::new(ZPoly::from_coeffs(num), den)
    }

    fn reduce(&mut self) {
        if self.den.is_negative() {
            self.den = -self.den.clone();
            self.num = self.num.scale(&-BigInt::one());
        }
        if self.num.is_zero() {
            self.den = BigInt::one();
            return;
        }
        let g = self.num.content().gcd(&self.den);
        if !g.is_one() {
            self.num = self.num.div_scalar_exact(&g);
            self.den /= g;
        }
    }

    /// The integer numerator polynomial.
    pub(crate) fn numerator(&self) -> &ZPoly {
        &self.num
    }

    /// The common denominator.
    pub(crate) fn denominator(&self) -> &BigInt {
        &self.den
    }

    /// The coefficients, lowest degree first.
    pub(crate) fn coeffs(&self) -> Vec<Exact> {
        self.num
            .coeffs()
            .iter()
            .map(|c| Exact::new(c.clone(), self.den.clone()))
            .collect()
    }

    /// The coefficient of `z^i`.
    pub(crate) fn coeff(&self, i: usize) -> Exact {
        Exact::new(self.num.coeff(i), self.den.clone())
    }

    pub(crate) fn degree(&self) -> Option<usize> {
        self.num.degree()
    }

    /// The value at 1.
    pub(crate) fn at_one(&self) -> Exact {
        Exact::new(self.num.sum(), self.den.clone())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn z(c: &[i64]) -> ZPoly {
        ZPoly::from_coeffs(c.iter().map(|x| BigInt::from(*x)).collect())
    }

    /// The product by the definition cₖ = Σ aᵢ bₖ₋ᵢ.
    fn naive(a: &[i64], b: &[i64]) -> Vec<BigInt> {
        let mut out = vec![BigInt::zero(); (a.len() + b.len()).saturating_sub(1)];
        for (i, x) in a.iter().enumerate() {
            for (j, y) in b.iter().enumerate() {
                out[i + j] += BigInt::from(*x) * BigInt::from(*y);
            }
        }
        out
    }

    proptest! {
        #![proptest_config(ProptestConfig {
            cases: 64,
            failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::Direct(
                "proptest-regressions/closed_form_poly.txt",
            ))),
            ..ProptestConfig::default()
        })]

        /// Kronecker products equal the definition, with signs and across lengths.
        #[test]
        fn products_match_the_definition(
            a in prop::collection::vec(any::<i64>(), 0..40),
            b in prop::collection::vec(any::<i64>(), 0..40),
        ) {
            let p = z(&a).mul(&z(&b));
            prop_assert_eq!(p, ZPoly::from_coeffs(naive(&a, &b)));
            if !a.is_empty() && !b.is_empty() {
                prop_assert_eq!(kronecker_mul(&z(&a), &z(&b)), ZPoly::from_coeffs(naive(&a, &b)));
            }
        }

        /// gcd(f·g, f·h) is the primitive part of f when g and h are coprime; division by it
        /// is exact.
        #[test]
        fn gcd_recovers_a_common_factor(
            f in prop::collection::vec(-9i64..=9, 1..6),
            g in prop::collection::vec(-9i64..=9, 1..6),
        ) {
            let f = z(&f);
            let g = z(&g);
            prop_assume!(!f.is_zero() && !g.is_zero());
            // h = g + 1 shifted so that gcd(g, z·g + 1) = 1.
            let mut h = g.clone();
            h = ZPoly::monomial(BigInt::one(), 1).mul(&h).add(&ZPoly::one());
            let a = f.mul(&g);
            let b = f.mul(&h);
            let d = a.gcd(&b);
            // d divides f·g and f·h, and f divides d (up to a constant).
            prop_assert!(a.div_exact(&d).is_some());
            prop_assert!(b.div_exact(&d).is_some());
            prop_assert_eq!(d.degree(), f.degree());
            prop_assert!(d.scale(&f.content()).div_exact(&f).is_some() || f.primitive() == d);
        }
    }

    #[test]
    fn coprime_and_common_root() {
        // (1 − z⁴/2)·2 = 2 − z⁴ and (1 + z⁴/2)·2 = 2 + z⁴ are coprime.
        assert_eq!(z(&[2, 0, 0, 0, -1]).gcd(&z(&[2, 0, 0, 0, 1])), ZPoly::one());
        // 4 − z⁸ and z·(2 − z⁴)... share 2 − z⁴ (primitive, positive lead: z⁴ − 2).
        let g = z(&[4, 0, 0, 0, 0, 0, 0, 0, -1]).gcd(&z(&[0, 2, 0, 0, 0, -1]));
        assert_eq!(g, z(&[-2, 0, 0, 0, 1]));
    }

    #[test]
    fn evaluation_and_reduction() {
        // 1 − z⁴/2 at z = 2^(1/4)... at z = 2: 1 − 8 = −7.
        let q = QPoly::from_exact(&[
            Exact::one(),
            Exact::zero(),
            Exact::zero(),
            Exact::zero(),
            crate::scalar::ratio(-1, 2),
        ]);
        assert_eq!(q.denominator(), &BigInt::from(2));
        assert_eq!(
            q.numerator().eval(&crate::scalar::ratio(2, 1))
                / Exact::from_integer(q.denominator().clone()),
            crate::scalar::ratio(-7, 1)
        );
        assert_eq!(
            q.numerator().eval(&crate::scalar::ratio(1, 2))
                / Exact::from_integer(q.denominator().clone()),
            crate::scalar::ratio(31, 32)
        );
        assert_eq!(q.at_one(), crate::scalar::ratio(1, 2));
    }
}
