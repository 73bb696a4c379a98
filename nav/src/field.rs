//! Distances to a fixed set of goals, precomputed: ObjectNav's
//! `DistanceToGoal` asks the geodesic to the nearest of hundreds of view
//! points at every step, and the greedy follower asks it a dozen times per
//! action.

use crate::plane::xz;
use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{Point3, Vector2};

use crate::error::NavError;
use crate::navmesh::NavMesh;

/// Exact geodesic distance from any point to the nearest of a fixed set of
/// goals. Building it costs one visibility test per (corner, goal) pair and a
/// pass over the corner distance table; a query is then a sort and a few
/// visibility tests.
///
/// ```
/// use homeseek_geometry::{procgen::{generate_home, HomeParams}, Point3};
/// use homeseek_nav::{NavMesh, NavMeshSettings};
/// let scene = generate_home(&HomeParams::default(), 5).unwrap();
/// let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
/// use rand_core::SeedableRng;
/// let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(1);
/// let mut on_floor = || nav.random_navigable_point(&mut rng, Some(0)).unwrap().point;
/// let goals = [on_floor(), on_floor(), on_floor()];
/// let field = nav.geodesic_field(&goals).unwrap();
/// let here = on_floor();
/// let exact = nav.find_path_to_any(&here, &goals).unwrap().unwrap().path.length;
/// assert!((field.distance(&here).unwrap() - exact).abs() < 1e-3);
/// ```
#[derive(Clone, Debug)]
pub struct GeodesicField<'a> {
    nav: &'a NavMesh,
    /// Projected goals with their island, on the floor plane.
    goals: Vec<(Vector2, Point3, u32)>,
    /// Geodesic from each corner to its island's nearest goal.
    field: Vec<f32>,
}

impl NavMesh {
    /// Precomputes distances to `goals` (each projected; those that do not
    /// project are ignored, as in Habitat).
    pub fn geodesic_field(&self, goals: &[Point3]) -> Result<GeodesicField<'_>, NavError> {
        let mut projected = Vec::new();
        for g in goals {
            if let Some(p) = self.project(g)? {
                let island = self.polygons[p.polygon as usize].island;
                projected.push((xz(&p.point), p.point, island));
            }
        }
        let vis = &self.visibility;
        let n = vis.corners.len();
        let pos = |c: usize| vis.corner_pos[c];
        // Corners that see a goal directly.
        let mut direct = vec![f32::INFINITY; n];
        for (c, d) in direct.iter_mut().enumerate() {
            for (g, g3, island) in &projected {
                let (g, island) = (*g, *island);
                if island == vis.corners[c].1 {
                    let l = (g - pos(c)).norm();
                    if l < *d
                        && self.visibility.sees_between(
                            &self.mesh,
                            &vis.corner_surface[c],
                            g3,
                            island,
                        )
                    {
                        *d = l;
                    }
                }
            }
        }
        // Then through other corners.
        let field = if vis.dist.len() == n * n {
            (0..n)
                .map(|c| {
                    (0..n)
                        .map(|j| vis.dist[c * n + j] + direct[j])
                        .fold(f32::INFINITY, f32::min)
                })
                .collect()
        } else {
            self.relax(direct)
        };
        Ok(GeodesicField {
            nav: self,
            goals: projected,
            field,
        })
    }

    /// Multi-source Dijkstra over the corner graph (for meshes too large for
    /// the all-pairs table).
    fn relax(&self, mut dist: Vec<f32>) -> Vec<f32> {
        let graph = &self.visibility.graph;
        let mut done = vec![false; dist.len()];
        loop {
            let Some(c) = (0..dist.len())
                .filter(|&c| !done[c] && dist[c].is_finite())
                .min_by(|&a, &b| dist[a].total_cmp(&dist[b]))
            else {
                return dist;
            };
            done[c] = true;
            for &(m, w) in &graph[c] {
                let nd = dist[c] + w;
                if nd < dist[m as usize] {
                    dist[m as usize] = nd;
                }
            }
        }
    }
}

impl GeodesicField<'_> {
    /// The geodesic distance from `p` (projected first) to the nearest goal on
    /// its island; infinite when `p` does not project or no goal is
    /// reachable (Habitat's convention).
    pub fn distance(&self, p: &Point3) -> Result<f32, NavError> {
        let nav = self.nav;
        let Some(s) = nav.project(p)? else {
            return Ok(f32::INFINITY);
        };
        let island = nav.polygons[s.polygon as usize].island;
        let a = xz(&s.point);
        let mut best = f32::INFINITY;
        // Through a corner: the first visible taut corner in order of
        // |a c| + field(c) is the best of them.
        let vis = &nav.visibility;
        let mut taut = Vec::new();
        nav.visibility.taut_corners(a, island, &mut taut);
        let mut corners: Vec<(f32, usize)> = taut
            .iter()
            .map(|&c| c as usize)
            .filter(|&c| self.field[c].is_finite())
            .map(|c| ((vis.corner_pos[c] - a).norm() + self.field[c], c))
            .collect();
        corners.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(d, c) in &corners {
            if nav
                .visibility
                .sees_between(&nav.mesh, &s.point, &vis.corner_surface[c], island)
            {
                best = d;
                break;
            }
        }
        // Straight to a goal: only goals nearer than that can do better; the
        // nearest visible one wins.
        let mut order: Vec<(f32, usize)> = self
            .goals
            .iter()
            .enumerate()
            .filter(|g| g.1.2 == island)
            .map(|(i, g)| ((g.0 - a).norm(), i))
            .filter(|&(d, _)| d < best)
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        for &(d, i) in &order {
            if nav
                .visibility
                .sees_between(&nav.mesh, &s.point, &self.goals[i].1, island)
            {
                best = d;
                break;
            }
        }
        Ok(best)
    }

    /// The goals as projected onto the navmesh.
    pub fn goals(&self) -> impl Iterator<Item = &Point3> {
        self.goals.iter().map(|g| &g.1)
    }
}
