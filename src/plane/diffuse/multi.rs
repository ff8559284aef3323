//! Multi-bounce diffuse transport: the k-bounce layers (k ≥ 2) of the seed's R* = Σ Gᵏ R0
//! by a transient radiosity over panels, refined until the layers stop changing.
//!
//! # The model (one refinement level)
//!
//! - Every Lambertian segment is split into panels of length at most h; each panel side
//!   is a node whose radiosity is a **time histogram** on a fine grid of step Δt (the mass
//!   leaving the node in each step), spread evenly along the panel.
//! - **First leg, exact.** What a point or cone emitter of intensity I sends onto a panel
//!   arrives at t = n·|x − e|; the panel is cut at the roots of |x − e| = (grid edge)/n (a
//!   quadratic in the segment parameter), at the shadow lines of every occluder's ends and
//!   at the cone's edges, and each piece receives I·Δθ (flatland: E dx = I dθ), exactly, in
//!   the step its arrival times lie in. So the delay spread inside a panel is resolved to
//!   the grid, and layer 1's radiosity is exact on the grid.
//! - **Transfer.** From panel i (side σ) to panel j the fraction of i's emission that
//!   arrives on j with delay in each step is ∫_i (dx/h_i) ∫_j cos θx cos θy /(2r) dy over the
//!   y with r in the step: Gauss–Legendre (3 points) over x, and, for each x, exact over y:
//!   cos θy dy / r = dθ, so the inner integral over a piece of j is ½|sin φ(y_b) − sin φ(y_a)|
//!   (φ from i's normal), with the same cuts (delay-step roots, shadows, i's own line).
//!   Visibility is exact along y for each Gauss point x. Steps combine as two uniform
//!   distributions: a mass in step m delayed by a delay in step d lands half in m + d, half
//!   in m + d + 1 (the only approximation in time, O(Δt²) on smooth densities).
//! - **Last leg.** From a panel to an observer: ∫ (B/2h) cos θx W(ω) O(ω)/r dx over the
//!   pieces (cut at delay steps, shadows, sector and pixel edges, a cosine meter's horizon),
//!   by 4-point Gauss–Legendre on each piece (smooth there), with the same step rule.
//! - Reflection ρ sends what arrives on a side back from that side, diffuse transmission τ
//!   from the other side; 1 − ρ − τ is absorbed. Black segments absorb, boundary segments
//!   and the directions that meet nothing let it escape; what arrives after the horizon (the
//!   end of the grid) is in flight.
//!
//! The model conserves energy exactly (to rounding): each node's emission is split into
//! fractions that sum to one. So for each layer, S_k = A_k + X_k + F_k + S_{k+1}, with S_k
//! the energy diffused (scattered) at the k-th bounce, A absorbed, X escaped, F in flight.
//!
//! # Refinement and the error estimate
//!
//! Level ℓ has panels of length h₀/2ˡ and the step Δt = W/(m₀·2ˡ), W the width of the
//! resolution bins ([`LayerOptions::bins`]). The levels' layers are compared in those bins;
//! the reported error of a bin is |value_ℓ − value_{ℓ−1}|, a conservative estimate of the
//! finer level's error for a method of order p ≥ 1 (the error of the finer level is then
//! |Δ|/(2ᵖ − 1) asymptotically). The piecewise-constant radiosity is second order for
//! smooth layers and first order around their onsets (a layer of k ≥ 2 bounces in 2D starts
//! with a jump, which panels of length h smear over a time ~h); `examples/plane_multibounce_convergence`
//! measures the order. Refinement stops once every layer's relative L1 change is at most
//! [`LayerOptions::tolerance`] ([`LayerStop::Converged`]), or when the next level would pass
//! [`LayerOptions::max_panels`] ([`LayerStop::PanelLimit`]) or [`LayerOptions::max_levels`].
//!
//! # The tail
//!
//! After K layers, S_K (the energy diffused at the K-th bounce, not yet propagated) stays in
//! the ledger's diffused account; every later bounce scatters at most ρ_max of what arrives,
//! so the energy diffused by all later bounces is at most S_K·ρ_max/(1 − ρ_max)
//! ([`Tail::bound`], infinite when ρ_max + τ_max = 1).
//!
//! # Scope
//!
//! Point and cone emitters (collimated ones are listed in [`DiffuseLayers::omitted`]);
//! Lambertian, black, boundary and virtual segments, in one medium without absorption
//! (index n scales every delay). Specular segments (mirrors, sheets, dielectrics) are an
//! error: chains mixing specular and several diffuse events are not computed.

use super::layer::LayerTerm;
use super::single::Meter;
use super::DiffuseError;
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::Point;
use crate::plane::material::Material;
use crate::plane::observer::{ccw_angle_cmp, Definition, Observer};
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;
use crate::sensor::Bins;
use crate::transport::{Account, Element, EnergyLedger};
use std::cmp::Ordering;

/// How to compute the multi-bounce layers.
///
/// # Example
/// ```
/// use tprf::plane::diffuse::LayerOptions;
/// let o = LayerOptions::new(tprf::sensor::Bins::from_f64(0.0, 0.25, 160).unwrap())
///     .with_max_bounces(6)
///     .with_tolerance(0.01)
///     .with_max_panels(2000);
/// assert_eq!((o.max_bounces, o.max_panels), (6, 2000));
/// ```
#[derive(Debug, Clone)]
pub struct LayerOptions {
    /// The resolution bins: the layers are computed on a grid that subdivides them, up to
    /// their end (the horizon: later light is in flight), and the tolerance is measured in
    /// them.
    pub bins: Bins,
    /// The highest layer K computed (layers 1..=K; 1 is the panel model's single bounce).
    pub max_bounces: u32,
    /// The relative L1 change per layer (over every channel) between two refinement levels
    /// at which refinement stops.
    pub tolerance: f64,
    /// The most panels (over every Lambertian segment) a level may have.
    pub max_panels: usize,
    /// The most refinement levels.
    pub max_levels: usize,
    /// The panel length of level 0 (default: the bins' width).
    pub initial_panel: Option<f64>,
    /// The grid steps per bin at level 0 (default 2).
    pub substeps: usize,
    /// Whether each level also halves the grid step (default `true`; `false` keeps the
    /// step of level 0 and refines the panels only).
    pub refine_time: bool,
}

impl LayerOptions {
    /// Options for the bins `bins`: 8 bounces, tolerance 1 %, 20 000 panels, 6 levels.
    pub fn new(bins: Bins) -> Self {
        LayerOptions {
            bins,
            max_bounces: 8,
            tolerance: 1e-2,
            max_panels: 20_000,
            max_levels: 6,
            initial_panel: None,
            substeps: 2,
            refine_time: true,
        }
    }

    /// Sets the highest layer (builder style).
    pub fn with_max_bounces(mut self, k: u32) -> Self {
        self.max_bounces = k;
        self
    }

    /// Sets the tolerance (builder style).
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Sets the panel limit (builder style).
    pub fn with_max_panels(mut self, n: usize) -> Self {
        self.max_panels = n;
        self
    }

    /// Sets the level limit (builder style).
    pub fn with_max_levels(mut self, n: usize) -> Self {
        self.max_levels = n;
        self
    }

    /// Sets the panel length of level 0 (builder style).
    pub fn with_initial_panel(mut self, h: f64) -> Self {
        self.initial_panel = Some(h);
        self
    }

    /// Sets the grid steps per bin of level 0 (builder style).
    pub fn with_substeps(mut self, m: usize) -> Self {
        self.substeps = m;
        self
    }

    /// Sets whether levels halve the grid step too (builder style).
    pub fn with_refine_time(mut self, on: bool) -> Self {
        self.refine_time = on;
        self
    }

    fn check(&self) -> Result<(), DiffuseError> {
        let bad = |what: &str, value: String, why: &str| {
            Err(DiffuseError::Unsupported {
                what: format!("layer options: {what} = {value}"),
                why: why.into(),
            })
        };
        if self.max_bounces < 1 || self.max_bounces > 1000 {
            return bad(
                "max_bounces",
                self.max_bounces.to_string(),
                "must be in 1..=1000",
            );
        }
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad(
                "tolerance",
                self.tolerance.to_string(),
                "must be positive and finite",
            );
        }
        if self.max_levels < 2 || self.max_levels > 12 {
            return bad(
                "max_levels",
                self.max_levels.to_string(),
                "must be in 2..=12 (two levels at least give the error estimate)",
            );
        }
        if self.substeps < 1 || self.substeps > 64 {
            return bad("substeps", self.substeps.to_string(), "must be in 1..=64");
        }
        if let Some(h) = self.initial_panel {
            if !(h > 0.0 && h.is_finite()) {
                return bad(
                    "initial_panel",
                    h.to_string(),
                    "must be positive and finite",
                );
            }
        }
        Ok(())
    }
}

/// Why refinement stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LayerStop {
    /// Every layer changed by at most the tolerance between the last two levels.
    Converged,
    /// The next level would have more panels than [`LayerOptions::max_panels`].
    PanelLimit,
    /// [`LayerOptions::max_levels`] levels were computed.
    LevelLimit,
}

impl LayerStop {
    /// The name in reports.
    pub fn name(self) -> &'static str {
        match self {
            LayerStop::Converged => "converged",
            LayerStop::PanelLimit => "panel_limit",
            LayerStop::LevelLimit => "level_limit",
        }
    }
}

/// One refinement level.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Level {
    /// Panels over every Lambertian segment.
    pub panels: usize,
    /// The longest panel.
    pub panel_length: f64,
    /// The grid step.
    pub time_step: f64,
    /// Per layer (k = 1..=K), the L1 change against the previous level over every channel
    /// and bin (`None` for level 0).
    pub change: Vec<Option<f64>>,
    /// Wall time of the level, in seconds.
    pub seconds: f64,
    /// The level's layers in the resolution bins, `[k − 1][channel][bin]` (for
    /// convergence studies).
    pub binned: Vec<Vec<Vec<f64>>>,
}

/// One layer k at every channel.
#[derive(Debug, Clone, PartialEq)]
pub struct Layer {
    /// The bounce count k.
    pub bounces: u32,
    /// Per channel (observer by observer, pixel by pixel, as in
    /// [`crate::plane::PlaneRender`]), the layer's density on the finest grid.
    pub terms: Vec<LayerTerm>,
    /// Per channel, the mass in each resolution bin.
    pub binned: Vec<Vec<f64>>,
    /// Per channel, the estimated error of each resolution bin (the last levels'
    /// difference).
    pub bin_error: Vec<Vec<f64>>,
    /// Σ over channels and bins of `bin_error`: the estimated L1 error of the layer.
    pub error: f64,
    /// The energy diffused at the k-th bounce (before the horizon), S_k.
    pub diffused: f64,
}

impl Layer {
    /// Σ over channels and bins of |binned|: the layer's L1 norm.
    pub fn norm(&self) -> f64 {
        self.binned.iter().flatten().map(|v| v.abs()).sum()
    }
}

/// The energy not accounted for by the computed layers.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Tail {
    /// S_K: diffused at the last computed bounce, not yet propagated.
    pub pending: f64,
    /// The largest ρ + τ of any side of any Lambertian segment.
    pub max_albedo: f64,
    /// The bound on the energy diffused by every later bounce: S_K·a/(1 − a), a the max
    /// albedo (infinite for a = 1).
    pub bound: f64,
}

/// Where the energy the layers carried went, in the model (per segment and overall).
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize)]
pub struct DiffuseLedger {
    /// S_1 per segment: the energy the model received (diffused at the first bounce,
    /// before the horizon).
    pub received: Vec<f64>,
    /// Absorbed per segment (1 − ρ − τ at Lambertian segments, everything at black ones)
    /// by the bounces after the first.
    pub absorbed: Vec<f64>,
    /// Escaped through each boundary segment.
    pub escaped: Vec<f64>,
    /// Escaped into directions that meet nothing.
    pub escaped_outside: f64,
    /// Arriving after the horizon.
    pub in_flight: f64,
    /// S_K per segment: diffused at the last bounce, not yet propagated.
    pub pending: Vec<f64>,
}

impl DiffuseLedger {
    /// received − (absorbed + escaped + in flight + pending): zero up to rounding.
    pub fn imbalance(&self) -> f64 {
        let s = |v: &[f64]| v.iter().sum::<f64>();
        s(&self.received)
            - s(&self.absorbed)
            - s(&self.escaped)
            - self.escaped_outside
            - self.in_flight
            - s(&self.pending)
    }

    /// Books the layers into a render's ledger through its accounts: what the model
    /// received leaves the diffused account of its segment, the layers' absorption,
    /// escapes and late arrivals join the absorbed, escaped and in-flight accounts, and S_K
    /// (not yet propagated) joins the diffused account. A ledger that balanced before
    /// still balances (to the rounding of the model and the difference between the model's
    /// S_1 and what the tracer handed over, which is what its exact first leg computes).
    pub fn apply(&self, ledger: &mut EnergyLedger<f64>) {
        fn add(accounts: &mut Vec<Account<f64>>, element: Element, e: f64) {
            if e == 0.0 {
                return;
            }
            match accounts.iter_mut().find(|a| a.element == element) {
                Some(a) => a.energy += e,
                None => accounts.push(Account { element, energy: e }),
            }
        }
        for (i, (&r, &p)) in self.received.iter().zip(&self.pending).enumerate() {
            if r != 0.0 || p != 0.0 {
                add(&mut ledger.diffused, Element::Segment(i), p - r);
            }
        }
        for (i, &a) in self.absorbed.iter().enumerate() {
            add(&mut ledger.absorbed, Element::Segment(i), a);
        }
        for (i, &x) in self.escaped.iter().enumerate() {
            add(&mut ledger.escaped, Element::Segment(i), x);
        }
        add(&mut ledger.escaped, Element::Outside, self.escaped_outside);
        ledger.in_flight += self.in_flight;
    }
}

/// The multi-bounce diffuse layers of a scene ([`diffuse_layers`]).
#[derive(Debug, Clone)]
pub struct DiffuseLayers {
    /// Layers k = 1..=K (index k − 1). Layer 1 is the panel model's single bounce (the
    /// exact one is [`super::single_bounce_terms`]); renders use k ≥ 2.
    pub layers: Vec<Layer>,
    /// The channels' names and pixels, in order.
    pub channels: Vec<(String, Option<usize>)>,
    /// The refinement levels computed.
    pub levels: Vec<Level>,
    /// Why refinement stopped.
    pub stop: LayerStop,
    /// The finest level's energy bookkeeping.
    pub ledger: DiffuseLedger,
    /// The energy beyond the last layer.
    pub tail: Tail,
    /// What the solver left out, in words.
    pub omitted: Vec<String>,
}

impl DiffuseLayers {
    /// Layer k (1-based), if computed.
    pub fn layer(&self, k: u32) -> Option<&Layer> {
        k.checked_sub(1).and_then(|i| self.layers.get(i as usize))
    }
}

// ---------------------------------------------------------------------------------------
// Geometry in f64.

type V = [f64; 2];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1]]
}
fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}
fn cross(a: V, b: V) -> f64 {
    a[0] * b[1] - a[1] * b[0]
}
fn norm(a: V) -> f64 {
    a[0].hypot(a[1])
}
fn f2(p: &Point) -> V {
    let (x, y) = p.to_f64();
    [x, y]
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Kind {
    /// ρ and τ for light arriving on the front (0) and back (1).
    Diffuse {
        rho: [f64; 2],
        tau: [f64; 2],
    },
    Black,
    Boundary,
    Pass,
}

#[derive(Debug, Clone)]
struct Seg {
    a: V,
    v: V,
    len: f64,
    /// Unit front normal.
    n: V,
    kind: Kind,
}

impl Seg {
    fn at(&self, s: f64) -> V {
        [self.a[0] + s * self.v[0], self.a[1] + s * self.v[1]]
    }
    /// 0 when `p` is on the front, 1 on the back, `None` on the line.
    fn side(&self, p: V) -> Option<usize> {
        let c = cross(self.v, sub(p, self.a));
        if c > 0.0 {
            Some(0)
        } else if c < 0.0 {
            Some(1)
        } else {
            None
        }
    }
}

/// The emitters the model handles: apex, intensity per radian, exact window.
struct Source {
    apex: V,
    apex_exact: Point,
    intensity: f64,
    window: Option<(Point, Point)>,
}

/// One observer as the last leg sees it.
struct Obs {
    pos: V,
    first_channel: usize,
    meter: Meter,
    /// Directions through the observer at which its weighting jumps or kinks.
    cut_dirs: Vec<V>,
    observer: Observer,
}

impl Obs {
    /// The channel and the sensitivity factor for light coming from `omega`.
    fn classify(&self, omega: V) -> Option<(usize, f64)> {
        let w = Point::from_f64(omega[0], omega[1])?;
        match &self.observer {
            Observer::Point(po) => {
                if po.definition == Definition::Cosine {
                    if let Some(n) = &po.normal {
                        if dot(f2(n), omega) <= 0.0 {
                            return None;
                        }
                    }
                }
                let f = exact_to_f64(&po.sensitivity(&w));
                (f != 0.0).then_some((self.first_channel, f))
            }
            Observer::Camera(c) => c.pixel_of(&w).map(|p| (self.first_channel + p, 1.0)),
        }
    }
}

/// The scene in the model's terms.
struct Model {
    segs: Vec<Seg>,
    /// Index n of the one medium.
    index: f64,
    sources: Vec<Source>,
    observers: Vec<Obs>,
    channels: usize,
}

/// Gauss–Legendre nodes and weights on [0, 1] (3 and 4 points).
const GL3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_31, 0.277_777_777_777_777_8),
    (0.5, 0.444_444_444_444_444_4),
    (0.887_298_334_620_741_7, 0.277_777_777_777_777_8),
];
const GL4: [(f64, f64); 4] = [
    (0.069_431_844_202_973_71, 0.173_927_422_568_726_93),
    (0.330_009_478_207_571_87, 0.326_072_577_431_273_07),
    (0.669_990_521_792_428_1, 0.326_072_577_431_273_07),
    (0.930_568_155_797_026_3, 0.173_927_422_568_726_93),
];

/// A time grid: `n` steps of `dt` from `start`.
#[derive(Debug, Clone, Copy)]
struct Grid {
    start: f64,
    dt: f64,
    n: usize,
}

impl Model {
    fn new(scene: &Scene, omitted: &mut Vec<String>) -> Result<Model, DiffuseError> {
        let media = scene.media();
        let props = &media[0].properties;
        if media.iter().any(|m| m.properties != *props)
            || !num_traits::Zero::is_zero(&props.absorption)
        {
            return Err(DiffuseError::Unsupported {
                what: "scene media".into(),
                why: "the multi-bounce diffuse solver needs one medium without absorption (every medium of the same index, absorption 0)".into(),
            });
        }
        let index = exact_to_f64(&props.index);
        let mut segs = Vec::new();
        for (j, s) in scene.segments().iter().enumerate() {
            let kind = match &s.material {
                Material::Lambertian {
                    from_front,
                    from_back,
                } => Kind::Diffuse {
                    rho: [
                        exact_to_f64(&from_front.reflectance),
                        exact_to_f64(&from_back.reflectance),
                    ],
                    tau: [
                        exact_to_f64(&from_front.transmittance),
                        exact_to_f64(&from_back.transmittance),
                    ],
                },
                Material::Black => Kind::Black,
                Material::Boundary => Kind::Boundary,
                Material::Virtual => Kind::Pass,
                m => {
                    return Err(DiffuseError::Unsupported {
                        what: format!("segments[{j}] ({}): material {}", s.name, m.tag()),
                        why: "the multi-bounce diffuse solver handles Lambertian, black, boundary and virtual segments only (no specular events between diffuse bounces)".into(),
                    })
                }
            };
            let (a, b) = (f2(&s.a), f2(&s.b));
            let v = sub(b, a);
            let len = norm(v);
            segs.push(Seg {
                a,
                v,
                len,
                n: [-v[1] / len, v[0] / len],
                kind,
            });
        }
        let mut sources = Vec::new();
        for (ei, e) in scene.emitters().iter().enumerate() {
            let energy = exact_to_f64(&e.energy);
            match &e.shape {
                EmitterShape::Point { position } => sources.push(Source {
                    apex: f2(position),
                    apex_exact: position.clone(),
                    intensity: energy / (2.0 * std::f64::consts::PI),
                    window: None,
                }),
                EmitterShape::Cone { position, from, to } => {
                    let (ax, ay) = from.to_f64();
                    let (bx, by) = to.to_f64();
                    let mut angle = (ax * by - ay * bx).atan2(ax * bx + ay * by);
                    if angle <= 0.0 {
                        angle += 2.0 * std::f64::consts::PI;
                    }
                    sources.push(Source {
                        apex: f2(position),
                        apex_exact: position.clone(),
                        intensity: energy / angle,
                        window: Some((from.clone(), to.clone())),
                    })
                }
                EmitterShape::Collimated { .. } => omitted.push(format!(
                    "emitters[{ei}] ({}): a collimated emitter's diffuse bounces are not computed",
                    e.name
                )),
            }
        }
        let mut observers = Vec::new();
        let mut channels = 0;
        for o in scene.observers() {
            let pos = f2(o.position());
            let mut cut_dirs = Vec::new();
            let meter = match o {
                Observer::Point(po) => {
                    for sec in &po.sectors {
                        cut_dirs.push(f2(&sec.from));
                        cut_dirs.push(f2(&sec.to));
                    }
                    if let Some(n) = &po.normal {
                        cut_dirs.push(f2(&n.perp()));
                    }
                    match (po.definition, &po.normal) {
                        (Definition::Cosine, Some(n)) => Meter::Cosine { normal: f2(n) },
                        (Definition::TwoSided, Some(n)) => Meter::TwoSided { normal: f2(n) },
                        _ => Meter::Fluence,
                    }
                }
                Observer::Camera(c) => {
                    for edge in 0..=c.pixels {
                        cut_dirs.push(f2(&c.edge_direction(edge)));
                    }
                    cut_dirs.push(f2(&c.look.perp()));
                    Meter::Cosine {
                        normal: f2(&c.look),
                    }
                }
            };
            observers.push(Obs {
                pos,
                first_channel: channels,
                meter,
                cut_dirs,
                observer: o.clone(),
            });
            channels += o.channels();
        }
        Ok(Model {
            segs,
            index,
            sources,
            observers,
            channels,
        })
    }

    /// Whether the open segment p–q crosses no occluder other than `skip`.
    fn visible(&self, p: V, q: V, skip: [Option<usize>; 2]) -> bool {
        let d = sub(q, p);
        self.segs.iter().enumerate().all(|(k, s)| {
            if s.kind == Kind::Pass || skip.contains(&Some(k)) {
                return true;
            }
            let b = [s.a[0] + s.v[0], s.a[1] + s.v[1]];
            let o1 = cross(d, sub(s.a, p));
            let o2 = cross(d, sub(b, p));
            let o3 = cross(s.v, sub(p, s.a));
            let o4 = cross(s.v, sub(q, s.a));
            !(o1 * o2 < 0.0 && o3 * o4 < 0.0)
        })
    }

    /// The parameter on segment j where the line p + t·d (t > 0 when `ray`) meets it.
    fn hit_param(&self, j: usize, p: V, d: V, ray: bool) -> Option<f64> {
        let s = &self.segs[j];
        let den = cross(s.v, d);
        if den == 0.0 {
            return None;
        }
        let t = cross(sub(s.a, p), s.v) / den;
        if ray && t <= 0.0 {
            return None;
        }
        Some(cross(sub(p, s.a), d) / den)
    }

    /// One leg from the point `p` (on segment `from`, if any) to segment j's parameters
    /// [s0, s1]: the pieces between the cuts (occluders' shadows, `extra`, and the roots of
    /// offset + n·|y − p| = a grid edge), each visible piece passed to `f` (ends and
    /// midpoint) with the grid step its arrival lies in (`None`: after the grid's end).
    #[allow(clippy::too_many_arguments)]
    fn leg(
        &self,
        p: V,
        from: Option<usize>,
        j: usize,
        (s0, s1): (f64, f64),
        extra: &[f64],
        offset: f64,
        grid: Grid,
        mut f: impl FnMut(V, V, V, Option<(usize, f64)>),
    ) {
        let seg = &self.segs[j];
        let mut cuts = vec![s0, s1];
        let push = |s: f64, cuts: &mut Vec<f64>| {
            if s > s0 && s < s1 {
                cuts.push(s);
            }
        };
        for (k, o) in self.segs.iter().enumerate() {
            if k == j || Some(k) == from || o.kind == Kind::Pass {
                continue;
            }
            for e in [o.a, [o.a[0] + o.v[0], o.a[1] + o.v[1]]] {
                if let Some(s) = self.hit_param(j, p, sub(e, p), true) {
                    push(s, &mut cuts);
                }
            }
            if let Some(s) = self.hit_param(j, o.a, o.v, false) {
                push(s, &mut cuts);
            }
        }
        for &s in extra {
            push(s, &mut cuts);
        }
        // Roots of |a + s v − p| = R for the grid edges between the extreme delays.
        let d = sub(seg.a, p);
        let vv = dot(seg.v, seg.v);
        let sf = -dot(d, seg.v) / vv;
        let dmin2 = (dot(d, d) - dot(d, seg.v).powi(2) / vv).max(0.0);
        let r = |s: f64| norm(sub(seg.at(s), p));
        let rlo = r(sf.clamp(s0, s1));
        let rhi = r(s0).max(r(s1));
        let n = self.index;
        let (tlo, thi) = (offset + n * rlo, offset + n * rhi);
        let e0 = ((tlo - grid.start) / grid.dt).ceil().max(0.0) as usize;
        let e1 = (((thi - grid.start) / grid.dt).floor().max(-1.0) as i64).min(grid.n as i64);
        for e in e0 as i64..=e1 {
            let rr = (grid.start + e as f64 * grid.dt - offset) / n;
            let q = rr * rr - dmin2;
            if q <= 0.0 {
                continue;
            }
            let w = (q / vv).sqrt();
            push(sf - w, &mut cuts);
            push(sf + w, &mut cuts);
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        for w in cuts.windows(2) {
            let (sa, sb) = (w[0], w[1]);
            if sb <= sa {
                continue;
            }
            let ym = seg.at(0.5 * (sa + sb));
            if !self.visible(p, ym, [from, Some(j)]) {
                continue;
            }
            let t = offset + n * norm(sub(ym, p));
            let pos = ((t - grid.start) / grid.dt).max(0.0);
            let n = pos.floor();
            let at = (n < grid.n as f64).then_some((n as usize, pos - n));
            f(seg.at(sa), seg.at(sb), ym, at);
        }
    }
}

/// A histogram's target: a node (panel side), or a sink.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Target {
    Node(usize),
    Absorb(usize),
    Escape(usize),
}

/// The delay distribution from a node to a target, on steps n0.., already in the two-step
/// rule (a mass in step m lands in m + n0 + i with weight c[i]).
#[derive(Debug, Clone)]
struct Kernel {
    target: Target,
    n0: usize,
    c: Vec<f64>,
}

/// Adds a delay `v` at n + f steps to a sparse delay kernel: a mass spread evenly over a
/// step m, delayed by exactly n + f steps, is spread evenly over [m + n + f, m + n + f + 1),
/// so it lands (1 − f) in step m + n and f in step m + n + 1.
fn deposit(h: &mut Vec<(usize, f64)>, (n, f): (usize, f64), v: f64) {
    h.push((n, (1.0 - f) * v));
    h.push((n + 1, f * v));
}

/// Adds `v` to step n of a dense histogram.
fn deposit_dense(h: &mut [f64], (n, _): (usize, f64), v: f64) {
    if let Some(x) = h.get_mut(n) {
        *x += v;
    }
}

/// A delay histogram (pairs of step and value) → the two-step kernel.
fn to_kernel(target: Target, mut h: Vec<(usize, f64)>) -> Option<Kernel> {
    if h.is_empty() {
        return None;
    }
    h.sort_by_key(|x| x.0);
    let n0 = h[0].0;
    let n1 = h[h.len() - 1].0;
    let mut d = vec![0.0; n1 - n0 + 1];
    for (n, v) in h {
        d[n - n0] += v;
    }
    Some(Kernel { target, n0, c: d })
}

struct Panel {
    seg: usize,
    s0: f64,
    s1: f64,
}

/// One level's result.
struct LevelOut {
    /// [k][channel][step]
    readings: Vec<Vec<Vec<f64>>>,
    diffused: Vec<f64>,
    ledger: DiffuseLedger,
    panels: usize,
    h: f64,
    grid: Grid,
}

fn run_level(model: &Model, h: f64, grid: Grid, kmax: usize) -> LevelOut {
    let nseg = model.segs.len();
    let mut panels = Vec::new();
    for (j, s) in model.segs.iter().enumerate() {
        if let Kind::Diffuse { .. } = s.kind {
            let np = ((s.len / h).ceil() as usize).max(1);
            for p in 0..np {
                panels.push(Panel {
                    seg: j,
                    s0: p as f64 / np as f64,
                    s1: (p + 1) as f64 / np as f64,
                });
            }
        }
    }
    let nodes = 2 * panels.len();
    let m = grid.n;
    let mut ledger = DiffuseLedger {
        received: vec![0.0; nseg],
        absorbed: vec![0.0; nseg],
        escaped: vec![0.0; nseg],
        pending: vec![0.0; nseg],
        ..DiffuseLedger::default()
    };
    // The coefficients of a segment side.
    let coef = |j: usize| match model.segs[j].kind {
        Kind::Diffuse { rho, tau } => (rho, tau),
        _ => ([0.0; 2], [0.0; 2]),
    };
    // Scatter what arrives (per step) on side `side` of panel p into the next radiosity.
    let scatter = |b: &mut [Vec<f64>], p: usize, side: usize, inc: &[f64]| -> f64 {
        let (rho, tau) = coef(panels[p].seg);
        let mut absorbed = 0.0;
        let (r, t) = (rho[side], tau[side]);
        let (br, bt) = (2 * p + side, 2 * p + 1 - side);
        for (i, &x) in inc.iter().enumerate() {
            if x == 0.0 {
                continue;
            }
            b[br][i] += r * x;
            b[bt][i] += t * x;
            absorbed += (1.0 - r - t) * x;
        }
        absorbed
    };
    // Layer 1: the exact first leg.
    let mut b = vec![vec![0.0; m]; nodes];
    for src in &model.sources {
        for (pi, p) in panels.iter().enumerate() {
            let seg = &model.segs[p.seg];
            let Some(side) = seg.side(src.apex) else {
                continue;
            };
            let mut extra = Vec::new();
            if let Some((from, to)) = &src.window {
                for d in [from, to] {
                    if let Some(s) = model.hit_param(p.seg, src.apex, f2(d), true) {
                        extra.push(s);
                    }
                }
            }
            let mut inc = vec![0.0; m];
            model.leg(
                src.apex,
                None,
                p.seg,
                (p.s0, p.s1),
                &extra,
                0.0,
                grid,
                |ya, yb, ym, at| {
                    let Some(at) = at else { return };
                    if let Some((from, to)) = &src.window {
                        let dm = sub(ym, src.apex);
                        let Some(dm) = Point::from_f64(dm[0], dm[1]) else {
                            return;
                        };
                        let _ = &src.apex_exact;
                        if ccw_angle_cmp(from, &dm, to) != Ordering::Less {
                            return;
                        }
                    }
                    let (da, db) = (sub(ya, src.apex), sub(yb, src.apex));
                    let angle = cross(da, db).atan2(dot(da, db)).abs();
                    deposit_dense(&mut inc, at, src.intensity * angle);
                },
            );
            let (rho, tau) = coef(p.seg);
            let scattered: f64 = inc.iter().sum::<f64>() * (rho[side] + tau[side]);
            ledger.received[p.seg] += scattered;
            scatter(&mut b, pi, side, &inc);
        }
    }
    // Which nodes can emit: reflection on their side or transmission from the other.
    let can_emit = |node: usize| {
        let (rho, tau) = coef(panels[node / 2].seg);
        let side = node % 2;
        rho[side] > 0.0 || tau[1 - side] > 0.0
    };
    // Transfer kernels, per source node.
    let delay_grid = Grid {
        start: 0.0,
        dt: grid.dt,
        n: m,
    };
    let kernels: Vec<(Vec<Kernel>, f64, f64)> = {
        use rayon::prelude::*;
        (0..nodes)
            .into_par_iter()
            .map(|node| {
                if !can_emit(node) {
                    return (Vec::new(), 0.0, 0.0);
                }
                let p = &panels[node / 2];
                let seg = &model.segs[p.seg];
                let side = node % 2;
                let ns = if side == 0 {
                    seg.n
                } else {
                    [-seg.n[0], -seg.n[1]]
                };
                let mut hist: Vec<(Target, Vec<(usize, f64)>)> = Vec::new();
                let mut late = 0.0;
                let mut reached = 0.0;
                for &(g, w) in &GL3 {
                    let x = seg.at(p.s0 + g * (p.s1 - p.s0));
                    let mut add = |target: Target, n: Option<(usize, f64)>, v: f64| {
                        reached += v;
                        let Some(n) = n else {
                            late += v;
                            return;
                        };
                        match hist.iter_mut().find(|h| h.0 == target) {
                            Some(h) => deposit(&mut h.1, n, v),
                            None => {
                                let mut h = Vec::new();
                                deposit(&mut h, n, v);
                                hist.push((target, h))
                            }
                        }
                    };
                    let sinphi = |y: V| {
                        let d = sub(y, x);
                        cross(ns, d) / norm(d)
                    };
                    for (j, tseg) in model.segs.iter().enumerate() {
                        if j == p.seg || tseg.kind == Kind::Pass {
                            continue;
                        }
                        let Some(tside) = tseg.side(x) else {
                            continue;
                        };
                        let tb = [tseg.a[0] + tseg.v[0], tseg.a[1] + tseg.v[1]];
                        if dot(sub(tseg.a, x), ns) <= 0.0 && dot(sub(tb, x), ns) <= 0.0 {
                            continue;
                        }
                        let mut extra = Vec::new();
                        if let Some(s) = model.hit_param(j, x, seg.v, false) {
                            extra.push(s);
                        }
                        let mut piece =
                            |y0: V, y1: V, ym: V, n: Option<(usize, f64)>, target: Target| {
                                if dot(sub(ym, x), ns) <= 0.0 {
                                    return;
                                }
                                let v = w * 0.5 * (sinphi(y1) - sinphi(y0)).abs();
                                add(target, n, v);
                            };
                        match tseg.kind {
                            Kind::Diffuse { .. } => {
                                // The target panels of segment j.
                                for (qi, q) in panels.iter().enumerate() {
                                    if q.seg != j {
                                        continue;
                                    }
                                    let target = Target::Node(2 * qi + tside);
                                    model.leg(
                                        x,
                                        Some(p.seg),
                                        j,
                                        (q.s0, q.s1),
                                        &extra,
                                        0.0,
                                        delay_grid,
                                        |a, b, ym, n| piece(a, b, ym, n, target),
                                    );
                                }
                            }
                            Kind::Black | Kind::Boundary => {
                                let target = if tseg.kind == Kind::Black {
                                    Target::Absorb(j)
                                } else {
                                    Target::Escape(j)
                                };
                                model.leg(
                                    x,
                                    Some(p.seg),
                                    j,
                                    (0.0, 1.0),
                                    &extra,
                                    0.0,
                                    delay_grid,
                                    |a, b, ym, n| piece(a, b, ym, n, target),
                                );
                            }
                            Kind::Pass => {}
                        }
                    }
                }
                let ks = hist
                    .into_iter()
                    .filter_map(|(t, h)| to_kernel(t, h))
                    .collect();
                (ks, late, (1.0 - reached).max(0.0))
            })
            .collect()
    };
    // Observer kernels, per node: (channel, kernel).
    let obs_kernels: Vec<Vec<(usize, Kernel)>> = {
        use rayon::prelude::*;
        (0..nodes)
            .into_par_iter()
            .map(|node| {
                let mut out = Vec::new();
                if !can_emit(node) {
                    return out;
                }
                let p = &panels[node / 2];
                let seg = &model.segs[p.seg];
                let side = node % 2;
                let ns = if side == 0 {
                    seg.n
                } else {
                    [-seg.n[0], -seg.n[1]]
                };
                let plen = (p.s1 - p.s0) * seg.len;
                for o in &model.observers {
                    if seg.side(o.pos) != Some(side) {
                        continue;
                    }
                    let extra: Vec<f64> = o
                        .cut_dirs
                        .iter()
                        .filter_map(|&d| model.hit_param(p.seg, o.pos, d, false))
                        .collect();
                    let mut hist: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
                    model.leg(
                        o.pos,
                        None,
                        p.seg,
                        (p.s0, p.s1),
                        &extra,
                        0.0,
                        delay_grid,
                        |ya, yb, ym, n| {
                            let Some(n) = n else { return };
                            let Some((ch, factor)) = o.classify(sub(ym, o.pos)) else {
                                return;
                            };
                            let len = norm(sub(yb, ya));
                            let mut v = 0.0;
                            for &(g, w) in &GL4 {
                                let y = [ya[0] + g * (yb[0] - ya[0]), ya[1] + g * (yb[1] - ya[1])];
                                let d = sub(o.pos, y);
                                let r = norm(d);
                                let cos_x = dot(ns, d) / r;
                                let om = sub(y, o.pos);
                                v += w * cos_x * o.meter.weight(om[0], om[1]) / r;
                            }
                            let v = factor * 0.5 * v * len / plen;
                            match hist.iter_mut().find(|h| h.0 == ch) {
                                Some(h) => deposit(&mut h.1, n, v),
                                None => {
                                    let mut h = Vec::new();
                                    deposit(&mut h, n, v);
                                    hist.push((ch, h))
                                }
                            }
                        },
                    );
                    for (ch, h) in hist {
                        if let Some(k) = to_kernel(Target::Node(0), h) {
                            out.push((ch, k));
                        }
                    }
                }
                out
            })
            .collect()
    };
    let read = |b: &[Vec<f64>]| -> Vec<Vec<f64>> {
        let mut r = vec![vec![0.0; m]; model.channels];
        for (node, ks) in obs_kernels.iter().enumerate() {
            let src = &b[node];
            let Some(first) = src.iter().position(|&x| x != 0.0) else {
                continue;
            };
            for (ch, k) in ks {
                let out = &mut r[*ch];
                for (i, &x) in src.iter().enumerate().skip(first) {
                    if x == 0.0 {
                        continue;
                    }
                    let base = i + k.n0;
                    if base >= m {
                        break;
                    }
                    for (c, o) in k.c.iter().zip(&mut out[base..]) {
                        *o += c * x;
                    }
                }
            }
        }
        r
    };
    let total = |b: &[Vec<f64>]| -> f64 { b.iter().flatten().sum() };
    let mut readings = vec![read(&b)];
    let mut diffused = vec![total(&b)];
    for _k in 1..kmax {
        // Propagate b to the incident histograms, then scatter.
        let mut inc = vec![vec![0.0; m]; nodes];
        let mut late = 0.0;
        for (node, (ks, late_frac, outside)) in kernels.iter().enumerate() {
            let src = &b[node];
            let s: f64 = src.iter().sum();
            if s == 0.0 {
                continue;
            }
            late += s * late_frac;
            ledger.escaped_outside += s * outside;
            let first = src.iter().position(|&x| x != 0.0).unwrap_or(0);
            for k in ks {
                let ktotal: f64 = k.c.iter().sum();
                let mut within = 0.0;
                let mut sent = 0.0;
                for (i, &x) in src.iter().enumerate().skip(first) {
                    if x == 0.0 {
                        continue;
                    }
                    sent += x;
                    let base = i + k.n0;
                    if base >= m {
                        continue;
                    }
                    let n = k.c.len().min(m - base);
                    within += if n == k.c.len() {
                        x * ktotal
                    } else {
                        x * k.c[..n].iter().sum::<f64>()
                    };
                    if let Target::Node(q) = k.target {
                        for (o, &c) in inc[q][base..base + n].iter_mut().zip(&k.c[..n]) {
                            *o += c * x;
                        }
                    }
                }
                // What the kernel carries beyond the grid's end is in flight.
                late += sent * ktotal - within;
                match k.target {
                    Target::Absorb(j) => ledger.absorbed[j] += within,
                    Target::Escape(j) => ledger.escaped[j] += within,
                    Target::Node(_) => {}
                }
            }
        }
        ledger.in_flight += late;
        let mut next = vec![vec![0.0; m]; nodes];
        for (node, x) in inc.iter().enumerate() {
            let p = node / 2;
            let side = node % 2;
            if x.iter().all(|&v| v == 0.0) {
                continue;
            }
            let a = scatter(&mut next, p, side, x);
            ledger.absorbed[panels[p].seg] += a;
        }
        b = next;
        readings.push(read(&b));
        diffused.push(total(&b));
    }
    for (node, x) in b.iter().enumerate() {
        ledger.pending[panels[node / 2].seg] += x.iter().sum::<f64>();
    }
    LevelOut {
        readings,
        diffused,
        ledger,
        panels: panels.len(),
        h,
        grid,
    }
}

/// Sums a level's fine steps into blocks of `per` steps.
fn blocks(v: &[f64], per: usize) -> Vec<f64> {
    v.chunks(per).map(|c| c.iter().sum()).collect()
}

/// The multi-bounce diffuse layers of `scene` at every observer channel: layers 1..=K
/// (K = [`LayerOptions::max_bounces`]) by the transient panel radiosity of the [module docs](self),
/// refined level by level (panels halved and the grid step halved together) until every
/// layer's relative L1 change is within the tolerance, with an error estimate per layer and
/// per bin, the energy bookkeeping and the tail bound.
///
/// Errors: bad options (the field, its value and why); specular segments, media that differ
/// or absorb; a panel limit that does not allow two levels.
///
/// # Example
/// A closed square box of albedo 1/2 with a source inside: every diffused unit comes back
/// to the walls, so the energy diffused at bounce k is (1/2)ᵏ of the emitted energy.
/// ```
/// use tprf::plane::*;
/// use tprf::plane::diffuse::{diffuse_layers, LayerOptions};
/// let half = tprf::scalar::ratio(1, 2);
/// let wall = |n, a, b| SegmentSpec::new(n, a, b, Material::lambertian(half.clone()));
/// let scene = SceneSpec::new("box")
///     .segment(wall("bottom", Point::new_i(-1, -1), Point::new_i(1, -1)))
///     .segment(wall("right", Point::new_i(1, -1), Point::new_i(1, 1)))
///     .segment(wall("top", Point::new_i(1, 1), Point::new_i(-1, 1)))
///     .segment(wall("left", Point::new_i(-1, 1), Point::new_i(-1, -1)))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::from_f64(0.5, 0.25).unwrap())))
///     .build().unwrap();
/// let bins = tprf::sensor::Bins::from_f64(0.0, 0.5, 80).unwrap();
/// let d = diffuse_layers(&scene, &LayerOptions::new(bins).with_max_bounces(4).with_max_levels(2)).unwrap();
/// for k in 1..=4 {
///     let s = d.layer(k).unwrap().diffused;
///     assert!((s - 0.5f64.powi(k as i32)).abs() < 1e-12, "{k}: {s}");
/// }
/// assert!(d.ledger.imbalance().abs() < 1e-12);
/// ```
pub fn diffuse_layers(scene: &Scene, opts: &LayerOptions) -> Result<DiffuseLayers, DiffuseError> {
    opts.check()?;
    let mut omitted = Vec::new();
    let model = Model::new(scene, &mut omitted)?;
    let w = opts.bins.width_f64();
    let start = opts.bins.start_f64();
    let end = start + w * opts.bins.count() as f64;
    // The grid starts at or before t = 0, on a bin edge.
    let pre = if start > 0.0 { (start / w).ceil() } else { 0.0 };
    let g0 = start - pre * w;
    let blocks_total = pre as usize + opts.bins.count();
    let h0 = opts.initial_panel.unwrap_or(w);
    let panels_at = |h: f64| -> usize {
        model
            .segs
            .iter()
            .filter(|s| matches!(s.kind, Kind::Diffuse { .. }))
            .map(|s| ((s.len / h).ceil() as usize).max(1))
            .sum()
    };
    if panels_at(h0 / 2.0) > opts.max_panels {
        return Err(DiffuseError::Unsupported {
            what: format!("layer options: max_panels = {}", opts.max_panels),
            why: format!(
                "two refinement levels need {} panels (panel length {} and {}); raise max_panels or initial_panel",
                panels_at(h0 / 2.0),
                h0,
                h0 / 2.0
            ),
        });
    }
    let kmax = opts.max_bounces as usize;
    let mut levels: Vec<Level> = Vec::new();
    let mut prev: Option<(LevelOut, Vec<Vec<Vec<f64>>>)> = None;
    let mut stop = LayerStop::LevelLimit;
    let mut last_diff: Vec<Vec<Vec<f64>>> = Vec::new();
    for level in 0..opts.max_levels {
        let scale = (1u64 << level) as f64;
        let h = h0 / scale;
        if level > 0 && panels_at(h) > opts.max_panels {
            stop = LayerStop::PanelLimit;
            break;
        }
        let per = if opts.refine_time {
            opts.substeps << level
        } else {
            opts.substeps
        };
        let dt = w / per as f64;
        let grid = Grid {
            start: g0,
            dt,
            n: blocks_total * per,
        };
        let _ = end;
        let t0 = std::time::Instant::now();
        let out = run_level(&model, h, grid, kmax);
        let seconds = t0.elapsed().as_secs_f64();
        let binned: Vec<Vec<Vec<f64>>> = out
            .readings
            .iter()
            .map(|k| k.iter().map(|c| blocks(c, per)).collect())
            .collect();
        let mut change = vec![None; kmax];
        let mut converged = level > 0;
        if let Some((_, pb)) = &prev {
            last_diff = Vec::new();
            for k in 0..kmax {
                let mut dk = Vec::new();
                let (mut d, mut nrm) = (0.0, 0.0);
                for (c1, c0) in binned[k].iter().zip(&pb[k]) {
                    let diff: Vec<f64> = c1.iter().zip(c0).map(|(a, b)| (a - b).abs()).collect();
                    d += diff.iter().sum::<f64>();
                    nrm += c1.iter().map(|x| x.abs()).sum::<f64>();
                    dk.push(diff);
                }
                change[k] = Some(d);
                if (k >= 1 || kmax == 1) && d > opts.tolerance * nrm {
                    converged = false;
                }
                last_diff.push(dk);
            }
        }
        levels.push(Level {
            panels: out.panels,
            panel_length: out.h,
            time_step: dt,
            change,
            seconds,
            binned: binned
                .iter()
                .map(|k| k.iter().map(|c| c[pre as usize..].to_vec()).collect())
                .collect(),
        });
        prev = Some((out, binned));
        if converged {
            stop = LayerStop::Converged;
            break;
        }
    }
    let (out, binned) = prev.expect("at least one level");
    let per = (out.grid.n / blocks_total.max(1)).max(1);
    let mut layers = Vec::new();
    for k in 0..kmax {
        let mut terms = Vec::new();
        let mut bin_error = Vec::new();
        let mut bins_out = Vec::new();
        let mut error = 0.0;
        for ch in 0..model.channels {
            let diff = &last_diff[k][ch];
            let errors: Vec<f64> = diff
                .iter()
                .flat_map(|&e| std::iter::repeat_n(e / per as f64, per))
                .collect();
            terms.push(LayerTerm::new(
                k as u32 + 1,
                out.grid.start,
                out.grid.dt,
                out.readings[k][ch].clone(),
                errors,
            ));
            let range = pre as usize..blocks_total;
            bins_out.push(binned[k][ch][range.clone()].to_vec());
            bin_error.push(diff[range].to_vec());
            error += diff.iter().sum::<f64>();
        }
        layers.push(Layer {
            bounces: k as u32 + 1,
            terms,
            binned: bins_out,
            bin_error,
            error,
            diffused: out.diffused[k],
        });
    }
    let max_albedo = model
        .segs
        .iter()
        .filter_map(|s| match s.kind {
            Kind::Diffuse { rho, tau } => Some((rho[0] + tau[0]).max(rho[1] + tau[1])),
            _ => None,
        })
        .fold(0.0, f64::max);
    let pending = out.diffused[kmax - 1];
    let tail = Tail {
        pending,
        max_albedo,
        bound: if max_albedo < 1.0 {
            pending * max_albedo / (1.0 - max_albedo)
        } else if pending == 0.0 {
            0.0
        } else {
            f64::INFINITY
        },
    };
    let channels = scene
        .observers()
        .iter()
        .enumerate()
        .flat_map(|(k, o)| {
            let name = if o.name().is_empty() {
                format!("o{k}")
            } else {
                o.name().to_string()
            };
            let camera = matches!(o, Observer::Camera(_));
            (0..o.channels()).map(move |p| (name.clone(), camera.then_some(p)))
        })
        .collect();
    Ok(DiffuseLayers {
        layers,
        channels,
        levels,
        stop,
        ledger: out.ledger,
        tail,
        omitted,
    })
}
