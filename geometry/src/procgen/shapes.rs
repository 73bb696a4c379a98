//! Primitive solids (boxes, cylinders, spheres) assembled into object meshes.
//!
//! Objects are built in a local frame: the footprint is centred on the
//! origin, the floor is `y = 0` and the object's front faces `+Z`. Placement
//! rotates by quarter turns (exactly, by swapping coordinates) and translates.

use crate::instance::InstanceId;
use alloc::vec::Vec;

use crate::math::Point3;
use crate::mesh::{Rgba, TriMesh};

/// A quarter-turn yaw: `k · 90°` about +Y, applied exactly.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Quarter(pub u8);

impl Quarter {
    /// Rotates a local `(x, z)` by `k · 90°` (positive turns left).
    pub(crate) fn apply(self, x: f32, z: f32) -> (f32, f32) {
        match self.0 % 4 {
            0 => (x, z),
            1 => (z, -x),
            2 => (-x, -z),
            _ => (-z, x),
        }
    }

    /// The yaw in radians.
    pub(crate) fn yaw(self) -> f32 {
        (self.0 % 4) as f32 * core::f32::consts::FRAC_PI_2
    }

    /// Footprint extents `(along x, along z)` of a local `w × d` footprint.
    pub(crate) fn footprint(self, w: f32, d: f32) -> (f32, f32) {
        if self.0.is_multiple_of(2) {
            (w, d)
        } else {
            (d, w)
        }
    }
}

/// A mesh under construction in an object's local frame.
#[derive(Default)]
pub(crate) struct Parts {
    pub(crate) mesh: TriMesh,
}

pub(crate) fn rgb(r: u8, g: u8, b: u8) -> Rgba {
    [r, g, b, 255]
}

impl Parts {
    pub(crate) fn new() -> Self {
        Self::default()
    }

    /// An axis-aligned box `[min, max]` with outward, counter-clockwise faces.
    pub(crate) fn cuboid(&mut self, min: [f32; 3], max: [f32; 3], color: Rgba) {
        self.mesh.push_cuboid(min, max, color, InstanceId::NONE);
    }

    /// A horizontal rectangle at `min.y` seen from below (its normal is -Y).
    pub(crate) fn ceiling(&mut self, min: [f32; 3], max: [f32; 3], color: Rgba) {
        let m = &mut self.mesh;
        let y = min[1];
        let a = m.push_vertex(Point3::new(min[0], y, min[2]), color);
        let b = m.push_vertex(Point3::new(max[0], y, min[2]), color);
        let c = m.push_vertex(Point3::new(max[0], y, max[2]), color);
        let d = m.push_vertex(Point3::new(min[0], y, max[2]), color);
        m.push_triangle([a, b, c], InstanceId::NONE);
        m.push_triangle([a, c, d], InstanceId::NONE);
    }

    /// A box given by its footprint centre, size and vertical range.
    #[allow(clippy::too_many_arguments)] // plain numbers read best at the many call sites
    pub(crate) fn block(
        &mut self,
        cx: f32,
        cz: f32,
        w: f32,
        d: f32,
        y0: f32,
        y1: f32,
        color: Rgba,
    ) {
        self.cuboid(
            [cx - w * 0.5, y0, cz - d * 0.5],
            [cx + w * 0.5, y1, cz + d * 0.5],
            color,
        );
    }

    /// A vertical cylinder (prism with `segments` sides) with both caps.
    #[allow(clippy::too_many_arguments)] // as `block`
    pub(crate) fn cylinder(
        &mut self,
        cx: f32,
        cz: f32,
        r: f32,
        y0: f32,
        y1: f32,
        segments: u32,
        color: Rgba,
    ) {
        let m = &mut self.mesh;
        let base = m.num_vertices() as u32;
        for i in 0..segments {
            let a = i as f32 / segments as f32 * core::f32::consts::TAU;
            let (s, c) = (libm::sinf(a), libm::cosf(a));
            m.push_vertex(Point3::new(cx + r * c, y0, cz - r * s), color);
            m.push_vertex(Point3::new(cx + r * c, y1, cz - r * s), color);
        }
        let bc = m.push_vertex(Point3::new(cx, y0, cz), color);
        let tc = m.push_vertex(Point3::new(cx, y1, cz), color);
        for i in 0..segments {
            let j = (i + 1) % segments;
            let (b0, t0, b1, t1) = (
                base + 2 * i,
                base + 2 * i + 1,
                base + 2 * j,
                base + 2 * j + 1,
            );
            // Angle grows counter-clockwise seen from above (toward -z).
            m.push_triangle([b0, b1, t1], InstanceId::NONE);
            m.push_triangle([b0, t1, t0], InstanceId::NONE);
            m.push_triangle([tc, t0, t1], InstanceId::NONE);
            m.push_triangle([bc, b1, b0], InstanceId::NONE);
        }
    }

    /// A UV sphere.
    pub(crate) fn sphere(&mut self, c: [f32; 3], r: f32, rings: u32, segments: u32, color: Rgba) {
        let m = &mut self.mesh;
        let base = m.num_vertices() as u32;
        let top = m.push_vertex(Point3::new(c[0], c[1] + r, c[2]), color);
        for ring in 1..rings {
            let phi = ring as f32 / rings as f32 * core::f32::consts::PI;
            let (sp, cp) = (libm::sinf(phi), libm::cosf(phi));
            for i in 0..segments {
                let a = i as f32 / segments as f32 * core::f32::consts::TAU;
                let (s, co) = (libm::sinf(a), libm::cosf(a));
                m.push_vertex(
                    Point3::new(c[0] + r * sp * co, c[1] + r * cp, c[2] - r * sp * s),
                    color,
                );
            }
        }
        let bottom = m.push_vertex(Point3::new(c[0], c[1] - r, c[2]), color);
        let ring_v = |ring: u32, i: u32| base + 1 + (ring - 1) * segments + (i % segments);
        for i in 0..segments {
            m.push_triangle([top, ring_v(1, i), ring_v(1, i + 1)], InstanceId::NONE);
            m.push_triangle(
                [bottom, ring_v(rings - 1, i + 1), ring_v(rings - 1, i)],
                InstanceId::NONE,
            );
        }
        for ring in 1..rings - 1 {
            for i in 0..segments {
                let (a, b) = (ring_v(ring, i), ring_v(ring, i + 1));
                let (cc, d) = (ring_v(ring + 1, i), ring_v(ring + 1, i + 1));
                m.push_triangle([a, cc, d], InstanceId::NONE);
                m.push_triangle([a, d, b], InstanceId::NONE);
            }
        }
    }

    /// Moves the parts into world space (quarter-turn yaw, then translation),
    /// stamps `instance` on every triangle and returns the mesh.
    pub(crate) fn place(mut self, turn: Quarter, at: [f32; 3], instance: InstanceId) -> TriMesh {
        for p in &mut self.mesh.positions {
            let (x, z) = turn.apply(p.x, p.z);
            *p = Point3::new(x + at[0], p.y + at[1], z + at[2]);
        }
        self.mesh.triangle_instances.fill(instance);
        self.mesh
    }
}

/// Slightly varies a colour so that instances of a category differ.
pub(crate) fn jitter(c: Rgba, amount: i16, u: f32) -> Rgba {
    let d = ((u - 0.5) * 2.0 * amount as f32) as i16;
    let f = |v: u8| (v as i16 + d).clamp(0, 255) as u8;
    [f(c[0]), f(c[1]), f(c[2]), c[3]]
}

/// Checks (in debug builds) that a cuboid's triangles face outward.
#[cfg(test)]
pub(crate) fn outward_fraction(m: &TriMesh) -> f32 {
    let c = m.aabb().center();
    let n = (0..m.num_triangles())
        .filter(|&i| {
            let [a, b, cc] = m.triangle(i);
            let centroid = Point3::from((a.coords + b.coords + cc.coords) / 3.0);
            m.face_normal(i)
                .is_some_and(|nrm| nrm.dot(&(centroid - c)) > 0.0)
        })
        .count();
    n as f32 / m.num_triangles() as f32
}

#[allow(dead_code)]
pub(crate) type PartList = Vec<Parts>;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn primitives_face_outward() {
        let mut p = Parts::new();
        p.cuboid([0.0; 3], [1.0, 2.0, 3.0], rgb(1, 2, 3));
        assert_eq!(outward_fraction(&p.mesh), 1.0);
        let mut p = Parts::new();
        p.cylinder(0.0, 0.0, 1.0, 0.0, 1.0, 12, rgb(1, 2, 3));
        assert_eq!(outward_fraction(&p.mesh), 1.0);
        let mut p = Parts::new();
        p.sphere([0.0; 3], 1.0, 6, 10, rgb(1, 2, 3));
        assert_eq!(outward_fraction(&p.mesh), 1.0);
    }

    #[test]
    fn ceilings_face_down() {
        let mut p = Parts::new();
        p.ceiling([0.0, 2.0, 0.0], [1.0, 2.0, 1.0], rgb(1, 2, 3));
        assert!((0..2).all(|i| p.mesh.face_normal(i).unwrap().y == -1.0));
    }

    #[test]
    fn quarter_turns_match_yaw_rotation() {
        for k in 0..4u8 {
            let q = Quarter(k);
            let r = crate::math::yaw_rotation(q.yaw());
            let v = r * crate::math::Vector3::new(0.3, 0.0, 0.7);
            let (x, z) = q.apply(0.3, 0.7);
            assert!((v.x - x).abs() < 1e-6 && (v.z - z).abs() < 1e-6, "k={k}");
        }
    }
}
