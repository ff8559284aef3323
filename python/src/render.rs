//! `render` and `steady_state`: the engine's results as plain Python objects.

use crate::convert::{
    detached_interruptible, error, exact, fraction, fractions, opt_exact, opt_fraction, to_py,
    BudgetError,
};
use crate::world::World;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use tprf::line::{render as line_render, steady_state as line_steady};
use tprf::response::ContinuousReport;
use tprf::transport::{EnergyLedger, Render};
use tprf::{Budget, Exact, Scalar};

/// The budget options shared by `render` and `measure` (the command line's defaults).
pub struct BudgetArgs<'a, 'py> {
    pub horizon: Option<&'a Bound<'py, PyAny>>,
    pub bounces: Option<u32>,
    pub energy_threshold: Option<&'a Bound<'py, PyAny>>,
    pub max_events: u64,
    pub max_terms: Option<usize>,
}

impl BudgetArgs<'_, '_> {
    pub fn budget(&self, py: Python<'_>) -> PyResult<Budget> {
        let rewrap = |e: PyErr, field: &str| -> PyErr {
            error::<BudgetError>(py, e.value(py).to_string(), Some(field))
        };
        let mut b = Budget::new().with_max_events(self.max_events);
        b.max_bounces = self.bounces;
        b.horizon = opt_exact(self.horizon, "horizon").map_err(|e| rewrap(e, "horizon"))?;
        b.energy_threshold = opt_exact(self.energy_threshold, "energy_threshold")
            .map_err(|e| rewrap(e, "energy_threshold"))?;
        b.max_terms = self.max_terms;
        for (field, v) in [
            ("horizon", &b.horizon),
            ("energy_threshold", &b.energy_threshold),
        ] {
            if let Some(v) = v {
                if *v < Exact::from_integer(0.into()) {
                    return Err(error::<BudgetError>(
                        py,
                        format!(
                            "{field}: {} is negative; it must be ≥ 0",
                            tprf::format_exact(v)
                        ),
                        Some(field),
                    ));
                }
            }
        }
        Ok(b)
    }
}

/// Numbers of one weight type as Python objects: `Fraction`s or a float64 array.
pub trait PyScalar: Scalar {
    fn to_object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
    fn to_array<'py>(py: Python<'py>, xs: &[Self]) -> PyResult<Bound<'py, PyAny>>;
}

impl PyScalar for Exact {
    fn to_object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        fraction(py, self)
    }
    fn to_array<'py>(py: Python<'py>, xs: &[Self]) -> PyResult<Bound<'py, PyAny>> {
        Ok(fractions(py, xs)?.into_any())
    }
}

impl PyScalar for f64 {
    fn to_object<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        Ok(pyo3::types::PyFloat::new(py, *self).into_any())
    }
    fn to_array<'py>(py: Python<'py>, xs: &[Self]) -> PyResult<Bound<'py, PyAny>> {
        Ok(PyArray1::from_slice(py, xs).into_any())
    }
}

/// The ledger as a dict: totals, and the accounts by element (`"interfaces[0]"`, `"media[1]"`).
pub fn ledger_dict<'py, W: PyScalar>(
    py: Python<'py>,
    l: &EnergyLedger<W>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("emitted", l.emitted.to_object(py)?)?;
    d.set_item("absorbed", l.absorbed().to_object(py)?)?;
    d.set_item("escaped", l.escaped().to_object(py)?)?;
    d.set_item("in_flight", l.in_flight.to_object(py)?)?;
    d.set_item("imbalance", l.imbalance().to_object(py)?)?;
    for (key, accounts) in [("absorbed_by", &l.absorbed), ("escaped_by", &l.escaped)] {
        let by = PyDict::new(py);
        for a in accounts {
            by.set_item(a.element.to_string(), a.energy.to_object(py)?)?;
        }
        d.set_item(key, by)?;
    }
    Ok(d)
}

fn render_dict<'py, W: PyScalar>(
    py: Python<'py>,
    r: &Render<Exact, W>,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("mode", r.mode)?;
    d.set_item("dimension", r.dimension)?;
    d.set_item("time_quantum", opt_fraction(py, r.time_quantum.as_ref())?)?;
    let stop = PyDict::new(py);
    stop.set_item("reason", to_py(py, &r.stop.reason)?)?;
    stop.set_item("events", r.stop.events)?;
    stop.set_item("peak_live_wavefronts", r.stop.peak_live_wavefronts)?;
    stop.set_item(
        "complete_until",
        opt_fraction(py, r.stop.complete_until.as_ref())?,
    )?;
    d.set_item("stop", stop)?;
    d.set_item("ledger", ledger_dict(py, &r.ledger)?)?;
    let observers = PyList::empty(py);
    for t in &r.tprfs {
        let o = PyDict::new(py);
        o.set_item("name", &t.observer)?;
        o.set_item("pixel", t.pixel)?;
        let terms = t.terms.terms();
        let bounces: Vec<u32> = terms.iter().map(|x| x.bounces).collect();
        let weights: Vec<W> = terms.iter().map(|x| x.weight.clone()).collect();
        if W::EXACT {
            let times: Vec<Exact> = terms.iter().map(|x| x.time.clone()).collect();
            o.set_item("times", fractions(py, &times)?)?;
        } else {
            let times: Vec<f64> = terms
                .iter()
                .map(|x| tprf::scalar::exact_to_f64(&x.time))
                .collect();
            o.set_item("times", PyArray1::from_vec(py, times))?;
        }
        o.set_item("weights", W::to_array(py, &weights)?)?;
        o.set_item("bounces", PyArray1::from_vec(py, bounces))?;
        let continuous = t
            .continuous
            .iter()
            .map(ContinuousReport::of)
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
        o.set_item("continuous", to_py(py, &continuous)?)?;
        observers.append(o)?;
    }
    d.set_item("observers", observers)?;
    Ok(d)
}

/// Renders every observer's TPRF (see `tprf.render`).
#[pyfunction]
#[pyo3(signature = (world, horizon=None, bounces=Some(64), energy_threshold=None, max_events=10_000_000, max_terms=None, exact=false))]
#[allow(clippy::too_many_arguments)]
pub fn render<'py>(
    py: Python<'py>,
    world: &World,
    horizon: Option<&Bound<'py, PyAny>>,
    bounces: Option<u32>,
    energy_threshold: Option<&Bound<'py, PyAny>>,
    max_events: u64,
    max_terms: Option<usize>,
    exact: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let budget = BudgetArgs {
        horizon,
        bounces,
        energy_threshold,
        max_events,
        max_terms,
    }
    .budget(py)?;
    let w = world.inner.clone();
    if exact {
        let r = detached_interruptible(py, move |i| {
            line_render::<Exact>(&w, &budget.with_interrupt(i))
        })?
        .map_err(|e| error::<BudgetError>(py, e.to_string(), None))?;
        render_dict(py, &r)
    } else {
        let r = detached_interruptible(py, move |i| {
            line_render::<f64>(&w, &budget.with_interrupt(i))
        })?
        .map_err(|e| error::<BudgetError>(py, e.to_string(), None))?;
        render_dict(py, &r)
    }
}

/// The exact steady state (see `tprf.steady_state`).
#[pyfunction]
pub fn steady_state<'py>(py: Python<'py>, world: &World) -> PyResult<Bound<'py, PyDict>> {
    let w = world.inner.clone();
    let s = py
        .detach(move || line_steady(&w))
        .map_err(|e| error::<crate::convert::WorldError>(py, e.to_string(), None))?;
    let d = PyDict::new(py);
    let obs = PyDict::new(py);
    for (name, total) in &s.observers {
        obs.set_item(name, fraction(py, total)?)?;
    }
    d.set_item("observers", obs)?;
    d.set_item("ledger", ledger_dict(py, &s.ledger)?)?;
    Ok(d)
}

/// Checks a budget number the way `render` reads it (used by the tests of the conversions).
#[pyfunction]
pub fn parse_number<'py>(
    py: Python<'py>,
    value: &Bound<'py, PyAny>,
) -> PyResult<Bound<'py, PyAny>> {
    fraction(py, &exact(value, "value")?)
}
