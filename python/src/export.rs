//! `tprf.mitsuba`'s native part: the export of `tprf::export::mitsuba`, and the statistics
//! (χ² and binomial tails) that `tprf.mitsuba.compare` uses.

use crate::convert::{error, fraction, fractions, from_json, ExportError, TprfError};
use crate::measure::parse_bins;
use crate::world::World;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use statrs::distribution::{Binomial, ChiSquared, ContinuousCDF, DiscreteCDF};
use std::path::Path;
use tprf::export::mitsuba::{ExportError as LibExportError, MitsubaOptions, MitsubaScene};

/// Refuses to replace anything but a regular file (a device, FIFO, symlink or directory).
pub fn check_destination(path: &Path) -> Result<(), String> {
    match std::fs::symlink_metadata(path) {
        Ok(m) if !m.file_type().is_file() => Err(format!(
            "{}: exists and is not a regular file (a directory, symlink, device or FIFO); refusing to replace it",
            path.display()
        )),
        _ => Ok(()),
    }
}

fn export_field(e: &LibExportError) -> Option<String> {
    match e {
        LibExportError::Unsupported { field, .. } => Some(field.clone()),
        LibExportError::EdgeImpulse { .. } => Some("bins".into()),
        _ => None,
    }
}

/// Exports a world for mitransient (see `tprf.mitsuba.scene`): the scene as a JSON tree and as
/// XML, the exact histogram, the sample weight and the notes.
#[pyfunction]
#[pyo3(signature = (world, bins, spp=1024, observer=None, pixels=8, max_depth=None, max_events=10_000_000))]
#[allow(clippy::too_many_arguments)]
pub fn mitsuba_export<'py>(
    py: Python<'py>,
    world: &World,
    bins: &Bound<'py, PyAny>,
    spp: u32,
    observer: Option<String>,
    pixels: u32,
    max_depth: Option<u32>,
    max_events: u64,
) -> PyResult<Bound<'py, PyDict>> {
    let bins = parse_bins(py, bins)?;
    let options = MitsubaOptions {
        observer,
        spp,
        pixels,
        max_depth,
        max_events,
    };
    let w = world.inner.clone();
    let s =
        crate::convert::detached_interruptible(py, move |_| MitsubaScene::new(&w, bins, &options))?
            .map_err(|e| error::<ExportError>(py, e.to_string(), export_field(&e).as_deref()))?;
    let d = PyDict::new(py);
    d.set_item("scene", from_json(py, &s.to_json())?)?;
    d.set_item("xml", s.to_xml())?;
    d.set_item("notes", s.notes())?;
    d.set_item("expected", PyArray1::from_vec(py, s.expected_f64()))?;
    d.set_item("expected_exact", fractions(py, &s.expected)?)?;
    d.set_item("sample_weight", fraction(py, &s.sample_weight)?)?;
    d.set_item("max_depth", s.max_depth)?;
    d.set_item("pixels", s.pixels)?;
    d.set_item("spp", s.spp)?;
    d.set_item("observer", &s.observer)?;
    d.set_item("world", &s.world)?;
    d.set_item("impulses", s.impulses)?;
    d.set_item("mapping", s.mapping.clone())?;
    d.set_item(
        "bins",
        (
            fraction(py, s.bins.start())?,
            fraction(py, s.bins.width())?,
            s.bins.count(),
        ),
    )?;
    Ok(d)
}

/// P(X ≥ x) for X ~ χ²(dof).
#[pyfunction]
pub fn chi2_sf(py: Python<'_>, x: f64, dof: f64) -> PyResult<f64> {
    let d = ChiSquared::new(dof)
        .map_err(|e| error::<TprfError>(py, format!("dof = {dof}: {e}"), Some("dof")))?;
    Ok(if x <= 0.0 { 1.0 } else { d.sf(x) })
}

/// (P(X ≤ k), P(X ≥ k)) for X ~ Binomial(n, p).
#[pyfunction]
pub fn binomial_tails(py: Python<'_>, k: u64, n: u64, p: f64) -> PyResult<(f64, f64)> {
    let b = Binomial::new(p, n)
        .map_err(|e| error::<TprfError>(py, format!("p = {p}, n = {n}: {e}"), Some("p")))?;
    let below = b.cdf(k);
    let above = if k == 0 { 1.0 } else { b.sf(k - 1) };
    Ok((below, above))
}
