//! `tprf export mitsuba WORLD.json --bins START,WIDTH,COUNT -o DIR`: a world as a mitransient
//! scene (`DIR/scene.xml`), the exact histogram it converges to (`DIR/expected.npy`,
//! `DIR/expected_exact.json`) and a note of the conventions (`DIR/README.md`). The export
//! itself is `tprf::export::mitsuba`.

use clap::{Args, Subcommand};
use ndarray::Array4;
use ndarray_npy::WriteNpyExt;
use serde_json::json;
use std::path::PathBuf;
use tprf::export::mitsuba::{MitsubaOptions, MitsubaScene, DEFAULT_PIXELS, DEFAULT_SPP};
use tprf::format_exact;
use tprf::io::load_world;
use tprf::io::output::Outputs;
use tprf::sensor::Bins;

/// `tprf export …`.
#[derive(Args)]
pub struct ExportArgs {
    #[command(subcommand)]
    target: Target,
}

#[derive(Subcommand)]
enum Target {
    /// A mitransient (transient Mitsuba 3) scene of the world as a stack of slabs seen at
    /// normal incidence, with the exact histogram a render converges to.
    #[command(after_help = "\
Writes DIR/scene.xml (mi.load_file), DIR/expected.npy (float64, shaped like mitransient's \
transient output: pixels × pixels × temporal_bins × 1), DIR/expected_exact.json (exact \
rationals) and DIR/README.md (conventions, what became what, the variance model).

Example:
  tprf export mitsuba examples/worlds/mitsuba-stack.json --bins 1.5625,0.25,40 -o out/stack")]
    Mitsuba {
        /// The world file (JSON).
        world: PathBuf,
        /// The histogram START,WIDTH,COUNT in optical path length (start_opl, bin_width_opl,
        /// temporal_bins), or with a time unit.
        #[arg(long, value_name = "START,WIDTH,COUNT", allow_hyphen_values = true)]
        bins: Bins,
        /// The observer that becomes the camera (default: the world's first).
        #[arg(long)]
        observer: Option<String>,
        /// The sampler's sample count per pixel.
        #[arg(long, default_value_t = DEFAULT_SPP)]
        spp: u32,
        /// The film is PIXELS × PIXELS (every pixel sees the same histogram).
        #[arg(long, default_value_t = DEFAULT_PIXELS)]
        pixels: u32,
        /// The integrator's max_depth (default: the smallest that truncates no path ending
        /// inside the histogram; smaller values are refused).
        #[arg(long)]
        max_depth: Option<u32>,
        /// The event budget of the exact render.
        #[arg(long, default_value_t = 10_000_000)]
        max_events: u64,
        /// The output directory (created if missing).
        #[arg(long, short)]
        output: PathBuf,
    },
}

fn npy(s: &MitsubaScene) -> Result<Vec<u8>, String> {
    let p = s.pixels as usize;
    let hist = s.expected_f64();
    let t = hist.len();
    let arr = Array4::from_shape_fn((p, p, t, 1), |(_, _, b, _)| hist[b]);
    let mut bytes = Vec::new();
    arr.write_npy(&mut bytes)
        .map_err(|e| format!("writing expected.npy: {e}"))?;
    Ok(bytes)
}

fn exact_json(s: &MitsubaScene) -> Result<String, String> {
    let v = json!({
        "format": "tprf-mitsuba-expected/1",
        "world": s.world,
        "observer": s.observer,
        "bins": {
            "start_opl": format_exact(s.bins.start()),
            "bin_width_opl": format_exact(s.bins.width()),
            "temporal_bins": s.bins.count(),
        },
        "spp": s.spp,
        "pixels": s.pixels,
        "max_depth": s.max_depth,
        "sample_weight": format_exact(&s.sample_weight),
        "impulses": s.impulses,
        "expected": s.expected.iter().map(format_exact).collect::<Vec<_>>(),
        "expected_f64": s.expected_f64(),
    });
    crate::json_text(&v)
}

/// Runs `tprf export …`.
pub fn run(args: &ExportArgs) -> Result<(), String> {
    let Target::Mitsuba {
        world,
        bins,
        observer,
        spp,
        pixels,
        max_depth,
        max_events,
        output,
    } = &args.target;
    // Every output is checked (and its temporary made) before the work starts, and all are
    // written together at the end (the output policy of `tprf::io::output`).
    if let Ok(m) = std::fs::metadata(output) {
        if !m.is_dir() {
            return Err(format!(
                "-o {}: exists and is not a directory",
                output.display()
            ));
        }
    }
    let mut outputs = Outputs::new();
    outputs.input(world);
    let names = [
        "scene.xml",
        "expected.npy",
        "expected_exact.json",
        "README.md",
    ];
    let mut ids = Vec::new();
    for name in names {
        ids.push(
            outputs
                .add(&output.join(name))
                .map_err(|e| format!("-o {e}"))?,
        );
    }
    let w = load_world(world).map_err(|e| e.to_string())?;
    let options = MitsubaOptions {
        observer: observer.clone(),
        spp: *spp,
        pixels: *pixels,
        max_depth: *max_depth,
        max_events: *max_events,
    };
    let s = MitsubaScene::new(&w, bins.clone(), &options).map_err(|e| e.to_string())?;
    let files: [Vec<u8>; 4] = [
        s.to_xml().into_bytes(),
        npy(&s)?,
        exact_json(&s)?.into_bytes(),
        s.notes().into_bytes(),
    ];
    for (id, bytes) in ids.into_iter().zip(files) {
        outputs.set(id, bytes);
    }
    outputs.commit().map_err(|e| e.to_string())?;
    let note = format!(
        "{}: observer {} → {} ({} bins, {} impulses inside, max_depth {}, sample weight {})",
        w.name(),
        s.observer,
        output.display(),
        s.bins.count(),
        s.impulses,
        s.max_depth,
        format_exact(&s.sample_weight)
    );
    crate::ui::note(&note);
    Ok(())
}
