//! Figures: TPRF stem plots, bounce-layer decompositions, 1D world diagrams, wavefront trees
//! (space–time lattice diagrams and abstract trees), after the seed's "Supporting Figures".
//!
//! Every function writes one image. The file extension chooses the backend: `.svg` gives a
//! vector image (text as `<text>` elements, so labels are searchable), `.png` a bitmap. Text
//! is laid out with the DejaVu Sans font bundled in `assets/`, so no system fonts are needed.
//!
//! Exact values (weights, coefficients, positions, indices) are printed as fractions such as
//! `3/8`; long fractions fall back to four significant digits.
//!
//! Odd input never panics: an empty train gives a figure that says so, a single term gets a
//! sensible axis range, and non-finite numbers or a bad path give a [`PlotError`].
//!
//! - [`plot_tprf`]: a TPRF as a stem plot, optionally under a measured signal ([`Overlay`]).
//! - [`plot_bounce_layers`]: the per-bounce (Neumann order) decomposition, linear or log.
//! - [`plot_world`]: a diagram of a 1D world.
//! - [`plot_wavefront_tree`]: the wavefront tree as a space–time lattice diagram.
//! - [`plot_wavefront_tree_abstract`]: the wavefront tree as boxes in generations.
//! - [`plot_streak`]: a streak image (position × time heat map) of the light in flight.

use crate::scalar::{format_exact, Exact, Scalar};
use crate::train::{ImpulseTrain, LayeredTrain};
use crate::transport::Direction;
use crate::wavefront::{WavefrontEvent, WavefrontNode, WavefrontTree};
use crate::world::{Coefficients, ScatteringKernel, World};
use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub(crate) const FONT: &str = "sans-serif";
const FONT_BYTES: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Why a figure could not be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PlotError {
    /// The file extension names no supported image format.
    #[error(
        "{path}: unsupported image format {extension:?}; the file name must end in .svg or .png"
    )]
    UnsupportedFormat {
        /// The path asked for.
        path: PathBuf,
        /// Its extension (empty when there is none).
        extension: String,
    },
    /// The file could not be written.
    #[error("{path}: cannot write the image: {message}")]
    Io {
        /// The path asked for.
        path: PathBuf,
        /// The operating system's reason.
        message: String,
    },
    /// The plotting backend failed while drawing.
    #[error("{path}: drawing failed: {message}")]
    Draw {
        /// The path asked for.
        path: PathBuf,
        /// The backend's reason.
        message: String,
    },
    /// The bundled font could not be loaded.
    #[error("the bundled font assets/DejaVuSans.ttf could not be loaded")]
    Font,
    /// The data to plot is not plottable (a non-finite number, a non-positive bin width…).
    #[error("{field}: {message}")]
    InvalidInput {
        /// What is wrong, e.g. `overlay.bins.width`.
        field: String,
        /// Why.
        message: String,
    },
}

/// A measured signal to draw over a TPRF: plain data, so any sensor model can supply it.
///
/// Stems are energies (integrals of Dirac terms); a curve is a density (energy per unit time)
/// and bins hold per-bin values, so overlays are drawn against a second y axis on the right.
///
/// # Example
/// ```
/// use tprf::plot::Overlay;
/// let o = Overlay::curve("gaussian sensor", vec![(0.0, 0.0), (1.0, 0.5), (2.0, 0.0)])
///     .with_bins(0.0, 0.5, vec![0.1, 0.4, 0.4, 0.1]);
/// assert_eq!(o.bins.as_ref().unwrap().values.len(), 4);
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlay {
    /// A name for the legend, e.g. "sensor response (σ = 0.1)".
    pub label: String,
    /// A sampled curve (time, value), drawn as a line; may be empty.
    pub curve: Vec<(f64, f64)>,
    /// A binned measurement, drawn as steps with shaded bars.
    pub bins: Option<Bins>,
    /// Legend texts (curve, bins) replacing "label: density" and "label: bin values".
    pub legend: Option<(String, String)>,
}

/// A binned measurement: bin i covers [start + i·width, start + (i+1)·width).
#[derive(Debug, Clone, PartialEq)]
pub struct Bins {
    /// The start of the first bin.
    pub start: f64,
    /// The width of every bin (> 0).
    pub width: f64,
    /// The value of each bin.
    pub values: Vec<f64>,
}

impl Overlay {
    /// An overlay holding a sampled curve.
    pub fn curve(label: &str, curve: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.to_string(),
            curve,
            bins: None,
            legend: None,
        }
    }

    /// An overlay holding a binned measurement.
    pub fn bins(label: &str, start: f64, width: f64, values: Vec<f64>) -> Self {
        Self {
            label: label.to_string(),
            curve: Vec::new(),
            bins: Some(Bins {
                start,
                width,
                values,
            }),
            legend: None,
        }
    }

    /// Adds a binned measurement (builder style).
    pub fn with_bins(mut self, start: f64, width: f64, values: Vec<f64>) -> Self {
        self.bins = Some(Bins {
            start,
            width,
            values,
        });
        self
    }

    /// Names the curve and the bins in the legend (builder style), instead of the default
    /// "label: density" and "label: bin values"; "(right axis)" is appended to both.
    ///
    /// # Example
    /// ```
    /// use tprf::{ImpulseTrain, plot::{plot_tprf, Overlay}};
    /// let o = Overlay::curve("s", vec![(0.0, 0.5), (1.0, 0.5)])
    ///     .with_bins(0.0, 1.0, vec![0.4])
    ///     .with_legend("expected bin values", "noisy bin values");
    /// let path = std::env::temp_dir().join(format!("tprf-doc-legend-{}.svg", std::process::id()));
    /// plot_tprf(&path, "t", &ImpulseTrain::from_pairs([(0.5, 1.0)]), Some(&o)).unwrap();
    /// let svg = std::fs::read_to_string(&path).unwrap();
    /// assert!(svg.contains("expected bin values (right axis)"));
    /// assert!(svg.contains("noisy bin values (right axis)") && !svg.contains("s: density"));
    /// # std::fs::remove_file(&path).unwrap();
    /// ```
    pub fn with_legend(mut self, curve: &str, bins: &str) -> Self {
        self.legend = Some((curve.to_string(), bins.to_string()));
        self
    }

    fn validate(&self) -> Result<(), PlotError> {
        for (i, (x, y)) in self.curve.iter().enumerate() {
            if !x.is_finite() || !y.is_finite() {
                return Err(invalid(
                    &format!("overlay.curve[{i}]"),
                    &format!("({x}, {y}) is not finite"),
                ));
            }
        }
        if let Some(b) = &self.bins {
            if !b.start.is_finite() {
                return Err(invalid("overlay.bins.start", "is not finite"));
            }
            if !(b.width.is_finite() && b.width > 0.0) {
                return Err(invalid(
                    "overlay.bins.width",
                    &format!("{} is not a positive finite number", b.width),
                ));
            }
            if let Some(i) = b.values.iter().position(|v| !v.is_finite()) {
                return Err(invalid(
                    &format!("overlay.bins.values[{i}]"),
                    &format!("{} is not finite", b.values[i]),
                ));
            }
        }
        Ok(())
    }

    fn is_empty(&self) -> bool {
        self.curve.is_empty() && self.bins.as_ref().is_none_or(|b| b.values.is_empty())
    }
}

/// How to scale the energy axis of [`plot_bounce_layers`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum YScale {
    /// A linear axis from 0.
    #[default]
    Linear,
    /// A logarithmic axis (base 10): small late layers stay visible. Stems start at the
    /// bottom of the axis.
    Log,
}

/// One stem of a stem plot, ready to draw.
#[derive(Debug, Clone, PartialEq)]
pub struct Stem {
    /// The time τ.
    pub time: f64,
    /// The energy w.
    pub weight: f64,
    /// The bounce count, when known.
    pub bounces: Option<u32>,
    /// The weight as text (a fraction for exact trains).
    pub label: String,
}

/// Anything that can be drawn as stems: [`ImpulseTrain`] and [`LayeredTrain`] of any scalar.
pub trait Stems {
    /// The stems, in time order (one per bounce layer and time for a layered train).
    fn stems(&self) -> Vec<Stem>;
    /// The stems of the summed train: one per distinct time.
    fn summed_stems(&self) -> Vec<Stem> {
        self.stems()
    }
}

impl<S: Scalar> Stems for ImpulseTrain<S> {
    fn stems(&self) -> Vec<Stem> {
        self.terms()
            .iter()
            .map(|t| Stem {
                time: t.time.to_f64(),
                weight: t.weight.to_f64(),
                bounces: None,
                label: scalar_label(&t.weight),
            })
            .collect()
    }
}

impl<S: Scalar> Stems for LayeredTrain<S> {
    fn summed_stems(&self) -> Vec<Stem> {
        self.train().stems()
    }

    fn stems(&self) -> Vec<Stem> {
        self.terms()
            .iter()
            .map(|t| Stem {
                time: t.time.to_f64(),
                weight: t.weight.to_f64(),
                bounces: Some(t.bounces),
                label: scalar_label(&t.weight),
            })
            .collect()
    }
}

fn invalid(field: &str, message: &str) -> PlotError {
    PlotError::InvalidInput {
        field: field.to_string(),
        message: message.to_string(),
    }
}

/// A number as short text: integers plainly, otherwise four significant digits.
fn float_label(v: f64) -> String {
    if v == 0.0 {
        return "0".to_string();
    }
    if v.fract() == 0.0 && v.abs() < 1e6 {
        return format!("{v:.0}");
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        let text = format!("{v:.3e}");
        return match text.split_once('e') {
            Some((mantissa, exponent)) if mantissa.contains('.') => format!(
                "{}e{exponent}",
                mantissa.trim_end_matches('0').trim_end_matches('.')
            ),
            _ => text,
        };
    }
    let digits = (3 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Axis ticks for an axis of the given span: like [`float_label`], with rounding noise
/// around zero snapped to 0.
fn axis_label(span: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| {
        if v.abs() <= span.abs() * 1e-9 {
            "0".to_string()
        } else {
            float_label(*v)
        }
    }
}

/// An exact value as a fraction when it is short, else as a decimal.
fn exact_label(x: &Exact) -> String {
    let s = format_exact(x);
    if s.len() <= 9 {
        s
    } else {
        float_label(x.to_f64())
    }
}

fn scalar_label<S: Scalar>(x: &S) -> String {
    if S::EXACT {
        match x.to_exact() {
            Some(e) => exact_label(&e),
            None => float_label(x.to_f64()),
        }
    } else {
        float_label(x.to_f64())
    }
}

/// Colour of bounce layer k (Tableau 10).
fn bounce_color(k: u32) -> RGBColor {
    const PALETTE: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(255, 127, 14),
        RGBColor(44, 160, 44),
        RGBColor(214, 39, 40),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    PALETTE[k as usize % PALETTE.len()]
}

fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
}

fn anchored(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    font(size).pos(Pos::new(h, v))
}

pub(crate) fn ensure_font() -> Result<(), PlotError> {
    static LOADED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *LOADED.get_or_init(|| {
        plotters::style::register_font(FONT, FontStyle::Normal, FONT_BYTES).is_ok()
    });
    if ok {
        Ok(())
    } else {
        Err(PlotError::Font)
    }
}

/// A drawing error inside a figure, before the path is attached.
struct DrawErr(String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawErr {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawErr(e.to_string())
    }
}

/// A figure that can be drawn on any plotters backend.
trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr>;
}

/// Draws `figure` into `path`, choosing the backend by the extension.
fn save(path: &Path, figure: &impl Figure) -> Result<(), PlotError> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .unwrap_or("")
        .to_ascii_lowercase();
    let draw_err = |e: DrawErr| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.0,
    };
    let io_err = |e: std::io::Error| PlotError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    match extension.as_str() {
        "svg" => {
            ensure_font()?;
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, figure.size()).into_drawing_area();
                root.fill(&WHITE).map_err(|e| draw_err(e.into()))?;
                figure.draw(&root).map_err(draw_err)?;
                root.present().map_err(|e| draw_err(e.into()))?;
            }
            std::fs::write(path, text).map_err(io_err)
        }
        "png" => {
            ensure_font()?;
            // Fail early, with the operating system's reason, if the file cannot be created.
            std::fs::File::create(path).map_err(io_err)?;
            let root = BitMapBackend::new(path, figure.size()).into_drawing_area();
            root.fill(&WHITE).map_err(|e| draw_err(e.into()))?;
            figure.draw(&root).map_err(draw_err)?;
            root.present().map_err(|e| draw_err(e.into()))
        }
        _ => Err(PlotError::UnsupportedFormat {
            path: path.to_path_buf(),
            extension,
        }),
    }
}

fn check_stems(stems: &[Stem]) -> Result<(), PlotError> {
    for (i, s) in stems.iter().enumerate() {
        if !s.time.is_finite() || !s.weight.is_finite() {
            return Err(invalid(
                &format!("train.terms[{i}]"),
                &format!("time {} / weight {} is not finite", s.time, s.weight),
            ));
        }
    }
    Ok(())
}

/// A padded range around the values, never empty.
fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    if span <= 0.0 {
        let half = if lo == 0.0 { 1.0 } else { lo.abs() * 0.5 };
        return (lo - half, hi + half);
    }
    (lo - span * pad, hi + span * pad)
}

/// Lowers the bottom of one of two y ranges (each containing 0) so that 0 sits at the same
/// height on both axes: a stem's foot and a zero bin value then line up.
fn align_zeros(a: (f64, f64), b: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let below = |(lo, hi): (f64, f64)| -lo / (hi - lo);
    if !(a.1 > 0.0 && b.1 > 0.0) {
        return (a, b);
    }
    let f = below(a).max(below(b));
    let lower = |(lo, hi): (f64, f64)| (lo.min(-f / (1.0 - f) * hi), hi);
    (lower(a), lower(b))
}

/// The y range for stems from 0 to each weight, with headroom for labels.
fn weight_range(weights: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (0.0f64, 0.0f64);
    for w in weights {
        lo = lo.min(w);
        hi = hi.max(w);
    }
    if lo == 0.0 && hi == 0.0 {
        return (0.0, 1.0);
    }
    let span = hi - lo;
    (
        if lo < 0.0 { lo - 0.12 * span } else { 0.0 },
        if hi > 0.0 { hi + 0.15 * span } else { 0.0 },
    )
}

// ---------------------------------------------------------------------------------------
// 1. TPRF stem plot

struct TprfFigure<'a> {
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
                if !b.values.is_empty() {
                    xs.push(b.start);
                    xs.push(b.start + b.width * b.values.len() as f64);
                    ys.extend(b.values.iter().copied());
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
            if let Some(b) = o.bins.as_ref().filter(|b| !b.values.is_empty()) {
                let fill = RGBColor(44, 160, 44);
                chart.draw_secondary_series(b.values.iter().enumerate().map(|(i, v)| {
                    let a = b.start + b.width * i as f64;
                    Rectangle::new([(a, 0.0), (a + b.width, *v)], fill.mix(0.18).filled())
                }))?;
                let mut steps = Vec::with_capacity(2 * b.values.len() + 2);
                steps.push((b.start, 0.0));
                for (i, v) in b.values.iter().enumerate() {
                    let a = b.start + b.width * i as f64;
                    steps.push((a, *v));
                    steps.push((a + b.width, *v));
                }
                steps.push((b.start + b.width * b.values.len() as f64, 0.0));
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

struct LayersFigure<'a> {
    title: &'a str,
    stems: Vec<Stem>,
    max_layers: u32,
    scale: YScale,
    /// Each layer's total energy as text, by (grouped) layer.
    totals: BTreeMap<u32, String>,
}

fn superscript(n: i32) -> String {
    const DIGITS: [char; 10] = ['⁰', '¹', '²', '³', '⁴', '⁵', '⁶', '⁷', '⁸', '⁹'];
    let mut out = String::new();
    if n < 0 {
        out.push('⁻');
    }
    for c in n.unsigned_abs().to_string().chars() {
        out.push(DIGITS[c.to_digit(10).unwrap_or(0) as usize]);
    }
    out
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
pub fn plot_bounce_layers<S: Scalar>(
    path: impl AsRef<Path>,
    title: &str,
    train: &LayeredTrain<S>,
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

// ---------------------------------------------------------------------------------------
// 3. World diagram

struct WorldFigure<'a> {
    world: &'a World,
}

const WORLD_W: i32 = 1200;
const WORLD_H: i32 = 500;
const LINE_Y: i32 = 270;
const CELL_TOP: i32 = 180;
const CELL_BOTTOM: i32 = 360;

/// The shade of a medium: near-white for index 1, bluer for larger contrast.
fn medium_fill(index: &Exact) -> RGBColor {
    let n = index.to_f64();
    if n == 1.0 {
        return RGBColor(250, 252, 255);
    }
    let t = ((n - 1.0).abs() / 1.5).clamp(0.15, 1.0);
    let mix = |c: f64| (255.0 - t * (255.0 - c)).round() as u8;
    RGBColor(mix(110.0), mix(160.0), mix(235.0))
}

fn coefficient_text(arrow: &str, c: &Coefficients) -> String {
    format!(
        "{arrow} R = {}, T = {}",
        exact_label(&c.reflectance),
        exact_label(&c.transmittance)
    )
}

/// The label lines of an interface, top to bottom.
fn interface_lines(index: usize, kernel: &ScatteringKernel, fresnel: bool) -> Vec<String> {
    let mut lines = vec![format!("I{index}")];
    match kernel {
        ScatteringKernel::Scatter {
            from_left,
            from_right,
        } => {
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

fn arrow<DB: DrawingBackend>(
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
struct PositionScale {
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

/// The largest font size up to `size` (and at least 12) at which `title` fits in `max_px`.
fn caption_size<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    size: f64,
    max_px: u32,
) -> f64 {
    let mut s = size;
    while s > 12.0
        && root
            .estimate_text_size(title, &font(s))
            .is_ok_and(|(w, _)| w > max_px)
    {
        s -= 1.0;
    }
    s
}

/// Splits `text` into lines at most `max_px` wide at font size `size`, keeping at most
/// `max_lines` (the last one ends in "…" when text is cut).
fn wrap_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    size: f64,
    max_px: i32,
    max_lines: usize,
) -> Vec<String> {
    let style = font(size);
    let fits = |s: &str| {
        root.estimate_text_size(s, &style).map_or(
            s.chars().count() as f64 * size * 0.6 <= max_px as f64,
            |(w, _)| w as i32 <= max_px,
        )
    };
    let mut lines: Vec<String> = Vec::new();
    let mut line = String::new();
    for word in text.split_whitespace() {
        let candidate = if line.is_empty() {
            word.to_string()
        } else {
            format!("{line} {word}")
        };
        if fits(&candidate) || line.is_empty() {
            line = candidate;
        } else {
            lines.push(std::mem::replace(&mut line, word.to_string()));
        }
    }
    if !line.is_empty() {
        lines.push(line);
    }
    if lines.len() > max_lines {
        lines.truncate(max_lines);
        let last = &mut lines[max_lines - 1];
        while !last.is_empty() && !fits(&format!("{last} …")) {
            last.pop();
        }
        last.push_str(" …");
    }
    lines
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
            let fresnel = matches!(interface.kind, crate::world::InterfaceKind::Fresnel);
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
                ScatteringKernel::Scatter { .. } => (BLACK.stroke_width(5), BLACK),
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
/// use tprf::{plot::plot_world, WorldSpec, Interface, Emitter, Observer, parse_exact as q};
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
pub fn plot_world(path: impl AsRef<Path>, world: &World) -> Result<(), PlotError> {
    save(path.as_ref(), &WorldFigure { world })
}

// ---------------------------------------------------------------------------------------
// 4. Wavefront trees

fn event_short(node: &WavefrontNode, world: &World) -> String {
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

fn check_tree(tree: &WavefrontTree) -> Result<(), PlotError> {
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

struct SpaceTimeFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
}

/// A label waiting to be placed: text, pixel anchor, colour, anchor sides, size, whether it
/// gets a white box, priority (lower first).
struct Label {
    text: String,
    at: (i32, i32),
    color: RGBColor,
    h: HPos,
    v: VPos,
    size: f64,
    boxed: bool,
    priority: u8,
}

/// Draws labels in priority order, skipping any that would overlap one already drawn.
fn place_labels<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    mut labels: Vec<Label>,
) -> Result<(), DrawErr> {
    labels.sort_by_key(|l| l.priority);
    let mut placed: Vec<[i32; 4]> = Vec::new();
    for l in &labels {
        if l.text.is_empty() {
            continue;
        }
        let style = anchored(l.size, l.h, l.v).color(&l.color);
        let (w, h) = root.estimate_text_size(&l.text, &style)?;
        let (w, h) = (w as i32, h as i32);
        let x0 = match l.h {
            HPos::Left => l.at.0,
            HPos::Center => l.at.0 - w / 2,
            HPos::Right => l.at.0 - w,
        };
        let y0 = match l.v {
            VPos::Top => l.at.1,
            VPos::Center => l.at.1 - h / 2,
            VPos::Bottom => l.at.1 - h,
        };
        let rect = [x0 - 4, y0 - 1, x0 + w + 4, y0 + h + 1];
        if placed
            .iter()
            .any(|r| rect[0] < r[2] && r[0] < rect[2] && rect[1] < r[3] && r[1] < rect[3])
        {
            continue;
        }
        placed.push(rect);
        if l.boxed {
            root.draw(&Rectangle::new(
                [(rect[0] + 2, rect[1]), (rect[2] - 2, rect[3])],
                WHITE.mix(0.85).filled(),
            ))?;
        }
        root.draw(&Text::new(l.text.clone(), l.at, style))?;
    }
    Ok(())
}

/// A legend entry of a hand-drawn legend.
enum Key {
    Line(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    Ring(RGBColor),
    Dot(RGBColor),
}

fn draw_key<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    key: &Key,
    text: &str,
    (x, y): (i32, i32),
) -> Result<(), DrawErr> {
    let c = (x + 12, y);
    match key {
        Key::Line(color) => area.draw(&PathElement::new(
            vec![(x, y), (x + 24, y)],
            color.stroke_width(3),
        ))?,
        Key::Triangle(color) => area.draw(&TriangleMarker::new(c, 7, color.filled()))?,
        Key::Cross(color) => area.draw(&Cross::new(c, 6, color.stroke_width(2)))?,
        Key::Ring(color) => area.draw(&Circle::new(c, 5, color.stroke_width(2)))?,
        Key::Dot(color) => area.draw(&Circle::new(c, 7, color.filled()))?,
    }
    area.draw(&Text::new(
        text.to_string(),
        (x + 34, y),
        anchored(14.0, HPos::Left, VPos::Center),
    ))?;
    Ok(())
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
                ScatteringKernel::Scatter { .. } => BLACK.mix(0.55).stroke_width(3),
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
/// use tprf::{plot::plot_wavefront_tree, wavefront_tree, WorldSpec, Interface, Emitter, Observer, parse_exact as q};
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
    path: impl AsRef<Path>,
    tree: &WavefrontTree,
    world: &World,
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(path.as_ref(), &SpaceTimeFigure { tree, world })
}

struct AbstractTreeFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
    /// Node ids shown, with (depth, slot centre).
    layout: Vec<(usize, usize, f64)>,
    /// Nodes whose children are not shown.
    elided: Vec<usize>,
    slots: usize,
    depth: usize,
}

const BOX_W: i32 = 150;
const BOX_H: i32 = 44;
const SLOT_W: i32 = 162;
const ROW_H: i32 = 92;

/// A tidy tree layout: leaves take consecutive slots, parents are centred over their children.
struct TreeLayout {
    children: Vec<Vec<usize>>,
    max: usize,
    next_slot: usize,
    layout: Vec<(usize, usize, f64)>,
    elided: Vec<usize>,
    depth: usize,
}

impl TreeLayout {
    /// Places the subtree of `id` (at `depth`), returning its slot centre.
    fn place(&mut self, id: usize, depth: usize) -> f64 {
        self.depth = self.depth.max(depth);
        let kids = self.children[id].clone();
        let centre = if kids.is_empty() || depth >= self.max {
            if !kids.is_empty() {
                self.elided.push(id);
            }
            self.next_slot += 1;
            (self.next_slot - 1) as f64
        } else {
            let xs: Vec<f64> = kids.iter().map(|&c| self.place(c, depth + 1)).collect();
            (xs[0] + xs[xs.len() - 1]) / 2.0
        };
        self.layout.push((id, depth, centre));
        centre
    }
}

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
        let mut placer = TreeLayout {
            children,
            max: max_generations,
            next_slot: 0,
            layout: Vec::new(),
            elided: Vec::new(),
            depth: 0,
        };
        for r in roots {
            placer.place(r, 0);
        }
        AbstractTreeFigure {
            tree,
            world,
            layout: placer.layout,
            elided: placer.elided,
            slots: placer.next_slot,
            depth: placer.depth,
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
/// use tprf::{plot::plot_wavefront_tree_abstract, wavefront_tree, WorldSpec, Interface, Emitter, Observer, parse_exact as q};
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
    path: impl AsRef<Path>,
    tree: &WavefrontTree,
    world: &World,
    max_generations: usize,
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(
        path.as_ref(),
        &AbstractTreeFigure::new(tree, world, max_generations),
    )
}

// ---------------------------------------------------------------------------------------
// 5. Streak image

struct StreakFigure<'a> {
    tree: &'a WavefrontTree,
    world: &'a World,
    /// Energy per (time row, position column).
    grid: Vec<Vec<f64>>,
    x_range: (f64, f64),
    t_range: (f64, f64),
}

/// The colour of a value in [0, 1]: black, purple, red, orange, pale yellow (like "inferno").
fn heat_color(v: f64) -> RGBColor {
    const STOPS: [(f64, (f64, f64, f64)); 5] = [
        (0.0, (0.0, 0.0, 4.0)),
        (0.25, (87.0, 16.0, 110.0)),
        (0.5, (188.0, 55.0, 84.0)),
        (0.75, (249.0, 142.0, 9.0)),
        (1.0, (252.0, 255.0, 164.0)),
    ];
    let v = v.clamp(0.0, 1.0);
    for pair in STOPS.windows(2) {
        let ((a, ca), (b, cb)) = (pair[0], pair[1]);
        if v <= b {
            let f = (v - a) / (b - a);
            let mix = |x: f64, y: f64| (x + (y - x) * f).round() as u8;
            return RGBColor(mix(ca.0, cb.0), mix(ca.1, cb.1), mix(ca.2, cb.2));
        }
    }
    RGBColor(252, 255, 164)
}

/// Decades shown by the streak image's logarithmic colour scale.
const STREAK_DECADES: f64 = 4.0;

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
/// use tprf::{plot::plot_streak, wavefront_tree, WorldSpec, Interface, Emitter, parse_exact as q};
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
    path: impl AsRef<Path>,
    tree: &WavefrontTree,
    world: &World,
    resolution: (usize, usize),
) -> Result<(), PlotError> {
    check_tree(tree)?;
    save(path.as_ref(), &StreakFigure::new(tree, world, resolution))
}

#[cfg(test)]
mod tests {
    use super::align_zeros;

    #[test]
    fn align_zeros_puts_both_zeros_at_the_same_height() {
        // a: 0 at the bottom; b: 0 a quarter of the way up ((0 − (−1)) / (3 − (−1)) = 1/4).
        // a must drop to −1/3 so that 1/3 / (1 + 1/3) = 1/4.
        let (a, b) = align_zeros((0.0, 1.0), (-1.0, 3.0));
        assert_eq!(b, (-1.0, 3.0));
        assert!((a.0 + 1.0 / 3.0).abs() < 1e-15 && a.1 == 1.0, "{a:?}");
        // Already aligned, or one range all negative: unchanged.
        assert_eq!(
            align_zeros((0.0, 1.0), (0.0, 5.0)),
            ((0.0, 1.0), (0.0, 5.0))
        );
        assert_eq!(
            align_zeros((0.0, 1.0), (-2.0, 0.0)),
            ((0.0, 1.0), (-2.0, 0.0))
        );
    }
}
