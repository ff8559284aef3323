//! The exact steady state: the whole Neumann series summed at once.
//!
//! Dropping the delays, the transient rendering equation R* = R0 + G R* becomes a linear
//! system (Id − G) R* = R0 in the time-integrated energies. [`steady_state`] solves it in
//! exact rationals, giving what every observer reads in total, and where all the energy ends
//! up. The time integral of every TPRF equals its steady-state total, so this tells how much
//! of the total a truncated train already holds.

use crate::line::propagate::{exact_hops, Direction, ExactHop};
use crate::line::world::{ScatteringKernel, World};
use crate::scalar::Exact;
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
    /// (Id − G) is singular: some light circulates forever without loss, so the series
    /// diverges or is undetermined.
    #[error("no steady state: (Id − G) is singular, so some light is trapped without loss (for example between two interfaces with R = 1 and nothing absorbed); add absorption or transmission")]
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
        Direction::Left => 0,
        Direction::Right => 1,
    };
    // (Id − M) x = b, with M[target][source]: arrivals caused by arrivals.
    let mut a = vec![vec![Exact::zero(); n]; n];
    let mut b = vec![Exact::zero(); n];
    for (i, row) in a.iter_mut().enumerate() {
        row[i] = Exact::one();
    }
    // What fraction of an arrival at j travelling d departs in direction e.
    let departures = |j: usize, d: usize| -> Vec<(usize, Exact)> {
        match &kernels[j] {
            ScatteringKernel::Scatter {
                from_left,
                from_right,
            } => {
                let side = if d == 1 { from_left } else { from_right };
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
                let hop = pair[e].as_ref().expect("real interfaces have hops");
                if let Some(k) = hop.target {
                    let row = slot[k][dir(hop.direction)];
                    a[row][slot[j][d]] -= c * hop.factor.clone();
                }
            }
        }
    }
    for (_, _, hop, energy) in &emissions {
        if let Some(k) = hop.target {
            b[slot[k][dir(hop.direction)]] += energy.clone() * hop.factor.clone();
        }
    }
    let x = solve(a, b).ok_or(SteadyError::Singular)?;

    // Read off observers and the ledger from the arrivals and the emissions.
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
        for (m, f) in &hop.absorbed {
            ledger.absorbed_by_medium[*m] += energy.clone() * f.clone();
        }
        if hop.target.is_none() {
            let j = hop
                .escape_at
                .expect("a hop without a target leaves the world");
            ledger.escaped_by_interface[j] += energy * hop.factor.clone();
        }
    };
    for (_, _, hop, energy) in &emissions {
        depart(hop, energy.clone(), &mut ledger);
    }
    for (j, k) in kernels.iter().enumerate() {
        if slot[j][0] == usize::MAX {
            continue;
        }
        for d in 0..2 {
            let arrived = &x[slot[j][d]];
            match k {
                ScatteringKernel::Escape => ledger.escaped_by_interface[j] += arrived,
                ScatteringKernel::Scatter {
                    from_left,
                    from_right,
                } => {
                    let side = if d == 1 { from_left } else { from_right };
                    ledger.absorbed_by_interface[j] += &(arrived.clone() * side.absorptance());
                    for (e, c) in departures(j, d) {
                        if !c.is_zero() {
                            let hop = hops[j][e].as_ref().expect("real interfaces have hops");
                            depart(hop, arrived.clone() * c, &mut ledger);
                        }
                    }
                }
                ScatteringKernel::Identity => {}
            }
        }
    }
    Ok(SteadyState {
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
    })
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
