//! `tprf._tprf`: the native part of the `tprf` Python package (PyO3).
//!
//! The public Python API lives in `python/tprf/` (`tprf.render`, `tprf.measure`, …); it calls
//! these functions and wraps their plain results (dicts, lists, NumPy arrays, `Fraction`s)
//! into dataclasses. Every function here releases the GIL while it computes, and long ones
//! honour Ctrl-C (`convert::detached_interruptible`, `convert::threaded_interruptible`).

mod convert;
mod export;
mod measure;
// A scene error names the field, the value and the segments involved (a few strings wide, as
// in the library's `plane::scene`); it is made once per validation, never in a hot loop.
#[allow(clippy::result_large_err)]
mod plane;
mod render;
mod solve;
mod world;

use pyo3::prelude::*;

/// The native core of tprf (exact transient light transport). Use the `tprf` package.
#[pymodule]
fn _tprf(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("TprfError", py.get_type::<convert::TprfError>())?;
    m.add("WorldError", py.get_type::<convert::WorldError>())?;
    m.add("BudgetError", py.get_type::<convert::BudgetError>())?;
    m.add("SensorError", py.get_type::<convert::SensorError>())?;
    m.add("SolveError", py.get_type::<convert::SolveError>())?;
    m.add("ExportError", py.get_type::<convert::ExportError>())?;
    // Exceptions raised from Python (not through `convert::error`) still answer `.field`.
    py.get_type::<convert::TprfError>()
        .setattr("field", py.None())?;
    m.add_class::<world::World>()?;
    m.add_class::<measure::Measurement>()?;
    m.add_class::<plane::Scene>()?;
    m.add_function(wrap_pyfunction!(render::render, m)?)?;
    m.add_function(wrap_pyfunction!(render::steady_state, m)?)?;
    m.add_function(wrap_pyfunction!(render::parse_number, m)?)?;
    m.add_function(wrap_pyfunction!(measure::measure, m)?)?;
    m.add_function(wrap_pyfunction!(plane::render_scene, m)?)?;
    m.add_function(wrap_pyfunction!(plane::render_scene_report, m)?)?;
    m.add_function(wrap_pyfunction!(plane::measure_scene, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_range, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_layers_exact, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_layers, m)?)?;
    m.add_function(wrap_pyfunction!(solve::solve_sss, m)?)?;
    m.add_function(wrap_pyfunction!(export::mitsuba_export, m)?)?;
    m.add_function(wrap_pyfunction!(export::chi2_sf, m)?)?;
    m.add_function(wrap_pyfunction!(export::binomial_tails, m)?)?;
    Ok(())
}
