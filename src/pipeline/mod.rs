//! The rasterization pipeline. It knows nothing about oceans or clouds: it takes draws
//! (vertex buffer, index source, fragment shader) and a background, and returns an image.
//!
//! ```text
//! vertex::run ──> vertex::viewport_transform (outcodes, window positions) ──> bin (chunks,
//! near first) ──> raster (clip::classify, setup::Setup, visibility buffer: depth less, ties
//! by submission order) ──> shade (once per pixel per primitive, quad derivatives, 8 bits per
//! sample) ──> blend (blended draws in submission order) ──> resolve (samples to pixels)
//! ```
//!
//! Every stage is deterministic: the visibility buffer keeps an order-independent minimum
//! and everything else is split into fixed pieces merged in a fixed order, so the image is
//! byte-identical for any thread count.

pub mod bin;
pub mod blend;
pub mod clip;
pub mod draw;
pub mod raster;
pub mod resolve;
pub mod setup;
pub mod shade;
pub mod stats;
pub mod vertex;

pub use draw::{Blend, Cull, Draw, Fragment, FragmentShader, Indices, PrimRef, Prims};
pub use shade::Background;
pub use stats::{timed, Counters, StageTimes};
pub use vertex::{VertexBuffer, MAX_VARYINGS};

use crate::Image;

/// What a frame is drawn into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel: 1, 2, 4, 8 or 16 ([`setup::SamplePattern::standard`]).
    pub samples: u32,
    /// Factor on every screen-space derivative (1; `k` when rendering `k`-times supersampled,
    /// so that a derivative spans a displayed pixel).
    pub derivative_scale: f32,
}

/// Rasterizes and shades `draws` over `background`: bin, raster, shade. Every
/// draw's vertices must have been through [`vertex::viewport_transform`] for this size.
pub fn draw_frame(
    draws: &[Draw<'_>],
    background: Background<'_>,
    target: Target,
    counters: &mut Counters,
    times: &mut StageTimes,
) -> Image {
    for d in draws {
        assert_eq!(
            d.vertices.code.len(),
            d.vertices.pos.len(),
            "draw_frame needs vertex::viewport_transform run on every vertex buffer first"
        );
    }
    let mut prims = Prims::new(draws);
    let chunks = timed(times, "bin", || bin::bin(draws));
    counters.chunks = chunks.len() as u64;
    let (vis, out) = timed(times, "setup+raster", || {
        let vis = raster::VisBuffer::new(target.width, target.height, target.samples);
        let out = raster::raster(draws, &prims.bases, &chunks, &vis);
        (vis, out)
    });
    counters.add(&out.counters);
    prims.clipped = out.clipped;
    let (mut colors, covered, invocations) = timed(times, "shade", || {
        shade::shade(&prims, &vis, background, target.derivative_scale)
    });
    counters.pixels_shaded = covered;
    counters.shader_invocations = invocations;
    timed(times, "blend", || {
        blend::blend(
            &mut prims,
            &vis,
            &mut colors,
            target.derivative_scale,
            counters,
        )
    });
    let samples = vis.samples();
    drop(vis);
    timed(times, "resolve", || {
        resolve::resolve(colors, target.width, target.height, samples)
    })
}
