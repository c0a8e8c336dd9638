//! Paper 001's hover chain, endurance and battery sizing against the values re-derived in
//! docs/guide/src/reference.md (worked by hand) and the paper's own tables.

mod common;

use dronecoil::power::sizing::{
    self, best_endurance, closed_form_best_weight, endurance_at_weight, hover,
};
use dronecoil::power::vehicle_file::{SizingVehicle, air_density, air_viscosity};

fn vehicle(name: &str) -> SizingVehicle {
    SizingVehicle::load(&common::path(&format!("models/vehicles/{name}"))).unwrap()
}

fn close(name: &str, got: f64, want: f64, rel: f64) {
    assert!(
        (got / want - 1.0).abs() <= rel,
        "{name}: got {got}, want {want} (±{:.2} %)",
        rel * 100.0
    );
}

#[test]
fn mr1_every_intermediate_within_half_a_percent() {
    let v = vehicle("mr1_dji_s1000.toml");
    let h = hover(&v, v.weight_n());
    let tol = 0.005;
    close("T", h.thrust_per_rotor_n, 11.78, tol);
    close("v_i", h.induced_velocity_m_s, 6.49, tol);
    close("P_id", h.ideal_power_w, 76.5, tol);
    close("sigma", h.solidity, 0.0585, tol);
    close("theta75", h.theta75_rad, 0.1461, tol);
    close("k_tip", h.k_tip, 20.94, tol);
    close("V_tip BET", h.tip_speed_bet_m_s, 136.0, tol);
    close("V_tip", h.tip_speed_m_s, 57.65, tol);
    close("Omega", h.omega_rad_s, 302.6, tol);
    close("Re", h.reynolds, 56_880.0, tol);
    close("f", h.figure_of_merit, 0.604, tol);
    close("P_sh", h.shaft_power_w, 126.6, tol);
    close("Q", h.torque_nm, 0.418, tol);
    close("P_b", h.battery_power_w, 1493.9, tol);
    // And the paper's own printed value and measurement.
    close("P_b vs paper", h.battery_power_w, 1492.3, 0.005);
    close("P_b vs measured", h.battery_power_w, 1500.0, 0.01);
}

#[test]
fn mr6_power_and_endurance_within_half_a_percent() {
    let v = vehicle("mr6_dji_f550.toml");
    let r = sizing::report(&v);
    close("f", r.hover.figure_of_merit, 0.682, 0.005);
    close("eta_e", r.hover.drive_efficiency, 0.646, 0.005);
    close("P_b", r.hover.battery_power_w, 468.4, 0.005);
    close("t_f", r.endurance_min.unwrap(), 10.00, 0.005);
    // Table 4's other F550 rows, within 1 % of the paper's predictions.
    for (file, p, t) in [
        ("mr7_dji_f550.toml", 351.4, 13.45),
        ("mr8_dji_f550.toml", 432.2, 10.88),
        ("mr9_dji_f550.toml", 334.5, 14.15),
    ] {
        let r = sizing::report(&vehicle(file));
        close(file, r.hover.battery_power_w, p, 0.01);
        close(file, r.endurance_min.unwrap(), t, 0.01);
    }
}

#[test]
fn air_from_temperature_and_pressure_matches_the_paper() {
    // (°C, Pa, ρ, μ) quoted in paper 001 to four significant figures: agreement within one unit
    // of the fourth figure (Sutherland's law gives 1.8230e-5 and 1.8420e-5 at 22 and 26 °C where
    // the paper prints 1.822e-5 and 1.841e-5).
    for (t, p, rho, mu) in [
        (24.0, 100_877.0, 1.1827, 18.32e-6),
        (15.0, 98_460.0, 1.1904, 1.789e-5),
        (22.0, 98_650.0, 1.1644, 1.822e-5),
        (26.0, 97_903.0, 1.1401, 1.841e-5),
    ] {
        let r = air_density(t, p);
        assert!((r - rho).abs() <= 1e-4, "ρ at {t} °C: {r}, paper {rho}");
        let m = air_viscosity(t);
        assert!((m - mu).abs() <= 1e-8, "μ at {t} °C: {m}, paper {mu}");
    }
}

#[test]
fn battery_coefficients_follow_eqs_21_to_25() {
    let v = vehicle("mr5_unibo_mdv_x4.toml");
    let law = v.discharge_law().unwrap();
    close("delta", law.delta, 24.88, 0.0005);
    close("epsilon", law.epsilon, -1.0114, 0.0001);
    close("beta", law.beta, 0.9675, 0.0001);
}

#[test]
fn numeric_optimum_is_a_maximum_and_the_closed_form_is_near_it() {
    for (file, paper_w_be) in [
        ("mr6_dji_f550.toml", None),
        ("mr7_dji_f550.toml", None),
        ("mr8_dji_f550.toml", Some(48.14)),
        ("mr9_dji_f550.toml", Some(40.82)),
    ] {
        let v = vehicle(file);
        let b = best_endurance(&v).unwrap();
        let t = |w: f64| endurance_at_weight(&v, w).unwrap();
        for k in [0.95, 0.99, 1.01, 1.05] {
            assert!(
                t(b.weight_n * k) < b.endurance_min,
                "{file}: t_f({k}·W_be) is not lower"
            );
        }
        if let Some(w) = paper_w_be {
            close(&format!("{file} W_be vs paper"), b.weight_n, w, 0.02);
        }
        for (label, w_star) in [
            ("derived", b.closed_form_weight_n),
            ("as printed", b.closed_form_weight_as_printed_n),
        ] {
            let err = (w_star / b.weight_n - 1.0).abs();
            assert!(
                err < 0.15,
                "{file}: closed form ({label}) {w_star} vs {}",
                b.weight_n
            );
        }
    }
}

#[test]
fn closed_form_root_is_the_optimum_of_its_own_simplified_model() {
    // Eq. (29)'s assumptions: constant η_e, P_s = 0, V_tip = k_tip·v_i, V75 = 0.75·V_tip,
    // ε = −1, β = 1. Then t_f ∝ (W − W0)·f(Re(W)) / W^{3/2}: maximise it directly.
    let v = vehicle("mr8_dji_f550.toml");
    let f = &v.file;
    let (rho, mu) = f.atmosphere.density_viscosity();
    let n = f.vehicle.rotors as f64;
    let r = f.propeller.diameter_in * 0.0254 / 2.0;
    let a = std::f64::consts::PI * r * r;
    let h = hover(&v, v.weight_n());
    let (f0, f1, f2) = sizing::merit_coefficients(f.propeller.pitch_in / f.propeller.diameter_in);
    let w0 = v.empty_weight_n().unwrap();
    let g = |w: f64| {
        let vi = (w / (2.0 * rho * a * n)).sqrt();
        let re = rho * f.propeller.chord_75_m * 0.75 * h.k_tip * vi / mu;
        (w - w0) * (f0 + f1 * re + f2 * re * re) / w.powf(1.5)
    };
    let (mut lo, mut hi) = (w0 * 1.01, w0 * 6.0);
    for _ in 0..200 {
        let m1 = lo + (hi - lo) / 3.0;
        let m2 = hi - (hi - lo) / 3.0;
        if g(m1) < g(m2) {
            lo = m1;
        } else {
            hi = m2;
        }
    }
    let w_opt = 0.5 * (lo + hi);
    close(
        "derived closed form",
        closed_form_best_weight(&v, true).unwrap(),
        w_opt,
        1e-6,
    );
}
