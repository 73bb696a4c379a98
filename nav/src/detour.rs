//! Habitat's `.navmesh` files: Detour tiles as `PathFinder.save_nav_mesh`
//! writes them, read into a [`NavMesh`] so homeseek's exact geodesics run on
//! the very polygons Habitat's `PathFinder` searches.
//!
//! The file (little-endian, 32-bit polygon references, as habitat-sim
//! builds Detour) is a set header — magic `MSET`, version 1, the tile count
//! and `dtNavMeshParams` (origin, tile size, most tiles and polygons) —
//! then per tile its reference, its byte count and Detour's tile data: the
//! `dtMeshHeader` (magic `DNAV`, version 7, counts, the agent's walkable
//! height, radius and climb, bounds, the BV quantisation factor `1 /
//! cell size`), then, each padded to 4 bytes, the vertices, the polygons
//! (`dtPoly`: first link, 6 corners, 6 neighbours, flags, corner count,
//! area and type), the links, the detail meshes, the detail vertices, the
//! detail triangles, the BV tree and the off-mesh connections.
//!
//! Polygons become homeseek polygons with their detail triangles; a
//! neighbour inside the tile is Detour's `index + 1`, and an edge marked as
//! a tile portal is joined to the polygon of another tile that has the same
//! edge (vertices welded by exact position; a portal that only partly
//! overlaps is a wall). Off-mesh connections, polygons Habitat disabled
//! (flag `0x10`) and polygons under 1e-5 m² (which Habitat disables on
//! load) are dropped. Settings the file does not hold (cell height, slope,
//! region sizes) are [`NavMeshSettings::objectnav`]'s. Every count and
//! index is checked against the bytes present before it is used.

use alloc::collections::BTreeMap;
use alloc::format;
use alloc::vec;
use alloc::vec::Vec;

use homeseek_geometry::{Aabb, Point3};

use crate::error::NavError;
use crate::navmesh::NavMesh;
use crate::polymesh::{Polygon, triangle_area};
use crate::settings::NavMeshSettings;

/// `'M' << 24 | 'S' << 16 | 'E' << 8 | 'T'`, as written little-endian.
const SET_MAGIC: u32 = u32::from_be_bytes(*b"MSET");
const SET_VERSION: u32 = 1;
/// `'D' << 24 | 'N' << 16 | 'A' << 8 | 'V'`.
const TILE_MAGIC: u32 = u32::from_be_bytes(*b"DNAV");
const TILE_VERSION: u32 = 7;
const VERTS_PER_POLYGON: usize = 6;
const EXT_LINK: u16 = 0x8000;
const POLYTYPE_OFFMESH: u8 = 1;
const FLAG_DISABLED: u16 = 0x10;
const HEADER_BYTES: usize = 100;
const POLY_BYTES: usize = 32;
const LINK_BYTES: usize = 12;
const DETAIL_MESH_BYTES: usize = 12;
const BV_NODE_BYTES: usize = 16;
const OFFMESH_BYTES: usize = 36;

fn corrupt(m: impl Into<alloc::string::String>) -> NavError {
    NavError::Corrupt(m.into())
}

struct Bytes<'a> {
    b: &'a [u8],
    at: usize,
}

impl<'a> Bytes<'a> {
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8], NavError> {
        let end = self
            .at
            .checked_add(n)
            .filter(|&e| e <= self.b.len())
            .ok_or_else(|| {
                corrupt(format!(
                    "truncated at byte {} while reading {what}",
                    self.at
                ))
            })?;
        let s = &self.b[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, NavError> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn count(&mut self, what: &str) -> Result<usize, NavError> {
        let v = self.u32(what)? as i32;
        usize::try_from(v).map_err(|_| corrupt(format!("{what} is negative ({v})")))
    }
    fn f32(&mut self, what: &str) -> Result<f32, NavError> {
        let v = f32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes"));
        if v.is_finite() {
            Ok(v)
        } else {
            Err(corrupt(format!("{what} is not finite")))
        }
    }
    fn point(&mut self, what: &str) -> Result<Point3, NavError> {
        Ok(Point3::new(
            self.f32(what)?,
            self.f32(what)?,
            self.f32(what)?,
        ))
    }
}

/// One tile's polygons as read.
struct TilePoly {
    corners: Vec<u16>,
    neighbours: Vec<u16>,
    flags: u16,
    kind: u8,
}

struct Tile {
    vertices: Vec<Point3>,
    polys: Vec<TilePoly>,
    /// Per ground polygon: its detail triangles (corner positions).
    detail: Vec<Vec<[Point3; 3]>>,
    walkable: [f32; 3],
    cell_size: f32,
}

fn read_tile(data: &[u8], t: usize) -> Result<Tile, NavError> {
    let what = |s: &str| format!("tile {t}'s {s}");
    let mut r = Bytes { b: data, at: 0 };
    if r.u32(&what("magic"))? != TILE_MAGIC {
        return Err(corrupt(format!(
            "tile {t} is not Detour tile data (bad magic)"
        )));
    }
    let version = r.u32(&what("version"))?;
    if version != TILE_VERSION {
        return Err(corrupt(format!(
            "tile {t} is Detour data version {version}; this reader knows version {TILE_VERSION}"
        )));
    }
    let _xy_layer_user = r.take(16, &what("header"))?;
    let mut c = [0usize; 9];
    for v in &mut c {
        *v = r.count(&what("counts"))?;
    }
    let [
        polys,
        verts,
        links,
        detail_meshes,
        detail_verts,
        detail_tris,
        bv_nodes,
        off_mesh,
        _off_base,
    ] = c;
    let walkable = [
        r.f32(&what("agent"))?,
        r.f32(&what("agent"))?,
        r.f32(&what("agent"))?,
    ];
    let _bounds = r.take(24, &what("bounds"))?;
    let quant = r.f32(&what("BV quantisation"))?;
    debug_assert_eq!(r.at, HEADER_BYTES);
    // Every section's size from the header's counts, checked against the
    // bytes present before anything is allocated.
    let sizes = [
        verts.checked_mul(12),
        polys.checked_mul(POLY_BYTES),
        links.checked_mul(LINK_BYTES),
        detail_meshes.checked_mul(DETAIL_MESH_BYTES),
        detail_verts.checked_mul(12),
        detail_tris.checked_mul(4),
        bv_nodes.checked_mul(BV_NODE_BYTES),
        off_mesh.checked_mul(OFFMESH_BYTES),
    ];
    let total = sizes.iter().try_fold(HEADER_BYTES, |acc, s| {
        s.and_then(|s| acc.checked_add(s.next_multiple_of(4)))
    });
    if total.is_none_or(|n| n > data.len()) {
        return Err(corrupt(format!(
            "tile {t}'s counts ({polys} polygons, {verts} vertices, ...) need more than its {} bytes",
            data.len()
        )));
    }
    let mut vertices = Vec::with_capacity(verts);
    for _ in 0..verts {
        vertices.push(r.point(&what("vertices"))?);
    }
    let mut tile_polys = Vec::with_capacity(polys);
    for p in 0..polys {
        let b = r.take(POLY_BYTES, &what("polygons"))?;
        let u16_at = |k: usize| u16::from_le_bytes([b[k], b[k + 1]]);
        let n = usize::from(b[30]);
        if !(3..=VERTS_PER_POLYGON).contains(&n) && b[31] >> 6 != POLYTYPE_OFFMESH {
            return Err(corrupt(format!(
                "tile {t} polygon {p} has {n} corners (3 to 6 allowed)"
            )));
        }
        let n = n.min(VERTS_PER_POLYGON);
        if let Some(v) = (0..n)
            .map(|k| usize::from(u16_at(4 + 2 * k)))
            .find(|&v| v >= verts)
        {
            return Err(corrupt(format!(
                "tile {t} polygon {p} uses vertex {v} of {verts}"
            )));
        }
        tile_polys.push(TilePoly {
            corners: (0..n).map(|k| u16_at(4 + 2 * k)).collect(),
            neighbours: (0..n).map(|k| u16_at(16 + 2 * k)).collect(),
            flags: u16_at(28),
            kind: b[31] >> 6,
        });
    }
    r.take(
        (polys * POLY_BYTES).next_multiple_of(4) - polys * POLY_BYTES,
        &what("padding"),
    )?;
    r.take((links * LINK_BYTES).next_multiple_of(4), &what("links"))?;
    let mut meshes = Vec::with_capacity(detail_meshes);
    for _ in 0..detail_meshes {
        let b = r.take(DETAIL_MESH_BYTES, &what("detail meshes"))?;
        let vert_base = u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize;
        let tri_base = u32::from_le_bytes([b[4], b[5], b[6], b[7]]) as usize;
        meshes.push((vert_base, tri_base, usize::from(b[8]), usize::from(b[9])));
    }
    let mut dverts = Vec::with_capacity(detail_verts);
    for _ in 0..detail_verts {
        dverts.push(r.point(&what("detail vertices"))?);
    }
    let tris = r.take(detail_tris * 4, &what("detail triangles"))?;
    // Detail meshes belong to the ground polygons, in order (off-mesh
    // connection polygons come last and have none).
    let ground = tile_polys
        .iter()
        .take_while(|p| p.kind != POLYTYPE_OFFMESH)
        .count();
    if meshes.len() < ground {
        return Err(corrupt(format!(
            "tile {t} has {} detail meshes for {ground} polygons",
            meshes.len()
        )));
    }
    let mut detail = Vec::with_capacity(ground);
    for (p, poly) in tile_polys.iter().take(ground).enumerate() {
        let (vb, tb, vc, tc) = meshes[p];
        let n = poly.corners.len();
        let corner = |k: u8| -> Result<Point3, NavError> {
            let k = usize::from(k);
            if k < n {
                let v = usize::from(poly.corners[k]);
                vertices.get(v).copied().ok_or_else(|| {
                    corrupt(format!("tile {t} polygon {p} uses vertex {v} of {verts}"))
                })
            } else if k - n < vc {
                dverts.get(vb + k - n).copied().ok_or_else(|| {
                    corrupt(format!(
                        "tile {t} polygon {p}'s detail vertex is out of range"
                    ))
                })
            } else {
                Err(corrupt(format!(
                    "tile {t} polygon {p}'s detail triangle names corner {k}"
                )))
            }
        };
        let mut tri_list = Vec::with_capacity(tc);
        for j in 0..tc {
            let at = (tb + j) * 4;
            let Some(tri) = tris.get(at..at + 3) else {
                return Err(corrupt(format!(
                    "tile {t} polygon {p}'s detail triangles are out of range"
                )));
            };
            tri_list.push([corner(tri[0])?, corner(tri[1])?, corner(tri[2])?]);
        }
        detail.push(tri_list);
    }
    Ok(Tile {
        vertices,
        polys: tile_polys,
        detail,
        walkable,
        cell_size: if quant > 0.0 { 1.0 / quant } else { 0.0 },
    })
}

impl NavMesh {
    /// Reads Habitat's `.navmesh` (Detour tiles as `PathFinder.save_nav_mesh`
    /// writes them).
    pub fn from_detour(bytes: &[u8]) -> Result<NavMesh, NavError> {
        let mut r = Bytes { b: bytes, at: 0 };
        if r.u32("the magic number")? != SET_MAGIC {
            return Err(corrupt(
                "not a Habitat/Detour navmesh (no MSET magic number)",
            ));
        }
        let version = r.u32("the version")?;
        if version != SET_VERSION {
            return Err(corrupt(format!(
                "navmesh set version {version}; this reader knows version {SET_VERSION}"
            )));
        }
        let tiles = r.count("the tile count")?;
        let _params = r.take(28, "the navmesh parameters")?;
        // Each tile takes at least its 8-byte header and a tile header.
        if tiles.saturating_mul(8 + HEADER_BYTES) > bytes.len() - r.at {
            return Err(corrupt(format!(
                "{tiles} tiles cannot fit in {} bytes",
                bytes.len()
            )));
        }
        let mut read = Vec::with_capacity(tiles);
        for t in 0..tiles {
            let _tile_ref = r.u32("a tile reference")?;
            let size = r.count("a tile's size")?;
            let data = r.take(size, &format!("tile {t}"))?;
            read.push(read_tile(data, t)?);
        }
        if read.is_empty() {
            return Err(corrupt("the navmesh has no tiles"));
        }
        assemble_tiles(&read)
    }
}

/// Welds the tiles' vertices, keeps the ground polygons that are enabled
/// and not degenerate, and resolves neighbours (inside tiles, and across
/// portals by shared edges).
fn assemble_tiles(tiles: &[Tile]) -> Result<NavMesh, NavError> {
    let mut vertices: Vec<Point3> = Vec::new();
    let mut welded: BTreeMap<[u32; 3], u32> = BTreeMap::new();
    let mut global_vertex: Vec<Vec<u32>> = Vec::with_capacity(tiles.len());
    for tile in tiles {
        let ids = tile
            .vertices
            .iter()
            .map(|p| {
                let key = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
                *welded.entry(key).or_insert_with(|| {
                    vertices.push(*p);
                    vertices.len() as u32 - 1
                })
            })
            .collect();
        global_vertex.push(ids);
    }
    // Which polygons survive, and their new indices.
    let mut index: Vec<Vec<Option<u32>>> = Vec::with_capacity(tiles.len());
    let mut kept = 0u32;
    for tile in tiles {
        let mut ix = vec![None; tile.polys.len()];
        for (p, poly) in tile.polys.iter().enumerate() {
            let Some(tris) = tile.detail.get(p) else {
                continue;
            };
            let area: f32 = tris.iter().map(triangle_area).sum();
            if poly.kind == POLYTYPE_OFFMESH || poly.flags & FLAG_DISABLED != 0 || area < 1e-5 {
                continue;
            }
            ix[p] = Some(kept);
            kept += 1;
        }
        index.push(ix);
    }
    let mut polygons = Vec::with_capacity(kept as usize);
    let mut detail = Vec::new();
    // Portal edges (welded corner pair) → polygon, to join tiles.
    let mut portals: BTreeMap<(u32, u32), u32> = BTreeMap::new();
    for (t, tile) in tiles.iter().enumerate() {
        for (p, poly) in tile.polys.iter().enumerate() {
            let Some(id) = index[t][p] else { continue };
            let corners: Vec<u32> = poly
                .corners
                .iter()
                .map(|&v| global_vertex[t][usize::from(v)])
                .collect();
            let n = corners.len();
            let mut neighbours = Vec::with_capacity(n);
            for (e, &nei) in poly.neighbours.iter().enumerate() {
                let (a, b) = (corners[e], corners[(e + 1) % n]);
                neighbours.push(if nei & EXT_LINK != 0 {
                    portals.insert((a, b), id);
                    None
                } else if nei == 0 {
                    None
                } else {
                    let q = usize::from(nei - 1);
                    if q >= tile.polys.len() {
                        return Err(corrupt(format!(
                            "tile {t} polygon {p} names neighbour {q} of {}",
                            tile.polys.len()
                        )));
                    }
                    index[t][q]
                });
            }
            let first = detail.len() as u32;
            detail.extend_from_slice(&tile.detail[p]);
            polygons.push(Polygon {
                vertices: corners,
                neighbours,
                island: 0,
                area: 0.0,
                detail: first..detail.len() as u32,
                aabb: Aabb::EMPTY,
            });
        }
    }
    // Join portals: edge (a, b) of one polygon meets (b, a) of another.
    for (pi, p) in polygons.iter_mut().enumerate() {
        let n = p.vertices.len();
        for e in 0..n {
            let (a, b) = (p.vertices[e], p.vertices[(e + 1) % n]);
            let mine = portals.get(&(a, b)) == Some(&(pi as u32));
            if p.neighbours[e].is_none()
                && mine
                && let Some(&q) = portals.get(&(b, a))
            {
                p.neighbours[e] = Some(q);
            }
        }
    }
    // A neighbour dropped above leaves a wall; one that does not name the
    // polygon back (a damaged file) does too, rather than a one-way door.
    let snapshot: Vec<(Vec<u32>, Vec<Option<u32>>)> = polygons
        .iter()
        .map(|p| (p.vertices.clone(), p.neighbours.clone()))
        .collect();
    for (pi, p) in polygons.iter_mut().enumerate() {
        let n = p.vertices.len();
        for e in 0..n {
            let Some(q) = p.neighbours[e] else { continue };
            let (a, b) = (p.vertices[e], p.vertices[(e + 1) % n]);
            let (qv, qn) = &snapshot[q as usize];
            let m = qv.len();
            let back =
                (0..m).any(|f| qn[f] == Some(pi as u32) && qv[f] == b && qv[(f + 1) % m] == a);
            if !back {
                p.neighbours[e] = None;
            }
        }
    }
    let first = &tiles[0];
    let mut settings = NavMeshSettings::objectnav();
    settings.agent_height = first.walkable[0];
    settings.agent_radius = first.walkable[1];
    settings.agent_max_climb = first.walkable[2];
    if first.cell_size > 0.0 {
        settings.cell_size = first.cell_size;
    }
    settings
        .validate()
        .map_err(|e| corrupt(format!("its agent settings are not valid: {e}")))?;
    NavMesh::checked(settings, vertices, polygons, detail)
}

impl NavMesh {
    /// Writes the navmesh as Habitat's `.navmesh`: one Detour tile (version
    /// 7) in a navmesh set (version 1), the layout [`NavMesh::from_detour`]
    /// reads. Links are reserved as Detour's `dtCreateNavMeshData` reserves
    /// them (one per edge), there is no BV tree (Detour then scans the
    /// tile's polygons), and each detail triangle's corners that are not
    /// polygon corners are written as detail vertices. Fails when the mesh
    /// exceeds what one tile can index (65,535 vertices, 255 detail
    /// corners per polygon).
    ///
    /// ```
    /// use homeseek_geometry::procgen::{generate_home, HomeParams};
    /// use homeseek_nav::{NavMesh, NavMeshSettings};
    /// let scene = generate_home(&HomeParams::default(), 1).unwrap();
    /// let nav = NavMesh::build(&scene.mesh, &NavMeshSettings::objectnav()).unwrap();
    /// let back = NavMesh::from_detour(&nav.to_detour().unwrap()).unwrap();
    /// assert_eq!(back.polygons().len(), nav.polygons().len());
    /// ```
    pub fn to_detour(&self) -> Result<Vec<u8>, NavError> {
        let (verts, polys) = (self.vertices(), self.polygons());
        if verts.len() > usize::from(u16::MAX) {
            return Err(corrupt(format!(
                "{} vertices: a Detour tile indexes at most 65,535",
                verts.len()
            )));
        }
        // Detail vertices: every detail corner that is not a polygon corner.
        let mut detail_meshes = Vec::with_capacity(polys.len());
        let mut detail_verts: Vec<Point3> = Vec::new();
        let mut detail_tris: Vec<[u8; 4]> = Vec::new();
        for (pi, p) in polys.iter().enumerate() {
            let corners: Vec<Point3> = p.vertices.iter().map(|&v| verts[v as usize]).collect();
            let (vbase, tbase) = (detail_verts.len(), detail_tris.len());
            let mut extra: Vec<Point3> = Vec::new();
            for t in &self.detail_triangles()[p.detail.start as usize..p.detail.end as usize] {
                let mut tri = [0u8; 4];
                for (k, q) in t.iter().enumerate() {
                    let bits = |a: &Point3| [a.x.to_bits(), a.y.to_bits(), a.z.to_bits()];
                    let idx = match corners.iter().position(|c| bits(c) == bits(q)) {
                        Some(i) => i,
                        None => match extra.iter().position(|c| bits(c) == bits(q)) {
                            Some(i) => corners.len() + i,
                            None => {
                                extra.push(*q);
                                corners.len() + extra.len() - 1
                            }
                        },
                    };
                    tri[k] = u8::try_from(idx).map_err(|_| {
                        corrupt(format!("polygon {pi} has over 255 detail corners"))
                    })?;
                }
                detail_tris.push(tri);
            }
            detail_verts.extend_from_slice(&extra);
            detail_meshes.push((vbase, tbase, extra.len(), detail_tris.len() - tbase));
        }
        let edges: usize = polys.iter().map(|p| p.vertices.len()).sum();
        let s = self.settings();
        let b = self.bounds();
        let mut tile = Vec::new();
        let put_u32 = |o: &mut Vec<u8>, v: u32| o.extend_from_slice(&v.to_le_bytes());
        let put_f32 = |o: &mut Vec<u8>, v: f32| o.extend_from_slice(&v.to_le_bytes());
        for v in [TILE_MAGIC, TILE_VERSION, 0, 0, 0, 0] {
            put_u32(&mut tile, v);
        }
        for v in [
            polys.len(),
            verts.len(),
            edges,
            polys.len(),
            detail_verts.len(),
            detail_tris.len(),
            0,
            0,
            polys.len(),
        ] {
            put_u32(&mut tile, v as u32);
        }
        for v in [s.agent_height, s.agent_radius, s.agent_max_climb] {
            put_f32(&mut tile, v);
        }
        for v in [
            b.min.x,
            b.min.y,
            b.min.z,
            b.max.x,
            b.max.y,
            b.max.z,
            1.0 / s.cell_size,
        ] {
            put_f32(&mut tile, v);
        }
        for v in verts {
            for c in [v.x, v.y, v.z] {
                put_f32(&mut tile, c);
            }
        }
        for p in polys {
            put_u32(&mut tile, u32::MAX); // no link yet: Detour links on load
            let mut c = [0u16; VERTS_PER_POLYGON];
            let mut n = [0u16; VERTS_PER_POLYGON];
            for (k, &v) in p.vertices.iter().enumerate().take(VERTS_PER_POLYGON) {
                c[k] = v as u16;
                n[k] = p.neighbours[k].map_or(0, |q| q as u16 + 1);
            }
            for x in c.iter().chain(&n).chain([&1u16]) {
                tile.extend_from_slice(&x.to_le_bytes());
            }
            tile.push(p.vertices.len() as u8);
            tile.push(0); // area 0, a ground polygon
        }
        tile.resize(tile.len() + edges * LINK_BYTES, 0);
        for (vb, tb, vc, tc) in detail_meshes {
            put_u32(&mut tile, vb as u32);
            put_u32(&mut tile, tb as u32);
            tile.extend_from_slice(&[vc as u8, tc as u8, 0, 0]);
        }
        for v in &detail_verts {
            for c in [v.x, v.y, v.z] {
                put_f32(&mut tile, c);
            }
        }
        for t in &detail_tris {
            tile.extend_from_slice(t);
        }
        tile.resize(tile.len().next_multiple_of(4), 0);
        // The set: one tile, whose reference is Detour's for tile 0 with
        // salt 1 (salt above the tile and polygon bits).
        let poly_bits = (polys.len().max(1) as u32)
            .next_power_of_two()
            .trailing_zeros();
        let tile_ref = 1u32.checked_shl(poly_bits).unwrap_or(0);
        let mut out = Vec::with_capacity(tile.len() + 48);
        for v in [SET_MAGIC, SET_VERSION, 1] {
            put_u32(&mut out, v);
        }
        for v in [
            b.min.x,
            b.min.y,
            b.min.z,
            b.max.x - b.min.x,
            b.max.z - b.min.z,
        ] {
            put_f32(&mut out, v);
        }
        put_u32(&mut out, 1);
        put_u32(&mut out, polys.len() as u32);
        put_u32(&mut out, tile_ref);
        put_u32(&mut out, tile.len() as u32);
        out.extend_from_slice(&tile);
        Ok(out)
    }
}
