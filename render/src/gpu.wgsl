// homeseek-render's wgpu backend: RGB, planar depth and semantic ids in one
// pass. Every camera of a batch draws the whole mesh into its own viewport
// of an atlas; the instance index selects the camera.

struct Cam {
    // World to camera (the camera looks along -Z, +Y up).
    view: mat4x4<f32>,
    // 2 fx / W, 2 fy / H, 2 cx / W - 1, 1 - 2 cy / H.
    proj: vec4<f32>,
    // near, far, unused, unused.
    clip: vec4<f32>,
};

// As many as `CAMERAS_PER_SUBMISSION` in gpu.rs.
@group(0) @binding(0) var<uniform> cams: array<Cam, 64>;
// The material of the current draw (a 1×1 white texture for vertex colour
// alone); trilinear, with the mip chain the CPU rasterizer samples.
@group(1) @binding(0) var material: texture_2d<f32>;
@group(1) @binding(1) var material_sampler: sampler;

struct VOut {
    @builtin(position) pos: vec4<f32>,
    @location(0) color: vec3<f32>,
    @location(1) @interpolate(flat) id: u32,
    // Planar depth: linear in camera space, so perspective-correct
    // interpolation gives the exact value at each pixel.
    @location(2) depth: f32,
    @location(3) @interpolate(flat) far: f32,
    @location(4) uv: vec2<f32>,
};

@vertex
fn vs(
    @location(0) p: vec3<f32>,
    @location(1) color: vec3<f32>,
    @location(2) id: u32,
    @location(3) uv: vec2<f32>,
    @builtin(instance_index) camera: u32,
) -> VOut {
    let c = cams[camera];
    let v = c.view * vec4<f32>(p, 1.0);
    let d = -v.z;
    var o: VOut;
    // Reversed z with an infinite far plane: z_ndc = near / depth, so the
    // clip volume's 0 <= z <= w is exactly depth >= near.
    o.pos = vec4<f32>(
        c.proj.x * v.x + c.proj.z * d,
        c.proj.y * v.y + c.proj.w * d,
        c.clip.x,
        d,
    );
    o.color = color;
    o.id = id;
    o.depth = d;
    o.far = c.clip.y;
    o.uv = uv;
    return o;
}

struct FOut {
    @location(0) color: vec4<f32>,
    // The depth's f32 bits (float targets are not renderable everywhere).
    @location(1) depth: u32,
    @location(2) id: u32,
};

@fragment
fn fs(i: VOut) -> FOut {
    // Sampled before the discard: implicit derivatives need uniform
    // control flow.
    let texel = textureSample(material, material_sampler, i.uv);
    if (i.depth > i.far) {
        discard;
    }
    var o: FOut;
    o.color = vec4<f32>(i.color * texel.rgb, 1.0);
    o.depth = bitcast<u32>(i.depth);
    o.id = i.id;
    return o;
}
