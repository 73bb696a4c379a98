//! Scene files (behind the `std` feature): glTF 2.0 binary (`.glb`, what
//! Habitat scenes use), Wavefront OBJ import, their PNG and JPEG textures
//! ([`image`]), and homeseek's JSON semantic sidecar
//! (`<name>.semantic.json`, see [`semantic`]), the scan datasets (PLY,
//! Matterport3D, HM3D, Habitat's scene dataset configs) and Sweet Home 3D
//! furniture catalogues ([`sweethome3d`], zip archives read by [`zip`]).
//!
//! The byte-level functions ([`glb::export_glb`], [`glb::import_glb`],
//! [`obj::import_obj`], [`semantic::to_json`], [`semantic::apply`]) do no I/O;
//! [`save_scene`] and [`load_scene`] wrap them with files. Every loader checks
//! sizes against [`LoadLimits`] before it allocates, so a corrupt or hostile
//! file fails with an error that names it and the problem, in bounded memory.

pub mod glb;
mod gltf_doc;
pub mod hm3d;
pub mod image;
pub mod mp3d;
pub mod obj;
pub mod ply;
mod scan;
pub mod scene_dataset;
pub mod semantic;
pub mod sweethome3d;
pub mod zip;

use std::ops::Range;
use std::path::{Path, PathBuf};
use std::string::String;

use crate::mesh::TriMesh;
use crate::scene::Scene;

/// A file that could not be read or written: which one, and what is wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}: {problem}")]
pub struct FormatError {
    /// The file (or `"<bytes>"` for in-memory input).
    pub source_name: String,
    /// What is wrong with it.
    pub problem: String,
}

impl FormatError {
    pub(crate) fn new(source_name: impl Into<String>, problem: impl Into<String>) -> Self {
        FormatError {
            source_name: source_name.into(),
            problem: problem.into(),
        }
    }

    fn at(mut self, path: &Path) -> Self {
        self.source_name = path.display().to_string();
        self
    }
}

/// Size limits applied while loading, so hostile input cannot exhaust memory.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadLimits {
    /// Largest file read, in bytes.
    pub max_file_bytes: u64,
    /// Most vertices a mesh may have.
    pub max_vertices: usize,
    /// Most triangles a mesh may have.
    pub max_triangles: usize,
    /// Most texels one texture image may have (checked from its header,
    /// before it is decoded).
    pub max_texture_texels: usize,
}

impl Default for LoadLimits {
    /// 2 GiB files, 64 M vertices, 64 M triangles, 64 M texels per image
    /// (an 8192² texture): far above any indoor scan (an MP3D house is about
    /// 1 M triangles with 2048² textures).
    fn default() -> Self {
        LoadLimits {
            max_file_bytes: 2 << 30,
            max_vertices: 64 << 20,
            max_triangles: 64 << 20,
            max_texture_texels: 64 << 20,
        }
    }
}

/// A mesh read from a file, with the name of each node (glTF) or object
/// (OBJ) and the triangles it contributed, for the sidecar to refer to.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImportedMesh {
    /// All triangles, in file order.
    pub mesh: TriMesh,
    /// `(name, triangle range)` per node or OBJ object, in file order.
    pub parts: Vec<(String, Range<usize>)>,
}

/// Reads a whole file after checking its size against the limit.
pub(crate) fn read_limited(path: &Path, limits: &LoadLimits) -> Result<Vec<u8>, FormatError> {
    let name = path.display().to_string();
    let meta = std::fs::metadata(path)
        .map_err(|e| FormatError::new(&name, format!("cannot read: {e}")))?;
    if meta.len() > limits.max_file_bytes {
        return Err(FormatError::new(
            &name,
            format!(
                "is {} bytes, over the {}-byte limit",
                meta.len(),
                limits.max_file_bytes
            ),
        ));
    }
    std::fs::read(path).map_err(|e| FormatError::new(&name, format!("cannot read: {e}")))
}

/// What a glTF file in `dir` may name (external buffers, images): plain
/// relative file names beside it, read within the limits.
pub(crate) fn beside<'a>(
    dir: &'a Path,
    limits: &'a LoadLimits,
) -> impl Fn(&str) -> Result<Vec<u8>, String> + 'a {
    move |uri: &str| {
        if uri.contains("..") || uri.starts_with('/') || uri.contains(':') {
            return Err(format!(
                "refuses URI {uri:?} (only plain relative file names)"
            ));
        }
        read_limited(&dir.join(uri), limits).map_err(|e| e.to_string())
    }
}

/// A glTF file's mesh turned from Matterport's Z-up frame to Y-up; errors
/// name the file.
pub(crate) fn read_z_up_gltf(path: &Path, limits: &LoadLimits) -> Result<TriMesh, FormatError> {
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let mut m = glb::import_gltf(&read_limited(path, limits)?, &beside(&dir, limits), limits)
        .map_err(|e| e.at(path))?
        .mesh;
    for p in &mut m.positions {
        *p = crate::math::Point3::from(mp3d::z_up_to_y_up([p.x, p.y, p.z]));
    }
    Ok(m)
}

/// The sidecar path for a scene file: `dir/name.glb` → `dir/name.semantic.json`.
pub fn sidecar_path(scene_file: &Path) -> PathBuf {
    let stem = scene_file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    scene_file.with_file_name(format!("{stem}.semantic.json"))
}

/// Writes `dir/<name>.glb` and `dir/<name>.semantic.json`; returns both paths.
pub fn save_scene(scene: &Scene, dir: &Path) -> Result<(PathBuf, PathBuf), FormatError> {
    let io = |p: &Path, e: std::io::Error| {
        FormatError::new(p.display().to_string(), format!("cannot write: {e}"))
    };
    std::fs::create_dir_all(dir).map_err(|e| io(dir, e))?;
    let glb_path = dir.join(format!("{}.glb", scene.name));
    let json_path = sidecar_path(&glb_path);
    std::fs::write(&glb_path, glb::export_glb(scene)).map_err(|e| io(&glb_path, e))?;
    std::fs::write(&json_path, semantic::to_json(scene)).map_err(|e| io(&json_path, e))?;
    Ok((glb_path, json_path))
}

/// Loads a `.glb`, `.gltf`, `.obj` or `.ply` scene, with its semantic
/// sidecar when `<stem>.semantic.json` exists beside it (or at `sidecar`,
/// when given). Without a sidecar the scene has geometry and per-triangle
/// instance ids (from the file's `extras`, or a PLY's `object_id`) but no
/// rooms or objects. A Matterport3D scene (`<id>.house`, or `<id>.glb` with
/// the `.house` beside it and no sidecar) comes with its levels, regions and
/// objects ([`mp3d`]).
pub fn load_scene(
    path: &Path,
    sidecar: Option<&Path>,
    limits: &LoadLimits,
) -> Result<Scene, FormatError> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    // A Matterport3D scene: its .house (with the semantic PLY and the
    // .glb beside it), or its .glb when the .house is there and no
    // homeseek sidecar is.
    // An HM3D scene with semantics: its .semantic.txt, its .semantic.glb,
    // or its .glb when the .semantic.txt is there and no homeseek sidecar.
    let file_name = path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    // HM3D's files share the scene id up to the first dot:
    // `<id>.glb`, `<id>.basis.glb`, `<id>.semantic.glb`, `<id>.semantic.txt`.
    let id = file_name.split('.').next().unwrap_or_default();
    let hm3d_txt = path.with_file_name(format!("{id}.semantic.txt"));
    let own_sidecar = sidecar.is_some() || sidecar_path(path).exists();
    if file_name.ends_with(".semantic.txt") || (ext == "glb" && !own_sidecar && hm3d_txt.exists()) {
        let txt = if file_name.ends_with(".semantic.txt") {
            path.to_path_buf()
        } else {
            hm3d_txt
        };
        return hm3d::load_hm3d(&txt, limits);
    }
    let house = path.with_extension("house");
    if ext == "house"
        || (ext == "glb" && sidecar.is_none() && !sidecar_path(path).exists() && house.exists())
    {
        return mp3d::load_mp3d(&house, limits);
    }
    let bytes = read_limited(path, limits)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let imported = match ext.as_str() {
        "glb" | "gltf" => glb::import_gltf(&bytes, &beside(&dir, limits), limits),
        "obj" => {
            let load = |name: &str| -> Option<Vec<u8>> {
                if name.contains("..") || name.starts_with('/') {
                    return None;
                }
                read_limited(&dir.join(name), limits).ok()
            };
            obj::import_obj(&bytes, &load, limits)
        }
        "ply" => ply::import_ply(&bytes, limits),
        _ => Err(FormatError::new(
            "",
            format!(
                "unknown scene format {ext:?} (expected .glb, .gltf, .obj, .ply, or a \
                 Matterport3D .house)"
            ),
        )),
    }
    .map_err(|e| e.at(path))?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let side = sidecar
        .map(Path::to_path_buf)
        .unwrap_or_else(|| sidecar_path(path));
    if sidecar.is_some() || side.exists() {
        let json = read_limited(&side, limits)?;
        semantic::apply(&json, imported).map_err(|e| e.at(&side))
    } else {
        Ok(Scene {
            name: stem,
            mesh: imported.mesh,
            ..Scene::default()
        })
    }
}
