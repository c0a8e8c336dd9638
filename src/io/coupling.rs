//! The coupling curve over a world: its first transmitter and a vehicle's receiver, driven as the
//! world drives them (what `dronecoil coupling` prints and the Python package's `coupling()`
//! returns). The coil-level curve is [`crate::wpt::curve`].

use crate::config::world::World;
use crate::error::{Error, Result};
use crate::power::onboard::Onboard;
use crate::wpt::charger::{ChargerSpec, InverterSpec};
use crate::wpt::coil::Coil;
use crate::wpt::curve::{CouplingPoint, CurveDrive, coil_curve};
use serde::Serialize;

/// The coils and the drive of a curve.
#[derive(Debug, Clone, Serialize)]
pub struct CouplingCurve {
    /// The vehicle whose receiver was used.
    pub vehicle: String,
    /// The transmitter's coil name.
    pub transmitter: String,
    /// The receiver's coil name.
    pub receiver: String,
    /// Self-inductances, H.
    pub l1_h: f64,
    /// Receiver self-inductance, H.
    pub l2_h: f64,
    /// Quality factors at the operating frequency.
    pub q1: f64,
    /// Receiver quality factor.
    pub q2: f64,
    /// Operating frequency, Hz.
    pub frequency_hz: f64,
    /// The regulated drive (`[coil.inverter]`), if the world has one.
    pub inverter: Option<InverterSpec>,
    /// The receiver's charger on a regulated link.
    pub charger: Option<ChargerSpec>,
    /// The unregulated link's load, Ω, and drive voltage, V.
    pub load_ohm: Option<f64>,
    /// The transmitter's drive voltage on an unregulated link, V.
    pub drive_voltage_v: Option<f64>,
    /// One point per gap.
    pub points: Vec<CouplingPoint>,
}

/// The curve of `world`'s first transmitter and `vehicle`'s receiver (default: the first
/// vehicle with one) at each of `gaps_m`.
pub fn coupling_curve(
    world: &World,
    vehicle: Option<&str>,
    gaps_m: &[f64],
    offset_m: f64,
    tilt_rad: f64,
) -> Result<CouplingCurve> {
    let bad = |field: &str, m: String| Error::invalid(&world.path, field, m);
    let entry = match vehicle {
        Some(name) => world.vehicle(name).ok_or_else(|| {
            let known: Vec<&str> = world.vehicles.iter().map(|v| v.name.as_str()).collect();
            bad(
                "vehicle",
                format!("no vehicle `{name}` (known: {})", known.join(", ")),
            )
        })?,
        None => world
            .vehicles
            .iter()
            .find(|v| v.spec.receiver.is_some())
            .ok_or_else(|| bad("vehicle", "no vehicle has a [vehicle.receiver]".into()))?,
    };
    let receiver = entry.spec.receiver.as_ref().ok_or_else(|| {
        bad(
            "vehicle.receiver",
            format!("vehicle `{}` has no [vehicle.receiver]", entry.name),
        )
    })?;
    let spec = (world.spec.coil.as_ref()).ok_or_else(|| bad("coil", "no [coil]".into()))?;
    let t = (spec.transmitter.first())
        .ok_or_else(|| bad("coil.transmitter", "no [[coil.transmitter]]".into()))?;
    if !(offset_m.is_finite() && tilt_rad.is_finite()) {
        return Err(bad("offset_m", "offset and tilt must be finite".into()));
    }
    if let Some(g) = gaps_m.iter().find(|g| !g.is_finite() || **g <= 0.0) {
        return Err(bad(
            "gap_m",
            format!("gaps must be positive and finite, got {g}"),
        ));
    }
    let dir = world.base_dir();
    let tx = Coil::load(&dir.join(&t.file))?;
    let rx = Coil::load(&dir.join(&receiver.file))?;
    let charger = spec.inverter.map(|_| receiver.charger.unwrap_or_default());
    let drive = match (spec.inverter, charger) {
        (Some(inverter), Some(charger)) => CurveDrive::Regulated {
            inverter,
            charger,
            k_on: spec.k_on,
            battery: (entry.spec.battery.as_ref())
                .map(Onboard::from_spec)
                .and_then(|p| p.view(0.0)),
        },
        _ => CurveDrive::Unregulated {
            voltage_v: t.drive_voltage_v.unwrap_or(f64::NAN),
            load_ohm: receiver.load_ohm.unwrap_or(f64::NAN),
        },
    };
    let points = coil_curve(&tx, &rx, drive, gaps_m, offset_m, tilt_rad);
    Ok(CouplingCurve {
        vehicle: entry.name.clone(),
        transmitter: tx.spec.name.clone(),
        receiver: rx.spec.name.clone(),
        l1_h: tx.inductance_h,
        l2_h: rx.inductance_h,
        q1: tx.quality(),
        q2: rx.quality(),
        frequency_hz: tx.omega_rad_s / std::f64::consts::TAU,
        inverter: spec.inverter,
        charger,
        load_ohm: receiver.load_ohm,
        drive_voltage_v: t.drive_voltage_v,
        points,
    })
}
