//! The multirotor's cascaded controller and its thrust allocation, for any number of rotors.
//!
//! **Position** (small-angle, documented choice): per axis a PID with acceleration and velocity
//! feed-forward, `a = a_ref + K_p·e + K_d·ė + K_i·∫e`, with all three poles at `−p`
//! (`K_d = 3p`, `K_p = 3p²`, `K_i = p³`; `p_xy` horizontally, `p_z` vertically). The integral is
//! clamped so that it never commands more than `integral_accel_limit_m_s2` (anti-windup), and
//! the vertical demand is held within ±½ g (`VERTICAL_ACCEL_LIMIT_G`) so that a step in the
//! reference does not take the attitude loop's thrust headroom.
//! Gravity is fed forward: collective thrust `T = m·(g + a_z)/(cos φ·cos θ)`. Attitude
//! references from the horizontal acceleration in the yaw frame, `θ_ref = a_x'/g`,
//! `φ_ref = −a_y'/g` (Z up: a positive pitch about +y tilts the thrust towards +x, a positive
//! roll towards −y), clamped at the tilt limit.
//!
//! **Attitude**: per axis a PD with both poles at `−ω_att` on `J·s²` (`K_p = J·ω²`,
//! `K_d = 2J·ω`).
//!
//! **Allocation**: `[T, τx, τy, τz] = A·F` with columns `(1, y_i, −x_i, −s_i·C_Q/C_F)` (hub
//! positions about the centre of mass, spin `s_i`). `F = A⁺·w` with the Moore–Penrose
//! pseudo-inverse, computed once: for four rotors the inverse, for more the least-norm
//! solution (a hexarotor shares the wrench evenly), for three the best fit (yaw is then not
//! controllable: a tricopter needs a tilting rotor, which is not modelled). Thrusts are clamped
//! at zero.

use rapier3d::na::{DMatrix, Vector3};

use super::trajectory::TrajectorySample;

/// The vertical acceleration demand's limit, in g: a step in the reference is flown at no more
/// than half a g up or down, leaving the rotors the headroom the attitude loop needs.
pub(crate) const VERTICAL_ACCEL_LIMIT_G: f64 = 0.5;

/// `[vehicle.control]` gains of a multirotor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MultirotorGains {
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
    /// Largest acceleration the position integrals may command, m/s².
    pub integral_accel_limit_m_s2: f64,
}

impl Default for MultirotorGains {
    /// The shipped quadrotor's gains: position 2, altitude 10 (paper 000's altitude pole),
    /// attitude 20 and yaw 5 rad/s, a 0.35 rad tilt limit, integrals up to 2 m/s².
    fn default() -> Self {
        Self {
            position_pole_rad_s: 2.0,
            altitude_pole_rad_s: 10.0,
            attitude_pole_rad_s: 20.0,
            yaw_pole_rad_s: 5.0,
            max_tilt_rad: 0.35,
            integral_accel_limit_m_s2: 2.0,
        }
    }
}

/// The state the controller closes on.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct MultirotorState {
    /// Position of the body origin, m.
    pub position_m: [f64; 3],
    /// Velocity, m/s.
    pub velocity_m_s: [f64; 3],
    /// Roll, pitch, yaw (Z-Y-X), rad.
    pub rpy_rad: [f64; 3],
    /// Body angular velocity, rad/s.
    pub rates_rad_s: [f64; 3],
}

/// The cascaded controller with its allocation.
#[derive(Debug, Clone)]
pub(crate) struct MultirotorController {
    gains: MultirotorGains,
    mass_kg: f64,
    inertia: [f64; 3],
    g: f64,
    integral: [f64; 3],
    /// `A⁺`, one row of four weights per rotor.
    alloc: Vec<[f64; 4]>,
}

/// Output of one control step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct MultirotorCommand {
    /// Collective thrust, N, and body torques, N·m.
    pub wrench: [f64; 4],
    /// Attitude references (roll, pitch), rad.
    pub attitude_ref_rad: [f64; 2],
    /// The nominal model's thrust per rotor for the reference (for the estimator), N.
    pub thrust_required_per_rotor_n: f64,
}

impl MultirotorController {
    /// A controller for rotors at `hubs_m` (body frame, about the centre of mass) with spins
    /// `spins` and torque/thrust ratio `c_q_over_c_f`. `None` when the rotors cannot produce
    /// thrust, roll and pitch torque independently (fewer than three, or collinear).
    pub(crate) fn new(
        gains: MultirotorGains,
        mass_kg: f64,
        inertia: [f64; 3],
        g: f64,
        hubs_m: &[[f64; 3]],
        spins: &[f64],
        c_q_over_c_f: f64,
    ) -> Option<Self> {
        let n = hubs_m.len();
        if n < 3 || spins.len() != n {
            return None;
        }
        let mut a = DMatrix::<f64>::zeros(4, n);
        for i in 0..n {
            a[(0, i)] = 1.0;
            a[(1, i)] = hubs_m[i][1];
            a[(2, i)] = -hubs_m[i][0];
            a[(3, i)] = -spins[i] * c_q_over_c_f;
        }
        // Thrust, roll and pitch must be independent (and the SVD behind the rank is only
        // asked of finite entries: it does not converge on a NaN).
        if !a.iter().all(|v| v.is_finite()) || a.rows(0, 3).rank(1e-9) < 3 {
            return None;
        }
        // Full row rank (four or more rotors, yaw controllable): A⁺ = Aᵀ(AAᵀ)⁻¹ exactly; else
        // the SVD's pseudo-inverse.
        let pinv = match (&a * a.transpose()).try_inverse() {
            Some(inv) if a.rank(1e-9) == 4 => a.transpose() * inv,
            _ => a.clone().pseudo_inverse(1e-9).ok()?,
        };
        let alloc = (0..n)
            .map(|i| [pinv[(i, 0)], pinv[(i, 1)], pinv[(i, 2)], pinv[(i, 3)]])
            .collect();
        Some(Self {
            gains,
            mass_kg,
            inertia,
            g,
            integral: [0.0; 3],
            alloc,
        })
    }

    /// Rotor thrusts (N, clamped at zero) for a wrench `[T, τx, τy, τz]`, written into `out`.
    pub(crate) fn allocate(&self, wrench: &[f64; 4], out: &mut [f64]) {
        for (o, row) in out.iter_mut().zip(&self.alloc) {
            let f: f64 = row.iter().zip(wrench).map(|(a, w)| a * w).sum();
            *o = f.max(0.0);
        }
    }

    /// One control step towards the reference `r` at heading `yaw_ref`.
    pub(crate) fn update(
        &mut self,
        s: &MultirotorState,
        r: &TrajectorySample,
        yaw_ref: f64,
        dt_s: f64,
    ) -> MultirotorCommand {
        let mut acc = [0.0; 3];
        for (k, a) in acc.iter_mut().enumerate() {
            let p = if k == 2 {
                self.gains.altitude_pole_rad_s
            } else {
                self.gains.position_pole_rad_s
            };
            let ki = p * p * p;
            let limit = self.gains.integral_accel_limit_m_s2 / ki;
            let e = r.position_m[k] - s.position_m[k];
            let ed = r.velocity_m_s[k] - s.velocity_m_s[k];
            self.integral[k] = (self.integral[k] + e * dt_s).clamp(-limit, limit);
            *a = r.acceleration_m_s2[k] + 3.0 * p * p * e + 3.0 * p * ed + ki * self.integral[k];
        }
        // A step in the reference (a new setpoint) asks for more than the rotors have: the
        // vertical demand is held within ±VERTICAL_ACCEL_LIMIT_G·g so that the thrust keeps
        // headroom for the attitude loop (the horizontal demand is held by the tilt limit).
        let a_lim = VERTICAL_ACCEL_LIMIT_G * self.g;
        acc[2] = acc[2].clamp(-a_lim, a_lim);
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
        let e_yaw = wrap_pi(yaw_ref - psi);
        let wrench = [
            thrust,
            j[0] * (wa * wa * (phi_ref - phi) - 2.0 * wa * s.rates_rad_s[0]),
            j[1] * (wa * wa * (theta_ref - theta) - 2.0 * wa * s.rates_rad_s[1]),
            j[2] * (wy * wy * e_yaw - 2.0 * wy * s.rates_rad_s[2]),
        ];
        // The nominal model's thrust for the reference: m·|g + a_ref| along the body's axis at its
        // tilt (a vehicle leaning into a wind carries its weight on a tilted thrust), shared evenly
        // (the torques of steady flight are not known to the nominal model: in wind the rotors'
        // shares differ, and the current-based heights with them).
        let need = self.mass_kg
            * Vector3::new(
                r.acceleration_m_s2[0],
                r.acceleration_m_s2[1],
                self.g + r.acceleration_m_s2[2],
            )
            .norm()
            / tilt;
        MultirotorCommand {
            wrench,
            attitude_ref_rad: [phi_ref, theta_ref],
            thrust_required_per_rotor_n: need / self.alloc.len() as f64,
        }
    }
}

/// An angle wrapped to [−π, π), without a division for the common case of one turn or less.
fn wrap_pi(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&a) {
        a
    } else if (-PI - TAU..PI + TAU).contains(&a) {
        if a < 0.0 { a + TAU } else { a - TAU }
    } else {
        (a + PI).rem_euclid(TAU) - PI
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn gains() -> MultirotorGains {
        MultirotorGains {
            position_pole_rad_s: 2.0,
            altitude_pole_rad_s: 4.0,
            attitude_pole_rad_s: 20.0,
            yaw_pole_rad_s: 5.0,
            max_tilt_rad: 0.35,
            integral_accel_limit_m_s2: 2.0,
        }
    }

    fn hex() -> (Vec<[f64; 3]>, Vec<f64>) {
        let hubs = (0..6)
            .map(|i| {
                let a = std::f64::consts::FRAC_PI_3 * (i as f64 + 0.5);
                [0.275 * a.cos(), 0.275 * a.sin(), 0.0]
            })
            .collect();
        let spins = (0..6)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        (hubs, spins)
    }

    #[test]
    fn allocation_reproduces_the_wrench_for_a_hexarotor() {
        let (hubs, spins) = hex();
        let c =
            MultirotorController::new(gains(), 2.4, [0.02; 3], 9.81, &hubs, &spins, 0.015).unwrap();
        let w = [24.0, 0.3, -0.2, 0.01];
        let mut f = [0.0; 6];
        c.allocate(&w, &mut f);
        // A·F = w, row by row (no thrust clamped here).
        let t: f64 = f.iter().sum();
        let tx: f64 = f.iter().zip(&hubs).map(|(f, h)| f * h[1]).sum();
        let ty: f64 = f.iter().zip(&hubs).map(|(f, h)| -f * h[0]).sum();
        let tz: f64 = f.iter().zip(&spins).map(|(f, s)| -s * 0.015 * f).sum();
        for (a, b) in [t, tx, ty, tz].iter().zip(&w) {
            assert!((a - b).abs() < 1e-9, "{a} vs {b}");
        }
        // Pure thrust is shared evenly.
        c.allocate(&[24.0, 0.0, 0.0, 0.0], &mut f);
        assert!(f.iter().all(|x| (x - 4.0).abs() < 1e-9), "{f:?}");
    }

    #[test]
    fn the_altitude_integral_is_clamped_to_its_acceleration_limit() {
        let (hubs, spins) = hex();
        let mut c =
            MultirotorController::new(gains(), 2.0, [0.02; 3], 9.81, &hubs, &spins, 0.015).unwrap();
        let s = MultirotorState::default();
        let r = TrajectorySample {
            position_m: [0.0, 0.0, 100.0],
            ..Default::default()
        };
        for _ in 0..100_000 {
            c.update(&s, &r, 0.0, 1e-3);
        }
        let ki = 4.0f64.powi(3);
        assert!(
            (c.integral[2] * ki - 2.0).abs() < 1e-9,
            "{}",
            c.integral[2] * ki
        );
    }

    #[test]
    fn collinear_rotors_are_refused() {
        let hubs = [[-0.3, 0.0, 0.0], [0.0, 0.0, 0.0], [0.3, 0.0, 0.0]];
        assert!(
            MultirotorController::new(
                gains(),
                1.0,
                [0.02; 3],
                9.81,
                &hubs,
                &[1.0, -1.0, 1.0],
                0.01
            )
            .is_none()
        );
    }

    #[test]
    fn yaw_error_wraps_to_the_short_way_round() {
        use std::f64::consts::PI;
        for (a, want) in [
            (0.5, 0.5),
            (3.5, 3.5 - 2.0 * PI),
            (-3.5, 2.0 * PI - 3.5),
            (20.0, 20.0 - 6.0 * PI),
        ] {
            assert!((wrap_pi(a) - want).abs() < 1e-12, "{a}: {}", wrap_pi(a));
        }
    }
}
