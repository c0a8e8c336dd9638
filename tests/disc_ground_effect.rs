//! Ground effect over a rotor's whole disc: a quadrotor flown slowly across the 3 cm edge of a
//! raised plate sees each rotor's factor move in steps of one disc sample (1/7 of the change)
//! over about one rotor diameter, not in one jump.

mod common;

use dronecoil::World;
use dronecoil::sim::Simulation;

fn crossing(disc_rays: u32) -> (Vec<f64>, Vec<f64>) {
    let (x, f, _) = crossing_with(disc_rays, "");
    (x, f)
}

/// The crossing with `extra` in the vehicle's entry; also the body's x and the rangefinder's
/// validity at each step.
fn crossing_with(disc_rays: u32, extra: &str) -> (Vec<f64>, Vec<f64>, Vec<(f64, bool)>) {
    let src = format!(
        r#"duration_s = 14.0
[ground]
half_extent_m = 10.0
[[static_box]]
name = "plate"
center_m = [1.5, 0.0, 0.015]
size_m = [3.0, 3.0, 0.03]
[[vehicle]]
name = "quad"
model = "../models/quadrotor.urdf"
[vehicle.aero]
cutoff_height_m = 1.0
disc_rays = {disc_rays}
{extra}
[vehicle.trajectory]
start_hold_s = 2.0
waypoints = [
  {{ position_m = [-1.0, 0.0, 0.16], speed_m_s = 0.2 }},
  {{ position_m = [1.0, 0.0, 0.16], speed_m_s = 0.2 }},
]
"#
    );
    let world = World::from_source(&common::root().join("worlds").join("edge.toml"), &src)
        .expect("a valid world");
    let mut sim = Simulation::new(&world).expect("built");
    let quad = common::id(&sim, "quad");
    let (mut x, mut f, mut range) = (Vec::new(), Vec::new(), Vec::new());
    while sim.time_s() < 14.0 {
        sim.step().expect("steps");
        let s = common::multirotor_by_id(&sim, quad);
        let r = &s.rotors[0];
        x.push(r.hub_world_m[0]);
        f.push(r.ge_factor);
        if let Some(n) = s.nav {
            range.push((s.truth.position_m[0], n.range_valid));
        }
    }
    (x, f, range)
}

#[test]
fn the_rangefinder_drops_out_where_its_field_of_view_straddles_the_edge() {
    let (_, _, range) = crossing_with(7, "[vehicle.sensors.range]");
    // Its 27° cone from 0.16 m spans ±3.8 cm of the ground; the readings (20 ms late) are
    // valid away from the edge and missing over it.
    let valid_far = range
        .iter()
        .filter(|(x, _)| x.abs() > 0.2 && *x > -0.9 && *x < 0.9)
        .all(|(_, ok)| *ok);
    let dropped_at_edge = range.iter().any(|(x, ok)| x.abs() < 0.03 && !ok);
    let dropped_far = range
        .iter()
        .any(|(x, ok)| x.abs() > 0.1 && *x > -0.9 && !ok);
    assert!(valid_far, "valid readings away from the edge");
    assert!(dropped_at_edge, "a dropout over the edge");
    assert!(!dropped_far, "no dropout 10 cm and more from the edge");
}

#[test]
fn crossing_a_3_cm_edge_the_factor_moves_over_a_diameter_in_sample_steps() {
    let (x, f) = crossing(7);
    let diameter = 2.0 * 0.1524;
    // Well before and after the edge (at x = 0) the disc is over one surface.
    let mean_where = |lo: f64, hi: f64| {
        let v: Vec<f64> = x
            .iter()
            .zip(&f)
            .filter(|(xi, _)| **xi > lo && **xi < hi)
            .map(|(_, fi)| *fi)
            .collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let before = mean_where(-0.6, -0.3);
    let after = mean_where(0.3, 0.6);
    let total = after - before;
    assert!(
        total > 0.01,
        "the plate raises the factor: {before:.4} → {after:.4}"
    );
    let mut largest: f64 = 0.0;
    let (mut first, mut last) = (f64::NAN, f64::NAN);
    for k in 1..f.len() {
        if x[k].abs() > 0.5 {
            continue;
        }
        let step = f[k] - f[k - 1];
        largest = largest.max(step.abs());
        if step.abs() > 0.05 * total {
            if first.is_nan() {
                first = x[k];
            }
            last = x[k];
        }
    }
    // Each disc sample carries 1/7 of the factor. The vehicle climbs a little as its thrust grows
    // over the crossing, so the first samples' steps are a few per cent larger than the last's
    // (and than the mean one): 5 % is allowed for it.
    assert!(
        largest <= total / 7.0 * 1.05,
        "largest step {largest:.5} against 1/7 of {total:.5}"
    );
    let span = last - first;
    assert!(
        span > 0.5 * diameter && span < 1.5 * diameter,
        "the change spans {span:.3} m ({:.2} diameters)",
        span / diameter
    );
    // With the centre ray alone the same crossing is one step.
    let (x1, f1) = crossing(1);
    let jump = (1..f1.len())
        .filter(|k| x1[*k].abs() < 0.5)
        .map(|k| (f1[k] - f1[k - 1]).abs())
        .fold(0.0, f64::max);
    assert!(
        jump > 0.9 * total,
        "one ray: a jump of {jump:.5} of {total:.5}"
    );
}
