//! Step rate of `Simulation::step()`: one iteration is one step (1 ms of simulated time) of the
//! whole world. Figures in vehicle-steps per second = iterations/s × vehicles.
//!
//! - `bench_2dof/full_step`: paper 000's bench (bench_hover_pitch, estimator on);
//! - `quadrotor/full_step`: one quadrotor over a pad (quad_hover_pad), ground effect over each
//!   rotor's disc (7 rays); `quadrotor/disc_rays_1`: the same with the centre rays only;
//! - `quadrotor_wind_ekf/full_step`: the patrol in wind and turbulence on IMU, barometer,
//!   rangefinder and GNSS through the EKF (quad_patrol_wind);
//! - `fleet/quad_N`: N quadrotors hovering 3 m apart (noise and estimator on, wakes between
//!   vehicles evaluated), one thread; `fleet_no_wakes/quad_64`: the same without the wakes;
//! - `fleet_threads/quad_256`: the same with the per-vehicle stages on both cores;
//! - `copies/quad_N`: N independent one-quadrotor worlds stepped together on rayon (the design
//!   of the Python package's `BatchSim`).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dronecoil::config::entry::Grid;
use dronecoil::{Simulation, VehicleSpec, World, WorldSpec};
use rayon::prelude::*;
use std::hint::black_box;
use std::path::Path;

fn root() -> &'static Path {
    env!("CARGO_MANIFEST_DIR").as_ref()
}

fn fleet(n: u32) -> World {
    fleet_with(n, true)
}

fn fleet_with(n: u32, downwash: bool) -> World {
    let mut quad = VehicleSpec::new("quad", "models/quadrotor.urdf");
    quad.count = Some(n);
    quad.grid = Some(Grid::default_for(n));
    quad.start.position_m = Some([0.0, 0.0, 1.0]);
    quad.sensor.noise_std_a = 0.1;
    quad.estimator.enabled = true;
    quad.estimator.ceiling_m = 0.45;
    let mut spec = WorldSpec::new(1000.0).with_vehicle(quad);
    spec.ground.half_extent_m = 60.0;
    spec.downwash = downwash;
    World::from_spec(spec, root()).expect("fleet world")
}

fn warm(sim: &mut Simulation) {
    for _ in 0..500 {
        sim.step().expect("step");
    }
}

fn steps(c: &mut Criterion) {
    // The quadrotor charges through the regulated chain; its pack is made large enough that
    // the millions of steps criterion takes never empty it (the same code path).
    let big_pack = ("vehicle.quad.battery.capacity_ah", "1e6");
    for (group, name, world, extra) in [
        (
            "bench_2dof",
            "full_step",
            "worlds/bench_hover_pitch.toml",
            vec![],
        ),
        (
            "quadrotor",
            "full_step",
            "worlds/quad_hover_pad.toml",
            vec![big_pack],
        ),
        (
            "quadrotor",
            "disc_rays_1",
            "worlds/quad_hover_pad.toml",
            vec![big_pack, ("vehicle.quad.aero.disc_rays", "1")],
        ),
        (
            "quadrotor_wind_ekf",
            "full_step",
            "worlds/quad_patrol_wind.toml",
            vec![big_pack],
        ),
    ] {
        let mut overrides = vec![("duration_s".to_string(), "1000.0".to_string())];
        overrides.extend(extra.iter().map(|(k, v)| (k.to_string(), v.to_string())));
        let w = World::load_with_overrides(&root().join(world), &overrides).expect("world");
        let mut sim = Simulation::new(&w).expect("simulation");
        warm(&mut sim);
        let mut g = c.benchmark_group(group);
        g.throughput(Throughput::Elements(1));
        g.bench_function(name, |b| b.iter(|| black_box(sim.step()).expect("step")));
        g.finish();
    }
    let mut g = c.benchmark_group("fleet");
    for n in [1u32, 16, 64, 256] {
        let mut sim = Simulation::new(&fleet(n)).expect("simulation");
        warm(&mut sim);
        g.throughput(Throughput::Elements(u64::from(n)));
        g.bench_function(format!("quad_{n}"), |b| {
            b.iter(|| black_box(sim.step()).expect("step"))
        });
    }
    g.finish();
    let mut g = c.benchmark_group("fleet_no_wakes");
    let mut sim = Simulation::new(&fleet_with(64, false)).expect("simulation");
    warm(&mut sim);
    g.throughput(Throughput::Elements(64));
    g.bench_function("quad_64", |b| {
        b.iter(|| black_box(sim.step()).expect("step"))
    });
    g.finish();
    let mut g = c.benchmark_group("fleet_threads");
    let n = 256;
    let mut sim = Simulation::new(&fleet(n)).expect("simulation");
    sim.set_threads(2).expect("threads");
    warm(&mut sim);
    g.throughput(Throughput::Elements(u64::from(n)));
    g.bench_function(format!("quad_{n}"), |b| {
        b.iter(|| black_box(sim.step()).expect("step"))
    });
    g.finish();
    // The design of the Python package's BatchSim: n independent one-quadrotor worlds stepped
    // together on rayon (each pays rapier's per-world cost that a fleet world shares).
    let mut g = c.benchmark_group("copies");
    for n in [64usize, 256] {
        let one = fleet(1);
        let mut sims: Vec<Simulation> = (0..n)
            .map(|i| Simulation::new(&one.with_seed(i as u64)).expect("simulation"))
            .collect();
        sims.iter_mut().for_each(warm);
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("quad_{n}"), |b| {
            b.iter(|| {
                sims.par_iter_mut()
                    .try_for_each(|s| s.step())
                    .expect("step")
            })
        });
    }
    g.finish();
}

criterion_group!(benches, steps);
criterion_main!(benches);
