//! Bad input through the CLI: each case exits non-zero with one clear line naming the field or
//! path, and leaves no output file behind. Also: presets print and read back unchanged.

use std::path::{Path, PathBuf};
use std::process::Command;
use stormsea::{Preset, Scene};

fn stormsea() -> Command {
    Command::new(env!("CARGO_BIN_EXE_stormsea"))
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("stormsea-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Runs `render` with `args` into `dir/out.png`; returns (exit code, stderr).
fn render_fails(dir: &Path, args: &[&str]) -> (i32, String) {
    let out = dir.join("out.png");
    let o = stormsea()
        .arg("render")
        .args(args)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(!o.status.success(), "{args:?} succeeded: {err}");
    assert!(!out.exists(), "{args:?} left {}", out.display());
    let leftovers: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
    assert_eq!(
        err.trim().lines().count(),
        1,
        "one line expected, got:\n{err}"
    );
    (o.status.code().unwrap(), err)
}

fn scene_file(dir: &Path, text: &str) -> String {
    let p = dir.join("scene.toml");
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().to_string()
}

#[test]
fn malformed_toml() {
    let d = temp_dir("malformed");
    let f = scene_file(&d, "[ocean\nn = 3\n");
    let (code, err) = render_fails(&d, &["--scene", &f]);
    assert_eq!(code, 2);
    assert!(err.contains("malformed TOML at line 1"), "{err}");
    assert!(err.contains("scene.toml"), "{err}");
}

#[test]
fn unknown_key_names_its_path() {
    let d = temp_dir("unknown");
    let f = scene_file(&d, "[ocean]\nn = 64\nwavy = true\n");
    let (code, err) = render_fails(&d, &["--scene", &f]);
    assert_eq!(code, 2);
    assert!(err.contains("ocean.wavy: unknown field `wavy`"), "{err}");
    let (_, err) = render_fails(&d, &["--set", "fog.thickness=3"]);
    assert!(err.contains("fog.thickness: unknown field"), "{err}");
}

#[test]
fn out_of_range_values_name_field_and_range() {
    let d = temp_dir("range");
    let f = scene_file(&d, "[ocean]\nn = 0\n");
    let (code, err) = render_fails(&d, &["--scene", &f]);
    assert_eq!(code, 2);
    assert!(err.contains("ocean.n must be in 2..=8192, got 0"), "{err}");
    let (_, err) = render_fails(&d, &["--set", "clouds.count=100000"]);
    assert!(
        err.contains("clouds.count must be in 0..=10000, got 100000"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--samples", "3"]);
    assert!(
        err.contains("frame.samples must be 1, 2, 4, 8 or 16, got 3"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--supersample", "16"]);
    assert!(err.contains("frame.supersample^2 must be at most"), "{err}");
    let (_, err) = render_fails(&d, &["--set", "clouds.report.alpha=[0.9, 0.5]"]);
    assert!(
        err.contains("clouds.report.alpha must be [low, high]"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--set", "fog.max=1.5"]);
    assert!(err.contains("fog.max must be in 0..=1, got 1.5"), "{err}");
    let (_, err) = render_fails(&d, &["--set", "ocean.lod=-0.5"]);
    assert!(
        err.contains("ocean.lod must be in 0..=64, got -0.5"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--set", "camera.fov_y=nan"]);
    assert!(
        err.contains("camera.fov_y must be in 1..=179, got NaN"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--set", "noise.hash=cosine"]);
    assert!(
        err.contains("noise.hash: unknown variant `cosine`"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--set", "waves.speed=[1.0]"]);
    assert!(
        err.contains("waves.speed must have as many entries"),
        "{err}"
    );
}

#[test]
fn absurd_sizes() {
    let d = temp_dir("sizes");
    let (code, err) = render_fails(&d, &["--width", "100000"]);
    assert_eq!(code, 2);
    assert!(
        err.contains("frame.width must be in 1..=16384, got 100000"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--width", "16384", "--height", "16384"]);
    assert!(err.contains("at most 100000000 pixels"), "{err}");
    let (_, err) = render_fails(&d, &["--height", "0"]);
    assert!(
        err.contains("frame.height must be in 1..=16384, got 0"),
        "{err}"
    );
    let (_, err) = render_fails(&d, &["--threads", "0", "--set", "ocean.n=8"]);
    assert!(err.contains("--threads must be at least 1"), "{err}");
}

#[test]
fn unwritable_output_path() {
    let d = temp_dir("unwritable");
    let blocker = d.join("a-file");
    std::fs::write(&blocker, b"x").unwrap();
    let target = blocker.join("out.png");
    let o = stormsea()
        .args([
            "render",
            "--set",
            "ocean.n=16",
            "--width",
            "32",
            "--height",
            "18",
            "-o",
        ])
        .arg(&target)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains(&target.display().to_string()), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "{err}");
    assert_eq!(
        std::fs::read(&blocker).unwrap(),
        b"x",
        "the blocking file is untouched"
    );
    // A directory as the output path.
    let o = stormsea()
        .args([
            "render",
            "--set",
            "ocean.n=16",
            "--width",
            "32",
            "--height",
            "18",
            "-o",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("is a directory"));
}

#[test]
fn unreadable_scene_file_names_the_path() {
    let d = temp_dir("unreadable");
    let missing = d.join("missing.toml");
    let (code, err) = render_fails(&d, &["--scene", &missing.to_string_lossy()]);
    assert_eq!(code, 1);
    assert!(err.contains("missing.toml"), "{err}");
}

#[test]
fn presets_print_and_read_back_unchanged() {
    for (name, preset) in [("storm", Preset::Storm), ("original", Preset::Original)] {
        let o = stormsea()
            .args(["scene", "--preset", name])
            .output()
            .unwrap();
        assert!(o.status.success());
        let text = String::from_utf8(o.stdout).unwrap();
        assert!(
            text.starts_with("# stormsea scene: preset"),
            "commented file expected"
        );
        assert_eq!(Scene::from_toml_str(&text).unwrap(), preset.scene());
        // Complete: every key is present even with no base to fall back on.
        let table: toml::Table = text.parse().unwrap();
        let full: toml::Table = toml::to_string(&preset.scene()).unwrap().parse().unwrap();
        for (k, v) in &full {
            assert!(table.contains_key(k), "{name}: missing {k}");
            if let toml::Value::Table(t) = v {
                for sub in t.keys() {
                    assert!(table[k].get(sub).is_some(), "{name}: missing {k}.{sub}");
                }
            }
        }
    }
    // The default preset is storm.
    let o = stormsea().arg("scene").output().unwrap();
    assert_eq!(String::from_utf8(o.stdout).unwrap(), Preset::Storm.toml());
}

#[test]
fn partial_files_and_overrides_layer_over_the_base() {
    let s = Scene::from_toml_with_overrides(
        "base = \"original\"\n[ocean]\nn = 64\n",
        &["fog.scale=1.0".into(), "noise.hash=integer".into()],
    )
    .unwrap();
    let mut want = Preset::Original.scene();
    want.ocean.n = 64;
    want.fog.scale = 1.0;
    want.noise.hash = stormsea::noise::HashMode::Integer;
    assert_eq!(s, want);
    // No base: storm.
    assert_eq!(Scene::from_toml_str("").unwrap(), Preset::Storm.scene());
}
