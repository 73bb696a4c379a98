//! What the scan datasets' readers share: carrying one mesh's per-face
//! labels onto another mesh of the same surfaces, and grouping a mesh's
//! triangles so each object's are one contiguous range.

use std::collections::BTreeSet;
use std::vec::Vec;

use crate::instance::InstanceId;
use crate::math::Point3;
use crate::mesh::TriMesh;
use crate::query::RayCaster;

/// How far (metres) a textured triangle's centroid may lie from the nearest
/// semantic triangle and still take its label: the two meshes of a scan are
/// the same surfaces, triangulated differently.
pub(crate) const LABEL_DISTANCE: f32 = 0.25;

/// `mesh` with each triangle labelled as the `semantic` triangle nearest
/// its centroid (none beyond [`LABEL_DISTANCE`]).
pub(crate) fn transfer_labels(semantic: &TriMesh, mut mesh: TriMesh) -> TriMesh {
    let caster = RayCaster::new(semantic);
    for t in 0..mesh.num_triangles() {
        let [a, b, c] = mesh.triangle(t);
        let centroid = Point3::from((a.coords + b.coords + c.coords) / 3.0);
        mesh.triangle_instances[t] = caster
            .closest_triangle(&centroid, LABEL_DISTANCE)
            .ok()
            .flatten()
            .map_or(InstanceId::NONE, |(s, _)| semantic.triangle_instances[s]);
    }
    mesh
}

/// The mesh with its triangles in instance-id order (stable), ids not in
/// `known` turned to [`InstanceId::NONE`]: each object's triangles are then
/// one range, found by binary search.
pub(crate) fn group_by_instance(mesh: &TriMesh, known: &BTreeSet<u32>) -> TriMesh {
    let id_of = |t: usize| {
        let id = mesh.triangle_instances[t];
        if known.contains(&id.get()) {
            id
        } else {
            InstanceId::NONE
        }
    };
    let mut order: Vec<usize> = (0..mesh.num_triangles()).collect();
    order.sort_by_key(|&t| id_of(t));
    let mut out = mesh.subset(order.iter().copied());
    for (k, &t) in order.iter().enumerate() {
        out.triangle_instances[k] = id_of(t);
    }
    out
}

/// The range of `mesh`'s triangles (grouped by [`group_by_instance`]) that
/// carry `id`.
pub(crate) fn range_of(mesh: &TriMesh, id: InstanceId) -> core::ops::Range<usize> {
    let start = mesh.triangle_instances.partition_point(|x| *x < id);
    let end = mesh.triangle_instances.partition_point(|x| *x <= id);
    start..end
}

/// One level spanning the mesh's heights, for scans whose files name none
/// (2.5 m from the floor for an empty mesh).
pub(crate) fn whole_level(mesh: &TriMesh) -> crate::scene::Level {
    let b = mesh.aabb();
    let (lo, hi) = if b.min.y.is_finite() {
        (b.min.y, b.max.y)
    } else {
        (0.0, 2.5)
    };
    crate::scene::Level {
        index: 0,
        floor_y: lo,
        ceiling_y: hi.max(lo + 0.1),
    }
}
