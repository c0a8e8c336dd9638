//! `World`: a parsed, validated world — from a file (with overrides) or from a dict.

use crate::convert;
use dronecoil::World;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// A parsed, validated world: its vehicles expanded and their models loaded.
#[pyclass(name = "World", module = "dronecoil", frozen)]
#[derive(Clone)]
pub struct PyWorld {
    /// The world.
    pub inner: World,
}

#[pymethods]
impl PyWorld {
    /// Reads and validates a world file; `overrides` maps dotted keys to values as
    /// `dronecoil run --set KEY=VALUE` does (`{"vehicle.quad.sensor.noise_std_a": 0.1}`).
    #[staticmethod]
    #[pyo3(signature = (path, overrides=None))]
    fn load(path: PathBuf, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
        let o = convert::overrides(overrides)?;
        let inner = World::load_with_overrides(&path, &o).map_err(convert::error)?;
        Ok(Self { inner })
    }

    /// A world from a dict shaped like a world file (`{"duration_s": 5.0, "vehicle": [...]}`);
    /// model and coil paths are relative to `base_dir` (default: the working folder).
    #[staticmethod]
    #[pyo3(signature = (spec, base_dir=None))]
    fn from_dict(spec: &Bound<'_, PyDict>, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let value = convert::py_to_toml(spec.as_any())?;
        let text = toml::to_string(&value)
            .map_err(|e| convert::plain(format!("the dict cannot be written as TOML: {e}")))?;
        Self::from_toml(&text, base_dir)
    }

    /// A world from the text of a world file, as if it were `<dict>` in `base_dir`.
    #[staticmethod]
    #[pyo3(signature = (text, base_dir=None))]
    fn from_toml(text: &str, base_dir: Option<PathBuf>) -> PyResult<Self> {
        let dir = base_dir.unwrap_or_else(|| PathBuf::from("."));
        let inner = World::from_source(&dir.join("<dict>"), text).map_err(convert::error)?;
        Ok(Self { inner })
    }

    /// The same world with every random stream seeded from `seed`.
    fn with_seed(&self, seed: u64) -> Self {
        Self {
            inner: self.inner.with_seed(seed),
        }
    }

    /// The vehicles' names, in the world's order.
    #[getter]
    fn vehicles(&self) -> Vec<String> {
        self.inner.vehicles.iter().map(|v| v.name.clone()).collect()
    }

    /// Where it was read from.
    #[getter]
    fn path(&self) -> PathBuf {
        self.inner.path.clone()
    }

    /// Simulated duration, s.
    #[getter]
    fn duration_s(&self) -> f64 {
        self.inner.spec.duration_s
    }

    /// Physics time step, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.inner.spec.dt_s
    }

    /// The world's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.spec.seed
    }

    /// The source text after overrides (empty for a world built in code).
    #[getter]
    fn source(&self) -> &str {
        &self.inner.source
    }

    fn __repr__(&self) -> String {
        format!(
            "World({:?}, vehicles={:?}, duration_s={})",
            self.inner.path.display().to_string(),
            self.vehicles(),
            self.inner.spec.duration_s
        )
    }
}
