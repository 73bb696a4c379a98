//! Visibility on islands with several storeys.
//!
//! Where an island's polygons overlap on the floor plane (a floor above a
//! floor, joined by stairs or a ramp), a floor-plane point no longer names
//! one place, so the floor-plane wall-crossing test (`visibility`) does not apply:
//! a wall of the storey above says nothing about a segment below it. The
//! walkable surface is still flat in the floor-plane metric (every polygon
//! maps one-to-one onto the plane and neighbours join along shared edges),
//! so shortest paths are still polylines that bend only at reflex corners;
//! only the segment test changes. Here a segment is followed through the
//! polygons it passes, from one across a shared edge to the next, as
//! Detour's raycast does: it is visible when it reaches its end on the
//! end's own storey without leaving the surface.

use alloc::vec::Vec;

use homeseek_geometry::{Point3, Vector2};

// `EPS` is the floor-plane test's tolerance, so both tests agree on
// grazing segments.
use crate::plane::{EPS, cross, xz};
use crate::polymesh::PolyMesh;

impl PolyMesh {
    /// How far apart in height two surface points at one floor-plane spot
    /// must be to lie on different storeys. Storeys are at least an agent
    /// height apart (the clearance the build demands), while one storey's
    /// polygons agree at a shared edge to within the detail mesh's error.
    pub(crate) fn storey_tolerance(&self) -> f32 {
        0.5 * self.settings.agent_height
    }

    /// The parameter interval `[lo, hi]` of `a + t·ab`, `t ∈ [0, 1]`, that
    /// lies in convex polygon `poly` on the floor plane, `EPS` outward;
    /// `lo > hi` when the segment misses it.
    fn segment_interval(&self, poly: u32, a: Vector2, ab: Vector2) -> (f32, f32) {
        let vs = &self.polygons[poly as usize].vertices;
        let k = vs.len();
        let at = |i: usize| xz(&self.vertices[vs[i % k] as usize]);
        // Winding, so that "inside" is one sign of the edge cross products.
        let mut area = 0.0;
        for i in 0..k {
            area += cross(at(i), at(i + 1));
        }
        let sign = if area < 0.0 { -1.0 } else { 1.0 };
        let (mut lo, mut hi) = (0.0f32, 1.0f32);
        for i in 0..k {
            let (p, q) = (at(i), at(i + 1));
            let e = q - p;
            let inv = 1.0 / e.norm().max(1e-12);
            // Signed distance inside the edge's line at t = 0 and its rate.
            let f0 = sign * cross(e, a - p) * inv;
            let df = sign * cross(e, ab) * inv;
            if df.abs() < 1e-12 {
                if f0 < -EPS {
                    return (1.0, 0.0);
                }
                continue;
            }
            let t = (-EPS - f0) / df;
            if df > 0.0 {
                lo = lo.max(t);
            } else {
                hi = hi.min(t);
            }
        }
        (lo, hi)
    }

    /// The polygons of `island` that hold surface point `p` (within `EPS` on
    /// the floor plane and a storey in height).
    pub(crate) fn polygons_at(&self, p: &Point3, island: u32) -> Vec<u32> {
        let q = xz(p);
        let tol_y = self.storey_tolerance();
        let (xs, zs) = self.index.span(q.x - EPS, q.x + EPS, q.y - EPS, q.y + EPS);
        let mut out: Vec<u32> = Vec::new();
        for iz in zs {
            for ix in xs.clone() {
                for &poly in &self.index.bins[iz * self.index.nx + ix] {
                    if self.polygons[poly as usize].island == island
                        && !out.contains(&poly)
                        && self.holds(poly, p, tol_y)
                    {
                        out.push(poly);
                    }
                }
            }
        }
        out
    }

    /// True when polygon `poly` holds surface point `p`.
    fn holds(&self, poly: u32, p: &Point3, tol_y: f32) -> bool {
        self.contains_xz_tol(poly, xz(p)) && (self.height_at(poly, p.x, p.z) - p.y).abs() <= tol_y
    }

    /// True when the straight segment between surface points `a` and `b`
    /// (floor-plane straight, on the surface in height) stays on `island`'s
    /// walkable surface: it can be followed from a polygon holding `a`
    /// through neighbours across shared edges to a polygon holding `b` on
    /// `b`'s storey. A segment through a pinch point (polygons that meet at
    /// a vertex only) is not followed through it, as in the floor-plane test.
    pub(crate) fn walk_sees(&self, a: &Point3, b: &Point3, island: u32) -> bool {
        let (pa, pb) = (xz(a), xz(b));
        let ab = pb - pa;
        let len = ab.norm();
        let tol_y = self.storey_tolerance();
        let starts = self.polygons_at(a, island);
        if len < EPS {
            return starts.iter().any(|&p| self.holds(p, b, tol_y));
        }
        let tol_t = EPS / len;
        // Polygons entered so far (each at most once: how far a polygon
        // carries the segment does not depend on where it was entered).
        let mut seen: Vec<u32> = Vec::new();
        // (polygon, parameter at which the segment is in it)
        let mut stack: Vec<(u32, f32)> = Vec::new();
        for &s in &starts {
            let (lo, hi) = self.segment_interval(s, pa, ab);
            if lo <= tol_t && lo <= hi {
                seen.push(s);
                stack.push((s, 0.0));
            }
        }
        while let Some((p, t_in)) = stack.pop() {
            let (_, hi) = self.segment_interval(p, pa, ab);
            if hi >= 1.0 - tol_t && self.holds(p, b, tol_y) {
                return true;
            }
            for &q in self.polygons[p as usize].neighbours.iter().flatten() {
                if seen.contains(&q) {
                    continue;
                }
                let (lo_q, hi_q) = self.segment_interval(q, pa, ab);
                let t_q = lo_q.max(t_in);
                // The segment passes from p into q: both hold it at t_q.
                if lo_q > hi_q || t_q > hi + tol_t || t_q > hi_q + tol_t {
                    continue;
                }
                seen.push(q);
                stack.push((q, t_q));
            }
        }
        false
    }
}
