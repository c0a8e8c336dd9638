//! Conversions at the Python boundary: dronecoil's errors as Python exceptions (with `path` and
//! `line` where the error has them), JSON text as Python objects, override values as TOML.

use dronecoil::Error;
use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyString};

create_exception!(
    _dronecoil,
    DronecoilError,
    PyException,
    "Every error dronecoil raises."
);
create_exception!(
    _dronecoil,
    WorldError,
    DronecoilError,
    "A world, model, coil or vehicle file that cannot be read or is not valid: the message \
     names the file and line; `path` and `line` carry them."
);
create_exception!(
    _dronecoil,
    SimulationError,
    DronecoilError,
    "A run that cannot go on: a diverging state, a pack at its cut-off, an interrupted run."
);
create_exception!(
    _dronecoil,
    CommandError,
    DronecoilError,
    "A command the vehicle cannot take: an unknown vehicle, a wrong number of rotors, a \
     non-finite value."
);

/// `x` as a read-only 2-D float64 array: a float64 NumPy array as it is, anything else that
/// `numpy.asarray(x, dtype=float64)` takes (nested lists, float32 or integer arrays) converted;
/// what it cannot take, or a result that is not 2-D, a [`CommandError`] naming `what`.
pub fn array2<'py>(
    py: Python<'py>,
    x: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<numpy::PyReadonlyArray2<'py, f64>> {
    if let Ok(a) = x.extract::<numpy::PyReadonlyArray2<'py, f64>>() {
        return Ok(a);
    }
    let np = py.import("numpy")?;
    let a = np
        .call_method1("asarray", (x, "float64"))
        .map_err(|e| CommandError::new_err(format!("{what}: not an array of numbers ({e})")))?;
    let ndim: usize = a.getattr("ndim")?.extract()?;
    a.extract::<numpy::PyReadonlyArray2<'py, f64>>()
        .map_err(|_| CommandError::new_err(format!("{what}: a {ndim}-D array, expected 2-D")))
}

/// The [`CommandError`] for a vehicle name the world does not have, listing the known ones.
pub fn unknown_vehicle<'a>(name: &str, known: impl Iterator<Item = &'a str>) -> PyErr {
    let known: Vec<&str> = known.collect();
    CommandError::new_err(format!("no vehicle `{name}` (known: {})", known.join(", ")))
}

/// A plain [`DronecoilError`].
pub fn plain(message: impl Into<String>) -> PyErr {
    DronecoilError::new_err(message.into())
}

/// `e` as the Python exception of its kind.
pub fn error(e: Error) -> PyErr {
    let message = e.to_string();
    // A batch's copy that could not go on raises its cause's kind, the copy in the message.
    let mut leaf = &e;
    while let Error::InBatch { cause, .. } = leaf {
        leaf = cause;
    }
    let (path, line) = match leaf {
        Error::Toml { path, line, .. } | Error::Urdf { path, line, .. } => {
            (Some(path.clone()), Some(*line))
        }
        Error::Invalid { path, line, .. } => (Some(path.clone()), *line),
        Error::Io { path, .. } | Error::UnknownName { path, .. } | Error::Override { path, .. } => {
            (Some(path.clone()), None)
        }
        _ => (None, None),
    };
    let err = match leaf {
        Error::Toml { .. }
        | Error::Urdf { .. }
        | Error::Invalid { .. }
        | Error::UnknownName { .. }
        | Error::Override { .. }
        | Error::SweepCases { .. }
        | Error::Io { .. } => WorldError::new_err(message),
        Error::Diverged { .. } | Error::Battery { .. } | Error::Interrupted { .. } => {
            SimulationError::new_err(message)
        }
        Error::Command { .. } | Error::Batch { .. } => CommandError::new_err(message),
        _ => DronecoilError::new_err(message),
    };
    Python::attach(|py| {
        let v = err.value(py);
        // Attributes on a fresh exception cannot fail to set; if they did, the message still
        // carries them.
        let _ = v.setattr("path", path.map(|p| p.display().to_string()));
        let _ = v.setattr("line", line);
    });
    err
}

/// JSON text as Python objects (`json.loads`).
pub fn json_to_py<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (text,))
}

/// A Python value as the TOML text of an override: a string is quoted, anything else goes
/// through JSON (numbers, booleans, lists, dicts).
pub fn override_value(v: &Bound<'_, PyAny>) -> PyResult<String> {
    if let Ok(s) = v.cast::<PyString>() {
        return Ok(toml::Value::String(s.to_str()?.to_string()).to_string());
    }
    if let Ok(b) = v.cast::<PyBool>() {
        return Ok(b.is_true().to_string());
    }
    let value = py_to_toml(v)?;
    Ok(value.to_string())
}

/// A Python object (dict, list, number, bool, string) as a TOML value, through JSON.
pub fn py_to_toml(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    let py = v.py();
    let text: String = py.import("json")?.call_method1("dumps", (v,))?.extract()?;
    let json: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| plain(format!("not JSON-like: {e}")))?;
    toml::Value::try_from(json).map_err(|e| plain(format!("cannot be written as TOML: {e}")))
}

/// A dict of overrides as `key=value` pairs.
pub fn overrides(d: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, String)>> {
    let Some(d) = d else {
        return Ok(Vec::new());
    };
    d.iter()
        .map(|(k, v)| Ok((k.extract::<String>()?, override_value(&v)?)))
        .collect()
}
