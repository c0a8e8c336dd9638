//! Identification of the ground-effect current model (paper 000, Fig. 4): Ca and Cb of eq. (14),
//! `I/I∞ = 1/(1 + Ca·e^(−Cb·h/R))`, fitted to logged rotor heights and current ratios by
//! Levenberg–Marquardt (Marquardt's diagonal scaling, a 2-parameter problem solved with
//! nalgebra), with standard errors from `s²·(JᵀJ)⁻¹`, `s² = SSR/(n − 2)`. Reading the points from
//! a run's CSV is [`crate::io::identify`].

use rapier3d::na::{Matrix2, Vector2};
use serde::Serialize;

/// The fit's result.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Fit {
    /// Ca.
    pub ca: f64,
    /// Standard error of Ca.
    pub ca_std_err: f64,
    /// Cb.
    pub cb: f64,
    /// Standard error of Cb.
    pub cb_std_err: f64,
    /// RMS residual of the ratio.
    pub rms_residual: f64,
    /// Points used.
    pub points: usize,
    /// LM iterations taken.
    pub iterations: usize,
}

fn model(ca: f64, cb: f64, h: f64, r: f64) -> (f64, f64, f64) {
    let x = (-cb * h / r).exp();
    let m = 1.0 / (1.0 + ca * x);
    // ∂m/∂Ca, ∂m/∂Cb
    (m, -m * m * x, m * m * ca * x * h / r)
}

/// Fits Ca, Cb to `(height_m, ratio)` points for a rotor of radius `radius_m`.
pub fn fit(points: &[(f64, f64)], radius_m: f64) -> Option<Fit> {
    if points.len() < 3 {
        return None;
    }
    let (mut ca, mut cb) = (2.0, 3.0);
    let ssr = |ca: f64, cb: f64| -> f64 {
        points
            .iter()
            .map(|&(h, y)| (y - model(ca, cb, h, radius_m).0).powi(2))
            .sum()
    };
    let mut cost = ssr(ca, cb);
    let mut mu = 1e-3;
    let mut iterations = 0;
    let normal = |ca: f64, cb: f64| {
        let mut jtj = Matrix2::zeros();
        let mut jte = Vector2::zeros();
        for &(h, y) in points {
            let (m, da, db) = model(ca, cb, h, radius_m);
            let j = Vector2::new(da, db);
            jtj += j * j.transpose();
            jte += j * (y - m);
        }
        (jtj, jte)
    };
    for it in 0..200 {
        iterations = it + 1;
        let (jtj, jte) = normal(ca, cb);
        let mut accepted = false;
        let mut converged = false;
        for _ in 0..30 {
            let mut a = jtj;
            a[(0, 0)] *= 1.0 + mu;
            a[(1, 1)] *= 1.0 + mu;
            let Some(step) = a.lu().solve(&jte) else {
                mu *= 10.0;
                continue;
            };
            let (na, nb) = (ca + step[0], cb + step[1]);
            let c = if na > 0.0 && nb > 0.0 {
                ssr(na, nb)
            } else {
                f64::INFINITY
            };
            if c < cost {
                let rel = (cost - c) / cost.max(1e-300);
                ca = na;
                cb = nb;
                cost = c;
                mu = (mu / 3.0).max(1e-12);
                accepted = true;
                // Converged when a step no longer lowers the cost measurably.
                converged = rel < 1e-12;
                break;
            }
            mu *= 4.0;
        }
        if !accepted || converged {
            break;
        }
    }
    let n = points.len();
    let s2 = cost / (n as f64 - 2.0);
    let (jtj, _) = normal(ca, cb);
    let cov = jtj.try_inverse()? * s2;
    Some(Fit {
        ca,
        ca_std_err: cov[(0, 0)].max(0.0).sqrt(),
        cb,
        cb_std_err: cov[(1, 1)].max(0.0).sqrt(),
        rms_residual: (cost / n as f64).sqrt(),
        points: n,
        iterations,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_exact_coefficients_from_clean_data() {
        let pts: Vec<(f64, f64)> = (0..200)
            .map(|k| {
                let h = 0.05 + k as f64 * 0.005;
                (h, model(3.11, 3.56, h, 0.34).0)
            })
            .collect();
        let f = fit(&pts, 0.34).unwrap();
        assert!(
            (f.ca - 3.11).abs() < 1e-6 && (f.cb - 3.56).abs() < 1e-6,
            "{f:?}"
        );
        assert!(f.rms_residual < 1e-9);
        // Levenberg–Marquardt stops once converged, well before its iteration cap.
        assert!(f.iterations < 100, "{} iterations", f.iterations);
    }
}
