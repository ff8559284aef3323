//! The arithmetic the ray-chain evaluator is generic over: `f64` intervals for speed, dyadic
//! intervals at a chosen precision for refinement. Both are the shared enclosures of
//! [`crate::numerics::interval`]; this is only the adapter that lets one evaluator run on
//! either.

use super::scene::Scene;
use crate::numerics::interval::{BigInterval, F64Interval};
use crate::scalar::Exact;
use std::cmp::Ordering;

/// The unit normal `(−s_y, s_x)/|s|` of a direction `s`, `None` when undecided.
pub(crate) fn unit_normal<N: Num>(sx: &N, sy: &N) -> Option<(N, N)> {
    let slen = sx.square().add(&sy.square()).sqrt()?;
    Some((sy.neg().div(&slen)?, sx.div(&slen)?))
}

/// An enclosure type the chain evaluator can compute with.
pub(crate) trait Num: Clone + Send + Sync + std::fmt::Debug {
    /// What builds constants (the precision for dyadic intervals).
    type Ctx: Copy + Send + Sync;
    /// An enclosure of an exact rational.
    fn exact(ctx: Self::Ctx, x: &Exact) -> Self;
    /// An enclosure of `x`, given a cached `f64` enclosure `iv` of it (used as is where the
    /// type is `f64`-based, so no rational is converted on hot paths).
    fn cached(ctx: Self::Ctx, iv: F64Interval, x: &Exact) -> Self {
        let _ = iv;
        Self::exact(ctx, x)
    }
    /// An enclosure of a small integer.
    fn int(ctx: Self::Ctx, x: i64) -> Self {
        Self::exact(ctx, &Exact::from_integer(x.into()))
    }
    /// The context this value was built with.
    fn ctx(&self) -> Self::Ctx;
    /// An enclosure of "unknown" (the whole line), if the type has one.
    fn entire(ctx: Self::Ctx) -> Option<Self>;
    fn add(&self, o: &Self) -> Self;
    fn sub(&self, o: &Self) -> Self;
    fn mul(&self, o: &Self) -> Self;
    fn neg(&self) -> Self;
    /// `None` when the divisor's enclosure contains zero.
    fn div(&self, o: &Self) -> Option<Self>;
    /// `None` when the argument is entirely negative.
    fn sqrt(&self) -> Option<Self>;
    /// The sign of every point, `None` when the enclosure contains zero.
    fn sign(&self) -> Option<Ordering>;
    /// Outward `f64` bounds.
    fn bounds(&self) -> (f64, f64);
    /// The smallest enclosure of both.
    fn hull(&self, o: &Self) -> Self;
    fn square(&self) -> Self {
        self.mul(self)
    }
    fn abs(&self) -> Self {
        match self.sign() {
            Some(Ordering::Less) => self.neg(),
            Some(_) => self.clone(),
            None => {
                let z = Self::int(self.ctx(), 0);
                self.hull(&self.neg()).hull(&z).max_zero()
            }
        }
    }
    /// The enclosure clipped below at 0 (for quantities known to be ≥ 0).
    fn max_zero(&self) -> Self;
    /// Segment `seg`'s unit front normal from its direction `(sx, sy)`: [`unit_normal`],
    /// read from the scene's cache for the `f64` types (the same values).
    fn seg_normal(scene: &Scene, seg: usize, sx: &Self, sy: &Self) -> Option<(Self, Self)> {
        let _ = (scene, seg);
        unit_normal(sx, sy)
    }
    fn mid(&self) -> f64 {
        let (lo, hi) = self.bounds();
        if lo == hi {
            lo
        } else {
            lo / 2.0 + hi / 2.0
        }
    }
}

impl Num for F64Interval {
    type Ctx = ();
    fn exact(_: (), x: &Exact) -> Self {
        F64Interval::from_exact(x)
    }
    fn cached(_: (), iv: F64Interval, _: &Exact) -> Self {
        iv
    }
    fn int(_: (), x: i64) -> Self {
        let v = x as f64;
        if v as i64 == x {
            F64Interval::point(v)
                .unwrap_or_else(|_| F64Interval::from_exact(&Exact::from_integer(x.into())))
        } else {
            F64Interval::from_exact(&Exact::from_integer(x.into()))
        }
    }
    fn ctx(&self) {}
    fn entire(_: ()) -> Option<Self> {
        Some(F64Interval::ENTIRE)
    }
    fn add(&self, o: &Self) -> Self {
        *self + *o
    }
    fn sub(&self, o: &Self) -> Self {
        *self - *o
    }
    fn mul(&self, o: &Self) -> Self {
        *self * *o
    }
    fn neg(&self) -> Self {
        -*self
    }
    fn div(&self, o: &Self) -> Option<Self> {
        F64Interval::div(self, o).ok()
    }
    fn sqrt(&self) -> Option<Self> {
        F64Interval::sqrt(self).ok()
    }
    fn sign(&self) -> Option<Ordering> {
        F64Interval::sign(self)
    }
    fn bounds(&self) -> (f64, f64) {
        (self.lo(), self.hi())
    }
    fn hull(&self, o: &Self) -> Self {
        F64Interval::hull(self, o)
    }
    fn square(&self) -> Self {
        F64Interval::square(self)
    }
    fn max_zero(&self) -> Self {
        F64Interval::new(self.lo().max(0.0), self.hi().max(0.0)).unwrap_or(*self)
    }
    fn seg_normal(scene: &Scene, seg: usize, _: &Self, _: &Self) -> Option<(Self, Self)> {
        scene.trace_cache().normals_iv[seg]
    }
}

/// Plain `f64`: not certified, for energies and weights (where an estimate is what is asked
/// for) over long chains, where interval enclosures widen with every bounce.
impl Num for f64 {
    type Ctx = ();
    fn exact(_: (), x: &Exact) -> Self {
        crate::scalar::exact_to_f64(x)
    }
    fn cached(_: (), iv: F64Interval, _: &Exact) -> Self {
        iv.midpoint()
    }
    fn int(_: (), x: i64) -> Self {
        x as f64
    }
    fn ctx(&self) {}
    fn entire(_: ()) -> Option<Self> {
        Some(f64::NAN)
    }
    fn add(&self, o: &Self) -> Self {
        self + o
    }
    fn sub(&self, o: &Self) -> Self {
        self - o
    }
    fn mul(&self, o: &Self) -> Self {
        self * o
    }
    fn neg(&self) -> Self {
        -self
    }
    fn div(&self, o: &Self) -> Option<Self> {
        (*o != 0.0).then(|| self / o)
    }
    fn sqrt(&self) -> Option<Self> {
        Some(self.max(0.0).sqrt())
    }
    fn sign(&self) -> Option<Ordering> {
        self.partial_cmp(&0.0)
    }
    fn bounds(&self) -> (f64, f64) {
        (*self, *self)
    }
    fn hull(&self, _: &Self) -> Self {
        *self
    }
    fn max_zero(&self) -> Self {
        self.max(0.0)
    }
    fn seg_normal(scene: &Scene, seg: usize, _: &Self, _: &Self) -> Option<(Self, Self)> {
        scene.trace_cache().normals_f64[seg]
    }
}

/// A dyadic interval together with the precision its operations round to.
#[derive(Debug, Clone)]
pub(crate) struct Big {
    pub(crate) v: BigInterval,
    pub(crate) prec: u64,
}

impl Num for Big {
    type Ctx = u64;
    fn exact(prec: u64, x: &Exact) -> Self {
        Big {
            v: BigInterval::from_exact(x, prec),
            prec,
        }
    }
    fn ctx(&self) -> u64 {
        self.prec
    }
    fn entire(_: u64) -> Option<Self> {
        None
    }
    fn add(&self, o: &Self) -> Self {
        Big {
            v: self.v.add(&o.v, self.prec),
            prec: self.prec,
        }
    }
    fn sub(&self, o: &Self) -> Self {
        Big {
            v: self.v.sub(&o.v, self.prec),
            prec: self.prec,
        }
    }
    fn mul(&self, o: &Self) -> Self {
        Big {
            v: self.v.mul(&o.v, self.prec),
            prec: self.prec,
        }
    }
    fn neg(&self) -> Self {
        Big {
            v: self.v.neg(),
            prec: self.prec,
        }
    }
    fn div(&self, o: &Self) -> Option<Self> {
        Some(Big {
            v: self.v.div(&o.v, self.prec).ok()?,
            prec: self.prec,
        })
    }
    fn sqrt(&self) -> Option<Self> {
        Some(Big {
            v: self.v.sqrt(self.prec).ok()?,
            prec: self.prec,
        })
    }
    fn sign(&self) -> Option<Ordering> {
        self.v.sign()
    }
    fn bounds(&self) -> (f64, f64) {
        self.v.to_f64_bounds()
    }
    fn hull(&self, o: &Self) -> Self {
        Big {
            v: self.v.hull(&o.v),
            prec: self.prec,
        }
    }
    fn square(&self) -> Self {
        Big {
            v: self.v.square(self.prec),
            prec: self.prec,
        }
    }
    fn max_zero(&self) -> Self {
        let zero = BigInterval::from_exact(&Exact::from_integer(0.into()), self.prec);
        match self.v.sign() {
            Some(Ordering::Less) => Big {
                v: zero,
                prec: self.prec,
            },
            Some(_) => self.clone(),
            None => Big {
                v: zero.hull(&BigInterval::point(self.v.hi().clone())),
                prec: self.prec,
            },
        }
    }
}
