//! The streak image of the light in flight (position × time).

use super::tree::*;
use crate::line::wavefront::{WavefrontEvent, WavefrontTree};
use crate::line::world::World;
use crate::plot::*;
use crate::scalar::Scalar;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

// ---------------------------------------------------------------------------------------
// 5. Streak image

pub(crate) struct StreakFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
    /// Energy per (time row, position column).
    grid: Vec<Vec<f64>>,
    x_range: (f64, f64),
    t_range: (f64, f64),
}

impl StreakFigure<'_> {
    fn new<'a>(
        tree: &'a WavefrontTree,
        world: &'a World,
        (columns, rows): (usize, usize),
    ) -> StreakFigure<'a> {
        let (columns, rows) = (columns.clamp(8, 1000), rows.clamp(8, 1000));
        let nodes = &tree.nodes;
        let interfaces = world.interfaces();
        let x_range = (
            interfaces[0].position.to_f64(),
            interfaces[interfaces.len() - 1].position.to_f64(),
        );
        let x_range = if x_range.1 > x_range.0 {
            x_range
        } else {
            padded_range([x_range.0], 0.0)
        };
        let t_max = nodes
            .iter()
            .map(|n| n.time.to_f64())
            .fold(f64::NEG_INFINITY, f64::max);
        let t_min = nodes
            .iter()
            .map(|n| n.time.to_f64())
            .fold(f64::INFINITY, f64::min);
        let t_range = if t_max > t_min {
            (t_min, t_max)
        } else {
            (0.0, 1.0)
        };
        let mut grid = vec![vec![0.0; columns]; rows];
        // Travel segments: (x0, t0, x1, t1, energy at departure).
        let mut segments = Vec::new();
        let mut done = vec![false; nodes.len()];
        for n in nodes {
            if let Some(p) = n.parent {
                if p < nodes.len()
                    && !done[p]
                    && !matches!(n.event, WavefrontEvent::Observed { .. })
                {
                    done[p] = true;
                    let a = &nodes[p];
                    segments.push((
                        a.position.to_f64(),
                        a.time.to_f64(),
                        n.position.to_f64(),
                        n.time.to_f64(),
                        a.weight.to_f64(),
                    ));
                }
            }
        }
        let dt = (t_range.1 - t_range.0) / rows as f64;
        let dx = (x_range.1 - x_range.0) / columns as f64;
        let column = |x: f64| -> usize {
            let c = ((x - x_range.0) / dx).floor();
            if c.is_finite() {
                (c.max(0.0) as usize).min(columns - 1)
            } else {
                0
            }
        };
        // Each wavefront lights every cell it crosses during a time row, with its energy
        // times the fraction of the row it spends there.
        for (row, cells) in grid.iter_mut().enumerate() {
            let (r0, r1) = (
                t_range.0 + row as f64 * dt,
                t_range.0 + (row + 1) as f64 * dt,
            );
            for &(xa, ta, xb, tb, w) in &segments {
                let (lo, hi) = (ta.max(r0), tb.min(r1));
                if tb <= ta || hi <= lo {
                    continue;
                }
                let at = |t: f64| xa + (xb - xa) * (t - ta) / (tb - ta);
                let (ca, cb) = (column(at(lo)), column(at(hi)));
                let (ca, cb) = (ca.min(cb), ca.max(cb));
                let share = w * (hi - lo) / dt;
                for cell in &mut cells[ca..=cb] {
                    *cell += share;
                }
            }
        }
        StreakFigure {
            tree,
            world,
            grid,
            x_range,
            t_range,
        }
    }
}

impl Figure for StreakFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 800)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        root.draw(&Text::new(
            format!(
                "{}: streak image of the light in flight (up to {} bounces)",
                self.world.name(),
                self.tree.max_bounces
            ),
            (500, 12),
            anchored(22.0, HPos::Center, VPos::Top),
        ))?;
        let (main, side) = root.split_horizontally(850);
        let (x0, x1) = self.x_range;
        let (t0, t1) = self.t_range;
        let (fx, fy) = (axis_label(x1 - x0), axis_label(t1 - t0));
        let mut chart = ChartBuilder::on(&main)
            .margin(20)
            .margin_top(50)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, -t1..-t0)?;
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("position")
            .y_desc("time (optical path length) ↓")
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .x_label_formatter(&fx)
            .y_label_formatter(&|v| fy(&-*v))
            .draw()?;
        chart.draw_series(std::iter::once(Rectangle::new(
            [(x0, -t1), (x1, -t0)],
            heat_color(0.0).filled(),
        )))?;
        let max = self.grid.iter().flatten().copied().fold(0.0f64, f64::max);
        let rows = self.grid.len();
        let columns = self.grid.first().map_or(1, |r| r.len());
        let (dx, dt) = ((x1 - x0) / columns as f64, (t1 - t0) / rows as f64);
        if max > 0.0 {
            for (r, cells) in self.grid.iter().enumerate() {
                chart.draw_series(cells.iter().enumerate().filter(|(_, v)| **v > 0.0).map(
                    |(c, v)| {
                        let level = ((v / max).log10() + STREAK_DECADES) / STREAK_DECADES;
                        let (xa, ta) = (x0 + c as f64 * dx, t0 + r as f64 * dt);
                        Rectangle::new(
                            [(xa, -ta), (xa + dx, -(ta + dt))],
                            heat_color(level.max(0.02)).filled(),
                        )
                    },
                ))?;
            }
        } else {
            main.draw(&Text::new(
                "no light in flight: the world has no emitters",
                (425, 400),
                anchored(20.0, HPos::Center, VPos::Center).color(&WHITE),
            ))?;
        }
        for (i, f) in self.world.interfaces().iter().enumerate() {
            let x = f.position.to_f64();
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, -t0), (x, -t1)],
                WHITE.mix(0.3).stroke_width(1),
            )))?;
            chart.draw_series(std::iter::once(
                EmptyElement::at((x, -t0))
                    + Text::new(
                        format!("I{i}"),
                        (0, -4),
                        anchored(14.0, HPos::Center, VPos::Bottom),
                    ),
            ))?;
        }
        // Colour bar.
        let (bar_top, bar_bottom) = (90, 560);
        for y in bar_top..bar_bottom {
            let v = 1.0 - (y - bar_top) as f64 / (bar_bottom - bar_top) as f64;
            side.draw(&PathElement::new(
                vec![(20, y), (50, y)],
                heat_color(v).stroke_width(1),
            ))?;
        }
        for d in 0..=STREAK_DECADES as i32 {
            let y = bar_top + ((bar_bottom - bar_top) as f64 * d as f64 / STREAK_DECADES) as i32;
            let text = if d == 0 {
                format!("max = {}", float_label(max))
            } else {
                format!("max · 10{}", superscript(-d))
            };
            side.draw(&Text::new(
                text,
                (56, y),
                anchored(13.0, HPos::Left, VPos::Center),
            ))?;
        }
        for (k, line) in [
            "energy passing each",
            "position per time row",
            "(log scale; energy",
            "at departure)",
        ]
        .iter()
        .enumerate()
        {
            side.draw(&Text::new(
                *line,
                (12, 590 + 18 * k as i32),
                anchored(13.0, HPos::Left, VPos::Top).color(&BLACK.mix(0.75)),
            ))?;
        }
        Ok(())
    }
}

/// Draws a streak image: light in flight as a position × time heat map (time running down),
/// made from the wavefronts of `tree` (each carries its departure energy along its hop) on a
/// grid of `resolution` = (position columns, time rows), each clamped to 8..=1000. Colours are
/// logarithmic over four decades below the brightest cell.
///
/// # Example
/// ```
/// use tprf::{line::plot::plot_streak, parse_exact as q};
/// use tprf::line::{wavefront_tree, WorldSpec, Interface, Emitter};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .build().unwrap();
/// let tree = wavefront_tree(&world, 4, 1000).unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-streak-{}.svg", std::process::id()));
/// plot_streak(&path, &tree, &world, (100, 100)).unwrap();
/// assert!(std::fs::read_to_string(&path).unwrap().contains("streak image"));
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn plot_streak(
    target: impl ImageTarget,
    tree: &WavefrontTree,
    world: &World,
    resolution: (usize, usize),
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(target, &StreakFigure::new(tree, world, resolution))
}
