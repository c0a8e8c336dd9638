//! The world's static geometry: the ground, the static boxes and a housing around each
//! transmitter pad's windings, inserted as fixed colliders; the list the recording draws; and
//! the ray casts of rotor heights.
//!
//! **Rays see the static geometry only**, never a vehicle (its own or another's): a rotor over
//! another drone feels no ground effect from it. They are cast against the static colliders
//! directly (an AABB test, then the exact shape), not through rapier's broad phase, whose tree
//! also holds every vehicle collider; with a handful of static shapes that is the cheaper path.
//! With many (a row of pads, a packed batch of worlds) the shapes are binned on a grid of their
//! footprints in x–y, and a ray tests only the shapes of the cells its path crosses.

use crate::config::world::WorldSpec;
use crate::sim::groups;
use crate::wpt::link::Pads;
use rapier3d::parry::bounding_volume::{Aabb, BoundingVolume};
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
    /// A closed form of the shape's ray cast, when it has one.
    fast: FastCast,
}

/// Ray casts in closed form for the shapes the scene is made of.
#[derive(Debug, Clone, Copy, PartialEq)]
enum FastCast {
    /// An unrotated box: its AABB is the shape, and the AABB's ray cast is exact.
    Aabb,
    /// A cylinder standing along world z (a pad's housing): `centre`, radius, half-height.
    ZCylinder([Real; 3], Real, Real),
    /// parry's general ray cast.
    General,
}

/// Time of impact of `ray` on a solid cylinder standing along z (centre `c`, radius `r`,
/// half-height `hh`) within `max_toi` (0 when the origin is inside): the caps, then the side.
fn cast_z_cylinder(ray: &Ray, c: [Real; 3], r: Real, hh: Real, max_toi: Real) -> Option<Real> {
    let (o, d) = (ray.origin, ray.dir);
    let (ox, oy) = (o.x - c[0], o.y - c[1]);
    let (z0, z1) = (c[2] - hh, c[2] + hh);
    let r2 = r * r;
    if ox * ox + oy * oy <= r2 && o.z >= z0 && o.z <= z1 {
        return Some(0.0);
    }
    let mut best: Option<Real> = None;
    let mut keep = |t: Real| {
        if t >= 0.0 && t <= max_toi && best.is_none_or(|b| t < b) {
            best = Some(t);
        }
    };
    if d.z != 0.0 {
        for z in [z0, z1] {
            let t = (z - o.z) / d.z;
            let (x, y) = (ox + t * d.x, oy + t * d.y);
            if x * x + y * y <= r2 {
                keep(t);
            }
        }
    }
    let a = d.x * d.x + d.y * d.y;
    if a > 0.0 {
        let b = ox * d.x + oy * d.y;
        let cc = ox * ox + oy * oy - r2;
        let disc = b * b - a * cc;
        if disc >= 0.0 {
            let t = (-b - disc.sqrt()) / a;
            let z = o.z + t * d.z;
            if z >= z0 && z <= z1 {
                keep(t);
            }
        }
    }
    best
}

/// The static scene.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scene {
    pub(crate) boxes: Vec<StaticBox>,
    pub(crate) shapes: Vec<StaticShape>,
    bins: Option<Bins>,
}

/// Shapes from which the scene bins them.
const BIN_FROM_SHAPES: usize = 16;
/// Most cells a shape's footprint may cover and still be binned (the ground is not).
const BIN_MAX_CELLS: usize = 64;
/// Most cells a ray's path may cross before it tests every shape instead.
const RAY_MAX_CELLS: usize = 16;

/// The static shapes binned by their x–y footprints.
#[derive(Debug, Clone)]
struct Bins {
    min: [Real; 2],
    inv_cell: Real,
    nx: usize,
    ny: usize,
    cells: Vec<Vec<u32>>,
    /// Shapes too large to bin: tested by every ray.
    always: Vec<u32>,
}

impl Bins {
    fn build(shapes: &[StaticShape]) -> Option<Self> {
        if shapes.len() < BIN_FROM_SHAPES {
            return None;
        }
        // Cells the size of the typical (median) footprint, at least 0.5 m.
        let mut sizes: Vec<Real> = shapes
            .iter()
            .map(|s| (s.aabb.maxs.x - s.aabb.mins.x).max(s.aabb.maxs.y - s.aabb.mins.y))
            .collect();
        sizes.sort_by(|a, b| a.total_cmp(b));
        let cell = sizes[sizes.len() / 2].max(0.5);
        let small = |s: &StaticShape| {
            let w = (s.aabb.maxs.x - s.aabb.mins.x) / cell + 1.0;
            let h = (s.aabb.maxs.y - s.aabb.mins.y) / cell + 1.0;
            (w * h) as usize <= BIN_MAX_CELLS
        };
        let (mut min, mut max) = ([Real::MAX; 2], [Real::MIN; 2]);
        for s in shapes.iter().filter(|s| small(s)) {
            min = [min[0].min(s.aabb.mins.x), min[1].min(s.aabb.mins.y)];
            max = [max[0].max(s.aabb.maxs.x), max[1].max(s.aabb.maxs.y)];
        }
        let inv_cell = 1.0 / cell;
        let nx = (((max[0] - min[0]) * inv_cell).floor() as usize + 1).max(1);
        let ny = (((max[1] - min[1]) * inv_cell).floor() as usize + 1).max(1);
        let mut bins = Self {
            min,
            inv_cell,
            nx,
            ny,
            cells: vec![Vec::new(); nx * ny],
            always: Vec::new(),
        };
        for (i, s) in shapes.iter().enumerate() {
            if !small(s) {
                bins.always.push(i as u32);
                continue;
            }
            let (x0, x1) = bins.span(s.aabb.mins.x, s.aabb.maxs.x, 0);
            let (y0, y1) = bins.span(s.aabb.mins.y, s.aabb.maxs.y, 1);
            for y in y0..=y1 {
                for x in x0..=x1 {
                    bins.cells[y * nx + x].push(i as u32);
                }
            }
        }
        Some(bins)
    }

    /// The cells (clamped to the grid) from `a` to `b` along axis `k`.
    fn span(&self, a: Real, b: Real, k: usize) -> (usize, usize) {
        let n = if k == 0 { self.nx } else { self.ny };
        let cell =
            |v: Real| (((v - self.min[k]) * self.inv_cell).floor().max(0.0) as usize).min(n - 1);
        (cell(a.min(b)), cell(a.max(b)))
    }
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
        scene.bins = Bins::build(&scene.shapes);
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
        self.bins = None;
        let fast = if shape.as_cuboid().is_some() && pose.rotation == Rotation::IDENTITY {
            FastCast::Aabb
        } else if let Some(cyl) = shape.as_cylinder()
            && (pose.rotation * Vector::Y).z.abs() > 1.0 - 1e-6
        {
            // parry's cylinder stands along its local y; turned onto world z.
            let t = pose.translation;
            FastCast::ZCylinder([t.x, t.y, t.z], cyl.radius, cyl.half_height)
        } else {
            FastCast::General
        };
        self.shapes.push(StaticShape {
            name,
            shape,
            pose,
            aabb,
            fast,
        });
    }

    /// Distance along the unit vector `dir` from `origin` to the nearest static surface within
    /// `max_m`.
    pub(crate) fn cast_ray_m(&self, origin: Vector, dir: Vector, max_m: f64) -> Option<f64> {
        let ray = Ray::new(origin, dir);
        let mut best = max_m as Real;
        let mut hit = false;
        let mut test = |s: &StaticShape| {
            let Some(toi_box) = s.aabb.cast_local_ray(&ray, best, true) else {
                return;
            };
            let toi = match s.fast {
                FastCast::Aabb => Some(toi_box),
                FastCast::ZCylinder(c, r, hh) => cast_z_cylinder(&ray, c, r, hh, best),
                FastCast::General => s.shape.cast_ray(&s.pose, &ray, best, true),
            };
            if let Some(toi) = toi
                && toi <= best
            {
                best = toi;
                hit = true;
            }
        };
        let end = origin + dir * max_m as Real;
        let cells = self.bins.as_ref().and_then(|b| {
            let (x0, x1) = b.span(origin.x, end.x, 0);
            let (y0, y1) = b.span(origin.y, end.y, 1);
            ((x1 - x0 + 1) * (y1 - y0 + 1) <= RAY_MAX_CELLS).then_some((b, x0, x1, y0, y1))
        });
        match cells {
            // A shape in several cells is tested once a cell: the nearest hit wins either way.
            Some((b, x0, x1, y0, y1)) => {
                for &i in &b.always {
                    test(&self.shapes[i as usize]);
                }
                for y in y0..=y1 {
                    for cell in &b.cells[y * b.nx + x0..=y * b.nx + x1] {
                        for &i in cell {
                            test(&self.shapes[i as usize]);
                        }
                    }
                }
            }
            None => self.shapes.iter().for_each(test),
        }
        hit.then_some(best as f64)
    }

    /// Whether any static shape's bounding box meets the box `mins`–`maxs` (a cheap test of
    /// whether rays there can hit anything).
    pub(crate) fn any_near(&self, mins: Vector, maxs: Vector) -> bool {
        let q = Aabb::new(mins, maxs);
        let meets = |s: &StaticShape| s.aabb.intersects(&q);
        match &self.bins {
            Some(b) => {
                let (x0, x1) = b.span(mins.x, maxs.x, 0);
                let (y0, y1) = b.span(mins.y, maxs.y, 1);
                b.always.iter().any(|&i| meets(&self.shapes[i as usize]))
                    || (y0..=y1).any(|y| {
                        b.cells[y * b.nx + x0..=y * b.nx + x1]
                            .iter()
                            .any(|c| c.iter().any(|&i| meets(&self.shapes[i as usize])))
                    })
            }
            None => self.shapes.iter().any(meets),
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::world::{StaticBoxSpec, WorldSpec};
    use rand::{Rng, SeedableRng};

    #[test]
    fn upright_cylinders_cast_in_closed_form_exactly() {
        // The oracle: march along the ray to the first point inside the cylinder (0.25 mm
        // steps), then bisect to 1e-7 m. parry 0.31's cast of a cylinder (GJK) differs from it by
        // up to 2.4 cm here, stopping short of the shape near its rim: the closed form is also
        // the more exact one.
        let (c, r, hh) = ([0.3, -0.2, 0.5], 0.2, 0.015);
        let inside = |p: Vector| {
            (p.x - c[0]).powi(2) + (p.y - c[1]).powi(2) <= r * r && (p.z - c[2]).abs() <= hh
        };
        let cyl = SharedShape::cylinder(hh, r);
        let rot =
            rapier3d::na::UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_2, 0.0, 0.0);
        let (axis, angle) = rot.axis_angle().expect("a rotation");
        let pose = Pose::new(
            Vector::new(c[0], c[1], c[2]),
            Vector::new(
                (axis.x * angle) as Real,
                (axis.y * angle) as Real,
                (axis.z * angle) as Real,
            ),
        );
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let (mut hits, mut sides) = (0, 0);
        let mut worst_parry: Real = 0.0;
        for _ in 0..4_000 {
            let origin = Vector::new(
                rng.random_range(-0.1..0.7),
                rng.random_range(-0.6..0.2),
                rng.random_range(0.45..0.9),
            );
            let dir = Vector::new(
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
                rng.random_range(-1.0..-0.2),
            )
            .normalize();
            let ray = Ray::new(origin, dir);
            let fast = cast_z_cylinder(&ray, c, r, hh, 1.0);
            let step = 2.5e-4;
            let first = (0..4000)
                .map(|k| k as Real * step)
                .find(|t| inside(origin + dir * *t));
            match (first, fast) {
                (Some(t1), Some(t)) => {
                    let (mut lo, mut hi) = ((t1 - step).max(0.0), t1);
                    if t1 == 0.0 {
                        lo = 0.0;
                    }
                    while hi - lo > 1e-7 {
                        let mid = 0.5 * (lo + hi);
                        if inside(origin + dir * mid) {
                            hi = mid;
                        } else {
                            lo = mid;
                        }
                    }
                    assert!(
                        (t - hi).abs() < 2e-6,
                        "{origin:?} {dir:?}: {t} against {hi}"
                    );
                    if let Some(parry) = cyl.cast_ray(&pose, &ray, 1.0, true) {
                        worst_parry = worst_parry.max((parry - t).abs());
                    }
                    hits += 1;
                    let p = origin + dir * t;
                    sides += usize::from((p.z - c[2]).abs() < hh - 1e-4);
                }
                (None, None) => {}
                // A graze the march stepped over: the hit must lie on the surface.
                (None, Some(t)) => {
                    let p = origin + dir * t;
                    let rr = ((p.x - c[0]).powi(2) + (p.y - c[1]).powi(2)).sqrt();
                    assert!(rr <= r + 1e-5 && (p.z - c[2]).abs() <= hh + 1e-5);
                }
                (Some(t1), None) => panic!("{origin:?} {dir:?}: missed a hit at {t1}"),
            }
        }
        assert!(hits > 200 && sides > 5, "{hits} hits, {sides} on the side");
        eprintln!("largest difference from parry's cast: {worst_parry:.2e} m");
    }

    #[test]
    fn binned_rays_hit_what_a_scan_of_every_shape_hits() {
        // 7 × 7 slabs of three sizes, some yawed, on a ground: binned (49 + 1 shapes).
        let mut spec = WorldSpec::new(1.0);
        spec.ground.half_extent_m = 30.0;
        for i in 0..49 {
            let (x, y) = ((i % 7) as f64 * 3.0 - 9.0, (i / 7) as f64 * 3.0 - 9.0);
            spec.static_boxes.push(StaticBoxSpec {
                name: format!("slab{i}"),
                center_m: [x, y, 0.05 * (1 + i % 3) as f64],
                size_m: [0.4 + 0.3 * (i % 3) as f64, 0.7, 0.1 * (1 + i % 3) as f64],
                yaw_rad: if i % 4 == 0 { 0.4 } else { 0.0 },
            });
        }
        let mut colliders = ColliderSet::new();
        let scene = Scene::build(&spec, None, &mut colliders);
        assert!(scene.bins.is_some());
        let scan = Scene {
            bins: None,
            ..scene.clone()
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
        let mut hits = 0;
        for _ in 0..20_000 {
            let origin = Vector::new(
                rng.random_range(-12.0..12.0),
                rng.random_range(-12.0..12.0),
                rng.random_range(0.05..2.0),
            );
            // Mostly down, tilted up to ~35°, a few nearly horizontal.
            let dir = Vector::new(
                rng.random_range(-0.7..0.7),
                rng.random_range(-0.7..0.7),
                -rng.random_range(0.05..1.0),
            )
            .normalize();
            let max = rng.random_range(0.5..3.0);
            let (a, b) = (
                scene.cast_ray_m(origin, dir, max),
                scan.cast_ray_m(origin, dir, max),
            );
            assert_eq!(a, b, "ray from {origin:?} along {dir:?}");
            hits += usize::from(a.is_some());
        }
        assert!(hits > 5_000, "{hits} hits");
    }
}
