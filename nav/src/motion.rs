//! Agent motion on the navmesh: Habitat's `try_step` in both modes and its
//! collision rule.

use crate::plane::{closest_on_segment, cross, xz};
use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{Point3, Vector2};

use crate::error::NavError;
use crate::polymesh::PolyMesh;

/// Habitat's collision rule for a filtered move: the agent collided when it
/// moved less than asked, `|moved|² + 1e-5 < |requested|²` (squared lengths;
/// a move up a slope may come out longer, hence "less than").
///
/// ```
/// use homeseek_geometry::Point3;
/// use homeseek_nav::motion::collided;
/// let s = Point3::new(0.0, 0.0, 0.0);
/// assert!(collided(&s, &Point3::new(0.0, 0.0, -0.25), &Point3::new(0.0, 0.0, -0.1)));
/// assert!(!collided(&s, &Point3::new(0.0, 0.0, -0.25), &Point3::new(0.0, 0.0, -0.25)));
/// ```
pub fn collided(start: &Point3, requested: &Point3, result: &Point3) -> bool {
    (result - start).norm_squared() + 1e-5 < (requested - start).norm_squared()
}

impl PolyMesh {
    /// Moves from `start` toward `end` along the navmesh, as Habitat's
    /// `try_step` (`sliding = true`) and `try_step_no_sliding` (`false`, the
    /// ObjectNav setting, as in the challenge-era Recast fork):
    ///
    /// 1. Project both points; if either fails or they are on different
    ///    islands, stay at `start`.
    /// 2. Visit the polygons reachable from the start's polygon through edges
    ///    that come within the circle around the move's midpoint of radius
    ///    `|end − start| / 2 + 0.001` (Detour's `moveAlongSurface`).
    /// 3. If `end` lies in a visited polygon, go there. Otherwise, sliding:
    ///    the point of a visited wall nearest to `end`; no sliding: where the
    ///    segment start → end meets a visited wall, the meeting nearest to
    ///    `end`, or the start if it meets none.
    /// 4. Take the height from the navmesh surface; if the result projects to
    ///    another island, nudge it 0.1 mm toward its polygon's centre.
    pub fn try_step(
        &self,
        start: &Point3,
        end: &Point3,
        sliding: bool,
    ) -> Result<Point3, NavError> {
        let (Some(s), Some(e)) = (self.project(start)?, self.project(end)?) else {
            return Ok(*start);
        };
        let island = self.polygons[s.polygon as usize].island;
        if self.polygons[e.polygon as usize].island != island {
            return Ok(*start);
        }
        let (a, target) = (xz(&s.point), xz(end));
        let center = (a + target) * 0.5;
        let radius = (target - a).norm() * 0.5 + 0.001;
        let mut visited: Vec<u32> = vec![s.polygon];
        let mut k = 0;
        while k < visited.len() && visited.len() < 256 {
            let p = &self.polygons[visited[k] as usize];
            k += 1;
            let n = p.vertices.len();
            for i in 0..n {
                let Some(nb) = p.neighbours[i] else { continue };
                if visited.contains(&nb) {
                    continue;
                }
                let (u, v) = (
                    xz(&self.vertices[p.vertices[i] as usize]),
                    xz(&self.vertices[p.vertices[(i + 1) % n] as usize]),
                );
                if (closest_on_segment(center, u, v) - center).norm() <= radius {
                    visited.push(nb);
                }
            }
        }
        let inside = visited
            .iter()
            .copied()
            .find(|&p| self.contains_xz(p, target));
        let (point, poly) = match inside {
            Some(p) => (target, p),
            None => {
                let mut best: Option<(f32, Vector2, u32)> = None;
                for &pi in &visited {
                    let p = &self.polygons[pi as usize];
                    let n = p.vertices.len();
                    for i in 0..n {
                        if p.neighbours[i].is_some() {
                            continue;
                        }
                        let (u, v) = (
                            xz(&self.vertices[p.vertices[i] as usize]),
                            xz(&self.vertices[p.vertices[(i + 1) % n] as usize]),
                        );
                        let hit = if sliding {
                            Some(closest_on_segment(target, u, v))
                        } else {
                            // Segment a → target against wall u → v.
                            let (r, sdir) = (target - a, v - u);
                            let den = cross(r, sdir);
                            if den.abs() < 1e-12 {
                                None
                            } else {
                                let t = cross(u - a, sdir) / den;
                                let w = cross(u - a, r) / den;
                                ((0.0..=1.0).contains(&t) && (0.0..=1.0).contains(&w))
                                    .then(|| a + r * t)
                            }
                        };
                        if let Some(h) = hit {
                            let d = (h - target).norm();
                            if best.is_none_or(|b| d < b.0) {
                                best = Some((d, h, pi));
                            }
                        }
                    }
                }
                match best {
                    Some((_, h, pi)) => (h, pi),
                    None => (a, s.polygon),
                }
            }
        };
        let mut out = Point3::new(point.x, self.height_at(poly, point.x, point.y), point.y);
        if self.island_of(&out)? != Some(island) {
            let vs = &self.polygons[poly as usize].vertices;
            let c = vs
                .iter()
                .map(|&v| xz(&self.vertices[v as usize]))
                .sum::<Vector2>()
                / vs.len() as f32;
            let d = c - point;
            if d.norm() > 0.0 {
                let q = point + d / d.norm() * 1e-4;
                out = Point3::new(q.x, self.height_at(poly, q.x, q.y), q.y);
            }
        }
        Ok(out)
    }
}
