//! Step rate of the full loop, every output and the recording off. One iteration = one
//! `Simulation::step()` (1 ms of simulated time).
//! - `bench_2dof/full_step`: the Fig. 7 world — rapier multibody, two rotor rays plus the midpoint
//!   ray, ground effect, two motors with their ESCs, the current estimator (RLS), controllers.
//! - `quadrotor/full_step`: the hover-pad world — one free body, five rays, four motors, the
//!   four-rotor estimator, the cascaded controller, battery, and the coil link at 100 Hz from the
//!   pose table.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dronecoil::config::model::Model;
use dronecoil::config::world::World;
use dronecoil::sim::Simulation;
use std::path::Path;

fn bench_step(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let world = World::load_with_overrides(
        &root.join("worlds/bench_hover_pitch.toml"),
        &[("duration_s".into(), "1e9".into())],
    )
    .expect("world");
    let model = Model::load(&world.model_path()).expect("model");
    let mut sim = Simulation::new(&world, &model).expect("simulation");
    // Settle into hover first so the benchmark measures the steady loop.
    for _ in 0..5000 {
        sim.step().expect("step");
    }
    let mut group = c.benchmark_group("bench_2dof");
    group.throughput(Throughput::Elements(1));
    group.bench_function("full_step", |b| b.iter(|| sim.step().expect("step")));
    group.finish();
}

fn quad_step(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let world = World::load_with_overrides(
        &root.join("worlds/quad_hover_pad.toml"),
        &[
            ("duration_s".into(), "1e9".into()),
            ("trajectory.start_hold_s".into(), "1e9".into()),
        ],
    )
    .expect("world");
    let model = Model::load(&world.model_path()).expect("model");
    let mut sim = Simulation::new(&world, &model).expect("simulation");
    for _ in 0..5000 {
        sim.step().expect("step");
    }
    let mut group = c.benchmark_group("quadrotor");
    group.throughput(Throughput::Elements(1));
    group.bench_function("full_step", |b| b.iter(|| sim.step().expect("step")));
    group.finish();
}

criterion_group!(benches, bench_step, quad_step);
criterion_main!(benches);
