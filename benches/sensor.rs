//! A 10⁶-term train into 10⁴ bins with a Gaussian kernel.
//!
//! Times are spread uniformly over the histogram; σ = 1.25 bin widths, so each term reaches
//! the 16σ/w + 1 = 21 bins of its ±8σ support plus one margin bin each side, 23 in all.
//! Throughput = `Measurement::evaluations` (the (term, bin) pairs evaluated, printed) per
//! second of the reported time.

use criterion::{criterion_group, criterion_main, Criterion, Throughput};
use tprf::sensor::{Bins, Envelope, Kernel, Sampling, Signal};
use tprf::ImpulseTrain;

fn bench(c: &mut Criterion) {
    let terms = 1_000_000usize;
    let train = ImpulseTrain::from_pairs((0..terms).map(|i| {
        (
            (i as f64 + 0.5) * 1e-6 * 100.0 * 0.999,
            1.0 / (1.0 + i as f64),
        )
    }));
    let bins: Sampling = "0,0.01,10000".parse::<Bins>().unwrap().into();
    let kernel = Kernel::from_envelope(&Envelope::Gaussian {
        sigma: tprf::parse_exact("0.0125").unwrap(),
    })
    .unwrap();
    let signal = Signal::new(&train, kernel).unwrap();
    let evaluations = signal.expectation(&bins).evaluations;
    println!("term-bin evaluations per measurement: {evaluations}");
    let mut group = c.benchmark_group("sensor");
    group.sample_size(10);
    group.throughput(Throughput::Elements(evaluations));
    group.bench_function("gaussian_1e6_terms_1e4_bins", |b| {
        b.iter(|| signal.expectation(&bins))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
