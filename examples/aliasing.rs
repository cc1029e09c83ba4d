//! The aliasing metric: mean absolute error (8-bit levels) of 1, 4 and 16 samples per pixel
//! against a 16x16-supersampled reference of the same frame (`frame.supersample = 16`:
//! derivatives scaled to a displayed pixel).
//!
//! `cargo run --release --example aliasing -- [storm|original] [WIDTH HEIGHT] [N] [LOD]`
//! (defaults: storm 480 270 2048 0; `LOD` is `ocean.lod` for the 1x, 4x and 16x frames,
//! the reference keeps every row).

use stormsea::{compare::mean_abs_error, render, Preset, Scene, View};

fn main() -> Result<(), stormsea::Error> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let preset = match args.first().map(String::as_str) {
        Some("original") => Preset::Original,
        _ => Preset::Storm,
    };
    let arg = |i: usize, d: u32| args.get(i).and_then(|a| a.parse().ok()).unwrap_or(d);
    let (w, h, n) = (arg(1, 480), arg(2, 270), arg(3, 2048));
    let lod: f32 = args.get(4).and_then(|a| a.parse().ok()).unwrap_or(0.0);
    let frame = |samples: u32, supersample: u32, lod: f32| -> Result<_, stormsea::Error> {
        let scene = Scene::preset_with_overrides(
            preset,
            &[
                format!("frame.width={w}"),
                format!("frame.height={h}"),
                format!("ocean.n={n}"),
                format!("frame.samples={samples}"),
                format!("frame.supersample={supersample}"),
                format!("ocean.lod={lod}"),
            ],
        )?;
        Ok(render(&scene, View::Shaded)?.image)
    };
    let reference = frame(1, 16, 0.0)?;
    println!(
        "{preset:?} {w}x{h} N={n}, ocean.lod={lod}, against 16x16 supersampling (MAE, 8-bit levels):"
    );
    for samples in [1, 4, 16] {
        let img = frame(samples, 1, lod)?;
        println!("  {samples:>2}x  {:.3}", mean_abs_error(&img, &reference)?);
    }
    Ok(())
}
