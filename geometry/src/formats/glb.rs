//! glTF 2.0 (GLB) export and import.
//!
//! Export writes one node with one mesh whose primitives share a single
//! vertex buffer (positions, `COLOR_0` as normalised `u8` RGBA, `TEXCOORD_0`
//! where present); each run of triangles with the same instance id and
//! material is one primitive carrying `"extras": {"homeseek_instance_id":
//! id}`, and each distinct texture is one PNG image in the BIN chunk. Import
//! reads any glTF 2.0 triangle geometry (node transforms applied, strips and
//! fans converted, points and lines skipped since they have no surface);
//! colour is `COLOR_0` (else white) times the material's base colour
//! factor, and a material's `baseColorTexture` (PNG or JPEG, in the BIN
//! chunk, a `data:` URI or a file beside the scene; its sampler's wrap
//! modes, `texCoord` and `KHR_texture_transform`) becomes a [`Material`].
//! Each image is decoded once however many materials use it. Exporting and
//! importing a scene gives back the same mesh bit for bit.

use crate::instance::InstanceId;
use crate::texture::{Material, MaterialId, Texture, Wrap};
use std::collections::HashMap;
use std::ops::Range;
use std::string::String;
use std::sync::Arc;
use std::vec::Vec;

use super::gltf_doc::{
    Gltf, MODE_TRIANGLE_FAN, MODE_TRIANGLE_STRIP, MODE_TRIANGLES, SRC, instance_from_extras,
    local_transform, node_name,
};
use super::image::{decode_texture, encode_png};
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
        // Target 0: an image's view, which has no GPU buffer target.
        views.push(if target == 0 {
            json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len()})
        } else {
            json!({"buffer": 0, "byteOffset": offset, "byteLength": data.len(), "target": target})
        });
        views.len() - 1
    };
    let mut primitives = Vec::new();
    let mut materials = vec![
        json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0], "metallicFactor": 0.0, "roughnessFactor": 1.0}}),
    ];
    let (mut images, mut textures, mut samplers) = (Vec::new(), Vec::new(), Vec::new());
    let mut uses_transform = false;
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
        let material_of = |t: usize| {
            m.triangle_materials
                .get(t)
                .copied()
                .unwrap_or(MaterialId::NONE)
        };
        let mut start = 0;
        while start < m.num_triangles() {
            let id = m.triangle_instances[start];
            let mat = material_of(start);
            let mut end = start + 1;
            while end < m.num_triangles()
                && m.triangle_instances[end] == id
                && material_of(end) == mat
            {
                end += 1;
            }
            accessors.push(
                json!({"bufferView": iv, "byteOffset": start * 12, "componentType": 5125,
                "count": (end - start) * 3, "type": "SCALAR"}),
            );
            // glTF material 0 is plain white; material k + 1 is the mesh's k.
            let material = mat.index().map_or(0, |k| k + 1);
            primitives.push(
                json!({"attributes": attributes, "indices": accessors.len() - 1, "mode": 4,
                "material": material, "extras": {"homeseek_instance_id": id}}),
            );
            start = end;
        }
        // Each distinct texture once, as a PNG in the BIN chunk.
        let mut image_of: Vec<(*const Texture, usize)> = Vec::new();
        for (k, mat) in m.materials.iter().enumerate() {
            let ptr = Arc::as_ptr(&mat.texture);
            let image = match image_of.iter().find(|(p, _)| *p == ptr) {
                Some(&(_, i)) => i,
                None => {
                    let v = push_view(&mut bin, &encode_png(&mat.texture), 0);
                    images.push(json!({"bufferView": v, "mimeType": "image/png"}));
                    image_of.push((ptr, images.len() - 1));
                    images.len() - 1
                }
            };
            let wrap = |w: Wrap| match w {
                Wrap::Repeat => 10497,
                Wrap::ClampToEdge => 33071,
                Wrap::MirroredRepeat => 33648,
            };
            samplers.push(
                json!({"wrapS": wrap(mat.wrap[0]), "wrapT": wrap(mat.wrap[1]),
                "magFilter": 9729, "minFilter": 9987}),
            );
            textures.push(json!({"source": image, "sampler": k}));
            let mut info = json!({"index": k});
            if !mat.transform.is_identity() {
                let t = &mat.transform;
                info["extensions"] = json!({"KHR_texture_transform": {
                    "offset": t.offset, "rotation": t.rotation, "scale": t.scale}});
                uses_transform = true;
            }
            materials.push(
                json!({"pbrMetallicRoughness": {"baseColorFactor": [1.0, 1.0, 1.0, 1.0],
                "baseColorTexture": info, "metallicFactor": 0.0, "roughnessFactor": 1.0}}),
            );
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
        "materials": materials,
    });
    if !images.is_empty() {
        doc["images"] = json!(images);
        doc["textures"] = json!(textures);
        doc["samplers"] = json!(samplers);
    }
    if uses_transform {
        doc["extensionsUsed"] = json!(["KHR_texture_transform"]);
    }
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
    // Each glTF material and image is made once, however many primitives
    // use it: textures are shared, not copied.
    // Every textured glTF material becomes a Material, in document order
    // (so an exported mesh comes back with the same ids); each image is
    // decoded once however many materials use it.
    let mut materials: HashMap<usize, (MaterialId, usize)> = HashMap::new();
    let mut textures: HashMap<usize, Arc<Texture>> = HashMap::new();
    for m in 0..g.doc.materials.len() {
        let Some(t) = g.base_color_texture(m)? else {
            continue;
        };
        let texture = match textures.get(&t.image) {
            Some(tex) => Arc::clone(tex),
            None => {
                let bytes = g.image_bytes(t.image, resolve)?;
                let what = format!("{SRC} image {}", t.image);
                let tex = Arc::new(decode_texture(&bytes, &what, limits)?);
                textures.insert(t.image, Arc::clone(&tex));
                tex
            }
        };
        out.mesh.materials.push(Material {
            texture,
            wrap: t.wrap,
            transform: t.transform,
        });
        let id = MaterialId(out.mesh.materials.len() as u32 - 1);
        materials.insert(m, (id, t.tex_coord));
    }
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
                let factor = g.material_factor(prim)?;
                let white = factor == [1.0; 4];
                let texture = prim.material.and_then(|m| materials.get(&m)).copied();
                let uv_name = format!("TEXCOORD_{}", texture.map_or(0, |t| t.1));
                let uv = prim.attributes.get(&uv_name).copied();
                if texture.is_some() && uv.is_none() {
                    return Err(err(format!(
                        "mesh {mi} primitive {pi} is textured but has no {uv_name}"
                    )));
                }
                let material = texture.map_or(MaterialId::NONE, |t| t.0);
                let nv = g.count(pos, "POSITION")?;
                if out.mesh.num_vertices().saturating_add(nv) > limits.max_vertices {
                    return Err(err(format!("more than {} vertices", limits.max_vertices)));
                }
                // Vertex colours depend on the material only through its
                // factor: primitives that share accessors share vertices
                // unless their factors differ.
                let key = (
                    ni,
                    pos,
                    col,
                    uv,
                    if col.is_none() || !white {
                        prim.material
                    } else {
                        None
                    },
                );
                let base = match shared.get(&key) {
                    Some(&b) => b,
                    None => {
                        let b = out.mesh.num_vertices() as u32;
                        for p in g.positions(pos)? {
                            let p = Point3::from(p);
                            let p = if identity {
                                p
                            } else {
                                world.transform_point(&p)
                            };
                            out.mesh.positions.push(p);
                        }
                        let factor_bytes =
                            factor.map(|c| (c.clamp(0.0, 1.0) * 255.0).round() as u8);
                        match col {
                            Some(c) if white => out.mesh.colors.extend(g.colors(c)?),
                            Some(c) => out.mesh.colors.extend(g.colors(c)?.into_iter().map(|v| {
                                [0, 1, 2, 3].map(|k| {
                                    (f32::from(v[k]) * factor[k].clamp(0.0, 1.0)).round() as u8
                                })
                            })),
                            None => out
                                .mesh
                                .colors
                                .extend(std::iter::repeat_n(factor_bytes, nv)),
                        }
                        if out.mesh.colors.len() != out.mesh.positions.len() {
                            return Err(err("COLOR_0 and POSITION counts differ".into()));
                        }
                        match uv {
                            Some(t) => uvs.extend(g.tex_coords(t, &uv_name)?.into_iter().map(Some)),
                            None => uvs.extend(std::iter::repeat_n(None, nv)),
                        }
                        if uvs.len() != out.mesh.positions.len() {
                            return Err(err(format!("{uv_name} and POSITION counts differ")));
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
                    out.mesh
                        .push_textured_triangle(t.map(|i| i + base), instance, material);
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
    if !out.mesh.materials.is_empty() {
        // Textured triangles read real coordinates; the rest never read theirs.
        out.mesh.uvs = Some(uvs.into_iter().map(|t| t.unwrap_or([0.0, 0.0])).collect());
    } else if !uvs.is_empty() && uvs.iter().all(Option::is_some) {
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
