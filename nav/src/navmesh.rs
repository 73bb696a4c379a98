//! The navigation mesh: convex polygons with adjacency, a detail mesh for
//! heights, islands, and the Recast build that makes them.

use alloc::vec;
use alloc::vec::Vec;
use core::ops::Range;

use homeseek_geometry::{Aabb, Point3, TriMesh};
use rerecast::{AreaType, BuildContoursFlags, DetailNavmesh, HeightfieldBuilder, PolygonNavmesh};

use crate::error::NavError;
use crate::settings::NavMeshSettings;

/// One convex polygon of the navmesh.
#[derive(Clone, Debug, PartialEq)]
pub struct Polygon {
    /// Its corners, indices into [`NavMesh::vertices`], in order around it.
    pub vertices: Vec<u32>,
    /// For edge `i` (from corner `i` to `i + 1`): the polygon across it, or
    /// `None` where the edge is a wall (a boundary of the walkable area).
    pub neighbours: Vec<Option<u32>>,
    /// The island (connected piece) it belongs to.
    pub island: u32,
    /// Its surface area (m², from the detail mesh).
    pub area: f32,
    /// Its detail triangles, a range of [`NavMesh::detail_triangles`].
    pub detail: Range<u32>,
    /// Its bounds.
    pub aabb: Aabb,
}

/// A connected piece of the navmesh. Furniture tops and small patches are
/// islands of their own, which is why episode generators filter by radius.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Island {
    /// Index, 0 for the largest by area.
    pub id: u32,
    /// Total walkable area (m²).
    pub area: f32,
    /// Largest distance from `centroid` to one of its polygon corners (Habitat's `island_radius`).
    pub radius: f32,
    /// Centroid of its polygon corners.
    pub centroid: Point3,
    /// Number of polygons.
    pub polygons: u32,
}

/// A navigation mesh built from a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct NavMesh {
    pub(crate) settings: NavMeshSettings,
    pub(crate) vertices: Vec<Point3>,
    pub(crate) polygons: Vec<Polygon>,
    pub(crate) detail: Vec<[Point3; 3]>,
    pub(crate) islands: Vec<Island>,
    pub(crate) index: GridIndex,
    pub(crate) bounds: Aabb,
    pub(crate) visibility: crate::visibility::Visibility,
}

/// Polygons binned on a uniform floor-plane grid, for point location.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GridIndex {
    pub(crate) x0: f32,
    pub(crate) z0: f32,
    pub(crate) nx: usize,
    pub(crate) nz: usize,
    pub(crate) bins: Vec<Vec<u32>>,
}

impl GridIndex {
    /// Bin size (m). A constant, so that binning a coordinate is a
    /// subtraction and a truncation (the visibility test bins every row of
    /// every segment it tests).
    pub(crate) const CELL: f32 = 1.0;

    fn new(bounds: &Aabb, polygons: &[Polygon]) -> Self {
        let cell = Self::CELL;
        let nx = (libm::ceilf((bounds.max.x - bounds.min.x) / cell) as usize).max(1);
        let nz = (libm::ceilf((bounds.max.z - bounds.min.z) / cell) as usize).max(1);
        let mut g = GridIndex {
            x0: bounds.min.x,
            z0: bounds.min.z,
            nx,
            nz,
            bins: vec![Vec::new(); nx * nz],
        };
        for (i, p) in polygons.iter().enumerate() {
            let (xs, zs) = g.span(p.aabb.min.x, p.aabb.max.x, p.aabb.min.z, p.aabb.max.z);
            for iz in zs.clone() {
                for ix in xs.clone() {
                    g.bins[iz * nx + ix].push(i as u32);
                }
            }
        }
        g
    }

    /// Bin ranges covering `[x0, x1] × [z0, z1]` (clamped to the grid).
    pub(crate) fn span(&self, x0: f32, x1: f32, z0: f32, z1: f32) -> (Range<usize>, Range<usize>) {
        // Truncating a non-negative value is its floor (and NaN clamps to 0
        // either way), without libm's software floor.
        let f = |v: f32, o: f32, n: usize| {
            (((v - o) * (1.0 / Self::CELL)).max(0.0) as usize).min(n - 1)
        };
        (
            f(x0, self.x0, self.nx)..f(x1, self.x0, self.nx) + 1,
            f(z0, self.z0, self.nz)..f(z1, self.z0, self.nz) + 1,
        )
    }
}

fn stage<E: core::fmt::Display>(stage: &'static str) -> impl Fn(E) -> NavError {
    move |e| NavError::Build {
        stage,
        message: alloc::format!("{e}"),
    }
}

fn triangle_area(t: &[Point3; 3]) -> f32 {
    0.5 * (t[1] - t[0]).cross(&(t[2] - t[0])).norm()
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
        let caster = homeseek_geometry::RayCaster::new(mesh);
        let ch = settings.cell_height;
        let reach = 2.0 * ch + settings.agent_max_climb + 0.05;
        let down = homeseek_geometry::Vector3::new(0.0, -1.0, 0.0);
        let settle = |p: &mut Point3, extra: f32| {
            let from = Point3::new(p.x, p.y + 0.02, p.z);
            match caster.cast(&from, &down, reach) {
                Ok(Some(hit)) if hit.front_facing => p.y = hit.point.y,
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

    /// Derives areas, bounds, islands, the point index and the visibility
    /// graph from stored vertices, polygons and detail triangles.
    pub(crate) fn assemble(
        settings: NavMeshSettings,
        vertices: Vec<Point3>,
        mut polygons: Vec<Polygon>,
        detail: Vec<[Point3; 3]>,
    ) -> NavMesh {
        for p in &mut polygons {
            let mut aabb = Aabb::from_points(p.vertices.iter().map(|&v| &vertices[v as usize]));
            let mut area = 0.0;
            for t in &detail[p.detail.start as usize..p.detail.end as usize] {
                aabb = t.iter().fold(aabb, |b, q| b.including_point(q));
                area += triangle_area(t);
            }
            p.aabb = aabb;
            p.area = area;
        }
        let islands = label_islands(&mut polygons, &vertices);
        let bounds = polygons.iter().fold(Aabb::EMPTY, |b, p| b.union(&p.aabb));
        let index = GridIndex::new(&bounds, &polygons);
        let mut nav = NavMesh {
            settings,
            vertices,
            polygons,
            detail,
            islands,
            index,
            bounds,
            visibility: Default::default(),
        };
        nav.build_visibility();
        nav
    }

    /// The settings it was built with.
    pub fn settings(&self) -> &NavMeshSettings {
        &self.settings
    }

    /// Polygon corner positions.
    pub fn vertices(&self) -> &[Point3] {
        &self.vertices
    }

    /// The polygons.
    pub fn polygons(&self) -> &[Polygon] {
        &self.polygons
    }

    /// The detail triangles (heights), grouped by polygon.
    pub fn detail_triangles(&self) -> &[[Point3; 3]] {
        &self.detail
    }

    /// Islands, largest first.
    pub fn islands(&self) -> &[Island] {
        &self.islands
    }

    /// Total walkable area (m²).
    pub fn navigable_area(&self) -> f32 {
        self.islands.iter().map(|i| i.area).sum()
    }

    /// Bounds of the walkable surface.
    pub fn bounds(&self) -> Aabb {
        self.bounds
    }

    /// The island with this index.
    pub fn island(&self, id: u32) -> Result<&Island, NavError> {
        self.islands.get(id as usize).ok_or(NavError::NoSuchIsland {
            island: id,
            count: self.islands.len(),
        })
    }
}

/// Connected components over polygon adjacency, numbered largest area first.
fn label_islands(polygons: &mut [Polygon], vertices: &[Point3]) -> Vec<Island> {
    let mut comp = vec![u32::MAX; polygons.len()];
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for start in 0..polygons.len() {
        if comp[start] != u32::MAX {
            continue;
        }
        let id = groups.len() as u32;
        let mut members = vec![start];
        comp[start] = id;
        let mut k = 0;
        while k < members.len() {
            let p = members[k];
            k += 1;
            for n in polygons[p].neighbours.iter().flatten() {
                if comp[*n as usize] == u32::MAX {
                    comp[*n as usize] = id;
                    members.push(*n as usize);
                }
            }
        }
        groups.push(members);
    }
    let mut islands: Vec<(f32, Vec<usize>)> = groups
        .into_iter()
        .map(|g| (g.iter().map(|&p| polygons[p].area).sum(), g))
        .collect();
    // Largest first; ties keep discovery order so the numbering is deterministic.
    islands.sort_by(|a, b| b.0.total_cmp(&a.0));
    islands
        .into_iter()
        .enumerate()
        .map(|(id, (area, members))| {
            let mut corners: Vec<u32> = members
                .iter()
                .flat_map(|&p| polygons[p].vertices.iter().copied())
                .collect();
            corners.sort_unstable();
            corners.dedup();
            let centroid = Point3::from(
                corners
                    .iter()
                    .map(|&v| vertices[v as usize].coords)
                    .sum::<homeseek_geometry::Vector3>()
                    / corners.len() as f32,
            );
            let radius = corners
                .iter()
                .map(|&v| (vertices[v as usize] - centroid).norm())
                .fold(0.0, f32::max);
            for &p in &members {
                polygons[p].island = id as u32;
            }
            Island {
                id: id as u32,
                area,
                radius,
                centroid,
                polygons: members.len() as u32,
            }
        })
        .collect()
}
