//! Coils: winding descriptions (`models/coils/*.toml`), their geometry as parry polylines, their
//! self-inductance, and the mutual inductance of a transmitter–receiver pair at any relative
//! pose — exact (see `crate::wpt::inductance`) or from a table over (gap, lateral offset, tilt)
//! built at start-up from the exact integral and interpolated by tricubic Lagrange polynomials.
//!
//! Frames: a coil's frame has its axis along +z and its origin at the centre of its mid-plane.
//! The receiver's pose relative to a transmitter is described by the gap (distance between the
//! mid-planes along the transmitter's axis), the lateral offset along the transmitter's x axis,
//! and the tilt about the receiver's own y axis through its centre (positive tilting its normal
//! towards +x).

use crate::error::{Error, Result};
use crate::util::toml as toml_util;
use crate::wpt::inductance::{
    loop_self_inductance, maxwell_coaxial, mutual_loop_curve, neumann_polylines,
};
use rapier3d::na::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rayon::prelude::*;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Quadrature points per turn of the fast path.
pub(crate) const FAST_POINTS: usize = 32;
/// Segments per circular turn of the polylines (geometry and the Neumann path).
pub const POLYLINE_SEGMENTS: usize = 128;

/// The file schema.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct CoilFile {
    coil: CoilSpec,
}

/// Turn shape.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// Circular turns about a mean radius.
    Circular,
    /// Rectangular turns about mean side lengths.
    Rectangular,
}

/// A coil as its file describes it.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoilSpec {
    /// Name.
    pub name: String,
    /// Turn shape.
    pub shape: Shape,
    /// Mean turn radius (circular), m.
    #[serde(default)]
    pub mean_radius_m: Option<f64>,
    /// Mean side along x (rectangular), m.
    #[serde(default)]
    pub side_x_m: Option<f64>,
    /// Mean side along y (rectangular), m.
    #[serde(default)]
    pub side_y_m: Option<f64>,
    /// Turns side by side in the plane.
    pub turns_radial: u32,
    /// Layers along the axis.
    #[serde(default = "d_one")]
    pub turns_axial: u32,
    /// Centre-to-centre distance of adjacent turns, m.
    pub pitch_m: f64,
    /// Wire radius, m.
    pub wire_radius_m: f64,
    /// Series resistance at the operating frequency, Ω.
    pub resistance_ohm: f64,
    /// Resonant frequency of the compensated coil, Hz.
    #[serde(default)]
    pub resonant_frequency_hz: Option<f64>,
    /// Compensation capacitance, F (gives the resonant frequency with L).
    #[serde(default)]
    pub capacitance_f: Option<f64>,
    /// Measured self-inductance overriding the computed one, H.
    #[serde(default)]
    pub inductance_h: Option<f64>,
}
fn d_one() -> u32 {
    1
}

/// One turn in the coil frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Turn {
    /// A circle of radius `radius_m` in the plane z = `z_m`.
    Circle {
        /// Radius, m.
        radius_m: f64,
        /// Axial position, m.
        z_m: f64,
    },
    /// A rectangle of sides `sx_m` × `sy_m` centred on the axis in the plane z = `z_m`.
    Rect {
        /// Side along x, m.
        sx_m: f64,
        /// Side along y, m.
        sy_m: f64,
        /// Axial position, m.
        z_m: f64,
    },
}

impl Turn {
    /// The turn as a closed polyline.
    pub fn polyline(&self, segments: usize) -> Vec<Point3<f64>> {
        match *self {
            Turn::Circle { radius_m, z_m } => {
                crate::wpt::inductance::circle_polyline(radius_m, z_m, segments)
            }
            Turn::Rect { sx_m, sy_m, z_m } => {
                let (x, y) = (sx_m / 2.0, sy_m / 2.0);
                vec![
                    Point3::new(-x, -y, z_m),
                    Point3::new(x, -y, z_m),
                    Point3::new(x, y, z_m),
                    Point3::new(-x, y, z_m),
                ]
            }
        }
    }
}

/// A built coil.
#[derive(Debug, Clone)]
pub struct Coil {
    /// The file it came from.
    pub path: PathBuf,
    /// Its description.
    pub spec: CoilSpec,
    /// Its turns.
    pub turns: Vec<Turn>,
    /// Self-inductance used (the file's override, or computed), H.
    pub inductance_h: f64,
    /// Self-inductance computed from the geometry, H.
    pub inductance_computed_h: f64,
    /// Resonant angular frequency, rad/s.
    pub omega_rad_s: f64,
    /// The windings as one parry polyline (every turn a closed loop) in the coil frame.
    pub polyline: rapier3d::parry::shape::Polyline,
}

impl Coil {
    /// Loads and validates a coil file.
    pub fn load(path: &Path) -> Result<Self> {
        Self::from_source(path, &toml_util::read_text(path)?)
    }

    /// Loads a coil file once per process: a file read again with the same text gives the same
    /// coil (its windings' polyline and inductances are not built again — a batch of
    /// simulations rebuilt for every episode would otherwise spend most of its set-up there).
    pub(crate) fn load_shared(path: &Path) -> Result<std::sync::Arc<Self>> {
        use std::collections::HashMap;
        use std::sync::{Arc, Mutex, OnceLock};
        type Cache = Mutex<HashMap<std::path::PathBuf, (String, Arc<Coil>)>>;
        static CACHE: OnceLock<Cache> = OnceLock::new();
        let text = toml_util::read_text(path)?;
        let cache = CACHE.get_or_init(Default::default);
        if let Some(coil) = cache.lock().ok().and_then(|c| {
            c.get(path)
                .filter(|(t, _)| *t == text)
                .map(|(_, coil)| coil.clone())
        }) {
            return Ok(coil);
        }
        let coil = Arc::new(Self::from_source(path, &text)?);
        if let Ok(mut c) = cache.lock() {
            c.insert(path.to_path_buf(), (text, coil.clone()));
        }
        Ok(coil)
    }

    /// A coil from the text of a coil file; `path` names the file in errors.
    pub fn from_source(path: &Path, src: &str) -> Result<Self> {
        let file: CoilFile = toml_util::from_str(path, src)?;
        let err = |field: &str, message: String| Error::Invalid {
            path: path.to_path_buf(),
            line: toml_util::locate(src, &format!("coil.{field}")),
            field: format!("coil.{field}"),
            message,
        };
        Self::build(path, file.coil, &err)
    }

    /// Builds a coil from its description; `err` makes the error for a field.
    pub fn build(path: &Path, spec: CoilSpec, err: &dyn Fn(&str, String) -> Error) -> Result<Self> {
        let pos = |f: &str, v: f64| crate::util::check::positive(v).map_err(|m| err(f, m));
        if spec.turns_radial == 0 {
            return Err(err("turns_radial", "must be ≥ 1".into()));
        }
        if spec.turns_axial == 0 {
            return Err(err("turns_axial", "must be ≥ 1".into()));
        }
        let turns = u64::from(spec.turns_radial) * u64::from(spec.turns_axial);
        if turns > MAX_TURNS {
            let field = if spec.turns_radial >= spec.turns_axial {
                "turns_radial"
            } else {
                "turns_axial"
            };
            return Err(err(
                field,
                format!(
                    "{turns} turns: at most {MAX_TURNS} (the inductances pair every two turns)"
                ),
            ));
        }
        pos("pitch_m", spec.pitch_m)?;
        pos("wire_radius_m", spec.wire_radius_m)?;
        pos("resistance_ohm", spec.resistance_ohm)?;
        if spec.pitch_m < 2.0 * spec.wire_radius_m {
            return Err(err(
                "pitch_m",
                format!(
                    "turns overlap: pitch {} m is less than the wire diameter {} m",
                    spec.pitch_m,
                    2.0 * spec.wire_radius_m
                ),
            ));
        }
        let nr = spec.turns_radial as usize;
        let na = spec.turns_axial as usize;
        let half_r = (nr as f64 - 1.0) / 2.0;
        let half_a = (na as f64 - 1.0) / 2.0;
        let mut turns = Vec::with_capacity(nr * na);
        for j in 0..na {
            let z = (j as f64 - half_a) * spec.pitch_m;
            for i in 0..nr {
                let d = (i as f64 - half_r) * spec.pitch_m;
                turns.push(match spec.shape {
                    Shape::Circular => {
                        let r = spec.mean_radius_m.ok_or_else(|| {
                            err("mean_radius_m", "missing field (circular coil)".into())
                        })?;
                        pos("mean_radius_m", r)?;
                        Turn::Circle {
                            radius_m: r + d,
                            z_m: z,
                        }
                    }
                    Shape::Rectangular => {
                        let sx = spec.side_x_m.ok_or_else(|| {
                            err("side_x_m", "missing field (rectangular coil)".into())
                        })?;
                        let sy = spec.side_y_m.ok_or_else(|| {
                            err("side_y_m", "missing field (rectangular coil)".into())
                        })?;
                        pos("side_x_m", sx)?;
                        pos("side_y_m", sy)?;
                        Turn::Rect {
                            sx_m: sx + 2.0 * d,
                            sy_m: sy + 2.0 * d,
                            z_m: z,
                        }
                    }
                });
            }
        }
        // The innermost turn must leave room for the wire.
        let inner = match turns[0] {
            Turn::Circle { radius_m, .. } => radius_m,
            Turn::Rect { sx_m, sy_m, .. } => sx_m.min(sy_m) / 2.0,
        };
        if inner <= 2.0 * spec.wire_radius_m {
            return Err(err(
                "turns_radial",
                format!("the innermost turn ({inner:.4} m) is smaller than the wire allows"),
            ));
        }
        let computed = self_inductance(&turns, spec.wire_radius_m);
        let inductance_h = match spec.inductance_h {
            Some(l) => {
                pos("inductance_h", l)?;
                l
            }
            None => computed,
        };
        let omega_rad_s = match (spec.resonant_frequency_hz, spec.capacitance_f) {
            (Some(f), None) => {
                pos("resonant_frequency_hz", f)?;
                std::f64::consts::TAU * f
            }
            (None, Some(c)) => {
                pos("capacitance_f", c)?;
                1.0 / (inductance_h * c).sqrt()
            }
            _ => {
                return Err(err(
                    "resonant_frequency_hz",
                    "give exactly one of resonant_frequency_hz or capacitance_f".into(),
                ));
            }
        };
        let polyline = parry_polyline(&turns);
        Ok(Self {
            path: path.to_path_buf(),
            spec,
            turns,
            inductance_h,
            inductance_computed_h: computed,
            omega_rad_s,
            polyline,
        })
    }

    /// Largest extent of the windings from the axis, m.
    pub(crate) fn outer_radius_m(&self) -> f64 {
        self.turns
            .iter()
            .map(|t| match *t {
                Turn::Circle { radius_m, .. } => radius_m,
                Turn::Rect { sx_m, sy_m, .. } => 0.5 * (sx_m * sx_m + sy_m * sy_m).sqrt(),
            })
            .fold(0.0, f64::max)
            + self.spec.wire_radius_m
    }

    /// Quality factor at the resonant frequency.
    pub fn quality(&self) -> f64 {
        crate::wpt::circuit::quality(
            self.omega_rad_s,
            self.inductance_h,
            self.spec.resistance_ohm,
        )
    }

    /// The turns as closed polylines in the coil frame (for recordings).
    pub fn turn_polylines(&self, segments: usize) -> Vec<Vec<Point3<f64>>> {
        self.turns.iter().map(|t| t.polyline(segments)).collect()
    }
}

fn parry_polyline(turns: &[Turn]) -> rapier3d::parry::shape::Polyline {
    use rapier3d::math::Vector;
    let mut vertices = Vec::new();
    let mut indices = Vec::new();
    for t in turns {
        let pts = t.polyline(POLYLINE_SEGMENTS);
        let base = vertices.len() as u32;
        let n = pts.len() as u32;
        for p in &pts {
            vertices.push(Vector::new(p.x as f32, p.y as f32, p.z as f32));
        }
        for k in 0..n {
            indices.push([base + k, base + (k + 1) % n]);
        }
    }
    rapier3d::parry::shape::Polyline::new(vertices, Some(indices))
}

/// Self-inductance of a turn alone, H: the round-wire loop formula for circles; for rectangles
/// the high-frequency Grover formula of a rectangle of round wire,
/// `μ0/π·(h·ln(2h/r) + w·ln(2w/r) − 2(h + w) + 2√(h² + w²) − h·asinh(h/w) − w·asinh(w/h))`.
pub(crate) fn turn_self_inductance(t: &Turn, r_w: f64) -> f64 {
    match *t {
        Turn::Circle { radius_m, .. } => loop_self_inductance(radius_m, r_w),
        Turn::Rect {
            sx_m: w, sy_m: h, ..
        } => {
            let d = (h * h + w * w).sqrt();
            crate::wpt::inductance::MU0 / std::f64::consts::PI
                * (h * (2.0 * h / r_w).ln() + w * (2.0 * w / r_w).ln() - 2.0 * (h + w) + 2.0 * d
                    - h * (h / w).asinh()
                    - w * (w / h).asinh())
        }
    }
}

/// `L = Σ L_i + Σ_{i≠j} M_ij` over the turns.
pub(crate) fn self_inductance(turns: &[Turn], r_w: f64) -> f64 {
    let mut l: f64 = turns.iter().map(|t| turn_self_inductance(t, r_w)).sum();
    for i in 0..turns.len() {
        for j in (i + 1)..turns.len() {
            l += 2.0 * turn_mutual(&turns[i], &turns[j], &Isometry3::identity());
        }
    }
    l
}

/// Mutual inductance of turn `b` (pose `pose` in turn `a`'s coil frame) and turn `a`, H.
pub(crate) fn turn_mutual(a: &Turn, b: &Turn, pose: &Isometry3<f64>) -> f64 {
    match (*a, *b) {
        (
            Turn::Circle {
                radius_m: ra,
                z_m: za,
            },
            Turn::Circle {
                radius_m: rb,
                z_m: zb,
            },
        ) => {
            let rel = Translation3::new(0.0, 0.0, -za) * pose * Translation3::new(0.0, 0.0, zb);
            if rel.rotation.angle() == 0.0 && rel.translation.x == 0.0 && rel.translation.y == 0.0 {
                maxwell_coaxial(ra, rb, rel.translation.z)
            } else {
                mutual_loop_curve(ra, rb, &rel, FAST_POINTS)
            }
        }
        _ => {
            let pa = a.polyline(POLYLINE_SEGMENTS);
            let pb: Vec<Point3<f64>> = b
                .polyline(POLYLINE_SEGMENTS)
                .iter()
                .map(|p| pose * p)
                .collect();
            neumann_polylines(&pa, &pb)
        }
    }
}

/// Mutual inductance of coil `rx` at pose `rx_in_tx` (its frame in `tx`'s frame) and coil `tx`,
/// summed over every pair of turns, H.
pub fn mutual(tx: &Coil, rx: &Coil, rx_in_tx: &Isometry3<f64>) -> f64 {
    let mut m = 0.0;
    for a in &tx.turns {
        for b in &rx.turns {
            m += turn_mutual(a, b, rx_in_tx);
        }
    }
    m
}

/// The pose of a receiver at `gap_m` above the transmitter, offset `offset_m` along its x axis
/// and tilted by `tilt_rad` about its own y axis.
pub fn pose(gap_m: f64, offset_m: f64, tilt_rad: f64) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(offset_m, 0.0, gap_m),
        UnitQuaternion::from_axis_angle(&Vector3::y_axis(), tilt_rad),
    )
}

/// Reduces a general relative pose to the table's coordinates (gap, offset along x, tilt about
/// y), when the pose is one of them up to a rotation about the transmitter's axis (which a
/// circular transmitter does not see) and a rotation of a circular receiver about its own axis.
/// `None` when the receiver's normal is tilted out of the plane of the offset.
pub fn table_coordinates(rel: &Isometry3<f64>) -> Option<(f64, f64, f64)> {
    let c = rel.translation.vector;
    let n = rel.rotation * Vector3::z();
    let rho = (c.x * c.x + c.y * c.y).sqrt();
    // Rotate about z so that the offset (or, with no offset, the tilt) lies along +x.
    let (cphi, sphi) = if rho > 1e-9 {
        (c.x / rho, c.y / rho)
    } else {
        let t = (n.x * n.x + n.y * n.y).sqrt();
        if t > 1e-12 {
            (n.x / t, n.y / t)
        } else {
            (1.0, 0.0)
        }
    };
    let nx = cphi * n.x + sphi * n.y;
    let ny = -sphi * n.x + cphi * n.y;
    if ny.abs() > 1e-6 {
        return None;
    }
    Some((c.z, rho, nx.atan2(n.z)))
}

/// Table axis: `n` points from `start` with `step`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Axis {
    /// First value.
    pub start: f64,
    /// Last value.
    pub end: f64,
    /// Spacing.
    pub step: f64,
}

/// Most turns a coil may have (radial × axial).
pub(crate) const MAX_TURNS: u64 = 1000;

/// Most entries a pose table may have (≈ 30 s of both cores to build at ≈ 100 µs each).
pub(crate) const MAX_TABLE_ENTRIES: usize = 500_000;

impl Axis {
    /// Points on the axis.
    pub fn points(&self) -> usize {
        self.len()
    }

    fn len(&self) -> usize {
        ((self.end - self.start) / self.step).round() as usize + 1
    }
    fn value(&self, i: usize) -> f64 {
        self.start + i as f64 * self.step
    }
    fn contains(&self, x: f64) -> bool {
        x >= self.start - 1e-12 && x <= self.end + 1e-12
    }
    /// Index of the first of the four points used and the four Lagrange weights.
    fn weights(&self, x: f64) -> (usize, [f64; 4]) {
        let n = self.len();
        let u = (x - self.start) / self.step;
        let i0 = (u.floor() as isize - 1).clamp(0, n as isize - 4) as usize;
        let t = u - i0 as f64;
        // Lagrange basis on nodes 0, 1, 2, 3.
        let w = [
            -(t - 1.0) * (t - 2.0) * (t - 3.0) / 6.0,
            t * (t - 2.0) * (t - 3.0) / 2.0,
            -t * (t - 1.0) * (t - 3.0) / 2.0,
            t * (t - 1.0) * (t - 2.0) / 6.0,
        ];
        (i0, w)
    }
}

/// M over (gap, offset, tilt) for one transmitter–receiver pair.
#[derive(Debug, Clone)]
pub struct MutualTable {
    /// Gap axis, m.
    pub gap: Axis,
    /// Offset axis, m.
    pub offset: Axis,
    /// Tilt axis, rad.
    pub tilt: Axis,
    values: Vec<f64>,
}

impl MutualTable {
    /// Builds the table from the exact integral, in parallel.
    pub fn build(tx: &Coil, rx: &Coil, gap: Axis, offset: Axis, tilt: Axis) -> Self {
        let (ng, no, nt) = (gap.len(), offset.len(), tilt.len());
        let values = (0..ng * no * nt)
            .into_par_iter()
            .map(|idx| {
                let (i, rest) = (idx / (no * nt), idx % (no * nt));
                let (j, k) = (rest / nt, rest % nt);
                mutual(tx, rx, &pose(gap.value(i), offset.value(j), tilt.value(k)))
            })
            .collect();
        Self {
            gap,
            offset,
            tilt,
            values,
        }
    }

    /// Interpolated M, or `None` outside the table.
    pub fn lookup(&self, gap_m: f64, offset_m: f64, tilt_rad: f64) -> Option<f64> {
        if !(self.gap.contains(gap_m)
            && self.offset.contains(offset_m)
            && self.tilt.contains(tilt_rad))
        {
            return None;
        }
        let (no, nt) = (self.offset.len(), self.tilt.len());
        let (gi, gw) = self.gap.weights(gap_m);
        let (oi, ow) = self.offset.weights(offset_m);
        let (ti, tw) = self.tilt.weights(tilt_rad);
        let mut m = 0.0;
        for (a, wa) in gw.iter().enumerate() {
            for (b, wb) in ow.iter().enumerate() {
                let base = ((gi + a) * no + (oi + b)) * nt + ti;
                for (c, wc) in tw.iter().enumerate() {
                    m += wa * wb * wc * self.values[base + c];
                }
            }
        }
        Some(m)
    }

    /// A table from its values (gap-major, then offset, then tilt), or `None` when their
    /// number does not match the axes.
    pub(crate) fn from_values(
        gap: Axis,
        offset: Axis,
        tilt: Axis,
        values: Vec<f64>,
    ) -> Option<Self> {
        (values.len() == gap.len() * offset.len() * tilt.len()).then_some(Self {
            gap,
            offset,
            tilt,
            values,
        })
    }

    /// The values, gap-major, then offset, then tilt, H.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Entries.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether the table is empty.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }
}

impl Axis {
    /// Checks the axis; the message says why not.
    pub(crate) fn validate(&self) -> std::result::Result<(), String> {
        if !(self.start.is_finite() && self.end.is_finite() && self.step.is_finite()) {
            return Err("must be finite".into());
        }
        if self.step <= 0.0 || self.end <= self.start {
            return Err("needs start < end and step > 0".into());
        }
        if self.len() < 4 {
            return Err("needs at least 4 points for cubic interpolation".into());
        }
        if self.len() > 400 {
            return Err("more than 400 points".into());
        }
        Ok(())
    }
}
