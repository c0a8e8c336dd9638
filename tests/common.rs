//! Helpers shared by the integration tests.
#![allow(dead_code)]

use dronecoil::World;
use dronecoil::io::metrics::bench::BenchMetrics;
use dronecoil::io::metrics::multirotor::MultirotorMetrics;
use dronecoil::io::run::RunOutcome;
use dronecoil::sim::{BenchSample, MultirotorSample, Simulation, VehicleId};
use std::path::{Path, PathBuf};

/// The repository's root folder (the one holding `worlds/` and `models/`): the library's
/// manifest folder, or its parent for the command line crate's tests (`cli/tests/`).
pub fn root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    if here.join("worlds").is_dir() {
        here
    } else {
        here.join("..")
    }
}

/// Loads a world from `worlds/` with overrides.
pub fn load(world: &str, overrides: &[(&str, &str)]) -> World {
    let ov: Vec<(String, String)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect();
    World::load_with_overrides(&root().join("worlds").join(world), &ov).expect("world")
}

/// The sample of the bench named `bench`.
pub fn bench(sim: &Simulation) -> &BenchSample {
    sim.vehicle("bench")
        .and_then(|v| v.as_bench())
        .expect("a bench named `bench`")
        .sample()
}

/// The sample of the multirotor named `name`.
pub fn multirotor<'a>(sim: &'a Simulation, name: &str) -> &'a MultirotorSample {
    sim.vehicle(name)
        .and_then(|v| v.as_multirotor())
        .expect("a multirotor")
        .sample()
}

/// The handle of the vehicle named `name` (looked up once, before a step loop).
pub fn id(sim: &Simulation, name: &str) -> VehicleId {
    sim.vehicle_id(name).expect("a vehicle of that name")
}

/// The sample of the bench `id`.
pub fn bench_by_id(sim: &Simulation, id: VehicleId) -> &BenchSample {
    sim.vehicle_by_id(id)
        .and_then(|v| v.as_bench())
        .expect("a bench")
        .sample()
}

/// The sample of the multirotor `id`.
pub fn multirotor_by_id(sim: &Simulation, id: VehicleId) -> &MultirotorSample {
    sim.vehicle_by_id(id)
        .and_then(|v| v.as_multirotor())
        .expect("a multirotor")
        .sample()
}

/// The metrics of the bench named `bench`.
pub fn bench_metrics(out: &RunOutcome) -> &BenchMetrics {
    out.vehicle("bench")
        .and_then(|m| m.as_bench())
        .expect("bench metrics")
}

/// The metrics of the multirotor named `name`.
pub fn multirotor_metrics<'a>(out: &'a RunOutcome, name: &str) -> &'a MultirotorMetrics {
    out.vehicle(name)
        .and_then(|m| m.as_multirotor())
        .expect("multirotor metrics")
}

/// Path of a file under the crate root.
pub fn path(rel: &str) -> PathBuf {
    root().join(rel)
}

/// Copies `models/` into `dir` so a test can break a file without touching the real one.
pub fn copy_models(dir: &Path) {
    fn copy_tree(src: &Path, dst: &Path) {
        std::fs::create_dir_all(dst).unwrap();
        for e in std::fs::read_dir(src).unwrap() {
            let e = e.unwrap();
            let to = dst.join(e.file_name());
            if e.file_type().unwrap().is_dir() {
                copy_tree(&e.path(), &to);
            } else {
                std::fs::copy(e.path(), to).unwrap();
            }
        }
    }
    copy_tree(&root().join("models"), &dir.join("models"));
}
