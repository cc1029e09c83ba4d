//! Whole-frame benchmarks: the default storm and the original at 480x270 and 1920x1080
//! (N = 2048), plus the PNG encode. `cargo bench` runs them; figures go in README.

use criterion::{criterion_group, criterion_main, Criterion};
use stormsea::{render, Preset, Scene, View};

fn scene(preset: Preset, w: u32, h: u32) -> Scene {
    Scene::preset_with_overrides(
        preset,
        &[format!("frame.width={w}"), format!("frame.height={h}")],
    )
    .unwrap()
}

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame");
    g.sample_size(10);
    for (w, h) in [(480, 270), (1920, 1080)] {
        for preset in [Preset::Storm, Preset::Original] {
            let s = scene(preset, w, h);
            g.bench_function(format!("{preset:?}/{w}x{h}/n2048"), |b| {
                b.iter(|| render(&s, View::Shaded).unwrap())
            });
        }
    }
    g.finish();
}

fn encode(c: &mut Criterion) {
    let s = scene(Preset::Storm, 1920, 1080);
    let img = render(&s, View::Shaded).unwrap().image;
    let mut g = c.benchmark_group("encode");
    g.sample_size(20);
    g.bench_function("png/1920x1080", |b| {
        b.iter(|| stormsea::output::encode_png(&img).unwrap())
    });
    g.finish();
}

criterion_group!(benches, frames, encode);
criterion_main!(benches);
