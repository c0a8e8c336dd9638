//! The simulation: rapier sets built from a [`Model`] and a [`World`], and one `step()` in the
//! order of DESIGN.md — sense (poses, one ray per rotor along its thrust axis, current sensors),
//! control (at the control rate, held in between), actuate (motors over dt), aerodynamics
//! (ground-effect thrust and reaction torque on the bodies), physics (one rapier step) — followed
//! by a divergence check. Nothing in `step()` allocates.
//!
//! The bench is inserted with **multibody joints** (reduced coordinates); the URDF's joint
//! damping is applied to the multibody's DOFs (rapier3d-urdf ignores `<dynamics>`, and rapier
//! gives revolute DOFs a default damping of 0.1 that would otherwise stay). Rotor heights come
//! from rays cast against the world's colliders only (the vehicle's own colliders sit in another
//! collision group), so a pad under one rotor changes that rotor alone.

use crate::aero::{GroundEffect, Propeller};
use crate::control::{BenchController, BenchFeedback, BenchReference};
use crate::error::{Error, Result};
use crate::estimate::{BenchObserver, CurrentEstimator, RotorNominal};
use crate::model::{Model, VehicleKind};
use crate::motor::{CurrentSensor, Motor};
use crate::world::{Feedback, World, schedule_accel, schedule_value};
use rand::SeedableRng;
use rand::rngs::SmallRng;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

mod bench;
mod flight;
mod scene;
use bench::EstimateRates;
pub use flight::FlightSample;
use flight::QuadRuntime;
use scene::visuals_of;
pub use scene::{BodyInfo, StaticBox, Visual};

/// Collision group of the world's static geometry (ground, pads): what rotor rays see.
const WORLD_GROUP: Group = Group::GROUP_1;
/// Collision group of vehicle colliders: invisible to rotor rays.
const VEHICLE_GROUP: Group = Group::GROUP_2;

/// One rotor's signals at a sample time.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RotorSample {
    /// Distance from the hub to the surface along the thrust axis (the cut-off when no hit), m.
    pub height_m: f64,
    /// Whether the ray found a surface within the cut-off.
    pub surface_hit: bool,
    /// Rotor speed, rad/s.
    pub omega_rad_s: f64,
    /// Speed reference from the controller, rad/s.
    pub omega_ref_rad_s: f64,
    /// Thrust reference from the controller, N.
    pub thrust_ref_n: f64,
    /// Thrust acting on the body, N.
    pub thrust_n: f64,
    /// Ground-effect factor `C_IGE`.
    pub ge_factor: f64,
    /// True motor current, A.
    pub current_a: f64,
    /// Measured motor current, A.
    pub current_meas_a: f64,
    /// Thrust the controller's nominal model requires (the estimator's F in eq. 10), N.
    pub thrust_req_n: f64,
    /// Estimated height (NaN-free; the ceiling when saturated), m.
    pub height_est_m: f64,
    /// Whether the height estimate is saturated.
    pub est_saturated: bool,
    /// Measured current ratio `I/I∞` the estimator formed.
    pub current_ratio: f64,
    /// Hub position in the world, m.
    pub hub_world_m: [f64; 3],
    /// Thrust axis in the world (unit).
    pub axis_world: [f64; 3],
}

/// The state of the simulation at one time.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Sample {
    /// Simulation time, s.
    pub t_s: f64,
    /// Height of the rotor-hub midpoint above the surface below it, m.
    pub z_m: f64,
    /// Vertical velocity of the beam pivot, m/s.
    pub vz_m_s: f64,
    /// Altitude reference, m.
    pub z_ref_m: f64,
    /// Beam pitch about world +y, rad.
    pub pitch_rad: f64,
    /// Pitch rate, rad/s.
    pub pitch_rate_rad_s: f64,
    /// Pitch reference, rad.
    pub pitch_ref_rad: f64,
    /// Estimated altitude (eq. 16), m; equal to `z_m` when the estimator is off.
    pub z_est_m: f64,
    /// Estimated pitch (eq. 16), rad; equal to `pitch_rad` when the estimator is off.
    pub pitch_est_rad: f64,
    /// Whether the estimator ran.
    pub estimator_on: bool,
    /// The model-based observer's altitude (with `feedback = "estimate"`), m.
    pub z_obs_m: f64,
    /// The model-based observer's pitch, rad.
    pub pitch_obs_rad: f64,
    /// Per rotor, numbered from 1 in the model's order.
    pub rotors: Vec<RotorSample>,
    /// The inductive link (held between coupling evaluations), when the world has coils.
    pub link: Option<crate::link::LinkSample>,
    /// Free-flying vehicles: position, attitude, energy.
    pub flight: Option<FlightSample>,
}

struct Rotor {
    name: String,
    body: RigidBodyHandle,
    /// Hub in the body's frame.
    hub_local: Vector,
    /// Thrust axis in the body's frame (unit).
    axis_local: Vector,
    spin: f64,
    propeller: Propeller,
    ground_effect: GroundEffect,
    motor: Motor,
}

/// A running simulation of one vehicle in one world.
pub struct Simulation {
    physics: PhysicsWorld,
    rotors: Vec<Rotor>,
    beam: RigidBodyHandle,
    controller: BenchController,
    arm_m: f64,
    bodies: Vec<BodyInfo>,
    statics: Vec<StaticBox>,
    sensor: CurrentSensor,
    rng: SmallRng,
    dt_s: f64,
    step_index: u64,
    control_every: u64,
    cutoff_m: f64,
    z_segments: Vec<crate::world::Segment>,
    pitch_segments: Vec<crate::world::Segment>,
    z0: f64,
    pitch0: f64,
    prescribed_thrust_n: Option<Vec<f64>>,
    estimator: Option<CurrentEstimator>,
    observer: Option<BenchObserver>,
    feedback: Feedback,
    estimate_feedback_from_s: f64,
    est_rates: EstimateRates,
    scratch: [Vec<f64>; 3],
    link: Option<LinkRuntime>,
    quad: Option<QuadRuntime>,
    sample: Sample,
}

/// The inductive link with the body its receiver rides on.
struct LinkRuntime {
    link: crate::link::Link,
    body: RigidBodyHandle,
    body_from_receiver: rapier3d::na::Isometry3<f64>,
}

fn iso64(p: &Pose) -> rapier3d::na::Isometry3<f64> {
    use rapier3d::na::{Quaternion, Translation3, UnitQuaternion};
    let q = p.rotation;
    rapier3d::na::Isometry3::from_parts(
        Translation3::new(
            p.translation.x as f64,
            p.translation.y as f64,
            p.translation.z as f64,
        ),
        UnitQuaternion::from_quaternion(Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

fn v3(a: Vector) -> [f64; 3] {
    [a.x as f64, a.y as f64, a.z as f64]
}

impl Simulation {
    /// Builds the rapier world for `model` in `world`.
    pub fn new(world: &World, model: &Model) -> Result<Self> {
        let spec = &world.spec;
        let mut physics = PhysicsWorld::new();
        physics.gravity = Vector::new(0.0, 0.0, -spec.gravity_m_s2 as Real);
        physics.integration_parameters.dt = spec.dt_s as Real;
        physics.integration_parameters.num_solver_iterations = 1;
        physics.integration_parameters.max_ccd_substeps = 0;

        // Static geometry, in the group rotor rays see.
        let world_groups =
            InteractionGroups::new(WORLD_GROUP, Group::ALL, InteractionTestMode::And);
        let mut statics = Vec::new();
        if spec.ground.enabled {
            let h = spec.ground.half_extent_m;
            let t = 0.05;
            let center = [0.0, 0.0, spec.ground.height_m - t];
            physics.colliders.insert(
                ColliderBuilder::cuboid(h as Real, h as Real, t as Real)
                    .translation(Vector::new(0.0, 0.0, center[2] as Real))
                    .collision_groups(world_groups),
            );
            statics.push(StaticBox {
                name: "ground".into(),
                center_m: center,
                half_extents_m: [h, h, t],
                yaw_rad: 0.0,
            });
        }
        for p in &spec.pads {
            let he = [p.size_m[0] / 2.0, p.size_m[1] / 2.0, p.size_m[2] / 2.0];
            let pose = Pose::new(
                Vector::new(
                    p.center_m[0] as Real,
                    p.center_m[1] as Real,
                    p.center_m[2] as Real,
                ),
                Vector::new(0.0, 0.0, p.yaw_rad as Real),
            );
            physics.colliders.insert(
                ColliderBuilder::cuboid(he[0] as Real, he[1] as Real, he[2] as Real)
                    .position(pose)
                    .collision_groups(world_groups),
            );
            statics.push(StaticBox {
                name: p.name.clone(),
                center_m: p.center_m,
                half_extents_m: he,
                yaw_rad: p.yaw_rad,
            });
        }

        // Transmitter pads: the link, and a housing collider around each pad's windings.
        let world_dir = world
            .path
            .parent()
            .unwrap_or_else(|| std::path::Path::new("."));
        let link = match &spec.coil {
            Some(ls) => Some(crate::link::Link::build(
                ls,
                world_dir,
                spec.dt_s,
                &|f, m| world.invalid(f, m),
            )?),
            None => None,
        };
        if let Some(l) = &link {
            for pad in &l.pads {
                let t = pad.world_from_pad.translation.vector;
                let r = pad.coil.outer_radius_m() + 0.01;
                let half = pad.housing_thickness_m / 2.0;
                let yaw = pad.world_from_pad.rotation.euler_angles().2;
                // parry's cylinders stand along y: turn them onto z.
                let rot = rapier3d::na::UnitQuaternion::from_euler_angles(0.0, 0.0, yaw)
                    * rapier3d::na::UnitQuaternion::from_euler_angles(
                        std::f64::consts::FRAC_PI_2,
                        0.0,
                        0.0,
                    );
                let (axis, angle) = rot
                    .axis_angle()
                    .map_or((rapier3d::na::Vector3::x_axis(), 0.0), |(a, g)| (a, g));
                physics.colliders.insert(
                    ColliderBuilder::cylinder(half as Real, r as Real)
                        .position(Pose::new(
                            Vector::new(t.x as Real, t.y as Real, t.z as Real),
                            Vector::new(
                                (axis.x * angle) as Real,
                                (axis.y * angle) as Real,
                                (axis.z * angle) as Real,
                            ),
                        ))
                        .collision_groups(world_groups),
                );
            }
        }

        // The vehicle, as multibody joints.
        let options = UrdfLoaderOptions {
            make_roots_fixed: matches!(model.kind, VehicleKind::Bench { .. }),
            collider_blueprint: ColliderBuilder::default().density(0.0).collision_groups(
                InteractionGroups::new(VEHICLE_GROUP, WORLD_GROUP, InteractionTestMode::And),
            ),
            ..Default::default()
        };
        let mesh_dir = model
            .urdf_path
            .parent()
            .unwrap_or_else(|| std::path::Path::new("."));
        let urdf = UrdfRobot::from_robot(&model.lumped, options, mesh_dir);
        let link_names: Vec<String> = urdf
            .links
            .iter()
            .map(|l| model.lumped.links[l.urdf_link_index].name.clone())
            .collect();
        let joint_names: Vec<String> = urdf
            .joints
            .iter()
            .map(|j| model.lumped.joints[j.urdf_joint_index].name.clone())
            .collect();
        let handles = urdf.insert_using_multibody_joints(
            &mut physics.bodies,
            &mut physics.colliders,
            &mut physics.multibody_joints,
            UrdfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        // A link's body: the link itself, or the link it was lumped into.
        let body_of = |name: &str| -> Result<RigidBodyHandle> {
            let body_link = model.frames.get(name).map_or(name, |(b, _)| b.as_str());
            link_names
                .iter()
                .position(|n| n == body_link)
                .map(|i| handles.links[i].body)
                .ok_or_else(|| Error::UnknownName {
                    path: model.urdf_path.clone(),
                    kind: "link with a body (give it an <inertial> or <visual>)",
                    name: name.to_string(),
                    known: link_names.clone(),
                })
        };
        let bodies: Vec<BodyInfo> = link_names
            .iter()
            .enumerate()
            .map(|(i, name)| BodyInfo {
                name: name.clone(),
                handle: handles.links[i].body,
                visuals: visuals_of(model, name),
            })
            .collect();

        // Joint damping from <dynamics>, and the start coordinates.
        let (beam_link, nominal_mass, nominal_pitch_inertia) = model.kind.reference();
        let (nominal_mass_kg, nominal_pitch_inertia_kg_m2) =
            (&nominal_mass, &nominal_pitch_inertia);
        let (lift_joint, pitch_joint) = match &model.kind {
            VehicleKind::Bench {
                lift_joint,
                pitch_joint,
                ..
            } => (lift_joint.as_str(), pitch_joint.as_str()),
            VehicleKind::Quadrotor { .. } => ("", ""),
        };
        let mut start_disp: Option<(MultibodyJointHandle, Vec<Real>)> = None;
        for (k, jh) in handles.joints.iter().enumerate() {
            let Some(handle) = jh.joint else { continue };
            let name = &joint_names[k];
            let Some(ujoint) = model.joint(name) else {
                continue;
            };
            let damping = ujoint.dynamics.as_ref().map_or(0.0, |d| d.damping);
            let Some((mb, link_id)) = physics.multibody_joints.get_mut(handle) else {
                continue;
            };
            let Some(link) = mb.link(link_id) else {
                continue;
            };
            let aid = link.assembly_id();
            let ndofs = link.joint().ndofs();
            for d in 0..ndofs {
                mb.damping_mut()[aid + d] = damping as Real;
            }
            let start = if name == lift_joint {
                Some(world.spec.start.z_m)
            } else if name == pitch_joint {
                Some(world.spec.start.pitch_rad)
            } else {
                None
            };
            if let (Some(v), true) = (start, ndofs == 1) {
                let entry = start_disp.get_or_insert_with(|| (handle, vec![0.0; mb.ndofs()]));
                entry.1[aid] = v as Real;
            }
        }
        if let Some((handle, disp)) = start_disp
            && let Some((mb, _)) = physics.multibody_joints.get_mut(handle)
        {
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&physics.bodies, false);
            mb.update_rigid_bodies(&mut physics.bodies, true);
        }

        let beam = body_of(beam_link)?;
        let mut rotors = Vec::with_capacity(model.rotors.len());
        for spec_r in &model.rotors {
            let ground_effect = world
                .spec
                .aero
                .ground_effect
                .get(&spec_r.link)
                .copied()
                .unwrap_or(spec_r.ground_effect);
            let local = model
                .frames
                .get(&spec_r.link)
                .map(|(_, p)| *p)
                .unwrap_or_else(rapier3d::na::Isometry3::identity);
            let t = local.translation.vector;
            let a = local.rotation * rapier3d::na::Vector3::z();
            rotors.push(Rotor {
                name: spec_r.link.clone(),
                body: body_of(&spec_r.link)?,
                hub_local: Vector::new(t.x as Real, t.y as Real, t.z as Real),
                axis_local: Vector::new(a.x as Real, a.y as Real, a.z as Real),
                spin: spec_r.spin as f64,
                propeller: spec_r.propeller,
                ground_effect,
                motor: Motor::new(spec_r.motor, spec_r.esc, spec_r.propeller.c_q),
            });
        }
        for name in world.spec.aero.ground_effect.keys() {
            if !model.rotors.iter().any(|r| &r.link == name) {
                return Err(Error::UnknownName {
                    path: world.path.clone(),
                    kind: "rotor (in aero.ground_effect)",
                    name: name.clone(),
                    known: model.rotors.iter().map(|r| r.link.clone()).collect(),
                });
            }
        }
        // Half the rotor spacing, from the URDF (the distance of the rotor hubs from the pivot).
        let beam_pose = *physics.bodies[beam].position();
        let arm_m = rotors
            .iter()
            .map(|r| {
                let hub = physics.bodies[r.body]
                    .position()
                    .transform_point(r.hub_local);
                (beam_pose.inverse_transform_point(hub)).x.abs() as f64
            })
            .sum::<f64>()
            / rotors.len() as f64;

        let controller = BenchController::new(
            &world.spec.control.bench(),
            *nominal_mass_kg,
            *nominal_pitch_inertia_kg_m2,
            arm_m,
            world.spec.gravity_m_s2,
        );
        let control_every = world.spec.control.rate_hz.map_or(1, |hz| {
            ((1.0 / (hz * world.spec.dt_s)).round() as u64).max(1)
        });

        // A first step with dt = 0 registers every body and fills the broad phase for rays.
        physics.integration_parameters.dt = 0.0;
        physics.step();
        physics.integration_parameters.dt = world.spec.dt_s as Real;

        let est_spec = world.spec.estimator;
        let estimator = if est_spec.enabled {
            let mut nominal = Vec::with_capacity(rotors.len());
            for (spec_r, r) in model.rotors.iter().zip(&rotors) {
                // The estimator's model is He's: take Ca, Cb from the rotor's world model, else
                // from the model file.
                let (ca, cb) = match (r.ground_effect, spec_r.ground_effect) {
                    (GroundEffect::He { ca, cb }, _) | (_, GroundEffect::He { ca, cb }) => (ca, cb),
                    _ => {
                        return Err(world.invalid(
                            "estimator.enabled",
                            format!("rotor `{}` has no He model (Ca, Cb) to invert", r.name),
                        ));
                    }
                };
                nominal.push(RotorNominal {
                    radius_m: spec_r.propeller.radius_m,
                    c_f: spec_r.propeller.c_f * est_spec.c_f_scale,
                    c_q: spec_r.propeller.c_q * est_spec.c_q_scale,
                    k_tau_nm_a: spec_r.motor.k_tau_nm_a * est_spec.k_tau_scale,
                    viscous_nm_s_rad: spec_r.motor.viscous_nm_s_rad,
                    inertia_kg_m2: spec_r.motor.inertia_kg_m2,
                    esc_bandwidth_rad_s: spec_r.esc.speed_bandwidth_rad_s,
                    coulomb_nm: spec_r.motor.coulomb_nm,
                    ca: ca * est_spec.ca_scale,
                    cb: cb * est_spec.cb_scale,
                });
            }
            Some(CurrentEstimator::new(est_spec, nominal, arm_m))
        } else {
            None
        };
        let observer = (estimator.is_some() && world.spec.control.feedback == Feedback::Estimate)
            .then(|| {
                BenchObserver::new(
                    world.spec.start.z_m,
                    world.spec.start.pitch_rad,
                    est_spec.observer_bandwidth_rad_s,
                    *nominal_mass_kg,
                    *nominal_pitch_inertia_kg_m2,
                    arm_m,
                    world.spec.gravity_m_s2,
                )
            });
        let quad = flight::build(world, model, &mut physics, beam, &rotors)?;
        let link = match link {
            Some(l) => {
                let body = body_of(&l.receiver_link)?;
                let link_in_body = model
                    .frames
                    .get(&l.receiver_link)
                    .map(|(_, p)| *p)
                    .unwrap_or_else(rapier3d::na::Isometry3::identity);
                Some(LinkRuntime {
                    body_from_receiver: link_in_body * l.link_from_receiver,
                    link: l,
                    body,
                })
            }
            None => None,
        };
        let n = rotors.len();
        let mut sim = Self {
            physics,
            rotors,
            beam,
            controller,
            arm_m,
            bodies,
            statics,
            sensor: world.spec.sensor,
            rng: SmallRng::seed_from_u64(world.spec.seed),
            dt_s: world.spec.dt_s,
            step_index: 0,
            control_every,
            cutoff_m: world.spec.aero.cutoff_height_m,
            z_segments: world.spec.reference.z.clone(),
            pitch_segments: world.spec.reference.pitch.clone(),
            z0: world.spec.start.z_m,
            pitch0: world.spec.start.pitch_rad,
            prescribed_thrust_n: None,
            estimator,
            observer,
            feedback: world.spec.control.feedback,
            estimate_feedback_from_s: world.spec.control.estimate_feedback_from_s,
            est_rates: EstimateRates::default(),
            scratch: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
            link,
            quad,
            sample: Sample {
                rotors: vec![RotorSample::default(); n],
                ..Default::default()
            },
        };
        sim.spin_up();
        sim.sense();
        sim.couple();
        Ok(sim)
    }

    /// Starts every motor at the speed that holds its share of the weight in free air, so that a
    /// run begins in hover rather than from rest.
    fn spin_up(&mut self) {
        let weight = self.controller_weight_n();
        let share = weight / self.rotors.len() as f64;
        for (r, rs) in self.rotors.iter_mut().zip(self.sample.rotors.iter_mut()) {
            let w = r.propeller.omega_for_thrust(share);
            r.motor.set_steady(w);
            rs.thrust_req_n = share;
            rs.thrust_ref_n = share;
            rs.omega_ref_rad_s = w;
        }
    }

    fn controller_weight_n(&self) -> f64 {
        let m: f64 = self
            .physics
            .bodies
            .iter()
            .filter(|(_, b)| b.is_dynamic())
            .map(|(_, b)| b.mass() as f64)
            .sum();
        m * (-self.physics.gravity.z as f64)
    }

    /// Prescribes constant rotor thrusts (N, in rotor order), bypassing controllers and motors;
    /// `None` returns to closed loop. For open-loop checks of the dynamics.
    pub fn prescribe_thrusts(&mut self, thrusts_n: Option<Vec<f64>>) {
        self.prescribed_thrust_n = thrusts_n;
    }

    /// The latest sample (the state at [`Self::time_s`]).
    pub fn sample(&self) -> &Sample {
        &self.sample
    }

    /// Simulation time, s.
    pub fn time_s(&self) -> f64 {
        self.step_index as f64 * self.dt_s
    }

    /// Physics step, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.step_index
    }

    /// Rotor link names in rotor order.
    pub fn rotor_names(&self) -> impl Iterator<Item = &str> {
        self.rotors.iter().map(|r| r.name.as_str())
    }

    /// Half the rotor spacing measured on the model, m.
    pub fn arm_m(&self) -> f64 {
        self.arm_m
    }

    /// The vehicle's bodies with their visuals.
    pub fn bodies(&self) -> &[BodyInfo] {
        &self.bodies
    }

    /// The world's static boxes.
    pub fn statics(&self) -> &[StaticBox] {
        &self.statics
    }

    /// Pose of a body: translation (m) and quaternion `[x, y, z, w]`.
    pub fn body_pose(&self, handle: RigidBodyHandle) -> ([f64; 3], [f64; 4]) {
        let p = self.physics.bodies[handle].position();
        let q = p.rotation;
        (
            v3(p.translation),
            [q.x as f64, q.y as f64, q.z as f64, q.w as f64],
        )
    }

    /// Distance along `dir` from `origin` to the world's static geometry (pads, ground; the
    /// vehicle's own colliders are in another group), within `max_m`.
    fn cast_ray_m(&self, origin: Vector, dir: Vector, max_m: f64) -> Option<f64> {
        let filter = QueryFilter::default().groups(InteractionGroups::new(
            Group::ALL,
            WORLD_GROUP,
            InteractionTestMode::And,
        ));
        let qp = self.physics.broad_phase.as_query_pipeline(
            self.physics.narrow_phase.query_dispatcher(),
            &self.physics.bodies,
            &self.physics.colliders,
            filter,
        );
        qp.cast_ray(&Ray::new(origin, dir), max_m as Real, true)
            .map(|(_, toi)| toi as f64)
    }

    /// [`Self::cast_ray_m`] within the rotors' cut-off height.
    fn cast_down(&self, origin: Vector, dir: Vector) -> Option<f64> {
        self.cast_ray_m(origin, dir, self.cutoff_m)
    }

    /// Sense: poses, rays and current sensors into the sample at the current time.
    fn sense(&mut self) {
        let t = self.time_s();
        let beam = &self.physics.bodies[self.beam];
        let x_axis = beam.rotation() * Vector::X;
        let pitch = (-(x_axis.z as f64)).atan2(x_axis.x as f64);
        let pitch_rate = beam.angvel().y as f64;
        let vz = beam.linvel().z as f64;
        let mut mid = Vector::ZERO;
        for (i, r) in self.rotors.iter().enumerate() {
            let body = &self.physics.bodies[r.body];
            let hub = body.position().transform_point(r.hub_local);
            let axis = body.rotation() * r.axis_local;
            mid += hub;
            let hit = self.cast_down(hub, -axis);
            let s = &mut self.sample.rotors[i];
            s.surface_hit = hit.is_some();
            s.height_m = hit.unwrap_or(self.cutoff_m);
            s.hub_world_m = v3(hub);
            s.axis_world = v3(axis);
            s.current_a = r.motor.state.current_a;
            s.omega_rad_s = r.motor.state.omega_rad_s;
        }
        mid /= self.rotors.len() as Real;
        let z = self.cast_down(mid, -Vector::Z).unwrap_or(mid.z as f64);
        for (i, r) in self.rotors.iter().enumerate() {
            self.sample.rotors[i].current_meas_a =
                self.sensor.measure(&r.motor.state, &mut self.rng);
        }
        let s = &mut self.sample;
        s.t_s = t;
        s.z_m = z;
        s.vz_m_s = vz;
        s.pitch_rad = pitch;
        s.pitch_rate_rad_s = pitch_rate;
        s.z_ref_m = schedule_value(&self.z_segments, self.z0, t);
        s.pitch_ref_rad = schedule_value(&self.pitch_segments, self.pitch0, t);
        if let Some(q) = &self.quad {
            let body = &self.physics.bodies[self.beam];
            let p = body.translation();
            let v = body.velocity_at_point(p);
            let rot = body.rotation();
            let (xa, ya, za) = (rot * Vector::X, rot * Vector::Y, rot * Vector::Z);
            let roll = (ya.z as f64).atan2(za.z as f64);
            let yaw = (xa.y as f64).atan2(xa.x as f64);
            let r = q.trajectory.sample(t);
            let ceiling = self
                .estimator
                .as_ref()
                .map_or(self.cutoff_m, |e| e.ceiling_m());
            let mut heights = [0.0; 4];
            let mut in_ge = true;
            for (h, rs) in heights.iter_mut().zip(&s.rotors) {
                *h = rs.height_m;
                in_ge &= rs.surface_hit && rs.height_m < ceiling;
            }
            let (z_plane, _, _) = q.plane.fit(&heights);
            let f = s.flight.get_or_insert_with(FlightSample::default);
            f.in_ge = in_ge;
            f.z_plane_m = z_plane;
            f.position_m = v3(p);
            f.velocity_m_s = v3(v);
            f.rpy_rad = [roll, pitch, yaw];
            f.position_ref_m = r.position_m;
            f.lap = r.lap;
            // The altitude reference as a height of the hub centroid above the surface below,
            // so that z − z_ref is the altitude error.
            s.z_ref_m = r.position_m[2] - p.z as f64 + z;
            s.pitch_ref_rad = pitch;
        }
    }

    /// Advances the simulation by one physics step. On divergence the state is left as it was
    /// when detected and an [`Error::Diverged`] names the time, the body and the quantity.
    pub fn step(&mut self) -> Result<()> {
        let dt = self.dt_s;
        // Estimate and control at the control rate, held in between.
        if self.prescribed_thrust_n.is_none() && self.step_index.is_multiple_of(self.control_every)
        {
            let ctl_dt = dt * self.control_every as f64;
            self.estimate(ctl_dt);
            if self.quad.is_some() {
                self.control_quad(ctl_dt);
            } else {
                self.control_bench(ctl_dt);
            }
        }
        self.actuate_and_fly(dt)
    }

    fn actuate_and_fly(&mut self, dt: f64) -> Result<()> {
        // Actuate and aerodynamics.
        for (i, r) in self.rotors.iter_mut().enumerate() {
            let rs = &mut self.sample.rotors[i];
            let (thrust, factor) = if let Some(f) = &self.prescribed_thrust_n {
                (f.get(i).copied().unwrap_or(0.0), 1.0)
            } else {
                r.motor.step(rs.omega_ref_rad_s, dt);
                let w = r.motor.state.omega_rad_s;
                if !w.is_finite() || w.abs() > r.motor.params.omega_max_rad_s {
                    return Err(Error::Diverged {
                        t_s: self.step_index as f64 * dt,
                        body: format!("rotor `{}`", r.name),
                        quantity: "omega_rad_s",
                        value: w,
                    });
                }
                let h = rs.surface_hit.then_some(rs.height_m);
                let factor = r.ground_effect.factor(h, r.propeller.radius_m);
                (factor * r.propeller.c_f * w * w.abs(), factor)
            };
            rs.thrust_n = thrust;
            rs.ge_factor = factor;
            rs.omega_rad_s = r.motor.state.omega_rad_s;
            rs.current_a = r.motor.state.current_a;
        }
        for b in &self.bodies {
            if let Some(body) = self.physics.bodies.get_mut(b.handle) {
                body.reset_forces(false);
                body.reset_torques(false);
            }
        }
        for (i, r) in self.rotors.iter().enumerate() {
            let rs = &self.sample.rotors[i];
            let w = r.motor.state.omega_rad_s;
            let body = &mut self.physics.bodies[r.body];
            let axis = body.rotation() * r.axis_local;
            let hub = body.position().transform_point(r.hub_local);
            body.add_force_at_point(axis * rs.thrust_n as Real, hub, true);
            let reaction = -r.spin * r.propeller.c_q * w * w.abs();
            if self.prescribed_thrust_n.is_none() {
                body.add_torque(axis * reaction as Real, true);
            }
        }
        self.physics.step();
        self.step_index += 1;
        self.check_finite()?;
        self.sense();
        if self
            .step_index
            .is_multiple_of(self.link.as_ref().map_or(1, |l| l.link.every_steps))
        {
            self.couple();
        }
        self.energy(dt);
        Ok(())
    }

    /// Evaluates the inductive link at the receiver's current pose.
    fn couple(&mut self) {
        let Some(l) = self.link.as_mut() else { return };
        let world_from_receiver =
            iso64(self.physics.bodies[l.body].position()) * l.body_from_receiver;
        self.sample.link = Some(l.link.evaluate(&world_from_receiver));
    }

    /// Whether the current-based estimator runs.
    pub fn estimator_enabled(&self) -> bool {
        self.estimator.is_some()
    }

    /// The inductive link, when the world has coils.
    pub fn link(&self) -> Option<&crate::link::Link> {
        self.link.as_ref().map(|l| &l.link)
    }

    /// The receiver's body and its pose in that body.
    pub fn receiver_mount(&self) -> Option<(RigidBodyHandle, rapier3d::na::Isometry3<f64>)> {
        self.link.as_ref().map(|l| (l.body, l.body_from_receiver))
    }

    fn check_finite(&self) -> Result<()> {
        for b in &self.bodies {
            let body = &self.physics.bodies[b.handle];
            let p = body.translation();
            let v = body.linvel();
            let bad = |q: &'static str, x: f32| Error::Diverged {
                t_s: self.time_s(),
                body: format!("body `{}`", b.name),
                quantity: q,
                value: x as f64,
            };
            for x in [p.x, p.y, p.z] {
                if !x.is_finite() || x.abs() > 1.0e4 {
                    return Err(bad("position_m", x));
                }
            }
            for x in [v.x, v.y, v.z] {
                if !x.is_finite() || x.abs() > 1.0e3 {
                    return Err(bad("velocity_m_s", x));
                }
            }
            let q = body.rotation();
            if !(q.x.is_finite() && q.y.is_finite() && q.z.is_finite() && q.w.is_finite()) {
                return Err(bad("rotation", q.w));
            }
        }
        Ok(())
    }
}

fn model_err(model: &Model, field: &str, message: &str) -> Error {
    Error::invalid(&model.sidecar_path, field, message)
}
