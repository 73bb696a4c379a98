//! The homeseek navmesh format (`.hsnav`) and OBJ export.
//!
//! Little-endian binary, version 1:
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `b"HSNAVMSH"` |
//! | 4 | `u32` version (1) |
//! | 52 | settings: 12 `f32` (cell size, cell height, agent height, radius, max climb, max slope, region min size, region merge size, edge max length, edge max error, detail sample distance, detail sample max error) and `u32` verts per polygon |
//! | 12 | `u32` counts: vertices `V`, polygons `P`, detail triangles `T` |
//! | 12 V | vertices, 3 `f32` each (x, y, z) |
//! | per polygon | `u32` corner count `k` (3 to 6), `k` `u32` vertex indices, `k` `u32` neighbours (`u32::MAX`: wall), `u32` first detail triangle, `u32` detail triangle count |
//! | 36 T | detail triangles, 9 `f32` each |
//!
//! Islands, bounds, the point index and the visibility graph are derived on
//! load, so a file can never disagree with them. Loading checks every count
//! against the bytes present and every index against its table before it
//! allocates or uses anything.

use alloc::format;
use alloc::string::String;
use alloc::vec::Vec;
use core::fmt::Write as _;

use homeseek_geometry::{Aabb, Point3};

use crate::error::NavError;
use crate::navmesh::NavMesh;
use crate::polymesh::Polygon;
use crate::settings::NavMeshSettings;

const MAGIC: &[u8; 8] = b"HSNAVMSH";
/// The largest extent (m) along any axis of a navmesh this build loads:
/// far beyond any building, small enough that derived tables stay small.
pub const MAX_EXTENT: f32 = 4096.0;
/// The format version this build writes and reads.
pub const VERSION: u32 = 1;

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl Reader<'_> {
    fn take(&mut self, n: usize, what: &str) -> Result<&[u8], NavError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len());
        let Some(end) = end else {
            return Err(NavError::Corrupt(format!(
                "truncated at byte {} while reading {what}",
                self.at
            )));
        };
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }
    fn u32(&mut self, what: &str) -> Result<u32, NavError> {
        Ok(u32::from_le_bytes(
            self.take(4, what)?.try_into().expect("4 bytes"),
        ))
    }
    fn f32(&mut self, what: &str) -> Result<f32, NavError> {
        let v = f32::from_le_bytes(self.take(4, what)?.try_into().expect("4 bytes"));
        if v.is_finite() {
            Ok(v)
        } else {
            Err(NavError::Corrupt(format!("{what} is not finite")))
        }
    }
}

impl NavMesh {
    /// Serialises the navmesh in the `.hsnav` format.
    pub fn to_bytes(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let f = |out: &mut Vec<u8>, v: f32| out.extend_from_slice(&v.to_le_bytes());
        let u = |out: &mut Vec<u8>, v: u32| out.extend_from_slice(&v.to_le_bytes());
        out.extend_from_slice(MAGIC);
        u(&mut out, VERSION);
        let s = &self.settings;
        for v in [
            s.cell_size,
            s.cell_height,
            s.agent_height,
            s.agent_radius,
            s.agent_max_climb,
            s.agent_max_slope,
            s.region_min_size,
            s.region_merge_size,
            s.edge_max_len,
            s.edge_max_error,
            s.detail_sample_dist,
            s.detail_sample_max_error,
        ] {
            f(&mut out, v);
        }
        u(&mut out, s.verts_per_poly as u32);
        u(&mut out, self.vertices.len() as u32);
        u(&mut out, self.polygons.len() as u32);
        u(&mut out, self.detail.len() as u32);
        for p in &self.vertices {
            for v in [p.x, p.y, p.z] {
                f(&mut out, v);
            }
        }
        for p in &self.polygons {
            u(&mut out, p.vertices.len() as u32);
            for &v in &p.vertices {
                u(&mut out, v);
            }
            for n in &p.neighbours {
                u(&mut out, n.unwrap_or(u32::MAX));
            }
            u(&mut out, p.detail.start);
            u(&mut out, p.detail.end - p.detail.start);
        }
        for t in &self.detail {
            for p in t {
                for v in [p.x, p.y, p.z] {
                    f(&mut out, v);
                }
            }
        }
        out
    }

    /// Reads a `.hsnav` navmesh, checking it thoroughly.
    pub fn from_bytes(bytes: &[u8]) -> Result<NavMesh, NavError> {
        let mut r = Reader { bytes, at: 0 };
        if r.take(8, "the magic number")? != MAGIC {
            return Err(NavError::Corrupt(
                "not a homeseek navmesh (bad magic number)".into(),
            ));
        }
        let version = r.u32("the version")?;
        if version != VERSION {
            return Err(NavError::Corrupt(format!(
                "format version {version} is not supported (this build reads {VERSION})"
            )));
        }
        let mut vals = [0.0f32; 12];
        for v in &mut vals {
            *v = r.f32("the settings")?;
        }
        let vpp = r.u32("the settings")?;
        let settings = NavMeshSettings {
            cell_size: vals[0],
            cell_height: vals[1],
            agent_height: vals[2],
            agent_radius: vals[3],
            agent_max_climb: vals[4],
            agent_max_slope: vals[5],
            region_min_size: vals[6],
            region_merge_size: vals[7],
            edge_max_len: vals[8],
            edge_max_error: vals[9],
            detail_sample_dist: vals[10],
            detail_sample_max_error: vals[11],
            verts_per_poly: vpp.min(u16::MAX as u32) as u16,
        };
        settings
            .validate()
            .map_err(|e| NavError::Corrupt(format!("{e}")))?;
        let (nv, np, nt) = (
            r.u32("counts")? as usize,
            r.u32("counts")? as usize,
            r.u32("counts")? as usize,
        );
        // Every vertex takes 12 bytes, every polygon at least 32, every
        // triangle 36: refuse counts the remaining bytes cannot hold.
        let rest = bytes.len() - r.at;
        if nv
            .saturating_mul(12)
            .saturating_add(np.saturating_mul(32))
            .saturating_add(nt.saturating_mul(36))
            > rest
        {
            return Err(NavError::Corrupt(format!(
                "counts ({nv} vertices, {np} polygons, {nt} triangles) exceed the {rest} bytes present"
            )));
        }
        let mut vertices = Vec::with_capacity(nv);
        for _ in 0..nv {
            vertices.push(Point3::new(
                r.f32("a vertex")?,
                r.f32("a vertex")?,
                r.f32("a vertex")?,
            ));
        }
        let mut polygons = Vec::with_capacity(np);
        for pi in 0..np {
            let k = r.u32("a polygon")? as usize;
            if !(3..=6).contains(&k) {
                return Err(NavError::Corrupt(format!(
                    "polygon {pi} has {k} corners (3 to 6 allowed)"
                )));
            }
            let mut corners = Vec::with_capacity(k);
            for _ in 0..k {
                let v = r.u32("a polygon")?;
                if v as usize >= nv {
                    return Err(NavError::Corrupt(format!(
                        "polygon {pi} uses vertex {v} of {nv}"
                    )));
                }
                corners.push(v);
            }
            let mut neighbours = Vec::with_capacity(k);
            for _ in 0..k {
                let n = r.u32("a polygon")?;
                if n != u32::MAX && n as usize >= np {
                    return Err(NavError::Corrupt(format!(
                        "polygon {pi} names neighbour {n} of {np}"
                    )));
                }
                neighbours.push((n != u32::MAX).then_some(n));
            }
            let (first, count) = (r.u32("a polygon")?, r.u32("a polygon")?);
            let end = first
                .checked_add(count)
                .filter(|&e| e as usize <= nt && count > 0);
            let Some(end) = end else {
                return Err(NavError::Corrupt(format!(
                    "polygon {pi} names detail triangles {first}+{count} of {nt}"
                )));
            };
            polygons.push(Polygon {
                vertices: corners,
                neighbours,
                island: 0,
                area: 0.0,
                detail: first..end,
                aabb: Aabb::EMPTY,
            });
        }
        let mut detail = Vec::with_capacity(nt);
        for _ in 0..nt {
            let mut t = [Point3::origin(); 3];
            for p in &mut t {
                *p = Point3::new(
                    r.f32("a detail triangle")?,
                    r.f32("a detail triangle")?,
                    r.f32("a detail triangle")?,
                );
            }
            detail.push(t);
        }
        if r.at != bytes.len() {
            return Err(NavError::Corrupt(format!(
                "{} unexpected bytes after the detail triangles",
                bytes.len() - r.at
            )));
        }
        NavMesh::checked(settings, vertices, polygons, detail)
    }

    /// Checks what every loader must before the navmesh is assembled:
    /// adjacency mutual and along shared edges, at least one polygon, and
    /// an extent that keeps derived tables small.
    pub(crate) fn checked(
        settings: NavMeshSettings,
        vertices: Vec<Point3>,
        polygons: Vec<Polygon>,
        detail: Vec<[Point3; 3]>,
    ) -> Result<NavMesh, NavError> {
        // Adjacency must be mutual and along a shared edge: the islands and
        // every path search rely on it.
        for (pi, p) in polygons.iter().enumerate() {
            let k = p.vertices.len();
            for (e, n) in p.neighbours.iter().enumerate() {
                let Some(q) = n else { continue };
                let (a, b) = (p.vertices[e], p.vertices[(e + 1) % k]);
                let q = &polygons[*q as usize];
                let back = (0..q.vertices.len()).any(|f| {
                    let m = q.vertices.len();
                    q.neighbours[f] == Some(pi as u32)
                        && q.vertices[f] == b
                        && q.vertices[(f + 1) % m] == a
                });
                if !back {
                    return Err(NavError::Corrupt(format!(
                        "polygon {pi} names polygon {} across edge {e}, which does not name it back",
                        n.unwrap_or(0)
                    )));
                }
            }
        }
        if polygons.is_empty() {
            return Err(NavError::Corrupt("the navmesh has no polygons".into()));
        }
        // Derived tables (the point index's bins) grow with the extent, so
        // a flipped exponent must fail here, not as a huge allocation.
        let bounds = vertices
            .iter()
            .chain(detail.iter().flatten())
            .fold(Aabb::EMPTY, |b, p| b.including_point(p));
        let span = bounds.max - bounds.min;
        if span.x > MAX_EXTENT || span.z > MAX_EXTENT || span.y > MAX_EXTENT {
            return Err(NavError::Corrupt(format!(
                "the navmesh spans {:.0} x {:.0} x {:.0} m, over the {MAX_EXTENT} m limit",
                span.x, span.y, span.z
            )));
        }
        Ok(NavMesh::assemble(settings, vertices, polygons, detail))
    }

    /// The polygons as a Wavefront OBJ (one face per polygon, heights at the
    /// corners), for inspection in any 3-D viewer.
    pub fn to_obj(&self) -> String {
        let mut s = String::from("# homeseek navmesh\n");
        for v in &self.vertices {
            let _ = writeln!(s, "v {} {} {}", v.x, v.y, v.z);
        }
        for (i, p) in self.polygons.iter().enumerate() {
            let _ = writeln!(s, "g island_{}_poly_{i}", p.island);
            s.push('f');
            for &v in &p.vertices {
                let _ = write!(s, " {}", v + 1);
            }
            s.push('\n');
        }
        s
    }
}
