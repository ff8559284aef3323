//! Certified times: construction, comparison and refinement, with timings.
//!
//! Run with `cargo run --release --example certified_time` (add `-- --quick` for a short run).
//!
//! Prints, with measured wall times (single thread):
//! - exact mirror-chain times and their radical forms;
//! - the order of close pairs (differences below 10⁻³⁰) and the cost of deciding it;
//! - a Snell refraction time (a quartic root inside square roots), refined on demand;
//! - the cost of building 10⁵ mirror-chain times `|image − observer|` for small-denominator
//!   rational scenes and for 16-digit decimal coordinates, and of sorting and merging them.

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::cmp::Ordering;
use std::io::Write;
use std::time::Instant;
use tprf::time::{CertifiedTime, RadicalSum, Time};
use tprf::{parse_exact, Exact};

type Result<T> = std::result::Result<T, Box<dyn std::error::Error>>;

fn q(s: &str) -> Result<Exact> {
    Ok(parse_exact(s)?)
}

/// Times `f` over 5 batches of `n` calls; returns the best batch's seconds per call (the
/// machine is shared, so the minimum is the least disturbed figure) and the last result.
fn per_call<T>(n: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut best = f64::INFINITY;
    let mut last = f();
    for _ in 0..5 {
        let start = Instant::now();
        for _ in 0..n {
            last = f();
        }
        best = best.min(start.elapsed().as_secs_f64() / n as f64);
    }
    (best, last)
}

/// The best of 5 runs of a one-shot computation (each run builds its inputs afresh through
/// `f`, so caches do not carry over).
fn best_of_5<T>(mut f: impl FnMut() -> Result<(f64, T)>) -> Result<(f64, T)> {
    let (mut best, mut last) = f()?;
    for _ in 1..5 {
        let (t, v) = f()?;
        if t < best {
            best = t;
        }
        last = v;
    }
    Ok((best, last))
}

fn main() -> Result<()> {
    let quick = std::env::args().any(|a| a == "--quick");
    let out = std::io::stdout();
    let mut o = out.lock();

    // --- Construction: exact mirror-chain times.
    writeln!(o, "== exact times")?;
    let pts = |s: [&str; 2]| -> Result<[Exact; 2]> { Ok([q(s[0])?, q(s[1])?]) };
    let image = pts(["-1", "2"])?;
    let observer = pts(["3/2", "1/3"])?;
    let t = CertifiedTime::optical_length(
        &q("4/3")?,
        [&image[0], &image[1]],
        [&observer[0], &observer[1]],
    )?;
    writeln!(
        o,
        "4/3·|(-1,2) − (3/2,1/3)| = {}   ≈ {}",
        t,
        t.nearest_f64()
    )?;
    let a: RadicalSum = "sqrt(8)".parse()?;
    let b: RadicalSum = "sqrt(2)+sqrt(2)".parse()?;
    writeln!(
        o,
        "sqrt(8) and sqrt(2)+sqrt(2) are both {a}; equal: {}",
        a == b
    )?;
    writeln!(
        o,
        "report: {}",
        serde_json::to_string(&t.delayed(&q("1/2")?))?
    )?;

    // --- Close pairs.
    writeln!(o, "\n== close pairs (differences below 1e-30)")?;
    let n: num_bigint::BigInt = "100000000000000000000".parse()?;
    let r = |k: i64| RadicalSum::sqrt(&Exact::from_integer(&n + k));
    let left = CertifiedTime::from_radical(&r(0)? + &r(3)?);
    let right = CertifiedTime::from_radical(&r(1)? + &r(2)?);
    let reps = if quick { 20 } else { 2000 };
    let (secs, ord) = per_call(reps, || left.compare(&right));
    writeln!(
        o,
        "sqrt(n)+sqrt(n+3) vs sqrt(n+1)+sqrt(n+2), n = 1e20 (gap ≈ 5e-31): {:?}, {:.1} µs per compare",
        ord,
        secs * 1e6
    )?;
    let m: num_bigint::BigInt = "10000000000".parse()?;
    let s = CertifiedTime::sqrt_rational(&Exact::from_integer(&m * &m + 1))?;
    let u = CertifiedTime::rational(Exact::from_integer(m.clone()) + Exact::new(1.into(), 2 * &m));
    let (secs, ord) = per_call(reps, || s.compare(&u));
    writeln!(
        o,
        "sqrt(n²+1) vs n + 1/(2n), n = 1e10 (gap ≈ 1.25e-31): {:?}, {:.1} µs per compare",
        ord,
        secs * 1e6
    )?;
    let far = CertifiedTime::sqrt_rational(&q("3")?)?;
    let (secs, ord) = per_call(reps * 10, || left.compare(&far));
    writeln!(
        o,
        "a pair the f64 filter separates: {:?}, {:.3} µs per compare",
        ord,
        secs * 1e6
    )?;

    // --- Refinement: a Snell time.
    writeln!(o, "\n== Snell refraction (air → glass n = 3/2)")?;
    // Source (0, 1) above y = 0, observer (2, −1) below; vertex (t, 0) solves
    // t²((2 − t)² + 1) − 9/4·(2 − t)²(t² + 1) = 0, i.e. −5/4·t⁴ + 5t³ − 25/4·t² + 9t − 9 = 0.
    let coeffs: Vec<Exact> = ["-9", "9", "-25/4", "5", "-5/4"]
        .iter()
        .map(|c| q(c))
        .collect::<Result<_>>()?;
    let snell_time = |vertex: &CertifiedTime| -> Result<CertifiedTime> {
        let h = CertifiedTime::rational(q("1")?);
        let leg1 = (&vertex.mul(vertex)? + &h).sqrt()?;
        let rest = &CertifiedTime::rational(q("2")?) - vertex;
        let leg2 = (&rest.mul(&rest)? + &h).sqrt()?.scale(&q("3/2")?);
        Ok(&leg1 + &leg2)
    };
    let (root_secs, vertex) = best_of_5(|| {
        let start = Instant::now();
        let v = CertifiedTime::polynomial_root(&coeffs, &q("0")?, &q("2")?)?;
        Ok((start.elapsed().as_secs_f64(), v))
    })?;
    let (time_secs, time) = best_of_5(|| {
        let v = CertifiedTime::polynomial_root(&coeffs, &q("0")?, &q("2")?)?;
        let start = Instant::now();
        let t = snell_time(&v)?;
        Ok((start.elapsed().as_secs_f64(), t))
    })?;
    writeln!(o, "vertex built in {:.1} µs: {}", root_secs * 1e6, vertex)?;
    writeln!(
        o,
        "time built from it in {:.1} µs (with its 128-bit filter bounds)",
        time_secs * 1e6
    )?;
    writeln!(o, "time = {time}")?;
    for bits in [64u64, 256, 1024] {
        let (secs, width) = best_of_5(|| {
            let fresh = snell_time(&CertifiedTime::polynomial_root(
                &coeffs,
                &q("0")?,
                &q("2")?,
            )?)?;
            let start = Instant::now();
            let e = fresh.enclosure(bits)?;
            Ok((start.elapsed().as_secs_f64(), e.width().to_exact()))
        })?;
        writeln!(
            o,
            "  enclosure at {bits:>4} bits: width ≈ 2^{:>5}, {:.1} µs (fresh time; 128 bits are cached at construction)",
            width.numer().bits() as i64 - width.denom().bits() as i64,
            secs * 1e6
        )?;
    }
    let straight = {
        let a = pts(["0", "1"])?;
        let x = pts(["1", "0"])?;
        let b = pts(["2", "-1"])?;
        &CertifiedTime::optical_length(&q("1")?, [&a[0], &a[1]], [&x[0], &x[1]])?
            + &CertifiedTime::optical_length(&q("3/2")?, [&x[0], &x[1]], [&b[0], &b[1]])?
    };
    writeln!(
        o,
        "Fermat: the refracted time is {:?} the time through (1, 0) = {}",
        time.compare(&straight),
        straight
    )?;
    let other = time.delayed(&q("1e-200")?);
    let (secs, ord) = per_call(reps, || time.compare(&other));
    writeln!(
        o,
        "same structure + 1e-200 delay: {:?} (exact radical difference), {:.1} µs per compare",
        ord,
        secs * 1e6
    )?;
    let quartic: Vec<Exact> = ["2", "0", "-4", "0", "1"]
        .iter()
        .map(|c| q(c))
        .collect::<Result<_>>()?;
    let (secs, undecided) = best_of_5(|| {
        let beta = CertifiedTime::polynomial_root(&quartic, &q("1")?, &q("2")?)?;
        let hidden = &beta.mul(&beta)? - &CertifiedTime::sqrt_rational(&q("2")?)?;
        let start = Instant::now();
        let r = hidden.compare_rational(&q("2")?);
        Ok((start.elapsed().as_secs_f64(), r))
    })?;
    writeln!(
        o,
        "root(x^4-4x^2+2)^2 − √2 vs 2 (equal, not structurally): {:?} after {:.2} ms (refined to the 1024-bit cap)",
        undecided,
        secs * 1e3
    )?;

    // --- Bulk: 10^5 mirror-chain times.
    writeln!(o, "\n== 10^5 mirror-chain times |image − observer|")?;
    let count = if quick { 2000 } else { 100_000 };
    let mut rng = StdRng::seed_from_u64(7);
    for (label, decimal) in [
        ("rational coordinates k/64 in [-50, 50]²", false),
        ("16-digit decimal coordinates in [-50, 50]²", true),
    ] {
        // Half the chains are random; the other half are their mirror images in x = 0, so
        // every length occurs twice and the merge has real work to do.
        let mut coords: Vec<[Exact; 4]> = (0..count / 2)
            .map(|_| {
                let mut c = || {
                    if decimal {
                        let v: i64 =
                            rng.random_range(-500_000_000_000_000_000..500_000_000_000_000_000);
                        Exact::new(v.into(), 10_000_000_000_000_000i64.into())
                    } else {
                        let v: i64 = rng.random_range(-3200..=3200);
                        Exact::new(v.into(), 64.into())
                    }
                };
                [c(), c(), c(), c()]
            })
            .collect();
        let mirrored: Vec<[Exact; 4]> = coords
            .iter()
            .map(|c| [-c[0].clone(), c[1].clone(), -c[2].clone(), c[3].clone()])
            .collect();
        coords.extend(mirrored);
        let start = Instant::now();
        let mut times = Vec::with_capacity(count);
        for c in &coords {
            times.push(CertifiedTime::optical_length(
                &Exact::from_integer(1.into()),
                [&c[0], &c[1]],
                [&c[2], &c[3]],
            )?);
        }
        let build = start.elapsed().as_secs_f64();
        let certified = times
            .iter()
            .filter(|t| t.radical().is_some_and(|r| r.is_certified()))
            .count();
        let start = Instant::now();
        times.sort_by(|a, b| a.sort_cmp(b));
        let mut distinct = 1usize;
        let mut undecided = 0usize;
        for w in times.windows(2) {
            match w[0].compare(&w[1]) {
                Some(Ordering::Equal) => {}
                Some(_) => distinct += 1,
                None => {
                    undecided += 1;
                    distinct += 1;
                }
            }
        }
        let sort = start.elapsed().as_secs_f64();
        writeln!(
            o,
            "{label}: built {count} in {:.3} s ({:.2} µs each; {certified} certified square-free), \
             sorted + merged neighbours in {:.3} s: {distinct} distinct of {} mirror pairs, {undecided} undecided",
            build,
            build / count as f64 * 1e6,
            sort,
            count / 2
        )?;
    }
    Ok(())
}
