//! The types a first program needs, in one import: `use dronecoil::prelude::*;`.
//!
//! - a world: [`World`] (a file, [`World::load`]) or a [`WorldSpec`] built in code with its
//!   [`VehicleSpec`]s, its [`StaticBoxSpec`]s and its coils ([`CoilWorldSpec`] with its
//!   [`TransmitterSpec`] pads and [`InverterSpec`]; a vehicle's [`ReceiverSpec`],
//!   [`ChargerSpec`] and [`BatteryWorldSpec`]);
//! - a run to the world's end with its outputs: [`run`] with [`RunOptions`], giving a
//!   [`RunOutcome`];
//! - or a [`Simulation`] stepped by hand: its [`Vehicle`]s found once by name as a
//!   [`VehicleId`], flown by [`MultirotorSetpoint`]/[`BenchSetpoint`] or by rotor commands;
//! - [`Error`] and [`Result`].

pub use crate::config::entry::VehicleSpec;
pub use crate::config::world::{StaticBoxSpec, World, WorldSpec};
pub use crate::error::{Error, Result};
pub use crate::io::run::{RunOptions, RunOutcome, run};
pub use crate::power::onboard::BatteryWorldSpec;
pub use crate::sim::{BenchSetpoint, MultirotorSetpoint, Simulation, Vehicle, VehicleId};
pub use crate::wpt::charger::{ChargerSpec, InverterSpec};
pub use crate::wpt::link::{CoilWorldSpec, ReceiverSpec, TransmitterSpec};
