//! The multirotor's plane fit: rotor heights → height, roll and pitch, for any number of rotors
//! (three or more, hubs not collinear).
//!
//! Least squares `h_i = z + b·x_i + c·y_i` through the heights at body-frame hub positions
//! `(x_i, y_i)` (relative to the hubs' centroid). Over a flat surface a body at roll φ and pitch
//! θ has `h_i = z − sin θ·x_i + cos θ·sin φ·y_i` to first order in the hub height above the
//! body frame, so `θ = asin(−b)`, `φ = asin(c / cos θ)`.

use rapier3d::na::{Matrix3, Vector3};

/// The pseudo-inverse of the hub layout, computed once.
#[derive(Debug, Clone)]
pub(crate) struct PlaneFit {
    /// Row k of `(AᵀA)⁻¹Aᵀ` as one `[z, b, c]` triple per rotor.
    weights: Vec<[f64; 3]>,
}

impl PlaneFit {
    /// For hubs at `hubs_xy` (body frame, about their centroid); `None` for fewer than three
    /// or collinear hubs.
    pub(crate) fn new(hubs_xy: &[[f64; 2]]) -> Option<Self> {
        if hubs_xy.len() < 3 {
            return None;
        }
        let mut ata = Matrix3::zeros();
        for h in hubs_xy {
            let r = Vector3::new(1.0, h[0], h[1]);
            ata += r * r.transpose();
        }
        // Collinear hubs make AᵀA singular; compare its determinant with the spread's scale.
        let scale: f64 = hubs_xy.iter().map(|h| h[0] * h[0] + h[1] * h[1]).sum();
        if ata.determinant().abs() <= 1e-9 * scale * scale {
            return None;
        }
        let inv = ata.try_inverse()?;
        let weights = hubs_xy
            .iter()
            .map(|h| {
                let col = inv * Vector3::new(1.0, h[0], h[1]);
                [col[0], col[1], col[2]]
            })
            .collect();
        Some(Self { weights })
    }

    /// The covariance of the fit's `[z, b, c]` (height, `−sin θ`, `cos θ·sin φ`) per unit
    /// variance of independent rotor heights: `(AᵀA)⁻¹ = Σ_i w_i w_iᵀ`.
    pub(crate) fn unit_covariance(&self) -> [[f64; 3]; 3] {
        let mut c = [[0.0; 3]; 3];
        for w in &self.weights {
            for (i, row) in c.iter_mut().enumerate() {
                for (j, x) in row.iter_mut().enumerate() {
                    *x += w[i] * w[j];
                }
            }
        }
        c
    }

    /// The raw fit `[z, b, c]` of the heights: `h_i = z + b·x_i + c·y_i`.
    pub(crate) fn coefficients(&self, heights: &[f64]) -> [f64; 3] {
        let mut p = [0.0; 3];
        for (w, h) in self.weights.iter().zip(heights) {
            for k in 0..3 {
                p[k] += w[k] * h;
            }
        }
        p
    }

    /// `(z, roll, pitch)` from the rotor heights (in rotor order).
    pub(crate) fn fit(&self, heights: &[f64]) -> (f64, f64, f64) {
        let p = self.coefficients(heights);
        let theta = (-p[1]).clamp(-1.0, 1.0).asin();
        let phi = (p[2] / theta.cos()).clamp(-1.0, 1.0).asin();
        (p[0], phi, theta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check(hubs: &[[f64; 2]]) {
        let fit = PlaneFit::new(hubs).unwrap();
        for (z, phi, theta) in [(0.15, 0.0, 0.0), (0.2, 0.05, -0.03), (0.12, -0.1, 0.08)] {
            let h: Vec<f64> = hubs
                .iter()
                .map(|p| z - f64::sin(theta) * p[0] + f64::cos(theta) * f64::sin(phi) * p[1])
                .collect();
            let (zf, pf, tf) = fit.fit(&h);
            assert!(
                (zf - z).abs() < 1e-12 && (pf - phi).abs() < 1e-12 && (tf - theta).abs() < 1e-12,
                "{hubs:?}: {zf} {pf} {tf}"
            );
        }
    }

    #[test]
    fn recovers_height_roll_and_pitch_exactly_from_four_rotors() {
        let a = 0.1767767;
        check(&[[a, a], [-a, a], [-a, -a], [a, -a]]);
    }

    #[test]
    fn recovers_height_roll_and_pitch_exactly_from_six_rotors() {
        // The F550's hubs: 0.275 m from the centre, 60° apart.
        let hubs: Vec<[f64; 2]> = (0..6)
            .map(|i| {
                let a = std::f64::consts::FRAC_PI_3 * i as f64;
                [0.275 * a.cos(), 0.275 * a.sin()]
            })
            .collect();
        check(&hubs);
    }

    #[test]
    fn recovers_height_roll_and_pitch_exactly_from_three_rotors() {
        check(&[[0.3, 0.0], [-0.15, 0.26], [-0.15, -0.26]]);
    }

    #[test]
    fn collinear_hubs_are_refused() {
        assert!(PlaneFit::new(&[[-0.3, 0.0], [0.0, 0.0], [0.3, 0.0]]).is_none());
        assert!(PlaneFit::new(&[[0.3, 0.0], [-0.3, 0.0]]).is_none());
    }
}
