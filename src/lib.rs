//! # dronecoil
//!
//! A simulator of drones flying close to wireless-charging coils: URDF vehicles in rapier3d —
//! paper 000's 2-DOF bench and multirotors with any number of rotors, many of them in one
//! world — per-rotor ground effect found by ray casts, motor and current models, the
//! current-based height estimator in the loop, coils with their mutual inductance, batteries,
//! headless runs with CSV/JSON outputs and Rerun recordings.
//!
//! A run is a [`World`] (a parsed, validated file, or a [`WorldSpec`] built in code) →
//! [`Simulation`] (owns the rapier world and the vehicles: `step()`, per-vehicle state,
//! setpoints and external rotor commands) → observers driven by [`io::run::run`].
//!
//! ```no_run
//! use dronecoil::{World, io::run::{run, RunOptions}};
//! let world = World::load("worlds/bench_hover_pitch.toml".as_ref())?;
//! let outcome = run(&world, &RunOptions::default())?;
//! let bench = outcome.vehicle("bench").and_then(|m| m.as_bench());
//! println!("{:?}", bench.map(|b| b.z_track_rmse_m));
//! # Ok::<(), dronecoil::Error>(())
//! ```
//!
//! ## Features
//!
//! The default build is the simulator alone (rapier3d, the models, the outputs as CSV and
//! JSON). Opt in to `rerun` for Rerun recordings (`io::record`, a 12–15 minute build of the
//! Rerun SDK), `plot` for PNG figures (`io::plot`) and `progress` for a terminal progress bar.
//! The `dronecoil` command line is the workspace's `cli/` crate.
//!
//! ## Layers
//!
//! Each module imports only those below it (`tests/layers.rs` checks it, and that no two files
//! import each other):
//!
//! | layer | modules |
//! |---|---|
//! | shared | [`error`], `util` (noise streams, hashing, TOML reading) |
//! | physics | [`drive`] (motor, ESC), [`aero`], [`control`], [`power`]; [`sensors`] over the drive |
//! | estimation and charging | [`estimate`] over the sensors; [`wpt`] over power |
//! | configuration | [`config`]: world files resolved into typed vehicle configs |
//! | simulation | [`sim`]: the rapier world, the vehicles' stages, the step |
//! | runs | [`io`]: the runner, outputs, sweeps, figures, the coupling curve over a world |
#![warn(missing_docs)]

pub mod aero;
pub mod config;
pub mod control;
pub mod drive;
pub mod error;
pub mod estimate;
pub mod io;
pub mod power;
pub mod sensors;
pub mod sim;
pub(crate) mod util;
pub mod wpt;

pub use config::entry::VehicleSpec;
pub use config::world::{World, WorldSpec};
pub use error::{Error, Result};
pub use sim::{Simulation, Vehicle, VehicleId, VehicleKey};
