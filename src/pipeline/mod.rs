//! The rasterization pipeline. It knows nothing about oceans or clouds: it takes draws
//! (vertex buffer, index source, fragment shader) and a background, and returns an image.
//!
//! ```text
//! vertex::run, run_rows (+ viewport: outcodes, window positions) ──> bin (chunks,
//! near first) ──> raster (triage, clip::classify, setup::Setup, visibility buffer: depth
//! less, ties by submission order) ──> shade (once per pixel per primitive, quad
//! derivatives, 8 bits per sample) ──> blend (blended draws in submission order) ──>
//! resolve (samples to pixels)
//! ```
//!
//! Every stage is deterministic: the visibility buffer keeps an order-independent minimum
//! and everything else is split into fixed pieces merged in a fixed order, so the image is
//! byte-identical for any thread count.

pub mod bin;
pub mod blend;
pub mod clip;
pub mod draw;
pub mod probe;
pub mod raster;
pub mod resolve;
pub mod setup;
pub mod shade;
pub mod stats;
pub mod triage;
pub mod vertex;

pub use draw::{Blend, Cull, Draw, Fragment, FragmentShader, Indices, PrimRef, Prims};
pub use probe::{PixelMaps, Probe, Span, Track};
pub use shade::{Background, Only, Store};
pub use stats::{timed, Counters, Stage, StageTimes};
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

/// What rasterization leaves for shading: the visibility buffer and the primitives it names.
pub struct Rasterized {
    pub vis: raster::VisBuffer,
    /// First global triangle number of each draw.
    pub bases: Vec<usize>,
    /// Triangles clipping made, sorted by reference.
    pub clipped: Vec<draw::ClippedTri>,
}

/// Bins and rasterizes `draws` (stages "bin" and "setup+raster"). Every draw's vertices must
/// be projected into this size (by the vertex stage's [`vertex::Viewport`] or
/// [`vertex::viewport_transform`]).
pub fn raster_frame(
    draws: &[Draw<'_>],
    target: Target,
    counters: &mut Counters,
    times: &mut StageTimes,
    probe: &Probe,
) -> Rasterized {
    for d in draws {
        assert_eq!(
            d.vertices.code.len(),
            d.vertices.pos.len(),
            "draw_frame needs every vertex buffer projected into the viewport first"
        );
    }
    let prims = Prims::new(draws);
    let chunks = timed(times, "bin", || bin::bin(draws));
    counters.chunks = chunks.len() as u64;
    timed(times, "setup+raster", || {
        let (w, h, n) = (target.width, target.height, target.samples);
        let vis = raster::VisBuffer::with_counts(w, h, n, probe.pixels);
        let out = raster::raster(draws, &prims.bases, &chunks, &vis, probe);
        counters.add(&out.counters);
        Rasterized {
            vis,
            bases: prims.bases,
            clipped: out.clipped,
        }
    })
}

/// Shades a rasterized frame (stages "shade" and, with blended draws, "blend") into 8-bit
/// colours, per sample or (only without blended draws, which need the samples) resolved,
/// as `store` says. `draws` must be the ones rasterized, though their shaders may differ
/// (the profiler swaps shaders to time their terms). With `only` other than [`Only::All`]
/// only those pixels are shaded and blended draws are skipped.
// The stages' inputs and their two accounts (counters, times) as every stage takes them.
#[allow(clippy::too_many_arguments)]
pub fn shade_frame(
    draws: &[Draw<'_>],
    r: &Rasterized,
    background: Background<'_>,
    target: Target,
    only: Only,
    store: Store,
    counters: &mut Counters,
    times: &mut StageTimes,
    probe: &Probe,
) -> Vec<[u8; 3]> {
    debug_assert!(store == Store::Samples || draws.iter().all(|d| d.blend == Blend::Opaque));
    let mut prims = Prims {
        draws,
        bases: r.bases.clone(),
        clipped: r.clipped.clone(),
    };
    let vis = &r.vis;
    let shaded = timed(times, "shade", || {
        shade::shade(
            &prims,
            vis,
            background,
            target.derivative_scale,
            only,
            store,
            probe,
        )
    });
    counters.pixels_shaded = shaded.covered;
    counters.shader_invocations = shaded.invocations;
    counters.tiles = shaded.tiles;
    counters.background_pixels = shaded.background;
    let mut colors = shaded.colors;
    let mut maps = shaded.maps;
    if only == Only::All {
        timed(times, "blend", || {
            let m = maps
                .as_mut()
                .map(|(cost, _, class)| blend::BlendMaps { cost, class });
            blend::blend(
                &mut prims,
                vis,
                &mut colors,
                target.derivative_scale,
                counters,
                probe,
                m,
            )
        });
    }
    if let Some((cost_ns, triangle_area, class)) = maps {
        probe.set_maps(PixelMaps {
            width: target.width,
            height: target.height,
            overdraw: vis.counts.per_pixel(vis.samples()),
            cost_ns,
            triangle_area,
            class,
        });
    }
    colors
}

/// Rasterizes and shades `draws` over `background`: bin, raster, shade, blend, resolve.
/// Every draw's vertices must be projected into this size (see [`raster_frame`]).
pub fn draw_frame(
    draws: &[Draw<'_>],
    background: Background<'_>,
    target: Target,
    counters: &mut Counters,
    times: &mut StageTimes,
) -> Image {
    draw_frame_probed(draws, background, target, counters, times, &Probe::off())
}

/// [`draw_frame`] with a profiler's probe.
pub fn draw_frame_probed(
    draws: &[Draw<'_>],
    background: Background<'_>,
    target: Target,
    counters: &mut Counters,
    times: &mut StageTimes,
    probe: &Probe,
) -> Image {
    let r = raster_frame(draws, target, counters, times, probe);
    finish_frame(draws, r, background, target, counters, times, probe)
}

/// Whether every draw is opaque. Such a frame rasterizes nothing after [`raster_frame`], so
/// [`finish_frame`] needs no outcodes ([`VertexBuffer::release_codes`]).
pub fn all_opaque(draws: &[Draw<'_>]) -> bool {
    draws.iter().all(|d| d.blend == Blend::Opaque)
}

/// The rest of [`draw_frame_probed`] after [`raster_frame`]: shade, blend, resolve. A caller
/// that runs the two itself may free what only rasterization needed in between.
pub fn finish_frame(
    draws: &[Draw<'_>],
    r: Rasterized,
    background: Background<'_>,
    target: Target,
    counters: &mut Counters,
    times: &mut StageTimes,
    probe: &Probe,
) -> Image {
    // Without blended draws nothing needs the samples after shading, which then resolves
    // each pixel as it goes (no per-sample colour buffer, no separate pass).
    let store = if all_opaque(draws) {
        Store::Resolved
    } else {
        Store::Samples
    };
    let colors = shade_frame(
        draws,
        &r,
        background,
        target,
        Only::All,
        store,
        counters,
        times,
        probe,
    );
    let samples = store.per_pixel(r.vis.samples());
    timed(times, "resolve", || {
        drop(r);
        resolve::resolve(colors, target.width, target.height, samples)
    })
}
