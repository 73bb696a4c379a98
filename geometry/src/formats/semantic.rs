//! homeseek's semantic sidecar: `<scene>.semantic.json`.
//!
//! Geometry formats carry triangles; this file carries what they mean. Its
//! schema (version 1), with all lengths in metres, Y up and quaternions
//! `[x, y, z, w]`:
//!
//! ```json
//! {
//!   "format": "homeseek.semantic", "version": 1, "name": "home_000001",
//!   "levels":  [{"index": 0, "floor_y": 0.0, "ceiling_y": 2.7}],
//!   "rooms":   [{"id": 0, "category": "bedroom", "level": 0,
//!                "aabb": {"min": [x, y, z], "max": [x, y, z]}}],
//!   "objects": [{"instance_id": 7, "category": "chair", "mpcat40": 3,
//!                "room": 0, "level": 0,
//!                "aabb": {"min": [..], "max": [..]},
//!                "obb": {"center": [..], "half_extents": [..], "rotation": [0, s, 0, c]},
//!                "pickable": false, "receptacle": false,
//!                "support": {"kind": "floor"},          // or "wall", "unknown", {"kind": "object", "instance_id": 3}
//!                "surfaces": [{"min": [..], "max": [..]}],   // flat boxes on receptacles
//!                "triangles": {"first": 120, "count": 48},  // its triangles in the mesh
//!                "node": "chair_01"}],                      // or: the glTF node / OBJ object holding them
//!   "credits": [{"model": "Blend Swap CC-0#armchair", "name": "Armchair",
//!                "creator": "Absfrm", "license": "Public domain",
//!                "source": "BlendSwap-CC-0.sh3f", "instances": [7]}]
//! }
//! ```
//!
//! An object gives its triangles by `triangles` (a range in file order) or by
//! `node` (the name of a glTF node or OBJ object); either way those triangles
//! receive its `instance_id`. `mpcat40` is written for readers' convenience and
//! checked on load against the category. Rooms and objects may be empty (an
//! imported scan without annotations). `credits` (optional) names the
//! third-party models objects are made from, with author and licence.

use crate::instance::InstanceId;
use serde::{Deserialize, Serialize};
use std::string::String;

use super::{FormatError, ImportedMesh};
use crate::aabb::Aabb;
use crate::category::{ObjectCategory, RoomCategory};
use crate::math::{Point3, Vector3, quat_from_xyzw, quat_to_xyzw};
use crate::obb::Obb;
use crate::scene::{Level, ModelCredit, Room, Scene, SceneObject, Support, Surface};

/// The value of the `format` field.
pub const FORMAT: &str = "homeseek.semantic";
/// The schema version this build reads and writes.
pub const VERSION: u32 = 1;
const SRC: &str = "<semantic.json>";

#[derive(Serialize, Deserialize)]
struct File {
    format: String,
    version: u32,
    name: String,
    #[serde(default)]
    levels: Vec<LevelDto>,
    #[serde(default)]
    rooms: Vec<RoomDto>,
    #[serde(default)]
    objects: Vec<ObjectDto>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    credits: Vec<CreditDto>,
}

#[derive(Serialize, Deserialize)]
struct CreditDto {
    model: String,
    name: String,
    creator: String,
    license: String,
    source: String,
    instances: Vec<InstanceId>,
}

#[derive(Serialize, Deserialize)]
struct LevelDto {
    index: u32,
    floor_y: f32,
    ceiling_y: f32,
}

#[derive(Serialize, Deserialize, Clone, Copy)]
struct AabbDto {
    min: [f32; 3],
    max: [f32; 3],
}

#[derive(Serialize, Deserialize)]
struct RoomDto {
    id: u32,
    category: String,
    level: u32,
    aabb: AabbDto,
}

#[derive(Serialize, Deserialize)]
struct ObbDto {
    center: [f32; 3],
    half_extents: [f32; 3],
    rotation: [f32; 4],
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
enum SupportDto {
    Unknown,
    Floor,
    Wall,
    Object { instance_id: InstanceId },
}

#[derive(Serialize, Deserialize)]
struct RangeDto {
    first: usize,
    count: usize,
}

#[derive(Serialize, Deserialize)]
struct ObjectDto {
    instance_id: InstanceId,
    category: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    mpcat40: Option<u32>,
    #[serde(default)]
    room: Option<u32>,
    #[serde(default)]
    level: u32,
    aabb: AabbDto,
    obb: ObbDto,
    #[serde(default)]
    pickable: bool,
    #[serde(default)]
    receptacle: bool,
    #[serde(default = "unknown_support")]
    support: SupportDto,
    #[serde(default)]
    surfaces: Vec<AabbDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    triangles: Option<RangeDto>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    node: Option<String>,
}

fn unknown_support() -> SupportDto {
    SupportDto::Unknown
}

fn aabb_dto(b: &Aabb) -> AabbDto {
    AabbDto {
        min: b.min.into(),
        max: b.max.into(),
    }
}

fn aabb_of(d: &AabbDto, what: &str) -> Result<Aabb, FormatError> {
    let b = Aabb::new(Point3::from(d.min), Point3::from(d.max));
    if !d.min.iter().chain(&d.max).all(|v| v.is_finite()) || b.is_empty() {
        return Err(FormatError::new(
            SRC,
            format!("{what} has a non-finite or inverted box"),
        ));
    }
    Ok(b)
}

/// The sidecar for a scene, as pretty-printed JSON.
pub fn to_json(scene: &Scene) -> String {
    let file = File {
        format: FORMAT.into(),
        version: VERSION,
        name: scene.name.clone(),
        levels: scene
            .levels
            .iter()
            .map(|l| LevelDto {
                index: l.index,
                floor_y: l.floor_y,
                ceiling_y: l.ceiling_y,
            })
            .collect(),
        rooms: scene
            .rooms
            .iter()
            .map(|r| RoomDto {
                id: r.id,
                category: r.category.name().into(),
                level: r.level,
                aabb: aabb_dto(&r.aabb),
            })
            .collect(),
        objects: scene
            .objects
            .iter()
            .map(|o| ObjectDto {
                instance_id: o.instance_id,
                category: o.category.name().into(),
                mpcat40: Some(o.category.mpcat40_index()),
                room: o.room,
                level: o.level,
                aabb: aabb_dto(&o.aabb),
                obb: ObbDto {
                    center: o.obb.center.into(),
                    half_extents: o.obb.half_extents.into(),
                    rotation: quat_to_xyzw(&o.obb.rotation),
                },
                pickable: o.pickable,
                receptacle: o.receptacle,
                support: match o.support {
                    Support::Unknown => SupportDto::Unknown,
                    Support::Floor => SupportDto::Floor,
                    Support::Wall => SupportDto::Wall,
                    Support::Object(id) => SupportDto::Object { instance_id: id },
                },
                surfaces: o.surfaces.iter().map(|s| aabb_dto(&s.aabb)).collect(),
                triangles: Some(RangeDto {
                    first: o.triangles.start,
                    count: o.triangles.len(),
                }),
                node: None,
            })
            .collect(),
        credits: scene
            .credits
            .iter()
            .map(|c| CreditDto {
                model: c.model.clone(),
                name: c.name.clone(),
                creator: c.creator.clone(),
                license: c.license.clone(),
                source: c.source.clone(),
                instances: c.instances.clone(),
            })
            .collect(),
    };
    serde_json::to_string_pretty(&file).expect("the sidecar always serialises")
}

/// Combines an imported mesh with its sidecar into a validated [`Scene`].
pub fn apply(json: &[u8], imported: ImportedMesh) -> Result<Scene, FormatError> {
    let err = |m: String| FormatError::new(SRC, m);
    let file: File =
        serde_json::from_slice(json).map_err(|e| err(format!("not a valid sidecar: {e}")))?;
    if file.format != FORMAT {
        return Err(err(format!(
            "format is {:?}, expected {FORMAT:?}",
            file.format
        )));
    }
    if file.version != VERSION {
        return Err(err(format!(
            "schema version {} is not supported (this build reads {VERSION})",
            file.version
        )));
    }
    let ImportedMesh { mut mesh, parts } = imported;
    let levels = file
        .levels
        .iter()
        .map(|l| Level {
            index: l.index,
            floor_y: l.floor_y,
            ceiling_y: l.ceiling_y,
        })
        .collect();
    let mut rooms = Vec::with_capacity(file.rooms.len());
    for r in &file.rooms {
        let category =
            RoomCategory::from_name(&r.category).map_err(|e| err(format!("room {}: {e}", r.id)))?;
        rooms.push(Room {
            id: r.id,
            category,
            level: r.level,
            aabb: aabb_of(&r.aabb, &format!("room {}", r.id))?,
        });
    }
    let n = mesh.num_triangles();
    let mut objects = Vec::with_capacity(file.objects.len());
    for o in file.objects {
        let id = o.instance_id;
        let what = format!("object {id}");
        let category =
            ObjectCategory::from_name(&o.category).map_err(|e| err(format!("{what}: {e}")))?;
        if let Some(m) = o.mpcat40
            && m != category.mpcat40_index()
        {
            return Err(err(format!(
                "{what}: mpcat40 {m} does not match category {category} ({})",
                category.mpcat40_index()
            )));
        }
        let rotation = quat_from_xyzw(o.obb.rotation)
            .ok_or_else(|| err(format!("{what}: obb rotation is not a unit quaternion")))?;
        let obb = Obb {
            center: Point3::from(o.obb.center),
            half_extents: Vector3::from(o.obb.half_extents),
            rotation,
        };
        if !o
            .obb
            .center
            .iter()
            .chain(&o.obb.half_extents)
            .all(|v| v.is_finite())
        {
            return Err(err(format!("{what}: obb is not finite")));
        }
        let triangles = match (&o.triangles, &o.node) {
            (Some(r), _) => {
                let end = r.first.checked_add(r.count).filter(|&e| e <= n);
                let end = end.ok_or_else(|| {
                    err(format!(
                        "{what}: triangles {}+{} exceed the mesh's {n}",
                        r.first, r.count
                    ))
                })?;
                r.first..end
            }
            (None, Some(node)) => parts
                .iter()
                .find(|p| &p.0 == node)
                .map(|p| p.1.clone())
                .ok_or_else(|| err(format!("{what}: node {node:?} is not in the scene file")))?,
            (None, None) => 0..0,
        };
        mesh.triangle_instances[triangles.clone()].fill(id);
        let surfaces = o
            .surfaces
            .iter()
            .map(|s| aabb_of(s, &format!("{what} surface")).map(|aabb| Surface { aabb }))
            .collect::<Result<Vec<_>, _>>()?;
        objects.push(SceneObject {
            instance_id: id,
            category,
            aabb: aabb_of(&o.aabb, &what)?,
            obb,
            room: o.room,
            level: o.level,
            pickable: o.pickable,
            receptacle: o.receptacle,
            support: match o.support {
                SupportDto::Unknown => Support::Unknown,
                SupportDto::Floor => Support::Floor,
                SupportDto::Wall => Support::Wall,
                SupportDto::Object { instance_id } => Support::Object(instance_id),
            },
            surfaces,
            triangles,
        });
    }
    objects.sort_by_key(|o| o.instance_id);
    let scene = Scene {
        name: file.name,
        mesh,
        levels,
        rooms,
        objects,
        credits: file
            .credits
            .into_iter()
            .map(|c| ModelCredit {
                model: c.model,
                name: c.name,
                creator: c.creator,
                license: c.license,
                source: c.source,
                instances: c.instances,
            })
            .collect(),
    };
    scene.validate().map_err(|e| err(e.to_string()))?;
    Ok(scene)
}
