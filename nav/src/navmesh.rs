//! The navigation mesh in layers: the polygons ([`PolyMesh`]: adjacency,
//! detail heights, islands, the point index) and, built from them, the
//! visibility structure behind exact geodesics (`visibility`). This file
//! composes the two and holds the Recast build that makes the polygons;
//! paths and fields (`geodesic`, `field`) sit on top.

use alloc::vec;
use alloc::vec::Vec;
use core::ops::Deref;

use homeseek_geometry::{Aabb, Point3, TriMesh};
use rerecast::{AreaType, BuildContoursFlags, DetailNavmesh, HeightfieldBuilder, PolygonNavmesh};

use crate::error::NavError;
use crate::polymesh::triangle_area;
pub use crate::polymesh::{Island, PolyMesh, Polygon};
use crate::settings::NavMeshSettings;
use crate::visibility::Visibility;

/// A navigation mesh built from a scene: its polygons ([`PolyMesh`], to
/// which it dereferences, so every point query is a navmesh query) and the
/// visibility structure its exact geodesics search.
#[derive(Clone, Debug, PartialEq)]
pub struct NavMesh {
    pub(crate) mesh: PolyMesh,
    pub(crate) visibility: Visibility,
}

impl Deref for NavMesh {
    type Target = PolyMesh;

    fn deref(&self) -> &PolyMesh {
        &self.mesh
    }
}

fn stage<E: core::fmt::Display>(stage: &'static str) -> impl Fn(E) -> NavError {
    move |e| NavError::Build {
        stage,
        message: alloc::format!("{e}"),
    }
}

impl NavMesh {
    /// Builds the navmesh of a scene's static geometry with Recast (through
    /// the pure-Rust `rerecast` port), exactly as Habitat's `PathFinder`
    /// does: mark walkable triangles, rasterise, filter, erode by the agent
    /// radius, watershed regions, contours, polygons, detail mesh; then drop
    /// polygons under 1e-5 m² and split the rest into islands.
    ///
    /// ```
    /// use homeseek_geometry::procgen::{generate_home, HomeParams};
    /// use homeseek_nav::{NavMesh, NavMeshSettings};
    /// let scene = generate_home(&HomeParams::default(), 1).unwrap();
    /// let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    /// assert!(nav.islands()[0].area > 20.0);
    /// ```
    pub fn build(mesh: &TriMesh, settings: &NavMeshSettings) -> Result<NavMesh, NavError> {
        settings.validate()?;
        mesh.validate()
            .map_err(|e| NavError::InvalidMesh(alloc::format!("{e}")))?;
        if mesh.is_empty() {
            return Err(NavError::EmptyScene);
        }
        let mut tm = rerecast::TriMesh {
            vertices: mesh
                .positions
                .iter()
                .map(|p| glam::Vec3A::new(p.x, p.y, p.z))
                .collect(),
            indices: mesh
                .triangles
                .iter()
                .map(|t| glam::UVec3::new(t[0], t[1], t[2]))
                .collect(),
            area_types: vec![AreaType::NOT_WALKABLE; mesh.num_triangles()],
        };
        tm.mark_walkable_triangles(settings.agent_max_slope.to_radians());
        let no_walkable = NavError::NoWalkableSurface {
            max_slope_deg: settings.agent_max_slope,
            agent_height: settings.agent_height,
        };
        if tm.area_types.iter().all(|a| *a == AreaType::NOT_WALKABLE) {
            return Err(no_walkable);
        }
        let aabb = tm.compute_aabb().ok_or(NavError::EmptyScene)?;
        let cs = settings.cell_size;
        let cells = ((aabb.max.x - aabb.min.x) / cs) * ((aabb.max.z - aabb.min.z) / cs);
        if !(cells.is_finite() && cells < 1.0e8) {
            return Err(NavError::InvalidMesh(alloc::format!(
                "the scene spans {:.0} x {:.0} m, over 10^8 cells at cell size {cs}",
                aabb.max.x - aabb.min.x,
                aabb.max.z - aabb.min.z
            )));
        }
        // rerecast fails the whole build when one contour cannot be
        // triangulated (a region pinched to a sliver a cell or two wide),
        // where C++ Recast logs it and goes on. Such contours depend on the
        // voxel phase, so retry with the grid's origin shifted by a fraction
        // of a cell: everywhere else the navmesh changes by less than a cell.
        // When no phase works (rerecast could not merge a hole into its
        // region's outline past a channel a cell or two wide), the last try
        // erodes one cell more: conservative, and the channel closes.
        let mut last = None;
        let mut built = None;
        for (shift, extra) in [(0.0, 0), (0.5, 0), (0.25, 0), (0.75, 0), (0.0, 1)] {
            let mut aabb = aabb;
            aabb.min.x -= shift * cs;
            aabb.min.z -= shift * cs;
            match Self::recast(&tm, settings, aabb, extra) {
                Ok(b) => {
                    built = Some(b);
                    break;
                }
                Err(
                    e @ NavError::Build {
                        stage: "polygon mesh",
                        ..
                    },
                ) => last = Some(e),
                Err(e) => return Err(e),
            }
        }
        let (poly, detail) = match (built, last) {
            (Some(b), _) => b,
            (None, Some(e)) => return Err(e),
            (None, None) => unreachable!("the loop runs at least once"),
        };
        let (mut vertices, polygons, mut tris) = Self::from_recast(&poly, &detail);
        Self::settle_on_surface(mesh, settings, &mut vertices, &mut tris);
        if polygons.is_empty() {
            return Err(no_walkable);
        }
        Ok(Self::assemble(*settings, vertices, polygons, tris))
    }

    /// Recast from the heightfield to the detail mesh, for one grid origin
    /// and `extra_erosion` cells beyond the agent's radius.
    fn recast(
        tm: &rerecast::TriMesh,
        settings: &NavMeshSettings,
        aabb: rerecast::Aabb3d,
        extra_erosion: u16,
    ) -> Result<(PolygonNavmesh, DetailNavmesh), NavError> {
        let (cs, ch) = (settings.cell_size, settings.cell_height);
        let (h, climb, radius) = (
            settings.walkable_height_cells(),
            settings.walkable_climb_cells(),
            settings.walkable_radius_cells(),
        );
        let mut hf = HeightfieldBuilder {
            aabb,
            cell_size: cs,
            cell_height: ch,
        }
        .build()
        .map_err(stage("heightfield"))?;
        crate::voxelize::rasterize(&mut hf, tm, climb);
        hf.filter_low_hanging_walkable_obstacles(climb);
        hf.filter_ledge_spans(h, climb);
        hf.filter_walkable_low_height_spans(h);
        let mut chf = hf
            .into_compact(h, climb)
            .map_err(stage("compact heightfield"))?;
        chf.erode_walkable_area(radius + extra_erosion);
        chf.build_distance_field();
        let area = |side: f32| (side * side).min(u16::MAX as f32) as u16;
        chf.build_regions(
            0,
            area(settings.region_min_size),
            area(settings.region_merge_size),
        )
        .map_err(stage("regions"))?;
        let max_edge = libm::floorf(settings.edge_max_len / cs).min(u16::MAX as f32) as u16;
        let contours = chf.build_contours(
            settings.edge_max_error,
            max_edge,
            BuildContoursFlags::default(),
        );
        let poly = contours
            .into_polygon_mesh(settings.verts_per_poly)
            .map_err(stage("polygon mesh"))?;
        let sample = if settings.detail_sample_dist < 0.9 {
            0.0
        } else {
            cs * settings.detail_sample_dist
        };
        let detail = DetailNavmesh::new(&poly, &chf, sample, ch * settings.detail_sample_max_error)
            .map_err(stage("detail mesh"))?;
        Ok((poly, detail))
    }

    /// Recast's polygons and detail triangles in world space, with polygons
    /// under 1e-5 m² dropped (Habitat disables them) and neighbours remapped.
    fn from_recast(
        poly: &PolygonNavmesh,
        detail: &DetailNavmesh,
    ) -> (Vec<Point3>, Vec<Polygon>, Vec<[Point3; 3]>) {
        let (cs, ch, o) = (poly.cell_size, poly.cell_height, poly.aabb.min);
        let vertices: Vec<Point3> = poly
            .vertices
            .iter()
            .map(|v| {
                Point3::new(
                    o.x + v.x as f32 * cs,
                    o.y + v.y as f32 * ch,
                    o.z + v.z as f32 * cs,
                )
            })
            .collect();
        let nvp = poly.max_vertices_per_polygon as usize;
        // First pass: every Recast polygon with its detail triangles and area.
        let mut raw = Vec::new();
        let mut tris = Vec::new();
        for (i, sub) in detail.meshes.iter().enumerate().take(poly.polygon_count()) {
            let corners: Vec<u32> = poly.polygons[i * nvp..(i + 1) * nvp]
                .iter()
                .take_while(|&&v| v != PolygonNavmesh::NO_INDEX)
                .map(|&v| v as u32)
                .collect();
            let neighbours: Vec<Option<u32>> = poly.polygon_neighbors
                [i * nvp..i * nvp + corners.len()]
                .iter()
                .map(|&n| (n & 0x8000 == 0).then_some(n as u32)) // 0x8000: no neighbour (wall or tile border)
                .collect();
            let base = sub.base_vertex_index as usize;
            let verts = &detail.vertices[base..base + sub.vertex_count as usize];
            let first = tris.len() as u32;
            let mut area = 0.0;
            for t in &detail.triangles[sub.base_triangle_index as usize
                ..(sub.base_triangle_index + sub.triangle_count) as usize]
            {
                let tri = [0, 1, 2].map(|k| {
                    let v = verts[t[k] as usize];
                    Point3::new(v.x, v.y, v.z)
                });
                area += triangle_area(&tri);
                tris.push(tri);
            }
            raw.push((corners, neighbours, first..tris.len() as u32, area));
        }
        // Habitat disables polygons under 1e-5 m²; we drop them and remap.
        let keep: Vec<Option<u32>> = {
            let mut next = 0;
            raw.iter()
                .map(|r| {
                    (r.3 >= 1e-5).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect()
        };
        let polygons: Vec<Polygon> = raw
            .into_iter()
            .zip(&keep)
            .filter(|(_, k)| k.is_some())
            .map(|((corners, neighbours, detail, _), _)| Polygon {
                vertices: corners,
                neighbours: neighbours
                    .into_iter()
                    .map(|n| n.and_then(|n| keep.get(n as usize).copied().flatten()))
                    .collect(),
                island: u32::MAX,
                area: 0.0,
                detail,
                aabb: Aabb::EMPTY,
            })
            .collect();
        (vertices, polygons, tris)
    }

    /// Moves every vertex down onto the scene surface beneath it.
    ///
    /// Recast's heights are conservative: span tops are rounded up to the
    /// next cell height and the detail mesh adds one more cell height, so a
    /// floor at y = 0 comes out 0.15-0.4 m high. An agent standing there would
    /// carry its camera that much too high, so each corner and detail vertex
    /// is ray cast down (at most two cell heights plus the climb) onto the
    /// walkable triangle below it. Without a hit, Recast's extra cell height
    /// is removed.
    fn settle_on_surface(
        mesh: &TriMesh,
        settings: &NavMeshSettings,
        vertices: &mut [Point3],
        detail: &mut [[Point3; 3]],
    ) {
        let ch = settings.cell_height;
        let reach = 2.0 * ch + settings.agent_max_climb + 0.05;
        const LIFT: f32 = 0.02;
        let origins = vertices.iter().chain(detail.iter().flatten());
        let caster = DownCaster::new(mesh, reachable_triangles(mesh, origins, LIFT, reach));
        let settle = |p: &mut Point3, extra: f32| {
            let from = Point3::new(p.x, p.y + LIFT, p.z);
            match caster.first(&from, reach) {
                Some((y, true)) => p.y = y,
                _ => p.y -= extra,
            }
        };
        for v in vertices.iter_mut() {
            settle(v, 0.0);
        }
        for t in detail.iter_mut() {
            for v in t.iter_mut() {
                settle(v, ch);
            }
        }
    }

    /// The polygon layer, then the visibility structure built from it.
    pub(crate) fn assemble(
        settings: NavMeshSettings,
        vertices: Vec<Point3>,
        polygons: Vec<Polygon>,
        detail: Vec<[Point3; 3]>,
    ) -> NavMesh {
        let mesh = PolyMesh::assemble(settings, vertices, polygons, detail);
        let visibility = Visibility::build(&mesh, false);
        NavMesh { mesh, visibility }
    }

    /// The polygon layer.
    pub fn polygon_mesh(&self) -> &PolyMesh {
        &self.mesh
    }
}

/// Vertical casts down into some of a mesh's triangles: the first surface
/// met, where an upward-facing one wins a tie with a downward-facing one at
/// the same distance (a box's bottom lying on the floor does not hide the
/// floor), so the answer depends on the surfaces alone, not on how a BVH
/// orders coincident triangles.
struct DownCaster {
    up: homeseek_geometry::RayCaster,
    rest: homeseek_geometry::RayCaster,
}

impl DownCaster {
    fn new(mesh: &TriMesh, triangles: Vec<usize>) -> DownCaster {
        let (up, rest): (Vec<usize>, Vec<usize>) = triangles
            .into_iter()
            .partition(|&t| mesh.face_normal(t).is_some_and(|n| n.y > 0.0));
        DownCaster {
            up: homeseek_geometry::RayCaster::new(&mesh.subset(up)),
            rest: homeseek_geometry::RayCaster::new(&mesh.subset(rest)),
        }
    }

    /// The height of the first surface within `reach` below `from`, and
    /// whether it faces up.
    fn first(&self, from: &Point3, reach: f32) -> Option<(f32, bool)> {
        let down = homeseek_geometry::Vector3::new(0.0, -1.0, 0.0);
        let up = self.up.cast(from, &down, reach).ok().flatten();
        let rest = self.rest.cast(from, &down, reach).ok().flatten();
        match (up, rest) {
            (Some(u), Some(r)) if r.distance < u.distance => Some((r.point.y, false)),
            (Some(u), _) => Some((u.point.y, true)),
            (None, Some(r)) => Some((r.point.y, false)),
            (None, None) => None,
        }
    }
}

/// The triangles that a vertical ray down from `lift` above some origin,
/// `reach` long, could meet: those whose box holds the ray's column and
/// overlaps its span. The others cannot be hit, so a BVH over these alone
/// answers every such cast as one over the whole scene does, and on a
/// furnished scene it is a small part of it (a scan's ceilings, walls and
/// upper furniture are out of every ray's reach).
fn reachable_triangles<'p>(
    mesh: &TriMesh,
    origins: impl Iterator<Item = &'p Point3>,
    lift: f32,
    reach: f32,
) -> Vec<usize> {
    // Boxes grow by a millimetre so that a ray grazing an edge still finds
    // its triangle: a superset is always safe.
    const MARGIN: f32 = 1e-3;
    const CELL: f32 = 0.5;
    let rays: Vec<(f32, f32, f32, f32)> = origins
        .map(|p| (p.x, p.z, p.y + lift - reach, p.y + lift))
        .collect();
    if rays.is_empty() {
        return Vec::new();
    }
    let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
    for &(x, z, bottom, top) in &rays {
        lo = [lo[0].min(x), lo[1].min(bottom), lo[2].min(z)];
        hi = [hi[0].max(x), hi[1].max(top), hi[2].max(z)];
    }
    // The rays' columns binned on a grid over their footprint.
    let nx = (((hi[0] - lo[0]) / CELL) as usize + 1).min(4096);
    let nz = (((hi[2] - lo[2]) / CELL) as usize + 1).min(4096);
    let cell_of = |v: f32, lo: f32, n: usize| (((v - lo) / CELL).max(0.0) as usize).min(n - 1);
    let mut bins: Vec<Vec<u32>> = vec![Vec::new(); nx * nz];
    for (r, &(x, z, _, _)) in rays.iter().enumerate() {
        bins[cell_of(x, lo[0], nx) + nx * cell_of(z, lo[2], nz)].push(r as u32);
    }
    (0..mesh.num_triangles())
        .filter(|&t| {
            let b = mesh.triangles_aabb(t..t + 1);
            let min = [b.min.x, b.min.y, b.min.z].map(|v| v - MARGIN);
            let max = [b.max.x, b.max.y, b.max.z].map(|v| v + MARGIN);
            // NaN-free by the mesh's validation; a box outside every ray's
            // reach is out at once.
            if (0..3).any(|k| max[k] < lo[k] || min[k] > hi[k]) {
                return false;
            }
            let (x0, x1) = (cell_of(min[0], lo[0], nx), cell_of(max[0], lo[0], nx));
            let (z0, z1) = (cell_of(min[2], lo[2], nz), cell_of(max[2], lo[2], nz));
            (z0..=z1).any(|cz| {
                (x0..=x1).any(|cx| {
                    bins[cx + nx * cz].iter().any(|&r| {
                        let (x, z, bottom, top) = rays[r as usize];
                        (min[0]..=max[0]).contains(&x)
                            && (min[2]..=max[2]).contains(&z)
                            && max[1] >= bottom
                            && min[1] <= top
                    })
                })
            })
        })
        .collect()
}

/// The layers together: the visibility structure's fast paths against the
/// definitions they stand for.
#[cfg(test)]
mod tests {
    use super::*;
    use crate::plane::xz;
    use homeseek_geometry::Vector2;
    use homeseek_geometry::procgen::{HomeParams, generate_home};
    use proptest::prelude::*;
    use rand_core::SeedableRng;

    proptest! {
        #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]
        /// The block scan keeps exactly the corners `taut` keeps, in order.
        #[test]
        fn the_taut_scan_keeps_the_taut_corners(seed in 0u64..4, x in -2.0f32..14.0, z in -2.0f32..14.0) {
            let scene = generate_home(&HomeParams { rooms: 8, ..HomeParams::default() }, seed).unwrap();
            let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
            let p = Vector2::new(x, z);
            for island in 0..nav.islands.len() as u32 {
                let mut got = Vec::new();
                nav.visibility.taut_corners(p, island, &mut got);
                let want: Vec<u32> = (0..nav.visibility.corners.len())
                    .filter(|&c| nav.visibility.corners[c].1 == island && nav.visibility.taut(c, p))
                    .map(|c| c as u32)
                    .collect();
                prop_assert_eq!(got, want);
            }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]
        /// A settle ray meets the same surface among the reachable
        /// triangles as in the whole scene (the navmesh's own corners and
        /// points anywhere in the home, from the floor to above a table).
        #[test]
        fn settle_rays_meet_the_same_surface_in_the_reachable_triangles(
            seed in 0u64..4,
            points in prop::collection::vec((-1.0f32..13.0, -0.1f32..1.2, -1.0f32..13.0), 64),
        ) {
            let scene = generate_home(&HomeParams { rooms: 6, ..HomeParams::default() }, seed).unwrap();
            let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
            let mut origins: Vec<Point3> = nav.mesh.vertices.clone();
            origins.extend(points.iter().map(|&(x, y, z)| Point3::new(x, y, z)));
            let (lift, reach) = (0.02, 0.6);
            let reachable = reachable_triangles(&scene.mesh, origins.iter(), lift, reach);
            prop_assert!(reachable.len() < scene.mesh.num_triangles());
            let whole = DownCaster::new(&scene.mesh, (0..scene.mesh.num_triangles()).collect());
            let part = DownCaster::new(&scene.mesh, reachable);
            let mut hits = 0;
            for p in &origins {
                let from = Point3::new(p.x, p.y + lift, p.z);
                let a = whole.first(&from, reach);
                hits += a.is_some() as usize;
                prop_assert_eq!(a, part.first(&from, reach), "from {:?}", from);
            }
            prop_assert!(hits > origins.len() / 4, "{} of {} rays hit", hits, origins.len());
        }
    }

    /// On one storey both visibility tests apply: treating every island as
    /// layered (the walk everywhere) must give the same geodesics.
    #[test]
    fn the_walk_gives_the_floor_plane_geodesics_on_one_storey() {
        for seed in 0..4u64 {
            let scene = generate_home(&HomeParams::default(), seed).unwrap();
            let plane = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
            assert!(!plane.visibility.layered[0]);
            let mut walked = plane.clone();
            walked.visibility = Visibility::build(&walked.mesh, true);
            assert!(walked.visibility.layered[0]);
            assert_eq!(plane.visibility.corners, walked.visibility.corners);
            // The same corner graph (edges and lengths).
            let (mut disagree, mut edges) = (0, 0);
            for (g, h) in plane.visibility.graph.iter().zip(&walked.visibility.graph) {
                edges += g.len();
                disagree += g.iter().filter(|e| !h.contains(e)).count();
                disagree += h.iter().filter(|e| !g.contains(e)).count();
            }
            assert!(edges > 20, "home {seed}: only {edges} corner edges");
            assert_eq!(
                disagree, 0,
                "home {seed}: {disagree} of {edges} edges differ"
            );
            let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
            let mut pts = Vec::new();
            for _ in 0..40 {
                pts.push(
                    plane
                        .random_navigable_point(&mut rng, Some(0))
                        .unwrap()
                        .point,
                );
            }
            for w in pts.chunks(2) {
                let p = plane.find_path(&w[0], &w[1]).unwrap().unwrap();
                let q = walked.find_path(&w[0], &w[1]).unwrap().unwrap();
                assert!(
                    (p.length - q.length).abs() <= 1e-4 * p.length.max(1.0),
                    "home {seed}: {} vs {}",
                    p.length,
                    q.length
                );
                assert_eq!(
                    plane.visibility.sees(&plane.mesh, xz(&w[0]), xz(&w[1]), 0),
                    walked.walk_sees(&w[0], &w[1], 0)
                );
            }
            let goals = &pts[..10];
            for a in &pts[10..] {
                let p = plane.find_path_to_any(a, goals).unwrap().unwrap();
                let q = walked.find_path_to_any(a, goals).unwrap().unwrap();
                assert!((p.path.length - q.path.length).abs() <= 1e-4 * p.path.length.max(1.0));
                let f = walked.geodesic_field(goals).unwrap().distance(a).unwrap();
                assert!(
                    (f - q.path.length).abs() <= 1e-3,
                    "{f} vs {}",
                    q.path.length
                );
            }
        }
    }
}
