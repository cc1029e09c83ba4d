//! Blended draws: `src * a + dst * (1 - a)` per sample in submission order, after the
//! opaque draws, depth-tested against them without writing depth.

mod common_pipeline;
use common_pipeline::screen_to_clip;
use glam::{Vec3, Vec4};
use stormsea::pipeline::{
    self, Blend, Counters, Cull, Draw, Fragment, FragmentShader, StageTimes, VertexBuffer,
};
use stormsea::Image;

const W: u32 = 8;
const H: u32 = 8;

/// Colour from the first three varyings, alpha fixed.
struct Tint(f32);

impl FragmentShader for Tint {
    fn shade(&self, f: &Fragment) -> Vec3 {
        Vec3::new(f.var[0], f.var[1], f.var[2])
    }
    fn shade_rgba(&self, f: &Fragment) -> Vec4 {
        self.shade(f).extend(self.0)
    }
}

/// A quad over x in [x0, x1], the full height, at NDC depth z, in one colour.
fn quad(x0: f32, x1: f32, z: f32, color: [f32; 3]) -> VertexBuffer {
    let pts = [[x0, 0.0], [x1, 0.0], [x1, 8.0], [x0, 8.0]];
    let mut vb = VertexBuffer {
        pos: pts
            .iter()
            .map(|p| screen_to_clip(p[0], p[1], z, W, H))
            .collect(),
        varyings: color.repeat(4),
        stride: 3,
        code: Vec::new(),
        ..Default::default()
    };
    pipeline::vertex::viewport_transform(&mut vb, W, H);
    vb
}

fn tris() -> Vec<[u32; 3]> {
    vec![[0, 1, 2], [0, 2, 3]]
}

/// Draws the layers in order (opaque ones with alpha 1) and returns the image.
fn render(layers: &[(VertexBuffer, Blend, f32)], samples: u32) -> (Image, Counters) {
    let shaders: Vec<Tint> = layers.iter().map(|l| Tint(l.2)).collect();
    let tris = tris();
    let draws: Vec<Draw> = layers
        .iter()
        .zip(&shaders)
        .map(|((vb, blend, _), sh)| Draw {
            vertices: vb,
            indices: &tris,
            shader: sh,
            blend: *blend,
            cull: Cull::None,
        })
        .collect();
    let mut counters = Counters::default();
    let bg = |_x: u32, _y: u32| Vec3::ZERO;
    let target = pipeline::Target {
        width: W,
        height: H,
        samples,
        derivative_scale: 1.0,
    };
    let img = pipeline::draw_frame(
        &draws,
        &bg,
        target,
        &mut counters,
        &mut StageTimes::default(),
    );
    (img, counters)
}

fn scene(order_ab: bool) -> Vec<(VertexBuffer, Blend, f32)> {
    let red = (quad(0.0, 4.0, 0.5, [1.0, 0.0, 0.0]), Blend::Opaque, 1.0);
    let green = (quad(0.0, 8.0, 0.0, [0.0, 1.0, 0.0]), Blend::Over, 0.5);
    let blue = (quad(0.0, 8.0, 0.0, [0.0, 0.0, 1.0]), Blend::Over, 0.5);
    // Behind the red quad: fails the depth test there, blends over the background elsewhere.
    let far = (quad(0.0, 8.0, 0.9, [1.0, 1.0, 1.0]), Blend::Over, 0.0);
    // The opaque draw is submitted last: blended draws still come after it.
    if order_ab {
        vec![green, blue, far, red]
    } else {
        vec![blue, green, far, red]
    }
}

#[test]
fn two_translucent_quads_blend_in_submission_order() {
    for samples in [1, 4] {
        let (img, c) = render(&scene(true), samples);
        // Over red: green (0.5) gives (128, 128, 0); blue (0.5) then (64, 64, 128).
        assert_eq!(img.pixel(1, 3), [64, 64, 128], "{samples} samples");
        // Over the black background: (0, 128, 0), then (0, 64, 128).
        assert_eq!(img.pixel(6, 3), [0, 64, 128], "{samples} samples");
        assert!(c.blended_samples > 0);
        // The other order gives the other colour: blending follows submission order.
        let (img, _) = render(&scene(false), samples);
        assert_eq!(img.pixel(1, 3), [64, 128, 64], "{samples} samples");
        assert_eq!(img.pixel(6, 3), [0, 128, 64], "{samples} samples");
    }
}

#[test]
fn blending_is_the_same_for_any_thread_count() {
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| render(&scene(true), 4).0.data)
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

#[test]
fn back_faces_are_culled_when_asked() {
    // A quad wound clockwise with y up (screen order top-left, top-right, bottom-right is
    // counter-clockwise in y-down pixels, clockwise in GL's y-up window space): a back face.
    let vb = quad(0.0, 8.0, 0.0, [1.0, 1.0, 1.0]);
    let sh = Tint(1.0);
    let tris = tris();
    let mk = |cull| Draw {
        vertices: &vb,
        indices: &tris,
        shader: &sh,
        blend: Blend::Opaque,
        cull,
    };
    let bg = |_x: u32, _y: u32| Vec3::ZERO;
    let target = pipeline::Target {
        width: W,
        height: H,
        samples: 1,
        derivative_scale: 1.0,
    };
    let draw = |cull| {
        let mut c = Counters::default();
        let img =
            pipeline::draw_frame(&[mk(cull)], &bg, target, &mut c, &mut StageTimes::default());
        (img, c)
    };
    let (img, c) = draw(Cull::None);
    assert_eq!(img.pixel(3, 3), [255; 3]);
    assert_eq!(c.triangles_backface, 0);
    let (img, c) = draw(Cull::Back);
    assert_eq!(img.pixel(3, 3), [0; 3]);
    assert_eq!(c.triangles_backface, 2);
}

#[test]
fn layers_behind_saturated_ones_change_nothing() {
    // Twelve translucent full quads (alpha 0.875), submitted far to near: the nearest four
    // leave a transmittance of 0.125^4 = 1/4096, under the 1/1024 beyond which nothing is
    // shaded, so the eight behind them (white, which would brighten the pixel) are skipped,
    // whole 4-pixel runs at a time once a run is saturated. Expected: the front-to-back sum
    // of the nearest four over black, in f32, rounded once.
    let a = 0.875f32;
    let colors = [
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.5, 0.5, 0.0],
    ];
    let mut layers = Vec::new();
    for k in 0..12 {
        // Nearer as k grows; the last four are the coloured ones.
        let z = 0.9 - 0.05 * k as f32;
        let color = if k >= 8 { colors[11 - k] } else { [1.0; 3] };
        layers.push((quad(0.0, 8.0, z, color), Blend::Over, a));
    }
    let mut expect = [0f32; 3];
    let mut t = 1.0f32;
    for c in colors {
        for (e, v) in expect.iter_mut().zip(c) {
            *e += v * a * t;
        }
        t *= 1.0 - a;
    }
    let expect = expect.map(|v| (v * 255.0).round() as u8);
    for samples in [1, 4] {
        let (img, c) = render(&layers, samples);
        for (x, y) in [(0, 0), (3, 5), (7, 7)] {
            assert_eq!(img.pixel(x, y), expect, "{samples} samples ({x}, {y})");
        }
        // Only the four front layers blended into any sample.
        assert_eq!(c.blended_samples, (4 * W * H * samples) as u64);
    }
}
