//! The built-in worlds: the seed's two-wall world and a few others, shipped as the example
//! world files under `examples/worlds/` and compiled in, so `tprf demo` needs no files.

use crate::io::parse_world;
use crate::line::world::World;

/// (file stem, JSON text) of every built-in world.
pub const WORLD_FILES: &[(&str, &str)] = &[
    (
        "seed-two-walls",
        include_str!("../examples/worlds/seed-two-walls.json"),
    ),
    (
        "seed-two-walls-observer-left",
        include_str!("../examples/worlds/seed-two-walls-observer-left.json"),
    ),
    (
        "single-interface",
        include_str!("../examples/worlds/single-interface.json"),
    ),
    (
        "glass-slab",
        include_str!("../examples/worlds/glass-slab.json"),
    ),
    (
        "reference-stack",
        include_str!("../examples/worlds/reference-stack.json"),
    ),
    (
        "absorbing-stack",
        include_str!("../examples/worlds/absorbing-stack.json"),
    ),
];

/// Every built-in world, parsed and validated, with its file stem.
///
/// # Example
/// ```
/// let worlds = tprf::builtin::worlds();
/// assert_eq!(worlds[0].0, "seed-two-walls");
/// assert_eq!(worlds[0].1.interfaces().len(), 2);
/// ```
pub fn worlds() -> Vec<(&'static str, World)> {
    WORLD_FILES
        .iter()
        .map(|(stem, text)| {
            (
                *stem,
                parse_world(text).expect("built-in worlds are valid (tested)"),
            )
        })
        .collect()
}

/// One built-in world by its file stem.
pub fn world(stem: &str) -> Option<World> {
    WORLD_FILES
        .iter()
        .find(|(s, _)| *s == stem)
        .map(|(_, text)| parse_world(text).expect("built-in worlds are valid (tested)"))
}
