//! Prints the explicit wavefront tree of the seed's two-wall world for 3 bounces: every
//! emission, reflection and observer read, indented under the wavefront that caused it.
//!
//! Run with `cargo run --release --example wavefront_tree`.

use tprf::format_exact;
use tprf::line::{wavefront_tree, WavefrontEvent, WavefrontTree, World};

fn print(world: &World, tree: &WavefrontTree, id: usize, depth: usize) {
    let n = &tree.nodes[id];
    let what = match &n.event {
        WavefrontEvent::Emitted { emitter } => format!("emitted by E{emitter}"),
        WavefrontEvent::Reflected { interface } => format!("reflected at I{interface}"),
        WavefrontEvent::Transmitted { interface } => format!("transmitted at I{interface}"),
        WavefrontEvent::Observed { observer } => {
            format!("seen by observer {}", world.observers()[*observer].name)
        }
        WavefrontEvent::Escaped { interface } => format!("escaped at I{interface}"),
        WavefrontEvent::Held { interface } => format!("held at I{interface} (bounce limit)"),
    };
    println!(
        "{:indent$}{what}: x = {}, t = {}, w = {}, k = {}, {:?}",
        "",
        format_exact(&n.position),
        format_exact(&n.time),
        format_exact(&n.weight),
        n.bounces,
        n.direction,
        indent = 2 * depth
    );
    for child in tree.children(id) {
        print(world, tree, child.id, depth + 1);
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let world = tprf::builtin::world("seed-two-walls").ok_or("no built-in seed world")?;
    let tree = wavefront_tree(&world, 3, 10_000)?;
    println!(
        "{}: {} nodes up to {} bounces",
        world.name(),
        tree.nodes.len(),
        tree.max_bounces
    );
    for root in tree.nodes.iter().filter(|n| n.parent.is_none()) {
        print(&world, &tree, root.id, 0);
    }
    // By hand: 2 emissions, each reflected 3 times (T = 0), so 6 reflections.
    let reflections = tree
        .nodes
        .iter()
        .filter(|n| matches!(n.event, WavefrontEvent::Reflected { .. }))
        .count();
    assert_eq!(reflections, 6);
    Ok(())
}
