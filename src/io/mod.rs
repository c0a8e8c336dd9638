//! Inputs and outputs of runs: the runner, the observers (per-vehicle CSV from column tables,
//! metrics, the Rerun recording) and parameter sweeps on rayon.

#[cfg(feature = "rerun")]
pub mod blueprint;
pub mod columns;
pub mod csv;
#[cfg(feature = "cli")]
pub(crate) mod fonts;
pub mod metrics;
#[cfg(feature = "cli")]
pub mod plot;
#[cfg(feature = "rerun")]
pub mod record;
pub mod run;
pub mod sweep;
