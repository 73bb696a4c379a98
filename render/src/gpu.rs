//! The wgpu backend (feature `gpu`): headless, offscreen, batched.
//!
//! A batch of cameras is drawn in one render pass into an atlas: each
//! camera gets its own viewport, and one draw call per camera selects its
//! matrices by instance index, so a whole batch is one submission and one
//! read-back. Three colour targets come back: `Rgba8Unorm` colour, planar
//! depth (interpolated in camera space, so exact at each pixel, and 0 where
//! nothing was drawn; stored as the bits of an `f32` in an `R32Uint` target,
//! since float targets are not renderable on GLES and WebGL2) and `R32Uint`
//! instance ids. Cameras come from a uniform array (storage buffers are not
//! readable from vertex shaders on every adapter). Depth testing uses
//! reversed z with an infinite far plane (`z = near / depth`), which keeps
//! full float precision at every distance; the far plane is applied per
//! fragment.
//!
//! The adapter is whatever wgpu finds: a real GPU, or on a machine without
//! one Mesa's software Vulkan driver (lavapipe; Debian's
//! `mesa-vulkan-drivers`) or its OpenGL one (llvmpipe through EGL;
//! `libgl1-mesa-dri`, `libegl-mesa0`). `WGPU_BACKEND` (e.g. `vulkan`, `gl`)
//! and `WGPU_ADAPTER_NAME` choose among several, as everywhere in wgpu;
//! [`GpuRasterizer::with_backends`] chooses in code. Before it creates
//! anything the backend checks what the adapter can do (render target
//! formats, colour attachments, uniform buffer size), so an adapter that
//! cannot run it gives [`RenderError::GpuUnsupported`] naming the missing
//! capability, never a panic.
//!
//! ```no_run
//! use homeseek_geometry::procgen::{generate_home, HomeParams};
//! use homeseek_geometry::Point3;
//! use homeseek_render::{gpu::GpuRasterizer, Camera, Outputs};
//! let scene = generate_home(&HomeParams::default(), 1).unwrap();
//! let gpu = GpuRasterizer::new(&scene.mesh).unwrap();
//! let c = scene.rooms[0].aabb.center();
//! let cams: Vec<Camera> = (0..64)
//!     .map(|k| Camera::from_agent(128, 128, 79.0, Point3::new(c.x, 0.0, c.z), k as f32 * 0.1, 0.0, 0.88).unwrap())
//!     .collect();
//! let frames = gpu.render_batch(&cams, Outputs::ALL).unwrap();
//! assert_eq!(frames.len(), 64);
//! ```

use std::borrow::Cow;
use std::format;
use std::string::String;
use std::sync::Mutex;
use std::vec;
use std::vec::Vec;

use homeseek_geometry::texture::{MaterialId, Texture, Wrap};
use homeseek_geometry::{TriMesh, Vector3};
use wgpu::util::DeviceExt;

use crate::camera::Camera;
use crate::error::RenderError;
use crate::frame::{Frame, Outputs};
use crate::raster::Renderer;

/// wgpu's backend set, for [`GpuRasterizer::with_backends`].
pub use wgpu::Backends;

/// The most pixels drawn in one submission (bounds the memory of the
/// atlas and its read-back buffers: 28 bytes a pixel).
pub const MAX_BATCH_PIXELS: u64 = 1 << 22;

const SHADER: &str = include_str!("gpu.wgsl");
/// Bytes per vertex: position (3 × f32), shaded colour (3 × f32), id
/// (u32), texture coordinates (2 × f32, already transformed).
const VERTEX_BYTES: u64 = 36;
/// Bytes per camera in the storage buffer (see `Cam` in the shader).
const CAMERA_BYTES: usize = 96;

/// Render targets for one atlas size, kept between calls.
struct Targets {
    size: (u32, u32),
    color: wgpu::Texture,
    depth: wgpu::Texture,
    ids: wgpu::Texture,
    zbuffer: wgpu::Texture,
    readback: [wgpu::Buffer; 3],
}

/// A mesh uploaded to a GPU, ready to render batches of cameras.
pub struct GpuRasterizer {
    device: wgpu::Device,
    queue: wgpu::Queue,
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    vertices: wgpu::Buffer,
    /// Runs of the vertex buffer that share a material, each with its
    /// texture's bind group (a 1×1 white texture for vertex colour alone).
    groups: Vec<(core::ops::Range<u32>, wgpu::BindGroup)>,
    max_side: u32,
    info: wgpu::AdapterInfo,
    targets: Mutex<Option<Targets>>,
}

fn gpu_err(what: &str, e: impl core::fmt::Display) -> RenderError {
    RenderError::Gpu(format!("{what}: {e}"))
}

/// The colour targets, in attachment order: colour, planar depth (as the
/// bits of an `f32`, so it works where float targets are not renderable,
/// as on GLES and WebGL2) and instance ids.
const TARGET_FORMATS: [wgpu::TextureFormat; 3] = [
    wgpu::TextureFormat::Rgba8Unorm,
    wgpu::TextureFormat::R32Uint,
    wgpu::TextureFormat::R32Uint,
];

/// Cameras per submission: the shader reads them from a uniform array of
/// this length (uniform buffers, unlike storage buffers in vertex shaders,
/// exist on every adapter wgpu supports, GL and WebGL2 included).
pub const CAMERAS_PER_SUBMISSION: usize = 64;

/// What the backend needs of an adapter, checked before anything is made,
/// so a missing capability is a typed error naming it, not a panic.
fn check_capabilities(adapter: &wgpu::Adapter) -> Result<(), RenderError> {
    let info = adapter.get_info();
    let unsupported = |missing: String| RenderError::GpuUnsupported {
        adapter: format!("{} ({:?})", info.name, info.backend),
        missing,
    };
    let read_back = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
    let needs = TARGET_FORMATS.map(|f| (f, read_back)).into_iter().chain([(
        wgpu::TextureFormat::Depth32Float,
        wgpu::TextureUsages::RENDER_ATTACHMENT,
    )]);
    for (format, usage) in needs {
        let allowed = adapter.get_texture_format_features(format).allowed_usages;
        if !allowed.contains(usage) {
            return Err(unsupported(format!("{format:?} render targets")));
        }
    }
    let limits = adapter.limits();
    if limits.max_color_attachments < TARGET_FORMATS.len() as u32 {
        return Err(unsupported(format!(
            "{} colour attachments (it has {})",
            TARGET_FORMATS.len(),
            limits.max_color_attachments
        )));
    }
    let uniform = (CAMERAS_PER_SUBMISSION * CAMERA_BYTES) as u64;
    if limits.max_uniform_buffer_binding_size < uniform {
        return Err(unsupported(format!(
            "a {uniform}-byte uniform buffer (it allows {})",
            limits.max_uniform_buffer_binding_size
        )));
    }
    Ok(())
}

impl GpuRasterizer {
    /// Finds an adapter (`WGPU_BACKEND` and `WGPU_ADAPTER_NAME` choose, as
    /// everywhere in wgpu), opens a device and uploads `mesh`.
    ///
    /// Errors when there is no adapter (no GPU and no software driver), the
    /// adapter lacks a capability the backend needs
    /// ([`RenderError::GpuUnsupported`] names it), or the mesh is empty or
    /// too large for one vertex buffer.
    pub fn new(mesh: &TriMesh) -> Result<GpuRasterizer, RenderError> {
        Self::with_instance(
            mesh,
            wgpu::InstanceDescriptor::new_without_display_handle_from_env(),
        )
    }

    /// As [`GpuRasterizer::new`], on the given backends only (for example
    /// `wgpu::Backends::GL` for OpenGL/GLES); the environment is ignored.
    pub fn with_backends(mesh: &TriMesh, backends: Backends) -> Result<GpuRasterizer, RenderError> {
        let mut desc = wgpu::InstanceDescriptor::new_without_display_handle();
        desc.backends = backends;
        Self::with_instance(mesh, desc)
    }

    fn with_instance(
        mesh: &TriMesh,
        desc: wgpu::InstanceDescriptor,
    ) -> Result<GpuRasterizer, RenderError> {
        if mesh.num_triangles() == 0 {
            return Err(RenderError::Gpu("the mesh has no triangles".into()));
        }
        let instance = wgpu::Instance::new(desc);
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            ..Default::default()
        }))
        .map_err(|e| {
            gpu_err(
                "no GPU adapter (install a Vulkan driver, e.g. Mesa's lavapipe)",
                e,
            )
        })?;
        check_capabilities(&adapter)?;
        let info = adapter.get_info();
        let limits = adapter.limits();
        let max_side = limits.max_texture_dimension_2d;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("homeseek-render"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }))
        .map_err(|e| gpu_err("the adapter refused a device", e))?;
        // wgpu's default handler panics on any error outside an error
        // scope. Every call here runs inside one; anything that still
        // escapes (a lost device) is logged, never a panic in the caller.
        device.on_uncaptured_error(std::sync::Arc::new(|e| {
            std::eprintln!("homeseek-render: wgpu error outside a scope: {e}");
        }));
        let setup = device.push_error_scope(wgpu::ErrorFilter::Validation);

        let bytes = (mesh.num_triangles() as u64) * 3 * VERTEX_BYTES;
        if bytes > limits.max_buffer_size {
            return Err(RenderError::Gpu(format!(
                "the mesh needs a {bytes}-byte vertex buffer; this adapter allows {}",
                limits.max_buffer_size
            )));
        }
        let (soup, runs) = vertex_bytes(mesh);
        let vertices = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("homeseek vertices"),
            contents: &soup,
            usage: wgpu::BufferUsages::VERTEX,
        });
        let texture_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("homeseek material"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: true },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Filtering),
                    count: None,
                },
            ],
        });
        let groups = upload_materials(&device, &queue, &texture_layout, mesh, runs, max_side)?;
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("homeseek shader"),
            source: wgpu::ShaderSource::Wgsl(Cow::Borrowed(SHADER)),
        });
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("homeseek cameras"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("homeseek pipeline layout"),
            bind_group_layouts: &[Some(&layout), Some(&texture_layout)],
            immediate_size: 0,
        });
        let attributes = [
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 0,
                shader_location: 0,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x3,
                offset: 12,
                shader_location: 1,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Uint32,
                offset: 24,
                shader_location: 2,
            },
            wgpu::VertexAttribute {
                format: wgpu::VertexFormat::Float32x2,
                offset: 28,
                shader_location: 3,
            },
        ];
        let target = |format| {
            Some(wgpu::ColorTargetState {
                format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })
        };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("homeseek pipeline"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &module,
                entry_point: Some("vs"),
                compilation_options: Default::default(),
                buffers: &[Some(wgpu::VertexBufferLayout {
                    array_stride: VERTEX_BYTES,
                    step_mode: wgpu::VertexStepMode::Vertex,
                    attributes: &attributes,
                })],
            },
            primitive: wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                // Both faces, as the CPU rasterizer.
                cull_mode: None,
                ..Default::default()
            },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: wgpu::TextureFormat::Depth32Float,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Greater),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState {
                module: &module,
                entry_point: Some("fs"),
                compilation_options: Default::default(),
                targets: &TARGET_FORMATS.map(target),
            }),
            multiview_mask: None,
            cache: None,
        });
        if let Some(e) = pollster::block_on(setup.pop()) {
            return Err(RenderError::GpuUnsupported {
                adapter: format!("{} ({:?})", info.name, info.backend),
                missing: format!("a pipeline it accepts: {e}"),
            });
        }
        Ok(GpuRasterizer {
            device,
            queue,
            pipeline,
            layout,
            vertices,
            groups,
            max_side,
            info,
            targets: Mutex::new(None),
        })
    }

    /// The adapter's name and backend, e.g. `llvmpipe (LLVM 15.0.6, 256
    /// bits) (Vulkan)`.
    pub fn adapter_name(&self) -> String {
        format!("{} ({:?})", self.info.name, self.info.backend)
    }

    /// Whether the adapter is a software renderer (lavapipe, llvmpipe).
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// One frame per camera, in order. All cameras must share a resolution;
    /// as many as fit go into each submission (at most
    /// [`MAX_BATCH_PIXELS`] pixels and the adapter's texture size).
    pub fn render_batch(
        &self,
        cameras: &[Camera],
        outputs: Outputs,
    ) -> Result<Vec<Frame>, RenderError> {
        let Some(first) = cameras.first() else {
            return Ok(Vec::new());
        };
        let (w, h) = (first.width, first.height);
        if let Some(c) = cameras.iter().find(|c| (c.width, c.height) != (w, h)) {
            return Err(RenderError::MixedResolutions {
                first: (w, h),
                other: (c.width, c.height),
            });
        }
        if w > self.max_side || h > self.max_side {
            return Err(RenderError::Resolution {
                width: w,
                height: h,
                max: self.max_side,
            });
        }
        // Atlas layout: columns × rows of w × h, the width padded so that
        // a row of 4-byte texels is a multiple of 256 bytes.
        let cols = (self.max_side / w).max(1);
        let by_pixels = (MAX_BATCH_PIXELS / (w as u64 * h as u64)).max(1) as u32;
        let per_batch = cols
            .saturating_mul(self.max_side / h)
            .min(by_pixels)
            .min(CAMERAS_PER_SUBMISSION as u32)
            .max(1);
        let mut frames = Vec::with_capacity(cameras.len());
        for chunk in cameras.chunks(per_batch as usize) {
            let n = chunk.len() as u32;
            let used_cols = n.min(cols);
            let rows = n.div_ceil(used_cols);
            let atlas_w = (used_cols * w).div_ceil(64) * 64;
            let atlas = (atlas_w, rows * h);
            frames.extend(self.render_chunk(chunk, used_cols, atlas, outputs)?);
        }
        Ok(frames)
    }

    fn render_chunk(
        &self,
        cameras: &[Camera],
        cols: u32,
        atlas: (u32, u32),
        outputs: Outputs,
    ) -> Result<Vec<Frame>, RenderError> {
        let (w, h) = (cameras[0].width, cameras[0].height);
        let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut guard = self
            .targets
            .lock()
            .map_err(|_| RenderError::Gpu("a render on another thread panicked".into()))?;
        if guard.as_ref().map(|t| t.size) != Some(atlas) {
            *guard = Some(self.make_targets(atlas));
        }
        let targets = guard.as_ref().expect("made above");
        // The shader's uniform array has a fixed length: pad to it.
        let mut camera_data: Vec<u8> = cameras.iter().flat_map(camera_bytes).collect();
        camera_data.resize(CAMERAS_PER_SUBMISSION * CAMERA_BYTES, 0);
        let camera_buffer = self
            .device
            .create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("homeseek camera batch"),
                contents: &camera_data,
                usage: wgpu::BufferUsages::UNIFORM,
            });
        let bind_group = self.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("homeseek cameras"),
            layout: &self.layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: camera_buffer.as_entire_binding(),
            }],
        });
        let views = [&targets.color, &targets.depth, &targets.ids]
            .map(|t| t.create_view(&wgpu::TextureViewDescriptor::default()));
        let zview = targets
            .zbuffer
            .create_view(&wgpu::TextureViewDescriptor::default());
        let mut encoder = self
            .device
            .create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("homeseek batch"),
            });
        {
            let attach = |view| {
                Some(wgpu::RenderPassColorAttachment {
                    view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                        store: wgpu::StoreOp::Store,
                    },
                })
            };
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("homeseek cameras"),
                color_attachments: &[attach(&views[0]), attach(&views[1]), attach(&views[2])],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &zview,
                    depth_ops: Some(wgpu::Operations {
                        load: wgpu::LoadOp::Clear(0.0),
                        store: wgpu::StoreOp::Discard,
                    }),
                    stencil_ops: None,
                }),
                ..Default::default()
            });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(0, &bind_group, &[]);
            pass.set_vertex_buffer(0, self.vertices.slice(..));
            for k in 0..cameras.len() as u32 {
                let (x, y) = ((k % cols) * w, (k / cols) * h);
                pass.set_viewport(x as f32, y as f32, w as f32, h as f32, 0.0, 1.0);
                pass.set_scissor_rect(x, y, w, h);
                for (range, material) in &self.groups {
                    pass.set_bind_group(1, material, &[]);
                    pass.draw(range.clone(), k..k + 1);
                }
            }
        }
        let wanted = [outputs.rgb, outputs.depth, outputs.semantic];
        let textures = [&targets.color, &targets.depth, &targets.ids];
        for k in 0..3 {
            if wanted[k] {
                encoder.copy_texture_to_buffer(
                    textures[k].as_image_copy(),
                    wgpu::TexelCopyBufferInfo {
                        buffer: &targets.readback[k],
                        layout: wgpu::TexelCopyBufferLayout {
                            offset: 0,
                            bytes_per_row: Some(atlas.0 * 4),
                            rows_per_image: Some(atlas.1),
                        },
                    },
                    wgpu::Extent3d {
                        width: atlas.0,
                        height: atlas.1,
                        depth_or_array_layers: 1,
                    },
                );
            }
        }
        self.queue.submit([encoder.finish()]);
        let mut images: [Option<Vec<u8>>; 3] = [None, None, None];
        for k in 0..3 {
            if !wanted[k] {
                continue;
            }
            let buffer = &targets.readback[k];
            let (tx, rx) = std::sync::mpsc::channel();
            buffer.map_async(wgpu::MapMode::Read, .., move |r| {
                let _ = tx.send(r);
            });
            self.device
                .poll(wgpu::PollType::wait_indefinitely())
                .map_err(|e| gpu_err("waiting for the GPU", e))?;
            rx.recv()
                .map_err(|e| gpu_err("reading back", e))?
                .map_err(|e| gpu_err("reading back", e))?;
            let view = buffer
                .get_mapped_range(..)
                .map_err(|e| gpu_err("reading back", e))?;
            images[k] = Some(view.to_vec());
            drop(view);
            buffer.unmap();
        }
        if let Some(e) = pollster::block_on(validation.pop()) {
            return Err(gpu_err("wgpu validation", e));
        }
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(gpu_err("out of GPU memory", e));
        }
        let stride = atlas.0 as usize;
        let frames = (0..cameras.len() as u32)
            .map(|k| {
                let (x0, y0) = (((k % cols) * w) as usize, ((k / cols) * h) as usize);
                let texel = |img: &[u8], x: usize, y: usize| {
                    let at = ((y0 + y) * stride + x0 + x) * 4;
                    [img[at], img[at + 1], img[at + 2], img[at + 3]]
                };
                let pixels =
                    || (0..h as usize).flat_map(move |y| (0..w as usize).map(move |x| (x, y)));
                Frame {
                    width: w,
                    height: h,
                    rgb: images[0].as_ref().map_or_else(Vec::new, |img| {
                        pixels()
                            .map(|(x, y)| {
                                let t = texel(img, x, y);
                                [t[0], t[1], t[2]]
                            })
                            .collect()
                    }),
                    depth: images[1].as_ref().map_or_else(Vec::new, |img| {
                        pixels()
                            .map(|(x, y)| f32::from_le_bytes(texel(img, x, y)))
                            .collect()
                    }),
                    semantic: images[2].as_ref().map_or_else(Vec::new, |img| {
                        pixels()
                            .map(|(x, y)| u32::from_le_bytes(texel(img, x, y)))
                            .collect()
                    }),
                }
            })
            .collect();
        Ok(frames)
    }

    fn make_targets(&self, size: (u32, u32)) -> Targets {
        let texture = |format, usage| {
            self.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("homeseek target"),
                size: wgpu::Extent3d {
                    width: size.0,
                    height: size.1,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let out = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let readback = || {
            self.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("homeseek read-back"),
                size: size.0 as u64 * size.1 as u64 * 4,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            })
        };
        Targets {
            size,
            color: texture(TARGET_FORMATS[0], out),
            depth: texture(TARGET_FORMATS[1], out),
            ids: texture(TARGET_FORMATS[2], out),
            zbuffer: texture(
                wgpu::TextureFormat::Depth32Float,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            ),
            readback: [readback(), readback(), readback()],
        }
    }
}

impl Renderer for GpuRasterizer {
    fn render_cameras(
        &self,
        cameras: &[Camera],
        outputs: Outputs,
    ) -> Result<Vec<Frame>, RenderError> {
        self.render_batch(cameras, outputs)
    }
}

/// The mesh as a triangle soup: each corner with its position, its colour
/// shaded as the CPU rasterizer shades it, its triangle's instance id and
/// its material's transformed texture coordinates. Triangles are grouped by
/// material (in mesh order within a group, and first-used order between
/// groups), so each material is one run of vertices; returns the soup and
/// the runs with their material.
fn vertex_bytes(mesh: &TriMesh) -> (Vec<u8>, Vec<(core::ops::Range<u32>, MaterialId)>) {
    let light = Vector3::new(0.3, 0.9, 0.4).normalize();
    let material_of = |t: usize| {
        mesh.triangle_materials
            .get(t)
            .copied()
            .unwrap_or(MaterialId::NONE)
    };
    let mut order: Vec<usize> = (0..mesh.num_triangles()).collect();
    let mut first_use: Vec<MaterialId> = Vec::new();
    for t in 0..mesh.num_triangles() {
        if !first_use.contains(&material_of(t)) {
            first_use.push(material_of(t));
        }
    }
    let rank = |m: MaterialId| first_use.iter().position(|x| *x == m).unwrap_or(0);
    order.sort_by_key(|&t| rank(material_of(t)));
    let mut out = Vec::with_capacity(mesh.num_triangles() * 3 * VERTEX_BYTES as usize);
    let mut runs: Vec<(core::ops::Range<u32>, MaterialId)> = Vec::new();
    for (k, &t) in order.iter().enumerate() {
        let tri = mesh.triangles[t];
        let material = material_of(t);
        let corner = k as u32 * 3;
        match runs.last_mut() {
            Some((r, m)) if *m == material => r.end = corner + 3,
            _ => runs.push((corner..corner + 3, material)),
        }
        let n = mesh.face_normal(t).unwrap_or_else(Vector3::zeros);
        let shade = 0.55 + 0.45 * n.dot(&light).abs();
        let textured = mesh.material_of(t).zip(mesh.uvs.as_ref());
        for &v in &tri {
            let p = mesh.positions[v as usize];
            let c = mesh.colors[v as usize];
            for x in [p.x, p.y, p.z] {
                out.extend_from_slice(&x.to_le_bytes());
            }
            for ch in &c[..3] {
                out.extend_from_slice(&((*ch as f32 * shade / 255.0).min(1.0)).to_le_bytes());
            }
            out.extend_from_slice(&mesh.triangle_instances[t].get().to_le_bytes());
            let uv = textured.map_or([0.0, 0.0], |(m, uvs)| m.transform.apply(uvs[v as usize]));
            for x in uv {
                out.extend_from_slice(&x.to_le_bytes());
            }
        }
    }
    (out, runs)
}

/// Uploads each distinct texture once (with the mip chain the CPU
/// rasterizer samples, so both filter the same texels), makes a sampler
/// per material (trilinear, the material's wrap modes) and a bind group
/// per run of the vertex soup.
fn upload_materials(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    layout: &wgpu::BindGroupLayout,
    mesh: &TriMesh,
    runs: Vec<(core::ops::Range<u32>, MaterialId)>,
    max_side: u32,
) -> Result<Vec<(core::ops::Range<u32>, wgpu::BindGroup)>, RenderError> {
    let white = Texture::from_rgba8(1, 1, vec![[255; 4]]).expect("a 1×1 texture is valid");
    let mut uploaded: Vec<(*const Texture, wgpu::TextureView)> = Vec::new();
    let mut view_of = |t: &Texture| -> Result<wgpu::TextureView, RenderError> {
        let key = t as *const Texture;
        if let Some((_, v)) = uploaded.iter().find(|(k, _)| *k == key) {
            return Ok(v.clone());
        }
        if t.width() > max_side || t.height() > max_side {
            return Err(RenderError::Gpu(format!(
                "a {}×{} texture is larger than this adapter's {max_side}-texel limit",
                t.width(),
                t.height()
            )));
        }
        let levels = t.levels();
        let texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("homeseek material texture"),
            size: wgpu::Extent3d {
                width: t.width(),
                height: t.height(),
                depth_or_array_layers: 1,
            },
            mip_level_count: levels.len() as u32,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: wgpu::TextureFormat::Rgba8Unorm,
            usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
            view_formats: &[],
        });
        for (i, level) in levels.iter().enumerate() {
            let bytes: Vec<u8> = level.texels.iter().flatten().copied().collect();
            queue.write_texture(
                wgpu::TexelCopyTextureInfo {
                    texture: &texture,
                    mip_level: i as u32,
                    origin: wgpu::Origin3d::ZERO,
                    aspect: wgpu::TextureAspect::All,
                },
                &bytes,
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(level.width * 4),
                    rows_per_image: Some(level.height),
                },
                wgpu::Extent3d {
                    width: level.width,
                    height: level.height,
                    depth_or_array_layers: 1,
                },
            );
        }
        let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
        uploaded.push((key, view.clone()));
        Ok(view)
    };
    let address = |w: Wrap| match w {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    };
    let mut groups = Vec::with_capacity(runs.len());
    for (range, id) in runs {
        let material = id.index().and_then(|i| mesh.materials.get(i));
        let (view, wrap) = match material {
            Some(m) => (view_of(&m.texture)?, m.wrap),
            None => (view_of(&white)?, [Wrap::Repeat; 2]),
        };
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("homeseek material sampler"),
            address_mode_u: address(wrap[0]),
            address_mode_v: address(wrap[1]),
            address_mode_w: wgpu::AddressMode::Repeat,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            mipmap_filter: wgpu::MipmapFilterMode::Linear,
            ..Default::default()
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("homeseek material"),
            layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        groups.push((range, group));
    }
    Ok(groups)
}

/// A camera as the shader's `Cam`: the world-to-camera matrix (column
/// major), the projection terms and the clip planes.
fn camera_bytes(cam: &Camera) -> Vec<u8> {
    let m = cam.pose.inverse().to_homogeneous();
    let (w, h) = (cam.width as f32, cam.height as f32);
    let mut v: Vec<f32> = m.as_slice().to_vec();
    v.extend_from_slice(&[
        2.0 * cam.fx / w,
        2.0 * cam.fy / h,
        2.0 * cam.cx / w - 1.0,
        1.0 - 2.0 * cam.cy / h,
        cam.near,
        cam.far,
        0.0,
        0.0,
    ]);
    debug_assert_eq!(v.len() * 4, CAMERA_BYTES);
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

// A renderer is shared between the threads of a pipeline.
const _: () = {
    const fn is_send_sync<T: Send + Sync>() {}
    is_send_sync::<GpuRasterizer>();
};
