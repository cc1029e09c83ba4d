//! The aliasing metric stays below the figures README reports for this configuration:
//! `storm` at 240x135, N = 512, against an 8x8-supersampled reference (a smaller twin of
//! `examples/aliasing.rs`, which README's table comes from).

use stormsea::{compare::mean_abs_error, render, Preset, Scene, View};

fn frame(samples: u32, supersample: u32) -> stormsea::Image {
    let scene = Scene::preset_with_overrides(
        Preset::Storm,
        &[
            "frame.width=240".into(),
            "frame.height=135".into(),
            "ocean.n=512".into(),
            format!("frame.samples={samples}"),
            format!("frame.supersample={supersample}"),
        ],
    )
    .unwrap();
    render(&scene, View::Shaded).unwrap().image
}

#[test]
fn multisampling_lowers_the_error_against_supersampling() {
    let reference = frame(1, 8);
    let e1 = mean_abs_error(&frame(1, 1), &reference).unwrap();
    let e4 = mean_abs_error(&frame(4, 1), &reference).unwrap();
    eprintln!("MAE 1x {e1:.3}, 4x {e4:.3}");
    assert!(e4 < e1, "4x {e4} vs 1x {e1}");
    assert!(e4 < LIMIT_4X, "4x {e4}");
}

#[test]
fn supersampling_by_one_is_the_plain_frame() {
    assert_eq!(frame(1, 1).data, {
        let s = Scene::preset_with_overrides(
            Preset::Storm,
            &[
                "frame.width=240".into(),
                "frame.height=135".into(),
                "ocean.n=512".into(),
                "frame.samples=1".into(),
            ],
        )
        .unwrap();
        render(&s, View::Shaded).unwrap().image.data
    });
}

/// The README's bound for this configuration (measured 0.605 for 4x, 0.689 for 1x; before
/// the streaky foam replaced steepness foam in storm: 1.206 and 2.367).
const LIMIT_4X: f64 = 0.65;
