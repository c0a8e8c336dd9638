//! The [`Observer`] of a run: what the runner ([`crate::io::run`]) tells at the start, at
//! every step and at the end. The runner's own outputs are observers, and a caller can add one.

use crate::error::Result;
use crate::sim::Simulation;

/// Something that watches a run: told once before the first step, after every step, and once
/// at the end (whether the run completed or stopped with an error). The runner's own outputs
/// are observers — each vehicle's metrics, its CSV rows, the recording, the progress bar — and
/// [`crate::io::run::run_observed`] takes a caller's beside them. Its errors stop the run.
pub trait Observer {
    /// Before the first step.
    fn start(&mut self, _sim: &Simulation) -> Result<()> {
        Ok(())
    }
    /// At step `step` (the simulation's step count: 0 is the start state, then after each
    /// step, up to the world's duration).
    fn observe(&mut self, sim: &Simulation, step: u64) -> Result<()>;
    /// At the end: flush what is buffered.
    fn finish(&mut self, _sim: &Simulation) -> Result<()> {
        Ok(())
    }
}
