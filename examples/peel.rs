//! Forward a stack exactly, peel it, and print truth against the recovered stack.
//!
//! Run with `cargo run --release --example peel`.

use tprf::inverse::peel::{forward_exact, peel, PeelOptions, Stack};
use tprf::inverse::InverseError;
use tprf::scalar::ratio;
use tprf::{format_exact, Exact};

fn show(label: &str, s: &Stack<Exact>) {
    println!("{label}: origin {}", format_exact(&s.origin));
    for (j, i) in s.interfaces.iter().enumerate() {
        let delay = s
            .layers
            .get(j)
            .map(|l| {
                format!(
                    ", then a layer of round-trip delay {}",
                    format_exact(&l.delay)
                )
            })
            .unwrap_or_default();
        println!(
            "  interface {j}: R = {}{delay}",
            format_exact(&i.reflectance)
        );
    }
}

fn main() -> Result<(), InverseError> {
    // REFERENCE §3's stack, with rational delays and an origin of 3/2.
    let truth = Stack::lossless(
        ratio(3, 2),
        vec![ratio(3, 10), ratio(1, 10), ratio(1, 2), ratio(1, 5)],
        vec![ratio(1, 2), ratio(2, 3), ratio(5, 4)],
    )?;
    let horizon = ratio(8, 1);
    let train = forward_exact(&truth, &horizon)?;
    println!(
        "response up to t = {} ({} impulses):",
        format_exact(&horizon),
        train.len()
    );
    for t in train.terms().iter().take(8) {
        println!(
            "  t = {:>6}  w = {}",
            format_exact(&t.time),
            format_exact(&t.weight)
        );
    }
    println!(
        "  … total weight {:.9}",
        tprf::Scalar::to_f64(&train.total_weight())
    );
    let recovered = peel(
        &train,
        &PeelOptions {
            horizon: Some(horizon),
            interfaces: Some(4),
        },
    )?;
    show("truth", &truth);
    show("recovered", &recovered);
    println!("exactly equal: {}", recovered == truth);

    // An absorbing last layer is not identifiable: only a²·R of the last interface is seen.
    let mut lossy = truth.clone();
    lossy.layers[2].transmittance = ratio(1, 2);
    let train = forward_exact(&lossy, &ratio(8, 1))?;
    let seen = peel(&train, &PeelOptions::default())?;
    println!(
        "last layer with a = 1/2, R = 1/5: peeling sees R = {} (= a²·R = 1/20)",
        format_exact(&seen.interfaces[3].reflectance)
    );
    Ok(())
}
