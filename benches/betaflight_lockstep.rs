//! Lockstep throughput with Betaflight's SITL firmware in the loop: one iteration is one
//! physics step of `worlds/betaflight_hover_pad.toml` (125 µs of simulated time: one gyro and
//! PID cycle of the firmware at its default 8 kHz), the quadrotor hovering at the pad's gap,
//! the exchange with the firmware included. Real-time factor = iterations/s × 125 µs. Needs
//! the firmware (`scripts/betaflight/build.sh`); without it the benchmark says so and measures
//! nothing.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use dronecoil::control::betaflight::spec::DEFAULT_FIRMWARE;
use dronecoil::{Simulation, World};
use std::path::Path;

fn lockstep(c: &mut Criterion) {
    let root: &Path = env!("CARGO_MANIFEST_DIR").as_ref();
    if !root.join(DEFAULT_FIRMWARE).is_file() {
        eprintln!(
            "betaflight_lockstep: no firmware at {DEFAULT_FIRMWARE}: run scripts/betaflight/build.sh"
        );
        return;
    }
    std::env::set_current_dir(root).expect("the crate's folder");
    let world = World::load(&root.join("worlds/betaflight_hover_pad.toml")).expect("the world");
    let mut sim = Simulation::new(&world).expect("the firmware starts");
    // Take off and settle at the gap (8 s) before measuring.
    while sim.time_s() < 8.0 {
        sim.step().expect("a step");
    }
    let mut g = c.benchmark_group("betaflight");
    g.throughput(Throughput::Elements(1));
    g.bench_function("hover_pad_step", |b| {
        b.iter(|| sim.step().expect("a step"));
    });
    g.finish();
}

criterion_group!(benches, lockstep);
criterion_main!(benches);
