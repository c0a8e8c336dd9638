//! The motor-current estimator of paper 000: each rotor's height from its measured current and
//! its own thrust command, then altitude and pitch by eq. (16). It never reads the true state.
//!
//! **Per rotor.** The out-of-ground-effect current for the thrust the rotor must produce is
//! `I∞ = C_Q/(K_τ·C_F)·F_req` (eq. 10), with `F_req` the thrust the controller's nominal model
//! requires (see [`crate::control`]). The measured current, less the friction current
//! `(D_ω·ω_ref + T_C)/K_τ` that eq. (7) neglects (nominal constants, the ESC's own speed reference;
//! `friction_compensation = false` gives the paper's plain form), and less the current that
//! accelerates the rotor, `J_ω·ω̇/K_τ` — with `ω̇` predicted from the estimator's own speed
//! references through a first-order model of the ESC's speed loop (its nominal bandwidth) — is
//! compared with it:
//! `r = I/I∞`. Eq. (14), `r = 1/(1 + Ca·e^(−Cb·h/R))`, inverted — in the corrected form of
//! the guide's Reference, not the printed eq. (15) — gives `h = −(R/Cb)·ln((1/r − 1)/Ca)`.
//! Domain guard: `r ≥ 1` (at or above I∞: out of ground effect) or a non-finite or non-positive
//! current saturates the height at the ceiling and flags it; `r ≤ 1/(1 + Ca)` (below the model's
//! floor) clamps the height at 0 and flags it. Never NaN.
//!
//! **Nonlinear RLS** (`rls = true`), per rotor, for noisy currents. State: the height `ĥ`, with a
//! scalar covariance `P`. Measurement model: `I = h(ĥ) = I∞/(1 + Ca·e^(−Cb·ĥ/R))`, linearised at
//! the current estimate, `H = ∂h/∂ĥ = I∞·(Cb/R)·E/(1 + E)²` with `E = Ca·e^(−Cb·ĥ/R)`. Update with
//! forgetting factor λ (paper: 0.9985): `K = P·H/(λ + H·P·H)`, `ĥ ← ĥ + K·(I − h(ĥ))`,
//! `P ← (1 − K·H)·P/λ`, with `ĥ` kept in `[0, ceiling]` and `P` bounded (out of ground effect
//! `H → 0` and the forgetting would otherwise wind `P` up). The first estimate is the algebraic
//! inverse, and the filter re-acquires from it when it sits at the ceiling while the current says
//! the rotor is in ground effect again. **Body.** Eq. (16): `z = (h1 + h2)/2`, `θ = asin((h1 − h2)/(2l))`; for more rotors
//! the same idea is a least-squares plane, which the quadrotor adds.

use serde::Deserialize;

/// `[estimator]` of a world file.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EstimatorSpec {
    /// Run the estimator.
    #[serde(default)]
    pub enabled: bool,
    /// Filter the noisy currents with the nonlinear RLS.
    #[serde(default = "d_true")]
    pub rls: bool,
    /// RLS forgetting factor λ.
    #[serde(default = "d_lambda")]
    pub lambda: f64,
    /// Height reported when a rotor is out of ground effect, m.
    #[serde(default = "d_ceiling")]
    pub ceiling_m: f64,
    /// Subtract the nominal friction current before comparing with I∞.
    #[serde(default = "d_true")]
    pub friction_compensation: bool,
    /// Nominal Ca = true Ca × this.
    #[serde(default = "d_one")]
    pub ca_scale: f64,
    /// Nominal Cb = true Cb × this.
    #[serde(default = "d_one")]
    pub cb_scale: f64,
    /// Nominal C_Q = true × this.
    #[serde(default = "d_one")]
    pub c_q_scale: f64,
    /// Nominal K_τ = true × this.
    #[serde(default = "d_one")]
    pub k_tau_scale: f64,
    /// Nominal C_F = true × this.
    #[serde(default = "d_one")]
    pub c_f_scale: f64,
    /// Correction bandwidth of the model-based observer used by `control.feedback = "estimate"`,
    /// rad/s.
    #[serde(default = "d_obs")]
    pub observer_bandwidth_rad_s: f64,
}
fn d_obs() -> f64 {
    1.0
}

fn d_true() -> bool {
    true
}
fn d_lambda() -> f64 {
    0.9985
}
fn d_ceiling() -> f64 {
    1.0
}
fn d_one() -> f64 {
    1.0
}

impl Default for EstimatorSpec {
    fn default() -> Self {
        Self {
            enabled: false,
            rls: true,
            lambda: d_lambda(),
            ceiling_m: d_ceiling(),
            friction_compensation: true,
            ca_scale: 1.0,
            cb_scale: 1.0,
            c_q_scale: 1.0,
            k_tau_scale: 1.0,
            c_f_scale: 1.0,
            observer_bandwidth_rad_s: d_obs(),
        }
    }
}

impl EstimatorSpec {
    /// Checks the values; returns the offending field and why.
    pub(crate) fn validate(&self) -> Result<(), (&'static str, String)> {
        if !(self.lambda > 0.0 && self.lambda <= 1.0) {
            return Err(("lambda", format!("must be in (0, 1], got {}", self.lambda)));
        }
        for (k, v) in [
            ("ceiling_m", self.ceiling_m),
            ("ca_scale", self.ca_scale),
            ("cb_scale", self.cb_scale),
            ("c_q_scale", self.c_q_scale),
            ("k_tau_scale", self.k_tau_scale),
            ("c_f_scale", self.c_f_scale),
            ("observer_bandwidth_rad_s", self.observer_bandwidth_rad_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err((k, format!("must be finite and > 0, got {v}")));
            }
        }
        Ok(())
    }
}

/// The nominal constants of one rotor, as the estimator believes them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RotorNominal {
    /// Rotor radius R, m.
    pub radius_m: f64,
    /// C_F, N·s²/rad².
    pub c_f: f64,
    /// C_Q, N·m·s²/rad².
    pub c_q: f64,
    /// K_τ, N·m/A.
    pub k_tau_nm_a: f64,
    /// D_ω, N·m·s/rad.
    pub viscous_nm_s_rad: f64,
    /// J_ω, kg·m².
    pub inertia_kg_m2: f64,
    /// Bandwidth of the ESC speed loop, rad/s.
    pub esc_bandwidth_rad_s: f64,
    /// T_C, N·m.
    pub coulomb_nm: f64,
    /// Ca.
    pub ca: f64,
    /// Cb.
    pub cb: f64,
}

/// One rotor's estimate.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct RotorEstimate {
    /// Estimated height, m.
    pub height_m: f64,
    /// Whether the estimate is saturated (out of ground effect, or below the model's floor).
    pub saturated: bool,
    /// The measured current ratio `I/I∞` (friction-compensated when enabled).
    pub current_ratio: f64,
}

/// The algebraic inverse of eq. (14) with its domain guard: `(height, saturated)`.
pub fn height_from_ratio(ratio: f64, n: &RotorNominal, ceiling_m: f64) -> (f64, bool) {
    match RatioBounds::new(n, ceiling_m).classify(ratio) {
        Domain::AtCeiling => (ceiling_m, true),
        Domain::AtFloor => (0.0, true),
        Domain::Inside => (height_inside(ratio, n).min(ceiling_m), false),
    }
}

/// `h = −(R/Cb)·ln((1/r − 1)/Ca)`, for a ratio inside the model's domain.
fn height_inside(ratio: f64, n: &RotorNominal) -> f64 {
    -(n.radius_m / n.cb) * ((1.0 / ratio - 1.0) / n.ca).ln()
}

/// Where a current ratio falls in the domain of eq. (14)'s inverse.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Domain {
    /// Out of ground effect or above the ceiling (or not a number).
    AtCeiling,
    /// Below the model's floor `1/(1 + Ca)`.
    AtFloor,
    /// A height in `(0, ceiling)`.
    Inside,
}

/// The ratios that bound the inverse: the floor `1/(1 + Ca)` and the ratio at the ceiling
/// (eq. 14 is increasing in h, so comparing ratios is comparing heights, without the logarithm).
#[derive(Debug, Clone, Copy)]
struct RatioBounds {
    floor: f64,
    ceiling: f64,
}

impl RatioBounds {
    fn new(n: &RotorNominal, ceiling_m: f64) -> Self {
        Self {
            floor: 1.0 / (1.0 + n.ca),
            ceiling: 1.0 / (1.0 + n.ca * (-n.cb * ceiling_m / n.radius_m).exp()),
        }
    }

    fn classify(&self, ratio: f64) -> Domain {
        if !ratio.is_finite() || ratio >= 1.0 || ratio >= self.ceiling {
            Domain::AtCeiling
        } else if ratio <= self.floor {
            Domain::AtFloor
        } else {
            Domain::Inside
        }
    }
}

#[derive(Debug, Clone, Copy)]
struct Rls {
    h: f64,
    p: f64,
    started: bool,
}

/// The estimator's model of one ESC's speed response, for the inertial current.
#[derive(Debug, Clone, Copy, Default)]
struct SpeedModel {
    omega: f64,
    started: bool,
    /// `(dt, 1 − exp(−ω_esc·dt))` for the last step length.
    gain: (f64, f64),
}

/// The estimator for a set of rotors.
#[derive(Debug, Clone)]
pub(crate) struct CurrentEstimator {
    spec: EstimatorSpec,
    nominal: Vec<RotorNominal>,
    bounds: Vec<RatioBounds>,
    rls: Vec<Rls>,
    speed: Vec<SpeedModel>,
    /// Latest per-rotor estimates.
    pub rotors: Vec<RotorEstimate>,
    arm_m: f64,
}

/// Upper bound of the RLS covariance, m²/A²·A² (keeps the gain finite out of ground effect).
const P_MAX: f64 = 1.0;

impl CurrentEstimator {
    /// An estimator for rotors with the given nominal constants and half-spacing `arm_m`.
    pub(crate) fn new(spec: EstimatorSpec, nominal: Vec<RotorNominal>, arm_m: f64) -> Self {
        let n = nominal.len();
        Self {
            spec,
            bounds: nominal
                .iter()
                .map(|r| RatioBounds::new(r, spec.ceiling_m))
                .collect(),
            nominal,
            rls: vec![
                Rls {
                    h: 0.0,
                    p: P_MAX,
                    started: false
                };
                n
            ],
            speed: vec![SpeedModel::default(); n],
            rotors: vec![RotorEstimate::default(); n],
            arm_m,
        }
    }

    /// One update (a control step of `dt_s`) from the measured currents, the required thrusts and
    /// the speed references of the last control step.
    pub(crate) fn update(
        &mut self,
        current_meas_a: &[f64],
        thrust_req_n: &[f64],
        omega_ref_rad_s: &[f64],
        dt_s: f64,
    ) {
        for i in 0..self.nominal.len() {
            let n = self.nominal[i];
            let sm = &mut self.speed[i];
            if !sm.started {
                sm.omega = omega_ref_rad_s[i];
                sm.started = true;
            }
            if sm.gain.0 != dt_s {
                sm.gain = (dt_s, 1.0 - (-n.esc_bandwidth_rad_s * dt_s).exp());
            }
            let d_omega = sm.gain.1 * (omega_ref_rad_s[i] - sm.omega);
            sm.omega += d_omega;
            let inertial = n.inertia_kg_m2 * (d_omega / dt_s) / n.k_tau_nm_a;
            let i_inf = n.c_q / (n.k_tau_nm_a * n.c_f) * thrust_req_n[i].max(0.0);
            let friction = if self.spec.friction_compensation {
                let w = omega_ref_rad_s[i];
                (n.viscous_nm_s_rad * w + n.coulomb_nm * w.signum()) / n.k_tau_nm_a
            } else {
                0.0
            };
            // A spinning motor draws at least its friction current: a reading below half of it
            // is a sensor that has failed (a dropout reads zero), not a height.
            let w_ref = omega_ref_rad_s[i];
            let no_load_a = (n.viscous_nm_s_rad * w_ref.abs() + n.coulomb_nm) / n.k_tau_nm_a;
            let implausible = !current_meas_a[i].is_finite()
                || (w_ref.abs() > 0.0 && current_meas_a[i] < 0.5 * no_load_a);
            if implausible {
                let est = &mut self.rotors[i];
                est.saturated = true;
                est.current_ratio = 0.0;
                continue;
            }
            let current = current_meas_a[i] - friction - inertial;
            let ratio = if i_inf > 0.0 {
                current / i_inf
            } else {
                f64::NAN
            };
            let domain = self.bounds[i].classify(ratio);
            let sat_alg = domain != Domain::Inside;
            let ceiling_m = self.spec.ceiling_m;
            let h_alg = || match domain {
                Domain::AtCeiling => ceiling_m,
                Domain::AtFloor => 0.0,
                Domain::Inside => height_inside(ratio, &n).min(ceiling_m),
            };
            let est = &mut self.rotors[i];
            est.current_ratio = if ratio.is_finite() { ratio } else { 0.0 };
            if !self.spec.rls {
                est.height_m = h_alg();
                est.saturated = sat_alg;
                continue;
            }
            let f = &mut self.rls[i];
            // Start from the algebraic inverse, and re-acquire from it when the filter sits at
            // the ceiling (out of ground effect it has no information: H → 0) while the current
            // says the rotor is back in ground effect.
            if !f.started || (f.h >= ceiling_m && !sat_alg) {
                f.h = h_alg();
                f.p = P_MAX;
                f.started = true;
            }
            if i_inf > 0.0 && current.is_finite() {
                let e = n.ca * (-n.cb * f.h / n.radius_m).exp();
                let predicted = i_inf / (1.0 + e);
                let hh = i_inf * (n.cb / n.radius_m) * e / ((1.0 + e) * (1.0 + e));
                let lambda = self.spec.lambda;
                let k = f.p * hh / (lambda + hh * f.p * hh);
                f.h = (f.h + k * (current - predicted)).clamp(0.0, self.spec.ceiling_m);
                f.p = ((1.0 - k * hh) * f.p / lambda).clamp(1e-12, P_MAX);
            }
            est.height_m = f.h;
            est.saturated = sat_alg || f.h >= self.spec.ceiling_m || f.h <= 0.0;
        }
    }

    /// Eq. (16) for two rotors: `(z, θ)`. Rotor 1 is at x = −l, so θ > 0 raises it.
    pub(crate) fn altitude_pitch(&self) -> (f64, f64) {
        let h1 = self.rotors[0].height_m;
        let h2 = self.rotors.get(1).map_or(h1, |r| r.height_m);
        let s = ((h1 - h2) / (2.0 * self.arm_m)).clamp(-1.0, 1.0);
        (0.5 * (h1 + h2), s.asin())
    }

    /// The saturation ceiling, m.
    pub(crate) fn ceiling_m(&self) -> f64 {
        self.spec.ceiling_m
    }

    /// Whether any rotor's estimate is saturated.
    pub(crate) fn any_saturated(&self) -> bool {
        self.rotors.iter().any(|r| r.saturated)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nominal() -> RotorNominal {
        RotorNominal {
            radius_m: 0.34,
            c_f: 0.399e-3,
            c_q: 9.56e-6,
            k_tau_nm_a: 66.4e-3,
            viscous_nm_s_rad: 0.0,
            inertia_kg_m2: 1e-3,
            esc_bandwidth_rad_s: 500.0,
            coulomb_nm: 0.0,
            ca: 3.11,
            cb: 3.56,
        }
    }

    #[test]
    fn inverse_of_eq14_recovers_the_height() {
        let n = nominal();
        for h in [0.05, 0.1, 0.3, 0.6] {
            let r = 1.0 / (1.0 + n.ca * (-n.cb * h / n.radius_m).exp());
            let (got, sat) = height_from_ratio(r, &n, 1.0);
            assert!(!sat);
            assert!((got - h).abs() < 1e-12);
        }
    }

    #[test]
    fn current_at_or_above_i_inf_saturates_and_flags_never_nan() {
        let n = nominal();
        for r in [1.0, 1.2, f64::INFINITY, f64::NAN] {
            let (h, sat) = height_from_ratio(r, &n, 0.8);
            assert!(sat && h == 0.8, "r = {r}: {h}");
        }
        let (h, sat) = height_from_ratio(0.1, &n, 0.8);
        assert!(sat && h == 0.0);
        // Through the estimator, with and without RLS.
        for rls in [false, true] {
            let spec = EstimatorSpec {
                enabled: true,
                rls,
                ceiling_m: 0.8,
                ..Default::default()
            };
            let mut e = CurrentEstimator::new(spec, vec![n, n], 0.63);
            let i_inf = n.c_q / (n.k_tau_nm_a * n.c_f) * 30.0;
            for _ in 0..100 {
                e.update(
                    &[i_inf * 1.1, f64::NAN],
                    &[30.0, 30.0],
                    &[270.0, 270.0],
                    1e-3,
                );
            }
            let (z, th) = e.altitude_pitch();
            assert!(z.is_finite() && th.is_finite());
            assert!(e.rotors[0].saturated && e.rotors[1].saturated);
            assert_eq!(e.rotors[0].height_m, 0.8);
        }
    }

    #[test]
    fn rls_converges_on_a_noise_free_current() {
        let n = nominal();
        let spec = EstimatorSpec {
            enabled: true,
            ..Default::default()
        };
        let mut e = CurrentEstimator::new(spec, vec![n], 0.63);
        let f = 34.0;
        let i_inf = n.c_q / (n.k_tau_nm_a * n.c_f) * f;
        let mut h_true = 0.3;
        let current = |h: f64| i_inf / (1.0 + n.ca * (-n.cb * h / n.radius_m).exp());
        e.update(&[current(h_true)], &[f], &[270.0], 1e-3);
        assert!((e.rotors[0].height_m - 0.3).abs() < 1e-9);
        // A change of height is followed.
        h_true = 0.25;
        for _ in 0..5000 {
            e.update(&[current(h_true)], &[f], &[270.0], 1e-3);
        }
        assert!(
            (e.rotors[0].height_m - 0.25).abs() < 1e-4,
            "{}",
            e.rotors[0].height_m
        );
    }
}

/// A model-based observer of the bench for closing the loops on the estimate.
///
/// In the paper's model the current carries the height only quasi-statically: at a given rotor
/// speed the torque, hence the current, does not depend on the height, so eq. (14) tells the
/// height only once the rotors carry the weight (eq. 10's `F`). Closed directly on it, the loops
/// see nothing of the bench's motion and fight the ESC's transient currents (a fast internal
/// loop with a gain of about 30). This observer supplies the dynamics from the nominal model
/// driven by the controller's own speed references — predicted rotor speeds through the ESC
/// model, thrusts `C_IGE(ĥ_i)·C_F·ω_i²` at the predicted rotor heights — and is pulled towards
/// the current-based altitude and pitch of eq. (16) by a critically damped correction of
/// bandwidth `ω_o`: `ż = v + 2ω_o·(z_m − z)`, `v̇ = a_model + ω_o²·(z_m − z)`, the same for pitch.
/// It starts from the known take-off height, at rest, and never reads the true state.
#[derive(Debug, Clone)]
pub(crate) struct BenchObserver {
    /// Altitude, m.
    pub z_m: f64,
    /// Vertical velocity, m/s.
    pub vz_m_s: f64,
    /// Pitch, rad.
    pub pitch_rad: f64,
    /// Pitch rate, rad/s.
    pub pitch_rate_rad_s: f64,
    omega_o: f64,
    mass_kg: f64,
    inertia_kg_m2: f64,
    arm_m: f64,
    gravity_m_s2: f64,
}

impl BenchObserver {
    /// An observer starting at `z0_m`, `pitch0_rad`, at rest.
    pub(crate) fn new(
        z0_m: f64,
        pitch0_rad: f64,
        bandwidth_rad_s: f64,
        mass_kg: f64,
        inertia_kg_m2: f64,
        arm_m: f64,
        gravity_m_s2: f64,
    ) -> Self {
        Self {
            z_m: z0_m,
            vz_m_s: 0.0,
            pitch_rad: pitch0_rad,
            pitch_rate_rad_s: 0.0,
            omega_o: bandwidth_rad_s,
            mass_kg,
            inertia_kg_m2,
            arm_m,
            gravity_m_s2,
        }
    }

    /// One step of `dt_s` with the predicted rotor speeds `omega_rad_s` (rotor 1 at −l), the
    /// nominal rotor constants, and the current-based altitude and pitch.
    pub(crate) fn update(
        &mut self,
        omega_rad_s: &[f64],
        nominal: &[RotorNominal],
        z_meas_m: f64,
        pitch_meas_rad: f64,
        dt_s: f64,
    ) {
        let l = self.arm_m;
        let s = self.pitch_rad.sin();
        let heights = [self.z_m + l * s, self.z_m - l * s];
        let mut f = [0.0; 2];
        for i in 0..2.min(nominal.len()) {
            let n = &nominal[i];
            let ge = 1.0 + n.ca * (-n.cb * heights[i].max(0.0) / n.radius_m).exp();
            f[i] = ge * n.c_f * omega_rad_s[i] * omega_rad_s[i];
        }
        let a_z = (f[0] + f[1]) * self.pitch_rad.cos() / self.mass_kg - self.gravity_m_s2;
        let a_th = (f[0] - f[1]) * l / self.inertia_kg_m2;
        let w = self.omega_o;
        let ez = z_meas_m - self.z_m;
        let et = pitch_meas_rad - self.pitch_rad;
        self.vz_m_s += dt_s * (a_z + w * w * ez);
        self.z_m += dt_s * (self.vz_m_s + 2.0 * w * ez);
        self.pitch_rate_rad_s += dt_s * (a_th + w * w * et);
        self.pitch_rad += dt_s * (self.pitch_rate_rad_s + 2.0 * w * et);
    }
}

impl CurrentEstimator {
    /// The nominal constants the estimator uses.
    pub(crate) fn nominal(&self) -> &[RotorNominal] {
        &self.nominal
    }

    /// The predicted rotor speeds of the ESC model, rad/s.
    pub(crate) fn predicted_speeds(&self, out: &mut [f64]) {
        for (o, s) in out.iter_mut().zip(&self.speed) {
            *o = s.omega;
        }
    }
}
