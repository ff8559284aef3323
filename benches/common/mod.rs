//! What the benchmarks share: the random dyadic stack and best-of-n timing.
#![allow(dead_code)] // each benchmark uses part of it

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use std::time::{Duration, Instant};
use tprf::line::{Emitter, Interface, Observer, World, WorldSpec};
use tprf::scalar::ratio;

/// A stack of `n` side-symmetric lossless interfaces with dyadic reflectances k/256, gaps
/// drawn from `gaps`, an emitter and an observer in front of it.
pub fn stack(n: usize, seed: u64, gaps: impl Fn(&mut StdRng) -> i64) -> World {
    let mut rng = StdRng::seed_from_u64(seed);
    let mut spec = WorldSpec::new("random stack").interface(Interface::virtual_at(ratio(0, 1)));
    let mut x = 4i64;
    for _ in 0..n {
        let r = rng.random_range(8..=128);
        spec = spec.interface(Interface::partial(
            ratio(x, 1),
            ratio(r, 256),
            ratio(256 - r, 256),
        ));
        x += gaps(&mut rng);
    }
    spec.emitter(Emitter::new(ratio(1, 1), ratio(0, 1), ratio(1, 1)))
        .observer(Observer::new(
            "front",
            ratio(2, 1),
            ratio(0, 1),
            ratio(1, 1),
        ))
        .build()
        .expect("valid stack")
}

pub fn best_of<T>(runs: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut best = Duration::MAX;
    let mut out = None;
    for _ in 0..runs {
        let start = Instant::now();
        let r = f();
        best = best.min(start.elapsed());
        out = Some(r);
    }
    (best, out.expect("at least one run"))
}
