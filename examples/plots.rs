//! Writes every figure of the plot module for two worlds into `out/`:
//! the seed's two-wall world and a three-interface stack with an index-3/2 layer.
//!
//! Run with `cargo run --example plots`.

use std::error::Error;
use tprf::line::plot::{
    plot_streak, plot_wavefront_tree, plot_wavefront_tree_abstract, plot_world,
};
use tprf::line::{render, wavefront_tree, Emitter, Interface, Medium, Observer, World, WorldSpec};
use tprf::plot::{plot_bounce_layers, plot_tprf, Overlay, YScale};
use tprf::sensor::Bins;
use tprf::{parse_exact, Budget, Exact};

fn q(s: &str) -> Exact {
    parse_exact(s).expect("a valid rational literal")
}

/// The seed's world: walls at −1 and +1 (R = 1/2, T = 0), a pulse at 0 sending 1 each way,
/// an observer at 1/2 that senses light arriving from the left.
fn two_walls() -> World {
    WorldSpec::new("two walls")
        .describe("the seed's 1D world")
        .interface(Interface::partial(q("-1"), q("1/2"), q("0")))
        .interface(Interface::partial(q("1"), q("1/2"), q("0")))
        .emitter(Emitter::new(q("0"), q("1"), q("1")))
        .observer(Observer::new("o", q("1/2"), q("1"), q("0")))
        .build()
        .expect("a valid world")
}

/// A slab of index 3/2 between vacuum cells: a virtual interface, two Fresnel faces and a
/// half-silvered back wall.
fn glass_stack() -> World {
    WorldSpec::new("glass stack")
        .describe("a slab of index 3/2 between two vacuum cells")
        .interface(Interface::boundary(q("0")))
        .interface(Interface::fresnel(q("1")))
        .interface(Interface::fresnel(q("2")))
        .interface(Interface::asymmetric(
            q("3"),
            tprf::line::Coefficients::new(q("1/2"), q("1/4")),
            tprf::line::Coefficients::new(q("1/3"), q("2/3")),
        ))
        .medium(Medium::vacuum())
        .medium(Medium {
            index: q("3/2"),
            transmittance: q("9/10"),
        })
        .medium(Medium::vacuum())
        .emitter(Emitter::new(q("1/2"), q("0"), q("1")))
        .observer(Observer::new("front", q("1/4"), q("0"), q("1")))
        .observer(Observer::new("back", q("5/2"), q("1"), q("1")))
        .build()
        .expect("a valid world")
}

/// A toy sensor: each impulse blurred by a Gaussian of width σ, and binned.
fn blurred(
    train: &tprf::ImpulseTrain<f64>,
    sigma: f64,
    t1: f64,
) -> Result<Overlay, tprf::sensor::SensorError> {
    let density = |t: f64| {
        train
            .terms()
            .iter()
            .map(|i| {
                let z = (t - i.time) / sigma;
                i.weight * (-0.5 * z * z).exp() / (sigma * (2.0 * std::f64::consts::PI).sqrt())
            })
            .sum::<f64>()
    };
    let curve: Vec<(f64, f64)> = (0..=600)
        .map(|i| t1 * i as f64 / 600.0)
        .map(|t| (t, density(t)))
        .collect();
    let width = 1.0;
    let count = (t1 / width) as usize;
    let values: Vec<f64> = (0..count)
        .map(|b| {
            train
                .window(
                    &tprf::scalar::ratio(b as i64, 1),
                    &tprf::scalar::ratio(b as i64 + 1, 1),
                )
                .0
                .total_weight()
                / width
        })
        .collect();
    let bins = Bins::from_f64(0.0, width, count)?;
    Ok(Overlay::curve(&format!("Gaussian sensor σ = {sigma}"), curve).with_bins(bins, values))
}

fn main() -> Result<(), Box<dyn Error>> {
    std::fs::create_dir_all("out")?;
    for (stem, world, horizon) in [
        ("two_walls", two_walls(), "12"),
        ("glass_stack", glass_stack(), "14"),
    ] {
        let run = render::<Exact>(&world, &Budget::new().with_horizon(q(horizon)))?;
        let h = tprf::Scalar::to_f64(&q(horizon));
        for ext in ["svg", "png"] {
            plot_world(format!("out/{stem}_world.{ext}"), &world)?;
            for tprf in &run.tprfs {
                let name = &tprf.observer;
                let title = format!("{}: TPRF of observer {name}", world.name());
                plot_tprf(
                    format!("out/{stem}_tprf_{name}.{ext}"),
                    &title,
                    &tprf.terms,
                    None,
                )?;
                let f = tprf.terms.to_f64().train();
                plot_tprf(
                    format!("out/{stem}_tprf_{name}_sensor.{ext}"),
                    &format!("{title}, with a sensor"),
                    &tprf.terms,
                    Some(&blurred(&f, 0.15, h)?),
                )?;
                let title = format!("{}: bounce layers at observer {name}", world.name());
                plot_bounce_layers(
                    format!("out/{stem}_layers_{name}.{ext}"),
                    &title,
                    &tprf.terms,
                    6,
                    YScale::Linear,
                )?;
                plot_bounce_layers(
                    format!("out/{stem}_layers_{name}_log.{ext}"),
                    &title,
                    &tprf.terms,
                    6,
                    YScale::Log,
                )?;
            }
            let tree = wavefront_tree(&world, 3, 10_000)?;
            plot_wavefront_tree(format!("out/{stem}_spacetime.{ext}"), &tree, &world)?;
            plot_wavefront_tree_abstract(format!("out/{stem}_tree.{ext}"), &tree, &world, 4)?;
            let deep = wavefront_tree(&world, 8, 200_000)?;
            plot_streak(
                format!("out/{stem}_streak.{ext}"),
                &deep,
                &world,
                (300, 300),
            )?;
        }
    }
    println!("figures written to out/");
    Ok(())
}
