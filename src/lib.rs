//! # dronecoil
//!
//! A simulator of drones flying close to wireless-charging coils: URDF vehicles in rapier3d,
//! per-rotor ground effect found by ray casts, motor and current models, the controllers of
//! paper 000's 2-DOF bench, headless runs with CSV/JSON outputs and Rerun recordings.
//!
//! A run is [`world::World`] (a parsed, validated file) plus [`model::Model`] (URDF + sidecar)
//! → [`sim::Simulation`] (owns the rapier sets, exposes `step()`), driven by [`run::run`].
//!
//! ```no_run
//! use dronecoil::{model::Model, world::World, run::{run, RunOptions}};
//! let world = World::load("worlds/bench_hover_pitch.toml".as_ref())?;
//! let model = Model::load(&world.model_path())?;
//! let outcome = run(&world, &model, &RunOptions::default())?;
//! println!("{:?}", outcome.metrics.z_track_rmse_m);
//! # Ok::<(), dronecoil::error::Error>(())
//! ```

pub mod aero;
pub mod battery;
pub mod cli;
pub mod coil;
pub mod control;
pub mod error;
pub mod estimate;
pub mod identify;
pub mod inductance;
pub mod link;
pub mod lump;
pub mod model;
pub mod motor;
pub mod output;
pub mod quad;
#[cfg(feature = "rerun")]
pub mod record;
pub mod run;
pub mod sim;
pub mod sizing;
pub mod sweep;
pub mod toml_util;
pub mod vehicle;
pub mod world;
pub mod wpt;

pub use error::{Error, Result};
