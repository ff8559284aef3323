//! The frontier of live wavefronts: a calendar ring for fixed-width ticks, a heap for
//! arbitrary-precision ones.

use super::arith::Arith;
use super::ticks::Tick;
use num_bigint::BigInt;
use num_traits::ToPrimitive;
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
/// at a later time than the event that sent it (behind virtual interfaces). Settlements are
/// booked when the run's time reaches them, so at a stop the energy still on its way to
/// them is in flight.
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

/// The most slots the calendar ring spans per hop: the slot width (a power of two of ticks)
/// is chosen so that the longest hop plus the spread of start times covers at most this
/// many slots. On a coarse quantum a slot is one tick; on a fine one (positions written as
/// long decimals) a slot holds 2^shift ticks, so the ring's size, and the number of slots a
/// run scans, depend on the world's times and not on the quantum's resolution.
pub(super) const RING_SLOTS: u32 = 12;

/// The key of an entry in the heap: (time, site, kind, bounces).
type Key<T> = (T, u32, Kind, u32);

/// The live wavefronts and pending settlements, in time order.
pub(super) struct Frontier<W, T> {
    queue: Queue<W, T>,
    /// How many of the entries are settlements (not counted as live wavefronts).
    settlements: usize,
}

/// One slot of the ring: its entries with their ticks, and whether they are sorted by
/// decreasing (time, site, kind, bounces) (so the earliest are at the end).
struct Slot<W, T> {
    entries: Vec<(T, Entry<W>)>,
    sorted: bool,
}

enum Queue<W, T> {
    /// A calendar ring of slots of 2^`shift` ticks each: the entry of tick t is in slot
    /// ⌊t / 2^shift⌋ mod len. Every entry is less than `len` slots after the current slot
    /// `current`, so a slot holds the entries of one stretch of 2^shift ticks. Entries that
    /// meet (same time, site, kind and bounce count) are merged when their time comes.
    Ring {
        slots: Vec<Slot<W, T>>,
        mask: u64,
        shift: u32,
        current: u64,
        pending: usize,
    },
    /// A heap of keys and a map of merged weights (arbitrary-precision ticks).
    Heap {
        heap: BinaryHeap<Reverse<Key<T>>>,
        map: FxHashMap<Key<T>, W>,
    },
}

/// The ring's layout for a run whose longest hop plus spread of start times is `span` ticks:
/// (shift, number of slots). The slot width 2^shift is the smallest that puts the span in at
/// most 2^[`RING_SLOTS`] slots, and the ring has two slots more than the span covers (an
/// entry is at most a span after the current slot's start), rounded up to a power of two.
pub(super) fn ring_layout(span: &BigInt) -> (u32, usize) {
    let bits = span.bits() as u32;
    let shift = bits.saturating_sub(RING_SLOTS);
    let covered: BigInt = span >> shift as usize;
    // Below 2^RING_SLOTS by the choice of the shift.
    let covered = covered.to_usize().unwrap_or(1 << RING_SLOTS);
    let slots = (covered + 2).next_power_of_two();
    (shift, slots)
}

impl<W: Clone, T: Tick> Frontier<W, T> {
    /// A calendar ring of `slots` slots (a power of two) of 2^`shift` ticks, starting at the
    /// slot of tick `start` (the earliest start).
    pub(super) fn ring(shift: u32, slots: usize, start: &T) -> Self {
        debug_assert!(slots.is_power_of_two());
        Frontier {
            queue: Queue::Ring {
                slots: (0..slots)
                    .map(|_| Slot {
                        entries: Vec::new(),
                        sorted: true,
                    })
                    .collect(),
                mask: slots as u64 - 1,
                shift,
                current: start.slot(shift),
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
                slots,
                mask,
                shift,
                pending,
                ..
            } => {
                let slot = &mut slots[(ticks.slot(*shift) & *mask) as usize];
                self.settlements += e.is_settlement() as usize;
                slot.sorted = slot.entries.is_empty();
                slot.entries.push((ticks, e));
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
                slots,
                mask,
                current,
                pending,
                ..
            } => {
                if *pending == 0 {
                    return None;
                }
                while slots[(*current & *mask) as usize].entries.is_empty() {
                    *current = current.wrapping_add(1);
                }
                let slot = &mut slots[(*current & *mask) as usize];
                if !slot.sorted {
                    slot.entries.sort_unstable_by(|a, b| {
                        (&b.0, b.1.site, b.1.kind, b.1.bounces).cmp(&(
                            &a.0,
                            a.1.site,
                            a.1.kind,
                            a.1.bounces,
                        ))
                    });
                    slot.sorted = true;
                }
                slot.entries.last().map(|e| e.0.clone())
            }
            Queue::Heap { heap, .. } => heap.peek().map(|Reverse(k)| k.0.clone()),
        }
    }

    /// Removes every entry at `ticks` (the earliest time, as [`Frontier::next_time`] just
    /// said), merged and sorted by (site, kind, bounces).
    pub(super) fn take<A: Arith<W = W>>(&mut self, arith: &A, ticks: &T, out: &mut Vec<Entry<W>>) {
        out.clear();
        match &mut self.queue {
            Queue::Ring {
                slots,
                mask,
                current,
                pending,
                ..
            } => {
                let slot = &mut slots[(*current & *mask) as usize];
                debug_assert!(slot.sorted, "next_time sorts the slot");
                while slot.entries.last().is_some_and(|e| e.0 == *ticks) {
                    let Some((_, e)) = slot.entries.pop() else {
                        break;
                    };
                    *pending -= 1;
                    self.settlements -= e.is_settlement() as usize;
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
                    let Some(Reverse(k)) = heap.pop() else {
                        break;
                    };
                    let Some(weight) = map.remove(&k) else {
                        continue;
                    };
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

    /// The number of entries held, wavefronts and settlements (for the memory budget).
    pub(super) fn entries(&self) -> usize {
        match &self.queue {
            Queue::Ring { pending, .. } => *pending,
            Queue::Heap { map, .. } => map.len(),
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
            Queue::Ring { slots, .. } => slots
                .iter()
                .flat_map(|s| &s.entries)
                .map(|(_, e)| (e.bounces, e.weight.clone()))
                .collect(),
            Queue::Heap { map, .. } => map.iter().map(|(k, w)| (k.3, w.clone())).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ring_spans_a_hop_in_at_most_2_to_the_12_slots() {
        // A span of 10 ticks: one tick per slot, 12 slots rounded up to 16.
        assert_eq!(ring_layout(&BigInt::from(10)), (0, 16));
        // 2^12 − 1 ticks still fit one tick per slot: 4097 slots, rounded up to 2^13.
        assert_eq!(ring_layout(&BigInt::from((1 << 12) - 1)), (0, 1 << 13));
        // 10^16 ticks (a hop of 1 on the quantum 10⁻¹⁶) have 54 bits (2^53 < 10^16 < 2^54):
        // slots of 2^42 ticks, ⌊10^16 / 2^42⌋ = 2273 of them, plus two, rounded up to 2^12.
        let (shift, slots) = ring_layout(&BigInt::from(10u64.pow(16)));
        assert_eq!((shift, slots), (42, 1 << 12));
        assert_eq!(10u64.pow(16) >> 42, 2273);
        // The same hop on the quantum 10⁻⁴⁰: 133 bits, the same number of slots.
        let (shift, slots) = ring_layout(&num_traits::pow(BigInt::from(10), 40));
        assert_eq!((shift, slots), (121, 1 << 12));
    }
}
