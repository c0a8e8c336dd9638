//! The runner: drives a [`Simulation`] to the world's duration and feeds the observers — the
//! metrics accumulator every step, the CSV and the recording at their decimations, a progress
//! bar on a terminal. A diverging run stops with its error, and everything written up to then
//! is flushed and kept (`metrics.json` records the error).

use crate::error::{Error, Result};
use crate::model::Model;
use crate::output::{CsvWriter, Metrics, MetricsAccumulator, RunInfo};
use crate::sim::Simulation;
use crate::world::World;
use std::path::PathBuf;
use std::time::Instant;

/// Where a run writes.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Folder for `metrics.json` and `timeseries.csv` (none: nothing written).
    pub out_dir: Option<PathBuf>,
    /// The `.rrd` recording to write.
    pub record: Option<PathBuf>,
    /// Show a progress bar (only drawn on a terminal).
    pub progress: bool,
}

/// The outcome of a run that went to its end, or stopped with an error after writing its
/// outputs.
#[derive(Debug)]
pub struct RunOutcome {
    /// The metrics (also written to `metrics.json`).
    pub metrics: Metrics,
    /// The error that stopped the run early, if any.
    pub error: Option<Error>,
}

/// Runs `world` with `model` and writes the outputs.
pub fn run(world: &World, model: &Model, opts: &RunOptions) -> Result<RunOutcome> {
    let mut sim = Simulation::new(world, model)?;
    let n_rotors = sim.sample().rotors.len();
    let mut csv = match &opts.out_dir {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
            Some(CsvWriter::create(
                &dir.join("timeseries.csv"),
                n_rotors,
                sim.sample().link.is_some(),
                sim.sample().flight.is_some(),
            )?)
        }
        None => None,
    };
    #[cfg(feature = "rerun")]
    let mut recorder = match &opts.record {
        Some(p) => Some(crate::record::Recorder::create(p, &sim)?),
        None => None,
    };
    #[cfg(not(feature = "rerun"))]
    if let Some(p) = &opts.record {
        return Err(Error::Recording {
            path: p.clone(),
            message: "this build has no recording support (cargo feature `rerun` is off)".into(),
        });
    }
    let spec = &world.spec;
    let total_steps = (spec.duration_s / spec.dt_s).round() as u64;
    let mut acc = MetricsAccumulator::new(&spec.metrics.steady_windows_s, n_rotors);
    let mut laps = sim.trajectory().map(|t| {
        crate::output::LapAccumulator::new(crate::output::LapConfig {
            lap_times_s: t.lap_times_s.clone(),
            usable_ah: sim
                .batteries()
                .map(|(b, _)| b.discharge_fraction * b.capacity_ah),
            target_gap_m: spec.metrics.target_gap_m,
            cruise_min_height_m: spec.metrics.cruise_min_height_m,
        })
    });
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(total_steps);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} steps {per_sec} eta {eta}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let dec = spec.output.decimation as u64;
    let rec_dec = spec.output.record_decimation as u64;
    let started = Instant::now();
    let mut error = None;
    let mut k = 0u64;
    loop {
        acc.add(sim.sample());
        if let Some(l) = laps.as_mut() {
            l.add(sim.sample());
        }
        if let Some(c) = csv.as_mut().filter(|_| k.is_multiple_of(dec)) {
            c.row(sim.sample())?;
        }
        #[cfg(feature = "rerun")]
        if let Some(r) = recorder.as_mut().filter(|_| k.is_multiple_of(rec_dec)) {
            r.log(&sim)?;
        }
        if k == total_steps {
            break;
        }
        if let Err(e) = sim.step() {
            error = Some(e);
            break;
        }
        k += 1;
        if k.is_multiple_of(1000) {
            bar.set_position(k);
        }
    }
    let _ = rec_dec;
    bar.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    if let Some(c) = csv.as_mut() {
        c.flush()?;
    }
    #[cfg(feature = "rerun")]
    if let Some(r) = recorder {
        r.finish()?;
    }
    let mut metrics = acc.finish(RunInfo {
        steps: sim.steps(),
        dt_s: sim.dt_s(),
        sim_time_s: sim.time_s(),
        wall_time_s: wall,
        error: error.as_ref().map(|e| e.to_string()),
    });
    if let Some(l) = &laps {
        let (lap_metrics, with, without) = l.finish();
        metrics.energy_positive_laps = lap_metrics
            .iter()
            .rev()
            .find(|l| l.completed)
            .map(|l| l.discharged_ah <= 0.0);
        metrics.laps = lap_metrics;
        metrics.endurance_with_charging_min = with;
        metrics.endurance_without_charging_min = without;
    }
    if let Some(dir) = &opts.out_dir {
        metrics.write(&dir.join("metrics.json"))?;
    }
    Ok(RunOutcome { metrics, error })
}
