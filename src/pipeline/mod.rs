//! The rasterization pipeline. It knows nothing about oceans or clouds: it takes draws
//! (vertex buffer, index source, fragment shader) and a background, and returns an image.
//!
//! ```text
//! vertex::run ──> vertex::viewport_transform (outcodes, window positions) ──> bin
//! (clip::classify, setup::Setup, tiles) ──> raster (visibility buffer, per tile, depth less)
//! ──> shade (once per pixel, quad derivatives) ──> resolve (RGB8)
//! ```
//!
//! Every stage is deterministic: work is split into fixed chunks and tiles and merged in a
//! fixed order, so the image is byte-identical for any thread count.

pub mod bin;
pub mod clip;
pub mod draw;
pub mod raster;
pub mod resolve;
pub mod setup;
pub mod shade;
pub mod stats;
pub mod vertex;

pub use draw::{Draw, Fragment, FragmentShader, Indices, PrimRef, Prims};
pub use shade::Background;
pub use stats::{timed, Counters, StageTimes};
pub use vertex::{VertexBuffer, MAX_VARYINGS};

use crate::Image;

/// Rasterizes and shades `draws` over `background`: bin, raster, shade, resolve. Every
/// draw's vertices must have been through [`vertex::viewport_transform`] for this size.
pub fn draw_frame(
    draws: &[Draw<'_>],
    background: Background<'_>,
    width: u32,
    height: u32,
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
    let bins = timed(times, "setup+bin", || {
        bin::bin(&mut prims, width, height, counters)
    });
    let tiles = timed(times, "raster", || {
        raster::raster(&prims, &bins, width, height)
    });
    for t in &tiles {
        counters.add(&t.counters);
        counters.pixels_shaded += t.ids.iter().filter(|&&r| r != draw::NONE).count() as u64;
    }
    drop(bins);
    let colors = timed(times, "shade", || {
        shade::shade(&prims, &tiles, background, width, height)
    });
    timed(times, "resolve", || {
        resolve::resolve(&tiles, &colors, width, height)
    })
}
