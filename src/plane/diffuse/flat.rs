//! The observers as the `f64` diffuse integrators see them (the panel model in
//! [`super::multi`] and the nested two-bounce layer in [`super::nested`]): position, first
//! channel, meter, the directions at which the weighting jumps or kinks, and the
//! classification of an arriving direction into a channel and a sensitivity factor.

use super::single::Meter;
use crate::plane::geometry::Point;
use crate::plane::observer::{Definition, Observer};
use crate::plane::scene::Scene;
use crate::scalar::exact_to_f64;

type V = [f64; 2];

fn f2(p: &Point) -> V {
    let (x, y) = p.to_f64();
    [x, y]
}

/// One observer as the last leg sees it.
pub(crate) struct FlatObserver {
    pub(crate) pos: V,
    first_channel: usize,
    pub(crate) meter: Meter,
    /// Directions through the observer at which its weighting jumps or kinks.
    pub(crate) cut_dirs: Vec<V>,
    observer: Observer,
}

impl FlatObserver {
    /// The channel and the sensitivity factor for light coming from `omega`.
    pub(crate) fn classify(&self, omega: V) -> Option<(usize, f64)> {
        let w = Point::from_f64(omega[0], omega[1])?;
        match &self.observer {
            Observer::Point(po) => {
                if po.definition == Definition::Cosine {
                    if let Some(n) = &po.normal {
                        let n = f2(n);
                        if n[0] * omega[0] + n[1] * omega[1] <= 0.0 {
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

/// Every observer of the scene, in order, and the number of channels they read (a camera
/// reads one per pixel).
pub(crate) fn flat_observers(scene: &Scene) -> (Vec<FlatObserver>, usize) {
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
        observers.push(FlatObserver {
            pos,
            first_channel: channels,
            meter,
            cut_dirs,
            observer: o.clone(),
        });
        channels += o.channels();
    }
    (observers, channels)
}
