//! `tprf spectral`: render a spectral 1D world at a list of wavelengths, write the
//! `tprf-render/2` report (one train per wavelength and observer), and optionally measure one
//! observer into a spectral streak image (wavelength × time) with its CIE colour.
//!
//! ```text
//! tprf spectral WORLD.json [--wavelengths 400:700:31] [--bounces N] [--horizon H] [--f64]
//!     [-o REPORT.json] [--streak STREAK.png --bins START,WIDTH,COUNT [--observer NAME]
//!     [--pulse SPEC] [--response SPEC] [--illuminant d65|equal] [--npy STREAK.npy]]
//! ```

use crate::BudgetArgs;
use clap::Args;
use std::path::{Path, PathBuf};
use tprf::io::output::Outputs;
use tprf::io::RenderReport;
use tprf::line::plot::plot_spectral_streak;
use tprf::line::spectral::{
    parse_wavelengths, render_spectral, spectral_streak, SpectralRender, SpectralWorld,
    SpectralWorldSpec,
};
use tprf::plot::{Image, ImageFormat};
use tprf::sensor::{Bins, Envelope, Sensor};
use tprf::{Budget, Exact, Scalar};

/// Arguments of `tprf spectral`.
#[derive(Args)]
pub struct SpectralArgs {
    /// The spectral world (JSON: a world whose media give an index model and whose values may
    /// be tables over wavelength).
    world: PathBuf,
    /// Wavelengths in nm: a list (450,550,F), a band START:END:COUNT, or `visible`
    /// (400:700:31). Default: the world's own `wavelengths`, else `visible`.
    #[arg(long)]
    wavelengths: Option<String>,
    #[command(flatten)]
    budget: BudgetArgs,
    /// Weights in f64 instead of exact rationals.
    #[arg(long)]
    f64: bool,
    /// Where to write the report (default: standard output).
    #[arg(long, short)]
    output: Option<PathBuf>,
    /// Write the spectral streak image (wavelength × time, and the colour strips) here
    /// (.png or .svg); needs --bins.
    #[arg(long)]
    streak: Option<PathBuf>,
    /// Write the streak image's expected readings as a wavelengths × bins `.npy` array.
    #[arg(long)]
    npy: Option<PathBuf>,
    /// The streak image's time bins START,WIDTH,COUNT (optical path length).
    #[arg(long)]
    bins: Option<String>,
    /// The observer to measure (default: the first).
    #[arg(long)]
    observer: Option<String>,
    /// The light pulse envelope (dirac, box:W, gaussian:SIGMA, exp:DECAY).
    #[arg(long, default_value = "dirac")]
    pulse: String,
    /// The detector response envelope.
    #[arg(long, default_value = "dirac")]
    response: String,
    /// The emitters' spectrum for the colour strips: d65 or equal.
    #[arg(long, default_value = "d65")]
    illuminant: String,
}

fn load(path: &Path) -> Result<SpectralWorld, String> {
    let text = tprf::io::json::read_input(path).map_err(|e| e.to_string())?;
    let spec: SpectralWorldSpec =
        tprf::io::json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
    SpectralWorld::new(spec).map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs `tprf spectral`.
pub fn run(a: &SpectralArgs) -> Result<(), String> {
    let world = load(&a.world)?;
    let wavelengths: Vec<Exact> = match &a.wavelengths {
        Some(text) => parse_wavelengths(text).map_err(|e| format!("--wavelengths: {e}"))?,
        None if !world.wavelengths().is_empty() => world.wavelengths(),
        None => parse_wavelengths("visible").map_err(|e| e.to_string())?,
    };
    let budget = a.budget.budget()?;
    if a.f64 {
        go::<f64>(a, &world, &wavelengths, &budget)
    } else {
        go::<Exact>(a, &world, &wavelengths, &budget)
    }
}

fn go<S: Scalar>(
    a: &SpectralArgs,
    world: &SpectralWorld,
    wavelengths: &[Exact],
    budget: &Budget,
) -> Result<(), String> {
    // Check the outputs and the streak arguments before the render, so a typo costs
    // nothing; all outputs are written together at the end, or none.
    let mut outputs = Outputs::new();
    outputs.input(&a.world);
    let report_id = outputs
        .add(crate::output_path(&a.output))
        .map_err(|e| format!("-o {e}"))?;
    let streak_id = match &a.streak {
        Some(path) => {
            let format = ImageFormat::from_path(path).map_err(|e| format!("--streak {e}"))?;
            Some((
                outputs.add(path).map_err(|e| format!("--streak {e}"))?,
                format,
            ))
        }
        None => None,
    };
    let npy_id = match &a.npy {
        Some(path) => Some(outputs.add(path).map_err(|e| format!("--npy {e}"))?),
        None => None,
    };
    let sensor = if a.streak.is_some() || a.npy.is_some() {
        let bins = a
            .bins
            .as_ref()
            .ok_or("--streak/--npy: give the time bins with --bins START,WIDTH,COUNT")?;
        let bins: Bins = bins.parse().map_err(|e| format!("--bins: {e}"))?;
        let pulse: Envelope = a.pulse.parse().map_err(|e| format!("--pulse: {e}"))?;
        let response: Envelope = a.response.parse().map_err(|e| format!("--response: {e}"))?;
        Some(Sensor::new(pulse, response, bins.into()).map_err(|e| e.to_string())?)
    } else {
        None
    };
    let illuminant = a
        .illuminant
        .parse()
        .map_err(|e| format!("--illuminant: {e}"))?;
    let r: SpectralRender<S> =
        render_spectral(world, wavelengths, budget).map_err(|e| e.to_string())?;
    if let Some(sensor) = sensor {
        let observer = match &a.observer {
            Some(o) => o.clone(),
            None => world
                .spec()
                .observers
                .first()
                .map(|o| o.name.clone())
                .ok_or("--streak: the world has no observer")?,
        };
        let streak = spectral_streak(&r, &observer, &sensor, 0).map_err(|e| e.to_string())?;
        if let Some((id, format)) = streak_id {
            let mut image = Image::new(format);
            plot_spectral_streak(&mut image, &streak, illuminant)
                .map_err(|e| format!("--streak: {e}"))?;
            outputs.set(id, image.bytes);
        }
        if let Some(id) = npy_id {
            outputs.set(id, streak.npy_bytes().map_err(|e| e.to_string())?);
        }
    }
    let report = RenderReport::spectral(world.name(), budget, &r).map_err(|e| e.to_string())?;
    outputs.set(report_id, crate::json_text(&report)?);
    outputs.commit().map_err(|e| e.to_string())
}
