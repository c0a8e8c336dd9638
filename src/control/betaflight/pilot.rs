//! The RC sticks a firmware is flown with: a schedule from the world, or a pilot that flies
//! positions in angle mode as a companion computer would — the altitude by throttle (hover
//! throttle from the nominal model, a PID on the height), the horizontal position by the roll
//! and pitch angles angle mode holds (stick = angle / `angle_limit`), the heading by the yaw
//! rate stick.

use super::packet::RC_CHANNELS;
use super::spec::{PilotMode, PilotSpec, StickSpec};
use crate::control::trajectory::TrajectorySample;

/// Sticks and switches at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sticks {
    /// Throttle, 0–1.
    pub throttle: f64,
    /// Roll, −1–1 (positive: right side down).
    pub roll: f64,
    /// Pitch, −1–1 (positive: nose down).
    pub pitch: f64,
    /// Yaw, −1–1 (positive: clockwise seen from above).
    pub yaw: f64,
    /// The arming switch (AUX1).
    pub arm: bool,
    /// The angle-mode switch (AUX2).
    pub angle_mode: bool,
}

impl Sticks {
    /// The RC channels in µs, AETR then AUX1 (arm) and AUX2 (angle mode).
    pub fn channels_us(&self) -> [u16; RC_CHANNELS] {
        let axis = |v: f64| (1500.0 + 500.0 * v.clamp(-1.0, 1.0)).round() as u16;
        let switch = |on: bool| if on { 2000 } else { 1000 };
        let mut ch = [1500u16; RC_CHANNELS];
        ch[0] = axis(self.roll);
        ch[1] = axis(self.pitch);
        ch[2] = (1000.0 + 1000.0 * self.throttle.clamp(0.0, 1.0)).round() as u16;
        ch[3] = axis(self.yaw);
        ch[4] = switch(self.arm);
        ch[5] = switch(self.angle_mode);
        for c in &mut ch[6..] {
            *c = 1000;
        }
        ch
    }
}

impl From<&StickSpec> for Sticks {
    fn from(s: &StickSpec) -> Self {
        Self {
            throttle: s.throttle,
            roll: s.roll,
            pitch: s.pitch,
            yaw: s.yaw,
            arm: s.arm,
            angle_mode: s.angle_mode,
        }
    }
}

/// What the pilot knows of the vehicle (truth or the navigation filter, world ENU).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PilotView {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Yaw (anticlockwise from x), rad.
    pub yaw_rad: f64,
    /// Roll and pitch, rad.
    pub tilt_rad: [f64; 2],
}

/// Betaflight's yaw rate at small stick (its default "actual" rates' centre sensitivity), deg/s
/// per unit stick.
const YAW_CENTRE_DEG_S: f64 = 70.0;

/// Time over which the pilot opens the throttle at take-off, s.
const THROTTLE_RAMP_S: f64 = 1.0;

/// The pilot.
#[derive(Debug, Clone)]
pub struct Pilot {
    spec: PilotSpec,
    /// The throttle that holds the nominal weight in free air, 0–1.
    hover_throttle: f64,
    gravity_m_s2: f64,
    altitude_integral_m_s: f64,
    /// The height from which the climb starts (the start), m.
    ground_z_m: Option<f64>,
}

impl Pilot {
    /// A pilot of `spec` for a vehicle whose hover throttle is `hover_throttle`.
    pub fn new(spec: PilotSpec, hover_throttle: f64, gravity_m_s2: f64) -> Self {
        Self {
            spec,
            hover_throttle,
            gravity_m_s2,
            altitude_integral_m_s: 0.0,
            ground_z_m: None,
        }
    }

    /// The sticks while the firmware boots (before the flight): disarmed, throttle low.
    pub fn preflight(&self) -> Sticks {
        Sticks {
            angle_mode: true,
            ..Default::default()
        }
    }

    /// The sticks at `t_s` for the vehicle seen as `view`, flying `target` (its velocity and
    /// acceleration fed forward) with heading `target_yaw_rad`, over a control step of `dt_s`.
    pub fn sticks(
        &mut self,
        t_s: f64,
        view: &PilotView,
        target: &TrajectorySample,
        target_yaw_rad: f64,
        dt_s: f64,
    ) -> Sticks {
        let (target_m, target_v_m_s) = (target.position_m, target.velocity_m_s);
        if self.spec.mode == PilotMode::Schedule {
            return self
                .spec
                .stick
                .iter()
                .rev()
                .find(|s| s.t_s <= t_s)
                .map_or_else(|| self.preflight(), Sticks::from);
        }
        let p = &self.spec;
        let ground = *self.ground_z_m.get_or_insert(view.position_m[2]);
        if t_s < p.arm_at_s {
            return self.preflight();
        }
        if t_s < p.takeoff_at_s {
            return Sticks {
                arm: true,
                angle_mode: true,
                ..Default::default()
            };
        }
        // A climb at 0.3 m/s at most from the start's height to the target's.
        let climb_m = ground + 0.3 * (t_s - p.takeoff_at_s);
        let z_ref = target_m[2].min(climb_m.max(ground));
        let g = self.gravity_m_s2;
        let wz = p.altitude_pole_rad_s;
        let ez = z_ref - view.position_m[2];
        let evz = if z_ref < target_m[2] {
            0.3
        } else {
            target_v_m_s[2]
        } - view.velocity_m_s[2];
        self.altitude_integral_m_s = (self.altitude_integral_m_s + ez * dt_s).clamp(-1.0, 1.0);
        let az = wz * wz * ez
            + 2.0 * wz * evz
            + 0.5 * wz.powi(3) * self.altitude_integral_m_s
            + if z_ref < target_m[2] {
                0.0
            } else {
                target.acceleration_m_s2[2]
            };
        let tilt = (view.tilt_rad[0].cos() * view.tilt_rad[1].cos()).max(0.5);
        let thrust_ratio = ((1.0 + az / g) / tilt).clamp(0.2, 2.5);
        // Throttle up over a second from the take-off, as a pilot would: a step would ask the
        // motors' whole current at once.
        let ramp = ((t_s - p.takeoff_at_s) / THROTTLE_RAMP_S).min(1.0);
        let throttle = self.hover_throttle * thrust_ratio.sqrt() * ramp;
        // Horizontal: a PD to an acceleration, turned into angles in the body's heading.
        let wp = p.position_pole_rad_s;
        let a = |k: usize| {
            target.acceleration_m_s2[k]
                + wp * wp * (target_m[k] - view.position_m[k])
                + 2.0 * wp * (target_v_m_s[k] - view.velocity_m_s[k])
        };
        let (ax, ay) = (a(0), a(1));
        let (s, c) = view.yaw_rad.sin_cos();
        let forward = c * ax + s * ay;
        let left = -s * ax + c * ay;
        let max = p.max_tilt_rad;
        let pitch_rad = (forward / g).atan().clamp(-max, max); // nose down to go forward
        let roll_rad = (-left / g).atan().clamp(-max, max); // right side down to go right
        let limit = p.angle_limit_deg;
        let mut yaw_err = target_yaw_rad - view.yaw_rad;
        yaw_err = (yaw_err + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        // Anticlockwise error → anticlockwise rate → negative (clockwise-positive) stick.
        let yaw_rate_deg_s = (2.0 * yaw_err).to_degrees();
        Sticks {
            throttle: throttle.clamp(0.0, 1.0),
            roll: roll_rad.to_degrees() / limit,
            pitch: pitch_rad.to_degrees() / limit,
            yaw: (-yaw_rate_deg_s / YAW_CENTRE_DEG_S).clamp(-0.5, 0.5),
            arm: true,
            angle_mode: true,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sticks_map_to_betaflight_channels() {
        let s = Sticks {
            throttle: 0.35,
            roll: -0.5,
            pitch: 1.5,
            yaw: 0.0,
            arm: true,
            angle_mode: false,
        };
        let ch = s.channels_us();
        assert_eq!(&ch[..6], &[1250, 2000, 1350, 1500, 2000, 1000]);
    }

    #[test]
    fn the_position_pilot_tilts_towards_its_target() {
        let mut p = Pilot::new(PilotSpec::default(), 0.35, 9.81);
        let view = PilotView {
            position_m: [0.0, 0.0, 1.0],
            ..Default::default()
        };
        // Facing east (yaw 0), target 1 m east: nose down (positive pitch); 1 m north: the
        // target is on the left, so left side down (negative roll).
        let at = |position_m| TrajectorySample {
            position_m,
            ..Default::default()
        };
        let s = p.sticks(5.0, &view, &at([1.0, 0.0, 1.0]), 0.0, 1e-3);
        assert!(s.pitch > 0.0 && s.roll.abs() < 1e-12 && s.arm);
        let s = p.sticks(5.0, &view, &at([0.0, 1.0, 1.0]), 0.0, 1e-3);
        assert!(s.roll < 0.0 && s.pitch.abs() < 1e-12);
        // At the target, level: the hover throttle.
        let mut p = Pilot::new(PilotSpec::default(), 0.35, 9.81);
        let s = p.sticks(5.0, &view, &at([0.0, 0.0, 1.0]), 0.0, 1e-3);
        assert!((s.throttle - 0.35).abs() < 1e-12, "{}", s.throttle);
    }
}
