//! Dynamic objects as the world takes them in ([`ObjectSpec`]: a convex
//! point set, a pose, a mass) and gives them back ([`ObjectState`]), and
//! the collider shapes made from a point set.

use homeseek_geometry::convert::point_to_parry;
use homeseek_geometry::math::{Point3, Pose, Vector3};
use homeseek_geometry::{Aabb, InstanceId, ObjectCategory, Scene};
use rapier3d::math::Vector as RVector;
use rapier3d::prelude::SharedShape;

use crate::error::PhysicsError;

/// How far the overlap probe's hull is pulled in (metres).
const PROBE_SHRINK: f32 = 0.003;

/// How a dynamic object is described before it enters the world.
#[derive(Clone, Debug, PartialEq)]
pub struct ObjectSpec {
    /// Its instance id (the semantic sensor's value); unique in the world, not 0.
    pub instance_id: InstanceId,
    /// Its category.
    pub category: ObjectCategory,
    /// Points of its shape in its own frame; the collider is their convex hull.
    pub points: Vec<Point3>,
    /// Where its frame starts in the world.
    pub pose: Pose,
    /// Mass in kg, or `None` for [`PhysicsSettings::density`](crate::PhysicsSettings::density) times the hull's volume.
    pub mass: Option<f32>,
    /// Other objects go on it, so the magic pointer does not pick it up.
    pub receptacle: bool,
}

impl ObjectSpec {
    /// A box of the given half extents.
    ///
    /// ```
    /// use homeseek_geometry::math::{Pose, Vector3};
    /// use homeseek_geometry::{InstanceId, ObjectCategory};
    /// use homeseek_physics::ObjectSpec;
    /// let spec = ObjectSpec::cuboid(InstanceId(7), ObjectCategory::Box, Vector3::new(0.1, 0.1, 0.1), Pose::identity());
    /// assert_eq!(spec.points.len(), 8);
    /// ```
    pub fn cuboid(
        instance_id: InstanceId,
        category: ObjectCategory,
        half_extents: Vector3,
        pose: Pose,
    ) -> Self {
        let h = half_extents;
        let mut points = Vec::with_capacity(8);
        for sx in [-1.0f32, 1.0] {
            for sy in [-1.0f32, 1.0] {
                for sz in [-1.0f32, 1.0] {
                    points.push(Point3::new(sx * h.x, sy * h.y, sz * h.z));
                }
            }
        }
        ObjectSpec {
            instance_id,
            category,
            points,
            pose,
            mass: None,
            receptacle: false,
        }
    }

    /// The spec of a scene object: its triangles' vertices in the frame of its
    /// oriented box (centre and yaw), which is where its frame starts.
    pub fn from_scene_object(scene: &Scene, instance_id: InstanceId) -> Result<Self, PhysicsError> {
        let object = scene
            .object(instance_id)
            .ok_or(PhysicsError::UnknownObject(instance_id))?;
        let pose = Pose::from_parts(object.obb.center.coords.into(), object.obb.rotation);
        let inverse = pose.inverse();
        let mut points = Vec::new();
        for t in object.triangles.clone() {
            for p in scene.mesh.triangle(t) {
                points.push(inverse.transform_point(&p));
            }
        }
        Ok(ObjectSpec {
            instance_id,
            category: object.category,
            points,
            pose,
            mass: None,
            receptacle: object.receptacle,
        })
    }
}

/// A dynamic object's state, for rendering and recording.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObjectState {
    /// Its instance id.
    pub instance_id: InstanceId,
    /// Its category.
    pub category: ObjectCategory,
    /// Its frame in the world (where it was held last, while held).
    pub pose: Pose,
    /// Where its frame started: `pose * spawn_pose⁻¹` maps its original
    /// scene triangles to where they are now.
    pub spawn_pose: Pose,
    /// In the magic pointer's inventory (and so out of the world).
    pub held: bool,
    /// At rest (rapier put it to sleep).
    pub sleeping: bool,
}

impl ObjectState {
    /// The rigid motion from where the object started to where it is.
    pub fn displacement(&self) -> Pose {
        self.pose * self.spawn_pose.inverse()
    }
}

/// The collider, the overlap probe and the local bounds of a point set.
pub(crate) fn hull_shapes(points: &[Point3]) -> (SharedShape, SharedShape, Aabb) {
    let aabb = Aabb::from_points(points.iter());
    let center = aabb.center();
    let ext = aabb.extents();
    let flat = ext.x.min(ext.y).min(ext.z) < 0.01;
    let hull = if flat {
        None
    } else {
        let pts: Vec<RVector> = points.iter().map(point_to_parry).collect();
        SharedShape::convex_hull(&pts)
    };
    match hull {
        Some(shape) => {
            // Pull every face of the bounds in by PROBE_SHRINK (per axis), so an
            // object resting exactly on its support does not "overlap" it.
            let half = aabb.half_extents();
            let k = |h: f32| ((h - PROBE_SHRINK) / h).max(0.5);
            let (kx, ky, kz) = (k(half.x), k(half.y), k(half.z));
            let probe_pts: Vec<RVector> = points
                .iter()
                .map(|p| {
                    let v = p - center;
                    point_to_parry(&(center + Vector3::new(v.x * kx, v.y * ky, v.z * kz)))
                })
                .collect();
            let probe = SharedShape::convex_hull(&probe_pts).unwrap_or_else(|| shape.clone());
            (shape, probe, aabb)
        }
        None => {
            // Documented fix-up: a box around the points, at least 1 cm a side.
            let half = Vector3::new(
                (ext.x * 0.5).max(0.005),
                (ext.y * 0.5).max(0.005),
                (ext.z * 0.5).max(0.005),
            );
            let box_aabb = Aabb::from_center_half_extents(center, half);
            let offset = homeseek_geometry::convert::vector_to_parry(&center.coords);
            let cuboid = SharedShape::compound(vec![(
                rapier3d::math::Pose::from_translation(offset),
                SharedShape::cuboid(half.x, half.y, half.z),
            )]);
            let probe = SharedShape::compound(vec![(
                rapier3d::math::Pose::from_translation(offset),
                SharedShape::cuboid(
                    (half.x - PROBE_SHRINK).max(0.002),
                    (half.y - PROBE_SHRINK).max(0.002),
                    (half.z - PROBE_SHRINK).max(0.002),
                ),
            )]);
            (cuboid, probe, box_aabb)
        }
    }
}
