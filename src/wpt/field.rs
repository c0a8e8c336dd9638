//! A circular transmitter's magnetic vector potential, tabulated once: `A_φ/I(ρ, z)` summed
//! over its turns on a uniform (ρ, z) grid, interpolated bicubically (Catmull–Rom). The mutual
//! inductance of a receiver at *any* pose is then the line integral `∮ A·dl` over the
//! receiver's turns ([`FieldTable::mutual`]): a few hundred table lookups instead of one
//! elliptic-integral evaluation per point and per transmitter turn.
//!
//! It serves the poses the pose table cannot reduce to (gap, offset, tilt) — a receiver whose
//! normal is tilted out of the plane of its offset, as a vehicle rolling and pitching off a
//! pad's axis is — which otherwise need the exact integral (≈ 0.6 ms for the paper's 20 × 10
//! turns). The grid covers `z` from `Z_MIN_M` (clear of the windings) to the link's cut-off
//! distance and `ρ` from 0 to the cut-off plus the receiver's radius; a receiver point outside
//! it falls back to the exact integral. Only transmitters of circular turns are tabulated.

use super::coil::{Coil, Turn};
use super::inductance::loop_vector_potential;
use rapier3d::na::{Isometry3, Point3, Vector3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, OnceLock};

/// Grid spacing, m.
pub(crate) const STEP_M: f64 = 0.003;
/// Lowest height above the transmitter's plane in the grid, m (the windings' field is singular
/// at the wire; 2 cm is well clear of the paper's 4-layer, 13 mm-thick transmitter).
pub(crate) const Z_MIN_M: f64 = 0.02;
/// Points on each receiver turn (the trapezoidal rule on a closed curve converges
/// geometrically; the exact path uses as many).
pub(crate) const POINTS_PER_TURN: usize = super::coil::FAST_POINTS;

/// `A_φ/I` of a transmitter on a (ρ, z) grid, T·m/A.
#[derive(Debug)]
pub struct FieldTable {
    z0_m: f64,
    n_rho: usize,
    n_z: usize,
    inv_step: f64,
    values: Vec<f64>,
}

impl FieldTable {
    /// The table of `tx` out to `reach_m` in ρ and z; `None` when a turn is not a circle.
    pub fn build(tx: &Coil, reach_m: f64) -> Option<Self> {
        let turns: Vec<(f64, f64)> = tx
            .turns
            .iter()
            .map(|t| match *t {
                Turn::Circle { radius_m, z_m } => Some((radius_m, z_m)),
                Turn::Rect { .. } => None,
            })
            .collect::<Option<_>>()?;
        let n_rho = (reach_m / STEP_M).ceil() as usize + 4;
        let n_z = ((reach_m - Z_MIN_M).max(0.0) / STEP_M).ceil() as usize + 4;
        let z0_m = Z_MIN_M - STEP_M;
        let mut values = vec![0.0; n_rho * n_z];
        values
            .par_chunks_mut(n_rho)
            .enumerate()
            .for_each(|(iz, row)| {
                let z = z0_m + iz as f64 * STEP_M;
                for (ir, v) in row.iter_mut().enumerate() {
                    let rho = ir as f64 * STEP_M;
                    *v = turns
                        .iter()
                        .map(|&(a, zt)| loop_vector_potential(a, rho, z - zt))
                        .sum();
                }
            });
        Some(Self {
            z0_m,
            n_rho,
            n_z,
            inv_step: 1.0 / STEP_M,
            values,
        })
    }

    /// `A_φ/I` at (ρ, z), T·m/A; `None` outside the grid.
    #[inline]
    pub fn a_phi(&self, rho_m: f64, z_m: f64) -> Option<f64> {
        let u = rho_m * self.inv_step;
        let w = (z_m - self.z0_m) * self.inv_step;
        // Catmull–Rom needs one point either side: ρ mirrors about the axis (A_φ is odd in ρ).
        if !(u >= 0.0 && w >= 1.0) {
            return None;
        }
        let (iu, iw) = (u.floor() as usize, w.floor() as usize);
        if iu + 2 >= self.n_rho || iw + 2 >= self.n_z {
            return None;
        }
        let (fu, fw) = (u - iu as f64, w - iw as f64);
        let cu = catmull_rom(fu);
        let cw = catmull_rom(fw);
        let mut sum = 0.0;
        for (dz, &wz) in cw.iter().enumerate() {
            let row = &self.values[(iw + dz - 1) * self.n_rho..(iw + dz) * self.n_rho];
            let mut r = 0.0;
            for (dr, &wr) in cu.iter().enumerate() {
                // Column iu − 1 at the axis is −A(Δρ) (odd symmetry).
                let v = match (iu + dr).checked_sub(1) {
                    Some(j) => row[j],
                    None => -row[1],
                };
                r += wr * v;
            }
            sum += wz * r;
        }
        Some(sum)
    }

    /// M between the tabulated transmitter and `rx` at `rel` (the receiver's frame in the
    /// transmitter's), H; `None` when a point of it is outside the grid.
    pub fn mutual(&self, rx: &ReceiverPoints, rel: &Isometry3<f64>) -> Option<f64> {
        let mut sum = 0.0;
        for (p0, t0) in rx.points.iter().zip(&rx.dl) {
            let p = rel * p0;
            let t = rel * t0;
            let rho = (p.x * p.x + p.y * p.y).sqrt();
            if rho < 1e-12 {
                continue;
            }
            let a = self.a_phi(rho, p.z)?;
            sum += a * (-p.y * t.x + p.x * t.y) / rho;
        }
        Some(sum)
    }
}

/// Catmull–Rom weights of the points at −1, 0, 1, 2 for a fraction `t` in [0, 1).
#[inline]
fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// A receiver's turns as quadrature points with their `dl` (the receiver's frame).
#[derive(Debug, Clone)]
pub struct ReceiverPoints {
    points: Vec<Point3<f64>>,
    dl: Vec<Vector3<f64>>,
}

impl ReceiverPoints {
    /// The points of `rx`: `POINTS_PER_TURN` on each circular turn (the trapezoidal rule),
    /// a rectangle's polyline midpoints otherwise.
    pub fn of(rx: &Coil) -> Self {
        let mut points = Vec::new();
        let mut dl = Vec::new();
        for t in &rx.turns {
            match *t {
                Turn::Circle { radius_m: b, z_m } => {
                    let dth = std::f64::consts::TAU / POINTS_PER_TURN as f64;
                    for i in 0..POINTS_PER_TURN {
                        let (s, c) = (i as f64 * dth).sin_cos();
                        points.push(Point3::new(b * c, b * s, z_m));
                        dl.push(Vector3::new(-b * s, b * c, 0.0) * dth);
                    }
                }
                Turn::Rect { .. } => {
                    let poly = t.polyline(super::coil::POLYLINE_SEGMENTS);
                    for k in 0..poly.len() {
                        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
                        points.push(Point3::from((a.coords + b.coords) * 0.5));
                        dl.push(b - a);
                    }
                }
            }
        }
        Self { points, dl }
    }
}

/// The table of `tx` out to `reach_m`, built once per process for each transmitter and reach.
pub fn shared(tx: &Coil, reach_m: f64) -> Option<Arc<FieldTable>> {
    type Cache = Mutex<HashMap<(u64, u64), Option<Arc<FieldTable>>>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for t in &tx.turns {
        let (a, b, c) = match *t {
            Turn::Circle { radius_m, z_m } => (radius_m, z_m, 0.0),
            Turn::Rect { sx_m, sy_m, z_m } => (sx_m, sy_m, z_m),
        };
        for v in [a, b, c] {
            h = (h ^ v.to_bits()).wrapping_mul(0x0100_0000_01b3);
        }
    }
    let key = (h, reach_m.to_bits());
    let cache = CACHE.get_or_init(Default::default);
    if let Some(t) = cache.lock().ok().and_then(|c| c.get(&key).cloned()) {
        return t;
    }
    let table = FieldTable::build(tx, reach_m).map(Arc::new);
    if let Ok(mut c) = cache.lock() {
        c.insert(key, table.clone());
    }
    table
}
