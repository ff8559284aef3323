//! Figures of 2D scenes: the scene diagram (with the traced chains to an observer), streak
//! images, and light-in-flight frames (PNG frames and an animated GIF).
//!
//! They share the backends, fonts and colour maps of [`crate::plot`]: the extension (`.svg`
//! or `.png`) chooses the backend.

mod scene;
mod streak;
mod tree;

use crate::plane::flight::{wavefronts, DiffuseArrivals, Front};
use crate::plane::render::PlaneRender;
use crate::plane::scene::Scene;
use crate::plane::streak::StreakImage;
use crate::plot::{
    encode, ensure_font, save, DrawErr, Figure, ImageFormat, ImageTarget, PlotError,
};
use plotters::prelude::*;
use scene::SceneFigure;
use std::path::{Path, PathBuf};

/// Draws a scene: segments (by material), media (shaded by index), emitters, observers with
/// their normals, cameras with their pixel fans; with `chains = Some((render, k))`, also the
/// strongest traced chains (up to 200) to observer `k`, coloured by weight.
///
/// # Example
/// ```
/// use tprf::plane::*;
/// let scene = SceneSpec::new("corner")
///     .segment(SegmentSpec::new("wall", Point::new_i(0, 4), Point::new_i(0, 0), Material::mirror(tprf::scalar::ratio(1, 2))))
///     .segment(SegmentSpec::new("floor", Point::new_i(0, 0), Point::new_i(4, 0), Material::mirror(tprf::scalar::ratio(1, 2))))
///     .emitter(Emitter::point("e", Point::new_i(1, 2)))
///     .observer(Observer::Point(PointObserver::fluence("o", Point::new_i(3, 1))))
///     .build().unwrap();
/// let r = render(&scene, &RenderOptions::new(tprf::Budget::new().with_max_bounces(2))).unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-scene-{}.svg", std::process::id()));
/// plot::plot_scene(&path, &scene, Some((&r, 0))).unwrap();
/// let svg = std::fs::read_to_string(&path).unwrap();
/// assert!(svg.contains("corner") && svg.contains("<path") || svg.contains("<polyline"));
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn plot_scene(
    target: impl ImageTarget,
    scene: &Scene,
    chains: Option<(&PlaneRender, usize)>,
) -> Result<(), PlotError> {
    if let Some((r, k)) = chains {
        if k >= scene.observers().len() || r.observer_of.iter().all(|&o| o != k) {
            return Err(crate::plot::invalid(
                "chains.observer",
                &format!("{k} is not an observer of this render"),
            ));
        }
    }
    let title = if scene.name().is_empty() {
        "2D scene".to_string()
    } else {
        scene.name().to_string()
    };
    save(
        target,
        &SceneFigure {
            scene,
            title,
            size: (1000, 800),
            chains: chains.map(|(r, k)| (r, k, 200)),
            fronts: None,
            time: None,
            bounds: None,
        },
    )
}

/// Draws the beam tree of a render (the seed's wavefront tree in 2D, [`PlaneRender::tree`]) as
/// an abstract tree: one box per beam with the segment it leaves, its bounces and the energy
/// leaving its window, and the segments its sub-beams meet; one row per generation, children
/// under their parent, the first `max_generations` generations below the emitter's beams
/// (deeper subtrees marked "…"). The image grows with the number of leaves: keep
/// `max_generations` ≤ 3 for legibility.
///
/// # Example
/// ```
/// use tprf::plane::*;
/// let m = Material::mirror(tprf::scalar::ratio(1, 2));
/// let scene = SceneSpec::new("corner")
///     .segment(SegmentSpec::new("wall", Point::new_i(0, 4), Point::new_i(0, 0), m.clone()))
///     .segment(SegmentSpec::new("floor", Point::new_i(0, 0), Point::new_i(4, 0), m))
///     .emitter(Emitter::point("e", Point::new_i(1, 1)))
///     .build().unwrap();
/// let opts = RenderOptions::new(tprf::Budget::new().with_max_bounces(2)).with_tree(1000);
/// let r = render(&scene, &opts).unwrap();
/// let path = std::env::temp_dir().join(format!("tprf-doc-beamtree-{}.svg", std::process::id()));
/// plot::plot_beam_tree(&path, &scene, &r, 3).unwrap();
/// let svg = std::fs::read_to_string(&path).unwrap();
/// assert!(svg.contains("beam tree") && svg.contains("floor"));
/// # std::fs::remove_file(&path).unwrap();
/// ```
pub fn plot_beam_tree(
    target: impl ImageTarget,
    scene: &Scene,
    render: &PlaneRender,
    max_generations: usize,
) -> Result<(), PlotError> {
    let tree = render.tree.as_ref().ok_or_else(|| {
        crate::plot::invalid(
            "render.tree",
            "the render has no beam tree; render with RenderOptions::with_tree",
        )
    })?;
    save(
        target,
        &tree::BeamTreeFigure::new(scene, tree, max_generations),
    )
}

/// Draws a streak image (pixels × time) with a logarithmic colour scale.
pub fn plot_streak_image(target: impl ImageTarget, image: &StreakImage) -> Result<(), PlotError> {
    save(target, &streak::StreakFigure { image })
}

/// The largest front density over the given times (the top of the frames' colour scale).
fn top_density(all: &[Vec<Front>]) -> f64 {
    let mut v: Vec<f64> = all
        .iter()
        .flatten()
        .flat_map(|f| f.density.iter().copied())
        .filter(|d| d.is_finite() && *d > 0.0)
        .collect();
    if v.is_empty() {
        return 1.0;
    }
    // The 99th percentile: a few near-singular points (grazing tubes) must not wash out the
    // scale.
    v.sort_by(f64::total_cmp);
    v[((v.len() - 1) as f64 * 0.99) as usize]
}

/// The sample points per Lambertian segment of the frames' single-bounce diffuse fronts.
const DIFFUSE_SAMPLES: usize = 400;
/// The sample points per Lambertian segment side of the frames' diffuse fronts after two
/// and three bounces.
const MULTI_SAMPLES: usize = 160;
/// The most diffuse bounces whose fronts the frames draw.
const DIFFUSE_BOUNCES: u32 = 3;

/// The shell of the frames' diffuse-front densities: 1% of the diagonal of the scene's box
/// (see [`crate::plane::flight`]: the energy per unit length arriving in the first `shell`
/// of optical path behind a diffuse front).
fn diffuse_shell(scene: &Scene) -> f64 {
    let b = crate::plane::energy::WorldBox::of(scene);
    0.01 * (b.max.0 - b.min.0).hypot(b.max.1 - b.min.1)
}

/// Light in flight: one frame per time, the scene with every wavefront where it is at that
/// time, coloured by its energy density (log scale, shared by all frames). Beam fronts are
/// solid; the diffuse fronts of light scattered once by Lambertian segments
/// ([`crate::plane::flight::DiffuseArrivals`], 400 samples per segment) are dashed, their
/// density the energy arriving in the first 1% of the scene box's diagonal behind the front;
/// the diffuse fronts after two bounces are dotted and after three dash-dotted, in a fixed
/// colour (they carry no density; 160 samples per segment side). Writes
/// `<stem>-000.png`, `<stem>-001.png`, … into `dir` and, when `gif` is set, the animated
/// `<stem>.gif` (an encoded GIF, 10 frames per second). The render must have recorded its
/// beam tree ([`crate::plane::RenderOptions::with_tree`]).
///
/// Every file is drawn in memory first ([`light_in_flight`]) and then written under the
/// output policy of [`crate::io::output`], all or nothing: on an error no file is changed.
///
/// Returns the paths written.
pub fn write_light_in_flight(
    dir: &Path,
    stem: &str,
    scene: &Scene,
    render: &PlaneRender,
    times: &[f64],
    gif: bool,
) -> Result<Vec<PathBuf>, PlotError> {
    let files = light_in_flight(stem, scene, render, times, gif)?;
    let io = |path: &Path, e: crate::io::output::OutputError| PlotError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let mut outputs = crate::io::output::Outputs::new();
    let mut written = Vec::new();
    for (name, bytes) in files {
        let path = dir.join(&name);
        let id = outputs.add(&path).map_err(|e| io(&path, e))?;
        outputs.set(id, bytes);
        written.push(path);
    }
    outputs.commit().map_err(|e| io(dir, e))?;
    Ok(written)
}

/// The files of [`write_light_in_flight`], drawn in memory: `(file name, bytes)` for the PNG
/// frames `<stem>-000.png`, … and, when `gif` is set, the animated `<stem>.gif`.
pub fn light_in_flight(
    stem: &str,
    scene: &Scene,
    render: &PlaneRender,
    times: &[f64],
    gif: bool,
) -> Result<Vec<(String, Vec<u8>)>, PlotError> {
    let tree = render.tree.as_ref().ok_or_else(|| {
        crate::plot::invalid(
            "render.tree",
            "the render has no beam tree; render with RenderOptions::with_tree",
        )
    })?;
    if let Some(t) = times.iter().find(|t| !t.is_finite()) {
        return Err(crate::plot::invalid("times", &format!("{t} is not finite")));
    }
    let shell = diffuse_shell(scene);
    let arrivals = DiffuseArrivals::new(scene, DIFFUSE_SAMPLES, MULTI_SAMPLES, DIFFUSE_BOUNCES);
    let fronts: Vec<Vec<Front>> = times
        .iter()
        .map(|&t| {
            let mut f = wavefronts(scene, tree, t, 48);
            f.extend(arrivals.fronts(scene, t, shell));
            f
        })
        .collect();
    let top = top_density(&fronts);
    let title = format!("{}: light in flight", scene.name());
    let size = (800u32, 640u32);
    let mut files = Vec::new();
    let mut frames_rgb: Vec<Vec<u8>> = Vec::new();
    ensure_font()?;
    for (i, (t, f)) in times.iter().zip(&fronts).enumerate() {
        let fig = SceneFigure {
            scene,
            title: title.clone(),
            size,
            chains: None,
            fronts: Some((f, top)),
            time: Some(*t),
            bounds: None,
        };
        let name = format!("{stem}-{i:03}.png");
        let err = |e: DrawErr| PlotError::Draw {
            path: PathBuf::from(&name),
            message: e.0,
        };
        files.push((name.clone(), encode(&fig, ImageFormat::Png).map_err(err)?));
        if gif {
            let mut buf = vec![255u8; (size.0 * size.1 * 3) as usize];
            {
                let root = BitMapBackend::with_buffer(&mut buf, size).into_drawing_area();
                root.fill(&WHITE).map_err(|e| err(e.into()))?;
                fig.draw(&root).map_err(err)?;
                root.present().map_err(|e| err(e.into()))?;
            }
            frames_rgb.push(buf);
        }
    }
    if gif {
        let name = format!("{stem}.gif");
        let bytes = encode_gif(size, &frames_rgb).map_err(|e| PlotError::Draw {
            path: PathBuf::from(&name),
            message: e,
        })?;
        files.push((name, bytes));
    }
    Ok(files)
}

/// Encodes RGB frames as an animated, looping GIF (the `gif` crate's encoder, NeuQuant
/// palettes).
fn encode_gif(size: (u32, u32), frames: &[Vec<u8>]) -> Result<Vec<u8>, String> {
    let (w, h) = (size.0 as u16, size.1 as u16);
    let mut out = Vec::new();
    {
        let mut enc = gif::Encoder::new(&mut out, w, h, &[]).map_err(|e| e.to_string())?;
        enc.set_repeat(gif::Repeat::Infinite)
            .map_err(|e| e.to_string())?;
        for rgb in frames {
            let mut frame = gif::Frame::from_rgb_speed(w, h, rgb, 10);
            frame.delay = 10;
            enc.write_frame(&frame).map_err(|e| e.to_string())?;
        }
    }
    Ok(out)
}
