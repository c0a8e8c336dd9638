//! Step rate of the bench world's full loop: physics (rapier multibody), two rotor rays plus the
//! midpoint ray, ground effect, motors with their ESCs and the controllers, with every output and
//! the recording off. One iteration = one `Simulation::step()` (1 ms of simulated time).

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dronecoil::model::Model;
use dronecoil::sim::Simulation;
use dronecoil::world::World;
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

criterion_group!(benches, bench_step);
criterion_main!(benches);
