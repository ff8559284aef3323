//! The two-bounce diffuse layer by **nested adaptive integration** over the two segments'
//! parameters: a second deterministic method for layer 2, independent of the panel
//! radiosity of [`super::multi`] (no panels, no time grid).
//!
//! # The integral (REFERENCE §5)
//!
//! A point or cone emitter e of intensity I (per radian), Lambertian segments A (point a(u),
//! u ∈ [0, 1]) and B (point b(s)), A ≠ B, and an observer o with weighting W(ω) (its
//! [`Meter`], sectors or camera pixel). Light leaves e at t = 0 and reaches o by way of a
//! and b after the optical path length L = n(|e − a| + |a − b| + |b − o|). In flatland the
//! irradiance at a is E(a) = I cos θe / |e − a|, the radiance leaving A is (k_A/2)·E(a) (BRDF
//! ρ/2, or τ/2 through a diffuse transmitter), the irradiance it brings to b is
//! (k_A/2)E(a)·cos θa cos θb/|a − b| per unit length of A, and b seen from o reads like the
//! single bounce. The two-bounce reading is
//!
//! R₂ = ∫_A ∫_B (k_A/2) E(a) · cos θa cos θb / |a − b| · (k_B/2) · cos θb′ · W(b − o) · O / |b − o| db da
//!
//! with visibility on every leg, and its mass in the time bin [t₀, t₁) is the same integral
//! over the (a, b) with L ∈ [t₀, t₁).
//!
//! # The inner integral: an exact single bounce from a
//!
//! For fixed a, the integral over b is a single-bounce response from a "source" at a whose
//! intensity is the Lambertian profile (k_A/2)E(a)·cos θa, delayed by n|e − a|. It is binned
//! exactly as in [`super::SingleBounce`]: B is cut at the visibility cuts (lines from a and
//! from o through every occluder's ends, lines of segments crossing B, A's line, the
//! observer's sector, pixel and horizon directions), each sub-interval classified at its
//! midpoint (visible from a and from o, on A's exit side, inside the observer's window); each
//! visible piece is split at its Fermat point (|a − b| + |b − o| is convex along B) into
//! monotone parts; on each part the bin edges' roots (safeguarded Newton) bound the
//! sub-intervals of each bin; each sub-interval is integrated by adaptive Gauss–Kronrod
//! ([`crate::numerics::quadrature`], relative tolerance [`NestedOptions::inner_tolerance`]),
//! where the integrand is smooth. So the 1/√ onset in t is never sampled.
//!
//! # The outer integral: adaptive Gauss–Kronrod over a, all bins at once
//!
//! The outer integrand is the vector of the inner bin masses (every channel and bin). A is
//! cut into pieces:
//!
//! - **exact cuts** where the light from e is cut: shadow lines from e through every occluder's
//!   ends, lines of segments crossing A, the cone's edges; each piece is classified once at
//!   its midpoint (visible from e, inside the cone);
//! - **breakpoints** where the inner bin masses stop being smooth in u: lines through pairs of
//!   points among B's ends and the occluders' ends (a piece of B appears or vanishes), B's line,
//!   and the **time breakpoints**: for every bin edge T, the u where the earliest path through
//!   a(u), M(u) = n(|e − a| + min_b(|a − b| + |b − o|)), equals T (there a bin's mass has a
//!   √ onset in u) and where the path through a fixed point q of B (its ends, the cuts from o)
//!   equals T (a kink). M and the paths through q are convex in u (sums of norms of affine
//!   maps, minimised over a convex set), so each T has at most two roots, found by bisection
//!   around the minimum.
//!
//! Each piece [u₀, u₁] is mapped to v ∈ [0, 1] by u = u₀ + (u₁ − u₀)(3v² − 2v³), whose
//! Jacobian 6v(1 − v) vanishes at both ends: a √ onset at a piece's end becomes smooth in v.
//! The pieces are integrated by the 15-point Kronrod rule with its embedded 7-point Gauss
//! rule; a piece's error vector is |K15 − G7| per bin plus the inner quadratures' estimates.
//! The global loop bisects the pieces of largest L1 error (over every bin and channel), a
//! batch at a time, until the total L1 error is at most [`NestedOptions::tolerance`] times
//! the layer's L1 norm ([`NestedStop::Converged`]), or [`NestedOptions::max_subdivisions`]
//! bisections are spent ([`NestedStop::SubdivisionLimit`]).
//!
//! **The error is an estimate, not a bound**: |K15 − G7| is the error of the 7-point rule,
//! so on smooth pieces it exceeds the K15 value's error by far, but a feature a piece's 15
//! points all miss is not seen. The root finding adds a few ulps of s per cut (negligible).
//! Visibility is decided in `f64` at the midpoints of the exact cut intervals (no sampling).
//!
//! # Scope
//!
//! Point and cone emitters (collimated ones are listed in [`NestedLayer::omitted`]);
//! Lambertian (reflecting and diffusely transmitting), black, boundary and virtual segments in
//! one medium without absorption (as in [`super::diffuse_layers`]). Specular segments are an
//! error. Only the two-bounce layer; higher layers are the panel model's.

use super::DiffuseError;
use crate::plane::observer::Observer;
use crate::plane::scene::Scene;
use crate::sensor::Bins;
use model::{Interval, Model, OuterPiece};
use rayon::prelude::*;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

mod model;

/// How to compute the nested two-bounce layer.
///
/// # Example
/// ```
/// use tprf::plane::diffuse::NestedOptions;
/// let o = NestedOptions::new(tprf::sensor::Bins::from_f64(0.0, 0.5, 80).unwrap())
///     .with_tolerance(1e-4)
///     .with_max_subdivisions(5000);
/// assert_eq!((o.tolerance, o.max_subdivisions), (1e-4, 5000));
/// ```
#[derive(Debug, Clone)]
pub struct NestedOptions {
    /// The time bins (optical path length): the layer's mass in each.
    pub bins: Bins,
    /// The target: total estimated L1 error ≤ tolerance × the layer's L1 norm.
    pub tolerance: f64,
    /// The most bisections of outer pieces.
    pub max_subdivisions: usize,
    /// The relative tolerance of each inner (over B) quadrature.
    pub inner_tolerance: f64,
    /// Whether the outer pieces are cut at the time breakpoints (module docs; default
    /// `true`). Without them the adaptive bisection alone resolves the bins' onsets and
    /// kinks in u (for studies of the cost).
    pub time_breakpoints: bool,
}

impl NestedOptions {
    /// Options for `bins`: tolerance 10⁻⁴, 20 000 subdivisions, inner tolerance 10⁻¹⁰.
    pub fn new(bins: Bins) -> Self {
        NestedOptions {
            bins,
            tolerance: 1e-4,
            max_subdivisions: 20_000,
            inner_tolerance: 1e-10,
            time_breakpoints: true,
        }
    }

    /// Sets the tolerance (builder style).
    pub fn with_tolerance(mut self, tol: f64) -> Self {
        self.tolerance = tol;
        self
    }

    /// Sets the subdivision budget (builder style).
    pub fn with_max_subdivisions(mut self, n: usize) -> Self {
        self.max_subdivisions = n;
        self
    }

    /// Sets the inner tolerance (builder style).
    pub fn with_inner_tolerance(mut self, tol: f64) -> Self {
        self.inner_tolerance = tol;
        self
    }

    /// Sets whether the outer pieces are cut at the time breakpoints (builder style).
    pub fn with_time_breakpoints(mut self, on: bool) -> Self {
        self.time_breakpoints = on;
        self
    }

    fn check(&self) -> Result<(), DiffuseError> {
        let bad = |what: &str, value: String, why: &str| {
            Err(DiffuseError::Unsupported {
                what: format!("nested options: {what} = {value}"),
                why: why.into(),
            })
        };
        if !(self.tolerance > 0.0 && self.tolerance.is_finite()) {
            return bad(
                "tolerance",
                self.tolerance.to_string(),
                "must be positive and finite",
            );
        }
        if !(self.inner_tolerance >= 1e-14 && self.inner_tolerance < 1.0) {
            return bad(
                "inner_tolerance",
                self.inner_tolerance.to_string(),
                "must be in [1e-14, 1)",
            );
        }
        if self.max_subdivisions > 10_000_000 {
            return bad(
                "max_subdivisions",
                self.max_subdivisions.to_string(),
                "must be at most 10 000 000",
            );
        }
        if self.bins.count().saturating_mul(4096) > 1 << 31 {
            return bad(
                "bins",
                self.bins.count().to_string(),
                "too many bins for the nested integrator",
            );
        }
        Ok(())
    }
}

/// Why the outer refinement stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum NestedStop {
    /// The total estimated L1 error met the tolerance.
    Converged,
    /// [`NestedOptions::max_subdivisions`] bisections were spent first.
    SubdivisionLimit,
    /// Every remaining piece is too narrow to bisect in `f64`.
    Unsplittable,
}

impl NestedStop {
    /// The name in reports.
    pub fn name(self) -> &'static str {
        match self {
            NestedStop::Converged => "converged",
            NestedStop::SubdivisionLimit => "subdivision_limit",
            NestedStop::Unsplittable => "unsplittable",
        }
    }
}

/// The two-bounce layer by nested integration ([`two_bounce_layer`]).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct NestedLayer {
    /// The channels' names and pixels, in order (as in [`super::DiffuseLayers::channels`]).
    pub channels: Vec<(String, Option<usize>)>,
    /// Per channel, the layer's mass in each bin.
    pub binned: Vec<Vec<f64>>,
    /// Per channel, the estimated error of each bin (outer |K15 − G7| and the inner
    /// quadratures' estimates, summed over the pieces).
    pub bin_error: Vec<Vec<f64>>,
    /// Σ of `bin_error`: the estimated L1 error.
    pub error: f64,
    /// Why the refinement stopped.
    pub stop: NestedStop,
    /// Outer pieces before refinement (between the cuts and breakpoints).
    pub pieces: usize,
    /// Bisections done.
    pub subdivisions: usize,
    /// Inner integrals computed (outer quadrature points).
    pub evaluations: usize,
    /// What was left out, in words.
    pub omitted: Vec<String>,
}

impl NestedLayer {
    /// Σ over channels and bins of |binned|: the layer's L1 norm.
    pub fn norm(&self) -> f64 {
        self.binned.iter().flatten().map(|v| v.abs()).sum()
    }
}

/// Orders intervals by their L1 error (then by creation, for determinism).
struct Queued(f64, usize);
impl PartialEq for Queued {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Queued {}
impl PartialOrd for Queued {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Queued {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

/// Intervals bisected per round (evaluated in parallel; the result does not depend on the
/// thread count).
const BATCH: usize = 32;

/// The two-bounce diffuse layer of `scene` at every observer channel, binned in
/// [`NestedOptions::bins`], by nested adaptive integration (the [module docs](self)): every
/// source, every ordered pair of distinct Lambertian segments and every observer.
///
/// Errors: bad options (the field, its value and why); specular segments, media that differ
/// or absorb.
///
/// # Example
/// Two facing walls x = ±1 of albedo 1/2, the source at the origin and a fluence eye at
/// (0, 1): every two-bounce path is at least 1 + 2 + 1 = 4 long (to one wall, across, back to
/// the axis), and the shortest is √17 ≈ 4.12 (unfolded: the eye mirrored in both walls is at
/// (∓4, 1)), so layer 2 begins in the bin [4, 4.5).
/// ```
/// use tprf::plane::*;
/// use tprf::plane::diffuse::{two_bounce_layer, NestedOptions, NestedStop};
/// let half = tprf::scalar::ratio(1, 2);
/// let scene = SceneSpec::new("walls")
///     .segment(SegmentSpec::new("l", Point::new_i(-1, 4), Point::new_i(-1, -4), Material::lambertian(half.clone())))
///     .segment(SegmentSpec::new("r", Point::new_i(1, -4), Point::new_i(1, 4), Material::lambertian(half)))
///     .emitter(Emitter::point("e", Point::new_i(0, 0)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(0, 1))))
///     .build().unwrap();
/// let bins = tprf::sensor::Bins::from_f64(0.0, 0.5, 40).unwrap();
/// let l = two_bounce_layer(&scene, &NestedOptions::new(bins).with_tolerance(1e-3)).unwrap();
/// assert_eq!(l.stop, NestedStop::Converged);
/// assert!(l.binned[0][..8].iter().all(|&m| m == 0.0)); // [0, 4): nothing
/// assert!(l.binned[0][8] > 0.0 && l.error <= 1e-3 * l.norm());
/// ```
pub fn two_bounce_layer(scene: &Scene, opts: &NestedOptions) -> Result<NestedLayer, DiffuseError> {
    opts.check()?;
    let mut omitted = Vec::new();
    let model = Model::new(scene, opts, &mut omitted)?;
    let pieces: Vec<OuterPiece> = (0..model.chains.len())
        .into_par_iter()
        .flat_map_iter(|ci| model.pieces(ci))
        .collect();
    let mut intervals: Vec<Interval> = pieces
        .par_iter()
        .enumerate()
        .map(|(i, _)| model.evaluate(&pieces, i, 0.0, 1.0))
        .collect::<Result<_, _>>()?;
    let mut evaluations = 15 * intervals.len();
    let mut heap = BinaryHeap::new();
    let mut done: Vec<Interval> = Vec::new();
    let (mut total_err, mut total_norm) = (0.0, 0.0);
    for (i, iv) in intervals.iter().enumerate() {
        total_err += iv.err;
        total_norm += iv.norm;
        heap.push(Queued(iv.err, i));
    }
    let mut slots: Vec<Option<Interval>> = intervals.drain(..).map(Some).collect();
    let mut subdivisions = 0;
    let stop = loop {
        if total_err <= opts.tolerance * total_norm {
            break NestedStop::Converged;
        }
        if subdivisions >= opts.max_subdivisions {
            break NestedStop::SubdivisionLimit;
        }
        let mut batch = Vec::new();
        while batch.len() < BATCH && subdivisions + batch.len() < opts.max_subdivisions {
            let Some(Queued(_, i)) = heap.pop() else {
                break;
            };
            let iv = slots[i].take().expect("queued intervals are in their slot");
            let mid = 0.5 * (iv.v0 + iv.v1);
            if !(mid > iv.v0 && mid < iv.v1) {
                done.push(iv);
                continue;
            }
            batch.push(iv);
        }
        if batch.is_empty() {
            break NestedStop::Unsplittable;
        }
        let children: Vec<(Interval, Interval)> = batch
            .par_iter()
            .map(|iv| {
                let mid = 0.5 * (iv.v0 + iv.v1);
                Ok((
                    model.evaluate(&pieces, iv.piece, iv.v0, mid)?,
                    model.evaluate(&pieces, iv.piece, mid, iv.v1)?,
                ))
            })
            .collect::<Result<_, DiffuseError>>()?;
        for (iv, (l, r)) in batch.into_iter().zip(children) {
            subdivisions += 1;
            evaluations += 30;
            total_err += l.err + r.err - iv.err;
            total_norm += l.norm + r.norm - iv.norm;
            for c in [l, r] {
                heap.push(Queued(c.err, slots.len()));
                slots.push(Some(c));
            }
        }
    };
    let nb = model.grid.count;
    let mut binned = vec![vec![0.0; nb]; model.channels];
    let mut bin_error = vec![vec![0.0; nb]; model.channels];
    for iv in slots.iter().flatten().chain(&done) {
        for &(idx, v, e) in &iv.entries {
            let (c, b) = (idx as usize / nb, idx as usize % nb);
            binned[c][b] += v;
            bin_error[c][b] += e;
        }
    }
    let error = bin_error.iter().flatten().sum();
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
    Ok(NestedLayer {
        channels,
        binned,
        bin_error,
        error,
        stop,
        pieces: pieces.len(),
        subdivisions,
        evaluations,
        omitted,
    })
}
