//! The coupling map: the coupling coefficient k between a pad's coil and a receiver held level
//! at a given gap, over a square grid of receiver positions around the pad — where charging
//! works, as the recording draws it over each pad.

use super::coil::{Coil, mutual};
use rapier3d::na::{Isometry3, Translation3};
use rayon::prelude::*;

/// k over an `n × n` grid in the pad's frame (x, y from `−half_width_m` to `half_width_m`) with
/// the receiver level and its centre at `gap_m` above the pad's mid-plane.
#[derive(Debug, Clone, PartialEq)]
pub struct CouplingMap {
    /// Grid points per side.
    pub n: usize,
    /// Half the side of the square, m.
    pub half_width_m: f64,
    /// The receiver's gap, m.
    pub gap_m: f64,
    /// |k| at grid point `(i, j)` (x index `i`, y index `j`) at `k[j * n + i]`.
    pub k: Vec<f64>,
}

impl CouplingMap {
    /// Evaluates the map (`n ≥ 2` points per side; the mutual inductances on rayon's threads).
    pub fn build(tx: &Coil, rx: &Coil, gap_m: f64, half_width_m: f64, n: usize) -> Self {
        let n = n.max(2);
        let l = (tx.inductance_h * rx.inductance_h).sqrt();
        let k = (0..n * n)
            .into_par_iter()
            .map(|idx| {
                let [x, y] = Self::xy_of(n, half_width_m, idx % n, idx / n);
                let pose = Isometry3::from_parts(
                    Translation3::new(x, y, gap_m),
                    rapier3d::na::UnitQuaternion::identity(),
                );
                (mutual(tx, rx, &pose) / l).abs()
            })
            .collect();
        Self {
            n,
            half_width_m,
            gap_m,
            k,
        }
    }

    fn xy_of(n: usize, half_width_m: f64, i: usize, j: usize) -> [f64; 2] {
        let step = 2.0 * half_width_m / (n - 1) as f64;
        [
            -half_width_m + i as f64 * step,
            -half_width_m + j as f64 * step,
        ]
    }

    /// The pad-frame position `[x, y]` of grid point `(i, j)`, m.
    pub fn xy(&self, i: usize, j: usize) -> [f64; 2] {
        Self::xy_of(self.n, self.half_width_m, i, j)
    }

    /// The largest |k| on the grid.
    pub fn k_max(&self) -> f64 {
        self.k.iter().copied().fold(0.0, f64::max)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    // Some 3e8 filament pairs: minutes unoptimised, a second in release (where CI runs it).
    #[cfg_attr(debug_assertions, ignore = "slow unoptimised: run with --release")]
    fn coupling_map_matches_maxwell_at_the_centre_and_neumann_off_it() {
        use crate::wpt::coil::Turn;
        use crate::wpt::inductance::{circle_polyline, maxwell_coaxial, neumann_polylines};
        let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"));
        let tx = Coil::load(&root.join("models/coils/paper_tx.toml")).unwrap();
        let rx = Coil::load(&root.join("models/coils/paper_rx.toml")).unwrap();
        let (gap, n) = (0.1, 21);
        let map = CouplingMap::build(&tx, &rx, gap, 0.3, n);
        let l = (tx.inductance_h * rx.inductance_h).sqrt();
        let circles = |c: &Coil| -> Vec<(f64, f64)> {
            c.turns
                .iter()
                .map(|t| match *t {
                    Turn::Circle { radius_m, z_m } => (radius_m, z_m),
                    _ => panic!("the paper's coils are circular"),
                })
                .collect()
        };
        // Centre: Maxwell's closed form for coaxial circles, summed over the turn pairs.
        let centre: f64 = circles(&tx)
            .iter()
            .flat_map(|&(ra, za)| {
                circles(&rx)
                    .into_iter()
                    .map(move |(rb, zb)| maxwell_coaxial(ra, rb, gap + zb - za))
            })
            .sum::<f64>()
            / l;
        let k_centre = map.k[(n / 2) * n + n / 2];
        assert!(
            (k_centre / centre.abs() - 1.0).abs() < 1e-9,
            "{k_centre} vs {centre}"
        );
        // Off the axis: the Neumann double integral over polygons of each turn pair.
        for (i, j) in [(12, 13), (14, 10), (17, 3)] {
            let [x, y] = map.xy(i, j);
            let mut m = 0.0;
            for (ra, za) in circles(&tx) {
                let a = circle_polyline(ra, za, 720);
                for (rb, zb) in circles(&rx) {
                    let b: Vec<_> = circle_polyline(rb, zb, 720)
                        .into_iter()
                        .map(|p| p + rapier3d::na::Vector3::new(x, y, gap))
                        .collect();
                    m += neumann_polylines(&a, &b);
                }
            }
            let k = map.k[j * n + i];
            assert!(
                (k - (m / l).abs()).abs() < 2e-4 * centre.abs(),
                "({x:.2}, {y:.2}): map {k}, Neumann {}",
                m / l
            );
        }
        // The peak is over the centre, and the grid is symmetric under (x, y) → (−x, −y).
        assert_eq!(map.k_max(), k_centre);
        for j in 0..n {
            for i in 0..n {
                let d = map.k[j * n + i] - map.k[(n - 1 - j) * n + (n - 1 - i)];
                assert!(d.abs() <= 1e-9 * k_centre, "({i}, {j})");
            }
        }
    }
}
