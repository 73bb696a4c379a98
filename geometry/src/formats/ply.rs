//! PLY import (Stanford polygon files, as Matterport3D's and Replica's
//! semantic meshes are written): ASCII, binary little- and big-endian.
//!
//! The header's elements and properties are read by name: `vertex` gives
//! `x y z` (any numeric type) and, when present, `red green blue` (`uchar`,
//! or floats in `[0, 1]`); `face` gives its `vertex_indices` (or
//! `vertex_index`) list, triangulated as a fan, and, when present, an
//! integer `object_id` (Habitat's `<id>_semantic.ply`). Every other element
//! and property is skipped by its declared type. A face's object id `k >= 0`
//! becomes instance id `k + 1`, since homeseek's 0 means "no object"; a
//! negative id (Habitat's `ID_UNDEFINED`) is [`InstanceId::NONE`].
//!
//! Counts are checked against the bytes present (binary) or the lines
//! present (ASCII) and the [`LoadLimits`] before anything is allocated.

use std::string::String;
use std::vec::Vec;

use super::{FormatError, ImportedMesh, LoadLimits};
use crate::instance::InstanceId;
use crate::math::Point3;

const SRC: &str = "<ply>";

fn err(m: impl Into<String>) -> FormatError {
    FormatError::new(SRC, m)
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Format {
    Ascii,
    Little,
    Big,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(name: &str) -> Option<Scalar> {
        Some(match name {
            "char" | "int8" => Scalar::I8,
            "uchar" | "uint8" => Scalar::U8,
            "short" | "int16" => Scalar::I16,
            "ushort" | "uint16" => Scalar::U16,
            "int" | "int32" => Scalar::I32,
            "uint" | "uint32" => Scalar::U32,
            "float" | "float32" => Scalar::F32,
            "double" | "float64" => Scalar::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_float(self) -> bool {
        matches!(self, Scalar::F32 | Scalar::F64)
    }
}

#[derive(Clone, Debug)]
struct Property {
    name: String,
    /// `Some(count type)` for a list.
    list: Option<Scalar>,
    kind: Scalar,
}

#[derive(Clone, Debug)]
struct Element {
    name: String,
    count: usize,
    properties: Vec<Property>,
}

/// Reads values in file order, checking every read against the end.
struct Reader<'a> {
    format: Format,
    bytes: &'a [u8],
    at: usize,
    /// ASCII: the whitespace-separated words of the body.
    words: std::str::SplitAsciiWhitespace<'a>,
}

impl Reader<'_> {
    fn value(&mut self, kind: Scalar) -> Result<f64, FormatError> {
        if self.format == Format::Ascii {
            let w = self
                .words
                .next()
                .ok_or_else(|| err("ends before its last element"))?;
            return w
                .parse::<f64>()
                .map_err(|_| err(format!("{w:?} is not a number")));
        }
        let n = kind.size();
        let b = self
            .bytes
            .get(self.at..self.at + n)
            .ok_or_else(|| err("ends before its last element"))?;
        self.at += n;
        let mut a = [0u8; 8];
        a[..n].copy_from_slice(b);
        if self.format == Format::Big {
            a[..n].reverse();
        }
        Ok(match kind {
            Scalar::I8 => f64::from(a[0] as i8),
            Scalar::U8 => f64::from(a[0]),
            Scalar::I16 => f64::from(i16::from_le_bytes([a[0], a[1]])),
            Scalar::U16 => f64::from(u16::from_le_bytes([a[0], a[1]])),
            Scalar::I32 => f64::from(i32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::U32 => f64::from(u32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F32 => f64::from(f32::from_le_bytes([a[0], a[1], a[2], a[3]])),
            Scalar::F64 => f64::from_le_bytes(a),
        })
    }

    /// The smallest number of bytes (binary) or words (ASCII) left.
    fn left(&self) -> usize {
        match self.format {
            Format::Ascii => self.bytes.len().div_ceil(2),
            _ => self.bytes.len().saturating_sub(self.at),
        }
    }
}

/// Reads a PLY mesh.
///
/// ```
/// use homeseek_geometry::formats::{ply, LoadLimits};
/// let text = b"ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n\
///     property float z\nelement face 1\nproperty list uchar int vertex_indices\n\
///     property int object_id\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2 7\n";
/// let m = ply::import_ply(text, &LoadLimits::default()).unwrap().mesh;
/// assert_eq!(m.triangle_instances[0].get(), 8); // object 7 is instance 8
/// ```
pub fn import_ply(bytes: &[u8], limits: &LoadLimits) -> Result<ImportedMesh, FormatError> {
    let end = find_end_of_header(bytes)?;
    let header = std::str::from_utf8(&bytes[..end]).map_err(|_| err("its header is not text"))?;
    let mut lines = header.lines().map(str::trim);
    if lines.next() != Some("ply") {
        return Err(err("does not start with `ply`, so it is not a PLY file"));
    }
    let mut format = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in lines.enumerate() {
        let words: Vec<&str> = line.split_whitespace().collect();
        let bad = |m: &str| err(format!("header line {}: {m}", n + 2));
        match words.first().copied() {
            None | Some("comment") | Some("obj_info") => {}
            Some("format") => {
                format = Some(match (words.get(1).copied(), words.get(2).copied()) {
                    (Some("ascii"), Some("1.0")) => Format::Ascii,
                    (Some("binary_little_endian"), Some("1.0")) => Format::Little,
                    (Some("binary_big_endian"), Some("1.0")) => Format::Big,
                    _ => {
                        return Err(bad(
                            "unknown format (ascii, binary_little_endian or binary_big_endian 1.0)",
                        ));
                    }
                })
            }
            Some("element") => {
                let (Some(name), Some(count)) = (words.get(1), words.get(2)) else {
                    return Err(bad("an element needs a name and a count"));
                };
                let count = count
                    .parse::<usize>()
                    .map_err(|_| bad("the element count is not a number"))?;
                elements.push(Element {
                    name: name.to_string(),
                    count,
                    properties: Vec::new(),
                });
            }
            Some("property") => {
                let Some(e) = elements.last_mut() else {
                    return Err(bad("a property before any element"));
                };
                let p = if words.get(1) == Some(&"list") {
                    match (
                        words.get(2).and_then(|w| Scalar::parse(w)),
                        words.get(3).and_then(|w| Scalar::parse(w)),
                        words.get(4),
                    ) {
                        (Some(c), Some(k), Some(name)) if !c.is_float() => Property {
                            name: name.to_string(),
                            list: Some(c),
                            kind: k,
                        },
                        _ => {
                            return Err(bad(
                                "a list property needs an integer count type, an item type and a name",
                            ));
                        }
                    }
                } else {
                    match (words.get(1).and_then(|w| Scalar::parse(w)), words.get(2)) {
                        (Some(k), Some(name)) => Property {
                            name: name.to_string(),
                            list: None,
                            kind: k,
                        },
                        _ => return Err(bad("a property needs a known type and a name")),
                    }
                };
                e.properties.push(p);
            }
            Some("end_header") => break,
            Some(other) => return Err(bad(&format!("unknown header keyword {other:?}"))),
        }
    }
    let format = format.ok_or_else(|| err("its header has no format line"))?;
    let body = &bytes[end..];
    let text_body = if format == Format::Ascii {
        std::str::from_utf8(body).map_err(|_| err("its ASCII body is not text"))?
    } else {
        ""
    };
    let mut r = Reader {
        format,
        bytes: body,
        at: 0,
        words: text_body.split_ascii_whitespace(),
    };
    let mut out = ImportedMesh::default();
    let mut vertices_read = false;
    for e in &elements {
        // Every element takes at least one byte (or word) per property.
        let min = e.properties.len().max(1);
        if e.count.saturating_mul(min) > r.left() {
            return Err(err(format!(
                "declares {} {} elements, more than its {} bytes can hold",
                e.count,
                e.name,
                body.len()
            )));
        }
        match e.name.as_str() {
            "vertex" if !vertices_read => {
                vertices_read = true;
                read_vertices(e, &mut r, &mut out, limits)?;
            }
            "face" => read_faces(e, &mut r, &mut out, limits)?,
            _ => skip(e, &mut r)?,
        }
    }
    out.mesh.validate().map_err(|e| err(e.to_string()))?;
    Ok(out)
}

fn find_end_of_header(bytes: &[u8]) -> Result<usize, FormatError> {
    const END: &[u8] = b"end_header";
    let limit = bytes.len().min(1 << 20);
    let at = bytes[..limit]
        .windows(END.len())
        .position(|w| w == END)
        .ok_or_else(|| err("has no `end_header` in its first megabyte, so it is not a PLY file"))?;
    // The line ends with \n or \r\n.
    let mut end = at + END.len();
    if bytes.get(end) == Some(&b'\r') {
        end += 1;
    }
    if bytes.get(end) != Some(&b'\n') {
        return Err(err("`end_header` is not followed by a newline"));
    }
    Ok(end + 1)
}

fn read_vertices(
    e: &Element,
    r: &mut Reader<'_>,
    out: &mut ImportedMesh,
    limits: &LoadLimits,
) -> Result<(), FormatError> {
    if e.count > limits.max_vertices {
        return Err(err(format!("more than {} vertices", limits.max_vertices)));
    }
    let find = |n: &str| {
        e.properties
            .iter()
            .position(|p| p.name == n && p.list.is_none())
    };
    let (Some(x), Some(y), Some(z)) = (find("x"), find("y"), find("z")) else {
        return Err(err("its vertices have no x, y and z"));
    };
    let colour = match (find("red"), find("green"), find("blue")) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    let mut values = vec![0.0f64; e.properties.len()];
    out.mesh.positions.reserve(e.count);
    out.mesh.colors.reserve(e.count);
    for i in 0..e.count {
        for (k, p) in e.properties.iter().enumerate() {
            values[k] = match p.list {
                None => r.value(p.kind)?,
                Some(c) => {
                    let n = r.value(c)?;
                    for _ in 0..list_len(n, i, "vertex")? {
                        r.value(p.kind)?;
                    }
                    0.0
                }
            };
        }
        let p = Point3::new(values[x] as f32, values[y] as f32, values[z] as f32);
        let c = match colour {
            None => [200, 200, 200, 255],
            Some(ch) => {
                let byte = |k: usize| {
                    let v = values[ch[k]];
                    if e.properties[ch[k]].kind.is_float() {
                        (v.clamp(0.0, 1.0) * 255.0).round() as u8
                    } else {
                        v.clamp(0.0, 255.0) as u8
                    }
                };
                [byte(0), byte(1), byte(2), 255]
            }
        };
        out.mesh.positions.push(p);
        out.mesh.colors.push(c);
    }
    Ok(())
}

fn list_len(n: f64, i: usize, what: &str) -> Result<usize, FormatError> {
    if !(0.0..=1024.0).contains(&n) || n.fract() != 0.0 {
        return Err(err(format!("{what} {i} has a list of {n} items")));
    }
    Ok(n as usize)
}

fn read_faces(
    e: &Element,
    r: &mut Reader<'_>,
    out: &mut ImportedMesh,
    limits: &LoadLimits,
) -> Result<(), FormatError> {
    let Some(indices) = e
        .properties
        .iter()
        .position(|p| p.list.is_some() && (p.name == "vertex_indices" || p.name == "vertex_index"))
    else {
        return Err(err("its faces have no vertex_indices list"));
    };
    let object = e
        .properties
        .iter()
        .position(|p| p.name == "object_id" && p.list.is_none() && !p.kind.is_float());
    let nv = out.mesh.num_vertices();
    let mut corners: Vec<u32> = Vec::new();
    for i in 0..e.count {
        corners.clear();
        let mut id = InstanceId::NONE;
        for (k, p) in e.properties.iter().enumerate() {
            match p.list {
                Some(c) => {
                    let n = list_len(r.value(c)?, i, "face")?;
                    for _ in 0..n {
                        let v = r.value(p.kind)?;
                        if k == indices {
                            if !(0.0..nv as f64).contains(&v) || v.fract() != 0.0 {
                                return Err(err(format!(
                                    "face {i} uses vertex {v} but there are {nv}"
                                )));
                            }
                            corners.push(v as u32);
                        }
                    }
                }
                None => {
                    let v = r.value(p.kind)?;
                    if Some(k) == object && v >= 0.0 && v < f64::from(u32::MAX) {
                        id = InstanceId(v as u32 + 1);
                    }
                }
            }
        }
        if corners.len() < 3 {
            continue; // points and edges have no surface
        }
        if out.mesh.num_triangles() + corners.len() - 2 > limits.max_triangles {
            return Err(err(format!("more than {} triangles", limits.max_triangles)));
        }
        for k in 1..corners.len() - 1 {
            out.mesh
                .push_triangle([corners[0], corners[k], corners[k + 1]], id);
        }
    }
    Ok(())
}

fn skip(e: &Element, r: &mut Reader<'_>) -> Result<(), FormatError> {
    for i in 0..e.count {
        for p in &e.properties {
            match p.list {
                None => {
                    r.value(p.kind)?;
                }
                Some(c) => {
                    for _ in 0..list_len(r.value(c)?, i, &e.name)? {
                        r.value(p.kind)?;
                    }
                }
            }
        }
    }
    Ok(())
}
