//! HM3D scenes with semantics as habitat-sim reads them: `<id>.glb` (the
//! textured mesh), `<id>.semantic.glb` (the same surfaces, each object's
//! vertices painted one colour) and `<id>.semantic.txt` (a header line
//! `HM3D Semantic Annotations`, then `id,RRGGBB,"category",region` per
//! object).
//!
//! A semantic triangle's object is the one whose colour at least two of its
//! corners have (else its first corner's); the textured mesh takes each
//! triangle's label from the nearest semantic triangle. Object ids are the
//! file's, as Habitat's semantic sensor reports them (they start at 1; 0 is
//! refused, being homeseek's "no object"). HM3D's raw category names map to
//! homeseek's categories by name with the common synonyms (`couch` is a
//! sofa, `tv` a TV monitor, `potted plant` a plant, ...), so the six HM3D
//! ObjectNav goals and the MP3D ones come out; names that match nothing are
//! [`ObjectCategory::Misc`]. Regions become rooms (HM3D has no room labels:
//! [`RoomCategory::Other`]) whose boxes hold their objects. Like Matterport3D
//! (and Habitat's HM3D scene dataset config, up `+Z`, front `+Y`), the files
//! are Z-up and become Y-up by `(x, y, z)` to `(x, z, -y)`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::string::String;
use std::vec::Vec;

use super::image::BASIS_ADVICE;
use super::{FormatError, LoadLimits, read_limited};
use crate::aabb::Aabb;
use crate::category::{ObjectCategory, RoomCategory};
use crate::instance::InstanceId;
use crate::mesh::{Rgba, TriMesh};
use crate::obb::Obb;
use crate::scene::{Room, Scene, SceneObject, Support};

const SRC: &str = "<semantic.txt>";
const HEADER: &str = "HM3D Semantic Annotations";

/// One line of `<id>.semantic.txt`.
#[derive(Clone, Debug, PartialEq)]
pub struct Hm3dObject {
    /// The object's id (its instance id).
    pub id: u32,
    /// The colour its vertices carry in the semantic mesh.
    pub color: [u8; 3],
    /// HM3D's raw category name.
    pub raw_category: String,
    /// Its region (room) number.
    pub region: i32,
}

/// Parses `<id>.semantic.txt`.
///
/// ```
/// use homeseek_geometry::formats::hm3d::parse_semantic_txt;
/// let objects = parse_semantic_txt("HM3D Semantic Annotations\n1,9F6C5A,\"couch\",0\n").unwrap();
/// assert_eq!((objects[0].id, objects[0].color), (1, [0x9f, 0x6c, 0x5a]));
/// ```
pub fn parse_semantic_txt(text: &str) -> Result<Vec<Hm3dObject>, FormatError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == HEADER => {}
        _ => {
            return Err(FormatError::new(
                SRC,
                format!("does not start with `{HEADER}`, so it is not an HM3D semantic.txt"),
            ));
        }
    }
    let mut out: Vec<Hm3dObject> = Vec::new();
    let mut ids = BTreeSet::new();
    for (n, line) in lines {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let bad = |m: String| FormatError::new(SRC, format!("line {}: {m}", n + 1));
        // The category is quoted and may hold commas: split around it.
        let (Some(q0), Some(q1)) = (line.find('"'), line.rfind('"')) else {
            return Err(bad("no quoted category name".into()));
        };
        if q1 <= q0 {
            return Err(bad("no quoted category name".into()));
        }
        let head: Vec<&str> = line[..q0].split(',').map(str::trim).collect();
        let tail = line[q1 + 1..].trim().trim_start_matches(',').trim();
        let (Some(id), Some(hex)) = (head.first(), head.get(1)) else {
            return Err(bad("needs id,RRGGBB,\"category\",region".into()));
        };
        let id: u32 = id
            .parse()
            .map_err(|_| bad(format!("{id:?} is not an object id")))?;
        if id == 0 {
            return Err(bad("object id 0 is homeseek's \"no object\"".into()));
        }
        if !ids.insert(id) {
            return Err(bad(format!("object {id} is listed twice")));
        }
        let rgb = u32::from_str_radix(hex, 16)
            .ok()
            .filter(|_| hex.len() == 6)
            .ok_or_else(|| bad(format!("{hex:?} is not an RRGGBB colour")))?;
        let region: i32 = tail
            .parse()
            .map_err(|_| bad(format!("{tail:?} is not a region number")))?;
        out.push(Hm3dObject {
            id,
            color: [(rgb >> 16) as u8, (rgb >> 8) as u8, rgb as u8],
            raw_category: line[q0 + 1..q1].to_string(),
            region,
        });
    }
    Ok(out)
}

/// homeseek's category for an HM3D raw category name.
///
/// ```
/// use homeseek_geometry::formats::hm3d::category_of;
/// use homeseek_geometry::ObjectCategory;
/// assert_eq!(category_of("couch"), ObjectCategory::Sofa);
/// assert_eq!(category_of("Kitchen Cabinet"), ObjectCategory::Cabinet);
/// assert_eq!(category_of("unknown gadget"), ObjectCategory::Misc);
/// ```
pub fn category_of(raw: &str) -> ObjectCategory {
    use ObjectCategory as C;
    let name = raw.trim().to_ascii_lowercase();
    let synonym = match name.as_str() {
        "couch" | "sofa chair" | "sectional" => Some(C::Sofa),
        "tv" | "television" | "monitor" | "computer monitor" | "tv screen" => Some(C::TvMonitor),
        "potted plant" | "plant pot" | "flower pot" | "flowers" | "flower" => Some(C::Plant),
        "armchair" | "office chair" | "dining chair" | "desk chair" => Some(C::Chair),
        "kitchen cabinet" | "wardrobe" | "cupboard" | "bathroom cabinet" | "tv stand" => {
            Some(C::Cabinet)
        }
        "dining table" | "coffee table" | "side table" | "desk" | "nightstand" | "end table" => {
            Some(C::Table)
        }
        "painting" | "frame" | "photo" | "poster" | "picture frame" => Some(C::Picture),
        "pillow" | "throw pillow" => Some(C::Cushion),
        "dresser" | "chest of drawers" | "drawers" => Some(C::ChestOfDrawers),
        "stair" | "staircase" | "step" | "steps" => Some(C::Stairs),
        "bath" | "bathtub" | "tub" => Some(C::Bathtub),
        "kitchen counter" | "countertop" | "kitchen island" => Some(C::Counter),
        "lamp" | "light" | "ceiling lamp" | "ceiling light" | "table lamp" | "floor lamp" => {
            Some(C::Lighting)
        }
        "door frame" | "doorframe" => Some(C::Door),
        "window frame" => Some(C::Window),
        "pillar" => Some(C::Column),
        "banister" | "handrail" | "stair rail" => Some(C::Railing),
        "shelf" | "bookshelf" | "bookcase" | "shelves" => Some(C::Shelving),
        "bed frame" => Some(C::Bed),
        "shower" | "shower wall" | "shower glass" => Some(C::Shower),
        _ => None,
    };
    synonym
        .or_else(|| ObjectCategory::from_name(&name).ok())
        .unwrap_or(C::Misc)
}

/// The semantic mesh's triangles labelled with their objects' ids.
fn label_semantic(mesh: &mut TriMesh, objects: &[Hm3dObject]) {
    let by_color: BTreeMap<[u8; 3], u32> = objects.iter().map(|o| (o.color, o.id)).collect();
    let rgb = |c: Rgba| [c[0], c[1], c[2]];
    for t in 0..mesh.num_triangles() {
        let [a, b, c] = mesh.triangles[t].map(|v| rgb(mesh.colors[v as usize]));
        let color = if a == b || a == c {
            a
        } else if b == c {
            b
        } else {
            a
        };
        mesh.triangle_instances[t] = by_color
            .get(&color)
            .map_or(InstanceId::NONE, |&i| InstanceId(i));
    }
}

/// Builds the scene from the parsed objects, the semantic mesh and, when
/// there is one, the textured mesh (both already Y-up).
pub fn build_scene(
    name: &str,
    objects: &[Hm3dObject],
    mut semantic: TriMesh,
    textured: Option<TriMesh>,
) -> Result<Scene, FormatError> {
    label_semantic(&mut semantic, objects);
    let labelled = match textured {
        None => semantic,
        Some(mesh) => super::scan::transfer_labels(&semantic, mesh),
    };
    let known: BTreeSet<u32> = objects.iter().map(|o| o.id).collect();
    let mesh = super::scan::group_by_instance(&labelled, &known);
    let levels = vec![super::scan::whole_level(&mesh)];
    let mut sorted: Vec<&Hm3dObject> = objects.iter().collect();
    sorted.sort_by_key(|o| o.id);
    let mut out_objects = Vec::new();
    let mut region_boxes: BTreeMap<u32, Aabb> = BTreeMap::new();
    for o in sorted {
        let id = InstanceId(o.id);
        let range = super::scan::range_of(&mesh, id);
        if range.is_empty() {
            continue; // an object no surface shows: nothing to see or box
        }
        let aabb = mesh.triangles_aabb(range.clone());
        let room = u32::try_from(o.region).ok();
        if let Some(r) = room {
            let b = region_boxes.entry(r).or_insert(Aabb::EMPTY);
            *b = b.including_point(&aabb.min).including_point(&aabb.max);
        }
        out_objects.push(SceneObject {
            instance_id: id,
            category: category_of(&o.raw_category),
            aabb,
            obb: Obb::from_aabb(&aabb),
            room,
            level: 0,
            pickable: false,
            receptacle: false,
            support: Support::Unknown,
            surfaces: Vec::new(),
            triangles: range,
        });
    }
    let rooms = region_boxes
        .into_iter()
        .map(|(id, aabb)| Room {
            id,
            category: RoomCategory::Other,
            level: 0,
            aabb,
        })
        .collect();
    let scene = Scene {
        name: name.to_string(),
        mesh,
        levels,
        rooms,
        objects: out_objects,
        credits: Vec::new(),
    };
    scene
        .validate()
        .map_err(|e| FormatError::new(SRC, e.to_string()))?;
    Ok(scene)
}

/// Loads `<dir>/<id>.semantic.txt` with `<id>.semantic.glb` and, when
/// present, `<id>.glb` beside it.
pub fn load_hm3d(txt_path: &Path, limits: &LoadLimits) -> Result<Scene, FormatError> {
    let file = txt_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let id = file
        .strip_suffix(".semantic.txt")
        .unwrap_or(&file)
        .to_string();
    let dir = txt_path.parent().map(Path::to_path_buf).unwrap_or_default();
    let named = |e: FormatError, p: &Path| FormatError::new(p.display().to_string(), e.problem);
    let text = read_limited(txt_path, limits)?;
    let text = std::str::from_utf8(&text)
        .map_err(|_| FormatError::new(txt_path.display().to_string(), "is not text"))?;
    let objects = parse_semantic_txt(text).map_err(|e| named(e, txt_path))?;
    let load_glb = |p: &Path| super::read_z_up_gltf(p, limits);
    let semantic = load_glb(&dir.join(format!("{id}.semantic.glb")))?;
    let plain = dir.join(format!("{id}.glb"));
    let textured = if plain.exists() {
        Some(load_glb(&plain)?)
    } else if dir.join(format!("{id}.basis.glb")).exists() {
        return Err(FormatError::new(
            dir.join(format!("{id}.basis.glb")).display().to_string(),
            format!("is the only textured mesh beside {file}: {BASIS_ADVICE}"),
        ));
    } else {
        None
    };
    build_scene(&id, &objects, semantic, textured).map_err(|e| named(e, txt_path))
}
