//! Exact geodesic (shortest) paths on the navmesh.
//!
//! Habitat's geodesic is Detour's: A* over polygons scored at edge
//! midpoints, then a funnel string-pull of the chosen corridor, which can be
//! longer than the true shortest path (habitat-sim #1446). homeseek computes
//! the shortest path itself. On an island whose polygons do not overlap on
//! the floor plane (every single-storey home), the walkable area is a
//! polygonal domain, and a Euclidean shortest path in such a domain is a
//! polyline that bends only at *reflex corners* of its boundary. So:
//!
//! * at build time the reflex corners of each island are found, and the
//!   visibility graph between them (pairs joined by a segment that stays in
//!   the walkable area) is computed with an exact segment-in-domain test;
//! * a query connects the start and the goal(s) to the corners they see and
//!   runs A* (Dijkstra for several goals) over that graph.
//!
//! Lengths are measured in 3-D along the path's corners, whose heights come
//! from the navmesh surface, as Habitat measures its straight paths. The
//! path is the shortest on the floor plane; on a single storey the two agree.
//!
//! On an island with several storeys (polygons overlapping on the floor
//! plane) the same holds on the walkable surface itself, which is flat in the
//! floor-plane metric; only the segment test differs (see `walk.rs`): it
//! follows the segment through polygon adjacency instead of testing walls.

use crate::plane::xz;
use alloc::collections::BinaryHeap;
use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::Point3;

use crate::error::NavError;
use crate::navmesh::NavMesh;
use crate::visibility::Entry;

/// A goal on the start's island that no path reaches: the island labels
/// and the corner graph disagree, which only a damaged navmesh (polygons
/// that overlap, neighbours that are not adjacent) can make happen.
fn disconnected() -> NavError {
    NavError::Corrupt(
        "a goal on the start's island is unreachable: the polygons' adjacency \
         disagrees with their geometry"
            .into(),
    )
}

/// A shortest path: its corners from start to end, and its length.
#[derive(Clone, Debug, PartialEq)]
pub struct GeodesicPath {
    /// Start, the corners it bends at, end: all on the navmesh.
    pub points: Vec<Point3>,
    /// Length in metres (3-D, along `points`).
    pub length: f32,
}

/// A shortest path to the nearest of several goals.
#[derive(Clone, Debug, PartialEq)]
pub struct MultiGoalPath {
    /// The path to the nearest goal.
    pub path: GeodesicPath,
    /// Index of that goal in the list given.
    pub goal: usize,
}

impl NavMesh {
    /// The exact shortest path from `start` to `end`, both projected onto
    /// the navmesh first (as Habitat does). `Ok(None)` when either does not
    /// project or they lie on different islands (Habitat's infinite distance).
    ///
    /// ```
    /// use homeseek_geometry::{procgen::{generate_home, HomeParams}, Point3};
    /// use homeseek_nav::{NavMesh, NavMeshSettings};
    /// let scene = generate_home(&HomeParams::default(), 4).unwrap();
    /// let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    /// let (a, b) = (scene.rooms[0].aabb.center(), scene.rooms[1].aabb.center());
    /// if let Some(path) = nav.find_path(&a, &b).unwrap() {
    ///     assert!(path.length >= (path.points[0] - path.points[path.points.len() - 1]).norm() - 1e-4);
    /// }
    /// ```
    pub fn find_path(
        &self,
        start: &Point3,
        end: &Point3,
    ) -> Result<Option<GeodesicPath>, NavError> {
        Ok(self
            .find_path_to_any(start, core::slice::from_ref(end))?
            .map(|m| m.path))
    }

    /// The exact shortest path from `start` to the nearest of `goals` (each
    /// projected; goals that do not project are skipped, as in current
    /// Habitat). `Ok(None)` when no goal is reachable.
    pub fn find_path_to_any(
        &self,
        start: &Point3,
        goals: &[Point3],
    ) -> Result<Option<MultiGoalPath>, NavError> {
        let Some(s) = self.project(start)? else {
            return Ok(None);
        };
        let island = self.polygons[s.polygon as usize].island;
        let mut targets: Vec<(usize, Point3)> = Vec::new();
        for (i, g) in goals.iter().enumerate() {
            if let Some(p) = self.project(g)?
                && self.polygons[p.polygon as usize].island == island
            {
                targets.push((i, p.point));
            }
        }
        if targets.is_empty() {
            return Ok(None);
        }
        if self.visibility.dist.is_empty() && !self.visibility.corners.is_empty() {
            return self.search(s.point, &targets, island).map(Some);
        }
        // Goals in order of straight-line distance; each exact search is cut
        // off at the best length so far, so far goals cost almost nothing.
        targets.sort_by(|x, y| (x.1 - s.point).norm().total_cmp(&(y.1 - s.point).norm()));
        // (length, goal index, goal point, first and last corner)
        type Best = (f32, usize, Point3, Option<(u32, u32)>);
        let mut best: Option<Best> = None;
        for &(gi, g) in &targets {
            let cutoff = best.map_or(f32::INFINITY, |b| b.0);
            if (xz(&g) - xz(&s.point)).norm() >= cutoff {
                break;
            }
            if let Some((d, via)) = self.pair_distance(&s.point, &g, island, cutoff) {
                best = Some((d, gi, g, via));
            }
        }
        let (_, gi, g, via) = best.ok_or_else(disconnected)?;
        let mut points = vec![s.point];
        if let Some((i, j)) = via {
            let n = self.visibility.corners.len();
            let mut c = i as usize;
            loop {
                points.push(self.visibility.corner_surface[c]);
                if c == j as usize {
                    break;
                }
                c = self.visibility.next[c * n + j as usize] as usize;
            }
        }
        points.push(g);
        let length = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        Ok(Some(MultiGoalPath {
            path: GeodesicPath { points, length },
            goal: gi,
        }))
    }

    /// The exact floor-plane distance from `a` to `b` on `island` if it is
    /// below `cutoff`, with the first and last corner passed (none when `b`
    /// is in sight). Uses the all-pairs table: taut corners `i` are tried in
    /// order of the exact lower bound `|a c_i| + |c_i b|`, and for each, taut
    /// corners `j` in order of `d(i, j) + |c_j b|`; the search stops as soon
    /// as no bound can beat the best, so a query tests few segments.
    fn pair_distance(
        &self,
        a3: &Point3,
        b3: &Point3,
        island: u32,
        cutoff: f32,
    ) -> Option<(f32, Option<(u32, u32)>)> {
        let (a, b) = (xz(a3), xz(b3));
        let direct = (b - a).norm();
        if direct >= cutoff {
            return None;
        }
        if self.visibility.sees_between(&self.mesh, a3, b3, island) {
            return Some((direct, None));
        }
        let vis = &self.visibility;
        let surface = |c: usize| &vis.corner_surface[c];
        let n = vis.corners.len();
        let pos = |c: usize| vis.corner_pos[c];
        // The corners a shortest path can bend at first (taut as seen from
        // `a`) and last (taut as seen from `b`): cheap exact tests that leave
        // few. First corners pop in order of their bounds (ties by index);
        // visibility is tested only on the few that pop before the search
        // ends.
        let mut taut = Vec::new();
        self.visibility.taut_corners(b, island, &mut taut);
        let ends: Vec<(u32, f32)> = taut
            .iter()
            .map(|&j| (j, (b - pos(j as usize)).norm()))
            .collect();
        taut.clear();
        self.visibility.taut_corners(a, island, &mut taut);
        let mut order: BinaryHeap<Entry> = taut
            .iter()
            .map(|&c| {
                let p = pos(c as usize);
                Entry((p - a).norm() + (b - p).norm(), c)
            })
            .collect();
        // Per last corner: bit 0 sight of b known, bit 1 sees b.
        let mut end: Vec<u8> = vec![0; n];
        let mut best = (cutoff, None);
        let mut inner: Vec<Entry> = Vec::with_capacity(ends.len());
        while let Some(Entry(bound, i)) = order.pop() {
            if bound >= best.0 {
                break;
            }
            let i = i as usize;
            if !self
                .visibility
                .sees_between(&self.mesh, a3, surface(i), island)
            {
                continue;
            }
            let ai = (pos(i) - a).norm();
            let row = &vis.dist[i * n..(i + 1) * n];
            inner.clear();
            inner.extend(
                ends.iter()
                    .map(|&(j, eb)| Entry(row[j as usize] + eb, j))
                    .filter(|e| ai + e.0 < best.0),
            );
            let mut heap = BinaryHeap::from(core::mem::take(&mut inner));
            while let Some(Entry(rest, j)) = heap.pop() {
                if ai + rest >= best.0 {
                    break;
                }
                let j = j as usize;
                if end[j] & 1 == 0 {
                    end[j] |=
                        1 | if self
                            .visibility
                            .sees_between(&self.mesh, surface(j), b3, island)
                        {
                            2
                        } else {
                            0
                        };
                }
                if end[j] & 2 != 0 {
                    best = (ai + rest, Some((i as u32, j as u32)));
                    break;
                }
            }
            inner = heap.into_vec();
        }
        best.1.map(|via| (best.0, Some(via)))
    }

    /// Dijkstra over {start} ∪ corners ∪ goals on the floor plane.
    fn search(
        &self,
        start: Point3,
        targets: &[(usize, Point3)],
        island: u32,
    ) -> Result<MultiGoalPath, NavError> {
        let s2 = xz(&start);
        // Direct lines first: the best directly visible goal bounds the search.
        let mut best: Option<(f32, usize, Option<u32>)> = None; // (length, target, last corner)
        for (k, (_, g)) in targets.iter().enumerate() {
            let d = (xz(g) - s2).norm();
            if best.is_none_or(|b| d < b.0)
                && self.visibility.sees_between(&self.mesh, &start, g, island)
            {
                best = Some((d, k, None));
            }
        }
        let corners = &self.visibility.corners;
        let n = corners.len();
        // Which goals each corner sees, found lazily per corner settled.
        let mut dist = vec![f32::INFINITY; n];
        let mut prev = vec![u32::MAX; n];
        let mut heap = BinaryHeap::new();
        for (c, &(_, ci)) in corners.iter().enumerate() {
            if ci != island {
                continue;
            }
            let p = xz(&self.visibility.corner_surface[c]);
            let d = (p - s2).norm();
            if best.is_some_and(|b| d >= b.0) {
                continue;
            }
            if self.visibility.sees_between(
                &self.mesh,
                &start,
                &self.visibility.corner_surface[c],
                island,
            ) {
                dist[c] = d;
                heap.push(Entry(d, c as u32));
            }
        }
        let mut done = vec![false; n];
        while let Some(Entry(d, c)) = heap.pop() {
            let c = c as usize;
            if done[c] || d > dist[c] {
                continue;
            }
            if best.is_some_and(|b| d >= b.0) {
                break;
            }
            done[c] = true;
            let surface = &self.visibility.corner_surface[c];
            let p = xz(surface);
            for (k, (_, g)) in targets.iter().enumerate() {
                let total = d + (xz(g) - p).norm();
                if best.is_none_or(|b| total < b.0)
                    && self.visibility.sees_between(&self.mesh, surface, g, island)
                {
                    best = Some((total, k, Some(c as u32)));
                }
            }
            for &(m, w) in &self.visibility.graph[c] {
                let nd = d + w;
                if nd < dist[m as usize] {
                    dist[m as usize] = nd;
                    prev[m as usize] = c as u32;
                    heap.push(Entry(nd, m));
                }
            }
        }
        let (_, k, last) = best.ok_or_else(disconnected)?;
        let (goal_index, goal) = targets[k];
        let mut chain = Vec::new();
        let mut c = last;
        while let Some(ci) = c {
            chain.push(self.visibility.corner_surface[ci as usize]);
            c = (prev[ci as usize] != u32::MAX).then_some(prev[ci as usize]);
        }
        chain.reverse();
        let mut points = Vec::with_capacity(chain.len() + 2);
        points.push(start);
        points.extend(chain);
        points.push(goal);
        let length = points.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
        Ok(MultiGoalPath {
            path: GeodesicPath { points, length },
            goal: goal_index,
        })
    }

    /// Number of reflex corners (visibility-graph nodes).
    pub fn corner_count(&self) -> usize {
        self.visibility.corners.len()
    }
}
