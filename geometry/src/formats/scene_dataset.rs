//! Habitat's scene dataset configs (`*.scene_dataset_config.json`): which
//! stage files make up a dataset, and the frame they are authored in.
//!
//! homeseek reads what it needs to find and orient scenes: the stages'
//! `default_attributes` (`up`, `front`; Habitat's defaults `[0, 1, 0]` and
//! `[0, 0, -1]`) and the stages' `paths` (file patterns relative to the
//! config, `*` and `?` matching within one path component, as Habitat's
//! globs do). A scene is named by its id: the stage file's name up to its
//! first dot (`TEEsavR23oF` for `00800-TEEsavR23oF/TEEsavR23oF.basis.glb`).
//! [`SceneDataset::load_scene`] loads it with [`super::load_scene`] (so
//! Matterport3D and HM3D semantics come along) and turns a plain stage
//! authored Z-up into homeseek's Y-up frame.

use std::path::{Path, PathBuf};
use std::string::String;
use std::vec::Vec;

use super::{FormatError, LoadLimits, load_scene, read_limited};
use crate::math::Point3;
use crate::scene::Scene;

/// The most stage files one config may name (a bound on hostile globs).
pub const MAX_STAGES: usize = 100_000;

/// A scene dataset config as homeseek uses it.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneDataset {
    /// The config file.
    pub path: PathBuf,
    /// The stages' up direction.
    pub up: [f32; 3],
    /// The stages' front direction.
    pub front: [f32; 3],
    /// Every stage file its patterns match, sorted.
    pub stages: Vec<PathBuf>,
}

/// A scene id: a stage file's name up to its first dot.
pub fn scene_id(stage: &Path) -> String {
    let name = stage
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    name.split('.').next().unwrap_or_default().to_string()
}

/// `*` (any run of characters) and `?` (one character) within one name.
fn matches(pattern: &[char], name: &[char]) -> bool {
    match (pattern.first(), name.first()) {
        (None, None) => true,
        (Some('*'), _) => {
            matches(&pattern[1..], name) || (!name.is_empty() && matches(pattern, &name[1..]))
        }
        (Some('?'), Some(_)) => matches(&pattern[1..], &name[1..]),
        (Some(p), Some(n)) if p == n => matches(&pattern[1..], &name[1..]),
        _ => false,
    }
}

/// The files under `dir` that a relative pattern matches, component by
/// component; `..` and absolute patterns are refused.
fn expand(dir: &Path, pattern: &str, out: &mut Vec<PathBuf>) -> Result<(), String> {
    if pattern.starts_with('/') || pattern.contains(':') || pattern.split('/').any(|c| c == "..") {
        return Err(format!(
            "refuses the path pattern {pattern:?} (only paths inside the dataset's folder)"
        ));
    }
    let mut frontier = vec![dir.to_path_buf()];
    let parts: Vec<&str> = pattern
        .split('/')
        .filter(|c| !c.is_empty() && *c != ".")
        .collect();
    for (k, part) in parts.iter().enumerate() {
        let last = k + 1 == parts.len();
        let mut next = Vec::new();
        for d in &frontier {
            if !part.contains(['*', '?']) {
                let p = d.join(part);
                if (last && p.is_file()) || (!last && p.is_dir()) {
                    next.push(p);
                }
                continue;
            }
            let pat: Vec<char> = part.chars().collect();
            let Ok(entries) = std::fs::read_dir(d) else {
                continue;
            };
            for e in entries.flatten() {
                let name: Vec<char> = e.file_name().to_string_lossy().chars().collect();
                let p = e.path();
                if matches(&pat, &name) && ((last && p.is_file()) || (!last && p.is_dir())) {
                    next.push(p);
                }
            }
            if next.len() + out.len() > MAX_STAGES {
                return Err(format!("its patterns match more than {MAX_STAGES} files"));
            }
        }
        frontier = next;
    }
    out.extend(frontier);
    Ok(())
}

impl SceneDataset {
    /// Reads a config and finds its stage files.
    pub fn load(path: &Path, limits: &LoadLimits) -> Result<SceneDataset, FormatError> {
        let name = path.display().to_string();
        let err = |m: String| FormatError::new(&name, m);
        let bytes = read_limited(path, limits)?;
        let doc: serde_json::Value = serde_json::from_slice(&bytes)
            .map_err(|e| err(format!("is not a JSON scene dataset config: {e}")))?;
        let stages = doc.get("stages");
        let vec3 = |key: &str, default: [f32; 3]| -> Result<[f32; 3], FormatError> {
            let Some(v) = stages
                .and_then(|s| s.get("default_attributes"))
                .and_then(|a| a.get(key))
            else {
                return Ok(default);
            };
            let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(|| {
                err(format!(
                    "stages.default_attributes.{key} is not three numbers"
                ))
            })?;
            let mut out = [0.0f32; 3];
            for (o, x) in out.iter_mut().zip(a) {
                *o = x
                    .as_f64()
                    .map(|f| f as f32)
                    .filter(|f| f.is_finite())
                    .ok_or_else(|| {
                        err(format!(
                            "stages.default_attributes.{key} is not three numbers"
                        ))
                    })?;
            }
            Ok(out)
        };
        let up = vec3("up", [0.0, 1.0, 0.0])?;
        let front = vec3("front", [0.0, 0.0, -1.0])?;
        let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let mut files = Vec::new();
        if let Some(paths) = stages
            .and_then(|s| s.get("paths"))
            .and_then(|p| p.as_object())
        {
            for (ext, list) in paths {
                // Stage configs (.json) describe stages; the meshes are the rest.
                if ext == ".json" {
                    continue;
                }
                let list = list
                    .as_array()
                    .ok_or_else(|| err(format!("stages.paths[{ext:?}] is not a list")))?;
                for p in list {
                    let p = p
                        .as_str()
                        .ok_or_else(|| err(format!("stages.paths[{ext:?}] holds a non-string")))?;
                    expand(&dir, p, &mut files).map_err(&err)?;
                }
            }
        }
        files.sort();
        files.dedup();
        Ok(SceneDataset {
            path: path.to_path_buf(),
            up,
            front,
            stages: files,
        })
    }

    /// The stage file of scene `id` (see [`scene_id`]).
    pub fn stage(&self, id: &str) -> Option<&PathBuf> {
        self.stages.iter().find(|p| scene_id(p) == id)
    }

    /// True when the stages are authored Z-up (as Matterport3D and HM3D
    /// are), so homeseek turns them `(x, y, z)` to `(x, z, -y)`.
    pub fn z_up(&self) -> bool {
        self.up == [0.0, 0.0, 1.0]
    }

    /// Loads scene `id`. Matterport3D and HM3D stages come through their
    /// readers (which turn them Y-up); any other stage of a Z-up dataset is
    /// turned here.
    pub fn load_scene(&self, id: &str, limits: &LoadLimits) -> Result<Scene, FormatError> {
        let Some(stage) = self.stage(id) else {
            return Err(FormatError::new(
                self.path.display().to_string(),
                format!("names no scene {id:?} ({} scenes)", self.stages.len()),
            ));
        };
        let mut scene = load_scene(stage, None, limits)?;
        let file = stage
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let has_reader = stage.with_extension("house").exists()
            || stage
                .with_file_name(format!("{}.semantic.txt", scene_id(stage)))
                .exists();
        // Only a bare stage: a scene with semantics from a reader or a
        // sidecar is already in homeseek's frame.
        let bare = scene.objects.is_empty() && scene.rooms.is_empty();
        if self.z_up() && !has_reader && bare && !file.ends_with(".semantic.glb") {
            for p in &mut scene.mesh.positions {
                *p = Point3::new(p.x, p.z, -p.y);
            }
        }
        // Named by its id (`X`, not the file stem `X.basis`).
        if scene.name.is_empty() || scene.name.split('.').next() == Some(id) {
            scene.name = id.to_string();
        }
        Ok(scene)
    }
}
