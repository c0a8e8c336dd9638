//! Bad vehicle files give clear messages naming the field; a propeller outside the fits' range
//! is a warning, not a refusal.

#[path = "../../tests/common.rs"]
mod common;

use dronecoil::power::vehicle_file::SizingVehicle;
use std::process::Command;

fn with(text: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("v.toml");
    std::fs::write(&p, text).unwrap();
    (dir, p)
}

fn base() -> String {
    std::fs::read_to_string(common::path("models/vehicles/mr6_dji_f550.toml")).unwrap()
}

#[test]
fn missing_field_is_named() {
    let (_d, p) = with(&base().replace("rotors = 6\n", ""));
    let e = SizingVehicle::load(&p).unwrap_err().to_string();
    assert!(e.contains("v.toml") && e.contains("rotors"), "{e}");
}

#[test]
fn negative_chord_is_named_with_its_line() {
    let text = base().replace("mean_chord_m = 0.0176", "mean_chord_m = -0.0176");
    let line = text
        .lines()
        .position(|l| l.contains("mean_chord_m"))
        .unwrap()
        + 1;
    let (_d, p) = with(&text);
    let e = SizingVehicle::load(&p).unwrap_err().to_string();
    assert!(
        e.contains(&format!("v.toml:{line}")) && e.contains("propeller.mean_chord_m"),
        "{e}"
    );
}

#[test]
fn pitch_over_diameter_outside_the_fit_warns() {
    let (_d, p) = with(&base().replace("pitch_in = 4.5", "pitch_in = 6.0"));
    let v = SizingVehicle::load(&p).unwrap();
    assert!(
        v.warnings.iter().any(|w| w.contains("Γ/D")),
        "{:?}",
        v.warnings
    );
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["sizing", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("warning"));
}

#[test]
fn malformed_file_names_its_line_through_the_cli() {
    let (_d, p) = with("[vehicle]\nname = \"x\"\nrotors = = 4\n");
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args(["sizing", p.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("v.toml:3:"), "{err}");
}

#[test]
fn json_output_has_every_key() {
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args([
            "sizing",
            common::path("models/vehicles/mr6_dji_f550.toml")
                .to_str()
                .unwrap(),
            "--json",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in [
        "thrust_per_rotor_n",
        "induced_velocity_m_s",
        "ideal_power_w",
        "solidity",
        "theta75_rad",
        "k_tip",
        "tip_speed_bet_m_s",
        "tip_speed_m_s",
        "omega_rad_s",
        "reynolds",
        "figure_of_merit",
        "shaft_power_w",
        "torque_nm",
        "drive_efficiency",
        "battery_power_w",
        "battery_delta",
        "battery_epsilon",
        "battery_beta",
        "endurance_min",
    ] {
        assert!(j[k].is_number(), "{k}: {}", j[k]);
    }
    for k in [
        "weight_n",
        "capacity_ah",
        "endurance_min",
        "closed_form_weight_n",
    ] {
        assert!(j["best_endurance"][k].is_number(), "best_endurance.{k}");
    }
}

#[test]
fn plot_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("mr6.png");
    let out = Command::new(env!("CARGO_BIN_EXE_dronecoil"))
        .args([
            "sizing",
            common::path("models/vehicles/mr6_dji_f550.toml")
                .to_str()
                .unwrap(),
            "--plot",
            png.to_str().unwrap(),
            "--capacity-ah",
            "1:30:0.5",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}
