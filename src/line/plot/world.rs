//! The 1D world diagram.

use crate::line::world::{Coefficients, ScatteringKernel, World};
use crate::plot::*;
use crate::scalar::{Exact, Scalar};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

// ---------------------------------------------------------------------------------------
// 3. World diagram

pub(crate) struct WorldFigure<'a> {
    world: &'a World,
}

pub(crate) const WORLD_W: i32 = 1200;
pub(crate) const WORLD_H: i32 = 500;
pub(crate) const LINE_Y: i32 = 270;
pub(crate) const CELL_TOP: i32 = 180;
pub(crate) const CELL_BOTTOM: i32 = 360;

/// The shade of a medium: near-white for index 1, bluer for larger contrast.
pub(crate) fn medium_fill(index: &Exact) -> RGBColor {
    let n = index.to_f64();
    if n == 1.0 {
        return RGBColor(250, 252, 255);
    }
    let t = ((n - 1.0).abs() / 1.5).clamp(0.15, 1.0);
    let mix = |c: f64| (255.0 - t * (255.0 - c)).round() as u8;
    RGBColor(mix(110.0), mix(160.0), mix(235.0))
}

pub(crate) fn coefficient_text(arrow: &str, c: &Coefficients) -> String {
    format!(
        "{arrow} R = {}, T = {}",
        exact_label(&c.reflectance),
        exact_label(&c.transmittance)
    )
}

/// The label lines of an interface, top to bottom.
pub(crate) fn interface_lines(
    index: usize,
    kernel: &ScatteringKernel,
    fresnel: bool,
) -> Vec<String> {
    let mut lines = vec![format!("I{index}")];
    match kernel {
        ScatteringKernel::Scatter(sides) => {
            let (from_left, from_right) = (&sides.minus, &sides.plus);
            if fresnel {
                lines.push("Fresnel".to_string());
            }
            if from_left == from_right {
                lines.push(format!("R = {}", exact_label(&from_left.reflectance)));
                lines.push(format!("T = {}", exact_label(&from_left.transmittance)));
            } else {
                lines.push(coefficient_text("→", from_left));
                lines.push(coefficient_text("←", from_right));
            }
        }
        ScatteringKernel::Identity => lines.push("virtual".to_string()),
        ScatteringKernel::Escape => {
            lines.push("boundary".to_string());
            lines.push("(S = 0)".to_string());
        }
    }
    lines
}

pub(crate) fn arrow<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    from: (i32, i32),
    to: (i32, i32),
    color: RGBColor,
) -> Result<(), DrawErr> {
    root.draw(&PathElement::new(vec![from, to], color.stroke_width(3)))?;
    let dir = if to.0 >= from.0 { 1 } else { -1 };
    root.draw(&Polygon::new(
        vec![
            (to.0 + 4 * dir, to.1),
            (to.0 - 8 * dir, to.1 - 6),
            (to.0 - 8 * dir, to.1 + 6),
        ],
        color.filled(),
    ))?;
    Ok(())
}

/// Where the world diagram draws each position: to scale when the marks (interfaces,
/// emitters, observers) are far enough apart, else blended towards equal spacing, keeping
/// their order.
pub(crate) struct PositionScale {
    /// Sorted distinct mark positions and their pixels.
    marks: Vec<(f64, f64)>,
    /// Whether positions are drawn to scale.
    to_scale: bool,
}

impl PositionScale {
    fn new(world: &World, left: i32, right: i32, min_gap: f64) -> Self {
        let mut xs: Vec<f64> = world
            .interfaces()
            .iter()
            .map(|f| f.position.to_f64())
            .chain(world.emitters().iter().map(|e| e.position.to_f64()))
            .chain(world.observers().iter().map(|o| o.position.to_f64()))
            .collect();
        xs.sort_by(f64::total_cmp);
        xs.dedup();
        let (l, r) = (left as f64, right as f64);
        if xs.len() < 2 {
            let x = xs.first().copied().unwrap_or(0.0);
            return Self {
                marks: vec![(x, (l + r) / 2.0)],
                to_scale: true,
            };
        }
        let (x0, x1) = (xs[0], xs[xs.len() - 1]);
        let n = (xs.len() - 1) as f64;
        let at = |alpha: f64| -> Vec<(f64, f64)> {
            xs.iter()
                .enumerate()
                .map(|(i, x)| {
                    let f = alpha * (x - x0) / (x1 - x0) + (1.0 - alpha) * i as f64 / n;
                    (*x, l + f * (r - l))
                })
                .collect()
        };
        let min_gap_of = |m: &[(f64, f64)]| {
            m.windows(2)
                .map(|p| p[1].1 - p[0].1)
                .fold(f64::INFINITY, f64::min)
        };
        for (step, alpha) in [1.0, 0.8, 0.6, 0.4, 0.2].into_iter().enumerate() {
            let marks = at(alpha);
            if min_gap_of(&marks) >= min_gap.min((r - l) / n) - 0.5 {
                return Self {
                    marks,
                    to_scale: step == 0,
                };
            }
        }
        Self {
            marks: at(0.0),
            to_scale: false,
        }
    }

    fn px(&self, x: &Exact) -> i32 {
        let x = x.to_f64();
        let m = &self.marks;
        if m.len() == 1 || x <= m[0].0 {
            return m[0].1.round() as i32;
        }
        for p in m.windows(2) {
            if x <= p[1].0 {
                let f = (x - p[0].0) / (p[1].0 - p[0].0);
                return (p[0].1 + f * (p[1].1 - p[0].1)).round() as i32;
            }
        }
        m[m.len() - 1].1.round() as i32
    }
}

impl Figure for WorldFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (WORLD_W as u32, WORLD_H as u32)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let world = self.world;
        let interfaces = world.interfaces();
        let spec = world.spec();
        let (left_px, right_px) = (150, WORLD_W - 150);
        let scale = PositionScale::new(world, left_px, right_px, 105.0);
        let px = |x: &Exact| scale.px(x);
        // The name as the title, the description wrapped below it (at most two lines).
        let mut lines = wrap_text(root, &spec.description, 14.0, WORLD_W - 80, 2);
        if !scale.to_scale {
            lines.push("(positions not to scale, spread out for legibility)".to_string());
        }
        for (k, line) in lines.into_iter().enumerate() {
            root.draw(&Text::new(
                line,
                (WORLD_W / 2, 50 + 18 * k as i32),
                anchored(14.0, HPos::Center, VPos::Top).color(&BLACK.mix(0.6)),
            ))?;
        }
        root.draw(&Text::new(
            format!("1D world: {}", world.name()),
            (WORLD_W / 2, 18),
            anchored(24.0, HPos::Center, VPos::Top),
        ))?;
        // The exterior on both sides.
        let first = px(&interfaces[0].position);
        let last = px(&interfaces[interfaces.len() - 1].position);
        let exterior = format!("outside, n = {}", exact_label(&spec.exterior_index));
        for (a, b) in [(30, first), (last, WORLD_W - 30)] {
            root.draw(&Rectangle::new(
                [(a, CELL_TOP), (b, CELL_BOTTOM)],
                RGBColor(235, 235, 235).filled(),
            ))?;
            root.draw(&Text::new(
                exterior.clone(),
                ((a + b) / 2, CELL_TOP + 8),
                anchored(14.0, HPos::Center, VPos::Top).color(&BLACK.mix(0.6)),
            ))?;
        }
        // The media, shaded by index.
        for (j, m) in world.media().iter().enumerate() {
            let a = px(&interfaces[j].position);
            let b = px(&interfaces[j + 1].position);
            let fill = medium_fill(&m.index);
            root.draw(&Rectangle::new(
                [(a, CELL_TOP), (b, CELL_BOTTOM)],
                fill.filled(),
            ))?;
            let mut lines = vec![format!("n = {}", exact_label(&m.index))];
            if m.transmittance != Exact::from_integer(1.into()) {
                lines.push(format!("a = {}", exact_label(&m.transmittance)));
            }
            for (i, line) in lines.iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    ((a + b) / 2, CELL_TOP + 8 + 20 * i as i32),
                    anchored(16.0, HPos::Center, VPos::Top),
                ))?;
            }
        }
        // The line itself.
        root.draw(&PathElement::new(
            vec![(30, LINE_Y), (WORLD_W - 30, LINE_Y)],
            BLACK.mix(0.5).stroke_width(1),
        ))?;
        // Interfaces, with staggered labels where neighbours are close.
        let label_style = anchored(15.0, HPos::Center, VPos::Bottom);
        let mut previous: Option<(i32, i32, usize)> = None; // (pixel, half width, row)
        for (i, (interface, kernel)) in interfaces.iter().zip(world.kernels()).enumerate() {
            let x = px(&interface.position);
            let fresnel = matches!(interface.kind, crate::line::world::InterfaceKind::Fresnel);
            let lines = interface_lines(i, kernel, fresnel);
            let mut half = 0;
            for l in &lines {
                half = half.max(root.estimate_text_size(l, &label_style)?.0 as i32 / 2);
            }
            let row = match previous {
                Some((px0, h0, r0)) if x - px0 < h0 + half + 12 => (r0 + 1) % 2,
                _ => 0,
            };
            previous = Some((x, half, row));
            let (style, color) = match kernel {
                ScatteringKernel::Scatter(_) => (BLACK.stroke_width(5), BLACK),
                ScatteringKernel::Identity => (RGBColor(120, 120, 120).stroke_width(2), BLACK),
                ScatteringKernel::Escape => (RGBColor(150, 20, 20).stroke_width(7), BLACK),
            };
            if matches!(kernel, ScatteringKernel::Identity) {
                root.draw(&DashedPathElement::new(
                    vec![(x, CELL_TOP - 12), (x, CELL_BOTTOM + 12)],
                    8,
                    6,
                    style,
                ))?;
            } else {
                root.draw(&PathElement::new(
                    vec![(x, CELL_TOP - 12), (x, CELL_BOTTOM + 12)],
                    style,
                ))?;
            }
            let bottom = CELL_TOP - 16 - 70 * row as i32;
            let n = lines.len() as i32;
            for (k, line) in lines.iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    (x, bottom - 18 * (n - 1 - k as i32)),
                    label_style.color(&color),
                ))?;
            }
            root.draw(&Text::new(
                format!("x = {}", exact_label(&interface.position)),
                (x, CELL_BOTTOM + 16),
                anchored(15.0, HPos::Center, VPos::Top),
            ))?;
        }
        // Every point of interest, for arrow lengths.
        let mut marks: Vec<i32> = interfaces.iter().map(|f| px(&f.position)).collect();
        marks.extend(world.emitters().iter().map(|e| px(&e.position)));
        marks.extend(world.observers().iter().map(|o| px(&o.position)));
        let room = |x: i32, dir: i32| -> i32 {
            marks
                .iter()
                .filter(|m| (**m - x) * dir > 0)
                .map(|m| (m - x).abs())
                .min()
                .unwrap_or(120)
        };
        let orange = RGBColor(230, 120, 0);
        for (e, emitter) in world.emitters().iter().enumerate() {
            let x = px(&emitter.position);
            for r in 0..8 {
                let angle = std::f64::consts::PI * r as f64 / 4.0;
                let (c, s) = (angle.cos(), angle.sin());
                root.draw(&PathElement::new(
                    vec![
                        (x + (7.0 * c) as i32, LINE_Y + (7.0 * s) as i32),
                        (x + (15.0 * c) as i32, LINE_Y + (15.0 * s) as i32),
                    ],
                    orange.stroke_width(2),
                ))?;
            }
            root.draw(&Circle::new((x, LINE_Y), 6, RGBColor(255, 200, 0).filled()))?;
            let mut head = format!("E{e}");
            if emitter.start_time != Exact::from_integer(0.into()) {
                head.push_str(&format!(", t₀ = {}", exact_label(&emitter.start_time)));
            }
            root.draw(&Text::new(
                head,
                (x, LINE_Y - 20),
                anchored(15.0, HPos::Center, VPos::Bottom).color(&orange),
            ))?;
            for (dir, energy) in [(-1, &emitter.to_left), (1, &emitter.to_right)] {
                if *energy == Exact::from_integer(0.into()) {
                    continue;
                }
                let length = (room(x, dir) * 45 / 100).clamp(24, 70);
                let (a, b) = (x + 16 * dir, x + (16 + length) * dir);
                arrow(root, (a, LINE_Y), (b, LINE_Y), orange)?;
                root.draw(&Text::new(
                    exact_label(energy),
                    ((a + b) / 2, LINE_Y - 6),
                    anchored(15.0, HPos::Center, VPos::Bottom).color(&orange),
                ))?;
            }
        }
        let purple = RGBColor(120, 40, 160);
        for observer in world.observers() {
            let x = px(&observer.position);
            root.draw(&Polygon::new(
                vec![
                    (x, LINE_Y + 4),
                    (x - 10, LINE_Y + 22),
                    (x + 10, LINE_Y + 22),
                ],
                purple.filled(),
            ))?;
            let name = if observer.name.is_empty() {
                "observer".to_string()
            } else {
                observer.name.clone()
            };
            let lines = [
                name,
                format!("from left: {}", exact_label(&observer.from_left)),
                format!("from right: {}", exact_label(&observer.from_right)),
            ];
            for (k, line) in lines.iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    (x, LINE_Y + 26 + 17 * k as i32),
                    anchored(14.0, HPos::Center, VPos::Top).color(&purple),
                ))?;
            }
        }
        let notes = [
            "Bars: interfaces (R, T: reflectance, transmittance; → for light arriving from the left, ← from the right). Cells: media, n = refractive index, a = one-way transmittance.",
            "Star: pulse emitter with the energy sent each way. Triangle: observer, with its sensitivity to light arriving from each side. Time = optical path length (c = 1).",
        ];
        for (k, note) in notes.iter().enumerate() {
            root.draw(&Text::new(
                *note,
                (WORLD_W / 2, WORLD_H - 52 + 22 * k as i32),
                anchored(14.0, HPos::Center, VPos::Top).color(&BLACK.mix(0.75)),
            ))?;
        }
        Ok(())
    }
}

/// Draws a diagram of a 1D world: the line; each interface as a bar labelled with its R and T
/// (from both sides when they differ), or "virtual" / "boundary"; media shaded by refractive
/// index and labelled "n = 3/2" (and "a = 9/10" when absorbing); emitters as starbursts with
/// arrows carrying their energies; observers as triangles with their name and sensitivities.
/// Exact values are printed as fractions.
///
/// # Example
/// ```
/// use tprf::{line::plot::plot_world, parse_exact as q};
/// use tprf::line::{WorldSpec, Interface, Emitter, Observer};
/// let world = WorldSpec::new("two walls")
///     .interface(Interface::partial(q("-1")?, q("1/2")?, q("0")?))
///     .interface(Interface::partial(q("1")?, q("1/2")?, q("0")?))
///     .emitter(Emitter::new(q("0")?, q("1")?, q("1")?))
///     .observer(Observer::new("o", q("1/2")?, q("1")?, q("0")?))
///     .build().unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-world-{}.svg", std::process::id()));
/// plot_world(&path, &world).unwrap();
/// assert!(std::fs::read_to_string(&path).unwrap().contains("R = 1/2"));
/// # std::fs::remove_file(&path).unwrap();
/// # Ok::<(), tprf::scalar::ParseRationalError>(())
/// ```
pub fn plot_world(target: impl ImageTarget, world: &World) -> Result<(), PlotError> {
    save(target, &WorldFigure { world })
}
