//! Unit tests and proptests of the interval types.

use super::*;
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;

fn ex(x: f64) -> Exact {
    Exact::from_float(x).unwrap()
}

fn q(s: &str) -> Exact {
    crate::parse_exact(s).unwrap()
}

#[test]
fn directed_rational_conversion_brackets_and_is_adjacent() {
    // 1/3, 2/3, 1/10 are not dyadic, so Down and Up are adjacent doubles around them.
    for s in ["1/3", "2/3", "1/10", "-1/10", "7/3", "1e-310", "-3e-320"] {
        let x = q(s);
        let lo = rational_to_f64(&x, Rounding::Down);
        let hi = rational_to_f64(&x, Rounding::Up);
        assert!(ex(lo) < x && x < ex(hi), "{s}");
        assert_eq!(hi, lo.next_up(), "{s}");
        let n = rational_to_f64(&x, Rounding::Nearest);
        assert!(n == lo || n == hi);
        // Nearest: the other candidate is not closer.
        let (dn, do_) = if n == lo {
            (&x - ex(lo), ex(hi) - &x)
        } else {
            (ex(hi) - &x, &x - ex(lo))
        };
        assert!(dn <= do_, "{s}");
    }
    // Dyadic values convert exactly in every mode.
    for s in ["1/2", "-3/4", "1024", "0"] {
        let x = q(s);
        for r in [Rounding::Down, Rounding::Up, Rounding::Nearest] {
            assert_eq!(ex(rational_to_f64(&x, r)), x);
        }
    }
    // Overflow: 2^1100.
    let big = Exact::from_integer(BigInt::one() << 1100u32);
    assert_eq!(rational_to_f64(&big, Rounding::Down), f64::MAX);
    assert_eq!(rational_to_f64(&big, Rounding::Up), f64::INFINITY);
    assert_eq!(rational_to_f64(&-big, Rounding::Up), f64::MIN);
    // Below the smallest subnormal: 2^-1100 rounds down to 0, up to 2^-1074.
    let tiny = Exact::new(BigInt::one(), BigInt::one() << 1100u32);
    assert_eq!(rational_to_f64(&tiny, Rounding::Down), 0.0);
    assert_eq!(rational_to_f64(&tiny, Rounding::Up), f64::from_bits(1));
    assert_eq!(rational_to_f64(&tiny, Rounding::Nearest), 0.0);
}

#[test]
fn nearest_ties_go_to_even() {
    // 2^53 + 1 is halfway between 2^53 and 2^53 + 2: the even mantissa is 2^53.
    let x = Exact::from_integer(BigInt::from((1u64 << 53) + 1));
    assert_eq!(rational_to_f64(&x, Rounding::Nearest), 9007199254740992.0);
    // 2^53 + 3 is halfway between 2^53 + 2 and 2^53 + 4: the even one is 2^53 + 4.
    let x = Exact::from_integer(BigInt::from((1u64 << 53) + 3));
    assert_eq!(rational_to_f64(&x, Rounding::Nearest), 9007199254740996.0);
}

#[test]
fn f64_errors_not_panics() {
    assert!(F64Interval::new(f64::NAN, 0.0).is_err());
    assert!(F64Interval::new(1.0, 0.0).is_err());
    assert!(F64Interval::point(f64::NEG_INFINITY).is_err());
    let z = F64Interval::new(-1.0, 0.0).unwrap();
    assert!(F64Interval::point(1.0).unwrap().div(&z).is_err());
    assert!(F64Interval::new(-2.0, -1.0).unwrap().sqrt().is_err());
    // Overflow gives an infinite bound, never NaN.
    let m = F64Interval::point(f64::MAX).unwrap();
    let s = m + m;
    assert_eq!(s.hi(), f64::INFINITY);
    assert!(s.lo() <= f64::MAX);
    let p = (m * m) - (m * m);
    assert!(!p.lo().is_nan() && !p.hi().is_nan());
}

#[test]
fn big_errors_not_panics() {
    let z = BigInterval::from_integer(&BigInt::zero(), 8);
    let one = BigInterval::from_integer(&BigInt::one(), 8);
    assert!(one.div(&z, 8).is_err());
    assert!(one.neg().sqrt(8).is_err());
    // Straddling zero: the square root of the non-negative part.
    let s = one.neg().hull(&one).sqrt(8).unwrap();
    assert!(s.lo().is_zero());
    assert_eq!(s.hi().to_exact(), q("1"));
}

#[test]
fn add_with_huge_exponent_gap_is_bounded_and_sound() {
    // 1 + 2^-100000 at 64 bits: the tiny addend only moves the upper bound one ulp.
    let one = BigInterval::point(Dyadic::from_integer(&BigInt::one()));
    let tiny = BigInterval::point(Dyadic::new(BigInt::one(), -100_000));
    let s = one.add(&tiny, 64);
    assert_eq!(s.lo().to_exact(), q("1"));
    assert!(s.hi().to_exact() > q("1"));
    assert!(s.width().to_exact() < q("1e-18"));
    let d = one.sub(&tiny, 64);
    assert!(d.lo().to_exact() < q("1"));
    assert_eq!(d.hi().to_exact(), q("1"));
}

fn finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        -1e6f64..1e6,
        -1e-6f64..1e-6,
        (-1e300f64..1e300),
        Just(0.0),
        Just(1.0),
        Just(-0.5)
    ]
}

fn f64_interval() -> impl Strategy<Value = (f64, f64)> {
    (finite(), finite()).prop_map(|(a, b)| if a <= b { (a, b) } else { (b, a) })
}

fn contains(i: &F64Interval, x: &Exact) -> bool {
    i.contains_exact(x)
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 400,
        failure_persistence: Some(Box::new(
            proptest::test_runner::FileFailurePersistence::Direct(
                "proptest-regressions/numerics_interval.txt",
            ),
        )),
        ..ProptestConfig::default()
    })]

    /// The exact result of each operation on the interval endpoints (computed in exact
    /// rationals) lies in the f64 result.
    #[test]
    fn f64_ops_enclose_exact_results(a in f64_interval(), b in f64_interval()) {
        let ia = F64Interval::new(a.0, a.1).unwrap();
        let ib = F64Interval::new(b.0, b.1).unwrap();
        let (ea, eb) = ([ex(a.0), ex(a.1)], [ex(b.0), ex(b.1)]);
        for x in &ea {
            for y in &eb {
                prop_assert!(contains(&(ia + ib), &(x + y)));
                prop_assert!(contains(&(ia - ib), &(x - y)));
                prop_assert!(contains(&(ia * ib), &(x * y)));
                if let Ok(d) = ia.div(&ib) {
                    prop_assert!(contains(&d, &(x / y)));
                }
            }
            prop_assert!(contains(&ia.square(), &(x * x)));
            if let Ok(r) = ia.sqrt() {
                if !x.is_negative() {
                    // lo² ≤ x ≤ hi², exactly.
                    let (l, h) = (ex(r.lo()), ex(r.hi()));
                    prop_assert!(&l * &l <= *x);
                    prop_assert!(r.hi().is_infinite() || *x <= &h * &h);
                }
            }
        }
    }

    /// Big intervals: sums, products, quotients and roots of rationals at a random
    /// precision contain the exact value; square roots are checked by squaring.
    #[test]
    fn big_ops_enclose_exact_results(
        an in -10_000i64..10_000, ad in 1i64..1000,
        bn in -10_000i64..10_000, bd in 1i64..1000,
        prec in 8u64..300,
    ) {
        let x = Exact::new(an.into(), ad.into());
        let y = Exact::new(bn.into(), bd.into());
        let ix = BigInterval::from_exact(&x, prec);
        let iy = BigInterval::from_exact(&y, prec);
        prop_assert!(ix.contains_exact(&x));
        prop_assert!(ix.add(&iy, prec).contains_exact(&(&x + &y)));
        prop_assert!(ix.sub(&iy, prec).contains_exact(&(&x - &y)));
        prop_assert!(ix.mul(&iy, prec).contains_exact(&(&x * &y)));
        prop_assert!(ix.square(prec).contains_exact(&(&x * &x)));
        prop_assert!(ix.mul_exact(&y, prec).contains_exact(&(&x * &y)));
        if !y.is_zero() {
            if let Ok(d) = ix.div(&iy, prec) {
                prop_assert!(d.contains_exact(&(&x / &y)));
            }
        }
        if !x.is_negative() {
            let r = ix.sqrt(prec).unwrap();
            let (l, h) = r.to_exact_bounds();
            prop_assert!(&l * &l <= x && x <= &h * &h);
            // Width: relative 2^-(prec-3) of the value (or absolute near 0).
            let w = r.width().to_exact();
            let bound = (&h + Exact::one()) * Exact::new(BigInt::one(), BigInt::one() << (prec - 3));
            prop_assert!(w <= bound, "width {} > {}", w, bound);
        }
        // f64 bounds of the big enclosure are outward.
        let (fl, fh) = ix.to_f64_bounds();
        prop_assert!(ex(fl) <= x && x <= ex(fh));
    }

    /// Dyadic ordering agrees with exact rational ordering.
    #[test]
    fn dyadic_order_is_exact(am in -1000i64..1000, ae in -80i64..80, bm in -1000i64..1000, be in -80i64..80) {
        let a = Dyadic::new(am.into(), ae);
        let b = Dyadic::new(bm.into(), be);
        prop_assert_eq!(a.cmp(&b), a.to_exact().cmp(&b.to_exact()));
    }

    /// Directed conversion brackets and Nearest is one of the brackets, for rationals
    /// across the whole exponent range.
    #[test]
    fn rational_to_f64_is_correct(n in 1u64..u64::MAX, d in 1u64..u64::MAX, shift in -1200i32..1100, neg in any::<bool>()) {
        let mut x = Exact::new(n.into(), d.into());
        x = if shift >= 0 { x * Exact::from_integer(BigInt::one() << shift as u32) }
            else { x / Exact::from_integer(BigInt::one() << (-shift) as u32) };
        if neg { x = -x; }
        let lo = rational_to_f64(&x, Rounding::Down);
        let hi = rational_to_f64(&x, Rounding::Up);
        let near = rational_to_f64(&x, Rounding::Nearest);
        prop_assert!(lo <= hi);
        if lo.is_finite() { prop_assert!(ex(lo) <= x); }
        if hi.is_finite() { prop_assert!(x <= ex(hi)); }
        prop_assert!(near == lo || near == hi);
        if lo.is_finite() && hi.is_finite() && lo != hi {
            prop_assert_eq!(hi, lo.next_up());
        }
    }
}
