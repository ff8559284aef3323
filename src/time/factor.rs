//! Square-free decomposition of radicands (crate-internal): trial division, Miller–Rabin,
//! Pollard–Brent rho and coprime (gcd-free) bases.
//!
//! `n = root² · free`, with `free` square-free whenever the decomposition is *certified*:
//!
//! - below 2⁶⁴ the factorisation is complete and proven (deterministic Miller–Rabin bases,
//!   Pollard–Brent rho until it splits);
//! - above 2⁶⁴, trial division by the primes below [`TRIAL_LIMIT`], then Pollard–Brent with a
//!   budget of [`RHO_BUDGET`] iterations per split below 2¹²⁷ (u128 Montgomery arithmetic)
//!   and [`RHO_BUDGET_BIG`] above (arbitrary precision), and Miller–Rabin with the first 16
//!   prime bases (deterministic below 3.3·10²⁴ ≈ 2⁸¹; above, a probable-prime test: no
//!   composite is known to pass it, but it is not a proof). A cofactor that is neither split
//!   nor (probably) prime is kept whole and the decomposition is marked uncertified.
//!
//! Soundness never depends on these claims: callers prove equality only by exact
//! cancellation and order only by separated enclosures; factoring only decides how canonical
//! the structural form is (see `radical`).

use num_bigint::BigUint;
use num_integer::Integer;
use num_traits::{One, ToPrimitive, Zero};
use std::sync::OnceLock;

/// Trial division uses the primes below this bound.
pub(crate) const TRIAL_LIMIT: u32 = 1000;
/// Pollard–Brent iterations per split attempt between 2⁶⁴ and 2¹²⁷ (u128 Montgomery).
pub(crate) const RHO_BUDGET: u64 = 1 << 10;
/// Pollard–Brent iterations per split attempt above 2¹²⁷ (arbitrary precision).
pub(crate) const RHO_BUDGET_BIG: u64 = 1 << 10;
/// Split attempts (polynomials x² + c, c = 1, 2, …) above 2⁶⁴.
pub(crate) const RHO_ATTEMPTS: u32 = 1;

fn small_primes() -> &'static [u32] {
    static PRIMES: OnceLock<Vec<u32>> = OnceLock::new();
    PRIMES.get_or_init(|| {
        let n = TRIAL_LIMIT as usize;
        let mut sieve = vec![true; n];
        let mut out = Vec::new();
        for i in 2..n {
            if sieve[i] {
                out.push(i as u32);
                let mut j = i * i;
                while j < n {
                    sieve[j] = false;
                    j += i;
                }
            }
        }
        out
    })
}

/// `n = root² · free`; `free` is square-free when `certified`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct SquareFree {
    pub root: BigUint,
    pub free: BigUint,
    pub certified: bool,
}

// ----- u64 arithmetic -----

fn mulmod(a: u64, b: u64, m: u64) -> u64 {
    ((a as u128 * b as u128) % m as u128) as u64
}

fn powmod(mut a: u64, mut e: u64, m: u64) -> u64 {
    let mut r = 1u64 % m;
    a %= m;
    while e > 0 {
        if e & 1 == 1 {
            r = mulmod(r, a, m);
        }
        a = mulmod(a, a, m);
        e >>= 1;
    }
    r
}

fn gcd_u64(mut a: u64, mut b: u64) -> u64 {
    while b != 0 {
        let t = a % b;
        a = b;
        b = t;
    }
    a
}

/// Deterministic Miller–Rabin for all `u64` (the seven bases of Jim Sinclair).
pub(crate) fn is_prime_u64(n: u64) -> bool {
    if n < 2 {
        return false;
    }
    for &p in &small_primes()[..12] {
        let p = p as u64;
        if n == p {
            return true;
        }
        if n.is_multiple_of(p) {
            return false;
        }
    }
    if n < (TRIAL_LIMIT as u64) * (TRIAL_LIMIT as u64)
        && small_primes().iter().all(|&p| !n.is_multiple_of(p as u64))
    {
        return true;
    }
    let mut d = n - 1;
    let mut s = 0;
    while d.is_multiple_of(2) {
        d /= 2;
        s += 1;
    }
    if n < 1 << 32 {
        return is_prime_u32(n, d, s);
    }
    'bases: for &a in &[2u64, 325, 9375, 28178, 450775, 9780504, 1795265022] {
        let a = a % n;
        if a == 0 {
            continue;
        }
        let mut x = powmod(a, d, n);
        if x == 1 || x == n - 1 {
            continue;
        }
        for _ in 1..s {
            x = mulmod(x, x, n);
            if x == n - 1 {
                continue 'bases;
            }
        }
        return false;
    }
    true
}

/// Miller–Rabin below 2³² in 64-bit arithmetic, bases 2, 7, 61 (deterministic below
/// 4,759,123,141); `n − 1 = d·2^s`.
fn is_prime_u32(n: u64, d: u64, s: u32) -> bool {
    let mul = |a: u64, b: u64| a * b % n;
    'bases: for &a in &[2u64, 7, 61] {
        let a = a % n;
        if a == 0 {
            continue;
        }
        let (mut x, mut base, mut e) = (1u64, a, d);
        while e > 0 {
            if e & 1 == 1 {
                x = mul(x, base);
            }
            base = mul(base, base);
            e >>= 1;
        }
        if x == 1 || x == n - 1 {
            continue;
        }
        for _ in 1..s {
            x = mul(x, x);
            if x == n - 1 {
                continue 'bases;
            }
        }
        return false;
    }
    true
}

/// A machine word that Brent's cycle search runs on.
trait Word: Copy + Ord + From<u8> {
    fn abs_diff(self, other: Self) -> Self;
}

impl Word for u64 {
    fn abs_diff(self, other: Self) -> Self {
        u64::abs_diff(self, other)
    }
}

impl Word for u128 {
    fn abs_diff(self, other: Self) -> Self {
        u128::abs_diff(self, other)
    }
}

/// Brent's cycle search of Pollard's rho for a non-trivial factor of `n`: the iteration `f`
/// from `start`, with the running product of differences kept by `mul` from `one` (both in
/// whatever representation `f` works in, e.g. Montgomery form) and split off by `gcd` in
/// batches of 64. `None` when `budget` iterations pass without a factor.
fn brent<T: Word>(
    n: T,
    start: T,
    one: T,
    budget: u64,
    f: impl Fn(T) -> T,
    mul: impl Fn(T, T) -> T,
    gcd: impl Fn(T, T) -> T,
) -> Option<T> {
    let unit = T::from(1);
    let (mut y, mut r, mut q, mut g) = (start, 1u64, one, unit);
    let mut x = y;
    let mut ys = y;
    let batch = 64u64;
    let mut iterations = 0u64;
    while g == unit {
        x = y;
        for _ in 0..r {
            y = f(y);
        }
        let mut k = 0;
        while k < r && g == unit {
            ys = y;
            for _ in 0..batch.min(r - k) {
                y = f(y);
                q = mul(q, x.abs_diff(y));
            }
            g = gcd(q, n);
            k += batch;
        }
        iterations += r;
        r *= 2;
        if iterations + r > budget && g == unit {
            return None;
        }
    }
    if g == n {
        g = unit;
        for _ in 0..(2 * r + batch) {
            ys = f(ys);
            g = gcd(x.abs_diff(ys), n);
            if g > unit {
                break;
            }
        }
    }
    (g > unit && g < n).then_some(g)
}

/// A non-trivial factor of the odd composite `n` by Pollard–Brent rho, or `None` within the
/// iteration budget.
fn rho_u64(n: u64, c: u64, budget: u64) -> Option<u64> {
    let f = |x: u64| ((x as u128 * x as u128 + c as u128) % n as u128) as u64;
    brent(n, 2 % n, 1, budget, f, |a, b| mulmod(a, b, n), gcd_u64)
}

/// The prime factors of `n` with multiplicity (complete for every `u64`; the `false` flag
/// marks a cofactor that could not be split, which does not happen in practice).
fn factor_u64(n: u64, out: &mut Vec<(u64, bool)>) {
    let mut n = n;
    for &p in small_primes() {
        let p = p as u64;
        if p * p > n {
            break;
        }
        while n.is_multiple_of(p) {
            out.push((p, true));
            n /= p;
        }
    }
    if n > 1 {
        split_u64(n, out);
    }
}

fn split_u64(n: u64, out: &mut Vec<(u64, bool)>) {
    if n == 1 {
        return;
    }
    if is_prime_u64(n) {
        out.push((n, true));
        return;
    }
    let r = n.isqrt();
    if r * r == n {
        split_u64(r, out);
        split_u64(r, out);
        return;
    }
    for c in 1..64u64 {
        if let Some(d) = rho_u64(n, c, 1 << 26) {
            split_u64(d, out);
            split_u64(n / d, out);
            return;
        }
    }
    out.push((n, false));
}

// ----- u128 arithmetic (Montgomery, odd moduli below 2^127) -----

fn mul_wide(a: u128, b: u128) -> (u128, u128) {
    let (a0, a1) = (a as u64 as u128, a >> 64);
    let (b0, b1) = (b as u64 as u128, b >> 64);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 64) + (p01 as u64 as u128) + (p10 as u64 as u128);
    let lo = (p00 as u64 as u128) | (mid << 64);
    let hi = p11 + (p01 >> 64) + (p10 >> 64) + (mid >> 64);
    (hi, lo)
}

/// Montgomery arithmetic modulo an odd `n < 2^127` with `R = 2^128`.
struct Mont {
    n: u128,
    /// −n⁻¹ mod 2^128.
    n_neg_inv: u128,
    /// R² mod n.
    r2: u128,
    /// R mod n (Montgomery one).
    one: u128,
}

impl Mont {
    fn new(n: u128) -> Mont {
        let mut inv = n; // n·n ≡ 1 mod 8 for odd n: 3 correct bits, doubling per step
        for _ in 0..7 {
            inv = inv.wrapping_mul(2u128.wrapping_sub(n.wrapping_mul(inv)));
        }
        let one = (u128::MAX % n + 1) % n;
        let mut r2 = one;
        for _ in 0..128 {
            r2 <<= 1;
            if r2 >= n {
                r2 -= n;
            }
        }
        Mont {
            n,
            n_neg_inv: inv.wrapping_neg(),
            r2,
            one,
        }
    }

    fn mul(&self, a: u128, b: u128) -> u128 {
        let (hi, lo) = mul_wide(a, b);
        let m = lo.wrapping_mul(self.n_neg_inv);
        let (mh, ml) = mul_wide(m, self.n);
        let carry = u128::from(lo.overflowing_add(ml).1);
        let t = hi + mh + carry;
        if t >= self.n {
            t - self.n
        } else {
            t
        }
    }

    fn to_mont(&self, a: u128) -> u128 {
        self.mul(a % self.n, self.r2)
    }

    fn pow(&self, a: u128, mut e: u128) -> u128 {
        let mut r = self.one;
        let mut a = a;
        while e > 0 {
            if e & 1 == 1 {
                r = self.mul(r, a);
            }
            a = self.mul(a, a);
            e >>= 1;
        }
        r
    }
}

/// Binary gcd (no 128-bit divisions).
fn gcd_u128(mut a: u128, mut b: u128) -> u128 {
    if a == 0 {
        return b;
    }
    if b == 0 {
        return a;
    }
    let shift = (a | b).trailing_zeros();
    a >>= a.trailing_zeros();
    loop {
        b >>= b.trailing_zeros();
        if a > b {
            std::mem::swap(&mut a, &mut b);
        }
        b -= a;
        if b == 0 {
            return a << shift;
        }
    }
}

/// Miller–Rabin below 2^127 with the first 16 prime bases (deterministic below 3.3·10²⁴
/// ≈ 2^81, where the first 13 suffice; a probable-prime test above).
fn is_probable_prime_u128(n: u128) -> bool {
    if let Ok(v) = u64::try_from(n) {
        return is_prime_u64(v);
    }
    if small_primes().iter().any(|&p| n.is_multiple_of(p as u128)) {
        return false;
    }
    let m = Mont::new(n);
    let mut d = n - 1;
    let mut s = 0;
    while d.is_multiple_of(2) {
        d /= 2;
        s += 1;
    }
    let minus_one = n - m.one;
    'bases: for &a in &small_primes()[..16] {
        let mut x = m.pow(m.to_mont(a as u128), d);
        if x == m.one || x == minus_one {
            continue;
        }
        for _ in 1..s {
            x = m.mul(x, x);
            if x == minus_one {
                continue 'bases;
            }
        }
        return false;
    }
    true
}

/// Pollard–Brent rho in Montgomery form below 2^127 (odd composite `n`).
fn rho_u128(n: u128, c: u128, budget: u64) -> Option<u128> {
    if n.is_multiple_of(2) {
        return Some(2);
    }
    let m = Mont::new(n);
    let c = m.to_mont(c);
    let f = |x: u128| {
        let y = m.mul(x, x) + c;
        if y >= n {
            y - n
        } else {
            y
        }
    };
    brent(
        n,
        m.to_mont(2),
        m.one,
        budget,
        f,
        |a, b| m.mul(a, b),
        gcd_u128,
    )
}

fn split_u128(n: u128, out: &mut Vec<(BigUint, bool)>) {
    if n == 1 {
        return;
    }
    if let Ok(v) = u64::try_from(n) {
        let mut pieces = Vec::new();
        split_u64(v, &mut pieces);
        out.extend(pieces.into_iter().map(|(p, ok)| (BigUint::from(p), ok)));
        return;
    }
    if is_probable_prime_u128(n) {
        out.push((BigUint::from(n), true));
        return;
    }
    let r = n.isqrt();
    if r * r == n {
        split_u128(r, out);
        split_u128(r, out);
        return;
    }
    for c in 1..=RHO_ATTEMPTS as u128 {
        if let Some(d) = rho_u128(n, c, RHO_BUDGET) {
            split_u128(d, out);
            split_u128(n / d, out);
            return;
        }
    }
    out.push((BigUint::from(n), false));
}

// ----- big arithmetic -----

fn is_probable_prime_big(n: &BigUint) -> bool {
    if let Some(v) = n.to_u64() {
        return is_prime_u64(v);
    }
    for &p in small_primes() {
        if (n % p).is_zero() {
            return false;
        }
    }
    let one = BigUint::one();
    let nm1 = n - &one;
    let s = nm1.trailing_zeros().unwrap_or(0);
    let d = &nm1 >> s;
    'bases: for &a in &small_primes()[..16] {
        let mut x = BigUint::from(a).modpow(&d, n);
        if x == one || x == nm1 {
            continue;
        }
        for _ in 1..s {
            x = (&x * &x) % n;
            if x == nm1 {
                continue 'bases;
            }
        }
        return false;
    }
    true
}

fn abs_diff(a: &BigUint, b: &BigUint) -> BigUint {
    if a >= b {
        a - b
    } else {
        b - a
    }
}

fn rho_big(n: &BigUint, c: u32, budget: u64) -> Option<BigUint> {
    let c = BigUint::from(c);
    let f = |x: &BigUint| (x * x + &c) % n;
    let one = BigUint::one();
    let mut y = BigUint::from(2u32);
    let mut x = y.clone();
    let mut ys = y.clone();
    let mut q = one.clone();
    let mut g = one.clone();
    let (mut r, batch, mut iterations) = (1u64, 64u64, 0u64);
    while g == one {
        x = y.clone();
        for _ in 0..r {
            y = f(&y);
        }
        let mut k = 0;
        while k < r && g == one {
            ys = y.clone();
            for _ in 0..batch.min(r - k) {
                y = f(&y);
                q = (&q * abs_diff(&x, &y)) % n;
            }
            g = q.gcd(n);
            k += batch;
        }
        iterations += r;
        r *= 2;
        if iterations + r > budget && g == one {
            return None;
        }
    }
    if &g == n {
        g = one.clone();
        for _ in 0..(2 * r + batch) {
            ys = f(&ys);
            g = abs_diff(&x, &ys).gcd(n);
            if g > one {
                break;
            }
        }
    }
    (g > one && &g < n).then_some(g)
}

fn split_big(n: BigUint, out: &mut Vec<(BigUint, bool)>) {
    if n.is_one() {
        return;
    }
    if let Some(v) = n.to_u128().filter(|v| *v < 1u128 << 127) {
        split_u128(v, out);
        return;
    }
    if is_probable_prime_big(&n) {
        out.push((n, true));
        return;
    }
    let r = n.sqrt();
    if &r * &r == n {
        split_big(r.clone(), out);
        split_big(r, out);
        return;
    }
    for c in 1..=RHO_ATTEMPTS {
        if let Some(d) = rho_big(&n, c, RHO_BUDGET_BIG) {
            let rest = &n / &d;
            split_big(d, out);
            split_big(rest, out);
            return;
        }
    }
    out.push((n, false));
}

/// The pieces of `n > 0` (primes, flagged `true`, and unsplit cofactors, flagged `false`),
/// with multiplicity; their product is `n`.
fn pieces(n: &BigUint) -> Vec<(BigUint, bool)> {
    let mut out = Vec::new();
    if let Some(v) = n.to_u64() {
        let mut p = Vec::new();
        factor_u64(v, &mut p);
        out.extend(p.into_iter().map(|(p, ok)| (BigUint::from(p), ok)));
        return out;
    }
    if let Some(mut v) = n.to_u128() {
        for &p in small_primes() {
            let p = p as u128;
            while v % p == 0 {
                out.push((BigUint::from(p), true));
                v /= p;
            }
        }
        split_big(BigUint::from(v), &mut out);
        return out;
    }
    let mut m = n.clone();
    for &p in small_primes() {
        while (&m % p).is_zero() {
            out.push((BigUint::from(p), true));
            m /= p;
        }
    }
    split_big(m, &mut out);
    out
}

/// `n = root² · free` (`n = 0` gives root 0, free 1).
pub(crate) fn square_free(n: &BigUint) -> SquareFree {
    if n.is_zero() {
        return SquareFree {
            root: BigUint::zero(),
            free: BigUint::one(),
            certified: true,
        };
    }
    let pieces = pieces(n);
    if pieces.iter().all(|(_, ok)| *ok) {
        return square_free_of_primes(pieces.into_iter().map(|(p, _)| p).collect());
    }
    // Some cofactor resisted. Common case: one unsplit cofactor that no prime piece divides
    // (then it is coprime with them all and its exponent is 1).
    let unsplit: Vec<&BigUint> = pieces
        .iter()
        .filter(|(_, ok)| !*ok)
        .map(|(p, _)| p)
        .collect();
    if unsplit.len() == 1
        && pieces
            .iter()
            .filter(|(_, ok)| *ok)
            .all(|(p, _)| !(unsplit[0] % p).is_zero())
    {
        let c = unsplit[0].clone();
        let primes: Vec<BigUint> = pieces
            .into_iter()
            .filter(|(_, ok)| *ok)
            .map(|(p, _)| p)
            .collect();
        let mut sf = square_free_of_primes(primes);
        sf.free *= c;
        sf.certified = false;
        return sf;
    }
    // Otherwise decompose over a coprime basis of the pieces.
    let values: Vec<BigUint> = pieces.iter().map(|(p, _)| p.clone()).collect();
    let primes: Vec<&BigUint> = pieces
        .iter()
        .filter(|(_, ok)| *ok)
        .map(|(p, _)| p)
        .collect();
    let (basis, exps) = decompose_over_basis(&values);
    let (mut root, mut free, mut certified) = (BigUint::one(), BigUint::one(), true);
    for (g, e) in basis.iter().zip(total_exponents(&exps, basis.len())) {
        root *= g.pow(e / 2);
        if e % 2 == 1 {
            free *= g;
            if !primes.contains(&g) {
                certified = false;
            }
        }
    }
    SquareFree {
        root,
        free,
        certified,
    }
}

/// The decomposition of a product of primes (with multiplicity).
fn square_free_of_primes(mut primes: Vec<BigUint>) -> SquareFree {
    primes.sort();
    let (mut root, mut free) = (BigUint::one(), BigUint::one());
    let mut i = 0;
    while i < primes.len() {
        let mut j = i;
        while j < primes.len() && primes[j] == primes[i] {
            j += 1;
        }
        let e = (j - i) as u32;
        root *= primes[i].pow(e / 2);
        if e % 2 == 1 {
            free *= &primes[i];
        }
        i = j;
    }
    SquareFree {
        root,
        free,
        certified: true,
    }
}

fn total_exponents(exps: &[Vec<(usize, u32)>], n: usize) -> Vec<u32> {
    let mut tot = vec![0u32; n];
    for row in exps {
        for &(j, e) in row {
            tot[j] += e;
        }
    }
    tot
}

/// A pairwise coprime basis of integers `> 1` such that every input `> 0` is a product of
/// powers of basis elements (factor refinement).
pub(crate) fn coprime_basis(values: &[BigUint]) -> Vec<BigUint> {
    let one = BigUint::one();
    let mut basis: Vec<BigUint> = Vec::new();
    let mut stack: Vec<BigUint> = values.iter().filter(|v| **v > one).cloned().collect();
    while let Some(x) = stack.pop() {
        if x <= one {
            continue;
        }
        let mut split = None;
        for (i, b) in basis.iter().enumerate() {
            let g = b.gcd(&x);
            if g != one {
                split = Some((i, g));
                break;
            }
        }
        match split {
            None => basis.push(x),
            Some((i, g)) => {
                let b = basis.swap_remove(i);
                stack.push(&b / &g);
                stack.push(&x / &g);
                stack.push(g);
            }
        }
    }
    basis.sort();
    basis
}

/// The coprime basis of `values` with no perfect squares in it, and each value's exponents
/// over it (`(basis index, exponent)` pairs).
pub(crate) fn decompose_over_basis(values: &[BigUint]) -> (Vec<BigUint>, Vec<Vec<(usize, u32)>>) {
    let mut basis = coprime_basis(values);
    // Replace perfect squares g = h² by h (h stays coprime with the rest).
    for g in basis.iter_mut() {
        loop {
            let r = g.sqrt();
            if &r * &r == *g && r > BigUint::one() {
                *g = r;
            } else {
                break;
            }
        }
    }
    basis.sort();
    basis.dedup();
    let exps = values
        .iter()
        .map(|v| {
            let mut v = v.clone();
            let mut row = Vec::new();
            for (j, g) in basis.iter().enumerate() {
                let mut e = 0u32;
                loop {
                    let (q, r) = v.div_rem(g);
                    if r.is_zero() {
                        v = q;
                        e += 1;
                    } else {
                        break;
                    }
                }
                if e > 0 {
                    row.push((j, e));
                }
            }
            row
        })
        .collect();
    (basis, exps)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sf(n: u128) -> (u128, u128, bool) {
        let s = square_free(&BigUint::from(n));
        (
            s.root.to_u128().unwrap(),
            s.free.to_u128().unwrap(),
            s.certified,
        )
    }

    #[test]
    fn small_cases_by_hand() {
        assert_eq!(sf(1), (1, 1, true));
        assert_eq!(sf(8), (2, 2, true)); // 8 = 2²·2
        assert_eq!(sf(12), (2, 3, true)); // 12 = 2²·3
        assert_eq!(sf(72), (6, 2, true)); // 72 = 6²·2
        assert_eq!(sf(997 * 997 * 3), (997, 3, true));
        assert_eq!(sf(30), (1, 30, true));
    }

    #[test]
    fn large_semiprime_squares_below_2_64() {
        // p = 4294967291 (largest prime below 2^32), q = 4294967279 (prime): p·q and p² are
        // below 2^64 and decompose completely.
        let (p, q) = (4294967291u128, 4294967279u128);
        assert_eq!(sf(p * q), (1, p * q, true));
        assert_eq!(sf(p * p), (p, 1, true));
        assert_eq!(sf(p * p * 36), (6 * p, 1, true));
        // p²·q ≈ 2^96 needs rho to find a 32-bit factor (≈ 2^16 iterations), beyond the
        // budget: kept whole and uncertified, still with root²·free = n.
        let (root, free, cert) = sf(p * p * q);
        assert_eq!(root * root * free, p * p * q);
        if cert {
            assert_eq!((root, free), (p, q));
        } else {
            assert_eq!((root, free), (1, p * p * q));
        }
        // A perfect square of an unsplit number is still seen: (p·q)² = (pq)²·1.
        assert_eq!(sf(p * q * p * q), (p * q, 1, true));
    }

    #[test]
    fn miller_rabin_against_trial_division() {
        for n in 0u64..20_000 {
            let trial = n >= 2 && (2..).take_while(|d| d * d <= n).all(|d| n % d != 0);
            assert_eq!(is_prime_u64(n), trial, "{n}");
        }
        // Strong pseudoprimes to small bases are rejected (3215031751 = 151·751·28351 is a
        // strong pseudoprime to bases 2, 3, 5, 7).
        assert!(!is_prime_u64(3215031751));
        assert!(is_prime_u64(18446744073709551557)); // largest prime below 2^64
    }

    #[test]
    fn u128_montgomery_path() {
        // Mersenne primes 2^89 − 1 and 2^107 − 1; their product with a 20-bit prime is split
        // by rho (the small factor needs about 2^10 iterations).
        let m89 = (1u128 << 89) - 1;
        let m107 = (1u128 << 107) - 1;
        assert!(is_probable_prime_u128(m89));
        assert!(is_probable_prime_u128(m107));
        assert!(!is_probable_prime_u128(m89 * 3));
        let p = (1u64 << 20..).find(|&x| is_prime_u64(x)).unwrap() as u128;
        assert_eq!(sf(p * m89), (1, p * m89, true));
        let m61 = (1u128 << 61) - 1; // prime
        assert_eq!(sf(p * p * m61), (p, m61, true)); // ≈ 2^101: the u128 path
                                                     // p·q with p, q ≈ 2^50 (beyond the rho budget): kept whole, uncertified.
        let a = (1u64 << 50..).find(|&x| is_prime_u64(x)).unwrap() as u128;
        let b = ((1u64 << 50) + 1000..).find(|&x| is_prime_u64(x)).unwrap() as u128;
        let (root, free, cert) = sf(a * b);
        assert_eq!(root * root * free, a * b);
        if !cert {
            assert_eq!((root, free), (1, a * b));
        }
    }

    proptest::proptest! {
        #[test]
        fn montgomery_multiplication_matches_biguint(
            n in (1u128 << 64)..(1u128 << 127), a in proptest::num::u128::ANY, b in proptest::num::u128::ANY,
        ) {
            let n = n | 1;
            let (a, b) = (a % n, b % n);
            let m = Mont::new(n);
            let prod = m.mul(m.mul(m.to_mont(a), m.to_mont(b)), 1); // out of Montgomery form
            let expect = (BigUint::from(a) * BigUint::from(b)) % BigUint::from(n);
            proptest::prop_assert_eq!(BigUint::from(prod), expect);
        }
    }

    #[test]
    fn coprime_basis_refines() {
        let v: Vec<BigUint> = [12u32, 18, 35].iter().map(|&x| BigUint::from(x)).collect();
        let b = coprime_basis(&v);
        // 12 = 2²·3, 18 = 2·3², 35 = 5·7 → {2, 3, 35}
        let b: Vec<u32> = b.iter().map(|x| x.to_u32().unwrap()).collect();
        assert_eq!(b, vec![2, 3, 35]);
        let (basis, exps) = decompose_over_basis(&v);
        assert_eq!(basis.len(), 3);
        assert_eq!(exps[0], vec![(0, 2), (1, 1)]);
        assert_eq!(exps[1], vec![(0, 1), (1, 2)]);
        assert_eq!(exps[2], vec![(2, 1)]);
    }
}
