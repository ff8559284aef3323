//! Files: world JSON in, render and steady-state reports out (and back in).
//!
//! World files are [`WorldSpec`] in JSON. Numbers may be integers, `"p/q"` strings, decimal
//! strings or plain JSON numbers, all read exactly. Unknown fields are errors. Every error
//! names where it is (a JSON path, and the line and column for syntax errors) and what is
//! wrong.
//!
//! Reports are in [`report`]: the versioned render report [`RenderReport`]
//! (`tprf-render/2`, any dimension, any time type), the legacy 1D report [`RenderReportV1`]
//! (`tprf-render/1`, still written on request and read), and the steady-state report.

mod report;
pub mod solve;

pub use report::{
    steady_json, AccountReport, ContinuousEntry, DispersionReport, LedgerReport, LedgerReportV1,
    Number, ObserverReport, ObserverReportV1, RenderReport, RenderReportV1, ReportError,
    SteadyReport, TermReport, TermReportV1, TimeReport, WavelengthReport, RENDER_FORMAT,
    RENDER_FORMAT_V1,
};

use crate::line::world::{World, WorldError, WorldSpec};
use std::path::Path;

/// Parses and validates a world from JSON text.
///
/// # Example
/// ```
/// let world = tprf::io::parse_world(r#"{
///   "name": "one wall",
///   "interfaces": [
///     {"position": 0, "type": "virtual"},
///     {"position": "1", "type": "partial", "from_left": {"reflectance": "1/2", "transmittance": 0.25}}
///   ],
///   "emitters": [{"position": "1/2", "to_right": 1}],
///   "observers": [{"name": "o", "position": "0.25", "from_right": 1}]
/// }"#).unwrap();
/// assert_eq!(world.interfaces().len(), 2);
///
/// let err = tprf::io::parse_world(r#"{"interfaces": [], "colour": "red"}"#).unwrap_err();
/// assert!(err.to_string().contains("unknown field `colour`"));
/// ```
pub fn parse_world(text: &str) -> Result<World, WorldError> {
    let mut de = serde_json::Deserializer::from_str(text);
    let spec: WorldSpec = serde_path_to_error::deserialize(&mut de).map_err(|e| {
        let path = e.path().to_string();
        let inner = e.into_inner();
        WorldError::Parse {
            path: if path == "." {
                format!("line {} column {}", inner.line(), inner.column())
            } else {
                format!("{path} (line {} column {})", inner.line(), inner.column())
            },
            message: inner.to_string(),
        }
    })?;
    World::new(spec)
}

/// Reads, parses and validates a world file.
pub fn load_world(path: &Path) -> Result<World, WorldError> {
    let text = std::fs::read_to_string(path).map_err(|e| WorldError::Parse {
        path: path.display().to_string(),
        message: format!("cannot read the file: {e}"),
    })?;
    parse_world(&text).map_err(|e| match e {
        WorldError::Parse { path: p, message } => WorldError::Parse {
            path: format!("{}: {p}", path.display()),
            message,
        },
        other => other,
    })
}

/// Writes `contents` to `path` atomically: to a temporary file beside it, then renamed, so
/// nothing is half-written on failure.
pub fn write_atomic(path: &Path, contents: &[u8]) -> std::io::Result<()> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty());
    if let Some(dir) = dir {
        std::fs::create_dir_all(dir)?;
    }
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_else(|| "out".to_string());
    let tmp = path.with_file_name(format!(".{name}.tmp{}", std::process::id()));
    std::fs::write(&tmp, contents)?;
    std::fs::rename(&tmp, path).inspect_err(|_| {
        let _ = std::fs::remove_file(&tmp);
    })
}
