//! Globally adaptive Gauss–Kronrod quadrature with breakpoints and exact 1/√ end points.
//!
//! # The rule
//!
//! Each panel is integrated by the 15-point Kronrod rule K15 with its embedded 7-point Gauss
//! rule G7; |K15 − G7| is the panel's error estimate. (It is the error of G7, so for smooth
//! integrands it exceeds the error of the returned K15 value by a wide margin; it is an
//! estimate, not a proof.) The panels wait in a priority queue ordered by their estimates:
//! each step bisects the worst one, and the total value, error and Σ|f|·w are kept as running
//! (compensated) sums, so a step costs O(log n) and never re-scans the panels. It stops when
//! the total estimate is ≤ max(`abs_tol`, `rel_tol`·|value|) ([`QuadratureStop::Converged`]),
//! when the panel budget is spent ([`QuadratureStop::PanelLimit`]), or when the worst panel
//! is too narrow to bisect in `f64` ([`QuadratureStop::Unsplittable`]). The result states its
//! error: [`Integral::abs_error`] is the sum of the panel estimates plus a rounding allowance
//! 50·ε·Σ|f|·w.
//!
//! # Breakpoints
//!
//! Kinks, jumps and onsets inside (a, b) ([`Quadrature::with_breakpoints`]) start the
//! adaptivity as separate panels, so no panel straddles them; the panels then compete in one
//! queue for the budget.
//!
//! # 1/√ end points
//!
//! An integrable inverse-square-root singularity at an end ([`EndpointSingularity`]) is
//! removed exactly by substitution, instead of being chased by bisection:
//!
//! - ∫_a^c f(t)/√(t − a) dt = ∫_0^{√(c−a)} 2 f(a + u²) du   (t = a + u²),
//! - ∫_c^b f(t)/√(b − t) dt = ∫_0^{√(b−c)} 2 f(b − u²) du   (t = b − u²),
//!
//! on the first (last) piece between the end and the first (last) breakpoint; both at once
//! split (a, b) at its midpoint when no breakpoint does. The caller passes the smooth factor
//! f and the rule integrates f(t)·w(t) with w = 1/√(t − a), 1/√(b − t) or 1/√((t − a)(b − t)).
//! The weight is never evaluated at a singular point, but f may be evaluated at the end
//! itself (a + u² rounds to a for tiny u), so f must be finite there. The 2D diffuse single
//! bounce has exactly this 1/√(t − t0) onset.
//!
//! # Example
//! ```
//! use tprf::numerics::quadrature::{EndpointSingularity, Quadrature, QuadratureStop};
//! // ∫_0^4 e^{−t}/√t dt = √π·erf(2).
//! let q = Quadrature::new(1e-14, 1e-13)?.with_singularity(EndpointSingularity::InverseSqrtStart);
//! let i = q.integrate(|t: f64| (-t).exp(), 0.0, 4.0)?;
//! let exact = std::f64::consts::PI.sqrt() * libm::erf(2.0);
//! assert!((i.value - exact).abs() <= i.abs_error && i.abs_error < 1e-12);
//! assert_eq!(i.stop, QuadratureStop::Converged);
//! # Ok::<(), tprf::numerics::NumericsError>(())
//! ```

use super::{check_finite, check_nonnegative, CompensatedSum, NumericsError};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// The default panel budget of [`Quadrature`].
pub const DEFAULT_MAX_PANELS: usize = 4000;

/// Kronrod abscissae on [−1, 1] (the positive half; the last is the centre).
pub(crate) const XGK: [f64; 8] = [
    0.991_455_371_120_812_6,
    0.949_107_912_342_758_5,
    0.864_864_423_359_769_1,
    0.741_531_185_599_394_4,
    0.586_087_235_467_691_1,
    0.405_845_151_377_397_2,
    0.207_784_955_007_898_5,
    0.0,
];
/// Kronrod weights for [`XGK`].
pub(crate) const WGK: [f64; 8] = [
    0.022_935_322_010_529_22,
    0.063_092_092_629_978_55,
    0.104_790_010_322_250_2,
    0.140_653_259_715_525_9,
    0.169_004_726_639_267_9,
    0.190_350_578_064_785_4,
    0.204_432_940_075_298_9,
    0.209_482_141_084_727_8,
];
/// Gauss weights of the embedded 7-point rule (at the odd Kronrod abscissae and the centre).
pub(crate) const WG: [f64; 4] = [
    0.129_484_966_168_869_7,
    0.279_705_391_489_276_7,
    0.381_830_050_505_118_9,
    0.417_959_183_673_469_4,
];

/// An integrable 1/√ singularity at an end of the interval (module docs). The integrand is
/// f(t)·w(t) with f the function passed to [`Quadrature::integrate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EndpointSingularity {
    /// w = 1: no singular weight.
    #[default]
    None,
    /// w = 1/√(t − a).
    InverseSqrtStart,
    /// w = 1/√(b − t).
    InverseSqrtEnd,
    /// w = 1/√((t − a)(b − t)).
    InverseSqrtBoth,
}

impl EndpointSingularity {
    fn at_start(self) -> bool {
        matches!(self, Self::InverseSqrtStart | Self::InverseSqrtBoth)
    }
    fn at_end(self) -> bool {
        matches!(self, Self::InverseSqrtEnd | Self::InverseSqrtBoth)
    }
}

/// Why the quadrature stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum QuadratureStop {
    /// The error estimate met the tolerance.
    Converged,
    /// The panel budget was spent first; the value and its error estimate are what was
    /// reached.
    PanelLimit,
    /// The worst panel became too narrow to bisect in `f64` first.
    Unsplittable,
}

/// A numerical integral with its error estimate and stop reason.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Integral {
    /// The value (sum of the panels' K15 estimates).
    pub value: f64,
    /// The estimated absolute error: Σ |K15 − G7| over the final panels plus a rounding
    /// allowance 50·ε·Σ|f|·w (module docs).
    pub abs_error: f64,
    /// The number of final panels.
    pub panels: usize,
    /// The number of integrand evaluations.
    pub evaluations: usize,
    /// Why it stopped.
    pub stop: QuadratureStop,
}

impl Integral {
    /// The integral of nothing (an empty interval): exactly 0.
    pub fn zero() -> Self {
        Self {
            value: 0.0,
            abs_error: 0.0,
            panels: 0,
            evaluations: 0,
            stop: QuadratureStop::Converged,
        }
    }

    /// Whether the tolerance was met.
    pub fn converged(&self) -> bool {
        self.stop == QuadratureStop::Converged
    }

    /// The integral if it converged, else [`NumericsError::NotConverged`] stating what was
    /// reached.
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::quadrature::Quadrature;
    /// // A two-panel budget cannot resolve ∫_0^1 t^{−0.9} dt = 10 to 1e−12.
    /// let i = Quadrature::new(0.0, 1e-12)?.with_max_panels(2).integrate(|t: f64| t.powf(-0.9), 0.0, 1.0)?;
    /// assert!(!i.converged());
    /// assert!(i.require_converged().is_err());
    /// # Ok::<(), tprf::numerics::NumericsError>(())
    /// ```
    pub fn require_converged(self) -> Result<Self, NumericsError> {
        if self.converged() {
            Ok(self)
        } else {
            Err(NumericsError::NotConverged {
                what: "adaptive quadrature",
                why: format!(
                    "value {} with estimated error {} after {} panels ({:?})",
                    self.value, self.abs_error, self.panels, self.stop
                ),
            })
        }
    }

    /// The sum of two integrals (over adjacent intervals): values and errors add; the stop
    /// reason is the first that did not converge.
    pub fn plus(self, other: Integral) -> Integral {
        Integral {
            value: self.value + other.value,
            abs_error: self.abs_error + other.abs_error,
            panels: self.panels + other.panels,
            evaluations: self.evaluations + other.evaluations,
            stop: if self.converged() {
                other.stop
            } else {
                self.stop
            },
        }
    }
}

/// How a piece's integration variable maps to t.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Map {
    /// t = x.
    Plain,
    /// t = a + x², with the Jacobian 2x cancelling 1/√(t − a).
    FromStart,
    /// t = b − x², with the Jacobian 2x cancelling 1/√(b − t).
    FromEnd,
}

/// One panel of the queue, ordered by its error estimate.
#[derive(Debug, Clone, Copy)]
struct Panel {
    lo: f64,
    hi: f64,
    map: Map,
    value: f64,
    error: f64,
    abs: f64,
}

impl PartialEq for Panel {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Panel {}
impl PartialOrd for Panel {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Panel {
    fn cmp(&self, other: &Self) -> Ordering {
        self.error.total_cmp(&other.error)
    }
}

/// The adaptive integrator (module docs), configured builder-style.
#[derive(Debug, Clone, PartialEq)]
pub struct Quadrature {
    abs_tol: f64,
    rel_tol: f64,
    max_panels: usize,
    breakpoints: Vec<f64>,
    singularity: EndpointSingularity,
}

impl Quadrature {
    /// An integrator to the tolerance max(`abs_tol`, `rel_tol`·|value|) with
    /// [`DEFAULT_MAX_PANELS`] panels, no breakpoints and no singular weight.
    ///
    /// Errors: a tolerance that is negative or not finite, or both tolerances 0.
    pub fn new(abs_tol: f64, rel_tol: f64) -> Result<Self, NumericsError> {
        check_nonnegative("abs_tol", abs_tol)?;
        check_nonnegative("rel_tol", rel_tol)?;
        if abs_tol == 0.0 && rel_tol == 0.0 {
            return Err(NumericsError::InvalidParameter {
                name: "abs_tol",
                value: "0 (and rel_tol 0)".into(),
                why: "at least one tolerance must be > 0",
            });
        }
        Ok(Self {
            abs_tol,
            rel_tol,
            max_panels: DEFAULT_MAX_PANELS,
            breakpoints: Vec::new(),
            singularity: EndpointSingularity::None,
        })
    }

    /// The panel budget (at least 1; 0 counts as 1). Breakpoints that already make more
    /// pieces are all kept.
    pub fn with_max_panels(mut self, max_panels: usize) -> Self {
        self.max_panels = max_panels.max(1);
        self
    }

    /// Points where the integrand has a kink, jump or onset; those outside the open interval
    /// (a, b) of a call are ignored. A non-finite point is an error at
    /// [`Quadrature::integrate`].
    pub fn with_breakpoints(mut self, points: impl IntoIterator<Item = f64>) -> Self {
        self.breakpoints = points.into_iter().collect();
        self
    }

    /// The singular weight at the ends (module docs).
    pub fn with_singularity(mut self, singularity: EndpointSingularity) -> Self {
        self.singularity = singularity;
        self
    }

    /// ∫_a^b f(t)·w(t) dt (module docs) for finite a ≤ b.
    ///
    /// Errors: a non-finite or inverted bound, a non-finite breakpoint, or an integrand
    /// value that is not finite ([`NumericsError::NonFinite`]). Not meeting the tolerance is
    /// not an error: see [`Integral::stop`] and [`Integral::require_converged`].
    ///
    /// # Example
    /// ```
    /// use tprf::numerics::quadrature::Quadrature;
    /// // ∫_0^3 |t − 1| dt = 1/2 + 2: with the kink as a breakpoint, two panels are exact.
    /// let i = Quadrature::new(1e-14, 0.0)?.with_breakpoints([1.0]).integrate(|t: f64| (t - 1.0).abs(), 0.0, 3.0)?;
    /// assert!((i.value - 2.5).abs() < 1e-15 && i.panels == 2);
    /// # Ok::<(), tprf::numerics::NumericsError>(())
    /// ```
    pub fn integrate(
        &self,
        f: impl Fn(f64) -> f64,
        a: f64,
        b: f64,
    ) -> Result<Integral, NumericsError> {
        check_finite("a", a)?;
        check_finite("b", b)?;
        if b < a {
            return Err(NumericsError::InvalidParameter {
                name: "b",
                value: format!("{b} (a = {a})"),
                why: "the upper bound must not be below the lower bound",
            });
        }
        for &p in &self.breakpoints {
            check_finite("breakpoints", p)?;
        }
        if a == b {
            return Ok(Integral::zero());
        }
        let s = self.singularity;
        let mut cuts: Vec<f64> = std::iter::once(a)
            .chain(self.breakpoints.iter().copied().filter(|&p| p > a && p < b))
            .chain(std::iter::once(b))
            .collect();
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        if s == EndpointSingularity::InverseSqrtBoth && cuts.len() == 2 {
            let mid = 0.5 * (a + b);
            if mid > a && mid < b {
                cuts.insert(1, mid);
            }
        }
        // The weight's regular factors in t (the singular ones are absorbed by the maps).
        let w_start = |t: f64| {
            if s.at_start() {
                1.0 / (t - a).sqrt()
            } else {
                1.0
            }
        };
        let w_end = |t: f64| {
            if s.at_end() {
                1.0 / (b - t).sqrt()
            } else {
                1.0
            }
        };
        let eval = |map: Map, x: f64| -> Result<f64, NumericsError> {
            let (t, factor) = match map {
                Map::Plain => (x, w_start(x) * w_end(x)),
                Map::FromStart => {
                    let t = a + x * x;
                    (t, 2.0 * w_end(t))
                }
                Map::FromEnd => {
                    let t = b - x * x;
                    (t, 2.0 * w_start(t))
                }
            };
            let v = f(t);
            if !v.is_finite() {
                return Err(NumericsError::NonFinite {
                    what: "integrand",
                    at: format!("t = {t}"),
                    value: v,
                });
            }
            Ok(v * factor)
        };
        let panel = |map: Map, lo: f64, hi: f64| -> Result<Panel, NumericsError> {
            let (value, error, abs) = gk15(&|x| eval(map, x), lo, hi)?;
            Ok(Panel {
                lo,
                hi,
                map,
                value,
                error,
                abs,
            })
        };
        let pieces = cuts.len() - 1;
        let mut heap = BinaryHeap::with_capacity(self.max_panels.max(pieces) + 2);
        let (mut value, mut error, mut abs) = (
            CompensatedSum::default(),
            CompensatedSum::default(),
            CompensatedSum::default(),
        );
        for (k, w) in cuts.windows(2).enumerate() {
            let p = if k == 0 && s.at_start() {
                panel(Map::FromStart, 0.0, (w[1] - a).sqrt())?
            } else if k + 1 == pieces && s.at_end() {
                panel(Map::FromEnd, 0.0, (b - w[0]).sqrt())?
            } else {
                panel(Map::Plain, w[0], w[1])?
            };
            value.add(p.value);
            error.add(p.error);
            abs.add(p.abs);
            heap.push(p);
        }
        let mut evaluations = 15 * pieces;
        let stop = loop {
            if error.value() <= self.abs_tol.max(self.rel_tol * value.value().abs()) {
                break QuadratureStop::Converged;
            }
            if heap.len() >= self.max_panels {
                break QuadratureStop::PanelLimit;
            }
            let Some(worst) = heap.pop() else {
                break QuadratureStop::Converged;
            };
            let mid = 0.5 * (worst.lo + worst.hi);
            if !(mid > worst.lo && mid < worst.hi) {
                heap.push(worst);
                break QuadratureStop::Unsplittable;
            }
            let left = panel(worst.map, worst.lo, mid)?;
            let right = panel(worst.map, mid, worst.hi)?;
            evaluations += 30;
            for (sum, old, l, r) in [
                (&mut value, worst.value, left.value, right.value),
                (&mut error, worst.error, left.error, right.error),
                (&mut abs, worst.abs, left.abs, right.abs),
            ] {
                sum.add(-old);
                sum.add(l);
                sum.add(r);
            }
            heap.push(left);
            heap.push(right);
        };
        // The returned figures are summed afresh from the final panels.
        let (mut v, mut e, mut m) = (
            CompensatedSum::default(),
            CompensatedSum::default(),
            CompensatedSum::default(),
        );
        for p in &heap {
            v.add(p.value);
            e.add(p.error);
            m.add(p.abs);
        }
        Ok(Integral {
            value: v.value(),
            abs_error: e.value() + 50.0 * f64::EPSILON * m.value(),
            panels: heap.len(),
            evaluations,
            stop,
        })
    }
}

/// ∫_a^b f(t) dt to max(`abs_tol`, `rel_tol`·|value|) with the default budget: shorthand for
/// `Quadrature::new(abs_tol, rel_tol)?.integrate(f, a, b)`.
///
/// # Example
/// ```
/// use tprf::numerics::quadrature::integrate;
/// let i = integrate(|t: f64| t.cos(), 0.0, std::f64::consts::FRAC_PI_2, 1e-15, 1e-14)?;
/// assert!((i.value - 1.0).abs() < 1e-15);
/// # Ok::<(), tprf::numerics::NumericsError>(())
/// ```
pub fn integrate(
    f: impl Fn(f64) -> f64,
    a: f64,
    b: f64,
    abs_tol: f64,
    rel_tol: f64,
) -> Result<Integral, NumericsError> {
    Quadrature::new(abs_tol, rel_tol)?.integrate(f, a, b)
}

/// One Gauss–Kronrod 7/15 panel on [lo, hi]: (K15, |K15 − G7|, Σ|g|·w).
fn gk15(
    g: &dyn Fn(f64) -> Result<f64, NumericsError>,
    lo: f64,
    hi: f64,
) -> Result<(f64, f64, f64), NumericsError> {
    let c = 0.5 * (lo + hi);
    let h = 0.5 * (hi - lo);
    let fc = g(c)?;
    let mut k = WGK[7] * fc;
    let mut gauss = WG[3] * fc;
    let mut abs = WGK[7] * fc.abs();
    for i in 0..7 {
        let (f1, f2) = (g(c - h * XGK[i])?, g(c + h * XGK[i])?);
        k += WGK[i] * (f1 + f2);
        abs += WGK[i] * (f1.abs() + f2.abs());
        if i % 2 == 1 {
            gauss += WG[i / 2] * (f1 + f2);
        }
    }
    Ok((k * h, ((k - gauss) * h).abs(), abs * h.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    fn q(abs_tol: f64, rel_tol: f64) -> Quadrature {
        Quadrature::new(abs_tol, rel_tol).unwrap()
    }

    /// ∫_a^b f·w to 1e−15 absolute, 1e−14 relative, with the singular weight `s`.
    fn singular(s: EndpointSingularity, f: impl Fn(f64) -> f64, a: f64, b: f64) -> Integral {
        q(1e-15, 1e-14)
            .with_singularity(s)
            .integrate(f, a, b)
            .unwrap()
    }

    #[test]
    fn smooth_closed_forms() {
        // ∫_0^{π/2} cos = 1; ∫_0^1 e^t = e − 1; ∫_0^π sin = 2; ∫_0^1 √t = 2/3 (a singular
        // derivative at 0, which needs the adaptivity).
        let c = integrate(|t: f64| t.cos(), 0.0, FRAC_PI_2, 1e-15, 1e-14).unwrap();
        assert!((c.value - 1.0).abs() < 1e-15 && c.converged());
        let e = integrate(|t: f64| t.exp(), 0.0, 1.0, 1e-15, 1e-14).unwrap();
        assert!((e.value - (std::f64::consts::E - 1.0)).abs() < 1e-15);
        let s = integrate(|t: f64| t.sin(), 0.0, PI, 1e-15, 1e-14).unwrap();
        assert!((s.value - 2.0).abs() < 1e-14);
        let r = integrate(|t: f64| t.sqrt(), 0.0, 1.0, 1e-13, 1e-13).unwrap();
        assert!((r.value - 2.0 / 3.0).abs() <= r.abs_error.max(1e-13));
        assert!(r.abs_error < 1e-12 && r.panels > 1);
        // An empty interval is exactly 0.
        assert_eq!(
            integrate(|t: f64| t, 2.0, 2.0, 1e-9, 0.0).unwrap().value,
            0.0
        );
    }

    #[test]
    fn inverse_sqrt_at_the_start_is_exact_by_substitution() {
        // ∫_0^1 dt/√t = 2: with the substitution t = u² the integrand is the constant 2.
        let sub = singular(EndpointSingularity::InverseSqrtStart, |_| 1.0, 0.0, 1.0);
        assert!((sub.value - 2.0).abs() < 1e-15, "{sub:?}");
        assert_eq!(sub.panels, 1);
        // The plain rule on 1/√t gets there only by bisecting towards 0, at ~30 times the
        // cost, and only to a looser tolerance.
        let plain = integrate(|t: f64| 1.0 / t.sqrt(), 0.0, 1.0, 1e-10, 0.0).unwrap();
        assert!((plain.value - 2.0).abs() <= plain.abs_error, "{plain:?}");
        assert!(plain.evaluations > 30 * sub.evaluations, "{plain:?}");
        // ∫_0^b e^{−t}/√t dt = √π·erf(√b) (the lower incomplete Γ(1/2, b)), for several b;
        // erf from libm, an independent implementation.
        for b in [0.01f64, 1.0, 4.0, 30.0] {
            let i = singular(
                EndpointSingularity::InverseSqrtStart,
                |t| (-t).exp(),
                0.0,
                b,
            );
            let exact = PI.sqrt() * libm::erf(b.sqrt());
            assert!((i.value - exact).abs() < 4e-15 * exact, "b = {b}: {i:?}");
            assert!((i.value - exact).abs() <= i.abs_error);
        }
        // A shifted onset: ∫_2^3 (t − 2)^{−1/2} · t dt = [substitute s = t − 2] ∫_0^1 (s + 2)/√s
        // = 2/3 + 4 = 14/3.
        let i = singular(EndpointSingularity::InverseSqrtStart, |t| t, 2.0, 3.0);
        assert!((i.value - 14.0 / 3.0).abs() < 1e-14, "{i:?}");
    }

    #[test]
    fn inverse_sqrt_at_the_end_and_at_both_ends() {
        // ∫_0^1 dt/√(1 − t) = 2.
        let end = singular(EndpointSingularity::InverseSqrtEnd, |_| 1.0, 0.0, 1.0);
        assert!((end.value - 2.0).abs() < 1e-15, "{end:?}");
        // The arcsine integrals: ∫_{−1}^{1} dt/√(1 − t²) = π, ∫ t²/√(1 − t²) = π/2
        // (t = sin θ: ∫_{−π/2}^{π/2} sin²θ dθ = π/2).
        let both = q(1e-15, 1e-14).with_singularity(EndpointSingularity::InverseSqrtBoth);
        let one = both.integrate(|_| 1.0, -1.0, 1.0).unwrap();
        assert!((one.value - PI).abs() < 1e-14, "{one:?}");
        let t2 = both.integrate(|t| t * t, -1.0, 1.0).unwrap();
        assert!((t2.value - FRAC_PI_2).abs() < 1e-14, "{t2:?}");
        // With a breakpoint the end pieces are the outer ones: the same value.
        let split = both
            .clone()
            .with_breakpoints([-0.5, 0.25])
            .integrate(|t| t * t, -1.0, 1.0)
            .unwrap();
        assert!((split.value - FRAC_PI_2).abs() < 1e-14, "{split:?}");
    }

    #[test]
    fn a_kink_at_a_breakpoint() {
        // ∫_0^3 |t − 1| dt = 1/2 + 2 = 5/2. Split at the kink, each piece is linear and K15
        // is exact: two panels, no bisection.
        let f = |t: f64| (t - 1.0).abs();
        let with = q(1e-14, 0.0).with_breakpoints([1.0, -4.0, 9.0]); // outside points ignored
        let i = with.integrate(f, 0.0, 3.0).unwrap();
        assert!((i.value - 2.5).abs() < 1e-15 && i.panels == 2, "{i:?}");
        // Without it the rule must bisect around the kink.
        let j = integrate(f, 0.0, 3.0, 1e-14, 0.0).unwrap();
        assert!(
            (j.value - 2.5).abs() <= j.abs_error && j.panels > 2,
            "{j:?}"
        );
    }

    #[test]
    fn the_reported_error_bounds_the_true_error() {
        // Loose tolerances, so that the true errors are well above rounding; closed forms by
        // hand: ∫_0^1 √t = 2/3, ∫_0^1 ln t = −1, ∫_0^1 t^{−0.3} = 1/0.7,
        // ∫_0^1 1/(1 + 25t²) = atan(5)/5, ∫_0^{2π} cos²(10t) = π, ∫_0^1 e^{−t}/√t = √π erf(1).
        type Case = (fn(f64) -> f64, f64, f64, EndpointSingularity, f64);
        let none = EndpointSingularity::None;
        let cases: [Case; 6] = [
            (|t| t.sqrt(), 0.0, 1.0, none, 2.0 / 3.0),
            (|t| t.ln(), 0.0, 1.0, none, -1.0),
            (|t| t.powf(-0.3), 0.0, 1.0, none, 1.0 / 0.7),
            (
                |t| 1.0 / (1.0 + 25.0 * t * t),
                0.0,
                1.0,
                none,
                5f64.atan() / 5.0,
            ),
            (|t| (10.0 * t).cos().powi(2), 0.0, 2.0 * PI, none, PI),
            (
                |t| (-t).exp(),
                0.0,
                1.0,
                EndpointSingularity::InverseSqrtStart,
                PI.sqrt() * libm::erf(1.0),
            ),
        ];
        for tol in [1e-4, 1e-7, 1e-10] {
            for (k, (f, a, b, s, exact)) in cases.iter().enumerate() {
                let i = q(tol, 0.0)
                    .with_singularity(*s)
                    .integrate(f, *a, *b)
                    .unwrap();
                assert!(i.converged(), "case {k}, tol {tol}: {i:?}");
                let err = (i.value - exact).abs();
                assert!(
                    err <= i.abs_error,
                    "case {k}, tol {tol}: error {err}, {i:?}"
                );
            }
        }
    }

    #[test]
    fn the_panel_budget_is_a_stated_stop() {
        // ∫_0^1 t^{−0.9} = 10 needs far more than 8 panels to reach 1e−12.
        let i = q(1e-12, 0.0)
            .with_max_panels(8)
            .integrate(|t: f64| t.powf(-0.9), 0.0, 1.0)
            .unwrap();
        assert_eq!(i.stop, QuadratureStop::PanelLimit);
        assert_eq!(i.panels, 8);
        assert!(i.abs_error > 1e-12);
        match i.require_converged() {
            Err(NumericsError::NotConverged { what, why }) => {
                assert_eq!(what, "adaptive quadrature");
                assert!(why.contains("8 panels"), "{why}");
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let f = |t: f64| t;
        assert!(matches!(
            integrate(f, f64::NAN, 1.0, 1e-9, 0.0),
            Err(NumericsError::InvalidParameter { name: "a", .. })
        ));
        assert!(matches!(
            integrate(f, 0.0, f64::INFINITY, 1e-9, 0.0),
            Err(NumericsError::InvalidParameter { name: "b", .. })
        ));
        assert!(matches!(
            integrate(f, 1.0, 0.0, 1e-9, 0.0),
            Err(NumericsError::InvalidParameter { name: "b", .. })
        ));
        assert!(matches!(
            Quadrature::new(-1.0, 0.0),
            Err(NumericsError::InvalidParameter {
                name: "abs_tol",
                ..
            })
        ));
        assert!(Quadrature::new(0.0, 0.0).is_err());
        assert!(matches!(
            q(1e-9, 0.0)
                .with_breakpoints([f64::NAN])
                .integrate(f, 0.0, 1.0),
            Err(NumericsError::InvalidParameter {
                name: "breakpoints",
                ..
            })
        ));
        match integrate(
            |t: f64| if t > 0.5 { f64::NAN } else { t },
            0.0,
            1.0,
            1e-9,
            0.0,
        ) {
            Err(NumericsError::NonFinite { what, value, .. }) => {
                assert_eq!(what, "integrand");
                assert!(value.is_nan());
            }
            other => panic!("{other:?}"),
        }
    }
}
