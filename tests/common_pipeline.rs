// Helpers shared by the pipeline tests: draw raw clip-space triangles through the real
// pipeline with a shader that outputs its first three varyings as colour.
#![allow(dead_code)]

use glam::{Vec3, Vec4};
use stormsea::pipeline::{
    self, Counters, Draw, Fragment, FragmentShader, Probe, StageTimes, VertexBuffer,
};
use stormsea::Image;

/// A seeded xorshift stream of floats in `[-1, 1)` (24 bits each), for random test inputs.
pub fn uniform(seed: u64) -> impl FnMut() -> f32 {
    let mut rng = seed;
    move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        (rng >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
    }
}

pub struct VaryingColor;

impl FragmentShader for VaryingColor {
    fn shade(&self, f: &Fragment) -> Vec3 {
        Vec3::new(f.var[0], f.var[1], f.var[2])
    }
}

/// Screen pixel coordinates (y down) to clip space with w = 1 and the given NDC depth.
pub fn screen_to_clip(sx: f32, sy: f32, z: f32, w: u32, h: u32) -> Vec4 {
    Vec4::new(sx / w as f32 * 2.0 - 1.0, 1.0 - sy / h as f32 * 2.0, z, 1.0)
}

/// Draws triangles (clip positions + 3 varyings per vertex) over a black background.
pub fn draw(
    clip: Vec<Vec4>,
    varyings: Vec<[f32; 3]>,
    tris: Vec<[u32; 3]>,
    w: u32,
    h: u32,
) -> (Image, Counters) {
    draw_samples(clip, varyings, tris, w, h, 1)
}

/// [`draw`] with `samples` per pixel.
pub fn draw_samples(
    clip: Vec<Vec4>,
    varyings: Vec<[f32; 3]>,
    tris: Vec<[u32; 3]>,
    w: u32,
    h: u32,
    samples: u32,
) -> (Image, Counters) {
    draw_with(
        clip,
        varyings,
        tris,
        w,
        h,
        samples,
        &VaryingColor,
        &Probe::off(),
    )
}

/// [`draw_samples`] with any shader, under a profiler's probe.
#[allow(clippy::too_many_arguments)]
pub fn draw_with(
    clip: Vec<Vec4>,
    varyings: Vec<[f32; 3]>,
    tris: Vec<[u32; 3]>,
    w: u32,
    h: u32,
    samples: u32,
    shader: &dyn FragmentShader,
    probe: &Probe,
) -> (Image, Counters) {
    let mut vb = VertexBuffer {
        pos: clip,
        varyings: varyings.iter().flatten().copied().collect(),
        stride: 3,
        code: Vec::new(),
        ..Default::default()
    };
    pipeline::vertex::viewport_transform(&mut vb, w, h);
    let draws = [Draw {
        vertices: &vb,
        indices: &tris,
        shader,
        blend: pipeline::Blend::Opaque,
        cull: pipeline::Cull::None,
    }];
    let mut counters = Counters::default();
    let mut times = StageTimes::default();
    let bg = |_x: u32, _y: u32| Vec3::ZERO;
    let target = pipeline::Target {
        width: w,
        height: h,
        samples,
        derivative_scale: 1.0,
    };
    let image = pipeline::draw_frame_probed(&draws, &bg, target, &mut counters, &mut times, probe);
    (image, counters)
}
