//! A user's own controller on the rotor speeds flies the quadrotor down onto the charging height
//! over a pad: the built-in controller is off (`command_rotor_speeds`), the program reads the
//! vehicle's state each millisecond and closes an altitude PD plus attitude PDs itself, mixing
//! them to the four rotors. The pad's inverter regulates its current while the receiver's
//! charger fills the quadrotor's pack (an equivalent-circuit 4S pack); the coupling, the power
//! into the pack and the charger's mode are printed as it goes.
//!
//! `cargo run --release --example own_controller`

use dronecoil::config::world::StaticBoxSpec;
use dronecoil::power::onboard::BatteryWorldSpec;
use dronecoil::wpt::charger::{ChargerSpec, InverterSpec};
use dronecoil::wpt::link::{CoilWorldSpec, ReceiverSpec, TransmitterSpec};
use dronecoil::{Simulation, VehicleId, VehicleSpec, World, WorldSpec};

fn main() -> Result<(), dronecoil::Error> {
    let root: &std::path::Path = env!("CARGO_MANIFEST_DIR").as_ref();
    // One pad on a 3 cm slab, the paper's coil pair; its inverter on a 48 V bus regulates the
    // current, energised from k = 0.05.
    let coil = CoilWorldSpec::regulated(InverterSpec::new().with_bus_voltage_v(48.0))
        .with_k_on(0.05)
        .with_transmitter(
            TransmitterSpec::new("pad", "models/coils/paper_tx.toml", [0.0, 0.0, 0.015])
                .with_housing_thickness_m(0.03),
        );
    // A quadrotor 0.6 m above it, its receiver on the `receiver` link charging a half-full
    // 4S 5.2 Ah equivalent-circuit pack.
    let quad = VehicleSpec::new("quad", "models/quadrotor.urdf")
        .with_start_position_m([0.0, 0.0, 0.6])
        .with_receiver(
            ReceiverSpec::new("models/coils/paper_rx.toml", "receiver")
                .with_charger(ChargerSpec::new()),
        )
        .with_battery(BatteryWorldSpec::circuit(4, 5.2).with_initial_soc(0.5));
    let spec = WorldSpec::new(12.0)
        .with_vehicle(quad)
        .with_static_box(StaticBoxSpec::new(
            "slab",
            [0.0, 0.0, 0.015],
            [0.7, 0.7, 0.03],
        ))
        .with_coil(coil);
    let world = World::from_spec(spec, root)?;
    let mut sim = Simulation::new(&world)?;
    // Found once by name; commanded and read by its handle every step.
    let id = sim.vehicle_id("quad")?;

    // The user's controller: nominal mass and inertia, hub positions and propeller constant of
    // models/quadrotor.urdf and its sidecar.
    let (m, g, j, a, c_f) = (2.0, 9.81, 0.0252, 0.1767767, 1.8054e-5);
    let target_z: f64 = 0.155; // body origin for a 0.1 m coil gap
    let mut omega = [0.0; 4];
    let mut integral = 0.0;
    println!("   t s      z m    gap m       k  P_pack W  charger");
    while sim.time_s() < 12.0 {
        let Some(q) = sim.vehicle_by_id(id).and_then(|v| v.as_multirotor()) else {
            unreachable!("the world has a multirotor named quad")
        };
        let s = q.sample().clone();
        // Altitude: PID (triple pole at −3 rad/s) around the hover thrust — the integral takes up
        // the ground effect's extra thrust near the pad; descend gently.
        let z_ref = target_z.max(0.6 - 0.1 * s.t_s);
        let (wz, wa) = (3.0, 15.0);
        let e = z_ref - s.truth.position_m[2];
        integral += e * 1e-3;
        let thrust = m
            * (g + 3.0 * wz * wz * e - 3.0 * wz * s.truth.velocity_m_s[2]
                + wz * wz * wz * integral);
        // Roll and pitch to zero; position held by leaning (a small outer loop).
        let roll_ref = 0.2 * s.truth.position_m[1] + 0.3 * s.truth.velocity_m_s[1];
        let pitch_ref = -0.2 * s.truth.position_m[0] - 0.3 * s.truth.velocity_m_s[0];
        let tx =
            j * (wa * wa * (roll_ref - s.truth.rpy_rad[0]) - 2.0 * wa * s.truth.rates_rad_s[0]);
        let ty =
            j * (wa * wa * (pitch_ref - s.truth.rpy_rad[1]) - 2.0 * wa * s.truth.rates_rad_s[1]);
        // Mix to rotors at (±a, ±a): 1 (+,+), 2 (−,+), 3 (−,−), 4 (+,−); yaw left to drift.
        let f = [
            thrust / 4.0 + tx / (4.0 * a) - ty / (4.0 * a),
            thrust / 4.0 + tx / (4.0 * a) + ty / (4.0 * a),
            thrust / 4.0 - tx / (4.0 * a) + ty / (4.0 * a),
            thrust / 4.0 - tx / (4.0 * a) - ty / (4.0 * a),
        ];
        for (w, f) in omega.iter_mut().zip(f) {
            *w = (f.max(0.0) / c_f).sqrt();
        }
        sim.command_rotor_speeds(id, &omega)?;
        sim.step()?;
        if sim.steps() % 1000 == 0 {
            let (gap_m, k, p_w, mode) = q_link(&sim, id);
            println!(
                "{:6.2} {:8.4} {:8.4} {:7.4} {:9.1}  {mode}",
                s.t_s, s.truth.position_m[2], gap_m, k, p_w
            );
        }
    }
    let s = sim
        .vehicle_by_id(id)
        .and_then(|v| v.link().copied())
        .unwrap_or_default();
    assert!(
        (s.gap_m - 0.1).abs() < 0.005,
        "the user's controller should hold the 0.1 m gap, got {}",
        s.gap_m
    );
    Ok(())
}

/// The link's gap, k, power into the pack and the charger's mode.
fn q_link(sim: &Simulation, id: VehicleId) -> (f64, f64, f64, String) {
    sim.vehicle_by_id(id)
        .and_then(|v| v.link())
        .map_or((f64::NAN, 0.0, 0.0, String::new()), |l| {
            let mode = l
                .chain
                .map(|c| format!("{:?}", c.charger_mode))
                .unwrap_or_default();
            (l.gap_m, l.k.abs(), l.power.load_w, mode)
        })
}
