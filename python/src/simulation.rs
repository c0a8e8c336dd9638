//! `Simulation`: one world stepped from Python — its vehicles' state as NumPy values keyed like
//! their `timeseries.csv` columns, setpoints, external rotor commands, and `run()` writing the
//! command line's outputs.

use crate::convert;
use crate::world::PyWorld;
use dronecoil::io::columns::Layout;
use dronecoil::io::run::{RunOptions, RunOutcome, run_simulation};
use dronecoil::sim::{BenchSetpoint, MultirotorSetpoint, Vehicle};
use dronecoil::{Simulation, World};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::path::PathBuf;

/// Steps taken before `step(n)` lets other Python threads run while it works.
const DETACH_STEPS: u64 = 64;

/// One world stepped from Python.
#[pyclass(name = "Simulation", module = "dronecoil")]
pub struct PySimulation {
    world: World,
    sim: Simulation,
    layouts: Vec<Layout>,
}

/// The state of `v` as a dict: every CSV column, then (NumPy arrays) `position_m`,
/// `quaternion_xyzw` and — by type — velocity, body rates, attitude, references and the
/// per-rotor arrays.
pub fn state_dict<'py>(
    py: Python<'py>,
    sim: &Simulation,
    layout: &Layout,
    v: &Vehicle,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let names = layout.names();
    let (mut k, mut err) = (0, Ok(()));
    layout.visit(v, |x| {
        if err.is_ok() {
            err = d.set_item(&names[k], x);
        }
        k += 1;
    });
    err?;
    let arr = |x: &[f64]| PyArray1::from_slice(py, x);
    let (p, q) = sim.body_pose(v.reference_body());
    d.set_item("position_m", arr(&p))?;
    d.set_item("quaternion_xyzw", arr(&q))?;
    if let Some(m) = v.as_multirotor() {
        let s = m.sample();
        d.set_item("velocity_m_s", arr(&s.truth.velocity_m_s))?;
        d.set_item("rates_rad_s", arr(&s.truth.rates_rad_s))?;
        d.set_item("rpy_rad", arr(&s.truth.rpy_rad))?;
        d.set_item("position_ref_m", arr(&s.reference.position_m))?;
    }
    let rotors = v.rotors();
    let col = |f: fn(&dronecoil::sim::RotorSample) -> f64| {
        let x: Vec<f64> = rotors.iter().map(f).collect();
        PyArray1::from_vec(py, x)
    };
    d.set_item("rotor_omega_rad_s", col(|r| r.omega_rad_s))?;
    d.set_item("rotor_current_a", col(|r| r.current_a))?;
    d.set_item("rotor_current_meas_a", col(|r| r.current_meas_a))?;
    d.set_item("rotor_height_m", col(|r| r.height_m))?;
    d.set_item("rotor_height_est_m", col(|r| r.height_est_m))?;
    d.set_item("rotor_thrust_n", col(|r| r.thrust_n))?;
    Ok(d)
}

/// A run's metrics as `{"world": {...}, "vehicles": {name: {...}}, "error": str | None}`.
pub fn outcome_dict<'py>(py: Python<'py>, out: &RunOutcome) -> PyResult<Bound<'py, PyAny>> {
    let vehicles: serde_json::Map<String, serde_json::Value> = out
        .vehicles
        .iter()
        .map(|(n, m)| Ok((n.clone(), serde_json::to_value(m)?)))
        .collect::<Result<_, serde_json::Error>>()
        .map_err(|e| convert::plain(e.to_string()))?;
    let value = serde_json::json!({
        "world": out.metrics,
        "vehicles": vehicles,
        "error": out.error.as_ref().map(|e| e.to_string()),
        "warnings": out.warnings,
    });
    convert::json_to_py(py, &value.to_string())
}

impl PySimulation {
    fn index(&self, name: &str) -> PyResult<usize> {
        self.sim.vehicle_id(name).map(|id| id.index()).map_err(|_| {
            convert::unknown_vehicle(name, self.sim.vehicles().iter().map(|v| v.name()))
        })
    }
}

#[pymethods]
impl PySimulation {
    /// Builds the world's simulation (its rapier world, vehicles, pads and pose tables).
    #[new]
    fn new(world: &PyWorld) -> PyResult<Self> {
        let sim = Simulation::new(&world.inner).map_err(convert::error)?;
        let layouts = sim.vehicles().iter().map(Layout::of).collect();
        Ok(Self {
            world: world.inner.clone(),
            sim,
            layouts,
        })
    }

    /// Advances `n` physics steps.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<()> {
        let sim = &mut self.sim;
        let r = if n >= DETACH_STEPS {
            py.detach(|| (0..n).try_for_each(|_| sim.step()))
        } else {
            (0..n).try_for_each(|_| sim.step())
        };
        r.map_err(convert::error)
    }

    /// Simulated time, s.
    #[getter]
    fn time_s(&self) -> f64 {
        self.sim.time_s()
    }

    /// Physics time step, s.
    #[getter]
    fn dt_s(&self) -> f64 {
        self.sim.dt_s()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.sim.steps()
    }

    /// The vehicles' names, in the world's order.
    #[getter]
    fn vehicles(&self) -> Vec<String> {
        self.sim
            .vehicles()
            .iter()
            .map(|v| v.name().to_string())
            .collect()
    }

    /// The vehicle's `timeseries.csv` column names, in order.
    fn columns(&self, name: &str) -> PyResult<Vec<String>> {
        Ok(self.layouts[self.index(name)?].names().to_vec())
    }

    /// The vehicle's state: a dict keyed like its CSV columns (`z_m`, `pitch_rad`,
    /// `rotor1_current_a`, …) plus NumPy arrays (`position_m`, `quaternion_xyzw`,
    /// `velocity_m_s`, `rates_rad_s`, `rpy_rad`, `rotor_omega_rad_s`, `rotor_current_a`, …).
    fn state<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyDict>> {
        let i = self.index(name)?;
        state_dict(py, &self.sim, &self.layouts[i], &self.sim.vehicles()[i])
    }

    /// The vehicle's CSV columns as one NumPy array, in `columns(name)`'s order.
    fn state_vector<'py>(
        &self,
        py: Python<'py>,
        name: &str,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let i = self.index(name)?;
        let layout = &self.layouts[i];
        let mut out = Vec::with_capacity(layout.names().len());
        layout.visit(&self.sim.vehicles()[i], |x| out.push(x));
        Ok(PyArray1::from_vec(py, out))
    }

    /// Replaces the vehicle's reference: a multirotor hovers at `position_m` with heading
    /// `yaw_rad`; the bench holds `z_m` and `pitch_rad`. What is not given stays as it is.
    #[pyo3(signature = (name, position_m=None, yaw_rad=None, z_m=None, pitch_rad=None))]
    fn set_setpoint(
        &mut self,
        name: &str,
        position_m: Option<[f64; 3]>,
        yaw_rad: Option<f64>,
        z_m: Option<f64>,
        pitch_rad: Option<f64>,
    ) -> PyResult<()> {
        let i = self.index(name)?;
        let v = &self.sim.vehicles()[i];
        if let Some(m) = v.as_multirotor() {
            if z_m.is_some() || pitch_rad.is_some() {
                return Err(convert::CommandError::new_err(format!(
                    "`{name}` is a multirotor: give position_m and yaw_rad"
                )));
            }
            let s = m.sample();
            let sp = MultirotorSetpoint {
                position_m: position_m.unwrap_or(s.reference.position_m),
                yaw_rad: yaw_rad.unwrap_or(s.reference.yaw_rad),
            };
            self.sim
                .set_multirotor_setpoint(name, sp)
                .map_err(convert::error)
        } else if let Some(b) = v.as_bench() {
            if position_m.is_some() || yaw_rad.is_some() {
                return Err(convert::CommandError::new_err(format!(
                    "`{name}` is the 2-DOF bench: give z_m and pitch_rad"
                )));
            }
            let s = b.sample();
            let sp = BenchSetpoint {
                z_m: z_m.unwrap_or(s.reference.z_m),
                pitch_rad: pitch_rad.unwrap_or(s.reference.pitch_rad),
            };
            self.sim
                .set_bench_setpoint(name, sp)
                .map_err(convert::error)
        } else {
            Err(convert::CommandError::new_err(format!(
                "`{name}` takes no setpoint"
            )))
        }
    }

    /// Flies the vehicle on these rotor speed references (rad/s, one per rotor, in the
    /// model's order) instead of its own controller, until `release_rotors`.
    fn command_rotors(&mut self, name: &str, omega_ref_rad_s: Vec<f64>) -> PyResult<()> {
        self.sim
            .command_rotor_speeds(name, &omega_ref_rad_s)
            .map_err(convert::error)
    }

    /// Gives the vehicle back to its own controller.
    fn release_rotors(&mut self, name: &str) -> PyResult<()> {
        self.sim.release_rotors(name).map_err(convert::error)
    }

    /// The rotor speed that holds the vehicle's weight out of ground effect, rad/s.
    fn hover_omega_rad_s(&self, name: &str) -> PyResult<f64> {
        self.sim.hover_omega_rad_s(name).map_err(|_| {
            convert::unknown_vehicle(name, self.sim.vehicles().iter().map(|v| v.name()))
        })
    }

    /// The vehicle's rotor count.
    fn rotor_count(&self, name: &str) -> PyResult<usize> {
        Ok(self.sim.vehicles()[self.index(name)?].rotors().len())
    }

    /// Contact episodes so far that involved a vehicle, as dicts (`t_s`, `a`, `b`,
    /// `impulse_n_s`, `max_force_n`, `end_s`).
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let text = serde_json::to_string(&self.sim.contacts())
            .map_err(|e| convert::plain(e.to_string()))?;
        convert::json_to_py(py, &text)
    }

    /// Runs from the current time to the world's duration writing what `dronecoil run` writes
    /// (`out`: each vehicle's `timeseries.csv` and `metrics.json`, the world's `metrics.json`;
    /// `record`: a Rerun recording, in a build with the `rerun` feature) and returns the
    /// metrics. A run stopped early (a diverging state) still writes its files; its error is
    /// under `"error"`.
    #[pyo3(signature = (out=None, record=None, threads=1))]
    fn run<'py>(
        &mut self,
        py: Python<'py>,
        out: Option<PathBuf>,
        record: Option<PathBuf>,
        threads: usize,
    ) -> PyResult<Bound<'py, PyAny>> {
        let opts = RunOptions {
            out_dir: out,
            record,
            threads,
            ..RunOptions::default()
        };
        self.sim.set_threads(threads).map_err(convert::error)?;
        let (world, sim) = (&self.world, &mut self.sim);
        let outcome = py
            .detach(|| run_simulation(world, sim, &opts))
            .map_err(convert::error)?;
        outcome_dict(py, &outcome)
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(t={:.4} s, vehicles={:?})",
            self.sim.time_s(),
            self.vehicles()
        )
    }
}
