//! The panel model of one refinement level: f64 geometry, the scene's Lambertian segments,
//! sources and observers as panels' neighbours, and the propagation of one level
//! ([`run_level`]).

use super::*;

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
pub(super) enum Kind {
    /// ρ and τ for light arriving on the front (0) and back (1).
    Diffuse {
        rho: [f64; 2],
        tau: [f64; 2],
    },
    Black,
    Boundary,
    Pass,
    /// A specular reflector (images.rs), R for light arriving on the front (0) and back (1).
    Mirror {
        r: [f64; 2],
    },
}

#[derive(Debug, Clone)]
pub(super) struct Seg {
    pub(super) a: V,
    pub(super) v: V,
    pub(super) len: f64,
    /// Unit front normal.
    pub(super) n: V,
    pub(super) kind: Kind,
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
pub(super) struct Source {
    pub(super) apex: V,
    apex_exact: Point,
    pub(super) intensity: f64,
    pub(super) window: Option<(Point, Point)>,
}

pub(super) use crate::plane::diffuse::flat::FlatObserver as Obs;

/// The scene in the model's terms.
pub(super) struct Model {
    pub(super) segs: Vec<Seg>,
    /// Index n of the one medium.
    pub(super) index: f64,
    pub(super) sources: Vec<Source>,
    pub(super) observers: Vec<Obs>,
    pub(super) channels: usize,
    /// Mirrors' depth, beams, the medium's absorption (images.rs).
    pub(super) extra: super::images::Extras,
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
pub(super) struct Grid {
    pub(super) start: f64,
    pub(super) dt: f64,
    pub(super) n: usize,
}

impl Model {
    pub(super) fn new(scene: &Scene, omitted: &mut Vec<String>) -> Result<Model, DiffuseError> {
        let media = scene.media();
        let props = &media[0].properties;
        if media.iter().any(|m| m.properties != *props)
            || (media.len() > 1 && !num_traits::Zero::is_zero(&props.absorption))
        {
            return Err(DiffuseError::Unsupported {
                what: "scene media".into(),
                why: "the multi-bounce diffuse solver needs one uniform medium (every medium of the same index and no absorption, or a single absorbing medium)".into(),
            });
        }
        // --- images.rs: the uniform medium's absorption, mirrors and beams.
        let mut extra = super::images::Extras {
            sigma: exact_to_f64(&props.absorption),
            ..Default::default()
        };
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
                // --- images.rs: mirrors, and thin sheets that transmit nothing.
                Material::Mirror {
                    from_front,
                    from_back,
                } => Kind::Mirror {
                    r: [exact_to_f64(from_front), exact_to_f64(from_back)],
                },
                Material::Thin {
                    from_front,
                    from_back,
                } if num_traits::Zero::is_zero(&from_front.transmittance)
                    && num_traits::Zero::is_zero(&from_back.transmittance) =>
                {
                    Kind::Mirror {
                        r: [
                            exact_to_f64(&from_front.reflectance),
                            exact_to_f64(&from_back.reflectance),
                        ],
                    }
                }
                m => {
                    return Err(DiffuseError::Unsupported {
                        what: format!("segments[{j}] ({}): material {}", s.name, m.tag()),
                        why: "the multi-bounce diffuse solver handles Lambertian, mirror, black, boundary and virtual segments and thin sheets that transmit nothing (no refraction or specular transmission between diffuse bounces)".into(),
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
                // --- images.rs: collimated beams.
                EmitterShape::Collimated {
                    from,
                    to,
                    direction,
                } => match super::images::Beam::new(f2(from), f2(to), f2(direction), energy) {
                    Some(b) => extra.beams.push(b),
                    None => omitted.push(format!(
                        "emitters[{ei}] ({}): a collimated beam of no width is left out",
                        e.name
                    )),
                },
            }
        }
        let (observers, channels) = crate::plane::diffuse::flat::flat_observers(scene);
        Ok(Model {
            segs,
            index,
            sources,
            observers,
            channels,
            extra,
        })
    }

    /// Whether the open segment p–q crosses no occluder other than `skip`.
    pub(super) fn visible(&self, p: V, q: V, skip: [Option<usize>; 2]) -> bool {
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
        // p + t·d = a + s·v: crossing with v gives t = (a − p)×v / (d×v), and with d
        // gives s = (p − a)×d / (v×d).
        let t = cross(sub(s.a, p), s.v) / cross(d, s.v);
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

/// One emitting point of a panel-to-panel transfer source: its position, the normal it
/// emits along (a Lambertian side: the cosine lobe on that side), its share of the
/// source's emission (the shares of a source sum to one), and the segment it lies on
/// (neither a target nor an occluder of its own light).
#[derive(Debug, Clone, Copy)]
pub(super) struct Emit {
    pub(super) x: V,
    pub(super) ns: V,
    pub(super) w: f64,
    pub(super) on: usize,
}

/// What a source's transfer reached in all (its shares that met a target) and what of
/// that arrives after the grid's end, and (an absorbing medium, images.rs) what the medium
/// absorbed on the way, per delay step.
#[derive(Debug, Clone, Default)]
pub(super) struct Sums {
    pub(super) reached: f64,
    pub(super) late: f64,
    pub(super) medium: Vec<(usize, f64)>,
}

impl Model {
    /// The transfer from the emitting point `e` onto segment j's parameters [s0, s1]: for
    /// every visible piece between the cuts (delay steps, shadows, the emitter's own line),
    /// the fraction of e's emission that reaches it, w·½|Δ sin φ| (flatland: cos θy dy / r
    /// = dθ), deposited at its exact delay in the two-step rule into `acc[side]` (the side
    /// of segment j it arrives on). Further transfer sources (image panels behind a mirror,
    /// say) are one more `Emit` with their own window: filter the pieces the same way.
    pub(super) fn transfer(
        &self,
        e: &Emit,
        j: usize,
        range: (f64, f64),
        grid: Grid,
        acc: &mut [Vec<(usize, f64)>; 2],
        sum: &mut Sums,
    ) {
        let tseg = &self.segs[j];
        let (x, ns) = (e.x, e.ns);
        let Some(tside) = tseg.side(x) else {
            return;
        };
        let (ya, yb) = (tseg.at(range.0), tseg.at(range.1));
        if dot(sub(ya, x), ns) <= 0.0 && dot(sub(yb, x), ns) <= 0.0 {
            return;
        }
        let src = &self.segs[e.on];
        let extra: Vec<f64> = self.hit_param(j, x, src.v, false).into_iter().collect();
        let sinphi = |y: V| {
            let d = sub(y, x);
            cross(ns, d) / norm(d)
        };
        self.leg(
            x,
            Some(e.on),
            j,
            range,
            &extra,
            0.0,
            grid,
            |y0, y1, ym, n| {
                if dot(sub(ym, x), ns) <= 0.0 {
                    return;
                }
                let v0 = e.w * 0.5 * (sinphi(y1) - sinphi(y0)).abs();
                sum.reached += v0;
                // images.rs: what the medium absorbs on the leg.
                let a = self.atten(norm(sub(ym, x)));
                let v = v0 * a;
                match n {
                    Some(n) => {
                        deposit(&mut acc[tside], n, v);
                        if a < 1.0 {
                            deposit(&mut sum.medium, n, v0 - v);
                        }
                    }
                    None => sum.late += v0,
                }
            },
        );
    }
}

/// A histogram's target: a node (panel side), or a sink.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Target {
    Node(usize),
    Absorb(usize),
    Escape(usize),
    /// Absorbed by the medium on the way (images.rs).
    Medium,
    /// Carried past the specular depth, not followed (images.rs).
    Truncated,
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
    let n0 = h.iter().map(|x| x.0).min()?;
    let n1 = h.iter().map(|x| x.0).max()?;
    let mut d = vec![0.0; n1 - n0 + 1];
    for (n, v) in h.drain(..) {
        d[n - n0] += v;
    }
    Some(Kernel { target, n0, c: d })
}

/// Adds the convolution of `src` with the kernel `k` to `out` (a mass in step i lands in
/// step i + n0 + j with weight c[j]; what lands past the end is dropped): one
/// vectorisable axpy per kernel step.
fn convolve_add(out: &mut [f64], src: &[f64], k: &Kernel) {
    let m = out.len();
    let Some(first) = src.iter().position(|&x| x != 0.0) else {
        return;
    };
    for (j, &c) in k.c.iter().enumerate() {
        let off = first + k.n0 + j;
        if off >= m {
            break;
        }
        for (o, &x) in out[off..].iter_mut().zip(&src[first..]) {
            *o += c * x;
        }
    }
}

pub(super) struct Panel {
    pub(super) seg: usize,
    pub(super) s0: f64,
    pub(super) s1: f64,
}

/// One level's result.
pub(super) struct LevelOut {
    /// [k][channel][step]
    pub(super) readings: Vec<Vec<Vec<f64>>>,
    pub(super) diffused: Vec<f64>,
    pub(super) ledger: DiffuseLedger,
    pub(super) panels: usize,
    pub(super) h: f64,
    pub(super) grid: Grid,
}

/// The panels of every Lambertian segment, in segment order: ⌈length/h⌉ equal panels per
/// segment (and each segment's range of them).
pub(super) fn make_panels(model: &Model, h: f64) -> (Vec<Panel>, Vec<std::ops::Range<usize>>) {
    let mut panels = Vec::new();
    let mut ranges = Vec::new();
    for (j, s) in model.segs.iter().enumerate() {
        let first = panels.len();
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
        ranges.push(first..panels.len());
    }
    (panels, ranges)
}

pub(super) fn run_level(model: &Model, h: f64, grid: Grid, kmax: usize) -> LevelOut {
    let nseg = model.segs.len();
    let (panels, seg_panels) = make_panels(model, h);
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
                    let a = model.atten(norm(sub(ym, src.apex))); // images.rs: medium
                    deposit_dense(&mut inc, at, src.intensity * angle * a);
                },
            );
            let (rho, tau) = coef(p.seg);
            let scattered: f64 = inc.iter().sum::<f64>() * (rho[side] + tau[side]);
            ledger.received[p.seg] += scattered;
            scatter(&mut b, pi, side, &inc);
        }
    }
    // --- images.rs: the first leg through mirror chains, and collimated beams.
    for (pi, side, inc) in super::images::first_leg_extra(model, &panels, grid) {
        let (rho, tau) = coef(panels[pi].seg);
        ledger.received[panels[pi].seg] += inc.iter().sum::<f64>() * (rho[side] + tau[side]);
        scatter(&mut b, pi, side, &inc);
    }
    let mirror_panels = super::images::seg_panels(&panels, nseg);
    // --- end images.rs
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
                // The emitting points: Gauss points over the panel, weights summing to one.
                let emit: Vec<Emit> = GL3
                    .iter()
                    .map(|&(g, w)| Emit {
                        x: seg.at(p.s0 + g * (p.s1 - p.s0)),
                        ns,
                        w,
                        on: p.seg,
                    })
                    .collect();
                let mut sum = Sums::default();
                let mut ks = Vec::new();
                let mut acc: [Vec<(usize, f64)>; 2] = [Vec::new(), Vec::new()];
                for (j, tseg) in model.segs.iter().enumerate() {
                    if j == p.seg || tseg.kind == Kind::Pass {
                        continue;
                    }
                    match tseg.kind {
                        Kind::Diffuse { .. } => {
                            for qi in seg_panels[j].clone() {
                                let q = &panels[qi];
                                for e in &emit {
                                    model.transfer(
                                        e,
                                        j,
                                        (q.s0, q.s1),
                                        delay_grid,
                                        &mut acc,
                                        &mut sum,
                                    );
                                }
                                for (tside, a) in acc.iter_mut().enumerate() {
                                    ks.extend(to_kernel(
                                        Target::Node(2 * qi + tside),
                                        std::mem::take(a),
                                    ));
                                }
                            }
                        }
                        Kind::Black | Kind::Boundary => {
                            let target = if tseg.kind == Kind::Black {
                                Target::Absorb(j)
                            } else {
                                Target::Escape(j)
                            };
                            for e in &emit {
                                model.transfer(e, j, (0.0, 1.0), delay_grid, &mut acc, &mut sum);
                            }
                            let [a0, a1] = std::mem::take(&mut acc);
                            ks.extend(to_kernel(target, a0.into_iter().chain(a1).collect()));
                        }
                        // Mirrors: images.rs, below.
                        Kind::Pass | Kind::Mirror { .. } => {}
                    }
                }
                // images.rs: what the medium absorbed on the direct legs.
                ks.extend(to_kernel(Target::Medium, std::mem::take(&mut sum.medium)));
                // --- images.rs: what meets mirrors, and the chains through them.
                let mut hist: Vec<(Target, Vec<(usize, f64)>)> = Vec::new();
                let mut add = |target: Target, n: Option<(usize, f64)>, v: f64| {
                    sum.reached += v;
                    let Some(n) = n else {
                        sum.late += v;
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
                for e in &emit {
                    super::images::transfer_via_mirrors(
                        model,
                        e.x,
                        p.seg,
                        ns,
                        e.w,
                        delay_grid,
                        &mirror_panels,
                        &mut add,
                    );
                }
                ks.extend(hist.into_iter().filter_map(|(t, h)| to_kernel(t, h)));
                // --- end images.rs
                (ks, sum.late, (1.0 - sum.reached).max(0.0))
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
                                v += w * cos_x * o.meter.weight(om[0], om[1]) / r * model.atten(r);
                                // images.rs: medium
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
                // --- images.rs: the last leg through mirror chains (image observers).
                for (ch, h) in
                    super::images::observer_via_mirrors(model, p, side, ns, delay_grid, &GL4)
                {
                    if let Some(k) = to_kernel(Target::Node(0), h) {
                        out.push((ch, k));
                    }
                }
                out
            })
            .collect()
    };
    // Gather: per target node, the (source node, kernel) pairs that reach it; per channel,
    // the (node, kernel) pairs that reach it.
    let mut incoming: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nodes];
    for (node, (ks, _, _)) in kernels.iter().enumerate() {
        for (ki, k) in ks.iter().enumerate() {
            if let Target::Node(q) = k.target {
                incoming[q].push((node, ki));
            }
        }
    }
    let mut seen: Vec<Vec<(usize, usize)>> = vec![Vec::new(); model.channels];
    for (node, ks) in obs_kernels.iter().enumerate() {
        for (ki, (ch, _)) in ks.iter().enumerate() {
            seen[*ch].push((node, ki));
        }
    }
    let read = |b: &[Vec<f64>]| -> Vec<Vec<f64>> {
        use rayon::prelude::*;
        seen.par_iter()
            .map(|list| {
                let mut out = vec![0.0; m];
                for &(node, ki) in list {
                    convolve_add(&mut out, &b[node], &obs_kernels[node][ki].1);
                }
                out
            })
            .collect()
    };
    let total = |b: &[Vec<f64>]| -> f64 { b.iter().flatten().sum() };
    let mut readings = vec![read(&b)];
    let mut diffused = vec![total(&b)];
    for _k in 1..kmax {
        // The bookkeeping, per source node: what each kernel carries within the grid and
        // beyond its end (from the prefix sums of the source histogram).
        let mut late = 0.0;
        let mut prefix = vec![0.0; m + 1];
        for (node, (ks, late_frac, outside)) in kernels.iter().enumerate() {
            let src = &b[node];
            let mut s = 0.0;
            for (i, &x) in src.iter().enumerate() {
                s += x;
                prefix[i + 1] = s;
            }
            if s == 0.0 {
                continue;
            }
            late += s * late_frac;
            ledger.escaped_outside += s * outside;
            for k in ks {
                let ktotal: f64 = k.c.iter().sum();
                // A mass in step i lands in step i + n0 + j with weight c[j]: within the
                // grid when i < m − n0 − j.
                let within: f64 =
                    k.c.iter()
                        .enumerate()
                        .map(|(j, &c)| c * prefix[m.saturating_sub(k.n0 + j)])
                        .sum();
                late += s * ktotal - within;
                match k.target {
                    Target::Absorb(j) => ledger.absorbed[j] += within,
                    Target::Escape(j) => ledger.escaped[j] += within,
                    Target::Medium => ledger.absorbed_medium += within, // images.rs
                    Target::Truncated => ledger.truncated += within,    // images.rs
                    Target::Node(_) => {}
                }
            }
        }
        ledger.in_flight += late;
        // Propagate b to the incident histograms (a gather per target node), then scatter.
        let inc: Vec<Vec<f64>> = {
            use rayon::prelude::*;
            incoming
                .par_iter()
                .map(|list| {
                    let mut out = vec![0.0; m];
                    for &(node, ki) in list {
                        convolve_add(&mut out, &b[node], &kernels[node].0[ki]);
                    }
                    out
                })
                .collect()
        };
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
