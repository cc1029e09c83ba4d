//! # stormsea
//!
//! A pure-CPU software rasterizer that renders the stormy sea of the openFrameworks
//! "Stormy Seas" project (a Gerstner-wave ocean, foam, fog, storm clouds) without a GPU,
//! reimplementing its GPU path (`shared/SCENE.md`).
//!
//! Data flows one way:
//!
//! ```text
//! scene (TOML, presets) ──> geometry (ocean grid + stage 1, clouds, camera, culling blocks)
//!   ──> vertex stage (shaders::ocean_vertex, shaders::cloud) ──> binning (chunks)
//!   ──> clip/setup + rasterization (one visibility buffer) ──> fragment shading
//!   (shaders::*) ──> resolve (RGB8) ──> output (PNG, wireframe, heat maps)
//! ```
//!
//! Beside the pipeline: [`profile`] (stage, shader and term costs, traces, pixel maps through
//! a [`pipeline::Probe`]), [`compare`] (FLIP, PSNR, SSIM between two images) and, with the
//! `gpu` feature, `gpu` (the same scene drawn by WGSL ports of the shaders through wgpu).
//!
//! ```no_run
//! let scene = stormsea::Preset::Storm.scene();
//! let frame = stormsea::render(&scene, stormsea::View::Shaded).unwrap();
//! stormsea::output::write_png("storm.png".as_ref(), &frame.image).unwrap();
//! ```

pub mod alloc;
pub mod compare;
pub mod error;
pub mod geometry;
#[cfg(feature = "gpu")]
pub mod gpu;
pub mod lane;
pub mod math;
pub mod noise;
pub mod output;
pub mod pipeline;
pub mod profile;
pub mod render;
pub mod scene;
pub mod shaders;

pub use error::Error;
pub use render::{render, render_with, with_threads, Culling, FrameStats, Rendered, View};
pub use scene::{Preset, Scene};

/// An 8-bit RGB image, row-major, top row first.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    pub data: Vec<u8>,
}

impl Image {
    /// RGB of pixel `(x, y)`.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.data[i], self.data[i + 1], self.data[i + 2]]
    }
}
