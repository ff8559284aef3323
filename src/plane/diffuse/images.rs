//! Chains of specular reflections on one leg of a diffuse bounce, by the image method: the
//! emitter's images (virtual sources) and the observer's images (virtual observers), with the
//! windows composed along the chain (module docs of [`super`]).
//!
//! A chain starts at an apex (the emitter, or the observer for the leg after the bounce) and
//! reflects in the mirrors `mirrors[0], mirrors[1], …` in the order met from the apex:
//! `images[0]` is the apex and `images[i]` the image of `images[i − 1]` in `mirrors[i − 1]`.
//! The real path from a point x of the diffuse segment to the apex is straight in the
//! unfolded frame of the last image; [`ImageChain::unwind`] finds its vertices on the mirrors
//! exactly (or that it has none), and [`ImageChain::to_final`] maps a point of any leg's real
//! frame into the unfolded one, which is how the chain's exact cuts are found.

use super::single::FresnelReflection;
use crate::plane::geometry::{line_intersection, reflect_point, reflect_vector, Point};
use crate::plane::material::Material;
use crate::plane::scene::Scene;
use crate::scalar::{exact_to_f64, Exact};
use num_traits::{One, Zero};
use std::cmp::Ordering;
use std::f64::consts::PI;

/// A chain of reflections from an apex (module docs).
#[derive(Debug, Clone)]
pub(super) struct ImageChain {
    /// The reflectors, in the order met from the apex.
    pub mirrors: Vec<usize>,
    /// `images[0]` is the apex, `images[i]` its image after `i` reflections.
    pub images: Vec<Point>,
    /// The product of the reflectances (each on the side the light meets).
    pub reflectance: f64,
    /// A superset of the directions from the last image in which real light leaves the
    /// last mirror (conservative, for pruning only).
    window: Wedge,
}

impl ImageChain {
    /// The chain of no reflection.
    pub fn direct(apex: &Point, window: Wedge) -> Self {
        Self {
            mirrors: Vec::new(),
            images: vec![apex.clone()],
            reflectance: 1.0,
            window,
        }
    }

    /// Whether real light of the chain may reach some of the segment `j` (a conservative
    /// test: `false` only when none can): the segment is partly inside the window and, after
    /// a reflection, partly on the real side of the last mirror.
    pub fn may_reach(&self, scene: &Scene, j: usize) -> bool {
        let s = &scene.segments()[j];
        if let Some(&last) = self.mirrors.last() {
            let ms = &scene.segments()[last];
            let real = ms.side(&self.images[self.images.len() - 2]);
            if ms.side(&s.a) != real && ms.side(&s.b) != real {
                return false;
            }
        }
        match Wedge::through(self.image().to_f64(), s.a.to_f64(), s.b.to_f64()) {
            Some(w) => self.window.meet(w).is_some(),
            // The image is on the segment's line: the segment is seen edge-on.
            None => true,
        }
    }

    /// The number of reflections.
    pub fn depth(&self) -> usize {
        self.mirrors.len()
    }

    /// The apex.
    pub fn apex(&self) -> &Point {
        &self.images[0]
    }

    /// The last image: the virtual source (or observer) as the diffuse segment sees it.
    pub fn image(&self) -> &Point {
        &self.images[self.images.len() - 1]
    }

    /// Maps a point of leg `leg`'s real frame (leg 0 leaves the apex, leg i leaves
    /// `mirrors[i − 1]`, the last leg ends on the diffuse segment) into the unfolded frame of
    /// the last leg: reflections in `mirrors[leg..]`, in order.
    pub fn to_final(&self, scene: &Scene, leg: usize, p: &Point) -> Point {
        let mut q = p.clone();
        for &m in &self.mirrors[leg..] {
            let s = &scene.segments()[m];
            q = reflect_point(&q, &s.a, &s.dir);
        }
        q
    }

    /// The dielectric reflections of the chain, as factors of the leg `leg` of a term
    /// (0: the source's, 1: the observer's): each boundary's normal mapped into the unfolded
    /// frame (reflections in the later mirrors) and the indices on the light's side and the
    /// other. The light meets `mirrors[i]` from the side of `images[i]`.
    pub fn fresnel(&self, scene: &Scene, leg: usize) -> Vec<FresnelReflection> {
        let mut out = Vec::new();
        for (i, &m) in self.mirrors.iter().enumerate() {
            let ms = &scene.segments()[m];
            if !matches!(ms.material, Material::Dielectric) {
                continue;
            }
            let mut n = ms.dir.perp();
            for &later in &self.mirrors[i + 1..] {
                n = reflect_vector(&n, &scene.segments()[later].dir);
            }
            let media = scene.media();
            let (near, far) = if ms.side(&self.images[i]) == Ordering::Greater {
                (ms.front_medium, ms.back_medium)
            } else {
                (ms.back_medium, ms.front_medium)
            };
            let (nx, ny) = n.to_f64();
            out.push(FresnelReflection {
                leg,
                normal: [nx, ny],
                n1: exact_to_f64(&media[near].properties.index),
                n2: exact_to_f64(&media[far].properties.index),
            });
        }
        out
    }

    /// Maps a direction leaving the apex into the unfolded frame.
    pub fn direction_to_final(&self, scene: &Scene, d: &Point) -> Point {
        let a = self.apex();
        &self.to_final(scene, 0, &(a + d)) - self.image()
    }

    /// The real path from `x` back to the apex through the mirrors: its vertices
    /// `[x, on mirrors[k − 1], …, on mirrors[0], apex]`, or `None` when the straight line
    /// from `x` to an image misses the mirror's interior (the chain is not a real path at
    /// `x`). Exact.
    pub fn unwind(&self, scene: &Scene, x: &Point) -> Option<Vec<Point>> {
        let mut out = vec![x.clone()];
        let mut cur = x.clone();
        for i in (1..self.images.len()).rev() {
            let target = &self.images[i];
            let ms = &scene.segments()[self.mirrors[i - 1]];
            let d = target - &cur;
            let t = line_intersection(&cur, &d, &ms.a, &ms.dir)?;
            let q = line_intersection(&ms.a, &ms.dir, &cur, &d)?;
            if !(t > Exact::zero() && t < Exact::one() && q > Exact::zero() && q < Exact::one()) {
                return None;
            }
            cur = Point::lerp(&ms.a, &ms.b, &q);
            out.push(cur.clone());
        }
        out.push(self.apex().clone());
        Some(out)
    }
}

/// An angular window seen from a point: the directions counter-clockwise from `lo` by up to
/// `span` radians (`span` ≥ 2π: every direction). Used only to prune chains that cannot be
/// real, so it is widened by a small margin and never decides a result.
#[derive(Debug, Clone, Copy)]
pub(super) struct Wedge {
    lo: f64,
    span: f64,
}

const MARGIN: f64 = 1e-9;

impl Wedge {
    /// Every direction.
    pub fn full() -> Self {
        Self {
            lo: 0.0,
            span: 4.0 * PI,
        }
    }

    /// The directions from `from` to `to` counter-clockwise (an emitter's cone).
    pub fn between(from: (f64, f64), to: (f64, f64)) -> Self {
        let lo = from.1.atan2(from.0);
        let mut span = to.1.atan2(to.0) - lo;
        while span <= 0.0 {
            span += 2.0 * PI;
        }
        Self {
            lo: lo - MARGIN,
            span: span + 2.0 * MARGIN,
        }
    }

    /// The directions from `o` through the segment `a`–`b` (`None` when `o` is on its line).
    fn through(o: (f64, f64), a: (f64, f64), b: (f64, f64)) -> Option<Self> {
        let (ta, tb) = ((a.1 - o.1).atan2(a.0 - o.0), (b.1 - o.1).atan2(b.0 - o.0));
        let mut span = tb - ta;
        while span < 0.0 {
            span += 2.0 * PI;
        }
        while span >= 2.0 * PI {
            span -= 2.0 * PI;
        }
        let (lo, span) = if span > PI {
            (tb, 2.0 * PI - span)
        } else {
            (ta, span)
        };
        (span > 0.0 && span < PI).then_some(Self {
            lo: lo - MARGIN,
            span: span + 2.0 * MARGIN,
        })
    }

    /// A superset of the intersection (`None` when they are disjoint).
    fn meet(self, other: Self) -> Option<Self> {
        if self.span >= PI {
            return Some(other);
        }
        if other.span >= PI {
            return Some(self);
        }
        // Both under a half turn: the intersection is one arc or empty.
        let mut d = other.lo - self.lo;
        while d > PI {
            d -= 2.0 * PI;
        }
        while d <= -PI {
            d += 2.0 * PI;
        }
        let (lo, hi) = (d.max(0.0), (d + other.span).min(self.span));
        (hi >= lo).then_some(Self {
            lo: self.lo + lo,
            span: hi - lo,
        })
    }

    /// Its mirror image in a line of direction angle `alpha`.
    fn reflected(self, alpha: f64) -> Self {
        Self {
            lo: 2.0 * alpha - (self.lo + self.span),
            span: self.span,
        }
    }
}

/// Whether a segment reflects specularly (a mirror, a thin sheet's reflection, or a
/// dielectric boundary's Fresnel reflection).
pub(super) fn is_reflector(m: &Material) -> bool {
    matches!(
        m,
        Material::Mirror { .. } | Material::Thin { .. } | Material::Dielectric
    )
}

/// The constant reflectance of reflector `m` for light from its front (`front`), or, for a
/// dielectric boundary, 1 (its Fresnel reflectance varies along the leg: a factor of g, see
/// [`ImageChain::fresnel`]) unless both sides have the same index (nothing is reflected).
fn reflector_reflectance(scene: &Scene, m: usize, front: bool) -> Option<f64> {
    let ms = &scene.segments()[m];
    if matches!(ms.material, Material::Dielectric) {
        let media = scene.media();
        let same =
            media[ms.front_medium].properties.index == media[ms.back_medium].properties.index;
        return (!same).then_some(1.0);
    }
    let c = ms.material.coefficients(front)?;
    (!c.reflectance.is_zero()).then(|| exact_to_f64(&c.reflectance))
}

/// Every chain of 1 to `max_depth` reflections from `apex` whose light can be real by the
/// (conservative) window test: each image strictly on a reflecting side of the next mirror,
/// no mirror twice in a row, each mirror partly inside the window composed so far, and
/// partly beyond the previous mirror. `truncated` is set when a chain at `max_depth` could
/// go on (some reflection is then not computed).
pub(super) fn chains(
    scene: &Scene,
    apex: &Point,
    window: Wedge,
    max_depth: usize,
    truncated: &mut bool,
) -> Vec<ImageChain> {
    let mut out = Vec::new();
    let start = ImageChain::direct(apex, window);
    grow(scene, &start, max_depth, truncated, &mut out);
    out
}

fn grow(
    scene: &Scene,
    chain: &ImageChain,
    max_depth: usize,
    truncated: &mut bool,
    out: &mut Vec<ImageChain>,
) {
    let image = chain.image();
    let o = image.to_f64();
    for (m, ms) in scene.segments().iter().enumerate() {
        if !is_reflector(&ms.material) || chain.mirrors.last() == Some(&m) {
            continue;
        }
        let side = ms.side(image);
        if side == Ordering::Equal {
            continue;
        }
        let Some(refl) = reflector_reflectance(scene, m, side == Ordering::Greater) else {
            continue;
        };
        // Beyond the previous mirror: some of m on the real side of its line.
        if let Some(&prev) = chain.mirrors.last() {
            let ps = &scene.segments()[prev];
            let real = ps.side(&chain.images[chain.images.len() - 2]);
            if ps.side(&ms.a) != real && ps.side(&ms.b) != real {
                continue;
            }
        }
        let Some(through) = Wedge::through(o, ms.a.to_f64(), ms.b.to_f64()) else {
            continue;
        };
        let Some(seen) = chain.window.meet(through) else {
            continue;
        };
        if chain.depth() == max_depth {
            *truncated = true;
            return;
        }
        let (dx, dy) = ms.dir.to_f64();
        let w = seen.reflected(dy.atan2(dx));
        let next = ImageChain {
            mirrors: chain.mirrors.iter().copied().chain([m]).collect(),
            images: chain
                .images
                .iter()
                .cloned()
                .chain([reflect_point(image, &ms.a, &ms.dir)])
                .collect(),
            reflectance: chain.reflectance * refl,
            window: w,
        };
        grow(scene, &next, max_depth, truncated, out);
        out.push(next);
    }
}
