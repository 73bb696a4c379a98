//! # homeseek-render
//!
//! Cameras and RGB, depth and semantic sensors: a CPU rasterizer (`no_std`
//! core) and a wgpu backend behind the `gpu` feature. Its issue has not landed
//! yet: see README.md.
