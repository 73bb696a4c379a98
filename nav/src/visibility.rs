//! The visibility structure behind exact geodesics, built once from the
//! polygon layer ([`PolyMesh`]) and reading nothing else: walls binned on the point index's grid, the reflex corners of
//! each island with their surface points and walls, pinch points, the
//! corner-to-corner visibility graph and (for islands of modest size) the
//! all-pairs corner distances; and the exact segment-in-domain test
//! (`sees`) and the tautness filter the path search uses. See
//! [`crate::geodesic`] for why corners suffice.

use crate::plane::{cross, xz};
use alloc::collections::BinaryHeap;
use alloc::vec;
use alloc::vec::Vec;
use core::cmp::Ordering;
use core::ops::Range;

use homeseek_geometry::{Point3, Vector2};

use crate::plane::EPS;
use crate::polymesh::{GridIndex, PolyMesh};

/// The visibility structure of the navmesh, built with it.
#[derive(Clone, Debug, PartialEq, Default)]
pub(crate) struct Visibility {
    /// Boundary edges (walls) on the floor plane, with their island.
    pub(crate) walls: Vec<(Vector2, Vector2, u32)>,
    /// The navmesh vertices at the ends of each wall.
    pub(crate) wall_vertices: Vec<(u32, u32)>,
    /// The walls binned on the navmesh's grid index, bins in index order:
    /// bin `k`'s walls are `bin_walls[bin_start[k]..bin_start[k + 1]]`,
    /// copied with what the visibility test needs (`1 / length` included),
    /// so a row of bins is one contiguous run.
    pub(crate) bin_walls: Vec<BinWall>,
    /// Offsets into `bin_walls`, one per bin and one past the end.
    pub(crate) bin_start: Vec<u32>,
    /// Reflex corners: navmesh vertex index and island.
    pub(crate) corners: Vec<(u32, u32)>,
    /// Their positions on the floor plane (the hot loops read these).
    pub(crate) corner_pos: Vec<Vector2>,
    /// Their points on the navmesh surface, as paths report them.
    pub(crate) corner_surface: Vec<Point3>,
    /// The unit directions of a corner's two walls, from the corner (zero
    /// where more than two walls meet, which disables the tautness filter
    /// there).
    pub(crate) corner_walls: Vec<[Vector2; 2]>,
    /// Pinch points: vertices where polygons meet only at the vertex (no
    /// shared edge joins them around it). Walking through one would squeeze
    /// the agent through zero width, so no path may pass through them
    /// (Detour, which links polygons by edges, never does either).
    pub(crate) pinches: Vec<Vector2>,
    /// The corners of island `i` are `island_corners[i]` (corners are
    /// grouped by island, in vertex order within one).
    pub(crate) island_corners: Vec<Range<u32>>,
    /// The tautness data of every corner in columns (position, then its
    /// two unit wall directions), so the scan over an island's corners in
    /// [`Visibility::taut_corners`] runs several corners per instruction.
    pub(crate) taut_columns: [Vec<f32>; 6],
    /// Visibility graph between corners: `(corner, floor-plane distance)`.
    pub(crate) graph: Vec<Vec<(u32, f32)>>,
    /// Islands whose polygons overlap on the floor plane (several storeys):
    /// their segment test walks polygon adjacency.
    pub(crate) layered: Vec<bool>,
    /// All-pairs geodesic distances between corners (row-major, `n × n`,
    /// infinite across islands), when there are at most `ALL_PAIRS_LIMIT`.
    pub(crate) dist: Vec<f32>,
    /// `next[i * n + j]`: the corner after `i` on the shortest way to `j`.
    pub(crate) next: Vec<u32>,
}

/// A wall as the visibility test reads it from a bin.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub(crate) struct BinWall {
    c: Vector2,
    d: Vector2,
    inv_len: f32,
    island: u32,
}

/// Most corners for which all-pairs distances are kept (16 MB at the limit);
/// larger meshes fall back to a Dijkstra per query.
pub const ALL_PAIRS_LIMIT: usize = 1024;

/// Touch parameters of a visibility test, on the stack for the usual few.
struct Touches {
    inline: [f32; 24],
    len: usize,
    spill: Vec<f32>,
}

impl Touches {
    fn new() -> Self {
        Touches {
            inline: [0.0; 24],
            len: 0,
            spill: Vec::new(),
        }
    }

    fn push(&mut self, t: f32) {
        if self.len < self.inline.len() {
            self.inline[self.len] = t;
            self.len += 1;
        } else {
            if self.spill.is_empty() {
                self.spill.extend_from_slice(&self.inline);
            }
            self.spill.push(t);
        }
    }

    /// The values pushed so far, in push order.
    fn values(&self) -> &[f32] {
        if self.spill.is_empty() {
            &self.inline[..self.len]
        } else {
            &self.spill
        }
    }

    /// Sorted, with values closer than `EPS` along a segment of `len` merged.
    fn sorted_dedup(&mut self, len: f32) -> &[f32] {
        let v: &mut [f32] = if self.spill.is_empty() {
            &mut self.inline[..self.len]
        } else {
            &mut self.spill
        };
        v.sort_unstable_by(f32::total_cmp);
        let mut n = 0;
        for i in 0..v.len() {
            if n == 0 || (v[i] - v[n - 1]).abs() * len >= EPS {
                v[n] = v[i];
                n += 1;
            }
        }
        &v[..n]
    }
}

#[derive(PartialEq)]
pub(crate) struct Entry(pub(crate) f32, pub(crate) u32);
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        // Min-heap on the key, ties broken by index for determinism.
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl Visibility {
    /// Builds the wall list, reflex corners and corner visibility graph of
    /// a polygon mesh; with `all_layered`, every island is treated as having
    /// several storeys (tests compare the two segment tests on one-storey
    /// meshes, where both apply).
    pub(crate) fn build(mesh: &PolyMesh, all_layered: bool) -> Visibility {
        let mut vis = Visibility::default();
        let n_islands = mesh.islands.len();
        // Walls and, per vertex, the interior angle summed over its polygons.
        let mut angle = vec![0.0f32; mesh.vertices.len()];
        let mut on_wall = vec![false; mesh.vertices.len()];
        for p in &mesh.polygons {
            let k = p.vertices.len();
            for i in 0..k {
                let (prev, cur, next) = (
                    p.vertices[(i + k - 1) % k],
                    p.vertices[i],
                    p.vertices[(i + 1) % k],
                );
                let v = xz(&mesh.vertices[cur as usize]);
                let (a, b) = (
                    xz(&mesh.vertices[prev as usize]) - v,
                    xz(&mesh.vertices[next as usize]) - v,
                );
                angle[cur as usize] += libm::atan2f(cross(a, b).abs(), a.dot(&b));
                if p.neighbours[i].is_none() {
                    vis.walls
                        .push((v, xz(&mesh.vertices[next as usize]), p.island));
                    vis.wall_vertices.push((cur, next));
                    on_wall[cur as usize] = true;
                    on_wall[next as usize] = true;
                }
            }
        }
        let wall_inv_len: Vec<f32> = vis
            .walls
            .iter()
            .map(|(a, b, _)| 1.0 / (b - a).norm().max(1e-12))
            .collect();
        let mut wall_bins: Vec<Vec<u32>> = vec![Vec::new(); mesh.index.bins.len()];
        for (w, (a, b, _)) in vis.walls.iter().enumerate() {
            let (xs, zs) = mesh
                .index
                .span(a.x.min(b.x), a.x.max(b.x), a.y.min(b.y), a.y.max(b.y));
            for iz in zs {
                for ix in xs.clone() {
                    wall_bins[iz * mesh.index.nx + ix].push(w as u32);
                }
            }
        }
        vis.bin_start = Vec::with_capacity(wall_bins.len() + 1);
        for bin in &wall_bins {
            vis.bin_start.push(vis.bin_walls.len() as u32);
            vis.bin_walls.extend(bin.iter().map(|&w| {
                let (c, d, island) = vis.walls[w as usize];
                BinWall {
                    c,
                    d,
                    inv_len: wall_inv_len[w as usize],
                    island,
                }
            }));
        }
        vis.bin_start.push(vis.bin_walls.len() as u32);
        // A vertex is a reflex corner when it is on a wall and the walkable
        // angle around it exceeds a half turn. Islands are taken from the
        // polygons that use the vertex.
        let mut island_of_vertex = vec![u32::MAX; mesh.vertices.len()];
        for p in &mesh.polygons {
            for &v in &p.vertices {
                island_of_vertex[v as usize] = p.island;
            }
        }
        for v in 0..mesh.vertices.len() {
            if on_wall[v]
                && angle[v] > core::f32::consts::PI + 1e-3
                && island_of_vertex[v] != u32::MAX
            {
                vis.corners.push((v as u32, island_of_vertex[v]));
            }
        }
        // Grouped by island (stable: vertex order within one).
        vis.corners.sort_by_key(|&(_, island)| island);
        vis.island_corners = (0..n_islands as u32)
            .map(|i| {
                let lo = vis.corners.partition_point(|c| c.1 < i) as u32;
                let hi = vis.corners.partition_point(|c| c.1 <= i) as u32;
                lo..hi
            })
            .collect();
        vis.corner_pos = vis
            .corners
            .iter()
            .map(|&(v, _)| xz(&mesh.vertices[v as usize]))
            .collect();
        vis.layered = (0..n_islands as u32)
            .map(|i| all_layered || mesh.island_overlaps(i))
            .collect();
        vis.corner_walls = vis
            .corners
            .iter()
            .map(|&(v, island)| {
                let p = xz(&mesh.vertices[v as usize]);
                let layered = vis.layered[island as usize];
                let dirs: Vec<Vector2> = vis
                    .walls
                    .iter()
                    .zip(&vis.wall_vertices)
                    .filter(|(w, _)| w.2 == island)
                    .filter_map(|(&(a, b, _), &(va, vb))| {
                        // On several storeys a floor-plane position can be
                        // another storey's vertex: match by vertex there.
                        let (at_a, at_b) = if layered {
                            (va == v, vb == v)
                        } else {
                            ((a - p).norm() < EPS, (b - p).norm() < EPS)
                        };
                        if at_a {
                            Some(b - p)
                        } else if at_b {
                            Some(a - p)
                        } else {
                            None
                        }
                    })
                    .collect();
                if dirs.len() == 2 {
                    [dirs[0].normalize(), dirs[1].normalize()]
                } else {
                    // Zero walls make every direction taut (see `taut`).
                    [Vector2::zeros(); 2]
                }
            })
            .collect();
        vis.taut_columns = [
            vis.corner_pos.iter().map(|p| p.x).collect(),
            vis.corner_pos.iter().map(|p| p.y).collect(),
            vis.corner_walls.iter().map(|w| w[0].x).collect(),
            vis.corner_walls.iter().map(|w| w[0].y).collect(),
            vis.corner_walls.iter().map(|w| w[1].x).collect(),
            vis.corner_walls.iter().map(|w| w[1].y).collect(),
        ];
        vis.pinches = mesh.pinch_points();
        // Where a path through each corner reports it: projected once here
        // rather than on every query.
        vis.corner_surface = vis
            .corners
            .iter()
            .map(|&(v, _)| {
                let v = mesh.vertices[v as usize];
                mesh.surface_point(xz(&v), v.y)
            })
            .collect();
        // Corner-to-corner visibility, once per unordered pair.
        let n = vis.corners.len();
        let mut graph = vec![Vec::new(); n];
        for i in 0..n {
            let ii = vis.corners[i].1;
            let si = vis.corner_surface[i];
            for j in i + 1..n {
                if vis.corners[j].1 != ii {
                    continue;
                }
                let sj = vis.corner_surface[j];
                if vis.sees_between(mesh, &si, &sj, ii) {
                    let d = (xz(&sj) - xz(&si)).norm();
                    graph[i].push((j as u32, d));
                    graph[j].push((i as u32, d));
                }
            }
        }
        vis.graph = graph;
        if n <= ALL_PAIRS_LIMIT {
            vis.all_pairs();
        }
        vis
    }

    /// Dijkstra from every corner over the visibility graph.
    fn all_pairs(&mut self) {
        let n = self.corners.len();
        let mut dist = vec![f32::INFINITY; n * n];
        let mut next = vec![u32::MAX; n * n];
        let graph = &self.graph;
        let mut heap = BinaryHeap::new();
        let mut first = vec![u32::MAX; n];
        for src in 0..n {
            let row = &mut dist[src * n..(src + 1) * n];
            row[src] = 0.0;
            first.fill(u32::MAX);
            first[src] = src as u32;
            heap.push(Entry(0.0, src as u32));
            while let Some(Entry(d, c)) = heap.pop() {
                let c = c as usize;
                if d > row[c] {
                    continue;
                }
                for &(m, w) in &graph[c] {
                    let nd = d + w;
                    if nd < row[m as usize] {
                        row[m as usize] = nd;
                        // The first hop out of `src` on the way to `m`.
                        first[m as usize] = if c == src { m } else { first[c] };
                        heap.push(Entry(nd, m));
                    }
                }
            }
            next[src * n..(src + 1) * n].copy_from_slice(&first);
        }
        self.dist = dist;
        self.next = next;
    }

    /// True when a shortest path from `p` can bend around corner `c`: both of
    /// the corner's walls lie on one side of the line through `p` and the
    /// corner. (A path that would go straight into the corner's wedge never
    /// turns there.) Exact, and it removes most candidates before any
    /// visibility test.
    #[cfg(test)]
    pub(crate) fn taut(&self, c: usize, p: Vector2) -> bool {
        let [w1, w2] = self.corner_walls[c];
        let v = self.corner_pos[c] - p;
        let vl2 = v.norm_squared();
        // `|v|` times the sines of the angles to each (unit) wall;
        // near-collinear (a sine under 1e-4) counts as taut, so rounding can
        // only keep a candidate, never drop one. No square root and no
        // branch: a corner without two walls has zero ones (s1 = s2 = 0).
        let (s1, s2) = (cross(v, w1), cross(v, w2));
        (vl2 < EPS * EPS) | (s1 * s2 >= 0.0) | (s1 * s1 < 1e-8 * vl2) | (s2 * s2 < 1e-8 * vl2)
    }

    /// Appends to `out` the corners of `island` that are taut as seen from
    /// `p` ([`Self::taut`] for each, in index order), scanning them in
    /// blocks that the compiler runs several corners per instruction.
    pub(crate) fn taut_corners(&self, p: Vector2, island: u32, out: &mut Vec<u32>) {
        const BLOCK: usize = 64;
        let vis = self;
        let Some(r) = vis.island_corners.get(island as usize) else {
            return;
        };
        let [cx, cz, ax, az, bx, bz] = &vis.taut_columns;
        let (lo, hi) = (r.start as usize, r.end as usize);
        let mut start = lo;
        while start < hi {
            let end = (start + BLOCK).min(hi);
            let mut keep = [false; BLOCK];
            let (cx, cz) = (&cx[start..end], &cz[start..end]);
            let (ax, az, bx, bz) = (
                &ax[start..end],
                &az[start..end],
                &bx[start..end],
                &bz[start..end],
            );
            for (k, t) in keep[..end - start].iter_mut().enumerate() {
                // `taut`, term by term.
                let (vx, vz) = (cx[k] - p.x, cz[k] - p.y);
                let vl2 = vx * vx + vz * vz;
                let s1 = vx * az[k] - vz * ax[k];
                let s2 = vx * bz[k] - vz * bx[k];
                *t = (vl2 < EPS * EPS)
                    | (s1 * s2 >= 0.0)
                    | (s1 * s1 < 1e-8 * vl2)
                    | (s2 * s2 < 1e-8 * vl2);
            }
            for (k, &t) in keep[..end - start].iter().enumerate() {
                if t {
                    out.push((start + k) as u32);
                }
            }
            start = end;
        }
    }

    /// True when the segment `a → b` lies in the island's walkable area;
    /// `a` and `b` must be on the island (projected points or corners).
    ///
    /// Exact up to `EPS`: the segment must cross no wall properly, and every
    /// piece between the points where it touches walls must lie inside (its
    /// midpoint is tested), which handles paths grazing corners and running
    /// along walls.
    pub(crate) fn sees(&self, mesh: &PolyMesh, a: Vector2, b: Vector2, island: u32) -> bool {
        let ab = b - a;
        let len = ab.norm();
        if len < EPS {
            return mesh.inside_island(a, island);
        }
        // Touch parameters along the segment; a wall reached twice through
        // two bins just adds a duplicate, which the dedup below removes.
        let mut touches = Touches::new();
        touches.push(0.0);
        touches.push(1.0);
        let inv_len = 1.0 / len;
        // The segment's box, for a cheap reject before any cross product.
        let (lo, hi) = (
            Vector2::new(a.x.min(b.x) - EPS, a.y.min(b.y) - EPS),
            Vector2::new(a.x.max(b.x) + EPS, a.y.max(b.y) + EPS),
        );
        let g = &mesh.index;
        // Visit only the bins the segment crosses: row by row, the x-range of
        // the segment within the row's z-band (with a touch of margin).
        let (_, zs) = g.span(a.x, a.x, a.y.min(b.y), a.y.max(b.y));
        let flat = ab.y.abs() < 1e-12;
        let inv_dz = 1.0 / ab.y;
        let cell = GridIndex::CELL;
        for iz in zs {
            let (z0, z1) = (
                g.z0 + iz as f32 * cell - EPS,
                g.z0 + (iz + 1) as f32 * cell + EPS,
            );
            let (t0, t1) = if flat {
                (0.0f32, 1.0f32)
            } else {
                let (u, v) = ((z0 - a.y) * inv_dz, (z1 - a.y) * inv_dz);
                (u.min(v).max(0.0), u.max(v).min(1.0))
            };
            if t0 > t1 {
                continue;
            }
            // Only the bins of this row that the segment's piece in it spans.
            let (xa, xb) = (a.x + ab.x * t0, a.x + ab.x * t1);
            let (xs, _) = g.span(xa.min(xb) - EPS, xa.max(xb) + EPS, z0, z0);
            let vis = self;
            let run = vis.bin_start[iz * g.nx + xs.start] as usize
                ..vis.bin_start[iz * g.nx + xs.end] as usize;
            for &BinWall {
                c,
                d,
                inv_len: icl,
                island: wi,
            } in &vis.bin_walls[run]
            {
                if wi != island
                    || c.x.max(d.x) < lo.x
                    || c.x.min(d.x) > hi.x
                    || c.y.max(d.y) < lo.y
                    || c.y.min(d.y) > hi.y
                {
                    continue;
                }
                let cd = d - c;
                // Signed distances of c, d from line ab and of a, b from line cd.
                let (dc, dd) = (cross(ab, c - a) * inv_len, cross(ab, d - a) * inv_len);
                if (dc > EPS && dd > EPS) || (dc < -EPS && dd < -EPS) {
                    continue;
                }
                let (da, db) = (cross(cd, a - c) * icl, cross(cd, b - c) * icl);
                if (da > EPS && db > EPS) || (da < -EPS && db < -EPS) {
                    continue;
                }
                if dc.abs() > EPS && dd.abs() > EPS && da.abs() > EPS && db.abs() > EPS {
                    return false; // a proper crossing
                }
                for (q, dq) in [(c, dc), (d, dd)] {
                    if dq.abs() <= EPS {
                        touches.push(((q - a).dot(&ab) / (len * len)).clamp(0.0, 1.0));
                    }
                }
                if dc.abs() > EPS && dd.abs() > EPS {
                    // The wall's interior touches the segment at one point.
                    let t = dc / (dc - dd);
                    let x = c + cd * t;
                    touches.push(((x - a).dot(&ab) / (len * len)).clamp(0.0, 1.0));
                }
            }
        }
        for &q in &self.pinches {
            if q.x < lo.x || q.x > hi.x || q.y < lo.y || q.y > hi.y {
                continue;
            }
            let t = (q - a).dot(&ab) / (len * len);
            if t * len > EPS && (1.0 - t) * len > EPS && cross(ab, q - a).abs() / len <= EPS {
                return false;
            }
        }
        if touches.values().len() == 2 {
            // No wall crossed or touched, and both ends are on the island.
            return true;
        }
        // Wall contacts at the very ends: an end that touches no wall lies in
        // the interior (the caller's points are on the island), and so does
        // the open piece next to it, which meets no wall.
        let at_end = |t: f32| t * len <= EPS;
        let wall_at_a = touches.values().iter().skip(2).any(|&t| at_end(t));
        let wall_at_b = touches.values().iter().skip(2).any(|&t| at_end(1.0 - t));
        let touches = touches.sorted_dedup(len);
        let last = touches.len().saturating_sub(2);
        touches.windows(2).enumerate().all(|(k, w)| {
            if (k == 0 && !wall_at_a) || (k == last && !wall_at_b) {
                return true;
            }
            let m = a + ab * ((w[0] + w[1]) * 0.5);
            mesh.inside_island(m, island)
        })
    }

    /// Visibility between two surface points on `island`: the floor-plane
    /// test where the island has one storey, the walk where it has several.
    /// Both points must be on the island (projected points or corners).
    #[inline]
    pub(crate) fn sees_between(
        &self,
        mesh: &PolyMesh,
        a: &Point3,
        b: &Point3,
        island: u32,
    ) -> bool {
        if self.layered[island as usize] {
            mesh.walk_sees(a, b, island)
        } else {
            self.sees(mesh, xz(a), xz(b), island)
        }
    }
}
