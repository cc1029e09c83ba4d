//! The GPU path (feature `gpu`) against the CPU renderer: parity with the integer hash,
//! statistical agreement with the sin hash, clear errors. On a machine without a GPU this
//! runs on Mesa's lavapipe, which `.ci/run` installs; CI sets STORMSEA_REQUIRE_GPU=1 so that
//! a missing adapter fails instead of skipping.
#![cfg(feature = "gpu")]

use stormsea::compare::compare;
use stormsea::{Error, Preset, Scene, View};

fn scene(preset: Preset, hash: &str) -> Scene {
    Scene::preset_with_overrides(
        preset,
        &[
            "frame.width=960".into(),
            "frame.height=540".into(),
            format!("noise.hash={hash}"),
        ],
    )
    .unwrap()
}

/// The GPU frame, or `None` (skipped, said on stderr) where no adapter exists and
/// STORMSEA_REQUIRE_GPU is not set.
fn gpu(s: &Scene) -> Option<stormsea::Image> {
    match stormsea::gpu::render(s) {
        Ok(f) => {
            eprintln!("gpu backend: {}", f.adapter);
            Some(f.image)
        }
        Err(Error::Invalid(m))
            if m.contains("no adapter") && std::env::var_os("STORMSEA_REQUIRE_GPU").is_none() =>
        {
            eprintln!("skipped: {m}");
            None
        }
        Err(e) => panic!("{e}"),
    }
}

/// FLIP mean and 99th percentile of the GPU frame against the CPU frame.
fn parity(preset: Preset, hash: &str) -> Option<(f64, f64)> {
    let s = scene(preset, hash);
    let g = gpu(&s)?;
    let c = stormsea::render(&s, View::Shaded).unwrap().image;
    let (m, _) = compare(&c, &g).unwrap();
    eprintln!("{preset:?} {hash}: {}", m.text());
    Some((m.flip.mean, m.flip.p99))
}

#[test]
fn integer_hash_frames_agree() {
    // Measured on lavapipe (Mesa 22.3.6): original mean 0.0062, p99 0.110; storm mean
    // 0.0049, p99 0.022. What differs: single pixels where the two vertex stages' sin/cos
    // (a polynomial here, the driver's there) move a far sub-pixel triangle across a pixel
    // centre or the shipped steepness foam's hard threshold on dFdx/dFdy (original's
    // speckle), and sphere silhouettes where two clouds' depths tie within rounding.
    // Storm's 4x multisampling and derivative-free foam make it the closer of the two.
    if let Some((mean, p99)) = parity(Preset::Original, "integer") {
        assert!(
            mean <= 0.01 && p99 <= 0.15,
            "original: mean {mean}, p99 {p99}"
        );
    }
    if let Some((mean, p99)) = parity(Preset::Storm, "integer") {
        assert!(mean <= 0.01 && p99 <= 0.1, "storm: mean {mean}, p99 {p99}");
    }
}

#[test]
fn sin_hash_frames_agree_statistically() {
    // fract(sin(large) * 43758.5) amplifies any difference in how sin rounds, so wave
    // parameters differ at some vertices (SCENE.md); measured on lavapipe: original mean
    // 0.0141, p99 0.227; storm mean 0.0066, p99 0.035.
    if let Some((mean, p99)) = parity(Preset::Original, "sin") {
        assert!(
            mean <= 0.03 && p99 <= 0.4,
            "original: mean {mean}, p99 {p99}"
        );
    }
    if let Some((mean, p99)) = parity(Preset::Storm, "sin") {
        assert!(mean <= 0.03 && p99 <= 0.4, "storm: mean {mean}, p99 {p99}");
    }
}

#[test]
fn unported_features_are_refused_clearly() {
    let mut s = scene(Preset::Storm, "integer");
    s.lightning.enabled = true;
    let e = stormsea::gpu::render(&s).unwrap_err().to_string();
    assert!(e.contains("lightning"), "{e}");
    let mut s = scene(Preset::Original, "integer");
    s.frame.supersample = 2;
    let e = stormsea::gpu::render(&s).unwrap_err().to_string();
    assert!(e.contains("supersample"), "{e}");
}

#[test]
fn no_adapter_is_an_error_not_a_panic() {
    // No Vulkan driver to find: the CLI says so and exits 2.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stormsea"))
        .args([
            "render",
            "--backend",
            "gpu",
            "--width",
            "64",
            "--height",
            "36",
        ])
        .args(["--set", "ocean.n=16", "-o", "/nonexistent-dir/x.png"])
        .env("WGPU_BACKEND", "vulkan")
        .env("VK_ICD_FILENAMES", "/nonexistent.json")
        .env("VK_DRIVER_FILES", "/nonexistent.json")
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("no adapter") && err.contains("lavapipe"),
        "{err}"
    );
}
