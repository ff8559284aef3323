//! The 1D world as a chain of two-ports with integer delays, and the exact solve for each
//! observer's transfer function.
//!
//! **The graph.** The real interfaces (scattering or boundary; virtual ones are transparent
//! and only carried inside hops) are ports 0..M in order. Gap g (g = 0..=M) is the stretch
//! between port g − 1 and port g; gaps 0 and M reach the world's ends. Each inner gap has a
//! one-way delay d (integer quanta) and transmittance a, so one crossing is c = a·z^d. A
//! boundary interface is a port with R = T = 0 on both sides (everything that reaches it
//! leaves). The unknowns are the arrivals at every port from each side, the nodes of the
//! (interface, direction) graph; their equations form a block-tridiagonal system.
//!
//! **The solve.** Eliminating the ports one at a time from the left end gives the layer
//! recursion of REFERENCE.md §3, generalised to both directions, absorbing media, arbitrary
//! delays and sources: the sub-chain of ports 0..g seen from gap g is a reflectance
//! ρ = N/D and a source term σ = Σ/D (the light it sends into gap g per unit of light
//! arriving from the right, and on its own from the emitters inside it), with
//!
//! ```text
//! D' = D − R a² z^2d N,    N' = R' D' + T T' a² z^2d N,    Σ' = T (a z^d Σ + E→ D + a z^d E← N)
//! ```
//!
//! (R, T for light arriving from the left, R', T' from the right, E→/E← the emissions in
//! the gap). The same sweep over the mirrored chain gives the sub-chain to the right of every
//! gap. In a gap with both sides known, the two one-way fluxes solve a 2×2 system whose
//! determinant D_L D_R − c² N_L N_R is det(I − S·D(z)) of the whole world (up to a constant),
//! the same in every gap. An observer's reading is then P/Q with Q = that determinant.
//!
//! **Cost.** Each elimination step multiplies polynomials by monomials and sparse source
//! polynomials only: O(M·D) coefficient operations for the two sweeps, where D is the degree
//! of the determinant (at most 2 × the optical length between the outermost real interfaces,
//! in quanta). Each gap that holds an observer then needs six dense products (Kronecker
//! substitution, one big-integer product each), and lowest terms one polynomial gcd
//! (skipped when a modular test proves the pair coprime).

use super::poly::ZPoly;
use super::ClosedFormError;
use crate::line::propagate::{exact_hops, is_real, Direction};
use crate::line::world::{ScatteringKernel, World};
use crate::scalar::{format_exact, Exact};
use num_bigint::BigInt;
use num_integer::Integer;
use num_traits::{One, Signed, ToPrimitive, Zero};

/// A sparse polynomial with rational coefficients: (exponent, coefficient) pairs.
pub(crate) type Sparse = Vec<(usize, Exact)>;

/// A real interface as a two-port.
#[derive(Debug, Clone)]
pub(crate) struct Port {
    /// Reflectance and transmittance for light arriving from the left (travelling right).
    pub(crate) r: Exact,
    pub(crate) t: Exact,
    /// The same for light arriving from the right.
    pub(crate) rb: Exact,
    pub(crate) tb: Exact,
}

impl Port {
    fn mirrored(&self) -> Port {
        Port {
            r: self.rb.clone(),
            t: self.tb.clone(),
            rb: self.r.clone(),
            tb: self.t.clone(),
        }
    }
}

/// The stretch between two neighbouring ports (or a port and a world end).
#[derive(Debug, Clone)]
pub(crate) struct Gap {
    /// One-way transmittance (1 for the two end gaps, where it is not used).
    pub(crate) a: Exact,
    /// One-way delay in quanta (0 for the end gaps).
    pub(crate) d: usize,
    /// Right-travelling emissions in the gap, as they arrive at the port on its right.
    pub(crate) fwd: Sparse,
    /// Left-travelling emissions in the gap, as they arrive at the port on its left.
    pub(crate) bwd: Sparse,
}

/// What an observer reads.
#[derive(Debug, Clone, Default)]
pub(crate) struct Tap {
    /// Its gap.
    pub(crate) gap: usize,
    /// Its reading of the right-travelling flux leaving the port on the gap's left:
    /// (delay from that port, transmittance × sensitivity).
    pub(crate) fwd: Sparse,
    /// Its reading of the left-travelling flux leaving the port on the gap's right.
    pub(crate) bwd: Sparse,
    /// What it reads straight from the emitters (before any scattering).
    pub(crate) direct: Sparse,
}

/// The world as a chain, on its time quantum.
#[derive(Debug, Clone)]
pub(crate) struct Chain {
    pub(crate) ports: Vec<Port>,
    /// gaps.len() == ports.len() + 1.
    pub(crate) gaps: Vec<Gap>,
    pub(crate) taps: Vec<Tap>,
    pub(crate) quantum: Exact,
    /// The tick of z⁰: the earliest emission (every exponent is relative to it).
    pub(crate) origin: BigInt,
}

/// Converts an optical length or time to quanta: an exact integer by construction of the
/// quantum; rejected above the degree limit.
fn ticks(x: &Exact, quantum: &Exact, limit: usize, what: &str) -> Result<usize, ClosedFormError> {
    let t = x / quantum;
    debug_assert!(t.is_integer(), "every length is a multiple of the quantum");
    let t = t.to_integer();
    t.to_usize()
        .filter(|v| *v <= limit)
        .ok_or_else(|| ClosedFormError::DegreeLimit {
            bound: t.to_string(),
            limit,
            quantum: format_exact(quantum),
            what: what.to_string(),
        })
}

impl Chain {
    /// Builds the chain of `world`. Every exponent and the degree bound of the determinant
    /// are checked against `limit` before anything is allocated.
    pub(crate) fn new(world: &World, limit: usize) -> Result<Chain, ClosedFormError> {
        let (hops, emissions) = exact_hops(world);
        let quantum = crate::line::engine::time_quantum(&hops, &emissions);
        let kernels = world.kernels();
        let real: Vec<usize> = (0..kernels.len())
            .filter(|j| is_real(&kernels[*j]))
            .collect();
        let m = real.len();
        let ports: Vec<Port> = real
            .iter()
            .map(|j| match &kernels[*j] {
                ScatteringKernel::Scatter(sides) => Port {
                    r: sides.minus.reflectance.clone(),
                    t: sides.minus.transmittance.clone(),
                    rb: sides.plus.reflectance.clone(),
                    tb: sides.plus.transmittance.clone(),
                },
                _ => Port {
                    r: Exact::zero(),
                    t: Exact::zero(),
                    rb: Exact::zero(),
                    tb: Exact::zero(),
                },
            })
            .collect();
        let mut gaps: Vec<Gap> = (0..=m)
            .map(|_| Gap {
                a: Exact::one(),
                d: 0,
                fwd: Vec::new(),
                bwd: Vec::new(),
            })
            .collect();
        // The delay bound of the determinant: 2 × Σ inner delays.
        let mut total = BigInt::zero();
        for g in 1..m {
            let hop = hops[real[g - 1]][1]
                .as_ref()
                .expect("real interfaces have hops");
            debug_assert_eq!(hop.target, Some(real[g]));
            let d = ticks(&hop.length, &quantum, limit, "one crossing of a layer")?;
            total += BigInt::from(2 * d);
            gaps[g].d = d;
            gaps[g].a = hop.factor.clone();
        }
        if total > BigInt::from(limit) {
            return Err(ClosedFormError::DegreeLimit {
                bound: total.to_string(),
                limit,
                quantum: format_exact(&quantum),
                what: "the degree bound of Q, twice the optical length between the outermost real interfaces"
                    .to_string(),
            });
        }
        // Which gap a point lies in: the number of ports to its left.
        let positions: Vec<&Exact> = real
            .iter()
            .map(|j| &world.interfaces()[*j].position)
            .collect();
        let gap_of = |x: &Exact| positions.iter().filter(|p| **p < x).count();
        let origin = emissions
            .iter()
            .map(|(_, start, _, _)| (start / &quantum).to_integer())
            .min()
            .unwrap_or_else(BigInt::zero);
        let mut taps: Vec<Tap> = world
            .observers()
            .iter()
            .map(|o| Tap {
                gap: gap_of(&o.position),
                ..Tap::default()
            })
            .collect();
        for (index, start, hop, energy) in &emissions {
            let s = (start / &quantum).to_integer() - &origin;
            let s = s.to_usize().filter(|v| *v <= limit).ok_or_else(|| {
                ClosedFormError::DegreeLimit {
                    bound: s.to_string(),
                    limit,
                    quantum: format_exact(&quantum),
                    what: "the spread of the emitters' start times".to_string(),
                }
            })?;
            let g = gap_of(&world.emitters()[*index].position);
            let length = ticks(&hop.length, &quantum, limit, "an emission's first hop")?;
            if hop.target.is_some() {
                let e = (s + length, energy.clone() * hop.factor.clone());
                match hop.direction {
                    Direction::Right => gaps[g].fwd.push(e),
                    Direction::Left => gaps[g].bwd.push(e),
                }
            }
            for (o, offset, f) in &hop.observers {
                let off = ticks(offset, &quantum, limit, "an emitter-to-observer distance")?;
                taps[*o].direct.push((s + off, energy.clone() * f.clone()));
            }
        }
        for (k, j) in real.iter().enumerate() {
            for (dir, side) in [(Direction::Right, 1usize), (Direction::Left, 0usize)] {
                let hop = hops[*j][side].as_ref().expect("real interfaces have hops");
                for (o, offset, f) in &hop.observers {
                    let off = ticks(offset, &quantum, limit, "a port-to-observer distance")?;
                    match dir {
                        // Leaving port k to the right: the observer is in gap k + 1.
                        Direction::Right => taps[*o].fwd.push((off, f.clone())),
                        Direction::Left => taps[*o].bwd.push((off, f.clone())),
                    }
                    debug_assert_eq!(
                        taps[*o].gap,
                        if dir == Direction::Right { k + 1 } else { k }
                    );
                }
            }
        }
        Ok(Chain {
            ports,
            gaps,
            taps,
            quantum,
            origin,
        })
    }

    /// The same chain seen from the other end: ports reversed, sides and directions swapped.
    fn mirrored(&self) -> Chain {
        Chain {
            ports: self.ports.iter().rev().map(Port::mirrored).collect(),
            gaps: self
                .gaps
                .iter()
                .rev()
                .map(|g| Gap {
                    a: g.a.clone(),
                    d: g.d,
                    fwd: g.bwd.clone(),
                    bwd: g.fwd.clone(),
                })
                .collect(),
            taps: Vec::new(),
            quantum: self.quantum.clone(),
            origin: self.origin.clone(),
        }
    }

    /// The longest inner crossing, in quanta (0 without inner gaps).
    pub(crate) fn longest_gap(&self) -> usize {
        self.gaps.iter().map(|g| g.d).max().unwrap_or(0)
    }
}

/// A sub-chain seen from a gap, up to a common constant factor: reflectance N/D, source Σ/D.
#[derive(Debug, Clone)]
pub(crate) struct Side {
    pub(crate) n: ZPoly,
    pub(crate) d: ZPoly,
    pub(crate) s: ZPoly,
}

impl Side {
    fn empty() -> Side {
        Side {
            n: ZPoly::zero(),
            d: ZPoly::one(),
            s: ZPoly::zero(),
        }
    }
}

/// Σ kᵢ z^sᵢ Pᵢ with rational kᵢ, as (integer numerator, denominator).
fn lincomb(terms: &[(Exact, usize, &ZPoly)]) -> (ZPoly, BigInt) {
    let mut den = BigInt::one();
    for (k, _, p) in terms {
        if !k.is_zero() && !p.is_zero() {
            den = den.lcm(k.denom());
        }
    }
    let mut out = ZPoly::zero();
    for (k, shift, p) in terms {
        if k.is_zero() {
            continue;
        }
        let scaled = k.numer() * (&den / k.denom());
        out.add_scaled_shifted(p, &scaled, *shift);
    }
    (out, den)
}

/// Adds the port on the right of `gap` to the sub-chain `side` (seen from `gap`).
fn step(side: &Side, port: &Port, gap: &Gap) -> Side {
    let a = &gap.a;
    let a2 = a.clone() * a.clone();
    let dd = gap.d;
    // D' = D − R a² z^2d N
    let (dn, ld) = lincomb(&[
        (Exact::one(), 0, &side.d),
        (-(port.r.clone() * a2.clone()), 2 * dd, &side.n),
    ]);
    // N' = R' D' + T T' a² z^2d N  (with D' = dn / ld)
    let (nn, ln) = lincomb(&[
        (port.rb.clone(), 0, &dn),
        (
            Exact::from_integer(ld.clone()) * port.t.clone() * port.tb.clone() * a2,
            2 * dd,
            &side.n,
        ),
    ]);
    // Σ' = T (a z^d Σ + E→ D + a z^d E← N)
    let mut terms: Vec<(Exact, usize, &ZPoly)> = vec![(port.t.clone() * a.clone(), dd, &side.s)];
    for (e, k) in &gap.fwd {
        terms.push((port.t.clone() * k.clone(), *e, &side.d));
    }
    for (e, k) in &gap.bwd {
        terms.push((port.t.clone() * a.clone() * k.clone(), dd + e, &side.n));
    }
    let (sn, ls) = lincomb(&terms);
    // (N', D', Σ') = (nn / (ln ld), dn / ld, sn / ls), times ln·ld·ls:
    let n = nn.scale(&ls);
    let d = dn.scale(&(&ln * &ls));
    let s = sn.scale(&(&ln * &ld));
    // Divide out the common content.
    let g = n.content().gcd(&d.content()).gcd(&s.content());
    if g.is_zero() || g.is_one() {
        return Side { n, d, s };
    }
    Side {
        n: n.div_scalar_exact(&g),
        d: d.div_scalar_exact(&g),
        s: s.div_scalar_exact(&g),
    }
}

/// The sweep from the left end: `out[g]` is the sub-chain of ports 0..g seen from gap g.
fn sweep(chain: &Chain) -> Vec<Side> {
    let mut out = Vec::with_capacity(chain.ports.len() + 1);
    out.push(Side::empty());
    for (k, port) in chain.ports.iter().enumerate() {
        let next = step(out.last().expect("non-empty"), port, &chain.gaps[k]);
        out.push(next);
    }
    out
}

/// The solved chain: both sweeps and the determinant.
pub(crate) struct Solved {
    pub(crate) left: Vec<Side>,
    /// `right[g]`: the sub-chain of ports g..M seen from gap g.
    pub(crate) right: Vec<Side>,
    /// det(I − S·D(z)), normalised to constant term 1, as an integer polynomial over a
    /// positive denominator (`det = det_num / det_den`).
    pub(crate) det_num: ZPoly,
    pub(crate) det_den: BigInt,
}

pub(crate) fn solve(chain: &Chain) -> Solved {
    let left = sweep(chain);
    let mut right = sweep(&chain.mirrored());
    right.reverse();
    let m = chain.ports.len();
    let last = &left[m].d;
    // D_L(0) = 1 up to the side's constant: every delay is ≥ 1 quantum.
    let c0 = last.coeff(0);
    let (det_num, det_den) = if c0.is_negative() {
        (last.scale(&-BigInt::one()), -c0)
    } else {
        (last.clone(), c0)
    };
    Solved {
        left,
        right,
        det_num,
        det_den,
    }
}

/// One observer's transfer function before lowest terms, T = num / (num_den · det_num),
/// every exponent relative to the chain's origin.
pub(crate) struct RawTransfer {
    pub(crate) num: ZPoly,
    pub(crate) num_den: BigInt,
}

/// The products an observer's gap needs.
pub(crate) fn observer_numerator(chain: &Chain, solved: &Solved, tap: &Tap) -> RawTransfer {
    let g = tap.gap;
    let l = &solved.left[g];
    let r = &solved.right[g];
    let gap = &chain.gaps[g];
    // U = Σ_L D_R + N_L E← D_R + c N_L Σ_R + c N_L N_R E→
    // V = Σ_R D_L + N_R E→ D_L + c N_R Σ_L + c N_R N_L E←
    let need_u = !tap.fwd.is_empty();
    let need_v = !tap.bwd.is_empty();
    let nlnr = if (need_u && !gap.fwd.is_empty()) || (need_v && !gap.bwd.is_empty()) {
        l.n.mul(&r.n)
    } else {
        ZPoly::zero()
    };
    let mut parts: Vec<(ZPoly, BigInt)> = Vec::new();
    if need_u {
        let sl_dr = l.s.mul(&r.d);
        let nl_dr = l.n.mul(&r.d);
        let nl_sr = l.n.mul(&r.s);
        let mut terms: Vec<(Exact, usize, &ZPoly)> = vec![(Exact::one(), 0, &sl_dr)];
        for (e, k) in &gap.bwd {
            terms.push((k.clone(), *e, &nl_dr));
        }
        terms.push((gap.a.clone(), gap.d, &nl_sr));
        for (e, k) in &gap.fwd {
            terms.push((gap.a.clone() * k.clone(), gap.d + e, &nlnr));
        }
        let (u, ud) = lincomb(&terms);
        for (off, f) in &tap.fwd {
            let (p, pd) = lincomb(&[(f.clone(), *off, &u)]);
            parts.push((p, pd * &ud));
        }
    }
    if need_v {
        let sr_dl = r.s.mul(&l.d);
        let nr_dl = r.n.mul(&l.d);
        let nr_sl = r.n.mul(&l.s);
        let mut terms: Vec<(Exact, usize, &ZPoly)> = vec![(Exact::one(), 0, &sr_dl)];
        for (e, k) in &gap.fwd {
            terms.push((k.clone(), *e, &nr_dl));
        }
        terms.push((gap.a.clone(), gap.d, &nr_sl));
        for (e, k) in &gap.bwd {
            terms.push((gap.a.clone() * k.clone(), gap.d + e, &nlnr));
        }
        let (v, vd) = lincomb(&terms);
        for (off, f) in &tap.bwd {
            let (p, pd) = lincomb(&[(f.clone(), *off, &v)]);
            parts.push((p, pd * &vd));
        }
    }
    // The gap's own determinant: D_L D_R − c² N_L N_R = D_L(0)·D_R(0)·det, since c² ∝ z^2d
    // with d ≥ 1 in inner gaps, and N_L or N_R is zero in the end gaps.
    let scale = l.d.coeff(0) * r.d.coeff(0);
    // T = (Σ parts) / (scale · det) + direct = (Σ parts + direct · scale · det) / (scale · det)
    // with det = det_num / det_den:
    // T = (det_den · Σ parts + direct · scale · det_num) / (scale · det_num).
    let mut terms: Vec<(Exact, usize, &ZPoly)> = Vec::new();
    let dd = Exact::from_integer(solved.det_den.clone());
    let owned: Vec<(ZPoly, Exact)> = parts
        .into_iter()
        .map(|(p, pd)| (p, dd.clone() / Exact::from_integer(pd)))
        .collect();
    for (p, k) in &owned {
        terms.push((k.clone(), 0, p));
    }
    let sc = Exact::from_integer(scale.clone());
    for (e, k) in &tap.direct {
        terms.push((k.clone() * sc.clone(), *e, &solved.det_num));
    }
    let (num, nd) = lincomb(&terms);
    // T = (num / nd) / (scale · det_num).
    RawTransfer {
        num,
        num_den: nd * scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    /// The gap determinant D_L D_R − c² N_L N_R is the same polynomial (up to its constant)
    /// in every gap: the determinant of the whole world, computed from both ends.
    #[test]
    fn every_gap_sees_the_same_determinant() {
        let world = crate::line::WorldSpec::new("stack")
            .interface(crate::line::Interface::partial(
                ratio(0, 1),
                ratio(1, 4),
                ratio(3, 4),
            ))
            .interface(crate::line::Interface::partial(
                ratio(1, 1),
                ratio(1, 3),
                ratio(1, 2),
            ))
            .interface(crate::line::Interface::asymmetric(
                ratio(5, 2),
                crate::line::Coefficients::new(ratio(1, 5), ratio(3, 5)),
                crate::line::Coefficients::new(ratio(1, 2), ratio(1, 4)),
            ))
            .interface(crate::line::Interface::partial(
                ratio(3, 1),
                ratio(1, 2),
                ratio(1, 2),
            ))
            .medium(crate::line::Medium::vacuum())
            .medium(crate::line::Medium {
                index: ratio(3, 2),
                transmittance: ratio(9, 10),
            })
            .medium(crate::line::Medium::vacuum())
            .emitter(crate::line::Emitter::new(
                ratio(1, 2),
                ratio(1, 1),
                ratio(1, 1),
            ))
            .build()
            .unwrap();
        let chain = Chain::new(&world, 10_000).unwrap();
        let solved = solve(&chain);
        let det = |g: usize| {
            let l = &solved.left[g];
            let r = &solved.right[g];
            let gap = &chain.gaps[g];
            let (c2, c2d) = lincomb(&[(gap.a.clone() * gap.a.clone(), 2 * gap.d, &l.n)]);
            let prod = c2.mul(&r.n);
            let dldr = l.d.mul(&r.d).scale(&c2d);
            dldr.sub(&prod).primitive()
        };
        let reference = solved.det_num.primitive();
        for g in 0..=chain.ports.len() {
            assert_eq!(det(g), reference, "gap {g}");
        }
        // And it is not trivial: q = 1/4 (the emitter is 1/2 from the first interface, the
        // glass layer has optical length 3/2 · 3/2 = 9/4), so the three inner gaps take 4, 9
        // and 2 quanta. The top coefficient does not cancel (by hand: after the second port
        // it is a²·N₁·(T₂T′₂ − R₂R′₂) with T₂T′₂ − R₂R′₂ = 3/20 − 1/10 ≠ 0), so deg Q = 30.
        assert_eq!(chain.quantum, ratio(1, 4));
        assert_eq!(reference.degree(), Some(2 * (4 + 9 + 2)));
    }
}
