//! A caller's observer watches a run beside the built-in ones: told once at the start, at
//! every step from the start state to the world's duration (with the simulation's own clock),
//! once at the end — and it changes nothing the run computes.

mod common;

use dronecoil::Simulation;
use dronecoil::io::run::{Observer, RunOptions, run, run_observed};

#[derive(Default)]
struct Watch {
    starts: usize,
    steps: Vec<u64>,
    clock_off_s: f64,
    finishes: usize,
    z_max_m: f64,
}

impl Observer for Watch {
    fn start(&mut self, _sim: &Simulation) -> dronecoil::Result<()> {
        self.starts += 1;
        Ok(())
    }

    fn observe(&mut self, sim: &Simulation, step: u64) -> dronecoil::Result<()> {
        self.steps.push(step);
        self.clock_off_s = self
            .clock_off_s
            .max((sim.time_s() - step as f64 * sim.dt_s()).abs());
        self.z_max_m = self.z_max_m.max(common::bench(sim).truth.z_m);
        Ok(())
    }

    fn finish(&mut self, _sim: &Simulation) -> dronecoil::Result<()> {
        self.finishes += 1;
        Ok(())
    }
}

#[test]
fn a_callers_observer_sees_every_step_once_and_changes_nothing() {
    let world = common::load("bench_hover_pitch.toml", &[("duration_s", "0.5")]);
    let mut watch = Watch::default();
    let watched = run_observed(&world, &RunOptions::default(), &mut [&mut watch]).unwrap();
    assert!(watched.error.is_none());
    // 0.5 s at 1 ms: the start state and 500 steps.
    assert_eq!(watch.steps, (0..=500).collect::<Vec<u64>>());
    assert_eq!((watch.starts, watch.finishes), (1, 1));
    assert!(watch.clock_off_s < 1e-9, "{}", watch.clock_off_s);
    // The bench takes off from its 0.1 m start towards 0.3 m.
    assert!(watch.z_max_m > 0.1, "{}", watch.z_max_m);
    // Every vehicle metric (serialised as `metrics.json` holds it) is the same without it.
    let plain = run(&world, &RunOptions::default()).unwrap();
    let json = |o: &dronecoil::io::run::RunOutcome| serde_json::to_string(&o.vehicles).unwrap();
    assert_eq!(json(&plain), json(&watched));
}
