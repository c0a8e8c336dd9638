//! Wireless power: coils as parry polylines with their inductances (Neumann, Maxwell, the loop
//! vector potential), pose tables, the series–series resonant circuit, and the links between
//! the world's pads and each vehicle's receiver.

pub mod circuit;
pub mod coil;
pub mod inductance;
pub mod link;
pub mod map;
