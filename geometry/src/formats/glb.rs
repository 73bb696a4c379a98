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

use std::collections::HashMap;
use std::ops::Range;
use std::string::String;

use super::{FormatError, ImportedMesh, LoadLimits};
use crate::math::Point3;
use crate::scene::Scene;

const SRC: &str = "<glb>";

/// What makes two primitives share vertices: the node (its transform) and
/// the position, colour and UV accessors (or the material, without colours).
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

fn instance_from_extras(extras: &gltf::json::Extras) -> Option<u32> {
    let raw = extras.as_ref()?;
    let v: serde_json::Value = serde_json::from_str(raw.get()).ok()?;
    v.get("homeseek_instance_id")?
        .as_u64()
        .and_then(|i| u32::try_from(i).ok())
}

/// Checks that an accessor's bytes lie inside its buffer before anything reads them.
fn check_accessor(
    a: &gltf::Accessor<'_>,
    buffers: &[Vec<u8>],
    what: &str,
) -> Result<(), FormatError> {
    let err = |m: String| Err(FormatError::new(SRC, m));
    if a.sparse().is_some() {
        return err(format!(
            "{what} accessor {} is sparse, which homeseek does not read",
            a.index()
        ));
    }
    let Some(view) = a.view() else {
        return err(format!("{what} accessor {} has no buffer view", a.index()));
    };
    let buf = &buffers[view.buffer().index()];
    let view_end = view.offset().checked_add(view.length());
    if view_end.is_none_or(|e| e > buf.len()) {
        return err(format!(
            "buffer view {} runs past the end of its {}-byte buffer",
            view.index(),
            buf.len()
        ));
    }
    let elem = a.size();
    let stride = view.stride().unwrap_or(elem).max(elem);
    if a.count() > 0 {
        let need = (a.count() - 1)
            .checked_mul(stride)
            .and_then(|x| x.checked_add(elem))
            .and_then(|x| x.checked_add(a.offset()));
        if need.is_none_or(|n| n > view.length()) {
            return err(format!(
                "{what} accessor {} claims {} elements, more than its {}-byte buffer view holds",
                a.index(),
                a.count(),
                view.length()
            ));
        }
    }
    Ok(())
}

/// Reads glTF 2.0 (binary or JSON); `resolve` fetches external buffers by URI.
pub fn import_gltf(
    bytes: &[u8],
    resolve: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    limits: &LoadLimits,
) -> Result<ImportedMesh, FormatError> {
    let err = |m: String| FormatError::new(SRC, m);
    let g = gltf::Gltf::from_slice(bytes)
        .map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
    let mut buffers = Vec::new();
    for b in g.document.buffers() {
        let data = match b.source() {
            gltf::buffer::Source::Bin => g
                .blob
                .clone()
                .ok_or_else(|| err("buffer 0 refers to a missing BIN chunk".into()))?,
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => {
                return Err(err(
                    "embedded data: URIs are not supported; convert to .glb".into(),
                ));
            }
            gltf::buffer::Source::Uri(uri) => resolve(uri).map_err(err)?,
        };
        if data.len() < b.length() {
            return Err(err(format!(
                "buffer {} declares {} bytes but has {}",
                b.index(),
                b.length(),
                data.len()
            )));
        }
        buffers.push(data);
    }
    let mut out = ImportedMesh::default();
    let mut uvs: Vec<Option<[f32; 2]>> = Vec::new();
    let mut shared: HashMap<VertexSource, u32> = HashMap::new();
    let roots: Vec<gltf::Node<'_>> = match g
        .document
        .default_scene()
        .or_else(|| g.document.scenes().next())
    {
        Some(s) => s.nodes().collect(),
        None => g.document.nodes().collect(),
    };
    let mut stack: Vec<(gltf::Node<'_>, nalgebra::Matrix4<f32>, usize)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, nalgebra::Matrix4::identity(), 0))
        .collect();
    while let Some((node, parent, depth)) = stack.pop() {
        if depth > 64 {
            return Err(err("node hierarchy is deeper than 64 levels".into()));
        }
        let local = nalgebra::Matrix4::from_column_slice(node.transform().matrix().as_flattened());
        let world = parent * local;
        if !world.iter().all(|v| v.is_finite()) {
            return Err(err(format!(
                "node {} has a non-finite transform",
                node.index()
            )));
        }
        let identity = world == nalgebra::Matrix4::identity();
        let first = out.mesh.num_triangles();
        if let Some(mesh) = node.mesh() {
            for prim in mesh.primitives() {
                use gltf::mesh::Mode;
                let mode = prim.mode();
                if !matches!(
                    mode,
                    Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan
                ) {
                    continue;
                }
                let pos_acc = prim.get(&gltf::Semantic::Positions).ok_or_else(|| {
                    err(format!(
                        "mesh {} primitive {} has no POSITION",
                        mesh.index(),
                        prim.index()
                    ))
                })?;
                check_accessor(&pos_acc, &buffers, "POSITION")?;
                let col_acc = prim.get(&gltf::Semantic::Colors(0));
                if let Some(a) = &col_acc {
                    check_accessor(a, &buffers, "COLOR_0")?;
                }
                let uv_acc = prim.get(&gltf::Semantic::TexCoords(0));
                if let Some(a) = &uv_acc {
                    check_accessor(a, &buffers, "TEXCOORD_0")?;
                }
                if let Some(a) = prim.indices() {
                    check_accessor(&a, &buffers, "index")?;
                }
                let nv = pos_acc.count();
                if out.mesh.num_vertices() + nv > limits.max_vertices {
                    return Err(err(format!("more than {} vertices", limits.max_vertices)));
                }
                let reader = prim.reader(|b| buffers.get(b.index()).map(|v| v.as_slice()));
                let material_color = {
                    let f = prim.material().pbr_metallic_roughness().base_color_factor();
                    f.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8)
                };
                let key = (
                    node.index(),
                    pos_acc.index(),
                    col_acc.as_ref().map(|a| a.index()),
                    uv_acc.as_ref().map(|a| a.index()),
                    if col_acc.is_none() {
                        prim.material().index()
                    } else {
                        None
                    },
                );
                let base = match shared.get(&key) {
                    Some(&b) => b,
                    None => {
                        let b = out.mesh.num_vertices() as u32;
                        let positions = reader
                            .read_positions()
                            .ok_or_else(|| err("unreadable POSITION".into()))?;
                        for p in positions {
                            let p = Point3::from(p);
                            let p = if identity {
                                p
                            } else {
                                world.transform_point(&p)
                            };
                            out.mesh.positions.push(p);
                        }
                        match reader.read_colors(0) {
                            Some(c) => out.mesh.colors.extend(c.into_rgba_u8()),
                            None => out
                                .mesh
                                .colors
                                .extend(std::iter::repeat_n(material_color, nv)),
                        }
                        if out.mesh.colors.len() != out.mesh.positions.len() {
                            return Err(err("COLOR_0 and POSITION counts differ".into()));
                        }
                        match reader.read_tex_coords(0) {
                            Some(t) => uvs.extend(t.into_f32().map(Some)),
                            None => uvs.extend(std::iter::repeat_n(None, nv)),
                        }
                        if uvs.len() != out.mesh.positions.len() {
                            return Err(err("TEXCOORD_0 and POSITION counts differ".into()));
                        }
                        shared.insert(key, b);
                        b
                    }
                };
                let idx: Vec<u32> = match reader.read_indices() {
                    Some(i) => i.into_u32().collect(),
                    None => (0..nv as u32).collect(),
                };
                let tris: Vec<[u32; 3]> = match mode {
                    Mode::Triangles => idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                    Mode::TriangleStrip => (2..idx.len())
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
                if out.mesh.num_triangles() + tris.len() > limits.max_triangles {
                    return Err(err(format!("more than {} triangles", limits.max_triangles)));
                }
                if let Some(bad) = idx.iter().find(|&&i| i as usize >= nv) {
                    return Err(err(format!(
                        "mesh {} primitive {} uses vertex {bad} but has {nv} vertices",
                        mesh.index(),
                        prim.index()
                    )));
                }
                let instance = instance_from_extras(prim.extras())
                    .or_else(|| instance_from_extras(node.extras()))
                    .unwrap_or(0);
                for t in tris {
                    out.mesh.push_triangle(t.map(|i| i + base), instance);
                }
            }
        }
        let range: Range<usize> = first..out.mesh.num_triangles();
        if !range.is_empty() {
            out.parts.push((
                node.name()
                    .map(String::from)
                    .unwrap_or_else(|| format!("node_{}", node.index())),
                range,
            ));
        }
        for child in node.children().collect::<Vec<_>>().into_iter().rev() {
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
