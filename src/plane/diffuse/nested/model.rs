//! The nested integrator's model: the scene in `f64` (segments, sources, observers), the
//! light-path chains e → A → B → o, the outer pieces and their breakpoints, the inner
//! single-bounce binning over B and the outer Gauss–Kronrod pairs (module docs of
//! [`super`]).

use super::NestedOptions;
use crate::numerics::quadrature::{Quadrature, WG, WGK, XGK};
use crate::plane::diffuse::DiffuseError;
use crate::plane::emitter::EmitterShape;
use crate::plane::geometry::Point;
use crate::plane::material::Material;
use crate::plane::observer::ccw_angle_cmp;
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;
use std::cmp::Ordering;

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
    Opaque,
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
    fn end(&self) -> V {
        self.at(1.0)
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
    /// The coefficient for light arriving on side `from` and leaving on side `to`.
    fn coefficient(&self, from: usize, to: usize) -> f64 {
        match self.kind {
            Kind::Diffuse { rho, tau } => {
                if from == to {
                    rho[from]
                } else {
                    tau[from]
                }
            }
            _ => 0.0,
        }
    }
}

struct Source {
    apex: V,
    intensity: f64,
    window: Option<(Point, Point)>,
}

impl Source {
    fn inside(&self, d: V) -> bool {
        match &self.window {
            None => true,
            Some((from, to)) => match Point::from_f64(d[0], d[1]) {
                Some(d) => ccw_angle_cmp(from, &d, to) == Ordering::Less,
                None => false,
            },
        }
    }
}

pub(super) use crate::plane::diffuse::flat::FlatObserver as Obs;

/// One light path family e → A → B → o.
pub(super) struct Chain {
    src: usize,
    a: usize,
    b: usize,
    obs: usize,
    /// The side of A the emitter is on (where the light arrives).
    side_in: usize,
    /// Cuts on B that do not depend on a (ends included).
    fixed_cuts: Vec<f64>,
    /// Fixed points of B whose path length gives time breakpoints on A.
    fixed_points: Vec<V>,
}

/// An outer piece: u ∈ [u0, u1] of a chain's A.
pub(super) struct OuterPiece {
    chain: usize,
    u0: f64,
    u1: f64,
}

/// An evaluated outer interval: v ∈ [v0, v1] of a piece; entries (index, value, error).
pub(super) struct Interval {
    pub(super) piece: usize,
    pub(super) v0: f64,
    pub(super) v1: f64,
    pub(super) entries: Vec<(u32, f64, f64)>,
    pub(super) err: f64,
    pub(super) norm: f64,
}

/// The bins in f64.
#[derive(Clone, Copy)]
pub(super) struct Grid {
    start: f64,
    width: f64,
    pub(super) count: usize,
}

impl Grid {
    fn edge(&self, k: usize) -> f64 {
        self.start + k as f64 * self.width
    }
    fn end(&self) -> f64 {
        self.edge(self.count)
    }
}

pub(super) struct Model {
    segs: Vec<Seg>,
    index: f64,
    sources: Vec<Source>,
    observers: Vec<Obs>,
    pub(super) channels: usize,
    pub(super) grid: Grid,
    inner_tol: f64,
    time_breakpoints: bool,
    pub(super) chains: Vec<Chain>,
}

fn unsupported(what: String, why: &str) -> DiffuseError {
    DiffuseError::Unsupported {
        what,
        why: why.into(),
    }
}

impl Model {
    pub(super) fn new(
        scene: &Scene,
        opts: &NestedOptions,
        omitted: &mut Vec<String>,
    ) -> Result<Model, DiffuseError> {
        let media = scene.media();
        let props = &media[0].properties;
        if media.iter().any(|m| m.properties != *props)
            || !num_traits::Zero::is_zero(&props.absorption)
        {
            return Err(unsupported(
                "scene media".into(),
                "the nested two-bounce integrator needs one medium without absorption (every medium of the same index, absorption 0)",
            ));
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
                Material::Black | Material::Boundary => Kind::Opaque,
                Material::Virtual => Kind::Pass,
                m => {
                    return Err(unsupported(
                        format!("segments[{j}] ({}): material {}", s.name, m.tag()),
                        "the nested two-bounce integrator handles Lambertian, black, boundary and virtual segments only",
                    ))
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
                        intensity: energy / angle,
                        window: Some((from.clone(), to.clone())),
                    })
                }
                EmitterShape::Collimated { .. } => omitted.push(format!(
                    "emitters[{ei}] ({}): a collimated emitter's two-bounce layer is not computed",
                    e.name
                )),
            }
        }
        let (observers, channels) = crate::plane::diffuse::flat::flat_observers(scene);
        let grid = Grid {
            start: opts.bins.start_f64(),
            width: opts.bins.width_f64(),
            count: opts.bins.count(),
        };
        let mut m = Model {
            segs,
            index,
            sources,
            observers,
            channels,
            grid,
            inner_tol: opts.inner_tolerance,
            time_breakpoints: opts.time_breakpoints,
            chains: Vec::new(),
        };
        m.chains = m.make_chains();
        Ok(m)
    }

    fn is_diffuse(&self, j: usize) -> bool {
        matches!(self.segs[j].kind, Kind::Diffuse { .. })
    }

    /// The ends of every occluder (not virtual) other than those in `skip`.
    fn occluder_ends(&self, skip: &[usize]) -> Vec<V> {
        let mut out = Vec::new();
        for (k, s) in self.segs.iter().enumerate() {
            if s.kind == Kind::Pass || skip.contains(&k) {
                continue;
            }
            out.push(s.a);
            out.push(s.end());
        }
        out
    }

    /// Whether the open segment p–q crosses no occluder other than those in `skip`.
    fn visible(&self, p: V, q: V, skip: &[usize]) -> bool {
        let d = sub(q, p);
        self.segs.iter().enumerate().all(|(k, s)| {
            if s.kind == Kind::Pass || skip.contains(&k) {
                return true;
            }
            let b = s.end();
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
        // p + t·d = s.a + u·v: t = (s.a − p) × v / (d × v), u = (p − s.a) × d / (v × d).
        let t = cross(sub(s.a, p), s.v) / cross(d, s.v);
        if ray && t <= 0.0 {
            return None;
        }
        let u = cross(sub(p, s.a), d) / den;
        u.is_finite().then_some(u)
    }

    fn make_chains(&self) -> Vec<Chain> {
        let mut chains = Vec::new();
        for (si, src) in self.sources.iter().enumerate() {
            for a in 0..self.segs.len() {
                if !self.is_diffuse(a) {
                    continue;
                }
                let Some(side_in) = self.segs[a].side(src.apex) else {
                    continue;
                };
                for b in 0..self.segs.len() {
                    if b == a || !self.is_diffuse(b) {
                        continue;
                    }
                    for (oi, o) in self.observers.iter().enumerate() {
                        if self.segs[b].side(o.pos).is_none() {
                            continue;
                        }
                        let mut cuts = vec![0.0, 1.0];
                        let mut points = vec![self.segs[b].a, self.segs[b].end()];
                        let push = |s: f64, cuts: &mut Vec<f64>| {
                            if s > 0.0 && s < 1.0 {
                                cuts.push(s);
                            }
                        };
                        for q in self.occluder_ends(&[b]) {
                            if let Some(s) = self.hit_param(b, o.pos, sub(q, o.pos), true) {
                                if s > 0.0 && s < 1.0 {
                                    points.push(self.segs[b].at(s));
                                }
                                push(s, &mut cuts);
                            }
                        }
                        for (k, sk) in self.segs.iter().enumerate() {
                            if k != b && sk.kind != Kind::Pass {
                                if let Some(s) = self.hit_param(b, sk.a, sk.v, false) {
                                    push(s, &mut cuts);
                                }
                            }
                        }
                        // A's line (the exit side of A changes there).
                        if let Some(s) = self.hit_param(b, self.segs[a].a, self.segs[a].v, false) {
                            push(s, &mut cuts);
                        }
                        for &d in &o.cut_dirs {
                            if let Some(s) = self.hit_param(b, o.pos, d, false) {
                                push(s, &mut cuts);
                            }
                        }
                        cuts.sort_by(f64::total_cmp);
                        cuts.dedup();
                        chains.push(Chain {
                            src: si,
                            a,
                            b,
                            obs: oi,
                            side_in,
                            fixed_cuts: cuts,
                            fixed_points: points,
                        });
                    }
                }
            }
        }
        chains
    }

    /// The outer pieces of chain `ci`: A cut where the light from e is cut, each lit piece
    /// split further at the breakpoints of the inner masses (module docs).
    pub(super) fn pieces(&self, ci: usize) -> Vec<OuterPiece> {
        let ch = &self.chains[ci];
        let src = &self.sources[ch.src];
        let e = src.apex;
        let mut cuts = vec![0.0, 1.0];
        let push = |s: f64, cuts: &mut Vec<f64>| {
            if s > 0.0 && s < 1.0 {
                cuts.push(s);
            }
        };
        for q in self.occluder_ends(&[ch.a]) {
            if let Some(s) = self.hit_param(ch.a, e, sub(q, e), true) {
                push(s, &mut cuts);
            }
        }
        for (k, sk) in self.segs.iter().enumerate() {
            if k != ch.a && sk.kind != Kind::Pass {
                if let Some(s) = self.hit_param(ch.a, sk.a, sk.v, false) {
                    push(s, &mut cuts);
                }
            }
        }
        if let Some((from, to)) = &src.window {
            for d in [from, to] {
                if let Some(s) = self.hit_param(ch.a, e, f2(d), true) {
                    push(s, &mut cuts);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let a_seg = &self.segs[ch.a];
        // Breakpoints independent of time.
        let mut hints = Vec::new();
        let occ = self.occluder_ends(&[ch.a, ch.b]);
        let mut ps = vec![self.segs[ch.b].a, self.segs[ch.b].end()];
        ps.extend(occ.iter().copied());
        for p in &ps {
            for q in &occ {
                let d = sub(*q, *p);
                if norm(d) > 0.0 {
                    if let Some(s) = self.hit_param(ch.a, *p, d, false) {
                        hints.push(s);
                    }
                }
            }
        }
        if let Some(s) = self.hit_param(ch.a, self.segs[ch.b].a, self.segs[ch.b].v, false) {
            hints.push(s);
        }
        let mut out = Vec::new();
        for w in cuts.windows(2) {
            let (u0, u1) = (w[0], w[1]);
            if u1 <= u0 {
                continue;
            }
            let am = a_seg.at(0.5 * (u0 + u1));
            if !self.visible(e, am, &[ch.a]) || !src.inside(sub(am, e)) {
                continue;
            }
            let mut bps = vec![u0, u1];
            bps.extend(hints.iter().copied().filter(|&s| s > u0 && s < u1));
            if self.time_breakpoints {
                self.time_breakpoints(ch, u0, u1, &mut bps);
            }
            bps.sort_by(f64::total_cmp);
            bps.dedup();
            for p in bps.windows(2) {
                if p[1] > p[0] + 4.0 * f64::EPSILON * p[1].abs().max(1e-300) {
                    out.push(OuterPiece {
                        chain: ci,
                        u0: p[0],
                        u1: p[1],
                    });
                }
            }
        }
        out
    }

    /// The u in (u0, u1) where the earliest path through a(u), or the path through one of
    /// B's fixed points, crosses a bin edge (convex functions of u: at most two roots each).
    fn time_breakpoints(&self, ch: &Chain, u0: f64, u1: f64, out: &mut Vec<f64>) {
        let (a_seg, b_seg) = (&self.segs[ch.a], &self.segs[ch.b]);
        let e = self.sources[ch.src].apex;
        let o = self.observers[ch.obs].pos;
        let n = self.index;
        let earliest = |u: f64| {
            let a = a_seg.at(u);
            let s = fermat(|s| inner_slope(b_seg, a, o, s), 0.0, 1.0);
            n * (norm(sub(a, e)) + inner_path(b_seg, a, o, s))
        };
        convex_roots(&earliest, u0, u1, self.grid, out);
        for &q in &ch.fixed_points {
            let through = |u: f64| {
                let a = a_seg.at(u);
                n * (norm(sub(a, e)) + norm(sub(q, a)) + norm(sub(o, q)))
            };
            convex_roots(&through, u0, u1, self.grid, out);
        }
    }

    /// The inner integral at a(u) of chain `ci`: entries (channel·bins + bin, value, error)
    /// per unit u, appended to `out`.
    fn inner(&self, ci: usize, u: f64, out: &mut Vec<(u32, f64, f64)>) -> Result<(), DiffuseError> {
        let ch = &self.chains[ci];
        let (a_seg, b_seg) = (&self.segs[ch.a], &self.segs[ch.b]);
        let src = &self.sources[ch.src];
        let obs = &self.observers[ch.obs];
        let a = a_seg.at(u);
        let ea = sub(a, src.apex);
        let re = norm(ea);
        let irradiance = src.intensity * dot(a_seg.n, ea).abs() / (re * re);
        if irradiance == 0.0 || !irradiance.is_finite() {
            return Ok(());
        }
        let (Some(sb), Some(so)) = (b_seg.side(a), b_seg.side(obs.pos)) else {
            return Ok(());
        };
        let kb = b_seg.coefficient(sb, so);
        if kb == 0.0 {
            return Ok(());
        }
        let mut cuts = ch.fixed_cuts.clone();
        for q in self.occluder_ends(&[ch.a, ch.b]) {
            if let Some(s) = self.hit_param(ch.b, a, sub(q, a), true) {
                if s > 0.0 && s < 1.0 {
                    cuts.push(s);
                }
            }
        }
        cuts.sort_by(f64::total_cmp);
        cuts.dedup();
        let n = self.index;
        let te = n * re;
        let pre = irradiance * a_seg.len * 0.25 * kb * b_seg.len;
        let g = |s: f64| -> f64 {
            let b = b_seg.at(s);
            let dab = sub(b, a);
            let r = norm(dab);
            let dob = sub(b, obs.pos);
            let ro = norm(dob);
            let ca = dot(a_seg.n, dab).abs() / r;
            let cb = dot(b_seg.n, dab).abs() / r;
            let co = dot(b_seg.n, dob).abs() / ro;
            ca * cb / r * co * obs.meter.weight(dob[0], dob[1]) / ro
        };
        let path = |s: f64| te + n * inner_path(b_seg, a, obs.pos, s);
        let slope = |s: f64| inner_slope(b_seg, a, obs.pos, s);
        let grid = self.grid;
        for w in cuts.windows(2) {
            let (s0, s1) = (w[0], w[1]);
            if s1 <= s0 {
                continue;
            }
            let bm = b_seg.at(0.5 * (s0 + s1));
            let Some(out_side) = a_seg.side(bm) else {
                continue;
            };
            let ka = a_seg.coefficient(ch.side_in, out_side);
            if ka == 0.0 {
                continue;
            }
            if !self.visible(a, bm, &[ch.a, ch.b]) || !self.visible(obs.pos, bm, &[ch.b]) {
                continue;
            }
            let Some((channel, factor)) = obs.classify(sub(bm, obs.pos)) else {
                continue;
            };
            let coef = pre * ka * factor;
            let m = fermat(slope, s0, s1);
            for (p0, p1) in [(s0, m), (m, s1)] {
                if p1 <= p0 {
                    continue;
                }
                let (l0, l1) = (path(p0), path(p1));
                let (lo, hi) = (l0.min(l1), l0.max(l1));
                if hi <= grid.start || lo >= grid.end() {
                    continue;
                }
                // The bin edges strictly inside (lo, hi), as parameters in increasing s.
                let k0 = ((lo - grid.start) / grid.width).floor().max(-1.0) as i64 + 1;
                let k1 =
                    (((hi - grid.start) / grid.width).ceil() as i64 - 1).min(grid.count as i64);
                let mut ss = vec![p0];
                let mut edges: Vec<f64> = (k0.max(0)..=k1)
                    .map(|k| grid.edge(k as usize))
                    .filter(|&t| t > lo && t < hi)
                    .collect();
                if l1 < l0 {
                    edges.reverse();
                }
                for t in edges {
                    ss.push(root(&path, &slope, p0, p1, l0, l1, t));
                }
                ss.push(p1);
                for q in ss.windows(2) {
                    let (sa, sb) = (q[0], q[1]);
                    if sb <= sa {
                        continue;
                    }
                    let tm = path(0.5 * (sa + sb));
                    let bin = ((tm - grid.start) / grid.width).floor();
                    if !(bin >= 0.0 && bin < grid.count as f64) {
                        continue;
                    }
                    let (value, error) = self.inner_quadrature(&g, sa, sb)?;
                    let idx = (channel * grid.count + bin as usize) as u32;
                    out.push((idx, coef * value, coef.abs() * error));
                }
            }
        }
        Ok(())
    }

    /// ∫ g over [a, b] and its error estimate: one K15/G7 pair when it meets the inner
    /// tolerance, else the adaptive [`Quadrature`].
    fn inner_quadrature(
        &self,
        g: &impl Fn(f64) -> f64,
        a: f64,
        b: f64,
    ) -> Result<(f64, f64), DiffuseError> {
        let (k, e) = gk15(g, a, b);
        if e <= self.inner_tol * k.abs() {
            return Ok((k, e));
        }
        let i = Quadrature::new(f64::MIN_POSITIVE, self.inner_tol)
            .map_err(|e| unsupported("nested inner quadrature".into(), &e.to_string()))?
            .with_max_panels(200)
            .integrate(g, a, b)
            .map_err(|e| unsupported("nested inner quadrature".into(), &e.to_string()))?;
        Ok((i.value, i.abs_error))
    }

    /// The 15-point Kronrod / 7-point Gauss pair on v ∈ [v0, v1] of a piece.
    pub(super) fn evaluate(
        &self,
        pieces: &[OuterPiece],
        piece: usize,
        v0: f64,
        v1: f64,
    ) -> Result<Interval, DiffuseError> {
        let p = &pieces[piece];
        let du = p.u1 - p.u0;
        let c = 0.5 * (v0 + v1);
        let h = 0.5 * (v1 - v0);
        // (index, K value, G value, inner error)
        let mut acc: Vec<(u32, f64, f64, f64)> = Vec::new();
        let mut buf = Vec::new();
        for j in 0..15 {
            let (x, wk, wg) = if j < 7 {
                (-XGK[j], WGK[j], if j % 2 == 1 { WG[j / 2] } else { 0.0 })
            } else if j == 7 {
                (0.0, WGK[7], WG[3])
            } else {
                let k = 14 - j;
                (XGK[k], WGK[k], if k % 2 == 1 { WG[k / 2] } else { 0.0 })
            };
            let v = c + h * x;
            let u = p.u0 + du * v * v * (3.0 - 2.0 * v);
            let jac = h * du * 6.0 * v * (1.0 - v);
            buf.clear();
            self.inner(p.chain, u, &mut buf)?;
            for &(idx, val, err) in &buf {
                acc.push((idx, wk * jac * val, wg * jac * val, wk * jac.abs() * err));
            }
        }
        acc.sort_by_key(|x| x.0);
        let mut entries: Vec<(u32, f64, f64)> = Vec::new();
        let mut cur: Option<(u32, f64, f64, f64)> = None;
        let flush = |c: (u32, f64, f64, f64), entries: &mut Vec<(u32, f64, f64)>| {
            entries.push((c.0, c.1, (c.1 - c.2).abs() + c.3));
        };
        for x in acc {
            cur = match cur {
                Some(c) if c.0 == x.0 => Some((c.0, c.1 + x.1, c.2 + x.2, c.3 + x.3)),
                Some(c) => {
                    flush(c, &mut entries);
                    Some(x)
                }
                None => Some(x),
            };
        }
        if let Some(c) = cur {
            flush(c, &mut entries);
        }
        let err = entries.iter().map(|e| e.2).sum();
        let norm = entries.iter().map(|e| e.1.abs()).sum();
        Ok(Interval {
            piece,
            v0,
            v1,
            entries,
            err,
            norm,
        })
    }
}

/// The K15 value of ∫ g over [a, b] and |K15 − G7| (plus a rounding allowance).
fn gk15(g: &impl Fn(f64) -> f64, a: f64, b: f64) -> (f64, f64) {
    let c = 0.5 * (a + b);
    let h = 0.5 * (b - a);
    let fc = g(c);
    let (mut k, mut gs, mut abs) = (WGK[7] * fc, WG[3] * fc, WGK[7] * fc.abs());
    for j in 0..7 {
        let (f1, f2) = (g(c - h * XGK[j]), g(c + h * XGK[j]));
        k += WGK[j] * (f1 + f2);
        abs += WGK[j] * (f1.abs() + f2.abs());
        if j % 2 == 1 {
            gs += WG[j / 2] * (f1 + f2);
        }
    }
    (
        k * h,
        ((k - gs) * h).abs() + 50.0 * f64::EPSILON * abs * h.abs(),
    )
}

/// |a − b(s)| + |b(s) − o| along segment `b`.
fn inner_path(b: &Seg, a: V, o: V, s: f64) -> f64 {
    let x = b.at(s);
    norm(sub(x, a)) + norm(sub(x, o))
}

/// d/ds of [`inner_path`].
fn inner_slope(b: &Seg, a: V, o: V, s: f64) -> f64 {
    let x = b.at(s);
    let (da, dob) = (sub(x, a), sub(x, o));
    dot(da, b.v) / norm(da) + dot(dob, b.v) / norm(dob)
}

/// The minimiser on [lo, hi] of a convex function with derivative `slope`, by bisection on
/// the sign of the derivative.
fn fermat(slope: impl Fn(f64) -> f64, lo: f64, hi: f64) -> f64 {
    let (dl, dh) = (slope(lo), slope(hi));
    if dl.is_nan() || dl >= 0.0 {
        return lo;
    }
    if dh.is_nan() || dh <= 0.0 {
        return hi;
    }
    let (mut a, mut b) = (lo, hi);
    for _ in 0..200 {
        let m = 0.5 * (a + b);
        if m <= a || m >= b {
            break;
        }
        if slope(m) < 0.0 {
            a = m;
        } else {
            b = m;
        }
    }
    0.5 * (a + b)
}

/// The s in [s0, s1] with path(s) = t on a monotone part (path from l0 to l1), by
/// safeguarded Newton (the bracket always holds the root).
fn root(
    path: &impl Fn(f64) -> f64,
    slope: &impl Fn(f64) -> f64,
    s0: f64,
    s1: f64,
    l0: f64,
    l1: f64,
    t: f64,
) -> f64 {
    let up = l1 >= l0;
    let sign = if up { 1.0 } else { -1.0 };
    let (mut a, mut b) = (s0, s1);
    let mut s = a + (b - a) * (t - l0) / (l1 - l0);
    if !(s > a && s < b) {
        s = 0.5 * (a + b);
    }
    for _ in 0..100 {
        let f = sign * (path(s) - t);
        if f == 0.0 {
            return s;
        }
        if f < 0.0 {
            a = s;
        } else {
            b = s;
        }
        let d = sign * slope(s);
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

/// The roots in (u0, u1) of f(u) = (every bin edge) for a convex f, pushed to `out`.
fn convex_roots(f: &impl Fn(f64) -> f64, u0: f64, u1: f64, grid: Grid, out: &mut Vec<f64>) {
    // The minimum by golden-section search (f convex).
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (u0, u1);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2v) = (f(x1), f(x2));
    for _ in 0..80 {
        if f1 <= f2v {
            b = x2;
            x2 = x1;
            f2v = f1;
            x1 = b - g * (b - a);
            f1 = f(x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2v;
            x2 = a + g * (b - a);
            f2v = f(x2);
        }
        if b - a <= 4.0 * f64::EPSILON * b.abs().max(1e-300) {
            break;
        }
    }
    let um = 0.5 * (a + b);
    let fm = f(um);
    for (lo, hi) in [(u0, um), (um, u1)] {
        if hi <= lo {
            continue;
        }
        let (fl, fh) = (f(lo), f(hi));
        let (tmin, tmax) = (fl.min(fh), fl.max(fh));
        let tmin = tmin.max(fm);
        let k0 = (((tmin - grid.start) / grid.width).floor() as i64 + 1).max(0);
        let k1 = (((tmax - grid.start) / grid.width).ceil() as i64 - 1).min(grid.count as i64);
        for k in k0..=k1 {
            let t = grid.edge(k as usize);
            if !(t > tmin && t < tmax) {
                continue;
            }
            // Bisection on the monotone side.
            let inc = fh > fl;
            let (mut x, mut y) = (lo, hi);
            for _ in 0..100 {
                let m = 0.5 * (x + y);
                if m <= x || m >= y {
                    break;
                }
                if (f(m) < t) == inc {
                    x = m;
                } else {
                    y = m;
                }
            }
            out.push(0.5 * (x + y));
        }
    }
}
