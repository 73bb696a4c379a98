//! Sweet Home 3D furniture catalogues (`.sh3f`), as a
//! [`FurnitureLibrary`] for the procedural homes.
//!
//! A catalogue is a zip archive holding `PluginFurnitureCatalog.properties`
//! (a Java properties file: one numbered group of keys per piece, with its
//! name, category, size in centimetres, model path, author and the height
//! objects dropped on it rest at) and each piece's OBJ + MTL + texture
//! files. Debian's `sweethome3d-furniture` package installs five of them
//! under [`DEFAULT_DIR`], about 820 pieces under CC0 and CC-BY 3.0.
//!
//! [`SweetHome3d::open_dir`] reads every catalogue in a folder, keeps the
//! pieces whose name maps to an [`ObjectCategory`] the generator furnishes
//! with ([`category_of`]), and checks each one's model against its stated
//! size (some catalogue rows disagree with their own model; those are left
//! out and counted). Models are loaded when the generator first picks them
//! and then shared.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::string::{String, ToString};
use std::sync::{Arc, Mutex};
use std::vec::Vec;

use super::obj::import_obj;
use super::zip::ZipArchive;
use super::{FormatError, LoadLimits};
use crate::category::{ObjectCategory, RoomCategory};
use crate::error::GeometryError;
use crate::math::{Point3, Vector3};
use crate::mesh::TriMesh;
use crate::procgen::library::{FurnitureLibrary, FurnitureModel, fit_to_size, textured_share};
use crate::scene::ModelCredit;

/// Where Debian's `sweethome3d-furniture` package puts its catalogues.
pub const DEFAULT_DIR: &str = "/usr/share/sweethome3d/furniture";
/// What to do when no catalogue is found.
pub const INSTALL_ADVICE: &str = "install Debian's free furniture catalogues with `apt-get install sweethome3d-furniture` (they go to /usr/share/sweethome3d/furniture), or point at a folder of .sh3f files";
const CATALOG_FILE: &str = "PluginFurnitureCatalog.properties";
/// How far a model's proportions may differ from its catalogue size.
const SHAPE_TOLERANCE: f32 = 0.1;

/// Reads a Java properties file (ISO-8859-1 with `\uXXXX` escapes, `#` and
/// `!` comments, `key=value`, `key:value` or `key value`, and lines continued
/// by a trailing backslash). Later keys replace earlier ones.
///
/// ```
/// use homeseek_geometry::formats::sweethome3d::parse_properties;
/// let p = parse_properties(b"# comment\nname#1=Caf\\u00e9 table\nwidth#1 : 80\\\n  .5\n");
/// assert_eq!(p["name#1"], "Café table");
/// assert_eq!(p["width#1"], "80.5");
/// ```
pub fn parse_properties(bytes: &[u8]) -> HashMap<String, String> {
    // ISO-8859-1 maps each byte to the code point of the same value.
    let text: String = bytes.iter().map(|&b| b as char).collect();
    let mut out = HashMap::new();
    let mut logical = String::new();
    for line in text.lines() {
        // Leading blanks go, on continuation lines too.
        let line = line.trim_start();
        if logical.is_empty() && (line.starts_with('#') || line.starts_with('!') || line.is_empty())
        {
            continue;
        }
        let trailing = line.chars().rev().take_while(|&c| c == '\\').count();
        if trailing % 2 == 1 {
            logical.push_str(&line[..line.len() - 1]);
            continue;
        }
        logical.push_str(line);
        let (k, v) = split_entry(&logical);
        out.insert(k, v);
        logical.clear();
    }
    if !logical.is_empty() {
        let (k, v) = split_entry(&logical);
        out.insert(k, v);
    }
    out
}

/// Splits a logical line at its first unescaped `=`, `:` or whitespace and
/// unescapes both halves.
fn split_entry(line: &str) -> (String, String) {
    let chars: Vec<char> = line.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        match chars[i] {
            '\\' => i += 2,
            '=' | ':' | ' ' | '\t' | '\x0c' => break,
            _ => i += 1,
        }
    }
    let key: String = chars[..i.min(chars.len())].iter().collect();
    let mut j = i;
    while j < chars.len() && matches!(chars[j], ' ' | '\t' | '\x0c') {
        j += 1;
    }
    if j < chars.len() && matches!(chars[j], '=' | ':') {
        j += 1;
    }
    while j < chars.len() && matches!(chars[j], ' ' | '\t' | '\x0c') {
        j += 1;
    }
    let value: String = chars[j.min(chars.len())..].iter().collect();
    (unescape(&key), unescape(&value))
}

fn unescape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    let mut chars = s.chars();
    while let Some(c) = chars.next() {
        if c != '\\' {
            out.push(c);
            continue;
        }
        match chars.next() {
            Some('t') => out.push('\t'),
            Some('n') => out.push('\n'),
            Some('r') => out.push('\r'),
            Some('f') => out.push('\x0c'),
            Some('u') => {
                let hex: String = chars.by_ref().take(4).collect();
                match u32::from_str_radix(&hex, 16).ok().and_then(char::from_u32) {
                    Some(u) => out.push(u),
                    None => {
                        out.push_str("\\u");
                        out.push_str(&hex);
                    }
                }
            }
            Some(other) => out.push(other),
            None => {}
        }
    }
    out
}

/// One piece of a catalogue, as its properties describe it.
#[derive(Clone, Debug, PartialEq)]
pub struct CatalogPiece {
    /// Its id (`"Blend Swap CC-0#armchair"`).
    pub id: String,
    /// Its display name.
    pub name: String,
    /// The catalogue's category (`"Living room"`, `"Bathroom"`, ...).
    pub category: String,
    /// The OBJ's path inside the archive.
    pub model: String,
    /// Width (x), height (y) and depth (z) in centimetres.
    pub size_cm: [f32; 3],
    /// Where objects dropped on it rest, in centimetres above its bottom.
    pub drop_on_top_cm: Option<f32>,
    /// The rotation that stands the model up, row by row.
    pub model_rotation: Option<[f32; 9]>,
    /// Its author.
    pub creator: String,
    /// A door, window or staircase (never placed as furniture).
    pub architectural: bool,
}

/// A catalogue: its archive, licence and pieces.
#[derive(Debug)]
pub struct FurnitureCatalog {
    archive: ZipArchive,
    /// The file's name (`"BlendSwap-CC-0.sh3f"`).
    pub source: String,
    /// The licence the catalogue states for all its pieces.
    pub license: String,
    /// Its pieces in catalogue order.
    pub pieces: Vec<CatalogPiece>,
}

impl FurnitureCatalog {
    /// Opens the catalogue at `path`.
    pub fn open(path: &Path) -> Result<Self, FormatError> {
        let source = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        Self::from_archive(ZipArchive::open(path)?, &source)
    }

    /// Reads a catalogue from an opened archive; `source` names it in
    /// credits.
    ///
    /// ```
    /// use homeseek_geometry::formats::sweethome3d::FurnitureCatalog;
    /// use homeseek_geometry::formats::zip::ZipArchive;
    /// let mut empty = vec![0x50, 0x4b, 0x05, 0x06];
    /// empty.extend([0u8; 18]);
    /// let zip = ZipArchive::from_bytes("empty.sh3f", empty).unwrap();
    /// let err = FurnitureCatalog::from_archive(zip, "empty.sh3f").unwrap_err();
    /// assert!(err.to_string().contains("PluginFurnitureCatalog.properties"));
    /// ```
    pub fn from_archive(archive: ZipArchive, source: &str) -> Result<Self, FormatError> {
        let limits = LoadLimits::default();
        if !archive.contains(CATALOG_FILE) {
            return Err(FormatError::new(
                archive.name(),
                format!("has no {CATALOG_FILE}: not a Sweet Home 3D furniture catalogue"),
            ));
        }
        let props = parse_properties(&archive.read(CATALOG_FILE, &limits)?);
        let what = format!("{} {CATALOG_FILE}", archive.name());
        let mut indices: Vec<u32> = props
            .keys()
            .filter_map(|k| k.strip_prefix("id#"))
            .filter_map(|n| n.parse().ok())
            .collect();
        indices.sort_unstable();
        let mut pieces = Vec::new();
        for i in indices {
            let get = |key: &str| props.get(&format!("{key}#{i}")).map(|v| v.trim());
            let number = |key: &str| -> Result<Option<f32>, FormatError> {
                match get(key) {
                    None => Ok(None),
                    Some(v) => v
                        .parse::<f32>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .map(Some)
                        .ok_or_else(|| {
                            FormatError::new(
                                &what,
                                format!("piece {i}: {key} {v:?} is not a number"),
                            )
                        }),
                }
            };
            let (Some(name), Some(model)) = (get("name"), get("model")) else {
                return Err(FormatError::new(
                    &what,
                    format!("piece {i} has no name or no model"),
                ));
            };
            let mut size_cm = [0.0; 3];
            for (slot, key) in size_cm.iter_mut().zip(["width", "height", "depth"]) {
                match number(key)? {
                    Some(v) if v > 0.0 => *slot = v,
                    _ => {
                        return Err(FormatError::new(
                            &what,
                            format!("piece {i} ({name}) has no positive {key}"),
                        ));
                    }
                }
            }
            let model_rotation = match get("modelRotation") {
                None => None,
                Some(v) => {
                    let m: Vec<f32> = v
                        .split_whitespace()
                        .filter_map(|x| x.parse().ok())
                        .collect();
                    let m: [f32; 9] = m.try_into().map_err(|_| {
                        FormatError::new(
                            &what,
                            format!("piece {i} ({name}): modelRotation {v:?} is not nine numbers"),
                        )
                    })?;
                    Some(m)
                }
            };
            let yes = |key: &str| get(key).is_some_and(|v| v.eq_ignore_ascii_case("true"));
            pieces.push(CatalogPiece {
                id: get("id").unwrap_or_default().to_string(),
                name: name.to_string(),
                category: get("category").unwrap_or_default().to_string(),
                model: model.trim_start_matches('/').to_string(),
                size_cm,
                drop_on_top_cm: number("dropOnTopElevation")?.filter(|&d| d > 0.0),
                model_rotation,
                creator: get("creator").unwrap_or("unknown").to_string(),
                architectural: yes("doorOrWindow") || get("staircaseCutOutShape").is_some(),
            });
        }
        Ok(FurnitureCatalog {
            license: props
                .get("license")
                .cloned()
                .unwrap_or_else(|| "unstated".into()),
            source: source.to_string(),
            archive,
            pieces,
        })
    }

    /// Reads piece `index`'s model: its OBJ, materials and textures, stood
    /// up by its model rotation, in the catalogue's units (not yet scaled).
    pub fn load_model(&self, index: usize, limits: &LoadLimits) -> Result<TriMesh, FormatError> {
        let piece = self.pieces.get(index).ok_or_else(|| {
            FormatError::new(
                &self.source,
                format!("has {} pieces, not a piece {index}", self.pieces.len()),
            )
        })?;
        let obj = latin1_to_utf8(self.archive.read(&piece.model, limits)?);
        let dir = piece.model.rsplit_once('/').map_or("", |(d, _)| d);
        let load = |name: &str| {
            let path = if dir.is_empty() {
                name.to_string()
            } else {
                format!("{dir}/{name}")
            };
            let bytes = self.archive.read(&path, limits).ok()?;
            Some(if name.to_ascii_lowercase().ends_with(".mtl") {
                self.present_maps_only(&latin1_to_utf8(bytes), dir)
            } else {
                bytes
            })
        };
        let mut mesh = import_obj(&obj, &load, limits)
            .map_err(|e| FormatError::new(format!("{} {}", self.source, piece.model), e.problem))?
            .mesh;
        if let Some(m) = piece.model_rotation {
            for p in &mut mesh.positions {
                *p = Point3::new(
                    m[0] * p.x + m[1] * p.y + m[2] * p.z,
                    m[3] * p.x + m[4] * p.y + m[5] * p.z,
                    m[6] * p.x + m[7] * p.y + m[8] * p.z,
                );
            }
        }
        Ok(mesh)
    }

    /// An MTL file without the `map_Kd` statements that name images not in
    /// the archive (some catalogue models name a path on their author's
    /// disk): those materials show their diffuse colour, as in Sweet Home
    /// 3D itself.
    fn present_maps_only(&self, mtl: &[u8], dir: &str) -> Vec<u8> {
        let text = String::from_utf8_lossy(mtl);
        let present = |line: &str| {
            let words: Vec<&str> = line.split_whitespace().skip(1).collect();
            (0..words.len()).any(|k| {
                let name = words[k..].join(" ");
                let path = if dir.is_empty() {
                    name
                } else {
                    format!("{dir}/{name}")
                };
                self.archive.contains(&path)
            })
        };
        let mut out = String::with_capacity(text.len());
        for line in text.lines() {
            if line.trim_start().starts_with("map_Kd") && !present(line) {
                continue;
            }
            out.push_str(line);
            out.push('\n');
        }
        out.into_bytes()
    }

    /// Whether piece `index`'s model has the proportions its catalogue row
    /// states (within 10% on every axis), reading only its vertices.
    fn shape_matches(&self, index: usize, limits: &LoadLimits) -> Result<bool, FormatError> {
        let piece = &self.pieces[index];
        let obj = self.archive.read(&piece.model, limits)?;
        let (mut lo, mut hi) = ([f32::INFINITY; 3], [f32::NEG_INFINITY; 3]);
        for line in obj.split(|&b| b == b'\n') {
            let Some(rest) = line.strip_prefix(b"v ") else {
                continue;
            };
            let text = String::from_utf8_lossy(rest);
            let v: Vec<f32> = text
                .split_whitespace()
                .take(3)
                .filter_map(|x| x.parse().ok())
                .collect();
            let [x, y, z] = v[..] else { continue };
            let p = match piece.model_rotation {
                None => [x, y, z],
                Some(m) => [
                    m[0] * x + m[1] * y + m[2] * z,
                    m[3] * x + m[4] * y + m[5] * z,
                    m[6] * x + m[7] * y + m[8] * z,
                ],
            };
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        let ratio: Vec<f32> = (0..3).map(|k| (hi[k] - lo[k]) / piece.size_cm[k]).collect();
        if !ratio.iter().all(|r| r.is_finite() && *r > 0.0) {
            return Ok(false);
        }
        let mean = ratio.iter().sum::<f32>() / 3.0;
        Ok(ratio
            .iter()
            .all(|r| (r / mean - 1.0).abs() <= SHAPE_TOLERANCE))
    }
}

/// Text files in catalogues are UTF-8 or, in older ones, ISO-8859-1 (in
/// material names and comments): the latter become UTF-8.
fn latin1_to_utf8(bytes: Vec<u8>) -> Vec<u8> {
    match String::from_utf8(bytes) {
        Ok(s) => s.into_bytes(),
        Err(e) => e
            .into_bytes()
            .iter()
            .map(|&b| b as char)
            .collect::<String>()
            .into_bytes(),
    }
}

/// The category a piece stands for, from its name: the categories the
/// procedural homes furnish with, or `None` for everything else (lamps,
/// kitchen appliances, vehicles, people, doors, ...).
///
/// ```
/// use homeseek_geometry::formats::sweethome3d::category_of;
/// use homeseek_geometry::ObjectCategory;
/// assert_eq!(category_of("Corner sofa"), Some(ObjectCategory::Sofa));
/// assert_eq!(category_of("Chair with cushion"), Some(ObjectCategory::Chair));
/// assert_eq!(category_of("Bedside table"), Some(ObjectCategory::ChestOfDrawers));
/// assert_eq!(category_of("Toilet paper dispenser"), None);
/// assert_eq!(category_of("Bathmat"), None);
/// ```
pub fn category_of(name: &str) -> Option<ObjectCategory> {
    use ObjectCategory as C;
    // First match wins: the phrases that would be misread come first.
    const RULES: &[(&str, Option<ObjectCategory>)] = &[
        ("toilet paper", None),
        ("toilet brush", None),
        ("paper towel", None),
        ("shower curtain", None),
        ("shower head", None),
        ("shower door", None),
        ("lamp", None),
        ("tv remote", None),
        ("remote control", None),
        ("chest freezer", None),
        ("high chair", None),
        ("deck chair", None),
        ("changing table", None),
        ("bunk bed", None),
        ("mezzanine bed", None),
        ("baby bed", None),
        ("day bed", None),
        ("cup cake", None),
        ("bread box", None),
        ("trash can", None),
        ("clothes basket", None),
        ("clothes rack", None),
        ("washing machine", None),
        ("lower corner cabinet", None),
        ("upper corner cabinet", None),
        ("bedside table", Some(C::ChestOfDrawers)),
        ("coffee table", Some(C::Table)),
        ("tv stand", Some(C::Cabinet)),
        ("television cabinet", Some(C::Cabinet)),
        ("bar chair", Some(C::Stool)),
        ("abdominal bench", Some(C::GymEquipment)),
        ("indoor bike", Some(C::GymEquipment)),
        ("fitness tower", Some(C::GymEquipment)),
        ("treadmill", Some(C::GymEquipment)),
        ("lower cabinet", Some(C::Counter)),
        ("sink cabinet", Some(C::Sink)),
        ("sofa", Some(C::Sofa)),
        ("couch", Some(C::Sofa)),
        ("armchair", Some(C::Seating)),
        ("puff", Some(C::Seating)),
        ("bench", Some(C::Seating)),
        ("stool", Some(C::Stool)),
        ("chair", Some(C::Chair)),
        ("bed", Some(C::Bed)),
        ("desk", Some(C::Table)),
        ("table", Some(C::Table)),
        ("dresser", Some(C::ChestOfDrawers)),
        ("drawers", Some(C::ChestOfDrawers)),
        ("chest", Some(C::ChestOfDrawers)),
        ("wardrobe", Some(C::Cabinet)),
        ("cupboard", Some(C::Cabinet)),
        ("bookcase", Some(C::Cabinet)),
        ("cabinet", Some(C::Cabinet)),
        ("bath", Some(C::Bathtub)),
        ("bathtub", Some(C::Bathtub)),
        ("shower", Some(C::Shower)),
        ("toilet", Some(C::Toilet)),
        ("toilets", Some(C::Toilet)),
        ("sink", Some(C::Sink)),
        ("washbasin", Some(C::Sink)),
        ("basin", Some(C::Sink)),
        ("vanity", Some(C::Sink)),
        ("lavatory", Some(C::Sink)),
        ("towel", Some(C::Towel)),
        ("fireplace", Some(C::Fireplace)),
        ("tv", Some(C::TvMonitor)),
        ("television", Some(C::TvMonitor)),
        ("monitor", Some(C::TvMonitor)),
        ("plant", Some(C::Plant)),
        ("ficus", Some(C::Plant)),
        ("yucca", Some(C::Plant)),
        ("bonsai", Some(C::Plant)),
        ("orchids", Some(C::Plant)),
        ("spathiphyllum", Some(C::Plant)),
        ("flowers", Some(C::Plant)),
        ("tulips", Some(C::Plant)),
        ("cactus", Some(C::Plant)),
        ("cushion", Some(C::Cushion)),
        ("pillow", Some(C::Cushion)),
        ("mug", Some(C::Mug)),
        ("cup", Some(C::Mug)),
        ("bowl", Some(C::Bowl)),
        ("bottle", Some(C::Bottle)),
        ("can", Some(C::Can)),
        ("book", Some(C::Book)),
        ("teddy", Some(C::Toy)),
        ("toy", Some(C::Toy)),
        ("doll", Some(C::Toy)),
        ("box", Some(C::Box)),
        ("jacket", Some(C::Clothes)),
        ("trousers", Some(C::Clothes)),
        ("skirt", Some(C::Clothes)),
        ("suit", Some(C::Clothes)),
        ("shirt", Some(C::Clothes)),
        ("clothes", Some(C::Clothes)),
    ];
    let lower = name.to_lowercase();
    let words: Vec<&str> = lower
        .split(|c: char| !c.is_alphanumeric())
        .filter(|w| !w.is_empty())
        .collect();
    let has = |phrase: &str| {
        let p: Vec<&str> = phrase.split(' ').collect();
        words.windows(p.len()).any(|w| w == p.as_slice())
    };
    RULES.iter().find(|(p, _)| has(p)).and_then(|(_, c)| *c)
}

/// The room kind a catalogue category files pieces under.
pub fn room_of(category: &str) -> Option<RoomCategory> {
    match category {
        "Bedroom" => Some(RoomCategory::Bedroom),
        "Bathroom" => Some(RoomCategory::Bathroom),
        "Kitchen" => Some(RoomCategory::Kitchen),
        "Living room" => Some(RoomCategory::LivingRoom),
        "Office" => Some(RoomCategory::Office),
        _ => None,
    }
}

/// Every catalogue in a folder, as a furniture library.
///
/// ```no_run
/// use homeseek_geometry::formats::sweethome3d::{SweetHome3d, DEFAULT_DIR};
/// use homeseek_geometry::procgen::{generate_furnished_home, HomeParams};
/// let library = SweetHome3d::open_dir(DEFAULT_DIR.as_ref())?;
/// let home = generate_furnished_home(&HomeParams::default(), 1, &library)?;
/// for credit in &home.credits {
///     println!("{}", credit.attribution());
/// }
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Debug)]
pub struct SweetHome3d {
    catalogs: Vec<FurnitureCatalog>,
    /// (catalogue, piece) behind each model.
    pieces: Vec<(usize, usize)>,
    models: Vec<FurnitureModel>,
    loaded: Mutex<HashMap<usize, Arc<TriMesh>>>,
    limits: LoadLimits,
    /// Pieces of a furnished category left out because their model's shape
    /// disagrees with their catalogue size.
    pub misshapen: Vec<String>,
}

impl SweetHome3d {
    /// Reads every `.sh3f` file in `dir` (sorted by name, so the library and
    /// the homes made with it do not depend on the folder's order).
    pub fn open_dir(dir: &Path) -> Result<Self, FormatError> {
        let what = dir.display().to_string();
        let entries = std::fs::read_dir(dir)
            .map_err(|e| FormatError::new(&what, format!("{e}: {INSTALL_ADVICE}")))?;
        let mut files: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                p.extension()
                    .is_some_and(|x| x.eq_ignore_ascii_case("sh3f"))
            })
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(FormatError::new(
                &what,
                format!("holds no .sh3f furniture catalogue: {INSTALL_ADVICE}"),
            ));
        }
        let catalogs = files
            .iter()
            .map(|f| FurnitureCatalog::open(f))
            .collect::<Result<Vec<_>, _>>()?;
        Self::from_catalogs(catalogs, LoadLimits::default())
    }

    /// A library of these catalogues' pieces.
    pub fn from_catalogs(
        catalogs: Vec<FurnitureCatalog>,
        limits: LoadLimits,
    ) -> Result<Self, FormatError> {
        let mut lib = SweetHome3d {
            catalogs: Vec::new(),
            pieces: Vec::new(),
            models: Vec::new(),
            loaded: Mutex::new(HashMap::new()),
            limits,
            misshapen: Vec::new(),
        };
        for (c, catalog) in catalogs.iter().enumerate() {
            for (i, piece) in catalog.pieces.iter().enumerate() {
                if piece.architectural {
                    continue;
                }
                let Some(category) = category_of(&piece.name) else {
                    continue;
                };
                if !catalog.shape_matches(i, &lib.limits)? {
                    lib.misshapen
                        .push(format!("{} ({})", piece.id, catalog.source));
                    continue;
                }
                let [w, h, d] = piece.size_cm.map(|v| v / 100.0);
                lib.pieces.push((c, i));
                lib.models.push(FurnitureModel {
                    category,
                    room: room_of(&piece.category),
                    size: Vector3::new(w, h, d),
                    drop_height: piece.drop_on_top_cm.map(|v| (v / 100.0).min(h)),
                    credit: ModelCredit {
                        model: piece.id.clone(),
                        name: piece.name.clone(),
                        creator: piece.creator.clone(),
                        license: catalog.license.clone(),
                        source: catalog.source.clone(),
                        instances: Vec::new(),
                    },
                });
            }
        }
        lib.catalogs = catalogs;
        Ok(lib)
    }
}

impl SweetHome3d {
    /// One line on what the library holds.
    ///
    /// For example `furniture   312 Sweet Home 3D models from 5 catalogues
    /// (9 left out: their model disagrees with their catalogue size)`.
    pub fn describe(&self) -> String {
        let mut line = format!(
            "furniture   {} Sweet Home 3D models from {} catalogues",
            self.models.len(),
            self.catalogs.len()
        );
        if !self.misshapen.is_empty() {
            line += &format!(
                " ({} left out: their model disagrees with their catalogue size)",
                self.misshapen.len()
            );
        }
        line
    }

    /// The loaded meshes. A thread that panicked while holding the lock
    /// cannot have left a half-inserted entry, so a poisoned lock is used.
    fn cache(&self) -> std::sync::MutexGuard<'_, HashMap<usize, Arc<TriMesh>>> {
        self.loaded.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl SweetHome3d {
    /// Model `index`'s mesh read from its catalogue and fitted to its size,
    /// not cached.
    fn load(&self, index: usize) -> Result<TriMesh, GeometryError> {
        let model = self
            .models
            .get(index)
            .ok_or_else(|| GeometryError::FurnitureModel {
                model: format!("#{index}"),
                problem: format!("the library has {} models", self.models.len()),
            })?;
        let fail = |problem: String| GeometryError::FurnitureModel {
            model: model.credit.model.clone(),
            problem,
        };
        let (c, i) = self.pieces[index];
        let raw = self.catalogs[c]
            .load_model(i, &self.limits)
            .map_err(|e| fail(e.to_string()))?;
        fit_to_size(raw, model.size).map_err(fail)
    }
}

impl FurnitureLibrary for SweetHome3d {
    fn models(&self) -> &[FurnitureModel] {
        &self.models
    }

    fn mesh(&self, index: usize) -> Result<Arc<TriMesh>, GeometryError> {
        if let Some(m) = self.cache().get(&index) {
            return Ok(Arc::clone(m));
        }
        let mesh = Arc::new(self.load(index)?);
        self.cache().insert(index, Arc::clone(&mesh));
        Ok(mesh)
    }

    /// Counted on the model as [`FurnitureLibrary::mesh`] makes it (the
    /// same errors), without keeping it: choosing among all the models
    /// would otherwise keep every one.
    fn textured_share(&self, index: usize) -> Result<f32, GeometryError> {
        if let Some(m) = self.cache().get(&index) {
            return Ok(textured_share(m));
        }
        Ok(textured_share(&self.load(index)?))
    }
}
