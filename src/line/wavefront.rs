//! The explicit, unmerged wavefront tree: who spawned whom, at what time and weight.
//!
//! [`crate::line::render`] merges wavefronts that meet; this module does not. It follows every path
//! separately, which costs time exponential in the bounce count, so it is meant for small
//! depths: figures of the seed's "wavefront tree", and an independent check of the merged
//! propagation ([`unmerged_render`] must give the same exact trains as [`crate::line::render`]).

use crate::line::propagate::{exact_hops, Direction, ExactHop};
use crate::line::world::{ScatteringKernel, World};
use crate::response::{LayeredImpulse, LayeredTrain};
use crate::scalar::{Exact, Scalar};
use crate::sided::TwoSided;
use crate::transport::TransportError;
use num_traits::Zero;
use serde::{Deserialize, Serialize};

/// What happened at a node of the wavefront tree.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum WavefrontEvent {
    /// A pulse left an emitter (a root of the tree).
    Emitted {
        /// The emitter's index.
        emitter: usize,
    },
    /// The parent was reflected at an interface.
    Reflected {
        /// The interface's index.
        interface: usize,
    },
    /// The parent was transmitted through an interface.
    Transmitted {
        /// The interface's index.
        interface: usize,
    },
    /// The parent passed an observer, which read this weight (a leaf).
    Observed {
        /// The observer's index.
        observer: usize,
    },
    /// The parent left the world at an interface (a leaf).
    Escaped {
        /// The interface's index.
        interface: usize,
    },
    /// The parent reached an interface at the bounce limit and was not scattered (a leaf).
    Held {
        /// The interface's index.
        interface: usize,
    },
}

/// One node of the wavefront tree.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WavefrontNode {
    /// Its index in [`WavefrontTree::nodes`].
    pub id: usize,
    /// The wavefront that spawned it (`None` for emissions).
    pub parent: Option<usize>,
    /// What happened.
    pub event: WavefrontEvent,
    /// When it happened.
    #[serde(with = "crate::scalar::serde_exact")]
    pub time: Exact,
    /// Where it happened.
    #[serde(with = "crate::scalar::serde_exact")]
    pub position: Exact,
    /// The energy of the new wavefront (for leaves: the energy read, escaped or held).
    #[serde(with = "crate::scalar::serde_exact")]
    pub weight: Exact,
    /// Its bounce count.
    pub bounces: u32,
    /// The direction the new wavefront travels.
    pub direction: Direction,
}

/// The explicit wavefront tree of a world up to a bounce limit.
///
/// # Example
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{wavefront_tree, WavefrontEvent, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let tree = wavefront_tree(&world, 1, 1000).unwrap();
/// // Two emissions, each reflected once at a wall (T = 0, so no transmissions).
/// let reflections = tree.nodes.iter().filter(|n| matches!(n.event, WavefrontEvent::Reflected { .. })).count();
/// assert_eq!(reflections, 2);
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WavefrontTree {
    /// The bounce limit the tree was grown to.
    pub max_bounces: u32,
    /// The nodes, parents before children.
    pub nodes: Vec<WavefrontNode>,
}

impl WavefrontTree {
    /// The children of a node.
    pub fn children(&self, id: usize) -> impl Iterator<Item = &WavefrontNode> {
        self.nodes.iter().filter(move |n| n.parent == Some(id))
    }
}

/// Grows the explicit wavefront tree of `world` up to `max_bounces` scatterings, with at most
/// `max_nodes` nodes, within the default memory budget
/// ([`crate::transport::DEFAULT_MAX_MEMORY`]; see [`wavefront_tree_within`]).
pub fn wavefront_tree(
    world: &World,
    max_bounces: u32,
    max_nodes: usize,
) -> Result<WavefrontTree, TransportError> {
    wavefront_tree_within(
        world,
        max_bounces,
        max_nodes,
        Some(crate::transport::DEFAULT_MAX_MEMORY),
    )
}

/// Estimated bytes of one tree node beyond its numbers' digits: the node, its frontier
/// entry and its JSON text.
const NODE_BYTES: u64 = 1024;

/// Estimated bytes of one node: [`NODE_BYTES`] plus four times the digits of its time,
/// position and weight (held in the node, the frontier and the text).
fn node_bytes(node: &WavefrontNode) -> u64 {
    let digits = |x: &Exact| (x.numer().bits() + x.denom().bits()).div_ceil(8);
    NODE_BYTES + 4 * (digits(&node.time) + digits(&node.position) + digits(&node.weight))
}

/// [`wavefront_tree`] with an explicit memory budget in bytes (`None`: none): a tree whose
/// estimated size (nodes, frontier and JSON text) would exceed it is refused with
/// [`TransportError::TreeOverMemory`] before it is allocated.
///
/// ```
/// use tprf::{parse_exact as q};
/// use tprf::line::{wavefront_tree_within, WorldSpec, Interface, Emitter};
/// // A half-silvered plate between two mirrors: every hit on the plate doubles the tree.
/// let world = WorldSpec::new("cavity")
///     .interface(Interface::partial(q("-1")?, q("1")?, q("0")?))
///     .interface(Interface::partial(q("0")?, q("1/2")?, q("1/2")?))
///     .interface(Interface::partial(q("1")?, q("1")?, q("0")?))
///     .emitter(Emitter::new(q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// // 40 bounces would need about 2²⁰ nodes: refused at a 1 MiB budget, long before the
/// // node cap, while 4 bounces fit.
/// assert!(wavefront_tree_within(&world, 4, usize::MAX, Some(1 << 20)).is_ok());
/// let e = wavefront_tree_within(&world, 40, usize::MAX, Some(1 << 20)).unwrap_err();
/// assert!(e.to_string().contains("memory budget"));
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn wavefront_tree_within(
    world: &World,
    max_bounces: u32,
    max_nodes: usize,
    max_memory: Option<u64>,
) -> Result<WavefrontTree, TransportError> {
    let (hops, emissions) = exact_hops(world);
    let bytes = std::cell::Cell::new(0u64);
    let mut nodes: Vec<WavefrontNode> = Vec::new();
    let too_large = TransportError::TreeTooLarge {
        limit: max_nodes,
        max_bounces,
    };
    // Frontier: (node id, hop being travelled, departure time).
    let mut frontier: Vec<(usize, ExactHop, Exact)> = Vec::new();
    for (emitter, start, hop, energy) in emissions {
        let id = nodes.len();
        nodes.push(WavefrontNode {
            id,
            parent: None,
            event: WavefrontEvent::Emitted { emitter },
            time: start.clone(),
            position: world.emitters()[emitter].position.clone(),
            weight: energy,
            bounces: 0,
            direction: hop.direction,
        });
        frontier.push((id, hop, start));
    }
    let mut head = 0;
    while head < frontier.len() {
        let (parent, hop, departed) = frontier[head].clone();
        head += 1;
        let weight = nodes[parent].weight.clone();
        let bounces = nodes[parent].bounces;
        // Appends a node, giving it the next id.
        let push = |nodes: &mut Vec<WavefrontNode>, mut node: WavefrontNode| {
            if nodes.len() >= max_nodes {
                return Err(too_large.clone());
            }
            bytes.set(bytes.get().saturating_add(node_bytes(&node)));
            if let Some(limit) = max_memory.filter(|&m| bytes.get() > m) {
                return Err(TransportError::TreeOverMemory {
                    limit,
                    nodes: nodes.len(),
                    max_bounces,
                });
            }
            node.id = nodes.len();
            nodes.push(node);
            Ok(nodes.len() - 1)
        };
        for (o, length, factor) in &hop.observers {
            push(
                &mut nodes,
                WavefrontNode {
                    id: 0,
                    parent: Some(parent),
                    event: WavefrontEvent::Observed { observer: *o },
                    time: departed.clone() + length.clone(),
                    position: world.observers()[*o].position.clone(),
                    weight: weight.clone() * factor.clone(),
                    bounces,
                    direction: hop.direction,
                },
            )?;
        }
        let arriving = weight * hop.factor.clone();
        let time = departed.clone() + hop.length.clone();
        let Some(k) = hop.target else {
            let j = hop
                .escape_at
                .expect("a hop without a target leaves the world");
            push(
                &mut nodes,
                WavefrontNode {
                    id: 0,
                    parent: Some(parent),
                    event: WavefrontEvent::Escaped { interface: j },
                    time,
                    position: world.interfaces()[j].position.clone(),
                    weight: arriving,
                    bounces,
                    direction: hop.direction,
                },
            )?;
            continue;
        };
        let position = world.interfaces()[k].position.clone();
        let leaf = |event| WavefrontNode {
            id: 0,
            parent: Some(parent),
            event,
            time: time.clone(),
            position: position.clone(),
            weight: arriving.clone(),
            bounces,
            direction: hop.direction,
        };
        match &world.kernels()[k] {
            ScatteringKernel::Escape => {
                push(&mut nodes, leaf(WavefrontEvent::Escaped { interface: k }))?;
            }
            ScatteringKernel::Identity => unreachable!("hops end at real interfaces"),
            ScatteringKernel::Scatter(sides) => {
                if bounces >= max_bounces {
                    push(&mut nodes, leaf(WavefrontEvent::Held { interface: k }))?;
                    continue;
                }
                let side = sides.side(hop.direction.arrival_side());
                let children = [
                    (
                        &side.reflectance,
                        hop.direction.reversed(),
                        WavefrontEvent::Reflected { interface: k },
                    ),
                    (
                        &side.transmittance,
                        hop.direction,
                        WavefrontEvent::Transmitted { interface: k },
                    ),
                ];
                for (coefficient, direction, event) in children {
                    if coefficient.is_zero() {
                        continue;
                    }
                    let id = push(
                        &mut nodes,
                        WavefrontNode {
                            id: 0,
                            parent: Some(parent),
                            event,
                            time: time.clone(),
                            position: position.clone(),
                            weight: arriving.clone() * coefficient.clone(),
                            bounces: bounces + 1,
                            direction,
                        },
                    )?;
                    let next = hops[k][direction.index()]
                        .clone()
                        .expect("real interfaces have hops");
                    frontier.push((id, next, time.clone()));
                }
            }
        }
    }
    Ok(WavefrontTree { max_bounces, nodes })
}

/// What [`unmerged_render`] found.
#[derive(Debug, Clone, PartialEq)]
pub struct UnmergedRender<S> {
    /// One layered train per observer, in the world's order (exact times, weights in `S`).
    pub trains: Vec<LayeredTrain<Exact, S>>,
    /// Arrivals at real interfaces processed: one per path prefix, with no merging.
    pub events: u64,
    /// Whether the event limit stopped the walk before the bounce limit was reached.
    pub truncated: bool,
}

/// Sums the Neumann series path by path, without merging, up to `max_bounces` scatterings
/// and at most `max_events` arrivals. Exponential in `max_bounces`: for checks and for the
/// merged-versus-naive benchmark.
///
/// # Example
/// ```
/// use tprf::{Budget, Exact, parse_exact as q};
/// use tprf::line::{render, unmerged_render, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("stack")
///     .interface(Interface::virtual_at(q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/3")?, q("2/3")?))
///     .interface(Interface::partial(q("2")?, q("1/4")?, q("3/4")?))
///     .emitter(Emitter::new(q("1/2")?, q("0")?, q("1")?))
///     .observer(Observer::new("o", q("1/4")?, q("0")?, q("1")?))
///     .build().unwrap();
/// let naive = unmerged_render::<Exact>(&world, 6, 1_000_000);
/// let merged = render::<Exact>(&world, &Budget::new().with_max_bounces(6)).unwrap();
/// assert_eq!(naive.trains[0], merged.tprfs[0].terms);
/// assert!(naive.events >= merged.stop.events);
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn unmerged_render<S: Scalar>(
    world: &World,
    max_bounces: u32,
    max_events: u64,
) -> UnmergedRender<S> {
    let (hops, emissions) = exact_hops(world);
    let convert = |h: &ExactHop| SHop::<S> {
        travel: h.direction,
        target: h.target,
        length: h.length.clone(),
        factor: S::from_exact(&h.factor),
        observers: h
            .observers
            .iter()
            .map(|(o, l, f)| (*o, l.clone(), S::from_exact(f)))
            .collect(),
    };
    let shops: Vec<[Option<SHop<S>>; 2]> = hops
        .iter()
        .map(|pair| [pair[0].as_ref().map(convert), pair[1].as_ref().map(convert)])
        .collect();
    let sides: Vec<Option<TwoSided<(S, S)>>> = world
        .kernels()
        .iter()
        .map(|k| match k {
            ScatteringKernel::Scatter(sides) => Some(sides.as_ref().map(|c| {
                (
                    S::from_exact(&c.reflectance),
                    S::from_exact(&c.transmittance),
                )
            })),
            _ => None,
        })
        .collect();
    let mut walk = Walk {
        hops: &shops,
        sides: &sides,
        max_bounces,
        max_events,
        events: 0,
        truncated: false,
        seen: vec![Vec::new(); world.observers().len()],
    };
    for (_, start, hop, energy) in &emissions {
        walk.depart(&convert(hop), start.clone(), 0, S::from_exact(energy));
    }
    UnmergedRender {
        trains: walk
            .seen
            .into_iter()
            .map(LayeredTrain::from_terms)
            .collect(),
        events: walk.events,
        truncated: walk.truncated,
    }
}

struct SHop<S> {
    travel: Direction,
    target: Option<usize>,
    length: Exact,
    factor: S,
    observers: Vec<(usize, Exact, S)>,
}

struct Walk<'a, S> {
    hops: &'a [[Option<SHop<S>>; 2]],
    sides: &'a [Option<TwoSided<(S, S)>>],
    max_bounces: u32,
    max_events: u64,
    events: u64,
    truncated: bool,
    seen: Vec<Vec<LayeredImpulse<Exact, S>>>,
}

impl<S: Scalar> Walk<'_, S> {
    fn depart(&mut self, hop: &SHop<S>, time: Exact, bounces: u32, weight: S) {
        for (o, length, factor) in &hop.observers {
            self.seen[*o].push(LayeredImpulse {
                time: time.clone() + length.clone(),
                bounces,
                weight: weight.clone() * factor.clone(),
            });
        }
        let Some(k) = hop.target else { return };
        if self.events >= self.max_events {
            self.truncated = true;
            return;
        }
        self.events += 1;
        let Some(sides) = &self.sides[k] else { return };
        if bounces >= self.max_bounces {
            return;
        }
        let arriving = weight * hop.factor.clone();
        let arrival = time + hop.length.clone();
        let (r, t) = sides.side(hop.travel.arrival_side());
        let hops = self.hops;
        if !r.is_zero() {
            let back = hops[k][hop.travel.reversed().index()]
                .as_ref()
                .expect("real");
            self.depart(
                back,
                arrival.clone(),
                bounces + 1,
                arriving.clone() * r.clone(),
            );
        }
        if !t.is_zero() {
            let on = hops[k][hop.travel.index()].as_ref().expect("real");
            self.depart(on, arrival, bounces + 1, arriving * t.clone());
        }
    }
}
