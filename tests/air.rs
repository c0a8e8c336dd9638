//! Flight in real air: Dryden turbulence against MIL-F-8785C's intensities and scale lengths,
//! the tilt that holds a quadrotor in a steady wind against the closed-form force balance, and the
//! wake of a quadrotor above another against the momentum-theory jet.

mod common;

use dronecoil::World;
use dronecoil::aero::downwash::SPREAD;
use dronecoil::aero::wind::{Preset, Profile, Turbulence, WindSampler, WindSpec, mil_f_8785c};
use dronecoil::sim::Simulation;

/// Sample autocorrelation of `x` (zero-mean) at lag `k`, normalised by the variance.
fn autocorr(x: &[f64], var: f64, k: usize) -> f64 {
    let n = x.len() - k;
    x[..n].iter().zip(&x[k..]).map(|(a, b)| a * b).sum::<f64>() / (n as f64 * var)
}

/// The first lag (in samples) at which the autocorrelation falls to 1/e, interpolated.
fn e_folding_lag(x: &[f64], var: f64, max_lag: usize) -> f64 {
    let target = (-1.0f64).exp();
    let (mut lo, mut hi) = (0usize, max_lag);
    while hi - lo > 1 {
        let mid = (lo + hi) / 2;
        if autocorr(x, var, mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let (a, b) = (autocorr(x, var, lo), autocorr(x, var, hi));
    lo as f64 + (a - target) / (a - b)
}

#[test]
fn dryden_turbulence_has_the_specifications_intensities_and_scale_lengths() {
    // A vehicle held at 1.5 m (below 10 ft: the values of 10 ft) in a 6 m/s mean wind under the
    // moderate preset; 20 000 s sampled at 100 Hz.
    let spec = WindSpec {
        speed_m_s: 6.0,
        reference_height_m: 6.096,
        direction_rad: 0.7,
        profile: Profile::Uniform,
        turbulence: Some(Turbulence::Preset(Preset::Moderate)),
        gusts: Vec::new(),
    };
    let height = 1.5;
    let p = mil_f_8785c(height, Preset::Moderate.w20_m_s());
    let mut w = WindSampler::new(&spec, 42, "quad");
    let (dt, n) = (0.01, 2_000_000);
    let mut series = [vec![0.0; n], vec![0.0; n], vec![0.0; n]];
    for k in 0..n {
        let s = w.sample(k as f64 * dt, dt, height, [0.0; 3]);
        for (axis, x) in series.iter_mut().enumerate() {
            x[k] = s.turbulence_uvw_m_s[axis];
        }
        // The total is the mean plus the turbulence (no gusts here).
        let mean = spec.mean_m_s(height);
        assert!((s.total_m_s[2] - mean[2] - s.turbulence_m_s[2]).abs() < 1e-12);
    }
    // Dryden's autocorrelations: u e^(−ξ/L) falls to 1/e at ξ = L; v and w
    // (1 − ξ/2L)e^(−ξ/L) at ξ = 0.6245·L.
    let x_e = [1.0, 0.624_5, 0.624_5];
    for axis in 0..3 {
        let x = &series[axis];
        let mean = x.iter().sum::<f64>() / n as f64;
        let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
        let sigma = var.sqrt();
        assert!(
            (sigma / p.sigma_m_s[axis] - 1.0).abs() < 0.10,
            "axis {axis}: σ {sigma:.4} against {:.4}",
            p.sigma_m_s[axis]
        );
        let max_lag = (4.0 * p.length_m[axis] / 6.0 / dt) as usize;
        let lag = e_folding_lag(x, var, max_lag) * dt;
        let length = 6.0 * lag / x_e[axis];
        assert!(
            (length / p.length_m[axis] - 1.0).abs() < 0.20,
            "axis {axis}: L {length:.3} m against {:.3} m",
            p.length_m[axis]
        );
    }
}

/// A quadrotor holding `z_m` at the origin in the world's wind, truth feedback.
fn hover_world(wind: &str, vehicles: &str, duration_s: f64) -> World {
    let src = format!(
        "duration_s = {duration_s}\nseed = 5\n{wind}\n[ground]\nhalf_extent_m = 30.0\n{vehicles}"
    );
    World::from_source(&common::root().join("worlds").join("air_test.toml"), &src)
        .expect("a valid world")
}

fn quad(name: &str, z_m: f64, x_m: f64) -> String {
    format!(
        "[[vehicle]]\nname = \"{name}\"\nmodel = \"../models/quadrotor.urdf\"\nstart = {{ position_m = [{x_m}, 0.0, {z_m}] }}\n[vehicle.aero]\ncutoff_height_m = 1.0\n"
    )
}

#[test]
fn a_quadrotor_in_a_steady_wind_settles_at_the_force_balance_tilt() {
    let u = 5.0;
    let world = hover_world(
        &format!("[wind]\nspeed_m_s = {u}\nprofile = {{ law = \"uniform\" }}"),
        &quad("quad", 10.0, 0.0),
        30.0,
    );
    let entry = world.vehicle("quad").expect("the quadrotor");
    let model = &entry.model;
    let d = model.drag;
    let prop = model.rotors[0].propeller;
    let n = model.rotors.len() as f64;
    let mut sim = Simulation::new(&world).expect("built");
    let quad = common::id(&sim, "quad");
    let weight = sim.vehicle_weight_n(sim.vehicle_by_id(quad).expect("quad"));
    let rho = world.spec.air_density_kg_m3;
    let mut pitch_sum = 0.0;
    let mut count = 0.0;
    while sim.time_s() < 30.0 {
        sim.step().expect("steps");
        if sim.time_s() > 20.0 {
            pitch_sum += common::multirotor_by_id(&sim, quad).truth.rpy_rad[1];
            count += 1.0;
        }
    }
    let pitch = pitch_sum / count;
    // The closed form: at rest in a wind U along +x, pitched by θ (body z = (sin θ, 0, cos θ)),
    // each of n rotors at ω gives T = C_F ω² along its axis less ω·k_z·v_⊥ along it and
    // −ω·k_d·v_∥ in its plane, for the air-relative velocity v = (−U, 0, 0); the body's drag is
    // −½ρ(C_D A)_j|v|v_j in body axes. Solve x and z for (θ, ω) by Newton's method.
    let residual = |theta: f64, w: f64| -> [f64; 2] {
        let (s, c) = theta.sin_cos();
        let zb = [s, 0.0, c];
        let xb = [c, 0.0, -s];
        let v = [-u, 0.0, 0.0];
        let v_perp = v[0] * zb[0];
        let v_par = [v[0] - v_perp * zb[0], 0.0, -v_perp * zb[2]];
        let thrust = prop.c_f * w * w - d.rotor_inflow_n_s2_m_rad * w * v_perp;
        let rotor = [
            n * (thrust * zb[0] - d.rotor_drag_n_s2_m_rad * w * v_par[0]),
            n * (thrust * zb[2] - d.rotor_drag_n_s2_m_rad * w * v_par[2]),
        ];
        // Body drag in body axes, back to the world.
        let vb = [v[0] * xb[0], v[0] * zb[0]];
        let q = -0.5 * rho * u;
        let fb = [
            q * d.body_cd_area_m2[0] * vb[0],
            q * d.body_cd_area_m2[2] * vb[1],
        ];
        [
            rotor[0] + fb[0] * xb[0] + fb[1] * zb[0],
            rotor[1] + fb[0] * xb[2] + fb[1] * zb[2] - weight,
        ]
    };
    let (mut theta, mut w) = (0.0, (weight / n / prop.c_f).sqrt());
    for _ in 0..50 {
        let r = residual(theta, w);
        let h = 1e-7;
        let rt = residual(theta + h, w);
        let rw = residual(theta, w + h);
        let j = [
            [(rt[0] - r[0]) / h, (rw[0] - r[0]) / h],
            [(rt[1] - r[1]) / h, (rw[1] - r[1]) / h],
        ];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        theta -= (j[1][1] * r[0] - j[0][1] * r[1]) / det;
        w -= (-j[1][0] * r[0] + j[0][0] * r[1]) / det;
    }
    assert!(
        theta < -0.05,
        "the vehicle leans into the wind: θ = {theta}"
    );
    assert!(
        (pitch / theta - 1.0).abs() < 0.02,
        "pitch {pitch:.5} rad against the force balance's {theta:.5} rad"
    );
}

#[test]
fn a_quadrotor_below_another_flies_in_its_wake_and_works_harder() {
    // 5 m below: a wake of about 3.7 m/s, which the lower vehicle can still hover in (1 m below,
    // 7.6 m/s of wake would take more thrust than its controller may ask, and it sinks out of it).
    let dz = 5.0;
    let world = hover_world(
        "",
        &(quad("top", 10.0, 0.0) + &quad("low", 10.0 - dz, 0.0)),
        8.0,
    );
    let alone = hover_world("", &quad("low", 10.0 - dz, 0.0), 8.0);
    let run = |w: &World| {
        let mut sim = Simulation::new(w).expect("built");
        let low = common::id(&sim, "low");
        let (mut wake, mut omega, mut k) = (0.0, 0.0, 0.0);
        while sim.time_s() < 8.0 {
            sim.step().expect("steps");
            if sim.time_s() > 5.0 {
                let s = common::multirotor_by_id(&sim, low);
                wake += s.air.downwash_m_s;
                omega += s.rotors.iter().map(|r| r.omega_rad_s).sum::<f64>() / 4.0;
                k += 1.0;
            }
        }
        let low = common::multirotor(&sim, "low");
        assert!(
            (low.truth.position_m[2] - (10.0 - dz)).abs() < 0.05,
            "it holds its height"
        );
        (
            wake / k,
            omega / k,
            sim.vehicle_weight_n(sim.vehicle("low").expect("low")),
        )
    };
    let (wake, omega, weight) = run(&world);
    let (wake_alone, omega_alone, _) = run(&alone);
    assert_eq!(wake_alone, 0.0);
    // The jet's centreline 5 m down (hub centroid to hub centroid): U_c = √(2T/ρπb²), b = R_eff + 0.113·Δz, T the upper vehicle's weight.
    let rho = world.spec.air_density_kg_m3;
    let r_eff = (4.0 * 0.1524f64.powi(2)).sqrt();
    let b = r_eff + SPREAD * dz;
    let u_c = (2.0 * weight / (rho * std::f64::consts::PI * b * b)).sqrt();
    assert!(
        (wake / u_c - 1.0).abs() < 0.03,
        "downwash {wake:.3} m/s against the jet's {u_c:.3} m/s"
    );
    // In a wake of several m/s the rotors lose thrust through their axial inflow: the lower
    // vehicle spins them faster to hold its height.
    assert!(
        omega > omega_alone * 1.05,
        "rotor speed {omega:.1} rad/s under the wake against {omega_alone:.1} rad/s alone"
    );
}
