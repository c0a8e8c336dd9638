//! The world's static geometry: the ground, the static boxes and a housing around each
//! transmitter pad's windings, inserted as fixed colliders; the list the recording draws; and
//! the ray casts of rotor heights.
//!
//! **Rays see the static geometry only**, never a vehicle (its own or another's): a rotor over
//! another drone feels no ground effect from it. They are cast against the static colliders
//! directly (an AABB test, then the exact shape), not through rapier's broad phase, whose tree
//! also holds every vehicle collider; with a handful of static shapes that is the cheaper path.

use super::groups;
use crate::config::world::WorldSpec;
use crate::wpt::link::Pads;
use rapier3d::parry::bounding_volume::Aabb;
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::prelude::*;

/// A static box of the world (ground or static box), kept for the recording.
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

/// A static collider: its shape, pose and bounding box, and its name for contact events.
#[derive(Debug, Clone)]
pub(crate) struct StaticShape {
    pub(crate) name: String,
    shape: SharedShape,
    pose: Pose,
    aabb: Aabb,
    /// An unrotated box: its AABB is the shape, and the AABB's ray cast is exact.
    aabb_exact: bool,
}

/// The static scene.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scene {
    pub(crate) boxes: Vec<StaticBox>,
    pub(crate) shapes: Vec<StaticShape>,
}

/// `user_data` of a static collider: this bit plus its index in [`Scene::shapes`].
pub(crate) const STATIC_TAG: u128 = 1 << 64;

impl Scene {
    /// Inserts the ground, the static boxes and the pad housings into `colliders`.
    pub(crate) fn build(
        spec: &WorldSpec,
        pads: Option<&Pads>,
        colliders: &mut ColliderSet,
    ) -> Self {
        let mut scene = Scene::default();
        if spec.ground.enabled {
            let h = spec.ground.half_extent_m;
            let t = 0.05;
            let center = [0.0, 0.0, spec.ground.height_m - t];
            scene.add_box(
                colliders,
                StaticBox {
                    name: "ground".into(),
                    center_m: center,
                    half_extents_m: [h, h, t],
                    yaw_rad: 0.0,
                },
            );
        }
        for p in &spec.static_boxes {
            scene.add_box(
                colliders,
                StaticBox {
                    name: p.name.clone(),
                    center_m: p.center_m,
                    half_extents_m: [p.size_m[0] / 2.0, p.size_m[1] / 2.0, p.size_m[2] / 2.0],
                    yaw_rad: p.yaw_rad,
                },
            );
        }
        for pad in pads.map_or(&[][..], |p| &p.pads) {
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
            let pose = Pose::new(
                Vector::new(t.x as Real, t.y as Real, t.z as Real),
                Vector::new(
                    (axis.x * angle) as Real,
                    (axis.y * angle) as Real,
                    (axis.z * angle) as Real,
                ),
            );
            scene.add(
                colliders,
                format!("{} housing", pad.name),
                SharedShape::cylinder(half as Real, r as Real),
                pose,
            );
        }
        scene
    }

    fn add_box(&mut self, colliders: &mut ColliderSet, b: StaticBox) {
        let he = b.half_extents_m;
        let pose = Pose::new(
            Vector::new(
                b.center_m[0] as Real,
                b.center_m[1] as Real,
                b.center_m[2] as Real,
            ),
            Vector::new(0.0, 0.0, b.yaw_rad as Real),
        );
        self.add(
            colliders,
            b.name.clone(),
            SharedShape::cuboid(he[0] as Real, he[1] as Real, he[2] as Real),
            pose,
        );
        self.boxes.push(b);
    }

    fn add(&mut self, colliders: &mut ColliderSet, name: String, shape: SharedShape, pose: Pose) {
        let index = self.shapes.len() as u128;
        colliders.insert(
            ColliderBuilder::new(shape.clone())
                .position(pose)
                .collision_groups(groups::statics())
                .user_data(STATIC_TAG | index),
        );
        let aabb = shape.compute_aabb(&pose);
        let aabb_exact = shape.as_cuboid().is_some() && pose.rotation == Rotation::IDENTITY;
        self.shapes.push(StaticShape {
            name,
            shape,
            pose,
            aabb,
            aabb_exact,
        });
    }

    /// Distance along the unit vector `dir` from `origin` to the nearest static surface within
    /// `max_m`.
    pub(crate) fn cast_ray_m(&self, origin: Vector, dir: Vector, max_m: f64) -> Option<f64> {
        let ray = Ray::new(origin, dir);
        let mut best = max_m as Real;
        let mut hit = false;
        for s in &self.shapes {
            let Some(toi_box) = s.aabb.cast_local_ray(&ray, best, true) else {
                continue;
            };
            if s.aabb_exact {
                best = toi_box;
                hit = true;
                continue;
            }
            if let Some(toi) = s.shape.cast_ray(&s.pose, &ray, best, true)
                && toi <= best
            {
                best = toi;
                hit = true;
            }
        }
        hit.then_some(best as f64)
    }

    /// Height of the static surface under `(x, y)`: a ray from 100 m above straight down.
    pub(crate) fn elevation_m(&self, x: Real, y: Real) -> f64 {
        let top = 100.0;
        self.cast_ray_m(Vector::new(x, y, top as Real), -Vector::Z, 2.0 * top)
            .map_or(0.0, |d| top - d)
    }

    /// The name of the static collider with `user_data`, if it is one.
    pub(crate) fn name_of(&self, user_data: u128) -> Option<&str> {
        if user_data & STATIC_TAG == 0 {
            return None;
        }
        self.shapes
            .get((user_data & !STATIC_TAG) as usize)
            .map(|s| s.name.as_str())
    }
}
