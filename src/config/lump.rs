//! Fixed-joint lumping: every link attached to its parent by a `fixed` joint is merged into the
//! parent — mass properties combined exactly (parallel-axis theorem, rotated inertia tensors),
//! visuals and collisions re-expressed in the parent's frame, child joints re-parented — so each
//! rigid group is one rapier body. The bench's rotors become part of the beam (3 multibody
//! links instead of 5), and a quadrotor becomes a single free body.
//!
//! The merged links remain addressable as frames: [`Frames`] maps every original link name to
//! the body link it now belongs to and its pose in that link's frame.

use rapier3d::na::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use urdf_rs::{JointType, Pose, Robot};

/// Where each original link ended up: `(body link, pose of the link in the body link's frame)`.
pub(crate) type Frames = HashMap<String, (String, Isometry3<f64>)>;

/// A URDF pose as an isometry (rpy is fixed-axis X-Y-Z, i.e. `Rz(yaw)·Ry(pitch)·Rx(roll)`).
pub(crate) fn iso(p: &Pose) -> Isometry3<f64> {
    let r = UnitQuaternion::from_euler_angles(p.rpy[0], p.rpy[1], p.rpy[2]);
    Isometry3::from_parts(Translation3::new(p.xyz[0], p.xyz[1], p.xyz[2]), r)
}

fn pose(i: &Isometry3<f64>) -> Pose {
    let (r, p, y) = i.rotation.euler_angles();
    let t = i.translation.vector;
    Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

fn inertia_matrix(i: &urdf_rs::Inertia) -> Matrix3<f64> {
    Matrix3::new(
        i.ixx, i.ixy, i.ixz, //
        i.ixy, i.iyy, i.iyz, //
        i.ixz, i.iyz, i.izz,
    )
}

/// Mass, centre of mass and inertia about the centre of mass, all in the link frame.
fn mass_props(
    inertial: &urdf_rs::Inertial,
    link_from_frame: &Isometry3<f64>,
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let frame = link_from_frame * iso(&inertial.origin);
    let r: Rotation3<f64> = frame.rotation.to_rotation_matrix();
    let i = r.matrix() * inertia_matrix(&inertial.inertia) * r.matrix().transpose();
    (inertial.mass.value, frame.translation.vector, i)
}

/// Combines two bodies' mass properties (both expressed in the same frame).
fn combine(
    a: (f64, Vector3<f64>, Matrix3<f64>),
    b: (f64, Vector3<f64>, Matrix3<f64>),
) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let m = a.0 + b.0;
    if m <= 0.0 {
        return (0.0, Vector3::zeros(), Matrix3::zeros());
    }
    let c = (a.1 * a.0 + b.1 * b.0) / m;
    let shift =
        |mass: f64, d: Vector3<f64>| mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
    let i = a.2 + shift(a.0, a.1 - c) + b.2 + shift(b.0, b.1 - c);
    (m, c, i)
}

/// Merges every fixed joint's child into its parent. Returns the lumped robot and the frames
/// of all original links.
pub(crate) fn lump_fixed_links(robot: &Robot) -> (Robot, Frames) {
    let mut robot = robot.clone();
    let mut frames: Frames = robot
        .links
        .iter()
        .map(|l| (l.name.clone(), (l.name.clone(), Isometry3::identity())))
        .collect();
    while let Some(k) = robot
        .joints
        .iter()
        .position(|j| matches!(j.joint_type, JointType::Fixed))
    {
        let joint = robot.joints.remove(k);
        let parent_name = joint.parent.link.clone();
        let child_name = joint.child.link.clone();
        let parent_from_child = iso(&joint.origin);
        let Some(ci) = robot.links.iter().position(|l| l.name == child_name) else {
            continue;
        };
        let child = robot.links.remove(ci);
        let Some(parent) = robot.links.iter_mut().find(|l| l.name == parent_name) else {
            continue;
        };
        // Mass properties.
        let a = mass_props(&parent.inertial, &Isometry3::identity());
        let b = mass_props(&child.inertial, &parent_from_child);
        let (m, c, i) = combine(a, b);
        parent.inertial = urdf_rs::Inertial {
            origin: Pose {
                xyz: urdf_rs::Vec3([c.x, c.y, c.z]),
                rpy: urdf_rs::Vec3([0.0, 0.0, 0.0]),
            },
            mass: urdf_rs::Mass { value: m },
            inertia: urdf_rs::Inertia {
                ixx: i[(0, 0)],
                ixy: i[(0, 1)],
                ixz: i[(0, 2)],
                iyy: i[(1, 1)],
                iyz: i[(1, 2)],
                izz: i[(2, 2)],
            },
        };
        // Geometry.
        for mut v in child.visual {
            v.origin = pose(&(parent_from_child * iso(&v.origin)));
            parent.visual.push(v);
        }
        for mut c in child.collision {
            c.origin = pose(&(parent_from_child * iso(&c.origin)));
            parent.collision.push(c);
        }
        // Joints that hung from the child now hang from the parent.
        for j in robot
            .joints
            .iter_mut()
            .filter(|j| j.parent.link == child_name)
        {
            j.parent.link = parent_name.clone();
            j.origin = pose(&(parent_from_child * iso(&j.origin)));
        }
        // Every frame that lived in the child now lives in the parent.
        for (body, pose_in_body) in frames.values_mut() {
            if *body == child_name {
                *body = parent_name.clone();
                *pose_in_body = parent_from_child * *pose_in_body;
            }
        }
    }
    (robot, frames)
}

#[cfg(test)]
mod tests {
    use super::*;

    const URDF: &str = r#"<robot name="t">
      <link name="a"><inertial><origin xyz="0 0 0"/><mass value="2"/>
        <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial></link>
      <joint name="j" type="fixed"><parent link="a"/><child link="b"/><origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/></joint>
      <link name="b"><inertial><origin xyz="0 0 0"/><mass value="1"/>
        <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
        <visual><origin xyz="0 0 0.5"/><geometry><box size="1 1 1"/></geometry></visual></link>
    </robot>"#;

    #[test]
    fn lumping_conserves_mass_centre_and_inertia() {
        let robot = urdf_rs::read_from_string(URDF).unwrap();
        let (lumped, frames) = lump_fixed_links(&robot);
        assert_eq!(lumped.links.len(), 1);
        let l = &lumped.links[0];
        assert!((l.inertial.mass.value - 3.0).abs() < 1e-12);
        // Centre of mass at x = 1/3.
        assert!((l.inertial.origin.xyz[0] - 1.0 / 3.0).abs() < 1e-12);
        // About the combined centre: a's Ixx 0.1 + b's Ixx after a 90° yaw (its Iyy, 0.02).
        let it = &l.inertial.inertia;
        assert!((it.ixx - 0.12).abs() < 1e-12, "{}", it.ixx);
        // Iyy: 0.2 + 0.01 + 2·(1/3)² + 1·(2/3)² = 0.21 + 2/3.
        assert!((it.iyy - (0.21 + 2.0 / 3.0)).abs() < 1e-12, "{}", it.iyy);
        assert!((it.izz - (0.33 + 2.0 / 3.0)).abs() < 1e-12, "{}", it.izz);
        let (body, p) = &frames["b"];
        assert_eq!(body, "a");
        assert!((p.translation.vector.x - 1.0).abs() < 1e-12);
        assert!((l.visual[0].origin.xyz[2] - 0.5).abs() < 1e-12);
        assert!((l.visual[0].origin.rpy[2] - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    }
}
