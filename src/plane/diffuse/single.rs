//! The exact single-bounce diffuse response of one source, one Lambertian segment and one
//! observer channel, as a continuous term of the shared response (module docs of
//! [`super`]).

use crate::numerics::quadrature::Quadrature;
use crate::response::{Breakpoint, BreakpointKind, ContinuousError, ContinuousTerm, Estimate};
use crate::scalar::exact_to_f64;
use crate::sensor::Kernel;
use serde::Serialize;

/// How the observer weights light coming from the direction ω (REFERENCE §12).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Meter {
    /// max(0, n̂·ω̂): a one-sided cosine meter of normal n (a camera pixel: n = look).
    Cosine {
        /// The meter's normal (not normalised).
        normal: [f64; 2],
    },
    /// |n̂·ω̂|: a two-sided cosine meter.
    TwoSided {
        /// The meter's normal (not normalised).
        normal: [f64; 2],
    },
    /// 1: fluence.
    Fluence,
}

impl Meter {
    pub(crate) fn weight(&self, wx: f64, wy: f64) -> f64 {
        let cos = |n: &[f64; 2]| (n[0] * wx + n[1] * wy) / (n[0].hypot(n[1]) * wx.hypot(wy));
        match self {
            Meter::Cosine { normal } => cos(normal).max(0.0),
            Meter::TwoSided { normal } => cos(normal).abs(),
            Meter::Fluence => 1.0,
        }
    }
}

/// A sub-interval [s0, s1] of the segment parameter on which the light path source → x(s) →
/// observer is unoccluded, inside the emitter's and the observer's windows, with the
/// piecewise-constant factor there (the observer's sector sensitivity O). Its ends are exact
/// rational cuts (rounded to `f64` here).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Piece {
    /// Start parameter (in [0, 1]).
    pub s0: f64,
    /// End parameter.
    pub s1: f64,
    /// The constant factor on it.
    pub factor: f64,
}

/// A refraction on one leg of the bounce: the leg runs from its apex (the source, or the
/// observer) in the medium of index `index` to the interface line `p0`–`p1`, where it bends
/// by Snell's law, and on to x(s) in the medium of the term's `index` for that leg.
///
/// For each s the vertex p(s) on the interface makes n_apex|apex − p| + n_x|p − x(s)|
/// stationary (Fermat; the convex minimum along the line, found by safeguarded Newton); the
/// leg's optical length is that minimum and, by the envelope theorem, its slope is
/// n_x ŵ·(dx/ds), with ŵ the unit direction from p to x. The spreading follows the
/// ray tube (REFERENCE §8): from the apex, r_eff = r₁·cos θ₂/cos θ₁ + r₂·n₁ cos θ₁/(n₂ cos θ₂)
/// (side 1 the apex's, side 2 the segment's), the Fresnel transmittance T(θ) multiplies, and
/// on the observer's leg the radiance carries the factor n_observer/n_x (basic radiance L/n
/// is conserved in flatland).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Refraction {
    /// The interface's start.
    pub p0: [f64; 2],
    /// The interface's end.
    pub p1: [f64; 2],
    /// The refractive index on the apex's side.
    pub index: f64,
    /// The absorption coefficient on the apex's side.
    pub absorption: f64,
}

/// A specular reflection off a dielectric boundary on one leg (an image chain's step): the
/// unpolarised Fresnel reflectance R(θ) for light in index `n1` meeting index `n2`, where θ is
/// the angle between the leg's unfolded direction and `normal` (the boundary's normal mapped
/// into the unfolded frame). It varies along s, so it is a factor of g(s); past the critical
/// angle (n1 > n2) R = 1, and the critical angle is a kink of h.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct FresnelReflection {
    /// The leg: 0 the source's, 1 the observer's.
    pub leg: usize,
    /// The boundary's normal in the unfolded frame (not normalised).
    pub normal: [f64; 2],
    /// The index on the light's side.
    pub n1: f64,
    /// The index on the other side.
    pub n2: f64,
}

/// The geometry of one leg at x: its optical length, its end direction at x, the spreading
/// factor and the direction at its apex.
struct LegGeom {
    /// Optical length.
    opl: f64,
    /// Unit direction of the last straight part, from its start towards x.
    wx: f64,
    wy: f64,
    /// Index at x.
    nx: f64,
    /// The leg's weight: T·(index factor)·e^{−μ·r}/r_eff.
    weight: f64,
    /// The direction from the apex towards the first vertex (or x).
    ax: f64,
    ay: f64,
}

/// The parameter t of the refraction vertex P + t·D for light from `a` (index `na`) to `x`
/// (index `nx`): the minimum of na|a − p| + nx|p − x| along the line (convex in t, so its
/// derivative is increasing; safeguarded Newton inside the bracket of the two feet of the
/// perpendiculars, to a few ulps).
pub(crate) fn refraction_vertex(
    a: [f64; 2],
    x: [f64; 2],
    p: [f64; 2],
    d: [f64; 2],
    na: f64,
    nx: f64,
) -> f64 {
    let dd = d[0] * d[0] + d[1] * d[1];
    let foot = |c: [f64; 2]| ((c[0] - p[0]) * d[0] + (c[1] - p[1]) * d[1]) / dd;
    let (ta, tx) = (foot(a), foot(x));
    let (mut lo, mut hi) = if ta <= tx { (ta, tx) } else { (tx, ta) };
    // f(t) = dL/dt and f'(t).
    let f = |t: f64| {
        let q = [p[0] + t * d[0], p[1] + t * d[1]];
        let (u, v) = ([q[0] - a[0], q[1] - a[1]], [q[0] - x[0], q[1] - x[1]]);
        let (ru, rv) = (u[0].hypot(u[1]), v[0].hypot(v[1]));
        let (du, dv) = (u[0] * d[0] + u[1] * d[1], v[0] * d[0] + v[1] * d[1]);
        let val = na * du / ru + nx * dv / rv;
        let der = na * (dd - du * du / (ru * ru)) / ru + nx * (dd - dv * dv / (rv * rv)) / rv;
        (val, der)
    };
    if hi <= lo {
        return lo;
    }
    let mut t = 0.5 * (lo + hi);
    for _ in 0..200 {
        let (v, dv) = f(t);
        if v == 0.0 || !v.is_finite() {
            return t;
        }
        if v < 0.0 {
            lo = t;
        } else {
            hi = t;
        }
        let mut next = if dv > 0.0 { t - v / dv } else { f64::NAN };
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        if (hi - lo) <= 4.0 * f64::EPSILON * t.abs().max(1.0) || next == t {
            return next;
        }
        t = next;
    }
    t
}

/// One monotone part of L(s) on a piece: L runs from `l0` at `s0` to `l1` at `s1`.
#[derive(Debug, Clone, Copy)]
struct Part {
    s0: f64,
    s1: f64,
    l0: f64,
    l1: f64,
    factor: f64,
    /// Whether `s1` is a Fermat point inside the piece (dL/ds = 0 there).
    fermat_end: bool,
}

/// The single-bounce diffuse term h(t) = Σᵢ g(sᵢ)/|dL/ds(sᵢ)| (module docs of [`super`]).
///
/// The segment is x(s) = p0 + s·(p1 − p0), s ∈ [0, 1]; L(s) = n_a·|x − a| + n_b·|x − b| is
/// the optical path length (time); the integrand per unit s is
///
/// g(s) = F(s) · (k/2) · I · (cos θin / r_a) · cos θout · W(ω) / r_b · e^{−μ_a r_a − μ_b r_b} · |p1 − p0|,
///
/// where k is the albedo ρ (source and observer on the same side) or the diffuse
/// transmittance τ (opposite sides), I the source intensity per radian, W the observer's
/// [`Meter`] for ω = x − b and F the [`Piece`] factor. The pieces exclude everything
/// occluded or outside the windows, so g is smooth on each.
///
/// # Example
/// Source and observer together at height 1 above a long segment (the hand-derived case of
/// the module docs): the onset is at t = 2 and the mass has a closed form.
/// ```
/// use tprf::plane::diffuse::{Meter, Piece, SingleBounce};
/// use tprf::response::ContinuousTerm;
/// let w = 100.0;
/// let term = SingleBounce::new([0.0, 1.0], [0.0, 1.0], [-w, 0.0], [w, 0.0], 1.0, 1.0, Meter::Fluence,
///     vec![Piece { s0: 0.0, s1: 1.0, factor: 1.0 }]);
/// assert!((term.support().0 - 2.0).abs() < 1e-12);
/// // ∫ (1/2)·h²/(x² + h²)² dx over (−w, w) with h = 1: (1/2)(w/(w² + 1) + atan w).
/// let exact = 0.5 * (w / (w * w + 1.0) + w.atan());
/// let m = term.mass().unwrap();
/// assert!((m.value - exact).abs() <= m.error.max(1e-14) && m.error < 1e-10);
/// ```
#[derive(Debug, Clone, Serialize)]
pub struct SingleBounce {
    /// The source a.
    pub source: [f64; 2],
    /// The observer b.
    pub observer: [f64; 2],
    /// The segment's start x(0).
    pub p0: [f64; 2],
    /// The segment's end x(1).
    pub p1: [f64; 2],
    /// The source intensity I per radian (Φ/2π for an isotropic point).
    pub intensity: f64,
    /// The diffuse coefficient k (ρ or τ).
    pub coefficient: f64,
    /// The refractive indices on the source's and observer's legs.
    pub index: [f64; 2],
    /// The absorption coefficients on the two legs.
    pub absorption: [f64; 2],
    /// The observer's weighting.
    pub meter: Meter,
    /// The visible pieces of the segment.
    pub pieces: Vec<Piece>,
    /// Only light with L ≤ horizon is in the term (`None`: all).
    pub horizon: Option<f64>,
    /// Per leg (0: the source's, 1: the observer's), a refraction on it.
    #[serde(skip_serializing_if = "no_refraction")]
    pub refraction: [Option<Refraction>; 2],
    /// The dielectric (Fresnel) reflections on the legs' unfolded paths (legs without a
    /// refraction).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub fresnel: Vec<FresnelReflection>,
    #[serde(skip)]
    parts: Vec<Part>,
    /// The path lengths of the critical angles of the Fresnel reflections (kinks of h).
    #[serde(skip)]
    kinks: Vec<f64>,
}

fn no_refraction(r: &[Option<Refraction>; 2]) -> bool {
    r.iter().all(Option::is_none)
}

/// The relative tolerance of the quadratures over s.
const REL_TOL: f64 = 1e-11;

impl SingleBounce {
    /// The term for source `source`, observer `observer`, segment `p0`–`p1`, intensity
    /// `intensity` (per radian), coefficient `coefficient`, observer weighting `meter` and
    /// visible pieces `pieces`, in vacuum (n = 1, μ = 0) without horizon.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        source: [f64; 2],
        observer: [f64; 2],
        p0: [f64; 2],
        p1: [f64; 2],
        intensity: f64,
        coefficient: f64,
        meter: Meter,
        pieces: Vec<Piece>,
    ) -> Self {
        let mut t = SingleBounce {
            source,
            observer,
            p0,
            p1,
            intensity,
            coefficient,
            index: [1.0, 1.0],
            absorption: [0.0, 0.0],
            meter,
            pieces,
            horizon: None,
            refraction: [None, None],
            fresnel: Vec::new(),
            parts: Vec::new(),
            kinks: Vec::new(),
        };
        t.prepare();
        t
    }

    /// The same term in media of indices `index` and absorption `absorption` on the source's
    /// and the observer's legs, cut at `horizon` (builder style).
    pub fn with_media(
        mut self,
        index: [f64; 2],
        absorption: [f64; 2],
        horizon: Option<f64>,
    ) -> Self {
        self.index = index;
        self.absorption = absorption;
        self.horizon = horizon;
        self.prepare();
        self
    }

    /// The same term with a refraction on leg `leg` (0: the source's, 1: the observer's;
    /// builder style). The leg's `index` and `absorption` are then those on the segment's
    /// side of the interface.
    pub fn with_refraction(mut self, leg: usize, refraction: Refraction) -> Self {
        if leg < 2 {
            self.refraction[leg] = Some(refraction);
            self.prepare();
        }
        self
    }

    /// The same term with dielectric (Fresnel) reflections on its legs (builder style).
    pub fn with_fresnel(mut self, fresnel: Vec<FresnelReflection>) -> Self {
        self.fresnel = fresnel;
        self.prepare();
        self
    }

    /// The geometry of leg `leg` (0: from the source, 1: to the observer) at x.
    fn leg(&self, leg: usize, x: f64, y: f64) -> LegGeom {
        let apex = if leg == 0 { self.source } else { self.observer };
        let (n2, mu2) = (self.index[leg], self.absorption[leg]);
        match &self.refraction[leg] {
            None => {
                let (dx, dy) = (x - apex[0], y - apex[1]);
                let r = dx.hypot(dy);
                let mut weight = 1.0 / r;
                if mu2 != 0.0 {
                    weight *= (-mu2 * r).exp();
                }
                for f in self.fresnel.iter().filter(|f| f.leg == leg) {
                    let c = (f.normal[0] * dx + f.normal[1] * dy).abs()
                        / (f.normal[0].hypot(f.normal[1]) * r);
                    weight *= super::super::fresnel::reflectance(f.n1, f.n2, c.min(1.0));
                }
                LegGeom {
                    opl: n2 * r,
                    wx: dx / r,
                    wy: dy / r,
                    nx: n2,
                    weight,
                    ax: dx,
                    ay: dy,
                }
            }
            Some(rf) => {
                let d = [rf.p1[0] - rf.p0[0], rf.p1[1] - rf.p0[1]];
                let n1 = rf.index;
                let t = refraction_vertex(apex, [x, y], rf.p0, d, n1, n2);
                let p = [rf.p0[0] + t * d[0], rf.p0[1] + t * d[1]];
                let (ux, uy) = (p[0] - apex[0], p[1] - apex[1]);
                let (vx, vy) = (x - p[0], y - p[1]);
                let (r1, r2) = (ux.hypot(uy), vx.hypot(vy));
                let dl = d[0].hypot(d[1]);
                let (nnx, nny) = (-d[1] / dl, d[0] / dl);
                let c1 = ((ux * nnx + uy * nny) / r1).abs().min(1.0);
                let c2 = ((vx * nnx + vy * nny) / r2).abs().min(1.0);
                // Light runs apex → x on the source's leg and x → apex on the observer's; T is
                // the same both ways (reciprocity), each computed the way the light goes.
                let tr = if leg == 0 {
                    1.0 - super::super::fresnel::reflectance(n1, n2, c1)
                } else {
                    1.0 - super::super::fresnel::reflectance(n2, n1, c2)
                };
                let r_eff = r1 * c2 / c1 + r2 * n1 * c1 / (n2 * c2);
                let mut weight = tr / r_eff;
                if leg == 1 {
                    // Basic radiance L/n is conserved: the observer's side reads n_b/n_x.
                    weight *= n1 / n2;
                }
                if mu2 != 0.0 || rf.absorption != 0.0 {
                    weight *= (-rf.absorption * r1 - mu2 * r2).exp();
                }
                LegGeom {
                    opl: n1 * r1 + n2 * r2,
                    wx: vx / r2,
                    wy: vy / r2,
                    nx: n2,
                    weight: if weight.is_finite() { weight } else { 0.0 },
                    ax: ux,
                    ay: uy,
                }
            }
        }
    }

    /// The irradiance the source's leg brings to x(s) per unit s, before the diffuse
    /// coefficient and the piece factor: I·ΠR·T·cos θin/r_eff·e^{−μr}·|p1 − p0| (the power
    /// deposited on the segment, per unit s).
    pub fn irradiance(&self, s: f64) -> f64 {
        let (x, y) = self.point(s);
        let (ux, uy) = (self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]);
        let len = ux.hypot(uy);
        let a = self.leg(0, x, y);
        let cos_in = (-uy * a.wx + ux * a.wy).abs() / len;
        self.intensity * a.weight * cos_in * len
    }

    /// The power the source's leg deposits on the term's pieces: ∫ F·irradiance ds over
    /// them (adaptive Gauss–Kronrod, stated error).
    pub fn deposited(&self) -> Result<Estimate, ContinuousError> {
        let (mut v, mut e) = (0.0, 0.0);
        for q in &self.parts {
            let i = self
                .quadrature(Vec::new())?
                .integrate(|s| self.irradiance(s), q.s0, q.s1)
                .map_err(err)?
                .require_converged()
                .map_err(err)?;
            v += q.factor * i.value;
            e += q.factor.abs() * i.abs_error;
        }
        Ok(Estimate { value: v, error: e })
    }

    /// x(s).
    pub fn point(&self, s: f64) -> (f64, f64) {
        (
            self.p0[0] + s * (self.p1[0] - self.p0[0]),
            self.p0[1] + s * (self.p1[1] - self.p0[1]),
        )
    }

    /// The optical path length L(s) = n_a |x − a| + n_b |x − b| (through the refraction
    /// vertices on refracted legs).
    pub fn path(&self, s: f64) -> f64 {
        let (x, y) = self.point(s);
        if self.refraction[0].is_none() && self.refraction[1].is_none() {
            return self.index[0] * (x - self.source[0]).hypot(y - self.source[1])
                + self.index[1] * (x - self.observer[0]).hypot(y - self.observer[1]);
        }
        self.leg(0, x, y).opl + self.leg(1, x, y).opl
    }

    /// dL/ds = (n_a ŵ_a + n_b ŵ_b)·(p1 − p0), with ŵ the unit direction of each leg's last
    /// straight part, towards x (the envelope theorem through a refraction vertex).
    pub fn slope(&self, s: f64) -> f64 {
        let (x, y) = self.point(s);
        let (ux, uy) = (self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]);
        if self.refraction[0].is_none() && self.refraction[1].is_none() {
            let (ax, ay) = (x - self.source[0], y - self.source[1]);
            let (bx, by) = (x - self.observer[0], y - self.observer[1]);
            let (ra, rb) = (ax.hypot(ay), bx.hypot(by));
            return self.index[0] * (ax * ux + ay * uy) / ra
                + self.index[1] * (bx * ux + by * uy) / rb;
        }
        let (a, b) = (self.leg(0, x, y), self.leg(1, x, y));
        a.nx * (a.wx * ux + a.wy * uy) + b.nx * (b.wx * ux + b.wy * uy)
    }

    /// The integrand g(s) per unit s, without the piece factor.
    pub fn integrand(&self, s: f64) -> f64 {
        let (x, y) = self.point(s);
        let (ux, uy) = (self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]);
        let len = ux.hypot(uy);
        let (nx, ny) = (-uy / len, ux / len);
        if self.refraction[0].is_none() && self.refraction[1].is_none() && self.fresnel.is_empty() {
            let (ax, ay) = (x - self.source[0], y - self.source[1]);
            let (bx, by) = (x - self.observer[0], y - self.observer[1]);
            let (ra, rb) = (ax.hypot(ay), bx.hypot(by));
            let cos_in = (nx * ax + ny * ay).abs() / ra;
            let cos_out = (nx * bx + ny * by).abs() / rb;
            let w = self.meter.weight(bx, by);
            let atten = (-self.absorption[0] * ra - self.absorption[1] * rb).exp();
            return 0.5 * self.coefficient * self.intensity * cos_in / ra * cos_out * w / rb
                * atten
                * len;
        }
        let (a, b) = (self.leg(0, x, y), self.leg(1, x, y));
        let cos_in = (nx * a.wx + ny * a.wy).abs();
        let cos_out = (nx * b.wx + ny * b.wy).abs();
        let w = self.meter.weight(b.ax, b.ay);
        0.5 * self.coefficient * self.intensity * a.weight * cos_in * cos_out * w * b.weight * len
    }

    /// The parameters s in (lo, hi) where a Fresnel reflection's unfolded ray meets its
    /// boundary at the critical angle (R has a kink there).
    fn critical_points(&self) -> Vec<f64> {
        let mut out = Vec::new();
        for f in &self.fresnel {
            if f.n1 <= f.n2 || f.leg > 1 || self.refraction[f.leg].is_some() {
                continue;
            }
            let apex = if f.leg == 0 {
                self.source
            } else {
                self.observer
            };
            // (w·n)² = cos²θc |w|² with w(s) = p0 − apex + s·u: a quadratic in s.
            let c2 = 1.0 - (f.n2 / f.n1).powi(2);
            let nn = f.normal[0].hypot(f.normal[1]);
            let (mx, my) = (f.normal[0] / nn, f.normal[1] / nn);
            let (w0x, w0y) = (self.p0[0] - apex[0], self.p0[1] - apex[1]);
            let (ux, uy) = (self.p1[0] - self.p0[0], self.p1[1] - self.p0[1]);
            let (a0, a1) = (w0x * mx + w0y * my, ux * mx + uy * my);
            let qa = a1 * a1 - c2 * (ux * ux + uy * uy);
            let qb = 2.0 * (a0 * a1 - c2 * (w0x * ux + w0y * uy));
            let qc = a0 * a0 - c2 * (w0x * w0x + w0y * w0y);
            for r in quadratic_roots(qa, qb, qc) {
                if r > 0.0 && r < 1.0 {
                    out.push(r);
                }
            }
        }
        out.sort_by(f64::total_cmp);
        out
    }

    /// The parameter of the minimum of L on [lo, hi] (L is convex: a sum of distances to
    /// fixed points along a line), by bisection on the sign of dL/ds.
    fn fermat(&self, lo: f64, hi: f64) -> f64 {
        if self.slope(lo) >= 0.0 {
            return lo;
        }
        if self.slope(hi) <= 0.0 {
            return hi;
        }
        let (mut a, mut b) = (lo, hi);
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if m <= a || m >= b {
                break;
            }
            if self.slope(m) < 0.0 {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    }

    fn prepare(&mut self) {
        let mut parts = Vec::new();
        let critical = self.critical_points();
        self.kinks = critical.iter().map(|&s| self.path(s)).collect();
        for p in &self.pieces {
            if p.s1.partial_cmp(&p.s0) != Some(std::cmp::Ordering::Greater) || p.factor == 0.0 {
                continue;
            }
            // Split at the critical angles (g is smooth between), then at the Fermat point.
            let mut ends = vec![p.s0];
            ends.extend(critical.iter().copied().filter(|&c| c > p.s0 && c < p.s1));
            ends.push(p.s1);
            for w in ends.windows(2) {
                let (p0, p1) = (w[0], w[1]);
                let m = self.fermat(p0, p1);
                let interior = m > p0 && m < p1;
                for (a, b) in [(p0, m), (m, p1)] {
                    if b > a {
                        parts.push(Part {
                            s0: a,
                            s1: b,
                            l0: self.path(a),
                            l1: self.path(b),
                            factor: p.factor,
                            fermat_end: interior && b == m,
                        });
                    }
                }
            }
        }
        // The horizon: keep s with L(s) ≤ horizon.
        if let Some(h) = self.horizon {
            let mut kept = Vec::new();
            for q in parts {
                let (lmin, lmax) = (q.l0.min(q.l1), q.l0.max(q.l1));
                if lmin > h {
                    continue;
                }
                if lmax <= h {
                    kept.push(q);
                    continue;
                }
                let s = self.root(&q, h);
                kept.push(if q.l1 > q.l0 {
                    Part {
                        s1: s,
                        l1: h,
                        fermat_end: false,
                        ..q
                    }
                } else {
                    Part { s0: s, l0: h, ..q }
                });
            }
            parts = kept;
        }
        self.parts = parts;
    }

    /// The s in part `q` with L(s) = t, for t between its end values (safeguarded Newton on
    /// a monotone function: the bracket always holds the root).
    fn root(&self, q: &Part, t: f64) -> f64 {
        let up = q.l1 >= q.l0;
        let (mut a, mut b) = (q.s0, q.s1);
        if (up && t <= q.l0) || (!up && t >= q.l0) {
            return q.s0;
        }
        if (up && t >= q.l1) || (!up && t <= q.l1) {
            return q.s1;
        }
        // f(s) = ±(L(s) − t), increasing.
        let sign = if up { 1.0 } else { -1.0 };
        let mut s = a + (b - a) * (t - q.l0) / (q.l1 - q.l0);
        for _ in 0..100 {
            let f = sign * (self.path(s) - t);
            if f == 0.0 {
                return s;
            }
            if f < 0.0 {
                a = s;
            } else {
                b = s;
            }
            let d = sign * self.slope(s);
            let mut next = if d > 0.0 { s - f / d } else { f64::NAN };
            if !(next > a && next < b) {
                next = 0.5 * (a + b);
            }
            if next <= a || next >= b || (b - a) <= 2.0 * f64::EPSILON * s.abs().max(1.0) {
                return 0.5 * (a + b);
            }
            s = next;
        }
        0.5 * (a + b)
    }

    fn quadrature(&self, breakpoints: Vec<f64>) -> Result<Quadrature, ContinuousError> {
        Quadrature::new(self.abs_tol(), REL_TOL)
            .map(|q| q.with_breakpoints(breakpoints))
            .map_err(err)
    }

    fn abs_tol(&self) -> f64 {
        // An absolute floor well below the term's scale: the intensity × coefficient over the
        // shortest path length squared is an upper scale for g.
        let scale = 0.5 * self.coefficient * self.intensity;
        (1e-15 * scale).max(f64::MIN_POSITIVE)
    }

    /// ∫ g over the s of part `q` with L(s) ∈ [lo, hi), and its error estimate.
    fn part_mass(&self, q: &Part, lo: f64, hi: f64) -> Result<(f64, f64), ContinuousError> {
        let (lmin, lmax) = (q.l0.min(q.l1), q.l0.max(q.l1));
        if hi <= lmin || lo >= lmax || hi <= lo {
            return Ok((0.0, 0.0));
        }
        let (sa, sb) = (self.root(q, lo.max(lmin)), self.root(q, hi.min(lmax)));
        let (s0, s1) = if sa <= sb { (sa, sb) } else { (sb, sa) };
        if s1 <= s0 {
            return Ok((0.0, 0.0));
        }
        let i = self
            .quadrature(Vec::new())?
            .integrate(|s| self.integrand(s), s0, s1)
            .map_err(err)?
            .require_converged()
            .map_err(err)?;
        // The roots are accurate to a few ulps of s: g·δs per cut end.
        let root_err = 8.0 * f64::EPSILON * (self.integrand(s0).abs() + self.integrand(s1).abs());
        Ok((
            q.factor * i.value,
            q.factor.abs() * (i.abs_error + root_err),
        ))
    }

    /// The mass the kernel spreads into [a, b) from part `q`:
    /// ∫ g(s)·[F(b − L(s)) − F(a − L(s))] ds.
    fn part_kernel(
        &self,
        q: &Part,
        kernel: &Kernel,
        a: f64,
        b: f64,
    ) -> Result<(f64, f64), ContinuousError> {
        let (klo, khi) = kernel.support();
        // F(b − L) − F(a − L) vanishes unless a − khi < L < b − klo.
        let (lmin, lmax) = (q.l0.min(q.l1), q.l0.max(q.l1));
        let (lo, hi) = ((a - khi).max(lmin), (b - klo).min(lmax));
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            return Ok((0.0, 0.0));
        }
        let (sa, sb) = (self.root(q, lo), self.root(q, hi));
        let (s0, s1) = if sa <= sb { (sa, sb) } else { (sb, sa) };
        if s1 <= s0 {
            return Ok((0.0, 0.0));
        }
        // Kinks of the window's kernel mass where L crosses a − klo and b − khi.
        let mut bps = Vec::new();
        for l in [a - klo, b - khi] {
            if l > lo && l < hi {
                bps.push(self.root(q, l));
            }
        }
        let f = |s: f64| {
            let l = self.path(s);
            self.integrand(s) * (kernel.cdf(b - l) - kernel.cdf(a - l))
        };
        let i = self
            .quadrature(bps)?
            .integrate(f, s0, s1)
            .map_err(err)?
            .require_converged()
            .map_err(err)?;
        Ok((q.factor * i.value, q.factor.abs() * i.abs_error))
    }

    /// The visible parts' range of L: (min, max), or `None` when nothing is visible.
    fn range(&self) -> Option<(f64, f64)> {
        let mut r: Option<(f64, f64)> = None;
        for q in &self.parts {
            let (lo, hi) = (q.l0.min(q.l1), q.l0.max(q.l1));
            r = Some(match r {
                None => (lo, hi),
                Some((a, b)) => (a.min(lo), b.max(hi)),
            });
        }
        r
    }
}

/// The real roots of a·s² + b·s + c (stable form; a linear equation when a = 0).
fn quadratic_roots(a: f64, b: f64, c: f64) -> Vec<f64> {
    if a == 0.0 {
        return if b != 0.0 { vec![-c / b] } else { Vec::new() };
    }
    let disc = b * b - 4.0 * a * c;
    if disc < 0.0 {
        return Vec::new();
    }
    let q = -0.5 * (b + b.signum() * disc.sqrt());
    if q == 0.0 {
        return vec![0.0];
    }
    vec![q / a, c / q]
}

fn err(e: impl std::fmt::Display) -> ContinuousError {
    ContinuousError {
        kind: "diffuse_single",
        message: e.to_string(),
    }
}

impl ContinuousTerm for SingleBounce {
    fn kind(&self) -> &'static str {
        "diffuse_single"
    }

    /// ∫ g(s) ds over the visible pieces (adaptive Gauss–Kronrod, stated error).
    fn mass(&self) -> Result<Estimate, ContinuousError> {
        let (mut v, mut e) = (0.0, 0.0);
        for q in &self.parts {
            let (a, b) = self.part_mass(q, f64::NEG_INFINITY, f64::INFINITY)?;
            v += a;
            e += b;
        }
        Ok(Estimate { value: v, error: e })
    }

    fn support(&self) -> (f64, f64) {
        self.range().unwrap_or((0.0, 0.0))
    }

    /// The onset (a singularity when it is a Fermat point inside a piece), the jumps at the
    /// pieces' ends (segment ends, visibility and window cuts), the interior Fermat points'
    /// singularities, and the end.
    fn breakpoints(&self) -> Vec<Breakpoint> {
        let Some((lmin, lmax)) = self.range() else {
            return Vec::new();
        };
        let mut out: Vec<Breakpoint> = Vec::new();
        let mut add = |time: f64, kind: BreakpointKind| {
            if let Some(b) = out.iter_mut().find(|b| b.time == time) {
                if kind == BreakpointKind::Singularity {
                    b.kind = kind;
                }
            } else {
                out.push(Breakpoint { time, kind });
            }
        };
        for q in &self.parts {
            for (l, is_fermat) in [(q.l0, false), (q.l1, q.fermat_end)] {
                let kind = if is_fermat {
                    BreakpointKind::Singularity
                } else {
                    BreakpointKind::Jump
                };
                add(l, kind);
            }
        }
        // The critical angles of Fresnel reflections: the density is continuous there.
        for k in &self.kinks {
            if let Some(b) = out.iter_mut().find(|b| b.time == *k) {
                if b.kind == BreakpointKind::Jump {
                    b.kind = BreakpointKind::Kink;
                }
            }
        }
        out.sort_by(|a, b| a.time.total_cmp(&b.time));
        if let Some(first) = out.first_mut() {
            if first.time == lmin && first.kind == BreakpointKind::Jump {
                first.kind = BreakpointKind::Onset;
            }
        }
        if let Some(last) = out.last_mut() {
            if last.time == lmax && last.kind == BreakpointKind::Jump {
                last.kind = BreakpointKind::End;
            }
        }
        out
    }

    /// h(t) = Σ g(sᵢ)/|dL/ds(sᵢ)| over the roots L(sᵢ) = t (infinite at a Fermat point).
    fn density(&self, t: f64) -> f64 {
        let mut h = 0.0;
        for q in &self.parts {
            let (lo, hi) = (q.l0.min(q.l1), q.l0.max(q.l1));
            if t < lo || t > hi || hi <= lo {
                continue;
            }
            let s = self.root(q, t);
            h += q.factor * self.integrand(s) / self.slope(s).abs();
        }
        h
    }

    /// Integrates over s, never samples h: for a Dirac kernel (scaled by its area), ∫ g over
    /// the s with L(s) ∈ [a, b) (limits: the roots of L(s) = a, b on each monotone part);
    /// otherwise ∫ g(s)·[F(b − L(s)) − F(a − L(s))] ds over the s where it is not zero.
    fn mass_in(&self, kernel: &Kernel, window: (f64, f64)) -> Result<Estimate, ContinuousError> {
        let (a, b) = window;
        let (mut v, mut e) = (0.0, 0.0);
        if kernel.is_dirac() {
            let area = exact_to_f64(kernel.area());
            for q in &self.parts {
                let (x, y) = self.part_mass(q, a, b)?;
                v += area * x;
                e += area.abs() * y;
            }
        } else {
            for q in &self.parts {
                let (x, y) = self.part_kernel(q, kernel, a, b)?;
                v += x;
                e += y;
            }
        }
        Ok(Estimate { value: v, error: e })
    }

    fn parameters(&self) -> serde_json::Value {
        serde_json::to_value(self).unwrap_or(serde_json::Value::Null)
    }
}
