//! The Rerun recording (`--record FILE.rrd`, cargo feature `rerun`, pinned to rerun 0.36.3; the
//! rerun viewer / rerun-sdk 0.36.3 and newer read it).
//!
//! Layout (Z-up world, SI units, timeline `sim_time` in seconds):
//! - `world/ground`, `world/static/<name>` — static boxes; `world/coils/<pad>` — pad windings;
//! - `world/<vehicle>/<link>` — one transform per body per logged step, its visuals static
//!   below, the receiver's windings under its body (`receiver_coil`);
//! - `world/<vehicle>/thrust/rotor<i>` — the thrust arrow at each hub (1 m per 50 N);
//!   `world/<vehicle>/route` — one lap of a multirotor's reference;
//! - time series under `signals/<vehicle>/`, one plot each with named lines: `z_m` (z, z_ref,
//!   z_est), `pitch_rad`, `roll_rad` (multirotor), `position_error_m` (multirotor), and per
//!   quantity one line per rotor: `current_a` (true and measured), `thrust_n`, `ge_factor`,
//!   `rotor_height_m`, `omega_rad_s`; with a receiver `coupling_k`, `efficiency`, `power_w`;
//!   with a battery `battery`, `power_draw_w`;
//! - `events/contacts` — a text entry for each contact episode that involves a vehicle, when it
//!   starts (the impulse is in `metrics.json`).
//!
//! The file starts with its blueprint ([`super::blueprint`]): the 3D view and one tab of
//! grouped time series per vehicle.
//!
//! rerun uses its own glam; everything crosses here as plain `f32` arrays.

use crate::error::{Error, Result};
use crate::sim::{RotorSample, SampleRef, Simulation, Vehicle, Visual};
use std::path::{Path, PathBuf};

/// Scale of the thrust arrows, m per N.
pub const ARROW_M_PER_N: f32 = 1.0 / 50.0;

/// What the recorder keeps of one vehicle.
struct VehicleRec {
    body_paths: Vec<String>,
    arrow_paths: Vec<String>,
    signals: String,
    estimator: bool,
}

/// Writes a simulation to an `.rrd` file.
pub struct Recorder {
    rec: rerun::RecordingStream,
    path: PathBuf,
    vehicles: Vec<VehicleRec>,
    scratch: Vec<f64>,
    contacts_logged: usize,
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

type Logged = std::result::Result<(), rerun::RecordingStreamError>;

fn coil_strips(
    coil: &crate::wpt::coil::Coil,
    pose: &rapier3d::na::Isometry3<f64>,
) -> Vec<Vec<[f32; 3]>> {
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
            if let Some(first) = v.first().copied() {
                v.push(first);
            }
            v
        })
        .collect()
}

fn log_visuals(rec: &rerun::RecordingStream, entity: &str, visuals: &[Visual]) -> Logged {
    for (k, v) in visuals.iter().enumerate() {
        let vis = format!("{entity}/visual{k}");
        match v {
            Visual::Box {
                offset_m,
                rotation_xyzw,
                half_extents_m,
            } => rec.log_static(
                vis,
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [f3(*offset_m)],
                    [f3(*half_extents_m)],
                )
                .with_quaternions([quat(*rotation_xyzw)])
                .with_colors([rerun::Color::from_rgb(60, 120, 200)])
                .with_fill_mode(rerun::FillMode::Solid),
            )?,
            Visual::Cylinder {
                offset_m,
                rotation_xyzw,
                radius_m,
                length_m,
            } => rec.log_static(
                vis,
                &rerun::Cylinders3D::from_lengths_and_radii([*length_m as f32], [*radius_m as f32])
                    .with_centers([f3(*offset_m)])
                    .with_quaternions([quat(*rotation_xyzw)])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(220, 220, 220, 120)]),
            )?,
        }
    }
    Ok(())
}

fn log_vehicle_static(
    rec: &rerun::RecordingStream,
    v: &Vehicle,
) -> std::result::Result<VehicleRec, rerun::RecordingStreamError> {
    let name = v.name();
    let mut body_paths = Vec::new();
    for b in v.bodies() {
        let entity = format!("world/{name}/{}", b.name);
        log_visuals(rec, &entity, &b.visuals)?;
        body_paths.push(entity);
    }
    if let Some((coil, body, pose)) = v.receiver()
        && let Some(b) = v.bodies().iter().position(|b| b.handle == body)
    {
        rec.log_static(
            format!("{}/receiver_coil", body_paths[b]),
            &rerun::LineStrips3D::new(coil_strips(coil, &pose))
                .with_colors([rerun::Color::from_rgb(40, 200, 120)]),
        )?;
    }
    let signals = format!("signals/{name}");
    let estimator = v.estimator_enabled();
    let n = v.rotors().len();
    let per_rotor =
        |suffix: &str| -> Vec<String> { (1..=n).map(|i| format!("rotor{i}{suffix}")).collect() };
    let with_est = |names: &[&str]| -> Vec<String> {
        let k = if estimator {
            names.len()
        } else {
            names.len() - 1
        };
        names[..k].iter().map(|s| s.to_string()).collect()
    };
    let mut currents = per_rotor("");
    currents.extend(per_rotor(" measured"));
    let mut heights = per_rotor("");
    if estimator {
        heights.extend(per_rotor(" estimated"));
    }
    let pitch_names: &[&str] = if v.as_bench().is_some() {
        &["pitch", "pitch_ref", "pitch_est"]
    } else {
        &["pitch", "pitch_est"]
    };
    let mut series: Vec<(&str, Vec<String>)> = vec![
        ("z_m", with_est(&["z", "z_ref", "z_est"])),
        ("pitch_rad", with_est(pitch_names)),
        ("current_a", currents),
        ("thrust_n", per_rotor("")),
        ("ge_factor", per_rotor("")),
        ("rotor_height_m", heights),
        ("omega_rad_s", per_rotor("")),
    ];
    if let Some(q) = v.as_multirotor() {
        series.push(("roll_rad", with_est(&["roll", "roll_est"])));
        series.push(("position_error_m", vec!["x".into(), "y".into(), "z".into()]));
        if q.batteries().is_some() {
            series.push((
                "battery",
                vec!["state of charge".into(), "current A / 10".into()],
            ));
        }
        if let Some(t) = q.trajectory() {
            let (t0, t1) = t.lap_times_s.first().copied().unwrap_or((0.0, 0.0));
            let k = 400;
            let route: Vec<[f32; 3]> = (0..=k)
                .map(|j| f3(t.sample(t0 + (t1 - t0) * j as f64 / k as f64).position_m))
                .collect();
            rec.log_static(
                format!("world/{name}/route"),
                &rerun::LineStrips3D::new([route])
                    .with_colors([rerun::Color::from_rgb(120, 160, 255)]),
            )?;
        }
    }
    if v.link().is_some() {
        series.push(("power_w", vec!["received".into(), "input".into()]));
    }
    for (entity, names) in series {
        rec.log_static(
            format!("{signals}/{entity}"),
            &rerun::SeriesLines::new().with_names(names),
        )?;
    }
    Ok(VehicleRec {
        body_paths,
        arrow_paths: (1..=n)
            .map(|i| format!("world/{name}/thrust/rotor{i}"))
            .collect(),
        signals,
        estimator,
    })
}

impl Recorder {
    /// Opens `path` and logs the static scene of `sim`.
    pub fn create(path: &Path, sim: &Simulation) -> Result<Self> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let rec = rerun::RecordingStreamBuilder::new("dronecoil")
            .with_blueprint(super::blueprint::blueprint(sim))
            .save(path)
            .map_err(|e| rec_err(path, e))?;
        let e = |r: Logged| r.map_err(|e| rec_err(path, e));
        e(rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()))?;
        for b in sim.statics() {
            let (entity, color) = if b.name == "ground" {
                (
                    "world/ground".to_string(),
                    rerun::Color::from_rgb(90, 90, 90),
                )
            } else {
                (
                    format!("world/static/{}", b.name),
                    rerun::Color::from_rgb(200, 140, 40),
                )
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
        for pad in sim.pads() {
            e(rec.log_static(
                format!("world/coils/{}", pad.name),
                &rerun::LineStrips3D::new(coil_strips(&pad.coil, &pad.world_from_pad))
                    .with_colors([rerun::Color::from_rgb(240, 120, 30)]),
            ))?;
        }
        let mut vehicles = Vec::new();
        for v in sim.vehicles() {
            vehicles.push(log_vehicle_static(&rec, v).map_err(|e| rec_err(path, e))?);
        }
        Ok(Self {
            rec,
            path: path.to_path_buf(),
            vehicles,
            scratch: Vec::with_capacity(64),
            contacts_logged: 0,
        })
    }

    /// Logs the current state of `sim` at its time.
    pub fn log(&mut self, sim: &Simulation) -> Result<()> {
        self.rec.set_duration_secs("sim_time", sim.time_s());
        for (v, vr) in sim.vehicles().iter().zip(&self.vehicles) {
            log_vehicle(&self.rec, sim, v, vr, &mut self.scratch)
                .map_err(|e| rec_err(&self.path, e))?;
        }
        // Contact episodes that started since the last log, as text events.
        if sim.contact_count() > self.contacts_logged {
            let events = sim.contacts();
            for c in &events[self.contacts_logged..] {
                self.rec
                    .log(
                        "events/contacts",
                        &rerun::TextLog::new(format!("t = {:.3} s: {} ↔ {}", c.t_s, c.a, c.b))
                            .with_level(rerun::TextLogLevel::WARN),
                    )
                    .map_err(|e| rec_err(&self.path, e))?;
            }
            self.contacts_logged = events.len();
        }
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

fn log_vehicle(
    rec: &rerun::RecordingStream,
    sim: &Simulation,
    v: &Vehicle,
    vr: &VehicleRec,
    buf: &mut Vec<f64>,
) -> Logged {
    for (b, entity) in v.bodies().iter().zip(&vr.body_paths) {
        let (t, q) = sim.body_pose(b.handle);
        rec.log(
            entity.as_str(),
            &rerun::Transform3D::from_translation_rotation(f3(t), quat(q)),
        )?;
    }
    let sig = |k: &str| format!("{}/{k}", vr.signals);
    let k = if vr.estimator { 3 } else { 2 };
    match v.sample() {
        SampleRef::Bench(s) => {
            rec.log(
                sig("z_m"),
                &rerun::Scalars::new([s.z_m, s.z_ref_m, s.z_est_m].into_iter().take(k)),
            )?;
            rec.log(
                sig("pitch_rad"),
                &rerun::Scalars::new(
                    [s.pitch_rad, s.pitch_ref_rad, s.pitch_est_rad]
                        .into_iter()
                        .take(k),
                ),
            )?;
        }
        SampleRef::Multirotor(s) => {
            rec.log(
                sig("z_m"),
                &rerun::Scalars::new(
                    [
                        s.position_m[2],
                        s.position_ref_m[2],
                        s.z_est_m + s.position_m[2] - s.height_m,
                    ]
                    .into_iter()
                    .take(k),
                ),
            )?;
            rec.log(
                sig("pitch_rad"),
                &rerun::Scalars::new([s.rpy_rad[1], s.pitch_est_rad].into_iter().take(k - 1)),
            )?;
            rec.log(
                sig("roll_rad"),
                &rerun::Scalars::new([s.rpy_rad[0], s.roll_est_rad].into_iter().take(k - 1)),
            )?;
            let err = [0, 1, 2].map(|i| s.position_m[i] - s.position_ref_m[i]);
            rec.log(sig("position_error_m"), &rerun::Scalars::new(err))?;
            if v.as_multirotor().is_some_and(|q| q.batteries().is_some()) {
                rec.log(
                    sig("battery"),
                    &rerun::Scalars::new([s.soc, s.battery_current_a / 10.0]),
                )?;
            }
            rec.log(sig("power_draw_w"), &rerun::Scalars::single(s.power_draw_w))?;
        }
    }
    let rotors = v.rotors();
    for (r, arrow) in rotors.iter().zip(&vr.arrow_paths) {
        let a = r
            .axis_world
            .map(|a| (a * r.thrust_n) as f32 * ARROW_M_PER_N);
        rec.log(
            arrow.as_str(),
            &rerun::Arrows3D::from_vectors([a])
                .with_origins([f3(r.hub_world_m)])
                .with_colors([rerun::Color::from_rgb(230, 60, 60)]),
        )?;
    }
    let mut per_rotor = |entity: String,
                         f: &dyn Fn(&RotorSample) -> f64,
                         g: Option<&dyn Fn(&RotorSample) -> f64>| {
        buf.clear();
        buf.extend(rotors.iter().map(f));
        if let Some(g) = g {
            buf.extend(rotors.iter().map(g));
        }
        rec.log(entity, &rerun::Scalars::new(buf.iter().copied()))
    };
    per_rotor(sig("thrust_n"), &|r| r.thrust_n, None)?;
    per_rotor(sig("ge_factor"), &|r| r.ge_factor, None)?;
    per_rotor(sig("omega_rad_s"), &|r| r.omega_rad_s, None)?;
    per_rotor(
        sig("current_a"),
        &|r| r.current_a,
        Some(&|r| r.current_meas_a),
    )?;
    if vr.estimator {
        per_rotor(
            sig("rotor_height_m"),
            &|r| r.height_m,
            Some(&|r| r.height_est_m),
        )?;
    } else {
        per_rotor(sig("rotor_height_m"), &|r| r.height_m, None)?;
    }
    if let Some(l) = v.link() {
        rec.log(sig("coupling_k"), &rerun::Scalars::single(l.k))?;
        rec.log(
            sig("efficiency"),
            &rerun::Scalars::single(l.power.efficiency),
        )?;
        rec.log(
            sig("power_w"),
            &rerun::Scalars::new([l.power.load_w, l.power.input_w]),
        )?;
    }
    Ok(())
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
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg {
            if store.kind() != rerun::StoreKind::Recording {
                continue;
            }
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

/// The entity paths of the blueprint stored in an `.rrd` file (`viewport`, `container/<id>`,
/// `view/<id>`, panels), decoded with rerun's own decoder.
pub fn blueprint_entities(path: &Path) -> Result<std::collections::BTreeSet<String>> {
    use rerun::external::re_log_encoding::DecoderApp;
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let decoder =
        DecoderApp::decode_eager(std::io::BufReader::new(file)).map_err(|e| rec_err(path, e))?;
    let mut out = std::collections::BTreeSet::new();
    for msg in decoder {
        if let rerun::log::LogMsg::ArrowMsg(store, arrow) = msg.map_err(|e| rec_err(path, e))?
            && store.kind() == rerun::StoreKind::Blueprint
        {
            let chunk = rerun::log::Chunk::from_arrow_msg(&arrow).map_err(|e| rec_err(path, e))?;
            out.insert(chunk.entity_path().to_string());
        }
    }
    Ok(out)
}
