//! Figures of the inverse applications: line/point/stem plots on linear or log axes
//! (measurement and fit, likelihood slices, recovered world against truth, convergence).
//!
//! Uses the bundled font of [`crate::plot`]; `.png` or `.svg` by the file extension.

use crate::plot::{
    bounce_color, padded_range, save, DrawErr, Figure, ImageTarget, PlotError, FONT,
};
use plotters::coord::Shift;
use plotters::prelude::*;

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum SeriesKind {
    /// A polyline.
    Line,
    /// Small dots.
    Points,
    /// Vertical stems from 0 (or the bottom of a log axis) with a marker.
    Stems,
    /// A dashed vertical line at the x of the first point.
    Vertical,
    /// A polyline with circle markers.
    LineMarkers,
    /// Large hollow circles, no line.
    Marks,
}

/// One labelled series.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// The legend label.
    pub label: String,
    /// The (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// How to draw it.
    pub kind: SeriesKind,
    /// Error bars: the half-height at each point (empty: none), drawn as vertical bars
    /// y ± e (cut at the bottom of a log axis).
    pub errors: Vec<f64>,
}

impl Series {
    /// A line.
    pub fn line(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            kind: SeriesKind::Line,
            errors: Vec::new(),
        }
    }
    /// Dots.
    pub fn points(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            kind: SeriesKind::Points,
            errors: Vec::new(),
        }
    }
    /// Stems.
    pub fn stems(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            kind: SeriesKind::Stems,
            errors: Vec::new(),
        }
    }
    /// A line with markers.
    pub fn markers(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            kind: SeriesKind::LineMarkers,
            errors: Vec::new(),
        }
    }
    /// Large hollow circles.
    pub fn marks(label: &str, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            kind: SeriesKind::Marks,
            errors: Vec::new(),
        }
    }
    /// A dashed vertical line at x.
    pub fn vertical(label: &str, x: f64) -> Self {
        Self {
            label: label.into(),
            points: vec![(x, 0.0)],
            kind: SeriesKind::Vertical,
            errors: Vec::new(),
        }
    }
    /// The same series with error bars of half-height `errors` (one per point).
    ///
    /// # Example
    /// ```
    /// use tprf::plot::{plot_lines, Series};
    /// let s = Series::points("estimate", vec![(1.0, 2.0), (2.0, 3.0)]).with_errors(vec![0.5, 0.25]);
    /// assert_eq!(s.errors, vec![0.5, 0.25]);
    /// let p = std::env::temp_dir().join(format!("tprf-doc-errors-{}.svg", std::process::id()));
    /// plot_lines(&p, "bars", "x", "y", &[s], false, false).unwrap();
    /// assert!(std::fs::read_to_string(&p).unwrap().contains("estimate"));
    /// # std::fs::remove_file(&p).unwrap();
    /// ```
    pub fn with_errors(mut self, errors: Vec<f64>) -> Self {
        self.errors = errors;
        self
    }
}

/// The colour of series k: the Tableau palette of [`bounce_color`], reordered so that the
/// first series (often measurement and fit) are blue, red and green.
fn series_color(k: usize) -> RGBColor {
    const ORDER: [u32; 6] = [0, 3, 2, 1, 4, 7];
    bounce_color(ORDER[k % ORDER.len()])
}

/// Plots the series into `target` (a `.png` or `.svg` path, or an `Image`), with optional log axes (non-positive
/// values are dropped on a log axis).
///
/// # Example
/// ```
/// use tprf::plot::{plot_lines, Series};
/// let dir = std::env::temp_dir().join("tprf-figures-doc");
/// std::fs::create_dir_all(&dir).unwrap();
/// let p = dir.join("line.svg");
/// plot_lines(&p, "a line", "x", "y", &[Series::line("y = x²", vec![(1.0, 1.0), (2.0, 4.0)])], true, true).unwrap();
/// assert!(std::fs::read_to_string(&p).unwrap().contains("y = x²"));
/// ```
#[allow(clippy::too_many_arguments)]
pub fn plot_lines(
    target: impl ImageTarget,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
    log_x: bool,
    log_y: bool,
) -> Result<(), PlotError> {
    let figure = LinesFigure {
        title,
        axes: [(x_label, log_x), (y_label, log_y)],
        series,
    };
    save(target, &figure)
}

/// An axis range over the finite values (positive ones on a log axis), padded by 5% (a
/// factor on a log axis), optionally including 0 on a linear axis.
fn range(values: impl Iterator<Item = f64>, log: bool, include_zero: bool) -> (f64, f64) {
    let finite = values.filter(|v| v.is_finite() && (!log || *v > 0.0));
    if !log {
        let zero = include_zero.then_some(0.0);
        return padded_range(finite.chain(zero), 0.05);
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in finite {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.1, 1.0);
    }
    if hi <= lo {
        return (lo / 2.0, lo * 2.0);
    }
    let f = (hi / lo).powf(0.05);
    (lo / f, hi * f)
}

/// The upper corner with fewer points in it (upper right on a tie).
fn legend_position(
    series: &[Series],
    xs: (f64, f64),
    ys: (f64, f64),
    log_x: bool,
    log_y: bool,
) -> SeriesLabelPosition {
    let unit = |v: f64, r: (f64, f64), log: bool| {
        if log {
            (v.ln() - r.0.ln()) / (r.1.ln() - r.0.ln())
        } else {
            (v - r.0) / (r.1 - r.0)
        }
    };
    let (mut left, mut right) = (0, 0);
    for s in series.iter().filter(|s| s.kind != SeriesKind::Vertical) {
        for &(x, y) in &s.points {
            let (u, v) = (unit(x, xs, log_x), unit(y, ys, log_y));
            if v > 0.7 {
                if u < 0.4 {
                    left += 1;
                } else if u > 0.6 {
                    right += 1;
                }
            }
        }
    }
    if left < right {
        SeriesLabelPosition::UpperLeft
    } else {
        SeriesLabelPosition::UpperRight
    }
}

/// The figure of [`plot_lines`]: a title, the (label, logarithmic) of the x and y axes, and
/// the series.
struct LinesFigure<'a> {
    title: &'a str,
    axes: [(&'a str, bool); 2],
    series: &'a [Series],
}

impl Figure for LinesFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, 600)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let (title, series) = (self.title, self.series);
        let [(x_label, log_x), (y_label, log_y)] = self.axes;
        let stems = series.iter().any(|s| s.kind == SeriesKind::Stems);
        let xs = range(
            series.iter().flat_map(|s| s.points.iter().map(|p| p.0)),
            log_x,
            false,
        );
        let ys = range(
            series
                .iter()
                .filter(|s| s.kind != SeriesKind::Vertical)
                .flat_map(|s| s.points.iter().map(|p| p.1)),
            log_y,
            stems,
        );
        // Headroom at the top for the legend.
        let ys = if log_y {
            (ys.0, ys.1 * (ys.1 / ys.0).powf(0.15))
        } else {
            (ys.0, ys.1 + 0.15 * (ys.1 - ys.0))
        };
        let mut builder = ChartBuilder::on(root);
        builder
            .caption(title, (FONT, 22))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(80);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                // Log-axis ticks as short numbers (plotters' default prints 9.99999999e-5).
                let short = |v: &f64| crate::plot::float_label(*v);
                let mut mesh = chart.configure_mesh();
                mesh.x_desc(x_label)
                    .y_desc(y_label)
                    .label_style((FONT, 15))
                    .axis_desc_style((FONT, 17));
                if log_y {
                    mesh.y_label_formatter(&short);
                }
                mesh.draw()?;
                let bottom = ys.0;
                for (k, s) in series.iter().enumerate() {
                    let c = series_color(k);
                    let ok = |p: &&(f64, f64)| {
                        p.0.is_finite()
                            && p.1.is_finite()
                            && (!log_x || p.0 > 0.0)
                            && (!log_y || p.1 > 0.0)
                    };
                    let pts: Vec<(f64, f64)> = s.points.iter().filter(ok).cloned().collect();
                    let style = ShapeStyle::from(&c).stroke_width(2);
                    let bars: Vec<PathElement<(f64, f64)>> = s
                        .points
                        .iter()
                        .zip(&s.errors)
                        .filter(|(p, e)| ok(p) && e.is_finite() && **e > 0.0)
                        .map(|(p, e)| {
                            let lo = p.1 - e;
                            let lo = if log_y && lo <= bottom { bottom } else { lo };
                            PathElement::new(vec![(p.0, lo), (p.0, p.1 + e)], c.stroke_width(1))
                        })
                        .collect();
                    chart.draw_series(bars)?;
                    let anno = match s.kind {
                        SeriesKind::Line => chart.draw_series(LineSeries::new(pts, style))?,
                        SeriesKind::LineMarkers => {
                            chart.draw_series(LineSeries::new(pts.clone(), style))?;
                            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))?
                        }
                        SeriesKind::Marks => chart.draw_series(
                            pts.iter().map(|p| Circle::new(*p, 8, c.stroke_width(3))),
                        )?,
                        SeriesKind::Points => {
                            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 3, c.filled())))?
                        }
                        SeriesKind::Stems => {
                            let base = if log_y { bottom } else { 0.0 };
                            chart.draw_series(
                                pts.iter()
                                    .map(|p| PathElement::new(vec![(p.0, base), *p], style)),
                            )?;
                            chart.draw_series(pts.iter().map(|p| Circle::new(*p, 5, c.filled())))?
                        }
                        SeriesKind::Vertical => {
                            let x = s.points.first().map(|p| p.0).unwrap_or(0.0);
                            chart.draw_series(std::iter::once(
                                plotters::element::DashedPathElement::new(
                                    vec![(x, ys.0), (x, ys.1)],
                                    6,
                                    4,
                                    style,
                                ),
                            ))?
                        }
                    };
                    anno.label(s.label.clone()).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(3))
                    });
                }
                chart
                    .configure_series_labels()
                    .background_style(WHITE.mix(0.85))
                    .border_style(BLACK)
                    .label_font((FONT, 15))
                    .position(legend_position(series, xs, ys, log_x, log_y))
                    .draw()?;
            }};
        }
        match (log_x, log_y) {
            (false, false) => body!(builder.build_cartesian_2d(xs.0..xs.1, ys.0..ys.1)?),
            (true, false) => {
                body!(builder.build_cartesian_2d((xs.0..xs.1).log_scale(), ys.0..ys.1)?)
            }
            (false, true) => {
                body!(builder.build_cartesian_2d(xs.0..xs.1, (ys.0..ys.1).log_scale())?)
            }
            (true, true) => {
                body!(builder
                    .build_cartesian_2d((xs.0..xs.1).log_scale(), (ys.0..ys.1).log_scale())?)
            }
        }
        Ok(())
    }
}
