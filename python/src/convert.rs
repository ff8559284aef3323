//! Conversions between Python objects and tprf's types, the exception types, and running long
//! calls with the GIL released and Ctrl-C honoured.

use num_bigint::BigInt;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use pyo3::PyTypeInfo;
use serde_json::Value as Json;
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;
use tprf::transport::Interrupt;
use tprf::{parse_exact, Exact};

create_exception!(
    _tprf,
    TprfError,
    PyValueError,
    "Bad input to tprf. `field` names the offending field (a JSON path such as \
     `interfaces[0].from_left`, or an argument name), or is None when the error is not about \
     one field; the message names the value and says why it is wrong."
);
create_exception!(
    _tprf,
    WorldError,
    TprfError,
    "An invalid world: the same validation and messages as the command line."
);
create_exception!(
    _tprf,
    BudgetError,
    TprfError,
    "An invalid budget (horizon, bounce limit, energy threshold, …)."
);
create_exception!(
    _tprf,
    SensorError,
    TprfError,
    "An invalid sensor: pulse, response, bins, ambient light or noise."
);
create_exception!(
    _tprf,
    SolveError,
    TprfError,
    "An inverse problem that cannot be solved as asked."
);
create_exception!(
    _tprf,
    ExportError,
    TprfError,
    "A world that cannot be exported as asked (for mitransient)."
);

/// A `TprfError` subclass carrying `field`.
pub fn error<E: PyTypeInfo>(
    py: Python<'_>,
    message: impl Into<String>,
    field: Option<&str>,
) -> PyErr {
    let err = PyErr::new::<E, _>(message.into());
    let value = err.value(py);
    // Setting an attribute on a fresh exception instance cannot fail in practice; if it did,
    // the error would still carry its message.
    let _ = value.setattr("field", field);
    err
}

/// The field of a world error: its JSON path (without the file name, line and column).
pub fn world_error_field(e: &tprf::line::WorldError) -> Option<String> {
    use tprf::line::WorldError as W;
    match e {
        W::NoInterfaces => Some("interfaces".into()),
        W::MediaCount { .. } => Some("media".into()),
        W::NotIncreasing { field, .. }
        | W::Negative { field, .. }
        | W::CoefficientSum { field, .. }
        | W::AboveOne { field, .. }
        | W::NonPositiveIndex { field, .. }
        | W::OutsideWorld { field, .. }
        | W::Coincident { field, .. }
        | W::InsideAbsorbingMedium { field, .. } => Some(field.clone()),
        W::Parse { path, .. } => {
            // "FILE: PATH (line L column C)", "PATH (line …)", "line L column C" or "FILE".
            let p = match path.rfind(" (line ") {
                Some(i) => &path[..i],
                None if path.starts_with("line ") => return None,
                None => path.as_str(),
            };
            let p = match p.rfind(": ") {
                Some(i) => &p[i + 2..],
                None => p,
            };
            (p != "." && !p.is_empty() && !p.starts_with("line ")).then(|| p.to_string())
        }
        // A world file's error (the file's name first): the field of the error inside.
        W::InFile { error, .. } => world_error_field(error),
        #[allow(unreachable_patterns)]
        _ => None,
    }
}

/// A world error as a Python `WorldError`.
pub fn world_err(py: Python<'_>, e: &tprf::line::WorldError) -> PyErr {
    error::<WorldError>(py, e.to_string(), world_error_field(e).as_deref())
}

static FRACTION: PyOnceLock<Py<PyAny>> = PyOnceLock::new();

fn fraction_type(py: Python<'_>) -> PyResult<&Bound<'_, PyAny>> {
    FRACTION
        .get_or_try_init(py, || {
            Ok::<_, PyErr>(py.import("fractions")?.getattr("Fraction")?.unbind())
        })
        .map(|t| t.bind(py))
}

/// An exact rational as a `fractions.Fraction`.
pub fn fraction<'py>(py: Python<'py>, x: &Exact) -> PyResult<Bound<'py, PyAny>> {
    fraction_type(py)?.call1((x.numer().clone(), x.denom().clone()))
}

/// An optional exact rational as a `Fraction` or None.
pub fn opt_fraction<'py>(py: Python<'py>, x: Option<&Exact>) -> PyResult<Bound<'py, PyAny>> {
    match x {
        Some(x) => fraction(py, x),
        None => Ok(py.None().into_bound(py)),
    }
}

/// A list of `Fraction`s.
pub fn fractions<'py>(py: Python<'py>, xs: &[Exact]) -> PyResult<Bound<'py, PyList>> {
    let ty = fraction_type(py)?;
    let items = xs
        .iter()
        .map(|x| ty.call1((x.numer().clone(), x.denom().clone())))
        .collect::<PyResult<Vec<_>>>()?;
    PyList::new(py, items)
}

/// The exact text of a number given from Python: an int, a `Fraction`, a `Decimal`, a float
/// (read as the shortest decimal that round-trips, as JSON numbers are: 0.1 is 1/10), a string
/// (`"41/2"`, `"0.5"`, `"1e-9"`) or anything with `__index__`.
pub fn exact_text(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<String> {
    let py = obj.py();
    let bad = |why: &str| {
        error::<TprfError>(
            py,
            format!("{field}: {} is not a number: {why}", repr(obj)),
            Some(field),
        )
    };
    if obj.is_instance_of::<PyBool>() {
        return Err(bad(
            "give an int, a Fraction, a float or a string such as \"1/2\"",
        ));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(s.to_str()?.trim().to_string());
    }
    if obj.is_instance_of::<PyInt>() {
        let i: BigInt = obj.extract()?;
        return Ok(i.to_string());
    }
    if let Ok(x) = obj.cast::<PyFloat>() {
        let v = x.value();
        if !v.is_finite() {
            return Err(bad("it is not finite"));
        }
        return Ok(obj.repr()?.to_str()?.to_string());
    }
    if is_instance(obj, "fractions", "Fraction")? {
        let n: BigInt = obj.getattr("numerator")?.extract()?;
        let d: BigInt = obj.getattr("denominator")?.extract()?;
        return Ok(format!("{n}/{d}"));
    }
    if is_instance(obj, "decimal", "Decimal")? {
        if !obj.call_method0("is_finite")?.extract::<bool>()? {
            return Err(bad("it is not finite"));
        }
        return Ok(obj.str()?.to_str()?.to_lowercase());
    }
    if obj.hasattr("__index__")? {
        let i: BigInt = obj.call_method0("__index__")?.extract()?;
        return Ok(i.to_string());
    }
    if obj.hasattr("__float__")? {
        let v: f64 = obj.call_method0("__float__")?.extract()?;
        if !v.is_finite() {
            return Err(bad("it is not finite"));
        }
        return Ok(PyFloat::new(py, v).repr()?.to_str()?.to_string());
    }
    Err(bad(
        "give an int, a Fraction, a float or a string such as \"1/2\"",
    ))
}

/// An exact rational from a Python number ([`exact_text`]).
pub fn exact(obj: &Bound<'_, PyAny>, field: &str) -> PyResult<Exact> {
    let text = exact_text(obj, field)?;
    parse_exact(&text)
        .map_err(|e| error::<TprfError>(obj.py(), format!("{field}: {e}"), Some(field)))
}

/// An optional exact rational (None stays None).
pub fn opt_exact(obj: Option<&Bound<'_, PyAny>>, field: &str) -> PyResult<Option<Exact>> {
    match obj {
        Some(o) if !o.is_none() => exact(o, field).map(Some),
        _ => Ok(None),
    }
}

fn is_instance(obj: &Bound<'_, PyAny>, module: &str, name: &str) -> PyResult<bool> {
    let py = obj.py();
    match py.import(module) {
        Ok(m) => obj.is_instance(&m.getattr(name)?),
        Err(_) => Ok(false),
    }
}

/// `repr(obj)`, or a placeholder when even that fails.
pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    obj.repr()
        .map(|r| r.to_string())
        .unwrap_or_else(|_| "<object>".to_string())
}

/// A Python object (dict, list, str, int, float, bool, None, Fraction, Decimal) as JSON, for
/// the world format. Numbers follow the world format's rules: ints stay integers, floats
/// become the shortest decimal that round-trips (read exactly, as JSON numbers are),
/// `Fraction`s `"p/q"` strings.
pub fn to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Json> {
    let py = obj.py();
    let here = if path.is_empty() { "." } else { path };
    if obj.is_none() {
        return Ok(Json::Null);
    }
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Json::Bool(b.is_true()));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Json::String(s.to_str()?.to_string()));
    }
    if obj.is_instance_of::<PyInt>() {
        let i: BigInt = obj.extract()?;
        return Ok(match i64::try_from(&i) {
            Ok(v) => Json::from(v),
            Err(_) => Json::String(i.to_string()),
        });
    }
    if let Ok(x) = obj.cast::<PyFloat>() {
        return match serde_json::Number::from_f64(x.value()) {
            Some(n) => Ok(Json::Number(n)),
            None => Err(error::<WorldError>(
                py,
                format!(
                    "{here}: {} is not finite; world numbers must be finite",
                    x.value()
                ),
                Some(here),
            )),
        };
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key = k.cast::<PyString>().map_err(|_| {
                error::<WorldError>(
                    py,
                    format!("{here}: the key {} is not a string", repr(&k)),
                    Some(here),
                )
            })?;
            let key = key.to_str()?.to_string();
            let sub = if path.is_empty() {
                key.clone()
            } else {
                format!("{path}.{key}")
            };
            m.insert(key, to_json(&v, &sub)?);
        }
        return Ok(Json::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut v = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            v.push(to_json(&item?, &format!("{path}[{i}]"))?);
        }
        return Ok(Json::Array(v));
    }
    if is_instance(obj, "fractions", "Fraction")? || is_instance(obj, "decimal", "Decimal")? {
        return Ok(Json::String(exact_text(obj, here)?));
    }
    Err(error::<WorldError>(
        py,
        format!(
            "{here}: {} ({}) cannot be read as JSON; use dicts, lists, strings, numbers, bools and None",
            repr(obj),
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ),
        Some(here),
    ))
}

/// JSON as Python objects (through `json.loads`, so dicts, lists, str, int, float, bool, None).
pub fn from_json<'py>(py: Python<'py>, v: &Json) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(v)
        .map_err(|e| PyRuntimeError::new_err(format!("serialising a report: {e}")))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Serialises any report to Python objects.
pub fn to_py<'py, T: serde::Serialize>(py: Python<'py>, v: &T) -> PyResult<Bound<'py, PyAny>> {
    let json = serde_json::to_value(v)
        .map_err(|e| PyRuntimeError::new_err(format!("serialising a report: {e}")))?;
    from_json(py, &json)
}

/// Runs `f` with the GIL released; `f` gets an [`Interrupt`] that polls Python's signal
/// handlers (Ctrl-C), for budgets. If a handler raised (KeyboardInterrupt), that exception is
/// returned instead of `f`'s result.
pub fn detached_interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send,
    F: FnOnce(Interrupt) -> T + Send,
{
    let pending: Arc<Mutex<Option<PyErr>>> = Arc::new(Mutex::new(None));
    let slot = pending.clone();
    let interrupt = Interrupt::new(move || {
        Python::attach(|py| match py.check_signals() {
            Ok(()) => false,
            Err(e) => {
                if let Ok(mut s) = slot.lock() {
                    *s = Some(e);
                }
                true
            }
        })
    });
    let out = py.detach(move || f(interrupt));
    let raised = pending.lock().ok().and_then(|mut s| s.take());
    match raised {
        Some(e) => Err(e),
        None => Ok(out),
    }
}

/// Runs `f` on a worker thread with the GIL released, checking for Ctrl-C every 50 ms. On an
/// interrupt the exception is raised at once; the worker (which has no way to be stopped
/// early) finishes in the background and its result is dropped.
pub fn threaded_interruptible<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    let (tx, rx) = mpsc::channel();
    std::thread::Builder::new()
        .name("tprf-worker".into())
        .spawn(move || {
            let _ = tx.send(f());
        })
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start a worker thread: {e}")))?;
    let mut rx = rx;
    loop {
        // The receiver is not Sync: move it into the detached closure and back out.
        let (back, got) = py.detach(move || {
            let got = rx.recv_timeout(Duration::from_millis(50));
            (rx, got)
        });
        rx = back;
        match got {
            Ok(v) => return Ok(v),
            Err(mpsc::RecvTimeoutError::Timeout) => py.check_signals()?,
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "the tprf worker thread ended without a result (a bug: please report it)",
                ))
            }
        }
    }
}
