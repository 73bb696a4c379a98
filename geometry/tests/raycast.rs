//! The BVH ray cast (parry3d underneath) equals brute force over random meshes.

use homeseek_geometry::InstanceId;
use homeseek_geometry::{Point3, RayCaster, TriMesh, Vector3};
use proptest::prelude::*;

/// Möller–Trumbore, both sides: the ray parameter of the hit, if any.
fn ray_triangle(o: &Point3, d: &Vector3, [a, b, c]: [Point3; 3]) -> Option<f64> {
    let (o, d) = (o.coords.cast::<f64>(), d.cast::<f64>());
    let (a, b, c) = (
        a.coords.cast::<f64>(),
        b.coords.cast::<f64>(),
        c.coords.cast::<f64>(),
    );
    let (e1, e2) = (b - a, c - a);
    let p = d.cross(&e2);
    let det = e1.dot(&p);
    if det.abs() < 1e-12 {
        return None;
    }
    let s = o - a;
    let u = s.dot(&p) / det;
    let q = s.cross(&e1);
    let v = d.dot(&q) / det;
    let t = e2.dot(&q) / det;
    (u >= 0.0 && v >= 0.0 && u + v <= 1.0 && t >= 0.0).then_some(t)
}

fn mesh() -> impl Strategy<Value = TriMesh> {
    prop::collection::vec(
        (
            prop::array::uniform3((-5.0f32..5.0, -5.0f32..5.0, -5.0f32..5.0)),
            1u32..50,
        ),
        1..60,
    )
    .prop_map(|tris| {
        let mut m = TriMesh::new();
        for (corners, id) in tris {
            let v = corners.map(|(x, y, z)| m.push_vertex(Point3::new(x, y, z), [0, 0, 0, 255]));
            m.push_triangle(v, InstanceId(id));
        }
        m
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 128, ..ProptestConfig::default() })]
    #[test]
    fn bvh_equals_brute_force(m in mesh(), rays in prop::collection::vec(((-8.0f32..8.0, -8.0f32..8.0, -8.0f32..8.0), (-1.0f32..1.0, -1.0f32..1.0, -1.0f32..1.0)), 20)) {
        let caster = RayCaster::new(&m);
        for ((ox, oy, oz), (dx, dy, dz)) in rays {
            let d = Vector3::new(dx, dy, dz);
            if d.norm() < 1e-3 { continue; }
            let d = d.normalize();
            let o = Point3::new(ox, oy, oz);
            let brute = (0..m.num_triangles())
                .filter_map(|t| ray_triangle(&o, &d, m.triangle(t)).map(|s| (s, t)))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let hit = caster.cast(&o, &d, 100.0).unwrap();
            match (hit, brute) {
                (None, None) => {}
                (Some(h), Some((t, _))) => {
                    prop_assert!((h.distance as f64 - t).abs() < 1e-3, "bvh {} brute {}", h.distance, t);
                    // The reported triangle really is hit at that distance.
                    let own = ray_triangle(&o, &d, m.triangle(h.triangle));
                    prop_assert!(own.is_some_and(|s| (s - t).abs() < 1e-3));
                    prop_assert_eq!(h.instance_id, m.triangle_instances[h.triangle]);
                    prop_assert!((h.point - (o + d * h.distance)).norm() < 1e-4);
                }
                (a, b) => {
                    // Only grazing hits (on an edge, within rounding) may disagree.
                    let t = b.map(|b| b.0).unwrap_or(a.map(|a| a.distance as f64).unwrap_or(0.0));
                    let graze = (0..m.num_triangles()).any(|tri| {
                        let [p, q, r] = m.triangle(tri);
                        let eps = Vector3::new(1e-3, 1e-3, 1e-3);
                        [(p, q), (q, r), (r, p)].iter().any(|(u, v)| {
                            let x = o + d * t as f32;
                            let e = (v - u).normalize();
                            let w = x - u;
                            (w - e * w.dot(&e)).norm() < eps.norm()
                        })
                    });
                    prop_assert!(graze, "bvh {:?} vs brute {:?}", a.map(|h| h.distance), b);
                }
            }
        }
    }
}

#[test]
fn bad_rays_are_errors_and_empty_meshes_never_hit() {
    let c = RayCaster::new(&TriMesh::new());
    assert_eq!(c.cast(&Point3::origin(), &Vector3::y(), 1.0).unwrap(), None);
    assert!(
        c.cast(&Point3::new(f32::NAN, 0.0, 0.0), &Vector3::y(), 1.0)
            .is_err()
    );
    assert!(c.cast(&Point3::origin(), &Vector3::zeros(), 1.0).is_err());
    assert!(
        c.cast(
            &Point3::origin(),
            &Vector3::new(f32::INFINITY, 0.0, 0.0),
            1.0
        )
        .is_err()
    );
}
