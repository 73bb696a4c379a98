//! `homeseek scene gen|info|import`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand};
use homeseek_experiment::{Furniture, furniture_library};
use homeseek_geometry::formats::scene_dataset::{SceneDataset, scene_id};
use homeseek_geometry::formats::{LoadLimits, load_scene, save_scene};
use homeseek_geometry::procgen::{HomeParams, generate_furnished_home, generate_home};
use homeseek_geometry::{Aabb, Scene};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

/// Where generated homes go by default (Habitat's `data/scene_datasets` layout).
pub const DEFAULT_SCENES_DIR: &str = "data/scene_datasets/homeseek";

#[derive(Subcommand)]
pub enum SceneCommand {
    /// Generate procedural homes as `<out>/<name>.glb` + `<name>.semantic.json`.
    Gen(GenArgs),
    /// Print a scene's triangles, rooms and objects per category.
    Info(InfoArgs),
    /// Convert a .glb/.gltf/.obj scene (with an optional sidecar) into homeseek's files.
    Import(ImportArgs),
}

#[derive(Args)]
pub struct GenArgs {
    /// Seed of the first home; home k uses seed + k.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Rooms per home: a number (3-12) or a range like 3-12 (picked per seed).
    #[arg(long, default_value = "6")]
    rooms: String,
    /// How many homes.
    #[arg(long, default_value_t = 1)]
    count: u64,
    /// Optional furniture and small objects, 0-1.
    #[arg(long, default_value_t = 0.5)]
    clutter: f32,
    /// Room size scale, 0.7-1.6.
    #[arg(long, default_value_t = 1.0)]
    size: f32,
    /// Storeys, 1-3, each of `--rooms` rooms, joined by flights of stairs.
    #[arg(long, default_value_t = 1)]
    storeys: usize,
    /// What to furnish with: the built-in shapes, or real models from Sweet
    /// Home 3D catalogues (`apt-get install sweethome3d-furniture`); each
    /// model's author and licence go in the sidecar's `credits`.
    #[arg(long, value_enum, default_value = "builtin")]
    furniture: FurnitureArg,
    /// The folder of `.sh3f` catalogues for the Sweet Home 3D choices.
    #[arg(long, default_value = homeseek_geometry::formats::sweethome3d::DEFAULT_DIR)]
    furniture_dir: PathBuf,
    /// Output directory.
    #[arg(long, default_value = DEFAULT_SCENES_DIR)]
    out: PathBuf,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// `--furniture`.
#[derive(Clone, Copy, clap::ValueEnum)]
pub enum FurnitureArg {
    /// The generator's primitive shapes.
    Builtin,
    /// Sweet Home 3D models.
    Sweethome3d,
    /// The Sweet Home 3D models of which at least half the triangles are
    /// textured (pieces none of them fits keep the built-in shapes).
    Sweethome3dTextured,
}

impl From<FurnitureArg> for Furniture {
    fn from(f: FurnitureArg) -> Furniture {
        match f {
            FurnitureArg::Builtin => Furniture::Builtin,
            FurnitureArg::Sweethome3d => Furniture::Sweethome3d,
            FurnitureArg::Sweethome3dTextured => Furniture::Sweethome3dTextured,
        }
    }
}

#[derive(Args)]
pub struct InfoArgs {
    /// The scene file (.glb, .gltf, .obj, .ply; its .semantic.json is read
    /// when present; a Matterport3D .house, an HM3D .semantic.txt), or a
    /// Habitat `*.scene_dataset_config.json` (which lists its scenes).
    file: PathBuf,
    /// With a scene dataset config: the scene to describe (its id, e.g.
    /// `TEEsavR23oF`).
    #[arg(long)]
    scene: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub struct ImportArgs {
    /// The scene file (as for `scene info`), or a scene dataset config with
    /// `--scene`.
    file: PathBuf,
    /// With a scene dataset config: the scene to import (its id).
    #[arg(long)]
    scene: Option<String>,
    /// The semantic sidecar (default: STEM.semantic.json beside the file, if any).
    #[arg(long)]
    semantic: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = DEFAULT_SCENES_DIR)]
    out: PathBuf,
    /// Name of the written scene (default: the file's stem).
    #[arg(long)]
    name: Option<String>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

/// What `scene info` and `scene gen --json` print for a scene.
#[derive(Serialize)]
struct SceneReport {
    name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    file: Option<PathBuf>,
    #[serde(skip_serializing_if = "Option::is_none")]
    sidecar: Option<PathBuf>,
    triangles: usize,
    vertices: usize,
    levels: usize,
    bounds: Bounds,
    rooms: BTreeMap<String, usize>,
    objects: BTreeMap<String, usize>,
    pickable: usize,
    receptacles: usize,
    textures: TextureReport,
    /// Third-party models: one line of attribution each.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    credits: Vec<String>,
}

/// The scene's textured materials and what their images hold.
#[derive(Serialize)]
struct TextureReport {
    materials: usize,
    /// Distinct images (shared between materials).
    images: usize,
    textured_triangles: usize,
    /// Texel bytes of every image with its mip chain.
    bytes: usize,
}

#[derive(Serialize)]
struct Bounds {
    min: [f32; 3],
    max: [f32; 3],
}

impl SceneReport {
    fn new(scene: &Scene, file: Option<PathBuf>, sidecar: Option<PathBuf>) -> Self {
        let s = scene.summary();
        let b: Aabb = s.bounds;
        SceneReport {
            name: s.name,
            file,
            sidecar,
            triangles: s.triangles,
            vertices: s.vertices,
            levels: s.levels,
            bounds: Bounds {
                min: b.min.into(),
                max: b.max.into(),
            },
            rooms: s
                .rooms
                .iter()
                .map(|(k, v)| (k.name().to_string(), *v))
                .collect(),
            objects: s
                .objects
                .iter()
                .map(|(k, v)| (k.name().to_string(), *v))
                .collect(),
            pickable: s.pickable,
            receptacles: s.receptacles,
            textures: TextureReport {
                materials: scene.mesh.materials.len(),
                images: scene.mesh.textures().len(),
                textured_triangles: (0..scene.mesh.num_triangles())
                    .filter(|&t| scene.mesh.material_of(t).is_some())
                    .count(),
                bytes: scene.mesh.textures().iter().map(|t| t.memory_bytes()).sum(),
            },
            credits: scene.credits.iter().map(|c| c.attribution()).collect(),
        }
    }

    fn print_text(&self) {
        println!("{}", self.name);
        if let Some(f) = &self.file {
            println!("  file        {}", f.display());
        }
        if let Some(f) = &self.sidecar {
            println!("  semantics   {}", f.display());
        }
        println!(
            "  triangles   {}  (vertices {})",
            self.triangles, self.vertices
        );
        let (a, b) = (self.bounds.min, self.bounds.max);
        println!(
            "  bounds      [{:.2}, {:.2}, {:.2}] .. [{:.2}, {:.2}, {:.2}]  ({:.1} x {:.1} m)",
            a[0],
            a[1],
            a[2],
            b[0],
            b[1],
            b[2],
            b[0] - a[0],
            b[2] - a[2]
        );
        println!("  levels      {}", self.levels);
        let list = |m: &BTreeMap<String, usize>| {
            m.iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        println!(
            "  rooms       {}  ({})",
            self.rooms.values().sum::<usize>(),
            list(&self.rooms)
        );
        println!(
            "  objects     {}  ({})",
            self.objects.values().sum::<usize>(),
            list(&self.objects)
        );
        println!(
            "  pickable    {}, receptacles {}",
            self.pickable, self.receptacles
        );
        let t = &self.textures;
        if t.materials > 0 {
            println!(
                "  textures    {} images for {} materials on {} triangles ({:.1} MB with mips)",
                t.images,
                t.materials,
                t.textured_triangles,
                t.bytes as f64 / 1e6
            );
        } else {
            println!("  textures    none (vertex colours)");
        }
        if !self.credits.is_empty() {
            let licences: std::collections::BTreeSet<&str> = self
                .credits
                .iter()
                .filter_map(|c| c.rsplit_once(" (").map(|(_, l)| l))
                .filter_map(|l| l.split_once("), from").map(|(l, _)| l))
                .collect();
            println!(
                "  models      {} third-party models ({} licences; authors in the sidecar's credits)",
                self.credits.len(),
                licences.len()
            );
        }
    }
}

/// Parses `--rooms`: `N` or `A-B`.
fn parse_rooms(s: &str) -> Result<(usize, usize)> {
    let parse = |t: &str| {
        t.trim()
            .parse::<usize>()
            .with_context(|| format!("--rooms {s:?}: {t:?} is not a number"))
    };
    let (a, b) = match s.split_once('-') {
        Some((a, b)) => (parse(a)?, parse(b)?),
        None => {
            let n = parse(s)?;
            (n, n)
        }
    };
    if a > b || a < 3 || b > 12 {
        bail!("--rooms {s:?}: rooms must lie in 3-12 (a number, or a range like 3-12)");
    }
    Ok((a, b))
}

fn progress(count: u64, json: bool) -> ProgressBar {
    if json || count < 2 {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(count);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} homes  {elapsed} (eta {eta})")
            .expect("valid progress template"),
    );
    bar
}

fn gen_homes(a: GenArgs) -> Result<()> {
    let (lo, hi) = parse_rooms(&a.rooms)?;
    let library = furniture_library(a.furniture.into(), Some(&a.furniture_dir))
        .map_err(anyhow::Error::msg)?;
    if let Some(l) = &library
        && !a.json
    {
        println!("{}", l.describe());
    }
    let bar = progress(a.count, a.json);
    let mut reports = Vec::new();
    for k in 0..a.count {
        let seed = a
            .seed
            .checked_add(k)
            .context("--seed + --count overflows")?;
        let rooms = lo + (seed % (hi - lo + 1) as u64) as usize;
        let params = HomeParams {
            rooms,
            clutter: a.clutter,
            size_scale: a.size,
            storeys: a.storeys,
            ..HomeParams::default()
        };
        let scene = match &library {
            None => generate_home(&params, seed)?,
            Some(l) => generate_furnished_home(&params, seed, l.library())?,
        };
        let (glb, json) = save_scene(&scene, &a.out)?;
        let report = SceneReport::new(&scene, Some(glb), Some(json));
        if !a.json {
            bar.suspend(|| report.print_text());
        }
        reports.push(report);
        bar.inc(1);
    }
    bar.finish_and_clear();
    if a.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
    }
    Ok(())
}

fn is_dataset_config(p: &Path) -> bool {
    p.to_string_lossy().ends_with(".scene_dataset_config.json")
}

/// A scene from a file, or from a dataset config by id.
fn load(file: &Path, id: Option<&str>, semantic: Option<&Path>) -> Result<Scene> {
    let limits = LoadLimits::default();
    match (is_dataset_config(file), id) {
        (true, Some(id)) => Ok(SceneDataset::load(file, &limits)?.load_scene(id, &limits)?),
        (true, None) => bail!(
            "{} is a scene dataset config: name a scene with --scene (`homeseek scene info {}` lists them)",
            file.display(),
            file.display()
        ),
        (false, Some(_)) => bail!(
            "--scene needs a scene dataset config, not {}",
            file.display()
        ),
        (false, None) => Ok(load_scene(file, semantic, &limits)?),
    }
}

/// What `scene info` prints for a scene dataset config.
#[derive(Serialize)]
struct DatasetReport {
    config: PathBuf,
    up: [f32; 3],
    front: [f32; 3],
    scenes: Vec<DatasetScene>,
}

#[derive(Serialize)]
struct DatasetScene {
    id: String,
    file: PathBuf,
}

fn dataset_info(a: &InfoArgs) -> Result<()> {
    let d = SceneDataset::load(&a.file, &LoadLimits::default())?;
    let report = DatasetReport {
        config: d.path.clone(),
        up: d.up,
        front: d.front,
        scenes: d
            .stages
            .iter()
            .map(|f| DatasetScene {
                id: scene_id(f),
                file: f.clone(),
            })
            .collect(),
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
        return Ok(());
    }
    println!("{}", report.config.display());
    println!(
        "  frame       up {:?}, front {:?}{}",
        report.up,
        report.front,
        if d.z_up() {
            " (turned Y-up on load)"
        } else {
            ""
        }
    );
    println!("  scenes      {}", report.scenes.len());
    for s in report.scenes.iter().take(20) {
        println!("  {:<14} {}", s.id, s.file.display());
    }
    if report.scenes.len() > 20 {
        println!("  ... {} more", report.scenes.len() - 20);
    }
    Ok(())
}

fn info(a: InfoArgs) -> Result<()> {
    if is_dataset_config(&a.file) && a.scene.is_none() {
        return dataset_info(&a);
    }
    let scene = load(&a.file, a.scene.as_deref(), None)?;
    let side = homeseek_geometry::formats::sidecar_path(&a.file);
    let report = SceneReport::new(&scene, Some(a.file.clone()), side.exists().then_some(side));
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        report.print_text();
    }
    Ok(())
}

fn import(a: ImportArgs) -> Result<()> {
    let mut scene = load(&a.file, a.scene.as_deref(), a.semantic.as_deref())?;
    if let Some(n) = a.name {
        scene.name = n;
    }
    if scene.name.is_empty()
        || scene.name.contains(['/', '\\'])
        || Path::new(&scene.name).is_absolute()
    {
        bail!(
            "scene name {:?} cannot be a file name (use --name)",
            scene.name
        );
    }
    let (glb, json) = save_scene(&scene, &a.out)?;
    let report = SceneReport::new(&scene, Some(glb), Some(json));
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        report.print_text();
    }
    Ok(())
}

pub fn run(c: SceneCommand) -> Result<()> {
    match c {
        SceneCommand::Gen(a) => gen_homes(a),
        SceneCommand::Info(a) => info(a),
        SceneCommand::Import(a) => import(a),
    }
}
