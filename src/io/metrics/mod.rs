//! `metrics.json`: the world's (steps, timing, vehicles, contacts, fleet totals) and each
//! vehicle's, with the keys of its type ([`mod@bench`], [`mod@multirotor`]); accumulated every step.

pub mod bench;
pub mod headline;
pub mod multirotor;
mod saturation;
mod stats;

pub use saturation::SaturationMetrics;
pub use stats::LinkMetrics;

use crate::error::{Error, Result};
use crate::sim::ContactEvent;
use serde::Serialize;
use std::path::Path;

/// A vehicle's metrics, by type.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum VehicleMetrics {
    /// A bench's.
    Bench(bench::BenchMetrics),
    /// A multirotor's.
    Multirotor(multirotor::MultirotorMetrics),
}

impl VehicleMetrics {
    /// The bench's, if it is one.
    pub fn as_bench(&self) -> Option<&bench::BenchMetrics> {
        match self {
            VehicleMetrics::Bench(b) => Some(b),
            VehicleMetrics::Multirotor(_) => None,
        }
    }

    /// The multirotor's, if it is one.
    pub fn as_multirotor(&self) -> Option<&multirotor::MultirotorMetrics> {
        match self {
            VehicleMetrics::Multirotor(m) => Some(m),
            VehicleMetrics::Bench(_) => None,
        }
    }

    /// Energy received over the run, J (none without a receiver).
    pub fn energy_received_total_j(&self) -> Option<f64> {
        match self {
            VehicleMetrics::Bench(b) => b.link.map(|l| l.energy_received_total_j),
            VehicleMetrics::Multirotor(m) => m.link.map(|l| l.energy_received_total_j),
        }
    }

    /// Energy the pads' sources gave this vehicle's receiver over the run, J.
    pub(crate) fn energy_input_total_j(&self) -> Option<f64> {
        match self {
            VehicleMetrics::Bench(b) => b.link.map(|l| l.energy_input_total_j),
            VehicleMetrics::Multirotor(m) => m.link.map(|l| l.energy_input_total_j),
        }
    }

    /// The time it spent saturated, per cause.
    pub fn saturation(&self) -> &SaturationMetrics {
        match self {
            VehicleMetrics::Bench(b) => &b.saturation,
            VehicleMetrics::Multirotor(m) => &m.saturation,
        }
    }

    /// Whether a non-finite state was seen.
    pub fn nonfinite_seen(&self) -> bool {
        match self {
            VehicleMetrics::Bench(b) => b.nonfinite_seen,
            VehicleMetrics::Multirotor(m) => m.nonfinite_seen,
        }
    }

    /// Writes it as JSON.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_json(path, self)
    }

    /// Writes it as JSON with `final_state`: the vehicle's last sample keyed like its
    /// `timeseries.csv` columns, at full precision (a non-finite value as `null`).
    pub(crate) fn write_with_final_state(
        &self,
        path: &Path,
        final_state: &[(String, f64)],
    ) -> Result<()> {
        let mut value = serde_json::to_value(self)
            .map_err(|e| Error::invalid(path, "metrics", e.to_string()))?;
        if let Some(map) = value.as_object_mut() {
            let state: serde_json::Map<String, serde_json::Value> = final_state
                .iter()
                .map(|(k, v)| (k.clone(), serde_json::json!(v)))
                .collect();
            map.insert("final_state".into(), state.into());
        }
        write_json(path, &value)
    }

    /// The summary lines printed after a run.
    pub fn summary(&self) -> String {
        match self {
            VehicleMetrics::Bench(b) => b.summary(),
            VehicleMetrics::Multirotor(m) => m.summary(),
        }
    }
}

/// Fleet totals of the multirotors.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct FleetTotals {
    /// Energy the vehicles drew from their batteries, J.
    pub energy_drawn_j: f64,
    /// Energy their receivers delivered (into the batteries on a regulated link), J.
    pub energy_received_j: f64,
    /// Energy the pads' sources gave them (the DC bus on a regulated link), J.
    pub energy_input_j: f64,
    /// Vehicles whose run stayed finite.
    pub vehicles_finite: usize,
}

/// A transmitter pad of the world, for the figures.
#[derive(Debug, Clone, Serialize, PartialEq)]
pub struct PadPosition {
    /// Its name.
    pub name: String,
    /// Centre of its coil's mid-plane in the world, m.
    pub center_m: [f64; 3],
}

/// The world's `metrics.json`.
#[derive(Debug, Clone, Serialize)]
pub struct WorldMetrics {
    /// The world file run (as given; a world built in code names its folder).
    pub world: String,
    /// The world's transmitter pads.
    pub pads: Vec<PadPosition>,
    /// Whether the run reached its duration.
    pub completed: bool,
    /// What stopped it early.
    pub error: Option<String>,
    /// Steps taken.
    pub steps: u64,
    /// Time step, s.
    pub dt_s: f64,
    /// Simulated time, s.
    pub sim_time_s: f64,
    /// Wall-clock time of the loop, s.
    pub wall_time_s: f64,
    /// Steps per wall-clock second (with the outputs on).
    pub steps_per_second: f64,
    /// Vehicle-steps per wall-clock second.
    pub vehicle_steps_per_second: f64,
    /// The vehicles' names, in the world's order.
    pub vehicles: Vec<String>,
    /// Contact episodes that involved a vehicle.
    pub collisions: Vec<ContactEvent>,
    /// Whether a non-finite state was seen in any vehicle.
    pub nonfinite_seen: bool,
    /// Fleet totals.
    pub fleet: FleetTotals,
    /// Wall-clock time to build the simulation (the pose tables included), s; 0 when the
    /// caller built it.
    pub build_time_s: f64,
    /// Pose tables integrated for this run.
    pub coupling_tables_built: usize,
    /// Pose tables read from the disk cache ([`crate::wpt::cache`]).
    pub coupling_tables_from_disk: usize,
    /// Pose tables already in the process's memory (an earlier run of a sweep).
    pub coupling_tables_from_memory: usize,
}

impl WorldMetrics {
    /// Writes it as JSON.
    pub fn write(&self, path: &Path) -> Result<()> {
        write_json(path, self)
    }

    /// The summary lines printed after a run.
    pub fn summary(&self) -> String {
        let mut s = format!(
            "  steps            {:>12}   ({:.0} steps/s, {:.0} vehicle-steps/s, {:.2} s wall)\n  sim time         {:>12.3} s\n  vehicles         {:>12}\n  collisions       {:>12}\n",
            self.steps,
            self.steps_per_second,
            self.vehicle_steps_per_second,
            self.wall_time_s,
            self.sim_time_s,
            self.vehicles.len(),
            self.collisions.len()
        );
        if self.fleet.energy_drawn_j > 0.0 {
            s.push_str(&format!(
                "  fleet energy     {:>12.1} kJ drawn, {:.1} kJ received\n",
                self.fleet.energy_drawn_j / 1e3,
                self.fleet.energy_received_j / 1e3
            ));
        }
        let tables = self.coupling_tables_built
            + self.coupling_tables_from_disk
            + self.coupling_tables_from_memory;
        if tables > 0 {
            s.push_str(&format!(
                "  pose tables      {:>12}   ({} built, {} from the cache, {} from memory; set-up {:.2} s)\n",
                tables,
                self.coupling_tables_built,
                self.coupling_tables_from_disk,
                self.coupling_tables_from_memory,
                self.build_time_s
            ));
        }
        if let Some(e) = &self.error {
            s.push_str(&format!("  STOPPED: {e}\n"));
        }
        s
    }
}

fn write_json(path: &Path, v: &impl Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(v)
        .map_err(|e| Error::invalid(path, "metrics", e.to_string()))?;
    std::fs::write(path, text + "\n").map_err(|e| Error::io(path, e))
}
