//! The inverse applications: range finding, hidden interfaces (layers), subsurface scattering.
//! They wrap `tprf::inverse` exactly as `tprf solve` does and return its typed report
//! (`tprf::io::solve`, format `tprf-solve/1`) serialised to Python objects, with the fitted
//! measurement beside it.

use crate::convert::{error, fraction, opt_exact, threaded_interruptible, to_py, SolveError};
use crate::measure::{make_sensor, parse_bins, parse_envelope};
use crate::world::World;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyTuple;
use tprf::inverse::layers::{layered_world, recover_exact, recover_noisy};
use tprf::inverse::ranging::{estimate_range, RangeSetup};
use tprf::inverse::sss::{SssSetup, MICRO_DELAY};
use tprf::inverse::InverseError;
use tprf::io::solve::{
    DepthOutcome, ExactLayersReport, LayersReport, RangeEstimators, RangeReport, SolveReport,
    SssReport, Stack,
};
use tprf::line::render as line_render;
use tprf::scalar::exact_to_f64;
use tprf::sensor::{Envelope, Sensor};
use tprf::{Budget, Exact};

/// (the report as `tprf solve` writes it, as Python objects; the fitted measurement).
fn report_and_fit<'py>(
    py: Python<'py>,
    report: &SolveReport,
    fitted: Option<Vec<f64>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let d = to_py(py, report)?;
    let f: Bound<'py, PyAny> = match fitted {
        Some(f) => PyArray1::from_vec(py, f).into_any(),
        None => py.None().into_bound(py),
    };
    PyTuple::new(py, [d, f])
}

fn inverse_field(e: &InverseError) -> Option<String> {
    match e {
        InverseError::InvalidParameter { name, .. } | InverseError::InvalidRange { name, .. } => {
            Some(name.to_string())
        }
        InverseError::EmptyMeasurement { what } | InverseError::LengthMismatch { what, .. } => {
            Some(what.to_string())
        }
        _ => None,
    }
}

fn solve_err(py: Python<'_>, e: InverseError) -> PyErr {
    error::<SolveError>(py, e.to_string(), inverse_field(&e).as_deref())
}

fn check_samples(py: Python<'_>, samples: &[f64], bins: usize) -> PyResult<()> {
    if samples.is_empty() {
        return Err(error::<SolveError>(
            py,
            "the measurement is empty",
            Some("samples"),
        ));
    }
    if samples.len() != bins {
        return Err(error::<SolveError>(
            py,
            format!(
                "the measurement has {} samples but its sampling has {} bins",
                samples.len(),
                bins
            ),
            Some("samples"),
        ));
    }
    if let Some(i) = samples.iter().position(|x| !x.is_finite()) {
        let field = format!("samples[{i}]");
        return Err(error::<SolveError>(
            py,
            format!("{field} = {} is not finite", samples[i]),
            Some(&field),
        ));
    }
    Ok(())
}

fn check_sigma(py: Python<'_>, sigma: f64) -> PyResult<f64> {
    if sigma.is_finite() && sigma > 0.0 {
        Ok(sigma)
    } else {
        Err(error::<SolveError>(
            py,
            format!("noise_sigma = {sigma} is invalid: it must be finite and > 0"),
            Some("noise_sigma"),
        ))
    }
}

fn gaussian_sigma(py: Python<'_>, pulse: &Envelope, response: &Envelope) -> PyResult<f64> {
    match (pulse, response) {
        (Envelope::Gaussian { sigma }, Envelope::Dirac) => Ok(exact_to_f64(sigma)),
        _ => Err(error::<SolveError>(
            py,
            "this application needs a Gaussian pulse and a Dirac detector response",
            Some("pulse"),
        )),
    }
}

/// Range to the first surface: CFD, Gaussian decomposition and matching (see
/// `tprf.solve.range`).
#[pyfunction]
#[pyo3(signature = (samples, bins, pulse, noise_sigma, response="dirac", depth_range=(0.1, 1.9), reflectance_range=(0.02, 1.0)))]
#[allow(clippy::too_many_arguments)] // a Python signature of keyword arguments
pub fn solve_range<'py>(
    py: Python<'py>,
    samples: Vec<f64>,
    bins: &Bound<'py, PyAny>,
    pulse: &str,
    noise_sigma: f64,
    response: &str,
    depth_range: (f64, f64),
    reflectance_range: (f64, f64),
) -> PyResult<Bound<'py, PyTuple>> {
    let bins = parse_bins(py, bins)?;
    let pulse = parse_envelope(py, pulse, "pulse")?;
    let response = parse_envelope(py, response, "response")?;
    check_samples(py, &samples, bins.count())?;
    let setup = RangeSetup {
        pulse_sigma: gaussian_sigma(py, &pulse, &response)?,
        bins,
        noise_sigma: check_sigma(py, noise_sigma)?,
        depth_range,
        reflectance_range,
        hidden: None,
    };
    setup.matcher().map_err(|e| solve_err(py, e))?;
    let est = threaded_interruptible(py, move || estimate_range(&samples, &setup))?
        .map_err(|e| solve_err(py, e))?;
    // The report of `tprf solve range MEASUREMENT` (no truth: a measurement, no world).
    let report = RangeReport::new(
        RangeEstimators {
            cfd: DepthOutcome::from(&est.cfd),
            gaussian_fit: DepthOutcome::from(&est.gaussian),
            matching: DepthOutcome::from(&est.matching),
        },
        None,
        est.report.as_ref(),
    );
    let fitted = est.report.as_ref().map(|r| r.fitted.clone());
    report_and_fit(py, &SolveReport::Range(report), fitted)
}

/// Exact layer peeling of a lossless stack's exact train (see `tprf.solve.layers_exact`).
#[pyfunction]
#[pyo3(signature = (world, interfaces=None, horizon=None))]
pub fn solve_layers_exact<'py>(
    py: Python<'py>,
    world: &World,
    interfaces: Option<usize>,
    horizon: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let w = world.inner.clone();
    let last = w
        .interfaces()
        .last()
        .map(|i| i.position.clone())
        .ok_or_else(|| error::<SolveError>(py, "the world has no interfaces", Some("world")))?;
    if w.observers().is_empty() {
        return Err(error::<SolveError>(
            py,
            "the world has no observer",
            Some("world"),
        ));
    }
    // The command line's horizon: the layered worlds' first return comes at 3/4 + 2·p0 and
    // every interface up to `last` has returned by 3/4 + 2·last, plus 2 of slack.
    let two = Exact::from_integer(2.into());
    let horizon = match opt_exact(horizon, "horizon")? {
        Some(h) => h,
        None => Exact::new(3.into(), 4.into()) + last * two.clone() + two,
    };
    let h = horizon.clone();
    let out = threaded_interruptible(py, move || -> Result<_, String> {
        let r = line_render::<Exact>(&w, &Budget::new().with_horizon(h.clone()))
            .map_err(|e| e.to_string())?;
        let train = r.tprfs[0].terms.train();
        let (p, rs) = recover_exact(&train, &h, interfaces).map_err(|e| e.to_string())?;
        let recovered = layered_world(&p, &rs).map_err(|e| e.to_string())?;
        Ok((p, rs, recovered.interfaces == w.spec().interfaces))
    })?;
    let (p, rs, equal) = out.map_err(|e| error::<SolveError>(py, e, None))?;
    // The report of `tprf solve layers --simulate WORLD --exact`.
    let report = ExactLayersReport::new(
        Stack {
            positions: p.iter().map(tprf::format_exact).collect(),
            reflectances: rs.iter().map(tprf::format_exact).collect(),
        },
        Stack::partials(&world.inner),
        equal,
    );
    // (the report, the horizon it peeled up to)
    let d = to_py(py, &SolveReport::ExactLayers(report))?;
    PyTuple::new(py, [d, fraction(py, &horizon)?])
}

/// Hidden interfaces from a noisy measurement (see `tprf.solve.layers`).
#[pyfunction]
#[pyo3(signature = (samples, bins, pulse, noise_sigma, interfaces, response="dirac", ambient=None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_layers<'py>(
    py: Python<'py>,
    samples: Vec<f64>,
    bins: &Bound<'py, PyAny>,
    pulse: &str,
    noise_sigma: f64,
    interfaces: usize,
    response: &str,
    ambient: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyTuple>> {
    let bins = parse_bins(py, bins)?;
    let pulse = parse_envelope(py, pulse, "pulse")?;
    let response = parse_envelope(py, response, "response")?;
    let ambient = opt_exact(ambient, "ambient")?;
    check_samples(py, &samples, bins.count())?;
    let sigma_pulse = gaussian_sigma(py, &pulse, &response)?;
    let sigma = check_sigma(py, noise_sigma)?;
    let sensor: Sensor = make_sensor(py, &pulse, &response, bins.into(), ambient.as_ref(), &[])?;
    let est = threaded_interruptible(py, move || {
        recover_noisy(&samples, &sensor, sigma_pulse, sigma, interfaces)
    })?
    .map_err(|e| solve_err(py, e))?;
    // The report of `tprf solve layers MEASUREMENT` (no truth).
    let report = LayersReport::new(&est, None);
    report_and_fit(
        py,
        &SolveReport::Layers(report),
        Some(est.report.fitted.clone()),
    )
}

/// Subsurface scattering: (μa, μb) of a 1D rod (see `tprf.solve.sss`).
#[pyfunction]
#[pyo3(signature = (samples, bins, pulse, noise_sigma, response="dirac", ambient=None, energy=1.0, delay=MICRO_DELAY, mu_a=(0.0, 1.5), mu_b=(0.2, 5.0), steps=11))]
#[allow(clippy::too_many_arguments)]
pub fn solve_sss<'py>(
    py: Python<'py>,
    samples: Vec<f64>,
    bins: &Bound<'py, PyAny>,
    pulse: &str,
    noise_sigma: f64,
    response: &str,
    ambient: Option<&Bound<'py, PyAny>>,
    energy: f64,
    delay: f64,
    mu_a: (f64, f64),
    mu_b: (f64, f64),
    steps: usize,
) -> PyResult<Bound<'py, PyTuple>> {
    let bins = parse_bins(py, bins)?;
    let pulse = parse_envelope(py, pulse, "pulse")?;
    let response = parse_envelope(py, response, "response")?;
    let ambient = opt_exact(ambient, "ambient")?;
    check_samples(py, &samples, bins.count())?;
    let setup = SssSetup {
        sensor: make_sensor(py, &pulse, &response, bins.into(), ambient.as_ref(), &[])?,
        energy,
        delay,
        noise_sigma: check_sigma(py, noise_sigma)?,
        mu_a: (mu_a.0, mu_a.1, steps),
        mu_b: (mu_b.0, mu_b.1, steps),
    };
    let matcher = setup.matcher().map_err(|e| solve_err(py, e))?;
    let r = threaded_interruptible(py, move || matcher.solve(&samples))?
        .map_err(|e| solve_err(py, e))?;
    // The report of `tprf solve sss MEASUREMENT` (no truth).
    let report = SssReport::new(None, &r);
    report_and_fit(py, &SolveReport::Sss(report), Some(r.fitted.clone()))
}
