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
//! ## A short tour
//!
//! [`prelude`] holds what a first program needs: `use dronecoil::prelude::*;`. Every quantity
//! is in SI units, named by its suffix: `_m`, `_s`, `_rad`, `_m_s` (m/s), `_rad_s` (rad/s),
//! `_n` (N), `_w` (W), `_j` (J), `_a` (A), `_v` (V), `_ah` (Ah), `_ohm`, `_h` (H), `_hz`;
//! positions are in the world frame (z up), quaternions `[x, y, z, w]`.
//!
//! - **A world.** [`World::load`] reads a world file (`worlds/*.toml`, the user guide's
//!   schema) and [`World::from_spec`] validates one built in code: a [`WorldSpec::new`]
//!   (duration, s) with [`VehicleSpec::new`]`(name, urdf)` entries, static boxes
//!   ([`config::world::StaticBoxSpec::new`]) and coils ([`wpt::link::CoilWorldSpec`]: pads
//!   with their inverter, each vehicle's [`wpt::link::ReceiverSpec`] and
//!   [`power::onboard::BatteryWorldSpec`]) — every builder's defaults are the file form's.
//! - **A run.** [`io::run::run`] flies a world to its end and returns each vehicle's metrics
//!   ([`io::run::RunOutcome`]), writing CSV/JSON to [`io::run::RunOptions::out_dir`];
//!   [`io::sweep`] runs many on rayon.
//! - **A simulation by hand.** [`Simulation::new`], then [`Simulation::step`] (one physics
//!   step of [`Simulation::dt_s`], default 1 ms). Look a vehicle up once with
//!   [`Simulation::vehicle_id`] and use its [`VehicleId`] each step: read it with
//!   [`Simulation::vehicle_by_id`] (its sample, grouped: truth, reference, estimate, energy,
//!   air, navigation, rotors, link), fly it to a [`sim::MultirotorSetpoint`] or
//!   [`sim::BenchSetpoint`], or close your own loop with [`Simulation::command_rotor_speeds`] (rad/s) or
//!   [`Simulation::command_rotor_thrusts`] (N). Each command also takes the vehicle's name,
//!   looked up at every call.
//! - **Errors.** Every fallible call returns [`Result`]; an [`Error`] names the file, line and
//!   field at fault, or the time, body and quantity of a run that diverged.
//!
//! ```no_run
//! use dronecoil::prelude::*;
//! let quad = VehicleSpec::new("quad", "models/quadrotor.urdf")
//!     .with_start_position_m([0.0, 0.0, 1.0]);
//! let world = World::from_spec(WorldSpec::new(5.0).with_vehicle(quad), ".".as_ref())?;
//! let mut sim = Simulation::new(&world)?;
//! let id = sim.vehicle_id("quad")?;
//! let climb = MultirotorSetpoint { position_m: [0.0, 0.0, 1.5], yaw_rad: 0.0 };
//! sim.set_multirotor_setpoint(id, climb)?;
//! while sim.time_s() < 5.0 {
//!     sim.step()?;
//! }
//! let q = sim.vehicle_by_id(id).and_then(|v| v.as_multirotor()).expect("a multirotor");
//! let s = q.sample();
//! println!("z = {:.3} m, drawing {:.1} W", s.truth.position_m[2], s.energy.power_draw_w);
//! # Ok::<(), Error>(())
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
//! | batches | [`batch`]: n seeded copies of a world stepped together, observed by CSV column |
//! | entry | [`prelude`]: the first program's imports |
#![warn(missing_docs)]

// The README's and the guide's Rust snippets, compiled and run as doctests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeSnippets;
#[cfg(doctest)]
#[doc = include_str!("../docs/guide/src/library.md")]
struct LibraryChapterSnippets;

pub mod aero;
pub mod batch;
pub mod config;
pub mod control;
pub mod drive;
pub mod error;
pub mod estimate;
pub mod io;
pub mod power;
pub mod prelude;
pub mod sensors;
pub mod sim;
pub(crate) mod util;
pub mod wpt;

pub use batch::{BatchOptions, BatchSim, OnError};
pub use config::entry::VehicleSpec;
pub use config::world::{World, WorldSpec};
pub use error::{Error, Result};
pub use sim::{Simulation, Vehicle, VehicleId, VehicleKey};
