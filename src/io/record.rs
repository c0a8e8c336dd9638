//! The Rerun recording (`--record FILE.rrd` and/or `--connect [URL]`, cargo feature `rerun`,
//! pinned to rerun 0.36.3; the rerun viewer / rerun-sdk 0.36.3 and newer read it).
//!
//! Layout (Z-up world, SI units, timeline `sim_time` in seconds):
//! - `world/ground` — the ground, drawn over the region the world uses (vehicles, routes, pads,
//!   boxes, plus 0.75 m) so that the viewer frames it; `world/static/<name>` — static boxes; `world/coils/<pad>` — pad windings,
//!   and below it `coupling_map`: |k| with a level receiver at the world's target gap over a
//!   grid around the pad ([`crate::wpt::map::CouplingMap`]), coloured from dark blue (0) to
//!   yellow (the largest k), grey where k is below the pads' `k_on`;
//! - `world/<vehicle>/<link>` — one transform per body per logged step, its visuals static
//!   below (URDF boxes, cylinders, spheres and meshes), the receiver's windings under its body
//!   (`receiver_coil`);
//! - `world/<vehicle>/thrust/rotor<i>` — the thrust arrow at each hub, [`ARROW_HOVER_M`] long at
//!   the thrust that carries the rotor's share of the vehicle's weight;
//!   `world/<vehicle>/route` — one lap of a multirotor's reference; `world/<vehicle>/trail` —
//!   where a multirotor flew in the last [`TRAIL_S`];
//! - every signal of the vehicle's table ([`crate::io::columns`]: the CSV's columns but the
//!   time, which is the timeline) under `signals/<vehicle>/<panel>`, one entity a panel
//!   (`position`, `surface_height`, `rotor_current`, `charger_power`, …), one named series a
//!   column, named by its key (`z_ref_m`, `rotor2_current_meas_a`);
//! - in a world of several vehicles, `fleet/<vehicle>/z_m` and `fleet/<vehicle>/soc`: its
//!   height and state of charge as one line named after it, for the fleet overview;
//! - `events/contacts` — a text entry for each contact episode that involves a vehicle, when it
//!   starts (the impulse is in `metrics.json`); `legend` — what the 3D view's colours and
//!   lengths mean.
//!
//! The stream starts with its blueprint ([`super::blueprint`]): the 3D view and one tab of
//! grouped time series per vehicle.
//!
//! rerun uses its own glam; everything crosses here as plain `f32` arrays.

/// The Rerun SDK this crate records with (pinned to 0.36.3), for a user who logs to the same
/// recording or reads one back.
pub use rerun;

use crate::error::{Error, Result};
use crate::io::columns::{Layout, signals_entity};
use crate::sim::{SampleRef, Simulation, Vehicle, Visual};
use std::path::{Path, PathBuf};

/// Length of a thrust arrow at the thrust that carries its rotor's share of the weight, m.
pub const ARROW_HOVER_M: f64 = 0.25;

/// How far back a multirotor's trail reaches, s.
pub const TRAIL_S: f64 = 6.0;

/// Time between the points of a trail, s.
const TRAIL_SAMPLE_S: f64 = 0.05;

/// Grid points per side of a pad's coupling map.
pub const COUPLING_MAP_POINTS: usize = 41;

/// The address `--connect` streams to when no URL is given: a viewer on this machine
/// (`rerun`, or `rerun --serve-grpc`), `rerun+http://127.0.0.1:9876/proxy`.
pub const DEFAULT_VIEWER_URL: &str = rerun::DEFAULT_CONNECT_URL;

/// What the recorder keeps of one vehicle.
struct VehicleRec {
    body_paths: Vec<String>,
    arrow_paths: Vec<String>,
    arrow_m_per_n: f64,
    /// The vehicle's signal table, and each of its panels as `signals/<name>/<panel>` with the
    /// indices of its columns: one entity a panel, one series a column, named by its key.
    layout: Layout,
    panels: Vec<(String, Vec<usize>)>,
    trail: Option<Trail>,
    /// `fleet/<name>` in a world of several vehicles: its height (and state of charge) as one
    /// line named after it, for the fleet overview.
    fleet: Option<String>,
}

/// The recent positions of a multirotor.
struct Trail {
    entity: String,
    points: std::collections::VecDeque<[f32; 3]>,
    next_s: f64,
}

/// A [`Recorder`] as a run's observer: it logs every `every` steps, and is finished by the
/// runner after the metrics are written ([`Recording::into_warnings`]), so that a file that
/// cannot be flushed loses nothing else.
pub struct Recording {
    recorder: Recorder,
    every: u64,
}

impl Recording {
    /// Logs `recorder` every `every` steps (at least 1).
    pub fn new(recorder: Recorder, every: u64) -> Self {
        Self {
            recorder,
            every: every.max(1),
        }
    }

    /// Finishes the recording: the warnings of a viewer that stopped listening, or the error
    /// of a file that could not be written.
    pub fn into_warnings(self) -> Result<Vec<String>> {
        self.recorder.finish()
    }
}

impl crate::io::observer::Observer for Recording {
    fn observe(&mut self, sim: &Simulation, step: u64) -> Result<()> {
        if step.is_multiple_of(self.every) {
            self.recorder.log(sim)?;
        }
        Ok(())
    }
}

/// Where a recording goes: a file, a live viewer, or both.
#[derive(Debug, Clone, Copy, Default)]
pub struct Sinks<'a> {
    /// The `.rrd` file to write.
    pub file: Option<&'a Path>,
    /// The gRPC URL of a running viewer to stream to (`rerun+http://HOST:PORT/proxy`).
    pub viewer_url: Option<&'a str>,
}

/// Writes a simulation to an `.rrd` file and/or streams it to a viewer.
pub struct Recorder {
    rec: rerun::RecordingStream,
    path: PathBuf,
    streaming: bool,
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

fn log_visuals(rec: &rerun::RecordingStream, entity: &str, visuals: &[Visual]) -> Result<()> {
    let e = |r: Logged| r.map_err(|e| rec_err(Path::new(entity), e));
    for (k, v) in visuals.iter().enumerate() {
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
                &rerun::Cylinders3D::from_lengths_and_radii([*length_m as f32], [*radius_m as f32])
                    .with_centers([f3(*offset_m)])
                    .with_quaternions([quat(*rotation_xyzw)])
                    .with_colors([rerun::Color::from_unmultiplied_rgba(220, 220, 220, 120)]),
            ))?,
            Visual::Sphere { offset_m, radius_m } => e(rec.log_static(
                vis,
                &rerun::Ellipsoids3D::from_centers_and_radii([f3(*offset_m)], [*radius_m as f32])
                    .with_colors([rerun::Color::from_rgb(60, 120, 200)])
                    .with_fill_mode(rerun::FillMode::Solid),
            ))?,
            Visual::Mesh {
                offset_m,
                rotation_xyzw,
                path,
                scale,
            } => {
                let asset = rerun::Asset3D::from_file_path(path).map_err(|e| Error::io(path, e))?;
                e(rec.log_static(
                    vis.as_str(),
                    &rerun::Transform3D::from_translation_rotation_scale(
                        f3(*offset_m),
                        quat(*rotation_xyzw),
                        f3(*scale),
                    ),
                ))?;
                e(rec.log_static(
                    vis.as_str(),
                    &asset.with_albedo_factor(rerun::Rgba32::from_rgb(40, 40, 45)),
                ))?;
            }
        }
    }
    Ok(())
}

fn log_vehicle_static(
    rec: &rerun::RecordingStream,
    sim: &Simulation,
    v: &Vehicle,
) -> Result<VehicleRec> {
    let fleet = (sim.vehicles().len() > 1).then(|| format!("fleet/{}", v.name()));
    let name = v.name();
    let e = |r: Logged| r.map_err(|e| rec_err(Path::new(name), e));
    let mut body_paths = Vec::new();
    for b in v.bodies() {
        let entity = format!("world/{name}/{}", b.name);
        log_visuals(rec, &entity, &b.visuals)?;
        body_paths.push(entity);
    }
    if let Some((coil, body, pose)) = v.receiver()
        && let Some(b) = v.bodies().iter().position(|b| b.handle == body)
    {
        e(rec.log_static(
            format!("{}/receiver_coil", body_paths[b]),
            &rerun::LineStrips3D::new(coil_strips(coil, &pose))
                .with_colors([rerun::Color::from_rgb(40, 200, 120)]),
        ))?;
    }
    let n = v.rotors().len();
    let layout = Layout::of(v);
    let mut panels = Vec::with_capacity(layout.panels().len());
    for (panel, members) in layout.panels() {
        let entity = format!("{}/{}", signals_entity(name), panel.key);
        e(rec.log_static(
            entity.as_str(),
            &rerun::SeriesLines::new()
                .with_names(members.iter().map(|&i| layout.names()[i].clone())),
        ))?;
        panels.push((entity, members.clone()));
    }
    let mut trail = None;
    if let Some(q) = v.as_multirotor() {
        if let Some(t) = q.trajectory() {
            let (t0, t1) = t.lap_times_s.first().copied().unwrap_or((0.0, 0.0));
            let k = 400;
            let route: Vec<[f32; 3]> = (0..=k)
                .map(|j| f3(t.sample(t0 + (t1 - t0) * j as f64 / k as f64).position_m))
                .collect();
            e(rec.log_static(
                format!("world/{name}/route"),
                &rerun::LineStrips3D::new([route])
                    .with_colors([rerun::Color::from_rgb(120, 160, 255)]),
            ))?;
        }
        trail = Some(Trail {
            entity: format!("world/{name}/trail"),
            points: std::collections::VecDeque::with_capacity(trail_capacity()),
            next_s: 0.0,
        });
    }
    if let Some(f) = &fleet {
        e(rec.log_static(
            format!("{f}/z_m"),
            &rerun::SeriesLines::new().with_names([name]),
        ))?;
        if v.as_multirotor().is_some_and(|q| q.battery().is_some()) {
            e(rec.log_static(
                format!("{f}/soc"),
                &rerun::SeriesLines::new().with_names([name]),
            ))?;
        }
    }
    let share_n = sim.vehicle_weight_n(v) / n.max(1) as f64;
    Ok(VehicleRec {
        body_paths,
        arrow_paths: (1..=n)
            .map(|i| format!("world/{name}/thrust/rotor{i}"))
            .collect(),
        arrow_m_per_n: if share_n > 0.0 {
            ARROW_HOVER_M / share_n
        } else {
            0.0
        },
        layout,
        panels,
        trail,
        fleet,
    })
}

fn trail_capacity() -> usize {
    (TRAIL_S / TRAIL_SAMPLE_S).round() as usize + 1
}

/// Colour of a coupling coefficient `k` on the map's scale (viridis-like from 0 to `k_max`);
/// grey and faint below `k_on`.
fn coupling_color(k: f64, k_max: f64, k_on: f64) -> rerun::Color {
    if k < k_on || k_max <= 0.0 {
        return rerun::Color::from_unmultiplied_rgba(150, 150, 150, 40);
    }
    const STOPS: [[f64; 3]; 5] = [
        [68.0, 1.0, 84.0],
        [59.0, 82.0, 139.0],
        [33.0, 145.0, 140.0],
        [94.0, 201.0, 98.0],
        [253.0, 231.0, 37.0],
    ];
    let x = (k / k_max).clamp(0.0, 1.0) * (STOPS.len() - 1) as f64;
    let i = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - i as f64;
    let c = |ch: usize| (STOPS[i][ch] + f * (STOPS[i + 1][ch] - STOPS[i][ch])).round() as u8;
    rerun::Color::from_unmultiplied_rgba(c(0), c(1), c(2), 170)
}

/// A pad's coupling map as a coloured mesh (world frame).
fn coupling_mesh(
    map: &crate::wpt::map::CouplingMap,
    pad: &crate::wpt::link::Pad,
    k_on: f64,
) -> rerun::Mesh3D {
    let n = map.n;
    let k_max = map.k_max();
    let mut positions = Vec::with_capacity(n * n);
    let mut colors = Vec::with_capacity(n * n);
    for j in 0..n {
        for i in 0..n {
            let [x, y] = map.xy(i, j);
            let p = pad.world_from_pad * rapier3d::na::Point3::new(x, y, map.gap_m);
            positions.push([p.x as f32, p.y as f32, p.z as f32]);
            colors.push(coupling_color(map.k[j * n + i], k_max, k_on));
        }
    }
    let mut triangles = Vec::with_capacity(2 * (n - 1) * (n - 1));
    for j in 0..n - 1 {
        for i in 0..n - 1 {
            let a = (j * n + i) as u32;
            let b = a + 1;
            let c = a + n as u32;
            let d = c + 1;
            triangles.push([a, b, d]);
            triangles.push([a, d, c]);
        }
    }
    rerun::Mesh3D::new(positions)
        .with_triangle_indices(triangles)
        .with_vertex_colors(colors)
}

/// Checks that something accepts connections at a viewer's gRPC `url`
/// (`rerun+http://HOST:PORT/proxy`) within half a second. rerun's own sink would otherwise
/// retry for ever and, once its queue is full, stop the run.
pub fn probe_viewer(url: &str) -> Result<()> {
    use std::net::{TcpStream, ToSocketAddrs};
    let err = |message: String| Error::Viewer {
        url: url.to_string(),
        message,
    };
    let uri: rerun::external::re_uri::ProxyUri = url.parse().map_err(|e| {
        err(format!(
            "not a viewer address (rerun+http://HOST:PORT/proxy): {e}"
        ))
    })?;
    let host = uri.origin.host.to_string();
    let host = host.trim_start_matches('[').trim_end_matches(']');
    let addrs = (host, uri.origin.port)
        .to_socket_addrs()
        .map_err(|e| err(format!("cannot resolve `{host}`: {e}")))?;
    let mut last = None;
    for a in addrs {
        match TcpStream::connect_timeout(&a, std::time::Duration::from_millis(500)) {
            Ok(_) => return Ok(()),
            Err(e) => last = Some(e),
        }
    }
    Err(err(format!(
        "no viewer listens there ({}); start one with `rerun` (pip install rerun-sdk==0.36.3)",
        last.map_or_else(|| "no address".to_string(), |e| e.to_string())
    )))
}

/// Margin of the drawn ground around what the world uses, m.
const GROUND_MARGIN_M: f64 = 0.75;

/// The x–y extent `[x0, x1, y0, y1]` of what a world uses — its vehicles where they start,
/// their routes, the pads and the static boxes — plus [`GROUND_MARGIN_M`].
fn used_region(sim: &Simulation) -> Option<[f64; 4]> {
    let mut r = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut add = |x: f64, y: f64, half: f64| {
        r[0] = r[0].min(x - half);
        r[1] = r[1].max(x + half);
        r[2] = r[2].min(y - half);
        r[3] = r[3].max(y + half);
    };
    for v in sim.vehicles() {
        let (p, _) = sim.body_pose(v.reference_body());
        add(p[0], p[1], 0.5);
        if let Some(t) = v.as_multirotor().and_then(|q| q.trajectory()) {
            let (t0, t1) = t.lap_times_s.first().copied().unwrap_or((0.0, 0.0));
            for j in 0..=50 {
                let q = t.sample(t0 + (t1 - t0) * j as f64 / 50.0).position_m;
                add(q[0], q[1], 0.5);
            }
        }
    }
    for pad in sim.pads() {
        let c = pad.world_from_pad.translation.vector;
        add(c.x, c.y, pad.coil.outer_radius_m());
    }
    for b in sim.statics().iter().filter(|b| b.name != "ground") {
        add(
            b.center_m[0],
            b.center_m[1],
            b.half_extents_m[0].hypot(b.half_extents_m[1]),
        );
    }
    r.iter().all(|v| v.is_finite()).then(|| {
        [
            r[0] - GROUND_MARGIN_M,
            r[1] + GROUND_MARGIN_M,
            r[2] - GROUND_MARGIN_M,
            r[3] + GROUND_MARGIN_M,
        ]
    })
}

/// Logs each pad's coupling map with the first receiver in the world; the legend's line.
fn log_coupling_maps(
    rec: &rerun::RecordingStream,
    sim: &Simulation,
    gap_m: f64,
) -> std::result::Result<Option<String>, rerun::RecordingStreamError> {
    let Some((rx, owner)) = sim
        .vehicles()
        .iter()
        .find_map(|v| v.receiver().map(|(c, _, _)| (c, v.name())))
    else {
        return Ok(None);
    };
    if sim.pads().is_empty() {
        return Ok(None);
    }
    let k_on = sim.coupling_threshold().unwrap_or(0.0);
    let mut maps: Vec<(&Path, crate::wpt::map::CouplingMap)> = Vec::new();
    let mut k_max = 0.0_f64;
    for pad in sim.pads() {
        let i = match maps.iter().position(|(p, _)| *p == pad.coil_path.as_path()) {
            Some(i) => i,
            None => {
                let half_m = 1.25 * (pad.coil.outer_radius_m() + rx.outer_radius_m());
                let map = crate::wpt::map::CouplingMap::build(
                    &pad.coil,
                    rx,
                    gap_m,
                    half_m,
                    COUPLING_MAP_POINTS,
                );
                maps.push((pad.coil_path.as_path(), map));
                maps.len() - 1
            }
        };
        let map = &maps[i].1;
        k_max = k_max.max(map.k_max());
        rec.log_static(
            format!("world/coils/{}/coupling_map", pad.name),
            &coupling_mesh(map, pad, k_on),
        )?;
    }
    Ok(Some(format!(
        "**Coupling map** over each pad: |k| of `{owner}`'s receiver held level at the target \
         gap {gap_m:.3} m, from dark blue (0) to yellow (k = {k_max:.3}); grey where k is \
         below the pads' on-threshold k_on = {k_on}."
    )))
}

impl Recorder {
    /// Opens the sinks (a viewer must be listening, see [`probe_viewer`]) and logs the static
    /// scene of `sim`, with each pad's coupling map at `map_gap_m` (none when it is `None`).
    pub fn create(sinks: &Sinks<'_>, sim: &Simulation, map_gap_m: Option<f64>) -> Result<Self> {
        let label = match (sinks.file, sinks.viewer_url) {
            (Some(p), _) => p.to_path_buf(),
            (None, Some(u)) => PathBuf::from(u),
            (None, None) => {
                return Err(Error::Recording {
                    path: PathBuf::new(),
                    message: "neither a file nor a viewer to record to".into(),
                });
            }
        };
        if let Some(dir) = sinks
            .file
            .and_then(Path::parent)
            .filter(|d| !d.as_os_str().is_empty())
        {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, e))?;
        }
        let grpc = match sinks.viewer_url {
            Some(url) => {
                probe_viewer(url)?;
                let uri: rerun::external::re_uri::ProxyUri =
                    url.parse().map_err(|e| rec_err(&label, e))?;
                Some(rerun::sink::GrpcSink::new(uri))
            }
            None => None,
        };
        let builder = rerun::RecordingStreamBuilder::new("dronecoil")
            .with_blueprint(super::blueprint::blueprint(sim));
        let streaming = grpc.is_some();
        let rec = match (sinks.file, grpc) {
            (Some(path), None) => builder.save(path),
            (None, Some(g)) => builder.set_sinks((g,)),
            (Some(path), Some(g)) => {
                let file = rerun::sink::FileSink::new(path).map_err(|e| rec_err(path, e))?;
                builder.set_sinks((file, g))
            }
            (None, None) => unreachable!("checked above"),
        }
        .map_err(|e| rec_err(&label, e))?;
        let e = |r: Logged| r.map_err(|e| rec_err(&label, e));
        e(rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP()))?;
        let region = used_region(sim);
        for b in sim.statics() {
            let (mut center_m, mut half_m) = (b.center_m, b.half_extents_m);
            let (entity, color) = if b.name == "ground" {
                // Drawn over the region the world uses, so the viewer frames the vehicles.
                if let Some([x0, x1, y0, y1]) = region {
                    let (cx0, cx1) = (
                        x0.max(center_m[0] - half_m[0]),
                        x1.min(center_m[0] + half_m[0]),
                    );
                    let (cy0, cy1) = (
                        y0.max(center_m[1] - half_m[1]),
                        y1.min(center_m[1] + half_m[1]),
                    );
                    if cx1 > cx0 && cy1 > cy0 {
                        center_m[0] = 0.5 * (cx0 + cx1);
                        center_m[1] = 0.5 * (cy0 + cy1);
                        half_m[0] = 0.5 * (cx1 - cx0);
                        half_m[1] = 0.5 * (cy1 - cy0);
                    }
                }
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
                &rerun::Boxes3D::from_centers_and_half_sizes([f3(center_m)], [f3(half_m)])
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
        let mut legend = vec![
            format!(
                "**Thrust arrows** (red): {ARROW_HOVER_M} m at the thrust that carries a rotor's \
                 share of the weight."
            ),
            format!("**Trails**: the last {TRAIL_S} s of each multirotor's flight."),
        ];
        if let Some(gap_m) = map_gap_m
            && let Some(line) =
                log_coupling_maps(&rec, sim, gap_m).map_err(|e| rec_err(&label, e))?
        {
            legend.push(line);
        }
        e(rec.log_static(
            "legend",
            &rerun::TextDocument::from_markdown(legend.join("\n\n")),
        ))?;
        let mut vehicles = Vec::new();
        for v in sim.vehicles() {
            vehicles.push(log_vehicle_static(&rec, sim, v)?);
        }
        Ok(Self {
            rec,
            path: label,
            streaming,
            vehicles,
            scratch: Vec::with_capacity(64),
            contacts_logged: 0,
        })
    }

    /// Logs the current state of `sim` at its time.
    pub fn log(&mut self, sim: &Simulation) -> Result<()> {
        self.rec.set_duration_secs("sim_time", sim.time_s());
        for (v, vr) in sim.vehicles().iter().zip(&mut self.vehicles) {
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

    /// Flushes everything to the file and the viewer. A viewer that stopped listening, or that
    /// has not taken everything within 30 s, is a warning (returned), not an error: the file is
    /// complete either way.
    pub fn finish(self) -> Result<Vec<String>> {
        if self.streaming {
            return Ok(
                match self
                    .rec
                    .flush_with_timeout(std::time::Duration::from_secs(30))
                {
                    Ok(()) => Vec::new(),
                    Err(e) => vec![format!(
                        "recording {}: the viewer may have missed the end of the run: {e}",
                        self.path.display()
                    )],
                },
            );
        }
        self.rec
            .flush_blocking()
            .map_err(|e| rec_err(&self.path, e))?;
        Ok(Vec::new())
    }
}

fn log_vehicle(
    rec: &rerun::RecordingStream,
    sim: &Simulation,
    v: &Vehicle,
    vr: &mut VehicleRec,
    buf: &mut Vec<f64>,
) -> Logged {
    for (b, entity) in v.bodies().iter().zip(&vr.body_paths) {
        let (t, q) = sim.body_pose(b.handle);
        rec.log(
            entity.as_str(),
            &rerun::Transform3D::from_translation_rotation(f3(t), quat(q)),
        )?;
    }
    buf.clear();
    vr.layout.visit(v, |x| buf.push(x));
    for (entity, members) in &vr.panels {
        rec.log(
            entity.as_str(),
            &rerun::Scalars::new(members.iter().map(|&i| buf[i])),
        )?;
    }
    if let Some(f) = &vr.fleet {
        let (z, soc) = match v.sample() {
            SampleRef::Bench(s) => (s.truth.z_m, None),
            SampleRef::Multirotor(s) => (
                s.truth.position_m[2],
                v.as_multirotor()
                    .is_some_and(|q| q.battery().is_some())
                    .then_some(s.energy.soc),
            ),
        };
        rec.log(format!("{f}/z_m"), &rerun::Scalars::single(z))?;
        if let Some(soc) = soc {
            rec.log(format!("{f}/soc"), &rerun::Scalars::single(soc))?;
        }
    }
    if let SampleRef::Multirotor(s) = v.sample()
        && let Some(trail) = vr.trail.as_mut()
    {
        let here = f3(s.truth.position_m);
        let t = sim.time_s();
        if t >= trail.next_s {
            if trail.points.len() == trail_capacity() {
                trail.points.pop_front();
            }
            trail.points.push_back(here);
            trail.next_s = t + TRAIL_SAMPLE_S;
        }
        let strip: Vec<[f32; 3]> = trail
            .points
            .iter()
            .copied()
            .chain(std::iter::once(here))
            .collect();
        rec.log(
            trail.entity.as_str(),
            &rerun::LineStrips3D::new([strip]).with_colors([rerun::Color::from_rgb(255, 200, 60)]),
        )?;
    }
    let rotors = v.rotors();
    for (r, arrow) in rotors.iter().zip(&vr.arrow_paths) {
        let a = r
            .axis_world
            .map(|a| (a * r.thrust_n * vr.arrow_m_per_n) as f32);
        rec.log(
            arrow.as_str(),
            &rerun::Arrows3D::from_vectors([a])
                .with_origins([f3(r.hub_world_m)])
                .with_colors([rerun::Color::from_rgb(230, 60, 60)]),
        )?;
    }
    Ok(())
}
