//! The Rerun recording (`--record FILE.rrd`, cargo feature `rerun`, pinned to rerun 0.36.3; the
//! rerun viewer / rerun-sdk 0.36.3 and newer read it).
//!
//! Layout (Z-up world, SI units, timeline `sim_time` in seconds):
//! - `world/ground`, `world/pads/<name>` — static boxes;
//! - `world/vehicle/<link>` — one transform per body per logged step, its visuals static below;
//! - `world/thrust/rotor<i>` — the thrust arrow at each hub (1 m per 50 N);
//! - time series, one plot each with named lines: `signals/z_m` (z, z_ref),
//!   `signals/pitch_rad` (pitch, pitch_ref), and per quantity one line per rotor:
//!   `signals/current_a` (true and measured), `signals/thrust_n`, `signals/ge_factor`,
//!   `signals/rotor_height_m`, `signals/omega_rad_s`;
//! - with coils: `world/coils/<pad>` and `world/vehicle/<link>/receiver_coil` as line strips,
//!   `signals/coupling_k`, `signals/efficiency`, `signals/power_w` (received, input).
//!
//! rerun uses its own glam; everything crosses here as plain `f32` arrays.

use crate::error::{Error, Result};
use crate::sim::{Simulation, Visual};
use std::path::{Path, PathBuf};

/// Scale of the thrust arrows, m per N.
pub const ARROW_M_PER_N: f32 = 1.0 / 50.0;

/// Writes a simulation to an `.rrd` file.
pub struct Recorder {
    rec: rerun::RecordingStream,
    path: PathBuf,
    body_paths: Vec<String>,
    arrow_paths: Vec<String>,
    scratch: Vec<f64>,
    estimator: bool,
}

fn rec_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Recording {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

fn f3(a: [f64; 3]) -> [f32; 3] {
    [a[0] as f32, a[1] as f32, a[2] as f32]
}

fn quat(q: [f64; 4]) -> rerun::Quaternion {
    rerun::Quaternion::from_xyzw([q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32])
}

impl Recorder {
    /// Opens `path` and logs the static scene of `sim`.
    pub fn create(path: &Path, sim: &Simulation) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let rec = rerun::RecordingStreamBuilder::new("dronecoil")
            .save(path)
            .map_err(|e| rec_err(path, e))?;
        let e = |r: std::result::Result<(), rerun::RecordingStreamError>| {
            r.map_err(|e| rec_err(path, e))
        };
        e(rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()))?;
        for b in sim.statics() {
            let entity = if b.name == "ground" {
                "world/ground".to_string()
            } else {
                format!("world/pads/{}", b.name)
            };
            let color = if b.name == "ground" {
                rerun::Color::from_rgb(90, 90, 90)
            } else {
                rerun::Color::from_rgb(200, 140, 40)
            };
            e(rec.log_static(
                entity,
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [f3(b.center_m)],
                    [f3(b.half_extents_m)],
                )
                .with_rotation_axis_angles([rerun::RotationAxisAngle::new(
                    [0.0, 0.0, 1.0],
                    rerun::Angle::from_radians(b.yaw_rad as f32),
                )])
                .with_colors([color])
                .with_fill_mode(rerun::FillMode::Solid),
            ))?;
        }
        let mut body_paths = Vec::new();
        for b in sim.bodies() {
            let entity = format!("world/vehicle/{}", b.name);
            for (k, v) in b.visuals.iter().enumerate() {
                let vis = format!("{entity}/visual{k}");
                match v {
                    Visual::Box {
                        offset_m,
                        rotation_xyzw,
                        half_extents_m,
                    } => e(rec.log_static(
                        vis,
                        &rerun::Boxes3D::from_centers_and_half_sizes(
                            [f3(*offset_m)],
                            [f3(*half_extents_m)],
                        )
                        .with_quaternions([quat(*rotation_xyzw)])
                        .with_colors([rerun::Color::from_rgb(60, 120, 200)])
                        .with_fill_mode(rerun::FillMode::Solid),
                    ))?,
                    Visual::Cylinder {
                        offset_m,
                        rotation_xyzw,
                        radius_m,
                        length_m,
                    } => e(rec.log_static(
                        vis,
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [*length_m as f32],
                            [*radius_m as f32],
                        )
                        .with_centers([f3(*offset_m)])
                        .with_quaternions([quat(*rotation_xyzw)])
                        .with_colors([rerun::Color::from_unmultiplied_rgba(220, 220, 220, 120)]),
                    ))?,
                }
            }
            body_paths.push(entity);
        }
        // Coils: each pad's windings in the world, the receiver's under the body it rides on.
        if let Some(link) = sim.link() {
            let strips = |coil: &crate::coil::Coil,
                          pose: &rapier3d::na::Isometry3<f64>|
             -> Vec<Vec<[f32; 3]>> {
                coil.turn_polylines(96)
                    .into_iter()
                    .map(|turn| {
                        let mut v: Vec<[f32; 3]> = turn
                            .iter()
                            .map(|p| {
                                let q = pose * p;
                                [q.x as f32, q.y as f32, q.z as f32]
                            })
                            .collect();
                        v.push(v[0]);
                        v
                    })
                    .collect()
            };
            for pad in &link.pads {
                e(rec.log_static(
                    format!("world/coils/{}", pad.name),
                    &rerun::LineStrips3D::new(strips(&pad.coil, &pad.world_from_pad))
                        .with_colors([rerun::Color::from_rgb(240, 120, 30)]),
                ))?;
            }
            if let Some((body, pose)) = sim.receiver_mount()
                && let Some(b) = sim.bodies().iter().position(|b| b.handle == body)
            {
                e(rec.log_static(
                    format!("{}/receiver_coil", body_paths[b]),
                    &rerun::LineStrips3D::new(strips(&link.receiver, &pose))
                        .with_colors([rerun::Color::from_rgb(40, 200, 120)]),
                ))?;
            }
            e(rec.log_static(
                "signals/power_w",
                &rerun::SeriesLines::new().with_names(["received", "input"]),
            ))?;
        }
        // Free flyers: the route (one lap of the reference, sampled) and their signals.
        if let Some(t) = sim.trajectory() {
            let (t0, t1) = t.lap_times_s.first().copied().unwrap_or((0.0, 0.0));
            let n = 400;
            let route: Vec<[f32; 3]> = (0..=n)
                .map(|k| {
                    let p = t.sample(t0 + (t1 - t0) * k as f64 / n as f64).position_m;
                    [p[0] as f32, p[1] as f32, p[2] as f32]
                })
                .collect();
            e(rec.log_static(
                "world/route",
                &rerun::LineStrips3D::new([route])
                    .with_colors([rerun::Color::from_rgb(120, 160, 255)]),
            ))?;
            e(rec.log_static(
                "signals/position_error_m",
                &rerun::SeriesLines::new().with_names(["x", "y", "z"]),
            ))?;
            e(rec.log_static(
                "signals/battery",
                &rerun::SeriesLines::new().with_names(["state of charge", "current A / 10"]),
            ))?;
        }
        let estimator = sim.estimator_enabled();
        let named = |names: &[&str], with_estimate: bool| -> Vec<String> {
            let n = if with_estimate {
                names.len()
            } else {
                names.len() - 1
            };
            names[..n].iter().map(|s| s.to_string()).collect()
        };
        let n = sim.sample().rotors.len();
        let arrow_paths = (1..=n).map(|i| format!("world/thrust/rotor{i}")).collect();
        let per_rotor = |suffix: &str| -> Vec<String> {
            (1..=n).map(|i| format!("rotor{i}{suffix}")).collect()
        };
        let mut currents = per_rotor("");
        currents.extend(per_rotor(" measured"));
        let series: [(&str, Vec<String>); 7] = [
            ("signals/z_m", named(&["z", "z_ref", "z_est"], estimator)),
            (
                "signals/pitch_rad",
                named(&["pitch", "pitch_ref", "pitch_est"], estimator),
            ),
            ("signals/current_a", currents),
            ("signals/thrust_n", per_rotor("")),
            ("signals/ge_factor", per_rotor("")),
            ("signals/rotor_height_m", {
                let mut v = per_rotor("");
                if estimator {
                    v.extend(per_rotor(" estimated"));
                }
                v
            }),
            ("signals/omega_rad_s", per_rotor("")),
        ];
        for (entity, names) in series {
            e(rec.log_static(entity, &rerun::SeriesLines::new().with_names(names)))?;
        }
        Ok(Self {
            rec,
            path: path.to_path_buf(),
            body_paths,
            arrow_paths,
            scratch: Vec::with_capacity(2 * n),
            estimator,
        })
    }

    /// Logs the current state of `sim` at its time.
    pub fn log(&mut self, sim: &Simulation) -> Result<()> {
        let s = sim.sample();
        let rec = &self.rec;
        rec.set_duration_secs("sim_time", s.t_s);
        let path = &self.path;
        let e = |r: std::result::Result<(), rerun::RecordingStreamError>| {
            r.map_err(|e| rec_err(path, e))
        };
        for (b, entity) in sim.bodies().iter().zip(&self.body_paths) {
            let (t, q) = sim.body_pose(b.handle);
            e(rec.log(
                entity.as_str(),
                &rerun::Transform3D::from_translation_rotation(
                    f3(t),
                    rerun::Quaternion::from_xyzw([
                        q[0] as f32,
                        q[1] as f32,
                        q[2] as f32,
                        q[3] as f32,
                    ]),
                ),
            ))?;
        }
        let k = if self.estimator { 3 } else { 2 };
        e(rec.log(
            "signals/z_m",
            &rerun::Scalars::new([s.z_m, s.z_ref_m, s.z_est_m].into_iter().take(k)),
        ))?;
        e(rec.log(
            "signals/pitch_rad",
            &rerun::Scalars::new(
                [s.pitch_rad, s.pitch_ref_rad, s.pitch_est_rad]
                    .into_iter()
                    .take(k),
            ),
        ))?;
        for (r, arrow) in s.rotors.iter().zip(&self.arrow_paths) {
            let v = r
                .axis_world
                .map(|a| (a * r.thrust_n) as f32 * ARROW_M_PER_N);
            e(rec.log(
                arrow.as_str(),
                &rerun::Arrows3D::from_vectors([v])
                    .with_origins([f3(r.hub_world_m)])
                    .with_colors([rerun::Color::from_rgb(230, 60, 60)]),
            ))?;
        }
        let buf = &mut self.scratch;
        let mut per_rotor = |entity: &str, f: &dyn Fn(&crate::sim::RotorSample) -> f64| {
            buf.clear();
            buf.extend(s.rotors.iter().map(f));
            rec.log(entity, &rerun::Scalars::new(buf.iter().copied()))
        };
        e(per_rotor("signals/thrust_n", &|r| r.thrust_n))?;
        e(per_rotor("signals/ge_factor", &|r| r.ge_factor))?;
        e(per_rotor("signals/omega_rad_s", &|r| r.omega_rad_s))?;
        if let Some(f) = &s.flight {
            let err = [0, 1, 2].map(|i| f.position_m[i] - f.position_ref_m[i]);
            e(rec.log("signals/position_error_m", &rerun::Scalars::new(err)))?;
            e(rec.log(
                "signals/battery",
                &rerun::Scalars::new([f.soc, f.battery_current_a / 10.0]),
            ))?;
            e(rec.log(
                "signals/power_draw_w",
                &rerun::Scalars::single(f.power_draw_w),
            ))?;
        }
        if let Some(l) = &s.link {
            e(rec.log("signals/coupling_k", &rerun::Scalars::single(l.k)))?;
            e(rec.log(
                "signals/efficiency",
                &rerun::Scalars::single(l.power.efficiency),
            ))?;
            e(rec.log(
                "signals/power_w",
                &rerun::Scalars::new([l.power.load_w, l.power.input_w]),
            ))?;
        }
        buf.clear();
        buf.extend(s.rotors.iter().map(|r| r.height_m));
        if self.estimator {
            buf.extend(s.rotors.iter().map(|r| r.height_est_m));
        }
        e(rec.log(
            "signals/rotor_height_m",
            &rerun::Scalars::new(buf.iter().copied()),
        ))?;
        buf.clear();
        buf.extend(s.rotors.iter().map(|r| r.current_a));
        buf.extend(s.rotors.iter().map(|r| r.current_meas_a));
        e(rec.log(
            "signals/current_a",
            &rerun::Scalars::new(buf.iter().copied()),
        ))?;
        Ok(())
    }

    /// Flushes everything to disk.
    pub fn finish(self) -> Result<()> {
        self.rec
            .flush_blocking()
            .map_err(|e| rec_err(&self.path, e))?;
        Ok(())
    }
}

/// Decodes an `.rrd` file with rerun's own decoder and returns, per entity path, the number of
/// rows logged on the `sim_time` timeline (static rows are not counted).
pub fn entity_row_counts(path: &Path) -> Result<std::collections::BTreeMap<String, usize>> {
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let reader = std::io::BufReader::new(file);
    let mut counts = std::collections::BTreeMap::new();
    let decoder = DecoderApp::decode_eager(reader).map_err(|e| rec_err(path, e))?;
    for msg in decoder {
        let msg = msg.map_err(|e| rec_err(path, e))?;
        if let rerun::log::LogMsg::ArrowMsg(_, arrow) = msg {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).map_err(|e| rec_err(path, e))?;
            if chunk.is_static() {
                counts.entry(chunk.entity_path().to_string()).or_insert(0);
                continue;
            }
            *counts.entry(chunk.entity_path().to_string()).or_insert(0) += chunk.num_rows();
        }
    }
    Ok(counts)
}
