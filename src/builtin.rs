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

/// (file stem, JSON text) of every built-in 2D scene: the example scenes under
/// `examples/scenes/` (a mirror corner, a glass slab at oblique incidence, a right-angle
/// prism, a mirror box with a camera, the seed's 2D world of two Lambertian walls and the seed's two
/// toy-application scenes: a two-albedo V above eye and light, and two boxes).
pub const SCENE_FILES: &[(&str, &str)] = &[
    (
        "mirror-corner",
        include_str!("../examples/scenes/mirror-corner.json"),
    ),
    (
        "glass-slab-oblique",
        include_str!("../examples/scenes/glass-slab-oblique.json"),
    ),
    ("prism", include_str!("../examples/scenes/prism.json")),
    (
        "mirror-box",
        include_str!("../examples/scenes/mirror-box.json"),
    ),
    (
        "seed-2d-world",
        include_str!("../examples/scenes/seed-2d-world.json"),
    ),
    ("v-shape", include_str!("../examples/scenes/v-shape.json")),
    (
        "two-boxes",
        include_str!("../examples/scenes/two-boxes.json"),
    ),
];

/// One built-in 2D scene by its file stem, parsed and validated (`None` if there is no such
/// scene).
///
/// # Example
/// ```
/// let corner = tprf::builtin::scene("mirror-corner").unwrap();
/// assert_eq!(corner.segments().len(), 2);
/// assert!(tprf::builtin::scene("no-such-scene").is_none());
/// ```
pub fn scene(stem: &str) -> Option<crate::plane::Scene> {
    SCENE_FILES
        .iter()
        .find(|(s, _)| *s == stem)
        .and_then(|(_, text)| crate::plane::parse_scene(text).ok())
}

#[cfg(test)]
mod tests {
    #[test]
    fn every_builtin_scene_is_valid() {
        for (stem, text) in super::SCENE_FILES {
            if let Err(e) = crate::plane::parse_scene(text) {
                panic!("examples/scenes/{stem}.json: {e}");
            }
        }
    }
}
