//! The response as the sensor reads it: Dirac terms plus continuous terms, measured once,
//! with the noise applied to the total; certified (enclosed) times binned soundly.

use std::cmp::Ordering;
use tprf::inverse::rod::RodModel;
use tprf::inverse::sss::RodTerm;
use tprf::response::{
    Breakpoint, BreakpointKind, Continuous, ContinuousError, ContinuousTerm, Estimate,
    WithContinuous,
};
use tprf::scalar::{exact_to_f64, ratio};
use tprf::sensor::{Bins, Envelope, Kernel, Sensor};
use tprf::time::Time;
use tprf::{Exact, ImpulseTrain};

/// A uniform density of total `mass` on [t0, t1): the mass in [a, b) under a Dirac kernel
/// is mass·|[a, b) ∩ [t0, t1)|/(t1 − t0), by hand.
#[derive(Debug)]
struct Uniform {
    t0: f64,
    t1: f64,
    mass: f64,
}

impl ContinuousTerm for Uniform {
    fn kind(&self) -> &'static str {
        "uniform"
    }
    fn mass(&self) -> Result<Estimate, ContinuousError> {
        Ok(Estimate::exact(self.mass))
    }
    fn support(&self) -> (f64, f64) {
        (self.t0, self.t1)
    }
    fn breakpoints(&self) -> Vec<Breakpoint> {
        vec![
            Breakpoint {
                time: self.t0,
                kind: BreakpointKind::Onset,
            },
            Breakpoint {
                time: self.t1,
                kind: BreakpointKind::End,
            },
        ]
    }
    fn density(&self, t: f64) -> f64 {
        if t >= self.t0 && t < self.t1 {
            self.mass / (self.t1 - self.t0)
        } else {
            0.0
        }
    }
    fn mass_in(&self, kernel: &Kernel, (a, b): (f64, f64)) -> Result<Estimate, ContinuousError> {
        assert!(
            kernel.is_dirac(),
            "this test term integrates under a Dirac kernel only"
        );
        let overlap = (b.min(self.t1) - a.max(self.t0)).max(0.0);
        Ok(Estimate {
            value: self.mass * overlap / (self.t1 - self.t0),
            error: 1e-12, // a stated (here nominal) bound, to see it carried through
        })
    }
    fn parameters(&self) -> serde_json::Value {
        serde_json::json!({"t0": self.t0, "t1": self.t1, "mass": self.mass})
    }
}

fn sensor(bins: &str, noise: Option<&str>, ambient: Option<Exact>) -> Sensor {
    let bins: Bins = bins.parse().unwrap();
    let mut s = Sensor::new(Envelope::Dirac, Envelope::Dirac, bins.into()).unwrap();
    if let Some(a) = ambient {
        s = s.with_ambient(a).unwrap();
    }
    if let Some(n) = noise {
        s = s.with_noise(n.parse().unwrap()).unwrap();
    }
    s
}

/// Sample means and variances of the noisy samples over `seeds` seeds.
fn moments(
    sensor: &Sensor,
    response: &impl tprf::response::AsResponse,
    seeds: u64,
) -> (Vec<f64>, Vec<f64>) {
    let runs: Vec<Vec<f64>> = (0..seeds)
        .map(|s| sensor.measure(response, s).unwrap().noisy)
        .collect();
    let n = runs[0].len();
    let k = seeds as f64;
    let mean: Vec<f64> = (0..n)
        .map(|i| runs.iter().map(|r| r[i]).sum::<f64>() / k)
        .collect();
    let var = (0..n)
        .map(|i| runs.iter().map(|r| (r[i] - mean[i]).powi(2)).sum::<f64>() / (k - 1.0))
        .collect();
    (mean, var)
}

/// Shot noise with k photons per unit energy: N ~ Poisson(k·x), sample N/k, so the variance
/// of a sample is x/k. Summed over independent bins, Σ s² has standard deviation
/// √(Σ 2σᵢ⁴/(n − 1)) for near-normal counts; 5 of those is the tolerance.
fn assert_shot_variance(expected: &[f64], var: &[f64], k: f64, seeds: u64) {
    let want: f64 = expected.iter().map(|x| x / k).sum();
    let got: f64 = var.iter().sum();
    let sd: f64 = expected
        .iter()
        .map(|x| 2.0 * (x / k).powi(2) / (seeds as f64 - 1.0))
        .sum::<f64>()
        .sqrt();
    assert!(
        (got - want).abs() <= 5.0 * sd,
        "Σ variance {got} against Σ mean/k = {want} (sd {sd})"
    );
}

#[test]
fn rod_shot_noise_variance_follows_its_mean() {
    // The old `solve sss --rod` measured an empty train with noise and added the clean rod
    // values: the rod part then had no shot noise at all (variance 0 in every bin).
    let term = RodTerm {
        rod: RodModel::new(0.5, 1.0).unwrap(),
        energy: 1.0,
        delay: 0.0,
    };
    let k = 2000.0;
    let s = sensor("0,1/2,12", Some(&format!("shot:scale={k}")), None);
    let parts = [term.continuous().unwrap()];
    let empty = ImpulseTrain::<f64>::empty();
    let response = WithContinuous(&empty, &parts);
    let expected = s.expected(&response).unwrap().values;
    assert_eq!(expected, term.expected(&s).unwrap().values);
    let seeds = 600;
    let (mean, var) = moments(&s, &response, seeds);
    for (m, x) in mean.iter().zip(&expected) {
        // Standard error of a mean of Poisson(k·x)/k over the seeds: √(x/k/n).
        assert!((m - x).abs() <= 5.0 * (x / k / seeds as f64).sqrt() + 1e-15);
    }
    assert_shot_variance(&expected, &var, k, seeds);
}

#[test]
fn dirac_and_continuous_parts_sum_and_the_noise_follows_the_total() {
    // 0.5·δ(t − 5/4), a uniform density of mass 1 on [0, 4) and ambient 1/10, in unit bins:
    // the density gives 1/4 to each of bins 0–3, the impulse 1/2 to bin 1, the ambient 1/10
    // to each bin: [0.35, 0.85, 0.35, 0.35, 0.1].
    let train = ImpulseTrain::from_pairs([(ratio(5, 4), 0.5)]);
    let parts = [Continuous::new(
        Some(1),
        Uniform {
            t0: 0.0,
            t1: 4.0,
            mass: 1.0,
        },
    )];
    let k = 500.0;
    let s = sensor(
        "0,1,5",
        Some(&format!("shot:scale={k}")),
        Some(ratio(1, 10)),
    );
    let response = WithContinuous(&train, &parts);
    let e = s.expected(&response).unwrap();
    let want = [0.35, 0.85, 0.35, 0.35, 0.1];
    for (got, want) in e.values.iter().zip(want) {
        assert!((got - want).abs() < 1e-15, "{:?}", e.values);
    }
    // The stated error bound of the continuous part is carried into the expectation, and the
    // exact path is off (the continuous term is f64).
    assert!(e.exact.is_none());
    assert_eq!(e.error.as_ref().unwrap()[0], 1e-12);
    let seeds = 600;
    let (_, var) = moments(&s, &response, seeds);
    assert_shot_variance(&e.values, &var, k, seeds);
    // Without the continuous part the Dirac part alone is exact.
    let only = s.expected(&train.to_exact().unwrap()).unwrap();
    assert_eq!(
        only.exact.unwrap(),
        vec![
            ratio(1, 10),
            ratio(6, 10),
            ratio(1, 10),
            ratio(1, 10),
            ratio(1, 10)
        ]
    );
}

/// A test time: a rational `value` known to its type only through the enclosure [lo, hi],
/// which it can decide against a rational edge only when `decidable`.
#[derive(Debug, Clone, PartialEq)]
struct Enclosed {
    value: Exact,
    lo: f64,
    hi: f64,
    decidable: bool,
}

impl Enclosed {
    fn new(value: (i64, i64), lo: f64, hi: f64, decidable: bool) -> Self {
        Enclosed {
            value: ratio(value.0, value.1),
            lo,
            hi,
            decidable,
        }
    }
}

impl Time for Enclosed {
    const KIND: &'static str = "test-enclosed";
    const EXACT: bool = false;
    fn nearest_f64(&self) -> f64 {
        (self.lo + self.hi) / 2.0
    }
    fn bounds(&self) -> (f64, f64) {
        (self.lo, self.hi)
    }
    fn compare(&self, other: &Self) -> Option<Ordering> {
        if self.hi < other.lo {
            Some(Ordering::Less)
        } else if other.hi < self.lo {
            Some(Ordering::Greater)
        } else {
            None
        }
    }
    fn sort_cmp(&self, other: &Self) -> Ordering {
        self.nearest_f64().total_cmp(&other.nearest_f64())
    }
    fn compare_rational(&self, x: &Exact) -> Option<Ordering> {
        let f = exact_to_f64(x);
        if self.hi < f {
            Some(Ordering::Less)
        } else if self.lo > f {
            Some(Ordering::Greater)
        } else if self.decidable {
            Some(self.value.cmp(x))
        } else {
            None
        }
    }
    fn as_rational(&self) -> Option<Exact> {
        None
    }
    fn delayed(&self, d: &Exact) -> Self {
        let f = exact_to_f64(d);
        Enclosed {
            value: &self.value + d,
            lo: self.lo + f,
            hi: self.hi + f,
            decidable: self.decidable,
        }
    }
    fn exact_text(&self) -> Option<String> {
        None
    }
}

#[test]
fn enclosed_times_are_binned_soundly() {
    // Unit bins [0,1), [1,2), [2,3), Dirac kernel.
    let s = sensor("0,1,3", None, None);
    let train = ImpulseTrain::from_pairs([
        // Inside bin 0: decided by the enclosure alone.
        (Enclosed::new((1, 2), 0.4, 0.6, false), 1.0),
        // Reaches across the edge at 1 and cannot be decided: weight 2 may be in bin 0 or 1.
        (Enclosed::new((101, 100), 0.9, 1.1, false), 2.0),
        // Reaches across 2 with its midpoint below it, but its type decides it is after 2.
        (Enclosed::new((201, 100), 1.98, 2.01, true), 4.0),
    ]);
    let e = s.expected(&train).unwrap();
    let error = e.error.clone().expect("an undecided term leaves an error");
    // The decided terms leave no error: bin 2 holds the third term exactly.
    assert_eq!((e.values[2], error[2]), (4.0, 0.0));
    // Whichever side the second term is on, the truth lies within value ± error.
    for truth in [[3.0, 0.0, 4.0], [1.0, 2.0, 4.0]] {
        for i in 0..3 {
            assert!(
                (truth[i] - e.values[i]).abs() <= error[i],
                "bin {i}: {truth:?} against {:?} ± {error:?}",
                e.values
            );
        }
    }
    // The weight is never dropped: the values still sum to the total.
    assert_eq!(e.values.iter().sum::<f64>(), 7.0);
    // With a smooth kernel the bound follows the kernel's cumulative over the enclosure.
    let b: Bins = "0,1,3".parse().unwrap();
    let smooth = Sensor::new("box:1/2".parse().unwrap(), Envelope::Dirac, b.into()).unwrap();
    let e = smooth.expected(&train).unwrap();
    let error = e.error.unwrap();
    // Term 2 at t ∈ [0.9, 1.1] spreads with density 2 over [t, t + 1/2): its fraction in
    // bin 0 is 2·(1 − t)⁺ ∈ [0, 0.2], at the midpoint t = 1 it is 0, so with weight 2 bin 0's
    // bound must reach 0.4.
    assert!(error[0] >= 0.4 - 1e-12, "{error:?}");
}
