//! Arrival times of 2D chains.
//!
//! - Through mirrors, thin transmitters and virtual segments (and refraction at normal
//!   incidence of a collimated beam), a time is exact: a [`CertifiedTime`] radical such as
//!   `3/2*sqrt(5)` (the optical length n·|image − observer|).
//! - Through one refraction of a point source, the Fermat vertex is the root of a quartic: the
//!   time is a [`CertifiedTime`] with that root as an atom, so its exact algebraic description
//!   is kept.
//! - Through several refractions, the time is a [`TracedTime`]: a certified enclosure
//!   obtained by following the chain in interval arithmetic from a certified bracket of the
//!   emission parameter, refinable to any precision by re-running the bisection and the
//!   evaluation in dyadic interval arithmetic at a higher precision.
//!
//! Both are [`Time`]s: order, equality with bin edges and merging are decided soundly
//! (`None` when undecided).

use super::arith::{Big, Num};
use super::chain::{trace, Event, Launch};
use super::geometry::Point;
use super::scene::Scene;
use crate::numerics::interval::BigInterval;
use crate::scalar::Exact;
use crate::time::{CertifiedTime, Time};
use std::cmp::Ordering;
use std::sync::{Arc, Mutex};

/// The highest precision (bits) a [`TracedTime`] is refined to before a comparison is
/// reported undecided.
pub const TRACED_PRECISION_CAP_BITS: u64 = 256;

/// What a traced time needs to refine itself: the chain and its target point.
#[derive(Debug)]
pub(crate) struct Refiner {
    pub scene: Arc<Scene>,
    pub launch: Arc<Launch>,
    pub events: Vec<Event>,
    pub target: Point,
    /// A certified bracket of the emission parameter: the side of `target` differs at its
    /// two ends.
    pub bracket: (Exact, Exact),
    /// The sign of `dir × (target − origin)` at the bracket's low end.
    pub side_lo: Ordering,
    /// The refined enclosures so far (precision, lo, hi).
    cache: Mutex<Vec<(u64, Exact, Exact)>>,
}

impl Refiner {
    pub(crate) fn new(
        scene: Arc<Scene>,
        launch: Arc<Launch>,
        events: Vec<Event>,
        target: Point,
        bracket: (Exact, Exact),
        side_lo: Ordering,
    ) -> Self {
        Self {
            scene,
            launch,
            events,
            target,
            bracket,
            side_lo,
            cache: Mutex::new(Vec::new()),
        }
    }

    /// An enclosure of the time at `prec` bits: bisect the bracket in dyadic intervals, then
    /// evaluate the optical length over the final bracket.
    fn enclose(&self, prec: u64) -> Option<(Exact, Exact)> {
        if let Ok(cache) = self.cache.lock() {
            if let Some((_, lo, hi)) = cache.iter().find(|(p, _, _)| *p >= prec) {
                return Some((lo.clone(), hi.clone()));
            }
        }
        let (mut a, mut b) = self.bracket.clone();
        let two = Exact::from_integer(2.into());
        let side = |u: &Exact| -> Option<Ordering> {
            let r = trace(
                &self.scene,
                &self.launch,
                &self.events,
                &Big::exact(prec, u),
            )?;
            r.side(&self.target)
        };
        for _ in 0..prec + 8 {
            let m = (&a + &b) / &two;
            match side(&m) {
                Some(s) if s == self.side_lo => a = m,
                Some(Ordering::Equal) => {
                    a = m.clone();
                    b = m;
                    break;
                }
                Some(_) => b = m,
                None => break,
            }
        }
        let ua = Big::exact(prec, &a);
        let ub = Big::exact(prec, &b);
        let u = Big {
            v: ua.v.hull(&ub.v),
            prec,
        };
        let r = trace(&self.scene, &self.launch, &self.events, &u)?;
        let (qx, qy) = (
            Big::exact(prec, self.target.x()),
            Big::exact(prec, self.target.y()),
        );
        let dist = qx.sub(&r.ox).square().add(&qy.sub(&r.oy).square()).sqrt()?;
        let n = &self.scene.media()[r.medium].properties.index;
        let t = r.optical.add(&dist.mul(&Big::exact(prec, n)));
        let (lo, hi) = BigInterval::to_exact_bounds(&t.v);
        if let Ok(mut cache) = self.cache.lock() {
            cache.push((prec, lo.clone(), hi.clone()));
        }
        Some((lo, hi))
    }
}

/// A certified time known through its chain: an enclosure, refinable on demand.
#[derive(Debug, Clone)]
pub struct TracedTime {
    lo: f64,
    hi: f64,
    delay: Exact,
    refiner: Arc<Refiner>,
}

impl TracedTime {
    pub(crate) fn new(lo: f64, hi: f64, refiner: Arc<Refiner>) -> Self {
        Self {
            lo,
            hi,
            delay: Exact::from_integer(0.into()),
            refiner,
        }
    }

    /// An enclosure `[lo, hi]` of the time with exact rational bounds, refined to about
    /// `prec` bits (`None` if the chain cannot be evaluated at that precision).
    ///
    /// # Example
    /// See the 2D transport tests: a glass slab's transmitted time enclosed to 200 bits.
    pub fn enclosure(&self, prec: u64) -> Option<(Exact, Exact)> {
        let (lo, hi) = self.refiner.enclose(prec)?;
        Some((lo + &self.delay, hi + &self.delay))
    }

    /// The `f64` enclosure found while tracing.
    pub fn f64_bounds(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }
}

/// When a chain arrives.
#[derive(Debug, Clone)]
pub enum ChainTime {
    /// An exact radical, or an algebraic number with its description (one refraction).
    Certified(CertifiedTime),
    /// An enclosure refinable through the chain (several refractions).
    Traced(TracedTime),
}

impl PartialEq for ChainTime {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (ChainTime::Certified(a), ChainTime::Certified(b)) => a == b,
            (ChainTime::Traced(a), ChainTime::Traced(b)) => {
                Arc::ptr_eq(&a.refiner, &b.refiner) && a.delay == b.delay
            }
            _ => false,
        }
    }
}

impl ChainTime {
    /// The certified time, when this is one.
    pub fn certified(&self) -> Option<&CertifiedTime> {
        match self {
            ChainTime::Certified(t) => Some(t),
            ChainTime::Traced(_) => None,
        }
    }

    /// Exact rational bounds at about `prec` bits.
    pub fn enclosure(&self, prec: u64) -> Option<(Exact, Exact)> {
        match self {
            ChainTime::Certified(t) => t.enclosure(prec).ok().map(|b| b.to_exact_bounds()),
            ChainTime::Traced(t) => t.enclosure(prec),
        }
    }

    /// Whether the exact algebraic value is known (radical or algebraic description).
    pub fn is_algebraic(&self) -> bool {
        matches!(self, ChainTime::Certified(_))
    }

    fn decide(&self, other: &ChainTime) -> Option<Ordering> {
        let mut prec = 64;
        loop {
            let (alo, ahi) = self.enclosure(prec)?;
            let (blo, bhi) = other.enclosure(prec)?;
            if ahi < blo {
                return Some(Ordering::Less);
            }
            if alo > bhi {
                return Some(Ordering::Greater);
            }
            if prec >= TRACED_PRECISION_CAP_BITS {
                return None;
            }
            prec *= 2;
        }
    }
}

impl Time for ChainTime {
    const KIND: &'static str = "certified";
    const EXACT: bool = false;

    fn nearest_f64(&self) -> f64 {
        match self {
            ChainTime::Certified(t) => t.nearest_f64(),
            ChainTime::Traced(t) => {
                let d = crate::scalar::exact_to_f64(&t.delay);
                (t.lo + d) / 2.0 + (t.hi + d) / 2.0
            }
        }
    }

    fn bounds(&self) -> (f64, f64) {
        match self {
            ChainTime::Certified(t) => t.bounds(),
            ChainTime::Traced(t) => {
                let d = crate::numerics::interval::F64Interval::from_exact(&t.delay);
                ((t.lo + d.lo()).next_down(), (t.hi + d.hi()).next_up())
            }
        }
    }

    fn compare(&self, other: &Self) -> Option<Ordering> {
        if let (ChainTime::Certified(a), ChainTime::Certified(b)) = (self, other) {
            return a.compare(b);
        }
        if self == other {
            return Some(Ordering::Equal);
        }
        let (alo, ahi) = self.bounds();
        let (blo, bhi) = other.bounds();
        if ahi < blo {
            return Some(Ordering::Less);
        }
        if alo > bhi {
            return Some(Ordering::Greater);
        }
        self.decide(other)
    }

    fn sort_cmp(&self, other: &Self) -> Ordering {
        let (alo, ahi) = self.bounds();
        let (blo, bhi) = other.bounds();
        alo.total_cmp(&blo).then(ahi.total_cmp(&bhi))
    }

    fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
        match self {
            ChainTime::Certified(t) => t.compare_rational(x),
            ChainTime::Traced(_) => {
                let xf = crate::numerics::interval::F64Interval::from_exact(x);
                let (lo, hi) = self.bounds();
                if hi < xf.lo() {
                    return Some(Ordering::Less);
                }
                if lo > xf.hi() {
                    return Some(Ordering::Greater);
                }
                let mut prec = 64;
                loop {
                    let (lo, hi) = self.enclosure(prec)?;
                    if hi < *x {
                        return Some(Ordering::Less);
                    }
                    if lo > *x {
                        return Some(Ordering::Greater);
                    }
                    if prec >= TRACED_PRECISION_CAP_BITS {
                        return None;
                    }
                    prec *= 2;
                }
            }
        }
    }

    fn as_rational(&self) -> Option<Exact> {
        match self {
            ChainTime::Certified(t) => t.as_rational(),
            ChainTime::Traced(_) => None,
        }
    }

    fn delayed(&self, delay: &Exact) -> Self {
        match self {
            ChainTime::Certified(t) => ChainTime::Certified(t.delayed(delay)),
            ChainTime::Traced(t) => {
                let mut t = t.clone();
                t.delay += delay;
                ChainTime::Traced(t)
            }
        }
    }

    fn exact_text(&self) -> Option<String> {
        match self {
            ChainTime::Certified(t) => t.exact_text(),
            ChainTime::Traced(_) => None,
        }
    }

    fn description(&self) -> Option<serde_json::Value> {
        match self {
            ChainTime::Certified(t) => t.description(),
            ChainTime::Traced(t) => Some(serde_json::json!({
                "kind": "traced",
                "text": "the optical length of the chain through the traced Fermat vertices, refinable by bisection of the emission parameter",
                "segments": t.refiner.events.iter().map(|e| e.seg).collect::<Vec<_>>(),
            })),
        }
    }
}
