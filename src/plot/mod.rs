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
//! - [`plot_lines`]: line, point and stem series on shared axes (the inverse problems'
//!   figures).
//!
//! Figures of line worlds (world diagrams, wavefront trees, streak images) are in
//! [`crate::line::plot`].

use crate::response::{ImpulseTrain, LayeredTrain};
use crate::scalar::{format_exact, Exact, Scalar};
use crate::sensor::Bins;
use crate::time::Time;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::{Path, PathBuf};

pub(crate) const FONT: &str = "sans-serif";
pub(crate) const FONT_BYTES: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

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
        /// What is wrong, e.g. `overlay.bin_values[3]`.
        field: String,
        /// Why.
        message: String,
    },
}

/// A measured signal to draw over a TPRF: plain data, so any sensor model can supply it.
///
/// Stems are energies (integrals of Dirac terms); a curve is a density (energy per unit time)
/// and bins hold per-bin values, so overlays are drawn against a second y axis on the right.
/// The bins are the sensor's [`Bins`], one value per bin.
///
/// # Example
/// ```
/// use tprf::plot::Overlay;
/// let o = Overlay::curve("gaussian sensor", vec![(0.0, 0.0), (1.0, 0.5), (2.0, 0.0)])
///     .with_bins("0,0.5,4".parse()?, vec![0.1, 0.4, 0.4, 0.1]);
/// assert_eq!(o.bin_values.len(), o.bins.as_ref().unwrap().count());
/// # Ok::<(), tprf::sensor::SensorError>(())
/// ```
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Overlay {
    /// A name for the legend, e.g. "sensor response (σ = 0.1)".
    pub label: String,
    /// A sampled curve (time, value), drawn as a line; may be empty.
    pub curve: Vec<(f64, f64)>,
    /// The bins of a binned measurement, drawn as steps with shaded bars.
    pub bins: Option<Bins>,
    /// The value of each bin (as many as the bins have).
    pub bin_values: Vec<f64>,
    /// Legend texts (curve, bins) replacing "label: density" and "label: bin values".
    pub legend: Option<(String, String)>,
}

impl Overlay {
    /// An overlay holding a sampled curve.
    pub fn curve(label: &str, curve: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.to_string(),
            curve,
            ..Self::default()
        }
    }

    /// An overlay holding a binned measurement: one value per bin of `bins`.
    pub fn bins(label: &str, bins: Bins, values: Vec<f64>) -> Self {
        Self {
            label: label.to_string(),
            ..Self::default()
        }
        .with_bins(bins, values)
    }

    /// Adds a binned measurement (builder style): one value per bin of `bins`.
    pub fn with_bins(mut self, bins: Bins, values: Vec<f64>) -> Self {
        self.bins = Some(bins);
        self.bin_values = values;
        self
    }

    /// Names the curve and the bins in the legend (builder style), instead of the default
    /// "label: density" and "label: bin values"; "(right axis)" is appended to both.
    ///
    /// # Example
    /// ```
    /// use tprf::{ImpulseTrain, plot::{plot_tprf, Overlay}};
    /// let o = Overlay::curve("s", vec![(0.0, 0.5), (1.0, 0.5)])
    ///     .with_bins("0,1,1".parse().unwrap(), vec![0.4])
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
            if self.bin_values.len() != b.count() {
                return Err(invalid(
                    "overlay.bin_values",
                    &format!(
                        "has {} values for {} bins",
                        self.bin_values.len(),
                        b.count()
                    ),
                ));
            }
            let (start, width) = (b.start_f64(), b.width_f64());
            if !(start.is_finite() && width.is_finite() && width > 0.0) {
                return Err(invalid(
                    "overlay.bins",
                    &format!("start {start} / width {width} are not finite in f64"),
                ));
            }
        }
        if let Some(i) = self.bin_values.iter().position(|v| !v.is_finite()) {
            return Err(invalid(
                &format!("overlay.bin_values[{i}]"),
                &format!("{} is not finite", self.bin_values[i]),
            ));
        }
        Ok(())
    }

    fn is_empty(&self) -> bool {
        self.curve.is_empty() && (self.bins.is_none() || self.bin_values.is_empty())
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

impl<T: Time, W: Scalar> Stems for ImpulseTrain<T, W> {
    fn stems(&self) -> Vec<Stem> {
        self.terms()
            .iter()
            .map(|t| Stem {
                time: t.time.nearest_f64(),
                weight: t.weight.to_f64(),
                bounces: None,
                label: scalar_label(&t.weight),
            })
            .collect()
    }
}

impl<T: Time, W: Scalar> Stems for LayeredTrain<T, W> {
    fn summed_stems(&self) -> Vec<Stem> {
        self.train().stems()
    }

    fn stems(&self) -> Vec<Stem> {
        self.terms()
            .iter()
            .map(|t| Stem {
                time: t.time.nearest_f64(),
                weight: t.weight.to_f64(),
                bounces: Some(t.bounces),
                label: scalar_label(&t.weight),
            })
            .collect()
    }
}

pub(crate) fn invalid(field: &str, message: &str) -> PlotError {
    PlotError::InvalidInput {
        field: field.to_string(),
        message: message.to_string(),
    }
}

/// A number as short text: integers plainly, otherwise four significant digits.
pub(crate) fn float_label(v: f64) -> String {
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
pub(crate) fn axis_label(span: f64) -> impl Fn(&f64) -> String {
    move |v: &f64| {
        if v.abs() <= span.abs() * 1e-9 {
            "0".to_string()
        } else {
            float_label(*v)
        }
    }
}

/// An exact value as a fraction when it is short, else as a decimal.
pub(crate) fn exact_label(x: &Exact) -> String {
    let s = format_exact(x);
    if s.len() <= 9 {
        s
    } else {
        float_label(x.to_f64())
    }
}

pub(crate) fn scalar_label<S: Scalar>(x: &S) -> String {
    if S::EXACT {
        match x.to_exact() {
            Some(e) => exact_label(&e),
            None => float_label(x.to_f64()),
        }
    } else {
        float_label(x.to_f64())
    }
}

/// The colour of a value in [0, 1]: black, purple, red, orange, pale yellow (like "inferno").
pub(crate) fn heat_color(v: f64) -> RGBColor {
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
pub(crate) const STREAK_DECADES: f64 = 4.0;

/// Colour of bounce layer k (Tableau 10).
pub(crate) fn bounce_color(k: u32) -> RGBColor {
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

pub(crate) fn font(size: f64) -> TextStyle<'static> {
    TextStyle::from((FONT, size).into_font())
}

pub(crate) fn anchored(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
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
pub(crate) struct DrawErr(pub(crate) String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawErr {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawErr(e.to_string())
    }
}

/// A figure that can be drawn on any plotters backend.
pub(crate) trait Figure {
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr>;
}

/// The image formats figures are drawn in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ImageFormat {
    /// Scalable vector graphics: text stays text, so labels are searchable.
    Svg,
    /// A PNG bitmap.
    Png,
}

impl ImageFormat {
    /// The format named by a path's extension (`.svg` or `.png`, any case).
    ///
    /// # Example
    /// ```
    /// use tprf::plot::ImageFormat;
    /// assert_eq!(ImageFormat::from_path("a/b.PNG".as_ref())?, ImageFormat::Png);
    /// assert!(ImageFormat::from_path("b.jpg".as_ref()).is_err());
    /// # Ok::<(), tprf::plot::PlotError>(())
    /// ```
    pub fn from_path(path: &Path) -> Result<Self, PlotError> {
        let extension = path
            .extension()
            .and_then(|e| e.to_str())
            .unwrap_or("")
            .to_ascii_lowercase();
        match extension.as_str() {
            "svg" => Ok(ImageFormat::Svg),
            "png" => Ok(ImageFormat::Png),
            _ => Err(PlotError::UnsupportedFormat {
                path: path.to_path_buf(),
                extension,
            }),
        }
    }

    /// The usual file extension, `svg` or `png`.
    pub fn extension(self) -> &'static str {
        match self {
            ImageFormat::Svg => "svg",
            ImageFormat::Png => "png",
        }
    }
}

/// A figure drawn into memory: the bytes of an SVG or PNG file, to be written later (the
/// command line draws every figure first and writes all its outputs together).
///
/// # Example
/// ```
/// use tprf::{ImpulseTrain, plot::{plot_tprf, Image, ImageFormat}};
/// let mut image = Image::new(ImageFormat::Svg);
/// plot_tprf(&mut image, "in memory", &ImpulseTrain::from_pairs([(1.0, 0.5)]), None)?;
/// assert!(String::from_utf8_lossy(&image.bytes).contains("in memory"));
/// # Ok::<(), tprf::plot::PlotError>(())
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    /// The format the figure is drawn in.
    pub format: ImageFormat,
    /// The file's bytes (empty until a figure is drawn).
    pub bytes: Vec<u8>,
}

impl Image {
    /// An empty image of the given format.
    pub fn new(format: ImageFormat) -> Self {
        Self {
            format,
            bytes: Vec::new(),
        }
    }
}

/// Where a figure goes: a path (`.svg` or `.png`), written under the policy of
/// [`crate::io::output`] (atomically, folders created, devices and FIFOs written through), or
/// an [`Image`] in memory.
pub trait ImageTarget {
    /// The format to draw in.
    fn format(&self) -> Result<ImageFormat, PlotError>;
    /// A name for error messages.
    fn name(&self) -> PathBuf;
    /// Takes the drawn file.
    fn accept(self, bytes: Vec<u8>) -> Result<(), PlotError>;
}

impl<P: AsRef<Path>> ImageTarget for P {
    fn format(&self) -> Result<ImageFormat, PlotError> {
        ImageFormat::from_path(self.as_ref())
    }
    fn name(&self) -> PathBuf {
        self.as_ref().to_path_buf()
    }
    fn accept(self, bytes: Vec<u8>) -> Result<(), PlotError> {
        crate::io::output::write(self.as_ref(), &bytes).map_err(|e| PlotError::Io {
            path: self.name(),
            message: e.to_string(),
        })
    }
}

impl ImageTarget for &mut Image {
    fn format(&self) -> Result<ImageFormat, PlotError> {
        Ok(self.format)
    }
    fn name(&self) -> PathBuf {
        PathBuf::from(format!("<{} image in memory>", self.format.extension()))
    }
    fn accept(self, bytes: Vec<u8>) -> Result<(), PlotError> {
        self.bytes = bytes;
        Ok(())
    }
}

/// Draws `figure` in memory in `format` and returns the file's bytes.
pub(crate) fn encode(figure: &impl Figure, format: ImageFormat) -> Result<Vec<u8>, DrawErr> {
    ensure_font().map_err(|e| DrawErr(e.to_string()))?;
    let (w, h) = figure.size();
    match format {
        ImageFormat::Svg => {
            let mut text = String::new();
            {
                let root = SVGBackend::with_string(&mut text, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            Ok(text.into_bytes())
        }
        ImageFormat::Png => {
            let mut pixels = vec![0u8; w as usize * h as usize * 3];
            {
                let root = BitMapBackend::with_buffer(&mut pixels, (w, h)).into_drawing_area();
                root.fill(&WHITE)?;
                figure.draw(&root)?;
                root.present()?;
            }
            let mut png = Vec::new();
            image::ImageEncoder::write_image(
                image::codecs::png::PngEncoder::new(&mut png),
                &pixels,
                w,
                h,
                image::ColorType::Rgb8,
            )
            .map_err(|e| DrawErr(format!("encoding the PNG: {e}")))?;
            Ok(png)
        }
    }
}

/// Draws `figure` and hands the file to `target`, choosing the format by its extension.
pub(crate) fn save(target: impl ImageTarget, figure: &impl Figure) -> Result<(), PlotError> {
    let format = target.format()?;
    ensure_font()?;
    let bytes = encode(figure, format).map_err(|e| PlotError::Draw {
        path: target.name(),
        message: e.0,
    })?;
    target.accept(bytes)
}

pub(crate) fn check_stems(stems: &[Stem]) -> Result<(), PlotError> {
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
pub(crate) fn padded_range(values: impl IntoIterator<Item = f64>, pad: f64) -> (f64, f64) {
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
pub(crate) fn align_zeros(a: (f64, f64), b: (f64, f64)) -> ((f64, f64), (f64, f64)) {
    let below = |(lo, hi): (f64, f64)| -lo / (hi - lo);
    if !(a.1 > 0.0 && b.1 > 0.0) {
        return (a, b);
    }
    let f = below(a).max(below(b));
    let lower = |(lo, hi): (f64, f64)| (lo.min(-f / (1.0 - f) * hi), hi);
    (lower(a), lower(b))
}

/// The y range for stems from 0 to each weight, with headroom for labels.
pub(crate) fn weight_range(weights: impl IntoIterator<Item = f64>) -> (f64, f64) {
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

/// The largest font size up to `size` (and at least 12) at which `title` fits in `max_px`.
pub(crate) fn caption_size<DB: DrawingBackend>(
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
pub(crate) fn wrap_text<DB: DrawingBackend>(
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

/// A label waiting to be placed: text, pixel anchor, colour, anchor sides, size, whether it
/// gets a white box, priority (lower first).
pub(crate) struct Label {
    pub(crate) text: String,
    pub(crate) at: (i32, i32),
    pub(crate) color: RGBColor,
    pub(crate) h: HPos,
    pub(crate) v: VPos,
    pub(crate) size: f64,
    pub(crate) boxed: bool,
    pub(crate) priority: u8,
}

/// Draws labels in priority order, skipping any that would overlap one already drawn.
pub(crate) fn place_labels<DB: DrawingBackend>(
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

pub(crate) fn superscript(n: i32) -> String {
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

/// A legend entry of a hand-drawn legend.
pub(crate) enum Key {
    Line(RGBColor),
    Triangle(RGBColor),
    Cross(RGBColor),
    Ring(RGBColor),
    Dot(RGBColor),
}

pub(crate) fn draw_key<DB: DrawingBackend>(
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

mod lines;
mod tprf;

pub use lines::{plot_lines, Series, SeriesKind};
pub use tprf::{plot_bounce_layers, plot_tprf};

/// A tidy tree layout shared by the 1D wavefront-tree and 2D beam-tree figures: leaves take
/// consecutive slots, parents are centred over their children, and nodes at depth `max` with
/// children are elided (their subtrees not drawn).
pub(crate) struct TreeLayout {
    children: Vec<Vec<usize>>,
    max: usize,
    /// (node, depth, slot centre) of every placed node.
    pub(crate) layout: Vec<(usize, usize, f64)>,
    /// Placed nodes whose children were not drawn.
    pub(crate) elided: Vec<usize>,
    /// The number of leaf slots used.
    pub(crate) slots: usize,
    /// The deepest depth placed.
    pub(crate) depth: usize,
}

impl TreeLayout {
    /// Lays out the trees under `roots`, where `children[i]` are node i's children, down to
    /// depth `max` (which also bounds the recursion).
    pub(crate) fn of(children: Vec<Vec<usize>>, roots: &[usize], max: usize) -> Self {
        let mut t = TreeLayout {
            children,
            max,
            layout: Vec::new(),
            elided: Vec::new(),
            slots: 0,
            depth: 0,
        };
        for &r in roots {
            t.place(r, 0);
        }
        t
    }

    /// Places the subtree of `id` (at `depth`), returning its slot centre.
    fn place(&mut self, id: usize, depth: usize) -> f64 {
        self.depth = self.depth.max(depth);
        let kids = self.children[id].clone();
        let centre = if kids.is_empty() || depth >= self.max {
            if !kids.is_empty() {
                self.elided.push(id);
            }
            self.slots += 1;
            (self.slots - 1) as f64
        } else {
            let xs: Vec<f64> = kids.iter().map(|&c| self.place(c, depth + 1)).collect();
            (xs[0] + xs[xs.len() - 1]) / 2.0
        };
        self.layout.push((id, depth, centre));
        centre
    }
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
