//! The scene diagram: segments by material, media shaded, emitters, observers (with their
//! normals), cameras (their pixel fans), and optionally the traced chains to one observer
//! or the wavefronts at one time (a light-in-flight frame).

use crate::plane::emitter::EmitterShape;
use crate::plane::flight::Front;
use crate::plane::material::Material;
use crate::plane::observer::Observer;
use crate::plane::render::PlaneRender;
use crate::plane::scene::Scene;
use crate::plot::{anchored, font, heat_color, DrawErr, Figure};
use crate::scalar::exact_to_f64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

/// World → pixel mapping with equal scales on both axes (y up).
#[derive(Debug, Clone, Copy)]
pub(crate) struct View {
    x0: f64,
    y0: f64,
    scale: f64,
    left: f64,
    bottom: f64,
}

impl View {
    pub(crate) fn fit(min: (f64, f64), max: (f64, f64), area: (f64, f64, f64, f64)) -> Self {
        let (l, t, r, b) = area;
        let w = (max.0 - min.0).max(1e-9);
        let h = (max.1 - min.1).max(1e-9);
        let scale = ((r - l) / w).min((b - t) / h);
        // Centre the drawing in the area.
        let left = l + ((r - l) - w * scale) / 2.0;
        let bottom = b - ((b - t) - h * scale) / 2.0;
        View {
            x0: min.0,
            y0: min.1,
            scale,
            left,
            bottom,
        }
    }

    pub(crate) fn px(&self, (x, y): (f64, f64)) -> (i32, i32) {
        let cx = self.left + (x - self.x0) * self.scale;
        let cy = self.bottom - (y - self.y0) * self.scale;
        (cx.clamp(-1e6, 1e6) as i32, cy.clamp(-1e6, 1e6) as i32)
    }
}

/// The bounding box of everything in a scene, padded.
pub(crate) fn scene_bounds(scene: &Scene) -> ((f64, f64), (f64, f64)) {
    let mut pts: Vec<(f64, f64)> = Vec::new();
    for s in scene.segments() {
        pts.push(s.a.to_f64());
        pts.push(s.b.to_f64());
    }
    for e in scene.emitters() {
        pts.push(e.anchor().to_f64());
        if let EmitterShape::Collimated { to, .. } = &e.shape {
            pts.push(to.to_f64());
        }
    }
    for o in scene.observers() {
        pts.push(o.position().to_f64());
    }
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for (x, y) in pts {
        if x.is_finite() && y.is_finite() {
            lo = (lo.0.min(x), lo.1.min(y));
            hi = (hi.0.max(x), hi.1.max(y));
        }
    }
    if !lo.0.is_finite() {
        return ((-1.0, -1.0), (1.0, 1.0));
    }
    let pad = 0.06 * (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-6);
    ((lo.0 - pad, lo.1 - pad), (hi.0 + pad, hi.1 + pad))
}

/// How to draw a scene.
pub(crate) struct SceneFigure<'a> {
    pub scene: &'a Scene,
    pub title: String,
    pub size: (u32, u32),
    /// Chains to one observer: (render, observer index, how many at most).
    pub chains: Option<(&'a PlaneRender, usize, usize)>,
    /// Wavefronts to draw, with the density of the top of the colour scale.
    pub fronts: Option<(&'a [Front], f64)>,
    /// The time shown (light in flight).
    pub time: Option<f64>,
    /// The region to show (default: the scene's bounds).
    pub bounds: Option<((f64, f64), (f64, f64))>,
}

fn segment_style(m: &Material) -> (RGBColor, u32) {
    match m {
        Material::Mirror { .. } => (RGBColor(60, 60, 70), 4),
        Material::Thin { .. } => (RGBColor(120, 90, 200), 2),
        Material::Dielectric => (RGBColor(40, 120, 200), 2),
        Material::Black => (RGBColor(0, 0, 0), 4),
        Material::Virtual => (RGBColor(190, 190, 190), 1),
        Material::Boundary => (RGBColor(220, 60, 60), 1),
        Material::Lambertian { .. } => (RGBColor(200, 150, 60), 4),
    }
}

/// The dash patterns of diffuse fronts, in pixels (drawn, skipped, drawn, skipped), by
/// bounce count: dashed after one bounce, dotted after two, dash-dotted after three.
fn dash_pattern(bounces: u32) -> [f64; 4] {
    match bounces {
        0 | 1 => [7.0, 5.0, 7.0, 5.0],
        2 => [2.5, 4.0, 2.5, 4.0],
        _ => [10.0, 3.5, 2.5, 3.5],
    }
}

/// The fixed colour of diffuse fronts after two or more bounces (they carry no density).
fn multi_colour(bounces: u32) -> RGBColor {
    if bounces == 2 {
        RGBColor(30, 100, 220)
    } else {
        RGBColor(150, 50, 190)
    }
}

/// Decades of the logarithmic colour scales of chains and fronts.
pub(crate) const DECADES: f64 = 4.0;

impl Figure for SceneFigure<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let (w, h) = (self.size.0 as f64, self.size.1 as f64);
        let (min, max) = self.bounds.unwrap_or_else(|| scene_bounds(self.scene));
        let view = View::fit(min, max, (20.0, 50.0, w - 20.0, h - 40.0));
        let scene = self.scene;
        // Media.
        for m in scene.media().iter().skip(1) {
            let poly: Vec<(i32, i32)> = m.vertices.iter().map(|p| view.px(p.to_f64())).collect();
            let n = exact_to_f64(&m.properties.index);
            let alpha = (0.12 + 0.12 * (n - 1.0)).clamp(0.08, 0.45);
            root.draw(&Polygon::new(
                poly,
                RGBColor(90, 160, 240).mix(alpha).filled(),
            ))?;
        }
        // Chains to an observer, weakest first, coloured by log weight.
        if let Some((render, k, max_chains)) = self.chains {
            let q = scene.observers()[k].position().clone();
            let mut list: Vec<(f64, Vec<(f64, f64)>)> = Vec::new();
            for (i, _) in render.of(k) {
                for t in render.terms(i) {
                    list.push((t.weight, t.path(scene, &q)));
                }
            }
            list.sort_by(|a, b| b.0.total_cmp(&a.0));
            list.truncate(max_chains);
            let top = list.first().map_or(1.0, |c| c.0).max(1e-300);
            for (weight, path) in list.iter().rev() {
                let level = ((weight / top).log10() + DECADES) / DECADES;
                let colour = heat_color(0.15 + 0.7 * level.clamp(0.0, 1.0));
                let pts: Vec<(i32, i32)> = path.iter().map(|&p| view.px(p)).collect();
                root.draw(&PathElement::new(pts, colour.mix(0.8).stroke_width(2)))?;
            }
        }
        // Wavefronts.
        if let Some((fronts, top)) = self.fronts {
            let top = top.max(1e-300);
            for f in fronts {
                // Where along a diffuse front's dash pattern (in pixels) the next piece starts.
                let mut dash = 0.0;
                let pattern = dash_pattern(f.bounces);
                let period: f64 = pattern.iter().sum();
                for (k, pair) in f.points.windows(2).enumerate() {
                    let (p, q) = (view.px(pair[0]), view.px(pair[1]));
                    let colour = if f.diffuse && f.bounces >= 2 {
                        multi_colour(f.bounces)
                    } else {
                        let d = f.density[k].min(f.density[k + 1]);
                        let level = ((d / top).log10() + DECADES) / DECADES;
                        if !level.is_finite() || level <= 0.0 {
                            continue;
                        }
                        heat_color(0.2 + 0.75 * level.clamp(0.0, 1.0))
                    };
                    if !f.diffuse {
                        root.draw(&PathElement::new(vec![p, q], colour.stroke_width(3)))?;
                        continue;
                    }
                    // Diffuse fronts are dashed by their bounce count ([`dash_pattern`]).
                    let (px, py) = (p.0 as f64, p.1 as f64);
                    let (dx, dy) = (q.0 as f64 - px, q.1 as f64 - py);
                    let len = dx.hypot(dy);
                    let mut done = 0.0;
                    while done < len {
                        let mut phase = dash % period;
                        let mut on = true;
                        let mut left = 0.0;
                        for &piece in &pattern {
                            if phase < piece {
                                left = piece - phase;
                                break;
                            }
                            phase -= piece;
                            on = !on;
                        }
                        if left <= 0.0 {
                            left = period;
                        }
                        let step = left.min(len - done);
                        if on {
                            let at = |u: f64| ((px + dx * u) as i32, (py + dy * u) as i32);
                            root.draw(&PathElement::new(
                                vec![at(done / len), at((done + step) / len)],
                                colour.stroke_width(3),
                            ))?;
                        }
                        done += step;
                        dash += step;
                    }
                }
            }
        }
        // Segments.
        for s in scene.segments() {
            let (mut colour, width) = segment_style(&s.material);
            // Lambertian segments: darker for a lower albedo (the front's, the brighter
            // side's if they differ), from 30% of the colour at ρ = 0 to all of it at 1.
            if let (Some(f), Some(b)) = (s.material.diffuse(true), s.material.diffuse(false)) {
                let rho = exact_to_f64(&f.reflectance).max(exact_to_f64(&b.reflectance));
                let k = 0.3 + 0.7 * rho.clamp(0.0, 1.0);
                let c = |v: u8| (v as f64 * k).round() as u8;
                colour = RGBColor(c(colour.0), c(colour.1), c(colour.2));
            }
            root.draw(&PathElement::new(
                vec![view.px(s.a.to_f64()), view.px(s.b.to_f64())],
                colour.stroke_width(width),
            ))?;
        }
        // Emitters.
        let orange = RGBColor(240, 140, 0);
        for e in scene.emitters() {
            match &e.shape {
                EmitterShape::Point { position } => {
                    root.draw(&Circle::new(view.px(position.to_f64()), 6, orange.filled()))?;
                }
                EmitterShape::Cone { position, from, to } => {
                    let c = position.to_f64();
                    let reach = 0.08 * (max.0 - min.0).max(max.1 - min.1);
                    for d in [from, to] {
                        let (dx, dy) = d.to_f64();
                        let l = (dx * dx + dy * dy).sqrt();
                        let end = (c.0 + reach * dx / l, c.1 + reach * dy / l);
                        root.draw(&PathElement::new(
                            vec![view.px(c), view.px(end)],
                            orange.stroke_width(2),
                        ))?;
                    }
                    root.draw(&Circle::new(view.px(c), 6, orange.filled()))?;
                }
                EmitterShape::Collimated {
                    from,
                    to,
                    direction,
                } => {
                    let (a, b) = (from.to_f64(), to.to_f64());
                    root.draw(&PathElement::new(
                        vec![view.px(a), view.px(b)],
                        orange.stroke_width(5),
                    ))?;
                    let (dx, dy) = direction.to_f64();
                    let l = (dx * dx + dy * dy).sqrt();
                    let reach = 0.05 * (max.0 - min.0).max(max.1 - min.1);
                    for k in 0..=4 {
                        let f = k as f64 / 4.0;
                        let p = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
                        let q = (p.0 + reach * dx / l, p.1 + reach * dy / l);
                        root.draw(&PathElement::new(
                            vec![view.px(p), view.px(q)],
                            orange.stroke_width(2),
                        ))?;
                    }
                }
            }
        }
        // Observers and cameras.
        let green = RGBColor(20, 150, 60);
        for o in scene.observers() {
            let c = o.position().to_f64();
            let reach = 0.06 * (max.0 - min.0).max(max.1 - min.1);
            match o {
                Observer::Point(p) => {
                    if let Some(n) = &p.normal {
                        let (nx, ny) = n.to_f64();
                        let l = (nx * nx + ny * ny).sqrt();
                        let end = (c.0 + reach * nx / l, c.1 + reach * ny / l);
                        root.draw(&PathElement::new(
                            vec![view.px(c), view.px(end)],
                            green.stroke_width(2),
                        ))?;
                    }
                    root.draw(&Circle::new(view.px(c), 5, green.filled()))?;
                }
                Observer::Camera(cam) => {
                    // The pixel fan: every pixel edge (at most 17 drawn), reaching across the
                    // scene.
                    let far = 2.0 * (max.0 - min.0).max(max.1 - min.1);
                    let step = cam.pixels.div_ceil(16).max(1);
                    for k in (0..=cam.pixels)
                        .step_by(step)
                        .chain(std::iter::once(cam.pixels))
                    {
                        let (dx, dy) = cam.edge_direction(k).to_f64();
                        let l = (dx * dx + dy * dy).sqrt();
                        let end = (c.0 + far * dx / l, c.1 + far * dy / l);
                        let edge = k == 0 || k == cam.pixels;
                        let style = if edge {
                            green.mix(0.8).stroke_width(2)
                        } else {
                            green.mix(0.25).stroke_width(1)
                        };
                        root.draw(&PathElement::new(vec![view.px(c), view.px(end)], style))?;
                    }
                    let (px, py) = view.px(c);
                    root.draw(&Rectangle::new(
                        [(px - 6, py - 6), (px + 6, py + 6)],
                        green.filled(),
                    ))?;
                }
            }
            let (px, py) = view.px(c);
            root.draw(&Text::new(
                o.name().to_string(),
                (px + 8, py - 8),
                font(14.0).color(&green),
            ))?;
        }
        // Title, time and legend.
        root.draw(&Text::new(self.title.clone(), (20, 12), font(20.0)))?;
        if let Some((fronts, _)) = self.fronts {
            if fronts.iter().any(|f| f.diffuse) {
                let text = if fronts.iter().any(|f| f.diffuse && f.bounces >= 2) {
                    "solid: beam fronts; dashed: diffuse fronts after 1 bounce; dotted blue: 2; dash-dotted violet: 3 (no density)"
                } else {
                    "solid: beam fronts; dashed: diffuse (single-bounce) fronts"
                };
                root.draw(&Text::new(text.to_string(), (20, 34), font(13.0)))?;
            }
        }
        if let Some(t) = self.time {
            root.draw(&Text::new(
                format!("t = {} (optical path length)", crate::plot::float_label(t)),
                (self.size.0 as i32 - 20, 14),
                anchored(16.0, HPos::Right, VPos::Top),
            ))?;
        }
        let legend = [
            (
                "mirror",
                segment_style(&Material::Mirror {
                    from_front: crate::scalar::ratio(1, 1),
                    from_back: crate::scalar::ratio(1, 1),
                }),
            ),
            ("dielectric", segment_style(&Material::Dielectric)),
            (
                "thin",
                segment_style(&Material::thin(
                    crate::scalar::ratio(0, 1),
                    crate::scalar::ratio(1, 1),
                )),
            ),
            ("black", segment_style(&Material::Black)),
            (
                "lambertian",
                segment_style(&Material::lambertian(crate::scalar::ratio(1, 2))),
            ),
            ("virtual", segment_style(&Material::Virtual)),
            ("boundary", segment_style(&Material::Boundary)),
        ];
        let mut x = 20;
        let y = self.size.1 as i32 - 22;
        for (name, (colour, width)) in legend {
            root.draw(&PathElement::new(
                vec![(x, y), (x + 24, y)],
                colour.stroke_width(width),
            ))?;
            root.draw(&Text::new(name.to_string(), (x + 30, y - 8), font(14.0)))?;
            x += 40 + 9 * name.len() as i32;
        }
        root.draw(&Circle::new((x + 6, y), 5, orange.filled()))?;
        root.draw(&Text::new(
            "emitter".to_string(),
            (x + 16, y - 8),
            font(14.0),
        ))?;
        x += 85;
        root.draw(&Circle::new((x + 6, y), 5, green.filled()))?;
        root.draw(&Text::new(
            "observer / camera".to_string(),
            (x + 16, y - 8),
            font(14.0),
        ))?;
        Ok(())
    }
}
