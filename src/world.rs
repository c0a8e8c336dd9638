//! World files: the schema of `worlds/*.toml`, its validation with file:line errors, and
//! dotted-path overrides (`control.rate_hz=500`) used by `run --set` and sweeps.

use crate::aero::GroundEffect;
use crate::control::BenchControlParams;
use crate::error::{Error, Result};
use crate::motor::CurrentSensor;
use crate::toml_util;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Largest time step accepted, s.
pub const MAX_DT_S: f64 = 0.01;

/// A parsed, validated world file.
#[derive(Debug, Clone)]
pub struct World {
    /// Where it was read from (paths inside are relative to its folder).
    pub path: PathBuf,
    /// Its source text after overrides (kept to locate fields for errors).
    pub source: String,
    /// The schema.
    pub spec: WorldSpec,
}

/// The world-file schema. Unknown fields are refused.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// The model's URDF, relative to the world file.
    pub model: PathBuf,
    /// Physics time step, s (default 1 ms, at most 10 ms).
    #[serde(default = "d_dt")]
    pub dt_s: f64,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Seed of every random stream (sensor noise).
    #[serde(default)]
    pub seed: u64,
    /// Gravitational acceleration, m/s².
    #[serde(default = "d_g")]
    pub gravity_m_s2: f64,
    /// Initial state.
    #[serde(default)]
    pub start: Start,
    /// The ground plane.
    #[serde(default)]
    pub ground: Ground,
    /// Extra static boxes (pads, steps) that rotor rays see.
    #[serde(default, rename = "pad")]
    pub pads: Vec<Pad>,
    /// Ray cut-off and per-rotor ground-effect overrides.
    #[serde(default)]
    pub aero: Aero,
    /// Current sensor noise, for every rotor.
    #[serde(default)]
    pub sensor: CurrentSensor,
    /// The current-based estimator.
    #[serde(default)]
    pub estimator: crate::estimate::EstimatorSpec,
    /// Transmitter pads and the receiver coil.
    #[serde(default)]
    pub coil: Option<crate::link::LinkSpec>,
    /// Controllers.
    #[serde(default)]
    pub control: Control,
    /// Reference schedule (the bench).
    #[serde(default)]
    pub reference: Reference,
    /// Waypoint trajectory (free-flying vehicles).
    #[serde(default)]
    pub trajectory: Option<crate::quad::TrajectorySpec>,
    /// The battery the vehicle flies on (free-flying vehicles).
    #[serde(default)]
    pub battery: Option<BatteryWorldSpec>,
    /// Windows for the steady-state metrics.
    #[serde(default)]
    pub metrics: MetricsSpec,
    /// Output decimation.
    #[serde(default)]
    pub output: OutputSpec,
}

fn d_dt() -> f64 {
    0.001
}
fn d_g() -> f64 {
    9.81
}

/// Initial state of the vehicle.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Start {
    /// Height of the rotor-hub midpoint (the bench's lift coordinate), m.
    #[serde(default = "d_start_z")]
    pub z_m: f64,
    /// Initial pitch, rad.
    #[serde(default)]
    pub pitch_rad: f64,
}
fn d_start_z() -> f64 {
    0.1
}
impl Default for Start {
    fn default() -> Self {
        Self {
            z_m: d_start_z(),
            pitch_rad: 0.0,
        }
    }
}

/// The ground: a large static box whose top face is at `height_m`.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Whether there is a ground at all.
    #[serde(default = "d_true")]
    pub enabled: bool,
    /// Height of its top face, m.
    #[serde(default)]
    pub height_m: f64,
    /// Half-extent in x and y, m.
    #[serde(default = "d_ground_half")]
    pub half_extent_m: f64,
}
fn d_true() -> bool {
    true
}
fn d_ground_half() -> f64 {
    3.0
}
impl Default for Ground {
    fn default() -> Self {
        Self {
            enabled: true,
            height_m: 0.0,
            half_extent_m: d_ground_half(),
        }
    }
}

/// A static box: a raised pad, a step, a transmitter housing.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Pad {
    /// Name (for the recording).
    pub name: String,
    /// Centre of the box in the world, m.
    pub center_m: [f64; 3],
    /// Full size of the box, m.
    pub size_m: [f64; 3],
    /// Rotation about world z, rad.
    #[serde(default)]
    pub yaw_rad: f64,
}

/// Aerodynamics settings of the world.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Aero {
    /// Rays longer than this report "no surface" (factor 1), m.
    #[serde(default = "d_cutoff")]
    pub cutoff_height_m: f64,
    /// Per-rotor ground-effect model, keyed by rotor link name; default: the model file's.
    #[serde(default)]
    pub ground_effect: BTreeMap<String, GroundEffect>,
}
fn d_cutoff() -> f64 {
    3.0
}
impl Default for Aero {
    fn default() -> Self {
        Self {
            cutoff_height_m: d_cutoff(),
            ground_effect: BTreeMap::new(),
        }
    }
}

/// What the controllers close their loops on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Feedback {
    /// The simulation's true state.
    #[default]
    Truth,
    /// The current-based estimate (needs `estimator.enabled`); velocities by filtered
    /// differentiation of the estimate.
    Estimate,
}

/// Controller settings.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Control {
    /// Control rate, Hz (default: the physics rate).
    #[serde(default)]
    pub rate_hz: Option<f64>,
    /// Feedback source.
    #[serde(default)]
    pub feedback: Feedback,
    /// With `feedback = "estimate"`, the time from which the loops close on the estimate; before
    /// it (the take-off, when the rotors do not yet carry the weight that eq. (10) assumes) they
    /// close on the truth, s.
    #[serde(default = "d_switch")]
    pub estimate_feedback_from_s: f64,
    /// Triple pole of the bench's altitude PID, rad/s (paper: 10).
    #[serde(default = "d_alt_pole")]
    pub altitude_pole_rad_s: f64,
    /// Double pole of the bench's pitch PD, rad/s (paper: 30).
    #[serde(default = "d_pitch_pole")]
    pub pitch_pole_rad_s: f64,
    /// Cutoff of the disturbance observer on the altitude loop, rad/s; 0 turns it off.
    #[serde(default = "d_dob")]
    pub dob_cutoff_rad_s: f64,
    /// Cutoff of a disturbance observer on the pitch loop, rad/s; 0 (the paper) turns it off.
    #[serde(default)]
    pub pitch_dob_cutoff_rad_s: f64,
    /// Quadrotor: triple pole of the horizontal position loops, rad/s.
    #[serde(default = "d_pos_pole")]
    pub position_pole_rad_s: f64,
    /// Quadrotor: double pole of roll and pitch, rad/s.
    #[serde(default = "d_att_pole")]
    pub attitude_pole_rad_s: f64,
    /// Quadrotor: double pole of yaw, rad/s.
    #[serde(default = "d_yaw_pole")]
    pub yaw_pole_rad_s: f64,
    /// Quadrotor: tilt limit, rad.
    #[serde(default = "d_tilt")]
    pub max_tilt_rad: f64,
}
fn d_pos_pole() -> f64 {
    2.0
}
fn d_att_pole() -> f64 {
    20.0
}
fn d_yaw_pole() -> f64 {
    5.0
}
fn d_tilt() -> f64 {
    0.35
}
fn d_switch() -> f64 {
    5.0
}
fn d_alt_pole() -> f64 {
    BenchControlParams::default().altitude_pole_rad_s
}
fn d_pitch_pole() -> f64 {
    BenchControlParams::default().pitch_pole_rad_s
}
fn d_dob() -> f64 {
    BenchControlParams::default().dob_cutoff_rad_s
}

impl Control {
    /// The quadrotor controller's gains.
    pub fn quad(&self) -> crate::quad::QuadGains {
        crate::quad::QuadGains {
            position_pole_rad_s: self.position_pole_rad_s,
            altitude_pole_rad_s: self.altitude_pole_rad_s,
            attitude_pole_rad_s: self.attitude_pole_rad_s,
            yaw_pole_rad_s: self.yaw_pole_rad_s,
            max_tilt_rad: self.max_tilt_rad,
        }
    }

    /// The bench controllers' gains.
    pub fn bench(&self) -> BenchControlParams {
        BenchControlParams {
            altitude_pole_rad_s: self.altitude_pole_rad_s,
            pitch_pole_rad_s: self.pitch_pole_rad_s,
            dob_cutoff_rad_s: self.dob_cutoff_rad_s,
            pitch_dob_cutoff_rad_s: self.pitch_dob_cutoff_rad_s,
        }
    }
}
impl Default for Control {
    fn default() -> Self {
        Self {
            rate_hz: None,
            feedback: Feedback::Truth,
            estimate_feedback_from_s: d_switch(),
            altitude_pole_rad_s: d_alt_pole(),
            pitch_pole_rad_s: d_pitch_pole(),
            dob_cutoff_rad_s: d_dob(),
            pitch_dob_cutoff_rad_s: 0.0,
            position_pole_rad_s: d_pos_pole(),
            attitude_pole_rad_s: d_att_pole(),
            yaw_pole_rad_s: d_yaw_pole(),
            max_tilt_rad: d_tilt(),
        }
    }
}

/// One segment of a reference: from `t_s` on, move from the previous value to `value` over
/// `ramp_s` along a smoothstep (continuous velocity), then hold.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Start of the segment, s.
    pub t_s: f64,
    /// Target value (m for z, rad for pitch).
    pub value: f64,
    /// Duration of the ramp, s (0: a step).
    #[serde(default)]
    pub ramp_s: f64,
}

/// `[battery]` of a world: the pack the simulation integrates (paper 001's law).
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BatteryWorldSpec {
    /// Cells in series.
    pub cells_series: u32,
    /// Nominal capacity, Ah.
    pub capacity_ah: f64,
    /// Nominal voltage, V (default 3.7 V a cell).
    #[serde(default)]
    pub nominal_voltage_v: Option<f64>,
    /// Discharge fraction K.
    #[serde(default = "d_k")]
    pub discharge_fraction: f64,
    /// Fraction of charging power stored.
    #[serde(default = "d_eta_c")]
    pub charge_efficiency: f64,
    /// Highest state of charge charging reaches.
    #[serde(default = "d_one_f")]
    pub soc_ceiling: f64,
    /// Pack temperature for eqs. (21)–(25), °C.
    #[serde(default = "d_temp")]
    pub temperature_c: f64,
}
fn d_k() -> f64 {
    0.8
}
fn d_eta_c() -> f64 {
    0.9
}
fn d_one_f() -> f64 {
    1.0
}
fn d_temp() -> f64 {
    23.0
}

/// The reference schedule.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Reference {
    /// Altitude reference segments (start value: `start.z_m`).
    #[serde(default)]
    pub z: Vec<Segment>,
    /// Pitch reference segments (start value: `start.pitch_rad`).
    #[serde(default)]
    pub pitch: Vec<Segment>,
}

/// Evaluates a schedule at `t_s`, starting from `initial`.
pub fn schedule_value(segments: &[Segment], initial: f64, t_s: f64) -> f64 {
    let mut value = initial;
    for s in segments {
        if t_s < s.t_s {
            break;
        }
        let from = value;
        let u = if s.ramp_s > 0.0 {
            ((t_s - s.t_s) / s.ramp_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        value = if u >= 1.0 {
            s.value
        } else {
            from + (s.value - from) * u * u * (3.0 - 2.0 * u)
        };
    }
    value
}

/// Second derivative of a schedule at `t_s` (of the smoothstep ramps; steps count as 0).
pub fn schedule_accel(segments: &[Segment], initial: f64, t_s: f64) -> f64 {
    let mut value = initial;
    for s in segments {
        if t_s < s.t_s {
            break;
        }
        let from = value;
        if s.ramp_s > 0.0 && t_s < s.t_s + s.ramp_s {
            let u = (t_s - s.t_s) / s.ramp_s;
            return (s.value - from) * (6.0 - 12.0 * u) / (s.ramp_s * s.ramp_s);
        }
        value = s.value;
    }
    0.0
}

/// Steady-state windows and flight-metric settings.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// `[start, end]` pairs in seconds.
    #[serde(default)]
    pub steady_windows_s: Vec<[f64; 2]>,
    /// The coil gap the flight aims at over the pads (for `gap_rmse_m`), m.
    #[serde(default = "d_target_gap")]
    pub target_gap_m: f64,
    /// Samples whose reference is at least this high count as cruise, m.
    #[serde(default = "d_cruise")]
    pub cruise_min_height_m: f64,
}
fn d_target_gap() -> f64 {
    0.1
}
fn d_cruise() -> f64 {
    1.0
}

impl Default for MetricsSpec {
    fn default() -> Self {
        Self {
            steady_windows_s: Vec::new(),
            target_gap_m: d_target_gap(),
            cruise_min_height_m: d_cruise(),
        }
    }
}

/// Output decimation.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write one CSV row every this many steps.
    #[serde(default = "d_dec")]
    pub decimation: u32,
    /// Log to the recording every this many steps.
    #[serde(default = "d_rec_dec")]
    pub record_decimation: u32,
}
fn d_dec() -> u32 {
    10
}
fn d_rec_dec() -> u32 {
    20
}
impl Default for OutputSpec {
    fn default() -> Self {
        Self {
            decimation: d_dec(),
            record_decimation: d_rec_dec(),
        }
    }
}

impl World {
    /// Reads and validates a world file.
    pub fn load(path: &Path) -> Result<Self> {
        Self::load_with_overrides(path, &[])
    }

    /// Reads a world file, applies `key=value` overrides by dotted path, and validates it.
    pub fn load_with_overrides(path: &Path, overrides: &[(String, String)]) -> Result<Self> {
        let src = toml_util::read_text(path)?;
        let source = if overrides.is_empty() {
            src
        } else {
            apply_overrides(path, &src, overrides)?
        };
        let spec: WorldSpec = toml_util::from_str(path, &source)?;
        let world = World {
            path: path.to_path_buf(),
            source,
            spec,
        };
        world.validate()?;
        Ok(world)
    }

    /// The model's URDF path, resolved against the world file's folder.
    pub fn model_path(&self) -> PathBuf {
        self.path
            .parent()
            .unwrap_or_else(|| Path::new("."))
            .join(&self.spec.model)
    }

    /// An [`Error::Invalid`] for `field` of this world, with its line when written.
    pub fn invalid(&self, field: &str, message: impl Into<String>) -> Error {
        Error::Invalid {
            path: self.path.clone(),
            line: toml_util::locate(&self.source, field),
            field: field.to_string(),
            message: message.into(),
        }
    }

    fn validate(&self) -> Result<()> {
        let s = &self.spec;
        let pos = |field: &str, v: f64| -> Result<()> {
            crate::model::positive(v).map_err(|m| self.invalid(field, m))
        };
        pos("dt_s", s.dt_s)?;
        if s.dt_s > MAX_DT_S {
            return Err(self.invalid("dt_s", format!("must be ≤ {MAX_DT_S} s, got {}", s.dt_s)));
        }
        pos("duration_s", s.duration_s)?;
        pos("gravity_m_s2", s.gravity_m_s2)?;
        pos("aero.cutoff_height_m", s.aero.cutoff_height_m)?;
        pos("ground.half_extent_m", s.ground.half_extent_m)?;
        if !s.start.z_m.is_finite() || !s.start.pitch_rad.is_finite() {
            return Err(self.invalid("start", "must be finite"));
        }
        if let Some(r) = s.control.rate_hz {
            pos("control.rate_hz", r)?;
            if r > 1.0 / s.dt_s + 1e-9 {
                return Err(self.invalid(
                    "control.rate_hz",
                    format!("must not exceed the physics rate {} Hz", 1.0 / s.dt_s),
                ));
            }
        }
        pos("control.altitude_pole_rad_s", s.control.altitude_pole_rad_s)?;
        pos("control.pitch_pole_rad_s", s.control.pitch_pole_rad_s)?;
        crate::model::non_negative(s.control.dob_cutoff_rad_s)
            .map_err(|m| self.invalid("control.dob_cutoff_rad_s", m))?;
        crate::model::non_negative(s.control.pitch_dob_cutoff_rad_s)
            .map_err(|m| self.invalid("control.pitch_dob_cutoff_rad_s", m))?;
        for (k, v) in [
            ("control.position_pole_rad_s", s.control.position_pole_rad_s),
            ("control.attitude_pole_rad_s", s.control.attitude_pole_rad_s),
            ("control.yaw_pole_rad_s", s.control.yaw_pole_rad_s),
            ("control.max_tilt_rad", s.control.max_tilt_rad),
        ] {
            pos(k, v)?;
        }
        if let Some(t) = &s.trajectory {
            if t.waypoints.len() < 2 {
                return Err(self.invalid("trajectory.waypoints", "needs at least two waypoints"));
            }
            for (i, w) in t.waypoints.iter().enumerate() {
                if w.position_m.iter().any(|v| !v.is_finite())
                    || !(w.speed_m_s.is_finite() && w.speed_m_s > 0.0)
                    || !(w.hold_s.is_finite() && w.hold_s >= 0.0)
                {
                    return Err(self.invalid(
                        &format!("trajectory.waypoints[{i}]"),
                        "position must be finite, speed_m_s > 0, hold_s ≥ 0",
                    ));
                }
            }
            if t.laps == 0 {
                return Err(self.invalid("trajectory.laps", "must be ≥ 1"));
            }
        }
        if let Some(b) = &s.battery {
            if b.cells_series == 0 {
                return Err(self.invalid("battery.cells_series", "must be ≥ 1"));
            }
            pos("battery.capacity_ah", b.capacity_ah)?;
            for (k, v) in [
                ("battery.discharge_fraction", b.discharge_fraction),
                ("battery.charge_efficiency", b.charge_efficiency),
                ("battery.soc_ceiling", b.soc_ceiling),
            ] {
                if !(v > 0.0 && v <= 1.0) {
                    return Err(self.invalid(k, format!("must be in (0, 1], got {v}")));
                }
            }
        }
        s.estimator
            .validate()
            .map_err(|(k, m)| self.invalid(&format!("estimator.{k}"), m))?;
        if s.control.feedback == Feedback::Estimate && !s.estimator.enabled {
            return Err(self.invalid(
                "control.feedback",
                "\"estimate\" needs estimator.enabled = true",
            ));
        }
        crate::model::non_negative(s.sensor.noise_std_a)
            .map_err(|m| self.invalid("sensor.noise_std_a", m))?;
        crate::model::non_negative(s.sensor.ripple_a)
            .map_err(|m| self.invalid("sensor.ripple_a", m))?;
        for (i, p) in s.pads.iter().enumerate() {
            if p.size_m.iter().any(|v| !(v.is_finite() && *v > 0.0)) {
                return Err(self.invalid(&format!("pad[{i}].size_m"), "every side must be > 0"));
            }
            if p.center_m.iter().any(|v| !v.is_finite()) || !p.yaw_rad.is_finite() {
                return Err(self.invalid(&format!("pad[{i}].center_m"), "must be finite"));
            }
        }
        for (name, ge) in &s.aero.ground_effect {
            ge.validate()
                .map_err(|(k, m)| self.invalid(&format!("aero.ground_effect.{name}.{k}"), m))?;
        }
        for (key, segs) in [
            ("reference.z", &s.reference.z),
            ("reference.pitch", &s.reference.pitch),
        ] {
            let mut last = f64::NEG_INFINITY;
            for (i, seg) in segs.iter().enumerate() {
                let f = format!("{key}[{i}]");
                if !(seg.t_s.is_finite() && seg.value.is_finite() && seg.ramp_s.is_finite())
                    || seg.ramp_s < 0.0
                {
                    return Err(self.invalid(&f, "t_s, value must be finite and ramp_s ≥ 0"));
                }
                if seg.t_s < last {
                    return Err(self.invalid(&f, "segments must be in time order"));
                }
                last = seg.t_s;
            }
        }
        for (i, w) in s.metrics.steady_windows_s.iter().enumerate() {
            if !(w[0].is_finite() && w[1].is_finite() && w[0] < w[1]) {
                return Err(self.invalid(
                    &format!("metrics.steady_windows_s[{i}]"),
                    "must be [start, end] with start < end",
                ));
            }
        }
        if s.output.decimation == 0 || s.output.record_decimation == 0 {
            return Err(self.invalid("output", "decimations must be ≥ 1"));
        }
        Ok(())
    }
}

/// Applies `key=value` overrides to TOML source. Values are parsed as TOML (`0.95`, `"estimate"`,
/// `[1, 2]`), falling back to a bare string.
pub fn apply_overrides(path: &Path, src: &str, overrides: &[(String, String)]) -> Result<String> {
    let mut doc: toml::Table = toml_util::from_str(path, src)?;
    for (key, raw) in overrides {
        let value: toml::Value = toml::from_str::<toml::Table>(&format!("v = {raw}"))
            .ok()
            .and_then(|mut t| t.remove("v"))
            .unwrap_or_else(|| toml::Value::String(raw.clone()));
        let parts: Vec<&str> = key.split('.').collect();
        let mut table = &mut doc;
        for part in &parts[..parts.len() - 1] {
            let entry = table
                .entry(part.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new()));
            table = match entry {
                toml::Value::Table(t) => t,
                _ => {
                    return Err(Error::invalid(
                        path,
                        key.clone(),
                        format!("`{part}` is not a table"),
                    ));
                }
            };
        }
        table.insert(parts[parts.len() - 1].to_string(), value);
    }
    toml::to_string(&doc).map_err(|e| Error::invalid(path, "overrides", e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schedule_ramps_smoothly_and_holds() {
        let segs = [
            Segment {
                t_s: 0.0,
                value: 0.3,
                ramp_s: 2.0,
            },
            Segment {
                t_s: 20.0,
                value: 0.05,
                ramp_s: 0.0,
            },
        ];
        assert_eq!(schedule_value(&segs, 0.1, 0.0), 0.1);
        assert!((schedule_value(&segs, 0.1, 1.0) - 0.2).abs() < 1e-12);
        assert_eq!(schedule_value(&segs, 0.1, 5.0), 0.3);
        assert_eq!(schedule_value(&segs, 0.1, 20.0), 0.05);
    }

    #[test]
    fn overrides_set_nested_keys() {
        let src = "duration_s = 1.0\n[control]\nrate_hz = 1000\n";
        let out = apply_overrides(
            Path::new("w.toml"),
            src,
            &[
                ("control.rate_hz".into(), "500".into()),
                ("seed".into(), "3".into()),
            ],
        )
        .unwrap();
        let t: toml::Table = toml::from_str(&out).unwrap();
        assert_eq!(t["control"]["rate_hz"].as_integer(), Some(500));
        assert_eq!(t["seed"].as_integer(), Some(3));
    }
}
