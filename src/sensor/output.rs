//! Writing measurements: JSON, CSV and NumPy `.npy`, to a `Write` or atomically to a path.
//!
//! Path writers follow the output policy of [`crate::io::output`]: a temporary file in the
//! destination's folder renamed into place, so a failure never leaves a half-written file
//! behind; a device or FIFO is written through, never replaced.
//!
//! * JSON: the whole [`Measurement`] (serde), exact values as `"p/q"` strings.
//! * CSV: a header and one row per sample: `index,start,end,expected,noisy`, plus
//!   `expected_exact` when the exact values exist. Times are optical path length.
//! * NPY: a little-endian `f64` array of shape `(samples, 4)`, columns
//!   `start, end, expected, noisy`.

use super::{invalid, Measurement, Result, SensorError};
use crate::scalar::format_exact;
use std::io::{BufWriter, Write};
use std::path::Path;
use std::str::FromStr;

/// An output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum OutputFormat {
    /// JSON.
    Json,
    /// Comma-separated values.
    Csv,
    /// NumPy `.npy`.
    Npy,
}

impl OutputFormat {
    /// The usual file extension.
    pub fn extension(self) -> &'static str {
        match self {
            OutputFormat::Json => "json",
            OutputFormat::Csv => "csv",
            OutputFormat::Npy => "npy",
        }
    }
}

impl FromStr for OutputFormat {
    type Err = SensorError;
    /// Parses `json`, `csv` or `npy`.
    fn from_str(s: &str) -> Result<Self> {
        match s.trim().to_ascii_lowercase().as_str() {
            "json" => Ok(OutputFormat::Json),
            "csv" => Ok(OutputFormat::Csv),
            "npy" => Ok(OutputFormat::Npy),
            _ => Err(SensorError::Parse {
                what: "format",
                text: s.to_string(),
                why: "expected `json`, `csv` or `npy`".into(),
            }),
        }
    }
}

/// Checks that a (possibly hand-edited, deserialised) measurement has one expected, noisy
/// and exact value per window, so the row writers cannot index out of range.
fn check_lengths(m: &Measurement) -> Result<()> {
    let n = m.sampling.len();
    let exact = m.expected_exact.as_ref().map_or(n, Vec::len);
    if m.expected.len() != n || m.noisy.len() != n || exact != n {
        return Err(invalid(
            "measurement",
            format!(
                "{n} windows, {} expected, {} noisy, {exact} exact values",
                m.expected.len(),
                m.noisy.len()
            ),
            "there must be exactly one value of each kind per window",
        ));
    }
    Ok(())
}

/// Writes `m` as JSON to `writer`.
pub fn write_json_to<W: Write>(m: &Measurement, writer: W) -> Result<()> {
    serde_json::to_writer_pretty(writer, m)?;
    Ok(())
}

/// Writes `m` as CSV to `writer`.
///
/// # Example
/// ```
/// use tprf::sensor::{output, Envelope, Sensor};
/// use tprf::{parse_exact as q, ImpulseTrain};
/// let train = ImpulseTrain::from_pairs([(q("0")?, q("1")?)]);
/// let m = Sensor::new(Envelope::Dirac, Envelope::Dirac, "0,1,2".parse::<tprf::sensor::Bins>()?.into())?
///     .measure(&train, 0)?;
/// let mut out = Vec::new();
/// output::write_csv_to(&m, &mut out)?;
/// let text = String::from_utf8(out)?;
/// assert_eq!(text, "index,start,end,expected,noisy,expected_exact\n0,0,1,1,1,1\n1,1,2,0,0,0\n");
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn write_csv_to<W: Write>(m: &Measurement, writer: W) -> Result<()> {
    let io = |source| SensorError::Io {
        path: "<writer>".into(),
        source,
    };
    check_lengths(m)?;
    let mut w = BufWriter::new(writer);
    let exact = m.expected_exact.as_ref();
    write!(w, "index,start,end,expected,noisy").map_err(io)?;
    if exact.is_some() {
        write!(w, ",expected_exact").map_err(io)?;
    }
    writeln!(w).map_err(io)?;
    for (i, (a, b)) in m.sampling.windows_f64().into_iter().enumerate() {
        write!(w, "{i},{a},{b},{},{}", m.expected[i], m.noisy[i]).map_err(io)?;
        if let Some(exact) = exact {
            write!(w, ",{}", format_exact(&exact[i])).map_err(io)?;
        }
        writeln!(w).map_err(io)?;
    }
    w.flush().map_err(io)
}

/// Writes `m` as a `(samples, 4)` `f64` `.npy` array (start, end, expected, noisy).
pub fn write_npy_to<W: Write>(m: &Measurement, writer: W) -> Result<()> {
    use ndarray_npy::WriteNpyExt;
    check_lengths(m)?;
    let windows = m.sampling.windows_f64();
    let mut a = ndarray::Array2::<f64>::zeros((m.len(), 4));
    for (i, (s, e)) in windows.into_iter().enumerate() {
        a[[i, 0]] = s;
        a[[i, 1]] = e;
        a[[i, 2]] = m.expected[i];
        a[[i, 3]] = m.noisy[i];
    }
    a.write_npy(writer)
        .map_err(|e| SensorError::Npy(e.to_string()))
}

/// Writes to `path` under the output policy of [`crate::io::output`]: the file is formed in
/// memory, then written atomically (or through, for a device or FIFO).
fn atomic(path: &Path, write: impl FnOnce(&mut Vec<u8>) -> Result<()>) -> Result<()> {
    let mut bytes = Vec::new();
    write(&mut bytes)?;
    crate::io::output::write(path, &bytes).map_err(SensorError::from)
}

/// Writes `m` as JSON to `path` (atomically).
pub fn write_json(m: &Measurement, path: impl AsRef<Path>) -> Result<()> {
    atomic(path.as_ref(), |w| write_json_to(m, w))
}

/// Writes `m` as CSV to `path` (atomically).
pub fn write_csv(m: &Measurement, path: impl AsRef<Path>) -> Result<()> {
    atomic(path.as_ref(), |w| write_csv_to(m, w))
}

/// Writes `m` as `.npy` to `path` (atomically).
pub fn write_npy(m: &Measurement, path: impl AsRef<Path>) -> Result<()> {
    atomic(path.as_ref(), |w| write_npy_to(m, w))
}

/// Writes `m` to `path` in `format` (atomically).
pub fn write(m: &Measurement, format: OutputFormat, path: impl AsRef<Path>) -> Result<()> {
    match format {
        OutputFormat::Json => write_json(m, path),
        OutputFormat::Csv => write_csv(m, path),
        OutputFormat::Npy => write_npy(m, path),
    }
}

/// Writes `m` to `writer` in `format`.
pub fn write_to<W: Write>(m: &Measurement, format: OutputFormat, writer: W) -> Result<()> {
    match format {
        OutputFormat::Json => write_json_to(m, writer),
        OutputFormat::Csv => write_csv_to(m, writer),
        OutputFormat::Npy => write_npy_to(m, writer),
    }
}
