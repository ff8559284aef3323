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
//! # Mirrors, beams and an absorbing medium
//!
//! A mirror is not a node: the transfer from a panel through mirrors m₁…m_d onto a target is
//! the transfer from the panel's image (reflected in m₁, then m₂, …) restricted to the rays
//! through the mirrors (windows), times ΠR; the first leg goes through the emitters' images
//! and the last leg to the observers' images, up to [`LayerOptions::specular_depth`]
//! reflections per leg (default 2). **Layer k counts the diffuse bounces only**: a path
//! panel → mirror → panel is in layer 2 like panel → panel (the Monte Carlo and the
//! single-bounce chains count every scattering event, so that path is their 3). What meets
//! a mirror after D reflections in a transfer is booked in [`DiffuseLedger::truncated`]
//! (its R; the 1 − R is absorbed by the mirror); first and last legs beyond D are named in
//! [`DiffuseLayers::omitted`]. Collimated beams (first leg) carry Φ/W per unit width across
//! the beam, directly and through mirrors; a single medium of absorption μ attenuates every
//! leg by e^{−μd} (d at each piece's midpoint), the loss in transfers booked in
//! [`DiffuseLedger::absorbed_medium`]. Details: the `images` module's source.
//!
//! # Scope
//!
//! Point, cone and collimated emitters; Lambertian, mirror, black, boundary and virtual
//! segments and thin sheets that transmit nothing, in one medium (index n scales every
//! delay; absorption only when it is the scene's one medium). Dielectric segments and
//! transmitting thin sheets are an error naming the segment and material: refraction and
//! specular transmission between diffuse bounces are not computed.

use super::layer::LayerTerm;
use super::DiffuseError;
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::Point;
use crate::plane::material::Material;
use crate::plane::observer::{ccw_angle_cmp, Observer};
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;
use crate::sensor::Bins;
use crate::transport::{Account, Element, EnergyLedger};
use std::cmp::Ordering;

mod images;
mod model;
use model::*;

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
    /// The most specular reflections followed on one leg (between two diffuse events, or
    /// between the emitter or the observer and a diffuse event; default 2; at most 8). See
    /// the module docs, "Mirrors, beams and an absorbing medium".
    pub specular_depth: usize,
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
            specular_depth: 2,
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

    /// Sets the specular depth (builder style).
    pub fn with_specular_depth(mut self, d: usize) -> Self {
        self.specular_depth = d;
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
        if self.specular_depth > 8 {
            return bad(
                "specular_depth",
                self.specular_depth.to_string(),
                "must be in 0..=8 (the chains grow as mirrors^depth)",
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
    /// Absorbed by the (uniform) medium on the legs after the first bounce.
    pub absorbed_medium: f64,
    /// Reflected by a mirror after [`LayerOptions::specular_depth`] reflections on a leg:
    /// not followed (still travelling; a render books it in flight). Every later layer
    /// misses at most this much energy.
    pub truncated: f64,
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
            - self.absorbed_medium
            - self.truncated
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
        add(
            &mut ledger.absorbed,
            Element::Medium(0),
            self.absorbed_medium,
        );
        ledger.in_flight += self.in_flight + self.truncated;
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
/// Errors: bad options (the field, its value and why); dielectric segments and transmitting
/// thin sheets, media that differ (or several media with absorption); a panel limit that
/// does not allow two levels.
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
    let mut model = Model::new(scene, &mut omitted)?;
    model.extra.depth = opts.specular_depth;
    omitted.extend(images::cut_messages(&model));
    let w = opts.bins.width_f64();
    let start = opts.bins.start_f64();
    let end = start + w * opts.bins.count() as f64;
    // The grid starts at or before t = 0, on a bin edge.
    let pre = if start > 0.0 { (start / w).ceil() } else { 0.0 };
    let g0 = start - pre * w;
    let blocks_total = pre as usize + opts.bins.count();
    let h0 = opts.initial_panel.unwrap_or(w);
    let panels_at = |h: f64| -> usize { make_panels(&model, h).0.len() };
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
    if out.ledger.truncated > 0.0 {
        omitted.push(format!(
            "light reflected more than {} times between two diffuse bounces is not followed: {:.3e} of energy, booked in ledger.truncated",
            opts.specular_depth, out.ledger.truncated
        ));
    }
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
