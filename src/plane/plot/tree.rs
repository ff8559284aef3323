//! The beam tree as an abstract tree (the 2D counterpart of the 1D wavefront-tree figure):
//! one box per beam, children under their parent.

use crate::plane::render::BeamTree;
use crate::plane::scene::Scene;
use crate::plot::{anchored, bounce_color, float_label, DrawErr, Figure, TreeLayout};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

const BOX_W: i32 = 170;
const BOX_H: i32 = 58;
const SLOT_W: i32 = 182;
const ROW_H: i32 = 104;

/// One beam of the tree, gathered from its legs.
#[derive(Debug, Clone)]
pub(super) struct BeamNode {
    pub id: u64,
    pub parent: Option<u64>,
    pub bounces: u32,
    /// The last segment of its chain (its window), `None` for a beam at the emitter.
    pub window: Option<usize>,
    /// The energy that left the window (the sum of its legs').
    pub energy: f64,
    /// The segments its legs meet (`None`: out of the world), in order of the legs.
    pub hits: Vec<Option<usize>>,
}

/// The beams of a recorded tree, in the order of their first leg.
pub(super) fn beam_nodes(tree: &BeamTree) -> Vec<BeamNode> {
    let mut out: Vec<BeamNode> = Vec::new();
    let mut index = std::collections::HashMap::new();
    for leg in &tree.legs {
        let k = *index.entry(leg.beam).or_insert_with(|| {
            out.push(BeamNode {
                id: leg.beam,
                parent: leg.parent,
                bounces: leg.bounces,
                window: leg.chain.last().copied(),
                energy: 0.0,
                hits: Vec::new(),
            });
            out.len() - 1
        });
        out[k].energy += leg.energy;
        out[k].hits.push(leg.hit);
    }
    out
}

pub(super) struct BeamTreeFigure<'a> {
    scene: &'a Scene,
    nodes: Vec<BeamNode>,
    /// (node index, depth, slot centre) of the nodes shown.
    layout: Vec<(usize, usize, f64)>,
    /// Nodes whose children are not shown.
    elided: Vec<usize>,
    slots: usize,
    depth: usize,
    truncated: bool,
}

impl<'a> BeamTreeFigure<'a> {
    pub(super) fn new(scene: &'a Scene, tree: &BeamTree, max_generations: usize) -> Self {
        let nodes = beam_nodes(tree);
        let position: std::collections::HashMap<u64, usize> =
            nodes.iter().enumerate().map(|(i, n)| (n.id, i)).collect();
        let mut children = vec![Vec::new(); nodes.len()];
        let mut roots = Vec::new();
        for (i, n) in nodes.iter().enumerate() {
            match n.parent.and_then(|p| position.get(&p)) {
                Some(&p) => children[p].push(i),
                None => roots.push(i),
            }
        }
        let placed = TreeLayout::of(children, &roots, max_generations);
        BeamTreeFigure {
            scene,
            layout: placed.layout,
            elided: placed.elided,
            slots: placed.slots,
            depth: placed.depth,
            nodes,
            truncated: tree.truncated,
        }
    }

    fn centre(&self, depth: usize, slot: f64) -> (i32, i32) {
        (
            40 + SLOT_W / 2 + (slot * SLOT_W as f64).round() as i32,
            104 + BOX_H / 2 + depth as i32 * ROW_H,
        )
    }

    fn seg_name(&self, k: Option<usize>) -> String {
        match k {
            Some(k) => self
                .scene
                .segments()
                .get(k)
                .map_or_else(|| format!("#{k}"), |s| s.name.clone()),
            None => "out".to_string(),
        }
    }
}

impl Figure for BeamTreeFigure<'_> {
    fn size(&self) -> (u32, u32) {
        let w = (self.slots as i32 * SLOT_W + 80).max(900);
        let h = 104 + self.depth as i32 * ROW_H + BOX_H + 50;
        (w as u32, h as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let (w, _) = self.size();
        root.draw(&Text::new(
            format!(
                "{}: beam tree, first {} generations{}",
                self.scene.name(),
                self.depth,
                if self.truncated {
                    " (recording truncated)"
                } else {
                    ""
                }
            ),
            (w as i32 / 2, 16),
            anchored(24.0, HPos::Center, VPos::Top),
        ))?;
        for (k, line) in [
            "a box per beam: the segment it leaves (\"emitter\" at the source), k: bounces, E: energy leaving it;",
            "→ the segments its sub-beams meet (out: leaves the world); \"…\": subtree not shown",
        ]
        .into_iter()
        .enumerate()
        {
            root.draw(&Text::new(
                line,
                (w as i32 / 2, 48 + 17 * k as i32),
                anchored(13.0, HPos::Center, VPos::Top).color(&BLACK.mix(0.7)),
            ))?;
        }
        if self.layout.is_empty() {
            root.draw(&Text::new(
                "empty tree: no beam was recorded",
                (w as i32 / 2, 130),
                anchored(22.0, HPos::Center, VPos::Center).color(&RED),
            ))?;
            return Ok(());
        }
        let mut position: Vec<Option<(i32, i32)>> = vec![None; self.nodes.len()];
        for &(i, depth, slot) in &self.layout {
            position[i] = Some(self.centre(depth, slot));
        }
        let index: std::collections::HashMap<u64, usize> = self
            .nodes
            .iter()
            .enumerate()
            .map(|(i, n)| (n.id, i))
            .collect();
        for &(i, _, _) in &self.layout {
            let parent = self.nodes[i].parent.and_then(|p| index.get(&p));
            if let (Some(&p), Some((cx, cy))) = (parent, position[i]) {
                if let Some((px, py)) = position[p] {
                    root.draw(&PathElement::new(
                        vec![(px, py + BOX_H / 2), (cx, cy - BOX_H / 2)],
                        BLACK.mix(0.45).stroke_width(1),
                    ))?;
                }
            }
        }
        for &(i, _, _) in &self.layout {
            let n = &self.nodes[i];
            let Some((cx, cy)) = position[i] else {
                continue;
            };
            let (a, b) = (
                (cx - BOX_W / 2, cy - BOX_H / 2),
                (cx + BOX_W / 2, cy + BOX_H / 2),
            );
            root.draw(&Rectangle::new([a, b], WHITE.filled()))?;
            root.draw(&Rectangle::new(
                [a, b],
                bounce_color(n.bounces).stroke_width(2),
            ))?;
            let from = match n.window {
                Some(_) => self.seg_name(n.window),
                None => "emitter".to_string(),
            };
            let mut hits: Vec<String> = Vec::new();
            for h in &n.hits {
                let s = self.seg_name(*h);
                if hits.last() != Some(&s) {
                    hits.push(s);
                }
            }
            let mut to = hits.join(", ");
            if to.chars().count() > 26 {
                to = to.chars().take(25).collect::<String>() + "…";
            }
            let lines = [
                format!("#{} {}  k={}", n.id, from, n.bounces),
                format!("E={}", float_label(n.energy)),
                format!("→ {to}"),
            ];
            for (k, line) in lines.into_iter().enumerate() {
                root.draw(&Text::new(
                    line,
                    (cx, cy - 18 + 18 * k as i32),
                    anchored(12.0, HPos::Center, VPos::Center),
                ))?;
            }
            if self.elided.contains(&i) {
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
