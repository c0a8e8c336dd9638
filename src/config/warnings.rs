//! Warnings for a world that runs but asks for something its numbers cannot give: a control
//! pole at or above the Nyquist frequency of its control rate, a physics step too coarse for a
//! motor's current time constant, a pad whose windings lie inside the ground, a steady-state
//! window that starts or ends past the run's end. Each names the
//! field (with its line when the world has one), its value and the limit.

use super::vehicle::VehicleConfig;
use super::world::World;
use crate::util::toml as toml_util;
use std::path::PathBuf;

/// Most sub-steps a motor takes per physics step (see [`crate::drive::motor`]).
const MOTOR_MAX_SUB_STEPS: f64 = 64.0;

/// A value that runs but is outside the range where its model means what it says.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning {
    /// The file the value comes from (its world or model).
    pub path: PathBuf,
    /// 1-based line of the field, when it could be located.
    pub line: Option<usize>,
    /// Dotted path of the field.
    pub field: String,
    /// Its value.
    pub value: f64,
    /// The limit it passes.
    pub limit: f64,
    /// What goes wrong beyond the limit.
    pub message: String,
}

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let line = self.line.map(|l| format!(":{l}")).unwrap_or_default();
        write!(
            f,
            "{}{line}: warning: `{}` = {} {} (limit {:.4})",
            self.path.display(),
            self.field,
            self.value,
            self.message,
            self.limit
        )
    }
}

impl World {
    /// The world's warnings (none for every shipped world).
    pub fn warnings(&self) -> Vec<Warning> {
        let mut out = Vec::new();
        let at = |field: &str| toml_util::locate(&self.source, field);
        for (i, entry) in self.spec.vehicles.iter().enumerate() {
            let Some(v) = self.vehicles.iter().find(|v| v.entry_index == i) else {
                continue;
            };
            let rate_hz = entry.control.rate_hz.unwrap_or(1.0 / self.spec.dt_s);
            let nyquist_rad_s = std::f64::consts::PI * rate_hz;
            let poles: &[(&str, f64)] = match &v.config {
                VehicleConfig::Bench(b) => &[
                    ("altitude_pole_rad_s", b.gains.altitude_pole_rad_s),
                    ("pitch_pole_rad_s", b.gains.pitch_pole_rad_s),
                ],
                VehicleConfig::Multirotor(m) => &[
                    ("altitude_pole_rad_s", m.gains.altitude_pole_rad_s),
                    ("position_pole_rad_s", m.gains.position_pole_rad_s),
                    ("attitude_pole_rad_s", m.gains.attitude_pole_rad_s),
                    ("yaw_pole_rad_s", m.gains.yaw_pole_rad_s),
                ],
            };
            for (name, pole) in poles {
                if *pole >= nyquist_rad_s {
                    let field = format!("vehicle[{i}].control.{name}");
                    out.push(Warning {
                        path: self.path.clone(),
                        line: at(&field).or_else(|| at(&format!("vehicle[{i}]"))),
                        field,
                        value: *pole,
                        limit: nyquist_rad_s,
                        message: format!(
                            "rad/s is at or above the Nyquist frequency π·{rate_hz} Hz of the control rate: the sampled loop cannot place it"
                        ),
                    });
                }
            }
            for (k, r) in v.model.rotors.iter().enumerate() {
                let limit = MOTOR_MAX_SUB_STEPS * r.esc.current_tau_s;
                if self.spec.dt_s > limit {
                    out.push(Warning {
                        path: self.path.clone(),
                        line: at("dt_s"),
                        field: "dt_s".into(),
                        value: self.spec.dt_s,
                        limit,
                        message: format!(
                            "s is coarser than {MOTOR_MAX_SUB_STEPS} sub-steps of rotor {} `{}`'s current time constant ({} s in {}): its current loop is not resolved",
                            k + 1,
                            r.link,
                            r.esc.current_tau_s,
                            v.model.sidecar_path.display()
                        ),
                    });
                }
            }
        }
        let duration_s = self.spec.duration_s;
        for (i, w) in self.spec.metrics.steady_windows_s.iter().enumerate() {
            let field = format!("metrics.steady_windows_s[{i}]");
            let (value, message) = if w[0] >= duration_s {
                (
                    w[0],
                    format!(
                        "s (the start of [{}, {}] s) is at or after the run's end, the limit: its steady-state metrics stay empty",
                        w[0], w[1]
                    ),
                )
            } else if w[1] > duration_s {
                (
                    w[1],
                    format!(
                        "s (the end of [{}, {}] s) is after the run's end, the limit: its metrics cover [{}, {duration_s}] s only",
                        w[0], w[1], w[0]
                    ),
                )
            } else {
                continue;
            };
            out.push(Warning {
                path: self.path.clone(),
                line: at(&field).or_else(|| at("metrics.steady_windows_s")),
                field,
                value,
                limit: duration_s,
                message,
            });
        }
        if let Some(coil) = &self.spec.coil {
            let ground = &self.spec.ground;
            for (i, t) in coil.transmitter.iter().enumerate() {
                if ground.enabled && t.center_m[2] < ground.height_m {
                    let field = format!("coil.transmitter[{i}].center_m");
                    out.push(Warning {
                        path: self.path.clone(),
                        line: at(&field),
                        field,
                        value: t.center_m[2],
                        limit: ground.height_m,
                        message: format!(
                            "m (pad `{}`'s height) is inside the ground, whose top is the limit: its housing is buried and rays stop at the ground",
                            t.name
                        ),
                    });
                }
            }
        }
        out
    }
}
