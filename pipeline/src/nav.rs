//! `homeseek navmesh build|export-obj` and `homeseek nav path`.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::{Args, Subcommand, ValueEnum};
use homeseek_geometry::Point3;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_nav::{NavMesh, NavMeshSettings};
use serde::{Deserialize, Serialize};

#[derive(Subcommand)]
pub enum NavmeshCommand {
    /// Build a scene's navmesh and save it (`.hsnav`).
    Build(BuildArgs),
    /// Write a saved navmesh as OBJ, for viewing.
    ExportObj(ExportArgs),
}

#[derive(Subcommand)]
pub enum NavCommand {
    /// Exact shortest path(s) between points, on a scene or a saved navmesh.
    Path(PathArgs),
}

/// Agent presets.
#[derive(Clone, Copy, ValueEnum)]
pub enum Preset {
    /// Habitat's default agent: radius 0.1 m, height 1.5 m.
    Default,
    /// The ObjectNav agent: radius 0.18 m, height 0.88 m.
    Objectnav,
}

#[derive(Args)]
pub struct Agent {
    /// Agent preset.
    #[arg(long, value_enum, default_value = "objectnav")]
    preset: Preset,
    /// Override the voxel cell size (m).
    #[arg(long)]
    cell_size: Option<f32>,
}

impl Agent {
    fn settings(&self) -> NavMeshSettings {
        let mut s = match self.preset {
            Preset::Default => NavMeshSettings::default(),
            Preset::Objectnav => NavMeshSettings::objectnav(),
        };
        if let Some(cs) = self.cell_size {
            s.cell_size = cs;
        }
        s
    }
}

#[derive(Args)]
pub struct BuildArgs {
    /// The scene (.glb, .gltf or .obj).
    scene: PathBuf,
    #[command(flatten)]
    agent: Agent,
    /// Output file (default: the scene's path with `.hsnav`; a `.navmesh`
    /// name writes Habitat's format, which habitat-sim's
    /// `pathfinder.load_nav_mesh` reads).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub struct ExportArgs {
    /// A saved navmesh (`.hsnav`, or Habitat's `.navmesh`).
    navmesh: PathBuf,
    /// Output OBJ file.
    #[arg(long)]
    out: PathBuf,
}

#[derive(Args)]
pub struct PathArgs {
    /// A scene (its navmesh is built) or a saved navmesh (`.hsnav`, or
    /// Habitat's `.navmesh`).
    source: PathBuf,
    /// Start point `x,y,z` (projected onto the navmesh).
    #[arg(long, allow_hyphen_values = true)]
    from: Option<String>,
    /// End point `x,y,z` (projected onto the navmesh).
    #[arg(long, allow_hyphen_values = true)]
    to: Option<String>,
    /// A JSON file of queries, `[{"from": [x, y, z], "to": [x, y, z]}, ...]`, instead of --from/--to.
    #[arg(long, conflicts_with_all = ["from", "to"])]
    queries: Option<PathBuf>,
    #[command(flatten)]
    agent: Agent,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Serialize)]
struct NavReport {
    file: PathBuf,
    polygons: usize,
    vertices: usize,
    corners: usize,
    navigable_area: f32,
    islands: Vec<IslandReport>,
    build_ms: f64,
}

#[derive(Serialize)]
struct IslandReport {
    id: u32,
    area: f32,
    radius: f32,
    centroid: [f32; 3],
}

#[derive(Deserialize)]
struct Query {
    from: [f32; 3],
    to: [f32; 3],
}

#[derive(Serialize)]
struct PathReport {
    from: [f32; 3],
    to: [f32; 3],
    /// `null` when there is no path (off the mesh or another island).
    length: Option<f32>,
    points: Vec<[f32; 3]>,
}

fn parse_point(s: &str, what: &str) -> Result<Point3> {
    let v: Vec<f32> = s
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--{what} {s:?}: expected x,y,z"))?;
    match v[..] {
        [x, y, z] if v.iter().all(|c| c.is_finite()) => Ok(Point3::new(x, y, z)),
        _ => bail!("--{what} {s:?}: expected three finite numbers x,y,z"),
    }
}

fn load_or_build(source: &Path, agent: &Agent) -> Result<(NavMesh, f64)> {
    let ext = source.extension().and_then(|e| e.to_str()).unwrap_or("");
    if ext == "hsnav" || ext == "navmesh" {
        let bytes =
            std::fs::read(source).with_context(|| format!("{}: cannot read", source.display()))?;
        // `.navmesh` is Habitat's (Detour tiles, as `PathFinder.save_nav_mesh`
        // writes them); `.hsnav` homeseek's.
        let nav = if ext == "navmesh" {
            NavMesh::from_detour(&bytes)
        } else {
            NavMesh::from_bytes(&bytes)
        }
        .with_context(|| source.display().to_string())?;
        return Ok((nav, 0.0));
    }
    let scene = load_scene(source, None, &LoadLimits::default())?;
    let t = Instant::now();
    let nav = NavMesh::build(&scene.mesh, &agent.settings())
        .with_context(|| format!("{}: navmesh", source.display()))?;
    Ok((nav, t.elapsed().as_secs_f64() * 1e3))
}

fn build(a: BuildArgs) -> Result<()> {
    let (nav, ms) = load_or_build(&a.scene, &a.agent)?;
    let out = a.out.unwrap_or_else(|| a.scene.with_extension("hsnav"));
    // `--out x.navmesh` writes Habitat's format, anything else `.hsnav`.
    let bytes = if out.extension().is_some_and(|e| e == "navmesh") {
        nav.to_detour()
            .with_context(|| format!("{}: as a Habitat navmesh", out.display()))?
    } else {
        nav.to_bytes()
    };
    std::fs::write(&out, bytes).with_context(|| format!("{}: cannot write", out.display()))?;
    let report = NavReport {
        file: out,
        polygons: nav.polygons().len(),
        vertices: nav.vertices().len(),
        corners: nav.corner_count(),
        navigable_area: nav.navigable_area(),
        islands: nav
            .islands()
            .iter()
            .map(|i| IslandReport {
                id: i.id,
                area: i.area,
                radius: i.radius,
                centroid: i.centroid.into(),
            })
            .collect(),
        build_ms: ms,
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!("{}", report.file.display());
        println!(
            "  polygons    {}  (vertices {}, reflex corners {})",
            report.polygons, report.vertices, report.corners
        );
        println!(
            "  walkable    {:.2} m² in {} islands  (built in {:.1} ms)",
            report.navigable_area,
            report.islands.len(),
            report.build_ms
        );
        for i in report.islands.iter().take(8) {
            println!(
                "  island {:<3} {:>8.2} m²  radius {:.2} m  at y {:.2}",
                i.id, i.area, i.radius, i.centroid[1]
            );
        }
        if report.islands.len() > 8 {
            println!("  ... {} more islands", report.islands.len() - 8);
        }
    }
    Ok(())
}

fn export(a: ExportArgs) -> Result<()> {
    let (nav, _) = load_or_build(
        &a.navmesh,
        &Agent {
            preset: Preset::Objectnav,
            cell_size: None,
        },
    )?;
    std::fs::write(&a.out, nav.to_obj())
        .with_context(|| format!("{}: cannot write", a.out.display()))?;
    println!("{}", a.out.display());
    Ok(())
}

fn path(a: PathArgs) -> Result<()> {
    let queries: Vec<(Point3, Point3)> = match (&a.queries, &a.from, &a.to) {
        (Some(f), _, _) => {
            let text = std::fs::read_to_string(f)
                .with_context(|| format!("{}: cannot read", f.display()))?;
            let qs: Vec<Query> = serde_json::from_str(&text).with_context(|| {
                format!(
                    "{}: expected [{{\"from\": [x,y,z], \"to\": [x,y,z]}}, ...]",
                    f.display()
                )
            })?;
            qs.into_iter()
                .map(|q| (Point3::from(q.from), Point3::from(q.to)))
                .collect()
        }
        (None, Some(f), Some(t)) => vec![(parse_point(f, "from")?, parse_point(t, "to")?)],
        _ => bail!("give --from x,y,z and --to x,y,z, or --queries FILE"),
    };
    let (nav, _) = load_or_build(&a.source, &a.agent)?;
    let mut reports = Vec::with_capacity(queries.len());
    for (from, to) in queries {
        let p = nav.find_path(&from, &to)?;
        reports.push(PathReport {
            from: from.into(),
            to: to.into(),
            length: p.as_ref().map(|p| p.length),
            points: p
                .map(|p| p.points.iter().map(|q| (*q).into()).collect())
                .unwrap_or_default(),
        });
    }
    if a.json {
        if a.queries.is_some() {
            println!("{}", serde_json::to_string_pretty(&reports)?);
        } else {
            println!("{}", serde_json::to_string_pretty(&reports[0])?);
        }
    } else {
        for r in &reports {
            match r.length {
                Some(l) => {
                    let pts: Vec<String> = r
                        .points
                        .iter()
                        .map(|p| format!("({:.3}, {:.3}, {:.3})", p[0], p[1], p[2]))
                        .collect();
                    println!("{l:.4} m  {}", pts.join(" -> "));
                }
                None => println!(
                    "no path (a point is off the navmesh, or they lie on different islands)"
                ),
            }
        }
    }
    Ok(())
}

pub fn run_navmesh(c: NavmeshCommand) -> Result<()> {
    match c {
        NavmeshCommand::Build(a) => build(a),
        NavmeshCommand::ExportObj(a) => export(a),
    }
}

pub fn run_nav(c: NavCommand) -> Result<()> {
    match c {
        NavCommand::Path(a) => path(a),
    }
}
