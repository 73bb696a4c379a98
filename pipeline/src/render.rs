//! `homeseek render`: one agent camera's RGB, depth and semantic images.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use clap::Args;
use homeseek_geometry::Point3;
use homeseek_geometry::formats::{LoadLimits, load_scene};
use homeseek_render::gpu::GpuRasterizer;
use homeseek_render::{Camera, Outputs, Rasterizer, RenderError};
use serde::Serialize;

#[derive(Args)]
pub struct RenderArgs {
    /// The scene (.glb, .gltf or .obj).
    scene: PathBuf,
    /// The agent's position on the floor, `x,y,z`.
    #[arg(long, allow_hyphen_values = true)]
    pos: String,
    /// Heading in degrees: 0 looks along -Z, positive turns left.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    yaw: f32,
    /// Camera tilt in degrees, positive looks up.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    tilt: f32,
    /// Camera height above the agent's position (m); ObjectNav's is 0.88.
    #[arg(long, default_value_t = 0.88)]
    sensor_height: f32,
    /// Image width.
    #[arg(long, default_value_t = 640)]
    width: u32,
    /// Image height.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// Horizontal field of view in degrees.
    #[arg(long, default_value_t = 79.0)]
    hfov: f32,
    /// Output directory.
    #[arg(long)]
    out: PathBuf,
    /// Print the camera intrinsics and files as JSON.
    #[arg(long)]
    json: bool,
    /// Which renderer: the CPU rasterizer, or the wgpu backend (a GPU, or
    /// Mesa's lavapipe or llvmpipe where there is none; without a usable
    /// adapter it says why and renders on the CPU).
    #[arg(long, value_enum, default_value_t = Backend::Cpu)]
    backend: Backend,
}

/// A render backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Backend {
    /// The CPU rasterizer (the reference).
    Cpu,
    /// wgpu.
    Gpu,
}

#[derive(Serialize)]
struct Report {
    width: u32,
    height: u32,
    fx: f32,
    fy: f32,
    cx: f32,
    cy: f32,
    hfov_deg: f32,
    vfov_deg: f32,
    position: [f32; 3],
    /// The backend that drew the frame.
    backend: Backend,
    /// The GPU adapter, when the GPU drew it.
    adapter: Option<String>,
    /// Why `--backend gpu` fell back to the CPU.
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu_unavailable: Option<String>,
    files: Vec<PathBuf>,
}

/// A little-endian NPY (format 1.0) array of `shape` with dtype `descr`.
fn write_npy(path: &Path, descr: &str, shape: (u32, u32), data: &[u8]) -> Result<()> {
    let mut header = format!(
        "{{'descr': '{descr}', 'fortran_order': False, 'shape': ({}, {}), }}",
        shape.0, shape.1
    );
    // Pad with spaces so the data starts on a 64-byte boundary, newline last.
    while (10 + header.len() + 1) % 64 != 0 {
        header.push(' ');
    }
    header.push('\n');
    let mut f =
        std::fs::File::create(path).with_context(|| format!("{}: cannot write", path.display()))?;
    f.write_all(b"\x93NUMPY\x01\x00")?;
    f.write_all(&(header.len() as u16).to_le_bytes())?;
    f.write_all(header.as_bytes())?;
    f.write_all(data)?;
    Ok(())
}

pub(crate) fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    color: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("{}: cannot write", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(color);
    enc.set_depth(depth);
    enc.write_header()?
        .write_image_data(data)
        .with_context(|| format!("{}: cannot encode", path.display()))?;
    Ok(())
}

/// A stable, distinct colour per instance id (0 stays black).
fn id_color(id: u32) -> [u8; 3] {
    if id == 0 {
        return [0, 0, 0];
    }
    let h = id.wrapping_mul(2_654_435_761);
    [
        (h >> 24) as u8 | 0x40,
        (h >> 16) as u8 | 0x40,
        (h >> 8) as u8 | 0x40,
    ]
}

pub fn run(a: RenderArgs) -> Result<()> {
    let v: Vec<f32> = a
        .pos
        .split(',')
        .map(|t| t.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .with_context(|| format!("--pos {:?}: expected x,y,z", a.pos))?;
    let [x, y, z] = v[..] else {
        bail!("--pos {:?}: expected three numbers x,y,z", a.pos)
    };
    let scene = load_scene(&a.scene, None, &LoadLimits::default())?;
    let mut unavailable = None;
    let cam = Camera::from_agent(
        a.width,
        a.height,
        a.hfov,
        Point3::new(x, y, z),
        a.yaw.to_radians(),
        a.tilt.to_radians(),
        a.sensor_height,
    )?;
    // Without a usable adapter, `--backend gpu` says why and renders on
    // the CPU (the reference the GPU backend is tested against).
    let gpu = match a.backend {
        Backend::Cpu => None,
        Backend::Gpu => match GpuRasterizer::new(&scene.mesh) {
            Ok(g) => Some(g),
            Err(e @ (RenderError::Gpu(_) | RenderError::GpuUnsupported { .. })) => {
                eprintln!("warning: the GPU backend is unavailable ({e}); rendering on the CPU");
                unavailable = Some(e.to_string());
                None
            }
            Err(e) => return Err(e.into()),
        },
    };
    let (frame, adapter, backend) = match &gpu {
        None => (
            Rasterizer::new(&scene.mesh).render(&cam),
            None,
            Backend::Cpu,
        ),
        Some(gpu) => {
            let mut frames = gpu.render_batch(&[cam], Outputs::ALL)?;
            (frames.remove(0), Some(gpu.adapter_name()), Backend::Gpu)
        }
    };
    std::fs::create_dir_all(&a.out)
        .with_context(|| format!("{}: cannot create", a.out.display()))?;
    let (w, h) = (frame.width, frame.height);
    let rgb_path = a.out.join("rgb.png");
    write_png(
        &rgb_path,
        w,
        h,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &frame.rgb.concat(),
    )?;
    let depth_npy = a.out.join("depth.npy");
    write_npy(
        &depth_npy,
        "<f4",
        (h, w),
        &frame
            .depth
            .iter()
            .flat_map(|d| d.to_le_bytes())
            .collect::<Vec<u8>>(),
    )?;
    let depth_png = a.out.join("depth.png");
    let mm: Vec<u8> = frame
        .depth
        .iter()
        .flat_map(|d| ((d * 1000.0).round().clamp(0.0, 65535.0) as u16).to_be_bytes())
        .collect();
    write_png(
        &depth_png,
        w,
        h,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &mm,
    )?;
    let sem_npy = a.out.join("semantic.npy");
    write_npy(
        &sem_npy,
        "<u4",
        (h, w),
        &frame
            .semantic
            .iter()
            .flat_map(|s| s.to_le_bytes())
            .collect::<Vec<u8>>(),
    )?;
    let sem_png = a.out.join("semantic.png");
    write_png(
        &sem_png,
        w,
        h,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &frame
            .semantic
            .iter()
            .flat_map(|&s| id_color(s))
            .collect::<Vec<u8>>(),
    )?;
    let report = Report {
        width: w,
        height: h,
        fx: cam.fx,
        fy: cam.fy,
        cx: cam.cx,
        cy: cam.cy,
        hfov_deg: a.hfov,
        vfov_deg: cam.vfov_deg(),
        position: (cam.pose * Point3::origin()).into(),
        backend,
        adapter,
        gpu_unavailable: unavailable,
        files: vec![rgb_path, depth_npy, depth_png, sem_npy, sem_png],
    };
    if a.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "{}x{} fx {:.2} fy {:.2} cx {:.1} cy {:.1}",
            w, h, cam.fx, cam.fy, cam.cx, cam.cy
        );
        for f in &report.files {
            println!("  {}", f.display());
        }
    }
    Ok(())
}
