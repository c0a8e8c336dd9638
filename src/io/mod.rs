//! Inputs and outputs of runs: the runner, the observers (per-vehicle CSV from column tables,
//! metrics, the Rerun recording) and parameter sweeps on rayon.

#[cfg(feature = "rerun")]
pub mod blueprint;
pub mod columns;
pub mod coupling;
pub(crate) mod csv;
#[cfg(feature = "plot")]
pub(crate) mod fonts;
pub mod identify;
pub mod metrics;
pub mod observer;
#[cfg(feature = "plot")]
pub mod plot;
mod progress;
#[cfg(feature = "rerun")]
pub mod record;
pub mod run;
pub mod sweep;
pub mod table;

use crate::error::{Error, Result};

/// Reads a JSON file that dronecoil wrote (`metrics.json`, `sweep.json`); a parse error names the
/// file, line and column.
pub(crate) fn read_json<T: serde::de::DeserializeOwned>(path: &std::path::Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Toml {
        path: path.to_path_buf(),
        line: e.line(),
        column: e.column(),
        message: e.to_string(),
    })
}
