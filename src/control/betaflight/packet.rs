//! The Betaflight SITL's UDP packets (`src/platform/SIMULATOR/target/SITL/target.h` of
//! Betaflight 4.6.0) and the frame conventions `sitl.c` reads them in, derived from its source:
//!
//! - **Gyro**: the packet holds the body rates in FRD (forward, right, down); `sitl.c` negates y
//!   and z, so the firmware's gyro is in FLU — dronecoil's body frame. Sent: `(p, −q, −r)`.
//! - **Accelerometer**: `sitl.c` negates all three components and the firmware reads +1 g on z
//!   when level, so the packet holds minus the specific force in FLU. Sent: `−f_body`.
//! - **Attitude**: `sitl.c` hands the quaternion (w, x, y, z) to `imuSetAttitudeQuat`, whose
//!   rotation matrix the simulator build patches (`imu.c`, rows 1 and 2 of column 0 negated)
//!   for a body-FRD-to-world-NED quaternion: the firmware's roll is then positive right side
//!   down, its pitch positive nose down and its yaw the compass heading. dronecoil's world is
//!   ENU (x east, y north, z up) and its body FLU, so the quaternion sent is
//!   `ned_from_enu · world_from_body · flu_from_frd`.
//! - **Position and velocity** (`USE_VIRTUAL_GPS`): longitude and latitude in degrees and the
//!   altitude in metres, the velocity in ENU.
//! - **Pressure**: static pressure, Pa.
//! - **Motors**: four normalised outputs in `[0, 1]`; `sitl.c` sends Betaflight's motor 1 in
//!   slot 3 and motors 2–4 in slots 0–2 (the Gazebo ArduCopter plugin's order).
//!
//! The tests in `tests/betaflight_sitl.rs` check every convention against the firmware itself
//! (its `MSP_ATTITUDE` and `MSP_RAW_IMU` replies).

use rapier3d::na::{Quaternion, UnitQuaternion, Vector3};

/// RC channels in an RC packet.
pub const RC_CHANNELS: usize = 16;
/// Size of the state packet, bytes.
pub const FDM_BYTES: usize = 18 * 8;
/// Size of the RC packet, bytes.
pub const RC_BYTES: usize = 8 + 2 * RC_CHANNELS;
/// Size of the motor packet, bytes.
pub const SERVO_BYTES: usize = 16;

/// Mean Earth radius for the flat-Earth conversion of local metres to degrees, m.
const EARTH_RADIUS_M: f64 = 6_371_000.0;

/// What the firmware is told of the vehicle, in dronecoil's frames (world ENU, body FLU).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FdmState {
    /// Simulation time (the firmware's clock follows it), s.
    pub t_s: f64,
    /// Gyroscope reading, body FLU, rad/s.
    pub gyro_rad_s: [f64; 3],
    /// Accelerometer reading (specific force), body FLU, m/s².
    pub accel_m_s2: [f64; 3],
    /// Attitude: `world_from_body` as (x, y, z, w).
    pub world_from_body_xyzw: [f64; 4],
    /// Position in the world (ENU), m.
    pub position_m: [f64; 3],
    /// Velocity in the world (ENU), m/s.
    pub velocity_m_s: [f64; 3],
    /// Static pressure, Pa.
    pub pressure_pa: f64,
}

impl FdmState {
    /// A vehicle at rest, level, facing east (yaw 0), at `t_s`, under gravity `g_m_s2`.
    pub fn at_rest(t_s: f64, g_m_s2: f64, pressure_pa: f64) -> Self {
        Self {
            t_s,
            gyro_rad_s: [0.0; 3],
            accel_m_s2: [0.0, 0.0, g_m_s2],
            world_from_body_xyzw: [0.0, 0.0, 0.0, 1.0],
            position_m: [0.0; 3],
            velocity_m_s: [0.0; 3],
            pressure_pa,
        }
    }
}

/// Where the world's origin lies on the Earth, for the virtual GPS.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeoOrigin {
    /// Latitude, degrees.
    pub latitude_deg: f64,
    /// Longitude, degrees.
    pub longitude_deg: f64,
    /// Altitude above mean sea level, m.
    pub altitude_m: f64,
}

/// The quaternion `sitl.c` expects (w, x, y, z): body FRD to world NED, from dronecoil's
/// `world_from_body` (body FLU to world ENU).
pub fn sitl_quaternion(world_from_body_xyzw: [f64; 4]) -> [f64; 4] {
    let [x, y, z, w] = world_from_body_xyzw;
    let q = UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z));
    // NED from ENU: swap x and y, negate z (a rotation of π about the (1, 1, 0)/√2 axis).
    let ned_from_enu = UnitQuaternion::from_axis_angle(
        &rapier3d::na::Unit::new_normalize(Vector3::new(1.0, 1.0, 0.0)),
        std::f64::consts::PI,
    );
    // FLU from FRD: a rotation of π about x.
    let flu_from_frd = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let out = ned_from_enu * q * flu_from_frd;
    let c = out.quaternion().coords; // (x, y, z, w)
    // One sign for the same rotation: w ≥ 0.
    let s = if c[3] < 0.0 { -1.0 } else { 1.0 };
    [s * c[3], s * c[0], s * c[1], s * c[2]]
}

/// Encodes the state packet (`fdm_packet`, little-endian doubles).
pub fn encode_fdm(s: &FdmState, origin: &GeoOrigin, out: &mut [u8; FDM_BYTES]) {
    let [p, q, r] = s.gyro_rad_s;
    let [fx, fy, fz] = s.accel_m_s2;
    let quat = sitl_quaternion(s.world_from_body_xyzw);
    let [e, n, u] = s.position_m;
    let lat = origin.latitude_deg + (n / EARTH_RADIUS_M).to_degrees();
    let lon = origin.longitude_deg
        + (e / (EARTH_RADIUS_M * origin.latitude_deg.to_radians().cos())).to_degrees();
    let values: [f64; 18] = [
        s.t_s,
        p,
        -q,
        -r,
        -fx,
        -fy,
        -fz,
        quat[0],
        quat[1],
        quat[2],
        quat[3],
        s.velocity_m_s[0],
        s.velocity_m_s[1],
        s.velocity_m_s[2],
        lon,
        lat,
        origin.altitude_m + u,
        s.pressure_pa,
    ];
    for (chunk, v) in out.chunks_exact_mut(8).zip(values) {
        chunk.copy_from_slice(&v.to_le_bytes());
    }
}

/// Encodes the RC packet (`rc_packet`: time, then 16 channels in µs, AETR then AUX1…).
pub fn encode_rc(t_s: f64, channels_us: &[u16; RC_CHANNELS], out: &mut [u8; RC_BYTES]) {
    out[..8].copy_from_slice(&t_s.to_le_bytes());
    for (chunk, c) in out[8..].chunks_exact_mut(2).zip(channels_us) {
        chunk.copy_from_slice(&c.to_le_bytes());
    }
}

/// Decodes the motor packet (`servo_packet`) into Betaflight's motor order (motor 1 first):
/// `sitl.c` puts motor 1 in slot 3 and motors 2–4 in slots 0–2.
pub fn decode_servo(bytes: &[u8]) -> Option<[f64; 4]> {
    if bytes.len() != SERVO_BYTES {
        return None;
    }
    let slot = |k: usize| {
        let mut b = [0u8; 4];
        b.copy_from_slice(&bytes[4 * k..4 * k + 4]);
        f64::from(f32::from_le_bytes(b))
    };
    Some([slot(3), slot(0), slot(1), slot(2)])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rpy_xyzw(roll: f64, pitch: f64, yaw: f64) -> [f64; 4] {
        let q = UnitQuaternion::from_euler_angles(roll, pitch, yaw);
        let c = q.quaternion().coords;
        [c[0], c[1], c[2], c[3]]
    }

    /// Betaflight's Euler angles of the quaternion it is sent, with `sitl.c`'s patched matrix
    /// (imu.c `imuComputeRotationMatrix` and `imuUpdateEulerAngles`), in degrees.
    fn betaflight_euler_deg(q: [f64; 4]) -> [f64; 3] {
        let [w, x, y, z] = q;
        let r00 = 1.0 - 2.0 * y * y - 2.0 * z * z;
        let r10 = -2.0 * (x * y + w * z);
        let r20 = -2.0 * (x * z - w * y);
        let r21 = 2.0 * (y * z + w * x);
        let r22 = 1.0 - 2.0 * x * x - 2.0 * y * y;
        let roll = r21.atan2(r22).to_degrees();
        let pitch = (std::f64::consts::FRAC_PI_2 - (-r20).acos()).to_degrees();
        let mut yaw = (-r10.atan2(r00)).to_degrees();
        if yaw < 0.0 {
            yaw += 360.0;
        }
        [roll, pitch, yaw]
    }

    #[test]
    fn attitude_reads_as_betaflight_angles() {
        // Right side down, nose down, heading (clockwise from north) of a FLU body in ENU.
        let [r, p, y] = betaflight_euler_deg(sitl_quaternion(rpy_xyzw(0.3, 0.0, 0.0)));
        assert!((r - 17.188).abs() < 1e-3 && p.abs() < 1e-9 && (y - 90.0).abs() < 1e-9);
        let [r, p, _] = betaflight_euler_deg(sitl_quaternion(rpy_xyzw(0.0, 0.3, 0.0)));
        assert!(r.abs() < 1e-9 && (p - 17.188).abs() < 1e-3);
        // Yawed 0.5 rad anticlockwise from east: heading 90° − 28.65°.
        let [_, _, y] = betaflight_euler_deg(sitl_quaternion(rpy_xyzw(0.0, 0.0, 0.5)));
        assert!((y - (90.0 - 0.5f64.to_degrees())).abs() < 1e-9, "{y}");
    }

    #[test]
    fn packets_have_the_firmware_sizes_and_order() {
        let mut fdm = [0u8; FDM_BYTES];
        let origin = GeoOrigin {
            latitude_deg: 47.0,
            longitude_deg: 8.0,
            altitude_m: 400.0,
        };
        encode_fdm(&FdmState::at_rest(1.5, 9.81, 101_325.0), &origin, &mut fdm);
        let f = |k: usize| f64::from_le_bytes(fdm[8 * k..8 * k + 8].try_into().unwrap());
        assert_eq!(f(0), 1.5);
        assert_eq!(f(6), -9.81); // −f_z
        // Facing east: a heading of π/2 about NED's z.
        assert!((f(7) - std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-12);
        assert_eq!((f(14), f(15), f(16), f(17)), (8.0, 47.0, 400.0, 101_325.0));
        let mut servo = [0u8; SERVO_BYTES];
        for (k, v) in [0.2f32, 0.3, 0.4, 0.1].iter().enumerate() {
            servo[4 * k..4 * k + 4].copy_from_slice(&v.to_le_bytes());
        }
        let m = decode_servo(&servo).unwrap();
        assert!((m[0] - 0.1).abs() < 1e-7 && (m[1] - 0.2).abs() < 1e-7);
        assert!(decode_servo(&servo[..12]).is_none());
    }
}
