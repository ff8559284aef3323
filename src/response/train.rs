//! Impulse trains Σ wᵢ δ(t − τᵢ) and their algebra, and the bounce-layered TPRF.
//!
//! A train is generic over its time type `T` ([`Time`]: exact rationals, `f64`, or certified
//! times) and its weight type `W` ([`Scalar`]: exact rationals or `f64`). `W` defaults to `T`,
//! so `ImpulseTrain<Exact>` and `ImpulseTrain<f64>` read as before; the 1D engine in `f64`
//! mode gives `ImpulseTrain<Exact, f64>` (exact times, float weights).
//!
//! An [`ImpulseTrain`] is always in canonical form: sorted by time, terms at *proven* equal
//! times merged, zero weights dropped. Two trains of exact times are equal exactly when they
//! describe the same distribution. For time types that cannot always decide order (certified
//! enclosures), neighbours whose order or equality could not be decided stay separate terms,
//! and [`ImpulseTrain::unresolved`] says how many such pairs there are.
//!
//! A [`LayeredTrain`] keeps each term's bounce count (its Neumann order, the seed's k in
//! Gᵏ R0), so the decomposition of a TPRF into bounce layers is available.

use crate::scalar::{Exact, Scalar};
use crate::time::Time;
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use std::ops::Add;

/// One term w·δ(t − τ) of an impulse train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Impulse<T, W = T> {
    /// The arrival time τ, in optical path length (c = 1).
    pub time: T,
    /// The weight w: the energy carried by the impulse.
    pub weight: W,
}

/// A finite sum of weighted, time-shifted Dirac impulses, Σ wᵢ δ(t − τᵢ), in canonical form.
///
/// # Example
/// ```
/// use tprf::{ImpulseTrain, parse_exact as q};
/// let a = ImpulseTrain::from_pairs([(q("1").unwrap(), q("1/2").unwrap()), (q("0").unwrap(), q("1").unwrap())]);
/// let b = ImpulseTrain::from_pairs([(q("1").unwrap(), q("1/2").unwrap())]);
/// let s = a.sum(&b);
/// // Sorted by time, the two impulses at t = 1 merged into one of weight 1.
/// assert_eq!(s.len(), 2);
/// assert_eq!(s.terms()[1].weight, q("1").unwrap());
/// assert_eq!(s.total_weight(), q("2").unwrap());
/// assert_eq!(s.unresolved(), 0); // rational times always decide
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ImpulseTrain<T, W = T> {
    terms: Vec<Impulse<T, W>>,
    /// Neighbouring pairs whose order or equality the time type could not decide.
    #[serde(skip)]
    unresolved: usize,
}

impl<T: Time, W: Scalar> Default for ImpulseTrain<T, W> {
    fn default() -> Self {
        Self::empty()
    }
}

/// How far back a term looks for a proven-equal partner past undecided or other-layer
/// neighbours (bounds the cost of canonicalising when many enclosures overlap).
const MERGE_LOOKBACK: usize = 256;

/// Sorts items by time and merges runs of proven-equal times with `merge`.
///
/// The sort uses the time type's cheap total order ([`Time::sort_cmp`]); neighbours are then
/// settled with the sound [`Time::compare`]: proven equal → merged, proven out of order →
/// swapped back into place (insertion, which cannot be upset by an inconsistent order),
/// undecided → kept apart and counted. Returns that count.
fn canonicalise<X, T: Time>(
    items: &mut Vec<X>,
    time: impl Fn(&X) -> &T,
    same_key: impl Fn(&X, &X) -> bool,
    mut merge: impl FnMut(&mut X, X),
) -> usize {
    items.sort_by(|a, b| time(a).sort_cmp(time(b)));
    if !T::EXACT {
        // Insertion pass with the sound comparison: fixes any neighbour the cheap order got
        // wrong (possible only for overlapping enclosures).
        for i in 1..items.len() {
            let mut j = i;
            while j > 0 && time(&items[j - 1]).compare(time(&items[j])) == Some(Ordering::Greater) {
                items.swap(j - 1, j);
                j -= 1;
            }
        }
    }
    let mut out: Vec<X> = Vec::with_capacity(items.len());
    let mut unresolved = 0;
    for item in items.drain(..) {
        // Merge into the most recent term with the same key at a proven-equal time; with
        // exact times that is always the last one.
        let mut merged = None;
        for (k, prev) in out.iter().enumerate().rev().take(MERGE_LOOKBACK) {
            match time(prev).compare(time(&item)) {
                Some(Ordering::Equal) if same_key(prev, &item) => {
                    merged = Some(k);
                    break;
                }
                Some(Ordering::Equal) => continue,
                Some(_) => break,
                None => {
                    unresolved += 1;
                    continue;
                }
            }
        }
        match merged {
            Some(k) => merge(&mut out[k], item),
            None => out.push(item),
        }
    }
    *items = out;
    unresolved
}

impl<T: Time, W: Scalar> ImpulseTrain<T, W> {
    /// The empty train (the zero distribution).
    pub fn empty() -> Self {
        Self {
            terms: Vec::new(),
            unresolved: 0,
        }
    }

    /// A single impulse `weight`·δ(t − `time`).
    ///
    /// # Example
    /// ```
    /// let d = tprf::ImpulseTrain::impulse(2.0, 0.5);
    /// assert_eq!(d.first_arrival(), Some(&2.0));
    /// ```
    pub fn impulse(time: T, weight: W) -> Self {
        Self::from_impulses(vec![Impulse { time, weight }])
    }

    /// Builds a train from (time, weight) pairs in any order, putting it in canonical form.
    pub fn from_pairs(pairs: impl IntoIterator<Item = (T, W)>) -> Self {
        Self::from_impulses(
            pairs
                .into_iter()
                .map(|(time, weight)| Impulse { time, weight })
                .collect(),
        )
    }

    /// Builds a train from impulses in any order, putting it in canonical form.
    pub fn from_impulses(mut terms: Vec<Impulse<T, W>>) -> Self {
        let unresolved = canonicalise(
            &mut terms,
            |t| &t.time,
            |_, _| true,
            |a, b| a.weight += &b.weight,
        );
        terms.retain(|t| !t.weight.is_zero());
        Self { terms, unresolved }
    }

    /// The terms, sorted by increasing time, none of weight zero.
    pub fn terms(&self) -> &[Impulse<T, W>] {
        &self.terms
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether the train has no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// How many pairs of terms could neither be ordered nor proven equal by the time type
    /// (always 0 for rational and `f64` times). Such terms are kept apart, never merged.
    pub fn unresolved(&self) -> usize {
        self.unresolved
    }

    /// Σ wᵢ: the total energy of the train.
    pub fn total_weight(&self) -> W {
        let mut total = W::zero();
        for t in &self.terms {
            total += &t.weight;
        }
        total
    }

    /// The time of the earliest impulse, if any.
    pub fn first_arrival(&self) -> Option<&T> {
        self.terms.first().map(|t| &t.time)
    }

    /// The sum of two trains (equal times merge).
    pub fn sum(&self, other: &Self) -> Self {
        let mut all = self.terms.clone();
        all.extend(other.terms.iter().cloned());
        Self::from_impulses(all)
    }

    /// Every weight multiplied by `factor`.
    pub fn scale(&self, factor: &W) -> Self {
        if factor.is_zero() {
            return Self::empty();
        }
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.clone(),
                    weight: t.weight.clone() * factor.clone(),
                })
                .collect(),
            unresolved: self.unresolved,
        }
    }

    /// Every time delayed by the rational `delay`: the train of f(t − delay).
    pub fn delayed(&self, delay: &Exact) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.delayed(delay),
                    weight: t.weight.clone(),
                })
                .collect(),
            unresolved: self.unresolved,
        }
    }

    /// The terms with `start ≤ τ < end` (a half-open window, like a histogram bin), decided
    /// soundly against the rational edges; a term whose side of an edge cannot be decided
    /// is left out and counted in the second value.
    pub fn window(&self, start: &Exact, end: &Exact) -> (Self, usize) {
        let mut undecided = 0;
        let terms = self
            .terms
            .iter()
            .filter(
                |t| match (t.time.compare_rational(start), t.time.compare_rational(end)) {
                    (Some(a), Some(b)) => a != Ordering::Less && b == Ordering::Less,
                    _ => {
                        undecided += 1;
                        false
                    }
                },
            )
            .cloned()
            .collect();
        (
            Self {
                terms,
                unresolved: self.unresolved,
            },
            undecided,
        )
    }

    /// The same train with `f64` times and weights.
    pub fn to_f64(&self) -> ImpulseTrain<f64, f64> {
        ImpulseTrain::from_impulses(
            self.terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.nearest_f64(),
                    weight: t.weight.to_f64(),
                })
                .collect(),
        )
    }

    /// The same train with `f64` weights, keeping the times.
    pub fn with_f64_weights(&self) -> ImpulseTrain<T, f64> {
        ImpulseTrain {
            terms: self
                .terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.clone(),
                    weight: t.weight.to_f64(),
                })
                .filter(|t| t.weight != 0.0)
                .collect(),
            unresolved: self.unresolved,
        }
    }

    /// The same train in exact rationals (every finite `f64` is a rational), or `None` if a
    /// time is not rational or a time or weight is not finite.
    pub fn to_exact(&self) -> Option<ImpulseTrain<Exact, Exact>> {
        let mut terms = Vec::with_capacity(self.len());
        for t in &self.terms {
            terms.push(Impulse {
                time: t.time.as_rational()?,
                weight: t.weight.to_exact()?,
            });
        }
        Some(ImpulseTrain::from_impulses(terms))
    }
}

impl<T: Time + Add<Output = T>, W: Scalar> ImpulseTrain<T, W> {
    /// Every time delayed by `delay`: the train of f(t − delay).
    ///
    /// # Example
    /// ```
    /// let a = tprf::ImpulseTrain::from_pairs([(1.0, 1.0)]);
    /// assert_eq!(a.shift(&0.5).first_arrival(), Some(&1.5));
    /// ```
    pub fn shift(&self, delay: &T) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.clone() + delay.clone(),
                    weight: t.weight.clone(),
                })
                .collect(),
            unresolved: self.unresolved,
        }
    }

    /// The convolution of two trains: Σᵢⱼ wᵢvⱼ δ(t − τᵢ − σⱼ).
    ///
    /// # Example
    /// ```
    /// use tprf::ImpulseTrain;
    /// // (δ(t) + δ(t−1)) ∗ (δ(t) + δ(t−1)) = δ(t) + 2δ(t−1) + δ(t−2).
    /// let a = ImpulseTrain::from_pairs([(0.0, 1.0), (1.0, 1.0)]);
    /// let c = a.convolve(&a);
    /// let weights: Vec<f64> = c.terms().iter().map(|t| t.weight).collect();
    /// assert_eq!(weights, vec![1.0, 2.0, 1.0]);
    /// ```
    pub fn convolve(&self, other: &Self) -> Self {
        let mut terms = Vec::with_capacity(self.len() * other.len());
        for a in &self.terms {
            for b in &other.terms {
                terms.push(Impulse {
                    time: a.time.clone() + b.time.clone(),
                    weight: a.weight.clone() * b.weight.clone(),
                });
            }
        }
        Self::from_impulses(terms)
    }
}

impl<S: Scalar + Time> ImpulseTrain<S, S> {
    /// The weighted mean time Σ wᵢτᵢ / Σ wᵢ, or `None` when the total weight is zero.
    ///
    /// # Example
    /// ```
    /// let t = tprf::ImpulseTrain::from_pairs([(1.0, 1.0), (3.0, 1.0)]);
    /// assert_eq!(t.mean_time(), Some(2.0));
    /// ```
    pub fn mean_time(&self) -> Option<S> {
        let total = self.total_weight();
        if total.is_zero() {
            return None;
        }
        let mut moment = S::zero();
        for t in &self.terms {
            moment += &(t.time.clone() * t.weight.clone());
        }
        Some(moment / total)
    }
}

/// One term of a [`LayeredTrain`]: an impulse together with its bounce count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayeredImpulse<T, W = T> {
    /// The arrival time τ, in optical path length.
    pub time: T,
    /// The number of scattering events at real interfaces on the paths that make up this term
    /// (its Neumann order k: the term belongs to Gᵏ R0).
    pub bounces: u32,
    /// The energy carried.
    pub weight: W,
}

/// An impulse train whose terms remember their bounce count.
///
/// Canonical form: sorted by (time, bounces), equal (time, bounces) merged, zero weights
/// dropped.
///
/// # Example
/// ```
/// use tprf::LayeredTrain;
/// let t = LayeredTrain::from_triples([(1.0, 0, 1.0), (3.0, 2, 0.25), (3.0, 1, 0.5)]);
/// assert_eq!(t.layer(2).total_weight(), 0.25);
/// assert_eq!(t.train().terms()[1].weight, 0.75); // both layers at t = 3 merged
/// assert_eq!(t.max_bounces(), Some(2));
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct LayeredTrain<T, W = T> {
    terms: Vec<LayeredImpulse<T, W>>,
    /// Neighbouring pairs whose order or equality the time type could not decide.
    #[serde(skip)]
    unresolved: usize,
}

impl<T: Time, W: Scalar> Default for LayeredTrain<T, W> {
    fn default() -> Self {
        Self {
            terms: Vec::new(),
            unresolved: 0,
        }
    }
}

impl<T: Time, W: Scalar> LayeredTrain<T, W> {
    /// Builds a layered train from (time, bounces, weight) triples in any order.
    pub fn from_triples(triples: impl IntoIterator<Item = (T, u32, W)>) -> Self {
        Self::from_terms(
            triples
                .into_iter()
                .map(|(time, bounces, weight)| LayeredImpulse {
                    time,
                    bounces,
                    weight,
                })
                .collect(),
        )
    }

    /// Builds a layered train from terms in any order, putting it in canonical form.
    pub fn from_terms(mut terms: Vec<LayeredImpulse<T, W>>) -> Self {
        // Sort by bounces first so that the time sort (stable) leaves equal times in bounce
        // order.
        terms.sort_by_key(|t| t.bounces);
        let unresolved = canonicalise(
            &mut terms,
            |t| &t.time,
            |a, b| a.bounces == b.bounces,
            |a, b| a.weight += &b.weight,
        );
        terms.retain(|t| !t.weight.is_zero());
        Self { terms, unresolved }
    }

    /// The terms, sorted by (time, bounces).
    pub fn terms(&self) -> &[LayeredImpulse<T, W>] {
        &self.terms
    }

    /// The number of terms.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// Whether there are no terms.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }

    /// How many pairs of terms could neither be ordered nor proven equal (see
    /// [`ImpulseTrain::unresolved`]).
    pub fn unresolved(&self) -> usize {
        self.unresolved
    }

    /// The TPRF itself: all layers summed into one impulse train.
    pub fn train(&self) -> ImpulseTrain<T, W> {
        ImpulseTrain::from_impulses(
            self.terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.clone(),
                    weight: t.weight.clone(),
                })
                .collect(),
        )
    }

    /// The k-bounce layer: the contribution of the k-th Neumann term Gᵏ R0.
    pub fn layer(&self, bounces: u32) -> ImpulseTrain<T, W> {
        ImpulseTrain::from_impulses(
            self.terms
                .iter()
                .filter(|t| t.bounces == bounces)
                .map(|t| Impulse {
                    time: t.time.clone(),
                    weight: t.weight.clone(),
                })
                .collect(),
        )
    }

    /// The largest bounce count present, if any.
    pub fn max_bounces(&self) -> Option<u32> {
        self.terms.iter().map(|t| t.bounces).max()
    }

    /// The total weight of all terms.
    pub fn total_weight(&self) -> W {
        let mut total = W::zero();
        for t in &self.terms {
            total += &t.weight;
        }
        total
    }

    /// Every weight multiplied by `factor`.
    pub fn scale(&self, factor: &W) -> Self {
        Self::from_terms(
            self.terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.clone(),
                    bounces: t.bounces,
                    weight: t.weight.clone() * factor.clone(),
                })
                .collect(),
        )
    }

    /// Every time delayed by the rational `delay`.
    pub fn delayed(&self, delay: &Exact) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.delayed(delay),
                    bounces: t.bounces,
                    weight: t.weight.clone(),
                })
                .collect(),
            unresolved: self.unresolved,
        }
    }

    /// The same layered train with `f64` times and weights.
    pub fn to_f64(&self) -> LayeredTrain<f64, f64> {
        LayeredTrain::from_terms(
            self.terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.nearest_f64(),
                    bounces: t.bounces,
                    weight: t.weight.to_f64(),
                })
                .collect(),
        )
    }

    /// The same layered train with `f64` weights, keeping the times.
    pub fn with_f64_weights(&self) -> LayeredTrain<T, f64> {
        LayeredTrain {
            terms: self
                .terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.clone(),
                    bounces: t.bounces,
                    weight: t.weight.to_f64(),
                })
                .filter(|t| t.weight != 0.0)
                .collect(),
            unresolved: self.unresolved,
        }
    }
}

impl<T: Time + Add<Output = T>, W: Scalar> LayeredTrain<T, W> {
    /// Every time delayed by `delay`.
    pub fn shift(&self, delay: &T) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.clone() + delay.clone(),
                    bounces: t.bounces,
                    weight: t.weight.clone(),
                })
                .collect(),
            unresolved: self.unresolved,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    fn q(n: i64, d: i64) -> Exact {
        ratio(n, d)
    }

    #[test]
    fn canonical_form_sorts_merges_and_drops_zeros() {
        let t = ImpulseTrain::from_pairs([
            (q(3, 1), q(1, 4)),
            (q(1, 1), q(1, 2)),
            (q(3, 1), q(-1, 4)), // cancels the first term exactly
            (q(1, 1), q(1, 2)),
        ]);
        assert_eq!(
            t.terms(),
            &[Impulse {
                time: q(1, 1),
                weight: q(1, 1)
            }]
        );
    }

    #[test]
    fn algebra_by_hand() {
        // a = δ(t) + ½δ(t−2)
        let a = ImpulseTrain::from_pairs([(q(0, 1), q(1, 1)), (q(2, 1), q(1, 2))]);
        // a shifted by 1 and scaled by 2: 2δ(t−1) + δ(t−3)
        let b = a.shift(&q(1, 1)).scale(&q(2, 1));
        assert_eq!(
            b,
            ImpulseTrain::from_pairs([(q(1, 1), q(2, 1)), (q(3, 1), q(1, 1))])
        );
        assert_eq!(a.delayed(&q(1, 1)), a.shift(&q(1, 1)));
        // a ∗ a = δ(t) + δ(t−2) + ¼δ(t−4)
        assert_eq!(
            a.convolve(&a),
            ImpulseTrain::from_pairs([(q(0, 1), q(1, 1)), (q(2, 1), q(1, 1)), (q(4, 1), q(1, 4))])
        );
        // Mean time of a: (0·1 + 2·½)/(3/2) = 2/3.
        assert_eq!(a.mean_time(), Some(q(2, 3)));
        // Window [0, 2) keeps only the first term.
        assert_eq!(a.window(&q(0, 1), &q(2, 1)).0.len(), 1);
        assert_eq!(ImpulseTrain::<Exact>::empty().mean_time(), None);
        assert_eq!(a.sum(&a.scale(&q(-1, 1))), ImpulseTrain::empty());
    }

    #[test]
    fn exact_f64_round_trip() {
        let a = ImpulseTrain::from_pairs([(q(1, 3), q(1, 7)), (q(5, 2), q(3, 8))]);
        let f = a.to_f64();
        assert_eq!(f.terms()[0].time, 1.0 / 3.0);
        let back = f.to_exact().unwrap();
        // Dyadic values survive the round trip exactly; 1/3 and 1/7 do not.
        assert_eq!(back.terms()[1], a.terms()[1]);
        assert_ne!(back.terms()[0], a.terms()[0]);
        assert!(ImpulseTrain::impulse(f64::NAN, 1.0).to_exact().is_none());
        // Exact times with f64 weights keep the times exactly.
        let w = a.with_f64_weights();
        assert_eq!(w.terms()[0].time, q(1, 3));
        assert_eq!(w.terms()[0].weight, 1.0 / 7.0);
    }

    #[test]
    fn nan_times_sort_without_panicking() {
        // A NaN time cannot break the sort: f64 times use the total order, NaN last.
        let t =
            ImpulseTrain::from_pairs([(f64::NAN, 1.0), (1.0, 1.0), (f64::NAN, 2.0), (0.5, 1.0)]);
        let times: Vec<f64> = t.terms().iter().map(|t| t.time).collect();
        assert_eq!(times[..2], [0.5, 1.0]);
        assert!(times[2].is_nan());
        // −0 and +0 are the same time and merge.
        let z = ImpulseTrain::from_pairs([(-0.0, 1.0), (0.0, 1.0)]);
        assert_eq!(z.len(), 1);
        assert_eq!(z.terms()[0].weight, 2.0);
    }

    /// A time type that cannot decide close pairs: an interval [lo, hi] compared soundly.
    #[derive(Debug, Clone, PartialEq)]
    struct Fuzzy(f64, f64);

    impl Time for Fuzzy {
        const KIND: &'static str = "test-interval";
        const EXACT: bool = false;
        fn nearest_f64(&self) -> f64 {
            (self.0 + self.1) / 2.0
        }
        fn bounds(&self) -> (f64, f64) {
            (self.0, self.1)
        }
        fn compare(&self, other: &Self) -> Option<Ordering> {
            if self == other && self.0 == self.1 {
                Some(Ordering::Equal)
            } else if self.1 < other.0 {
                Some(Ordering::Less)
            } else if other.1 < self.0 {
                Some(Ordering::Greater)
            } else {
                None
            }
        }
        fn sort_cmp(&self, other: &Self) -> Ordering {
            self.nearest_f64().total_cmp(&other.nearest_f64())
        }
        fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
            let x = crate::scalar::exact_to_f64(x);
            if self.0 == x && self.1 == x {
                Some(Ordering::Equal)
            } else if self.1 < x {
                Some(Ordering::Less)
            } else if self.0 > x {
                Some(Ordering::Greater)
            } else {
                None
            }
        }
        fn as_rational(&self) -> Option<Exact> {
            None
        }
        fn delayed(&self, d: &Exact) -> Self {
            let d = crate::scalar::exact_to_f64(d);
            Fuzzy(self.0 + d, self.1 + d)
        }
        fn exact_text(&self) -> Option<String> {
            None
        }
    }

    #[test]
    fn undecided_times_stay_apart_and_are_counted() {
        // [1, 2] and [1.5, 2.5] overlap: neither ordered nor equal, so two terms and one
        // unresolved pair. [0, 0] is proven equal to itself and merges.
        let t = ImpulseTrain::from_pairs([
            (Fuzzy(1.0, 2.0), 1.0),
            (Fuzzy(0.0, 0.0), 1.0),
            (Fuzzy(1.5, 2.5), 1.0),
            (Fuzzy(0.0, 0.0), 1.0),
        ]);
        assert_eq!(t.len(), 3);
        assert_eq!(t.terms()[0].weight, 2.0);
        assert_eq!(t.unresolved(), 1);
        // A window edge inside an enclosure cannot be decided: the term is counted, not guessed.
        let (w, undecided) = t.window(&q(0, 1), &q(3, 2));
        assert_eq!((w.len(), undecided), (1, 2));
    }
}
