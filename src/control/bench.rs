//! Controllers of the 2-DOF bench (paper 000, Fig. 6): an altitude PID with all three
//! closed-loop poles at `−p_z` on the nominal plant `1/(m·s²)`, a disturbance observer on the
//! altitude loop, a pitch PD with both poles at `−p_θ` on `1/(J·s²)`, allocation by eq. (18b) and
//! the inverse of eq. (8) (no knowledge of the ground effect) for the rotor speed references.
//!
//! Pole placement: `m·s³ + K_d·s² + K_p·s + K_i = m·(s + p)³` gives `K_d = 3mp`, `K_p = 3mp²`,
//! `K_i = mp³`; `J·s² + K_d·s + K_p = J·(s + p)²` gives `K_d = 2Jp`, `K_p = Jp²`. The derivative
//! acts on the measured velocity (rate feedback, so reference steps do not kick), and gravity is
//! fed forward with the nominal mass.
//!
//! The disturbance observer estimates `d = m·dv/dt − u` through a first-order filter of cutoff
//! `g`: `d̂ = g·m·v − x`, `dx/dt = −g·x + g·(u + g·m·v)`, where `u` is the net vertical force the
//! controller commanded; `d̂` is subtracted from the next command. The same observer can be put
//! on the pitch loop (`pitch_dob_cutoff_rad_s`, off in the paper).
//!
//! Besides the command it applies, the controller reports the rotor thrusts its nominal model
//! *requires* to follow the reference: eq. (18b) applied to the nominal inverse dynamics
//! `F_z = m·(g + z̈_ref)`, `T_θ = J·θ̈_ref`. In steady hover these are the thrusts the rotors
//! really produce (F1 = F2 = m·g/2 on the level bench), whatever share of them the feedback,
//! the integrator and the observers supply against the ground effect the controller does not
//! model — which is what the current-based estimator needs for `I∞` (eq. 10). The commands
//! themselves are not used for that: in ground effect they are the free-air thrusts divided by
//! `C_IGE`, which would make `I/I∞ = 1` by construction.

/// Gains of the bench controllers (the world file's `[control]` fills them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BenchControlParams {
    /// Triple pole of the altitude loop, rad/s (paper: 10).
    pub altitude_pole_rad_s: f64,
    /// Double pole of the pitch loop, rad/s (paper: 30).
    pub pitch_pole_rad_s: f64,
    /// Cutoff of the disturbance observer's filter, rad/s; 0 turns it off.
    pub dob_cutoff_rad_s: f64,
    /// Cutoff of a disturbance observer on the pitch loop, rad/s; 0 (the paper) turns it off.
    pub pitch_dob_cutoff_rad_s: f64,
}

impl Default for BenchControlParams {
    fn default() -> Self {
        Self {
            altitude_pole_rad_s: 10.0,
            pitch_pole_rad_s: 30.0,
            dob_cutoff_rad_s: 20.0,
            pitch_dob_cutoff_rad_s: 0.0,
        }
    }
}

/// A velocity-based disturbance observer on a plant `inertia·dv/dt = u + d`, with a first-order
/// filter of cutoff `g`: `d̂ = g·inertia·v − x`, `dx/dt = −g·x + g·(u + g·inertia·v)`.
#[derive(Debug, Clone)]
pub(crate) struct Dob {
    inertia: f64,
    g: f64,
    x: f64,
    last_u: f64,
    started: bool,
}

impl Dob {
    /// An observer for a plant of mass or inertia `inertia`, cutoff `g` rad/s (0: off).
    pub(crate) fn new(inertia: f64, g: f64) -> Self {
        Self {
            inertia,
            g,
            x: 0.0,
            last_u: 0.0,
            started: false,
        }
    }

    /// Updates with the velocity `v` and returns `d̂` (0 when off).
    pub(crate) fn update(&mut self, v: f64, dt_s: f64) -> f64 {
        let (g, j) = (self.g, self.inertia);
        if g <= 0.0 {
            return 0.0;
        }
        if !self.started {
            self.x = g * j * v;
            self.started = true;
        }
        self.x += dt_s * (-g * self.x + g * (self.last_u + g * j * v));
        g * j * v - self.x
    }

    /// Records the effort actually applied this step (seen by the next update).
    pub(crate) fn applied(&mut self, u: f64) {
        self.last_u = u;
    }
}

/// What the bench controller is fed each control step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct BenchFeedback {
    /// Altitude, m.
    pub z_m: f64,
    /// Vertical velocity, m/s.
    pub vz_m_s: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
    /// Pitch rate, rad/s.
    pub pitch_rate_rad_s: f64,
}

/// The reference of one control step, with its accelerations (for the nominal inverse
/// dynamics).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct BenchReference {
    /// Altitude reference, m.
    pub z_m: f64,
    /// Its second derivative, m/s².
    pub z_acc_m_s2: f64,
    /// Pitch reference, rad.
    pub pitch_rad: f64,
    /// Its second derivative, rad/s².
    pub pitch_acc_rad_s2: f64,
}

/// Output of one control step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct BenchCommand {
    /// Total vertical thrust reference `T_z,ref`, N.
    pub thrust_z_n: f64,
    /// Pitch torque reference `T_θ,ref`, N·m.
    pub torque_pitch_nm: f64,
    /// Rotor thrust references `[F1, F2]` by eq. (18b), N.
    pub rotor_thrust_n: [f64; 2],
    /// Rotor thrusts the nominal model requires (before the observers' compensation), N.
    pub rotor_thrust_required_n: [f64; 2],
}

/// Altitude PID + DOB and pitch PD of the bench.
#[derive(Debug, Clone)]
pub(crate) struct BenchController {
    mass_kg: f64,
    inertia_kg_m2: f64,
    gravity_m_s2: f64,
    arm_m: f64,
    kp_z: f64,
    ki_z: f64,
    kd_z: f64,
    kp_th: f64,
    kd_th: f64,
    integral_z: f64,
    dob_z: Dob,
    dob_pitch: Dob,
}

impl BenchController {
    /// Gains by pole placement on the nominal mass `mass_kg`, inertia `inertia_kg_m2` and arm
    /// `arm_m` (half the rotor spacing).
    pub(crate) fn new(
        params: &BenchControlParams,
        mass_kg: f64,
        inertia_kg_m2: f64,
        arm_m: f64,
        gravity_m_s2: f64,
    ) -> Self {
        let pz = params.altitude_pole_rad_s;
        let pt = params.pitch_pole_rad_s;
        Self {
            mass_kg,
            inertia_kg_m2,
            gravity_m_s2,
            arm_m,
            kp_z: 3.0 * mass_kg * pz * pz,
            ki_z: mass_kg * pz * pz * pz,
            kd_z: 3.0 * mass_kg * pz,
            kp_th: inertia_kg_m2 * pt * pt,
            kd_th: 2.0 * inertia_kg_m2 * pt,
            integral_z: 0.0,
            dob_z: Dob::new(mass_kg, params.dob_cutoff_rad_s),
            dob_pitch: Dob::new(inertia_kg_m2, params.pitch_dob_cutoff_rad_s),
        }
    }

    /// One control step of length `dt_s` towards the reference.
    pub(crate) fn update(
        &mut self,
        fb: &BenchFeedback,
        r: &BenchReference,
        dt_s: f64,
    ) -> BenchCommand {
        let (z_ref_m, pitch_ref_rad) = (r.z_m, r.pitch_rad);
        let m = self.mass_kg;
        let d_z = self.dob_z.update(fb.vz_m_s, dt_s);
        let d_pitch = self.dob_pitch.update(fb.pitch_rate_rad_s, dt_s);
        let e_z = z_ref_m - fb.z_m;
        let integral = self.integral_z + e_z * dt_s;
        let u_pid = self.kp_z * e_z + self.ki_z * integral - self.kd_z * fb.vz_m_s;
        let wanted = u_pid - d_z + m * self.gravity_m_s2;
        let e_th = pitch_ref_rad - fb.pitch_rad;
        let u_pd = self.kp_th * e_th - self.kd_th * fb.pitch_rate_rad_s;
        let torque = u_pd - d_pitch;
        let rotor_thrust_n = allocate(wanted, torque, fb.pitch_rad, self.arm_m);
        // What the rotors will actually be asked for, after the allocation's limits.
        let thrust_z = (rotor_thrust_n[0] + rotor_thrust_n[1]) * fb.pitch_rad.cos();
        // Anti-windup: integrate only while the collective is not limited.
        if (thrust_z - wanted).abs() < 1e-9 * (1.0 + wanted.abs()) {
            self.integral_z = integral;
        }
        // The observers must see the effort actually commanded, not the one wanted.
        self.dob_z.applied(thrust_z - m * self.gravity_m_s2);
        self.dob_pitch.applied(torque);
        let required = allocate(
            m * (self.gravity_m_s2 + r.z_acc_m_s2),
            self.inertia_kg_m2 * r.pitch_acc_rad_s2,
            fb.pitch_rad,
            self.arm_m,
        );
        BenchCommand {
            thrust_z_n: thrust_z,
            torque_pitch_nm: torque,
            rotor_thrust_n,
            rotor_thrust_required_n: required,
        }
    }
}

/// Eq. (18b): rotor thrusts from the vertical thrust and the pitch torque. Rotor thrusts cannot
/// be negative; when eq. (18b) would ask for that, the collective is raised just enough to keep
/// the torque (attitude before altitude), so the torque is always delivered exactly.
pub(crate) fn allocate(thrust_z_n: f64, torque_nm: f64, pitch_rad: f64, arm_m: f64) -> [f64; 2] {
    let c = pitch_rad.cos().max(0.1);
    let b = torque_nm / (2.0 * arm_m);
    let a = (thrust_z_n / (2.0 * c)).max(b.abs());
    [a + b, a - b]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn allocation_inverts_eq_18a() {
        let (fz, t, th, l) = (70.0, 3.0, 0.05, 0.63);
        let [f1, f2] = allocate(fz, t, th, l);
        assert!(((f1 + f2) * th.cos() - fz).abs() < 1e-9);
        assert!(((f1 - f2) * l - t).abs() < 1e-9);
    }

    #[test]
    fn pole_placement_gives_a_triple_pole() {
        // Characteristic polynomial m s^3 + kd s^2 + kp s + ki must vanish (with two
        // derivatives) at s = -p.
        let c = BenchController::new(&BenchControlParams::default(), 7.0, 2.34, 0.63, 9.81);
        let p = -10.0f64;
        let poly = |s: f64| 7.0 * s.powi(3) + c.kd_z * s * s + c.kp_z * s + c.ki_z;
        let d1 = |s: f64| 21.0 * s * s + 2.0 * c.kd_z * s + c.kp_z;
        let d2 = |s: f64| 42.0 * s + 2.0 * c.kd_z;
        assert!(poly(p).abs() < 1e-9 && d1(p).abs() < 1e-9 && d2(p).abs() < 1e-9);
        let q = -30.0f64;
        assert!((2.34 * q * q + c.kd_th * q + c.kp_th).abs() < 1e-9);
        assert!((2.0 * 2.34 * q + c.kd_th).abs() < 1e-9);
    }
}
