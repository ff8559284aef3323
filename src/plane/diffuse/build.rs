//! The single-bounce terms of a scene: for every point or cone emitter and its chains of
//! mirror images (virtual sources), every Lambertian segment, every observer channel and its
//! chains of mirror images (virtual observers), the visible pieces of the segment with exact
//! rational cuts, as [`SingleBounce`] terms.

use super::images::{chains, ImageChain, Wedge};
use super::single::{Meter, Piece, SingleBounce};
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::{contact, dot_sign, line_intersection, Contact, Point};
use crate::plane::material::{Coefficients, Material};
use crate::plane::observer::{ccw_angle_cmp, Definition, Observer};
use crate::plane::scene::Scene;
use crate::response::Continuous;
use crate::scalar::{exact_to_f64, Exact};
use num_traits::{One, Zero};
use std::cmp::Ordering;

/// Why the diffuse terms of a scene cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum DiffuseError {
    /// A configuration the single-bounce solver does not handle (yet).
    #[error("{what}: {why}")]
    Unsupported {
        /// The element involved.
        what: String,
        /// Why.
        why: String,
    },
}

/// One channel's single-bounce terms, and what the solver left out.
#[derive(Debug, Clone, Default)]
pub struct SingleBounceSet {
    /// Per TPRF channel (observer by observer, pixel by pixel, as in
    /// [`crate::plane::PlaneRender`]), its continuous terms: the diffuse bounce seen
    /// directly (bounce count 1) and by way of specular events before and after it (bounce
    /// count 1 + the reflections + the sheets crossed).
    pub channels: Vec<Vec<Continuous>>,
    /// Light the solver does not compute, in words (e.g. collimated emitters on diffuse
    /// segments). Renders report it in their stop information
    /// ([`Stop::omitted`](crate::transport::Stop::omitted)).
    pub omitted: Vec<String>,
}

/// The default limit on the specular reflections around one diffuse bounce (before and after
/// it together), used when the bounce budget does not set a smaller one.
pub const DEFAULT_MAX_REFLECTIONS: usize = 3;

/// What [`single_bounce_chains`] computes.
///
/// # Example
/// ```
/// use tprf::plane::diffuse::ChainOptions;
/// let o = ChainOptions::new(Some(20.0), Some(3));
/// assert_eq!(o.max_reflections, tprf::plane::diffuse::DEFAULT_MAX_REFLECTIONS);
/// assert_eq!(o.effective_reflections(), 2);
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ChainOptions {
    /// Light of path length above this is left out (`None`: all).
    pub horizon: Option<f64>,
    /// The bounce limit of the render: a term's bounce count (1 + reflections + sheets
    /// crossed) is at most this (`None`: no limit but `max_reflections`).
    pub max_bounces: Option<u32>,
    /// The most specular reflections around one diffuse bounce (before and after it
    /// together); chains with more are listed in [`SingleBounceSet::omitted`].
    pub max_reflections: usize,
}

impl ChainOptions {
    /// Options with a horizon and a bounce limit, and [`DEFAULT_MAX_REFLECTIONS`].
    pub fn new(horizon: Option<f64>, max_bounces: Option<u32>) -> Self {
        Self {
            horizon,
            max_bounces,
            max_reflections: DEFAULT_MAX_REFLECTIONS,
        }
    }

    /// The reflection limit the bounce budget and `max_reflections` leave.
    pub fn effective_reflections(&self) -> usize {
        match self.max_bounces {
            Some(m) => (m.saturating_sub(1) as usize).min(self.max_reflections),
            None => self.max_reflections,
        }
    }

    /// Whether the limit on reflections is `max_reflections` rather than the bounce budget
    /// (then chains beyond it are reported as omitted).
    fn capped(&self) -> bool {
        self.max_bounces
            .is_none_or(|m| (m.saturating_sub(1) as usize) > self.max_reflections)
    }
}

/// A point emitter's apex, intensity per radian and window (`None`: every direction).
pub(super) type PointSource = (Point, f64, Option<(Point, Point)>);

/// The emitter's apex, intensity per radian and window (`None`: every direction).
pub(super) fn point_source(shape: &EmitterShape, energy: f64) -> Option<PointSource> {
    match shape {
        EmitterShape::Point { position } => Some((
            position.clone(),
            energy / (2.0 * std::f64::consts::PI),
            None,
        )),
        EmitterShape::Cone { position, from, to } => {
            let (ax, ay) = from.to_f64();
            let (bx, by) = to.to_f64();
            let mut angle = (ax * by - ay * bx).atan2(ax * bx + ay * by);
            if angle <= 0.0 {
                angle += 2.0 * std::f64::consts::PI;
            }
            Some((
                position.clone(),
                energy / angle,
                Some((from.clone(), to.clone())),
            ))
        }
        EmitterShape::Collimated { .. } => None,
    }
}

/// Whether a virtual segment separates media of different properties (then a straight leg
/// can join points in unlike media, which the single bounce does not support). Otherwise
/// every straight path between unlike media crosses a segment that occludes it (a
/// dielectric boundary: its refraction is [`super::refracted`]'s).
fn unlike_virtual(scene: &Scene) -> bool {
    let media = scene.media();
    scene.segments().iter().any(|s| {
        matches!(s.material, Material::Virtual)
            && media[s.front_medium].properties != media[s.back_medium].properties
    })
}

/// The parameters s ∈ (0, 1) of the segment p + s·u where the line through `c` with
/// direction `v` meets it.
pub(super) fn cut(p: &Point, u: &Point, c: &Point, v: &Point, out: &mut Vec<Exact>) {
    if v.is_zero() {
        return;
    }
    if let Some(s) = line_intersection(p, u, c, v) {
        if s > Exact::zero() && s < Exact::one() {
            out.push(s);
        }
    }
}

/// Whether the segment is a thin sheet that passes light from the side of `from` straight
/// through, with the same medium on both sides: its transmittance then.
fn sheet_transmittance(scene: &Scene, i: usize, from: &Point) -> Option<f64> {
    let s = &scene.segments()[i];
    if !matches!(s.material, Material::Thin { .. }) {
        return None;
    }
    let media = scene.media();
    if media[s.front_medium].properties != media[s.back_medium].properties {
        return None;
    }
    let side = s.side(from);
    if side == Ordering::Equal {
        return None;
    }
    let t = s
        .material
        .coefficients(side == Ordering::Greater)?
        .transmittance;
    (!t.is_zero()).then(|| exact_to_f64(&t))
}

/// The light that crosses the open path from `from` to `to`: `None` when an occluder (every
/// non-virtual segment but those in `skip`) blocks it, else the product of the thin sheets'
/// transmittances it passes and how many it passes (exact decisions).
pub(super) fn transmission(
    scene: &Scene,
    skip: &[usize],
    from: &Point,
    to: &Point,
) -> Option<(f64, u32)> {
    let (mut t, mut n) = (1.0, 0u32);
    for (i, s) in scene.segments().iter().enumerate() {
        if skip.contains(&i) || matches!(s.material, Material::Virtual) {
            continue;
        }
        match contact(from, to, &s.a, &s.b) {
            Contact::Disjoint => {}
            Contact::Proper(_) => {
                t *= sheet_transmittance(scene, i, from)?;
                n += 1;
            }
            _ => return None,
        }
    }
    Some((t, n))
}

/// The transmission along a whole unwound path `[x, on mirror, …, apex]` of `chain` from a
/// point of the diffuse segment `j`; the light runs from the apex to x (`to_x`, a source's
/// chain) or from x to the apex (an observer's).
fn path_transmission(
    scene: &Scene,
    chain: &ImageChain,
    j: usize,
    vertices: &[Point],
    to_x: bool,
) -> Option<(f64, u32)> {
    let k = chain.depth();
    let (mut t, mut n) = (1.0, 0);
    for (v, w) in vertices.windows(2).enumerate() {
        // Vertex v lies on segment j (v = 0) or on mirrors[k − v]; vertex v + 1 on
        // mirrors[k − v − 1] (or it is the apex).
        let mut skip = Vec::with_capacity(2);
        skip.push(if v == 0 { j } else { chain.mirrors[k - v] });
        if v < k {
            skip.push(chain.mirrors[k - v - 1]);
        }
        let (from, to) = if to_x { (&w[1], &w[0]) } else { (&w[0], &w[1]) };
        let (a, b) = transmission(scene, &skip, from, to)?;
        t *= a;
        n += b;
    }
    Some((t, n))
}

/// The cuts on segment `j` (p + s·u) that one chain makes: the lines from its last image
/// through the unfolded images of every segment end, and of every point where a segment's
/// line meets a leg's end line (a mirror of the chain, or segment `j`), leg by leg; and the
/// unfolded `directions` leaving the apex.
pub(super) fn chain_cuts(
    scene: &Scene,
    chain: &ImageChain,
    j: usize,
    directions: &[&Point],
    out: &mut Vec<Exact>,
) {
    let seg = &scene.segments()[j];
    let (p, u) = (&seg.a, &seg.dir);
    let image = chain.image();
    let solid: Vec<usize> = (0..scene.segments().len())
        .filter(|&i| !matches!(scene.segments()[i].material, Material::Virtual))
        .collect();
    let k = chain.depth();
    for leg in 0..=k {
        let mut points: Vec<Point> = Vec::new();
        let mut lines: Vec<usize> = Vec::new();
        if leg > 0 {
            lines.push(chain.mirrors[leg - 1]);
        }
        lines.push(if leg < k { chain.mirrors[leg] } else { j });
        for &i in &solid {
            let s = &scene.segments()[i];
            points.push(s.a.clone());
            points.push(s.b.clone());
            for &l in &lines {
                if l == i {
                    continue;
                }
                let ls = &scene.segments()[l];
                if let Some(q) = line_intersection(&s.a, &s.dir, &ls.a, &ls.dir) {
                    if q >= Exact::zero() && q <= Exact::one() {
                        points.push(Point::lerp(&s.a, &s.b, &q));
                    }
                }
            }
        }
        for q in &points {
            let f = chain.to_final(scene, leg, q);
            cut(p, u, image, &(&f - image), out);
        }
    }
    for d in directions {
        cut(p, u, image, &chain.direction_to_final(scene, d), out);
    }
}

/// A source as the diffuse segment sees it: a chain of the emitter's images.
struct Source<'a> {
    emitter: usize,
    chain: ImageChain,
    intensity: f64,
    window: &'a Option<(Point, Point)>,
}

/// The cuts an observer's chain makes on a segment, by (viewer, chain, segment): they do not
/// depend on the source, so each is computed once.
type ViewCuts = std::collections::HashMap<(usize, usize, usize), Vec<Exact>>;

/// One observer's chains of images.
struct Viewer {
    index: usize,
    first_channel: usize,
    chains: Vec<ImageChain>,
}

/// The terms of one source chain, one Lambertian segment `j` and every observer chain.
fn source_terms(
    scene: &Scene,
    src: &Source,
    j: usize,
    viewers: &[Viewer],
    opts: &ChainOptions,
    view_cuts: &mut ViewCuts,
    set: &mut SingleBounceSet,
) -> Result<(), DiffuseError> {
    if !src.chain.may_reach(scene, j) {
        return Ok(());
    }
    let seg = &scene.segments()[j];
    let a_img = src.chain.image();
    let sa = seg.side(a_img);
    if sa == Ordering::Equal {
        return Ok(());
    }
    let a_front = sa == Ordering::Greater;
    let a_medium = if a_front {
        seg.front_medium
    } else {
        seg.back_medium
    };
    let ei = src.emitter;
    let emitter_medium = scene.emitter_media()[ei];
    if scene.media()[a_medium].properties != scene.media()[emitter_medium].properties {
        if src.chain.depth() > 0 || !unlike_virtual(scene) {
            // Light by way of a mirror into another medium is blocked by the boundary
            // between (every non-virtual segment but a thin sheet in one medium occludes),
            // unless a virtual segment separates unlike media, which the check on the
            // direct path reports.
            return Ok(());
        }
        return Err(DiffuseError::Unsupported {
            what: format!("emitters[{ei}] and segments[{j}]"),
            why: "the emitter and the segment's side are in media of different properties; a diffuse leg across a virtual segment between unlike media is not supported".into(),
        });
    }
    let coeff = seg
        .material
        .diffuse(a_front)
        .cloned()
        .unwrap_or_else(|| Coefficients::new(Exact::zero(), Exact::zero()));
    let (p, u) = (&seg.a, &seg.dir);
    let mut source_cuts = vec![Exact::zero(), Exact::one()];
    let window_dirs: Vec<&Point> = src.window.iter().flat_map(|(f, t)| [f, t]).collect();
    chain_cuts(scene, &src.chain, j, &window_dirs, &mut source_cuts);
    let limit = opts.effective_reflections();
    for (vi, viewer) in viewers.iter().enumerate() {
        let k = viewer.index;
        let o = &scene.observers()[k];
        let b = o.position();
        for (ci, view) in viewer.chains.iter().enumerate() {
            if src.chain.depth() + view.depth() > limit || !view.may_reach(scene, j) {
                continue;
            }
            let b_img = view.image();
            let sb = seg.side(b_img);
            if sb == Ordering::Equal {
                continue;
            }
            let k_coef = if sb == sa {
                &coeff.reflectance
            } else {
                &coeff.transmittance
            };
            if k_coef.is_zero() {
                continue;
            }
            let b_medium = if sb == Ordering::Greater {
                seg.front_medium
            } else {
                seg.back_medium
            };
            if scene.media()[b_medium].properties
                != scene.media()[scene.observer_media()[k]].properties
            {
                if view.depth() > 0 || !unlike_virtual(scene) {
                    continue;
                }
                return Err(DiffuseError::Unsupported {
                    what: format!("observers[{k}] and segments[{j}]"),
                    why: "the observer and the segment's side are in media of different properties"
                        .into(),
                });
            }
            // The observer's windows, as directions leaving it.
            let mut dirs: Vec<Point> = Vec::new();
            let meter_normal = match o {
                Observer::Point(po) => {
                    for sec in &po.sectors {
                        dirs.push(sec.from.clone());
                        dirs.push(sec.to.clone());
                    }
                    if let Some(n) = &po.normal {
                        dirs.push(n.perp());
                    }
                    po.normal.clone()
                }
                Observer::Camera(c) => {
                    for edge in 0..=c.pixels {
                        dirs.push(c.edge_direction(edge));
                    }
                    dirs.push(c.look.perp());
                    Some(c.look.clone())
                }
            };
            let mut cuts = source_cuts.clone();
            cuts.extend_from_slice(view_cuts.entry((vi, ci, j)).or_insert_with(|| {
                let mut c = Vec::new();
                chain_cuts(scene, view, j, &dirs.iter().collect::<Vec<_>>(), &mut c);
                c.sort();
                c.dedup();
                c
            }));
            // The meter's normal in the unfolded frame of the observer's chain.
            let normal = meter_normal.map(|n| {
                let (x, y) = view.direction_to_final(scene, &n).to_f64();
                [x, y]
            });
            let meter = match o {
                Observer::Point(po) => match (po.definition, normal) {
                    (Definition::Cosine, Some(normal)) => Meter::Cosine { normal },
                    (Definition::TwoSided, Some(normal)) => Meter::TwoSided { normal },
                    _ => Meter::Fluence,
                },
                Observer::Camera(_) => Meter::Cosine {
                    normal: normal.unwrap_or([1.0, 0.0]),
                },
            };
            cuts.sort();
            cuts.dedup();
            // Classify each sub-interval at its exact midpoint: per channel and bounce
            // count, the pieces.
            let mut pieces: Vec<((usize, u32), Vec<Piece>)> = Vec::new();
            for w in cuts.windows(2) {
                let m = (&w[0] + &w[1]) / Exact::from_integer(2.into());
                let x = p + &u.scaled(&m);
                // The real paths to the apexes, and the sheets they cross.
                let Some(sv) = src.chain.unwind(scene, &x) else {
                    continue;
                };
                let Some(ov) = view.unwind(scene, &x) else {
                    continue;
                };
                let Some((ts, ns)) = path_transmission(scene, &src.chain, j, &sv, true) else {
                    continue;
                };
                let Some((to, no)) = path_transmission(scene, view, j, &ov, false) else {
                    continue;
                };
                let leaves = &sv[sv.len() - 2] - src.chain.apex();
                if let Some((from, to)) = src.window {
                    if ccw_angle_cmp(from, &leaves, to) != Ordering::Less {
                        continue;
                    }
                }
                // Where the light comes from, at the observer.
                let omega = &ov[ov.len() - 2] - b;
                let (channel, factor) = match o {
                    Observer::Point(po) => {
                        if po.definition == Definition::Cosine {
                            if let Some(n) = &po.normal {
                                if dot_sign(n, &omega) != Ordering::Greater {
                                    continue;
                                }
                            }
                        }
                        (0, exact_to_f64(&po.sensitivity(&omega)))
                    }
                    Observer::Camera(c) => match c.pixel_of(&omega) {
                        Some(px) => (px, 1.0),
                        None => continue,
                    },
                };
                let factor = factor * ts * to;
                if factor == 0.0 {
                    continue;
                }
                let bounces = 1 + (src.chain.depth() + view.depth()) as u32 + ns + no;
                if opts.max_bounces.is_some_and(|mb| bounces > mb) {
                    continue;
                }
                let (s0, s1) = (exact_to_f64(&w[0]), exact_to_f64(&w[1]));
                let key = (channel, bounces);
                let list = match pieces.iter().position(|(q, _)| *q == key) {
                    Some(i) => &mut pieces[i].1,
                    None => {
                        pieces.push((key, Vec::new()));
                        &mut pieces.last_mut().expect("just pushed").1
                    }
                };
                match list.last_mut() {
                    Some(last) if last.s1 == s0 && last.factor == factor => last.s1 = s1,
                    _ => list.push(Piece { s0, s1, factor }),
                }
            }
            let f2 = |q: &Point| {
                let (x, y) = q.to_f64();
                [x, y]
            };
            let pa = &scene.media()[a_medium].properties;
            let pb = &scene.media()[b_medium].properties;
            for ((ch, bounces), pcs) in pieces {
                let term = SingleBounce::new(
                    f2(a_img),
                    f2(b_img),
                    f2(&seg.a),
                    f2(&seg.b),
                    src.intensity,
                    exact_to_f64(k_coef) * src.chain.reflectance * view.reflectance,
                    meter,
                    pcs,
                )
                .with_media(
                    [exact_to_f64(&pa.index), exact_to_f64(&pb.index)],
                    [exact_to_f64(&pa.absorption), exact_to_f64(&pb.absorption)],
                    opts.horizon,
                );
                let mut fresnel = src.chain.fresnel(scene, 0);
                fresnel.extend(view.fresnel(scene, 1));
                let term = if fresnel.is_empty() {
                    term
                } else {
                    term.with_fresnel(fresnel)
                };
                set.channels[viewer.first_channel + ch].push(Continuous::new(Some(bounces), term));
            }
        }
    }
    Ok(())
}

/// The single-bounce diffuse terms of every observer channel of `scene`, with light of path
/// length above `horizon` left out and at most [`DEFAULT_MAX_REFLECTIONS`] specular
/// reflections around the bounce: [`single_bounce_chains`] with
/// [`ChainOptions::new`]`(horizon, None)`.
pub fn single_bounce_terms(
    scene: &Scene,
    horizon: Option<f64>,
) -> Result<SingleBounceSet, DiffuseError> {
    single_bounce_chains(scene, &ChainOptions::new(horizon, None))
}

/// The single-bounce diffuse terms of every observer channel of `scene` (module docs of
/// [`super`]): each Lambertian segment lit directly or by way of chains of specular
/// reflections (mirrors, thin sheets' reflections: the emitter's images, virtual sources)
/// and seen directly or by way of such chains (the observer's images, virtual observers),
/// through thin sheets' transmissions on every leg; at most `opts.max_reflections`
/// reflections around one bounce, and bounce counts within `opts.max_bounces`.
///
/// Errors: a leg through media of different properties without a segment that occludes it
/// (a virtual segment between unlike media).
pub fn single_bounce_chains(
    scene: &Scene,
    opts: &ChainOptions,
) -> Result<SingleBounceSet, DiffuseError> {
    let mut set = SingleBounceSet::default();
    let channels: usize = scene.observers().iter().map(|o| o.channels()).sum();
    set.channels = vec![Vec::new(); channels];
    let diffuse: Vec<usize> = (0..scene.segments().len())
        .filter(|&j| scene.segments()[j].material.is_diffuse())
        .collect();
    if diffuse.is_empty() || opts.max_bounces == Some(0) {
        return Ok(set);
    }
    let limit = opts.effective_reflections();
    let mut truncated = false;
    // The observers' chains (their windows are not used to prune: conservative).
    let mut viewers = Vec::new();
    let mut slot = 0usize;
    for (k, o) in scene.observers().iter().enumerate() {
        let mut list = vec![ImageChain::direct(o.position(), Wedge::full())];
        list.extend(chains(
            scene,
            o.position(),
            Wedge::full(),
            limit,
            &mut truncated,
        ));
        viewers.push(Viewer {
            index: k,
            first_channel: slot,
            chains: list,
        });
        slot += o.channels();
    }
    let mut view_cuts = ViewCuts::new();
    let max_view = viewers
        .iter()
        .flat_map(|v| v.chains.iter().map(|c| c.depth()))
        .max()
        .unwrap_or(0);
    for (ei, e) in scene.emitters().iter().enumerate() {
        let Some((apex, intensity, window)) = point_source(&e.shape, exact_to_f64(&e.energy))
        else {
            set.omitted.push(format!(
                "emitters[{ei}] ({}): a collimated emitter's diffuse bounces are not computed",
                e.name
            ));
            continue;
        };
        let wedge = match &window {
            None => Wedge::full(),
            Some((f, t)) => Wedge::between(f.to_f64(), t.to_f64()),
        };
        let mut sources = vec![ImageChain::direct(&apex, wedge)];
        sources.extend(chains(scene, &apex, wedge, limit, &mut truncated));
        for chain in sources {
            // Pairs beyond the limit exist: some reflections are not computed.
            if chain.depth() + max_view > limit {
                truncated = true;
            }
            let src = Source {
                emitter: ei,
                chain,
                intensity,
                window: &window,
            };
            for &j in &diffuse {
                source_terms(scene, &src, j, &viewers, opts, &mut view_cuts, &mut set)?;
            }
        }
    }
    if truncated && opts.capped() {
        set.omitted.push(format!(
            "chains with more than {} specular reflections around one diffuse bounce are not computed",
            opts.max_reflections
        ));
    }
    super::refracted::refracted_terms(scene, opts, &mut set);
    // Refraction is computed once per leg, with the other leg straight; a Fresnel
    // reflection is an image chain's step. What remains needs two dielectric or specular
    // events on one leg, or a refraction and a reflection around one bounce: possible
    // only with two dielectric segments, or one and another reflector.
    let dielectrics = scene
        .segments()
        .iter()
        .filter(|s| matches!(s.material, Material::Dielectric))
        .count();
    let reflectors = scene
        .segments()
        .iter()
        .filter(|s| matches!(s.material, Material::Mirror { .. } | Material::Thin { .. }))
        .count();
    if dielectrics > 1 || (dielectrics == 1 && reflectors > 0) {
        set.omitted.push("diffuse bounces with two or more dielectric refractions on one leg (through a slab), or with a refraction and a specular reflection around the same bounce, are not computed (such legs are treated as blocked)".into());
    }
    if scene.segments().iter().any(|s| {
        matches!(s.material, Material::Thin { .. })
            && s.material.passes_straight()
            && scene.media()[s.front_medium].properties != scene.media()[s.back_medium].properties
    }) {
        set.omitted.push("legs of a diffuse bounce through a thin sheet between media of different absorption are not computed (treated as blocked)".into());
    }
    Ok(set)
}
