//! The scene as the client receives it: the `.glb`, its semantic sidecar
//! and the `.hsnav` navmesh, as bytes, with the SHA-256 of each that every
//! recording carries, so a replay can tell it runs on the same scene.

use homeseek_geometry::Scene;
use homeseek_geometry::formats::{LoadLimits, glb, semantic};
use homeseek_nav::NavMesh;
use homeseek_tasks::{SceneContext, TaskConfig};
use sha2::{Digest, Sha256};

use crate::error::ClientError;

/// The largest scene file the client takes (64 MiB: far above a procedural
/// home's 200 kB, and within what a browser tab holds comfortably).
pub const MAX_ASSET_BYTES: usize = 64 << 20;

/// The bytes a page fetches for a scene.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SceneAssets {
    /// The scene's name (the `.glb` file's stem).
    pub name: String,
    /// The `.glb`.
    pub glb: Vec<u8>,
    /// Its `<name>.semantic.json` sidecar (rooms, objects, surfaces).
    pub semantic: Vec<u8>,
    /// The navmesh (`.hsnav`, [`NavMesh::to_bytes`]).
    pub navmesh: Vec<u8>,
}

/// The SHA-256 digests a recording names its scene by, in lower-case hex.
#[derive(Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct AssetHashes {
    /// Of the `.glb` followed by the sidecar.
    pub scene_sha256: String,
    /// Of the `.hsnav`.
    pub navmesh_sha256: String,
}

impl SceneAssets {
    /// The assets of a scene already in memory: its `.glb` and sidecar as
    /// [`homeseek_geometry::formats::save_scene`] writes them, and `nav`'s bytes.
    ///
    /// ```
    /// use homeseek_client::SceneAssets;
    /// use homeseek_geometry::procgen::{HomeParams, generate_home};
    /// use homeseek_nav::NavMesh;
    /// use homeseek_tasks::TaskConfig;
    /// let scene = generate_home(&HomeParams { rooms: 3, ..HomeParams::default() }, 1).unwrap();
    /// let nav = NavMesh::build(&scene.mesh, &TaskConfig::objectnav().navmesh).unwrap();
    /// let assets = SceneAssets::from_scene(&scene, &nav);
    /// let ctx = assets.context(&TaskConfig::objectnav()).unwrap();
    /// assert_eq!(ctx.scene.rooms.len(), 3);
    /// assert_eq!(assets.hashes().navmesh_sha256.len(), 64);
    /// ```
    pub fn from_scene(scene: &Scene, nav: &NavMesh) -> Self {
        SceneAssets {
            name: scene.name.clone(),
            glb: glb::export_glb(scene),
            semantic: semantic::to_json(scene).into_bytes(),
            navmesh: nav.to_bytes(),
        }
    }

    /// The digests of the bytes.
    pub fn hashes(&self) -> AssetHashes {
        let mut scene = Sha256::new();
        scene.update(&self.glb);
        scene.update(&self.semantic);
        AssetHashes {
            scene_sha256: hex(&scene.finalize()),
            navmesh_sha256: hex(&Sha256::digest(&self.navmesh)),
        }
    }

    /// Parses the scene and the navmesh and prepares them for `config`'s
    /// task (its top-down map). Each file's problem is named with the file.
    pub fn context(&self, config: &TaskConfig) -> Result<SceneContext, ClientError> {
        let name = &self.name;
        for (what, bytes) in [
            ("glb", &self.glb),
            ("semantic.json", &self.semantic),
            ("hsnav", &self.navmesh),
        ] {
            if bytes.is_empty() {
                return Err(ClientError::input(format!("{name}.{what}"), "is empty"));
            }
            if bytes.len() > MAX_ASSET_BYTES {
                return Err(ClientError::input(
                    format!("{name}.{what}"),
                    format!(
                        "is {} bytes, over the client's {MAX_ASSET_BYTES}-byte limit",
                        bytes.len()
                    ),
                ));
            }
        }
        let limits = LoadLimits {
            max_file_bytes: MAX_ASSET_BYTES as u64,
            ..LoadLimits::default()
        };
        let imported = glb::import_glb(&self.glb, &limits)
            .map_err(|e| ClientError::input(format!("{name}.glb"), e.problem))?;
        let mut scene = semantic::apply(&self.semantic, imported)
            .map_err(|e| ClientError::input(format!("{name}.semantic.json"), e.problem))?;
        if scene.name.is_empty() {
            scene.name = name.clone();
        }
        let nav = NavMesh::from_bytes(&self.navmesh)
            .map_err(|e| ClientError::input(format!("{name}.hsnav"), e.to_string()))?;
        Ok(SceneContext::with_navmesh(scene, nav, config)?)
    }
}

fn hex(bytes: &[u8]) -> String {
    const DIGITS: &[u8; 16] = b"0123456789abcdef";
    let mut s = String::with_capacity(bytes.len() * 2);
    for b in bytes {
        s.push(DIGITS[usize::from(b >> 4)] as char);
        s.push(DIGITS[usize::from(b & 15)] as char);
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hex_is_lower_case_two_digits_a_byte() {
        assert_eq!(hex(&[0x00, 0x0f, 0xa5, 0xff]), "000fa5ff");
        // The empty input's SHA-256, a known value.
        assert_eq!(
            hex(&Sha256::digest(b"")),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855"
        );
    }

    #[test]
    fn corrupt_or_empty_assets_name_the_file() {
        let bad = SceneAssets {
            name: "home".into(),
            glb: b"not a glb".to_vec(),
            semantic: b"{}".to_vec(),
            navmesh: b"x".to_vec(),
        };
        let e = bad
            .context(&TaskConfig::objectnav())
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("home.glb:"), "{e}");
        let empty = SceneAssets {
            name: "home".into(),
            ..SceneAssets::default()
        };
        let e = empty
            .context(&TaskConfig::objectnav())
            .unwrap_err()
            .to_string();
        assert_eq!(e, "home.glb: is empty");
    }
}
