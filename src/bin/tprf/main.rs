//! The `tprf` command line: render, steady, tree and demo (see `tprf --help`).

mod closed_form;
mod demo;
mod export;
mod measure;
mod montecarlo;
mod plane;
mod seed_world;
mod solve;
mod spectral;
mod ui;
mod worlds;

use clap::{Args, Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use tprf::io::output::Outputs;
use tprf::io::{load_world, steady_json, RenderReport, RenderReportV1};

use tprf::line::steady::steady_state_within;
use tprf::line::{render, World};
use tprf::{parse_exact, Budget, Exact, Scalar};

#[derive(Parser)]
#[command(
    name = "tprf",
    version,
    about = "Exact transient light transport: the Transient Photometric Response Function of 1D worlds and 2D scenes"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
#[allow(clippy::large_enum_variant)] // parsed once; boxing would only obscure clap's derive
enum Command {
    /// Render a world's TPRFs and write them as JSON (exact values beside f64).
    ///
    /// A 2D scene (`"dimension": 2`) gives one TPRF per point observer and per camera
    /// pixel, with exact or certified times and f64 weights (--f64 and --no-steady do not
    /// apply). A world with moving interfaces (`{"world": …, "velocities": […]}`) gives
    /// every term its Doppler factor and the work in the ledger; a spectral world one train
    /// per wavelength and observer (--wavelengths).
    Render {
        /// The world file (JSON; see the README for the format): a 1D world or a 2D scene.
        world: PathBuf,
        #[command(flatten)]
        budget: BudgetArgs,
        /// Compute in f64 instead of exact rationals (times still merge exactly).
        #[arg(long)]
        f64: bool,
        /// Skip the exact steady state (the fraction of the total the train holds).
        #[arg(long)]
        no_steady: bool,
        /// Render by the recurrence of the closed form (a second engine: every bounce count
        /// summed, so --bounces does not apply; needs --horizon), writing `tprf-series/1`
        /// with each observer's exact missing energy.
        #[arg(long)]
        closed_form: bool,
        /// With --closed-form: the largest degree of Q (in quanta) to accept.
        #[arg(long, default_value_t = tprf::line::closed_form::DEFAULT_MAX_DEGREE)]
        max_degree: usize,
        /// The report format: 2 (`tprf-render/2`, the default, for any dimension) or 1 (the
        /// original 1D `tprf-render/1`).
        #[arg(long, default_value_t = 2, value_parser = clap::value_parser!(u8).range(1..=2))]
        report_format: u8,
        /// Spectral worlds and worlds with moving interfaces: the (emitted) wavelengths in nm,
        /// a list (450,550,F), a band START:END:COUNT or `visible`. Default: a spectral
        /// world's own `wavelengths`, else `visible`; a moving world's `emitted_wavelength`.
        #[arg(long)]
        wavelengths: Option<String>,
        #[command(flatten)]
        layers: plane::LayerArgs,
        /// Write to this file instead of standard output (`-` is standard output; see the
        /// README for what happens at devices, FIFOs and links).
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Solve (Id − G) R* = R0 exactly and write the steady state as JSON.
    Steady {
        /// The world file.
        world: PathBuf,
        /// Stop if a numerator or denominator of the exact solve outgrows this many decimal
        /// digits (exact values in a lossy stack grow by a few digits per interface, and so
        /// does the time of each operation).
        #[arg(long, default_value_t = STEADY_DIGITS, allow_hyphen_values = true)]
        max_digits: u64,
        /// Write to this file instead of standard output (`-` is standard output; see the
        /// README for what happens at devices, FIFOs and links).
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Write the explicit (unmerged) wavefront tree as JSON (for a 2D scene, the beam tree).
    Tree {
        /// The world file (a 1D world or a 2D scene).
        world: PathBuf,
        /// Grow the tree to this many scatterings.
        #[arg(long, default_value_t = 3, allow_hyphen_values = true)]
        bounces: u32,
        /// Refuse to grow more nodes than this.
        #[arg(long, default_value_t = 100_000, allow_hyphen_values = true)]
        max_nodes: usize,
        /// Refuse a tree whose nodes and JSON text would exceed this memory (e.g. 64MiB,
        /// 2GiB, or `none`).
        #[arg(long, default_value = "2GiB", allow_hyphen_values = true)]
        max_memory: String,
        /// Write to this file instead of standard output (`-` is standard output; see the
        /// README for what happens at devices, FIFOs and links).
        #[arg(long, short)]
        output: Option<PathBuf>,
        /// Also draw the tree as an abstract tree (.svg or .png by the extension): a box per
        /// wavefront (1D) or beam (2D), children under their parent.
        #[arg(long)]
        plot: Option<PathBuf>,
        /// Generations shown in --plot (deeper subtrees are marked "…").
        #[arg(long, default_value_t = 3)]
        generations: usize,
    },
    /// Run the built-in worlds (the seed's two-wall world and others) and write the results
    /// under the output folder.
    Demo {
        /// Where to write.
        #[arg(long, default_value = "out")]
        out: PathBuf,
    },
    /// Every observer's TPRF as an exact rational generating function P(z)/Q(z): the
    /// recurrence, the steady state, the certified dominant pole, the printed closed form.
    ClosedForm(closed_form::ClosedFormArgs),
    /// Measure one observer's TPRF with a simulated sensor (pulse, response, bins, noise).
    Measure(Box<measure::MeasureArgs>),
    /// Inverse applications: range finding, hidden interfaces, subsurface scattering.
    Solve(solve::SolveArgs),
    /// Exact references for other renderers: `export mitsuba` writes a mitransient scene and
    /// the exact histogram it converges to.
    Export(export::ExportArgs),
    /// Render a spectral 1D world at a list of wavelengths (one train per wavelength and
    /// observer) and optionally measure a spectral streak image with its CIE colour.
    Spectral(spectral::SpectralArgs),
    /// Render a 2D scene with the independent Monte Carlo path tracer: per observer channel
    /// and per bounce count, the energy per bin and its standard error (JSON, and .npy).
    Montecarlo(montecarlo::MonteCarloArgs),
}

#[derive(Args)]
struct BudgetArgs {
    /// Time horizon in optical path length (e.g. 20, 41/2, 0.5).
    #[arg(long, allow_hyphen_values = true)]
    horizon: Option<String>,
    /// Bounce limit: scatter no wavefront more than this many times [default: 64 for
    /// `render`; none for `measure`, which renders to the end of its bins].
    #[arg(long, allow_hyphen_values = true)]
    bounces: Option<u32>,
    /// Stop once the energy in flight is at most this (e.g. 1e-9, 1/1000).
    #[arg(long, allow_hyphen_values = true)]
    energy_threshold: Option<String>,
    /// Stop after this many propagation events.
    #[arg(long, default_value_t = 10_000_000, allow_hyphen_values = true)]
    max_events: u64,
    /// Stop once the trains hold this many terms in all.
    #[arg(long, allow_hyphen_values = true)]
    max_terms: Option<usize>,
    /// Memory budget of the run (e.g. 64MiB, 2GiB, 500MB, 1000000, or `none`): a run that
    /// would exceed it stops with the stop reason `memory_limit` and a valid partial result.
    #[arg(long, default_value = "2GiB", allow_hyphen_values = true)]
    max_memory: String,
}

/// Parses a memory size: an integer with an optional unit (B, kB/MB/GB/TB in powers of 1000,
/// KiB/MiB/GiB/TiB in powers of 1024), or `none` for no limit.
pub(crate) fn parse_size(option: &str, text: &str) -> Result<Option<u64>, String> {
    let t = text.trim();
    if t.eq_ignore_ascii_case("none") {
        return Ok(None);
    }
    let split = t.find(|c: char| !c.is_ascii_digit()).unwrap_or(t.len());
    let (digits, unit) = t.split_at(split);
    let scale: u64 = match unit.trim() {
        "" | "B" => 1,
        "kB" | "KB" => 1_000,
        "MB" => 1_000_000,
        "GB" => 1_000_000_000,
        "TB" => 1_000_000_000_000,
        "KiB" => 1 << 10,
        "MiB" => 1 << 20,
        "GiB" => 1 << 30,
        "TiB" => 1 << 40,
        other => {
            return Err(format!(
                "--{option} = {}: unknown unit `{}` (use B, kB, MB, GB, TB, KiB, MiB, GiB, TiB, or `none`)",
                tprf::scalar::shorten(t),
                tprf::scalar::shorten(other)
            ))
        }
    };
    let n: u64 = digits.parse().map_err(|_| {
        format!(
            "--{option} = {}: expected a whole number of bytes with an optional unit (e.g. 64MiB) or `none`",
            tprf::scalar::shorten(t)
        )
    })?;
    match n.checked_mul(scale) {
        Some(0) | None => Err(format!(
            "--{option} = {}: it must be at least 1 byte and at most 2⁶⁴ − 1 bytes",
            tprf::scalar::shorten(t)
        )),
        Some(bytes) => Ok(Some(bytes)),
    }
}

impl BudgetArgs {
    /// The budget of `render`: the options given, 64 bounces unless `--bounces` says.
    fn budget(&self) -> Result<Budget, String> {
        self.over(Budget::new().with_max_bounces(64))
    }

    /// `base` with every option that was given (and the event and memory budgets) applied.
    pub(crate) fn over(&self, base: Budget) -> Result<Budget, String> {
        let exact = |name: &str, v: &Option<String>| -> Result<Option<Exact>, String> {
            v.as_ref()
                .map(|s| parse_exact(s).map_err(|e| format!("--{name}: {e}")))
                .transpose()
        };
        let mut b = base.with_max_events(self.max_events);
        if let Some(n) = self.bounces {
            b.max_bounces = Some(n);
        }
        if let Some(h) = exact("horizon", &self.horizon)? {
            b.horizon = Some(h);
        }
        if let Some(e) = exact("energy-threshold", &self.energy_threshold)? {
            b.energy_threshold = Some(e);
        }
        b.max_terms = self.max_terms;
        b.max_memory = parse_size("max-memory", &self.max_memory)?;
        Ok(ui::with_progress(b))
    }
}

/// The path of an `-o` option: standard output when absent.
pub(crate) fn output_path(output: &Option<PathBuf>) -> &Path {
    output.as_deref().unwrap_or(Path::new("-"))
}

/// JSON text of a report, refusing non-finite numbers (see [`tprf::io::json::to_json`]).
pub(crate) fn json_text(value: &impl serde::Serialize) -> Result<String, String> {
    tprf::io::json::to_json(value)
        .map(|mut text| {
            text.push('\n');
            text
        })
        .map_err(|e| format!("the report cannot be written: {e}"))
}

/// The outputs of a command that reads `inputs` and writes one document to `output`:
/// checked (and, for files, a temporary made) before any work starts.
pub(crate) fn single_output(
    inputs: &[&Path],
    output: &Option<PathBuf>,
) -> Result<(Outputs, tprf::io::output::OutputId), String> {
    let mut outputs = Outputs::new();
    for i in inputs {
        outputs.input(i);
    }
    let id = outputs
        .add(output_path(output))
        .map_err(|e| format!("-o {e}"))?;
    Ok((outputs, id))
}

/// Fills the single output and writes it.
pub(crate) fn finish(
    mut outputs: Outputs,
    id: tprf::io::output::OutputId,
    text: String,
) -> Result<(), String> {
    outputs.set(id, text);
    outputs.commit().map_err(|e| e.to_string())
}

/// The default digit budget of `tprf steady`.
const STEADY_DIGITS: u64 = 2000;

/// The digit budget of the steady state that `render` computes for `fraction_of_steady`.
const RENDER_STEADY_DIGITS: u64 = 300;

fn render_report<S: Scalar>(
    world: &World,
    budget: &Budget,
    steady: bool,
    version: u8,
) -> Result<String, String> {
    let r = render::<S>(world, budget).map_err(|e| e.to_string())?;
    let s = if steady {
        match steady_state_within(world, RENDER_STEADY_DIGITS) {
            Ok(s) => Some(s),
            Err(e) => {
                ui::note(&format!("note: fraction_of_steady is left out: {e}"));
                None
            }
        }
    } else {
        None
    };
    if version == 1 {
        json_text(&RenderReportV1::new(world, budget, &r, s.as_ref()).map_err(|e| e.to_string())?)
    } else {
        let report =
            RenderReport::new(world.name(), budget, &r, s.as_ref()).map_err(|e| e.to_string())?;
        // With the steady state, the closed form's exact missing energies too.
        let report = if steady {
            report.with_closed_form(world, budget)
        } else {
            report
        };
        json_text(&report)
    }
}

fn run(cli: Cli) -> Result<(), String> {
    match cli.command {
        Command::Render {
            world,
            budget,
            f64,
            no_steady,
            closed_form,
            max_degree,
            report_format,
            wavelengths,
            layers,
            output,
        } => {
            let (outputs, id) = single_output(&[&world], &output)?;
            let text = tprf::io::json::read_input(&world).map_err(|e| e.to_string())?;
            if tprf::plane::is_scene_json(&text) {
                if wavelengths.is_some() {
                    return Err("--wavelengths: a 2D scene is not spectral".into());
                }
                return plane::render_cmd(
                    &world,
                    &text,
                    (&budget, &layers),
                    report_format,
                    outputs,
                    id,
                );
            }
            if let Some(k) = layers.diffuse_layers {
                return Err(format!(
                    "--diffuse-layers {k}: {} is not a 2D scene; diffuse layers are 2D only",
                    world.display()
                ));
            }
            if let Some(kind) = worlds::detect(&world, &text)? {
                if closed_form || report_format != 2 {
                    return Err(format!(
                        "{}: {} is for plain 1D worlds; this is a spectral world or one with moving interfaces (tprf-render/2 only)",
                        world.display(),
                        if closed_form { "--closed-form" } else { "--report-format 1" }
                    ));
                }
                let budget = budget.budget()?;
                let text = worlds::render_report(&kind, wavelengths.as_deref(), &budget, f64)?;
                return finish(outputs, id, text);
            }
            if wavelengths.is_some() {
                return Err(format!(
                    "--wavelengths: {} is a plain 1D world (no index models or velocities); it is the same at every wavelength",
                    world.display()
                ));
            }
            let world = tprf::io::parse_world_file(&world, &text).map_err(|e| e.to_string())?;
            let budget = budget.budget()?;
            let text = if closed_form {
                if f64 {
                    closed_form::render_series::<f64>(&world, &budget, max_degree)?
                } else {
                    closed_form::render_series::<Exact>(&world, &budget, max_degree)?
                }
            } else if f64 {
                render_report::<f64>(&world, &budget, !no_steady, report_format)?
            } else {
                render_report::<Exact>(&world, &budget, !no_steady, report_format)?
            };
            finish(outputs, id, text)
        }
        Command::Steady {
            world,
            max_digits,
            output,
        } => {
            let (outputs, id) = single_output(&[&world], &output)?;
            let world = load_world(&world).map_err(|e| e.to_string())?;
            let s = steady_state_within(&world, max_digits).map_err(|e| e.to_string())?;
            finish(outputs, id, steady_json(&world, &s) + "\n")
        }
        Command::Tree {
            world,
            bounces,
            max_nodes,
            max_memory,
            output,
            plot,
            generations,
        } => {
            let max_memory = parse_size("max-memory", &max_memory)?;
            let (mut outputs, id) = single_output(&[&world], &output)?;
            let figure = match &plot {
                Some(path) => Some((
                    outputs.add(path).map_err(|e| format!("--plot {e}"))?,
                    tprf::plot::ImageFormat::from_path(path).map_err(|e| format!("--plot {e}"))?,
                )),
                None => None,
            };
            let text = tprf::io::json::read_input(&world).map_err(|e| e.to_string())?;
            if tprf::plane::is_scene_json(&text) {
                let limits = (bounces, max_nodes, max_memory);
                let plot = figure.map(|f| (f, generations));
                return plane::tree_cmd(&world, &text, limits, plot, outputs, id);
            }
            let world = tprf::io::parse_world_file(&world, &text).map_err(|e| e.to_string())?;
            let tree = tprf::line::wavefront_tree_within(&world, bounces, max_nodes, max_memory)
                .map_err(|e| e.to_string())?;
            if let Some((fid, format)) = figure {
                let mut image = tprf::plot::Image::new(format);
                tprf::line::plot::plot_wavefront_tree_abstract(
                    &mut image,
                    &tree,
                    &world,
                    generations,
                )
                .map_err(|e| format!("--plot: {e}"))?;
                outputs.set(fid, image.bytes);
            }
            finish(outputs, id, json_text(&tree)?)
        }
        Command::Demo { out } => demo::demo(&out),
        Command::ClosedForm(args) => closed_form::run(&args),
        Command::Measure(args) => measure::run(*args),
        Command::Solve(args) => solve::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Spectral(args) => spectral::run(&args),
        Command::Montecarlo(args) => montecarlo::run(&args),
    }
}

fn main() -> ExitCode {
    ui::install_signal_cleanup();
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            ui::note(&format!("error: {e}"));
            ExitCode::from(2)
        }
    }
}
