//! A small hand-made room for exact physics tests.
#![allow(dead_code)]

use homeseek_geometry::InstanceId;
use homeseek_geometry::math::{Point3, Pose, Vector3};
use homeseek_geometry::{
    Aabb, Level, Obb, ObjectCategory, Room, RoomCategory, Scene, SceneObject, Support, Surface,
    TriMesh,
};

/// Appends a closed, outward-facing box to `mesh` and returns its triangle range.
pub fn push_box(mesh: &mut TriMesh, aabb: &Aabb, instance: InstanceId) -> core::ops::Range<usize> {
    let start = mesh.num_triangles();
    let c = aabb.center();
    let mut v = [0u32; 8];
    for (i, slot) in v.iter_mut().enumerate() {
        let p = Point3::new(
            if i & 4 != 0 { aabb.max.x } else { aabb.min.x },
            if i & 2 != 0 { aabb.max.y } else { aabb.min.y },
            if i & 1 != 0 { aabb.max.z } else { aabb.min.z },
        );
        *slot = mesh.push_vertex(p, [200, 200, 200, 255]);
    }
    let quads = [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ];
    for q in quads {
        for t in [[q[0], q[1], q[2]], [q[0], q[2], q[3]]] {
            let mut tri = [v[t[0]], v[t[1]], v[t[2]]];
            let p = |i: u32| mesh.positions[i as usize];
            let n = (p(tri[1]) - p(tri[0])).cross(&(p(tri[2]) - p(tri[0])));
            let centroid = (p(tri[0]).coords + p(tri[1]).coords + p(tri[2]).coords) / 3.0;
            if n.dot(&(centroid - c.coords)) < 0.0 {
                tri.swap(1, 2);
            }
            mesh.push_triangle(tri, instance);
        }
    }
    start..mesh.num_triangles()
}

fn object(
    instance_id: InstanceId,
    category: ObjectCategory,
    aabb: Aabb,
    triangles: core::ops::Range<usize>,
) -> SceneObject {
    SceneObject {
        instance_id,
        category,
        aabb,
        obb: Obb::from_aabb(&aabb),
        room: Some(1),
        level: 0,
        pickable: false,
        receptacle: false,
        support: Support::Floor,
        surfaces: Vec::new(),
        triangles,
    }
}

/// Instance ids of the test room.
pub const FLOOR: InstanceId = InstanceId(1);
/// The wall at x = 5.
pub const WALL: InstanceId = InstanceId(2);
/// The table (top at 0.75 m, x 1..2.2, z −0.4..0.4).
pub const TABLE: InstanceId = InstanceId(3);
/// The mug on the floor at (−1, 0, 0).
pub const MUG: InstanceId = InstanceId(4);
/// The table's top height.
pub const TABLE_TOP: f32 = 0.75;

/// A 10 m × 10 m room: a floor slab (top at y = 0), one thick wall at x = 5,
/// a table and a mug standing on the floor.
pub fn test_room() -> Scene {
    let mut mesh = TriMesh::new();
    let floor_box = Aabb::new(Point3::new(-5.0, -0.2, -5.0), Point3::new(5.0, 0.0, 5.0));
    let floor_tris = push_box(&mut mesh, &floor_box, FLOOR);
    let wall_box = Aabb::new(Point3::new(5.0, 0.0, -5.0), Point3::new(5.3, 2.5, 5.0));
    let wall_tris = push_box(&mut mesh, &wall_box, WALL);
    let table_box = Aabb::new(
        Point3::new(1.0, 0.0, -0.4),
        Point3::new(2.2, TABLE_TOP, 0.4),
    );
    let table_tris = push_box(&mut mesh, &table_box, TABLE);
    let mug_box = Aabb::new(
        Point3::new(-1.05, 0.0, -0.05),
        Point3::new(-0.95, 0.1, 0.05),
    );
    let mug_tris = push_box(&mut mesh, &mug_box, MUG);

    let mut floor = object(FLOOR, ObjectCategory::Floor, floor_box, floor_tris);
    floor.support = Support::Unknown;
    let mut wall = object(WALL, ObjectCategory::Wall, wall_box, wall_tris);
    wall.support = Support::Unknown;
    let mut table = object(TABLE, ObjectCategory::Table, table_box, table_tris);
    table.receptacle = true;
    table.surfaces = vec![Surface {
        aabb: Aabb::new(
            Point3::new(1.0, TABLE_TOP, -0.4),
            Point3::new(2.2, TABLE_TOP, 0.4),
        ),
    }];
    let mut mug = object(MUG, ObjectCategory::Mug, mug_box, mug_tris);
    mug.pickable = true;
    Scene {
        name: "test_room".into(),
        mesh,
        levels: vec![Level {
            index: 0,
            floor_y: 0.0,
            ceiling_y: 3.0,
        }],
        rooms: vec![Room {
            id: 1,
            category: RoomCategory::Kitchen,
            level: 0,
            aabb: Aabb::new(Point3::new(-5.0, 0.0, -5.0), Point3::new(5.0, 3.0, 5.0)),
        }],
        objects: vec![floor, wall, table, mug],
        credits: Vec::new(),
    }
}

/// A camera at `eye` looking at `target`.
pub fn look_at(eye: Point3, target: Point3) -> Pose {
    let dir = (target - eye).normalize();
    // The camera looks along its −Z, so its +Z points away from the target.
    let up = if dir.y.abs() > 0.99 {
        Vector3::z()
    } else {
        Vector3::y()
    };
    let rotation = nalgebra::UnitQuaternion::face_towards(&-dir, &up);
    Pose::from_parts(eye.coords.into(), rotation)
}

/// The agent standing at `feet`, facing yaw 0 (−Z).
pub fn agent_at(feet: Point3) -> Pose {
    Pose::from_parts(feet.coords.into(), Default::default())
}
