//! Putting a model into the rapier world: its lumped URDF as multibody joints (a bench's root
//! fixed to the world, a multirotor's one free body), its colliders tagged with the vehicle's
//! index for contact events and in the vehicles' collision group, the URDF's joint damping on
//! the multibody DOFs (rapier3d-urdf ignores `<dynamics>`, and rapier gives revolute DOFs a
//! default damping of 0.1 that would otherwise stay), and start joint coordinates.

use crate::config::model::{Model, VehicleKind};
use crate::error::{Error, Result};
use crate::sim::groups;
use rapier3d::prelude::*;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfMultibodyOptions, UrdfRobot};

/// A body of a vehicle, for the recording.
#[derive(Debug, Clone)]
pub struct BodyInfo {
    /// URDF link name.
    pub name: String,
    /// rapier handle.
    pub handle: RigidBodyHandle,
    /// Visuals of the link (primitives and meshes), in the link frame.
    pub visuals: Vec<Visual>,
}

/// A visual primitive of a link, in the link frame.
#[derive(Debug, Clone)]
pub enum Visual {
    /// Box with half-extents.
    Box {
        /// Offset from the link origin, m.
        offset_m: [f64; 3],
        /// Orientation in the link frame, quaternion `[x, y, z, w]`.
        rotation_xyzw: [f64; 4],
        /// Half-extents, m.
        half_extents_m: [f64; 3],
    },
    /// Cylinder along its own z axis.
    Cylinder {
        /// Offset from the link origin, m.
        offset_m: [f64; 3],
        /// Orientation in the link frame, quaternion `[x, y, z, w]`.
        rotation_xyzw: [f64; 4],
        /// Radius, m.
        radius_m: f64,
        /// Length, m.
        length_m: f64,
    },
    /// Sphere.
    Sphere {
        /// Offset from the link origin, m.
        offset_m: [f64; 3],
        /// Radius, m.
        radius_m: f64,
    },
    /// A mesh file (STL, OBJ, glTF), scaled per axis.
    Mesh {
        /// Offset from the link origin, m.
        offset_m: [f64; 3],
        /// Orientation in the link frame, quaternion `[x, y, z, w]`.
        rotation_xyzw: [f64; 4],
        /// The mesh file, resolved against the URDF's folder.
        path: std::path::PathBuf,
        /// Scale per axis (the URDF's `scale`, 1 when absent).
        scale: [f64; 3],
    },
}

/// A model inserted into the world.
pub(crate) struct Inserted {
    pub(crate) bodies: Vec<BodyInfo>,
    joints: Vec<(String, MultibodyJointHandle)>,
}

/// `user_data` of a vehicle's colliders: its index in the simulation, plus one.
pub(crate) fn vehicle_tag(index: usize) -> u128 {
    index as u128 + 1
}

/// Inserts `model` as vehicle number `index`.
pub(crate) fn insert(physics: &mut PhysicsWorld, model: &Model, index: usize) -> Inserted {
    let options = UrdfLoaderOptions {
        make_roots_fixed: matches!(model.kind, VehicleKind::Bench(_)),
        collider_blueprint: ColliderBuilder::default()
            .density(0.0)
            .collision_groups(groups::vehicles())
            .active_events(ActiveEvents::COLLISION_EVENTS | ActiveEvents::CONTACT_FORCE_EVENTS)
            .contact_force_event_threshold(0.0)
            .user_data(vehicle_tag(index)),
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
    let bodies = link_names
        .iter()
        .enumerate()
        .map(|(i, name)| BodyInfo {
            name: name.clone(),
            handle: handles.links[i].body,
            visuals: visuals_of(model, name),
        })
        .collect();
    let joints = handles
        .joints
        .iter()
        .zip(joint_names)
        .filter_map(|(j, n)| j.joint.map(|h| (n, h)))
        .collect();
    let mut inserted = Inserted { bodies, joints };
    inserted.apply_damping(physics, model);
    inserted
}

impl Inserted {
    /// The body of a link: the link itself, or the link it was lumped into.
    pub(crate) fn body_of(&self, model: &Model, name: &str) -> Result<RigidBodyHandle> {
        let body_link = model.frames.get(name).map_or(name, |(b, _)| b.as_str());
        self.bodies
            .iter()
            .find(|b| b.name == body_link)
            .map(|b| b.handle)
            .ok_or_else(|| Error::UnknownName {
                path: model.urdf_path.clone(),
                kind: "link with a body (give it an <inertial> or <visual>)",
                name: name.to_string(),
                known: self.bodies.iter().map(|b| b.name.clone()).collect(),
            })
    }

    fn apply_damping(&mut self, physics: &mut PhysicsWorld, model: &Model) {
        for (name, handle) in &self.joints {
            let Some(ujoint) = model.joint(name) else {
                continue;
            };
            let damping = ujoint.dynamics.as_ref().map_or(0.0, |d| d.damping);
            let Some((mb, link_id)) = physics.multibody_joints.get_mut(*handle) else {
                continue;
            };
            let Some(link) = mb.link(link_id) else {
                continue;
            };
            let aid = link.assembly_id();
            for d in 0..link.joint().ndofs() {
                mb.damping_mut()[aid + d] = damping as Real;
            }
        }
    }

    /// Sets one-DOF joints to the given coordinates (m or rad) and places the links.
    pub(crate) fn set_coordinates(&self, physics: &mut PhysicsWorld, values: &[(&str, f64)]) {
        let mut disp: Option<(MultibodyJointHandle, Vec<Real>)> = None;
        for (name, handle) in &self.joints {
            let Some(v) = values.iter().find(|(n, _)| n == name).map(|(_, v)| *v) else {
                continue;
            };
            let Some((mb, link_id)) = physics.multibody_joints.get_mut(*handle) else {
                continue;
            };
            let Some(link) = mb.link(link_id) else {
                continue;
            };
            if link.joint().ndofs() != 1 {
                continue;
            }
            let aid = link.assembly_id();
            let entry = disp.get_or_insert_with(|| (*handle, vec![0.0; mb.ndofs()]));
            entry.1[aid] = v as Real;
        }
        if let Some((handle, disp)) = disp
            && let Some((mb, _)) = physics.multibody_joints.get_mut(handle)
        {
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&physics.bodies, false);
            mb.update_rigid_bodies(&mut physics.bodies, true);
        }
    }
}

fn visuals_of(model: &Model, link: &str) -> Vec<Visual> {
    let Some(l) = model.lumped.links.iter().find(|l| l.name == link) else {
        return Vec::new();
    };
    l.visual
        .iter()
        .filter_map(|v| {
            let p = crate::config::lump::iso(&v.origin);
            let t = p.translation.vector;
            let q = p.rotation;
            let offset_m = [t.x, t.y, t.z];
            let rotation_xyzw = [q.i, q.j, q.k, q.w];
            match &v.geometry {
                urdf_rs::Geometry::Box { size } => Some(Visual::Box {
                    offset_m,
                    rotation_xyzw,
                    half_extents_m: [size[0] / 2.0, size[1] / 2.0, size[2] / 2.0],
                }),
                urdf_rs::Geometry::Cylinder { radius, length } => Some(Visual::Cylinder {
                    offset_m,
                    rotation_xyzw,
                    radius_m: *radius,
                    length_m: *length,
                }),
                urdf_rs::Geometry::Sphere { radius } => Some(Visual::Sphere {
                    offset_m,
                    radius_m: *radius,
                }),
                // Validated when the model was loaded (`Model::validate`).
                urdf_rs::Geometry::Mesh { filename, scale } => {
                    crate::config::model::resolve_mesh(&model.urdf_path, filename)
                        .ok()
                        .map(|path| Visual::Mesh {
                            offset_m,
                            rotation_xyzw,
                            path,
                            scale: scale.map_or([1.0; 3], |s| [s[0], s[1], s[2]]),
                        })
                }
                _ => None,
            }
        })
        .collect()
}
