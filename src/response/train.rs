//! Impulse trains Σ wᵢ δ(t − τᵢ) and their algebra, and the bounce-layered TPRF.
//!
//! An [`ImpulseTrain`] is always in canonical form: sorted by time, equal times merged, zero
//! weights dropped. Two trains are equal exactly when they describe the same distribution.
//!
//! A [`LayeredTrain`] keeps each term's bounce count (its Neumann order, the seed's k in
//! Gᵏ R0), so the decomposition of a TPRF into bounce layers is available.

use crate::scalar::{Exact, Scalar};
use serde::{Deserialize, Serialize};
use std::cmp::Ordering;

/// One term w·δ(t − τ) of an impulse train.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Impulse<S> {
    /// The arrival time τ, in optical path length (c = 1).
    pub time: S,
    /// The weight w: the energy carried by the impulse.
    pub weight: S,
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
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct ImpulseTrain<S> {
    terms: Vec<Impulse<S>>,
}

impl<S: Scalar> Default for ImpulseTrain<S> {
    fn default() -> Self {
        Self::empty()
    }
}

fn cmp_scalar<S: Scalar>(a: &S, b: &S) -> Ordering {
    a.partial_cmp(b).unwrap_or(Ordering::Equal)
}

impl<S: Scalar> ImpulseTrain<S> {
    /// The empty train (the zero distribution).
    pub fn empty() -> Self {
        Self { terms: Vec::new() }
    }

    /// A single impulse `weight`·δ(t − `time`).
    ///
    /// # Example
    /// ```
    /// let d = tprf::ImpulseTrain::impulse(2.0, 0.5);
    /// assert_eq!(d.first_arrival(), Some(&2.0));
    /// ```
    pub fn impulse(time: S, weight: S) -> Self {
        Self::from_impulses(vec![Impulse { time, weight }])
    }

    /// Builds a train from (time, weight) pairs in any order, putting it in canonical form.
    pub fn from_pairs(pairs: impl IntoIterator<Item = (S, S)>) -> Self {
        Self::from_impulses(
            pairs
                .into_iter()
                .map(|(time, weight)| Impulse { time, weight })
                .collect(),
        )
    }

    /// Builds a train from impulses in any order, putting it in canonical form.
    pub fn from_impulses(mut terms: Vec<Impulse<S>>) -> Self {
        terms.sort_by(|a, b| cmp_scalar(&a.time, &b.time));
        let mut out: Vec<Impulse<S>> = Vec::with_capacity(terms.len());
        for term in terms {
            match out.last_mut() {
                Some(last) if last.time == term.time => last.weight += &term.weight,
                _ => out.push(term),
            }
        }
        out.retain(|t| !t.weight.is_zero());
        Self { terms: out }
    }

    /// The terms, sorted by strictly increasing time, none of weight zero.
    pub fn terms(&self) -> &[Impulse<S>] {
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

    /// Σ wᵢ: the total energy of the train.
    pub fn total_weight(&self) -> S {
        let mut total = S::zero();
        for t in &self.terms {
            total += &t.weight;
        }
        total
    }

    /// The time of the earliest impulse, if any.
    pub fn first_arrival(&self) -> Option<&S> {
        self.terms.first().map(|t| &t.time)
    }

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

    /// The sum of two trains (equal times merge).
    pub fn sum(&self, other: &Self) -> Self {
        let mut out = Vec::with_capacity(self.len() + other.len());
        let (mut i, mut j) = (0, 0);
        while i < self.len() || j < other.len() {
            let take_left = j >= other.len()
                || (i < self.len()
                    && cmp_scalar(&self.terms[i].time, &other.terms[j].time) != Ordering::Greater);
            let next = if take_left {
                i += 1;
                self.terms[i - 1].clone()
            } else {
                j += 1;
                other.terms[j - 1].clone()
            };
            match out.last_mut() {
                Some(Impulse { time, weight }) if *time == next.time => *weight += &next.weight,
                _ => out.push(next),
            }
        }
        out.retain(|t: &Impulse<S>| !t.weight.is_zero());
        Self { terms: out }
    }

    /// Every weight multiplied by `factor`.
    pub fn scale(&self, factor: &S) -> Self {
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
        }
    }

    /// Every time delayed by `delay`: the train of f(t − delay).
    pub fn shift(&self, delay: &S) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.clone() + delay.clone(),
                    weight: t.weight.clone(),
                })
                .collect(),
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

    /// The terms with `start ≤ τ < end` (a half-open window, like a histogram bin).
    pub fn window(&self, start: &S, end: &S) -> Self {
        Self {
            terms: self
                .terms
                .iter()
                .filter(|t| t.time >= *start && t.time < *end)
                .cloned()
                .collect(),
        }
    }

    /// The same train in `f64`.
    pub fn to_f64(&self) -> ImpulseTrain<f64> {
        ImpulseTrain::from_impulses(
            self.terms
                .iter()
                .map(|t| Impulse {
                    time: t.time.to_f64(),
                    weight: t.weight.to_f64(),
                })
                .collect(),
        )
    }

    /// The same train in exact rationals (every finite `f64` is a rational), or `None` if a
    /// time or weight is not finite.
    pub fn to_exact(&self) -> Option<ImpulseTrain<Exact>> {
        let mut terms = Vec::with_capacity(self.len());
        for t in &self.terms {
            terms.push(Impulse {
                time: t.time.to_exact()?,
                weight: t.weight.to_exact()?,
            });
        }
        Some(ImpulseTrain::from_impulses(terms))
    }
}

/// One term of a [`LayeredTrain`]: an impulse together with its bounce count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LayeredImpulse<S> {
    /// The arrival time τ, in optical path length.
    pub time: S,
    /// The number of scattering events at real interfaces on the paths that make up this term
    /// (its Neumann order k: the term belongs to Gᵏ R0).
    pub bounces: u32,
    /// The energy carried.
    pub weight: S,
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
pub struct LayeredTrain<S> {
    terms: Vec<LayeredImpulse<S>>,
}

impl<S: Scalar> Default for LayeredTrain<S> {
    fn default() -> Self {
        Self { terms: Vec::new() }
    }
}

impl<S: Scalar> LayeredTrain<S> {
    /// Builds a layered train from (time, bounces, weight) triples in any order.
    pub fn from_triples(triples: impl IntoIterator<Item = (S, u32, S)>) -> Self {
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
    pub fn from_terms(mut terms: Vec<LayeredImpulse<S>>) -> Self {
        terms.sort_by(|a, b| cmp_scalar(&a.time, &b.time).then(a.bounces.cmp(&b.bounces)));
        let mut out: Vec<LayeredImpulse<S>> = Vec::with_capacity(terms.len());
        for term in terms {
            match out.last_mut() {
                Some(last) if last.time == term.time && last.bounces == term.bounces => {
                    last.weight += &term.weight
                }
                _ => out.push(term),
            }
        }
        out.retain(|t| !t.weight.is_zero());
        Self { terms: out }
    }

    /// The terms, sorted by (time, bounces).
    pub fn terms(&self) -> &[LayeredImpulse<S>] {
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

    /// The TPRF itself: all layers summed into one impulse train.
    pub fn train(&self) -> ImpulseTrain<S> {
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
    pub fn layer(&self, bounces: u32) -> ImpulseTrain<S> {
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
    pub fn total_weight(&self) -> S {
        let mut total = S::zero();
        for t in &self.terms {
            total += &t.weight;
        }
        total
    }

    /// Every weight multiplied by `factor`.
    pub fn scale(&self, factor: &S) -> Self {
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

    /// Every time delayed by `delay`.
    pub fn shift(&self, delay: &S) -> Self {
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
        }
    }

    /// The same layered train in `f64`.
    pub fn to_f64(&self) -> LayeredTrain<f64> {
        LayeredTrain::from_terms(
            self.terms
                .iter()
                .map(|t| LayeredImpulse {
                    time: t.time.to_f64(),
                    bounces: t.bounces,
                    weight: t.weight.to_f64(),
                })
                .collect(),
        )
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
        // a ∗ a = δ(t) + δ(t−2) + ¼δ(t−4)
        assert_eq!(
            a.convolve(&a),
            ImpulseTrain::from_pairs([(q(0, 1), q(1, 1)), (q(2, 1), q(1, 1)), (q(4, 1), q(1, 4))])
        );
        // Mean time of a: (0·1 + 2·½)/(3/2) = 2/3.
        assert_eq!(a.mean_time(), Some(q(2, 3)));
        // Window [0, 2) keeps only the first term.
        assert_eq!(a.window(&q(0, 1), &q(2, 1)).len(), 1);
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
    }
}
