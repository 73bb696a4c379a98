//! Point queries: projection onto the navmesh, navigability, islands,
//! random points and distance to walls.

use crate::plane::{closest_on_segment, cross, xz};
use alloc::vec::Vec;

use homeseek_geometry::{Point3, Vector2, math::is_finite_point};
use rand_core::Rng;

use crate::error::NavError;
use crate::plane::EPS;
use crate::polymesh::PolyMesh;

/// A point on the navmesh and the polygon it lies in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NavPoint {
    /// The point, on the walkable surface.
    pub point: Point3,
    /// Index of its polygon.
    pub polygon: u32,
}

/// Half-extents of the box searched around a point when projecting it
/// (Detour's `findNearestPoly` extents in Habitat: 2 m, 4 m, 2 m).
pub const PROJECTION_EXTENTS: [f32; 3] = [2.0, 4.0, 2.0];

impl PolyMesh {
    fn check(p: &Point3) -> Result<(), NavError> {
        if is_finite_point(p) {
            Ok(())
        } else {
            Err(NavError::NotFinite { what: "point" })
        }
    }

    /// True when `(x, z)` lies inside polygon `poly` on the floor plane.
    pub(crate) fn contains_xz(&self, poly: u32, p: Vector2) -> bool {
        let vs = &self.polygons[poly as usize].vertices;
        let (mut pos, mut neg) = (false, false);
        for i in 0..vs.len() {
            let a = xz(&self.vertices[vs[i] as usize]);
            let b = xz(&self.vertices[vs[(i + 1) % vs.len()] as usize]);
            let c = cross(b - a, p - a);
            pos |= c > 1e-7;
            neg |= c < -1e-7;
        }
        !(pos && neg)
    }

    /// The closest point of polygon `poly` to `p` on the floor plane.
    pub(crate) fn closest_xz(&self, poly: u32, p: Vector2) -> Vector2 {
        if self.contains_xz(poly, p) {
            return p;
        }
        let vs = &self.polygons[poly as usize].vertices;
        (0..vs.len())
            .map(|i| {
                closest_on_segment(
                    p,
                    xz(&self.vertices[vs[i] as usize]),
                    xz(&self.vertices[vs[(i + 1) % vs.len()] as usize]),
                )
            })
            .min_by(|a, b| (a - p).norm_squared().total_cmp(&(b - p).norm_squared()))
            .unwrap_or(p)
    }

    /// The surface height of polygon `poly` at `(x, z)`, from its detail
    /// triangles (the nearest one when `(x, z)` falls between them).
    pub fn height_at(&self, poly: u32, x: f32, z: f32) -> f32 {
        let p = Vector2::new(x, z);
        let r = &self.polygons[poly as usize].detail;
        let mut best = (f32::INFINITY, self.polygons[poly as usize].aabb.min.y);
        for t in &self.detail[r.start as usize..r.end as usize] {
            let (a, b, c) = (xz(&t[0]), xz(&t[1]), xz(&t[2]));
            let det = cross(b - a, c - a);
            if det.abs() < 1e-12 {
                continue;
            }
            let u = cross(p - a, c - a) / det;
            let v = cross(b - a, p - a) / det;
            let w = 1.0 - u - v;
            // Distance outside the triangle in barycentric terms: 0 inside.
            let out = (-u).max(0.0) + (-v).max(0.0) + (-w).max(0.0);
            if out < best.0 {
                let (u, v, w) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0), w.clamp(0.0, 1.0));
                let s = u + v + w;
                best = (out, (t[0].y * w + t[1].y * u + t[2].y * v) / s);
                if out == 0.0 {
                    break;
                }
            }
        }
        best.1
    }

    /// Projects `p` onto the navmesh as Habitat does (Detour's
    /// `findNearestPoly` in a 2 x 4 x 2 m box): polygons under `p` are
    /// scored by `max(0, |dy| - max_climb)`, others by 3-D distance to their
    /// closest point. `None` when nothing walkable is in the box.
    pub fn project(&self, p: &Point3) -> Result<Option<NavPoint>, NavError> {
        Self::check(p)?;
        let [ex, ey, ez] = PROJECTION_EXTENTS;
        let (xs, zs) = self.index.span(p.x - ex, p.x + ex, p.z - ez, p.z + ez);
        let climb = self.settings.walkable_climb_cells() as f32 * self.settings.cell_height;
        // A polygon right under `p` within the climb scores 0, the least
        // possible: look for one in `p`'s own bin before scanning the box.
        let (bx, bz) = self.index.span(p.x, p.x, p.z, p.z);
        for &poly in &self.index.bins[bz.start * self.index.nx + bx.start] {
            if self.contains_xz(poly, xz(p)) {
                let y = self.height_at(poly, p.x, p.z);
                if (p.y - y).abs() <= climb {
                    return Ok(Some(NavPoint {
                        point: Point3::new(p.x, y, p.z),
                        polygon: poly,
                    }));
                }
            }
        }
        let mut best: Option<(f32, NavPoint)> = None;
        let mut seen = Vec::new();
        for iz in zs {
            for ix in xs.clone() {
                for &poly in &self.index.bins[iz * self.index.nx + ix] {
                    if seen.contains(&poly) {
                        continue;
                    }
                    seen.push(poly);
                    let b = &self.polygons[poly as usize].aabb;
                    if b.min.x > p.x + ex
                        || b.max.x < p.x - ex
                        || b.min.z > p.z + ez
                        || b.max.z < p.z - ez
                        || b.min.y > p.y + ey
                        || b.max.y < p.y - ey
                    {
                        continue;
                    }
                    let q = self.closest_xz(poly, xz(p));
                    let y = self.height_at(poly, q.x, q.y);
                    let point = Point3::new(q.x, y, q.y);
                    let inside = (q - xz(p)).norm_squared() == 0.0;
                    let d = if inside {
                        ((p.y - y).abs() - climb).max(0.0)
                    } else {
                        (point - p).norm()
                    };
                    if best.as_ref().is_none_or(|(bd, _)| d < *bd) {
                        best = Some((
                            d,
                            NavPoint {
                                point,
                                polygon: poly,
                            },
                        ));
                    }
                }
            }
        }
        Ok(best.map(|b| b.1))
    }

    /// The projected point (Habitat's `snap_point`), `None` when `p` cannot be
    /// projected.
    pub fn snap_point(&self, p: &Point3) -> Result<Option<Point3>, NavError> {
        Ok(self.project(p)?.map(|n| n.point))
    }

    /// Habitat's `is_navigable`: `p` projects, within `max_y_delta` vertically
    /// and 1 cm horizontally of the surface.
    pub fn is_navigable(&self, p: &Point3, max_y_delta: f32) -> Result<bool, NavError> {
        Ok(self.project(p)?.is_some_and(|n| {
            (n.point.y - p.y).abs() <= max_y_delta && (xz(&n.point) - xz(p)).norm() <= 0.01
        }))
    }

    /// The island `p` projects onto.
    pub fn island_of(&self, p: &Point3) -> Result<Option<u32>, NavError> {
        Ok(self
            .project(p)?
            .map(|n| self.polygons[n.polygon as usize].island))
    }

    /// The radius of the island `p` projects onto (0 when it does not project,
    /// as in Habitat).
    pub fn island_radius_at(&self, p: &Point3) -> Result<f32, NavError> {
        Ok(self
            .island_of(p)?
            .map_or(0.0, |i| self.islands[i as usize].radius))
    }

    /// A point drawn uniformly by area from the navmesh, or from one island.
    pub fn random_navigable_point<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        island: Option<u32>,
    ) -> Result<NavPoint, NavError> {
        if let Some(i) = island {
            self.island(i)?;
        }
        let total: f32 = self
            .polygons
            .iter()
            .filter(|p| island.is_none_or(|i| p.island == i))
            .map(|p| p.area)
            .sum();
        let unit = |rng: &mut R| (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0);
        let mut target = unit(rng) * total;
        let mut chosen = None;
        'outer: for (pi, p) in self.polygons.iter().enumerate() {
            if island.is_some_and(|i| p.island != i) {
                continue;
            }
            for t in &self.detail[p.detail.start as usize..p.detail.end as usize] {
                let a = 0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm();
                chosen = Some((pi as u32, *t));
                if target < a {
                    break 'outer;
                }
                target -= a;
            }
        }
        let (poly, t) = chosen.ok_or(NavError::NoSuchIsland {
            island: island.unwrap_or(0),
            count: self.islands.len(),
        })?;
        let (mut u, mut v) = (unit(rng), unit(rng));
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let point = t[0] + (t[1] - t[0]) * u + (t[2] - t[0]) * v;
        Ok(NavPoint {
            point,
            polygon: poly,
        })
    }

    /// A random navigable point within `radius` (on the floor plane) of
    /// `center`, on `center`'s island unless `island` says otherwise, by
    /// rejection sampling (`max_tries` draws). `None` when none was found.
    pub fn random_point_near<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        center: &Point3,
        radius: f32,
        max_tries: usize,
        island: Option<u32>,
    ) -> Result<Option<NavPoint>, NavError> {
        Self::check(center)?;
        let island = match island {
            Some(i) => Some(i),
            None => self.island_of(center)?,
        };
        for _ in 0..max_tries {
            let p = self.random_navigable_point(rng, island)?;
            if (xz(&p.point) - xz(center)).norm() < radius {
                return Ok(Some(p));
            }
        }
        Ok(None)
    }

    /// Distance on the floor plane from `p`'s projection to the nearest wall
    /// (a polygon edge with no neighbour), capped at `max_radius`; infinite
    /// when `p` does not project (as Habitat's `distance_to_closest_obstacle`).
    ///
    /// Walls are searched as Detour's `findDistanceToWall` does, outward from
    /// the point's polygon through neighbours nearer than the best wall so
    /// far: on one storey that is the nearest wall in the disc (the segment to
    /// it crosses only nearer edges), and a storey above or below, however
    /// close on the floor plane, is never mistaken for an obstacle.
    pub fn distance_to_closest_obstacle(
        &self,
        p: &Point3,
        max_radius: f32,
    ) -> Result<f32, NavError> {
        let Some(n) = self.project(p)? else {
            return Ok(f32::INFINITY);
        };
        let q = xz(&n.point);
        let mut best = max_radius;
        let mut seen: Vec<u32> = alloc::vec![n.polygon];
        let mut stack: Vec<u32> = alloc::vec![n.polygon];
        while let Some(poly) = stack.pop() {
            let pg = &self.polygons[poly as usize];
            let k = pg.vertices.len();
            for (i, nb) in pg.neighbours.iter().enumerate() {
                let a = xz(&self.vertices[pg.vertices[i] as usize]);
                let b = xz(&self.vertices[pg.vertices[(i + 1) % k] as usize]);
                let d = (closest_on_segment(q, a, b) - q).norm();
                match nb {
                    None => best = best.min(d),
                    Some(nb) if d < best && !seen.contains(nb) => {
                        seen.push(*nb);
                        stack.push(*nb);
                    }
                    Some(_) => {}
                }
            }
        }
        Ok(best)
    }

    /// True when the floor-plane point lies in a polygon of the island.
    pub(crate) fn inside_island(&self, p: Vector2, island: u32) -> bool {
        let (xs, zs) = self.index.span(p.x, p.x, p.y, p.y);
        for iz in zs {
            for ix in xs.clone() {
                for &poly in &self.index.bins[iz * self.index.nx + ix] {
                    if self.polygons[poly as usize].island == island
                        && self.contains_xz_tol(poly, p)
                    {
                        return true;
                    }
                }
            }
        }
        false
    }

    /// Point-in-convex-polygon with `EPS` tolerance outward.
    pub(crate) fn contains_xz_tol(&self, poly: u32, p: Vector2) -> bool {
        let vs = &self.polygons[poly as usize].vertices;
        let (mut pos, mut neg) = (false, false);
        for i in 0..vs.len() {
            let a = xz(&self.vertices[vs[i] as usize]);
            let b = xz(&self.vertices[vs[(i + 1) % vs.len()] as usize]);
            let len = (b - a).norm().max(1e-12);
            let d = cross(b - a, p - a) / len;
            pos |= d > EPS;
            neg |= d < -EPS;
        }
        !(pos && neg)
    }

    /// The surface point over floor-plane point `p`, the navmesh's height
    /// near `near_y` (or `p` at `near_y` where nothing projects).
    pub(crate) fn surface_point(&self, p: Vector2, near_y: f32) -> Point3 {
        let probe = Point3::new(p.x, near_y, p.y);
        match self.project(&probe) {
            Ok(Some(n)) => Point3::new(p.x, n.point.y, p.y),
            _ => probe,
        }
    }
}
