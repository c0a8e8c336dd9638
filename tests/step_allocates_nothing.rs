//! The simulation loop allocates nothing per step of its own: a counting global allocator sees,
//! across a thousand steps of the bench world with the estimator and the observer on, exactly the
//! allocations of rapier's pipeline step on the same multibody alone (rapier 0.36 rebuilds the
//! multibody's LU factorisations every step — 8 small allocations for the bench).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct Counting;

// Counted per thread: the tests of this file run side by side, and each counts its own steps.
thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = COUNT.try_with(|c| c.set(c.get() + 1));
}

/// Allocations made by this thread so far.
fn allocations() -> usize {
    COUNT.try_with(Cell::get).unwrap_or(0)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations of 1000 rapier steps of the bench's (lumped) multibody alone.
fn rapier_alone(model: &dronecoil::config::model::Model) -> usize {
    use rapier3d::prelude::*;
    use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    w.integration_parameters.num_solver_iterations = 1;
    w.integration_parameters.max_ccd_substeps = 0;
    w.colliders
        .insert(ColliderBuilder::cuboid(3.0, 3.0, 0.05).translation(Vector::new(0.0, 0.0, -0.05)));
    let options = UrdfLoaderOptions {
        make_roots_fixed: true,
        rigid_body_blueprint: RigidBodyBuilder::dynamic().can_sleep(false),
        ..Default::default()
    };
    let robot = UrdfRobot::from_robot(&model.lumped, options, std::path::Path::new("."));
    let h = robot.insert_using_multibody_joints(
        &mut w.bodies,
        &mut w.colliders,
        &mut w.multibody_joints,
        UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
    );
    let step = |w: &mut PhysicsWorld| {
        for l in &h.links {
            let b = &mut w.bodies[l.body];
            b.reset_forces(false);
            b.add_force(Vector::new(0.0, 0.0, b.mass() * 9.81), true);
        }
        w.step();
    };
    for _ in 0..200 {
        step(&mut w);
    }
    let before = allocations();
    for _ in 0..1000 {
        step(&mut w);
    }
    allocations() - before
}

#[test]
fn a_thousand_steps_allocate_nothing_beyond_rapiers_own() {
    for feedback in ["\"truth\"", "\"estimate\""] {
        let world = common::load(
            "bench_hover_pitch.toml",
            &[
                ("vehicle.bench.control.feedback", feedback),
                ("vehicle.bench.sensor.noise_std_a", "0.1"),
            ],
        );
        let mut sim = dronecoil::sim::Simulation::new(&world).unwrap();
        // Past the take-off and the switch to the estimate (5 s).
        while sim.time_s() < 6.0 {
            sim.step().unwrap();
        }
        let before = allocations();
        for _ in 0..1000 {
            sim.step().unwrap();
        }
        let ours = allocations() - before;
        let rapier = rapier_alone(&world.vehicles[0].model);
        assert_eq!(
            ours, rapier,
            "{feedback}: {ours} allocations in 1000 steps, rapier alone makes {rapier}"
        );
    }
}

#[test]
fn quadrotor_steps_allocate_nothing_beyond_rapiers_own() {
    let world = common::load(
        "quad_hover_pad.toml",
        &[("vehicle.quad.sensor.noise_std_a", "0.1")],
    );
    let mut sim = dronecoil::sim::Simulation::new(&world).unwrap();
    for _ in 0..500 {
        sim.step().unwrap();
    }
    let before = allocations();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    let ours = allocations() - before;
    // rapier alone, one free body of the same mass held in hover.
    use rapier3d::prelude::*;
    let mut w = PhysicsWorld::new();
    w.gravity = Vector::new(0.0, 0.0, -9.81);
    w.integration_parameters.num_solver_iterations = 1;
    w.integration_parameters.max_ccd_substeps = 0;
    w.colliders.insert(ColliderBuilder::cuboid(3.0, 3.0, 0.05));
    let b = w.bodies.insert(
        RigidBodyBuilder::dynamic()
            .translation(Vector::new(0.0, 0.0, 1.0))
            .additional_mass(2.0),
    );
    let step = |w: &mut PhysicsWorld| {
        let body = &mut w.bodies[b];
        body.reset_forces(false);
        body.add_force(Vector::new(0.0, 0.0, 2.0 * 9.81), true);
        w.step();
    };
    for _ in 0..200 {
        step(&mut w);
    }
    let before = allocations();
    for _ in 0..1000 {
        step(&mut w);
    }
    let rapier = allocations() - before;
    assert_eq!(
        ours, rapier,
        "quadrotor: {ours} allocations in 1000 steps, rapier alone {rapier}"
    );
}

/// Allocations over 1000 steps of `world` after a 2 s take-off.
fn allocations_in_1000_steps(world: &dronecoil::World) -> usize {
    let mut sim = dronecoil::sim::Simulation::new(world).unwrap();
    while sim.time_s() < 2.0 {
        sim.step().unwrap();
    }
    let before = allocations();
    for _ in 0..1000 {
        sim.step().unwrap();
    }
    allocations() - before
}

#[test]
fn the_regulated_charging_chain_allocates_nothing_per_step() {
    // The bench charging its pack through the pad's regulated inverter: the same allocations
    // as the bench flying without any link (rapier's own), over the chain's evaluations.
    let count = |world: &str| {
        let world = common::load(world, &[("duration_s", "10")]);
        let n = allocations_in_1000_steps(&world);
        (n, rapier_alone(&world.vehicles[0].model))
    };
    let (ours, rapier) = count("bench_charge.toml");
    assert_eq!(
        ours, rapier,
        "bench_charge: {ours} allocations in 1000 steps, rapier alone {rapier}"
    );
}

#[test]
fn wind_sensors_filter_and_wakes_allocate_nothing() {
    let count = |world: &str, overrides: &[(&str, &str)]| {
        allocations_in_1000_steps(&common::load(world, overrides))
    };
    // The windy patrol on its sensors and filter against the still-air patrol on the truth: the
    // same one free body in cruise, so the same allocations (rapier's).
    let windy = count("quad_patrol_wind.toml", &[]);
    let still = count("quad_patrol.toml", &[]);
    assert_eq!(
        windy, still,
        "wind, sensors and the filter: {windy} against {still}"
    );
    // 64 quadrotors with the wakes between them evaluated, and without.
    let wakes = count("swarm_hover.toml", &[("downwash", "true")]);
    let none = count("swarm_hover.toml", &[("downwash", "false")]);
    assert_eq!(wakes, none, "the wakes: {wakes} against {none}");
}
