//! Motor and ESC of one rotor.
//!
//! The motor follows paper 000 eq. (6): `J_ω·dω/dt + D_ω·ω = K_τ·I − C_Q·ω² − T_C` (the Coulomb
//! torque opposes the rotation). The ESC closes a PI speed loop from `ω_ref` to a current command,
//! with a feed-forward of the nominal steady current and a current limit; the current follows its
//! command with a first-order lag of time constant `current_tau_s`, integrated exactly. The
//! mechanical equation is integrated by explicit sub-steps of at most `current_tau_s`.

use serde::{Deserialize, Serialize};

/// Electrical and mechanical constants of a motor with its propeller.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MotorParams {
    /// Torque constant `K_τ` in N·m/A.
    pub k_tau_nm_a: f64,
    /// Inertia of motor and propeller `J_ω` in kg·m².
    pub inertia_kg_m2: f64,
    /// Viscous friction `D_ω` in N·m·s/rad.
    pub viscous_nm_s_rad: f64,
    /// Coulomb friction `T_C` in N·m.
    pub coulomb_nm: f64,
    /// Winding resistance (for the copper loss), Ω.
    #[serde(default)]
    pub resistance_ohm: f64,
    /// Rotor speeds above this are a divergence.
    pub omega_max_rad_s: f64,
}

/// The ESC's speed loop.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EscParams {
    /// Bandwidth of the speed loop, rad/s: `K_p = J_ω·bw/K_τ`, `K_i = K_p·bw/10`.
    pub speed_bandwidth_rad_s: f64,
    /// Magnitude limit of the current command, A.
    pub current_limit_a: f64,
    /// Time constant of the current loop, s.
    pub current_tau_s: f64,
}

/// State of a motor and its ESC.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MotorState {
    /// Rotor speed ω, rad/s.
    pub omega_rad_s: f64,
    /// Motor current, A.
    pub current_a: f64,
    /// Integral of the speed error, rad.
    pub speed_error_integral_rad: f64,
    /// Rotor angle (for the ripple), rad, wrapped to [0, 2π).
    pub angle_rad: f64,
}

/// A motor with its ESC: parameters and state.
#[derive(Debug, Clone)]
pub struct Motor {
    /// Constants.
    pub params: MotorParams,
    /// Speed loop.
    pub esc: EscParams,
    /// Counter-torque coefficient of the propeller, N·m·s²/rad².
    pub c_q: f64,
    /// State.
    pub state: MotorState,
    /// Sub-step plan for the last `dt_s`: (dt, sub-steps, sub-step, current-loop factor).
    plan: (f64, usize, f64, f64),
}

impl Motor {
    /// A motor at rest.
    pub fn new(params: MotorParams, esc: EscParams, c_q: f64) -> Self {
        Self {
            params,
            esc,
            c_q,
            state: MotorState::default(),
            plan: (f64::NAN, 1, 0.0, 0.0),
        }
    }

    /// Puts the motor at speed `omega_rad_s` in steady state (the current that holds it).
    pub fn set_steady(&mut self, omega_rad_s: f64) {
        self.state.omega_rad_s = omega_rad_s;
        self.state.current_a = self.steady_current_a(omega_rad_s);
        self.state.speed_error_integral_rad = 0.0;
    }

    /// The current that holds `omega_rad_s` constant: eq. (7) with friction.
    pub fn steady_current_a(&self, omega_rad_s: f64) -> f64 {
        let p = &self.params;
        (self.c_q * omega_rad_s * omega_rad_s
            + p.viscous_nm_s_rad * omega_rad_s
            + p.coulomb_nm * omega_rad_s.signum())
            / p.k_tau_nm_a
    }

    /// Advances the motor by `dt_s` towards `omega_ref_rad_s`.
    pub fn step(&mut self, omega_ref_rad_s: f64, dt_s: f64) {
        let p = self.params;
        let kp = p.inertia_kg_m2 * self.esc.speed_bandwidth_rad_s / p.k_tau_nm_a;
        let ki = kp * self.esc.speed_bandwidth_rad_s / 10.0;
        let limit = self.esc.current_limit_a;
        if self.plan.0 != dt_s {
            let tau = self.esc.current_tau_s.max(1e-9);
            let n = ((dt_s / tau).ceil() as usize).clamp(1, 64);
            let h = dt_s / n as f64;
            self.plan = (dt_s, n, h, 1.0 - (-h / tau).exp());
        }
        let (_, n, h, alpha) = self.plan;
        let feed_forward = self.steady_current_a(omega_ref_rad_s);
        for _ in 0..n {
            let s = &mut self.state;
            let err = omega_ref_rad_s - s.omega_rad_s;
            let unclamped = feed_forward + kp * err + ki * s.speed_error_integral_rad;
            let command = unclamped.clamp(-limit, limit);
            // Anti-windup: integrate only while the command is not saturated.
            if command == unclamped {
                s.speed_error_integral_rad += err * h;
            }
            s.current_a += (command - s.current_a) * alpha;
            let w = s.omega_rad_s;
            let friction = p.viscous_nm_s_rad * w + p.coulomb_nm * w.signum();
            let accel =
                (p.k_tau_nm_a * s.current_a - self.c_q * w * w.abs() - friction) / p.inertia_kg_m2;
            s.omega_rad_s = w + accel * h;
            s.angle_rad += s.omega_rad_s * h;
        }
        self.state.angle_rad = self.state.angle_rad.rem_euclid(std::f64::consts::TAU);
    }

    /// Shaft (mechanical) power `K_τ·I·ω` minus nothing: the power the motor delivers, W.
    pub fn mechanical_power_w(&self) -> f64 {
        self.params.k_tau_nm_a * self.state.current_a * self.state.omega_rad_s
    }

    /// Electrical input power: mechanical power plus the copper loss `I²·R`, W.
    pub fn electrical_power_w(&self) -> f64 {
        let i = self.state.current_a;
        self.mechanical_power_w() + i * i * self.params.resistance_ohm
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motor() -> Motor {
        Motor::new(
            MotorParams {
                k_tau_nm_a: 66.4e-3,
                inertia_kg_m2: 2.0e-3,
                viscous_nm_s_rad: 4.6e-6,
                coulomb_nm: 2.4e-3,
                resistance_ohm: 0.05,
                omega_max_rad_s: 800.0,
            },
            EscParams {
                speed_bandwidth_rad_s: 200.0,
                current_limit_a: 60.0,
                current_tau_s: 0.5e-3,
            },
            9.56e-6,
        )
    }

    #[test]
    fn speed_loop_settles_on_the_reference_with_the_eq7_current() {
        let mut m = motor();
        for _ in 0..3000 {
            m.step(300.0, 1e-3);
        }
        assert!((m.state.omega_rad_s - 300.0).abs() < 1e-6);
        // Steady state of eq. (6): K_τ·I = C_Q·ω² + D_ω·ω + T_C.
        let expect = (9.56e-6 * 300.0f64.powi(2) + 4.6e-6 * 300.0 + 2.4e-3) / 66.4e-3;
        assert!((m.state.current_a - expect).abs() < 1e-6 * expect);
    }

    #[test]
    fn current_limit_holds_during_a_large_step() {
        let mut m = motor();
        m.step(800.0, 1e-3);
        assert!(m.state.current_a <= 60.0 + 1e-9);
    }
}
