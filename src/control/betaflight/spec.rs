//! What a world says of a vehicle's Betaflight firmware (`[vehicle.betaflight]`): the binary,
//! the motor map, the configuration applied over the CLI, the pilot, the clock and the place.

use serde::Deserialize;
use std::path::PathBuf;

/// Default firmware binary, relative to the working folder (what `scripts/betaflight/build.sh`
/// and `dronecoil sitl build` write).
pub const DEFAULT_FIRMWARE: &str = "target/betaflight/betaflight_SITL";

/// The environment variable that overrides the default firmware binary.
pub const FIRMWARE_ENV: &str = "DRONECOIL_BETAFLIGHT";

/// `[vehicle.betaflight]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BetaflightSpec {
    /// The SITL binary (relative to the world file); default `$DRONECOIL_BETAFLIGHT`, else
    /// [`DEFAULT_FIRMWARE`] in the working folder.
    #[serde(default)]
    pub firmware: Option<PathBuf>,
    /// The URDF rotors driven by Betaflight's motors 1–4 (quad-X: rear right, front right,
    /// rear left, front left).
    pub motors: [String; 4],
    /// A file of CLI lines applied at start (relative to the world file; `#` comments).
    #[serde(default)]
    pub config: Option<PathBuf>,
    /// More CLI lines, applied after the file's.
    #[serde(default)]
    pub cli: Vec<String>,
    /// Firmware time before the flight, the vehicle at rest and disarmed (gyro calibration), s.
    #[serde(default = "default_boot_s")]
    pub boot_s: f64,
    /// How long the firmware may take to answer one exchange (wall clock), s.
    #[serde(default = "default_timeout_s")]
    pub timeout_s: f64,
    /// Where the world's origin lies (virtual GPS): latitude, longitude in degrees, altitude m.
    #[serde(default = "default_origin")]
    pub origin: [f64; 3],
    /// The pilot.
    #[serde(default)]
    pub pilot: PilotSpec,
}

fn default_boot_s() -> f64 {
    2.0
}
fn default_timeout_s() -> f64 {
    5.0
}
fn default_origin() -> [f64; 3] {
    [47.3769, 8.5417, 408.0]
}

/// `[vehicle.betaflight.pilot]`: who moves the sticks.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PilotSpec {
    /// `"position"`: arm at `arm_at_s`, then fly the vehicle's trajectory (or hold its start)
    /// in angle mode, as a companion computer would; `"schedule"`: the sticks of `stick`.
    #[serde(default)]
    pub mode: PilotMode,
    /// When the position pilot arms, s.
    #[serde(default = "default_arm_at_s")]
    pub arm_at_s: f64,
    /// When the position pilot starts to climb, s.
    #[serde(default = "default_takeoff_at_s")]
    pub takeoff_at_s: f64,
    /// Betaflight's `angle_limit` the pilot scales its angles by, degrees (the stock
    /// configuration's value).
    #[serde(default = "default_angle_limit_deg")]
    pub angle_limit_deg: f64,
    /// The largest tilt the position pilot asks for, rad.
    #[serde(default = "default_max_tilt_rad")]
    pub max_tilt_rad: f64,
    /// The position pilot's altitude and horizontal poles, rad/s.
    #[serde(default = "default_altitude_pole")]
    pub altitude_pole_rad_s: f64,
    /// Horizontal pole, rad/s.
    #[serde(default = "default_position_pole")]
    pub position_pole_rad_s: f64,
    /// The schedule (`mode = "schedule"`): each entry holds until the next.
    #[serde(default)]
    pub stick: Vec<StickSpec>,
}

impl Default for PilotSpec {
    fn default() -> Self {
        Self {
            mode: PilotMode::default(),
            arm_at_s: default_arm_at_s(),
            takeoff_at_s: default_takeoff_at_s(),
            angle_limit_deg: default_angle_limit_deg(),
            max_tilt_rad: default_max_tilt_rad(),
            altitude_pole_rad_s: default_altitude_pole(),
            position_pole_rad_s: default_position_pole(),
            stick: Vec::new(),
        }
    }
}

fn default_arm_at_s() -> f64 {
    0.2
}
fn default_takeoff_at_s() -> f64 {
    0.5
}
fn default_angle_limit_deg() -> f64 {
    60.0
}
fn default_max_tilt_rad() -> f64 {
    0.35
}
fn default_altitude_pole() -> f64 {
    3.0
}
fn default_position_pole() -> f64 {
    1.5
}

/// Who moves the sticks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PilotMode {
    /// Positions flown in angle mode.
    #[default]
    Position,
    /// A schedule of sticks.
    Schedule,
}

/// One entry of a stick schedule: from `t_s` on, the sticks and switches.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StickSpec {
    /// From when, s.
    pub t_s: f64,
    /// Throttle, 0–1.
    #[serde(default)]
    pub throttle: f64,
    /// Roll, −1–1 (positive: right side down).
    #[serde(default)]
    pub roll: f64,
    /// Pitch, −1–1 (positive: nose down).
    #[serde(default)]
    pub pitch: f64,
    /// Yaw, −1–1 (positive: clockwise seen from above).
    #[serde(default)]
    pub yaw: f64,
    /// The arming switch (AUX1).
    #[serde(default)]
    pub arm: bool,
    /// The angle-mode switch (AUX2; default on).
    #[serde(default = "yes")]
    pub angle_mode: bool,
}

fn yes() -> bool {
    true
}
