use num_bigint::BigInt;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use tprf::line::closed_form::{ClosedForm, ClosedFormOptions};
use tprf::line::{Emitter, Interface, Observer, World, WorldSpec};
use tprf::scalar::ratio;
include!("/tmp/cfdbg/stack.rs");
fn main() {
    let n: u64 = std::env::args().nth(1).unwrap().parse().unwrap();
    let world = stack(10, 7, |rng| rng.random_range(1..=8));
    let cf = ClosedForm::new(&world, &ClosedFormOptions::default()).unwrap();
    let t = &cf.transfers()[0];
    let s = std::time::Instant::now();
    let w = t.weight(&BigInt::from(n));
    println!("{:?} {}", s.elapsed(), w.denom().bits());
    let s = std::time::Instant::now();
    let e = t.weight_enclosure(&BigInt::from(n));
    println!("{:?} {:?}", s.elapsed(), e);
}
