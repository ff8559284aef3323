//! The frontier of live wavefronts: a calendar ring on coarse quanta, a heap otherwise.

use super::arith::Arith;
use super::ticks::Tick;
use num_bigint::BigInt;
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// What a frontier entry is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(super) enum Kind {
    /// A wavefront arriving at the real interface `site`, travelling in the direction of
    /// this index (0 left, 1 right).
    Arrival(u8),
    /// Energy that medium `site` absorbs: the wavefront enters the medium at this time.
    Absorbed,
    /// Energy that leaves the world through interface `site` at this time.
    Escaped,
}

/// A frontier entry: a live wavefront (where it arrives, from which side, with how many
/// bounces, and its weight), or a settlement, energy that reaches a medium or the outside
/// at a later time than the event that sent it (behind virtual interfaces). Its time is its
/// bucket's. Settlements are booked when the run's time reaches them, so at a stop the
/// energy still on its way to them is in flight.
#[derive(Debug, Clone)]
pub(super) struct Entry<W> {
    pub(super) site: u32,
    pub(super) kind: Kind,
    pub(super) bounces: u32,
    pub(super) weight: W,
}

impl<W> Entry<W> {
    /// Whether this is a settlement rather than a wavefront.
    pub(super) fn is_settlement(&self) -> bool {
        !matches!(self.kind, Kind::Arrival(_))
    }
}

/// The largest ring the calendar queue may use (buckets). Finding the next live bucket scans
/// the empty ones, so a ring pays off only when hops span few ticks (a coarse time quantum);
/// worlds on fine quanta use the heap, whose cost does not depend on the quantum.
pub(super) const MAX_RING: i64 = 1 << 16;

/// The key of an entry in the heap: (time, site, kind, bounces).
type Key<T> = (T, u32, Kind, u32);

/// The live wavefronts and pending settlements, in time order.
pub(super) struct Frontier<W, T> {
    queue: Queue<W, T>,
    /// How many of the entries are settlements (not counted as live wavefronts).
    settlements: usize,
}

enum Queue<W, T> {
    /// Per-tick buckets covering [base, base + len): every entry is in the window.
    Ring {
        buckets: Vec<Vec<Entry<W>>>,
        base: i64,
        pending: usize,
    },
    /// A heap of keys and a map of merged weights.
    Heap {
        heap: BinaryHeap<Reverse<Key<T>>>,
        map: FxHashMap<Key<T>, W>,
    },
}

impl<W: Clone, T: Tick> Frontier<W, T> {
    /// A calendar ring of `buckets` per-tick buckets starting at tick `base`.
    pub(super) fn ring(buckets: usize, base: i64) -> Self {
        Frontier {
            queue: Queue::Ring {
                buckets: (0..buckets).map(|_| Vec::new()).collect(),
                base,
                pending: 0,
            },
            settlements: 0,
        }
    }

    /// A binary heap with a hash map.
    pub(super) fn heap() -> Self {
        Frontier {
            queue: Queue::Heap {
                heap: BinaryHeap::new(),
                map: FxHashMap::default(),
            },
            settlements: 0,
        }
    }

    pub(super) fn push<A: Arith<W = W>>(&mut self, arith: &A, ticks: T, e: Entry<W>) {
        match &mut self.queue {
            Queue::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                self.settlements += e.is_settlement() as usize;
                buckets[t.rem_euclid(n) as usize].push(e);
                *pending += 1;
            }
            Queue::Heap { heap, map } => {
                let key = (ticks, e.site, e.kind, e.bounces);
                match map.get_mut(&key) {
                    Some(w) => arith.add(w, &e.weight),
                    None => {
                        self.settlements += e.is_settlement() as usize;
                        map.insert(key.clone(), e.weight);
                        heap.push(Reverse(key));
                    }
                }
            }
        }
    }

    /// The time of the earliest entry.
    pub(super) fn next_time(&mut self) -> Option<T> {
        match &mut self.queue {
            Queue::Ring {
                buckets,
                base,
                pending,
            } => {
                if *pending == 0 {
                    return None;
                }
                let n = buckets.len() as i64;
                while buckets[base.rem_euclid(n) as usize].is_empty() {
                    *base += 1;
                }
                T::from_big(&BigInt::from(*base))
            }
            Queue::Heap { heap, .. } => heap.peek().map(|Reverse(k)| k.0.clone()),
        }
    }

    /// Removes every entry at `ticks` (the earliest time), merged and sorted by (site, kind,
    /// bounces).
    pub(super) fn take<A: Arith<W = W>>(&mut self, arith: &A, ticks: &T, out: &mut Vec<Entry<W>>) {
        out.clear();
        match &mut self.queue {
            Queue::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                let bucket = &mut buckets[t.rem_euclid(n) as usize];
                *pending -= bucket.len();
                self.settlements -= bucket.iter().filter(|e| e.is_settlement()).count();
                bucket.sort_unstable_by_key(|e| (e.site, e.kind, e.bounces));
                for e in bucket.drain(..) {
                    match out.last_mut() {
                        Some(last)
                            if last.site == e.site
                                && last.kind == e.kind
                                && last.bounces == e.bounces =>
                        {
                            arith.add(&mut last.weight, &e.weight)
                        }
                        _ => out.push(e),
                    }
                }
            }
            Queue::Heap { heap, map } => {
                while let Some(Reverse(k)) = heap.peek() {
                    if k.0 != *ticks {
                        break;
                    }
                    let Reverse(k) = heap.pop().expect("peeked");
                    let weight = map.remove(&k).expect("queued keys are live");
                    let e = Entry {
                        site: k.1,
                        kind: k.2,
                        bounces: k.3,
                        weight,
                    };
                    self.settlements -= e.is_settlement() as usize;
                    out.push(e);
                }
            }
        }
    }

    /// The number of live wavefronts (entries that are not settlements).
    pub(super) fn wavefronts(&self) -> usize {
        let entries = match &self.queue {
            Queue::Ring { pending, .. } => *pending,
            Queue::Heap { map, .. } => map.len(),
        };
        entries - self.settlements
    }

    /// Every entry's (bounces, weight): the energy in flight.
    pub(super) fn weights(&self) -> Vec<(u32, W)> {
        match &self.queue {
            Queue::Ring { buckets, .. } => buckets
                .iter()
                .flatten()
                .map(|e| (e.bounces, e.weight.clone()))
                .collect(),
            Queue::Heap { map, .. } => map.iter().map(|(k, w)| (k.3, w.clone())).collect(),
        }
    }
}
