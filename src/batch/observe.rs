//! A batch's observation vector: which names it may hold (a vehicle's CSV columns and the
//! [`DERIVED`] ones), where each value comes from, and the [`Probe`] that keeps what a derived
//! value needs between steps — the velocity at the start of the last step, for the specific
//! force — with the quaternion rotation that takes it into the body frame.

use crate::error::{Error, Result};
use crate::io::columns::Layout;
use crate::sim::{Simulation, Vehicle};

/// Observation names that are not CSV columns: the body-frame specific force averaged over the
/// last [`super::BatchSim::step`] (`f_body_*_m_s2`, m/s²: what a delta-velocity IMU reports,
/// Δv/Δt − g rotated into the body), and the attitude quaternion `world_from_body`
/// (`qx`, `qy`, `qz`, `qw`, unitless).
pub const DERIVED: [&str; 7] = [
    "f_body_x_m_s2",
    "f_body_y_m_s2",
    "f_body_z_m_s2",
    "qx",
    "qy",
    "qz",
    "qw",
];

/// Where one observation value comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Source {
    /// The CSV column at this index of the vehicle's [`Layout`].
    Column(usize),
    /// The [`DERIVED`] value at this index.
    Derived(usize),
}

/// The source of each of `names` in `layout`, or the batch error naming the first unknown one.
pub(crate) fn sources(layout: &Layout, names: &[String]) -> Result<Vec<Source>> {
    names
        .iter()
        .map(|n| {
            if let Some(i) = layout.names().iter().position(|c| c == n) {
                Ok(Source::Column(i))
            } else if let Some(i) = DERIVED.iter().position(|c| c == n) {
                Ok(Source::Derived(i))
            } else {
                Err(Error::Batch {
                    message: format!(
                        "no observation `{n}` (the vehicle's columns: {}; and {})",
                        layout.names().join(", "),
                        DERIVED.join(", ")
                    ),
                })
            }
        })
        .collect()
}

/// What one vehicle's observation needs between steps: its velocity at the start of the last
/// step, the specific force over it, and a reused row of its columns.
#[derive(Debug, Default)]
pub(crate) struct Probe {
    v_prev_m_s: [f64; 3],
    f_body_m_s2: [f64; 3],
    scratch: Vec<f64>,
}

impl Probe {
    /// The probe of vehicle `index` of `sim` at rest in its current state (the specific force
    /// of hovering: `g_m_s2` up, in the body frame).
    pub(crate) fn new(sim: &Simulation, index: usize, g_m_s2: f64) -> Self {
        let v = &sim.vehicles()[index];
        let (_, q) = sim.body_pose(v.reference_body());
        Self {
            v_prev_m_s: velocity_m_s(v),
            f_body_m_s2: rotate_inverse(q, [0.0, 0.0, g_m_s2]),
            scratch: Vec::new(),
        }
    }

    /// After `dt_s` of stepping: the specific force over it.
    pub(crate) fn advanced(&mut self, sim: &Simulation, index: usize, dt_s: f64, g_m_s2: f64) {
        let v = &sim.vehicles()[index];
        let vel = velocity_m_s(v);
        if dt_s > 0.0 {
            let a = [
                (vel[0] - self.v_prev_m_s[0]) / dt_s,
                (vel[1] - self.v_prev_m_s[1]) / dt_s,
                (vel[2] - self.v_prev_m_s[2]) / dt_s + g_m_s2,
            ];
            let (_, q) = sim.body_pose(v.reference_body());
            self.f_body_m_s2 = rotate_inverse(q, a);
        }
        self.v_prev_m_s = vel;
    }

    /// Writes vehicle `index`'s observation into `out` (one value per source).
    pub(crate) fn observe(
        &mut self,
        sim: &Simulation,
        index: usize,
        layout: &Layout,
        sources: &[Source],
        out: &mut [f64],
    ) {
        let v = &sim.vehicles()[index];
        self.scratch.clear();
        let scratch = &mut self.scratch;
        layout.visit(v, |x| scratch.push(x));
        let (_, q) = sim.body_pose(v.reference_body());
        for (o, s) in out.iter_mut().zip(sources) {
            *o = match *s {
                Source::Column(i) => self.scratch.get(i).copied().unwrap_or(f64::NAN),
                Source::Derived(i) if i < 3 => self.f_body_m_s2[i],
                Source::Derived(i) => q[(i - 3).min(3)],
            };
        }
    }
}

/// A multirotor's velocity, m/s (a bench: zero).
fn velocity_m_s(v: &Vehicle) -> [f64; 3] {
    v.as_multirotor()
        .map_or([0.0; 3], |m| m.sample().truth.velocity_m_s)
}

/// `body_from_world · v` for the unit quaternion `q = world_from_body = [x, y, z, w]`: the
/// world vector `v` in the body frame (same units as `v`).
pub(crate) fn rotate_inverse(q: [f64; 4], v: [f64; 3]) -> [f64; 3] {
    let (x, y, z, w) = (-q[0], -q[1], -q[2], q[3]);
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

#[cfg(test)]
mod tests {
    use super::rotate_inverse;

    #[test]
    fn the_inverse_rotation_undoes_a_quarter_turn_about_z() {
        // world_from_body: +90° about z; the world's x axis is the body's −y.
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let v = rotate_inverse([0.0, 0.0, h, h], [1.0, 0.0, 0.0]);
        assert!((v[0]).abs() < 1e-12 && (v[1] + 1.0).abs() < 1e-12 && v[2].abs() < 1e-12);
        assert_eq!(
            rotate_inverse([0.0, 0.0, 0.0, 1.0], [1.0, 2.0, 3.0]),
            [1.0, 2.0, 3.0]
        );
    }
}
