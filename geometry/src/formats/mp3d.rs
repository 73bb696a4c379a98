//! Matterport3D scenes as habitat-sim reads them: `<id>.glb` (the textured
//! mesh), `<id>_semantic.ply` (the same surfaces with an `object_id` per
//! face, see [`super::ply`]) and `<id>.house` (levels, regions with their
//! room labels, object categories with their mpcat40 index, and objects with
//! their region, category and oriented box).
//!
//! Matterport's files are Z-up; like habitat-sim (which turns `-Z` onto
//! gravity) homeseek maps `(x, y, z)` to `(x, z, -y)`, so the scene is Y-up
//! with the same handedness. The scene's mesh is the textured `.glb` when
//! it is there, each of its triangles labelled with the object of the
//! nearest semantic triangle; otherwise the semantic mesh itself. Object
//! `k` of the `.house` file is instance id `k + 1` (homeseek's 0 is "no
//! object"), its category the mpcat40 one, so the 21 MP3D ObjectNav goals
//! come out as [`crate::MP3D_OBJECTNAV`] names them.

use std::path::Path;
use std::string::String;
use std::vec::Vec;

use super::{FormatError, LoadLimits, ply, read_limited};
use crate::aabb::Aabb;
use crate::category::{ObjectCategory, RoomCategory};
use crate::instance::InstanceId;
use crate::math::{Point3, Vector3};
use crate::mesh::TriMesh;
use crate::obb::Obb;
use crate::scene::{Level, Room, Scene, SceneObject, Support};

const SRC: &str = "<house>";

/// A `.house` file's level (`L` line), in homeseek's Y-up frame.
#[derive(Clone, Debug, PartialEq)]
pub struct HouseLevel {
    /// Its index.
    pub index: i32,
    /// Its bounds.
    pub aabb: Aabb,
}

/// A `.house` region (`R` line): a room with Matterport's one-letter label.
#[derive(Clone, Debug, PartialEq)]
pub struct HouseRegion {
    /// Its index.
    pub index: i32,
    /// The level it belongs to (`-1` for none).
    pub level: i32,
    /// Matterport's label code (`a` bathroom, `b` bedroom, ..., `-` none).
    pub label: char,
    /// Its bounds.
    pub aabb: Aabb,
}

/// A `.house` category (`C` line).
#[derive(Clone, Debug, PartialEq)]
pub struct HouseCategory {
    /// Its index.
    pub index: i32,
    /// The raw category name (spaces for Matterport's `#`).
    pub raw_name: String,
    /// Its mpcat40 index.
    pub mpcat40_index: i32,
}

/// A `.house` object (`O` line).
#[derive(Clone, Debug, PartialEq)]
pub struct HouseObject {
    /// Its index (its faces' `object_id` in the semantic mesh).
    pub index: i32,
    /// The region it lies in (`-1` for none).
    pub region: i32,
    /// Its category's index (`-1` for none).
    pub category: i32,
    /// Its oriented box: centre, two axes and the half-sizes along them
    /// and along their cross product.
    pub center: Point3,
    /// The box's first two axes.
    pub axes: [Vector3; 2],
    /// Half-sizes along `axes[0]`, `axes[1]` and their cross product.
    pub radii: Vector3,
}

/// The parts of a `.house` file that homeseek uses.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct House {
    /// The house's name (`H` line).
    pub name: String,
    /// Levels.
    pub levels: Vec<HouseLevel>,
    /// Regions.
    pub regions: Vec<HouseRegion>,
    /// Categories.
    pub categories: Vec<HouseCategory>,
    /// Objects.
    pub objects: Vec<HouseObject>,
}

/// Matterport's Z-up point in homeseek's Y-up frame.
pub fn z_up_to_y_up(p: [f32; 3]) -> [f32; 3] {
    [p[0], p[2], -p[1]]
}

/// The room category of a Matterport region label (habitat-sim's table:
/// `a` bathroom, `b` bedroom, `c` closet, `d` dining room, `f` family room,
/// `h` hallway, `j` laundry room, `k` kitchen, `l` living room, `o` office,
/// `s` stairs, `t` toilet; every other label is [`RoomCategory::Other`]).
///
/// ```
/// use homeseek_geometry::formats::mp3d::region_category;
/// use homeseek_geometry::RoomCategory;
/// assert_eq!(region_category('k'), RoomCategory::Kitchen);
/// assert_eq!(region_category('t'), RoomCategory::Bathroom);
/// assert_eq!(region_category('Z'), RoomCategory::Other);
/// ```
pub fn region_category(label: char) -> RoomCategory {
    match label {
        'a' | 't' => RoomCategory::Bathroom,
        'b' => RoomCategory::Bedroom,
        'c' => RoomCategory::Closet,
        'd' => RoomCategory::DiningRoom,
        'f' | 'l' => RoomCategory::LivingRoom,
        'h' | 'e' => RoomCategory::Hallway,
        'j' => RoomCategory::LaundryRoom,
        'k' => RoomCategory::Kitchen,
        'o' => RoomCategory::Office,
        's' => RoomCategory::Stairwell,
        _ => RoomCategory::Other,
    }
}

/// Parses a `.house` file (`ASCII 1.1`).
///
/// ```
/// use homeseek_geometry::formats::mp3d::parse_house;
/// let text = "ASCII 1.1\n\
///     H house0 - 0 0 0 0 0 1 1 1 0 1  0 0 0 0 0  0 0 0 4 4 3  0 0 0 0 0\n\
///     L 0 1 -  2 2 0  0 0 0 4 4 3  0 0 0 0 0\n\
///     R 0 0 0 0 k  2 2 0  0 0 0 4 4 3  3  0 0 0 0\n\
///     C 0 3 chair 3 chair 0 0 0 0 0\n\
///     O 0 0 0  1 1 0.5  1 0 0  0 1 0  0.3 0.3 0.5 0 0 0 0 0 0 0 0\n";
/// let h = parse_house(text).unwrap();
/// assert_eq!((h.regions[0].label, h.objects[0].category), ('k', 0));
/// // Z-up (1, 1, 0.5) is Y-up (1, 0.5, -1).
/// assert_eq!(h.objects[0].center.y, 0.5);
/// ```
pub fn parse_house(text: &str) -> Result<House, FormatError> {
    let mut lines = text.lines().enumerate();
    match lines.next() {
        Some((_, l)) if l.trim() == "ASCII 1.1" => {}
        _ => {
            return Err(FormatError::new(
                SRC,
                "does not start with `ASCII 1.1`, so it is not a Matterport3D .house file",
            ));
        }
    }
    let mut house = House::default();
    for (n, line) in lines {
        let t: Vec<&str> = line.split_whitespace().collect();
        let Some(kind) = t.first() else { continue };
        let at = |k: usize| -> Result<&str, FormatError> {
            t.get(k).copied().ok_or_else(|| {
                FormatError::new(SRC, format!("line {}: `{kind}` line is too short", n + 1))
            })
        };
        let int = |k: usize| -> Result<i32, FormatError> {
            let w = at(k)?;
            w.parse::<i32>().map_err(|_| {
                FormatError::new(SRC, format!("line {}: {w:?} is not an integer", n + 1))
            })
        };
        let num = |k: usize| -> Result<f32, FormatError> {
            let w = at(k)?;
            w.parse::<f32>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    FormatError::new(SRC, format!("line {}: {w:?} is not a finite number", n + 1))
                })
        };
        let vec3 =
            |k: usize| -> Result<[f32; 3], FormatError> { Ok([num(k)?, num(k + 1)?, num(k + 2)?]) };
        let point =
            |k: usize| -> Result<Point3, FormatError> { Ok(Point3::from(z_up_to_y_up(vec3(k)?))) };
        let bbox = |k: usize| -> Result<Aabb, FormatError> {
            let (lo, hi) = (z_up_to_y_up(vec3(k)?), z_up_to_y_up(vec3(k + 3)?));
            let b = Aabb::from_points([Point3::from(lo), Point3::from(hi)].iter());
            Ok(b)
        };
        match *kind {
            "H" => house.name = at(1)?.to_string(),
            "L" => house.levels.push(HouseLevel {
                index: int(1)?,
                aabb: bbox(7)?,
            }),
            "R" => house.regions.push(HouseRegion {
                index: int(1)?,
                level: int(2)?,
                label: at(5)?.chars().next().unwrap_or('-'),
                aabb: bbox(9)?,
            }),
            "C" => house.categories.push(HouseCategory {
                index: int(1)?,
                raw_name: at(3)?.replace('#', " "),
                mpcat40_index: int(4)?,
            }),
            "O" => house.objects.push(HouseObject {
                index: int(1)?,
                region: int(2)?,
                category: int(3)?,
                center: point(4)?,
                axes: [
                    Vector3::from(z_up_to_y_up(vec3(7)?)),
                    Vector3::from(z_up_to_y_up(vec3(10)?)),
                ],
                // Half-sizes are lengths along the axes: not rotated.
                radii: Vector3::from(vec3(13)?),
            }),
            _ => {} // images, panoramas, portals, surfaces, vertices, segments
        }
    }
    Ok(house)
}

impl HouseObject {
    /// Its box as a gravity-aligned [`Obb`]: Matterport's object boxes have
    /// two horizontal axes; a box that does not is given the axis-aligned
    /// box around its corners.
    pub fn obb(&self) -> Obb {
        let [a0, a1] = self.axes;
        let (n0, n1) = (a0.norm(), a1.norm());
        let horizontal =
            n0 > 1e-6 && n1 > 1e-6 && (a0.y / n0).abs() < 1e-3 && (a1.y / n1).abs() < 1e-3;
        let r = self.radii.map(f32::abs);
        if horizontal {
            // Local x along a0, local z along a1 (the box is symmetric, so
            // the sign of each axis does not matter); up is the third axis.
            let yaw = libm::atan2f(-a0.z, a0.x);
            return Obb::new(self.center, Vector3::new(r.x, r.z, r.y), yaw);
        }
        let up = a0.cross(&a1);
        let axes = [a0, a1, up].map(|a| {
            let n = a.norm();
            if n > 1e-12 { a / n } else { a }
        });
        let corners = (0..8).map(|i| {
            let s = |b: usize, k: usize| {
                if i & b == 0 {
                    -[r.x, r.y, r.z][k]
                } else {
                    [r.x, r.y, r.z][k]
                }
            };
            self.center + axes[0] * s(1, 0) + axes[1] * s(2, 1) + axes[2] * s(4, 2)
        });
        let corners: Vec<Point3> = corners.collect();
        Obb::from_aabb(&Aabb::from_points(corners.iter()))
    }
}

/// Builds the scene from a parsed house, its semantic mesh (object ids as
/// instance ids `k + 1`) and, when there is one, the textured mesh (all
/// already Y-up).
pub fn build_scene(
    name: &str,
    house: &House,
    semantic: &TriMesh,
    textured: Option<TriMesh>,
) -> Result<Scene, FormatError> {
    let err = |m: String| FormatError::new(SRC, m);
    let labelled = match textured {
        None => semantic.clone(),
        Some(mesh) => super::scan::transfer_labels(semantic, mesh),
    };
    let known: std::collections::BTreeSet<u32> = house
        .objects
        .iter()
        .filter(|o| o.index >= 0)
        .map(|o| o.index as u32 + 1)
        .collect();
    let mesh = super::scan::group_by_instance(&labelled, &known);
    let mut levels: Vec<Level> = house
        .levels
        .iter()
        .enumerate()
        .map(|(i, l)| Level {
            index: i as u32,
            floor_y: l.aabb.min.y,
            ceiling_y: l.aabb.max.y.max(l.aabb.min.y + 0.1),
        })
        .collect();
    if levels.is_empty() {
        levels.push(super::scan::whole_level(&mesh));
    }
    let level_of = |l: i32| house.levels.iter().position(|x| x.index == l).unwrap_or(0) as u32;
    let mut rooms: Vec<Room> = Vec::new();
    for r in &house.regions {
        if r.index < 0 || rooms.iter().any(|x| x.id == r.index as u32) {
            return Err(err(format!(
                "region {} is negative or listed twice",
                r.index
            )));
        }
        rooms.push(Room {
            id: r.index as u32,
            category: region_category(r.label),
            level: level_of(r.level),
            aabb: r.aabb,
        });
    }
    let mut objects: Vec<SceneObject> = Vec::new();
    let mut by_id: Vec<&HouseObject> = house.objects.iter().filter(|o| o.index >= 0).collect();
    by_id.sort_by_key(|o| o.index);
    if by_id.windows(2).any(|w| w[0].index == w[1].index) {
        return Err(err("two objects share an index".into()));
    }
    for o in by_id {
        let id = InstanceId(o.index as u32 + 1);
        let range = super::scan::range_of(&mesh, id);
        let (start, end) = (range.start, range.end);
        let category = house
            .categories
            .iter()
            .find(|c| c.index == o.category)
            .and_then(|c| u32::try_from(c.mpcat40_index).ok())
            .and_then(ObjectCategory::from_mpcat40_index)
            .unwrap_or(ObjectCategory::Unlabeled);
        let obb = o.obb();
        let aabb = if end > start {
            mesh.triangles_aabb(start..end)
        } else {
            obb.aabb()
        };
        let region = house.regions.iter().find(|r| r.index == o.region);
        objects.push(SceneObject {
            instance_id: id,
            category,
            aabb,
            obb,
            room: region.map(|r| r.index as u32),
            level: region.map_or(0, |r| level_of(r.level)),
            pickable: false,
            receptacle: false,
            support: Support::Unknown,
            surfaces: Vec::new(),
            triangles: start..end,
        });
    }
    let scene = Scene {
        name: name.to_string(),
        mesh,
        levels,
        rooms,
        objects,
        credits: Vec::new(),
    };
    scene.validate().map_err(|e| err(e.to_string()))?;
    Ok(scene)
}

/// Loads `<dir>/<id>.house` with `<id>_semantic.ply` beside it and, when
/// present, `<id>.glb`.
pub fn load_mp3d(house_path: &Path, limits: &LoadLimits) -> Result<Scene, FormatError> {
    let id = house_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let dir = house_path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_default();
    let at = |e: FormatError, p: &Path| FormatError::new(p.display().to_string(), e.problem);
    let text = read_limited(house_path, limits)?;
    let text = std::str::from_utf8(&text)
        .map_err(|_| FormatError::new(house_path.display().to_string(), "is not text"))?;
    let house = parse_house(text).map_err(|e| at(e, house_path))?;
    let ply_path = dir.join(format!("{id}_semantic.ply"));
    let mut semantic = ply::import_ply(&read_limited(&ply_path, limits)?, limits)
        .map_err(|e| at(e, &ply_path))?
        .mesh;
    rotate(&mut semantic);
    let glb_path = dir.join(format!("{id}.glb"));
    let textured = if glb_path.exists() {
        Some(super::read_z_up_gltf(&glb_path, limits)?)
    } else {
        None
    };
    build_scene(&id, &house, &semantic, textured).map_err(|e| at(e, house_path))
}

fn rotate(mesh: &mut TriMesh) {
    for p in &mut mesh.positions {
        *p = Point3::from(z_up_to_y_up([p.x, p.y, p.z]));
    }
}
