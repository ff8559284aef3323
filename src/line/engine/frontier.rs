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
    /// A radix heap of unmerged entries keyed by their tick offset from `origin`, for
    /// fixed-width ticks on fine quanta: entries that meet are merged when their time comes,
    /// as in the ring.
    Radix {
        heap: RadixHeap<Entry<W>>,
        origin: T,
    },
    /// A heap of keys and a map of merged weights (arbitrary-precision ticks).
    Heap {
        heap: BinaryHeap<Reverse<Key<T>>>,
        map: FxHashMap<Key<T>, W>,
    },
}

/// A monotone priority queue on `u128` keys (a radix heap): every key pushed is at least the
/// last minimum taken, which holds for times since hops have positive lengths. Bucket 0
/// holds the keys equal to the last minimum, bucket i the keys whose highest bit differing
/// from it is bit i − 1. Finding the next minimum empties the lowest non-empty bucket into
/// lower ones, so each entry moves at most 128 times, and in practice a few: the cost of an
/// entry does not grow with the number of entries, nor with the quantum's resolution beyond
/// the logarithm of a hop's length in ticks.
pub(super) struct RadixHeap<E> {
    last: u128,
    buckets: Vec<Vec<(u128, E)>>,
    len: usize,
    spare: Vec<(u128, E)>,
}

impl<E> RadixHeap<E> {
    fn new(origin: u128) -> Self {
        Self {
            last: origin,
            buckets: (0..=128).map(|_| Vec::new()).collect(),
            len: 0,
            spare: Vec::new(),
        }
    }

    #[inline]
    fn bucket(&self, key: u128) -> usize {
        (128 - (key ^ self.last).leading_zeros()) as usize
    }

    #[inline]
    fn push(&mut self, key: u128, e: E) {
        debug_assert!(key >= self.last, "radix heap keys are monotone");
        let b = self.bucket(key);
        self.buckets[b].push((key, e));
        self.len += 1;
    }

    /// The smallest key, after moving its entries to bucket 0.
    fn min_key(&mut self) -> Option<u128> {
        if self.len == 0 {
            return None;
        }
        if self.buckets[0].is_empty() {
            let i = self.buckets.iter().position(|b| !b.is_empty())?;
            let min = self.buckets[i].iter().map(|(k, _)| *k).min()?;
            self.last = min;
            std::mem::swap(&mut self.spare, &mut self.buckets[i]);
            let mut moved = std::mem::take(&mut self.spare);
            for (k, e) in moved.drain(..) {
                let b = self.bucket(k);
                self.buckets[b].push((k, e));
            }
            self.spare = moved;
        }
        Some(self.last)
    }

    fn iter(&self) -> impl Iterator<Item = &E> {
        self.buckets.iter().flatten().map(|(_, e)| e)
    }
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

    /// A radix heap of tick offsets from `origin` (the earliest start).
    pub(super) fn radix(origin: T) -> Self {
        Frontier {
            queue: Queue::Radix {
                heap: RadixHeap::new(0),
                origin,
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
            Queue::Radix { heap, origin } => {
                let key = ticks
                    .radix_key(origin)
                    .expect("radix frontiers use fixed-width ticks after their origin");
                self.settlements += e.is_settlement() as usize;
                heap.push(key, e);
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
            Queue::Radix { heap, origin } => {
                heap.min_key().and_then(|k| T::from_radix_key(origin, k))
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
                merge_sorted(arith, bucket.drain(..), out);
            }
            Queue::Radix { heap, origin } => {
                debug_assert_eq!(Some(heap.last), ticks.radix_key(origin));
                let bucket = &mut heap.buckets[0];
                heap.len -= bucket.len();
                self.settlements -= bucket.iter().filter(|e| e.1.is_settlement()).count();
                merge_sorted(arith, bucket.drain(..).map(|(_, e)| e), out);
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
            Queue::Radix { heap, .. } => heap.len,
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
            Queue::Radix { heap, .. } => heap
                .iter()
                .map(|e| (e.bounces, e.weight.clone()))
                .collect(),
            Queue::Heap { map, .. } => map.iter().map(|(k, w)| (k.3, w.clone())).collect(),
        }
    }
}

/// Sorts `entries` (all of one time) by (site, kind, bounces) into `out`, merging those
/// that meet: the same site, kind and bounce count.
fn merge_sorted<W, A: Arith<W = W>>(
    arith: &A,
    entries: impl Iterator<Item = Entry<W>>,
    out: &mut Vec<Entry<W>>,
) {
    let start = out.len();
    out.extend(entries);
    out[start..].sort_unstable_by_key(|e| (e.site, e.kind, e.bounces));
    let mut kept = start;
    for i in start..out.len() {
        if kept > start {
            let (done, rest) = out.split_at_mut(i);
            let last = &mut done[kept - 1];
            let e = &rest[0];
            if last.site == e.site && last.kind == e.kind && last.bounces == e.bounces {
                arith.add(&mut last.weight, &e.weight);
                continue;
            }
        }
        out.swap(kept, i);
        kept += 1;
    }
    out.truncate(kept);
}
