//! The quadrotor: waypoint trajectory, cascaded controller, thrust allocation and the
//! four-rotor plane fit of the current-based estimator.
//!
//! **Trajectory.** A lap is a list of waypoints, each reached from the previous one along a
//! straight leg whose progress follows a quintic "smootherstep" in time (`10u³ − 15u⁴ + 6u⁵`):
//! velocity and acceleration are continuous (both zero at the waypoints) and the speed peaks at
//! the leg's `speed_m_s` (a leg of length L lasts `1.875·L/v`); the lap repeats `laps` times.
//!
//! **Controller** (small-angle, documented choice). Position: per axis a PID with acceleration
//! and velocity feed-forward, `a = a_ref + K_p·e + K_d·ė + K_i·∫e`, with all three poles at `−p`
//! (`K_d = 3p`, `K_p = 3p²`, `K_i = p³`; `p_xy` horizontally, `p_z` vertically). Gravity is fed
//! forward: collective thrust `T = m·(g + a_z)/(cos φ·cos θ)`. Attitude references from the
//! horizontal acceleration in the yaw frame, `θ_ref = a_x'/g`, `φ_ref = −a_y'/g` (Z up: a
//! positive pitch about +y tilts the thrust towards +x, a positive roll towards −y), clamped.
//! Attitude: per axis a PD with both poles at `−ω_att` on `J·s²` (`K_p = J·ω²`, `K_d = 2J·ω`).
//! **Allocation**: `[T, τx, τy, τz] = A·F` with rows `1`, `y_i`, `−x_i`, `−s_i·C_Q/C_F` (hub
//! positions from the model, spin `s_i`), inverted once; rotor thrusts are clamped at zero.

use rapier3d::na::{Matrix3, Matrix4, Vector3, Vector4};
use serde::Deserialize;

/// One waypoint of a lap.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Peak speed on the leg that reaches it, m/s.
    pub speed_m_s: f64,
    /// Hover here before the next leg, s.
    #[serde(default)]
    pub hold_s: f64,
}

/// `[trajectory]` of a quadrotor world.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrajectorySpec {
    /// The lap's waypoints (the lap starts from the first).
    pub waypoints: Vec<Waypoint>,
    /// Laps flown.
    #[serde(default = "d_laps")]
    pub laps: u32,
    /// Hover at the first waypoint before the first lap, s.
    #[serde(default)]
    pub start_hold_s: f64,
}
fn d_laps() -> u32 {
    1
}

#[derive(Debug, Clone, Copy)]
struct Leg {
    t0: f64,
    duration: f64,
    from: Vector3<f64>,
    to: Vector3<f64>,
    lap: u32,
}

/// A reference sample: position, velocity, acceleration, lap index.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TrajectorySample {
    /// Position, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Acceleration, m/s².
    pub acceleration_m_s2: [f64; 3],
    /// Lap (from 0); `laps` after the last.
    pub lap: u32,
    /// Index of the waypoint the current leg goes to (0 while holding at the start).
    pub leg_to: usize,
}

/// A flattened trajectory.
#[derive(Debug, Clone)]
pub struct Trajectory {
    legs: Vec<Leg>,
    start: Vector3<f64>,
    end_time_s: f64,
    laps: u32,
    /// When each lap starts and ends, s.
    pub lap_times_s: Vec<(f64, f64)>,
    n_waypoints: usize,
}

impl Trajectory {
    /// Builds the legs of `laps` laps.
    pub fn new(spec: &TrajectorySpec) -> Self {
        let w = &spec.waypoints;
        let mut legs = Vec::new();
        let mut t = spec.start_hold_s;
        let start = Vector3::from(w[0].position_m);
        let mut lap_times = Vec::new();
        let mut pos = start;
        for lap in 0..spec.laps {
            let lap_start = t;
            for k in 0..w.len() {
                // Each lap flies from the current position through every waypoint, ending at the
                // first again.
                let target = w[(k + 1) % w.len()];
                let to = Vector3::from(target.position_m);
                let len = (to - pos).norm();
                let duration = if len > 0.0 {
                    1.875 * len / target.speed_m_s
                } else {
                    0.0
                };
                legs.push(Leg {
                    t0: t,
                    duration,
                    from: pos,
                    to,
                    lap,
                });
                t += duration;
                if target.hold_s > 0.0 {
                    legs.push(Leg {
                        t0: t,
                        duration: target.hold_s,
                        from: to,
                        to,
                        lap,
                    });
                    t += target.hold_s;
                }
                pos = to;
            }
            lap_times.push((lap_start, t));
        }
        Self {
            legs,
            start,
            end_time_s: t,
            laps: spec.laps,
            lap_times_s: lap_times,
            n_waypoints: w.len(),
        }
    }

    /// Time at which the last lap ends, s.
    pub fn end_time_s(&self) -> f64 {
        self.end_time_s
    }

    /// The reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> TrajectorySample {
        let Some(leg) = self.legs.iter().rev().find(|l| t_s >= l.t0) else {
            return TrajectorySample {
                position_m: self.start.into(),
                ..Default::default()
            };
        };
        let idx = self
            .legs
            .iter()
            .position(|l| std::ptr::eq(l, leg))
            .unwrap_or(0);
        let d = leg.to - leg.from;
        if leg.duration <= 0.0 || t_s >= leg.t0 + leg.duration {
            let after_last = idx + 1 == self.legs.len() && t_s >= self.end_time_s;
            return TrajectorySample {
                position_m: leg.to.into(),
                lap: if after_last { self.laps } else { leg.lap },
                leg_to: idx % self.n_waypoints.max(1),
                ..Default::default()
            };
        }
        let u = (t_s - leg.t0) / leg.duration;
        let s = u * u * u * (10.0 - 15.0 * u + 6.0 * u * u);
        let ds = 30.0 * u * u * (1.0 - u) * (1.0 - u) / leg.duration;
        let dds = 60.0 * u * (1.0 - u) * (1.0 - 2.0 * u) / (leg.duration * leg.duration);
        TrajectorySample {
            position_m: (leg.from + d * s).into(),
            velocity_m_s: (d * ds).into(),
            acceleration_m_s2: (d * dds).into(),
            lap: leg.lap,
            leg_to: idx,
        }
    }
}

/// `[control]` gains of the quadrotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QuadGains {
    /// Triple pole of the horizontal position loops, rad/s.
    pub position_pole_rad_s: f64,
    /// Triple pole of the altitude loop, rad/s.
    pub altitude_pole_rad_s: f64,
    /// Double pole of the roll and pitch loops, rad/s.
    pub attitude_pole_rad_s: f64,
    /// Double pole of the yaw loop, rad/s.
    pub yaw_pole_rad_s: f64,
    /// Tilt limit, rad.
    pub max_tilt_rad: f64,
}

/// The state the controller closes on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QuadState {
    /// Position of the centre of mass, m (z: height above the surface below).
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw (Z-Y-X), rad.
    pub rpy_rad: [f64; 3],
    /// Body angular velocity, rad/s.
    pub rates_rad_s: [f64; 3],
}

/// The cascaded controller.
#[derive(Debug, Clone)]
pub struct QuadController {
    gains: QuadGains,
    mass_kg: f64,
    inertia: [f64; 3],
    g: f64,
    integral: [f64; 3],
    alloc_inv: Matrix4<f64>,
    n: usize,
}

/// Output: rotor thrusts applied and required.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct QuadCommand {
    /// Rotor thrust references, N.
    pub rotor_thrust_n: [f64; 4],
    /// Rotor thrusts the nominal model requires for the reference (for the estimator), N.
    pub rotor_thrust_required_n: [f64; 4],
    /// Attitude references (roll, pitch), rad.
    pub attitude_ref_rad: [f64; 2],
}

impl QuadController {
    /// A controller for rotors at `hubs_m` (body frame, about the centre of mass) with spins
    /// `spins` and torque/thrust ratio `c_q_over_c_f`.
    pub fn new(
        gains: QuadGains,
        mass_kg: f64,
        inertia: [f64; 3],
        g: f64,
        hubs_m: &[[f64; 3]],
        spins: &[f64],
        c_q_over_c_f: f64,
    ) -> Option<Self> {
        if hubs_m.len() != 4 {
            return None;
        }
        let mut a = Matrix4::zeros();
        for i in 0..4 {
            a[(0, i)] = 1.0;
            a[(1, i)] = hubs_m[i][1];
            a[(2, i)] = -hubs_m[i][0];
            a[(3, i)] = -spins[i] * c_q_over_c_f;
        }
        Some(Self {
            gains,
            mass_kg,
            inertia,
            g,
            integral: [0.0; 3],
            alloc_inv: a.try_inverse()?,
            n: 4,
        })
    }

    fn allocate(&self, wrench: Vector4<f64>) -> [f64; 4] {
        let f = self.alloc_inv * wrench;
        [f[0].max(0.0), f[1].max(0.0), f[2].max(0.0), f[3].max(0.0)]
    }

    /// One control step.
    pub fn update(
        &mut self,
        s: &QuadState,
        r: &TrajectorySample,
        yaw_ref: f64,
        dt_s: f64,
    ) -> QuadCommand {
        let _ = self.n;
        let mut acc = [0.0; 3];
        for (k, a) in acc.iter_mut().enumerate() {
            let p = if k == 2 {
                self.gains.altitude_pole_rad_s
            } else {
                self.gains.position_pole_rad_s
            };
            let e = r.position_m[k] - s.position_m[k];
            let ed = r.velocity_m_s[k] - s.velocity_m_s[k];
            self.integral[k] = (self.integral[k] + e * dt_s).clamp(-2.0, 2.0);
            *a = r.acceleration_m_s2[k]
                + 3.0 * p * p * e
                + 3.0 * p * ed
                + p * p * p * self.integral[k];
        }
        let (phi, theta, psi) = (s.rpy_rad[0], s.rpy_rad[1], s.rpy_rad[2]);
        let (sy, cy) = psi.sin_cos();
        let ax = cy * acc[0] + sy * acc[1];
        let ay = -sy * acc[0] + cy * acc[1];
        let lim = self.gains.max_tilt_rad;
        let theta_ref = (ax / self.g).clamp(-lim, lim);
        let phi_ref = (-ay / self.g).clamp(-lim, lim);
        let tilt = (phi.cos() * theta.cos()).max(0.5);
        let thrust = (self.mass_kg * (self.g + acc[2]) / tilt).max(0.0);
        let wa = self.gains.attitude_pole_rad_s;
        let wy = self.gains.yaw_pole_rad_s;
        let j = self.inertia;
        let e_yaw = (yaw_ref - psi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        let tau = [
            j[0] * (wa * wa * (phi_ref - phi) - 2.0 * wa * s.rates_rad_s[0]),
            j[1] * (wa * wa * (theta_ref - theta) - 2.0 * wa * s.rates_rad_s[1]),
            j[2] * (wy * wy * e_yaw - 2.0 * wy * s.rates_rad_s[2]),
        ];
        let rotor_thrust_n = self.allocate(Vector4::new(thrust, tau[0], tau[1], tau[2]));
        // The nominal model's thrust for the reference: m·|g + a_ref| shared evenly (no torque
        // in steady flight).
        let need = self.mass_kg
            * Vector3::new(
                r.acceleration_m_s2[0],
                r.acceleration_m_s2[1],
                self.g + r.acceleration_m_s2[2],
            )
            .norm();
        let rotor_thrust_required_n = [need / 4.0; 4];
        QuadCommand {
            rotor_thrust_n,
            rotor_thrust_required_n,
            attitude_ref_rad: [phi_ref, theta_ref],
        }
    }
}

/// Least-squares plane `h_i = z + b·x_i + c·y_i` through rotor heights at body-frame hub
/// positions `(x_i, y_i)`; with `h_i = z − sin θ·x_i + cos θ·sin φ·y_i` for a body at roll φ,
/// pitch θ over a flat surface, returns `(z, φ, θ)`.
#[derive(Debug, Clone)]
pub struct PlaneFit {
    pinv: [[f64; 4]; 3],
}

impl PlaneFit {
    /// For the given hub positions (at least three, not collinear).
    pub fn new(hubs_xy: &[[f64; 2]]) -> Option<Self> {
        if hubs_xy.len() != 4 {
            return None;
        }
        // (AᵀA)⁻¹Aᵀ with rows [1, x_i, y_i].
        let mut ata = Matrix3::zeros();
        for h in hubs_xy {
            let r = Vector3::new(1.0, h[0], h[1]);
            ata += r * r.transpose();
        }
        let inv = ata.try_inverse()?;
        let mut pinv = [[0.0; 4]; 3];
        for (i, h) in hubs_xy.iter().enumerate() {
            let col = inv * Vector3::new(1.0, h[0], h[1]);
            for k in 0..3 {
                pinv[k][i] = col[k];
            }
        }
        Some(Self { pinv })
    }

    /// `(z, roll, pitch)` from the four rotor heights.
    pub fn fit(&self, heights: &[f64]) -> (f64, f64, f64) {
        let mut p = [0.0; 3];
        for (pk, row) in p.iter_mut().zip(&self.pinv) {
            *pk = row.iter().zip(heights).map(|(w, h)| w * h).sum();
        }
        let theta = (-p[1]).clamp(-1.0, 1.0).asin();
        let phi = (p[2] / theta.cos()).clamp(-1.0, 1.0).asin();
        (p[0], phi, theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plane_fit_recovers_height_roll_and_pitch_exactly() {
        let a = 0.1767767;
        let hubs = [[a, a], [-a, a], [-a, -a], [a, -a]];
        let fit = PlaneFit::new(&hubs).unwrap();
        for (z, phi, theta) in [(0.15, 0.0, 0.0), (0.2, 0.05, -0.03), (0.12, -0.1, 0.08)] {
            let h: Vec<f64> = hubs
                .iter()
                .map(|p| z - f64::sin(theta) * p[0] + f64::cos(theta) * f64::sin(phi) * p[1])
                .collect();
            let (zf, pf, tf) = fit.fit(&h);
            assert!(
                (zf - z).abs() < 1e-12 && (pf - phi).abs() < 1e-12 && (tf - theta).abs() < 1e-12
            );
        }
    }

    #[test]
    fn trajectory_is_continuous_in_velocity_and_reaches_the_waypoints() {
        let spec = TrajectorySpec {
            waypoints: vec![
                Waypoint {
                    position_m: [0.0, 0.0, 1.0],
                    speed_m_s: 1.0,
                    hold_s: 0.0,
                },
                Waypoint {
                    position_m: [3.0, 0.0, 1.0],
                    speed_m_s: 2.0,
                    hold_s: 1.0,
                },
                Waypoint {
                    position_m: [3.0, 4.0, 1.0],
                    speed_m_s: 2.0,
                    hold_s: 0.0,
                },
            ],
            laps: 2,
            start_hold_s: 1.0,
        };
        let tr = Trajectory::new(&spec);
        let mut last = tr.sample(0.0);
        let dt = 1e-3;
        let mut t = dt;
        let mut peak: f64 = 0.0;
        while t < tr.end_time_s() + 1.0 {
            let s = tr.sample(t);
            for k in 0..3 {
                assert!(
                    (s.velocity_m_s[k] - last.velocity_m_s[k]).abs() < 0.05,
                    "jump at {t}"
                );
            }
            peak = peak.max(Vector3::from(s.velocity_m_s).norm());
            last = s;
            t += dt;
        }
        assert!((peak - 2.0).abs() < 1e-3, "{peak}");
        assert_eq!(tr.sample(tr.end_time_s() + 0.5).position_m, [0.0, 0.0, 1.0]);
        assert_eq!(tr.lap_times_s.len(), 2);
    }
}
