//! The glTF 2.0 document as homeseek reads it: the GLB container, the JSON
//! subset that carries triangle geometry, and accessors read with every
//! offset, count and index checked against the bytes present.
//!
//! Nothing here trusts the file: a count sizes an allocation only after the
//! bytes it claims have been found, every index into a table is looked up
//! with a check, and the node graph is walked once per node, so any input
//! gives a mesh or a [`FormatError`], in memory bounded by the file's size.

use std::collections::BTreeMap;
use std::string::String;
use std::vec::Vec;

use serde::Deserialize;

use super::FormatError;
use crate::texture::{UvTransform, Wrap};

pub(crate) const SRC: &str = "<glb>";

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;

/// Extensions a file may require whose meaning is only in materials and
/// textures, which do not change the geometry homeseek reads.
const HARMLESS_EXTENSIONS: &[&str] = &[
    "KHR_materials_unlit",
    "KHR_materials_emissive_strength",
    "KHR_materials_ior",
    "KHR_materials_specular",
    "KHR_materials_transmission",
    "KHR_materials_volume",
    "KHR_materials_clearcoat",
    "KHR_materials_sheen",
    "KHR_materials_pbrSpecularGlossiness",
    "KHR_texture_transform",
    "KHR_texture_basisu",
    "EXT_texture_webp",
];

fn err(problem: impl Into<String>) -> FormatError {
    FormatError::new(SRC, problem)
}

/// The top level of a glTF JSON document (the parts homeseek reads).
#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct Document {
    pub asset: Option<Asset>,
    pub scene: Option<usize>,
    pub scenes: Vec<SceneDef>,
    pub nodes: Vec<Node>,
    pub meshes: Vec<Mesh>,
    pub accessors: Vec<Accessor>,
    pub buffer_views: Vec<BufferView>,
    pub buffers: Vec<Buffer>,
    pub materials: Vec<Material>,
    pub textures: Vec<TextureDef>,
    pub images: Vec<ImageDef>,
    pub samplers: Vec<SamplerDef>,
    pub extensions_required: Vec<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct Asset {
    pub version: String,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct SceneDef {
    pub nodes: Vec<usize>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct Node {
    pub name: Option<String>,
    pub mesh: Option<usize>,
    pub children: Vec<usize>,
    pub matrix: Option<[f32; 16]>,
    pub translation: Option<[f32; 3]>,
    pub rotation: Option<[f32; 4]>,
    pub scale: Option<[f32; 3]>,
    pub extras: Option<serde_json::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct Mesh {
    pub primitives: Vec<Primitive>,
}

#[derive(Debug, Deserialize)]
#[serde(default)]
pub(crate) struct Primitive {
    pub attributes: BTreeMap<String, usize>,
    pub indices: Option<usize>,
    pub mode: u32,
    pub material: Option<usize>,
    pub extras: Option<serde_json::Value>,
}

impl Default for Primitive {
    fn default() -> Self {
        Primitive {
            attributes: BTreeMap::new(),
            indices: None,
            mode: MODE_TRIANGLES,
            material: None,
            extras: None,
        }
    }
}

/// Primitive modes with a surface.
pub(crate) const MODE_TRIANGLES: u32 = 4;
pub(crate) const MODE_TRIANGLE_STRIP: u32 = 5;
pub(crate) const MODE_TRIANGLE_FAN: u32 = 6;

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct Accessor {
    pub buffer_view: Option<usize>,
    pub byte_offset: usize,
    pub component_type: u32,
    pub normalized: bool,
    pub count: usize,
    #[serde(rename = "type")]
    pub kind: String,
    pub sparse: Option<serde_json::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct BufferView {
    pub buffer: usize,
    pub byte_offset: usize,
    pub byte_length: usize,
    pub byte_stride: Option<usize>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct Buffer {
    pub byte_length: usize,
    pub uri: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct Material {
    pub pbr_metallic_roughness: Option<Pbr>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct Pbr {
    pub base_color_factor: Option<[f32; 4]>,
    pub base_color_texture: Option<TextureInfo>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct TextureInfo {
    pub index: usize,
    pub tex_coord: usize,
    pub extensions: TextureInfoExtensions,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct TextureInfoExtensions {
    #[serde(rename = "KHR_texture_transform")]
    pub transform: Option<TextureTransformDef>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct TextureTransformDef {
    pub offset: Option<[f32; 2]>,
    pub rotation: Option<f32>,
    pub scale: Option<[f32; 2]>,
    pub tex_coord: Option<usize>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(default)]
pub(crate) struct TextureDef {
    pub sampler: Option<usize>,
    pub source: Option<usize>,
    pub extensions: Option<serde_json::Value>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct ImageDef {
    pub uri: Option<String>,
    pub buffer_view: Option<usize>,
    pub name: Option<String>,
}

#[derive(Debug, Default, Deserialize)]
#[serde(rename_all = "camelCase", default)]
pub(crate) struct SamplerDef {
    pub wrap_s: Option<u32>,
    pub wrap_t: Option<u32>,
}

/// A parsed file: the document and its buffers' bytes, each at least as
/// long as the buffer declares.
pub(crate) struct Gltf {
    pub doc: Document,
    pub buffers: Vec<Vec<u8>>,
}

/// Splits a GLB into its JSON and BIN chunks; JSON text passes through.
fn container(bytes: &[u8]) -> Result<(&[u8], Option<&[u8]>), FormatError> {
    if !bytes.starts_with(GLB_MAGIC) {
        return Ok((bytes, None));
    }
    let word = |at: usize| -> Option<u32> {
        let b = bytes.get(at..at.checked_add(4)?)?;
        Some(u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    };
    let (Some(version), Some(length)) = (word(4), word(8)) else {
        return Err(err("truncated GLB header"));
    };
    if version != 2 {
        return Err(err(format!(
            "GLB container version {version} (only glTF 2.0 is read)"
        )));
    }
    let length = length as usize;
    if length > bytes.len() {
        return Err(err(format!(
            "GLB header declares {length} bytes but the file has {}",
            bytes.len()
        )));
    }
    let mut at = 12;
    let (mut json, mut bin) = (None, None);
    while at < length {
        let (Some(len), Some(kind)) = (word(at), word(at + 4)) else {
            return Err(err(format!("truncated GLB chunk header at byte {at}")));
        };
        let start = at + 8;
        let end = start
            .checked_add(len as usize)
            .filter(|&e| e <= length)
            .ok_or_else(|| {
                err(format!(
                    "GLB chunk at byte {at} claims {len} bytes, past the end of the file"
                ))
            })?;
        let data = &bytes[start..end];
        match kind {
            CHUNK_JSON if json.is_none() && at == 12 => json = Some(data),
            CHUNK_JSON => return Err(err("GLB has a JSON chunk that is not the first chunk")),
            CHUNK_BIN if bin.is_none() && json.is_some() => bin = Some(data),
            CHUNK_BIN => return Err(err("GLB has a misplaced or second BIN chunk")),
            _ => {} // unknown chunks are skipped, as the specification says
        }
        at = end.next_multiple_of(4);
    }
    let json = json.ok_or_else(|| err("GLB has no JSON chunk"))?;
    Ok((json, bin))
}

impl Gltf {
    /// Parses a GLB or JSON glTF; `resolve` fetches external buffers by URI.
    pub(crate) fn parse(
        bytes: &[u8],
        resolve: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    ) -> Result<Gltf, FormatError> {
        let (json, bin) = container(bytes)
            .map_err(|e| err(format!("not a valid glTF 2.0 file: {}", e.problem)))?;
        let doc: Document = serde_json::from_slice(json)
            .map_err(|e| err(format!("not a valid glTF 2.0 file: {e}")))?;
        let version = doc.asset.as_ref().map(|a| a.version.as_str());
        if !version.is_some_and(|v| v.starts_with("2.")) {
            return Err(err(format!(
                "asset.version is {version:?}; only glTF 2.0 is read"
            )));
        }
        if let Some(x) = doc
            .extensions_required
            .iter()
            .find(|x| !HARMLESS_EXTENSIONS.contains(&x.as_str()))
        {
            return Err(err(format!(
                "requires the extension {x}, which homeseek does not read \
                 (for compressed geometry, decompress first, e.g. `gltf-transform copy`)"
            )));
        }
        let mut buffers = Vec::with_capacity(doc.buffers.len().min(1024));
        let mut used_bin = false;
        for (i, b) in doc.buffers.iter().enumerate() {
            let data = match &b.uri {
                None if i == 0 && !used_bin => {
                    used_bin = true;
                    bin.ok_or_else(|| err("buffer 0 refers to a missing BIN chunk"))?
                        .to_vec()
                }
                None => {
                    return Err(err(format!(
                        "buffer {i} has no uri and is not the BIN chunk"
                    )));
                }
                Some(uri) if uri.starts_with("data:") => {
                    data_uri(uri).map_err(|m| err(format!("buffer {i}: {m}")))?
                }
                Some(uri) => resolve(uri).map_err(err)?,
            };
            if data.len() < b.byte_length {
                return Err(err(format!(
                    "buffer {i} declares {} bytes but has {}",
                    b.byte_length,
                    data.len()
                )));
            }
            buffers.push(data);
        }
        Ok(Gltf { doc, buffers })
    }

    /// The root nodes: the default scene's, else the first scene's, else
    /// every node that is nobody's child.
    pub(crate) fn roots(&self) -> Result<Vec<usize>, FormatError> {
        let d = &self.doc;
        let scene = match d.scene {
            Some(s) => Some(
                d.scenes
                    .get(s)
                    .ok_or_else(|| err(format!("the default scene {s} does not exist")))?,
            ),
            None => d.scenes.first(),
        };
        let roots = match scene {
            Some(s) => s.nodes.clone(),
            None => {
                let mut child = vec![false; d.nodes.len()];
                for n in &d.nodes {
                    for &c in &n.children {
                        if let Some(f) = child.get_mut(c) {
                            *f = true;
                        }
                    }
                }
                (0..d.nodes.len()).filter(|&i| !child[i]).collect()
            }
        };
        if let Some(&bad) = roots.iter().find(|&&r| r >= d.nodes.len()) {
            return Err(err(format!("scene names node {bad}, which does not exist")));
        }
        Ok(roots)
    }

    pub(crate) fn node(&self, i: usize) -> Result<&Node, FormatError> {
        self.doc
            .nodes
            .get(i)
            .ok_or_else(|| err(format!("node {i} does not exist")))
    }

    pub(crate) fn mesh(&self, i: usize) -> Result<&Mesh, FormatError> {
        self.doc
            .meshes
            .get(i)
            .ok_or_else(|| err(format!("mesh {i} does not exist")))
    }

    fn accessor(&self, i: usize, what: &str) -> Result<&Accessor, FormatError> {
        self.doc
            .accessors
            .get(i)
            .ok_or_else(|| err(format!("{what} accessor {i} does not exist")))
    }

    /// The bytes of each element of accessor `i`, after checking that they
    /// lie inside its view and buffer.
    fn elements(&self, i: usize, what: &str) -> Result<Elements<'_>, FormatError> {
        let a = self.accessor(i, what)?;
        if a.sparse.is_some() {
            return Err(err(format!(
                "{what} accessor {i} is sparse, which homeseek does not read"
            )));
        }
        let comps = match a.kind.as_str() {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            "VEC4" => 4,
            k => {
                return Err(err(format!(
                    "{what} accessor {i} has type {k:?} (SCALAR or VEC2-4 expected)"
                )));
            }
        };
        let size = match a.component_type {
            5120 | 5121 => 1,
            5122 | 5123 => 2,
            5125 | 5126 => 4,
            t => {
                return Err(err(format!(
                    "{what} accessor {i} has component type {t}, which glTF does not define"
                )));
            }
        };
        let v = a
            .buffer_view
            .ok_or_else(|| err(format!("{what} accessor {i} has no buffer view")))?;
        let view = self
            .doc
            .buffer_views
            .get(v)
            .ok_or_else(|| err(format!("buffer view {v} does not exist")))?;
        let view_bytes = self.view_bytes(v)?;
        let elem = comps * size;
        let stride = view.byte_stride.unwrap_or(elem);
        if stride < elem || stride > 252 {
            return Err(err(format!(
                "buffer view {v} has stride {stride} for {elem}-byte elements"
            )));
        }
        if a.count > 0 {
            let need = (a.count - 1)
                .checked_mul(stride)
                .and_then(|x| x.checked_add(elem))
                .and_then(|x| x.checked_add(a.byte_offset));
            if need.is_none_or(|n| n > view_bytes.len()) {
                return Err(err(format!(
                    "{what} accessor {i} claims {} elements, more than its {}-byte buffer view holds",
                    a.count,
                    view_bytes.len()
                )));
            }
        }
        Ok(Elements {
            bytes: view_bytes.get(a.byte_offset..).unwrap_or(&[]),
            count: a.count,
            stride,
            comps,
            component_type: a.component_type,
            normalized: a.normalized,
        })
    }

    /// The bytes of buffer view `v`, checked to lie inside its buffer.
    fn view_bytes(&self, v: usize) -> Result<&[u8], FormatError> {
        let view = self
            .doc
            .buffer_views
            .get(v)
            .ok_or_else(|| err(format!("buffer view {v} does not exist")))?;
        let buf = self.buffers.get(view.buffer).ok_or_else(|| {
            err(format!(
                "buffer view {v} names buffer {}, which does not exist",
                view.buffer
            ))
        })?;
        view.byte_offset
            .checked_add(view.byte_length)
            .and_then(|end| buf.get(view.byte_offset..end))
            .ok_or_else(|| {
                err(format!(
                    "buffer view {v} runs past the end of its {}-byte buffer",
                    buf.len()
                ))
            })
    }

    /// A primitive's material's base colour factor (white without one).
    pub(crate) fn material_factor(&self, p: &Primitive) -> Result<[f32; 4], FormatError> {
        Ok(match p.material {
            None => [1.0; 4],
            Some(m) => self
                .doc
                .materials
                .get(m)
                .ok_or_else(|| err(format!("material {m} does not exist")))?
                .pbr_metallic_roughness
                .as_ref()
                .and_then(|p| p.base_color_factor)
                .unwrap_or([1.0; 4]),
        })
    }

    /// Material `m`'s base colour texture: which image, how it is sampled,
    /// and which `TEXCOORD_n` it reads; `None` when it has none.
    pub(crate) fn base_color_texture(&self, m: usize) -> Result<Option<TextureUse>, FormatError> {
        let material = self
            .doc
            .materials
            .get(m)
            .ok_or_else(|| err(format!("material {m} does not exist")))?;
        let Some(info) = material
            .pbr_metallic_roughness
            .as_ref()
            .and_then(|p| p.base_color_texture.as_ref())
        else {
            return Ok(None);
        };
        let ti = info.index;
        let texture = self.doc.textures.get(ti).ok_or_else(|| {
            err(format!(
                "material {m} uses texture {ti}, which does not exist"
            ))
        })?;
        let image = match texture.source {
            Some(i) => i,
            None => {
                let ext = texture.extensions.as_ref();
                let has = |name: &str| ext.and_then(|e| e.get(name)).is_some();
                return Err(err(if has("KHR_texture_basisu") {
                    format!(
                        "texture {ti} is stored only as Basis Universal: {}",
                        super::image::BASIS_ADVICE
                    )
                } else if has("EXT_texture_webp") {
                    format!(
                        "texture {ti} is stored only as WebP, which homeseek does not decode: \
                         convert it with `npx @gltf-transform/cli png in.glb out.glb`"
                    )
                } else {
                    format!("texture {ti} has no image source")
                }));
            }
        };
        if image >= self.doc.images.len() {
            return Err(err(format!(
                "texture {ti} uses image {image}, which does not exist"
            )));
        }
        let wrap = match texture.sampler {
            None => [Wrap::Repeat; 2],
            Some(si) => {
                let s = self.doc.samplers.get(si).ok_or_else(|| {
                    err(format!(
                        "texture {ti} uses sampler {si}, which does not exist"
                    ))
                })?;
                [s.wrap_s, s.wrap_t].map(wrap_mode)
            }
        };
        let t = info.extensions.transform.as_ref();
        let transform = match t {
            None => UvTransform::IDENTITY,
            Some(t) => UvTransform {
                offset: t.offset.unwrap_or([0.0, 0.0]),
                rotation: t.rotation.unwrap_or(0.0),
                scale: t.scale.unwrap_or([1.0, 1.0]),
            },
        };
        let finite = transform
            .offset
            .iter()
            .chain(&transform.scale)
            .all(|v| v.is_finite())
            && transform.rotation.is_finite();
        if !finite {
            return Err(err(format!(
                "material {m}'s KHR_texture_transform is not finite"
            )));
        }
        Ok(Some(TextureUse {
            image,
            wrap,
            transform,
            tex_coord: t.and_then(|t| t.tex_coord).unwrap_or(info.tex_coord),
        }))
    }

    /// The encoded bytes of image `i`: from its buffer view, its `data:`
    /// URI or the file `resolve` fetches.
    pub(crate) fn image_bytes(
        &self,
        i: usize,
        resolve: &dyn Fn(&str) -> Result<Vec<u8>, String>,
    ) -> Result<Vec<u8>, FormatError> {
        let image = self
            .doc
            .images
            .get(i)
            .ok_or_else(|| err(format!("image {i} does not exist")))?;
        match (&image.buffer_view, &image.uri) {
            (Some(v), _) => Ok(self.view_bytes(*v)?.to_vec()),
            (None, Some(uri)) if uri.starts_with("data:") => {
                data_uri(uri).map_err(|m| err(format!("image {i}: {m}")))
            }
            (None, Some(uri)) => resolve(uri).map_err(|m| err(format!("image {i}: {m}"))),
            (None, None) => Err(err(format!(
                "image {i} has neither a uri nor a buffer view"
            ))),
        }
    }

    /// The element count of accessor `i`.
    pub(crate) fn count(&self, i: usize, what: &str) -> Result<usize, FormatError> {
        Ok(self.elements(i, what)?.count)
    }

    /// POSITION: `VEC3` of `f32`.
    pub(crate) fn positions(&self, i: usize) -> Result<Vec<[f32; 3]>, FormatError> {
        let e = self.elements(i, "POSITION")?;
        if e.comps != 3 || e.component_type != 5126 {
            return Err(err(format!("POSITION accessor {i} is not VEC3 of f32")));
        }
        Ok(e.iter().map(|c| [c.f32(0), c.f32(1), c.f32(2)]).collect())
    }

    /// COLOR_0: `VEC3` or `VEC4` of `f32` or normalised `u8`/`u16`, as RGBA
    /// bytes (alpha 255 for `VEC3`).
    pub(crate) fn colors(&self, i: usize) -> Result<Vec<[u8; 4]>, FormatError> {
        let e = self.elements(i, "COLOR_0")?;
        let ok_type = matches!(e.component_type, 5126)
            || (e.normalized && matches!(e.component_type, 5121 | 5123));
        if !(e.comps == 3 || e.comps == 4) || !ok_type {
            return Err(err(format!(
                "COLOR_0 accessor {i} is not VEC3/VEC4 of f32 or normalised u8/u16"
            )));
        }
        Ok(e.iter()
            .map(|c| {
                let ch = |k: usize| -> u8 {
                    if k >= e.comps {
                        return 255;
                    }
                    match e.component_type {
                        5121 => c.u8(k),
                        5123 => (c.u16(k) / 0x100) as u8,
                        _ => (c.f32(k).max(0.0) * 255.0) as u8,
                    }
                };
                [ch(0), ch(1), ch(2), ch(3)]
            })
            .collect())
    }

    /// TEXCOORD_n: `VEC2` of `f32` or normalised `u8`/`u16`.
    pub(crate) fn tex_coords(&self, i: usize, what: &str) -> Result<Vec<[f32; 2]>, FormatError> {
        let e = self.elements(i, what)?;
        let ok_type = matches!(e.component_type, 5126)
            || (e.normalized && matches!(e.component_type, 5121 | 5123));
        if e.comps != 2 || !ok_type {
            return Err(err(format!(
                "{what} accessor {i} is not VEC2 of f32 or normalised u8/u16"
            )));
        }
        Ok(e.iter()
            .map(|c| {
                [0, 1].map(|k| match e.component_type {
                    5121 => c.u8(k) as f32 * 255.0_f32.recip(),
                    5123 => c.u16(k) as f32 * 65535.0_f32.recip(),
                    _ => c.f32(k),
                })
            })
            .collect())
    }

    /// Indices: `SCALAR` of `u8`, `u16` or `u32`.
    pub(crate) fn indices(&self, i: usize) -> Result<Vec<u32>, FormatError> {
        let e = self.elements(i, "index")?;
        if e.comps != 1 || !matches!(e.component_type, 5121 | 5123 | 5125) {
            return Err(err(format!(
                "index accessor {i} is not SCALAR of u8, u16 or u32"
            )));
        }
        Ok(e.iter()
            .map(|c| match e.component_type {
                5121 => c.u8(0) as u32,
                5123 => c.u16(0) as u32,
                _ => c.u32(0),
            })
            .collect())
    }
}

/// An accessor's checked elements.
struct Elements<'a> {
    bytes: &'a [u8],
    count: usize,
    stride: usize,
    comps: usize,
    component_type: u32,
    normalized: bool,
}

impl<'a> Elements<'a> {
    fn iter(&self) -> impl Iterator<Item = Element<'a>> + '_ {
        (0..self.count).map(|k| Element(&self.bytes[k * self.stride..]))
    }
}

/// One element's bytes (checked to hold all its components).
struct Element<'a>(&'a [u8]);

impl Element<'_> {
    fn u8(&self, k: usize) -> u8 {
        self.0[k]
    }
    fn u16(&self, k: usize) -> u16 {
        u16::from_le_bytes([self.0[2 * k], self.0[2 * k + 1]])
    }
    fn u32(&self, k: usize) -> u32 {
        let b = &self.0[4 * k..4 * k + 4];
        u32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
    fn f32(&self, k: usize) -> f32 {
        f32::from_bits(self.u32(k))
    }
}

/// A node's local transform as a column-major matrix: `matrix`, or
/// translation × rotation × scale.
pub(crate) fn local_transform(n: &Node) -> nalgebra::Matrix4<f32> {
    if let Some(m) = n.matrix {
        return nalgebra::Matrix4::from_column_slice(&m);
    }
    let [tx, ty, tz] = n.translation.unwrap_or([0.0; 3]);
    let [x, y, z, w] = n.rotation.unwrap_or([0.0, 0.0, 0.0, 1.0]);
    let [sx, sy, sz] = n.scale.unwrap_or([1.0; 3]);
    // The rotation matrix of the quaternion as written (not renormalised),
    // as glTF viewers compute it.
    let r = nalgebra::Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - z * w),
        2.0 * (x * z + y * w),
        2.0 * (x * y + z * w),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - x * w),
        2.0 * (x * z - y * w),
        2.0 * (y * z + x * w),
        1.0 - 2.0 * (x * x + y * y),
    );
    let mut m = nalgebra::Matrix4::identity();
    for c in 0..3 {
        let s = [sx, sy, sz][c];
        for row in 0..3 {
            m[(row, c)] = r[(row, c)] * s;
        }
    }
    m[(0, 3)] = tx;
    m[(1, 3)] = ty;
    m[(2, 3)] = tz;
    m
}

/// `homeseek_instance_id` from a node's or primitive's `extras`.
pub(crate) fn instance_from_extras(extras: &Option<serde_json::Value>) -> Option<u32> {
    extras
        .as_ref()?
        .get("homeseek_instance_id")?
        .as_u64()
        .and_then(|i| u32::try_from(i).ok())
}

/// A node's name for the sidecar, or `node_<index>`.
pub(crate) fn node_name(n: &Node, index: usize) -> String {
    n.name.clone().unwrap_or_else(|| format!("node_{index}"))
}

/// How a material uses its base colour texture.
pub(crate) struct TextureUse {
    pub image: usize,
    pub wrap: [Wrap; 2],
    pub transform: UvTransform,
    /// `n` of the `TEXCOORD_n` attribute it reads.
    pub tex_coord: usize,
}

/// glTF's sampler wrap constants (REPEAT when absent or unknown).
fn wrap_mode(mode: Option<u32>) -> Wrap {
    match mode {
        Some(33071) => Wrap::ClampToEdge,
        Some(33648) => Wrap::MirroredRepeat,
        _ => Wrap::Repeat,
    }
}

/// The bytes of a `data:[<type>][;base64],<data>` URI.
pub(crate) fn data_uri(uri: &str) -> Result<Vec<u8>, String> {
    use base64::Engine as _;
    let rest = uri.strip_prefix("data:").unwrap_or(uri);
    let (header, data) = rest
        .split_once(',')
        .ok_or_else(|| "its data: URI has no comma".to_string())?;
    if !header.ends_with(";base64") {
        return Err("its data: URI is not base64 (only base64 data URIs are read)".into());
    }
    base64::engine::general_purpose::STANDARD
        .decode(data.trim_end())
        .map_err(|e| format!("its data: URI is not valid base64: {e}"))
}
