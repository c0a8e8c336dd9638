//! `BatchSim` from Python: [`dronecoil::batch::BatchSim`] — n seeded copies of one world stepped
//! together in Rust, independent on rayon or packed into one world — with NumPy arrays: rotor
//! commands in as `(n, rotors)`, observations out as `(n, m)`, no Python per copy per step.
//! Here only the conversions: arrays to and from NumPy, the error policy from its string, the
//! library's errors as Python exceptions.

use crate::convert;
use crate::world::PyWorld;
use dronecoil::batch::{BatchOptions, BatchSim, OnError};
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// n seeded copies of a world stepped together on rayon.
#[pyclass(name = "BatchSim", module = "dronecoil")]
pub struct PyBatchSim {
    inner: BatchSim,
    /// Row-major actions, copied here when the array given is not C-contiguous (reused).
    actions: Vec<f64>,
}

/// The error policy named by `on_error`.
fn on_error(name: &str) -> PyResult<OnError> {
    match name {
        "raise" => Ok(OnError::Raise),
        "flag" => Ok(OnError::Flag),
        other => Err(convert::CommandError::new_err(format!(
            "on_error = {other:?}: expected \"raise\" or \"flag\""
        ))),
    }
}

impl PyBatchSim {
    /// The observation now as an `(n, len(columns))` array.
    fn observation<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let mut out = Array2::<f64>::zeros((self.inner.len(), self.inner.columns().len()));
        if let Some(buf) = out.as_slice_mut() {
            self.inner.observe_into(buf).map_err(convert::error)?;
        }
        Ok(out.into_pyarray(py))
    }

    /// Whether a call should let other Python threads run while it works (not for one
    /// independent copy, stepped on the caller's thread).
    fn detaches(&self) -> bool {
        self.inner.len() > 1 || self.inner.is_packed()
    }
}

#[pymethods]
impl PyBatchSim {
    /// `n` copies of `world`, copy i seeded `seeds[i]` (default: the world's seed + i). The
    /// copies observe and command `vehicle` (default: the world's first); `columns` picks the
    /// observation (CSV column names and `f_body_*_m_s2`, `qx`…`qw`; default: every CSV
    /// column); `substeps` physics steps per `step()`; `threads` rayon threads (0: every core).
    /// A copy whose run cannot go on (a diverging state, a pack at its cut-off) raises
    /// `SimulationError` naming the copy and its seed (`on_error="raise"`), or is flagged —
    /// `failed()`, `errors()` — and left standing until it is reset (`on_error="flag"`).
    #[new]
    #[pyo3(signature = (world, n, seeds=None, vehicle=None, columns=None, substeps=1, threads=0, on_error="raise", packed=false))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        world: &PyWorld,
        n: usize,
        seeds: Option<Vec<u64>>,
        vehicle: Option<String>,
        columns: Option<Vec<String>>,
        substeps: u32,
        threads: usize,
        on_error: &str,
        packed: bool,
    ) -> PyResult<Self> {
        let options = BatchOptions {
            n,
            seeds,
            vehicle,
            columns,
            substeps,
            threads,
            on_error: self::on_error(on_error)?,
            packed,
        };
        let world = &world.inner;
        let inner = py
            .detach(|| BatchSim::new(world, options))
            .map_err(convert::error)?;
        Ok(Self {
            inner,
            actions: Vec::new(),
        })
    }

    /// Steps every copy `substeps` physics steps, copy i on the rotor speed references
    /// `actions[i]` (rad/s, each ≥ 0; any array-like of shape `(n, rotors)`; `None`: the
    /// vehicles' own controllers), and returns the observation `(n, len(columns))`.
    #[pyo3(signature = (actions=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Option<Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let actions: Option<PyReadonlyArray2<'py, f64>> = match actions {
            Some(a) if !a.is_none() => Some(convert::array2(py, &a, "actions")?),
            _ => None,
        };
        let (n, rotors) = (self.inner.len(), self.inner.rotors());
        let detach = self.detaches();
        let flat: Option<&[f64]> = match &actions {
            Some(a) => {
                let shape = a.shape();
                if shape != [n, rotors] {
                    return Err(convert::CommandError::new_err(format!(
                        "actions of shape {shape:?}, expected [{n}, {rotors}] (copies, rotors)"
                    )));
                }
                // Row-major, whatever the array's strides.
                Some(match a.as_slice() {
                    Ok(s) => s,
                    Err(_) => {
                        self.actions.clear();
                        self.actions.extend(a.as_array().iter().copied());
                        &self.actions
                    }
                })
            }
            None => None,
        };
        let inner = &mut self.inner;
        let r = if detach {
            py.detach(|| inner.step(flat))
        } else {
            inner.step(flat)
        };
        r.map_err(convert::error)?;
        self.observation(py)
    }

    /// The observation now, `(n, len(columns))`.
    fn observe<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.observation(py)
    }

    /// Rebuilds copies `indices` (default: all) from the world, seeded `seeds` (default: the
    /// seeds they had), flies each `warmup_steps` physics steps on its own controller (so that
    /// its estimator and motors have settled), and returns the observation of every copy.
    #[pyo3(signature = (indices=None, seeds=None, warmup_steps=0))]
    fn reset<'py>(
        &mut self,
        py: Python<'py>,
        indices: Option<Vec<usize>>,
        seeds: Option<Vec<u64>>,
        warmup_steps: u32,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let indices = indices.unwrap_or_else(|| (0..self.inner.len()).collect());
        let inner = &mut self.inner;
        py.detach(|| inner.reset(&indices, seeds.as_deref(), warmup_steps))
            .map_err(convert::error)?;
        self.observation(py)
    }

    /// Whether each copy has stopped on an error (`on_error="flag"`).
    fn failed<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        let f: Vec<bool> = (0..self.inner.len())
            .map(|i| self.inner.failed(i))
            .collect();
        PyArray1::from_vec(py, f)
    }

    /// What stopped each copy (`None`: running).
    fn errors(&self) -> Vec<Option<String>> {
        (0..self.inner.len())
            .map(|i| self.inner.error(i).map(|e| e.to_string()))
            .collect()
    }

    /// The observation's names, in order.
    #[getter]
    fn columns(&self) -> Vec<String> {
        self.inner.columns().to_vec()
    }

    /// Copies.
    #[getter]
    fn n(&self) -> usize {
        self.inner.len()
    }

    /// The commanded vehicle's rotor count.
    #[getter]
    fn rotors(&self) -> usize {
        self.inner.rotors()
    }

    /// The commanded vehicle's name.
    #[getter]
    fn vehicle(&self) -> &str {
        self.inner.vehicle()
    }

    /// Physics steps per `step()`.
    #[getter]
    fn substeps(&self) -> u32 {
        self.inner.substeps()
    }

    /// Each copy's seed.
    #[getter]
    fn seeds(&self) -> Vec<u64> {
        self.inner.seeds().to_vec()
    }

    /// Each copy's simulated time, s.
    fn time_s<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let t: Vec<f64> = (0..self.inner.len())
            .map(|i| self.inner.time_s(i).unwrap_or(f64::NAN))
            .collect();
        PyArray1::from_vec(py, t)
    }

    /// Contact episodes so far in each copy (a vehicle touching the ground, a pad's housing,
    /// a static box or another vehicle).
    fn contact_counts<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_vec(py, self.inner.contact_counts())
    }

    /// The commanded vehicle's hover rotor speed out of ground effect, rad/s.
    fn hover_omega_rad_s(&self) -> f64 {
        self.inner.hover_omega_rad_s()
    }

    /// Where each copy's origin lies, m `(n, 3)`: its positions are in the packed world (zeros
    /// for independent copies).
    fn offsets_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let rows = self.inner.offsets_m();
        Array2::from_shape_fn((rows.len(), 3), |(i, j)| rows[i][j]).into_pyarray(py)
    }

    /// Whether the copies are packed into one world (`packed=True`).
    #[getter]
    fn packed(&self) -> bool {
        self.inner.is_packed()
    }

    /// The distance between neighbouring copies of a packed batch, m (`None`: independent).
    #[getter]
    fn spacing_m(&self) -> Option<f64> {
        self.inner.spacing_m()
    }

    fn __repr__(&self) -> String {
        format!(
            "BatchSim(n={}, vehicle={:?}, substeps={}, columns={}, packed={})",
            self.inner.len(),
            self.inner.vehicle(),
            self.inner.substeps(),
            self.inner.columns().len(),
            self.inner.is_packed()
        )
    }
}
