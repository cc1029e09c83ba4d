//! Benchmarks: each pipeline stage on its own (inputs prepared outside the timed loop) and
//! the whole frame at several N and sizes. `cargo bench` runs them all; filter with
//! `cargo bench -- stage/` or `cargo bench -- frame/`.

use criterion::{criterion_group, criterion_main, Criterion};
use glam::Vec3;
use stormsea::pipeline::vertex::Viewport;
use stormsea::pipeline::{bin, raster, shade, Only, Prims, Probe, Store};
use stormsea::render::{Geometry, Shading};
use stormsea::shaders::background::background;
use stormsea::{render, Preset, Scene, View};

// As the binary: huge pages for the big buffers where Linux offers them.
#[global_allocator]
static ALLOC: stormsea::alloc::HugePages = stormsea::alloc::HugePages;

fn scene(preset: Preset, n: u32, w: u32, h: u32) -> Scene {
    // As the binary (idempotent; every benchmark builds its scene here first).
    stormsea::alloc::configure();
    Scene::preset_with_overrides(
        preset,
        &[
            format!("ocean.n={n}"),
            format!("frame.width={w}"),
            format!("frame.height={h}"),
        ],
    )
    .unwrap()
}

fn stages(c: &mut Criterion) {
    let s = scene(Preset::Original, 2048, 1920, 1080);
    let (w, h) = (s.frame.width, s.frame.height);
    let mut g = c.benchmark_group("stage");
    g.sample_size(10);
    g.bench_function("geometry/n2048", |b| b.iter(|| Geometry::build(&s)));
    let geo = Geometry::build(&s);
    let vp = Some(Viewport {
        width: w,
        height: h,
    });
    g.bench_function("vertex-ocean/n2048", |b| {
        b.iter(|| geo.ocean_vertices(&s, None))
    });
    g.bench_function("vertex-ocean-projected/n2048", |b| {
        b.iter(|| geo.ocean_vertices(&s, vp))
    });
    g.bench_function("vertex-clouds/100", |b| b.iter(|| geo.cloud_vertices(None)));
    let (mut ocean, mut clouds) = (geo.ocean_vertices(&s, None), geo.cloud_vertices(None));
    g.bench_function("viewport/1920x1080", |b| {
        b.iter(|| {
            let mut o = ocean.clone();
            stormsea::pipeline::vertex::viewport_transform(&mut o, w, h);
            o
        })
    });
    stormsea::pipeline::vertex::viewport_transform(&mut ocean, w, h);
    stormsea::pipeline::vertex::viewport_transform(&mut clouds, w, h);
    let shading = Shading::new(&s, &geo.camera);
    let bolt = geo.bolt_vertices(vp);
    let draws = shading.draws(&geo, &ocean, &bolt, &clouds);
    g.bench_function("bin/1920x1080", |b| b.iter(|| bin::bin(&draws)));
    let mut prims = Prims::new(&draws);
    let chunks = bin::bin(&draws);
    g.bench_function("setup-raster/1920x1080", |b| {
        b.iter(|| {
            let vis = raster::VisBuffer::new(w, h, 1);
            raster::raster(&draws, &prims.bases, &chunks, &vis, &Probe::off())
        })
    });
    let vis = raster::VisBuffer::new(w, h, 1);
    prims.clipped = raster::raster(&draws, &prims.bases, &chunks, &vis, &Probe::off()).clipped;
    let bg = shading.background;
    let bgf = move |_x: u32, y: u32| -> Vec3 { background(&bg, y) };
    let shade_all = || {
        let off = Probe::off();
        shade::shade(&prims, &vis, &bgf, 1.0, Only::All, Store::Samples, &off)
    };
    g.bench_function("shade/1920x1080", |b| b.iter(shade_all));
    let colors = shade_all().colors;
    g.bench_function("resolve/1920x1080", |b| {
        b.iter(|| stormsea::pipeline::resolve::resolve(colors.clone(), w, h, 1))
    });
    let image = stormsea::pipeline::resolve::resolve(colors, w, h, 1);
    g.bench_function("encode/1920x1080", |b| {
        b.iter(|| stormsea::output::encode_png(&image).unwrap())
    });
    g.finish();
}

fn frames(c: &mut Criterion) {
    let mut g = c.benchmark_group("frame");
    g.sample_size(10);
    for n in [512, 2048] {
        for (w, h) in [(480, 270), (1920, 1080)] {
            for preset in [Preset::Storm, Preset::Original] {
                let s = scene(preset, n, w, h);
                g.bench_function(format!("{preset:?}/{w}x{h}/n{n}"), |b| {
                    b.iter(|| render(&s, View::Shaded).unwrap())
                });
            }
        }
    }
    g.finish();
}

criterion_group!(benches, stages, frames);
criterion_main!(benches);
