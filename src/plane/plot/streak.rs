//! The streak image figure: pixels (rows) against time (columns), log colour scale.

use crate::plane::streak::StreakImage;
use crate::plot::{anchored, font, heat_color, DrawErr, Figure, STREAK_DECADES};
use crate::scalar::exact_to_f64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

pub(crate) struct StreakFigure<'a> {
    pub image: &'a StreakImage,
}

impl Figure for StreakFigure<'_> {
    fn size(&self) -> (u32, u32) {
        (1100, 700)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), DrawErr> {
        let img = self.image;
        let (l, t, r, b) = (90i32, 50i32, 960i32, 620i32);
        root.draw(&Text::new(
            format!(
                "streak image of camera {:?}: {} pixels × {} bins",
                img.camera,
                img.pixels,
                img.bins.count()
            ),
            (l, 14),
            font(20.0),
        ))?;
        root.draw(&Rectangle::new([(l, t), (r, b)], heat_color(0.0).filled()))?;
        let nb = img.bins.count().max(1);
        let np = img.pixels.max(1);
        let max = img.max();
        let cw = (r - l) as f64 / nb as f64;
        let ch = (b - t) as f64 / np as f64;
        if max > 0.0 {
            for p in 0..img.pixels {
                for k in 0..img.bins.count() {
                    let v = img.at(p, k);
                    if v <= 0.0 {
                        continue;
                    }
                    let level = ((v / max).log10() + STREAK_DECADES) / STREAK_DECADES;
                    if level <= 0.0 {
                        continue;
                    }
                    let x0 = l + (k as f64 * cw) as i32;
                    let x1 = (l + ((k + 1) as f64 * cw) as i32).max(x0 + 1);
                    let y0 = t + (p as f64 * ch) as i32;
                    let y1 = (t + ((p + 1) as f64 * ch) as i32).max(y0 + 1);
                    root.draw(&Rectangle::new(
                        [(x0, y0), (x1, y1)],
                        heat_color(level.max(0.02)).filled(),
                    ))?;
                }
            }
        }
        // Axes.
        let start = exact_to_f64(img.bins.start());
        let end = exact_to_f64(&img.bins.end());
        for i in 0..=5 {
            let x = l + ((r - l) as f64 * i as f64 / 5.0) as i32;
            let tv = start + (end - start) * i as f64 / 5.0;
            root.draw(&PathElement::new(
                vec![(x, b), (x, b + 6)],
                BLACK.stroke_width(1),
            ))?;
            root.draw(&Text::new(
                crate::plot::float_label(tv),
                (x, b + 10),
                anchored(14.0, HPos::Center, VPos::Top),
            ))?;
        }
        root.draw(&Text::new(
            "time (optical path length)".to_string(),
            ((l + r) / 2, b + 34),
            anchored(16.0, HPos::Center, VPos::Top),
        ))?;
        for i in 0..=4 {
            let p = ((np - 1) as f64 * i as f64 / 4.0).round() as usize;
            let y = t + ((p as f64 + 0.5) * ch) as i32;
            root.draw(&PathElement::new(
                vec![(l - 6, y), (l, y)],
                BLACK.stroke_width(1),
            ))?;
            root.draw(&Text::new(
                p.to_string(),
                (l - 10, y),
                anchored(14.0, HPos::Right, VPos::Center),
            ))?;
        }
        root.draw(&Text::new(
            "pixel (0 = left of view)".to_string(),
            (18, (t + b) / 2 - 80),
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
                crate::plot::float_label(max * 10f64.powi(-d))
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
