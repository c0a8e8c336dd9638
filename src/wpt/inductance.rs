//! Magnetostatics of windings: mutual inductance by the Neumann integral, self-inductance of
//! multi-turn coils, and the closed forms that check them.
//!
//! - [`neumann_polylines`]: `M = μ0/(4π)·∮∮ dl1·dl2/|r1 − r2|` over two closed polylines. For a
//!   straight source segment the inner integral is exact,
//!   `∫ dl/|r − r(l)| = ln((R_a + R_b + L)/(R_a + R_b − L))`; the outer one is Gauss–Legendre
//!   on each segment of the other polyline.
//! - [`mutual_loop_curve`]: the fast path for a circular source turn: its vector potential in
//!   closed form, `A_φ = μ0/(πk)·√(a/ρ)·((1 − k²/2)·K(k) − E(k))`, `k² = 4aρ/((a+ρ)² + z²)`,
//!   integrated along the other turn (periodic trapezoidal rule, spectrally accurate).
//! - [`maxwell_coaxial`]: Maxwell's formula for coaxial circles,
//!   `M = μ0·√(ab)·((2/k − k)·K(k) − (2/k)·E(k))`, `k² = 4ab/((a+b)² + d²)`.
//! - [`loop_self_inductance`]: a round-wire loop at high frequency (current on the surface),
//!   `μ0·a·(ln(8a/r_w) − 2)`. A multi-turn coil is the sum of its turns' self-inductances plus
//!   the mutual inductances of every pair of distinct turns, `L = Σ L_i + Σ_{i≠j} M_ij` — the
//!   naive `μ0·N²·a·(ln(8a/r_w) − 2)` counts every pair as if the turns coincided.
//!
//! Complete elliptic integrals `K(k)`, `E(k)` by the arithmetic–geometric mean.

use rapier3d::na::{Isometry3, Point3, Vector3};

/// Vacuum permeability μ0, H/m.
pub(crate) const MU0: f64 = 4.0e-7 * std::f64::consts::PI;

/// Complete elliptic integrals of the first and second kind, `(K(k), E(k))`, modulus `k < 1`.
pub(crate) fn elliptic_ke(k: f64) -> (f64, f64) {
    let mut a = 1.0f64;
    let mut b = (1.0 - k * k).max(0.0).sqrt();
    let mut c = k;
    let mut sum = 0.5 * c * c;
    let mut pow2 = 0.5;
    for _ in 0..40 {
        let an = 0.5 * (a + b);
        let bn = (a * b).sqrt();
        c = 0.5 * (a - b);
        pow2 *= 2.0;
        sum += pow2 * c * c;
        a = an;
        b = bn;
        if c.abs() < 1e-16 * a {
            break;
        }
    }
    let kk = std::f64::consts::PI / (2.0 * a);
    (kk, kk * (1.0 - sum))
}

/// Maxwell's mutual inductance of two coaxial circles of radii `a`, `b` at axial distance `d`, H.
pub(crate) fn maxwell_coaxial(a: f64, b: f64, d: f64) -> f64 {
    let k2 = 4.0 * a * b / ((a + b) * (a + b) + d * d);
    let k = k2.sqrt();
    let (kk, ee) = elliptic_ke(k);
    MU0 * (a * b).sqrt() * ((2.0 / k - k) * kk - 2.0 / k * ee)
}

/// Self-inductance of a round-wire circular loop of radius `a`, wire radius `r_w`, at high
/// frequency, H.
pub(crate) fn loop_self_inductance(a: f64, r_w: f64) -> f64 {
    MU0 * a * ((8.0 * a / r_w).ln() - 2.0)
}

/// `A_φ/I` of a circular loop of radius `a` in the plane z = 0, at cylindrical `(ρ, z)`, T·m/A.
pub(crate) fn loop_vector_potential(a: f64, rho: f64, z: f64) -> f64 {
    if rho < 1e-12 * a {
        return 0.0;
    }
    let k2 = 4.0 * a * rho / ((a + rho) * (a + rho) + z * z);
    if k2 < 1e-8 {
        // Far field / near the axis: the dipole limit μ0·a²·ρ / (4·r³).
        let r2 = rho * rho + z * z;
        return MU0 * a * a * rho / (4.0 * r2 * r2.sqrt());
    }
    let k = k2.sqrt();
    let (kk, ee) = elliptic_ke(k);
    MU0 / (std::f64::consts::PI * k) * (a / rho).sqrt() * ((1.0 - 0.5 * k2) * kk - ee)
}

/// Mutual inductance between a circular turn of radius `a` (centre at the origin, axis +z) and a
/// circular turn of radius `b` whose pose in the first turn's frame is `pose` (its own axis +z,
/// centre at its origin), by the fast path with `n` quadrature points, H.
pub(crate) fn mutual_loop_curve(a: f64, b: f64, pose: &Isometry3<f64>, n: usize) -> f64 {
    let mut sum = 0.0;
    let dth = std::f64::consts::TAU / n as f64;
    for i in 0..n {
        let th = i as f64 * dth;
        let (s, c) = th.sin_cos();
        let p = pose * Point3::new(b * c, b * s, 0.0);
        let t = pose * Vector3::new(-b * s, b * c, 0.0);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if rho < 1e-15 {
            continue;
        }
        let a_phi = loop_vector_potential(a, rho, p.z);
        // φ̂ = (−y, x, 0)/ρ
        let phi_dot_t = (-p.y * t.x + p.x * t.y) / rho;
        sum += a_phi * phi_dot_t;
    }
    sum * dth
}

const GAUSS3: [(f64, f64); 3] = [
    (-0.774_596_669_241_483_4, 5.0 / 9.0),
    (0.0, 8.0 / 9.0),
    (0.774_596_669_241_483_4, 5.0 / 9.0),
];

/// Neumann's mutual inductance of two closed polylines (vertices in the same frame, the last
/// joined to the first), H.
pub(crate) fn neumann_polylines(p1: &[Point3<f64>], p2: &[Point3<f64>]) -> f64 {
    let n1 = p1.len();
    let n2 = p2.len();
    let mut total = 0.0;
    for j in 0..n2 {
        let (b0, b1) = (p2[j], p2[(j + 1) % n2]);
        let db = b1 - b0;
        for &(x, w) in &GAUSS3 {
            let q = b0 + db * (0.5 * (x + 1.0));
            // Σ over source segments of t̂_i·ln(...) = the vector potential direction sum.
            let mut a = Vector3::zeros();
            for i in 0..n1 {
                let (a0, a1) = (p1[i], p1[(i + 1) % n1]);
                let da = a1 - a0;
                let l = da.norm();
                if l == 0.0 {
                    continue;
                }
                let ra = (q - a0).norm();
                let rb = (q - a1).norm();
                let num = ra + rb + l;
                let den = (ra + rb - l).max(1e-300);
                a += da * ((num / den).ln() / l);
            }
            total += 0.5 * w * a.dot(&db);
        }
    }
    MU0 / (4.0 * std::f64::consts::PI) * total
}

/// A circle of radius `r` at height `z` as a closed polyline of `n` vertices.
pub(crate) fn circle_polyline(r: f64, z: f64, n: usize) -> Vec<Point3<f64>> {
    (0..n)
        .map(|i| {
            let th = std::f64::consts::TAU * i as f64 / n as f64;
            Point3::new(r * th.cos(), r * th.sin(), z)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wpt::coil::pose;

    #[test]
    fn elliptic_integrals_match_tables() {
        // K(1/√2) = 1.854074677, E(1/√2) = 1.350643881 (Abramowitz & Stegun, m = 0.5).
        let (k, e) = elliptic_ke(0.5f64.sqrt());
        assert!((k - 1.854_074_677_301_372).abs() < 1e-12);
        assert!((e - 1.350_643_881_047_675).abs() < 1e-12);
        let (k0, e0) = elliptic_ke(0.0);
        assert!((k0 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        assert!((e0 - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    }

    #[test]
    fn fast_path_equals_maxwell_for_coaxial_loops() {
        for d in [0.02, 0.05, 0.1, 0.3] {
            let pose = Isometry3::translation(0.0, 0.0, d);
            let m = mutual_loop_curve(0.15, 0.1, &pose, 64);
            let exact = maxwell_coaxial(0.15, 0.1, d);
            assert!((m / exact - 1.0).abs() < 1e-12, "d = {d}: {m} vs {exact}");
        }
    }

    #[test]
    fn neumann_integral_matches_maxwell_for_coaxial_filaments() {
        for (gap, nh) in [(0.05, 118.4650), (0.10, 68.8251), (0.20, 24.8128)] {
            let a = circle_polyline(0.15, 0.0, 1024);
            let b = circle_polyline(0.10, gap, 1024);
            let m = neumann_polylines(&a, &b) * 1e9;
            assert!(
                (m / nh - 1.0).abs() < 1e-4,
                "gap {gap}: Neumann {m} nH, Maxwell {nh}"
            );
            let closed = maxwell_coaxial(0.15, 0.10, gap) * 1e9;
            assert!((closed / nh - 1.0).abs() < 1e-6, "closed form {closed}");
            let fast =
                mutual_loop_curve(0.15, 0.10, &Isometry3::translation(0.0, 0.0, gap), 64) * 1e9;
            assert!((fast / nh - 1.0).abs() < 1e-6, "fast path {fast}");
        }
    }

    /// B of a closed polyline carrying 1 A at `p`, by the exact field of each straight segment
    /// (`μ0/(4π)·(t̂ × r̂⊥)·(cos α1 − cos α2)/d`).
    fn biot_savart(poly: &[Point3<f64>], p: &Point3<f64>) -> Vector3<f64> {
        let mut b = Vector3::zeros();
        for i in 0..poly.len() {
            let (a0, a1) = (poly[i], poly[(i + 1) % poly.len()]);
            let l = a1 - a0;
            let t = l.normalize();
            let r0 = p - a0;
            let along = r0.dot(&t);
            let perp = r0 - t * along;
            let d = perp.norm();
            let c1 = along / r0.norm();
            let c2 = (along - l.norm()) / (p - a1).norm();
            b += t.cross(&(perp / d)) * ((c1 - c2) / d);
        }
        b * (MU0 / (4.0 * std::f64::consts::PI))
    }

    #[test]
    fn offset_and_tilted_loops_match_the_flux_of_the_biot_savart_field() {
        let (ra, rb) = (0.15, 0.10);
        let tx = circle_polyline(ra, 0.0, 2048);
        for (gap, off, tilt) in [(0.10, 0.05, 0.0), (0.08, 0.0, 0.3), (0.12, 0.07, -0.25)] {
            let rx_pose = pose(gap, off, tilt);
            // Flux through the receiver disk: Gauss–Legendre (16 nodes) in r, trapezoid in θ.
            let (xs, ws) = gauss_legendre(24);
            let n_th = 128;
            let normal = rx_pose.rotation * Vector3::z();
            let mut flux = 0.0;
            for (x, w) in xs.iter().zip(&ws) {
                let r = 0.5 * rb * (x + 1.0);
                for j in 0..n_th {
                    let th = std::f64::consts::TAU * j as f64 / n_th as f64;
                    let p = rx_pose * Point3::new(r * th.cos(), r * th.sin(), 0.0);
                    let b = biot_savart(&tx, &p);
                    flux +=
                        b.dot(&normal) * r * (0.5 * rb * w) * (std::f64::consts::TAU / n_th as f64);
                }
            }
            let fast = mutual_loop_curve(ra, rb, &rx_pose, 64);
            let rx: Vec<Point3<f64>> = circle_polyline(rb, 0.0, 1024)
                .iter()
                .map(|p| rx_pose * p)
                .collect();
            let neumann = neumann_polylines(&circle_polyline(ra, 0.0, 1024), &rx);
            assert!(
                (fast / flux - 1.0).abs() < 1e-3,
                "fast {fast} vs flux {flux}"
            );
            assert!(
                (neumann / flux - 1.0).abs() < 1e-3,
                "Neumann {neumann} vs flux {flux}"
            );
        }
    }

    fn gauss_legendre(n: usize) -> (Vec<f64>, Vec<f64>) {
        // Newton on Legendre polynomials.
        let mut xs = Vec::new();
        let mut ws = Vec::new();
        for i in 0..n {
            let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (n as f64 + 0.5)).cos();
            for _ in 0..100 {
                let (mut p0, mut p1) = (1.0, x);
                for k in 2..=n {
                    let p2 = ((2 * k - 1) as f64 * x * p1 - (k - 1) as f64 * p0) / k as f64;
                    p0 = p1;
                    p1 = p2;
                }
                let dp = n as f64 * (x * p1 - p0) / (x * x - 1.0);
                let dx = p1 / dp;
                x -= dx;
                if dx.abs() < 1e-15 {
                    let w = 2.0 / ((1.0 - x * x) * dp * dp);
                    xs.push(x);
                    ws.push(w);
                    break;
                }
            }
        }
        (xs, ws)
    }
}
