//! A fleet: sixteen quadrotors in a 4 × 4 grid, 3 m apart, hover for 10 s on both cores, then
//! each one's energy is read back from the run's metrics.
//!
//! `cargo run --release --example fleet`

use dronecoil::config::entry::Grid;
use dronecoil::io::run::{RunOptions, run};
use dronecoil::{VehicleSpec, World, WorldSpec};

fn main() -> Result<(), dronecoil::Error> {
    let mut quad = VehicleSpec::new("quad", "models/quadrotor.urdf");
    quad.count = Some(16);
    quad.grid = Some(Grid {
        spacing_m: [3.0, 3.0],
        columns: 4,
    });
    quad.start.position_m = Some([0.0, 0.0, 1.0]);
    quad.sensor.noise_std_a = 0.1;
    let mut spec = WorldSpec::new(10.0).with_vehicle(quad);
    spec.ground.half_extent_m = 20.0;
    let world = World::from_spec(spec, env!("CARGO_MANIFEST_DIR").as_ref())?;
    let out = run(
        &world,
        &RunOptions {
            threads: 0,
            ..Default::default()
        },
    )?;
    println!(
        "{} vehicles, {:.0} vehicle-steps/s, {} contacts",
        out.vehicles.len(),
        out.metrics.vehicle_steps_per_second,
        out.metrics.collisions.len()
    );
    for (name, m) in &out.vehicles {
        if let Some(q) = m.as_multirotor() {
            println!(
                "  {name:<7} {:8.1} J drawn   position RMSE {:.3} mm",
                q.energy_drawn_j,
                q.position_track_rmse_m.unwrap_or(f64::NAN) * 1e3
            );
        }
    }
    println!(
        "fleet: {:.1} kJ drawn",
        out.metrics.fleet.energy_drawn_j / 1e3
    );
    Ok(())
}
