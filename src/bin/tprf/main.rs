//! The `tprf` command line: render, steady, tree and demo (see `tprf --help`).

mod closed_form;
mod demo;
mod export;
mod measure;
mod plane;
mod solve;
mod spectral;

use clap::{Args, Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use tprf::io::{load_world, steady_json, write_atomic, RenderReport, RenderReportV1};

use tprf::line::{render, steady_state, World};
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
enum Command {
    /// Render a world's TPRFs and write them as JSON (exact values beside f64).
    ///
    /// A 2D scene (`"dimension": 2`) gives one TPRF per point observer and per camera
    /// pixel, with exact or certified times and f64 weights (--f64 and --no-steady do not
    /// apply).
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
        /// Write to this file instead of standard output.
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Solve (Id − G) R* = R0 exactly and write the steady state as JSON.
    Steady {
        /// The world file.
        world: PathBuf,
        /// Write to this file instead of standard output.
        #[arg(long, short)]
        output: Option<PathBuf>,
    },
    /// Write the explicit (unmerged) wavefront tree as JSON (for a 2D scene, the beam tree).
    Tree {
        /// The world file (a 1D world or a 2D scene).
        world: PathBuf,
        /// Grow the tree to this many scatterings.
        #[arg(long, default_value_t = 3)]
        bounces: u32,
        /// Refuse to grow more nodes than this.
        #[arg(long, default_value_t = 100_000)]
        max_nodes: usize,
        /// Write to this file instead of standard output.
        #[arg(long, short)]
        output: Option<PathBuf>,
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
}

#[derive(Args)]
struct BudgetArgs {
    /// Time horizon in optical path length (e.g. 20, 41/2, 0.5).
    #[arg(long)]
    horizon: Option<String>,
    /// Bounce limit: scatter no wavefront more than this many times.
    #[arg(long, default_value_t = 64)]
    bounces: u32,
    /// Stop once the energy in flight is at most this (e.g. 1e-9, 1/1000).
    #[arg(long)]
    energy_threshold: Option<String>,
    /// Stop after this many propagation events.
    #[arg(long, default_value_t = 10_000_000)]
    max_events: u64,
    /// Stop once the trains hold this many terms in all.
    #[arg(long)]
    max_terms: Option<usize>,
}

impl BudgetArgs {
    fn budget(&self) -> Result<Budget, String> {
        let exact = |name: &str, v: &Option<String>| -> Result<Option<Exact>, String> {
            v.as_ref()
                .map(|s| parse_exact(s).map_err(|e| format!("--{name}: {e}")))
                .transpose()
        };
        let mut b = Budget::new()
            .with_max_bounces(self.bounces)
            .with_max_events(self.max_events);
        b.horizon = exact("horizon", &self.horizon)?;
        b.energy_threshold = exact("energy-threshold", &self.energy_threshold)?;
        b.max_terms = self.max_terms;
        Ok(b)
    }
}

fn emit(output: &Option<PathBuf>, text: &str) -> Result<(), String> {
    match output {
        Some(path) => write_atomic(path, text.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", path.display())),
        None => {
            use std::io::Write;
            let mut stdout = std::io::stdout().lock();
            match writeln!(stdout, "{text}").and_then(|_| stdout.flush()) {
                Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => {
                    Err(format!("standard output: {e}"))
                }
                _ => Ok(()),
            }
        }
    }
}

fn render_report<S: Scalar>(
    world: &World,
    budget: &Budget,
    steady: bool,
    version: u8,
) -> Result<String, String> {
    let r = render::<S>(world, budget).map_err(|e| e.to_string())?;
    let s = if steady {
        steady_state(world).ok()
    } else {
        None
    };
    Ok(if version == 1 {
        RenderReportV1::new(world, budget, &r, s.as_ref())
            .map_err(|e| e.to_string())?
            .to_json()
    } else {
        RenderReport::new(world.name(), budget, &r, s.as_ref())
            .map_err(|e| e.to_string())?
            .to_json()
    })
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
            output,
        } => {
            if plane::is_scene(&world)? {
                return plane::render_cmd(&world, &budget, report_format, &output);
            }
            let world = load_world(&world).map_err(|e| e.to_string())?;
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
            emit(&output, &text)
        }
        Command::Steady { world, output } => {
            let world = load_world(&world).map_err(|e| e.to_string())?;
            let s = steady_state(&world).map_err(|e| e.to_string())?;
            emit(&output, &steady_json(&world, &s))
        }
        Command::Tree {
            world,
            bounces,
            max_nodes,
            output,
        } => {
            if plane::is_scene(&world)? {
                return plane::tree_cmd(&world, bounces, max_nodes, &output);
            }
            let world = load_world(&world).map_err(|e| e.to_string())?;
            let tree = tprf::line::wavefront_tree(&world, bounces, max_nodes)
                .map_err(|e| e.to_string())?;
            emit(
                &output,
                &serde_json::to_string_pretty(&tree).map_err(|e| e.to_string())?,
            )
        }
        Command::Demo { out } => demo::demo(&out),
        Command::ClosedForm(args) => closed_form::run(&args),
        Command::Measure(args) => measure::run(*args),
        Command::Solve(args) => solve::run(&args),
        Command::Export(args) => export::run(&args),
        Command::Spectral(args) => spectral::run(&args),
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(2)
        }
    }
}
