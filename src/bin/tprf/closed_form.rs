//! `tprf closed-form`: every observer's TPRF as an exact rational generating function, and
//! `tprf render --closed-form`: the trains rendered by its recurrence.
//!
//! ```text
//! tprf closed-form WORLD.json [--observer NAME] [--max-degree N] [--term N]...
//!     [--term-at T]... [--term-bounds N]... [--tail H]... [-o FILE]
//! ```

use crate::{finish, json_text, single_output};
use clap::Args;
use num_bigint::BigInt;
use serde::Serialize;
use std::path::PathBuf;
use tprf::io::{load_world, Number, TimeReport};
use tprf::line::closed_form::{
    ClosedForm, ClosedFormOptions, DecayBound, DominantPole, Families, Recurrence, SeriesRender,
    Transfer, DEFAULT_MAX_DEGREE,
};
use tprf::line::World;
use tprf::{format_exact, parse_exact, Budget, Exact, Scalar, StopReason};

/// The options of `tprf closed-form`.
#[derive(Args)]
#[command(after_help = "\
T(z) = z^shift · P(z)/Q(z) = Σ w_n z^n, where w_n is the weight at t = n·q (q: the world's \
time quantum). P and Q are exact, in lowest terms, Q(0) = 1. Terms: exact by the O(log n) \
method (--term, --term-at) or as certified f64 bounds for huge n (--term-bounds).

Example:
  tprf closed-form examples/worlds/seed-two-walls.json --term 4000001 --tail 9")]
pub struct ClosedFormArgs {
    /// The world file (JSON).
    world: PathBuf,
    /// Only this observer (default: all).
    #[arg(long)]
    observer: Option<String>,
    /// The largest degree of Q (in quanta) to accept.
    #[arg(long, default_value_t = DEFAULT_MAX_DEGREE)]
    max_degree: usize,
    /// The exact weight at time index N (t = N·q); repeatable.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    term: Vec<String>,
    /// The exact weight at time T; repeatable.
    #[arg(long, value_name = "T", allow_hyphen_values = true)]
    term_at: Vec<String>,
    /// A certified f64 enclosure of the weight at time index N, for N too large for the
    /// exact value (whose size grows with N); repeatable.
    #[arg(long, value_name = "N", allow_hyphen_values = true)]
    term_bounds: Vec<String>,
    /// Refuse exact terms whose computation needs integers of more than this many bits
    /// (they grow linearly with n; use --term-bounds beyond).
    #[arg(long, default_value_t = 1 << 24, value_name = "BITS")]
    term_limit: u64,
    /// The exact energy to arrive after horizon H (and the sum up to it); repeatable.
    #[arg(long, value_name = "H", allow_hyphen_values = true)]
    tail: Vec<String>,
    /// Write to this file instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

#[derive(Serialize)]
struct TermOut {
    n: String,
    time: String,
    weight: Number,
}

#[derive(Serialize)]
struct BoundsOut {
    n: String,
    time: String,
    /// lo·2^exp2 ≤ w ≤ hi·2^exp2.
    lo: f64,
    hi: f64,
    exp2: i64,
    approximately: String,
    relative_width: f64,
}

#[derive(Serialize)]
struct TailOut {
    horizon: String,
    partial_sum: Number,
    tail: Option<Number>,
}

#[derive(Serialize)]
struct ObserverOut {
    name: String,
    transfer_function: String,
    shift: String,
    first_time: String,
    numerator: Vec<String>,
    denominator: Vec<String>,
    order: usize,
    coefficient_bits: u64,
    recurrence: Recurrence,
    steady: Option<Number>,
    lossless: bool,
    dominant_pole: DominantPole,
    decay_bound: DecayBound,
    expression: String,
    families: Option<Families>,
    terms: Vec<TermOut>,
    term_bounds: Vec<BoundsOut>,
    tails: Vec<TailOut>,
}

#[derive(Serialize)]
struct ClosedFormOut<'a> {
    format: &'static str,
    world: &'a str,
    time_unit: &'static str,
    time_quantum: String,
    max_degree: usize,
    determinant: Vec<String>,
    observers: Vec<ObserverOut>,
}

fn strings(v: &[Exact]) -> Vec<String> {
    v.iter().map(format_exact).collect()
}

fn index(text: &str, flag: &str) -> Result<BigInt, String> {
    text.trim()
        .parse::<BigInt>()
        .map_err(|_| format!("{flag} {text}: not an integer time index (t = n·q)"))
}

fn time(text: &str, flag: &str) -> Result<Exact, String> {
    parse_exact(text).map_err(|e| format!("{flag}: {e}"))
}

fn observer_out(t: &Transfer, args: &ClosedFormArgs) -> Result<ObserverOut, String> {
    let q = t.time_quantum().clone();
    let at = |n: &BigInt| format_exact(&(Exact::from_integer(n.clone()) * q.clone()));
    let exact_term = |n: BigInt, flag: &str, text: &str| -> Result<TermOut, String> {
        let bits = t.weight_cost_bits(&n);
        if bits > num_bigint::BigUint::from(args.term_limit) {
            return Err(format!(
                "{flag} {text}: the exact value needs integers of about {bits} bits, above --term-limit {}; \
                 use --term-bounds {n} for certified f64 bounds, or raise --term-limit",
                args.term_limit
            ));
        }
        Ok(TermOut {
            time: at(&n),
            weight: Number::of(&t.weight(&n)),
            n: n.to_string(),
        })
    };
    let mut terms = Vec::new();
    for text in &args.term {
        terms.push(exact_term(index(text, "--term")?, "--term", text)?);
    }
    for text in &args.term_at {
        let tt = time(text, "--term-at")?;
        let n = tt.clone() / q.clone();
        if !n.is_integer() {
            // Not a multiple of q: no term can be there.
            terms.push(TermOut {
                n: "none (not a multiple of the quantum)".into(),
                time: format_exact(&tt),
                weight: Number::of(&Exact::from_integer(0.into())),
            });
            continue;
        }
        terms.push(exact_term(n.to_integer(), "--term-at", text)?);
    }
    let mut term_bounds = Vec::new();
    for text in &args.term_bounds {
        let n = index(text, "--term-bounds")?;
        let e = t.weight_enclosure(&n).ok_or_else(|| {
            format!(
                "--term-bounds {text}: the enclosure overflowed; use --term for the exact value"
            )
        })?;
        term_bounds.push(BoundsOut {
            time: at(&n),
            n: n.to_string(),
            lo: e.lo,
            hi: e.hi,
            exp2: e.exp2,
            approximately: e.to_decimal(),
            relative_width: e.relative_width(),
        });
    }
    let mut tails = Vec::new();
    for text in &args.tail {
        let h = time(text, "--tail")?;
        tails.push(TailOut {
            horizon: format_exact(&h),
            partial_sum: Number::of(&t.partial_sum(&h)),
            tail: t.tail(&h).as_ref().map(Number::of),
        });
    }
    let pole = t.dominant_pole();
    let expression = t.expression();
    Ok(ObserverOut {
        name: t.observer().to_string(),
        transfer_function: t.to_string(),
        shift: t.shift().to_string(),
        first_time: at(t.shift()),
        numerator: strings(&t.numerator()),
        denominator: strings(&t.denominator()),
        order: t.order(),
        coefficient_bits: t.coefficient_bits(),
        recurrence: t.recurrence(),
        steady: t.steady().as_ref().map(Number::of),
        lossless: t.steady().is_none(),
        decay_bound: t.decay_bound(&pole),
        dominant_pole: pole,
        expression: expression.text,
        families: expression.families,
        terms,
        term_bounds,
        tails,
    })
}

fn solve(world: &World, max_degree: usize) -> Result<ClosedForm, String> {
    ClosedForm::new(
        world,
        &ClosedFormOptions::default().with_max_degree(max_degree),
    )
    .map_err(|e| format!("{}: {e}", world.name()))
}

/// Runs `tprf closed-form`.
pub fn run(args: &ClosedFormArgs) -> Result<(), String> {
    let (outputs, id) = single_output(&[&args.world], &args.output)?;
    let world = load_world(&args.world).map_err(|e| e.to_string())?;
    if let Some(name) = &args.observer {
        if !world.observers().iter().any(|o| &o.name == name) {
            let names: Vec<&str> = world.observers().iter().map(|o| o.name.as_str()).collect();
            return Err(format!(
                "--observer {name}: no such observer in {}; it has {}",
                args.world.display(),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ));
        }
    }
    let cf = solve(&world, args.max_degree)?;
    let observers = cf
        .transfers()
        .iter()
        .filter(|t| args.observer.as_ref().is_none_or(|n| n == t.observer()))
        .map(|t| observer_out(t, args))
        .collect::<Result<Vec<_>, _>>()?;
    let out = ClosedFormOut {
        format: "tprf-closed-form/1",
        world: world.name(),
        time_unit: "optical path length (c = 1)",
        time_quantum: format_exact(cf.time_quantum()),
        max_degree: args.max_degree,
        determinant: strings(&cf.determinant()),
        observers,
    };
    finish(outputs, id, json_text(&out)?)
}

// ---------------------------------------------------------------------------------------
// render --closed-form

/// One term, in the forms of `tprf-render/2` (without the bounce count).
#[derive(Serialize)]
struct SeriesTerm {
    time: TimeReport,
    weight: Number,
}

#[derive(Serialize)]
struct SeriesObserver {
    name: String,
    total: Number,
    /// T(1), the whole series.
    steady_total: Option<Number>,
    /// T(1) − total: the exact energy still to arrive after the train.
    missing: Option<Number>,
    terms: Vec<SeriesTerm>,
}

#[derive(Serialize)]
struct SeriesStop {
    reason: StopReason,
    steps: u64,
    #[serde(with = "tprf::scalar::serde_exact::option")]
    complete_until: Option<Exact>,
}

#[derive(Serialize)]
struct SeriesOut<'a> {
    format: &'static str,
    world: &'a str,
    mode: &'static str,
    engine: &'static str,
    time_unit: &'static str,
    time_quantum: String,
    horizon: String,
    max_events: u64,
    max_terms: Option<usize>,
    stop: SeriesStop,
    observers: Vec<SeriesObserver>,
}

/// The trains of `world` up to the budget's horizon by the recurrence, as JSON
/// (`tprf-series/1`: no bounce counts, which the recurrence does not know).
pub fn render_series<S: Scalar>(
    world: &World,
    budget: &Budget,
    max_degree: usize,
) -> Result<String, String> {
    let horizon = budget
        .horizon
        .clone()
        .ok_or("--closed-form renders up to a time horizon: give --horizon")?;
    if budget.energy_threshold.is_some() {
        return Err(
            "--energy-threshold: the recurrence stops at the horizon; drop --energy-threshold (the exact missing energy is reported)".into(),
        );
    }
    let cf = solve(world, max_degree)?;
    let mut b = Budget::new()
        .with_horizon(horizon.clone())
        .with_max_events(budget.max_events);
    b.max_terms = budget.max_terms;
    let r: SeriesRender<S> = cf.render(&b).map_err(|e| e.to_string())?;
    let observers = r
        .tprfs
        .iter()
        .zip(cf.transfers())
        .map(|(s, t)| {
            let total = s.train.total_weight();
            SeriesObserver {
                name: s.observer.clone(),
                total: Number::of(&total),
                steady_total: t.steady().as_ref().map(Number::of),
                missing: s.missing.as_ref().map(Number::of),
                terms: s
                    .train
                    .terms()
                    .iter()
                    .map(|x| SeriesTerm {
                        time: TimeReport::of(&x.time),
                        weight: Number::of(&x.weight),
                    })
                    .collect(),
            }
        })
        .collect();
    let out = SeriesOut {
        format: "tprf-series/1",
        world: world.name(),
        mode: S::MODE,
        engine: "the recurrence of the closed form (every bounce count summed)",
        time_unit: "optical path length (c = 1)",
        time_quantum: format_exact(&r.time_quantum),
        horizon: format_exact(&horizon),
        max_events: budget.max_events,
        max_terms: budget.max_terms,
        stop: SeriesStop {
            reason: r.reason,
            steps: r.steps,
            complete_until: r.complete_until,
        },
        observers,
    };
    json_text(&out)
}
