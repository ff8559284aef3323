//! Wavefront trees: the space–time lattice diagram and the abstract tree.

use super::world::*;
use crate::line::propagate::Direction;
use crate::line::wavefront::{WavefrontEvent, WavefrontNode, WavefrontTree};
use crate::line::world::{ScatteringKernel, World};
use crate::plot::*;
use crate::scalar::{Exact, Scalar};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

// ---------------------------------------------------------------------------------------
// 4. Wavefront trees

pub(crate) fn event_short(node: &WavefrontNode, world: &World) -> String {
    let at = exact_label(&node.position);
    match &node.event {
        WavefrontEvent::Emitted { emitter } => {
            let arrow = match node.direction {
                Direction::Left => "←",
                Direction::Right => "→",
            };
            format!("E{emitter}{arrow} @{at}")
        }
        WavefrontEvent::Reflected { .. } => format!("R@{at}"),
        WavefrontEvent::Transmitted { .. } => format!("T@{at}"),
        WavefrontEvent::Observed { observer } => {
            let name = world
                .observers()
                .get(*observer)
                .map(|o| o.name.clone())
                .unwrap_or_default();
            format!("seen by {name} @{at}")
        }
        WavefrontEvent::Escaped { .. } => format!("escaped @{at}"),
        WavefrontEvent::Held { .. } => format!("held @{at}"),
    }
}

pub(crate) fn check_tree(tree: &WavefrontTree) -> Result<(), PlotError> {
    for (i, n) in tree.nodes.iter().enumerate() {
        if let Some(p) = n.parent {
            if p >= i {
                return Err(invalid(
                    &format!("tree.nodes[{i}].parent"),
                    &format!("{p} does not come before the node; parents must precede children"),
                ));
            }
        }
    }
    Ok(())
}

pub(crate) struct SpaceTimeFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
}

impl Figure for SpaceTimeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1150, 850)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let (tree, world) = (self.tree, self.world);
        let nodes = &tree.nodes;
        root.draw(&Text::new(
            format!(
                "{}: wavefronts in space–time (up to {} bounces)",
                world.name(),
                tree.max_bounces
            ),
            (575, 12),
            anchored(24.0, HPos::Center, VPos::Top),
        ))?;
        let (main, side) = root.split_horizontally(880);
        let (x0, x1) = padded_range(
            world
                .interfaces()
                .iter()
                .map(|f| f.position.to_f64())
                .chain(nodes.iter().map(|n| n.position.to_f64())),
            0.08,
        );
        let times: Vec<f64> = nodes.iter().map(|n| n.time.to_f64()).collect();
        let t_min = times.iter().copied().fold(f64::INFINITY, f64::min);
        let t_max = times.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let (t_min, t_max) = if t_min.is_finite() && t_max > t_min {
            (t_min, t_max)
        } else if t_min.is_finite() {
            (t_min, t_min + 1.0)
        } else {
            (0.0, 1.0)
        };
        let pad = (t_max - t_min) * 0.04;
        let (fx, fy) = (axis_label(x1 - x0), axis_label(t_max - t_min));
        // y = −time, so time runs down the page.
        let mut chart = ChartBuilder::on(&main)
            .margin(20)
            .margin_top(50)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, -(t_max + pad)..-(t_min - 3.0 * pad))?;
        chart
            .configure_mesh()
            .x_desc("position")
            .y_desc("time (optical path length) ↓")
            .label_style(font(15.0))
            .axis_desc_style(font(17.0))
            .x_label_formatter(&fx)
            .y_label_formatter(&|v| fy(&-*v))
            .light_line_style(WHITE.mix(0.0))
            .bold_line_style(BLACK.mix(0.06))
            .draw()?;
        let top = -(t_min - 2.0 * pad);
        let bottom = -(t_max + pad);
        let mut keys: Vec<(Key, String)> = Vec::new();
        let mut labels: Vec<Label> = Vec::new();
        for (j, m) in world.media().iter().enumerate() {
            if m.index == Exact::from_integer(1.into()) {
                continue;
            }
            let a = world.interfaces()[j].position.to_f64();
            let b = world.interfaces()[j + 1].position.to_f64();
            chart.draw_series(std::iter::once(Rectangle::new(
                [(a, top), (b, bottom)],
                medium_fill(&m.index).filled(),
            )))?;
            let (x, y) = chart.backend_coord(&((a + b) / 2.0, bottom));
            labels.push(Label {
                text: format!("n = {}", exact_label(&m.index)),
                at: (x, y - 6),
                color: BLACK,
                h: HPos::Center,
                v: VPos::Bottom,
                size: 14.0,
                boxed: false,
                priority: 2,
            });
        }
        for (i, (f, kernel)) in world.interfaces().iter().zip(world.kernels()).enumerate() {
            let x = f.position.to_f64();
            let style = match kernel {
                ScatteringKernel::Scatter(_) => BLACK.mix(0.55).stroke_width(3),
                ScatteringKernel::Identity => BLACK.mix(0.3).stroke_width(1),
                ScatteringKernel::Escape => RGBColor(150, 20, 20).mix(0.6).stroke_width(4),
            };
            chart.draw_series(std::iter::once(PathElement::new(
                vec![(x, top), (x, bottom)],
                style,
            )))?;
            let (px, py) = chart.backend_coord(&(x, top));
            labels.push(Label {
                text: format!("I{i}"),
                at: (px, py - 4),
                color: BLACK,
                h: HPos::Center,
                v: VPos::Bottom,
                size: 14.0,
                boxed: false,
                priority: 0,
            });
        }
        let purple = RGBColor(120, 40, 160);
        for o in world.observers() {
            let x = o.position.to_f64();
            chart.draw_series(std::iter::once(DashedPathElement::new(
                vec![(x, top), (x, bottom)],
                6,
                5,
                purple.mix(0.6).stroke_width(1),
            )))?;
            let (px, py) = chart.backend_coord(&(x, top));
            labels.push(Label {
                text: o.name.clone(),
                at: (px, py + 4),
                color: purple,
                h: HPos::Center,
                v: VPos::Top,
                size: 14.0,
                boxed: true,
                priority: 1,
            });
        }
        // One travel segment per wavefront: from its event to the end of its hop (the first
        // child that is not an observer read; reads lie on the segment).
        let mut end: Vec<Option<usize>> = vec![None; nodes.len()];
        for n in nodes {
            if let Some(p) = n.parent {
                if !matches!(n.event, WavefrontEvent::Observed { .. }) && end[p].is_none() {
                    end[p] = Some(n.id.min(nodes.len() - 1));
                }
            }
        }
        let pt = |n: &WavefrontNode| (n.position.to_f64(), -n.time.to_f64());
        let label_weights = nodes.len() <= 160;
        let mut layers_seen = std::collections::BTreeSet::new();
        for (p, e) in end.iter().enumerate() {
            let Some(e) = e else { continue };
            let (a, b) = (pt(&nodes[p]), pt(&nodes[*e]));
            if a == b {
                continue; // e.g. a transmission out of the world, escaping where it is made
            }
            let k = nodes[p].bounces;
            let color = bounce_color(k);
            chart.draw_series(std::iter::once(PathElement::new(
                vec![a, b],
                color.stroke_width(2),
            )))?;
            layers_seen.insert(k);
            if label_weights {
                let f = 0.3;
                let m = (a.0 + (b.0 - a.0) * f, a.1 + (b.1 - a.1) * f);
                labels.push(Label {
                    text: exact_label(&nodes[p].weight),
                    at: chart.backend_coord(&m),
                    color,
                    h: HPos::Center,
                    v: VPos::Center,
                    size: 13.0,
                    boxed: true,
                    priority: 4,
                });
            }
        }
        for k in &layers_seen {
            keys.push((
                Key::Line(bounce_color(*k)),
                format!("wavefront, k = {k} bounces"),
            ));
        }
        // Events.
        let red = RGBColor(150, 20, 20);
        let (mut reads, mut escapes, mut held, mut emitted) = (0, 0, 0, 0);
        for n in nodes {
            let at = pt(n);
            match n.event {
                WavefrontEvent::Observed { .. } => {
                    reads += 1;
                    chart.draw_series(std::iter::once(TriangleMarker::new(
                        at,
                        7,
                        purple.filled(),
                    )))?;
                    if label_weights {
                        let (x, y) = chart.backend_coord(&at);
                        labels.push(Label {
                            text: exact_label(&n.weight),
                            at: (x - 10, y),
                            color: purple,
                            h: HPos::Right,
                            v: VPos::Center,
                            size: 13.0,
                            boxed: true,
                            priority: 3,
                        });
                    }
                }
                WavefrontEvent::Escaped { .. } => {
                    escapes += 1;
                    chart.draw_series(std::iter::once(Cross::new(at, 6, red.stroke_width(2))))?;
                }
                WavefrontEvent::Held { .. } => {
                    held += 1;
                    chart.draw_series(std::iter::once(Circle::new(
                        at,
                        5,
                        RGBColor(100, 100, 100).stroke_width(2),
                    )))?;
                }
                WavefrontEvent::Emitted { .. } => {
                    emitted += 1;
                    chart.draw_series(std::iter::once(Circle::new(
                        at,
                        7,
                        RGBColor(255, 200, 0).filled(),
                    )))?;
                }
                _ => {
                    chart.draw_series(std::iter::once(Circle::new(
                        at,
                        3,
                        bounce_color(n.bounces).filled(),
                    )))?;
                }
            }
        }
        place_labels(root, labels)?;
        if emitted > 0 {
            keys.push((Key::Dot(RGBColor(255, 200, 0)), "pulse emitted".to_string()));
        }
        if reads > 0 {
            keys.push((Key::Triangle(purple), "observer read".to_string()));
        }
        if escapes > 0 {
            keys.push((Key::Cross(red), "left the world".to_string()));
        }
        if held > 0 {
            keys.push((
                Key::Ring(RGBColor(100, 100, 100)),
                "bounce limit".to_string(),
            ));
        }
        if nodes.is_empty() {
            main.draw(&Text::new(
                "empty tree: the world has no emitters",
                (440, 425),
                anchored(22.0, HPos::Center, VPos::Center).color(&RED),
            ))?;
        }
        let notes = [
            "Numbers: energy of each",
            "wavefront as it departs,",
            "and energy each observer",
            "read (purple).",
        ];
        for (n, (key, text)) in keys.iter().enumerate() {
            draw_key(&side, key, text, (10, 80 + 26 * n as i32))?;
        }
        for (n, note) in notes.iter().enumerate() {
            side.draw(&Text::new(
                *note,
                (10, 100 + 26 * keys.len() as i32 + 19 * n as i32),
                anchored(13.0, HPos::Left, VPos::Top).color(&BLACK.mix(0.75)),
            ))?;
        }
        Ok(())
    }
}

/// Draws a wavefront tree as a space–time (lattice) diagram: x = position, time running down.
/// Each wavefront is a segment from the event that made it to the end of its hop, coloured by
/// its bounce count and labelled with its energy as a fraction; observer reads are purple
/// triangles labelled with the energy read; escapes are crosses, wavefronts held at the bounce
/// limit hollow circles. Interfaces and observers are drawn as vertical lines. Legible up to
/// about 4 bounces; weights are not printed above 160 nodes.
///
/// # Example
/// ```
/// use tprf::{line::plot::plot_wavefront_tree, parse_exact as q};
/// use tprf::line::{wavefront_tree, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let tree = wavefront_tree(&world, 2, 1000).unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-st-{}.svg", std::process::id()));
/// plot_wavefront_tree(&path, &tree, &world).unwrap();
/// assert!(std::fs::read_to_string(&path).unwrap().contains("1/4"));
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn plot_wavefront_tree(
    target: impl ImageTarget,
    tree: &WavefrontTree,
    world: &World,
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(target, &SpaceTimeFigure { tree, world })
}

pub(crate) struct AbstractTreeFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
    /// Node ids shown, with (depth, slot centre).
    layout: Vec<(usize, usize, f64)>,
    /// Nodes whose children are not shown.
    elided: Vec<usize>,
    slots: usize,
    depth: usize,
}

pub(crate) const BOX_W: i32 = 150;
pub(crate) const BOX_H: i32 = 44;
pub(crate) const SLOT_W: i32 = 162;
pub(crate) const ROW_H: i32 = 92;

impl AbstractTreeFigure<'_> {
    fn new<'a>(
        tree: &'a WavefrontTree,
        world: &'a World,
        max_generations: usize,
    ) -> AbstractTreeFigure<'a> {
        let n = tree.nodes.len();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        let mut roots = Vec::new();
        for node in &tree.nodes {
            match node.parent {
                Some(p) if p < n => children[p].push(node.id.min(n - 1)),
                _ => roots.push(node.id.min(n - 1)),
            }
        }
        let placed = TreeLayout::of(children, &roots, max_generations);
        AbstractTreeFigure {
            tree,
            world,
            layout: placed.layout,
            elided: placed.elided,
            slots: placed.slots,
            depth: placed.depth,
        }
    }

    fn centre(&self, depth: usize, slot: f64) -> (i32, i32) {
        (
            40 + SLOT_W / 2 + (slot * SLOT_W as f64).round() as i32,
            90 + BOX_H / 2 + depth as i32 * ROW_H,
        )
    }
}

impl Figure for AbstractTreeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let w = (self.slots as i32 * SLOT_W + 80).max(900);
        let h = 90 + self.depth as i32 * ROW_H + BOX_H + 50;
        (w as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let (w, _) = self.size();
        root.draw(&Text::new(
            format!(
                "{}: wavefront tree, first {} generations",
                self.world.name(),
                self.depth
            ),
            (w as i32 / 2, 16),
            anchored(24.0, HPos::Center, VPos::Top),
        ))?;
        root.draw(&Text::new(
            "E: emission, R/T: reflected/transmitted at position, t: time, w: energy, k: bounces; purple: observer reads; \"…\": subtree not shown",
            (w as i32 / 2, 50),
            anchored(13.0, HPos::Center, VPos::Top).color(&BLACK.mix(0.7)),
        ))?;
        if self.layout.is_empty() {
            root.draw(&Text::new(
                "empty tree: the world has no emitters",
                (w as i32 / 2, 120),
                anchored(22.0, HPos::Center, VPos::Center).color(&RED),
            ))?;
            return Ok(());
        }
        let mut position: Vec<Option<(i32, i32)>> = vec![None; self.tree.nodes.len()];
        for &(id, depth, slot) in &self.layout {
            position[id] = Some(self.centre(depth, slot));
        }
        for &(id, _, _) in &self.layout {
            let node = &self.tree.nodes[id];
            if let (Some(p), Some((cx, cy))) = (node.parent, position[id]) {
                if let Some((px, py)) = position[p] {
                    root.draw(&PathElement::new(
                        vec![(px, py + BOX_H / 2), (cx, cy - BOX_H / 2)],
                        BLACK.mix(0.45).stroke_width(1),
                    ))?;
                }
            }
        }
        let purple = RGBColor(120, 40, 160);
        for &(id, _, _) in &self.layout {
            let node = &self.tree.nodes[id];
            let Some((cx, cy)) = position[id] else {
                continue;
            };
            let observed = matches!(node.event, WavefrontEvent::Observed { .. });
            let border = if observed {
                purple
            } else {
                bounce_color(node.bounces)
            };
            let fill = if observed {
                RGBColor(240, 228, 250)
            } else {
                WHITE
            };
            let (a, b) = (
                (cx - BOX_W / 2, cy - BOX_H / 2),
                (cx + BOX_W / 2, cy + BOX_H / 2),
            );
            root.draw(&Rectangle::new([a, b], fill.filled()))?;
            root.draw(&Rectangle::new([a, b], border.stroke_width(2)))?;
            let line1 = format!("{}  k={}", event_short(node, self.world), node.bounces);
            let line2 = format!(
                "t={}, w={}",
                exact_label(&node.time),
                exact_label(&node.weight)
            );
            for (k, line) in [line1, line2].into_iter().enumerate() {
                root.draw(&Text::new(
                    line,
                    (cx, cy - 10 + 20 * k as i32),
                    anchored(13.0, HPos::Center, VPos::Center),
                ))?;
            }
            if self.elided.contains(&id) {
                root.draw(&Text::new(
                    "…",
                    (cx, cy + BOX_H / 2 + 4),
                    anchored(18.0, HPos::Center, VPos::Top),
                ))?;
            }
        }
        Ok(())
    }
}

/// Draws a wavefront tree as an abstract tree: one box per node, "R@1  k=1" over
/// "t=5/2, w=1/4", one row per generation, children under their parent. Shows the first
/// `max_generations` generations below the emissions; deeper subtrees are marked "…".
/// The image grows with the number of leaves; keep `max_generations` ≤ 4 for legibility.
///
/// # Example
/// ```
/// use tprf::{line::plot::plot_wavefront_tree_abstract, parse_exact as q};
/// use tprf::line::{wavefront_tree, WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let tree = wavefront_tree(&world, 3, 1000).unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-tree-{}.svg", std::process::id()));
/// plot_wavefront_tree_abstract(&path, &tree, &world, 3).unwrap();
/// assert!(std::fs::read_to_string(&path).unwrap().contains("R@1"));
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn plot_wavefront_tree_abstract(
    target: impl ImageTarget,
    tree: &WavefrontTree,
    world: &World,
    max_generations: usize,
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(
        target,
        &AbstractTreeFigure::new(tree, world, max_generations),
    )
}
