//! Where the beams start: one exact fan per emitter, split at the axis directions.

use crate::plane::chain::{Launch, LaunchKind};
use crate::plane::emitter::EmitterShape;
use crate::plane::fan::{ExactFan, Window};
use crate::plane::geometry::{cross_sign, dot_sign, Point};
use crate::plane::scene::Scene;
use crate::scalar::{exact_to_f64, Exact};
use num_traits::Zero;
use std::cmp::Ordering;

const AXES: [(i64, i64); 4] = [(1, 0), (0, 1), (-1, 0), (0, -1)];

/// Four directions a quarter turn apart that cut a point emitter's full turn into wedges:
/// the axes, turned by a small rational rotation if an observer lies on one of them (so that
/// no observer sits on the seam between two wedges and reads half of one ray from each).
fn split_directions(scene: &Scene, apex: &Point) -> [Point; 4] {
    for k in 0..64i64 {
        // tan(θ/2) = k/997: the direction (1 − t², 2t), scaled to integers.
        let (a, b) = (997 * 997 - k * k, 2 * 997 * k);
        let dirs = [
            Point::new_i(a, b),
            Point::new_i(-b, a),
            Point::new_i(-a, -b),
            Point::new_i(b, -a),
        ];
        let clear = scene.observers().iter().all(|o| {
            let v = o.position() - apex;
            dirs.iter().all(|d| {
                !(cross_sign(d, &v) == Ordering::Equal && dot_sign(d, &v) == Ordering::Greater)
            })
        });
        if clear {
            return dirs;
        }
    }
    AXES.map(|(x, y)| Point::new_i(x, y))
}

/// The wedges (each under a half turn) of every emitter.
pub(super) fn launches(scene: &Scene) -> Vec<(Launch, ExactFan)> {
    let mut out = Vec::new();
    for (i, e) in scene.emitters().iter().enumerate() {
        let medium = scene.emitter_media()[i];
        let index = scene.media()[medium].properties.index.clone();
        let energy = exact_to_f64(&e.energy);
        let point_fan = |apex: &Point, d0: &Point, d1: &Point| ExactFan {
            o0: apex.clone(),
            o1: apex.clone(),
            e0: d0.clone(),
            e1: d1.clone(),
            parallel: false,
            window: None,
            index: index.clone(),
            k0: Exact::zero(),
            k1: Exact::zero(),
        };
        match &e.shape {
            EmitterShape::Point { position } => {
                let density = energy / (2.0 * std::f64::consts::PI);
                let axes = split_directions(scene, position);
                for k in 0..4 {
                    let d0 = axes[k].clone();
                    let d1 = axes[(k + 1) % 4].clone();
                    out.push((
                        Launch {
                            emitter: i,
                            kind: LaunchKind::Point {
                                apex: position.clone(),
                                d0: d0.clone(),
                                d1: d1.clone(),
                            },
                            medium,
                            density,
                            density_exact: None,
                        },
                        point_fan(position, &d0, &d1),
                    ));
                }
            }
            EmitterShape::Cone { position, from, to } => {
                // Cut the window at the axis directions inside it.
                let mut dirs = vec![from.clone()];
                let mut axes: Vec<Point> = AXES
                    .iter()
                    .map(|&(x, y)| Point::new_i(x, y))
                    .filter(|a| {
                        crate::plane::observer::ccw_angle_cmp(from, from, a) == Ordering::Less
                            && crate::plane::observer::ccw_angle_cmp(from, a, to) == Ordering::Less
                    })
                    .collect();
                axes.sort_by(|a, b| crate::plane::observer::ccw_angle_cmp(from, a, b));
                dirs.extend(axes);
                dirs.push(to.clone());
                let angle = |a: &Point, b: &Point| {
                    let (ax, ay) = a.to_f64();
                    let (bx, by) = b.to_f64();
                    let t = (ax * by - ay * bx).atan2(ax * bx + ay * by);
                    if t < 0.0 {
                        t + 2.0 * std::f64::consts::PI
                    } else {
                        t
                    }
                };
                let total: f64 = dirs.windows(2).map(|w| angle(&w[0], &w[1])).sum();
                let density = if total > 0.0 { energy / total } else { 0.0 };
                for w in dirs.windows(2) {
                    out.push((
                        Launch {
                            emitter: i,
                            kind: LaunchKind::Point {
                                apex: position.clone(),
                                d0: w[0].clone(),
                                d1: w[1].clone(),
                            },
                            medium,
                            density,
                            density_exact: None,
                        },
                        point_fan(position, &w[0], &w[1]),
                    ));
                }
            }
            EmitterShape::Collimated {
                from,
                to,
                direction,
            } => {
                let d = to - from;
                let side = cross_sign(&d, direction);
                out.push((
                    Launch {
                        emitter: i,
                        kind: LaunchKind::Parallel {
                            o0: from.clone(),
                            o1: to.clone(),
                            dir: direction.clone(),
                        },
                        medium,
                        density: energy,
                        density_exact: Some(e.energy.clone()),
                    },
                    ExactFan {
                        o0: from.clone(),
                        o1: to.clone(),
                        e0: direction.clone(),
                        e1: direction.clone(),
                        parallel: true,
                        window: Some(Window {
                            p: from.clone(),
                            d,
                            side,
                            seg: None,
                        }),
                        index,
                        k0: Exact::zero(),
                        k1: Exact::zero(),
                    },
                ));
            }
        }
    }
    out
}
