//! The exact steady state: the whole Neumann series summed at once.
//!
//! Dropping the delays, the transient rendering equation R* = R0 + G R* becomes a linear
//! system (Id − G) R* = R0 in the time-integrated energies. [`steady_state`] solves it in
//! exact rationals, giving what every observer reads in total, and where all the energy ends
//! up. The time integral of every TPRF equals its steady-state total, so this tells how much
//! of the total a truncated train already holds.
//!
//! # How it is solved
//! A 1D world is a chain. The unknowns are the energies arriving at each real interface
//! from the left (aᵢ) and from the right (bᵢ), and each gap couples only its two ends:
//!
//! ```text
//! aᵢ₊₁ = αᵢ aᵢ + βᵢ bᵢ + sᴿᵢ₊₁      (what leaves interface i rightwards, across gap i)
//! bᵢ   = γᵢ aᵢ₊₁ + δᵢ bᵢ₊₁ + sᴸᵢ    (what leaves interface i+1 leftwards, across gap i)
//! ```
//!
//! with α = f·T(from the left), β = f·R(from the right), γ = g·R(from the left),
//! δ = g·T(from the right), f and g the gap's transmittances, and s the emitters' direct
//! arrivals. This block-tridiagonal system is solved exactly by one sweep from the right,
//! carrying bᵢ = cᵢ aᵢ + dᵢ (cᵢ is the reflectance of everything beyond gap i, seen from
//! interface i), and one sweep back from the left: O(n) memory and O(n) operations on exact
//! rationals. Each pivot 1 − βᵢ(γᵢ + δᵢcᵢ₊₁) is one minus the round-trip gain of a cavity, so it
//! is zero exactly when light circulates there without loss.
//!
//! Only what light can reach counts: arrivals no emitter can reach are zero (their
//! equations are dropped first), so a lossless cavity that no light enters, or a world with
//! no emitters, has a steady state. A cavity that light does reach and cannot leave has
//! none: that is [`SteadyError::Trapped`].
//!
//! The operation count is linear; the exact numbers themselves can grow (in a generic lossy
//! stack their denominators grow by a few digits per interface), and then so does the cost
//! of each operation. [`steady_state_dense`] is the plain dense elimination, O(n²) memory,
//! kept as an independent reference for tests.

use crate::line::propagate::{exact_hops, Direction, ExactEmission, ExactHop};
use crate::line::world::{ScatteringKernel, World};
use crate::scalar::{format_exact, Exact};
use crate::transport::EnergyLedger;
use num_traits::{One, Zero};
use serde::Serialize;

/// The steady state of a world.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SteadyState {
    /// For each observer (in the world's order): its name and the total energy it reads,
    /// Σ wᵢ of its complete TPRF.
    pub observers: Vec<(String, Exact)>,
    /// Where all the energy ends up; `in_flight` is zero.
    pub ledger: EnergyLedger<Exact>,
}

/// Why there is no steady state.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SteadyError {
    /// Light reaches a cavity it can never leave and where nothing is absorbed, so the total
    /// energy arriving there is infinite.
    #[error("no steady state: light reaches a lossless cavity and circulates there forever: interfaces[{interface}] (x = {position}) reflects everything arriving from its right (R = 1 and a clear gap), and everything it sends right comes back; add absorption or transmission")]
    Trapped {
        /// The interface on the cavity's left.
        interface: usize,
        /// Its position.
        position: String,
    },
    /// The exact values outgrew the digit budget given to [`steady_state_within`].
    #[error("the exact steady state was not finished: its numbers outgrew {limit} digits at interfaces[{interface}] (exact values in a lossy stack grow by a few digits per interface); raise the digit budget (`tprf steady --max-digits`)")]
    TooLarge {
        /// The budget, in decimal digits of a numerator or denominator.
        limit: u64,
        /// The interface being solved when it was exceeded.
        interface: usize,
    },
    /// (Id − G) restricted to what light reaches is singular (the dense reference solver's
    /// report of the same condition).
    #[error("no steady state: (Id − G) is singular on the arrivals light reaches, so some light is trapped without loss (for example between two interfaces with R = 1 and nothing absorbed); add absorption or transmission")]
    Singular,
}

/// Solves (Id − G) R* = R0 exactly for `world`.
///
/// # Example
/// Two walls with R = 1/2 and a unit pulse to each side: every wall hit absorbs half, so the
/// observer reading right-travelling light at 1/2 sees 1 + 1/2 + 1/4 + … = 2 in total.
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{steady_state, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let s = steady_state(&world).unwrap();
/// assert_eq!(s.observers[0].1, q("2")?);
/// assert_eq!(s.ledger.absorbed(), q("2")?);
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn steady_state(world: &World) -> Result<SteadyState, SteadyError> {
    steady_state_within(world, u64::MAX)
}

/// [`steady_state`] under a budget: stops with [`SteadyError::TooLarge`] as soon as a
/// numerator or denominator of the solve exceeds `max_digits` decimal digits. The time of
/// each exact operation grows with the size of its numbers, so this bounds the time too.
///
/// # Example
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{steady::steady_state_within, SteadyError, WorldSpec, Interface, Emitter};
/// let mut spec = WorldSpec::new("lossy stack").interface(Interface::virtual_at(q("0")?));
/// for k in 1..=200 {
///     spec = spec.interface(Interface::partial(q(&k.to_string())?, q("1/4")?, q("1/2")?));
/// }
/// let world = spec.emitter(Emitter::new(q("1/2")?, q("0")?, q("1")?)).build().unwrap();
/// assert!(matches!(steady_state_within(&world, 50), Err(SteadyError::TooLarge { limit: 50, .. })));
/// assert!(steady_state_within(&world, 1000).is_ok());
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn steady_state_within(world: &World, max_digits: u64) -> Result<SteadyState, SteadyError> {
    // Decimal digits of a rational's larger part, from its bit length (rounded up).
    let max_bits = if max_digits == u64::MAX {
        u64::MAX
    } else {
        max_digits.saturating_mul(3322).div_ceil(1000)
    };
    let too_large = |x: &Exact| x.numer().bits().max(x.denom().bits()) > max_bits;
    let (hops, emissions) = exact_hops(world);
    let kernels = world.kernels();
    let reals: Vec<usize> = (0..kernels.len())
        .filter(|&j| !matches!(kernels[j], ScatteringKernel::Identity))
        .collect();
    let m = reals.len();
    let mut rank = vec![usize::MAX; kernels.len()];
    for (i, &j) in reals.iter().enumerate() {
        rank[j] = i;
    }
    // (R, T) for arrivals from the left (travelling right) and from the right, per real
    // interface; an escape interface sends nothing on.
    let sides = |j: usize| -> [(Exact, Exact); 2] {
        match &kernels[j] {
            ScatteringKernel::Scatter(sides) => {
                let (from_left, from_right) = (&sides.minus, &sides.plus);
                [
                    (
                        from_left.reflectance.clone(),
                        from_left.transmittance.clone(),
                    ),
                    (
                        from_right.reflectance.clone(),
                        from_right.transmittance.clone(),
                    ),
                ]
            }
            _ => [
                (Exact::zero(), Exact::zero()),
                (Exact::zero(), Exact::zero()),
            ],
        }
    };
    let factor = |j: usize, d: usize| -> Exact {
        hops[j][d]
            .as_ref()
            .map_or_else(Exact::zero, |h| h.factor.clone())
    };
    // The gap coefficients α, β, γ, δ (see the module notes), gap i between reals i and i+1.
    let mut alpha = Vec::with_capacity(m.saturating_sub(1));
    let mut beta = Vec::with_capacity(m.saturating_sub(1));
    let mut gamma = Vec::with_capacity(m.saturating_sub(1));
    let mut delta = Vec::with_capacity(m.saturating_sub(1));
    for w in reals.windows(2) {
        let (l, r) = (sides(w[0]), sides(w[1]));
        let f = factor(w[0], RIGHT);
        let g = factor(w[1], LEFT);
        alpha.push(f.clone() * l[0].1.clone());
        beta.push(f * l[1].0.clone());
        gamma.push(g.clone() * r[0].0.clone());
        delta.push(g * r[1].1.clone());
    }
    // The emitters' direct arrivals: from the left (sR) and from the right (sL).
    let mut s_right = vec![Exact::zero(); m];
    let mut s_left = vec![Exact::zero(); m];
    for (_, _, hop, energy) in &emissions {
        if let Some(k) = hop.target {
            let e = energy.clone() * hop.factor.clone();
            match hop.direction {
                Direction::Right => s_right[rank[k]] += &e,
                Direction::Left => s_left[rank[k]] += &e,
            }
        }
    }
    // Reachability: node 2i is aᵢ, 2i+1 is bᵢ. Edges go from a source arrival to the
    // arrivals it feeds; an edge from an unreachable arrival carries nothing and is dropped.
    let mut reached = vec![false; 2 * m];
    let mut stack: Vec<usize> = (0..m)
        .flat_map(|i| {
            [
                (!s_right[i].is_zero()).then_some(2 * i),
                (!s_left[i].is_zero()).then_some(2 * i + 1),
            ]
        })
        .flatten()
        .collect();
    for &n in &stack {
        reached[n] = true;
    }
    while let Some(n) = stack.pop() {
        let i = n / 2;
        let mut next: [Option<usize>; 2] = [None, None];
        if n % 2 == 0 {
            // aᵢ feeds aᵢ₊₁ (α) and bᵢ₋₁ (γ of gap i−1).
            if i + 1 < m && !alpha[i].is_zero() {
                next[0] = Some(2 * (i + 1));
            }
            if i > 0 && !gamma[i - 1].is_zero() {
                next[1] = Some(2 * (i - 1) + 1);
            }
        } else {
            // bᵢ feeds aᵢ₊₁ (β) and bᵢ₋₁ (δ of gap i−1).
            if i + 1 < m && !beta[i].is_zero() {
                next[0] = Some(2 * (i + 1));
            }
            if i > 0 && !delta[i - 1].is_zero() {
                next[1] = Some(2 * (i - 1) + 1);
            }
        }
        for t in next.into_iter().flatten() {
            if !reached[t] {
                reached[t] = true;
                stack.push(t);
            }
        }
    }
    for i in 0..m.saturating_sub(1) {
        if !reached[2 * i] {
            alpha[i] = Exact::zero();
        }
        if !reached[2 * i + 1] {
            beta[i] = Exact::zero();
        }
        if !reached[2 * (i + 1)] {
            gamma[i] = Exact::zero();
        }
        if !reached[2 * (i + 1) + 1] {
            delta[i] = Exact::zero();
        }
    }
    // Sweep from the right: bᵢ = cᵢ aᵢ + dᵢ.
    let mut c = vec![Exact::zero(); m];
    let mut d = vec![Exact::zero(); m];
    if m > 0 {
        d[m - 1] = s_left[m - 1].clone();
    }
    for i in (0..m.saturating_sub(1)).rev() {
        // bᵢ = ρ aᵢ₊₁ + σ, with everything beyond gap i folded in.
        let rho = gamma[i].clone() + delta[i].clone() * c[i + 1].clone();
        let sigma = delta[i].clone() * d[i + 1].clone() + s_left[i].clone();
        let pivot = Exact::one() - rho.clone() * beta[i].clone();
        if pivot.is_zero() {
            return Err(SteadyError::Trapped {
                interface: reals[i],
                position: format_exact(&world.interfaces()[reals[i]].position),
            });
        }
        c[i] = rho.clone() * alpha[i].clone() / pivot.clone();
        d[i] = (rho * s_right[i + 1].clone() + sigma) / pivot;
        if too_large(&c[i]) || too_large(&d[i]) {
            return Err(SteadyError::TooLarge {
                limit: max_digits,
                interface: reals[i],
            });
        }
    }
    // Sweep back from the left.
    let mut a = vec![Exact::zero(); m];
    let mut b = vec![Exact::zero(); m];
    for i in 0..m {
        a[i] = if i == 0 {
            s_right[0].clone()
        } else {
            alpha[i - 1].clone() * a[i - 1].clone()
                + beta[i - 1].clone() * b[i - 1].clone()
                + s_right[i].clone()
        };
        b[i] = c[i].clone() * a[i].clone() + d[i].clone();
        if too_large(&a[i]) || too_large(&b[i]) {
            return Err(SteadyError::TooLarge {
                limit: max_digits,
                interface: reals[i],
            });
        }
    }
    drop((c, d));
    let arrivals = |j: usize| -> [Exact; 2] {
        let i = rank[j];
        [b[i].clone(), a[i].clone()]
    };
    Ok(read_off(world, &hops, &emissions, &arrivals))
}

/// Index of the leftward and rightward hop of an interface.
const LEFT: usize = 0;
const RIGHT: usize = 1;

/// The observers' totals and the ledger, from the total arrivals `[from the right (travelling
/// left), from the left (travelling right)]` at every real interface.
fn read_off(
    world: &World,
    hops: &[[Option<ExactHop>; 2]],
    emissions: &[ExactEmission],
    arrivals: &dyn Fn(usize) -> [Exact; 2],
) -> SteadyState {
    let kernels = world.kernels();
    let mut ledger = LineAccounts {
        absorbed_by_interface: vec![Exact::zero(); kernels.len()],
        absorbed_by_medium: vec![Exact::zero(); world.media().len()],
        escaped_by_interface: vec![Exact::zero(); kernels.len()],
    };
    let mut seen = vec![Exact::zero(); world.observers().len()];
    let mut depart = |hop: &ExactHop, energy: Exact, ledger: &mut LineAccounts| {
        for (o, _, f) in &hop.observers {
            seen[*o] += energy.clone() * f.clone();
        }
        for (m, _, f) in &hop.absorbed {
            ledger.absorbed_by_medium[*m] += energy.clone() * f.clone();
        }
        if hop.target.is_none() {
            if let Some(j) = hop.escape_at {
                ledger.escaped_by_interface[j] += energy * hop.factor.clone();
            }
        }
    };
    for (_, _, hop, energy) in emissions {
        depart(hop, energy.clone(), &mut ledger);
    }
    for (j, k) in kernels.iter().enumerate() {
        if matches!(k, ScatteringKernel::Identity) {
            continue;
        }
        let x = arrivals(j);
        for (d, arrived) in x.iter().enumerate() {
            if arrived.is_zero() {
                continue;
            }
            match k {
                ScatteringKernel::Escape => ledger.escaped_by_interface[j] += arrived,
                ScatteringKernel::Scatter(sides) => {
                    let side = if d == RIGHT {
                        &sides.minus
                    } else {
                        &sides.plus
                    };
                    ledger.absorbed_by_interface[j] += &(arrived.clone() * side.absorptance());
                    // Reflected back against the direction of travel, transmitted along it.
                    for (e, c) in [(1 - d, &side.reflectance), (d, &side.transmittance)] {
                        if !c.is_zero() {
                            if let Some(hop) = hops[j][e].as_ref() {
                                depart(hop, arrived.clone() * c.clone(), &mut ledger);
                            }
                        }
                    }
                }
                ScatteringKernel::Identity => {}
            }
        }
    }
    SteadyState {
        observers: world
            .observers()
            .iter()
            .map(|o| o.name.clone())
            .zip(seen)
            .collect(),
        ledger: EnergyLedger::line(
            world.emitted_energy(),
            ledger.absorbed_by_interface,
            ledger.absorbed_by_medium,
            ledger.escaped_by_interface,
            Exact::zero(),
        ),
    }
}

/// The same steady state by dense Gaussian elimination of the whole system: O(n²) memory
/// and up to O(n³) time. An independent reference for [`steady_state`], for tests and small
/// worlds; it reports a trapped cavity as [`SteadyError::Singular`].
///
/// # Example
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{steady_state, steady::steady_state_dense, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("1/4")?))
///     .interface(Interface::partial(q("1")?, q("1/3")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("1")?))
///     .build().unwrap();
/// assert_eq!(steady_state_dense(&world), steady_state(&world));
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn steady_state_dense(world: &World) -> Result<SteadyState, SteadyError> {
    let (hops, emissions) = exact_hops(world);
    let kernels = world.kernels();
    // Unknowns: the total energy arriving at each real interface in each direction.
    let mut slot = vec![[usize::MAX; 2]; kernels.len()];
    let mut n = 0;
    for (j, k) in kernels.iter().enumerate() {
        if !matches!(k, ScatteringKernel::Identity) {
            slot[j] = [n, n + 1];
            n += 2;
        }
    }
    let dir = |d: Direction| match d {
        Direction::Left => LEFT,
        Direction::Right => RIGHT,
    };
    // M[target][source]: arrivals caused by arrivals; b: the emitters' direct arrivals.
    let mut coupling = vec![vec![Exact::zero(); n]; n];
    let mut b = vec![Exact::zero(); n];
    let departures = |j: usize, d: usize| -> Vec<(usize, Exact)> {
        match &kernels[j] {
            ScatteringKernel::Scatter(sides) => {
                let side = if d == RIGHT {
                    &sides.minus
                } else {
                    &sides.plus
                };
                vec![
                    (1 - d, side.reflectance.clone()),
                    (d, side.transmittance.clone()),
                ]
            }
            _ => Vec::new(),
        }
    };
    for (j, pair) in hops.iter().enumerate() {
        if slot[j][0] == usize::MAX {
            continue;
        }
        for d in 0..2 {
            for (e, c) in departures(j, d) {
                if c.is_zero() {
                    continue;
                }
                if let Some(hop) = pair[e].as_ref() {
                    if let Some(k) = hop.target {
                        let row = slot[k][dir(hop.direction)];
                        coupling[row][slot[j][d]] += c * hop.factor.clone();
                    }
                }
            }
        }
    }
    for (_, _, hop, energy) in &emissions {
        if let Some(k) = hop.target {
            b[slot[k][dir(hop.direction)]] += energy.clone() * hop.factor.clone();
        }
    }
    // Keep only the arrivals light can reach (the others are zero), then solve
    // (Id − M) x = b on those.
    let mut reached: Vec<bool> = b.iter().map(|v| !v.is_zero()).collect();
    let mut stack: Vec<usize> = (0..n).filter(|&i| reached[i]).collect();
    while let Some(src) = stack.pop() {
        for (t, row) in coupling.iter().enumerate() {
            if !reached[t] && !row[src].is_zero() {
                reached[t] = true;
                stack.push(t);
            }
        }
    }
    let keep: Vec<usize> = (0..n).filter(|&i| reached[i]).collect();
    let mut a: Vec<Vec<Exact>> = keep
        .iter()
        .map(|&r| {
            keep.iter()
                .map(|&c| {
                    let id = if r == c { Exact::one() } else { Exact::zero() };
                    id - coupling[r][c].clone()
                })
                .collect()
        })
        .collect();
    drop(coupling);
    let rhs: Vec<Exact> = keep.iter().map(|&r| b[r].clone()).collect();
    for row in &mut a {
        row.shrink_to_fit();
    }
    let solved = solve(a, rhs).ok_or(SteadyError::Singular)?;
    let mut x = vec![Exact::zero(); n];
    for (k, &i) in keep.iter().enumerate() {
        x[i] = solved[k].clone();
    }
    let arrivals =
        |j: usize| -> [Exact; 2] { [x[slot[j][LEFT]].clone(), x[slot[j][RIGHT]].clone()] };
    Ok(read_off(world, &hops, &emissions, &arrivals))
}

/// The 1D ledger's accounts while they are summed.
struct LineAccounts {
    absorbed_by_interface: Vec<Exact>,
    absorbed_by_medium: Vec<Exact>,
    escaped_by_interface: Vec<Exact>,
}

/// Gaussian elimination in exact rationals, skipping zeros (the system is banded when the
/// unknowns are ordered by position, so fill-in stays in the band). `None` if singular.
fn solve(mut a: Vec<Vec<Exact>>, mut b: Vec<Exact>) -> Option<Vec<Exact>> {
    let n = b.len();
    for col in 0..n {
        let pivot = (col..n).find(|&r| !a[r][col].is_zero())?;
        a.swap(col, pivot);
        b.swap(col, pivot);
        let inv = Exact::one() / a[col][col].clone();
        let nonzero: Vec<usize> = (col + 1..n).filter(|&c| !a[col][c].is_zero()).collect();
        for r in col + 1..n {
            if a[r][col].is_zero() {
                continue;
            }
            let f = a[r][col].clone() * inv.clone();
            for &c in &nonzero {
                let delta = f.clone() * a[col][c].clone();
                a[r][c] -= delta;
            }
            let delta = f * b[col].clone();
            b[r] -= delta;
            a[r][col] = Exact::zero();
        }
    }
    let mut x = vec![Exact::zero(); n];
    for r in (0..n).rev() {
        let mut s = b[r].clone();
        for c in r + 1..n {
            if !a[r][c].is_zero() {
                s -= a[r][c].clone() * x[c].clone();
            }
        }
        x[r] = s / a[r][r].clone();
    }
    Some(x)
}
