//! The coupling curve: k, M and η_max of a world's first transmitter and a vehicle's receiver
//! over a range of gaps at a fixed offset and tilt, and — on a regulated link — the chain's
//! steady operating point at each (what `dronecoil coupling` prints and the Python package's
//! `coupling()` returns).

use super::charger::{BatteryView, ChainSample, ChargerSpec, CoilData, InverterSpec, PadState};
use super::circuit;
use super::coil::{Coil, mutual, pose};
use crate::config::world::World;
use crate::error::{Error, Result};
use crate::power::onboard::Onboard;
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

/// One gap of a curve.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CouplingPoint {
    /// Gap between the coils' mid-planes, m.
    pub gap_m: f64,
    /// Lateral offset along the transmitter's x axis, m.
    pub offset_m: f64,
    /// Tilt of the receiver about its y axis, rad.
    pub tilt_rad: f64,
    /// Mutual inductance, H (signed).
    pub mutual_h: f64,
    /// |k|.
    pub k: f64,
    /// The largest efficiency at any load (series–series), 0–1.
    pub eta_max: f64,
    /// Power into the load (unregulated) or into the battery (regulated), W.
    pub p_load_w: f64,
    /// Unregulated: the load that gives η_max, Ω.
    pub optimal_load_ohm: Option<f64>,
    /// Unregulated: the efficiency at the receiver's load, 0–1.
    pub eta_at_load: Option<f64>,
    /// Regulated: the chain's operating point.
    pub chain: Option<ChainSample>,
    /// Regulated: battery power over bus power, 0–1.
    pub eta_chain: Option<f64>,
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
    let (q1, q2) = (tx.quality(), rx.quality());
    let l12 = (tx.inductance_h * rx.inductance_h).sqrt();
    let charger = spec.inverter.map(|_| receiver.charger.unwrap_or_default());
    let pack = entry.spec.battery.as_ref().map(Onboard::from_spec);
    let points = gaps_m
        .iter()
        .map(|&gap_m| {
            let m = mutual(&tx, &rx, &pose(gap_m, offset_m, tilt_rad));
            let k = (m / l12).abs();
            let mut p = CouplingPoint {
                gap_m,
                offset_m,
                tilt_rad,
                mutual_h: m,
                k,
                eta_max: circuit::eta_max(k, q1, q2),
                p_load_w: 0.0,
                optimal_load_ohm: None,
                eta_at_load: None,
                chain: None,
                eta_chain: None,
            };
            if let (Some(inv), Some(ch)) = (spec.inverter, charger) {
                let s = regulated_point(inv, ch, spec.k_on, pack.as_ref(), &tx, &rx, m);
                p.p_load_w = s.p_battery_in_w;
                p.eta_chain = Some(if s.p_bus_w > 0.0 {
                    s.p_battery_in_w / s.p_bus_w
                } else {
                    0.0
                });
                p.chain = Some(s);
            } else {
                let out = circuit::solve(
                    &[circuit::Drive {
                        mutual_h: m,
                        voltage_v: t.drive_voltage_v.unwrap_or(f64::NAN),
                        r1_ohm: tx.spec.resistance_ohm,
                    }],
                    rx.omega_rad_s,
                    rx.spec.resistance_ohm,
                    receiver.load_ohm.unwrap_or(f64::NAN),
                );
                p.p_load_w = out.load_w;
                p.eta_at_load = Some(out.efficiency);
                p.optimal_load_ohm = Some(circuit::optimal_load(rx.spec.resistance_ohm, k, q1, q2));
            }
            p
        })
        .collect();
    Ok(CouplingCurve {
        vehicle: entry.name.clone(),
        transmitter: tx.spec.name.clone(),
        receiver: rx.spec.name.clone(),
        l1_h: tx.inductance_h,
        l2_h: rx.inductance_h,
        q1,
        q2,
        frequency_hz: tx.omega_rad_s / std::f64::consts::TAU,
        inverter: spec.inverter,
        charger,
        load_ohm: receiver.load_ohm,
        drive_voltage_v: t.drive_voltage_v,
        points,
    })
}

/// The regulated chain's steady operating point at mutual inductance `m_h` (after its soft
/// start), charging `pack` at rest (a pack at its nominal 3.7 V a cell when none is given).
fn regulated_point(
    inv: InverterSpec,
    charger: ChargerSpec,
    k_on: f64,
    pack: Option<&Onboard>,
    tx: &Coil,
    rx: &Coil,
    m_h: f64,
) -> ChainSample {
    use super::charger::RegulatedChain;
    let data = CoilData::from;
    let view = pack.and_then(|p| p.view(0.0)).unwrap_or(BatteryView {
        source_v: 14.8,
        ocv_v: 14.8,
        r0_ohm: 0.05,
        load_a: 0.0,
        cells_series: 4,
    });
    let k = m_h / (tx.inductance_h * rx.inductance_h).sqrt();
    let mut chain = RegulatedChain::new(inv, charger, k_on, 1);
    let mut s = ChainSample::default();
    for _ in 0..3 {
        s = chain.evaluate(
            &[m_h],
            &[k],
            &[data(tx)],
            &[0.0],
            &data(rx),
            &view,
            inv.soft_start_s,
        );
    }
    s
}

impl CouplingPoint {
    /// The pad's state at this point (off on an unregulated link).
    pub fn pad_state(&self) -> PadState {
        self.chain.map_or(PadState::Off, |c| c.pad_state)
    }
}
