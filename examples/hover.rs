//! A world built in code: one quadrotor hovering 1 m over the ground, stepped for 5 s, its state
//! printed once a second.
//!
//! `cargo run --release --example hover`

use dronecoil::{Simulation, VehicleSpec, World, WorldSpec};

fn main() -> Result<(), dronecoil::Error> {
    let mut quad = VehicleSpec::new("quad", "models/quadrotor.urdf");
    quad.start.position_m = Some([0.0, 0.0, 1.0]);
    quad.sensor.noise_std_a = 0.1;
    let spec = WorldSpec::new(5.0).with_vehicle(quad);
    let world = World::from_spec(spec, env!("CARGO_MANIFEST_DIR").as_ref())?;
    let mut sim = Simulation::new(&world)?;
    // Found once by name; read by its handle each second.
    let quad = sim.vehicle_id("quad")?;
    println!("   t s      z m   roll mrad  pitch mrad   P_draw W  rotor1 A (meas)");
    while sim.time_s() < 5.0 {
        for _ in 0..1000 {
            sim.step()?;
        }
        let Some(q) = sim.vehicle_by_id(quad).and_then(|v| v.as_multirotor()) else {
            unreachable!("the world has a multirotor named quad")
        };
        let s = q.sample();
        println!(
            "{:6.2} {:8.4} {:10.3} {:11.3} {:10.1} {:8.3} ({:.3})",
            s.t_s,
            s.truth.position_m[2],
            s.truth.rpy_rad[0] * 1e3,
            s.truth.rpy_rad[1] * 1e3,
            s.energy.power_draw_w,
            s.rotors[0].current_a,
            s.rotors[0].current_meas_a
        );
    }
    Ok(())
}
