//! Wavefront OBJ import (through `tobj`), with MTL diffuse colours.
//!
//! Faces are triangulated; each OBJ object (`o`/`g`) becomes one named part
//! that the semantic sidecar can refer to. Colour comes from per-vertex
//! colours when the file has them, else the material's diffuse colour, else
//! mid grey. OBJ carries no instance ids: they come from the sidecar.

use std::io::BufReader;

use super::{FormatError, ImportedMesh, LoadLimits};
use crate::math::Point3;

const SRC: &str = "<obj>";

fn to_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// Reads OBJ bytes; `load_mtl` fetches a material library by the name the
/// file gives (returning `None` leaves those materials grey).
pub fn import_obj(
    bytes: &[u8],
    load_mtl: &dyn Fn(&str) -> Option<Vec<u8>>,
    limits: &LoadLimits,
) -> Result<ImportedMesh, FormatError> {
    let err = |m: String| FormatError::new(SRC, m);
    if std::str::from_utf8(bytes).is_err() {
        return Err(err("is not UTF-8 text, so not an OBJ file".into()));
    }
    // OBJ lines cost at least 8 bytes per vertex ("v 0 0 0\n"): a cheap
    // upper bound before tobj allocates anything.
    if bytes.len() / 8 > limits.max_vertices.saturating_mul(4) {
        return Err(err(format!(
            "too large for the {}-vertex limit",
            limits.max_vertices
        )));
    }
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ..Default::default()
    };
    let (models, materials) = tobj::load_obj_buf(&mut BufReader::new(bytes), &opts, |p| {
        let name = p.to_string_lossy();
        match load_mtl(&name) {
            Some(data) => tobj::load_mtl_buf(&mut BufReader::new(data.as_slice())),
            None => Err(tobj::LoadError::OpenFileFailed),
        }
    })
    .map_err(|e| err(format!("malformed OBJ: {e}")))?;
    let materials = materials.unwrap_or_default();
    let mut out = ImportedMesh::default();
    for m in models {
        let mesh = &m.mesh;
        if mesh.positions.len() % 3 != 0 || mesh.indices.len() % 3 != 0 {
            return Err(err(format!(
                "object {:?} has a partial vertex or face",
                m.name
            )));
        }
        let nv = mesh.positions.len() / 3;
        if out.mesh.num_vertices() + nv > limits.max_vertices {
            return Err(err(format!("more than {} vertices", limits.max_vertices)));
        }
        if out.mesh.num_triangles() + mesh.indices.len() / 3 > limits.max_triangles {
            return Err(err(format!("more than {} triangles", limits.max_triangles)));
        }
        let diffuse = mesh
            .material_id
            .and_then(|i| materials.get(i))
            .and_then(|mat| mat.diffuse)
            .map(|d| [to_u8(d[0]), to_u8(d[1]), to_u8(d[2]), 255])
            .unwrap_or([128, 128, 128, 255]);
        let base = out.mesh.num_vertices() as u32;
        let has_colors = mesh.vertex_color.len() == mesh.positions.len();
        for (i, p) in mesh.positions.chunks_exact(3).enumerate() {
            let c = if has_colors {
                let c = &mesh.vertex_color[3 * i..3 * i + 3];
                [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]
            } else {
                diffuse
            };
            out.mesh.push_vertex(Point3::new(p[0], p[1], p[2]), c);
        }
        let first = out.mesh.num_triangles();
        for t in mesh.indices.chunks_exact(3) {
            if let Some(bad) = t.iter().find(|&&i| i as usize >= nv) {
                return Err(err(format!(
                    "object {:?} uses vertex {bad} but has {nv}",
                    m.name
                )));
            }
            out.mesh
                .push_triangle([t[0] + base, t[1] + base, t[2] + base], 0);
        }
        out.parts
            .push((m.name.clone(), first..out.mesh.num_triangles()));
    }
    super::glb::finish(out, SRC)
}
