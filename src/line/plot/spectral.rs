//! The spectral streak figure: wavelength (rows) × time (columns) with a log colour scale,
//! and under it the colour of the time-resolved spectrum (CIE 1931 → sRGB).

use crate::line::spectral::colour::Illuminant;
use crate::line::spectral::SpectralStreak;
use crate::plot::{
    anchored, float_label, font, heat_color, invalid, save, DrawErr, Figure, ImageTarget,
    PlotError, STREAK_DECADES,
};
use crate::scalar::exact_to_f64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

struct SpectralFigure<'a> {
    streak: &'a SpectralStreak,
    // Per time bin: the exposed display colour, and the same at full brightness (hue).
    colours: Vec<[u8; 3]>,
    hues: Vec<[u8; 3]>,
    illuminant: Illuminant,
}

/// Draws a spectral streak image (wavelength × time, log colour scale) with two colour
/// strips under it: the sRGB colour of each time bin's spectrum (emitters of spectrum
/// `illuminant`; the brightest bin at the white level) and the same colours each at full
/// brightness (their hue; bins below 10⁻³ of the brightest stay black). PNG or SVG by the
/// extension.
///
/// Errors: an empty image, repeated or no visible wavelengths, or a file that cannot be
/// written.
pub fn plot_spectral_streak(
    target: impl ImageTarget,
    streak: &SpectralStreak,
    illuminant: Illuminant,
) -> Result<(), PlotError> {
    if streak.measurements.is_empty() {
        return Err(invalid("streak", "no wavelengths to draw"));
    }
    let colours = streak
        .srgb(illuminant, None)
        .map_err(|e| invalid("streak.wavelengths", &e.to_string()))?;
    let xyz = streak
        .xyz(illuminant)
        .map_err(|e| invalid("streak.wavelengths", &e.to_string()))?;
    // Bins below 1e-3 of the brightest are left black in the hue strip (their hue would be
    // that of a pulse's far tails).
    let brightest = xyz.iter().map(|c| c[1]).fold(0.0, f64::max);
    let hues = xyz
        .iter()
        .map(|c| {
            let rgb = crate::line::spectral::colour::xyz_to_linear_srgb(*c).map(|v| v.max(0.0));
            let top = rgb.iter().copied().fold(0.0, f64::max);
            if top > 0.0 && c[1] >= 1e-3 * brightest {
                rgb.map(|v| {
                    (crate::line::spectral::colour::srgb_encode(v / top) * 255.0).round() as u8
                })
            } else {
                [0, 0, 0]
            }
        })
        .collect();
    save(
        target,
        &SpectralFigure {
            streak,
            colours,
            hues,
            illuminant,
        },
    )
}

impl Figure for SpectralFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 820)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let s = self.streak;
        let (l, t, r, b) = (90i32, 50i32, 960i32, 560i32);
        root.draw(&Text::new(
            format!(
                "spectral streak image of observer {:?}: {} wavelengths × {} bins",
                s.observer,
                s.wavelengths.len(),
                s.bins.count()
            ),
            (l, 14),
            font(20.0),
        ))?;
        root.draw(&Rectangle::new([(l, t), (r, b)], heat_color(0.0).filled()))?;
        let nb = s.bins.count().max(1);
        let nw = s.wavelengths.len().max(1);
        // Rows in wavelength order, shortest at the bottom.
        let mut order: Vec<usize> = (0..s.wavelengths.len()).collect();
        order.sort_by(|&a, &c| s.wavelengths[a].cmp(&s.wavelengths[c]));
        let max = s.max();
        let cw = (r - l) as f64 / nb as f64;
        let ch = (b - t) as f64 / nw as f64;
        if max > 0.0 {
            for (row, &k) in order.iter().enumerate() {
                let y1 = b - (row as f64 * ch) as i32;
                let y0 = (b - ((row + 1) as f64 * ch) as i32).min(y1 - 1);
                for bin in 0..s.bins.count() {
                    let v = s.at(k, bin);
                    if v <= 0.0 {
                        continue;
                    }
                    let level = ((v / max).log10() + STREAK_DECADES) / STREAK_DECADES;
                    if level <= 0.0 {
                        continue;
                    }
                    let x0 = l + (bin as f64 * cw) as i32;
                    let x1 = (l + ((bin + 1) as f64 * cw) as i32).max(x0 + 1);
                    root.draw(&Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        heat_color(level.max(0.02)).filled(),
                    ))?;
                }
            }
        }
        // The colour strips.
        let strips = [
            (
                b + 14,
                b + 64,
                format!(
                    "colour ({:?} emitters; brightest bin = white level)",
                    self.illuminant
                ),
                &self.colours,
            ),
            (
                b + 92,
                b + 142,
                "hue (each bin at full brightness)".to_string(),
                &self.hues,
            ),
        ];
        for (y0, y1, label, colours) in strips {
            root.draw(&Rectangle::new([(l, y0), (r, y1)], BLACK.filled()))?;
            for (bin, c) in colours.iter().enumerate() {
                let x0 = l + (bin as f64 * cw) as i32;
                let x1 = (l + ((bin + 1) as f64 * cw) as i32).max(x0 + 1);
                root.draw(&Rectangle::new(
                    [(x0, y0), (x1, y1)],
                    RGBColor(c[0], c[1], c[2]).filled(),
                ))?;
            }
            root.draw(&Text::new(
                label,
                (l, y1 + 4),
                anchored(13.0, HPos::Left, VPos::Top),
            ))?;
        }
        // Time axis (under the strips).
        let axis = b + 180;
        let start = exact_to_f64(s.bins.start());
        let end = exact_to_f64(&s.bins.end());
        for i in 0..=5 {
            let x = l + ((r - l) as f64 * i as f64 / 5.0) as i32;
            let tv = start + (end - start) * i as f64 / 5.0;
            root.draw(&PathElement::new(
                vec![(x, axis - 6), (x, axis)],
                BLACK.stroke_width(1),
            ))?;
            root.draw(&Text::new(
                float_label(tv),
                (x, axis + 4),
                anchored(14.0, HPos::Center, VPos::Top),
            ))?;
        }
        root.draw(&PathElement::new(
            vec![(l, axis - 6), (r, axis - 6)],
            BLACK.stroke_width(1),
        ))?;
        root.draw(&Text::new(
            "time (optical path length)".to_string(),
            ((l + r) / 2, axis + 24),
            anchored(16.0, HPos::Center, VPos::Top),
        ))?;
        // Wavelength axis.
        let ticks = 5.min(nw - 1).max(1);
        for i in 0..=ticks {
            let row = ((nw - 1) as f64 * i as f64 / ticks as f64).round() as usize;
            let y = b - ((row as f64 + 0.5) * ch) as i32;
            root.draw(&PathElement::new(
                vec![(l - 6, y), (l, y)],
                BLACK.stroke_width(1),
            ))?;
            root.draw(&Text::new(
                float_label(exact_to_f64(&s.wavelengths[order[row.min(nw - 1)]])),
                (l - 10, y),
                anchored(14.0, HPos::Right, VPos::Center),
            ))?;
        }
        root.draw(&Text::new(
            "wavelength (nm)".to_string(),
            (18, (t + b) / 2 + 60),
            font(16.0).transform(FontTransform::Rotate270),
        ))?;
        // Colour bar.
        let (bl, br) = (990, 1010);
        for y in t..b {
            let v = 1.0 - (y - t) as f64 / (b - t) as f64;
            root.draw(&PathElement::new(
                vec![(bl, y), (br, y)],
                heat_color(v).stroke_width(1),
            ))?;
        }
        for d in 0..=STREAK_DECADES as i32 {
            let y = t + ((b - t) as f64 * d as f64 / STREAK_DECADES) as i32;
            let label = if max > 0.0 {
                float_label(max * 10f64.powi(-d))
            } else {
                "0".to_string()
            };
            root.draw(&Text::new(
                label,
                (br + 6, y),
                anchored(13.0, HPos::Left, VPos::Center),
            ))?;
        }
        Ok(())
    }
}
