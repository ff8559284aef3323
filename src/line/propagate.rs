//! `Propagate` in 1D: the precomputed hop of a wavefront from a departure point (a real
//! interface, or an emitter) across the cells to the next real interface, passing observers
//! and virtual interfaces and losing energy to absorbing media.

use crate::line::world::{ScatteringKernel, World};
use crate::scalar::Exact;
use crate::sided::Side;
use num_traits::{One, Signed, Zero};
use serde::{Deserialize, Serialize};

/// The direction a wavefront travels along the line.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Direction {
    /// Towards decreasing positions.
    Left,
    /// Towards increasing positions.
    Right,
}

impl Direction {
    /// Whether this direction runs along the interfaces' normal, which in 1D points to
    /// increasing positions: `true` for [`Direction::Right`].
    pub fn along_normal(self) -> bool {
        self == Direction::Right
    }

    /// The side of an interface that light travelling this way arrives from, and so whose
    /// coefficients it reads ([`Side::of_arrival`]): travelling right, it arrives from the
    /// left ([`Side::Minus`]).
    ///
    /// # Example
    /// ```
    /// use tprf::line::Direction;
    /// use tprf::sided::{Side, TwoSided};
    /// assert_eq!(Direction::Right.arrival_side(), Side::Minus);
    /// let sensitivity = TwoSided::new("from_left", "from_right");
    /// assert_eq!(*sensitivity.side(Direction::Left.arrival_side()), "from_right");
    /// ```
    pub fn arrival_side(self) -> Side {
        Side::of_arrival(self.along_normal())
    }

    /// 0 for left, 1 for right: the index of per-direction arrays such as the hops of an
    /// interface.
    pub(crate) fn index(self) -> usize {
        match self {
            Direction::Left => 0,
            Direction::Right => 1,
        }
    }

    /// The opposite direction.
    pub fn reversed(self) -> Self {
        match self {
            Direction::Left => Direction::Right,
            Direction::Right => Direction::Left,
        }
    }
}

// ---------------------------------------------------------------------------------------
// Propagate: precomputed hops from each departure point to the next real interface.

/// A real interface is one whose kernel is not the identity.
pub(crate) fn is_real(kernel: &ScatteringKernel) -> bool {
    !matches!(kernel, ScatteringKernel::Identity)
}

/// The exact description of one `Propagate` step: a wavefront leaving a point in a direction.
#[derive(Debug, Clone)]
pub(crate) struct ExactHop {
    /// The direction of travel.
    pub(crate) direction: Direction,
    /// The real interface reached, or `None` if the wavefront leaves the world.
    pub(crate) target: Option<usize>,
    /// Where it leaves the world when `target` is `None`.
    pub(crate) escape_at: Option<usize>,
    /// The optical length travelled to the target (or to the exit).
    pub(crate) length: Exact,
    /// The fraction of the departing energy that arrives (product of media transmittances).
    pub(crate) factor: Exact,
    /// (medium, optical length to where the wavefront enters it, fraction of the departing
    /// energy it absorbs). The absorption is booked when the wavefront enters the medium.
    pub(crate) absorbed: Vec<(usize, Exact, Exact)>,
    /// (observer, optical length to it, transmittance so far × the observer's sensitivity).
    pub(crate) observers: Vec<(usize, Exact, Exact)>,
}

/// Walks from `start` (an interface index or, for an emitter, a position inside medium
/// `medium`) in direction `dir` to the next real interface.
fn exact_hop(world: &World, from: HopStart, dir: Direction) -> ExactHop {
    let interfaces = world.interfaces();
    let n = interfaces.len();
    let media = world.media();
    // Index of the next interface in direction dir, and the position we start at.
    let (mut next, mut position): (Option<usize>, Exact) = match from {
        HopStart::Interface(j) => (
            match dir {
                Direction::Right => (j + 1 < n).then_some(j + 1),
                Direction::Left => j.checked_sub(1),
            },
            interfaces[j].position.clone(),
        ),
        HopStart::Point {
            medium,
            ref position,
        } => (
            Some(match dir {
                Direction::Right => medium + 1,
                Direction::Left => medium,
            }),
            position.clone(),
        ),
    };
    let mut hop = ExactHop {
        direction: dir,
        target: None,
        escape_at: None,
        length: Exact::zero(),
        factor: Exact::one(),
        absorbed: Vec::new(),
        observers: Vec::new(),
    };
    if let (None, HopStart::Interface(j)) = (next, &from) {
        hop.escape_at = Some(*j);
        return hop;
    }
    while let Some(k) = next {
        // Cross the medium between `position` and interface k.
        let medium = match dir {
            Direction::Right => k - 1,
            Direction::Left => k,
        };
        let end = interfaces[k].position.clone();
        let index = &media[medium].index;
        // Observers strictly between position and end, in order of travel.
        let mut passed: Vec<(usize, Exact)> = world
            .observers()
            .iter()
            .enumerate()
            .filter(|(_, o)| match dir {
                Direction::Right => o.position > position && o.position < end,
                Direction::Left => o.position < position && o.position > end,
            })
            .map(|(i, o)| (i, o.position.clone()))
            .collect();
        passed.sort_by(|a, b| match dir {
            Direction::Right => a.1.cmp(&b.1),
            Direction::Left => b.1.cmp(&a.1),
        });
        for (i, x) in passed {
            let observer = &world.observers()[i];
            let sensitivity = *observer.sensitivity().side(dir.arrival_side());
            let distance = index.clone() * (x - &position).abs();
            if !sensitivity.is_zero() {
                hop.observers.push((
                    i,
                    hop.length.clone() + distance,
                    hop.factor.clone() * sensitivity.clone(),
                ));
            }
        }
        let a = &media[medium].transmittance;
        if !a.is_one() {
            hop.absorbed.push((
                medium,
                hop.length.clone(),
                hop.factor.clone() * (Exact::one() - a.clone()),
            ));
            hop.factor *= a;
        }
        hop.length += &(index.clone() * (end.clone() - &position).abs());
        position = end;
        if is_real(&world.kernels()[k]) {
            hop.target = Some(k);
            return hop;
        }
        // A virtual interface: pass through, or leave the world if it is the last one.
        next = match dir {
            Direction::Right => (k + 1 < n).then_some(k + 1),
            Direction::Left => k.checked_sub(1),
        };
        if next.is_none() {
            hop.escape_at = Some(k);
        }
    }
    hop
}

#[derive(Debug, Clone)]
enum HopStart {
    Interface(usize),
    Point { medium: usize, position: Exact },
}

/// The exact hops of every real interface (per direction), and of every emission
/// (emitter index, start time, hop, energy).
pub(crate) type ExactEmission = (usize, Exact, ExactHop, Exact);

/// Precomputes every `Propagate` step of a world in exact arithmetic.
pub(crate) fn exact_hops(world: &World) -> (Vec<[Option<ExactHop>; 2]>, Vec<ExactEmission>) {
    let mut hops = Vec::new();
    for (j, k) in world.kernels().iter().enumerate() {
        if is_real(k) {
            hops.push([
                Some(exact_hop(world, HopStart::Interface(j), Direction::Left)),
                Some(exact_hop(world, HopStart::Interface(j), Direction::Right)),
            ]);
        } else {
            hops.push([None, None]);
        }
    }
    let mut emissions = Vec::new();
    for (index, e) in world.emitters().iter().enumerate() {
        let medium = world
            .medium_at(&e.position)
            .expect("validated: emitters lie inside a medium");
        for (dir, energy) in [
            (Direction::Left, &e.to_left),
            (Direction::Right, &e.to_right),
        ] {
            if energy.is_zero() {
                continue;
            }
            let hop = exact_hop(
                world,
                HopStart::Point {
                    medium,
                    position: e.position.clone(),
                },
                dir,
            );
            emissions.push((index, e.start_time.clone(), hop, energy.clone()));
        }
    }
    (hops, emissions)
}
