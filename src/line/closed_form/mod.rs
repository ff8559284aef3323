//! Closed-form TPRFs: the whole infinite series of a 1D world as an exact rational
//! generating function.
//!
//! In a 1D world every time is an integer multiple n·q of the time quantum q (the rational
//! gcd of every optical length and start time, the one the event engine merges on). Every
//! hop between real interfaces takes a whole number of quanta, so the transport is a linear
//! time-invariant network with integer delays and the z-transform of each observer's train,
//! T(z) = Σₙ wₙ zⁿ (wₙ the weight at t = n·q), is a rational function
//! z^s · P(z)/Q(z) with exact rational coefficients (REFERENCE.md §10). [`ClosedForm`]
//! computes it for every observer, in lowest terms with Q(0) = 1, and [`Transfer`] answers
//! from it:
//!
//! | question | method | cost |
//! |---|---|---|
//! | the whole train up to a horizon | [`Transfer::terms`] (the recurrence from Q) | nnz(Q) per quantum |
//! | one term wₙ, exactly | [`Transfer::weight`] (Fiduccia/Kitamasa) | O(d² log n) products of growing integers |
//! | one term, certified `f64` | [`Transfer::weight_enclosure`] | O(d² log n) interval operations |
//! | the total T(1) (= the steady state) | [`Transfer::steady`] | O(d) |
//! | what arrives after a horizon | [`Transfer::tail`] | O(d² log n) |
//! | the asymptotic decay | [`Transfer::dominant_pole`] (certified) | O(M) per bisection step |
//! | the closed form, printed | [`Transfer::expression`] | partial fractions |
//!
//! **The algorithm** (see `chain.rs`): the layer recursion of REFERENCE.md §3 generalised to
//! a chain of two-ports with sources, run from both ends, so every sub-chain's reflectance
//! and source term is a ratio of polynomials; in an observer's gap the two one-way fluxes
//! solve a 2×2 system over ℚ\[z\]. The denominator is det(I − S·D(z)) of the world. With M
//! real interfaces and D = deg Q (at most twice the optical length between the outermost
//! real interfaces, in quanta) the sweeps cost O(M·D) coefficient operations, each observer
//! O(1) dense products (one big-integer product each, by Kronecker substitution), and lowest
//! terms one polynomial gcd. D is checked against [`ClosedFormOptions::max_degree`] before
//! anything is computed: a fine quantum (say positions with 16 decimals) makes D huge, and
//! that is an error naming the limit, not an out-of-memory failure.
//!
//! # Example
//! The seed's two-wall world (REFERENCE.md §2, §10): walls at ±1 with R = 1/2, a unit pulse
//! each way from 0, an observer at 1/2 reading right-travelling light. With q = 1/2 the
//! terms at t = 1/2 + 2k carry 2⁻ᵏ, so T(z) = z/(1 − z⁴/2).
//! ```
//! use tprf::{parse_exact as q, Exact};
//! use tprf::line::{Emitter, Interface, Observer, WorldSpec};
//! use tprf::line::closed_form::{ClosedForm, ClosedFormOptions};
//! let world = WorldSpec::new("two walls")
//!     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
//!     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
//!     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
//!     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
//!     .build().unwrap();
//! let cf = ClosedForm::new(&world, &ClosedFormOptions::default()).unwrap();
//! let t = &cf.transfers()[0];
//! assert_eq!(cf.time_quantum(), &q("1/2")?);
//! assert_eq!(t.to_string(), "z/(1 − (1/2)z^4)");
//! assert_eq!(t.expression().text, "Σ_{k≥0} (1/2)^k δ(t − 1/2 − 2k)");
//! assert_eq!(t.steady(), Some(q("2")?)); // T(1) = 1 + 1/2 + 1/4 + … = 2
//! // The term at t = 1/2 + 2·10⁶ (n = 1 + 4·10⁶) without the 10⁶ terms before it:
//! let w = t.weight(&4_000_001.into());
//! assert_eq!(w, Exact::new(1.into(), num_bigint::BigInt::from(2).pow(1_000_000)));
//! // What arrives after t = 9 (the terms at 21/2, 29/2, …): 2⁻⁵ + 2⁻⁶ + … = 1/16.
//! assert_eq!(t.tail(&q("9")?), Some(q("1/16")?));
//! # Ok::<(), tprf::scalar::ParseRationalError>(())
//! ```

mod ball;
mod chain;
mod expr;
mod layers;
mod measure;
mod pole;
mod poly;
mod series;

pub use expr::{Families, Family, HeadTerm};
pub use layers::{BounceLayers, Layer};
pub use measure::CompleteMeasurement;
pub use pole::{DominantPole, PoleKind};
pub use series::Enclosure;

use crate::line::world::{ScatteringKernel, World};
use crate::response::ImpulseTrain;
use crate::scalar::{exact_to_f64, format_exact, Exact, Scalar};
use crate::transport::{Budget, StopReason};
use chain::{Chain, Tap};
use num_bigint::{BigInt, BigUint};
use num_traits::{One, Signed, ToPrimitive, Zero};
use poly::{QPoly, ZPoly};
use serde::Serialize;
use series::Series;
use std::fmt;
use std::sync::Arc;

/// The default limit on the degree of Q (and of every exponent), in quanta.
pub const DEFAULT_MAX_DEGREE: usize = 20_000;

/// Options of the closed-form solve.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ClosedFormOptions {
    /// The largest degree (in quanta) the transfer functions may have. The bound
    /// 2 × (optical length between the outermost real interfaces) / q is checked before
    /// anything is computed; so is every emission delay and observer offset.
    pub max_degree: usize,
}

impl Default for ClosedFormOptions {
    fn default() -> Self {
        Self {
            max_degree: DEFAULT_MAX_DEGREE,
        }
    }
}

impl ClosedFormOptions {
    /// Sets the degree limit (builder style).
    pub fn with_max_degree(mut self, limit: usize) -> Self {
        self.max_degree = limit;
        self
    }
}

/// Why a closed form cannot be computed or evaluated.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ClosedFormError {
    /// The degree of the transfer function would exceed the limit.
    #[error("{what} is {bound} quanta of q = {quantum}, above the degree limit max_degree = {limit}; raise the limit (--max-degree) or put the interfaces, emitters and observers on a coarser grid (a coarser time quantum)")]
    DegreeLimit {
        /// The bound, in quanta.
        bound: String,
        /// The limit.
        limit: usize,
        /// The time quantum.
        quantum: String,
        /// What reached it.
        what: String,
    },
    /// A lossless loop: T(1) diverges.
    #[error("observer {observer}: Q(1) = 0, a pole on the unit circle: some light circulates without loss, so the total (T(1), the steady state) and the tail after any horizon are infinite")]
    NoSteadyState {
        /// The observer.
        observer: String,
    },
    /// The recurrence needs a horizon.
    #[error("horizon: the recurrence renders up to a time horizon; give one (--horizon)")]
    NoHorizon,
    /// The sensor rejected the measurement.
    #[error("measuring the complete train: {0}")]
    Sensor(String),
    /// A budget field the recurrence cannot honour.
    #[error("{field}: {why}")]
    Budget {
        /// The field.
        field: &'static str,
        /// Why.
        why: &'static str,
    },
}

/// The closed form of every observer of a world.
#[derive(Debug, Clone)]
pub struct ClosedForm {
    quantum: Exact,
    determinant: QPoly,
    transfers: Vec<Transfer>,
    chain: Arc<Chain>,
    max_degree: usize,
}

/// One observer's transfer function T(z) = z^shift · P(z)/Q(z), Q(0) = 1, in lowest terms:
/// the weight at t = n·q is the coefficient of zⁿ.
#[derive(Debug, Clone)]
pub struct Transfer {
    observer: String,
    quantum: Exact,
    shift: BigInt,
    series: Series,
    /// P / ((1 − z) Q): its coefficients are the partial sums.
    cumulative: Series,
    chain: Arc<Chain>,
    index: usize,
    /// The ledger's bound: the largest R + T of any interface, and the longest crossing.
    beta: Exact,
    longest_hop: usize,
}

impl ClosedForm {
    /// Computes every observer's transfer function exactly.
    ///
    /// Errors: [`ClosedFormError::DegreeLimit`] when the degree of Q (twice the optical
    /// length between the outermost real interfaces, in quanta), an emission delay, an
    /// observer offset or the spread of start times exceeds `options.max_degree`.
    pub fn new(world: &World, options: &ClosedFormOptions) -> Result<ClosedForm, ClosedFormError> {
        let chain = Arc::new(Chain::new(world, options.max_degree)?);
        let solved = chain::solve(&chain);
        let det_q = QPoly::new(solved.det_num.clone(), solved.det_den.clone());
        let beta = world
            .kernels()
            .iter()
            .filter_map(|k| match k {
                ScatteringKernel::Scatter(sides) => Some(
                    (sides.minus.reflectance.clone() + sides.minus.transmittance.clone())
                        .max(sides.plus.reflectance.clone() + sides.plus.transmittance.clone()),
                ),
                _ => None,
            })
            .max()
            .unwrap_or_else(Exact::zero);
        let longest_hop = chain.longest_gap();
        let mut transfers = Vec::with_capacity(chain.taps.len());
        for (index, (tap, observer)) in chain.taps.iter().zip(world.observers()).enumerate() {
            let raw = chain::observer_numerator(&chain, &solved, tap);
            let (shift, p, q) =
                lowest_terms(&raw.num, &raw.num_den, &solved.det_num, &chain.origin);
            transfers.push(Transfer::from_parts(
                observer.name.clone(),
                Arc::clone(&chain),
                index,
                (beta.clone(), longest_hop),
                shift,
                p,
                q,
            ));
        }
        Ok(ClosedForm {
            quantum: chain.quantum.clone(),
            determinant: det_q,
            transfers,
            chain,
            max_degree: options.max_degree,
        })
    }

    /// Every observer's bounce layers 0..=`up_to` (the paths with exactly k scatterings,
    /// each a polynomial transfer function) and the rational transfer function of the paths
    /// with more than `up_to` (see [`BounceLayers`]).
    ///
    /// Errors: [`ClosedFormError::DegreeLimit`] when `up_to` × the longest crossing exceeds
    /// the degree limit the closed form was computed with.
    ///
    /// ```
    /// use tprf::{parse_exact as q};
    /// use tprf::line::{Emitter, Interface, Observer, WorldSpec};
    /// use tprf::line::closed_form::{ClosedForm, ClosedFormOptions};
    /// // The seed's two walls (R = 1/2 at ±1), an observer at 1/2 reading right-going light:
    /// // the k-th arrival, at t = 1/2 + 2k, has met k walls (REFERENCE.md §2).
    /// let world = WorldSpec::new("two walls")
    ///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
    ///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
    ///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
    ///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
    ///     .build().unwrap();
    /// let cf = ClosedForm::new(&world, &ClosedFormOptions::default()).unwrap();
    /// let layers = &cf.bounce_layers(2).unwrap()[0];
    /// let printed: Vec<String> = layers.layers().iter().map(|l| l.transfer_function()).collect();
    /// assert_eq!(printed, ["z", "(1/2)z^5", "(1/4)z^9"]); // q = 1/2
    /// // More than 2 walls: Σ_{k≥3} 2⁻ᵏ z^(1+4k) = (1/8)z^13 / (1 − z⁴/2), total 1/4.
    /// assert_eq!(layers.beyond().to_string(), "1/8·z^13/(1 − (1/2)z^4)");
    /// assert_eq!(layers.beyond().steady(), Some(q("1/4")?));
    /// # Ok::<(), tprf::scalar::ParseRationalError>(())
    /// ```
    pub fn bounce_layers(&self, up_to: u32) -> Result<Vec<BounceLayers>, ClosedFormError> {
        layers::bounce_layers(&self.chain, &self.transfers, up_to, self.max_degree)
    }

    /// An estimate of the rational operations [`ClosedForm::bounce_layers`] takes for
    /// `up_to` layers: up_to × (real interfaces) × (the span of the last layer).
    pub fn bounce_layers_cost(&self, up_to: u32) -> u128 {
        let k = u128::from(up_to);
        k * (self.chain.ports.len() as u128) * (k * self.chain.longest_gap().max(1) as u128)
    }

    /// The time quantum q: every term is at an integer multiple of it.
    pub fn time_quantum(&self) -> &Exact {
        &self.quantum
    }

    /// One transfer function per observer, in the world's order.
    pub fn transfers(&self) -> &[Transfer] {
        &self.transfers
    }

    /// The transfer function of the observer called `name`.
    pub fn transfer(&self, name: &str) -> Option<&Transfer> {
        self.transfers.iter().find(|t| t.observer == name)
    }

    /// det(I − S·D(z)) of the whole world, normalised to constant term 1: every observer's
    /// Q divides it.
    pub fn determinant(&self) -> Vec<Exact> {
        self.determinant.coeffs()
    }

    /// Renders every observer's train up to `budget.horizon` by the recurrence (a second,
    /// independent engine). Every bounce count is summed (there is no bounce limit), so
    /// `budget.max_bounces` and `budget.energy_threshold` are rejected; `max_events` bounds
    /// the number of recurrence steps (quanta) and `max_terms` the output terms.
    pub fn render<S: Scalar>(&self, budget: &Budget) -> Result<SeriesRender<S>, ClosedFormError> {
        let horizon = budget.horizon.as_ref().ok_or(ClosedFormError::NoHorizon)?;
        if budget.max_bounces.is_some() {
            return Err(ClosedFormError::Budget {
                field: "max_bounces",
                why: "the recurrence sums every bounce count; render without a bounce limit",
            });
        }
        if budget.energy_threshold.is_some() {
            return Err(ClosedFormError::Budget {
                field: "energy_threshold",
                why: "the recurrence stops at a horizon; use the exact tail to choose one",
            });
        }
        let mut steps_left = budget.max_events;
        let mut terms_left = budget.max_terms.unwrap_or(usize::MAX);
        let mut reason = StopReason::Horizon;
        let mut complete_until: Option<Exact> = Some(horizon.clone());
        let mut tprfs = Vec::with_capacity(self.transfers.len());
        let mut steps_done: u64 = 0;
        for t in &self.transfers {
            let (train, stop, steps) = t.run::<S>(horizon, steps_left, terms_left);
            steps_left -= steps;
            steps_done += steps;
            terms_left -= train.len();
            let sum = if S::EXACT {
                train
                    .terms()
                    .iter()
                    .map(|x| x.weight.to_exact().expect("exact weights"))
                    .fold(Exact::zero(), |a, b| a + b)
            } else {
                Exact::zero()
            };
            let missing = if S::EXACT {
                t.steady().map(|s| s - sum)
            } else {
                None
            };
            if let Some((r, until)) = stop {
                reason = r;
                complete_until = match (complete_until, until) {
                    (Some(a), Some(b)) => Some(a.min(b)),
                    (a, b) => a.or(b),
                };
            }
            tprfs.push(SeriesTprf {
                observer: t.observer.clone(),
                train,
                missing,
            });
        }
        Ok(SeriesRender {
            time_quantum: self.quantum.clone(),
            tprfs,
            reason,
            steps: steps_done,
            complete_until,
        })
    }
}

/// Reduces num / (num_den · det) to lowest terms: (shift, P, Q) with Q(0) = 1 and P(0) ≠ 0
/// (or P = 0), T = z^(origin + shift′) P/Q.
fn lowest_terms(
    num: &ZPoly,
    num_den: &BigInt,
    det: &ZPoly,
    origin: &BigInt,
) -> (BigInt, QPoly, QPoly) {
    if num.is_zero() {
        return (
            BigInt::zero(),
            QPoly::new(ZPoly::zero(), BigInt::one()),
            QPoly::new(ZPoly::one(), BigInt::one()),
        );
    }
    let g = num.gcd(det);
    let (p, q) = if g.degree() == Some(0) {
        (num.clone(), det.clone())
    } else {
        (
            num.div_exact(&g).expect("the gcd divides"),
            det.div_exact(&g).expect("the gcd divides"),
        )
    };
    // T = p / (num_den · q); Q(0) = 1: divide both by q(0).
    let q0 = q.coeff(0);
    let qq = QPoly::new(q, q0.clone());
    let valuation = p.coeffs().iter().position(|c| !c.is_zero()).unwrap_or(0);
    let p = ZPoly::from_coeffs(p.coeffs()[valuation..].to_vec());
    let pp = QPoly::new(p, num_den * q0);
    (origin + BigInt::from(valuation), pp, qq)
}

/// One observer's train rendered by the recurrence.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesTprf<S> {
    /// The observer's name.
    pub observer: String,
    /// The train up to the horizon (every bounce count merged).
    pub train: ImpulseTrain<Exact, S>,
    /// T(1) − Σ train: the exact energy still to arrive after the train (exact mode, and
    /// `None` for a lossless loop).
    pub missing: Option<Exact>,
}

/// The result of [`ClosedForm::render`].
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesRender<S> {
    /// The time quantum.
    pub time_quantum: Exact,
    /// One train per observer.
    pub tprfs: Vec<SeriesTprf<S>>,
    /// Why it stopped: `Horizon`, `EventLimit` (recurrence steps) or `TermLimit`.
    pub reason: StopReason,
    /// Recurrence steps taken (one per quantum and observer).
    pub steps: u64,
    /// Every term before this time is in the trains (`None`: all of them).
    pub complete_until: Option<Exact>,
}

/// The recurrence wₙ = Σᵢ cᵢ wₙ₋ᵢ + p(n − shift) that Q gives.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Recurrence {
    /// (i, cᵢ = −Qᵢ) for the non-zero coefficients, i ≥ 1.
    pub coefficients: Vec<(usize, String)>,
    /// The recurrence, printed.
    pub text: String,
}

/// The closed form printed: in the seed's notation when Q is a product of coprime binomials,
/// else P/Q with its recurrence.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct Expression {
    /// The head and the geometric families, when they exist.
    pub families: Option<Families>,
    /// The printed form.
    pub text: String,
}

impl Transfer {
    /// A transfer function z^shift · P/Q of the observer `index` of `chain`.
    fn from_parts(
        observer: String,
        chain: Arc<Chain>,
        index: usize,
        (beta, longest_hop): (Exact, usize),
        shift: BigInt,
        p: QPoly,
        q: QPoly,
    ) -> Transfer {
        let one_minus_z = ZPoly::from_coeffs(vec![BigInt::one(), -BigInt::one()]);
        let cq = QPoly::new(q.numerator().mul(&one_minus_z), q.denominator().clone());
        Transfer {
            observer,
            quantum: chain.quantum.clone(),
            shift,
            cumulative: Series::new(p.clone(), cq),
            series: Series::new(p, q),
            chain,
            index,
            beta,
            longest_hop,
        }
    }

    /// Another transfer function of the same observer (a part of its paths).
    fn with_parts(&self, shift: BigInt, p: QPoly, q: QPoly) -> Transfer {
        Transfer::from_parts(
            self.observer.clone(),
            Arc::clone(&self.chain),
            self.index,
            (self.beta.clone(), self.longest_hop),
            shift,
            p,
            q,
        )
    }

    /// The observer's name.
    pub fn observer(&self) -> &str {
        &self.observer
    }

    /// The time quantum q.
    pub fn time_quantum(&self) -> &Exact {
        &self.quantum
    }

    /// The power s of z in T(z) = z^s P(z)/Q(z): the first possible term is at t = s·q.
    pub fn shift(&self) -> &BigInt {
        &self.shift
    }

    /// The coefficients of P, lowest first (P(0) ≠ 0 unless P = 0).
    pub fn numerator(&self) -> Vec<Exact> {
        self.series.numerator().coeffs()
    }

    /// The coefficients of Q, lowest first (Q(0) = 1).
    pub fn denominator(&self) -> Vec<Exact> {
        self.series.denominator().coeffs()
    }

    /// deg Q: the order of the recurrence.
    pub fn order(&self) -> usize {
        self.series.order()
    }

    /// The largest numerator or denominator of P's and Q's coefficients, in bits.
    pub fn coefficient_bits(&self) -> u64 {
        let p = self.series.numerator();
        let q = self.series.denominator();
        p.numerator()
            .max_bits()
            .max(q.numerator().max_bits())
            .max(p.denominator().bits())
            .max(q.denominator().bits())
    }

    /// T(1) = P(1)/Q(1): the total of the whole train, which is the steady state. `None` for
    /// a lossless loop (Q(1) = 0).
    pub fn steady(&self) -> Option<Exact> {
        let q1 = self.series.denominator().at_one();
        if q1.is_zero() {
            return None;
        }
        Some(self.series.numerator().at_one() / q1)
    }

    /// The index k of P/Q for the time index n (n − shift), if non-negative.
    fn local(&self, n: &BigInt) -> Option<BigUint> {
        (n - &self.shift).to_biguint()
    }

    /// The weight at t = n·q, exactly, in O(d² log n) integer polynomial products.
    pub fn weight(&self, n: &BigInt) -> Exact {
        match self.local(n) {
            Some(k) => self.series.coefficient(&k),
            None => Exact::zero(),
        }
    }

    /// The size in bits of the integers [`Transfer::weight`] computes with for index n
    /// (they grow linearly with n): a measure of its cost before paying it.
    pub fn weight_cost_bits(&self, n: &BigInt) -> BigUint {
        match self.local(n) {
            Some(k) => self.series.exact_bits(&k),
            None => BigUint::zero(),
        }
    }

    /// The weight at time `t` (zero when t is not a multiple of q).
    pub fn weight_at(&self, t: &Exact) -> Exact {
        let n = t / &self.quantum;
        if n.is_integer() {
            self.weight(&n.to_integer())
        } else {
            Exact::zero()
        }
    }

    /// A certified enclosure of the weight at t = n·q for n too large for the exact value
    /// (whose size grows linearly with n): `None` if the interval computation overflows.
    pub fn weight_enclosure(&self, n: &BigInt) -> Option<Enclosure> {
        match self.local(n) {
            Some(k) => self.series.enclosure(&k).map(|mut e| {
                // Every weight is an energy: ≥ 0.
                e.lo = e.lo.max(0.0);
                e
            }),
            None => Enclosure::of_exact(&Exact::zero()),
        }
    }

    /// Σ of the weights at times ≤ `horizon`, exactly, in O(d² log n).
    pub fn partial_sum(&self, horizon: &Exact) -> Exact {
        let n = (horizon / &self.quantum).floor().to_integer();
        match self.local(&n) {
            Some(k) => self.cumulative.coefficient(&k),
            None => Exact::zero(),
        }
    }

    /// The size in bits of the integers [`Transfer::partial_sum`] and [`Transfer::tail`]
    /// compute with at `horizon` (they grow linearly with it).
    pub fn tail_cost_bits(&self, horizon: &Exact) -> BigUint {
        let n = (horizon / &self.quantum).floor().to_integer();
        match self.local(&n) {
            Some(k) => self.cumulative.exact_bits(&k),
            None => BigUint::zero(),
        }
    }

    /// The energy still to arrive after `horizon`: T(1) − Σ_{t ≤ horizon} w, exactly. `None`
    /// for a lossless loop.
    pub fn tail(&self, horizon: &Exact) -> Option<Exact> {
        Some(self.steady()? - self.partial_sum(horizon))
    }

    /// The recurrence, on time indices n (t = n·q).
    pub fn recurrence(&self) -> Recurrence {
        let q = self.series.denominator().coeffs();
        let coefficients: Vec<(usize, String)> = q
            .iter()
            .enumerate()
            .skip(1)
            .filter(|(_, c)| !c.is_zero())
            .map(|(i, c)| (i, format_exact(&-c.clone())))
            .collect();
        let mut text = "w_n = ".to_string();
        let mut first = true;
        for (i, c) in q.iter().enumerate().skip(1) {
            if c.is_zero() {
                continue;
            }
            let c = -c.clone();
            let a = c.abs();
            let coef = if a.is_one() {
                String::new()
            } else {
                format!("{} ", format_exact(&a))
            };
            let sign = match (first, c.is_negative()) {
                (true, false) => "",
                (true, true) => "−",
                (false, false) => " + ",
                (false, true) => " − ",
            };
            text += &format!("{sign}{coef}w_(n−{i})");
            first = false;
        }
        let p = format!(
            "p(n − {})",
            format_exact(&Exact::from_integer(self.shift.clone()))
        );
        text += &if first { p } else { format!(" + {p}") };
        text += &format!(
            ", with p = P's coefficients ({} of them) and w_n = 0 for n < {}",
            self.series.numerator().coeffs().len(),
            self.shift
        );
        Recurrence { coefficients, text }
    }

    /// The closed form, printed.
    pub fn expression(&self) -> Expression {
        let p = self.series.numerator().coeffs();
        let q = self.series.denominator().coeffs();
        if let Some(f) = expr::families(&p, &q, &self.shift, &self.quantum) {
            let text = expr::print_families(&f);
            return Expression {
                families: Some(f),
                text,
            };
        }
        Expression {
            families: None,
            text: format!(
                "T(z) = {}, t = n·{}; {}",
                self,
                format_exact(&self.quantum),
                self.recurrence().text
            ),
        }
    }

    /// The dominant pole's modulus, certified (see [`DominantPole`]).
    pub fn dominant_pole(&self) -> DominantPole {
        let tap: &Tap = &self.chain.taps[self.index];
        pole::dominant_pole(
            &self.chain,
            tap,
            self.series.denominator().numerator(),
            &self.quantum,
        )
    }

    /// The ledger's geometric-decay bound, per unit time: in-flight energy after k bounces is
    /// at most (max R+T)ᵏ of the emitted energy and every crossing takes at most the longest
    /// hop h, so weights decay at least like (max R+T)^(t/h). Returns (max R+T, h, the rate
    /// per unit time, whether the certified pole agrees: upper^(h/q) · (max R+T) ≥ 1).
    pub fn decay_bound(&self, pole: &DominantPole) -> DecayBound {
        let h = Exact::from_integer(BigInt::from(self.longest_hop)) * self.quantum.clone();
        let rate = if self.longest_hop == 0 {
            0.0
        } else {
            exact_to_f64(&self.beta).powf(1.0 / exact_to_f64(&h))
        };
        let consistent = match (&pole.kind, &pole.upper) {
            (PoleKind::None, _) => true,
            (_, Some(u)) => {
                let p = num_traits::pow::Pow::pow(u, self.longest_hop as u64);
                p * self.beta.clone() >= Exact::one()
            }
            (_, None) => true,
        };
        DecayBound {
            max_r_plus_t: self.beta.clone(),
            longest_hop: h,
            rate_per_unit_time: rate,
            consistent,
        }
    }

    /// The exact train up to `horizon` by the recurrence, in at most `max_steps` steps (one
    /// per quantum): (train, whether it reached the horizon).
    pub fn train(&self, horizon: &Exact, max_steps: u64) -> (ImpulseTrain<Exact>, bool) {
        let (train, stop, _) = self.run::<Exact>(horizon, max_steps, usize::MAX);
        (train, stop.is_none())
    }

    /// Renders the train up to `horizon` by the recurrence: (train, stop, steps).
    fn run<S: Scalar>(&self, horizon: &Exact, max_steps: u64, max_terms: usize) -> Run<S> {
        let last = (horizon / &self.quantum).floor().to_integer() - &self.shift;
        if last.is_negative() {
            return (ImpulseTrain::empty(), None, 0);
        }
        let needed = last.to_u64().map_or(u64::MAX, |v| v.saturating_add(1));
        // A polynomial (no loop) ends with its last coefficient.
        let needed = if self.series.is_polynomial() {
            needed.min(self.series.numerator().coeffs().len() as u64)
        } else {
            needed
        };
        let steps = needed.min(max_steps);
        let q = &self.quantum;
        let time = |k: u64| -> Exact {
            (Exact::from_integer(self.shift.clone()) + Exact::from_integer(BigInt::from(k)))
                * q.clone()
        };
        let mut pairs: Vec<(Exact, S)> = Vec::new();
        let mut stop = None;
        let mut done = 0u64;
        if S::EXACT {
            let mut it = self.series.exact_terms();
            while done < steps {
                let w = it.next().expect("unbounded");
                if !w.is_zero() {
                    if pairs.len() >= max_terms {
                        stop = Some((StopReason::TermLimit, Some(time(done))));
                        break;
                    }
                    pairs.push((time(done), S::from_exact(&w)));
                }
                done += 1;
            }
        } else {
            let mut it = self.series.f64_terms();
            while done < steps {
                let w = it.next().expect("unbounded");
                if w != 0.0 {
                    if pairs.len() >= max_terms {
                        stop = Some((StopReason::TermLimit, Some(time(done))));
                        break;
                    }
                    pairs.push((time(done), S::from_f64(w)));
                }
                done += 1;
            }
        }
        if stop.is_none() && done < needed {
            stop = Some((StopReason::EventLimit, Some(time(done))));
        }
        (ImpulseTrain::from_pairs(pairs), stop, done)
    }
}

/// What [`Transfer::run`] returns: the train, why it stopped early (with the time up to
/// which it is complete), and the recurrence steps taken.
type Run<S> = (
    ImpulseTrain<Exact, S>,
    Option<(StopReason, Option<Exact>)>,
    u64,
);

/// The ledger's geometric-decay bound beside the certified pole.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DecayBound {
    /// The largest R + T of any scattering interface.
    #[serde(with = "crate::scalar::serde_exact")]
    pub max_r_plus_t: Exact,
    /// The longest crossing between neighbouring real interfaces (optical length).
    #[serde(with = "crate::scalar::serde_exact")]
    pub longest_hop: Exact,
    /// (max R+T)^(1/h): the energy the bound keeps per unit time.
    pub rate_per_unit_time: f64,
    /// Whether the certified pole is consistent with the bound (decays at least as fast).
    pub consistent: bool,
}

impl fmt::Display for Transfer {
    /// `z^s·(P)/(Q)`, e.g. `z/(1 − (1/2)z^4)`.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let p = self.series.numerator().coeffs();
        let q = self.series.denominator().coeffs();
        let lead = if self.shift.is_zero() {
            String::new()
        } else if self.shift.is_one() {
            "z".to_string()
        } else {
            format!("z^{}", self.shift)
        };
        let pp = expr::print_poly(&p, "z");
        let num = match (
            lead.is_empty(),
            p.len() == 1,
            p.first().is_some_and(|c| c.is_one()),
        ) {
            (true, _, _) => {
                if p.len() > 1 {
                    format!("({pp})")
                } else {
                    pp
                }
            }
            (false, true, true) => lead,
            (false, true, false) => format!("{pp}·{lead}"),
            (false, false, _) => format!("{lead}·({pp})"),
        };
        if q.len() <= 1 {
            return write!(f, "{num}");
        }
        write!(f, "{num}/({})", expr::print_poly(&q, "z"))
    }
}
