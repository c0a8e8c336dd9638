//! Aerodynamics off hover, after RotorPy's lumped-parameter wrenches (Folk et al., 2023): the
//! body's drag, quadratic in the airspeed per body axis, and each rotor's drag — the in-plane
//! H-force, linear in the rotor's in-plane airspeed — and the thrust change with axial inflow in
//! climb and descent, both proportional to the rotor speed:
//!
//! `F_rotor = −ω·(k_d·v_∥ + k_z·v_⊥)` (v_∥ in the disc's plane, v_⊥ along its axis, both the
//! hub's velocity relative to the air), `F_body,j = −½ρ·(C_D A)_j·|v|·v_j` in body axes.
//!
//! A vehicle's coefficients live in its sidecar's `[drag]` (zero when absent: still-air hover is
//! unchanged by this module).

use serde::Deserialize;

/// Air density at sea level in the ISA, kg/m³.
pub(crate) const SEA_LEVEL_DENSITY_KG_M3: f64 = 1.225;

/// `[drag]` of a model's sidecar.
#[derive(Debug, Clone, Copy, Default, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Drag {
    /// Drag coefficient times reference area along body x, y and z, m².
    #[serde(default)]
    pub body_cd_area_m2: [f64; 3],
    /// Rotor drag `k_d`: in-plane force per unit rotor speed and in-plane airspeed, N·s/(m·rad).
    #[serde(default)]
    pub rotor_drag_n_s2_m_rad: f64,
    /// Axial inflow `k_z`: thrust change per unit rotor speed and axial airspeed (climb
    /// positive), N·s/(m·rad).
    #[serde(default)]
    pub rotor_inflow_n_s2_m_rad: f64,
}

impl Drag {
    /// The body's drag for the air-relative velocity `v_body_m_s` of the body (body frame) in air
    /// of density `rho_kg_m3`, body frame, N.
    pub(crate) fn body_force_n(&self, v_body_m_s: [f64; 3], rho_kg_m3: f64) -> [f64; 3] {
        let speed = (v_body_m_s[0].powi(2) + v_body_m_s[1].powi(2) + v_body_m_s[2].powi(2)).sqrt();
        let q = -0.5 * rho_kg_m3 * speed;
        [
            q * self.body_cd_area_m2[0] * v_body_m_s[0],
            q * self.body_cd_area_m2[1] * v_body_m_s[1],
            q * self.body_cd_area_m2[2] * v_body_m_s[2],
        ]
    }

    /// One rotor's drag and inflow force at speed `omega_rad_s` for the hub's air-relative
    /// velocity `v_m_s` and the unit thrust axis `axis` (both in one frame), N.
    pub(crate) fn rotor_force_n(
        &self,
        omega_rad_s: f64,
        v_m_s: [f64; 3],
        axis: [f64; 3],
    ) -> [f64; 3] {
        let w = omega_rad_s.abs();
        let along = v_m_s[0] * axis[0] + v_m_s[1] * axis[1] + v_m_s[2] * axis[2];
        let mut f = [0.0; 3];
        for k in 0..3 {
            let v_axial = along * axis[k];
            let v_plane = v_m_s[k] - v_axial;
            f[k] = -w
                * (self.rotor_drag_n_s2_m_rad * v_plane + self.rotor_inflow_n_s2_m_rad * v_axial);
        }
        f
    }

    /// Whether any coefficient is non-zero.
    pub(crate) fn is_active(&self) -> bool {
        self.body_cd_area_m2.iter().any(|c| *c != 0.0)
            || self.rotor_drag_n_s2_m_rad != 0.0
            || self.rotor_inflow_n_s2_m_rad != 0.0
    }

    /// Checks the coefficients; returns the offending field and why.
    pub(crate) fn validate(&self) -> Result<(), (&'static str, String)> {
        if self
            .body_cd_area_m2
            .iter()
            .any(|c| !(c.is_finite() && *c >= 0.0))
        {
            return Err(("drag.body_cd_area_m2", "each must be finite and ≥ 0".into()));
        }
        for (f, v) in [
            ("drag.rotor_drag_n_s2_m_rad", self.rotor_drag_n_s2_m_rad),
            ("drag.rotor_inflow_n_s2_m_rad", self.rotor_inflow_n_s2_m_rad),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((f, format!("must be finite and ≥ 0, got {v}")));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotor_force_splits_into_in_plane_drag_and_axial_inflow() {
        let d = Drag {
            body_cd_area_m2: [0.02, 0.02, 0.04],
            rotor_drag_n_s2_m_rad: 2e-4,
            rotor_inflow_n_s2_m_rad: 7e-4,
        };
        // Axis +z, air from +x at 3 m/s and a 1 m/s climb: drag opposes x, thrust falls.
        let f = d.rotor_force_n(500.0, [3.0, 0.0, 1.0], [0.0, 0.0, 1.0]);
        assert!((f[0] + 500.0 * 2e-4 * 3.0).abs() < 1e-12);
        assert!((f[2] + 500.0 * 7e-4).abs() < 1e-12);
        let b = d.body_force_n([0.0, 4.0, 0.0], 1.225);
        assert!((b[1] + 0.5 * 1.225 * 0.02 * 16.0).abs() < 1e-12);
        assert!(Drag::default().validate().is_ok() && !Drag::default().is_active());
    }
}
