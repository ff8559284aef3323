//! The closed form, printed.
//!
//! When the reduced Q is a product of pairwise coprime binomials 1 − c·z^m (as in the seed's
//! two-wall world, or several cavities separated by opaque walls), partial fractions give
//!
//! ```text
//! T(z) = H(z) + Σᵢ Nᵢ(z) / (1 − cᵢ z^mᵢ),   deg Nᵢ < mᵢ,
//! ```
//!
//! a finite head H plus one geometric family Σ_{k≥0} n·cᵏ δ(t − τ − m q k) per non-zero
//! coefficient of each Nᵢ. This is printed in the seed's notation, e.g.
//! `Σ_{k≥0} (1/2)^k δ(t − 1/2 − 2k)`. Otherwise the expression is P/Q with its recurrence.
//!
//! The binomial factors are found greedily: the lowest non-zero power m of Q (beyond the
//! constant) proposes 1 + Q_m z^m, accepted when it divides Q exactly. Products of binomials
//! with equal m and different c (or repeated factors) are not recognised and fall back to
//! P/Q.

use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_traits::{One, Signed, Zero};
use serde::Serialize;

/// One geometric family Σ_{k≥0} coefficient·ratioᵏ δ(t − first − period·k).
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Family {
    /// The weight of the first term (k = 0).
    #[serde(with = "crate::scalar::serde_exact")]
    pub coefficient: Exact,
    /// The ratio c between consecutive terms.
    #[serde(with = "crate::scalar::serde_exact")]
    pub ratio: Exact,
    /// The time of the first term.
    #[serde(with = "crate::scalar::serde_exact")]
    pub first: Exact,
    /// The time between consecutive terms (m quanta).
    #[serde(with = "crate::scalar::serde_exact")]
    pub period: Exact,
}

/// One term w δ(t − τ) of the finite head.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct HeadTerm {
    /// τ.
    #[serde(with = "crate::scalar::serde_exact")]
    pub time: Exact,
    /// w.
    #[serde(with = "crate::scalar::serde_exact")]
    pub weight: Exact,
}

/// The TPRF as a finite head plus geometric families.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Families {
    /// The finite head (possibly empty).
    pub head: Vec<HeadTerm>,
    /// The families.
    pub families: Vec<Family>,
}

/// Polynomials over ℚ as coefficient vectors (lowest first), for the small partial-fraction
/// computations.
type Qp = Vec<Exact>;

fn trim(p: &mut Qp) {
    while p.last().is_some_and(|x| x.is_zero()) {
        p.pop();
    }
}

fn mul(a: &Qp, b: &Qp) -> Qp {
    if a.is_empty() || b.is_empty() {
        return Vec::new();
    }
    let mut out = vec![Exact::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        if x.is_zero() {
            continue;
        }
        for (j, y) in b.iter().enumerate() {
            if !y.is_zero() {
                out[i + j] += x.clone() * y.clone();
            }
        }
    }
    trim(&mut out);
    out
}

fn sub(a: &Qp, b: &Qp) -> Qp {
    let mut out = a.clone();
    if out.len() < b.len() {
        out.resize(b.len(), Exact::zero());
    }
    for (i, y) in b.iter().enumerate() {
        out[i] -= y.clone();
    }
    trim(&mut out);
    out
}

/// (quotient, remainder) of a by b (b non-zero).
fn divrem(a: &Qp, b: &Qp) -> (Qp, Qp) {
    let mut r = a.clone();
    trim(&mut r);
    let db = b.len() - 1;
    if r.len() <= db {
        return (Vec::new(), r);
    }
    let mut q = vec![Exact::zero(); r.len() - db];
    let lead = b[db].clone();
    while r.len() > db {
        let top = r.len() - 1;
        let f = r[top].clone() / lead.clone();
        for (i, c) in b.iter().enumerate() {
            r[top - db + i] -= f.clone() * c.clone();
        }
        q[top - db] = f;
        r.pop();
        trim(&mut r);
    }
    trim(&mut q);
    (q, r)
}

/// The inverse of a modulo m (coprime), by the extended Euclidean algorithm.
fn inverse_mod(a: &Qp, m: &Qp) -> Option<Qp> {
    let (mut r0, mut r1) = (m.clone(), divrem(a, m).1);
    let (mut s0, mut s1): (Qp, Qp) = (Vec::new(), vec![Exact::one()]);
    while !r1.is_empty() {
        let (q, r) = divrem(&r0, &r1);
        let s = sub(&s0, &mul(&q, &s1));
        r0 = r1;
        r1 = r;
        s0 = s1;
        s1 = s;
    }
    if r0.len() != 1 {
        return None;
    }
    let inv = Exact::one() / r0[0].clone();
    Some(divrem(&s0.iter().map(|x| x.clone() * inv.clone()).collect(), m).1)
}

/// Splits Q (Q(0) = 1) into binomials (c, m) with Q = Π (1 − c z^m), pairwise coprime.
fn binomials(q: &[Exact]) -> Option<Vec<(Exact, usize)>> {
    let mut rest: Qp = q.to_vec();
    trim(&mut rest);
    let mut out: Vec<(Exact, usize)> = Vec::new();
    while rest.len() > 1 {
        let m = (1..rest.len()).find(|i| !rest[*i].is_zero())?;
        let c = -rest[m].clone();
        let mut b = vec![Exact::zero(); m + 1];
        b[0] = Exact::one();
        b[m] = -c.clone();
        let (quot, r) = divrem(&rest, &b);
        if !r.is_empty() {
            return None;
        }
        out.push((c, m));
        rest = quot;
    }
    // Pairwise coprime (this also excludes repeated factors).
    for i in 0..out.len() {
        for j in (i + 1)..out.len() {
            inverse_mod(&binomial(&out[i]), &binomial(&out[j]))?;
        }
    }
    Some(out)
}

fn binomial((c, m): &(Exact, usize)) -> Qp {
    let mut b = vec![Exact::zero(); m + 1];
    b[0] = Exact::one();
    b[*m] = -c.clone();
    b
}

/// The head-and-families form of z^shift · P/Q on the quantum q, if Q is a product of
/// coprime binomials.
pub(crate) fn families(
    p: &[Exact],
    q: &[Exact],
    shift: &BigInt,
    quantum: &Exact,
) -> Option<Families> {
    let factors = binomials(q)?;
    let time = |j: usize| {
        (Exact::from_integer(shift.clone()) + Exact::from(BigInt::from(j))) * quantum.clone()
    };
    let p: Qp = p.to_vec();
    let mut covered: Qp = Vec::new();
    let mut families = Vec::new();
    for (i, f) in factors.iter().enumerate() {
        // Q / B_i
        let mut others: Qp = vec![Exact::one()];
        for (j, g) in factors.iter().enumerate() {
            if j != i {
                others = mul(&others, &binomial(g));
            }
        }
        let b = binomial(f);
        let inv = inverse_mod(&others, &b)?;
        let n = divrem(&mul(&p, &inv), &b).1;
        for (j, coefficient) in n.iter().enumerate() {
            if coefficient.is_zero() {
                continue;
            }
            families.push(Family {
                coefficient: coefficient.clone(),
                ratio: f.0.clone(),
                first: time(j),
                period: Exact::from(BigInt::from(f.1)) * quantum.clone(),
            });
        }
        covered = {
            let mut s = covered.clone();
            let add = mul(&n, &others);
            if s.len() < add.len() {
                s.resize(add.len(), Exact::zero());
            }
            for (k, x) in add.into_iter().enumerate() {
                s[k] += x;
            }
            trim(&mut s);
            s
        };
    }
    // H = (P − Σ Nᵢ Q/Bᵢ) / Q, exactly.
    let (h, r) = divrem(&sub(&p, &covered), &q.to_vec());
    if !r.is_empty() {
        return None;
    }
    let mut head: Vec<HeadTerm> = h
        .iter()
        .enumerate()
        .filter(|(_, w)| !w.is_zero())
        .map(|(j, w)| HeadTerm {
            time: time(j),
            weight: w.clone(),
        })
        .collect();
    // Partial fractions start every family within its first period, which can leave head
    // terms on a family's lattice (z/(1 − z/2) = −2 + 2/(1 − z/2)). Start such a family one
    // period later and add its first term to the head instead, so families begin after the
    // head and the head holds what is really there.
    loop {
        let mut changed = false;
        for fam in families.iter_mut() {
            if let Some(i) = head.iter().position(|h| h.time == fam.first) {
                head[i].weight += fam.coefficient.clone();
                if head[i].weight.is_zero() {
                    head.remove(i);
                }
                fam.first += fam.period.clone();
                fam.coefficient *= fam.ratio.clone();
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    families.retain(|f| !f.coefficient.is_zero());
    families.sort_by(|a, b| a.first.cmp(&b.first));
    Some(Families { head, families })
}

/// A rational in an expression: parenthesised when it is a fraction or negative.
fn atom(x: &Exact) -> String {
    if x.is_integer() && !x.is_negative() {
        format_exact(x)
    } else {
        format!("({})", format_exact(x))
    }
}

/// "t − τ − p k" with the signs folded.
fn delta_argument(first: &Exact, period: Option<&Exact>) -> String {
    let mut s = "t".to_string();
    if first.is_positive() {
        s += &format!(" − {}", format_exact(first));
    } else if first.is_negative() {
        s += &format!(" + {}", format_exact(&-first.clone()));
    }
    if let Some(p) = period {
        let k = if p.is_one() {
            "k".to_string()
        } else if p.is_integer() {
            format!("{}k", p.numer())
        } else if p.numer().is_one() {
            format!("k/{}", p.denom())
        } else {
            format!("{}k/{}", p.numer(), p.denom())
        };
        s += &format!(" − {k}");
    }
    s
}

/// The families printed in the seed's notation.
pub(crate) fn print_families(f: &Families) -> String {
    let mut parts: Vec<(bool, String)> = Vec::new();
    for h in &f.head {
        let w = h.weight.abs();
        let body = if w.is_one() {
            format!("δ({})", delta_argument(&h.time, None))
        } else {
            format!("{} δ({})", format_exact(&w), delta_argument(&h.time, None))
        };
        parts.push((h.weight.is_negative(), body));
    }
    for fam in &f.families {
        let n = fam.coefficient.abs();
        let power = if fam.ratio.is_one() {
            None
        } else {
            Some(format!("{}^k", atom(&fam.ratio)))
        };
        let weight = match (n.is_one(), power) {
            (true, Some(p)) => format!("{p} "),
            (true, None) => String::new(),
            (false, Some(p)) => format!("{}·{p} ", format_exact(&n)),
            (false, None) => format!("{} ", format_exact(&n)),
        };
        parts.push((
            fam.coefficient.is_negative(),
            format!(
                "Σ_{{k≥0}} {weight}δ({})",
                delta_argument(&fam.first, Some(&fam.period))
            ),
        ));
    }
    if parts.is_empty() {
        return "0".to_string();
    }
    let mut out = String::new();
    for (i, (negative, body)) in parts.into_iter().enumerate() {
        match (i, negative) {
            (0, false) => out += &body,
            (0, true) => out += &format!("−{body}"),
            (_, false) => out += &format!(" + {body}"),
            (_, true) => out += &format!(" − {body}"),
        }
    }
    out
}

/// A polynomial in z, printed: `1 − (1/2)z^4`.
pub(crate) fn print_poly(c: &[Exact], var: &str) -> String {
    let mut out = String::new();
    for (i, x) in c.iter().enumerate() {
        if x.is_zero() {
            continue;
        }
        let a = x.abs();
        let mono = match i {
            0 => String::new(),
            1 => var.to_string(),
            _ => format!("{var}^{i}"),
        };
        let body = if i == 0 {
            format_exact(&a)
        } else if a.is_one() {
            mono
        } else {
            format!("{}{mono}", atom(&a))
        };
        if out.is_empty() {
            out = if x.is_negative() {
                format!("−{body}")
            } else {
                body
            };
        } else {
            out += &format!(" {} {body}", if x.is_negative() { "−" } else { "+" });
        }
    }
    if out.is_empty() {
        "0".to_string()
    } else {
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    #[test]
    fn seed_form() {
        // z / (1 − z⁴/2) on q = 1/2: Σ_{k≥0} (1/2)^k δ(t − 1/2 − 2k).
        let p = vec![ratio(0, 1), ratio(1, 1)];
        let q = vec![
            ratio(1, 1),
            ratio(0, 1),
            ratio(0, 1),
            ratio(0, 1),
            ratio(-1, 2),
        ];
        let f = families(&p, &q, &BigInt::zero(), &ratio(1, 2)).unwrap();
        assert_eq!(print_families(&f), "Σ_{k≥0} (1/2)^k δ(t − 1/2 − 2k)");
        assert_eq!(print_poly(&q, "z"), "1 − (1/2)z^4");
    }

    #[test]
    fn head_and_two_coprime_families() {
        // 3 + z/(1 − z/2) + z²/(1 − z²/3), with Q = (1 − z/2)(1 − z²/3) and
        // P = 3Q + z(1 − z²/3) + z²(1 − z/2). By hand: z/(1 − z/2) = Σ_{k≥0} 2⁻ᵏ z^(1+k), and
        // 3 + z²/(1 − z²/3) = 3 + Σ_{k≥0} 3⁻ᵏ z^(2+2k) = Σ_{k≥0} 3·3⁻ᵏ z^(2k) (the head term 3
        // is the k = 0 term of that family). No head is left.
        let b1 = vec![ratio(1, 1), ratio(-1, 2)];
        let b2 = vec![ratio(1, 1), ratio(0, 1), ratio(-1, 3)];
        let q = mul(&b1, &b2);
        let three_q: Qp = q.iter().map(|x| x.clone() * ratio(3, 1)).collect();
        let t1 = mul(&vec![ratio(0, 1), ratio(1, 1)], &b2);
        let t2 = mul(&vec![ratio(0, 1), ratio(0, 1), ratio(1, 1)], &b1);
        let mut p = three_q;
        for t in [t1, t2] {
            p.resize(p.len().max(t.len()), ratio(0, 1));
            for (i, x) in t.into_iter().enumerate() {
                p[i] += x;
            }
        }
        let f = families(&p, &q, &BigInt::zero(), &ratio(1, 1)).unwrap();
        assert_eq!(
            print_families(&f),
            "Σ_{k≥0} 3·(1/3)^k δ(t − 2k) + Σ_{k≥0} (1/2)^k δ(t − 1 − k)"
        );
    }

    #[test]
    fn not_binomial() {
        // 1 − z/2 − z²/4 is not a product of binomials.
        let q = vec![ratio(1, 1), ratio(-1, 2), ratio(-1, 4)];
        assert!(families(&[ratio(1, 1)], &q, &BigInt::zero(), &ratio(1, 1)).is_none());
    }
}
