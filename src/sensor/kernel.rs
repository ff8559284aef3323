//! The combined symbolic kernel: light envelope ∗ detector response, in closed form.
//!
//! # How the closed forms are built
//!
//! A kernel is the convolution of any number of [`Envelope`]s, scaled by an `area`. It is
//! put in a canonical form:
//!
//! * Dirac factors vanish (δ is the identity of convolution).
//! * Gaussians merge into one Gaussian whose **variances add** (σ² = Σσᵢ², exact rational).
//! * `n` boxes of widths Wⱼ act as a difference operator: for any profile `c`,
//!   `c ∗ box_W = (C₁(t) − C₁(t − W)) / W`, with C₁ the antiderivative of c. So
//!   `c ∗ box_W₁ ∗ … ∗ box_Wₙ = (1/ΠW) Σ_{S ⊆ boxes} (−1)^|S| Cₙ(t − Σ_{j∈S} Wⱼ)`, where Cₙ
//!   is the n-th repeated antiderivative of c. Box ∗ box is thus the exact trapezoid
//!   (piecewise linear), three boxes a piecewise quadratic, and so on; with a Gaussian core
//!   the same formula gives the erf differences.
//! * Exponentials of distinct decays are split by partial fractions,
//!   `e₁ ∗ … ∗ e_p = Σᵢ Aᵢ eᵢ` with `Aᵢ = Π_{j≠i} τᵢ/(τᵢ − τⱼ)` (exact coefficients);
//!   m equal decays give the Gamma(m) density (exp ∗ exp = t e^(−t/τ)/τ²).
//! * An exponential of decay τ applied to a profile c gives g with `g + τ g' = c`, hence the
//!   antiderivatives `G_k = C_k − τ G_{k−1}`; only the density `G₀` needs its own formula:
//!   the exponential itself, Gamma(m), or for a Gaussian core the exponentially modified
//!   Gaussian `λ e^(λ²σ²/2 − λt) Φ((t − λσ²)/σ)` (λ = 1/τ), evaluated in log space.
//! * Repeated antiderivatives of the Dirac core are `t₊^(k−1)/(k−1)!` (exact); of the
//!   Gaussian core `I₀ = φ`, `I₁ = Φ`, `k·I_{k+1} = t·I_k + σ²·I_{k−1}`.
//!
//! erf/erfc come from `libm` (musl's, < 1 ulp; `statrs` 0.18's `erf` was measured off by
//! ~3·10⁻¹¹ near x = 0.7), and ln Φ from [`crate::numerics::special::ln_normal_cdf`].
//!
//! The cumulative integral F(t) = ∫_{−∞}^{t} kernel (the mass of (−∞, t), left-continuous,
//! so a Dirac at a bin edge belongs to the bin that starts there) gives every window integral
//! as F(b) − F(a).
//!
//! # Support and cut-off
//! Box/Dirac kernels have exact compact support `[0, ΣW]`. A Gaussian is cut at
//! ±[`GAUSSIAN_CUTOFF_SIGMAS`]·σ (one-sided tail mass 6·10⁻¹⁶), exponentials at
//! ([`EXPONENTIAL_CUTOFF_DECAYS`] + 4(q − 1)) times the largest decay for q exponentials
//! (tail mass below 2·10⁻¹⁶ for one exponential, e^(−36)). Outside the support F is clamped
//! to 0 and to the area, so the window integrals of a signal always sum to its total mass.
//!
//! # Unsupported
//! A Gaussian together with two or more exponentials of *equal* decay, and exponentials of
//! mixed multiplicities (τ₁, τ₁, τ₂), are rejected with [`SensorError::UnsupportedKernel`].
//! At most [`MAX_BOXES`] boxes. Exponentials of nearly equal but distinct decays are
//! ill-conditioned (the partial-fraction terms cancel).
//!
//! # Stable f64 evaluation
//! The sum over box shifts cancels terms as large as (ΣW)ⁿ/(n!·ΠW), so for very unequal
//! widths (or a box much narrower than σ) it would lose log₁₀ of that many digits
//! (`box:1 ∗ box:1.43·10⁻¹¹` gave a CDF of 1 + 6·10⁻⁸). Box-only kernels are therefore
//! evaluated in their exact local power form rounded once, and box kernels with a
//! Gaussian or exponential core whose closed form would amplify rounding by more than 10⁴
//! by quadrature against it (see the `piecewise` module).

use super::piecewise::{integrate, ln_condition, Pieces, MAX_CONDITION};
use super::{invalid, Envelope, Result, SensorError};
use crate::numerics::special::{erfc, ln_normal_cdf};
use crate::scalar::{exact_to_f64, format_exact, Exact};
use num_traits::{One, Signed, Zero};
use std::f64::consts::{PI, SQRT_2};

/// The largest number of box envelopes in one kernel (the closed form has 2ⁿ terms).
pub const MAX_BOXES: usize = 8;
/// Gaussians are cut off at this many standard deviations on each side.
pub const GAUSSIAN_CUTOFF_SIGMAS: f64 = 8.0;
/// A single exponential is cut off after this many decays (4 more per extra exponential).
pub const EXPONENTIAL_CUTOFF_DECAYS: f64 = 36.0;

/// Antiderivative orders used: up to `MAX_BOXES + 1`.
const ORDERS: usize = MAX_BOXES + 2;

/// A symbolic, closed-form convolution kernel: the convolution of [`Envelope`]s, times an
/// area. It knows its area, its support, its density at t and its integral over any window.
///
/// # Example
/// ```
/// use tprf::sensor::{Envelope, Kernel};
/// use tprf::parse_exact as q;
/// // box(1) ∗ box(2): the trapezoid rising as t/2 on [0,1], flat 1/2 on [1,2], falling on [2,3].
/// let k = Kernel::new(&["box:1".parse()?, "box:2".parse()?])?;
/// assert_eq!(k.density_exact(&q("1/2")?), Some(q("1/4")?));
/// assert_eq!(k.density_exact(&q("3/2")?), Some(q("1/2")?));
/// assert_eq!(k.integral_exact(&q("0")?, &q("3")?), Some(q("1")?));
/// // Gaussians: variances add, σ = √(0.3² + 0.4²) = 0.5.
/// let g = Kernel::new(&["gaussian:0.3".parse()?, "gaussian:0.4".parse()?])?;
/// assert!((g.integral(-0.5, 0.5) - 0.6826894921370859).abs() < 1e-12);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Kernel {
    envelopes: Vec<Envelope>,
    area: Exact,
    variance: Exact,
    exact: Option<ExactForm>,
    float: FloatForm,
}

/// The exact piecewise-polynomial form of a box/Dirac kernel.
#[derive(Debug, Clone, PartialEq)]
struct ExactForm {
    /// Number of boxes n.
    order: usize,
    /// area / (ΠW · n!).
    coefficient: Exact,
    /// (Σ_{j∈S} Wⱼ, Σ (−1)^|S|) over subsets S, equal shifts merged.
    shifts: Vec<(Exact, i64)>,
    /// The right end of the support, ΣW.
    hi: Exact,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Shape {
    /// Only a Gaussian: F(t) = area·Φ(t/σ), the fast path.
    Gaussian,
    /// Only Dirac factors.
    Dirac,
    /// Boxes (and Diracs) only: the stable local power form [`Pieces`].
    Boxes,
    /// Anything else: the general formula.
    General,
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Component {
    coefficient: f64,
    /// The decay τ; unused when `multiplicity == 0`.
    decay: f64,
    multiplicity: usize,
}

#[derive(Debug, Clone, PartialEq)]
struct FloatForm {
    shape: Shape,
    order: usize,
    /// (shift, sign / ΠW).
    shifts: Vec<(f64, f64)>,
    sigma: f64,
    components: Vec<Component>,
    area: f64,
    lo: f64,
    hi: f64,
    /// −1/(σ√2), for the Gaussian fast path.
    erfc_scale: f64,
    /// The boxes' stable local power form: of the whole kernel for [`Shape::Boxes`]; of the
    /// boxes alone (unit area) when a [`Shape::General`] closed form is ill-conditioned and
    /// the kernel is evaluated by quadrature against it instead.
    pieces: Option<Pieces>,
    /// The core's support [lo, hi] (Gaussian and exponential cut-offs) for the quadrature.
    core: (f64, f64),
    /// The core's smallest scale (σ or a decay), for the quadrature panels.
    core_scale: f64,
}

impl Kernel {
    /// The convolution of `envelopes` (unit area). An empty list is the Dirac kernel.
    ///
    /// Errors: an invalid envelope parameter, more than [`MAX_BOXES`] boxes, or a combination
    /// with no closed form here (see the module notes).
    pub fn new(envelopes: &[Envelope]) -> Result<Self> {
        Self::with_envelopes_and_area(envelopes.to_vec(), Exact::one())
    }

    /// The kernel of a single envelope.
    pub fn from_envelope(envelope: &Envelope) -> Result<Self> {
        Self::new(std::slice::from_ref(envelope))
    }

    /// The convolution of two kernels (areas multiply).
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Kernel;
    /// let pulse = Kernel::from_envelope(&"box:1".parse()?)?;
    /// let detector = Kernel::from_envelope(&"box:1".parse()?)?;
    /// let k = pulse.convolve(&detector)?; // the triangle on [0, 2]
    /// assert_eq!(k.density_exact(&tprf::parse_exact("1")?), Some(tprf::parse_exact("1")?));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn convolve(&self, other: &Kernel) -> Result<Self> {
        let mut envelopes = self.envelopes.clone();
        envelopes.extend(other.envelopes.iter().cloned());
        Self::with_envelopes_and_area(envelopes, self.area.clone() * other.area.clone())
    }

    /// The same shape with total area `area` (≥ 0), e.g. a detector gain or pulse energy.
    pub fn with_area(self, area: Exact) -> Result<Self> {
        Self::with_envelopes_and_area(self.envelopes, area)
    }

    fn with_envelopes_and_area(envelopes: Vec<Envelope>, area: Exact) -> Result<Self> {
        if area.is_negative() {
            return Err(invalid(
                "kernel area",
                format_exact(&area),
                "it must not be negative",
            ));
        }
        let mut boxes = Vec::new();
        let mut variance = Exact::zero();
        let mut decays: Vec<Exact> = Vec::new();
        for e in &envelopes {
            e.validate()?;
            match e {
                Envelope::Dirac => {}
                Envelope::Box { width } => boxes.push(width.clone()),
                Envelope::Gaussian { sigma } => variance += &(sigma.clone() * sigma.clone()),
                Envelope::Exponential { decay } => decays.push(decay.clone()),
            }
        }
        if boxes.len() > MAX_BOXES {
            return Err(SensorError::UnsupportedKernel(format!(
                "{} box envelopes; at most {MAX_BOXES} are supported",
                boxes.len()
            )));
        }
        let order = boxes.len();

        // Subset shifts Σ_{j∈S} Wⱼ with signs, equal shifts merged.
        let mut shifts: Vec<(Exact, i64)> = vec![(Exact::zero(), 1)];
        for w in &boxes {
            let mut next = shifts.clone();
            next.extend(
                shifts
                    .iter()
                    .map(|(s, sign)| (s.clone() + w.clone(), -sign)),
            );
            next.sort_by(|a, b| a.0.cmp(&b.0));
            let mut merged: Vec<(Exact, i64)> = Vec::with_capacity(next.len());
            for (s, sign) in next {
                match merged.last_mut() {
                    Some(last) if last.0 == s => last.1 += sign,
                    _ => merged.push((s, sign)),
                }
            }
            merged.retain(|(_, sign)| *sign != 0);
            shifts = merged;
        }
        let width_sum: Exact = boxes.iter().fold(Exact::zero(), |acc, w| acc + w);
        let width_product: Exact = boxes.iter().fold(Exact::one(), |acc, w| acc * w);

        // Exponential components: all equal (Gamma(m)) or all distinct (partial fractions).
        let mut sorted = decays.clone();
        sorted.sort();
        sorted.dedup();
        let components: Vec<Component> = if decays.is_empty() {
            vec![Component {
                coefficient: 1.0,
                decay: 0.0,
                multiplicity: 0,
            }]
        } else if sorted.len() == 1 {
            if decays.len() > 1 && !variance.is_zero() {
                return Err(SensorError::UnsupportedKernel(
                    "a Gaussian with two or more exponentials of equal decay has no closed form here"
                        .into(),
                ));
            }
            vec![Component {
                coefficient: 1.0,
                decay: exact_to_f64(&sorted[0]),
                multiplicity: decays.len(),
            }]
        } else if sorted.len() == decays.len() {
            sorted
                .iter()
                .enumerate()
                .map(|(i, ti)| {
                    let mut a = Exact::one();
                    for (j, tj) in sorted.iter().enumerate() {
                        if i != j {
                            a *= &(ti.clone() / (ti.clone() - tj.clone()));
                        }
                    }
                    Component {
                        coefficient: exact_to_f64(&a),
                        decay: exact_to_f64(ti),
                        multiplicity: 1,
                    }
                })
                .collect()
        } else {
            return Err(SensorError::UnsupportedKernel(
                "exponentials must have all equal or all distinct decays".into(),
            ));
        };

        let sigma = exact_to_f64(&variance).sqrt();
        let max_decay = sorted.last().map(exact_to_f64).unwrap_or(0.0);
        let exp_cut = if decays.is_empty() {
            0.0
        } else {
            (EXPONENTIAL_CUTOFF_DECAYS + 4.0 * (decays.len() - 1) as f64) * max_decay
        };
        let lo = -GAUSSIAN_CUTOFF_SIGMAS * sigma;
        let hi = exact_to_f64(&width_sum) + GAUSSIAN_CUTOFF_SIGMAS * sigma + exp_cut;
        let factorial: Exact =
            (1..=order as i64).fold(Exact::one(), |acc, k| acc * Exact::from_integer(k.into()));
        let shape = if order == 0 && decays.is_empty() {
            if variance.is_zero() {
                Shape::Dirac
            } else {
                Shape::Gaussian
            }
        } else if decays.is_empty() && variance.is_zero() {
            Shape::Boxes
        } else {
            Shape::General
        };
        let core = (lo, GAUSSIAN_CUTOFF_SIGMAS * sigma + exp_cut);
        let core_scale = sorted.first().map(exact_to_f64).map_or(sigma, |d| {
            if sigma > 0.0 {
                d.min(sigma)
            } else {
                d
            }
        });
        let box_widths: Vec<f64> = boxes.iter().map(exact_to_f64).collect();
        let pieces = match shape {
            Shape::Boxes => Some(Pieces::new(
                order,
                &(area.clone() / (width_product.clone() * factorial.clone())),
                &shifts,
                exact_to_f64(&area),
            )),
            Shape::General
                if order > 0 && ln_condition(&box_widths, core.1 - core.0) > MAX_CONDITION.ln() =>
            {
                Some(Pieces::new(
                    order,
                    &(Exact::one() / (width_product.clone() * factorial.clone())),
                    &shifts,
                    1.0,
                ))
            }
            _ => None,
        };
        let inverse_product = 1.0 / exact_to_f64(&width_product);
        let float = FloatForm {
            shape,
            order,
            shifts: shifts
                .iter()
                .map(|(s, sign)| (exact_to_f64(s), *sign as f64 * inverse_product))
                .collect(),
            sigma,
            components,
            area: exact_to_f64(&area),
            lo,
            hi,
            erfc_scale: if sigma > 0.0 {
                -1.0 / (sigma * SQRT_2)
            } else {
                0.0
            },
            pieces,
            core,
            core_scale,
        };
        let exact = (variance.is_zero() && decays.is_empty()).then(|| ExactForm {
            order,
            coefficient: area.clone() / (width_product * factorial),
            shifts,
            hi: width_sum,
        });
        Ok(Kernel {
            envelopes,
            area,
            variance,
            exact,
            float,
        })
    }

    /// The envelopes this kernel is the convolution of.
    pub fn envelopes(&self) -> &[Envelope] {
        &self.envelopes
    }

    /// The total area ∫ kernel (1 unless set by [`Kernel::with_area`]).
    pub fn area(&self) -> &Exact {
        &self.area
    }

    /// The variance of the merged Gaussian factor (Σσᵢ², exact; 0 if none).
    pub fn gaussian_variance(&self) -> &Exact {
        &self.variance
    }

    /// Whether the kernel is piecewise polynomial with exact rational values (only box and
    /// Dirac factors), so that [`Kernel::integral_exact`] returns `Some`.
    pub fn is_exact(&self) -> bool {
        self.exact.is_some()
    }

    /// Whether the kernel is a (scaled) Dirac δ: no box, Gaussian or exponential factor. Such
    /// a kernel has no density, only window integrals.
    pub fn is_dirac(&self) -> bool {
        self.float.shape == Shape::Dirac
    }

    /// The support `[lo, hi]` in `f64`, including the stated cut-offs. Outside it the density
    /// is taken as 0.
    pub fn support(&self) -> (f64, f64) {
        (self.float.lo, self.float.hi)
    }

    /// The exact support `[0, ΣW]` of a box/Dirac kernel, `None` otherwise.
    pub fn support_exact(&self) -> Option<(Exact, Exact)> {
        self.exact.as_ref().map(|e| (Exact::zero(), e.hi.clone()))
    }

    /// The density at `t`, or `None` for a pure Dirac kernel (which has no density).
    /// Boxes are closed on the left and open on the right.
    ///
    /// # Example
    /// ```
    /// use tprf::sensor::Kernel;
    /// let g = Kernel::from_envelope(&"gaussian:2".parse()?)?;
    /// let peak = 1.0 / (2.0 * (2.0 * std::f64::consts::PI).sqrt());
    /// assert!((g.density(0.0).unwrap() - peak).abs() < 1e-15);
    /// assert_eq!(Kernel::new(&[])?.density(0.0), None);
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn density(&self, t: f64) -> Option<f64> {
        let f = &self.float;
        match f.shape {
            Shape::Dirac => None,
            _ if t < f.lo || t > f.hi => Some(0.0),
            Shape::Gaussian => Some(f.area * gaussian_density(t, f.sigma)),
            Shape::Boxes => Some(f.boxes().density(t)),
            // A convolution of non-negative densities with area ≥ 0 is non-negative, but
            // the alternating sum over shifts cancels to a rounding error near the support's
            // end (box:1 ∗ box:3 gave −5.6·10⁻¹⁷ at t = 4): clamp it, keeping a NaN visible.
            Shape::General => {
                let d = f.area * f.general(t, true);
                Some(if d < 0.0 { 0.0 } else { d })
            }
        }
    }

    /// The exact density at `t` of a kernel with at least one box and no Gaussian or
    /// exponential factor; `None` otherwise.
    pub fn density_exact(&self, t: &Exact) -> Option<Exact> {
        let e = self.exact.as_ref()?;
        if e.order == 0 {
            return None;
        }
        if t.is_negative() || *t >= e.hi {
            return Some(Exact::zero());
        }
        let mut sum = Exact::zero();
        for (s, sign) in &e.shifts {
            let y = t.clone() - s.clone();
            if !y.is_negative() {
                sum += &(num_traits::pow(y, e.order - 1) * Exact::from_integer((*sign).into()));
            }
        }
        Some(sum * e.coefficient.clone() * Exact::from_integer(e.order.into()))
    }

    /// The cumulative integral F(t) = ∫_{−∞}^{t} kernel: the mass of (−∞, t).
    #[inline]
    pub fn cdf(&self, t: f64) -> f64 {
        let f = &self.float;
        if t <= f.lo {
            return 0.0;
        }
        if t >= f.hi {
            return f.area;
        }
        match f.shape {
            Shape::Gaussian => f.area * 0.5 * erfc(t * f.erfc_scale),
            // A Dirac has lo = hi = 0, so only t = NaN gets here.
            Shape::Dirac => f64::NAN,
            Shape::Boxes => f.boxes().cdf(t),
            Shape::General => (f.area * f.general(t, false)).clamp(0.0, f.area),
        }
    }

    /// The exact cumulative integral of a box/Dirac kernel; `None` otherwise.
    pub fn cdf_exact(&self, t: &Exact) -> Option<Exact> {
        let e = self.exact.as_ref()?;
        if !t.is_positive() {
            return Some(Exact::zero());
        }
        if *t >= e.hi {
            return Some(self.area.clone());
        }
        let mut sum = Exact::zero();
        for (s, sign) in &e.shifts {
            let y = t.clone() - s.clone();
            if y.is_positive() {
                sum += &(num_traits::pow(y, e.order) * Exact::from_integer((*sign).into()));
            }
        }
        Some(sum * e.coefficient.clone())
    }

    /// ∫_a^b kernel = F(b) − F(a) (over the half-open window `[a, b)`).
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        self.cdf(b) - self.cdf(a)
    }

    /// The exact ∫_a^b of a box/Dirac kernel; `None` otherwise.
    pub fn integral_exact(&self, a: &Exact, b: &Exact) -> Option<Exact> {
        Some(self.cdf_exact(b)? - self.cdf_exact(a)?)
    }
}

impl FloatForm {
    /// The box form of a [`Shape::Boxes`] kernel (always built for that shape).
    fn boxes(&self) -> &Pieces {
        self.pieces
            .as_ref()
            .expect("a box kernel always has its local power form")
    }

    /// The unit-area density (`density`) or CDF of a [`Shape::General`] kernel: the closed
    /// form where it is well-conditioned, otherwise the convolution integral of the boxes'
    /// stable form against the core, `∫ B(u) K(t − u) du` where t − u lies in the core's
    /// support, plus `F_B(t − core hi)` where K has reached its area 1.
    fn general(&self, t: f64, density: bool) -> f64 {
        let Some(boxes) = &self.pieces else {
            return if density {
                self.raw(self.order, t, true)
            } else {
                self.raw(self.order + 1, t, false)
            };
        };
        let (core_lo, core_hi) = self.core;
        let a = f64::max(0.0, t - core_hi);
        let b = f64::min(boxes.hi(), t - core_lo);
        let k = usize::from(!density);
        let core = |x: f64| -> f64 {
            self.components
                .iter()
                .map(|c| c.coefficient * self.core(c, k, x, true))
                .sum()
        };
        let scale = self.core_scale;
        let mut inner = 0.0;
        for (i, (knot, next)) in boxes.windows().enumerate() {
            let (lo, hi) = (knot.max(a), next.min(b));
            if lo.partial_cmp(&hi) != Some(std::cmp::Ordering::Less) {
                continue;
            }
            inner += if hi - lo <= scale {
                // A window no longer than the core's scale: integrate in the boxes' variable,
                // so that its ends are the exact f64 knots (the core is smooth across it).
                integrate(lo, hi, &mut Vec::new(), t, scale, |u| {
                    core(t - u) * boxes.density_on(i, u - knot)
                })
            } else {
                // A long window: integrate in the core's variable x = t − u, where a narrow
                // core is resolved next to its kink at 0; the box polynomial is evaluated in
                // its own piece at (t − knot) − x.
                let offset = t - knot;
                integrate(t - hi, t - lo, &mut Vec::new(), 0.0, scale, |x| {
                    core(x) * boxes.density_on(i, offset - x)
                })
            };
        }
        if density {
            inner
        } else {
            inner + boxes.cdf(t - core_hi)
        }
    }

    /// Σ_components coefficient · Σ_shifts β · (k-th antiderivative of the core)(t − s).
    fn raw(&self, k: usize, t: f64, closed: bool) -> f64 {
        let mut total = 0.0;
        for c in &self.components {
            let mut sum = 0.0;
            for &(shift, beta) in &self.shifts {
                sum += beta * self.core(c, k, t - shift, closed);
            }
            total += c.coefficient * sum;
        }
        total
    }

    /// The k-th repeated antiderivative of the core (Dirac or Gaussian, then `multiplicity`
    /// exponentials of the component's decay) at x.
    fn core(&self, c: &Component, k: usize, x: f64, closed: bool) -> f64 {
        let mut level = [0.0; ORDERS];
        self.base(k, x, closed, &mut level);
        let tau = c.decay;
        for l in 1..=c.multiplicity {
            let mut next = [0.0; ORDERS];
            next[0] = self.exponential_density(l, tau, x);
            for j in 1..=k {
                next[j] = level[j] - tau * next[j - 1];
            }
            level = next;
        }
        level[k]
    }

    /// Antiderivatives 0..=k of the Dirac (σ = 0) or Gaussian core at x.
    fn base(&self, k: usize, x: f64, closed: bool, out: &mut [f64; ORDERS]) {
        let sigma = self.sigma;
        if sigma == 0.0 {
            // δ has no value (never needed); C_j = x₊^(j−1)/(j−1)!.
            if x > 0.0 || (closed && x == 0.0) {
                let mut p = 1.0;
                for (j, slot) in out.iter_mut().enumerate().take(k + 1).skip(1) {
                    if j >= 2 {
                        p *= x / (j - 1) as f64;
                    }
                    *slot = p;
                }
            }
            return;
        }
        out[0] = gaussian_density(x, sigma);
        if k >= 1 {
            out[1] = 0.5 * erfc(-x / (sigma * SQRT_2));
        }
        let s2 = sigma * sigma;
        for j in 1..k {
            out[j + 1] = (x * out[j] + s2 * out[j - 1]) / j as f64;
        }
    }

    /// The density of (core ∗ l exponentials of decay τ) at x.
    fn exponential_density(&self, l: usize, tau: f64, x: f64) -> f64 {
        let lambda = 1.0 / tau;
        let sigma = self.sigma;
        if sigma > 0.0 {
            // Exponentially modified Gaussian (l = 1 only; others rejected at construction).
            return emg_density(x, sigma, lambda);
        }
        if x < 0.0 {
            return 0.0;
        }
        if l == 1 {
            return lambda * (-lambda * x).exp();
        }
        if x == 0.0 {
            return 0.0;
        }
        let ln_factorial: f64 = (1..l).map(|j| (j as f64).ln()).sum();
        (l as f64 * lambda.ln() + (l - 1) as f64 * x.ln() - lambda * x - ln_factorial).exp()
    }
}

/// The exponentially modified Gaussian λ e^(λ²σ²/2 − λx) Φ(z), z = x/σ − λσ, in a form that
/// is stable in every regime.
///
/// Where z < −30 (far left of the Gaussian, or σ ≫ τ = 1/λ) the Mills-ratio series
/// Φ(z) = φ(z)/|z| · (1 − 1/z² + 3/z⁴ − …) is used with the exponents combined by hand:
/// λ²σ²/2 − λx − z²/2 = −x²/(2σ²) exactly, so the density is
/// λ/(|z|√(2π)) · e^(−x²/(2σ²)) · series, with no huge terms cancelling. Elsewhere
/// ln Φ(z) is moderate and the direct form is accurate.
fn emg_density(x: f64, sigma: f64, lambda: f64) -> f64 {
    let z = x / sigma - lambda * sigma;
    if z < -30.0 {
        let r = 1.0 / (z * z);
        let series = 1.0 - r * (1.0 - 3.0 * r * (1.0 - 5.0 * r * (1.0 - 7.0 * r)));
        let u = x / sigma;
        return lambda / (-z * (2.0 * PI).sqrt()) * (-0.5 * u * u).exp() * series;
    }
    lambda * (0.5 * lambda * lambda * sigma * sigma - lambda * x + ln_normal_cdf(z)).exp()
}

/// The normal density of standard deviation σ at x.
#[inline]
fn gaussian_density(x: f64, sigma: f64) -> f64 {
    let u = x / sigma;
    (-0.5 * u * u).exp() / (sigma * (2.0 * PI).sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scalar::ratio;

    fn env(s: &str) -> Envelope {
        s.parse().unwrap()
    }

    /// Composite Simpson's rule with n (even) intervals: an independent quadrature.
    fn simpson(f: impl Fn(f64) -> f64, a: f64, b: f64, n: usize) -> f64 {
        let h = (b - a) / n as f64;
        let mut s = f(a) + f(b);
        for i in 1..n {
            s += f(a + i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        s * h / 3.0
    }

    #[test]
    fn exp_cdf_is_one_minus_exponential() {
        // F(t) = 1 − e^(−t/τ) for the one-sided exponential (hand-derived).
        let k = Kernel::from_envelope(&env("exp:0.5")).unwrap();
        for t in [0.1, 0.5, 2.0, 7.0] {
            assert!((k.cdf(t) - (1.0 - (-t / 0.5f64).exp())).abs() < 1e-15);
        }
        assert_eq!(k.cdf(0.0), 0.0);
        assert_eq!(k.cdf(-1.0), 0.0);
    }

    #[test]
    fn exp_exp_equal_is_gamma_and_distinct_is_biexponential() {
        // Equal decays: t e^(−t/τ)/τ², CDF 1 − e^(−t/τ)(1 + t/τ) (hand-derived).
        let k = Kernel::new(&[env("exp:2"), env("exp:2")]).unwrap();
        for t in [0.5, 1.0, 3.0, 10.0] {
            let d = t * (-t / 2.0f64).exp() / 4.0;
            assert!((k.density(t).unwrap() - d).abs() < 1e-15);
            let f = 1.0 - (-t / 2.0f64).exp() * (1.0 + t / 2.0);
            assert!((k.cdf(t) - f).abs() < 1e-14);
        }
        // Distinct: (e^(−t/τ₁) − e^(−t/τ₂))/(τ₁ − τ₂) with τ₁ = 1, τ₂ = 3.
        let k = Kernel::new(&[env("exp:1"), env("exp:3")]).unwrap();
        for t in [0.5f64, 1.0, 3.0, 10.0] {
            let d = ((-t).exp() - (-t / 3.0f64).exp()) / (1.0 - 3.0);
            assert!((k.density(t).unwrap() - d).abs() < 1e-15);
        }
    }

    #[test]
    fn emg_matches_quadrature_of_gaussian_times_exponential() {
        // (Gaussian ∗ exp)(t) = ∫₀^∞ λe^(−λs) φ_σ(t − s) ds, by Simpson over s ∈ [0, 40τ].
        let k = Kernel::new(&[env("gaussian:0.3"), env("exp:0.7")]).unwrap();
        let (sigma, tau) = (0.3, 0.7);
        for t in [-0.5, 0.0, 0.4, 1.5, 4.0] {
            let q = simpson(
                |s| (-s / tau).exp() / tau * gaussian_density(t - s, sigma),
                0.0,
                40.0 * tau,
                20_000,
            );
            assert!((k.density(t).unwrap() - q).abs() < 1e-10, "t={t}");
        }
        // Its CDF is the integral of its density.
        let q = simpson(|t| k.density(t).unwrap(), -3.0, 1.2, 20_000);
        assert!((k.integral(-3.0, 1.2) - q).abs() < 1e-10);
    }

    #[test]
    fn emg_is_stable_when_the_decay_is_tiny() {
        // τ ≪ σ: the EMG tends to the Gaussian itself (λσ = 10⁴, naive form overflows).
        let k = Kernel::new(&[env("gaussian:1"), env("exp:1/10000")]).unwrap();
        for t in [-3.0, 0.0, 2.0] {
            let d = k.density(t).unwrap();
            let g = gaussian_density(t - 1e-4, 1.0);
            assert!(d.is_finite() && (d - g).abs() < 1e-6, "t={t} {d} {g}");
        }
    }

    #[test]
    fn emg_is_finite_and_tends_to_the_gaussian_when_sigma_dwarfs_the_decay() {
        // σ = 1, τ = 10⁻¹² (λσ = 10¹²): the naive exponent λ²σ²/2 = 5·10²³ overflows, and
        // its cancellation against ln Φ loses everything. The limit is the Gaussian shifted
        // by τ, so φ(t) itself to ~1e-12.
        for t in [-5.0, -1.0, 0.0, 0.5, 3.0] {
            let d = emg_density(t, 1.0, 1e12);
            let g = gaussian_density(t, 1.0);
            assert!(
                d.is_finite() && (d - g).abs() <= 1e-9 * g,
                "t={t}: {d} vs {g}"
            );
        }
        // Both branches agree where they meet (z = −30): continuity of the stable form.
        let (sigma, lambda) = (1.0, 20.0);
        let x = (-30.0 + lambda * sigma) * sigma;
        let below = emg_density(x - 1e-9, sigma, lambda);
        let above = emg_density(x + 1e-9, sigma, lambda);
        assert!((below - above).abs() <= 1e-6 * above, "{below} {above}");
        // And a kernel with σ = 10¹⁰ τ integrates to 1 over its support.
        let k = Kernel::new(&[env("gaussian:1"), env("exp:1/10000000000")]).unwrap();
        let (lo, hi) = k.support();
        assert!((k.integral(lo, hi) - 1.0).abs() < 1e-12);
        assert!(k.density(0.3).unwrap().is_finite());
    }

    #[test]
    fn box_gaussian_and_box_exp_match_quadrature() {
        for spec in [
            [env("box:0.5"), env("gaussian:0.2")],
            [env("box:0.5"), env("exp:0.3")],
        ] {
            let k = Kernel::new(&spec).unwrap();
            // Density against the definition ∫ box(s) g(t − s) ds, by Simpson over the box.
            let single = Kernel::from_envelope(&spec[1]).unwrap();
            for t in [0.1, 0.3, 0.6, 1.2] {
                // Integrate only where the integrand is smooth (the exponential jumps at s = t).
                let upper = f64::min(0.5, t - single.support().0);
                let q = simpson(|s| 2.0 * single.density(t - s).unwrap(), 0.0, upper, 20_000);
                assert!((k.density(t).unwrap() - q).abs() < 1e-6, "{spec:?} t={t}");
            }
            // Area 1 over the support.
            let (lo, hi) = k.support();
            assert!((k.integral(lo, hi) - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn unsupported_combinations_are_errors() {
        let e = Kernel::new(&[env("gaussian:1"), env("exp:1"), env("exp:1")]).unwrap_err();
        assert!(matches!(e, SensorError::UnsupportedKernel(_)));
        let e = Kernel::new(&[env("exp:1"), env("exp:1"), env("exp:2")]).unwrap_err();
        assert!(matches!(e, SensorError::UnsupportedKernel(_)));
        let boxes = vec![env("box:1"); MAX_BOXES + 1];
        assert!(matches!(
            Kernel::new(&boxes).unwrap_err(),
            SensorError::UnsupportedKernel(_)
        ));
        let e = Kernel::new(&[])
            .unwrap()
            .with_area(ratio(-1, 2))
            .unwrap_err();
        assert!(e.to_string().contains("kernel area = -1/2"), "{e}");
    }

    #[test]
    fn three_boxes_give_the_quadratic_b_spline() {
        // box(1)³ is the quadratic B-spline: t²/2 on [0,1], (−2t² + 6t − 3)/2 on [1,2].
        let k = Kernel::new(&[env("box:1"), env("box:1"), env("box:1")]).unwrap();
        assert_eq!(k.density_exact(&ratio(1, 2)), Some(ratio(1, 8)));
        assert_eq!(k.density_exact(&ratio(3, 2)), Some(ratio(3, 4)));
        assert_eq!(k.cdf_exact(&ratio(3, 2)), Some(ratio(1, 2)));
        // The f64 path agrees with the exact one.
        assert!((k.density(1.5).unwrap() - 0.75).abs() < 1e-15);
    }
}
