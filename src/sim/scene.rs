//! What the recording needs of the scene: the world's static boxes and the vehicle's bodies
//! with their URDF visuals (boxes and cylinders, in the link frames of the lumped model).

use crate::model::Model;
use rapier3d::prelude::RigidBodyHandle;

/// A static box of the world (ground or pad), kept for the recording.
#[derive(Debug, Clone)]
pub struct StaticBox {
    /// Name.
    pub name: String,
    /// Centre, m.
    pub center_m: [f64; 3],
    /// Half-extents, m.
    pub half_extents_m: [f64; 3],
    /// Rotation about z, rad.
    pub yaw_rad: f64,
}

/// A body of the vehicle, for the recording.
#[derive(Debug, Clone)]
pub struct BodyInfo {
    /// URDF link name.
    pub name: String,
    /// rapier handle.
    pub handle: RigidBodyHandle,
    /// Visual boxes and cylinders of the link, in the link frame.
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
}

pub(super) fn visuals_of(model: &Model, link: &str) -> Vec<Visual> {
    let Some(l) = model.lumped.links.iter().find(|l| l.name == link) else {
        return Vec::new();
    };
    l.visual
        .iter()
        .filter_map(|v| {
            let p = crate::lump::iso(&v.origin);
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
                _ => None,
            }
        })
        .collect()
}
