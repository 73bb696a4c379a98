//! Spatial queries over a scene's triangles: ray casts and closest
//! triangles through a BVH.
//!
//! The BVH is parry3d's (`parry3d::shape::TriMesh`); homeseek only keeps the
//! per-triangle instance ids beside it and speaks nalgebra at its surface.

use crate::instance::InstanceId;
use alloc::vec::Vec;

use crate::convert::{point_to_parry, vector_to_parry};
use crate::error::GeometryError;
use crate::math::{Point3, Vector3, is_finite_point, is_finite_vector};
use crate::mesh::TriMesh;

/// The closest surface a ray meets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayHit {
    /// Distance from the origin along the (normalised) direction, metres.
    pub distance: f32,
    /// The hit point.
    pub point: Point3,
    /// The triangle's front-face unit normal (zero for a degenerate triangle).
    pub normal: Vector3,
    /// True when the ray met the triangle's front side.
    pub front_facing: bool,
    /// Index of the triangle in the mesh.
    pub triangle: usize,
    /// The triangle's semantic instance id.
    pub instance_id: InstanceId,
}

/// A BVH over a mesh's triangles for closest-hit ray casts.
///
/// ```
/// use homeseek_geometry::{procgen::{generate_home, HomeParams}, RayCaster, Point3, Vector3};
/// let scene = generate_home(&HomeParams::default(), 7).unwrap();
/// let caster = RayCaster::new(&scene.mesh);
/// let room = scene.rooms[0].aabb.center();
/// // Straight down from the middle of a room we meet a floor (or something on it).
/// let hit = caster.cast(&room, &Vector3::new(0.0, -1.0, 0.0), 10.0).unwrap().unwrap();
/// assert!(hit.point.y >= -1e-4 && hit.distance > 0.0);
/// ```
pub struct RayCaster {
    bvh: Option<parry3d::shape::TriMesh>,
    normals: Vec<Vector3>,
    instances: Vec<InstanceId>,
}

impl RayCaster {
    /// Builds the BVH. An empty mesh gives a caster that never hits.
    pub fn new(mesh: &TriMesh) -> Self {
        let vertices = mesh.positions.iter().map(point_to_parry).collect();
        let bvh = parry3d::shape::TriMesh::new(vertices, mesh.triangles.clone()).ok();
        let normals = (0..mesh.num_triangles())
            .map(|i| mesh.face_normal(i).unwrap_or_else(Vector3::zeros))
            .collect();
        RayCaster {
            bvh,
            normals,
            instances: mesh.triangle_instances.clone(),
        }
    }

    /// The closest hit within `max_distance` of `origin` along `direction`
    /// (any non-zero length; it is normalised). Both sides of triangles are hit;
    /// a ray starting on a surface may report it at distance 0.
    pub fn cast(
        &self,
        origin: &Point3,
        direction: &Vector3,
        max_distance: f32,
    ) -> Result<Option<RayHit>, GeometryError> {
        if !is_finite_point(origin) {
            return Err(GeometryError::NotFinite { what: "ray origin" });
        }
        let len = direction.norm();
        if !is_finite_vector(direction) || len <= 0.0 || !len.is_finite() {
            return Err(GeometryError::NotFinite {
                what: "ray direction (or it is zero)",
            });
        }
        if max_distance.is_nan() {
            return Err(GeometryError::NotFinite {
                what: "ray max distance",
            });
        }
        let Some(bvh) = &self.bvh else {
            return Ok(None);
        };
        let dir = direction / len;
        let ray = parry3d::query::Ray::new(point_to_parry(origin), vector_to_parry(&dir));
        use parry3d::query::RayCast;
        let hit = bvh.cast_local_ray_and_get_normal(&ray, max_distance, false);
        Ok(hit.map(|h| {
            let t = h.subshape as usize;
            let normal = self.normals[t];
            RayHit {
                distance: h.time_of_impact,
                point: origin + dir * h.time_of_impact,
                normal,
                front_facing: normal.dot(&dir) < 0.0,
                triangle: t,
                instance_id: self.instances[t],
            }
        }))
    }

    /// The triangle closest to `point` within `max_distance`, and its
    /// distance (both sides of triangles count). Used to carry one mesh's
    /// per-face labels onto another mesh of the same surfaces.
    ///
    /// ```
    /// use homeseek_geometry::{InstanceId, Point3, RayCaster, TriMesh};
    /// let mut m = TriMesh::new();
    /// m.push_cuboid([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], [9; 4], InstanceId(4));
    /// let caster = RayCaster::new(&m);
    /// let (t, d) = caster.closest_triangle(&Point3::new(0.5, 3.0, 0.5), 10.0).unwrap().unwrap();
    /// assert!((d - 2.0).abs() < 1e-5 && m.face_normal(t).unwrap().y > 0.9);
    /// ```
    pub fn closest_triangle(
        &self,
        point: &Point3,
        max_distance: f32,
    ) -> Result<Option<(usize, f32)>, GeometryError> {
        if !is_finite_point(point) {
            return Err(GeometryError::NotFinite {
                what: "query point",
            });
        }
        let Some(bvh) = &self.bvh else {
            return Ok(None);
        };
        use parry3d::query::PointQueryWithLocation;
        let p = point_to_parry(point);
        Ok(bvh
            .project_local_point_and_get_location_with_max_dist(p, false, max_distance)
            .map(|(proj, (t, _))| (t as usize, (proj.point - p).length())))
    }
}
