//! Certified times: exact radical sums and enclosure-backed algebraic times.
//!
//! Every expected value is derived by hand (in a comment) or computed independently in this
//! file: high-precision values use only num-bigint's integer square root of the value scaled
//! by a power of ten, exact canonical forms use a brute-force square-free reduction by trial
//! division, and the Snell vertex is checked against the unsquared Snell condition in exact
//! rational arithmetic.

use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, Zero};
use proptest::prelude::*;
use proptest::test_runner::FileFailurePersistence;
use std::cmp::Ordering;
use std::collections::{BTreeMap, HashSet};
use tprf::numerics::interval::{BigInterval, F64Interval};
use tprf::time::{CertifiedTime, CertifiedTimeReport, RadicalSum, Time, TimeError};
use tprf::Exact;

fn q(s: &str) -> Exact {
    tprf::parse_exact(s).unwrap()
}

fn int(n: &BigInt) -> Exact {
    Exact::from_integer(n.clone())
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases,
        failure_persistence: Some(Box::new(FileFailurePersistence::Direct(
            "proptest-regressions/time.txt",
        ))),
        ..ProptestConfig::default()
    }
}

// ---------------------------------------------------------------------------------------------
// Independent evaluations (no tprf code)
// ---------------------------------------------------------------------------------------------

/// `[lo, hi] ∋ Σ cᵢ·√bᵢ`, from floor square roots of `bᵢ·10^(2·digits)` (num-bigint's
/// integer square root only): each √ is bracketed by r and r + 1 in units of 10^-digits.
fn independent(terms: &[(Exact, BigInt)], digits: u32) -> (Exact, Exact) {
    let scale = BigInt::from(10u32).pow(digits);
    let mut den = BigInt::one();
    for (c, _) in terms {
        den = den.lcm(c.denom());
    }
    let (mut lo, mut hi) = (BigInt::zero(), BigInt::zero());
    for (c, b) in terms {
        let k = c.numer() * (&den / c.denom());
        let n = b * &scale * &scale;
        let r = n.sqrt();
        let r1 = if &r * &r == n { r.clone() } else { &r + 1 };
        if k.is_negative() {
            lo += &k * &r1;
            hi += &k * &r;
        } else {
            lo += &k * &r;
            hi += &k * &r1;
        }
    }
    let d = den * scale;
    (Exact::new(lo, d.clone()), Exact::new(hi, d))
}

/// The order of two values known through disjoint independent brackets, or `None`.
fn independent_order(a: &(Exact, Exact), b: &(Exact, Exact)) -> Option<Ordering> {
    if a.1 < b.0 {
        Some(Ordering::Less)
    } else if a.0 > b.1 {
        Some(Ordering::Greater)
    } else {
        None
    }
}

/// Brute-force canonical form: radicand → coefficient, square factors removed by trial
/// division (small radicands only).
fn naive_canonical(terms: &[(Exact, BigInt)]) -> BTreeMap<u64, Exact> {
    let mut m: BTreeMap<u64, Exact> = BTreeMap::new();
    for (c, b) in terms {
        let mut b: u64 = b.try_into().unwrap();
        if b == 0 {
            continue;
        }
        let mut s = 1u64;
        let mut d = 2u64;
        while d * d <= b {
            while b.is_multiple_of(d * d) {
                b /= d * d;
                s *= d;
            }
            d += 1;
        }
        *m.entry(b).or_insert_with(Exact::zero) += c * Exact::from_integer(s.into());
    }
    m.retain(|_, c| !c.is_zero());
    m
}

fn build_radical(terms: &[(Exact, BigInt)]) -> RadicalSum {
    let mut s = RadicalSum::zero();
    for (c, b) in terms {
        s = &s + &RadicalSum::scaled_sqrt(c, &int(b)).unwrap();
    }
    s
}

fn intersects(e: &BigInterval, ind: &(Exact, Exact)) -> bool {
    let (lo, hi) = e.to_exact_bounds();
    lo <= ind.1 && ind.0 <= hi
}

// ---------------------------------------------------------------------------------------------
// Structural equality
// ---------------------------------------------------------------------------------------------

#[test]
fn equal_radical_sums_written_differently_are_structurally_equal() {
    let r = |s: &str| s.parse::<RadicalSum>().unwrap();
    let pairs = [
        // √8 = √(4·2) = 2√2
        ("sqrt(8)", "2*sqrt(2)"),
        // √2 + √2 = 2√2 = √8
        ("sqrt(2)+sqrt(2)", "sqrt(8)"),
        // √12 − √3 = 2√3 − √3 = √3
        ("sqrt(12)-sqrt(3)", "sqrt(3)"),
        // √(1/2) = √2/2
        ("sqrt(1/2)", "1/2*sqrt(2)"),
        // √(p/q) = √(pq)/q: √(3/5) = √15/5
        ("sqrt(3/5)", "1/5*sqrt(15)"),
        // √50 + √18 = 5√2 + 3√2 = 8√2
        ("sqrt(50)+sqrt(18)", "8*sqrt(2)"),
        // √(9/4) = 3/2, and 1/2 + √(1/4) = 1
        ("sqrt(9/4)", "3/2"),
        ("1/2+sqrt(1/4)", "1"),
        // √72 − √32 = 6√2 − 4√2 = 2√2 = √8
        ("sqrt(72)-sqrt(32)", "sqrt(8)"),
        // √6·… written through decimals: √0.24 = √(6/25) = √6/5
        ("sqrt(0.24)", "1/5*sqrt(6)"),
    ];
    let mut set = HashSet::new();
    for (a, b) in pairs {
        assert_eq!(r(a), r(b), "{a} = {b}");
        assert_eq!(r(a).to_string(), r(b).to_string());
        set.insert(r(a));
        set.insert(r(b));
        // The same through certified times, which also hash equal.
        let (ta, tb) = (
            CertifiedTime::from_radical(r(a)),
            CertifiedTime::from_radical(r(b)),
        );
        assert_eq!(ta, tb);
        let mut h = HashSet::new();
        h.insert(ta.clone());
        assert!(h.contains(&tb));
        assert!(ta.proven_equal(&tb));
        assert_eq!(ta.compare(&tb), Some(Ordering::Equal));
    }
    // Ten pairs collapse to their distinct values: 2√2 (three pairs), √3, √15/5, 8√2, 3/2,
    // 1, √6/5, and 1/2·√2.
    assert_eq!(set.len(), 8);
    // Radical forms as text, as written in reports.
    assert_eq!(r("3/2+sqrt(5/16)").to_string(), "3/2+1/4*sqrt(5)");
    assert_eq!(r("-sqrt(7)+sqrt(20)-1").to_string(), "-1+2*sqrt(5)-sqrt(7)");
}

#[test]
fn optical_lengths_between_rational_points_are_exact() {
    let p = |x: &str, y: &str| [q(x), q(y)];
    let len = |n: &str, a: &[Exact; 2], b: &[Exact; 2]| {
        CertifiedTime::optical_length(&q(n), [&a[0], &a[1]], [&b[0], &b[1]]).unwrap()
    };
    // |(0,0) − (2,2)| = √8 = 2√2.
    assert_eq!(
        len("1", &p("0", "0"), &p("2", "2")).exact_text().unwrap(),
        "2*sqrt(2)"
    );
    // 3/2·|(1/2, 0) − (0, 1/3)| = 3/2·√(1/4 + 1/9) = 3/2·√13/6 = 1/4·√13.
    assert_eq!(
        len("3/2", &p("1/2", "0"), &p("0", "1/3"))
            .exact_text()
            .unwrap(),
        "1/4*sqrt(13)"
    );
    // An image source at (−1, 0) reflected in x = 0 towards (3, 3): |(−1,0) − (3,3)| = 5.
    assert_eq!(
        len("1", &p("-1", "0"), &p("3", "3")).as_rational(),
        Some(q("5"))
    );
    // Two symmetric mirror chains merge: the images (−1, 2) and (1, −2) seen from (0, 0).
    let a = len("1", &p("-1", "2"), &p("0", "0"));
    let b = len("1", &p("1", "-2"), &p("0", "0"));
    assert_eq!(a, b);
    assert!(a.proven_equal(&b));
}

// ---------------------------------------------------------------------------------------------
// Order and enclosures against independent evaluations
// ---------------------------------------------------------------------------------------------

fn small_terms() -> impl Strategy<Value = Vec<(Exact, BigInt)>> {
    prop::collection::vec(
        (
            (-20i64..=20),
            (1i64..=6),
            prop_oneof![Just(1u32), 2u32..60, 60u32..2000],
        ),
        1..4,
    )
    .prop_map(|v| {
        v.into_iter()
            .filter(|(n, _, _)| *n != 0)
            .map(|(n, d, b)| (Exact::new(n.into(), d.into()), BigInt::from(b)))
            .collect()
    })
}

proptest! {
    #![proptest_config(config(128))]

    /// Order agrees with an independent 10⁶⁰-scaled evaluation; equality agrees with a
    /// brute-force canonical form; enclosures contain the independent bracket.
    #[test]
    fn order_and_enclosures_agree_with_independent_evaluation(
        a in small_terms(), b in small_terms(), prec in 40u64..400,
    ) {
        let (ra, rb) = (build_radical(&a), build_radical(&b));
        let (ia, ib) = (independent(&a, 60), independent(&b, 60));
        let equal = naive_canonical(&a) == naive_canonical(&b);
        let ord = ra.compare(&rb).unwrap();
        let ta = CertifiedTime::from_radical(ra.clone());
        let tb = CertifiedTime::from_radical(rb.clone());
        prop_assert_eq!(ta.compare(&tb), Some(ord));
        prop_assert_eq!(ra == rb, equal);
        if equal {
            prop_assert_eq!(ord, Ordering::Equal);
        } else {
            // Distinct small sums differ by far more than 10⁻⁶⁰.
            let ind = independent_order(&ia, &ib);
            prop_assert!(ind.is_some(), "brackets overlap: {:?} {:?}", ia, ib);
            prop_assert_eq!(Some(ord), ind);
        }
        // Enclosures: sound (intersect the independent bracket) at every precision, and at
        // low precision wide enough to contain the whole bracket.
        let e = ra.enclosure(prec);
        prop_assert!(intersects(&e, &ia));
        let (lo, hi) = e.to_exact_bounds();
        // Width: relative to Σ|cᵢ|√bᵢ (terms may cancel), bracketed independently.
        let abs: Vec<(Exact, BigInt)> = a.iter().map(|(c, b)| (c.abs(), b.clone())).collect();
        let mag = independent(&abs, 20).1 + Exact::one();
        prop_assert!(&hi - &lo <= &mag * Exact::new(BigInt::one(), BigInt::one() << (prec - 4)));
        let wide = ta.enclosure(40).unwrap().to_exact_bounds();
        if wide.0 == wide.1 {
            // A point enclosure is the exact value (a rational sum, e.g. 2√45 − (2/3)√405 =
            // 6√5 − 6√5 = 0): it lies in the bracket, which cannot lie in it.
            prop_assert!(ia.0 <= wide.0 && wide.0 <= ia.1);
        } else {
            prop_assert!(wide.0 <= ia.0 && ia.1 <= wide.1);
        }
        // The f64 filter bounds are sound too.
        let (fl, fh) = ta.bounds();
        prop_assert!(Exact::from_float(fl).unwrap() <= ia.1 && ia.0 <= Exact::from_float(fh).unwrap());
        // to_f64 is the nearest double: compare with the bracket rounded.
        let near = ta.nearest_f64();
        let bracket_mid = (&ia.0 + &ia.1) / Exact::from_integer(2.into());
        let err = (Exact::from_float(near).unwrap() - bracket_mid).abs();
        prop_assert!(err <= &mag * q("1.2e-16"));
    }

    /// Sums that cancel are exactly zero: S − S' where S' rewrites every term cᵢ√bᵢ as
    /// (cᵢ/k)·√(k²bᵢ).
    #[test]
    fn cancelling_sums_are_zero(a in small_terms(), k in 1i64..30) {
        let s = build_radical(&a);
        let rewritten: Vec<(Exact, BigInt)> = a
            .iter()
            .map(|(c, b)| (c / Exact::from_integer(k.into()), b * k * k))
            .collect();
        let t = build_radical(&rewritten);
        prop_assert_eq!(&s, &t);
        prop_assert!((&s - &t).is_zero());
        prop_assert_eq!((&s - &t).sign().unwrap(), Ordering::Equal);
    }
}

// ---------------------------------------------------------------------------------------------
// Close pairs (differences below 10⁻³⁰)
// ---------------------------------------------------------------------------------------------

/// √(n²+1) against n + 1/(2n) and n + 1/(2n) − 1/(8n³).
///
/// By hand: (n + 1/(2n))² = n² + 1 + 1/(4n²) > n² + 1, so √(n²+1) < n + 1/(2n), with a gap
/// of about 1/(8n³). The binomial series √(1+x) = 1 + x/2 − x²/8 + x³/16 − … alternates with
/// decreasing terms for 0 < x < 1, so with x = 1/n² its partial sums alternate around it:
/// √(n²+1) > n(1 + x/2 − x²/8) = n + 1/(2n) − 1/(8n³), with a gap of about 1/(16n⁵).
fn check_sqrt_n2_plus_1(n: &BigInt) {
    let nq = int(n);
    let s = RadicalSum::sqrt(&int(&(n * n + 1))).unwrap();
    let upper = &nq + Exact::new(BigInt::one(), BigInt::from(2) * n);
    let lower = &upper - Exact::new(BigInt::one(), BigInt::from(8) * n * n * n);
    let ru = RadicalSum::from_rational(upper.clone());
    let rl = RadicalSum::from_rational(lower.clone());
    assert_eq!(s.compare(&ru).unwrap(), Ordering::Less);
    assert_eq!(s.compare(&rl).unwrap(), Ordering::Greater);
    assert_eq!(s.compare_rational(&upper).unwrap(), Ordering::Less);
    let t = CertifiedTime::from_radical(s.clone());
    assert_eq!(
        t.compare(&CertifiedTime::rational(upper.clone())),
        Some(Ordering::Less)
    );
    assert_eq!(t.compare_rational(&upper), Some(Ordering::Less));
    assert_eq!(t.compare_rational(&lower), Some(Ordering::Greater));
    // The independent evaluation confirms the gaps are below 10⁻³⁰ and the order.
    let ind = independent(&[(Exact::one(), n * n + 1)], 120);
    assert!(ind.1 < upper && ind.0 > lower);
    assert!(
        &upper - &ind.0 < q("1e-30"),
        "gap not below 1e-30 for n = {n}"
    );
}

#[test]
fn close_pairs_sqrt_n2_plus_1_by_hand() {
    for n in ["10000000000", "1000000000000000", "100000000000000000000"] {
        check_sqrt_n2_plus_1(&n.parse().unwrap());
    }
}

/// √n + √(n+3) < √(n+1) + √(n+2): squaring, 2n + 3 + 2√(n(n+3)) < 2n + 3 + 2√((n+1)(n+2))
/// since n² + 3n < n² + 3n + 2. The gap is about 1/(2m^(3/2)) with m = n + 3/2, below
/// 10⁻³⁰ for n ≥ 10²⁰.
fn check_four_roots(n: &BigInt) {
    let r = |k: i64| RadicalSum::sqrt(&int(&(n + k))).unwrap();
    let a = &r(0) + &r(3);
    let b = &r(1) + &r(2);
    assert_eq!(a.compare(&b).unwrap(), Ordering::Less);
    assert_eq!(b.compare(&a).unwrap(), Ordering::Greater);
    let (ta, tb) = (
        CertifiedTime::from_radical(a),
        CertifiedTime::from_radical(b),
    );
    assert_eq!(ta.compare(&tb), Some(Ordering::Less));
    let one = Exact::one();
    let ia = independent(&[(one.clone(), n.clone()), (one.clone(), n + 3)], 60);
    let ib = independent(&[(one.clone(), n + 1), (one, n + 2)], 60);
    assert_eq!(independent_order(&ia, &ib), Some(Ordering::Less));
    assert!(
        &ib.1 - &ia.0 < q("1e-30"),
        "gap not below 1e-30 for n = {n}"
    );
}

#[test]
fn close_pairs_four_roots_by_hand() {
    check_four_roots(&"100000000000000000000".parse().unwrap());
    check_four_roots(&"123456789012345678901234".parse().unwrap());
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn close_pairs_terminate_and_order_correctly(k in 10u64..1_000_000, e in 0u32..6) {
        let n = BigInt::from(k) * BigInt::from(10u32).pow(10 + e);
        check_sqrt_n2_plus_1(&n);
        let m = BigInt::from(k) * BigInt::from(10u32).pow(20 + e);
        check_four_roots(&m);
    }
}

#[test]
fn refinement_beyond_the_cap_is_an_error_not_a_loop() {
    // √(n²+1) − n − 1/(2n) + 1/(8n³) ≈ 1/(16n⁵) = 6.25e-52 for n = 10^10 (≈ 2^-170): a
    // 128-bit cap cannot separate it, the default cap can.
    let n = BigInt::from(10u64.pow(10));
    let s = RadicalSum::sqrt(&int(&(&n * &n + 1))).unwrap();
    let r = int(&n) + Exact::new(1.into(), BigInt::from(2) * &n)
        - Exact::new(1.into(), BigInt::from(8) * &n * &n * &n);
    let d = &s - &RadicalSum::from_rational(r);
    assert!(matches!(
        d.sign_with_cap(128),
        Err(TimeError::Undecided { bits: 128, .. })
    ));
    assert_eq!(d.sign().unwrap(), Ordering::Greater);
}

// ---------------------------------------------------------------------------------------------
// compare_rational at and near bin edges
// ---------------------------------------------------------------------------------------------

#[test]
fn compare_rational_at_and_near_edges() {
    let t = CertifiedTime::from_radical("3/2+1/4*sqrt(5)".parse().unwrap());
    // √5 truncated to 45 decimals, independently: x ≤ √5 < x + 10⁻⁴⁵.
    let (lo5, hi5) = independent(&[(Exact::one(), 5.into())], 45);
    let below = q("3/2") + &lo5 / Exact::from_integer(4.into());
    let above = q("3/2") + &hi5 / Exact::from_integer(4.into());
    assert!(&above - &below < q("1e-45"));
    assert_eq!(t.compare_rational(&below), Some(Ordering::Greater));
    assert_eq!(t.compare_rational(&above), Some(Ordering::Less));
    // Exactly on an edge: rational times, and radicals that are rational.
    let edge = q("5/2");
    assert_eq!(
        CertifiedTime::rational(edge.clone()).compare_rational(&edge),
        Some(Ordering::Equal)
    );
    let four = CertifiedTime::sqrt_rational(&q("25/4")).unwrap();
    assert_eq!(four.compare_rational(&edge), Some(Ordering::Equal));
    // Just beside it.
    assert_eq!(
        four.compare_rational(&(&edge + q("1e-80"))),
        Some(Ordering::Less)
    );
    assert_eq!(
        four.compare_rational(&(&edge - q("1e-80"))),
        Some(Ordering::Greater)
    );
    // f64 times on edges (the existing impl): 0.5 is on the edge 1/2.
    assert_eq!(0.5f64.compare_rational(&q("1/2")), Some(Ordering::Equal));
}

fn quartic() -> Vec<Exact> {
    // x⁴ − 4x² + 2: Eisenstein at 2, so irreducible over ℚ; roots ±√(2 ± √2).
    ["2", "0", "-4", "0", "1"].iter().map(|s| q(s)).collect()
}

#[test]
fn enclosure_straddling_an_edge_at_the_cap_is_undecided() {
    // β = √(2 + √2) is a root atom (degree 4). β² − √2 equals 2 exactly, but not
    // structurally, so the edge 2 can never be separated: None at any cap, never a guess.
    let beta = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
    let t = &beta.mul(&beta).unwrap() - &CertifiedTime::sqrt_rational(&q("2")).unwrap();
    assert!(!t.is_exact());
    assert_eq!(t.compare_rational_with_caps(&q("2"), 1 << 14, 256), None);
    assert_eq!(t.compare_rational(&q("2")), None);
    // Edges 10⁻²⁰ away are decided, on the correct side.
    assert_eq!(
        t.compare_rational(&q("2.00000000000000000001")),
        Some(Ordering::Less)
    );
    assert_eq!(
        t.compare_rational(&q("1.99999999999999999999")),
        Some(Ordering::Greater)
    );
    // An edge 2⁻²⁰⁰ from the root β: undecided with a 128-bit cap, decided by default.
    // β = 1.847759065022573512256366378793576573644833252…; take the 60-digit truncation
    // of the independent bracket of √(2 + √2) computed from nested integer square roots.
    let scale = BigInt::from(10u32).pow(80);
    let s2 = (BigInt::from(2) * &scale * &scale).sqrt(); // ⌊√2·10⁸⁰⌋
    let inner = (BigInt::from(2) * &scale + &s2) * &scale; // ≈ (2 + √2)·10¹⁶⁰
    let b_floor = inner.sqrt(); // ⌊√(⌊(2+√2)·10⁸⁰⌋·10⁸⁰)⌋ ≤ β·10⁸⁰
    let b_lo = Exact::new(b_floor.clone(), scale.clone()); // β − 10⁻⁷⁹ < b_lo ≤ β
    let edge = &b_lo - Exact::new(1.into(), BigInt::one() << 300u32);
    assert_eq!(beta.compare_rational(&edge), Some(Ordering::Greater));
    assert_eq!(beta.compare_rational_with_caps(&edge, 1 << 14, 128), None);
    // β against b_lo + 2·10⁻⁷⁹ (above β): Less.
    let up = &b_lo + Exact::new(2.into(), BigInt::from(10u32).pow(79));
    assert_eq!(beta.compare_rational(&up), Some(Ordering::Less));
}

// ---------------------------------------------------------------------------------------------
// Snell refraction: the Fermat vertex as a quartic root
// ---------------------------------------------------------------------------------------------

type P = Vec<Exact>;

fn pmul(a: &P, b: &P) -> P {
    let mut out = vec![Exact::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn padd(a: &P, b: &P) -> P {
    let n = a.len().max(b.len());
    (0..n)
        .map(|i| a.get(i).cloned().unwrap_or_default() + b.get(i).cloned().unwrap_or_default())
        .collect()
}

fn pscale(a: &P, k: &Exact) -> P {
    a.iter().map(|x| x * k).collect()
}

struct Snell {
    n1: Exact,
    n2: Exact,
    h1: Exact,
    h2: Exact,
    d: Exact,
}

impl Snell {
    /// Source a = (0, h1) in medium n1 above the boundary y = 0, observer b = (d, −h2) in
    /// medium n2 below; the vertex is x = (t, 0). Fermat: n1·t/|a − x| = n2·(d − t)/|x − b|;
    /// squared: n1²t²((d − t)² + h2²) − n2²(d − t)²(t² + h1²) = 0, a quartic in t.
    fn quartic(&self) -> P {
        let u: P = vec![Exact::zero(), Exact::one()]; // t
        let v: P = vec![self.d.clone(), -Exact::one()]; // d − t
        let u2 = pmul(&u, &u);
        let v2 = pmul(&v, &v);
        let left = pscale(
            &pmul(&u2, &padd(&v2, &vec![&self.h2 * &self.h2])),
            &(&self.n1 * &self.n1),
        );
        let right = pscale(
            &pmul(&v2, &padd(&u2, &vec![&self.h1 * &self.h1])),
            &(&self.n2 * &self.n2),
        );
        padd(&left, &pscale(&right, &-Exact::one()))
    }

    /// The sign of the unsquared Snell residual g(t) = n1 t/|a − x| − n2 (d − t)/|x − b| at
    /// a rational t ∈ [0, d], exactly: both terms are ≥ 0 there, so sign(g) is the sign of
    /// the difference of their squares (cleared of the positive denominators).
    fn residual_sign(&self, t: &Exact) -> Ordering {
        let dt = &self.d - t;
        let a = &self.n1 * &self.n1 * t * t * (&dt * &dt + &self.h2 * &self.h2);
        let b = &self.n2 * &self.n2 * &dt * &dt * (t * t + &self.h1 * &self.h1);
        a.cmp(&b)
    }

    fn vertex(&self) -> CertifiedTime {
        CertifiedTime::polynomial_root(&self.quartic(), &Exact::zero(), &self.d).unwrap()
    }

    /// T = n1·√(t² + h1²) + n2·√((d − t)² + h2²) as a certified time.
    fn time(&self, t: &CertifiedTime) -> CertifiedTime {
        let h1 = CertifiedTime::rational(&self.h1 * &self.h1);
        let h2 = CertifiedTime::rational(&self.h2 * &self.h2);
        let a = (&t.mul(t).unwrap() + &h1).sqrt().unwrap().scale(&self.n1);
        let dt = &CertifiedTime::rational(self.d.clone()) - t;
        let b = (&dt.mul(&dt).unwrap() + &h2)
            .sqrt()
            .unwrap()
            .scale(&self.n2);
        &a + &b
    }

    /// Independent bracket of T at a rational t (10⁻⁶⁰ integer square roots).
    fn time_at(&self, t: &Exact) -> (Exact, Exact) {
        let dt = &self.d - t;
        // Write n·√r with rational r = p/s as (n/s)·√(p·s).
        let term = |n: &Exact, r: Exact| (n / int(r.denom()), r.numer() * r.denom());
        independent(
            &[
                term(&self.n1, t * t + &self.h1 * &self.h1),
                term(&self.n2, &dt * &dt + &self.h2 * &self.h2),
            ],
            60,
        )
    }

    fn check(&self) {
        let t = self.vertex();
        // The vertex enclosure brackets the true vertex: g < 0 at its lower end and g > 0 at
        // its upper end (g is increasing on [0, d]), or the vertex is exactly rational.
        for prec in [64u64, 200, 600] {
            let (lo, hi) = t.enclosure(prec).unwrap().to_exact_bounds();
            if lo == hi {
                assert_eq!(self.residual_sign(&lo), Ordering::Equal);
            } else {
                assert_ne!(
                    self.residual_sign(&lo),
                    Ordering::Greater,
                    "g(lo) > 0 at {prec} bits"
                );
                assert_ne!(
                    self.residual_sign(&hi),
                    Ordering::Less,
                    "g(hi) < 0 at {prec} bits"
                );
                assert!(&hi - &lo < &self.d * Exact::new(1.into(), BigInt::one() << (prec - 8)));
            }
        }
        // The time's enclosure contains the true minimum T* ∈ [m − L·w, m] where m is the
        // smaller of T(lo), T(hi) (T is convex with its minimum at the vertex) and
        // |T'| ≤ L = n1 + n2.
        let time = self.time(&t);
        let (lo, hi) = t.enclosure(200).unwrap().to_exact_bounds();
        let (tl, th) = (self.time_at(&lo), self.time_at(&hi));
        let m_hi = if tl.1 < th.1 {
            tl.1.clone()
        } else {
            th.1.clone()
        };
        let m_lo = if tl.0 < th.0 {
            tl.0.clone()
        } else {
            th.0.clone()
        };
        let truth = (&m_lo - (&self.n1 + &self.n2) * (&hi - &lo), m_hi);
        let e = time.enclosure(200).unwrap();
        assert!(intersects(&e, &truth));
        let (el, eh) = e.to_exact_bounds();
        assert!(&eh - &el < q("1e-50"));
        // Fermat: any other boundary point gives a longer (exact, radical) time.
        for x0 in [q("0"), &self.d / int(&3.into()), &self.d * q("0.9")] {
            let other = {
                let a = [Exact::zero(), self.h1.clone()];
                let x = [x0.clone(), Exact::zero()];
                let b = [self.d.clone(), -self.h2.clone()];
                let p = CertifiedTime::optical_length(&self.n1, [&a[0], &a[1]], [&x[0], &x[1]])
                    .unwrap();
                let r = CertifiedTime::optical_length(&self.n2, [&x[0], &x[1]], [&b[0], &b[1]])
                    .unwrap();
                &p + &r
            };
            if self.residual_sign(&x0) != Ordering::Equal {
                assert_eq!(time.compare(&other), Some(Ordering::Less));
            }
        }
        // Serialisation keeps the exact description and reads back to the same time.
        let json = serde_json::to_string(&time).unwrap();
        let back: CertifiedTime = serde_json::from_str(&json).unwrap();
        assert_eq!(back, time);
        assert_eq!(back.compare(&time), Some(Ordering::Equal));
        let report: CertifiedTimeReport = serde_json::from_str(&json).unwrap();
        assert!(report.lo <= report.hi);
        assert_eq!(report.exact.is_some(), time.is_exact());
    }
}

#[test]
fn snell_vertex_by_hand() {
    // Air to glass, source 1 above, observer 1 below and 2 across.
    let s = Snell {
        n1: q("1"),
        n2: q("3/2"),
        h1: q("1"),
        h2: q("1"),
        d: q("2"),
    };
    let t = s.vertex();
    assert!(!t.is_exact());
    // The vertex is nearer the observer's side than the straight line's crossing (t = 1),
    // since light bends towards the normal in glass: 1 < t < 2.
    assert_eq!(t.compare_rational(&q("1")), Some(Ordering::Greater));
    s.check();
    let text = s.time(&t).report().algebraic.unwrap().text;
    assert!(text.contains("root("), "{text}");
    // Equal indices: the quartic collapses to (t·h2 − (d − t)·h1)(…), the vertex is the
    // straight-line crossing t = d·h1/(h1 + h2) = 2·1/3, exact, and so is the time:
    // 4/3·|(0,1) − (3,−2)| = 4/3·√18 = 4√2.
    let e = Snell {
        n1: q("4/3"),
        n2: q("4/3"),
        h1: q("1"),
        h2: q("2"),
        d: q("3"),
    };
    let t = e.vertex();
    assert_eq!(t.as_rational(), Some(q("1")));
    assert_eq!(e.time(&t).exact_text().as_deref(), Some("4*sqrt(2)"));
    e.check();
}

proptest! {
    #![proptest_config(config(24))]

    #[test]
    fn snell_vertices_bracket_the_true_vertex(
        n1 in prop::sample::select(vec!["1", "4/3", "3/2", "2", "1.33"]),
        n2 in prop::sample::select(vec!["1", "4/3", "3/2", "2.4"]),
        h1 in 1i64..20, h2 in 1i64..20, d in 1i64..40, den in 1i64..8,
    ) {
        let s = Snell {
            n1: q(n1),
            n2: q(n2),
            h1: Exact::new(h1.into(), den.into()),
            h2: Exact::new(h2.into(), 3.into()),
            d: Exact::new(d.into(), 2.into()),
        };
        s.check();
    }
}

#[test]
fn close_roots_of_one_polynomial_are_isolated_and_refined() {
    // (x² − 2)(x² − 2 − ε) with ε = 2⁻⁸⁰: roots √2 and √(2 + ε) in [1, 2], about
    // ε/(2√2) ≈ 2.9·10⁻²⁵ apart. Expanded: x⁴ − (4 + ε)x² + 2(2 + ε).
    let eps = Exact::new(1.into(), BigInt::one() << 80u32);
    let c = vec![
        Exact::from_integer(2.into()) * (q("2") + &eps),
        q("0"),
        -(q("4") + &eps),
        q("0"),
        q("1"),
    ];
    let roots = CertifiedTime::polynomial_roots(&c, &q("1"), &q("2")).unwrap();
    assert_eq!(roots.len(), 2);
    assert_eq!(roots[0].compare(&roots[1]), Some(Ordering::Less));
    // Independent brackets: √2, and √(2 + ε) = √((2⁸¹ + 1)·2⁸⁰)/2⁸⁰.
    let s2 = independent(&[(Exact::one(), 2.into())], 200);
    let big = (BigInt::one() << 81u32) + 1;
    let s2e = independent(&[(eps.clone(), big << 80u32)], 200);
    for (r, ind) in [(&roots[0], &s2), (&roots[1], &s2e)] {
        for bits in [100u64, 400, 2000] {
            let e = r.enclosure(bits).unwrap();
            assert!(intersects(&e, ind), "{bits} bits");
            let (lo, hi) = e.to_exact_bounds();
            assert!(&hi - &lo < Exact::new(4.into(), BigInt::one() << bits));
        }
    }
    // The root equal to √2 is not recognised structurally (its polynomial is reducible
    // but not quadratic): undecided at a small cap, and exactly ordered against √2 ± 10⁻⁶⁰.
    let sqrt2 = CertifiedTime::sqrt_rational(&q("2")).unwrap();
    assert_eq!(roots[0].compare_with_caps(&sqrt2, 1 << 14, 200), None);
    let near = sqrt2.delayed(&q("1e-60"));
    assert_eq!(roots[0].compare(&near), Some(Ordering::Less));
    assert_eq!(roots[1].compare(&near), Some(Ordering::Greater));
}

// ---------------------------------------------------------------------------------------------
// Zero detection, products, square roots
// ---------------------------------------------------------------------------------------------

#[test]
fn zero_detection_of_cancelling_expressions() {
    let r = |s: &str| CertifiedTime::from_radical(s.parse().unwrap());
    // (√2 + √3)² = 5 + 2√6, so (√2 + √3)² − 5 − 2√6 = 0.
    let a = r("sqrt(2)+sqrt(3)");
    let z = &a.mul(&a).unwrap() - &r("5+2*sqrt(6)");
    assert_eq!(z.as_rational(), Some(q("0")));
    // √(3 + 2√2) = 1 + √2 (denesting: 3² − 2²·2 = 1 = 1²).
    let z = &r("3+2*sqrt(2)").sqrt().unwrap() - &r("1+sqrt(2)");
    assert_eq!(z.as_rational(), Some(q("0")));
    // √6·√10 = √60 = 2√15.
    assert_eq!(r("sqrt(6)").mul(&r("sqrt(10)")).unwrap(), r("2*sqrt(15)"));
    // A root atom cancels with itself, also through different isolating intervals.
    let b1 = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
    let b2 = CertifiedTime::polynomial_root(&quartic(), &q("1.8"), &q("1.9")).unwrap();
    let z = &(&b1.scale(&q("3")) + &r("sqrt(7)")) - &(&b2.scale(&q("3")) + &r("sqrt(7)"));
    assert_eq!(z.as_rational(), Some(q("0")));
    // …and structurally equal times hash equal.
    let mut set = HashSet::new();
    set.insert(b1.delayed(&q("1/3")));
    assert!(set.contains(&b2.delayed(&q("1/3"))));
    // Different roots of the same polynomial do not cancel: √(2+√2) − √(2−√2) > 0.
    let c = CertifiedTime::polynomial_root(&quartic(), &q("0"), &q("1")).unwrap();
    assert_eq!((&b1 - &c).sign().unwrap(), Ordering::Greater);
}

#[test]
fn sorting_and_merging_certified_times() {
    // Sort by the cheap total order, then settle neighbours soundly.
    let r = |s: &str| CertifiedTime::from_radical(s.parse().unwrap());
    let beta = CertifiedTime::polynomial_root(&quartic(), &q("1"), &q("2")).unwrap();
    let mut v = [
        r("sqrt(8)"),
        r("2*sqrt(2)"),
        r("1+sqrt(2)"),
        beta.clone(),
        r("3/2"),
        r("sqrt(2)+sqrt(3)"),
        beta.delayed(&q("0")),
    ];
    v.sort_by(|a, b| a.sort_cmp(b));
    for w in v.windows(2) {
        let o = w[0].compare(&w[1]).unwrap();
        assert_ne!(o, Ordering::Greater);
    }
    // Values by hand: 3/2 < β ≈ 1.8478 < 2√2 ≈ 2.828 (twice) < √2 + √3 ≈ 3.146 and
    // 1 + √2 ≈ 2.414 lies between β and 2√2.
    let distinct = v.windows(2).filter(|w| !w[0].proven_equal(&w[1])).count() + 1;
    assert_eq!(distinct, 5);
}

// ---------------------------------------------------------------------------------------------
// Bad input: errors, never panics
// ---------------------------------------------------------------------------------------------

#[test]
fn bad_input_is_an_error_not_a_panic() {
    assert!(matches!(
        RadicalSum::sqrt(&q("-1")),
        Err(TimeError::NegativeRadicand { .. })
    ));
    assert!(CertifiedTime::sqrt_rational(&q("-1/2")).is_err());
    let neg = CertifiedTime::from_radical("1-sqrt(3)".parse().unwrap());
    assert!(matches!(
        neg.sqrt(),
        Err(TimeError::NegativeRadicand { .. })
    ));
    assert!(matches!(
        RadicalSum::from_rational(q("1")).div_rational(&q("0")),
        Err(TimeError::DivisionByZero { .. })
    ));
    let o = [q("0"), q("0")];
    assert!(matches!(
        RadicalSum::optical_length(&q("-1"), [&o[0], &o[1]], [&o[0], &o[1]]),
        Err(TimeError::NegativeIndex { .. })
    ));
    // Intervals.
    let one = F64Interval::point(1.0).unwrap();
    assert!(one.div(&F64Interval::new(-1.0, 1.0).unwrap()).is_err());
    assert!(F64Interval::new(f64::NAN, 1.0).is_err());
    let z = BigInterval::from_exact(&q("0"), 64);
    assert!(BigInterval::from_exact(&q("1"), 64).div(&z, 64).is_err());
    assert!(BigInterval::from_exact(&q("-1"), 64).sqrt(64).is_err());
    // Polynomials.
    assert!(matches!(
        CertifiedTime::polynomial_root(&[q("3")], &q("0"), &q("1")),
        Err(TimeError::ConstantPolynomial { .. })
    ));
    assert!(matches!(
        CertifiedTime::polynomial_root(&[], &q("0"), &q("1")),
        Err(TimeError::ConstantPolynomial { .. })
    ));
    assert!(matches!(
        CertifiedTime::polynomial_root(&quartic(), &q("2"), &q("1")),
        Err(TimeError::EmptyInterval { .. })
    ));
    assert!(matches!(
        CertifiedTime::polynomial_root(&quartic(), &q("-2"), &q("2")),
        Err(TimeError::NotIsolating { roots: 4, .. })
    ));
    assert!(matches!(
        CertifiedTime::polynomial_root(&quartic(), &q("0.8"), &q("1.8")),
        Err(TimeError::NotIsolating { roots: 0, .. })
    ));
    let mut high = vec![q("0"); 70];
    high.push(q("1"));
    assert!(matches!(
        CertifiedTime::polynomial_root(&high, &q("-1"), &q("1")),
        Err(TimeError::DegreeTooHigh { degree: 70, .. })
    ));
    // Text and reports.
    for bad in ["", "sqrt(-2)", "1+", "sqrt(2", "2*sqrt(x)", "++1"] {
        assert!(bad.parse::<RadicalSum>().is_err(), "{bad:?}");
    }
    for bad in [
        r#"{"exact": null, "lo": 0, "hi": 1}"#,
        r#"{"exact": "sqrt(2)", "lo": 2, "hi": 1}"#,
        r#"{"exact": "sqrt(2)", "lo": 1.5, "hi": 2}"#,
        r#"{"exact": "abc", "lo": 0, "hi": 1}"#,
        r#"{"exact": null, "lo": 0, "hi": 2, "algebraic": {"text": "", "expression": {"radical": "0",
            "terms": [{"coefficient": "1", "atom": {"kind": "root", "polynomial": ["-2", "0", "1"], "lo": "-2", "hi": "2"}}]}}}"#,
        r#"{"exact": null, "lo": 0, "hi": 2, "algebraic": {"text": "", "expression": {"radical": "0",
            "terms": [{"coefficient": "1", "atom": {"kind": "sqrt", "of": {"radical": "-1", "terms": []}}}]}}}"#,
        r#"[1, 2]"#,
    ] {
        assert!(serde_json::from_str::<CertifiedTime>(bad).is_err(), "{bad}");
    }
}

#[test]
fn reports_read_back_exactly() {
    let t = CertifiedTime::from_radical("3/2+1/4*sqrt(5)".parse().unwrap());
    let r = t.report();
    assert_eq!(r.exact.as_deref(), Some("3/2+1/4*sqrt(5)"));
    // The bounds are adjacent doubles around 3/2 + √5/4 (bracketed independently).
    assert!(r.lo < r.hi && r.hi == r.lo.next_up());
    let ind = independent(&[(q("3/2"), 1.into()), (q("1/4"), 5.into())], 40);
    assert!(Exact::from_float(r.lo).unwrap() <= ind.0 && ind.1 <= Exact::from_float(r.hi).unwrap());
    let json = serde_json::to_string(&t).unwrap();
    assert!(json.contains("\"exact\":\"3/2+1/4*sqrt(5)\""), "{json}");
    assert_eq!(serde_json::from_str::<CertifiedTime>(&json).unwrap(), t);
    // An algebraic time: the real root of x³ − 2, doubled and delayed by 1/2.
    let c = CertifiedTime::polynomial_root(&[q("-2"), q("0"), q("0"), q("1")], &q("1"), &q("2"))
        .unwrap()
        .scale(&q("2"))
        .delayed(&q("1/2"));
    let r = c.report();
    assert_eq!(r.exact, None);
    assert_eq!(
        r.algebraic.as_ref().unwrap().text,
        "1/2+2*root(x^3-2, [1, 2])"
    );
    // 1/2 + 2·2^(1/3): ((lo − 1/2)/2)³ ≤ 2 ≤ ((hi − 1/2)/2)³, exactly.
    let cube = |x: f64| {
        let y = (Exact::from_float(x).unwrap() - q("1/2")) / q("2");
        &y * &y * &y
    };
    assert!(cube(r.lo) <= q("2") && q("2") <= cube(r.hi));
    assert!(r.hi - r.lo < 1e-14);
    let back: CertifiedTime = serde_json::from_str(&serde_json::to_string(&c).unwrap()).unwrap();
    assert_eq!(back, c);
}
