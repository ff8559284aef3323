//! The frontier of live wavefronts: a calendar ring on coarse quanta, a heap otherwise.

use super::arith::Arith;
use super::ticks::Tick;
use num_bigint::BigInt;
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

/// A live wavefront: where it arrives, from which side, with how many bounces, and its
/// weight. Its time is its bucket's.
#[derive(Debug, Clone)]
pub(super) struct Entry<W> {
    pub(super) interface: u32,
    pub(super) direction: u8,
    pub(super) bounces: u32,
    pub(super) weight: W,
}

/// The largest ring the calendar queue may use (buckets). Finding the next live bucket scans
/// the empty ones, so a ring pays off only when hops span few ticks (a coarse time quantum);
/// worlds on fine quanta use the heap, whose cost does not depend on the quantum.
pub(super) const MAX_RING: i64 = 1 << 16;

pub(super) enum Frontier<W, T> {
    /// Per-tick buckets covering [base, base + len): every live wavefront is in the window.
    Ring {
        buckets: Vec<Vec<Entry<W>>>,
        base: i64,
        pending: usize,
    },
    /// A heap of keys and a map of merged weights.
    Heap {
        heap: BinaryHeap<Reverse<(T, u32, u8, u32)>>,
        map: FxHashMap<(T, u32, u8, u32), W>,
    },
}

impl<W: Clone, T: Tick> Frontier<W, T> {
    pub(super) fn push<A: Arith<W = W>>(&mut self, arith: &A, ticks: T, e: Entry<W>) {
        match self {
            Frontier::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                buckets[t.rem_euclid(n) as usize].push(e);
                *pending += 1;
            }
            Frontier::Heap { heap, map } => {
                let key = (ticks, e.interface, e.direction, e.bounces);
                match map.get_mut(&key) {
                    Some(w) => arith.add(w, &e.weight),
                    None => {
                        map.insert(key.clone(), e.weight);
                        heap.push(Reverse(key));
                    }
                }
            }
        }
    }

    /// The time of the earliest live wavefront.
    pub(super) fn next_time(&mut self) -> Option<T> {
        match self {
            Frontier::Ring {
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
            Frontier::Heap { heap, .. } => heap.peek().map(|Reverse(k)| k.0.clone()),
        }
    }

    /// Removes every wavefront at `ticks` (the earliest time), merged and sorted.
    pub(super) fn take<A: Arith<W = W>>(&mut self, arith: &A, ticks: &T, out: &mut Vec<Entry<W>>) {
        out.clear();
        match self {
            Frontier::Ring {
                buckets, pending, ..
            } => {
                let t = ticks.as_i64().expect("ring frontiers use i64 ticks");
                let n = buckets.len() as i64;
                let bucket = &mut buckets[t.rem_euclid(n) as usize];
                *pending -= bucket.len();
                bucket.sort_unstable_by_key(|e| (e.interface, e.direction, e.bounces));
                for e in bucket.drain(..) {
                    match out.last_mut() {
                        Some(last)
                            if last.interface == e.interface
                                && last.direction == e.direction
                                && last.bounces == e.bounces =>
                        {
                            arith.add(&mut last.weight, &e.weight)
                        }
                        _ => out.push(e),
                    }
                }
            }
            Frontier::Heap { heap, map } => {
                while let Some(Reverse(k)) = heap.peek() {
                    if k.0 != *ticks {
                        break;
                    }
                    let Reverse(k) = heap.pop().expect("peeked");
                    let weight = map.remove(&k).expect("queued keys are live");
                    out.push(Entry {
                        interface: k.1,
                        direction: k.2,
                        bounces: k.3,
                        weight,
                    });
                }
            }
        }
    }

    pub(super) fn len(&self) -> usize {
        match self {
            Frontier::Ring { pending, .. } => *pending,
            Frontier::Heap { map, .. } => map.len(),
        }
    }

    /// Every live wavefront's (bounces, weight).
    pub(super) fn weights(&self) -> Vec<(u32, W)> {
        match self {
            Frontier::Ring { buckets, .. } => buckets
                .iter()
                .flatten()
                .map(|e| (e.bounces, e.weight.clone()))
                .collect(),
            Frontier::Heap { map, .. } => map.iter().map(|(k, w)| (k.3, w.clone())).collect(),
        }
    }
}
