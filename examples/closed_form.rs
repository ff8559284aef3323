//! Closed-form TPRFs: each observer's whole infinite train as an exact rational function
//! P(z)/Q(z) over the time quantum, for the built-in worlds; then one stack in detail (a far
//! term exactly and as certified bounds, the exact tail, the certified dominant pole), and a
//! figure of its weights on a log scale against the decay the pole predicts:
//! `out/closed_form_decay.png`.
//!
//! Run with `cargo run --release --example closed_form`.

use num_bigint::BigInt;
use tprf::line::closed_form::{ClosedForm, ClosedFormOptions, PoleKind};
use tprf::line::{Emitter, Interface, Observer, WorldSpec};
use tprf::plot::{plot_lines, Series};
use tprf::scalar::{exact_to_f64, ratio};
use tprf::{format_exact, Budget, Exact};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    for (stem, world) in tprf::builtin::worlds() {
        let cf = ClosedForm::new(&world, &ClosedFormOptions::default())?;
        println!("{stem} (q = {}):", format_exact(cf.time_quantum()));
        for t in cf.transfers() {
            let shown = t.to_string();
            let shown = if shown.len() > 100 {
                format!(
                    "P/Q with deg P = {}, deg Q = {}",
                    t.numerator().len() - 1,
                    t.order()
                )
            } else {
                shown
            };
            println!("  {}: T(z) = {shown}", t.observer());
            let e = t.expression();
            if e.families.is_some() {
                println!("    TPRF(t) = {}", e.text);
            }
            match t.steady() {
                Some(s) => println!("    T(1) = {} (the steady state)", short(&s)),
                None => println!("    Q(1) = 0: a lossless loop, no steady state"),
            }
        }
    }

    // A stack of six interfaces with dyadic reflectances, an emitter and an observer in
    // front (q = 1/2).
    let mut spec = WorldSpec::new("six interfaces").interface(Interface::virtual_at(ratio(0, 1)));
    for (x, r) in [(2, 40), (3, 90), (5, 20), (6, 120), (9, 60), (10, 200)] {
        spec = spec.interface(Interface::partial(
            ratio(x, 1),
            ratio(r, 256),
            ratio(256 - r, 256),
        ));
    }
    let world = spec
        .emitter(Emitter::new(ratio(1, 2), ratio(0, 1), ratio(1, 1)))
        .observer(Observer::new(
            "front",
            ratio(1, 1),
            ratio(0, 1),
            ratio(1, 1),
        ))
        .build()?;
    let cf = ClosedForm::new(&world, &ClosedFormOptions::default())?;
    let t = &cf.transfers()[0];
    println!(
        "\nsix interfaces: deg Q = {}, coefficients up to {} bits",
        t.order(),
        t.coefficient_bits()
    );
    println!("  {}", t.recurrence().text);
    let n = BigInt::from(2001);
    let w = t.weight(&n);
    println!(
        "  w at t = {} (n = {n}): exact, {} digits over {} digits ≈ {:.6e}",
        format_exact(&(Exact::from_integer(n.clone()) * cf.time_quantum().clone())),
        w.numer().to_string().len(),
        w.denom().to_string().len(),
        exact_to_f64(&w)
    );
    let far = BigInt::from(1_000_000_001u64);
    if let Some(e) = t.weight_enclosure(&far) {
        println!(
            "  w at n = 10⁹ + 1: certified in [{}, {}]·2^{} ≈ {}",
            e.lo,
            e.hi,
            e.exp2,
            e.to_decimal()
        );
    }
    for h in [10, 50, 200] {
        let tail = t.tail(&ratio(h, 1)).expect("lossy");
        println!(
            "  after t = {h}: exactly {:.6e} still to arrive",
            exact_to_f64(&tail)
        );
    }
    let pole = t.dominant_pole();
    let bound = t.decay_bound(&pole);
    if pole.kind == PoleKind::Outside {
        println!(
            "  dominant pole ρ ∈ [{:.15}, {:.15}] (relative precision {:.1e}): energy decays like e^(−κt), κ ∈ [{:.9}, {:.9}]",
            exact_to_f64(pole.lower.as_ref().expect("a pole")),
            pole.upper.as_ref().map_or(f64::NAN, exact_to_f64),
            pole.relative_precision,
            pole.decay_exponent[0],
            pole.decay_exponent[1]
        );
        println!(
            "  the ledger's bound (max R+T = {})^(t/{}) keeps {:.6} per unit time; the pole keeps {:.6}: consistent = {}",
            format_exact(&bound.max_r_plus_t),
            format_exact(&bound.longest_hop),
            bound.rate_per_unit_time,
            pole.decay_per_unit_time[1],
            bound.consistent
        );
    }

    // The figure: log weights by the recurrence, and the slope the pole predicts.
    let horizon = ratio(150, 1);
    let r = cf.render::<f64>(&Budget::new().with_horizon(horizon))?;
    let points: Vec<(f64, f64)> = r.tprfs[0]
        .train
        .terms()
        .iter()
        .filter(|x| x.weight > 0.0)
        .map(|x| (exact_to_f64(&x.time), x.weight))
        .collect();
    let kappa = pole.decay_exponent[0];
    let (t0, w0) = points
        .iter()
        .copied()
        .filter(|(time, _)| *time > 60.0)
        .fold((0.0, 0.0), |acc, p| if p.1 > acc.1 { p } else { acc });
    let envelope: Vec<(f64, f64)> = (0..=150)
        .map(|i| {
            let time = i as f64;
            (time, w0 * (-kappa * (time - t0)).exp())
        })
        .collect();
    std::fs::create_dir_all("out")?;
    plot_lines(
        "out/closed_form_decay.png",
        "six interfaces: weights by the recurrence, and the dominant pole's decay",
        "t (optical path length)",
        "weight",
        &[
            Series::points("weights wₙ", points),
            Series::line("e^(−κt) through the largest weight after t = 60", envelope),
        ],
        false,
        true,
    )?;
    println!("\nwrote out/closed_form_decay.png");
    Ok(())
}

/// A rational, or a decimal when its digits run long.
fn short(x: &Exact) -> String {
    match format_exact(x) {
        s if s.len() <= 30 => s,
        _ => format!("{:.15}", exact_to_f64(x)),
    }
}
