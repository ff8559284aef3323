//! TPRF stem plots and bounce-layer decompositions.

use super::*;
use std::collections::BTreeMap;
// ---------------------------------------------------------------------------------------
// 1. TPRF stem plot

pub(crate) struct TprfFigure<'a> {
    title: &'a str,
    stems: Vec<Stem>,
    overlay: Option<&'a Overlay>,
}

impl Figure for TprfFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let overlay = self.overlay.filter(|o| !o.is_empty());
        let mut xs: Vec<f64> = self.stems.iter().map(|s| s.time).collect();
        let mut ys: Vec<f64> = Vec::new();
        if let Some(o) = overlay {
            xs.extend(o.curve.iter().map(|p| p.0));
            ys.extend(o.curve.iter().map(|p| p.1));
            if let Some(b) = &o.bins {
                if !o.bin_values.is_empty() {
                    let (start, width) = (b.start_f64(), b.width_f64());
                    xs.push(start);
                    xs.push(start + width * o.bin_values.len() as f64);
                    ys.extend(o.bin_values.iter().copied());
                }
            }
        }
        let (x0, x1) = padded_range(xs, 0.06);
        let ((y0, y1), (s0, s1)) = align_zeros(
            weight_range(self.stems.iter().map(|s| s.weight)),
            weight_range(ys),
        );
        let (fx, fy, fs) = (
            axis_label(x1 - x0),
            axis_label(y1 - y0),
            axis_label(s1 - s0),
        );
        let mut chart = ChartBuilder::on(root)
            .caption(self.title, font(caption_size(root, self.title, 26.0, 960)))
            .margin(20)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .right_y_label_area_size(if overlay.is_some() { 80 } else { 0 })
            .build_cartesian_2d(x0..x1, y0..y1)?
            .set_secondary_coord(x0..x1, s0..s1);
        chart
            .configure_mesh()
            .x_desc("time (optical path length)")
            .y_desc(if overlay.is_some() {
                "energy (stems)"
            } else {
                "energy"
            })
            .label_style(font(16.0))
            .axis_desc_style(font(18.0))
            .x_label_formatter(&fx)
            .y_label_formatter(&fy)
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        if let Some(o) = overlay {
            let name = if o.label.is_empty() {
                "measurement"
            } else {
                o.label.as_str()
            };
            chart
                .configure_secondary_axes()
                .y_desc("density / bin value (overlay)")
                .label_style(font(16.0))
                .axis_desc_style(font(18.0))
                .y_label_formatter(&fs)
                .draw()?;
            if let Some(b) = o.bins.as_ref().filter(|_| !o.bin_values.is_empty()) {
                let fill = RGBColor(44, 160, 44);
                let (start, width, values) = (b.start_f64(), b.width_f64(), &o.bin_values);
                chart.draw_secondary_series(values.iter().enumerate().map(|(i, v)| {
                    let a = start + width * i as f64;
                    Rectangle::new([(a, 0.0), (a + width, *v)], fill.mix(0.18).filled())
                }))?;
                let mut steps = Vec::with_capacity(2 * values.len() + 2);
                steps.push((start, 0.0));
                for (i, v) in values.iter().enumerate() {
                    let a = start + width * i as f64;
                    steps.push((a, *v));
                    steps.push((a + width, *v));
                }
                steps.push((start + width * values.len() as f64, 0.0));
                chart
                    .draw_secondary_series(LineSeries::new(steps, fill.stroke_width(2)))?
                    .label(match &o.legend {
                        Some((_, bins)) => format!("{bins} (right axis)"),
                        None => format!("{name}: bin values (right axis)"),
                    })
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 6), (x + 20, y + 6)], fill.mix(0.4).filled())
                    });
            }
            if !o.curve.is_empty() {
                let red = RGBColor(214, 39, 40);
                chart
                    .draw_secondary_series(LineSeries::new(
                        o.curve.iter().copied(),
                        red.stroke_width(2),
                    ))?
                    .label(match &o.legend {
                        Some((curve, _)) => format!("{curve} (right axis)"),
                        None => format!("{name}: density (right axis)"),
                    })
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], red.stroke_width(2))
                    });
            }
        }
        // Under a measurement the stems are translucent, so the peaks behind them show.
        let stem_color = bounce_color(0).mix(if overlay.is_some() { 0.55 } else { 1.0 });
        if self.stems.is_empty() {
            root.draw(&Text::new(
                "empty train: no impulses reach this observer",
                (500, 300),
                anchored(22.0, HPos::Center, VPos::Center).color(&RED),
            ))?;
        }
        chart
            .draw_series(self.stems.iter().map(|s| {
                PathElement::new(
                    vec![(s.time, 0.0), (s.time, s.weight)],
                    stem_color.stroke_width(2),
                )
            }))?
            .label("impulse energies wᵢ (Dirac terms)")
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y - 8), (x, y + 8)], stem_color.stroke_width(2))
            });
        chart.draw_series(
            self.stems
                .iter()
                .map(|s| Circle::new((s.time, s.weight), 4, stem_color.filled())),
        )?;
        // Label the stems, largest first, skipping labels that would overlap.
        let mut order: Vec<&Stem> = self.stems.iter().collect();
        order.sort_by(|a, b| b.weight.abs().total_cmp(&a.weight.abs()));
        let labels = order
            .into_iter()
            .take(60)
            .map(|s| {
                let (x, y) = chart.backend_coord(&(s.time, s.weight));
                let up = s.weight >= 0.0;
                Label {
                    text: s.label.clone(),
                    at: (x, if up { y - 7 } else { y + 7 }),
                    color: BLACK,
                    h: HPos::Center,
                    v: if up { VPos::Bottom } else { VPos::Top },
                    size: 15.0,
                    boxed: false,
                    priority: 0,
                }
            })
            .collect();
        place_labels(root, labels)?;
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK.mix(0.5))
            .label_font(font(16.0))
            .draw()?;
        Ok(())
    }
}

/// Plots a TPRF as a stem plot: a vertical line from 0 to wᵢ at each τᵢ, with a marker and
/// (when they fit) the weight as a fraction; optionally a measured signal over it on a second
/// y axis. Accepts an [`ImpulseTrain`] or a [`LayeredTrain`] of any scalar.
///
/// An empty train gives a figure with empty axes and a note saying so.
///
/// # Example
/// ```
/// use tprf::{ImpulseTrain, plot::{plot_tprf, Overlay}};
/// let train = ImpulseTrain::from_pairs([(1.5, 0.5), (3.5, 0.25)]);
/// let path = std::env::temp_dir().join(format!("tprf-doc-{}.svg", std::process::id()));
/// let sensor = Overlay::curve("sensor", vec![(1.0, 0.0), (1.5, 1.0), (2.0, 0.0)]);
/// plot_tprf(&path, "observer o", &train, Some(&sensor)).unwrap();
/// let svg = std::fs::read_to_string(&path).unwrap();
/// assert!(svg.contains("observer o") && svg.contains("0.25"));
/// assert!(svg.contains("time (optical path length)"));
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn plot_tprf(
    path: impl AsRef<Path>,
    title: &str,
    train: &impl Stems,
    overlay: Option<&Overlay>,
) -> Result<(), PlotError> {
    let stems = train.summed_stems();
    check_stems(&stems)?;
    if let Some(o) = overlay {
        o.validate()?;
    }
    save(
        path.as_ref(),
        &TprfFigure {
            title,
            stems,
            overlay,
        },
    )
}

// ---------------------------------------------------------------------------------------
// 2. Bounce layers

pub(crate) struct LayersFigure<'a> {
    title: &'a str,
    stems: Vec<Stem>,
    max_layers: u32,
    scale: YScale,
    /// Each layer's total energy as text, by (grouped) layer.
    totals: BTreeMap<u32, String>,
}

impl Figure for LayersFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1150, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let max_layers = self.max_layers.max(1);
        // Layer of each stem: k, or max_layers for the grouped rest "k ≥ max_layers".
        let layer = |s: &Stem| s.bounces.unwrap_or(0).min(max_layers);
        let log = self.scale == YScale::Log;
        let positive: Vec<f64> = self
            .stems
            .iter()
            .map(|s| s.weight)
            .filter(|w| *w > 0.0)
            .collect();
        let (x0, x1) = padded_range(self.stems.iter().map(|s| s.time), 0.06);
        let (y0, y1) = if log {
            let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = positive.iter().copied().fold(0.0, f64::max);
            if positive.is_empty() {
                (-3.0, 0.0)
            } else {
                let (a, b) = (lo.log10().floor(), hi.log10());
                (a - 0.2, b + 0.35 + if b - a < 1.0 { 0.5 } else { 0.0 })
            }
        } else {
            weight_range(self.stems.iter().map(|s| s.weight))
        };
        let y_of = |w: f64| if log { w.max(1e-300).log10() } else { w };
        let (fx, fy) = (axis_label(x1 - x0), axis_label(y1 - y0));
        root.draw(&Text::new(
            self.title.to_string(),
            (575, 14),
            anchored(26.0, HPos::Center, VPos::Top),
        ))?;
        let (main, side) = root.split_horizontally(900);
        let mut keys: Vec<(Key, String)> = Vec::new();
        let mut chart = ChartBuilder::on(&main)
            .margin(20)
            .margin_top(60)
            .x_label_area_size(55)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("time (optical path length)")
            .y_desc(if log { "energy (log scale)" } else { "energy" })
            .label_style(font(16.0))
            .axis_desc_style(font(18.0))
            .x_label_formatter(&fx)
            .y_label_formatter(&|v| {
                if log {
                    let e = v.round();
                    if (v - e).abs() < 1e-9 {
                        format!("10{}", superscript(e as i32))
                    } else {
                        String::new()
                    }
                } else {
                    fy(v)
                }
            })
            .y_labels(if log {
                ((y1 - y0).ceil() as usize + 1).max(2)
            } else {
                10
            })
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        if self.stems.is_empty() {
            root.draw(&Text::new(
                "empty train: no impulses reach this observer",
                (450, 300),
                anchored(22.0, HPos::Center, VPos::Center).color(&RED),
            ))?;
        }
        let mut layers: BTreeMap<u32, Vec<&Stem>> = BTreeMap::new();
        for s in &self.stems {
            layers.entry(layer(s)).or_default().push(s);
        }
        // Stems of different layers at the same time are spread apart; others stay put.
        let mut at_time: BTreeMap<u64, Vec<u32>> = BTreeMap::new();
        for s in &self.stems {
            let group = at_time.entry(s.time.to_bits()).or_default();
            if !group.contains(&layer(s)) {
                group.push(layer(s));
            }
        }
        let offset_step = (x1 - x0) * 0.006;
        let dx = |s: &Stem| -> f64 {
            let group = &at_time[&s.time.to_bits()];
            let i = group.iter().position(|k| *k == layer(s)).unwrap_or(0) as f64;
            (i - (group.len() as f64 - 1.0) / 2.0) * offset_step
        };
        let base = if log { y0 } else { 0.0 };
        for (k, stems) in layers.iter() {
            let color = if *k >= max_layers {
                RGBColor(90, 90, 90)
            } else {
                bounce_color(*k)
            };
            let total = self
                .totals
                .get(k)
                .cloned()
                .unwrap_or_else(|| float_label(stems.iter().map(|s| s.weight).sum::<f64>()));
            let name = if *k >= max_layers {
                format!("k ≥ {k}  (Σw = {total})")
            } else {
                format!("k = {k}  (Σw = {total})")
            };
            chart.draw_series(stems.iter().map(|s| {
                PathElement::new(
                    vec![(s.time + dx(s), base), (s.time + dx(s), y_of(s.weight))],
                    color.stroke_width(2),
                )
            }))?;
            keys.push((Key::Line(color), name));
            chart.draw_series(
                stems
                    .iter()
                    .filter(|s| !log || s.weight > 0.0)
                    .map(|s| Circle::new((s.time + dx(s), y_of(s.weight)), 4, color.filled())),
            )?;
        }
        side.draw(&Text::new(
            "bounce layer (Neumann order)",
            (4, 70),
            anchored(14.0, HPos::Left, VPos::Top).color(&BLACK.mix(0.75)),
        ))?;
        for (n, (key, text)) in keys.iter().enumerate() {
            draw_key(&side, key, text, (4, 104 + 26 * n as i32))?;
        }
        Ok(())
    }
}

/// Plots the bounce decomposition of a TPRF: the k-bounce layer (the Neumann term Gᵏ R0) in
/// its own colour, stems of different layers at the same time offset slightly, with a legend
/// "k = 0, 1, 2…" and each layer's total energy. Layers from `max_layers` on are grouped as
/// "k ≥ max_layers". [`YScale::Log`] keeps small late layers visible.
///
/// # Example
/// ```
/// use tprf::{LayeredTrain, plot::{plot_bounce_layers, YScale}};
/// let t = LayeredTrain::from_triples([(1.0, 0, 1.0), (3.0, 1, 0.5), (3.0, 2, 0.25), (5.0, 3, 0.125)]);
/// let path = std::env::temp_dir().join(format!("tprf-doc-layers-{}.svg", std::process::id()));
/// plot_bounce_layers(&path, "layers", &t, 3, YScale::Log).unwrap();
/// let svg = std::fs::read_to_string(&path).unwrap();
/// assert!(svg.contains("k = 0") && svg.contains("k ≥ 3"));
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn plot_bounce_layers<T: Time, S: Scalar>(
    path: impl AsRef<Path>,
    title: &str,
    train: &LayeredTrain<T, S>,
    max_layers: u32,
    scale: YScale,
) -> Result<(), PlotError> {
    let stems = train.stems();
    check_stems(&stems)?;
    let max_layers = max_layers.max(1);
    let mut sums: BTreeMap<u32, S> = BTreeMap::new();
    for t in train.terms() {
        *sums
            .entry(t.bounces.min(max_layers))
            .or_insert_with(S::zero) += &t.weight;
    }
    let totals = sums.iter().map(|(k, w)| (*k, scalar_label(w))).collect();
    save(
        path.as_ref(),
        &LayersFigure {
            title,
            stems,
            max_layers,
            scale,
            totals,
        },
    )
}
