//! Python bindings of dronecoil: the `dronecoil._dronecoil` extension module that the
//! `dronecoil` Python package (`python/dronecoil/`) re-exports.
//!
//! - [`world::PyWorld`] — `World.load(path, overrides)`, `World.from_dict(d)`;
//! - [`simulation::PySimulation`] — one world stepped from Python, its state as NumPy values
//!   keyed like the CSV columns, setpoints and external rotor commands, `run()`;
//! - [`batch::PyBatchSim`] — [`dronecoil::batch::BatchSim`]'s n seeded copies stepped together,
//!   `(n, …)` NumPy arrays in and out;
//! - `sizing_json`, `coupling_json` and [`assets::assets_dir`]: the `sizing` and `coupling` commands,
//!   and the shipped models for a package installed away from the repository.

use pyo3::prelude::*;

pub mod assets;
pub mod batch;
pub mod convert;
pub mod simulation;
pub mod world;

/// Hover power, endurance and the best-endurance battery of a vehicle file (paper 001), as the
/// JSON text of `dronecoil sizing --json`.
#[pyfunction]
fn sizing_json(vehicle_file: std::path::PathBuf) -> PyResult<String> {
    let v = dronecoil::power::vehicle_file::SizingVehicle::load(&vehicle_file)
        .map_err(convert::error)?;
    let report = dronecoil::power::sizing::report(&v);
    serde_json::to_string(&report).map_err(|e| convert::plain(e.to_string()))
}

/// The coupling curve of a world's first transmitter and a vehicle's receiver, as JSON text.
#[pyfunction]
#[pyo3(signature = (world, gaps_m, vehicle=None, offset_m=0.0, tilt_rad=0.0))]
fn coupling_json(
    world: &world::PyWorld,
    gaps_m: Vec<f64>,
    vehicle: Option<&str>,
    offset_m: f64,
    tilt_rad: f64,
) -> PyResult<String> {
    let c =
        dronecoil::io::coupling::coupling_curve(&world.inner, vehicle, &gaps_m, offset_m, tilt_rad)
            .map_err(convert::error)?;
    serde_json::to_string(&c).map_err(|e| convert::plain(e.to_string()))
}

/// Whether this build can write Rerun recordings (the `rerun` feature).
#[pyfunction]
fn has_rerun() -> bool {
    cfg!(feature = "rerun")
}

/// The extension module.
#[pymodule]
fn _dronecoil(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("DronecoilError", py.get_type::<convert::DronecoilError>())?;
    m.add("WorldError", py.get_type::<convert::WorldError>())?;
    m.add("SimulationError", py.get_type::<convert::SimulationError>())?;
    m.add("CommandError", py.get_type::<convert::CommandError>())?;
    m.add_class::<world::PyWorld>()?;
    m.add_class::<simulation::PySimulation>()?;
    m.add_class::<batch::PyBatchSim>()?;
    m.add_function(wrap_pyfunction!(sizing_json, m)?)?;
    m.add_function(wrap_pyfunction!(coupling_json, m)?)?;
    m.add_function(wrap_pyfunction!(has_rerun, m)?)?;
    m.add_function(wrap_pyfunction!(assets::assets_dir, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
