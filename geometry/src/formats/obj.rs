//! Wavefront OBJ import, with MTL diffuse colours and textures.
//!
//! Faces are triangulated as fans; each OBJ object or group (`o`/`g`)
//! becomes one named part that the semantic sidecar can refer to. Colour
//! comes from a vertex's own colour (`v x y z r g b`) when it has one, else
//! the face's material's diffuse colour (`Kd`), else mid grey. A material
//! with `map_Kd` (PNG or JPEG; its `-s`, `-o` and `-clamp` options read)
//! textures every face whose corners all have texture coordinates (`vt`),
//! the texture multiplying `Kd` as the MTL specification says. OBJ carries
//! no instance ids: they come from the sidecar.
//!
//! The parser is homeseek's own: every statement is checked and a bad one
//! is an error naming its line, so hostile text gives an error, never a
//! panic, in memory bounded by the input and the [`LoadLimits`].

use crate::instance::InstanceId;
use crate::texture::{Material, MaterialId, Texture, UvTransform, Wrap};
use std::collections::HashMap;
use std::string::String;
use std::sync::Arc;
use std::vec::Vec;

use super::image::decode_texture;
use super::{FormatError, ImportedMesh, LoadLimits};
use crate::math::Point3;

const SRC: &str = "<obj>";
const GREY: [u8; 4] = [128, 128, 128, 255];

fn to_u8(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

/// `count` numbers from a statement's arguments, or `None`.
fn numbers<const N: usize>(args: &[&str]) -> Option<[f32; N]> {
    let mut out = [0.0; N];
    for (o, a) in out.iter_mut().zip(args) {
        *o = a.parse().ok()?;
    }
    (args.len() >= N).then_some(out)
}

/// One MTL material: its diffuse colour and, with `map_Kd`, its texture.
#[derive(Clone, Debug, PartialEq)]
struct MtlMaterial {
    kd: [u8; 4],
    map: Option<TextureMap>,
}

/// A `map_Kd` statement: the image's path (relative to the OBJ) and its
/// `-s`, `-o` and `-clamp` options.
#[derive(Clone, Debug, PartialEq)]
struct TextureMap {
    path: String,
    scale: [f32; 2],
    offset: [f32; 2],
    clamp: bool,
}

impl TextureMap {
    /// The texture transform for UVs stored with `v` down (glTF's
    /// convention, as the importer stores them): OBJ reads its image at
    /// `uv * s + o` with `v` up.
    fn transform(&self) -> UvTransform {
        let [su, sv] = self.scale;
        let [ou, ov] = self.offset;
        UvTransform {
            offset: [ou, 1.0 - sv - ov],
            rotation: 0.0,
            scale: [su, sv],
        }
    }
}

/// How many arguments each `map_Kd` option takes (`-o`, `-s` and `-t`
/// take one to three numbers, counted where they appear).
fn option_arity(option: &str) -> Option<usize> {
    match option {
        "-blendu" | "-blendv" | "-cc" | "-clamp" | "-texres" | "-bm" | "-boost" | "-imfchan" => {
            Some(1)
        }
        "-mm" => Some(2),
        "-o" | "-s" | "-t" => Some(3),
        _ => None,
    }
}

/// Parses `map_Kd`'s arguments: options, then the file name (which may
/// contain spaces).
fn parse_map(args: &[&str], dir: &str) -> Result<TextureMap, String> {
    let mut map = TextureMap {
        path: String::new(),
        scale: [1.0, 1.0],
        offset: [0.0, 0.0],
        clamp: false,
    };
    let mut i = 0;
    while i < args.len() {
        let Some(arity) = option_arity(args[i]) else {
            break;
        };
        let option = args[i];
        // -o/-s/-t take up to three numbers: as many as parse.
        let mut values: Vec<&str> = Vec::new();
        while values.len() < arity && i + 1 + values.len() < args.len() {
            let v = args[i + 1 + values.len()];
            if matches!(option, "-o" | "-s" | "-t") && v.parse::<f32>().is_err() {
                break;
            }
            values.push(v);
        }
        if values.is_empty() {
            return Err(format!("map_Kd option {option} has no value"));
        }
        let num = |k: usize, default: f32| -> Result<f32, String> {
            match values.get(k) {
                None => Ok(default),
                Some(v) => v
                    .parse::<f32>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| format!("map_Kd option {option} has a bad number {v:?}")),
            }
        };
        match option {
            "-s" => map.scale = [num(0, 1.0)?, num(1, 1.0)?],
            "-o" => map.offset = [num(0, 0.0)?, num(1, 0.0)?],
            "-clamp" => map.clamp = values[0] == "on",
            _ => {} // options that do not change the colour homeseek renders
        }
        i += 1 + values.len();
    }
    let name = args[i..].join(" ").replace('\\', "/");
    if name.is_empty() {
        return Err("map_Kd names no image".into());
    }
    map.path = if dir.is_empty() {
        name
    } else {
        format!("{dir}/{name}")
    };
    Ok(map)
}

/// The materials of an MTL library; `name` is its path relative to the
/// OBJ, whose directory its textures' paths start from.
fn parse_mtl(
    text: &str,
    name: &str,
    into: &mut HashMap<String, MtlMaterial>,
) -> Result<(), FormatError> {
    let src = format!("{SRC} material library {name:?}");
    let dir = name.rsplit_once('/').map_or("", |(d, _)| d);
    let mut current: Option<String> = None;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        let bad = |m: String| FormatError::new(&src, format!("line {}: {m}", n + 1));
        match key {
            "newmtl" => {
                let m = args.join(" ");
                into.entry(m.clone()).or_insert(MtlMaterial {
                    kd: GREY,
                    map: None,
                });
                current = Some(m);
            }
            "Kd" | "map_Kd" => {
                let Some(m) = current.as_ref().and_then(|m| into.get_mut(m)) else {
                    return Err(bad(format!("{key} before any newmtl")));
                };
                if key == "Kd" {
                    let Some(c) = numbers::<3>(&args) else {
                        return Err(bad("Kd needs three numbers".into()));
                    };
                    m.kd = [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255];
                } else {
                    m.map = Some(parse_map(&args, dir).map_err(bad)?);
                }
            }
            _ => {} // other material properties do not change what is rendered
        }
    }
    Ok(())
}

/// One OBJ vertex: its position and, when the line gave one, its colour.
struct Vertex {
    p: Point3,
    color: Option<[u8; 4]>,
}

/// Reads OBJ bytes; `load` fetches a file the OBJ names, by its path
/// relative to the OBJ: material libraries (`None` leaves their materials
/// grey) and the images their `map_Kd` statements name (which must load).
pub fn import_obj(
    bytes: &[u8],
    load: &dyn Fn(&str) -> Option<Vec<u8>>,
    limits: &LoadLimits,
) -> Result<ImportedMesh, FormatError> {
    let err = |line: usize, m: String| FormatError::new(SRC, format!("line {line}: {m}"));
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Err(FormatError::new(
            SRC,
            "is not UTF-8 text, so not an OBJ file",
        ));
    };
    let mut library: HashMap<String, MtlMaterial> = HashMap::new();
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut tex_coords: Vec<[f32; 2]> = Vec::new();
    let mut out = ImportedMesh::default();
    let mut uvs: Vec<[f32; 2]> = Vec::new();
    // The current part: its name, first triangle, and the mesh vertex made
    // for each (OBJ vertex, texture coordinate, colour) it has used.
    let mut part = String::from("unnamed_object");
    let mut first = 0usize;
    let mut made: HashMap<(usize, Option<usize>, [u8; 4]), u32> = HashMap::new();
    // The current material: its colour and, when textured, its id.
    let mut material = (GREY, MaterialId::NONE);
    // Each textured material and image made once.
    let mut material_ids: HashMap<String, MaterialId> = HashMap::new();
    let mut textures: HashMap<String, Arc<Texture>> = HashMap::new();
    let mut corners: Vec<(u32, bool)> = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let n = n + 1;
        let line = line.split('#').next().unwrap_or("");
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        match key {
            "v" => {
                let Some([x, y, z]) = numbers::<3>(&args) else {
                    return Err(err(n, "a vertex needs three numbers".into()));
                };
                let color = (args.len() >= 6)
                    .then(|| numbers::<3>(&args[3..]))
                    .flatten()
                    .map(|c| [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]);
                if vertices.len() >= limits.max_vertices {
                    return Err(FormatError::new(
                        SRC,
                        format!("more than {} vertices", limits.max_vertices),
                    ));
                }
                vertices.push(Vertex {
                    p: Point3::new(x, y, z),
                    color,
                });
            }
            "vt" => {
                let Some([u]) = numbers::<1>(&args) else {
                    return Err(err(n, "a texture coordinate needs a number".into()));
                };
                let v = args.get(1).map_or(Some(0.0), |v| v.parse::<f32>().ok());
                let Some(v) = v.filter(|v| v.is_finite()).filter(|_| u.is_finite()) else {
                    return Err(err(n, "a texture coordinate is not a finite number".into()));
                };
                if tex_coords.len() >= limits.max_vertices {
                    return Err(FormatError::new(
                        SRC,
                        format!("more than {} texture coordinates", limits.max_vertices),
                    ));
                }
                // OBJ's v runs up the image; homeseek's (glTF's) runs down.
                tex_coords.push([u, 1.0 - v]);
            }
            "f" => {
                if args.is_empty() {
                    return Err(err(n, "a face needs at least three corners".into()));
                }
                // One or two corners make a point or an edge (some exporters
                // write edges as faces): no surface to keep, but the indices
                // are still checked.
                let edge = args.len() < 3;
                corners.clear();
                for a in &args {
                    let mut fields = a.split('/');
                    let index = fields.next().unwrap_or("");
                    let Ok(i) = index.parse::<i64>() else {
                        return Err(err(n, format!("face corner {a:?} is not a vertex index")));
                    };
                    // 1-based, or negative: counted back from the last one.
                    let resolve = |i: i64, count: usize, what: &str| {
                        let count = count as i64;
                        let v = if i > 0 { i - 1 } else { count + i };
                        if i == 0 || !(0..count).contains(&v) {
                            Err(err(
                                n,
                                format!("face uses {what} {i} but {count} are defined"),
                            ))
                        } else {
                            Ok(v as usize)
                        }
                    };
                    let v = resolve(i, vertices.len(), "vertex")?;
                    let vt = match fields.next().filter(|t| !t.is_empty()) {
                        None => None,
                        Some(t) => {
                            let Ok(t) = t.parse::<i64>() else {
                                return Err(err(
                                    n,
                                    format!("face corner {a:?} has a bad texture coordinate index"),
                                ));
                            };
                            Some(resolve(t, tex_coords.len(), "texture coordinate")?)
                        }
                    };
                    if edge {
                        continue;
                    }
                    let color = vertices[v].color.unwrap_or(material.0);
                    let next = out.mesh.num_vertices() as u32;
                    let id = *made.entry((v, vt, color)).or_insert(next);
                    if id == next {
                        out.mesh.push_vertex(vertices[v].p, color);
                        uvs.push(vt.map_or([0.0, 0.0], |t| tex_coords[t]));
                    }
                    corners.push((id, vt.is_some()));
                }
                if edge {
                    continue;
                }
                let tris = corners.len() - 2;
                if out.mesh.num_triangles().saturating_add(tris) > limits.max_triangles {
                    return Err(FormatError::new(
                        SRC,
                        format!("more than {} triangles", limits.max_triangles),
                    ));
                }
                // A textured material needs every corner's coordinates.
                let textured = corners.iter().all(|c| c.1);
                let face_material = if textured {
                    material.1
                } else {
                    MaterialId::NONE
                };
                for k in 1..corners.len() - 1 {
                    out.mesh.push_textured_triangle(
                        [corners[0].0, corners[k].0, corners[k + 1].0],
                        InstanceId::NONE,
                        face_material,
                    );
                }
            }
            "o" | "g" => {
                if out.mesh.num_triangles() > first {
                    out.parts.push((part, first..out.mesh.num_triangles()));
                }
                part = if args.is_empty() {
                    String::from("unnamed_object")
                } else {
                    args.join(" ")
                };
                first = out.mesh.num_triangles();
                made.clear();
            }
            "usemtl" => {
                let name = args.join(" ");
                material = match library.get(&name) {
                    None => (GREY, MaterialId::NONE),
                    Some(MtlMaterial { kd, map: None }) => (*kd, MaterialId::NONE),
                    Some(MtlMaterial { kd, map: Some(map) }) => {
                        let id = match material_ids.get(&name) {
                            Some(&id) => id,
                            None => {
                                let texture = match textures.get(&map.path) {
                                    Some(t) => Arc::clone(t),
                                    None => {
                                        let what = format!("{SRC} texture {:?}", map.path);
                                        let bytes = safe_path(&map.path)
                                            .then(|| load(&map.path))
                                            .flatten()
                                            .ok_or_else(|| {
                                                FormatError::new(
                                                    &what,
                                                    format!(
                                                        "material {name:?} names it but it cannot be read"
                                                    ),
                                                )
                                            })?;
                                        let t = Arc::new(decode_texture(&bytes, &what, limits)?);
                                        textures.insert(map.path.clone(), Arc::clone(&t));
                                        t
                                    }
                                };
                                let wrap = if map.clamp {
                                    Wrap::ClampToEdge
                                } else {
                                    Wrap::Repeat
                                };
                                out.mesh.materials.push(Material {
                                    texture,
                                    wrap: [wrap; 2],
                                    transform: map.transform(),
                                });
                                let id = MaterialId(out.mesh.materials.len() as u32 - 1);
                                material_ids.insert(name, id);
                                id
                            }
                        };
                        (*kd, id)
                    }
                };
            }
            "mtllib" => {
                for name in &args {
                    if let Some(data) = safe_path(name).then(|| load(name)).flatten() {
                        let Ok(mtl) = std::str::from_utf8(&data) else {
                            return Err(err(n, format!("material library {name:?} is not UTF-8")));
                        };
                        parse_mtl(mtl, name, &mut library)?;
                    }
                }
            }
            _ => {} // normals, smoothing groups, lines
        }
    }
    if !out.mesh.materials.is_empty() || !tex_coords.is_empty() {
        out.mesh.uvs = Some(uvs);
    }
    if out.mesh.num_triangles() > first {
        out.parts.push((part, first..out.mesh.num_triangles()));
    }
    super::glb::finish(out, SRC)
}

/// A path an OBJ or MTL may name: relative, with no `..` and no drive or
/// scheme, so a file cannot reach outside its folder.
fn safe_path(p: &str) -> bool {
    !p.is_empty() && !p.starts_with('/') && !p.contains(':') && !p.split('/').any(|c| c == "..")
}
