//! `tprf export mitsuba WORLD.json --bins START,WIDTH,COUNT -o DIR`: a world as a mitransient
//! scene (`DIR/scene.xml`), the exact histogram it converges to (`DIR/expected.npy`,
//! `DIR/expected_exact.json`) and a note of the conventions (`DIR/README.md`). The export
//! itself is `tprf::export::mitsuba`.

use clap::{Args, Subcommand};
use ndarray::Array4;
use ndarray_npy::WriteNpyExt;
use serde_json::json;
use std::path::{Path, PathBuf};
use tprf::export::mitsuba::{MitsubaOptions, MitsubaScene, DEFAULT_PIXELS, DEFAULT_SPP};
use tprf::format_exact;
use tprf::io::{load_world, write_atomic};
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

/// Refuses to replace anything but a regular file.
fn check_file(path: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(format!(
            "{}: exists and is not a regular file (a directory, symlink, device or FIFO); refusing to replace it",
            path.display()
        )),
        _ => Ok(()),
    }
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
    serde_json::to_string_pretty(&v).map_err(|e| e.to_string())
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
    let w = load_world(world).map_err(|e| e.to_string())?;
    let options = MitsubaOptions {
        observer: observer.clone(),
        spp: *spp,
        pixels: *pixels,
        max_depth: *max_depth,
        max_events: *max_events,
    };
    let s = MitsubaScene::new(&w, bins.clone(), &options).map_err(|e| e.to_string())?;
    // Everything is computed before anything is written.
    let files: [(&str, Vec<u8>); 4] = [
        ("scene.xml", s.to_xml().into_bytes()),
        ("expected.npy", npy(&s)?),
        ("expected_exact.json", exact_json(&s)?.into_bytes()),
        ("README.md", s.notes().into_bytes()),
    ];
    match std::fs::symlink_metadata(output) {
        Ok(m) if !m.is_dir() => {
            return Err(format!(
                "-o {}: exists and is not a directory",
                output.display()
            ))
        }
        Ok(_) => {}
        Err(_) => std::fs::create_dir_all(output)
            .map_err(|e| format!("-o {}: cannot create the directory: {e}", output.display()))?,
    }
    for (name, _) in &files {
        check_file(&output.join(name))?;
    }
    for (name, bytes) in &files {
        let path = output.join(name);
        write_atomic(&path, bytes).map_err(|e| format!("{}: cannot write: {e}", path.display()))?;
    }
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
    use std::io::Write;
    let _ = writeln!(std::io::stderr(), "{note}");
    Ok(())
}
