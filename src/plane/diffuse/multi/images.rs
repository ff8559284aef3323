//! Specular segments, collimated beams and a uniform absorbing medium in the panel model
//! ([`super::model`]), by the image method.
//!
//! - **A mirror is not a node.** Light leaving a point x of a panel, reflected by mirrors
//!   m₁, …, m_d (in the order met) and arriving at y, travels the straight line from x's
//!   image x_d (x reflected in m₁, then in m₂, …) to y in the unfolded frame: the transfer
//!   through the chain is the transfer from the image, restricted to the rays through the
//!   mirrors (the windows), times ΠR (each R on the side met). The unfolded length is the
//!   real length, so delays and the panel's cos θx dθ rule carry over unchanged (the image
//!   normal is x's normal reflected the same way).
//! - **Where the light goes is exact along the target** for each source point: the target
//!   is cut at the lines from the image through every segment end mapped into the unfolded
//!   frame of each leg (the windows' edges and the occluders' shadows on every leg), at the
//!   delay-step roots and at the source's image line, and each piece is classified at its
//!   midpoint by unwinding the real path (each mirror hit strictly inside, each real leg
//!   unoccluded), so two orders of a corner reflector are never counted twice.
//! - **The first leg** from a point or cone emitter goes through the emitter's images (the
//!   cone judged on the real leaving direction); **the last leg** to an observer goes from
//!   the panel to the observer's images (sectors, horizon, camera pixels and the meter's
//!   weight judged on the real arriving direction).
//! - **Depth.** Chains of 1 to D reflections are followed (D =
//!   [`super::LayerOptions::specular_depth`]). In a transfer, the light that meets a mirror at
//!   the end of a D-reflection chain is not followed: its 1 − R is absorbed by the mirror
//!   and its R is booked in [`super::DiffuseLedger::truncated`] (counted in flight in a
//!   render's ledger), so the ledger still balances and the missing part of every later
//!   layer is at most that energy. First and last legs beyond D are listed in
//!   [`super::DiffuseLayers::omitted`].
//! - **Collimated beams** (first leg only): a beam of energy Φ from a source segment of
//!   width W across it carries Φ/W per unit width; a target piece receives Φ/W times its
//!   width across the beam, at the delay n·(distance from the source segment along the beam),
//!   cut at the beam's edges, the shadows (lines along the beam through segment ends), the
//!   delay steps; directly and through mirror chains (the image of a beam is a beam).
//! - **A uniform absorbing medium** (one medium of absorption μ): every leg keeps e^{−μd},
//!   d its length at the piece's midpoint (the pieces lie within one grid step, so d varies
//!   by at most cΔt/n over a piece); in a transfer the rest is booked as absorbed by the
//!   medium ([`super::DiffuseLedger::absorbed_medium`]) at the arrival's delay.

use super::model::{Grid, Kind, Model, Obs, Panel, Seg, Target};

type V = [f64; 2];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1]]
}
fn addv(a: V, b: V) -> V {
    [a[0] + b[0], a[1] + b[1]]
}
fn scale(a: V, k: f64) -> V {
    [a[0] * k, a[1] * k]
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
fn seg_end(s: &Seg) -> V {
    addv(s.a, s.v)
}
fn seg_at(s: &Seg, t: f64) -> V {
    addv(s.a, scale(s.v, t))
}
/// 0 on the front of `s`, 1 on the back, `None` on its line.
fn side_of(s: &Seg, p: V) -> Option<usize> {
    let c = cross(s.v, sub(p, s.a));
    if c > 0.0 {
        Some(0)
    } else if c < 0.0 {
        Some(1)
    } else {
        None
    }
}
/// A direction reflected in the line of `s`.
fn reflect_dir(d: V, s: &Seg) -> V {
    let u = scale(s.v, 1.0 / s.len);
    sub(scale(u, 2.0 * dot(d, u)), d)
}
/// A point reflected in the line of `s`.
fn reflect_point(p: V, s: &Seg) -> V {
    addv(s.a, reflect_dir(sub(p, s.a), s))
}

/// A collimated beam as the model sees it.
#[derive(Debug, Clone)]
pub(super) struct Beam {
    /// The source segment's ends.
    pub(super) a: V,
    pub(super) b: V,
    /// The unit direction of every ray.
    pub(super) d: V,
    /// Energy per unit width across the beam.
    pub(super) flux: f64,
}

impl Beam {
    /// A beam of energy `energy` from the segment `a`–`b` in direction `d`, or `None` when
    /// `d` is parallel to the segment (the scene refuses that already).
    pub(super) fn new(a: V, b: V, d: V, energy: f64) -> Option<Beam> {
        let n = norm(d);
        if n.is_nan() || n <= 0.0 {
            return None;
        }
        let d = scale(d, 1.0 / n);
        let width = cross(sub(b, a), d).abs();
        (width > 0.0).then_some(Beam {
            a,
            b,
            d,
            flux: energy / width,
        })
    }
}

/// What the model adds to the diffuse-only panels: specular segments, beams, the medium.
#[derive(Debug, Clone, Default)]
pub(super) struct Extras {
    /// The most reflections a leg follows (D).
    pub(super) depth: usize,
    /// The medium's absorption coefficient μ.
    pub(super) sigma: f64,
    /// Collimated emitters.
    pub(super) beams: Vec<Beam>,
}

/// Where a chain starts: a point (a panel's point, an emitter, an observer) or a beam.
#[derive(Debug, Clone, Copy)]
enum Origin {
    Point(V),
    Beam { a: V, b: V, d: V },
}

impl Origin {
    fn reflected(self, s: &Seg) -> Origin {
        match self {
            Origin::Point(p) => Origin::Point(reflect_point(p, s)),
            Origin::Beam { a, b, d } => Origin::Beam {
                a: reflect_point(a, s),
                b: reflect_point(b, s),
                d: reflect_dir(d, s),
            },
        }
    }
}

/// A chain of reflections: `origins[i]` is the origin after i reflections, in
/// `mirrors[0..i]`; `factor` is ΠR on the sides met.
#[derive(Debug, Clone)]
struct Chain {
    mirrors: Vec<usize>,
    origins: Vec<Origin>,
    factor: f64,
}

impl Chain {
    fn depth(&self) -> usize {
        self.mirrors.len()
    }
    fn last(&self) -> Origin {
        self.origins[self.origins.len() - 1]
    }
}

/// The reflectance of mirror segment `m` for light coming from the side of `p` (point) or
/// travelling along `d` (beam).
fn mirror_r(s: &Seg, o: Origin) -> Option<f64> {
    let Kind::Mirror { r } = s.kind else {
        return None;
    };
    let side = match o {
        Origin::Point(p) => side_of(s, p)?,
        Origin::Beam { d, .. } => {
            let c = cross(s.v, d);
            if c < 0.0 {
                0
            } else if c > 0.0 {
                1
            } else {
                return None;
            }
        }
    };
    Some(r[side])
}

impl Model {
    /// The fraction e^{−μd} a leg of length `d` keeps.
    pub(super) fn atten(&self, d: f64) -> f64 {
        if self.extra.sigma == 0.0 {
            1.0
        } else {
            (-self.extra.sigma * d).exp()
        }
    }

    /// Every chain of `1..=depth` reflections from `origin` that may carry real light, and
    /// whether some chain of `depth` reflections could go on (light not followed).
    fn chains(&self, origin: Origin, depth: usize) -> (Vec<Chain>, bool) {
        let mut out = Vec::new();
        let mut cut = false;
        let start = Chain {
            mirrors: Vec::new(),
            origins: vec![origin],
            factor: 1.0,
        };
        self.grow(&start, depth, &mut out, &mut cut);
        (out, cut)
    }

    fn grow(&self, c: &Chain, depth: usize, out: &mut Vec<Chain>, cut: &mut bool) {
        for (m, ms) in self.segs.iter().enumerate() {
            if c.mirrors.last() == Some(&m) {
                continue;
            }
            let Some(r) = mirror_r(ms, c.last()) else {
                continue;
            };
            if r <= 0.0 {
                continue;
            }
            // Some of m beyond the previous mirror (on the side the light leaves it to).
            if let Some(&prev) = c.mirrors.last() {
                let ps = &self.segs[prev];
                let real = match c.origins[c.origins.len() - 2] {
                    Origin::Point(p) => side_of(ps, p),
                    Origin::Beam { a, b, .. } => side_of(ps, scale(addv(a, b), 0.5)),
                };
                if real.is_none() || (side_of(ps, ms.a) != real && side_of(ps, seg_end(ms)) != real)
                {
                    continue;
                }
            }
            if c.depth() == depth {
                *cut = true;
                continue;
            }
            let mut next = c.clone();
            next.mirrors.push(m);
            next.origins.push(c.last().reflected(ms));
            next.factor *= r;
            self.grow(&next, depth, out, cut);
            out.push(next);
        }
    }

    /// The real path of a chain ending at `y` (on segment `target`, in the last leg's real
    /// frame): `(first vertex after the origin, last vertex before y, the origin point)`,
    /// or `None` when it is not real (a mirror missed) or occluded. `from` is the segment the
    /// origin lies on.
    fn unwind(
        &self,
        c: &Chain,
        y: V,
        target: Option<usize>,
        from: Option<usize>,
    ) -> Option<(V, V, V)> {
        let mut cur = y;
        let mut next_seg = target;
        let mut last = None;
        for i in (1..c.origins.len()).rev() {
            let m = c.mirrors[i - 1];
            let ms = &self.segs[m];
            let (e, bounded) = match c.origins[i] {
                Origin::Point(p) => (sub(p, cur), true),
                Origin::Beam { d, .. } => (scale(d, -1.0), false),
            };
            let den = cross(e, ms.v);
            if den == 0.0 {
                return None;
            }
            let t = cross(sub(ms.a, cur), ms.v) / den;
            let q = cross(sub(ms.a, cur), e) / den;
            if !(t > 0.0 && (!bounded || t < 1.0) && q > 0.0 && q < 1.0) {
                return None;
            }
            let h = seg_at(ms, q);
            if !self.visible(h, cur, [Some(m), next_seg]) {
                return None;
            }
            if last.is_none() {
                last = Some(h);
            }
            cur = h;
            next_seg = Some(m);
        }
        let o = match c.origins[0] {
            Origin::Point(p) => p,
            Origin::Beam { a, b, d } => {
                // Back along the beam to its source segment.
                let e = scale(d, -1.0);
                let v = sub(b, a);
                let den = cross(e, v);
                if den == 0.0 {
                    return None;
                }
                let t = cross(sub(a, cur), v) / den;
                let q = cross(sub(a, cur), e) / den;
                if !(t > 0.0 && (0.0..=1.0).contains(&q)) {
                    return None;
                }
                addv(a, scale(v, q))
            }
        };
        if !self.visible(o, cur, [from, next_seg]) {
            return None;
        }
        Some((cur, last.unwrap_or(o), o))
    }

    /// One leg through the chain `c` (which may be empty: a direct leg, used for beams and
    /// mirror targets) onto segment j's parameters [s0, s1], cut at the unfolded segment
    /// ends of every leg, `cuts` (segment parameters), lines from the final origin along
    /// `dirs` (final frame), the delay-step roots and, for a point origin on segment `from`,
    /// that segment's image line. Each real piece goes to `f(ya, yb, ym, step, path)` with
    /// `path` = (first vertex after the origin, last vertex before y, origin point) and
    /// the unfolded length at the midpoint.
    #[allow(clippy::too_many_arguments)]
    fn chain_leg(
        &self,
        c: &Chain,
        from: Option<usize>,
        j: usize,
        (s0, s1): (f64, f64),
        cuts_in: &[f64],
        dirs: &[V],
        grid: Grid,
        mut f: impl FnMut(V, V, V, Option<(usize, f64)>, (V, V, V), f64),
    ) {
        let seg = &self.segs[j];
        let mut cuts = vec![s0, s1];
        let push = |s: f64, cuts: &mut Vec<f64>| {
            if s > s0 && s < s1 {
                cuts.push(s);
            }
        };
        for &s in cuts_in {
            push(s, &mut cuts);
        }
        let fin = c.last();
        // The line through a final-frame point `p` that the unfolded rays follow.
        let line_through = |p: V| -> Option<f64> {
            let (o, d) = match fin {
                Origin::Point(q) => (q, sub(p, q)),
                Origin::Beam { d, .. } => (p, d),
            };
            let den = cross(seg.v, d);
            if den == 0.0 || norm(d) == 0.0 {
                return None;
            }
            Some(cross(sub(o, seg.a), d) / den)
        };
        // Every segment end, in the frame of every leg, mapped into the final frame.
        let mut pts: Vec<V> = Vec::new();
        for leg in 0..=c.depth() {
            for (k, o) in self.segs.iter().enumerate() {
                if o.kind == Kind::Pass || (k == j && leg == c.depth()) {
                    continue;
                }
                for mut e in [o.a, seg_end(o)] {
                    for &m in &c.mirrors[leg..] {
                        e = reflect_point(e, &self.segs[m]);
                    }
                    pts.push(e);
                }
            }
        }
        if let Origin::Beam { a, b, .. } = fin {
            pts.push(a);
            pts.push(b);
        }
        for p in pts {
            if let Some(s) = line_through(p) {
                push(s, &mut cuts);
            }
        }
        if let Origin::Point(q) = fin {
            for &d in dirs {
                let den = cross(seg.v, d);
                if den != 0.0 {
                    push(cross(sub(q, seg.a), d) / den, &mut cuts);
                }
            }
            if let Some(fs) = from {
                // The source segment's image line through q.
                let mut v = self.segs[fs].v;
                for &m in &c.mirrors {
                    v = reflect_dir(v, &self.segs[m]);
                }
                let den = cross(seg.v, v);
                if den != 0.0 {
                    push(cross(sub(q, seg.a), v) / den, &mut cuts);
                }
            }
        }
        // The unfolded length to a point of the segment, and the delay-step roots.
        let n = self.index;
        let length: Box<dyn Fn(V) -> f64> = match fin {
            Origin::Point(q) => Box::new(move |y: V| norm(sub(y, q))),
            Origin::Beam { a, b, d } => {
                let v = sub(b, a);
                let den = cross(d, v);
                Box::new(move |y: V| cross(sub(y, a), v) / den)
            }
        };
        let (l0, l1) = (length(seg_at(seg, s0)), length(seg_at(seg, s1)));
        match fin {
            Origin::Point(p) => {
                let d = sub(seg.a, p);
                let vv = dot(seg.v, seg.v);
                let sf = -dot(d, seg.v) / vv;
                let dmin2 = (dot(d, d) - dot(d, seg.v).powi(2) / vv).max(0.0);
                let rlo = length(seg_at(seg, sf.clamp(s0, s1)));
                let rhi = l0.max(l1);
                let e0 = ((n * rlo - grid.start) / grid.dt).ceil().max(0.0) as i64;
                let e1 = (((n * rhi - grid.start) / grid.dt).floor().max(-1.0) as i64)
                    .min(grid.n as i64);
                for e in e0..=e1 {
                    let rr = (grid.start + e as f64 * grid.dt) / n;
                    let q = rr * rr - dmin2;
                    if q <= 0.0 {
                        continue;
                    }
                    let w = (q / vv).sqrt();
                    push(sf - w, &mut cuts);
                    push(sf + w, &mut cuts);
                }
            }
            Origin::Beam { .. } => {
                // Linear in s.
                if l1 != l0 {
                    let (lo, hi) = (l0.min(l1), l0.max(l1));
                    let e0 = ((n * lo - grid.start) / grid.dt).ceil().max(0.0) as i64;
                    let e1 = (((n * hi - grid.start) / grid.dt).floor().max(-1.0) as i64)
                        .min(grid.n as i64);
                    for e in e0..=e1 {
                        let l = (grid.start + e as f64 * grid.dt) / n;
                        push(s0 + (l - l0) / (l1 - l0) * (s1 - s0), &mut cuts);
                    }
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        for w in cuts.windows(2) {
            let (sa, sb) = (w[0], w[1]);
            if sb <= sa {
                continue;
            }
            let ym = seg_at(seg, 0.5 * (sa + sb));
            let len = length(ym);
            if len.is_nan() || len <= 0.0 {
                continue;
            }
            let Some(path) = self.unwind(c, ym, Some(j), from) else {
                continue;
            };
            let t = n * len;
            let pos = ((t - grid.start) / grid.dt).max(0.0);
            let fl = pos.floor();
            let at = (fl < grid.n as f64).then_some((fl as usize, pos - fl));
            f(seg_at(seg, sa), seg_at(seg, sb), ym, at, path, len);
        }
    }
}

/// Per segment, the index of its first panel and its panel count (panels are laid out
/// segment by segment, evenly).
pub(super) fn seg_panels(panels: &[Panel], nseg: usize) -> Vec<(usize, usize)> {
    let mut out = vec![(0, 0); nseg];
    for (i, p) in panels.iter().enumerate() {
        let e = &mut out[p.seg];
        if e.1 == 0 {
            e.0 = i;
        }
        e.1 += 1;
    }
    out
}

/// The panel edges of a segment with `np` panels (interior ones).
fn edges(np: usize) -> Vec<f64> {
    (1..np).map(|i| i as f64 / np as f64).collect()
}

/// The part of a transfer from the point `x` of segment `from` (emitting side normal `ns`,
/// Gauss weight `w`) that meets mirrors: absorbed by them, carried through chains of
/// 1..=D reflections onto panels (nodes), black and boundary segments, and truncated beyond
/// D. Each arrival goes to `add(target, step, fraction)`, like the direct targets.
#[allow(clippy::too_many_arguments)]
pub(super) fn transfer_via_mirrors(
    model: &Model,
    x: V,
    from: usize,
    ns: V,
    w: f64,
    grid: Grid,
    seg_panels: &[(usize, usize)],
    add: &mut dyn FnMut(Target, Option<(usize, f64)>, f64),
) {
    if !model
        .segs
        .iter()
        .any(|s| matches!(s.kind, Kind::Mirror { .. }))
    {
        return;
    }
    let depth = model.extra.depth;
    let direct = Chain {
        mirrors: Vec::new(),
        origins: vec![Origin::Point(x)],
        factor: 1.0,
    };
    let (mut chains, _) = model.chains(Origin::Point(x), depth);
    chains.insert(0, direct);
    for c in &chains {
        let Origin::Point(q) = c.last() else { continue };
        let mut nq = ns;
        for &m in &c.mirrors {
            nq = reflect_dir(nq, &model.segs[m]);
        }
        let sinphi = |y: V| {
            let d = sub(y, q);
            cross(nq, d) / norm(d)
        };
        for (j, tseg) in model.segs.iter().enumerate() {
            // Through a mirror, a segment may see itself.
            if (j == from && c.depth() == 0)
                || tseg.kind == Kind::Pass
                || c.mirrors.last() == Some(&j)
            {
                continue;
            }
            let is_mirror = matches!(tseg.kind, Kind::Mirror { .. });
            // The direct chain only adds what meets mirrors (the rest is the model's).
            if c.depth() == 0 && !is_mirror {
                continue;
            }
            let Some(tside) = side_of(tseg, q) else {
                continue;
            };
            let (first, np) = seg_panels[j];
            let cuts = if matches!(tseg.kind, Kind::Diffuse { .. }) {
                edges(np)
            } else {
                Vec::new()
            };
            let r_mirror = match tseg.kind {
                Kind::Mirror { r } => r[tside],
                _ => 0.0,
            };
            model.chain_leg(
                c,
                Some(from),
                j,
                (0.0, 1.0),
                &cuts,
                &[],
                grid,
                |y0, y1, ym, n, _path, len| {
                    if dot(sub(ym, q), nq) <= 0.0 {
                        return;
                    }
                    let v0 = w * 0.5 * (sinphi(y1) - sinphi(y0)).abs() * c.factor;
                    let a = model.atten(len);
                    let v = v0 * a;
                    // The medium's loss on the way; at a mirror whose reflection is followed
                    // the chain's arrivals carry it (their attenuation is over the whole
                    // unfolded length), so only the part not followed is booked here.
                    let followed = if is_mirror && c.depth() < depth {
                        r_mirror
                    } else {
                        0.0
                    };
                    if a < 1.0 {
                        add(Target::Medium, n, v0 * (1.0 - followed) * (1.0 - a));
                    }
                    match tseg.kind {
                        Kind::Diffuse { .. } => {
                            let s = y0_param(tseg, ym);
                            let pi = ((s * np as f64).floor() as usize).min(np - 1);
                            add(Target::Node(2 * (first + pi) + tside), n, v);
                        }
                        Kind::Black => add(Target::Absorb(j), n, v),
                        Kind::Boundary => add(Target::Escape(j), n, v),
                        Kind::Mirror { .. } => {
                            add(Target::Absorb(j), n, (1.0 - r_mirror) * v);
                            if c.depth() == depth && r_mirror > 0.0 {
                                add(Target::Truncated, n, r_mirror * v);
                            }
                        }
                        Kind::Pass => {}
                    }
                },
            );
        }
    }
}

/// The parameter of a point `y` on segment `s`.
fn y0_param(s: &Seg, y: V) -> f64 {
    dot(sub(y, s.a), s.v) / dot(s.v, s.v)
}

/// What the emitters send onto panels through mirror chains (point and cone emitters) and
/// what collimated beams send, directly and through chains: `(panel, side, incident
/// energy per grid step)`.
pub(super) fn first_leg_extra(
    model: &Model,
    panels: &[Panel],
    grid: Grid,
) -> Vec<(usize, usize, Vec<f64>)> {
    let depth = model.extra.depth;
    let nseg = model.segs.len();
    let sp = seg_panels(panels, nseg);
    let m = grid.n;
    let mut acc: Vec<Option<Vec<f64>>> = vec![None; 2 * panels.len()];
    let mut put = |node: usize, at: (usize, f64), v: f64| {
        let h = acc[node].get_or_insert_with(|| vec![0.0; m]);
        if let Some(x) = h.get_mut(at.0) {
            *x += v;
        }
    };
    for src in &model.sources {
        let (chains, _) = model.chains(Origin::Point(src.apex), depth);
        for c in &chains {
            let Origin::Point(q) = c.last() else { continue };
            let mut dirs = Vec::new();
            if let Some((from, to)) = &src.window {
                for d in [from, to] {
                    let (dx, dy) = d.to_f64();
                    let mut d = [dx, dy];
                    for &mm in &c.mirrors {
                        d = reflect_dir(d, &model.segs[mm]);
                    }
                    dirs.push(d);
                }
            }
            for (j, tseg) in model.segs.iter().enumerate() {
                if !matches!(tseg.kind, Kind::Diffuse { .. }) {
                    continue;
                }
                let Some(tside) = side_of(tseg, q) else {
                    continue;
                };
                let (first, np) = sp[j];
                model.chain_leg(
                    c,
                    None,
                    j,
                    (0.0, 1.0),
                    &edges(np),
                    &dirs,
                    grid,
                    |ya, yb, ym, at, (h1, _, o), len| {
                        let Some(at) = at else { return };
                        if let Some((from, to)) = &src.window {
                            let d = sub(h1, o);
                            let Some(d) = crate::plane::geometry::Point::from_f64(d[0], d[1])
                            else {
                                return;
                            };
                            if crate::plane::observer::ccw_angle_cmp(from, &d, to)
                                != std::cmp::Ordering::Less
                            {
                                return;
                            }
                        }
                        let (da, db) = (sub(ya, q), sub(yb, q));
                        let angle = cross(da, db).atan2(dot(da, db)).abs();
                        let s = y0_param(tseg, ym);
                        let pi = ((s * np as f64).floor() as usize).min(np - 1);
                        put(
                            2 * (first + pi) + tside,
                            at,
                            src.intensity * angle * c.factor * model.atten(len),
                        );
                    },
                );
            }
        }
    }
    for beam in &model.extra.beams {
        let origin = Origin::Beam {
            a: beam.a,
            b: beam.b,
            d: beam.d,
        };
        let (mut chains, _) = model.chains(origin, depth);
        chains.insert(
            0,
            Chain {
                mirrors: Vec::new(),
                origins: vec![origin],
                factor: 1.0,
            },
        );
        for c in &chains {
            let Origin::Beam { d, .. } = c.last() else {
                continue;
            };
            for (j, tseg) in model.segs.iter().enumerate() {
                if !matches!(tseg.kind, Kind::Diffuse { .. }) {
                    continue;
                }
                // The side the beam meets: where −d points.
                let cs = cross(tseg.v, d);
                let tside = if cs < 0.0 {
                    0
                } else if cs > 0.0 {
                    1
                } else {
                    continue;
                };
                let (first, np) = sp[j];
                model.chain_leg(
                    c,
                    None,
                    j,
                    (0.0, 1.0),
                    &edges(np),
                    &[],
                    grid,
                    |ya, yb, ym, at, _path, len| {
                        let Some(at) = at else { return };
                        let width = cross(sub(yb, ya), d).abs();
                        let s = y0_param(tseg, ym);
                        let pi = ((s * np as f64).floor() as usize).min(np - 1);
                        put(
                            2 * (first + pi) + tside,
                            at,
                            beam.flux * width * c.factor * model.atten(len),
                        );
                    },
                );
            }
        }
    }
    acc.into_iter()
        .enumerate()
        .filter_map(|(node, h)| h.map(|h| (node / 2, node % 2, h)))
        .collect()
}

/// The last leg from panel `p` (side `side`, emitting normal `ns`) to every observer
/// through mirror chains (the observers' images): per channel, the sparse delay histogram
/// `(step, fraction of the node's emission per unit reading)` in the model's two-step rule.
#[allow(clippy::too_many_arguments)]
pub(super) fn observer_via_mirrors(
    model: &Model,
    p: &Panel,
    side: usize,
    ns: V,
    grid: Grid,
    gl: &[(f64, f64)],
) -> Vec<(usize, Vec<(usize, f64)>)> {
    let mut out: Vec<(usize, Vec<(usize, f64)>)> = Vec::new();
    if !model
        .segs
        .iter()
        .any(|s| matches!(s.kind, Kind::Mirror { .. }))
    {
        return out;
    }
    let seg = &model.segs[p.seg];
    let plen = (p.s1 - p.s0) * seg.len;
    for o in &model.observers {
        let (chains, _) = model.chains(Origin::Point(o.pos), model.extra.depth);
        for c in &chains {
            let Origin::Point(q) = c.last() else { continue };
            if side_of(seg, q) != Some(side) {
                continue;
            }
            let to_final = |d: V| {
                let mut d = d;
                for &m in &c.mirrors {
                    d = reflect_dir(d, &model.segs[m]);
                }
                d
            };
            // The final-frame direction from the image back to the real one at o.
            let to_real = |d: V| {
                let mut d = d;
                for &m in c.mirrors.iter().rev() {
                    d = reflect_dir(d, &model.segs[m]);
                }
                d
            };
            let dirs: Vec<V> = o.cut_dirs.iter().map(|&d| to_final(d)).collect();
            model.chain_leg(
                c,
                None,
                p.seg,
                (p.s0, p.s1),
                &[],
                &dirs,
                grid,
                |ya, yb, _ym, n, (h1, _, _), _len| {
                    let Some(n) = n else { return };
                    let Some((ch, factor)) = classify(o, sub(h1, o.pos)) else {
                        return;
                    };
                    let len = norm(sub(yb, ya));
                    let mut v = 0.0;
                    for &(g, w) in gl {
                        let y = addv(ya, scale(sub(yb, ya), g));
                        let d = sub(q, y);
                        let r = norm(d);
                        let cos_x = dot(ns, d) / r;
                        let om = to_real(sub(y, q));
                        v += w * cos_x * o.meter.weight(om[0], om[1]) / r * model.atten(r);
                    }
                    let v = factor * 0.5 * v * len / plen * c.factor;
                    let h = match out.iter_mut().position(|h| h.0 == ch) {
                        Some(i) => &mut out[i].1,
                        None => {
                            out.push((ch, Vec::new()));
                            &mut out.last_mut().expect("just pushed").1
                        }
                    };
                    h.push((n.0, (1.0 - n.1) * v));
                    h.push((n.0 + 1, n.1 * v));
                },
            );
        }
    }
    out
}

fn classify(o: &Obs, omega: V) -> Option<(usize, f64)> {
    o.classify(omega)
}

/// What the first and last legs leave out beyond the specular depth, in words (empty when
/// nothing is cut).
pub(super) fn cut_messages(model: &Model) -> Vec<String> {
    let depth = model.extra.depth;
    let mut out = Vec::new();
    let cut_src = model
        .sources
        .iter()
        .any(|s| model.chains(Origin::Point(s.apex), depth).1)
        || model.extra.beams.iter().any(|b| {
            model
                .chains(
                    Origin::Beam {
                        a: b.a,
                        b: b.b,
                        d: b.d,
                    },
                    depth,
                )
                .1
        });
    if cut_src {
        out.push(format!(
            "light reaching a Lambertian segment after more than {depth} specular reflections from an emitter is not followed (specular_depth = {depth})"
        ));
    }
    if model
        .observers
        .iter()
        .any(|o| model.chains(Origin::Point(o.pos), depth).1)
    {
        out.push(format!(
            "light reaching an observer after more than {depth} specular reflections from a Lambertian segment is not read (specular_depth = {depth})"
        ));
    }
    out
}
