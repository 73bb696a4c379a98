//! glTF 2.0 (GLB) export and import.
//!
//! Export writes one node with one mesh whose primitives share a single
//! vertex buffer (positions, `COLOR_0` as normalised `u8` RGBA, `TEXCOORD_0`
//! where present); each run of triangles with the same instance id is one
//! primitive carrying `"extras": {"homeseek_instance_id": id}`. Import reads
//! any glTF 2.0 triangle geometry (node transforms applied, strips and fans
//! converted, points and lines skipped since they have no surface); colour
//! comes from `COLOR_0`, else the material's base colour factor (textures are
//! not decoded). Exporting and importing a scene gives back the same mesh bit
//! for bit.

use crate::instance::InstanceId;
use std::collections::HashMap;
use std::ops::Range;
use std::string::String;
use std::vec::Vec;

use super::gltf_doc::{
    Gltf, MODE_TRIANGLE_FAN, MODE_TRIANGLE_STRIP, MODE_TRIANGLES, SRC, instance_from_extras,
    local_transform, node_name,
};
use super::{FormatError, ImportedMesh, LoadLimits};
use crate::math::Point3;
use crate::scene::Scene;

/// What makes two primitives share vertices: the node (its transform) and
/// the position, colour and UV accessors (or the material, without colours).
/// The key's material is `None` for primitives without one.
type VertexSource = (usize, usize, Option<usize>, Option<usize>, Option<usize>);

/// Serialises the scene's mesh as a GLB file.
pub fn export_glb(scene: &Scene) -> Vec<u8> {
    use serde_json::json;
    let m = &scene.mesh;
    let mut bin: Vec<u8> = Vec::new();
    let mut views = Vec::new();
    let mut accessors = Vec::new();
    let mut push_view = |bin: &mut Vec<u8>, data: &[u8], target: u32| {
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let offset = bin.len();
        bin.extend_from_slice(data);
        views.push(
            json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len(), "target": target}),
        );
        views.len() - 1
    };
    let mut primitives = Vec::new();
    if !m.is_empty() {
        let pos: Vec<u8> = m
            .positions
            .iter()
            .flat_map(|p| [p.x, p.y, p.z])
            .flat_map(f32::to_le_bytes)
            .collect();
        let b = m.aabb();
        let v = push_view(&mut bin, &pos, 34962);
        accessors.push(json!({"bufferView": v, "componentType": 5126, "count": m.num_vertices(), "type": "VEC3",
            "min": [b.min.x, b.min.y, b.min.z], "max": [b.max.x, b.max.y, b.max.z]}));
        let col: Vec<u8> = m.colors.iter().flatten().copied().collect();
        let v = push_view(&mut bin, &col, 34962);
        accessors.push(json!({"bufferView": v, "componentType": 5121, "normalized": true, "count": m.num_vertices(), "type": "VEC4"}));
        let mut attributes = json!({"POSITION": 0, "COLOR_0": 1});
        if let Some(uv) = &m.uvs {
            let data: Vec<u8> = uv.iter().flatten().flat_map(|f| f.to_le_bytes()).collect();
            let v = push_view(&mut bin, &data, 34962);
            accessors.push(json!({"bufferView": v, "componentType": 5126, "count": m.num_vertices(), "type": "VEC2"}));
            attributes["TEXCOORD_0"] = json!(accessors.len() - 1);
        }
        let idx: Vec<u8> = m
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        let iv = push_view(&mut bin, &idx, 34963);
        let mut start = 0;
        while start < m.num_triangles() {
            let id = m.triangle_instances[start];
            let mut end = start + 1;
            while end < m.num_triangles() && m.triangle_instances[end] == id {
                end += 1;
            }
            accessors.push(
                json!({"bufferView": iv, "byteOffset": start * 12, "componentType": 5125,
                "count": (end - start) * 3, "type": "SCALAR"}),
            );
            primitives.push(
                json!({"attributes": attributes, "indices": accessors.len() - 1, "mode": 4,
                "material": 0, "extras": {"homeseek_instance_id": id}}),
            );
            start = end;
        }
    }
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let mut doc = json!({
        "asset": {"version": "2.0", "generator": "homeseek"},
        "scene": 0,
        "scenes": [{"name": scene.name, "nodes": [0]}],
        "nodes": [{"name": scene.name}],
        "materials": [{"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}],
    });
    if !primitives.is_empty() {
        doc["nodes"][0]["mesh"] = json!(0);
        doc["meshes"] = json!([{"name": scene.name, "primitives": primitives}]);
        doc["accessors"] = json!(accessors);
        doc["bufferViews"] = json!(views);
        doc["buffers"] = json!([{"byteLength": bin.len()}]);
    }
    let mut text = serde_json::to_vec(&doc).expect("a JSON value always serialises");
    while !text.len().is_multiple_of(4) {
        text.push(b' ');
    }
    let total = 12 + 8 + text.len() + if bin.is_empty() { 0 } else { 8 + bin.len() };
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(text.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&text);
    if !bin.is_empty() {
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
    }
    out
}

/// Reads a GLB (or JSON glTF whose buffers `resolve` can fetch).
pub fn import_glb(bytes: &[u8], limits: &LoadLimits) -> Result<ImportedMesh, FormatError> {
    import_gltf(
        bytes,
        &|uri: &str| {
            Err(format!(
                "external buffer {uri:?} cannot be fetched from in-memory bytes"
            ))
        },
        limits,
    )
}

/// Reads glTF 2.0 (binary or JSON); `resolve` fetches external buffers by URI.
pub fn import_gltf(
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    limits: &LoadLimits,
) -> Result<ImportedMesh, FormatError> {
    let err = |m: String| FormatError::new(SRC, m);
    let g = Gltf::parse(bytes, resolve)?;
    let mut out = ImportedMesh::default();
    let mut uvs: Vec<Option<[f32; 2]>> = Vec::new();
    let mut shared: HashMap<VertexSource, u32> = HashMap::new();
    // glTF's nodes form disjoint trees: each is visited once, so a file
    // whose nodes share children or form a cycle is refused, not expanded.
    let mut visited = vec![false; g.doc.nodes.len()];
    let mut stack: Vec<(usize, nalgebra::Matrix4<f32>, usize)> = g
        .roots()?
        .into_iter()
        .rev()
        .map(|n| (n, nalgebra::Matrix4::identity(), 0))
        .collect();
    while let Some((ni, parent, depth)) = stack.pop() {
        if depth > 64 {
            return Err(err("node hierarchy is deeper than 64 levels".into()));
        }
        let node = g.node(ni)?;
        if std::mem::replace(&mut visited[ni], true) {
            return Err(err(format!(
                "node {ni} is reached twice (a shared child or a cycle)"
            )));
        }
        let world = parent * local_transform(node);
        if !world.iter().all(|v| v.is_finite()) {
            return Err(err(format!("node {ni} has a non-finite transform")));
        }
        let identity = world == nalgebra::Matrix4::identity();
        let first = out.mesh.num_triangles();
        if let Some(mi) = node.mesh {
            let mesh = g.mesh(mi)?;
            for (pi, prim) in mesh.primitives.iter().enumerate() {
                let mode = prim.mode;
                if !matches!(
                    mode,
                    MODE_TRIANGLES | MODE_TRIANGLE_STRIP | MODE_TRIANGLE_FAN
                ) {
                    continue; // points and lines have no surface
                }
                let pos = *prim
                    .attributes
                    .get("POSITION")
                    .ok_or_else(|| err(format!("mesh {mi} primitive {pi} has no POSITION")))?;
                let col = prim.attributes.get("COLOR_0").copied();
                let uv = prim.attributes.get("TEXCOORD_0").copied();
                let nv = g.count(pos, "POSITION")?;
                if out.mesh.num_vertices().saturating_add(nv) > limits.max_vertices {
                    return Err(err(format!("more than {} vertices", limits.max_vertices)));
                }
                let key = (
                    ni,
                    pos,
                    col,
                    uv,
                    if col.is_none() { prim.material } else { None },
                );
                let base = match shared.get(&key) {
                    Some(&b) => b,
                    None => {
                        let b = out.mesh.num_vertices() as u32;
                        let material_color = g.material_color(prim)?;
                        for p in g.positions(pos)? {
                            let p = Point3::from(p);
                            let p = if identity {
                                p
                            } else {
                                world.transform_point(&p)
                            };
                            out.mesh.positions.push(p);
                        }
                        match col {
                            Some(c) => out.mesh.colors.extend(g.colors(c)?),
                            None => out
                                .mesh
                                .colors
                                .extend(std::iter::repeat_n(material_color, nv)),
                        }
                        if out.mesh.colors.len() != out.mesh.positions.len() {
                            return Err(err("COLOR_0 and POSITION counts differ".into()));
                        }
                        match uv {
                            Some(t) => uvs.extend(g.tex_coords(t)?.into_iter().map(Some)),
                            None => uvs.extend(std::iter::repeat_n(None, nv)),
                        }
                        if uvs.len() != out.mesh.positions.len() {
                            return Err(err("TEXCOORD_0 and POSITION counts differ".into()));
                        }
                        shared.insert(key, b);
                        b
                    }
                };
                let idx: Vec<u32> = match prim.indices {
                    Some(i) => g.indices(i)?,
                    None => (0..nv as u32).collect(),
                };
                let n_tris = match mode {
                    MODE_TRIANGLES => idx.len() / 3,
                    _ => idx.len().saturating_sub(2),
                };
                if out.mesh.num_triangles().saturating_add(n_tris) > limits.max_triangles {
                    return Err(err(format!("more than {} triangles", limits.max_triangles)));
                }
                if let Some(bad) = idx.iter().find(|&&i| i as usize >= nv) {
                    return Err(err(format!(
                        "mesh {mi} primitive {pi} uses vertex {bad} but has {nv} vertices"
                    )));
                }
                let tris: Vec<[u32; 3]> = match mode {
                    MODE_TRIANGLES => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                    MODE_TRIANGLE_STRIP => (2..idx.len())
                        .map(|i| {
                            if i % 2 == 0 {
                                [idx[i - 2], idx[i - 1], idx[i]]
                            } else {
                                [idx[i - 1], idx[i - 2], idx[i]]
                            }
                        })
                        .collect(),
                    _ => (2..idx.len())
                        .map(|i| [idx[0], idx[i - 1], idx[i]])
                        .collect(),
                };
                let instance = instance_from_extras(&prim.extras)
                    .or_else(|| instance_from_extras(&node.extras))
                    .map_or(InstanceId::NONE, InstanceId);
                for t in tris {
                    out.mesh.push_triangle(t.map(|i| i + base), instance);
                }
            }
        }
        let range: Range<usize> = first..out.mesh.num_triangles();
        if !range.is_empty() {
            out.parts.push((node_name(node, ni), range));
        }
        for &child in node.children.iter().rev() {
            stack.push((child, world, depth + 1));
        }
    }
    if !uvs.is_empty() && uvs.iter().all(Option::is_some) {
        out.mesh.uvs = Some(uvs.into_iter().flatten().collect());
    }
    finish(out, SRC)
}

/// Final checks shared by the importers: finite positions, valid indices.
pub(crate) fn finish(out: ImportedMesh, src: &str) -> Result<ImportedMesh, FormatError> {
    out.mesh
        .validate()
        .map_err(|e| FormatError::new(src, e.to_string()))?;
    Ok(out)
}
