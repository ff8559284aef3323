//! The exact algebraic time of a chain with one refraction (REFERENCE §8, "Fermat
//! refraction").
//!
//! Unfold the mirrors: the emitter's image `A` in the mirrors before the refraction, the
//! observer's image `B` in the mirrors after it (in reverse order), and the refracting line
//! `x(s) = P + s·D`. The optical length `n₁|x − A| + n₂|x − B|` is stationary at the vertex:
//! `n₁ α/|x − A| + n₂ β/|x − B| = 0` with `α = (x − A)·D`, `β = (x − B)·D`. Squaring gives
//! the quartic `n₁² α² |x − B|² − n₂² β² |x − A|² = 0` in s with rational coefficients. The
//! vertex is its root in the interval found by tracing (isolated by a Sturm count), and the
//! time is `n₁·√(|x(s*) − A|²) + n₂·√(|x(s*) − B|²)`: a [`CertifiedTime`] keeping that
//! description.

use super::beam::Beam;
use super::chain::{trace, Event, EventKind, LaunchKind};
use super::geometry::{reflect_point, Point};
use super::scene::Scene;
use crate::numerics::interval::F64Interval;
use crate::scalar::Exact;
use crate::time::CertifiedTime;
use num_traits::Zero;

/// Polynomials in s, lowest degree first.
fn mul(a: &[Exact], b: &[Exact]) -> Vec<Exact> {
    let mut out = vec![Exact::zero(); a.len() + b.len() - 1];
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            out[i + j] += x * y;
        }
    }
    out
}

fn sub(a: &[Exact], b: &[Exact]) -> Vec<Exact> {
    let n = a.len().max(b.len());
    (0..n)
        .map(|i| {
            a.get(i).cloned().unwrap_or_else(Exact::zero)
                - b.get(i).cloned().unwrap_or_else(Exact::zero)
        })
        .collect()
}

fn scale(a: &[Exact], k: &Exact) -> Vec<Exact> {
    a.iter().map(|x| x * k).collect()
}

/// The quartic whose root is the vertex parameter, and the two quadratics |x − A|², |x − B|².
pub(crate) fn fermat_quartic(
    a: &Point,
    b: &Point,
    p: &Point,
    d: &Point,
    n1: &Exact,
    n2: &Exact,
) -> (Vec<Exact>, [Exact; 3], [Exact; 3]) {
    let dd = d.norm2();
    let lin = |c: &Point| -> [Exact; 2] { [Point::dot(&(p - c), d), dd.clone()] };
    let quad = |c: &Point| -> [Exact; 3] {
        let pc = p - c;
        [
            pc.norm2(),
            Point::dot(&pc, d) * Exact::from_integer(2.into()),
            dd.clone(),
        ]
    };
    let (alpha, beta) = (lin(a), lin(b));
    let (ra, rb) = (quad(a), quad(b));
    let lhs = scale(&mul(&mul(&alpha, &alpha), &rb), &(n1 * n1));
    let rhs = scale(&mul(&mul(&beta, &beta), &ra), &(n2 * n2));
    (sub(&lhs, &rhs), ra, rb)
}

fn quadratic_at(c: &[Exact; 3], s: &CertifiedTime) -> Option<CertifiedTime> {
    let s2 = s.mul(s).ok()?;
    let v = CertifiedTime::rational(c[0].clone()) + s.scale(&c[1]) + s2.scale(&c[2]);
    Some(v)
}

/// The exact algebraic time of a beam's arrival at `q` when its chain has exactly one
/// refraction and starts at a point emitter; `(ua, ub)` brackets the ray's parameter.
pub(crate) fn single_refraction_time(
    scene: &Scene,
    beam: &Beam,
    events: &[Event],
    q: &Point,
    ua: f64,
    ub: f64,
) -> Option<CertifiedTime> {
    let LaunchKind::Point { apex, .. } = &beam.launch.kind else {
        return None;
    };
    let refr: Vec<usize> = (0..events.len())
        .filter(|&i| events[i].kind == EventKind::Refract)
        .collect();
    if refr.len() != 1 {
        return None;
    }
    let k = refr[0];
    let mirror = |p: Point, e: &Event| -> Point {
        if e.kind == EventKind::Reflect {
            let s = &scene.segments()[e.seg];
            reflect_point(&p, &s.a, &s.dir)
        } else {
            p
        }
    };
    let a = events[..k].iter().fold(apex.clone(), mirror);
    let b = events[k + 1..].iter().rev().fold(q.clone(), mirror);
    let e = &events[k];
    let seg = &scene.segments()[e.seg];
    let n1 = &scene.media()[e.medium_before].properties.index;
    let n2 = &scene.media()[e.medium_after].properties.index;
    // The vertex's parameter along the refracting line, enclosed by tracing.
    let u = F64Interval::new(ua, ub).ok()?;
    let r = trace(scene, &beam.launch, &events[..=k], &u)?;
    let (px, py) = seg.a.intervals();
    let (dx, dy) = seg.dir.intervals();
    let dd = F64Interval::from_exact(&seg.dir.norm2());
    let s = ((r.ox - px) * dx + (r.oy - py) * dy).div(&dd).ok()?;
    let pad = 1e-12 * (1.0 + s.lo().abs().max(s.hi().abs()));
    let lo = Exact::from_float(s.lo() - pad)?;
    let hi = Exact::from_float(s.hi() + pad)?;
    let (quartic, ra, rb) = fermat_quartic(&a, &b, &seg.a, &seg.dir, n1, n2);
    let root = CertifiedTime::polynomial_root(&quartic, &lo, &hi).ok()?;
    let la = quadratic_at(&ra, &root)?.sqrt().ok()?;
    let lb = quadratic_at(&rb, &root)?.sqrt().ok()?;
    Some(la.scale(n1) + lb.scale(n2))
}
