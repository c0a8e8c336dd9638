//! With constant prescribed rotor thrusts and no ground effect, the rapier bench must follow
//! eqs. (17a, b) of paper 000, integrated here independently by classical RK4 with Table I's
//! m, J, c and D.

mod common;

const M: f64 = 7.0;
const J: f64 = 2.34;
const C: f64 = 1.0e-3; // N·s/m
const D: f64 = 0.1e-6; // N·m·s/rad
const L: f64 = 0.63;
const G: f64 = 9.81;

fn rhs(s: [f64; 4], f1: f64, f2: f64) -> [f64; 4] {
    let [_, vz, th, w] = s;
    let az = ((f1 + f2) * th.cos() - M * G - C * vz) / M;
    let aw = ((f1 - f2) * L - D * w) / J;
    [vz, az, w, aw]
}

fn rk4(mut s: [f64; 4], f1: f64, f2: f64, dt: f64, n: usize) -> Vec<[f64; 4]> {
    let mut out = vec![s];
    let add = |a: [f64; 4], b: [f64; 4], k: f64| {
        [
            a[0] + k * b[0],
            a[1] + k * b[1],
            a[2] + k * b[2],
            a[3] + k * b[3],
        ]
    };
    for _ in 0..n {
        let k1 = rhs(s, f1, f2);
        let k2 = rhs(add(s, k1, dt / 2.0), f1, f2);
        let k3 = rhs(add(s, k2, dt / 2.0), f1, f2);
        let k4 = rhs(add(s, k3, dt), f1, f2);
        for i in 0..4 {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        out.push(s);
    }
    out
}

#[test]
fn bench_follows_eq17_under_constant_thrust() {
    let world = common::load(
        "bench_hover_pitch.toml",
        &[
            ("vehicle.bench.start.z_m", "0.5"),
            ("vehicle.bench.aero.ground_effect.rotor1.model", "\"none\""),
            ("vehicle.bench.aero.ground_effect.rotor2.model", "\"none\""),
        ],
    );
    // Initial accelerations: z'' ≈ 0.06 m/s², θ'' ≈ 0.08 rad/s² (both < 0.5).
    let (f1, f2) = (34.70, 34.40);
    let mut sim = dronecoil::sim::Simulation::new(&world).unwrap();
    let bench = sim.vehicle_id("bench").unwrap();
    sim.prescribe_thrusts(bench, Some(&[f1, f2])).unwrap();
    let dt = world.spec.dt_s;
    let n = (2.0 / dt).round() as usize;
    let reference = rk4([0.5, 0.0, 0.0, 0.0], f1, f2, dt / 10.0, n * 10);
    let mut worst_z: f64 = 0.0;
    let mut worst_th: f64 = 0.0;
    for k in 1..=n {
        sim.step().unwrap();
        let s = common::bench_by_id(&sim, bench);
        let r = reference[k * 10];
        worst_z = worst_z.max((s.truth.z_m - r[0]).abs());
        worst_th = worst_th.max((s.truth.pitch_rad - r[2]).abs());
    }
    let end = reference[n * 10];
    assert!(
        end[0] - 0.5 > 0.05,
        "the test must move the bench: dz = {}",
        end[0] - 0.5
    );
    assert!(
        end[2] > 0.1,
        "the test must pitch the bench: θ = {}",
        end[2]
    );
    assert!(worst_z < 1e-3, "z differs from RK4 by {worst_z} m");
    assert!(worst_th < 1e-3, "θ differs from RK4 by {worst_th} rad");
}
