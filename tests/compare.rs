//! `stormsea compare`: metrics, pictures, gates and bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use stormsea::compare::{compare, flip_stats};
use stormsea::output::legend::legend_height;
use stormsea::{Image, Preset, Scene, View};

fn stormsea(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_stormsea"))
        .arg("compare")
        .args(args)
        .output()
        .unwrap()
}

fn frame() -> Image {
    let s = Scene::preset_with_overrides(
        Preset::Original,
        &[
            "ocean.n=128".into(),
            "frame.width=160".into(),
            "frame.height=90".into(),
        ],
    )
    .unwrap();
    stormsea::render(&s, View::Shaded).unwrap().image
}

fn save(dir: &Path, name: &str, img: &Image) -> String {
    let p = dir.join(name);
    stormsea::output::write_png(&p, img).unwrap();
    p.to_str().unwrap().to_string()
}

/// The frame with a bright square painted into it.
fn perturbed(img: &Image) -> Image {
    let mut out = img.clone();
    for y in 20..40 {
        for x in 60..90 {
            let i = ((y * img.width + x) * 3) as usize;
            out.data[i..i + 3].copy_from_slice(&[250, 250, 250]);
        }
    }
    out
}

#[test]
fn an_image_against_itself_is_zero_error_and_exits_0() {
    let dir = tempfile::tempdir().unwrap();
    let a = save(dir.path(), "a.png", &frame());
    let out = stormsea(&[&a, &a, "--json", "-", "--max-mean", "0", "--max-p99", "0"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    for k in ["mean", "median", "p95", "p99", "max"] {
        assert_eq!(v["flip"][k], 0.0, "flip.{k}");
    }
    assert!(v["psnr_db"].is_null(), "identical: infinite PSNR");
    assert_eq!(v["ssim"], 1.0);
    assert_eq!(v["mean_abs_error"], 0.0);
    assert_eq!(v["pixels_different"], 0);
    assert_eq!(
        (v["width"].as_u64(), v["height"].as_u64()),
        (Some(160), Some(90))
    );
}

#[test]
fn a_perturbed_image_fails_a_gate_and_passes_a_loose_one() {
    let dir = tempfile::tempdir().unwrap();
    let img = frame();
    let a = save(dir.path(), "a.png", &img);
    let b = save(dir.path(), "b.png", &perturbed(&img));
    let out = stormsea(&[&a, &b, "--max-mean", "0.001"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--max-mean"));
    let out = stormsea(&[&a, &b, "--max-p99", "0.001"]);
    assert_eq!(out.status.code(), Some(1));
    let out = stormsea(&[&a, &b, "--max-mean", "0.5", "--max-p99", "1"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("FLIP") && text.contains("PSNR") && text.contains("SSIM"),
        "{text}"
    );
    assert!(text.contains("600 pixels differ"), "{text}");
}

#[test]
fn metrics_behave() {
    let img = frame();
    let (same, map) = compare(&img, &img).unwrap();
    assert_eq!(same.flip, flip_stats(&map));
    assert!(map.iter().all(|&v| v == 0.0));
    let (small, _) = compare(&img, &perturbed(&img)).unwrap();
    // 600 of 14400 pixels changed: a small mean, a large maximum, everything else unchanged.
    assert!(small.flip.mean > 0.0 && small.flip.mean < 0.1, "{small:?}");
    assert!(small.flip.max > 0.5, "{small:?}");
    assert_eq!(small.pixels_different, 600);
    assert!(small.ssim < 1.0 && small.ssim > 0.8, "{small:?}");
    let inverted = Image {
        data: img.data.iter().map(|&v| 255 - v).collect(),
        ..img.clone()
    };
    let (big, _) = compare(&img, &inverted).unwrap();
    assert!(big.flip.mean > 5.0 * small.flip.mean, "{big:?}");
    assert!(big.psnr_db.unwrap() < small.psnr_db.unwrap());
}

#[test]
fn pictures_have_their_documented_sizes() {
    let dir = tempfile::tempdir().unwrap();
    let img = frame();
    let a = save(dir.path(), "a.png", &img);
    let b = save(dir.path(), "b.png", &perturbed(&img));
    let d = dir.path().join("d.png");
    let p = dir.path().join("p.png");
    let out = stormsea(&[
        &a,
        &b,
        "--diff",
        d.to_str().unwrap(),
        "--panel",
        p.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(0));
    let d = image::open(&d).unwrap();
    assert_eq!((d.width(), d.height()), (160, 90 + legend_height(160)));
    let p = image::open(&p).unwrap();
    let pw = 3 * 160 + 8;
    assert_eq!((p.width(), p.height()), (pw, 90 + 12 + legend_height(pw)));
}

#[test]
fn sixteen_bit_png_reads_as_its_eight_bit_values() {
    let dir = tempfile::tempdir().unwrap();
    let img = frame();
    let a = save(dir.path(), "a.png", &img);
    let wide: Vec<u16> = img.data.iter().map(|&v| v as u16 * 257).collect();
    let b = dir.path().join("b16.png");
    image::ImageBuffer::<image::Rgb<u16>, _>::from_raw(160, 90, wide)
        .unwrap()
        .save(&b)
        .unwrap();
    let out = stormsea(&[&a, b.to_str().unwrap(), "--max-mean", "0", "--max-p99", "0"]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn bad_input_exits_2_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let img = frame();
    let a = save(dir.path(), "a.png", &img);
    let half = Image {
        width: 80,
        height: 45,
        data: stormsea::render::downsample(&img, 2).data,
    };
    let b = save(dir.path(), "half.png", &half);
    let out = stormsea(&[&a, &b]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("160x90") && err.contains("80x45") && err.contains("--resize"),
        "{err}"
    );
    // --resize scales the test image: a blurred copy, close but not equal.
    let out = stormsea(&[&a, &b, "--resize", "--json", "-"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["flip"]["mean"].as_f64().unwrap() > 0.0);
    let missing: PathBuf = dir.path().join("missing.png");
    let out = stormsea(&[&a, missing.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("missing.png"));
    let junk = dir.path().join("junk.png");
    std::fs::write(&junk, b"not an image").unwrap();
    let out = stormsea(&[junk.to_str().unwrap(), &a]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("junk.png"));
    let out = stormsea(&[&a, &a, "--max-mean", "2"]);
    assert_eq!(out.status.code(), Some(2));
}
