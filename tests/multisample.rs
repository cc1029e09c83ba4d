//! Multisampling: coverage per sample at the standard positions, the box resolve, and the
//! fragment shader once per pixel per primitive.

mod common_pipeline;
use common_pipeline::{draw_samples, screen_to_clip};
use stormsea::pipeline::setup::SamplePattern;

const W: u32 = 4;
const H: u32 = 4;

/// A white rectangle over x in [0, right] (pixels), full height.
fn rect(right: f32, samples: u32) -> (stormsea::Image, stormsea::pipeline::Counters) {
    let pts = [[0.0, 0.0], [right, 0.0], [right, 4.0], [0.0, 4.0]];
    let clip = pts
        .iter()
        .map(|p| screen_to_clip(p[0], p[1], 0.0, W, H))
        .collect();
    draw_samples(
        clip,
        vec![[1.0; 3]; 4],
        vec![[0, 1, 2], [0, 2, 3]],
        W,
        H,
        samples,
    )
}

#[test]
fn half_covered_pixel_at_each_sample_count() {
    // The edge x = 1.5 runs through the centres of column 1. Samples left of it are
    // covered; the ones on it belong to the right edge, which the fill rule leaves out.
    for n in [1u32, 2, 4, 8, 16] {
        let p = SamplePattern::standard(n);
        let left = p.offsets.iter().filter(|o| o.0 < 128).count() as u32;
        assert_eq!(left, n / 2, "{n}: the standard patterns split evenly");
        let (img, c) = rect(1.5, n);
        let want = ((255 * left + n / 2) / n) as u8;
        for y in 0..H {
            assert_eq!(
                img.pixel(0, y),
                [255; 3],
                "{n} samples: column 0 is covered"
            );
            assert_eq!(img.pixel(1, y), [want; 3], "{n} samples: column 1");
            assert_eq!(img.pixel(2, y), [0; 3], "{n} samples: column 2 is empty");
        }
        assert_eq!(c.fragments, (H * (n + left)) as u64, "{n} samples");
        let touched = if left > 0 { 2 } else { 1 };
        assert_eq!(c.pixels_shaded, (H * touched) as u64, "{n} samples");
    }
}

#[test]
fn shared_edges_cover_every_sample_once() {
    // Two triangles meeting on a diagonal: every sample of every pixel exactly once, so a
    // white quad resolves to white everywhere at every sample count.
    for n in [2u32, 4, 8, 16] {
        let (img, c) = rect(4.0, n);
        assert!(img.data.iter().all(|&v| v == 255), "{n} samples");
        assert_eq!(c.fragments, (W * H * n) as u64, "{n} samples");
    }
}

#[test]
fn patterns_are_the_standard_positions() {
    // D3D's 4x pattern, in 1/16 pixel from the top-left corner.
    let p = SamplePattern::standard(4);
    let sixteenths: Vec<_> = p.offsets.iter().map(|o| (o.0 / 16, o.1 / 16)).collect();
    assert_eq!(sixteenths, [(6, 2), (14, 6), (2, 10), (10, 14)]);
    for n in [1u32, 2, 4, 8, 16] {
        let p = SamplePattern::standard(n);
        assert_eq!(p.count(), n as usize);
        assert!(p
            .offsets
            .iter()
            .all(|o| (0..256).contains(&o.0) && (0..256).contains(&o.1)));
        let mut seen = p.offsets.clone();
        seen.sort();
        seen.dedup();
        assert_eq!(seen.len(), n as usize, "{n}: distinct positions");
    }
}

#[test]
fn shader_runs_once_per_pixel_per_primitive() {
    // One triangle over the whole target: 16 samples covered per pixel, one shader run each.
    let clip = vec![
        screen_to_clip(-1.0, -1.0, 0.0, W, H),
        screen_to_clip(12.0, -1.0, 0.0, W, H),
        screen_to_clip(-1.0, 12.0, 0.0, W, H),
    ];
    let (img, c) = draw_samples(clip, vec![[1.0; 3]; 3], vec![[0, 1, 2]], W, H, 16);
    assert!(img.data.iter().all(|&v| v == 255));
    assert_eq!(c.fragments, (W * H * 16) as u64);
    assert_eq!(c.shader_invocations, (W * H) as u64);
}

#[test]
fn resolving_while_shading_equals_the_separate_resolve() {
    // A frame with no blended draw resolves each pixel as it is shaded; the per-sample
    // colours resolved afterwards give the same bytes, at every sample count.
    use stormsea::pipeline::{self, resolve, Counters, Only, Probe, StageTimes, Store};
    use stormsea::render::{Culling, Prepared};
    for n in [1u32, 2, 4, 8, 16] {
        let scene = stormsea::Scene::preset_with_overrides(
            stormsea::Preset::Original,
            &[
                "ocean.n=256".into(),
                "frame.width=160".into(),
                "frame.height=90".into(),
                format!("frame.samples={n}"),
            ],
        )
        .unwrap();
        let p = Prepared::new(&scene, Culling::On, 1.0, true, &Probe::off());
        let draws = p.draws(&p.shading);
        let bg = |x: u32, y: u32| p.background(x, y);
        let (mut c, mut t) = (Counters::default(), StageTimes::default());
        let fused = pipeline::draw_frame(&draws, &bg, p.target, &mut c, &mut t);
        let r = pipeline::raster_frame(&draws, p.target, &mut c, &mut t, &Probe::off());
        let colors = pipeline::shade_frame(
            &draws,
            &r,
            &bg,
            p.target,
            Only::All,
            Store::Samples,
            &mut c,
            &mut t,
            &Probe::off(),
        );
        assert_eq!(
            colors.len(),
            160 * 90 * n as usize,
            "{n}: per-sample colours"
        );
        let separate = resolve::resolve(colors, 160, 90, n as usize);
        assert!(fused.data == separate.data, "{n} samples");
    }
}
