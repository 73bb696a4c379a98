//! Wavefront OBJ import, with MTL diffuse colours.
//!
//! Faces are triangulated as fans; each OBJ object or group (`o`/`g`)
//! becomes one named part that the semantic sidecar can refer to. Colour
//! comes from a vertex's own colour (`v x y z r g b`) when it has one, else
//! the face's material's diffuse colour (`Kd`), else mid grey. OBJ carries
//! no instance ids: they come from the sidecar.
//!
//! The parser is homeseek's own: every statement is checked and a bad one
//! is an error naming its line, so hostile text gives an error, never a
//! panic, in memory bounded by the input and the [`LoadLimits`].

use crate::instance::InstanceId;
use std::collections::HashMap;
use std::string::String;
use std::vec::Vec;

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

/// The diffuse colour of each material of an MTL library.
fn parse_mtl(
    text: &str,
    name: &str,
    into: &mut HashMap<String, [u8; 4]>,
) -> Result<(), FormatError> {
    let src = format!("{SRC} material library {name:?}");
    let mut current: Option<String> = None;
    for (n, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        let Some(key) = words.next() else { continue };
        let args: Vec<&str> = words.collect();
        match key {
            "newmtl" => {
                let m = args.join(" ");
                into.entry(m.clone()).or_insert(GREY);
                current = Some(m);
            }
            "Kd" => {
                let Some(c) = numbers::<3>(&args) else {
                    return Err(FormatError::new(
                        &src,
                        format!("line {}: Kd needs three numbers", n + 1),
                    ));
                };
                let Some(m) = &current else {
                    return Err(FormatError::new(
                        &src,
                        format!("line {}: Kd before any newmtl", n + 1),
                    ));
                };
                into.insert(m.clone(), [to_u8(c[0]), to_u8(c[1]), to_u8(c[2]), 255]);
            }
            _ => {} // other material properties do not change the geometry
        }
    }
    Ok(())
}

/// One OBJ vertex: its position and, when the line gave one, its colour.
struct Vertex {
    p: Point3,
    color: Option<[u8; 4]>,
}

/// Reads OBJ bytes; `load_mtl` fetches a material library by the name the
/// file gives (returning `None` leaves those materials grey).
pub fn import_obj(
    bytes: &[u8],
    load_mtl: &dyn Fn(&str) -> Option<Vec<u8>>,
    limits: &LoadLimits,
) -> Result<ImportedMesh, FormatError> {
    let err = |line: usize, m: String| FormatError::new(SRC, format!("line {line}: {m}"));
    let Ok(text) = std::str::from_utf8(bytes) else {
        return Err(FormatError::new(
            SRC,
            "is not UTF-8 text, so not an OBJ file",
        ));
    };
    let mut materials: HashMap<String, [u8; 4]> = HashMap::new();
    let mut vertices: Vec<Vertex> = Vec::new();
    let mut out = ImportedMesh::default();
    // The current part: its name, first triangle, and the mesh vertex made
    // for each (OBJ vertex, colour) it has used.
    let mut part = String::from("unnamed_object");
    let mut first = 0usize;
    let mut made: HashMap<(usize, [u8; 4]), u32> = HashMap::new();
    let mut material = GREY;
    let mut corners: Vec<u32> = Vec::new();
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
            "f" => {
                if args.len() < 3 {
                    return Err(err(n, "a face needs at least three corners".into()));
                }
                corners.clear();
                for a in &args {
                    let index = a.split('/').next().unwrap_or("");
                    let Ok(i) = index.parse::<i64>() else {
                        return Err(err(n, format!("face corner {a:?} is not a vertex index")));
                    };
                    // 1-based, or negative: counted back from the last vertex.
                    let count = vertices.len() as i64;
                    let v = if i > 0 { i - 1 } else { count + i };
                    if i == 0 || !(0..count).contains(&v) {
                        return Err(err(
                            n,
                            format!("face uses vertex {i} but {count} are defined"),
                        ));
                    }
                    let v = v as usize;
                    let color = vertices[v].color.unwrap_or(material);
                    let next = out.mesh.num_vertices() as u32;
                    let id = *made.entry((v, color)).or_insert(next);
                    if id == next {
                        out.mesh.push_vertex(vertices[v].p, color);
                    }
                    corners.push(id);
                }
                let tris = corners.len() - 2;
                if out.mesh.num_triangles().saturating_add(tris) > limits.max_triangles {
                    return Err(FormatError::new(
                        SRC,
                        format!("more than {} triangles", limits.max_triangles),
                    ));
                }
                for k in 1..corners.len() - 1 {
                    out.mesh
                        .push_triangle([corners[0], corners[k], corners[k + 1]], InstanceId::NONE);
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
            "usemtl" => material = materials.get(&args.join(" ")).copied().unwrap_or(GREY),
            "mtllib" => {
                for name in &args {
                    if let Some(data) = load_mtl(name) {
                        let Ok(mtl) = std::str::from_utf8(&data) else {
                            return Err(err(n, format!("material library {name:?} is not UTF-8")));
                        };
                        parse_mtl(mtl, name, &mut materials)?;
                    }
                }
            }
            _ => {} // normals, texture coordinates, smoothing groups, lines
        }
    }
    if out.mesh.num_triangles() > first {
        out.parts.push((part, first..out.mesh.num_triangles()));
    }
    super::glb::finish(out, SRC)
}
