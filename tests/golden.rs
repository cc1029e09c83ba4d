//! Golden images: each preset at 320x180 with N = 256 against a committed reference.
//!
//! Tolerance: mean absolute difference at most 0.5 levels (of 255) per channel, and at most
//! 0.5 % of pixels with any channel off by more than 8 levels. The `sin` hash amplifies the
//! last bit of `sin` 43758-fold, so another libm can move a few hash values; the limits allow
//! that and nothing structural. On failure, `target/golden/<name>-panel.png` holds
//! expected | difference (x8) | actual. `STORMSEA_BLESS=1 cargo test --test golden` rewrites
//! the references.

use std::path::PathBuf;
use stormsea::{render, Image, Preset, Scene, View};

const MAX_MEAN: f64 = 0.5;
const MAX_OUTLIER_FRACTION: f64 = 0.005;
const OUTLIER_LEVELS: i32 = 8;

fn scene(preset: Preset) -> Scene {
    Scene::preset_with_overrides(
        preset,
        &[
            "ocean.n=256".into(),
            "frame.width=320".into(),
            "frame.height=180".into(),
        ],
    )
    .unwrap()
}

fn load(path: &PathBuf) -> Image {
    let img = image::open(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .to_rgb8();
    Image {
        width: img.width(),
        height: img.height(),
        data: img.into_raw(),
    }
}

fn check(name: &str, preset: Preset, view: View) {
    let actual = render(&scene(preset), view).unwrap().image;
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/images")
        .join(format!("{name}.png"));
    if std::env::var_os("STORMSEA_BLESS").is_some() {
        stormsea::output::write_png(&path, &actual).unwrap();
        return;
    }
    let expected = load(&path);
    assert_eq!(
        (expected.width, expected.height),
        (actual.width, actual.height)
    );
    let mut sum = 0u64;
    let mut outliers = 0usize;
    let mut diff = Vec::with_capacity(actual.data.len());
    for (e, a) in expected.data.chunks(3).zip(actual.data.chunks(3)) {
        let d: Vec<i32> = (0..3).map(|k| (e[k] as i32 - a[k] as i32).abs()).collect();
        sum += d.iter().sum::<i32>() as u64;
        if d.iter().any(|&v| v > OUTLIER_LEVELS) {
            outliers += 1;
        }
        diff.extend(d.iter().map(|&v| (v * 8).min(255) as u8));
    }
    let px = (actual.width * actual.height) as usize;
    let mean = sum as f64 / (px * 3) as f64;
    let frac = outliers as f64 / px as f64;
    if mean > MAX_MEAN || frac > MAX_OUTLIER_FRACTION {
        let w = actual.width as usize;
        let mut panel = Vec::with_capacity(px * 9);
        for y in 0..actual.height as usize {
            let row = y * w * 3..(y + 1) * w * 3;
            panel.extend_from_slice(&expected.data[row.clone()]);
            panel.extend_from_slice(&diff[row.clone()]);
            panel.extend_from_slice(&actual.data[row]);
        }
        let out = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/golden");
        std::fs::create_dir_all(&out).unwrap();
        let panel_path = out.join(format!("{name}-panel.png"));
        stormsea::output::write_png(
            &panel_path,
            &Image {
                width: actual.width * 3,
                height: actual.height,
                data: panel,
            },
        )
        .unwrap();
        panic!(
            "{name}: mean abs diff {mean:.3} (max {MAX_MEAN}), {:.3} % pixels off by > {OUTLIER_LEVELS} (max {:.1} %); see {}",
            frac * 100.0,
            MAX_OUTLIER_FRACTION * 100.0,
            panel_path.display()
        );
    }
}

#[test]
fn storm_preset() {
    check("storm_320x180_n256", Preset::Storm, View::Shaded);
}

#[test]
fn original_preset() {
    check("original_320x180_n256", Preset::Original, View::Shaded);
}

#[test]
fn original_wireframe() {
    check(
        "original_wireframe_320x180_n256",
        Preset::Original,
        View::Wireframe,
    );
}
