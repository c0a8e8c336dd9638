//! `metrics.json`: the world's (steps, timing, vehicles, contacts, fleet totals) and each
//! vehicle's, with the keys of its type ([`mod@bench`], [`mod@multirotor`]); accumulated every step.

pub mod bench;
pub mod multirotor;

use crate::error::{Error, Result};
use crate::sim::ContactEvent;
use serde::Serialize;
use std::path::Path;

/// Signed-error statistics: mean, max |e|, RMS.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct ErrStats {
    n: u64,
    sum: f64,
    sq: f64,
    max: f64,
}

impl ErrStats {
    pub(crate) fn add(&mut self, e: f64) {
        self.n += 1;
        self.sum += e;
        self.sq += e * e;
        self.max = self.max.max(e.abs());
    }
    pub(crate) fn n(&self) -> u64 {
        self.n
    }
    pub(crate) fn mean(&self) -> Option<f64> {
        (self.n > 0).then(|| self.sum / self.n as f64)
    }
    pub(crate) fn rms(&self) -> Option<f64> {
        (self.n > 0).then(|| (self.sq / self.n as f64).sqrt())
    }
    pub(crate) fn max_abs(&self) -> Option<f64> {
        (self.n > 0).then_some(self.max)
    }
}

/// Link statistics over the steady windows, and energy over the whole run.
#[derive(Debug, Clone, Copy)]
pub(crate) struct LinkStats {
    pub(crate) on: bool,
    n: u64,
    n_on: u64,
    energy_input_j: f64,
    k_min: f64,
    k_max: f64,
    k_sum: f64,
    eta_min: f64,
    eta_max: f64,
    energy_steady_j: f64,
    pub(crate) energy_total_j: f64,
    exact: u64,
}

impl Default for LinkStats {
    fn default() -> Self {
        Self {
            on: false,
            n: 0,
            n_on: 0,
            energy_input_j: 0.0,
            k_min: f64::INFINITY,
            k_max: f64::NEG_INFINITY,
            k_sum: 0.0,
            eta_min: f64::INFINITY,
            eta_max: f64::NEG_INFINITY,
            energy_steady_j: 0.0,
            energy_total_j: 0.0,
            exact: 0,
        }
    }
}

/// The link's keys of a vehicle's metrics.
#[derive(Debug, Clone, Copy, Default, Serialize, PartialEq)]
pub struct LinkMetrics {
    /// Smallest |k| over the steady windows' energised samples.
    pub k_min: Option<f64>,
    /// Largest |k| over the steady windows' energised samples.
    pub k_max: Option<f64>,
    /// Mean |k| over the steady windows' energised samples.
    pub k_mean: Option<f64>,
    /// Lowest efficiency (source or DC bus → load or battery) over the energised samples.
    pub eta_min: Option<f64>,
    /// Highest efficiency over the energised samples.
    pub eta_max: Option<f64>,
    /// Fraction of the steady samples with a pad energised.
    pub energised_fraction: Option<f64>,
    /// Energy the sources (the pads' DC bus) gave over the whole run, J.
    pub energy_input_total_j: f64,
    /// `energy_received_total_j / energy_input_total_j`: the chain from the source (the DC bus)
    /// to the load (the battery).
    pub chain_efficiency: Option<f64>,
    /// Energy into the receiver's load over the steady windows, J.
    pub energy_received_j: f64,
    /// Energy into the receiver's load over the whole run, J.
    pub energy_received_total_j: f64,
    /// Fraction of steady samples whose pose was outside the table (exact integral used).
    pub link_exact_fraction: Option<f64>,
}

impl LinkStats {
    /// Adds the energy of one interval.
    pub(crate) fn add_energy(&mut self, l: &crate::wpt::link::LinkSample, dt: f64, steady: bool) {
        self.on = true;
        self.energy_total_j += l.power.load_w * dt;
        self.energy_input_j += l.power.input_w * dt;
        if steady {
            self.energy_steady_j += l.power.load_w * dt;
        }
    }

    /// Adds a steady sample.
    pub(crate) fn add_steady(&mut self, l: &crate::wpt::link::LinkSample) {
        self.n += 1;
        self.exact += u64::from(l.exact);
        if l.energised == 0 {
            return;
        }
        self.n_on += 1;
        let k = l.k.abs();
        self.k_min = self.k_min.min(k);
        self.k_max = self.k_max.max(k);
        self.k_sum += k;
        self.eta_min = self.eta_min.min(l.power.efficiency);
        self.eta_max = self.eta_max.max(l.power.efficiency);
    }

    pub(crate) fn metrics(&self) -> Option<LinkMetrics> {
        let (n, on) = (self.n, self.n_on);
        self.on.then(|| LinkMetrics {
            k_min: (on > 0).then_some(self.k_min),
            k_max: (on > 0).then_some(self.k_max),
            k_mean: (on > 0).then(|| self.k_sum / on as f64),
            eta_min: (on > 0).then_some(self.eta_min),
            eta_max: (on > 0).then_some(self.eta_max),
            energised_fraction: (n > 0).then(|| on as f64 / n as f64),
            energy_input_total_j: self.energy_input_j,
            chain_efficiency: (self.energy_input_j > 0.0)
                .then(|| self.energy_total_j / self.energy_input_j),
            energy_received_j: self.energy_steady_j,
            energy_received_total_j: self.energy_total_j,
            link_exact_fraction: (n > 0).then(|| self.exact as f64 / n as f64),
        })
    }
}

/// Whether `t_s` is inside one of `windows`.
pub(crate) fn inside(windows: &[[f64; 2]], t_s: f64) -> bool {
    windows.iter().any(|w| t_s >= w[0] && t_s <= w[1])
}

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
    pub fn energy_input_total_j(&self) -> Option<f64> {
        match self {
            VehicleMetrics::Bench(b) => b.link.map(|l| l.energy_input_total_j),
            VehicleMetrics::Multirotor(m) => m.link.map(|l| l.energy_input_total_j),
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
    pub fn write_with_final_state(&self, path: &Path, final_state: &[(String, f64)]) -> Result<()> {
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

/// The world's `metrics.json`.
#[derive(Debug, Clone, Serialize)]
pub struct WorldMetrics {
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
