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
