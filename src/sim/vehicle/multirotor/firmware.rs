//! A multirotor flown by Betaflight's firmware in lockstep (`[vehicle.betaflight]`): at every
//! physics step — one gyro cycle of the firmware — it sends what the vehicle's sensors measure
//! (the IMU's gyro and accelerometer, the navigation filter's attitude, position and velocity
//! when it runs, else the truth's, the barometer's pressure), the pilot's sticks, and turns the
//! four motor outputs into the ESCs' speed references through the world's motor map.

use super::super::rotors::Rotors;
use super::sample::{FirmwareSample, MultirotorSample};
use crate::control::betaflight::packet::{FdmState, GeoOrigin};
use crate::control::betaflight::pilot::{Pilot, PilotView};
use crate::control::betaflight::session::{
    GYRO_PERIOD_S, Session, SessionStart, cli_lines, firmware_path, isa_pressure_pa,
};
use crate::control::betaflight::spec::BetaflightSpec;
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;

/// Folders of firmwares started by this process (for unique names).
static STARTED: AtomicUsize = AtomicUsize::new(0);

/// The firmware component.
pub(crate) struct Firmware {
    spec: BetaflightSpec,
    binary: PathBuf,
    /// The CLI lines applied at start (read once, at load).
    lines: Vec<String>,
    session: Option<Session>,
    pilot: Pilot,
    /// Per Betaflight motor (1–4): the rotor's index in the model.
    rotor_of_motor: [usize; 4],
    omega_ref_rad_s: Vec<f64>,
    gravity_m_s2: f64,
    pub(crate) sample: FirmwareSample,
}

impl Firmware {
    /// The component for `spec`, its motors found among `rotor_names`; `hover_throttle` is the
    /// output that gives the nominal weight share in free air.
    pub(crate) fn new(
        spec: &BetaflightSpec,
        world_path: &Path,
        rotors: &[RotorLayout<'_>],
        hover_throttle: f64,
        gravity_m_s2: f64,
    ) -> Result<Self> {
        let rotor_names: Vec<&str> = rotors.iter().map(|r| r.name).collect();
        let lines = cli_lines(spec, world_path.parent().unwrap_or(Path::new(".")))
            .map_err(|m| Error::invalid(world_path, "vehicle.betaflight.config", m))?;
        let world_dir = world_path
            .parent()
            .map_or_else(|| PathBuf::from("."), Path::to_path_buf);
        // The last `set yaw_motors_reversed` line is the one in force.
        let reversed = lines
            .iter()
            .filter_map(|l| {
                let l = l.replace(' ', "").to_ascii_lowercase();
                l.strip_prefix("setyaw_motors_reversed=").map(|v| v == "on")
            })
            .next_back()
            .unwrap_or(false);
        let mut rotor_of_motor = [0; 4];
        for (k, name) in spec.motors.iter().enumerate() {
            rotor_of_motor[k] = rotor_names.iter().position(|r| r == name).ok_or_else(|| {
                Error::invalid(
                    world_path,
                    "vehicle.betaflight.motors",
                    format!(
                        "motor {} is `{name}`, not a rotor of the model (it has {})",
                        k + 1,
                        rotor_names.join(", ")
                    ),
                )
            })?;
            check_motor(k, &rotors[rotor_of_motor[k]], reversed, world_path)?;
        }
        Ok(Self {
            binary: firmware_path(spec, &world_dir),
            lines,
            spec: spec.clone(),
            session: None,
            pilot: Pilot::new(spec.pilot.clone(), hover_throttle, gravity_m_s2),
            rotor_of_motor,
            omega_ref_rad_s: vec![0.0; rotor_names.len()],
            gravity_m_s2,
            sample: FirmwareSample::default(),
        })
    }

    /// The firmware's version line, once started.
    pub(crate) fn version(&self) -> Option<&str> {
        self.session.as_ref().map(|s| s.version.as_str())
    }

    /// `diff all` after its configuration, once started.
    pub(crate) fn diff_all(&self) -> Option<&str> {
        self.session.as_ref().map(|s| s.diff_all.as_str())
    }

    fn origin(&self) -> GeoOrigin {
        let [latitude_deg, longitude_deg, altitude_m] = self.spec.origin;
        GeoOrigin {
            latitude_deg,
            longitude_deg,
            altitude_m,
        }
    }

    /// Boots and configures the firmware (before the first step).
    pub(crate) fn start(&mut self, vehicle: &str) -> Result<()> {
        let k = STARTED.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "dronecoil-betaflight-{}-{k}-{vehicle}",
            std::process::id()
        ));
        let preflight = self.pilot.preflight();
        let session = Session::start(&SessionStart {
            binary: &self.binary,
            dir: &dir,
            lines: &self.lines,
            origin: self.origin(),
            timeout: Duration::from_secs_f64(self.spec.timeout_s),
            boot_s: self.spec.boot_s,
            gravity_m_s2: self.gravity_m_s2,
            preflight: &preflight,
        })
        .map_err(|m| firmware_error(-self.spec.boot_s, vehicle, m))?;
        self.session = Some(session);
        Ok(())
    }

    /// One gyro cycle from the sample `s`: the sticks, the exchange, the speed references.
    pub(crate) fn control(
        &mut self,
        s: &MultirotorSample,
        ekf_on: bool,
        target: &crate::control::trajectory::TrajectorySample,
        vehicle: &str,
        rotors: &mut Rotors,
        dt_s: f64,
    ) -> Result<()> {
        let t = &s.truth;
        let nav = s.nav.as_ref();
        let use_ekf = ekf_on && nav.is_some_and(|n| n.ekf_on);
        let (position_m, velocity_m_s, rpy) = match nav {
            Some(n) if use_ekf => (n.ekf_position_m, n.ekf_velocity_m_s, n.ekf_rpy_rad),
            _ => (t.position_m, t.velocity_m_s, t.rpy_rad),
        };
        let attitude = if use_ekf {
            let q = rapier3d::na::UnitQuaternion::from_euler_angles(rpy[0], rpy[1], rpy[2]);
            let c = q.quaternion().coords;
            [c[0], c[1], c[2], c[3]]
        } else {
            t.attitude_xyzw
        };
        let (gyro, accel, baro_m) = match nav {
            Some(n) => (n.gyro_rad_s, n.accel_m_s2, n.baro_m),
            None => (t.rates_rad_s, [0.0, 0.0, 9.80665], t.position_m[2]),
        };
        let origin_alt = self.spec.origin[2];
        let state = FdmState {
            t_s: s.t_s,
            gyro_rad_s: gyro,
            accel_m_s2: accel,
            world_from_body_xyzw: attitude,
            position_m,
            velocity_m_s,
            pressure_pa: isa_pressure_pa(origin_alt + baro_m),
        };
        let view = PilotView {
            position_m,
            velocity_m_s,
            yaw_rad: rpy[2],
            tilt_rad: [rpy[0], rpy[1]],
        };
        let sticks = self
            .pilot
            .sticks(s.t_s, &view, target, s.reference.yaw_rad, dt_s);
        let session = self
            .session
            .as_mut()
            .ok_or_else(|| firmware_error(s.t_s, vehicle, "not started".into()))?;
        let out = session
            .exchange(&state, &sticks)
            .map_err(|m| firmware_error(s.t_s, vehicle, m))?;
        for (k, &rotor) in self.rotor_of_motor.iter().enumerate() {
            let max = rotors.rotors[rotor].motor.params.omega_max_rad_s;
            self.omega_ref_rad_s[rotor] = out[k].clamp(0.0, 1.0) * max;
        }
        rotors.command_speeds(&self.omega_ref_rad_s);
        self.sample.motor_outputs = out;
        self.sample.sticks = sticks;
        self.sample.armed = out.iter().any(|o| *o > 0.0);
        Ok(())
    }
}

/// A rotor as the motor map sees it: name, hub in the body frame (FLU, from the centre of
/// mass), spin (+1 anticlockwise seen from above).
pub(crate) struct RotorLayout<'a> {
    pub(crate) name: &'a str,
    pub(crate) hub_m: [f64; 3],
    pub(crate) spin: f64,
}

/// Checks that Betaflight's motor `k` (0-based) sits where quad-X puts it and turns the way its
/// mixer expects: motor 1 rear right, 2 front right, 3 rear left, 4 front left; with
/// `yaw_motors_reversed` off, motors 1 and 4 turn clockwise seen from above (mixer.c negates
/// the yaw sum unless reversed, and gyro z is anticlockwise-positive), 2 and 3 anticlockwise.
fn check_motor(k: usize, r: &RotorLayout<'_>, reversed: bool, world_path: &Path) -> Result<()> {
    const PLACES: [(&str, f64, f64, f64); 4] = [
        ("rear right", -1.0, -1.0, -1.0),
        ("front right", 1.0, -1.0, 1.0),
        ("rear left", -1.0, 1.0, 1.0),
        ("front left", 1.0, 1.0, -1.0),
    ];
    let (place, sx, sy, spin) = PLACES[k];
    let spin = if reversed { -spin } else { spin };
    let err = |m: String| Error::invalid(world_path, "vehicle.betaflight.motors", m);
    if r.hub_m[0] * sx <= 0.0 || r.hub_m[1] * sy <= 0.0 {
        return Err(err(format!(
            "Betaflight's motor {} is the {place} one of quad-X, but `{}` sits at x = {:.3} m, \
             y = {:.3} m (body x forward, y left)",
            k + 1,
            r.name,
            r.hub_m[0],
            r.hub_m[1]
        )));
    }
    if r.spin != spin {
        let turn = |s: f64| {
            if s > 0.0 {
                "anticlockwise"
            } else {
                "clockwise"
            }
        };
        return Err(err(format!(
            "Betaflight's motor {} ({place}) turns {} seen from above with yaw_motors_reversed \
             {}, but `{}` turns {}: set yaw_motors_reversed = {} in its CLI lines, or map the \
             motors again",
            k + 1,
            turn(spin),
            if reversed { "ON" } else { "OFF" },
            r.name,
            turn(r.spin),
            if reversed { "OFF" } else { "ON" }
        )));
    }
    Ok(())
}

fn firmware_error(t_s: f64, vehicle: &str, message: String) -> Error {
    Error::Firmware {
        t_s,
        vehicle: vehicle.to_string(),
        message,
    }
}

/// Checks that a world can fly the firmware: one physics step per gyro cycle.
pub(crate) fn check_step(dt_s: f64, world_path: &Path) -> Result<()> {
    if (dt_s - GYRO_PERIOD_S).abs() > 1e-12 {
        return Err(Error::invalid(
            world_path,
            "dt_s",
            format!(
                "a vehicle flown by Betaflight steps once per gyro cycle of the firmware: dt_s \
                 must be {GYRO_PERIOD_S} (8 kHz), not {dt_s}"
            ),
        ));
    }
    Ok(())
}
