//! The shipped models and the Gymnasium environment's world, compiled into the extension so that
//! an installed package (away from the repository) has them: written once into
//! `<cache>/assets-<version>/` with the repository's layout (`models/…`, `worlds/…`), so the
//! world's relative paths resolve.

use crate::convert;
use pyo3::prelude::*;
use std::path::PathBuf;

/// (path inside the asset folder, contents).
const FILES: &[(&str, &[u8])] = &[
    (
        "models/quadrotor.urdf",
        include_bytes!("../../models/quadrotor.urdf"),
    ),
    (
        "models/quadrotor.toml",
        include_bytes!("../../models/quadrotor.toml"),
    ),
    (
        "models/bench_2dof.urdf",
        include_bytes!("../../models/bench_2dof.urdf"),
    ),
    (
        "models/bench_2dof.toml",
        include_bytes!("../../models/bench_2dof.toml"),
    ),
    (
        "models/meshes/propeller_ccw.stl",
        include_bytes!("../../models/meshes/propeller_ccw.stl"),
    ),
    (
        "models/meshes/propeller_cw.stl",
        include_bytes!("../../models/meshes/propeller_cw.stl"),
    ),
    (
        "models/coils/paper_tx.toml",
        include_bytes!("../../models/coils/paper_tx.toml"),
    ),
    (
        "models/coils/paper_rx.toml",
        include_bytes!("../../models/coils/paper_rx.toml"),
    ),
    (
        "worlds/pad_hover.toml",
        include_bytes!("../../worlds/pad_hover.toml"),
    ),
    (
        "worlds/bench_hover_pitch.toml",
        include_bytes!("../../worlds/bench_hover_pitch.toml"),
    ),
];

/// The folder holding the shipped models and worlds (`models/`, `worlds/pad_hover.toml`, …),
/// written on first use under `$DRONECOIL_CACHE_DIR`, `$XDG_CACHE_HOME/dronecoil` or
/// `~/.cache/dronecoil` (the temporary folder when none can be written); files already there
/// with the same contents are left alone.
#[pyfunction]
pub fn assets_dir() -> PyResult<PathBuf> {
    let base = dronecoil::wpt::cache::cache_dir().unwrap_or_else(std::env::temp_dir);
    let dir = base.join(format!("assets-{}", env!("CARGO_PKG_VERSION")));
    for (rel, bytes) in FILES {
        let path = dir.join(rel);
        if std::fs::read(&path).is_ok_and(|b| b == *bytes) {
            continue;
        }
        let parent = path.parent().unwrap_or(&dir);
        std::fs::create_dir_all(parent)
            .and_then(|()| std::fs::write(&path, bytes))
            .map_err(|e| convert::plain(format!("{}: {e}", path.display())))?;
    }
    Ok(dir)
}
